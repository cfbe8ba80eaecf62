"""What `robustctl codegen NAME` can generate: each chapter's law, built from its scenario's parameters.

Each entry maps a scenario name to (controller, Ts, ny, nr) from the resolved parameters, so
``--set`` overrides (gains, nominal model) reach the generated constants.
"""
from __future__ import annotations


from .._validate import choice


def _cartpole(p):
    from ..scenarios.chapter3.common import law
    return law(p), p["Ts"], 4, 0


def _quadrotor_rise(p):
    from ..controllers.rise_quadrotor import RiseQuadrotor
    return (RiseQuadrotor(k1=tuple(p["k1"]), beta=tuple(p["beta"]), a1=tuple(p["a1"]), a2=tuple(p["a2"])),
            p["Ts"], 8, 8)


def _aircraft(p):
    from ..scenarios.chapter5.common import law
    return law(p), p["Ts"], 3, 3


def _quadrotor_srsmc(p):
    from ..scenarios.chapter6.common import law
    return law(p), p["Ts"], 8, 8


def _srsmc_scalar(p):
    from ..scenarios.chapter6.srsmc_scalar import laws
    return laws(p)["SR-SMC"], p["Ts"], 1, 0


TARGETS = {"cartpole-sequential-smc": _cartpole, "quadrotor-rise": _quadrotor_rise, "aircraft-sja-rise": _aircraft,
           "quadrotor-srsmc": _quadrotor_srsmc, "srsmc-scalar": _srsmc_scalar}


def target(name: str, overrides: dict | None = None):
    """(controller, Ts, ny, nr) of scenario ``name``'s law with ``overrides`` applied."""
    from ..scenarios import registry
    choice("codegen target", name, list(TARGETS))
    return TARGETS[name](registry.get(name).resolve(overrides))


def c_name(name: str) -> str:
    out = "".join(ch if ch.isalnum() else "_" for ch in name)
    return out if not out[0].isdigit() else "law_" + out


