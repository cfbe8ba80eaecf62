"""Full-state feedback, Section 2.1.1, (2.4): u = -K (y - r) (r = 0 when no reference is given)."""
from __future__ import annotations

from dataclasses import dataclass

from .._validate import as_matrix
from ..component import Mat
from .base import Controller


def step(t, Ts, y, r, c, z, u, znew):
    m, n = c.K.shape
    nr = r.shape[0]
    for i in range(m):
        acc = 0.0
        for j in range(n):
            e = y[j] - (r[j] if j < nr else 0.0)
            acc -= c.K[i, j] * e
        u[i] = acc


@dataclass(frozen=True)
class StateFeedback(Controller):
    """u = -K (y - r) with gain ``K`` (m, n), e.g. from :func:`robustctl.analysis.lti.place_gain`;
    the reference is optional (none: r = 0)."""

    K: Mat[None, None] = ((1.0,),)
    step = staticmethod(step)

    def __post_init__(self):
        as_matrix("K", self.K)

    @property
    def nu(self) -> int:
        return as_matrix("K", self.K).shape[0]

    @property
    def ny(self) -> int:
        return as_matrix("K", self.K).shape[1]

    @property
    def accepts_reference(self):
        return (0, self.ny)
