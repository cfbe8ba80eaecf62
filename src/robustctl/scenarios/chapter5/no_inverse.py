"""Chapter 5 study (c): the baseline without the robust inverse. u_d goes to the arrays through the
inverse linearised at u = 0 (v = theta1_hat / theta2_hat + u_d theta1_hat / theta2_hat^2, floored at
v_min): same plant, gains and metrics as ``aircraft-sja-rise``. Stand-in model."""
from __future__ import annotations

import numpy as np
import pandas as pd

from ...analysis.metrics import chattering
from ..base import Claim, Scenario, ScenarioOutput
from ..plotting import stacked
from .common import LABEL, law, run as simulate_case


def run(p: dict, seed: int) -> ScenarioOutput:
    ts = p["t_switch"]
    rows, runs = {}, {}
    for name, inv in (("robust inverse (5.4)-(5.5)", "robust"), ("linear gain (no inverse)", "linear")):
        res, _ = simulate_case(p, seed, controller=law(p, inverse=inv, v_min=p["v_min"]), record_every=p["record_every"])
        t, e, v = res.t, res.error()[0], res.u[0]
        pre = (t >= 10.0) & (t < ts)
        rows[name] = {"status": res.messages()[0], "max_abs_e_before": np.max(np.abs(e[pre]), 0).round(5).tolist(),
                      "max_abs_e_after": np.max(np.abs(e[t >= ts + 5.0]), 0).round(5).tolist(),
                      "rms_e_before": float(np.sqrt(np.mean(e[pre] ** 2))),
                      "v_min": float(np.nanmin(v)), "v_max": float(np.nanmax(v)),
                      "chattering_v_before": float(np.max(chattering(t[t < ts], v[t < ts], cutoff_hz=p["chatter_hz"],
                                                                     axis=0, t_start=5.0))),
                      "floor_or_cap_activations": int(res.z[0, -1, -1])}
        runs[name] = res
    r, b = rows["robust inverse (5.4)-(5.5)"], rows["linear gain (no inverse)"]
    ra, ba = np.array(r["max_abs_e_after"]), np.array(b["max_abs_e_after"])
    claims = [Claim("the robust inverse matters at large deflections", "without it the arrays' nonlinearity is left to "
                    "the feedback: small signals (before the switch) hardly differ, large ones (after) track worse",
                    f"RMS e over [10, {ts:g}) s: robust {r['rms_e_before']:.2e}, linear {b['rms_e_before']:.2e} rad/s; "
                    f"max |e| after {ts + 5:g} s: robust {ra.round(4).tolist()}, linear {ba.round(4).tolist()}; v range "
                    f"robust [{r['v_min']:.2f}, {r['v_max']:.1f}], linear [{b['v_min']:.2f}, {b['v_max']:.1f}]",
                    bool(ba[0] > ra[0] and ba[1] > ra[1]))]
    fig = stacked(runs[next(iter(runs))].t, [(f"e{j + 1}", [(res.error()[0, :, j], k) for k, res in runs.items()])
                                             for j in range(3)],
                  title=f"Robust SJA inverse vs a linear gain ({LABEL})")
    return ScenarioOutput(metrics=rows, claims=claims, figures={"no_inverse": fig},
                          tables={"summary": pd.DataFrame(rows).T.astype(str)})


SCENARIO = Scenario("aircraft-sja-no-inverse", 5, "SJA RISE: baseline without the robust inverse",
                    "u_d through a linearised inverse: same metrics (stand-in model)", run)
