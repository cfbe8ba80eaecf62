"""The C build of the scalar loop (engine/cloop.py) against its numba build (engine/loop.py), bit for bit,
with every option of the closed loop in use at once: a disturbance evaluated at every stage, measurement noise and delay, disturbance noise held over several periods,
saturation and rate limits, substeps, a record stride, a controller state that moves (super-twisting),
two blocks (the second partial), a plant per sample and samples stopped on the divergence limit."""
import numpy as np

import robustctl as rc
from robustctl.controllers.hierarchical_smc import HierarchicalSMC
from robustctl.disturbances.sines import SumOfSines
from robustctl.plants.cartpole import CartPole, CartPoleParams


def test_c_build_of_the_scalar_loop_is_its_numba_build_with_every_option(monkeypatch):
    import warnings
    from robustctl.engine.kernels import BlockedFallback
    law = HierarchicalSMC(reaching="super-twisting", k=2.0, k2=1.5, c_b=6.0)
    x0 = np.random.default_rng(5).uniform(-0.15, 0.15, (40, 4))
    x0[[3, 37], 1] = 2.9                                  # these two leave |x| <= 3 (the divergence limit below)
    plants = [CartPole(params=CartPoleParams(M=0.8 + 0.02 * i)) for i in range(40)]     # one column per sample
    kw = dict(t_final=0.6, disturbance=SumOfSines(amplitude=[[0.3], [0.5]], omega=[[70.0], [110.0]]), Ts=2e-3, substeps=2, record_every=3, seed=7, divergence_limit=3.0,
              noise=rc.GaussianNoise(std=(0.4, 0.8), every=3), sensor=rc.Sensor(noise_std=(1e-3, 2e-3, 1e-3, 5e-3),
                                                                             delay=2),
              limits=rc.Limits(umin=-1.2, umax=0.9, rate=60.0))
    got = rc.simulate(plants, law, x0, kernel="scalar", **kw)
    monkeypatch.setenv("ROBUSTCTL_SCALAR", "numba")
    ref = rc.simulate(plants, law, x0, kernel="scalar", **kw)
    assert (got.info["build"], ref.info["build"]) == ("c", "numba")
    assert (ref.status != 0).sum() >= 2 and (ref.status == 0).sum() >= 30      # both kinds of sample are present
    for name in ("x", "u", "v", "z", "y", "u_peak", "status", "t_fail"):
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name), err_msg=name)
    ok = ref.status == 0
    u = ref.u[ok]
    assert np.any(u >= 0.9 - 1e-12) and np.any(u <= -1.2 + 1e-12)            # both limits bind
    assert np.max(np.abs(np.diff(u, axis=1))) <= 60.0 * 2e-3 * 3 + 1e-9
    monkeypatch.delenv("ROBUSTCTL_SCALAR")
    with warnings.catch_warnings(record=True) as caught:        # the cart-pole makes arrays in its time loop:
        warnings.simplefilter("always", BlockedFallback)       # kernel="blocked" runs it scalar, and says so
        blocked = rc.simulate(plants, law, x0, kernel="blocked", **kw)
    assert blocked.info["kernel"] == "scalar" and np.array_equal(blocked.x, got.x, equal_nan=True)
    assert any("makes arrays" in str(w.message) for w in caught)
