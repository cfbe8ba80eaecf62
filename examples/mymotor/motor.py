"""DC motor driving an inertia, with viscous and Coulomb friction (true parameters).

    J thetaddot = Kt i - b thetadot - Tc sign(thetadot) + d,   x = [theta (rad), omega (rad/s)], u = [i (A)]
"""
from dataclasses import dataclass

import numpy as np

import robustctl as rc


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
