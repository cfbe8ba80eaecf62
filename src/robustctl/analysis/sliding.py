"""Equivalent control (Section 2.2.6, (2.119)-(2.120)) and Filippov's construction ((2.74)-(2.77)).

Shapes: states x (..., n); G = dsigma/dx (m, n) for a linear surface (or (..., m, n));
f (..., n); B (n, m) or (..., n, m); control vectors (..., m).
"""
from __future__ import annotations

import numpy as np

from ..errors import ParameterError


def equivalent_control(G, B, f, *, cond_limit: float = 1e12) -> np.ndarray:
    """u_eq = -[G B]^-1 G f (2.119). Raises ParameterError where G B is singular."""
    G, B, f = np.asarray(G, float), np.asarray(B, float), np.asarray(f, float)
    GB = G @ B
    c = np.linalg.cond(GB)
    if np.any(~np.isfinite(c)) or np.any(c > cond_limit):
        raise ParameterError(f"`dsigma/dx B` = {np.array2string(GB.reshape(-1)[:4], precision=4)}: is singular "
                             f"(condition number {np.max(c):.3g}); the equivalent control (2.119) does not exist "
                             "or is not unique. Fix: choose a surface whose gradient is not orthogonal to B")
    Gf = np.einsum("...ij,...j->...i", np.broadcast_to(G, f.shape[:-1] + G.shape[-2:]), f)
    return -np.linalg.solve(GB, Gf[..., None])[..., 0] if GB.ndim > 2 else -np.linalg.solve(GB, Gf.T).T


def sliding_dynamics(G, B, f) -> np.ndarray:
    """xdot on the surface: [I - B (G B)^-1 G] f (2.120)."""
    G, B, f = np.asarray(G, float), np.asarray(B, float), np.asarray(f, float)
    ueq = equivalent_control(G, B, f)
    return f + np.einsum("ij,...j->...i", B, ueq)


def filippov_velocity(grad, f_plus, f_minus):
    """Filippov's f0 = alpha f+ + (1 - alpha) f- with alpha from (2.76).

    Returns (f0, alpha, valid) where ``valid`` is the condition (2.77):
    <grad, f- - f+> > 0, <grad, f+> <= 0, <grad, f-> >= 0.
    """
    grad, fp, fm = (np.asarray(a, float) for a in (grad, f_plus, f_minus))
    gm = np.sum(grad * fm, -1)
    gp = np.sum(grad * fp, -1)
    den = gm - gp
    with np.errstate(divide="ignore", invalid="ignore"):
        alpha = gm / den
    valid = (den > 0) & (gp <= 0) & (gm >= 0)
    f0 = alpha[..., None] * fp + (1 - alpha[..., None]) * fm
    return f0, alpha, valid
