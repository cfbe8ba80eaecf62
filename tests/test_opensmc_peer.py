"""Against a peer: OpenSMC 2.0.0 (the `opensmc` package on PyPI) and robustctl on the same plant and gains.

Both loops hold the control over each period and take one RK4 step per period, so with no
disturbance the classical, super-twisting and terminal laws give the same trajectories to
rounding. OpenSMC evaluates the disturbance once per step and holds it, robustctl at every RK
stage: with d(t) = 0.5 sin 2t the trajectories differ by O(Ts), which the test measures."""
import numpy as np
import pytest

import robustctl as rc
from robustctl.controllers.composed_smc import ComposedSMC
from robustctl.disturbances.sines import SumOfSines
from robustctl.plants.double_integrator import DoubleIntegrator

opensmc = pytest.importorskip("opensmc")
from opensmc.controllers.classical import ClassicalSMC  # noqa: E402
from opensmc.plants.double_integrator import DoubleIntegrator as OpenDI  # noqa: E402
from opensmc.reaching.constant import ConstantRate  # noqa: E402
from opensmc.reaching.super_twisting import SuperTwisting  # noqa: E402
from opensmc.simulator import Simulator  # noqa: E402
from opensmc.surfaces.terminal import TerminalSurface  # noqa: E402


def pair(name, Ts):
    """(OpenSMC controller, the same law in robustctl). OpenSMC's error is r - x, ours x - r: sigma flips sign,
    and so does every odd term, which leaves the command the same."""
    if name == "classical":          # u = c edot + k s + eta sgn s, Liu (2017) (1.4)
        return ClassicalSMC(c=2.0, k=3.0, eta=1.5), ComposedSMC(lam=2.0, reaching="exponential", k=1.5, kq=3.0)
    if name == "super-twisting":
        return (ClassicalSMC(c=2.0, reaching=SuperTwisting(k1=3.0, k2=4.0, dt=Ts)),
                ComposedSMC(lam=2.0, reaching="super-twisting", k=3.0, k2=4.0))
    # terminal surface with a pluggable surface: OpenSMC drops the equivalent term (u = -reaching(s))
    return (ClassicalSMC(surface=TerminalSurface(beta=2.0, p=5, q=7), reaching=ConstantRate(k=3.0)),
            ComposedSMC(surface="terminal", beta=2.0, gamma=5 / 7, k=3.0, equivalent=False))


def both(name, Ts, T=5.0, d=0.0):
    peer, ours = pair(name, Ts)
    dist = (lambda t: np.array([0.0, d * np.sin(2 * t)])) if d else None
    r = Simulator(dt=Ts, T=T).run(peer, OpenDI(J=1.0), dist_fn=dist, x0=np.array([1.0, 0.0]))
    res = rc.simulate(DoubleIntegrator(), ours, [1.0, 0.0], t_final=T, Ts=Ts,
                      disturbance=SumOfSines(amplitude=[[d]], omega=[[2.0]]) if d else None)
    return r, res


@pytest.mark.parametrize("name", ["classical", "super-twisting", "terminal"])
def test_same_trajectories_without_disturbance(name):
    r, res = both(name, 1e-3)
    assert np.max(np.abs(r["x"] - res.x[0])) <= 1e-12
    assert np.max(np.abs(r["u"][:-1] - res.u[0, :-1])) <= 1e-12 * np.max(np.abs(res.u))


def test_disturbance_held_per_step_differs_by_order_ts():
    """Super-twisting with d = 0.5 sin 2t: sup |x_OpenSMC - x_robustctl| shrinks about tenfold per tenfold Ts."""
    err = []
    for Ts in (1e-3, 1e-4):
        r, res = both("super-twisting", Ts, T=2.0, d=0.5)
        err.append(np.max(np.abs(r["x"] - res.x[0])))
    assert 5.0 <= err[0] / err[1] <= 20.0, err
    assert err[0] < 1e-3, err
