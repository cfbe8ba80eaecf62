"""Code generation for controllers: a self-contained C99 translation of any law's ``init`` and ``step``.

    from robustctl.codegen import generate
    header, source = generate(SuperTwisting(k1=40.0), Ts=1e-3, name="st")

:func:`generate` translates the same Python functions the engine compiles (the law's ``init`` and
``step`` slots and every helper they call) and writes its parameters as a C struct; see
:mod:`robustctl.codegen.c` for the translatable subset and docs/hardware.md for the files.
:mod:`robustctl.codegen.harness` compiles the result with gcc and replays recorded runs.
"""
from __future__ import annotations

__all__ = ["generate", "CodegenError"]


def generate(controller, Ts: float, *, ny: int | None = None, nr: int | None = None, precision: str = "float64",
             name: str | None = None) -> tuple[str, str]:
    """(header, source) of ``controller`` translated to C99 at controller period ``Ts`` [s].

    The sizes are the controller's own: ``nu``, ``nz``, ``ny`` (the measurement it reads) and ``nr``
    (the reference it reads; a law without one gets ``NAME_NR 0`` and ``r`` may be NULL). ``ny`` /
    ``nr`` may be given for a law that does not declare them or accepts several reference lengths.
    ``precision``: ``"float64"`` (the struct has the layout of ``controller.record_dtype()``) or
    ``"float32"``. ``name``: the C prefix of every symbol (default: the class name in lower case).
    A construct the translator cannot reproduce exactly raises :class:`CodegenError` naming the
    function, its line and its file.
    """
    from .c import generate as _generate
    return _generate(controller, Ts=Ts, ny=ny, nr=nr, precision=precision, name=name)


def __getattr__(name):
    if name == "CodegenError":
        from .c import CodegenError
        return CodegenError
    raise AttributeError(name)
