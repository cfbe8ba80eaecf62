#!/usr/bin/env python3
"""Sliding accuracy orders and the implicit-vs-explicit chattering comparison (issue 16, part 2).

    PYTHONPATH=src python benchmarks/smc_accuracy.py

Prints (1) sup |sigma| over t in [2, 4] s (twisting: sup |e| over [8, 10] s) against the sample
period Ts for the first-order sign law, super-twisting and twisting on a double integrator with
the matched disturbance d = 0.5 sin 2t, with the fitted order; (2) the discrete-time laws
(explicit Euler sign, Gao-Wang-Homaifa, implicit Acary-Brogliato) at Ts = 10 ms with and without
that disturbance: steps to reach, late sup |sigma|, and the chattering of the command (mean
|u_k+1 - u_k| and the fraction of samples where the increment changes sign).
"""
from __future__ import annotations

import numpy as np

import robustctl as rc
from robustctl.analysis.accuracy_order import accuracy_order
from robustctl.analysis.sta_gain import check_super_twisting
from robustctl.controllers.composed_smc import ComposedSMC
from robustctl.controllers.discrete_smc import DiscreteSMC
from robustctl.controllers.twisting import Twisting
from robustctl.disturbances.sines import SumOfSines
from robustctl.plants.double_integrator import DoubleIntegrator

TS = [1e-4, 2e-4, 2.5e-4, 5e-4, 1e-3]
DIST = SumOfSines(amplitude=[[0.5]], omega=[[2.0]])


def orders():
    plant = DoubleIntegrator()
    print("== sliding accuracy vs Ts (double integrator, d = 0.5 sin 2t) ==")
    for name, law, win, tf in [("sign (first order), lam 2, k 3", ComposedSMC(lam=2.0, k=3.0), 2.0, 4.0),
                               ("super-twisting, k1 3, k2 4", ComposedSMC(lam=2.0, reaching="super-twisting",
                                                                         k=3.0, k2=4.0), 2.0, 4.0),
                               ("twisting on e, r1 3, r2 1", Twisting(r1=3.0, r2=1.0), 8.0, 10.0)]:
        sig = (lambda r: r.x[0, :, 0]) if isinstance(law, Twisting) else \
            (lambda r, law=law: law.sigma(r.x[0, :, 0], r.x[0, :, 1]))
        a = accuracy_order(plant, law, [1.0, 0.0], sig, TS, t_final=tf, t_window=win, disturbance=DIST)
        print(f"-- {name}")
        print(a.table())
    c = check_super_twisting(3.0, 4.0, 1.0)
    print(c.summary(), f"; convergence bound from sigma0 = 2: {c.convergence_time(2.0, 0.0):.3g} s")


def chattering():
    Ts, lam, k = 1e-2, 2.0, 1.0
    print(f"\n== discrete-time laws at Ts = {Ts:g} s, lam = {lam:g}, k = {k:g} (Gao: q = 5) ==")
    print(f"{'law':>10} {'disturbance':>12} {'steps to |s|<=kTs':>18} {'late sup|s|':>12} "
          f"{'mean |du|':>10} {'du sign flips':>14}")
    for dist in (None, DIST):
        for kind in ("explicit", "gao", "implicit"):
            law = DiscreteSMC(reaching=kind, lam=lam, k=k, kq=5.0)
            r = rc.simulate(DoubleIntegrator(), law, [1.0, 0.0], t_final=6.0, Ts=Ts, disturbance=dist)
            s = law.sigma(r.x[0, :, 0], r.x[0, :, 1])
            u = r.u[0, :-1, 0]
            reach = int(np.flatnonzero(np.abs(s) <= k * Ts + 1e-12)[0])
            late = r.t[:-1] >= 3.0
            du = np.diff(u[late])
            flips = np.mean(np.sign(du[1:]) != np.sign(du[:-1]))
            print(f"{kind:>10} {'none' if dist is None else '0.5 sin 2t':>12} {reach:>18d} "
                  f"{np.max(np.abs(s[1:][late])):12.3g} {np.mean(np.abs(du)):10.3g} {flips:14.2f}")


if __name__ == "__main__":
    orders()
    chattering()
