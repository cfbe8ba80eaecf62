"""What `robustctl codegen NAME` can generate: each chapter's law, built from its scenario's parameters.

Each entry maps a scenario name to (controller, Ts) from the resolved parameters, so ``--set``
overrides (gains, nominal model) reach the generated parameter struct; the sizes (``ny``, ``nr``)
are the controller's own, or (controller, Ts, nr) where the scenario runs a law that accepts an
optional reference without one (``nr`` 0).
"""
from __future__ import annotations

from .._validate import choice


def _cartpole(p):
    from ..scenarios.chapter3.common import law
    return law(p), p["Ts"]


def _quadrotor_rise(p):
    from ..controllers.rise_quadrotor import RiseQuadrotor
    return (RiseQuadrotor(k1=tuple(p["k1"]), beta=tuple(p["beta"]), a1=tuple(p["a1"]), a2=tuple(p["a2"])),
            p["Ts"])


def _aircraft(p):
    from ..scenarios.chapter5.common import law
    return law(p), p["Ts"]


def _quadrotor_srsmc(p):
    from ..scenarios.chapter6.common import law
    return law(p), p["Ts"]


def _srsmc_scalar(p):
    from ..scenarios.chapter6.srsmc_scalar import laws
    return laws(p)["SR-SMC"], p["Ts"], 0          # the scalar study regulates x to 0: no reference


TARGETS = {"cartpole-sequential-smc": _cartpole, "quadrotor-rise": _quadrotor_rise, "aircraft-sja-rise": _aircraft,
           "quadrotor-srsmc": _quadrotor_srsmc, "srsmc-scalar": _srsmc_scalar}


def target(name: str, overrides: dict | None = None):
    """(controller, Ts, ny, nr) of scenario ``name``'s law with ``overrides`` applied (``nr`` 0: no reference).

    A key of the scenario's parameter file (``k1``, ``Ts``, ``M1``...) is applied to the scenario
    before its law is built; any other key is a field of the law itself (``nominal.m``, ``u0``), set
    on the built law by :func:`robustctl.build.configure`."""
    from ..build import configure
    from ..errors import UnknownNameError
    from ..scenarios import registry
    from .c import law_sizes
    choice("codegen target", name, list(TARGETS))
    sc = registry.get(name)
    keys = sc.resolve({})
    overrides = dict(overrides or {})
    scenario = {k: v for k, v in overrides.items() if k.split(".")[0] in keys}
    law = {k: v for k, v in overrides.items() if k not in scenario}
    ctrl, Ts, *nr = TARGETS[name](sc.resolve(scenario))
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
    out = "".join(ch if ch.isalnum() else "_" for ch in name)
    return out if not out[0].isdigit() else "law_" + out
