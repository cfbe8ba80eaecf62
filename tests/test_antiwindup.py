"""Anti-windup for the Chapter 4 RISE law against the 38 N rotor limits: the default is today's law bit
for bit, the variants change nothing while no rotor saturates, and under saturation they recover
success on uncertain plants (b_i ~ U(0.5, 1]) with a bounded integral."""
import math
import shutil

import numpy as np
import pytest

import robustctl as rc
from robustctl.actuators import RotorMixer
from robustctl.analysis.montecarlo import run_chunked, settled_by, tracking_summary
from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.controllers.rise_quadrotor_aw import RiseQuadrotorAW
from robustctl.disturbances import GaussianNoise
from robustctl.errors import ParameterError
from robustctl.plants.quadrotor import Quadrotor
from robustctl.references.ramp_sine import quadrotor_trajectory

X0 = [0.0, 0.1, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0]
REF = quadrotor_trajectory(math.radians(20.0))
NOISE = GaussianNoise(std=(1.0, 0.5, 0.5, 0.5), every=1)


def b_uniform(n, seed):
    return 1.0 - 0.5 * np.random.default_rng(seed).random((n, 4))          # b_i ~ U(0.5, 1]


def test_default_is_the_chapter4_law_bit_for_bit():
    plants = [Quadrotor(b=tuple(r)) for r in b_uniform(4, 1)]
    kw = dict(t_final=5.0, Ts=1e-3, reference=REF, noise=NOISE, actuator=RotorMixer(f_max=38.0), seed=2)
    a = rc.simulate(plants, RiseQuadrotor(), X0, **kw)
    b = rc.simulate(plants, RiseQuadrotorAW(), X0, **kw)
    np.testing.assert_array_equal(a.u, b.u)
    np.testing.assert_array_equal(a.z, b.z)


@pytest.mark.parametrize("mode", ["back-calculation", "conditional"])
def test_variants_are_inert_without_saturation(mode):
    """Rotor limits never reached (f_max = 1e6 N in the law and the plant): the same run, bit for bit."""
    plants = [Quadrotor(b=tuple(r)) for r in b_uniform(3, 3)]
    kw = dict(t_final=3.0, Ts=1e-3, reference=REF, noise=NOISE, actuator=RotorMixer(f_max=1e6, f_min=-1e6), seed=2)
    a = rc.simulate(plants, RiseQuadrotorAW(f_max=1e6, f_min=-1e6), X0, **kw)
    b = rc.simulate(plants, RiseQuadrotorAW(antiwindup=mode, f_max=1e6, f_min=-1e6), X0, **kw)
    np.testing.assert_array_equal(a.u, b.u)


def test_antiwindup_recovers_success_under_the_38N_limit():
    """60 plants, 30 s, the Section 4.5 noise, 38 N rotors: conditional integration recovers most failures and
    keeps max |I| below 100 where the plain law's integral grows past 1e4; back-calculation does not lose any."""
    plants = [Quadrotor(b=tuple(r)) for r in b_uniform(60, 0)]
    track = tracking_summary([0.1, 0.02, 0.02, 0.02])

    def reduce(res):
        out = track(res)
        out["I_max"] = np.nanmax(np.abs(res.z[:, :, :4]), axis=(1, 2))
        return out

    got = {}
    for mode in ("none", "back-calculation", "conditional"):
        s = run_chunked(plants, RiseQuadrotorAW(antiwindup=mode), X0, seed=0, reduce=reduce, chunk=60, t_final=30.0,
                        Ts=1e-3, reference=REF, noise=NOISE, actuator=RotorMixer(f_max=38.0), record_every=20)
        got[mode] = (settled_by(s, 27.0).mean(), np.nanmax(s["I_max"]))
    assert got["none"][0] < 0.9 and got["none"][1] > 1e4, got
    assert got["conditional"][0] >= got["none"][0] + 0.15 and got["conditional"][1] < 100, got
    assert got["back-calculation"][0] >= got["none"][0], got


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
def test_generated_c_replays_the_antiwindup_law(tmp_path):
    from robustctl.codegen.harness import build, replay
    law = RiseQuadrotorAW(antiwindup="conditional")
    res = rc.simulate(Quadrotor(b=(0.6, 0.7, 0.8, 0.9)), law, X0, t_final=3.0, Ts=1e-3, reference=REF,
                      actuator=RotorMixer(f_max=38.0))
    n = res.t.size - 1
    U = replay(build(law, tmp_path, Ts=1e-3), res.x[0, :n], res.r[0, :n])
    assert np.max(np.abs(U - res.u[0, :n])) <= 1e-12 * np.max(np.abs(res.u[0, :n]))


def test_bad_limits_are_refused():
    with pytest.raises(ParameterError, match="`f_min`"):
        RiseQuadrotorAW(f_min=40.0)
    with pytest.raises(ParameterError, match="`kb`"):
        RiseQuadrotorAW(kb=(0.0, 1.0, 1.0, 1.0))
