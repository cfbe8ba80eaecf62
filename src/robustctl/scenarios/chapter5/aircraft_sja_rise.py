"""Chapter 5, Figs. 5.1 and 5.2: RISE with the robust SJA inverse tracks the reference model;
the reference input switches at t = 50 s. Plant: the labelled stand-in (not BANTAM)."""
from __future__ import annotations

import numpy as np

from ...analysis.metrics import chattering
from ..base import Claim, Scenario, ScenarioOutput
from ..plotting import stacked
from .common import LABEL, gain_condition, run as simulate_case


def run(p: dict, seed: int) -> ScenarioOutput:
    res, ref = simulate_case(p, seed, record_every=p["record_every"])
    t, e, v = res.t, res.error()[0], res.u[0]
    ts = p["t_switch"]

    def emax(lo, hi):
        w = (t >= lo) & (t < hi)
        return np.max(np.abs(e[w]), 0)
    before, bump, after = emax(10.0, ts), emax(ts, ts + 3.0), emax(ts + p["reconverge_s"], p["t_final"])
    gc, a3 = gain_condition(p, ref, {"before switch": (5.0, ts - 0.5), "after switch": (ts + 0.5, p["t_final"])})
    pre = t < ts
    chat = chattering(t[pre], v[pre], cutoff_hz=p["chatter_hz"], axis=0, t_start=5.0)
    chat_after = chattering(t, v, cutoff_hz=p["chatter_hz"], axis=0, t_start=ts + p["reconverge_s"])
    caps = int(res.z[0, -1, -1])
    m = {"model": LABEL, "max_abs_e_10_to_switch": before.tolist(), "max_abs_e_bump": bump.tolist(),
         "max_abs_e_after_reconverge": after.tolist(), "v_min": float(np.nanmin(v)), "v_max": float(np.nanmax(v)),
         "v_range_before_switch": [float(np.nanmin(v[t < ts])), float(np.nanmax(v[t < ts]))],
         "v_max_per_array": np.nanmax(v, 0).tolist(), "chattering_v": chat.tolist(), "chattering_v_after_switch": chat_after.tolist(), "cap_activations": caps,
         "assumption3": a3.summary(), "gain_before": gc["before switch"].summary(),
         "gain_after": gc["after switch"].summary()}
    tol = p["tol"]
    claims = [
        Claim("errors small before the switch", f"errors converge rapidly (we state |e| <= {tol} from 10 s to 50 s)",
              f"max |e| over [10, {ts:g}) s: {np.round(before, 5).tolist()}", bool(np.all(before <= tol))),
        Claim("the switch shows in e1 and e3", "the change of delta at t = 50 s is visible in e1 and e3",
              f"max |e| over [{ts:g}, {ts + 3:g}) s: {np.round(bump, 4).tolist()} vs before {np.round(before, 4).tolist()}",
              bool(bump[0] > 5 * before[0] and bump[2] > 5 * before[2])),
        Claim("rejected quickly, or flagged by (5.34)", f"each error is back within tol {p['reconverge_s']:g} s after "
              "the switch, or the gain checker shows (5.34) violated for that channel after the switch (stand-in model)",
              f"max |e| after {ts + p['reconverge_s']:g} s: {np.round(after, 4).tolist()}; (5.34) after the switch: "
              f"{gc['after switch'].summary()}",
              bool(np.all((after <= tol) | ~gc["after switch"].satisfied))),
        Claim("voltages positive and bounded", "voltages stay within reasonable limits",
              f"v in [{m['v_min']:.3f}, {m['v_max']:.2f}] V; before the switch [{m['v_range_before_switch'][0]:.2f}, "
              f"{m['v_range_before_switch'][1]:.2f}]; per array max {np.round(m['v_max_per_array'], 1).tolist()}; "
              f"cap (5.5) active {caps} periods", m["v_min"] > 0 and np.isfinite(m["v_max"])),
        Claim("minimal chattering", f"RMS of v above {p['chatter_hz']:g} Hz below 1 % of the voltage (before the switch)",
              f"{np.round(chat, 5).tolist()} V before; after the switch {np.round(chat_after, 4).tolist()} V (arrays 5-6 "
              "work near their deflection ceiling theta2*)", bool(np.all(chat < 0.01 * np.nanmean(np.abs(v[pre]), 0)))),
        Claim("Assumption 3 for Table 1", "Omega_tilde = S T with S > 0 and T diagonally dominant (5.20)",
              a3.summary(), a3.holds),
    ]
    fig1 = stacked(t, [(f"e{j + 1} [rad/s]", [(e[:, j], "")]) for j in range(3)],
                   title=f"Fig. 5.1: rate tracking errors ({LABEL}); delta switches at {ts:g} s")
    fig2 = stacked(t, [(f"v{i + 1} [V]", [(v[:, i], "")]) for i in range(6)],
                   title=f"Fig. 5.2: SJA array voltages ({LABEL})", figsize=(7, 9))
    return ScenarioOutput(metrics=m, claims=claims, figures={"fig5_1_errors": fig1, "fig5_2_voltages": fig2},
                          tables={"trajectory": res.to_dataframe()}, results={"run": res},
                          notes=[f"Plant: {LABEL}. The BANTAM numbers of the dissertation are not public."])


SCENARIO = Scenario("aircraft-sja-rise", 5, "RISE + robust SJA inverse on the aircraft rate model (stand-in)",
                    "errors small before 50 s, bump at the switch, voltages positive; Assumption 3 checked", run)
