"""What `robustctl codegen` generates: a registered scenario's law (``Scenario.codegen``, built from the
scenario's parameters) or a law class named by import path (``mypkg.laws:SuperTwisting``)."""
from __future__ import annotations

from .._validate import choice


def names() -> list[str]:
    """The registered scenarios that declare a law to generate."""
    from ..studies import registry
    return [sc.name for sc in registry.all_scenarios() if sc.codegen is not None]


def target(name: str, overrides: dict | None = None):
    """(controller, Ts, ny, nr) of scenario ``name``'s law with ``overrides`` applied (``nr`` 0: no reference).

    A key of the scenario's parameter file (``k1``, ``Ts``, ``M1``...) is applied to the scenario
    before its law is built; any other key is a field of the law itself (``nominal.m``, ``u0``), set
    on the built law by :func:`robustctl.build.configure`."""
    from ..build import configure
    from ..errors import UnknownNameError
    from ..studies import registry
    from .c import law_sizes
    choice("codegen target", name, names())
    sc = registry.get(name)
    keys = sc.resolve({})
    overrides = dict(overrides or {})
    scenario = {k: v for k, v in overrides.items() if k.split(".")[0] in keys}
    law = {k: v for k, v in overrides.items() if k not in scenario}
    ctrl, Ts, *nr = sc.codegen(sc.resolve(scenario))
    if law:
        try:
            ctrl = configure(ctrl, law, where=type(ctrl).__name__)
        except UnknownNameError as e:
            raise UnknownNameError(f"--set: {e} (nor a parameter of scenario {name!r}: "
                                   f"{', '.join(sorted(keys))})") from None
    _, _, ny, nr = law_sizes(ctrl, nr=nr[0] if nr else None)
    return ctrl, Ts, ny, nr


def law_from_path(path: str, overrides: dict | None = None, *, ny: int | None = None, nr: int | None = None):
    """(controller, ny, nr) of the law class ``path`` (``"mypkg.laws:SuperTwisting"``) built from its
    defaults with ``overrides`` (any declared field; dotted keys reach nested parameter sets)."""
    from ..build import configure, load
    from ..controllers.base import Controller
    from .c import law_sizes
    cls = load(path, kind=Controller, what="codegen law")
    ctrl = configure(cls, overrides)
    _, _, ny, nr = law_sizes(ctrl, ny, nr)
    return ctrl, ny, nr


def c_name(name: str) -> str:
    """A C identifier for target ``name`` (a scenario name, or MODULE:Class: the class in snake case)."""
    if ":" in name:
        from .c import _snake
        name = _snake(name.rsplit(":", 1)[1].rsplit(".", 1)[-1])
    out = "".join(ch if ch.isascii() and ch.isalnum() else "_" for ch in name)   # C identifiers are ASCII
    return out if not out[0].isdigit() else "law_" + out
