"""Registry of scenarios by name (lists the valid names when a lookup fails)."""
from __future__ import annotations

import importlib

from .._validate import choice
from .base import Scenario

#: module of each scenario, in the order `robustctl list` and `reproduce` use
MODULES = (
    "chapter2.lti_pole_placement",
    "chapter2.linearization",
    "chapter2.backstepping",
    "chapter2.adaptive",
    "chapter2.vsc",
    "chapter2.sat_vs_sign",
    "chapter2.sliding_slope",
    "chapter2.rise",
    "chapter2.equivalent_control",
    "chapter2.filippov",
    "chapter3.sequential_smc",
    "chapter3.roa",
    "chapter3.robustness",
    "chapter3.sampling",
    "chapter3.lqr_comparison",
    "chapter4.quadrotor_rise",
    "chapter4.quadrotor_montecarlo",
    "chapter4.quadrotor_sensitivity",
    "chapter5.aircraft_sja_rise",
    "chapter5.remark12",
    "chapter5.gain_condition",
    "chapter5.no_inverse",
    "chapter6.srsmc_scalar",
    "chapter6.quadrotor_as_printed",
    "chapter6.quadrotor_srsmc",
    "chapter6.quadrotor_baselines",
)

_cache: dict[str, Scenario] = {}


def all_scenarios() -> list[Scenario]:
    if not _cache:
        for m in MODULES:
            sc = importlib.import_module(f"robustctl.scenarios.{m}").SCENARIO
            _cache[sc.name] = sc
    return list(_cache.values())


def names() -> list[str]:
    return [s.name for s in all_scenarios()]


def get(name: str) -> Scenario:
    all_scenarios()
    return _cache[choice("scenario", name, list(_cache))]
