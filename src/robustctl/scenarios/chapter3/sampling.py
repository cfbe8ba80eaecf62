"""Chapter 3 study: the controller period from 1 kHz down to 50 Hz (plant integrated at <= 1 ms).
How the outcome and the chattering of u change, and where it stops converging."""
from __future__ import annotations

import numpy as np
import pandas as pd

from ...engine import simulate
from ...plants.cartpole import CartPole, CartPoleParams
from ..base import Claim, Scenario, ScenarioOutput
from ..plotting import plt, stacked
from .common import law, run_summary, x0


def run(p: dict, seed: int) -> ScenarioOutput:
    plant, ctrl = CartPole(CartPoleParams(**p["true"])), law(p)
    rows, runs = [], {}
    for Ts in p["periods"]:
        sub = max(1, int(round(Ts / p["max_step"])))
        res = simulate(plant, ctrl, x0(p), t_final=p["t_final"], Ts=Ts, substeps=sub, seed=seed)
        runs[Ts] = res
        late = res.t >= p["t_final"] - 10.0
        rows.append({"Ts": Ts, "rate_hz": 1.0 / Ts, **run_summary(res, p),
                     "max_abs_theta_late": float(np.max(np.abs(res.x[0, late, 2]))),
                     "s_band_late": float(np.max(np.abs(ctrl.s(res.x[0, late]))))})
    table = pd.DataFrame(rows)
    conv = table[table.outcome == "converged"]
    first_bad = table[table.outcome != "converged"].Ts.min()
    m = {"table": table.to_dict(orient="records"),
         "slowest_converging_Ts": float(conv.Ts.max()) if len(conv) else None,
         "first_non_converging_Ts": None if np.isnan(first_bad) else float(first_bad)}
    band = table.s_band_late.to_numpy()
    claims = [
        Claim("1 kHz reproduces the result", "at the dissertation's rate the loop converges",
              f"1 kHz: {rows[0]['outcome']}, settles at {rows[0]['settle']:.1f} s", rows[0]["outcome"] == "converged"),
        Claim("the sampled sliding band grows with the period", "a sgn(s) held for Ts leaves |s| ~ M1 Ts; the "
              "chattering amplitude of u is M1 / |gamma| at any rate",
              "max |s| over the last 10 s: " + ", ".join(f"{r['rate_hz']:g} Hz {r['s_band_late']:.2g}" for r in rows)
              + "; u RMS above %g Hz: " % p["chatter_hz"] + ", ".join(f"{r['chattering_u']:.3g}" for r in rows)
              + f" N; slowest converging period {m['slowest_converging_Ts']} s, first not converging "
              f"{m['first_non_converging_Ts']} s", bool(np.all(np.diff(band[:3]) > 0))),
    ]
    fig = stacked(runs[p["periods"][0]].t,
                  [("theta [rad]", [((r.t, r.x[0, :, 2]), f"{1 / Ts:g} Hz") for Ts, r in runs.items()]),
                   ("z [m]", [((r.t, r.x[0, :, 0]), f"{1 / Ts:g} Hz") for Ts, r in runs.items()]),
                   ("u [N]", [((r.t, r.u[0, :, 0]), f"{1 / Ts:g} Hz") for Ts, r in runs.items()])],
                  title="Sequential SMC at controller rates from 1 kHz to 50 Hz")
    fig2, ax = plt.subplots(figsize=(5.5, 3.8))
    ax.loglog(table.rate_hz, table.chattering_u, "o-")
    ax.set_xlabel("controller rate [Hz]")
    ax.set_ylabel(f"u RMS above {p['chatter_hz']:g} Hz [N]")
    ax.grid(True, which="both", alpha=0.3)
    fig2.tight_layout()
    return ScenarioOutput(metrics=m, claims=claims, figures={"sampling_runs": fig, "sampling_chattering": fig2},
                          tables={"sampling": table})


SCENARIO = Scenario("cartpole-sampling", 3, "Cart-pole sequential SMC: controller period 1 kHz to 50 Hz",
                    "outcome and chattering versus the sampling period", run)
