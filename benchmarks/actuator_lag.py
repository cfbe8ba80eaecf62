#!/usr/bin/env python3
"""SR-SMC on the quadrotor behind first-order rotor lags: the sampling check against the simulation
(issue 16, part 5).

    PYTHONPATH=src python benchmarks/actuator_lag.py [--taus 0.2,0.5,1,2,5,10,15,20] [--eps 0.01,0.03,0.1,0.3]

Part 1, the sliding accuracy behind a lag: sup |sigma| over t >= 6 s of a 10 s run against tau =
1, 2, 4, 8 ms on a double integrator (x0 = [1, 0], d = 0.5 sin 2t, sigma = ed + 2 e) for
super-twisting (k1 = 3, k2 = 4) and the sign law (k = 2), at Ts = 1e-4 and 2.5e-5, with the fitted
order in tau. Part 2, the table below.

The Chapter 6 quadrotor SR-SMC (params/quadrotor-srsmc.toml: sigma = 0.5 e + edot, lambda = 0.1,
M0 = (M0_z, 5, 5, 1), Ts = 0.1 ms, the 20 degree reference, the bounded disturbance, sign pattern
+ + + +) with every rotor input behind v' = (u - v) / tau (v(0) = 0), eps the same on all channels.
M0_z is 150 here, not the scenario's 100: at 100 the altitude margin of (6.23) dips to about zero
at the attitude peaks (the loop slips off its manifold there even without a lag), and that failure
is not the one this table is about. Prediction: every channel's ratio of sampling_check (drift =
max abs(G f) of the lag-free run + lambda + the disturbance bound) below 1: "slides"; a channel whose
ratio and recapture_check both exceed 1: "skips"; else "may skip", which the chattering analysis decides
(srsmc_lag.chattering_ratio: the steady relay cycle behind the lag within eps of its manifold: "slides").
Outcome: all four
errors within tol = (0.05, 0.02, 0.02, 0.02) from some time <= 28 s of the 30 s run on.
"""
from __future__ import annotations

import argparse
import time

import pandas as pd

from robustctl.analysis.accuracy_order import lag_order
from robustctl.analysis.srsmc_lag import lag_table
from robustctl.controllers.composed_smc import ComposedSMC
from robustctl.disturbances.sines import SumOfSines
from robustctl.plants.double_integrator import DoubleIntegrator
from robustctl.plants.quadrotor import Quadrotor
from robustctl.studies import registry
from robustctl.ton.chapter6.common import disturbance, law, reference


def setup(M0_z: float = 150.0):
    """(plant, law, params) of the table: the scenario's, with M0_z."""
    p = registry.get("quadrotor-srsmc").resolve({})
    p["M0"] = [M0_z] + list(p["M0"][1:])
    return Quadrotor(b=tuple(p["b_mag"])), law(p), p


def table(cases, *, M0_z=150.0, t_final=30.0, settle_by=28.0):
    """The table for ``cases`` [(tau [s], eps)]."""
    plant, ctrl, p = setup(M0_z)
    return lag_table(plant, ctrl, p["x0"], cases=cases, Ts=p["Ts"], t_final=t_final,
                     reference=reference(p), disturbance=disturbance(p), dist_bound=p["dist_amp"],
                     tol=p["tol"], settle_by=settle_by)


LAWS = {"super-twisting": ComposedSMC(lam=2.0, reaching="super-twisting", k=3.0, k2=4.0),
        "sign": ComposedSMC(lam=2.0, reaching="constant", k=2.0)}


def accuracy(name, Ts, taus=(1e-3, 2e-3, 4e-3, 8e-3), t_final=10.0, t_window=6.0):
    """sup |sigma| of law ``name`` behind the lags ``taus`` and its fitted order in tau."""
    law = LAWS[name]
    return lag_order(DoubleIntegrator(), law, [1.0, 0.0], lambda x, i: law.sigma(x[:, 0], x[:, 1]), taus, Ts=Ts,
                     t_final=t_final, t_window=t_window, disturbance=SumOfSines(amplitude=[[0.5]], omega=[[2.0]]))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--taus", default="0.2,0.5,1,2,5,10,15,20", help="lags [ms]")
    ap.add_argument("--eps", default="0.01,0.03,0.1,0.3", help="manifold spacings")
    ap.add_argument("--M0z", type=float, default=150.0)
    a = ap.parse_args()
    for Ts in (1e-4, 2.5e-5):
        for name in LAWS:
            print(f"{name}, Ts = {Ts:g} s\n" + accuracy(name, Ts).table() + "\n")
    taus = [1e-3 * float(v) for v in a.taus.split(",")]
    epss = [float(v) for v in a.eps.split(",")]
    t0 = time.perf_counter()
    df = table([(tau, eps) for tau in taus for eps in epss], M0_z=a.M0z)
    wall = time.perf_counter() - t0
    with pd.option_context("display.width", 200, "display.max_rows", 500):
        print(df.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    short = {"slides": "S", "skips": "X", "may skip": "?"}
    cell = df.predicted.map(short) + "/" + df.outcome.map({"settles": "S", "fails": "X"})
    grid = df.assign(cell=cell).pivot(index="tau_ms", columns="eps", values="cell")
    print("\nprediction/outcome by tau [ms] x eps (S slides/settles, X skips/fails, ? may skip):\n" + grid.to_string())
    cell = df.predicted.map(short) + ">" + df.decided.map(short) + "/" + df.outcome.map({"settles": "S", "fails": "X"})
    grid = df.assign(cell=cell).pivot(index="tau_ms", columns="eps", values="cell")
    print("\nwith the chattering analysis (prediction>decision/outcome):\n" + grid.to_string())
    dec = df[(df.predicted == "may skip") & (df.decided != "may skip")]
    print(f"may skip decided by the chattering analysis: {len(dec)} / {int((df.predicted == 'may skip').sum())}, "
          f"right {int(dec.decided_agree.sum())} / {len(dec)}; all decided rows agree "
          f"{int(df.decided_agree.dropna().astype(bool).sum())} / {int(df.decided_agree.notna().sum())}")
    decided = df[df.predicted != "may skip"]
    undecided = df[df.predicted == "may skip"]
    print(f"\ndecided {len(decided)} / {len(df)}: agree {int(decided.agree.sum())} / {len(decided)} "
          f"(slides {int((decided.predicted == 'slides').sum())}, skips {int((decided.predicted == 'skips').sum())}); "
          f"may skip {len(undecided)}: settled {int((undecided.outcome == 'settles').sum())}, "
          f"failed {int((undecided.outcome == 'fails').sum())}; wall {wall:.1f} s")


if __name__ == "__main__":
    main()
