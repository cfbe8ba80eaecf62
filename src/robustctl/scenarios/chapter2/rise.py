"""2.8 RISE: asymptotic tracking with a continuous control, beside a sign-SMC baseline."""
from __future__ import annotations

import numpy as np

from ...analysis.metrics import chattering, max_increment, settling_time
from ...analysis.rise_gain import check_gain
from ...controllers.rise import Rise
from ...controllers.smc import SlidingMode
from ...disturbances import SumOfSines
from ...engine import simulate
from ...plants.double_integrator import DoubleIntegrator
from ...references.ramp_sine import RampSine
from ..base import Claim, Scenario, ScenarioOutput
from ..plotting import stacked


def run(p: dict, seed: int) -> ScenarioOutput:
    ref = RampSine(offset=(0.0,), amplitude=(p["xd_amp"],), omega=(p["xd_w"],))
    dist = SumOfSines(amplitude=((p["d_amp"],),), omega=((p["d_w"],),))
    ctrl = Rise(k1=(p["k1"],), beta=(p["beta"],), a1=(p["a1"],), a2=(p["a2"],))
    plant = DoubleIntegrator()
    runs = {}
    for Ts in (p["Ts"], p["Ts"] / 2):
        kw = dict(t_final=p["t_final"], Ts=Ts, reference=ref, disturbance=dist, seed=seed)
        runs[("rise", Ts)] = simulate(plant, ctrl, p["x0"], **kw)
        runs[("smc", Ts)] = simulate(plant, SlidingMode(k=p["smc_k"]), p["x0"], **kw)
    res = runs[("rise", p["Ts"])]
    e1 = res.error()[0, :, 0]
    ts = float(settling_time(res.t, e1, p["tol"]))
    # N_d = d - x_d'' (2.94): bounds in closed form from the disturbance and reference
    d_b, dd_b = dist.bounds()
    zN = d_b[0] + p["xd_amp"] * p["xd_w"] ** 2
    zD = dd_b[0] + p["xd_amp"] * p["xd_w"] ** 3
    gc = check_gain(p["beta"], p["a2"], zN, zD)
    jumps = {f"{name} Ts={Ts:g}": float(max_increment(r.u[0, 1:, 0])) for (name, Ts), r in runs.items()}
    ratio_rise = jumps[f"rise Ts={p['Ts']:g}"] / jumps[f"rise Ts={p['Ts'] / 2:g}"]
    ratio_smc = jumps[f"smc Ts={p['Ts']:g}"] / jumps[f"smc Ts={p['Ts'] / 2:g}"]
    chat = {f"{name} Ts={Ts:g}": float(chattering(r.t, r.u[0, :, 0], t_start=5.0)) for (name, Ts), r in runs.items()}
    late = res.t > p["t_final"] / 2
    claims = [
        Claim("gain condition (2.101)", "beta > zeta_Nd + zeta_Nddot / a2", gc.summary(), bool(gc.satisfied.all())),
        Claim("asymptotic tracking", f"|e1| -> 0 (2.100); |e1| <= {p['tol']} after settling",
              f"settles at t = {ts:.3g} s; max |e1| over the second half {np.max(np.abs(e1[late])):.2e}",
              np.isfinite(ts) and ts < 10.0 and np.max(np.abs(e1[late])) < p["tol"] / 10),
        Claim("continuous control", "u is continuous: sample-to-sample jumps shrink with Ts; sgn-SMC's do not",
              f"halving Ts divides RISE's max |du| by {ratio_rise:.2f}, SMC's by {ratio_smc:.2f}; "
              + "; ".join(f"{k}: {v:.3g}" for k, v in jumps.items()),
              ratio_rise > 1.6 and ratio_smc < 1.3),
        Claim("less chattering than SMC", "RISE has no high-frequency switching",
              "; ".join(f"{k}: {v:.3g}" for k, v in chat.items()),
              chat[f"rise Ts={p['Ts']:g}"] < 0.1 * chat[f"smc Ts={p['Ts']:g}"]),
    ]
    smc = runs[("smc", p["Ts"])]
    fig = stacked(res.t, [("x1, x_d", [(res.x[0, :, 0], "x1 (RISE)"), (res.r[0, :, 0], "x_d", "--")]),
                          ("e1", [(e1, "RISE"), (smc.error()[0, :, 0], "sign SMC")]),
                          ("u", [(smc.u[0, :, 0], "sign SMC"), (res.u[0, :, 0], "RISE")])],
                  title="2.8 RISE tracking (2.98) with d(t) vs sign SMC")
    import pandas as pd
    return ScenarioOutput(metrics={"settling_time": ts, "beta_required": float(gc.required[0]), "max_du": jumps,
                                   "chattering": chat},
                          claims=claims, figures={"rise": fig},
                          tables={"trajectories": pd.concat([r.to_dataframe().assign(case=f"{n} Ts={T:g}")
                                                             for (n, T), r in runs.items()])},
                          results={f"{n}_{T:g}": r for (n, T), r in runs.items()})


SCENARIO = Scenario("rise", 2, "RISE / integral sliding mode tracking (2.88)-(2.101)",
                    "asymptotic tracking under d(t) with a continuous control; gain condition checked", run)
