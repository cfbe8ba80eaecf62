"""The Chapter 5 aircraft angular-rate model, (5.1): xdot = A x + B u + f(x, t), x = [p, q, r] [rad/s],
u = six virtual surface deflections [deg], one per SJA array.

STAND-IN MODEL. The dissertation uses the linearised BANTAM model (Deb et al., 2007) whose
numbers are not public. These matrices are a stand-in of ours (NOTES.md): a 3-DOF rate model
assembled from the F-16 data of Stevens & Lewis, *Aircraft Control and Simulation* (lateral
model Table 5.3-2 p. 404: p and r rows; short-period model p. 444: q row), the sideslip and
angle-of-attack couplings left to the unknown f(x, t). Label it as such wherever it is shown.
"""
from __future__ import annotations

import numpy as np

from .linear import LinearPlant

LABEL = "stand-in F-16 rate model (not BANTAM)"

A = np.array([[-3.6784, 0.0, 0.6646],
              [0.0, -1.07741, 0.0],
              [-0.0254, 0.0, -0.4764]])
B_SURF = np.array([[-0.7333, 0.0, 0.1315],        # columns: aileron, elevator, rudder
                   [0.0, -0.17555, 0.0],
                   [-0.0319, 0.0, -0.0620]])
G = np.array([[0.5, -0.5, 0.0, 0.0, 0.0, 0.0],     # arrays 1-2: differential (aileron)
              [0.0, 0.0, 0.5, 0.5, 0.0, 0.0],      # arrays 3-4: collective (elevator)
              [0.0, 0.0, 0.0, 0.0, 0.5, -0.5]])    # arrays 5-6: differential (rudder)
B = B_SURF @ G
AM = np.diag([-2.0, -2.0, -1.0])
BM = np.array([2.0, 0.3, 0.5])


def aircraft(A_=A, B_=B) -> LinearPlant:
    """The rate plant xdot = A x + B u + d (d: the engine's disturbance, 3 channels)."""
    return LinearPlant(A=tuple(map(tuple, np.asarray(A_, float))), B=tuple(map(tuple, np.asarray(B_, float))))
