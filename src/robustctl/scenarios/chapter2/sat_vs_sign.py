"""2.6 sign vs sat: finite-time reaching with sgn; only a band that shrinks with eps with sat."""
from __future__ import annotations

import numpy as np

from ...analysis.metrics import chattering, reaching_time
from ...controllers.smc import SlidingMode
from ...disturbances import SumOfSines
from ...engine import simulate
from ...plants.double_integrator import DoubleIntegrator
from ..base import Claim, Scenario, ScenarioOutput
from ..plotting import stacked


def run(p: dict, seed: int) -> ScenarioOutput:
    plant = DoubleIntegrator()
    dist = SumOfSines(amplitude=((p["d1"],),), omega=((p["w"],),))
    kw = dict(t_final=p["t_final"], Ts=p["Ts"], disturbance=dist, seed=seed, record_every=10)
    sgn = simulate(plant, SlidingMode(k=p["k"], switching="sign"), p["x0"], **kw)
    sats = {e: simulate(plant, SlidingMode(k=p["k"], switching="sat", eps=e), p["x0"], **kw) for e in p["eps"]}
    sigma0 = abs(p["x0"][0] + p["x0"][1])
    bound = sigma0 / (p["k"] - p["d1"])
    s_sgn = sgn.x[0, :, 0] + sgn.x[0, :, 1]
    band_sgn = 2 * p["k"] * p["Ts"]                          # one sample of drift at most 2k Ts
    tr = float(reaching_time(sgn.t, s_sgn, band_sgn))
    after = sgn.t >= tr
    x1r = sgn.x[0, after, 0][0]
    pred = x1r * np.exp(-(sgn.t[after] - tr))
    decay_err = float(np.max(np.abs(sgn.x[0, after, 0] - pred)))
    late = sgn.t > p["t_final"] / 2
    bands = {e: float(np.max(np.abs(r.x[0, late, 0] + r.x[0, late, 1]))) for e, r in sats.items()}
    eps_sorted = sorted(bands)
    shrinks = all(bands[a] < bands[b] for a, b in zip(eps_sorted, eps_sorted[1:]))
    # inside the band u = -x2 - k sigma/eps, so sigma settles near eps d(t)/k: bounded by eps d1 / k
    within = all(bands[e] <= 1.05 * e * p["d1"] / p["k"] for e in bands)
    chat = {"sign": float(chattering(sgn.t, sgn.u[0, :, 0], t_start=tr + 1))}
    chat.update({f"sat eps={e}": float(chattering(r.t, r.u[0, :, 0], t_start=tr + 1)) for e, r in sats.items()})
    claims = [
        Claim("finite-time reaching (sgn)", f"t_reach <= |sigma(0)|/(k - d1) = {bound:.3g} s (2.82)-(2.85)",
              f"t_reach = {tr:.4f} s", tr <= bound),
        Claim("sliding decay (sgn)", "x1(t) = x1(t_r) exp(-(t - t_r)) after reaching",
              f"max deviation {decay_err:.2e}", decay_err < 1e-2 * max(abs(x1r), 1e-3)),
        Claim("sat band shrinks with eps", "sat reaches only a band around sigma = 0 (2.70)",
              "; ".join(f"eps={e}: max|sigma| = {b:.3g}" for e, b in bands.items()), shrinks and within and
              min(bands.values()) > 10 * band_sgn),
        Claim("sat does not chatter", "sat avoids the infinite-bandwidth switching of sgn",
              "; ".join(f"{k}: {v:.3g}" for k, v in chat.items()),
              chat["sign"] > 10 * max(v for k, v in chat.items() if k != "sign")),
    ]
    series = [("sigma", [(s_sgn, "sgn")] + [(r.x[0, :, 0] + r.x[0, :, 1], f"sat eps={e}") for e, r in sats.items()]),
              ("x1", [(sgn.x[0, :, 0], "sgn")] + [(r.x[0, :, 0], f"sat eps={e}") for e, r in sats.items()]),
              ("u", [(sgn.u[0, :, 0], "sgn")] + [(r.u[0, :, 0], f"sat eps={e}") for e, r in sats.items()])]
    fig = stacked(sgn.t, series, title="2.6 sign vs saturation with |d| <= d1 (2.66)-(2.70)")
    import pandas as pd
    tables = pd.concat([sgn.to_dataframe().assign(case="sign")] +
                       [r.to_dataframe().assign(case=f"sat eps={e}") for e, r in sats.items()])
    return ScenarioOutput(metrics={"t_reach": tr, "t_reach_bound": bound, "sat_band": {str(k): v for k, v in bands.items()},
                                   "chattering": chat, "decay_error": decay_err},
                          claims=claims, figures={"sign_vs_sat": fig}, tables={"trajectories": tables},
                          results={"sign": sgn, **{f"sat_{e}": r for e, r in sats.items()}})


SCENARIO = Scenario("sat-vs-sign", 2, "Sign versus saturation under a bounded disturbance (2.66)-(2.85)",
                    "sgn reaches sigma = 0 within |sigma(0)|/(k - d1); sat only a band shrinking with eps", run)
