#!/usr/bin/env python3
"""A few sliding-mode laws on the DC motor with Coulomb friction (issue 16, part 4, one plant).

    PYTHONPATH=src python benchmarks/plant_comparison.py [--n 200] [--seed 0]

Track theta_d = sin 2t from theta = 0.5 (Ts = 1 ms, 5 s). Every law is built from the nominal
motor (DCMotorFriction(): J 0.01, Kt 0.05, b 0.001, Tc 0.02; its linear part a_v = -b/J,
b = Kt/J); friction and the reference acceleration are unknown to it. Columns, nominal plant:
settling time of |e| <= 0.01 rad, chattering of u (RMS above 2 Hz, analysis.metrics.chattering,
over t >= 2 s), peak |u|, sup |e| over t >= 2 s; then over n true motors with J, Kt, b, Tc each
times U(0.7, 1.3) (seed): the fraction that settle within 3 s, and the worst sup |e| over t >= 2 s.
"""
from __future__ import annotations

import argparse

import numpy as np

import robustctl as rc
from robustctl.analysis.metrics import chattering, settling_time
from robustctl.controllers.composed_smc import ComposedSMC
from robustctl.controllers.discrete_smc import DiscreteSMC
from robustctl.controllers.observed import observed
from robustctl.controllers.twisting import Twisting
from robustctl.estimators.eso import ExtendedStateObserver
from robustctl.estimators.levant import LevantDifferentiator
from robustctl.plants.dc_motor import DCMotorFriction
from robustctl.references.ramp_sine import RampSine

REF = RampSine(offset=(0.0,), amplitude=(1.0,), omega=(2.0,))
X0 = [0.5, 0.0]


def laws(nominal: DCMotorFriction) -> dict:
    cm = nominal.channel_model()
    nom = dict(A_v=[[cm["a_v"]]], B_nominal=((cm["b"],),))
    sat = ComposedSMC(lam=10.0, k=15.0, reaching="saturation", phi=0.1, **nom)
    # with the ESO the law leaves out the nominal drift: the ESO's total disturbance already holds it
    sat_eso = ComposedSMC(lam=10.0, k=15.0, reaching="saturation", phi=0.1, B_nominal=((cm["b"],),))
    return {
        "linear + sign": ComposedSMC(lam=10.0, k=15.0, **nom),
        "linear + boundary layer": sat,
        "linear + super-twisting": ComposedSMC(lam=10.0, reaching="super-twisting", k=8.0, k2=60.0, **nom),
        "fast terminal + super-twisting": ComposedSMC(surface="fast-terminal", lam=5.0, beta=5.0, gamma=0.6,
                                                      reaching="super-twisting", k=8.0, k2=60.0, **nom),
        "twisting": Twisting(r1=40.0, r2=15.0, **nom),
        "discrete implicit": DiscreteSMC(lam=10.0, k=15.0, a_v=cm["a_v"], b=cm["b"]),
        "boundary layer + ESO": observed(ExtendedStateObserver(w0=60.0, b0=cm["b"]), sat_eso),
        "super-twisting on Levant (q only)": observed(LevantDifferentiator(order=2, L=200.0),
                                                      ComposedSMC(lam=10.0, reaching="super-twisting", k=8.0, k2=60.0,
                                                                  **nom)),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    nominal = DCMotorFriction()
    rng = np.random.default_rng(a.seed)
    trues = [nominal.perturbed(rng) for _ in range(a.n)]
    kw = dict(t_final=5.0, Ts=1e-3, reference=REF)
    print(f"DC motor with Coulomb friction, theta_d = sin 2t, Ts = 1 ms; Monte Carlo: {a.n} motors, +-30 % (seed {a.seed})")
    print(f"{'law':>34} {'settle [s]':>10} {'chatter':>8} {'peak|u|':>8} {'late|e|':>9} {'MC ok':>6} {'MC worst|e|':>11}")
    for name, law in laws(nominal).items():
        r = rc.simulate(nominal, law, X0, **kw)
        e = r.error()[0, :, 0]
        late = r.t >= 2.0
        st = float(settling_time(r.t, e, 0.01))
        ch = float(chattering(r.t, r.u[0, :, 0], t_start=2.0))
        mc = rc.simulate(trues, law, X0, **kw, record_every=10)
        emc = mc.error()[:, :, 0]
        st_mc = settling_time(mc.t, emc, 0.01, axis=1)
        ok = (mc.status == 0) & (st_mc <= 3.0)
        worst = float(np.nanmax(np.abs(emc[:, mc.t >= 2.0])))
        print(f"{name:>34} {st:10.3f} {ch:8.3f} {np.max(np.abs(r.u)):8.2f} {np.max(np.abs(e[late])):9.2e} "
              f"{ok.mean():6.1%} {worst:11.2e}")


if __name__ == "__main__":
    main()
