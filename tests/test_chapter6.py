"""Chapter 6: the SR-SMC law, its condition checks, and the plants with changing control direction."""
import numpy as np
import pytest

import robustctl as rc
from robustctl.analysis.srsmc_condition import check_condition, sampling_check
from robustctl.controllers.srsmc import SelfReconfiguringSMC
from robustctl.errors import ParameterError
from robustctl.plants.quadrotor import Quadrotor, QuadrotorSignFlip
from robustctl.plants.switching_direction import SwitchingDirection


@pytest.mark.parametrize("plant", [SwitchingDirection(b0=1.0), SwitchingDirection(b0=-1.0),
                                   SwitchingDirection(flip_times=(3.0,)), SwitchingDirection(x_flip=0.5)])
def test_srsmc_regulates_whatever_the_sign(plant):
    res = rc.simulate(plant, SelfReconfiguringSMC(M0=(3.0,), lam=(0.5,), eps=(0.05,)), [2.0], t_final=8.0, Ts=1e-4)
    assert abs(res.x[0, -1, 0]) < 1e-2


def test_direction_of_the_switching_plant():
    p = SwitchingDirection(b0=2.0, x_flip=1.0, flip_times=(1.0, 2.0))
    assert p.gain([0.5, 1.5, 2.5], [0.0, 0.0, 0.0]).tolist() == [2.0, -2.0, 2.0]
    assert p.gain(0.5, 1.5) == -2.0


def test_condition_check_and_sampling_warning():
    t = np.linspace(0, 1, 5)
    chk = check_condition(t, np.ones((5, 1)), np.array([[0.5], [0.5], [2.0], [0.5], [0.5]]), [1.0], [0.1])
    assert chk.fraction[0] == pytest.approx(0.8) and chk.first_fail[0] == 0.5
    assert chk.min_margin[0] == pytest.approx(1.0 - 2.0 - 0.1)
    with pytest.warns(RuntimeWarning, match="sampling too coarse"):
        r = sampling_check([61.5 * 0.6], [30.0], 1e-4, [0.01])
    assert r[0] > 1.0


def test_sign_flip_quadrotor_equals_quadrotor_before_the_flip():
    x = np.array([0.0, 0.1, 0.1, 0.1, 0.2, 0.0, 0.1, 0.0])
    u = np.array([70.0, 1.0, -1.0, 0.5])
    a = Quadrotor(b=(0.8, 0.5, 0.7, 0.6)).rhs(1.0, x, u)
    f = QuadrotorSignFlip(b=(0.8, 0.5, 0.7, 0.6), b_after=(-0.8, -0.5, -0.7, -0.6), t_flip=2.0)
    assert np.allclose(f.rhs(1.0, x, u), a)
    assert not np.allclose(f.rhs(3.0, x, u), a)


def test_srsmc_validation():
    with pytest.raises(ParameterError, match="`eps`"):
        SelfReconfiguringSMC(eps=(0.0,))
    with pytest.raises(ParameterError, match="`c`"):
        SelfReconfiguringSMC(n=2, c=(1.0,), d=(0.0, 0.0), M0=(1.0, 1.0), lam=(0.1, 0.1), eps=(0.01, 0.01))


def test_monitoring_switch_finds_the_sign_and_nussbaum_gain_grows():
    from robustctl.controllers.monitoring_switch import MonitoringSwitch
    from robustctl.controllers.nussbaum import Nussbaum
    plant = SwitchingDirection(b0=-1.0, a=0.0)              # wrong sign for s0 = +1
    res = rc.simulate(plant, MonitoringSwitch(K=(5.0,), a=(0.5,), mu=(0.05,)), [1.0], t_final=10.0, Ts=1e-3)
    assert res.z[0, -1, 0] == -1.0 and res.z[0, -1, 3] >= 1 and abs(res.x[0, -1, 0]) < 0.06
    res = rc.simulate(plant, Nussbaum(), [1.0], t_final=20.0, Ts=1e-3)
    k = res.z[0, :, 0]
    assert np.all(np.diff(k) >= 0) and k[-1] > 1.0 and abs(res.x[0, -1, 0]) < 1e-2
