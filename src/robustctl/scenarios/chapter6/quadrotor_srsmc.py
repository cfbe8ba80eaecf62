"""Chapter 6, Fig. 6.2 (variant satisfying (6.23)): SR-SMC tracks the quadrotor for all 16 sign
patterns of the input gains, and when every sign flips mid-flight."""
from __future__ import annotations

import numpy as np
import pandas as pd

from ..base import Claim, Scenario, ScenarioOutput
from ..plotting import stacked
from .common import CH, condition_report, run_patterns, settle_per_sample


def run(p: dict, seed: int) -> ScenarioOutput:
    pats, plants, res = run_patterns(p, seed, flips=False)
    _, fplants, fres = run_patterns(p, seed, flips=True)
    st = settle_per_sample(res, p["tol"])
    st_flip = settle_per_sample(fres, p["tol"], t_from=p["t_flip"]) - p["t_flip"]
    chk, ratio = condition_report(p, plants[0], res, 0)
    worst = float(np.nanmax(st)) if np.all(np.isfinite(st)) else float("nan")
    worst_f = float(np.nanmax(st_flip)) if np.all(np.isfinite(st_flip)) else float("nan")
    peak = res.u_peak.max(0)
    post = fres.t >= p["t_flip"]
    e_post = np.nanmax(np.abs(fres.error()[:, post, :4]), axis=(0, 1))      # worst over the 16 patterns
    m = {"settle_all_patterns": st.tolist(), "settle_worst": worst, "recover_after_flip": st_flip.tolist(),
         "recover_worst": worst_f, "max_abs_e_after_flip": e_post.tolist(), "condition_pattern0": chk.summary(list(CH)),
         "sampling_ratio": ratio.tolist(), "peak_u": peak.tolist()}
    claims = [
        Claim("converges in ~20 s for every sign pattern", f"errors within {p['tol']} by about {p['t_claim']:g} s "
              "despite the unknown control direction", f"16 patterns: settling {np.nanmin(st):.2f}-{worst:.2f} s",
              np.isfinite(worst) and worst <= p["t_claim"]),
        Claim("survives signs flipping mid-flight", f"every sign flips at t = {p['t_flip']:g} s: the law reconfigures",
              f"16 patterns: within tol {np.nanmin(st_flip):.2f}-{worst_f:.2f} s after the flip (0: it never left); "
              f"worst |e| after the flip {np.round(e_post, 4).tolist()} vs tol {p['tol']}",
              np.isfinite(worst_f) and worst_f <= p["t_claim"]),
        Claim("condition (6.23) and sampling hold", "abs(G b M0) > abs(G f) + lambda along the run; abs(G b M0) Ts < eps",
              f"{chk.summary(list(CH))}; sampling ratio {np.round(ratio, 3).tolist()}",
              bool(np.all(ratio < 1.0) and np.all(chk.fraction > 0.95))),
    ]
    e = fres.error()[0]
    fig = stacked(fres.t, [(f"e {c}", [(e[:, j], "")]) for j, c in enumerate(CH)],
                  title=f"Fig. 6.2 (variant): errors, signs {pats[0].astype(int).tolist()} flipping at {p['t_flip']:g} s")
    ee = res.error()
    fig2 = stacked(res.t, [(f"e {c}", [(ee[k, :, j], "") for k in range(len(pats))]) for j, c in enumerate(CH)],
                   title="SR-SMC: all 16 sign patterns of Dg (no flip)")
    table = pd.DataFrame({"pattern": [" ".join(f"{int(v):+d}" for v in s) for s in pats], "settle": st,
                          "recover_after_flip": st_flip, "status": res.status, "status_flip": fres.status})
    return ScenarioOutput(metrics=m, claims=claims, figures={"fig6_2_variant_flip": fig, "all_patterns": fig2},
                          tables={"patterns": table}, results={"patterns": res, "flips": fres})


SCENARIO = Scenario("quadrotor-srsmc", 6, "SR-SMC on the quadrotor with unknown, flipping control directions",
                    "variant satisfying (6.23): all 16 sign patterns and mid-flight flips converge "
                    "(23-26 s; ~20 s claimed)", run)
