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
    """(controller, Ts, ny, nr) of scenario ``name``'s law with ``overrides`` applied (``nr`` 0: no reference)."""
    from ..scenarios import registry
    from .c import law_sizes
    choice("codegen target", name, list(TARGETS))
    ctrl, Ts, *nr = TARGETS[name](registry.get(name).resolve(overrides))
    _, _, ny, nr = law_sizes(ctrl, nr=nr[0] if nr else None)
    return ctrl, Ts, ny, nr


def c_name(name: str) -> str:
    out = "".join(ch if ch.isalnum() else "_" for ch in name)
    return out if not out[0].isdigit() else "law_" + out


