"""How the dissertation's scenarios are declared: a :class:`~robustctl.studies.base.Scenario` whose parameter
file is ``robustctl/ton/params/<name>.toml``, whose parameter rules are its entry in :mod:`.schemas`, whose
closed loops are its module's ``build(params)`` (``Scenario.build``) and whose C target (``robustctl codegen
NAME``) is its entry in :mod:`.codegen_targets`, built from the same ``build``."""
from __future__ import annotations

from ..studies.base import Scenario
from .codegen_targets import TARGETS, target
from .schemas import SCHEMAS


#: CPU seconds of each costly scenario, cold, at full size (``benchmarks/profile_reproduce.py``, one process,
#: an empty kernel cache, 2026-12-15): ``reproduce --jobs N`` starts the costliest first; the rest cost 1-12 s
COST = {"quadrotor-montecarlo": 150.0, "quadrotor-sensitivity": 50.0, "cartpole-robustness": 39.0,
        "cartpole-lqr": 38.0, "cartpole-roa": 30.0, "srsmc-scalar": 21.0, "aircraft-sja-remark12": 12.0,
        "quadrotor-srsmc-baselines": 12.0, "quadrotor-srsmc": 11.0, "rise": 10.0, "vsc": 9.6}


def scenario(name: str, chapter: int, title: str, summary: str, run_fn, build=None, **kw) -> Scenario:
    kw.setdefault("cost", COST.get(name, 5.0))
    return Scenario(name, chapter, title, summary, run_fn, package=__package__, rules=SCHEMAS.get(name),
                    codegen=target(build, *TARGETS[name]) if name in TARGETS else None,
                    builder=build, **kw)
