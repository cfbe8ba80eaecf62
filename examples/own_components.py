"""Your own plant and law in robustctl: a DC motor with Coulomb friction and a super-twisting law.

    python examples/own_components.py            # from the package examples/mymotor (disk-cached kernel)
    python examples/own_components.py --main     # the same two classes defined here, in __main__
    python - < examples/own_components.py        # fed on stdin, as a notebook cell would be

Each prints the metrics of a batch of 1,000 motors with uncertain inertia and friction and a
seeded torque disturbance, tracking a 1 rad sine.
"""
import math
import os
import sys
from dataclasses import dataclass

import numpy as np

import robustctl as rc
from robustctl.analysis import metrics
from robustctl.references.ramp_sine import RampSine

if "--main" in sys.argv or not os.path.exists(sys.argv[0] or ""):     # --main, or stdin / a notebook
    @dataclass(frozen=True)
    class DCMotor(rc.Plant):
        J: float = 0.01        # inertia [kg m^2]
        Kt: float = 0.05       # torque constant [N m / A]
        b: float = 0.001       # viscous friction [N m s]
        Tc: float = 0.02       # Coulomb friction torque [N m]
        state_names = ("theta", "omega")
        input_names = ("i",)

        @staticmethod
        def deriv(t, x, u, d, p, dx):
            dx[0] = x[1] + d[0]
            dx[1] = (p.Kt * u[0] - p.b * x[1] - p.Tc * np.sign(x[1])) / p.J + d[1]

    @dataclass(frozen=True)
    class SuperTwisting(rc.Controller):
        lam: float = 20.0
        k1: float = 30.0
        k2: float = 300.0
        b0: float = 5.0
        state_names = ("v",)
        nu, ny, nr = 1, 2, 2

        @staticmethod
        def step(t, Ts, y, r, c, z, u, znew):
            s = (y[1] - r[1]) + c.lam * (y[0] - r[0])
            u[0] = (-c.k1 * math.sqrt(abs(s)) * np.sign(s) + z[0]) / c.b0
            znew[0] = z[0] - Ts * c.k2 * np.sign(s)
    where = "__main__"
else:
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from mymotor import DCMotor, SuperTwisting
    where = "module mymotor"

rng = np.random.default_rng(7)
J, Tc = rng.uniform(0.007, 0.013, 1000), rng.uniform(0.0, 0.04, 1000)      # +-30 % inertia, 0-2x friction
res = rc.simulate([DCMotor(J=j, Tc=c) for j, c in zip(J, Tc)], SuperTwisting(), [0.0, 0.0],
                  t_final=5.0, Ts=1e-3, reference=RampSine(offset=(0.0,), amplitude=(1.0,), omega=(2.0,)),
                  noise=rc.GaussianNoise(std=(0.0, 20.0)), seed=3, record_every=10)
e = res.x[:, :, 0] - res.r[:, :, 0]
settle = metrics.settling_time(res.t, e, 0.01, axis=1)
print(f"{where}: {res.n_samples} motors, status ok {int(res.ok.sum())}, "
      f"settling (|e| <= 0.01 rad) median {np.nanmedian(settle):.3f} s, max {np.nanmax(settle):.3f} s, "
      f"RMS error after 2 s {np.max(metrics.rms(res.t, e, axis=1, t_start=2.0)):.2e} rad, "
      f"peak |u| {np.max(np.abs(res.u)):.2f} A, seed {res.root_seed}")
