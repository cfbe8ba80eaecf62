#!/usr/bin/env python3
"""Anti-windup for RISE under the 38 N rotor limit of Chapter 4 (issue 16, part 7).

    PYTHONPATH=src python benchmarks/antiwindup.py [--n 400] [--seed 0]

The saturation study of the Chapter 4 sensitivity scenario: n plants with b_i ~ U(0.5, 1] (seed),
the Section 4.5 gains, the 20 degree ramp-sine reference, Gaussian disturbance std [1, .5, .5, .5]
held per period, Ts = 1 ms, 30 s, each rotor limited to [0, 38] N through the rotor mixer. Success:
every tracked error within tol = [0.1, 0.02, 0.02, 0.02] from some time <= 27 s on. Prints, per
anti-windup variant of RiseQuadrotorAW: success rate, max and median over samples of max |I|,
median settling time, mean fraction of records with a saturated rotor, and the wall time.
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

from robustctl.actuators import RotorMixer
from robustctl.analysis.montecarlo import run_chunked, settled_by, tracking_summary
from robustctl.controllers.rise_quadrotor_aw import RiseQuadrotorAW
from robustctl.disturbances import GaussianNoise
from robustctl.plants.quadrotor import Quadrotor
from robustctl.references.ramp_sine import quadrotor_trajectory


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=400)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    b = 1.0 - 0.5 * np.random.default_rng(a.seed).random((a.n, 4))
    plants = [Quadrotor(b=tuple(r)) for r in b]
    mixer = RotorMixer(f_max=38.0)
    track = tracking_summary([0.1, 0.02, 0.02, 0.02])

    def reduce(res):
        out = track(res)
        out["I_max"] = np.nanmax(np.abs(res.z[:, :, :4]), axis=(1, 2))
        out["sat"] = mixer.saturated(res.u).mean(1)
        return out

    print(f"RISE, {a.n} plants b_i ~ U(0.5, 1] (seed {a.seed}), 38 N rotors, 30 s at 1 kHz")
    print(f"{'anti-windup':>17} {'success':>8} {'max|I| max':>11} {'max|I| median':>14} {'settle median':>14} "
          f"{'saturated':>10} {'wall s':>7}")
    for mode in ("none", "back-calculation", "conditional"):
        t0 = time.perf_counter()
        s = run_chunked(plants, RiseQuadrotorAW(antiwindup=mode), [0.0, 0.1, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0],
                        seed=a.seed, reduce=reduce, chunk=400, t_final=30.0, Ts=1e-3,
                        reference=quadrotor_trajectory(math.radians(20.0)),
                        noise=GaussianNoise(std=(1.0, 0.5, 0.5, 0.5), every=1), actuator=mixer, record_every=20)
        ok = settled_by(s, 27.0)
        print(f"{mode:>17} {ok.mean():8.1%} {np.nanmax(s['I_max']):11.3g} {np.nanmedian(s['I_max']):14.3g} "
              f"{np.nanmedian(s['settle'][ok]):14.3g} {np.nanmean(s['sat']):10.1%} {time.perf_counter() - t0:7.1f}")


if __name__ == "__main__":
    main()
