"""Chapter 4 building blocks: rotor mixing, baselines, Assumption 4, N_d estimation, chunked Monte Carlo."""
import numpy as np
import pytest

import robustctl as rc
from robustctl.actuators import RotorMixer
from robustctl.analysis.montecarlo import run_chunked, tracking_summary
from robustctl.analysis.rise_gain import check_assumption4, estimate_bounds, nd_along_reference
from robustctl.controllers.pid_quadrotor import PidQuadrotor, pid_gains_by_placement
from robustctl.disturbances import GaussianNoise
from robustctl.errors import ParameterError
from robustctl.plants.quadrotor import Quadrotor
from robustctl.references.ramp_sine import quadrotor_trajectory

X0 = [0.0, 0.1, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0]


def test_mixer_is_identity_inside_limits_and_clips_each_rotor():
    mix = RotorMixer()
    u = np.array([60.0, 3.0, -2.0, 0.5])
    assert np.allclose(mix(u), u)
    assert np.allclose(mix.mixing() @ mix.thrusts(u), u)
    assert np.allclose(mix(np.array([200.0, 0, 0, 0])), [152.0, 0, 0, 0])      # 4 x 38 N
    v = mix(np.array([100.0, 40.0, 0, 0]))                                       # rotor 4 asks 45 N
    assert v[0] < 100.0 and v[1] < 40.0 and np.all(mix.thrusts(v) <= 38.0 + 1e-12)
    assert mix.saturated(np.array([[100.0, 40.0, 0, 0], [60.0, 0, 0, 0]])).tolist() == [True, False]
    with pytest.raises(ParameterError, match="f_min"):
        RotorMixer(f_min=40.0)


def test_pid_placement_gives_the_requested_poles():
    kp, kd, ki = pid_gains_by_placement([-1.0, -1.5, -2.0])
    assert np.sort(np.roots([1.0, kd, kp, ki]).real) == pytest.approx([-2.0, -1.5, -1.0])
    assert pid_gains_by_placement([-1.0, -2.0])[2] == 0.0


def test_pid_nominal_tracks_and_has_gravity_feedforward():
    res = rc.simulate(Quadrotor(), PidQuadrotor(), X0, t_final=15.0, Ts=1e-3, reference=quadrotor_trajectory())
    assert np.max(np.abs(res.error()[0, -1000:, :4])) < 1e-2
    phi, theta = res.x[0, -1, 1], res.x[0, -1, 2]
    assert res.u[0, -1, 0] == pytest.approx(6.804 * 9.81 / (np.cos(phi) * np.cos(theta)), rel=0.01)


def test_assumption4_as_printed_and_per_channel():
    a = check_assumption4([0.8, 0.5, 0.7, 0.6], 0.2)
    assert a.norm_inf == 0.8 and a.holds and not a.holds_per_channel
    assert a.eps_needed_per_channel == pytest.approx(0.5)
    assert not check_assumption4([0.7, 0.5], 0.2).holds
    with pytest.raises(ParameterError, match="known signs"):
        check_assumption4([0.8, -0.5], 0.2)


def test_nd_along_reference_matches_closed_form():
    t = np.linspace(0.0, 10.0, 2001)
    a, w = 0.3, 0.7
    nd = nd_along_reference(t, a * np.sin(w * t), a * w * np.cos(w * t))
    # N_d = -x_d''' = a w^3 cos(w t)
    err = np.abs(nd[:, 0] - a * w ** 3 * np.cos(w * t))
    assert np.max(err[2:-2]) < 1e-5 and np.max(err) < 2e-3 * a * w ** 3     # one-sided differences at the ends
    zn, zd = estimate_bounds(t, nd)
    assert zn[0] == pytest.approx(a * w ** 3, rel=1e-4) and zd[0] == pytest.approx(a * w ** 4, rel=1e-3)


def test_noise_sequence_is_what_the_engine_drew():
    """Regenerated noise replays the run: on a pure integrator xdot = d the state is its running sum."""
    from robustctl.controllers.constant import ConstantControl
    from robustctl.plants.linear import LinearPlant
    noise = GaussianNoise(std=0.7, every=3)
    res = rc.simulate(LinearPlant(A=[[0.0]], B=[[0.0]]), ConstantControl(value=(0.0,)), [0.0], t_final=0.1,
                      Ts=0.01, noise=noise, method="euler", seed=5)
    d = noise.sequence(res.seeds[0], 10, 1)[:, 0]
    assert np.allclose(res.x[0, 1:, 0], 0.01 * np.cumsum(d), atol=1e-15)
    assert d[0] == d[1] == d[2] != d[3]


def test_chunking_does_not_change_samples():
    plants = [Quadrotor(b=(b, 0.9, 0.8, 0.7)) for b in (0.6, 0.7, 0.8, 0.9, 1.0)]
    from robustctl.controllers.rise_quadrotor import RiseQuadrotor
    kw = dict(t_final=2.0, Ts=1e-3, reference=quadrotor_trajectory(), noise=GaussianNoise(std=(1, .5, .5, .5)),
              record_every=10, seed=3, reduce=tracking_summary([0.1, 0.02, 0.02, 0.02]))
    a = run_chunked(plants, RiseQuadrotor(), X0, chunk=2, **kw)
    b = run_chunked(plants, RiseQuadrotor(), X0, chunk=5, **kw)
    assert np.array_equal(a["seeds"], b["seeds"])
    assert np.array_equal(a["peak_u"], b["peak_u"]) and np.array_equal(a["final_err"], b["final_err"])
