"""The declared parameter rules of the gallery's scenarios (rules in :mod:`robustctl.studies.schema`)."""
from __future__ import annotations

from .._validate import choice, fail
from ..controllers.smc_reaching import Reaching
from ..controllers.smc_surfaces import Surface
from ..studies.schema import NONNEG, POS, Count, Num, Schema, Vec, before, records

NEG = Num(hi=0.0, open_hi=True, why="a sliding pole >= 0 is not stable")


def _judged(p):
    nx = len(p["x0"])
    if "set_point" in p and len(p["set_point"]) != nx:       # (the PMSM's set point is computed)
        fail("set_point", p["set_point"], f"has {len(p['set_point'])} entries, x0 has {nx}", f"give {nx} numbers")
    if len(p["settle_tol"]) != len(p["settle_states"]):
        fail("settle_tol", p["settle_tol"], f"has {len(p['settle_tol'])} entries for "
             f"{len(p['settle_states'])} judged states", "give one tolerance per entry of settle_states")
    bad = [i for i in p["settle_states"] if not isinstance(i, int) or not 0 <= i < nx]
    if bad:
        fail("settle_states", p["settle_states"], f"names states {bad} outside 0..{nx - 1}", "give state indices")
    if not p["laws"]:
        fail("laws", p["laws"], "names no law", "give at least one [laws.NAME] table")
    for name, law in p["laws"].items():
        if "surface" in law:
            choice(f"laws.{name}.surface", law["surface"], [m.name.lower().replace("_", "-") for m in Surface])
        if "law" in law:
            from .compare import ESTIMATORS, LAWS
            choice(f"laws.{name}.law", law["law"], list(LAWS))
            if "estimator" in law:
                choice(f"laws.{name}.estimator.class", law["estimator"].get("class"), list(ESTIMATORS))
            continue
        choice(f"laws.{name}.reaching", law["reaching"], [m.name.lower().replace("_", "-") for m in Reaching])


def _schema(extra: dict | None = None, without: tuple = ()) -> Schema:
    rules = {"settle_states": Vec(None, Num(0.0)), "settle_tol": Vec(None, POS), "spread": Num(0.0, 1.0, open_hi=True,
             why="a factor 1 - spread must stay > 0"), "n_samples": Count(), "record_every": Count(),
             "settle_within": POS, "t_chatter": NONNEG, "x0": Vec(None), "set_point": Vec(None), **(extra or {})}
    rules = {k: v for k, v in rules.items() if k not in without}
    return Schema(rules, (_judged, before("t_chatter"), before("settle_within", strict=False)),
                  lambda p: records(p, len(p["laws"]) * (p["n_samples"] / p["record_every"] + 1), 2 * len(p["x0"])),
                  "lower n_samples, raise record_every, or lower t_final", "n_samples")


CHANNEL = {"channels": Count()}
POLES = {"poles": Vec(None, NEG)}
SCHEMAS = {
    "gallery-dc-motor": _schema(CHANNEL),
    "gallery-two-link-arm": _schema({**CHANNEL, "nominal_q2": Num()}),
    "gallery-cartpole-rod": _schema(POLES),
    "gallery-crane": _schema(POLES),
    "gallery-double-crane": _schema(POLES),
    "gallery-pmsm": _schema({"omega_r": Num(), "lam": POS}, without=("set_point",)),
    "gallery-vessel": _schema(CHANNEL),
}
