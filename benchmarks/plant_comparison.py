#!/usr/bin/env python3
"""A few sliding-mode laws on the benchmark plants (issue 16, part 4): DC motor with friction, two-link arm.

    PYTHONPATH=src python benchmarks/plant_comparison.py [--n 200] [--seed 0]

DC motor: track theta_d = sin 2t from theta = 0.5. Every law is built from the nominal motor
(DCMotorFriction(): J 0.01, Kt 0.05, b 0.001, Tc 0.02; its linear part a_v = -b/J, b = Kt/J);
friction and the reference acceleration are unknown to it. Two-link arm: track
q_d = (0.5 sin t, 0.5 cos t) from q = (0, 0); the laws know only B = M(q2 = 0)^-1 of the nominal
arm (gravity, Coriolis and the configuration dependence of M are unknown). Ts = 1 ms, 5 s.
Columns, nominal plant: settling time of max_j |e_j| <= 0.01 rad, chattering of u (RMS above
2 Hz, analysis.metrics.chattering, over t >= 2 s, largest channel), peak |u|, sup |e| over t >= 2 s;
then over n true plants with every parameter times U(0.7, 1.3) (seed): the fraction that settle
within 3 s, and the worst sup |e| over t >= 2 s.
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
from robustctl.plants.two_link_arm import TwoLinkArm
from robustctl.references.ramp_sine import RampSine


def motor_laws(nominal: DCMotorFriction) -> dict:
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


def arm_laws(nominal: TwoLinkArm) -> dict:
    nom = nominal.channel_model()
    return {
        "linear + sign": ComposedSMC(n=2, lam=5.0, k=30.0, **nom),
        "linear + boundary layer": ComposedSMC(n=2, lam=5.0, k=30.0, reaching="saturation", phi=0.2, **nom),
        "linear + super-twisting": ComposedSMC(n=2, lam=5.0, reaching="super-twisting", k=20.0, k2=200.0, **nom),
        "integral + boundary layer": ComposedSMC(n=2, surface="integral", lam=10.0, ki=25.0, k=30.0,
                                                 reaching="saturation", phi=0.2, **nom),
    }


def study(title, nominal, laws, reference, x0, n, seed):
    rng = np.random.default_rng(seed)
    trues = [nominal.perturbed(rng) for _ in range(n)]
    kw = dict(t_final=5.0, Ts=1e-3, reference=reference)
    print(f"\n{title}; Monte Carlo: {n} plants, +-30 % (seed {seed})")
    print(f"{'law':>34} {'settle [s]':>10} {'chatter':>8} {'peak|u|':>8} {'late|e|':>9} {'MC ok':>6} {'MC worst|e|':>11}")
    for name, law in laws.items():
        r = rc.simulate(nominal, law, x0, **kw)
        nq = nominal.nu                                  # position channels: the reference also holds qd_d
        e = np.max(np.abs(r.error()[0, :, :nq]), axis=1)
        late = r.t >= 2.0
        st = float(settling_time(r.t, e, 0.01))
        ch = float(np.max(chattering(r.t, r.u[0], t_start=2.0, axis=0)))
        mc = rc.simulate(trues, law, x0, **kw, record_every=10)
        emc = np.max(np.abs(mc.error()[:, :, :nq]), axis=2)
        st_mc = settling_time(mc.t, emc, 0.01, axis=1)
        ok = (mc.status == 0) & (st_mc <= 3.0)
        worst = float(np.nanmax(emc[:, mc.t >= 2.0]))
        print(f"{name:>34} {st:10.3f} {ch:8.3f} {np.max(np.abs(r.u)):8.2f} {np.max(e[late]):9.2e} "
              f"{ok.mean():6.1%} {worst:11.2e}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", choices=("motor", "arm"), default=None)
    a = ap.parse_args()
    motor = DCMotorFriction()
    if a.only != "arm":
        study("DC motor with Coulomb friction, theta_d = sin 2t", motor, motor_laws(motor),
              RampSine(offset=(0.0,), amplitude=(1.0,), omega=(2.0,)), [0.5, 0.0], a.n, a.seed)
    arm = TwoLinkArm()
    if a.only != "motor":
        study("two-link arm, q_d = (0.5 sin t, 0.5 cos t)", arm, arm_laws(arm),
              RampSine(offset=(0.0, 0.0), amplitude=(0.5, 0.5), omega=(1.0, 1.0), phase=(0.0, np.pi / 2)),
              [0.0, 0.0, 0.0, 0.0], a.n, a.seed)


if __name__ == "__main__":
    main()
