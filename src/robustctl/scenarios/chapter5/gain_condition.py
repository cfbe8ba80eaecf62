"""Chapter 5 study (b): the gain condition (5.34). A larger pitch gain in the reference model
(Bm_2 = 1.0 instead of 0.3) asks more than beta_2 = 0.3 covers: the checker flags it and the pitch
error grows. Stand-in model."""
from __future__ import annotations

import numpy as np

from ..base import Claim, Scenario, ScenarioOutput
from ..plotting import stacked
from .common import LABEL, gain_condition, run as simulate_case


def run(p: dict, seed: int) -> ScenarioOutput:
    ts = p["t_switch"]
    out, runs = {}, {}
    for name, Bm in (("nominal Bm", p["Bm"]), ("large pitch Bm", p["Bm_violating"])):
        res, ref = simulate_case(p, seed, Bm=Bm, record_every=p["record_every"])
        gc, _ = gain_condition({**p, "Bm": Bm}, ref, {"before": (5.0, ts - 0.5), "after": (ts + 0.5, p["t_final"])})
        e = res.error()[0]
        after = res.t >= ts + p["reconverge_s"]
        before = (res.t >= 10.0) & (res.t < ts)
        out[name] = {"Bm": Bm, "max_abs_e2_before": float(np.max(np.abs(e[before, 1]))),
                     "max_abs_e2_after": float(np.max(np.abs(e[after, 1]))),
                     "required_beta2_before": float(gc["before"].required[1]),
                     "required_beta2_after": float(gc["after"].required[1]),
                     "check_before": gc["before"].summary(), "check_after": gc["after"].summary()}
        runs[name] = res
    a, b = out["nominal Bm"], out["large pitch Bm"]
    claims = [Claim("the checker flags the violating case", f"Bm_2 = {p['Bm_violating'][1]:g}: beta_2 = {p['beta'][1]:g} is "
                    "below what (5.34) asks, and the pitch error no longer converges",
                    f"required beta_2 after the switch {a['required_beta2_after']:.3g} (Bm_2 = {p['Bm'][1]:g}) -> "
                    f"{b['required_beta2_after']:.3g}; max |e2| after {ts + p['reconverge_s']:g} s "
                    f"{a['max_abs_e2_after']:.4f} -> {b['max_abs_e2_after']:.4f} rad/s",
                    b["required_beta2_after"] > p["beta"][1] and b["max_abs_e2_after"] > 2 * a["max_abs_e2_after"]
                    and b["required_beta2_after"] > a["required_beta2_after"])]
    fig = stacked(runs["nominal Bm"].t, [("e2 [rad/s]", [(r.error()[0, :, 1], f"{k} (Bm_2 = {out[k]['Bm'][1]:g})")
                                                        for k, r in runs.items()])],
                  title=f"(5.34): pitch error with the nominal and a larger pitch reference gain ({LABEL})")
    return ScenarioOutput(metrics=out, claims=claims, figures={"gain_condition": fig},
                          tables={"summary": __import__("pandas").DataFrame(out).T})


SCENARIO = Scenario("aircraft-sja-gain-condition", 5, "SJA RISE: a case that violates the gain condition (5.34)",
                    "Bm pitch 1.0: the checker flags beta_2 and the pitch error grows (stand-in model)", run)
