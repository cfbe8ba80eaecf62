"""Drive a robustctl law from your own loop: a plant you supply (here a hand-written Euler model of
the Chapter 4 quadrotor's altitude/attitude) and the RISE law stepped once per period.

    python examples/step_own_plant.py
"""
import numpy as np

from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.references.ramp_sine import quadrotor_trajectory

Ts, m, J, l, g0 = 1e-3, 6.804, np.array([0.6768, 0.6768, 0.011]), 0.6768, 9.81
b = np.array([0.8, 0.5, 0.7, 0.6])                       # the plant's true input gains (unknown to the law)


def my_plant(x, u, dt):
    """Your model, simulator or rig: here (4.1)-(4.4) without the gyroscopic terms, 10 Euler substeps."""
    for _ in range(10):
        q, qd = x[:4], x[4:]
        g = np.array([np.cos(q[2]) * np.cos(q[1]) / m, *(l / J)])
        qdd = np.array([-g0, 0.0, 0.0, 0.0]) + g * b * u
        x = np.concatenate([q + dt / 10 * qd, qd + dt / 10 * qdd])
    return x


law = RiseQuadrotor().stepper(Ts)
ref = quadrotor_trajectory()
x = np.array([0.0, 0.1, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0])
law.init(0.0, x, ref(0.0))
for k in range(20000):                                    # 20 s at 1 kHz
    t = k * Ts
    u = law.step(t, x, ref(t))                            # measurement and reference in, command out
    x = my_plant(x, u, Ts)
print("tracking error after 20 s:", np.round(x[:4] - ref(20.0)[:4], 4))
