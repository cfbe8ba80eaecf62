import numpy as np
import pytest

import robustctl as rc
from robustctl.controllers.rise import Rise
from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.controllers.state_feedback import StateFeedback
from robustctl.plants.linear import LinearPlant
from robustctl.plants.quadrotor import Quadrotor

P = LinearPlant(A=[[0.0, 1.0], [0.0, 0.0]], B=[[0.0], [1.0]])
K = StateFeedback(K=[[1.0, 2.0]])


def test_wrong_shape_names_field():
    with pytest.raises(rc.ParameterError, match=r"`x0` .* has 3 states per sample, the plant has 2"):
        rc.simulate(P, K, [1.0, 0.0, 0.0], t_final=1.0, Ts=0.1)
    with pytest.raises(rc.ParameterError, match="`b`"):
        Quadrotor(b=(1.0, 1.0))


def test_negative_gain():
    with pytest.raises(rc.ParameterError, match=r"`k1` .* <= 0 .* Fix"):
        RiseQuadrotor(k1=(1.0, -6.0, 3.0, 3.0))


def test_nan_rejected():
    with pytest.raises(rc.ParameterError, match="NaN"):
        rc.simulate(P, K, [np.nan, 0.0], t_final=1.0, Ts=0.1)
    with pytest.raises(rc.ParameterError, match="`Ts`"):
        rc.simulate(P, K, [1.0, 0.0], t_final=1.0, Ts=float("nan"))


def test_singular_nominal_input_matrix():
    with pytest.raises(rc.ParameterError, match=r"(?s)`B_nominal` .* singular"):
        Rise(k1=(1, 1), beta=(1, 1), a1=(1, 1), a2=(1, 1), B_nominal=((1.0, 2.0), (2.0, 4.0)))


def test_unstable_model_rejected():
    from robustctl._validate import hurwitz
    with pytest.raises(rc.ParameterError, match="not Hurwitz"):
        hurwitz("Am", np.array([[0.5, 0.0], [0.0, -1.0]]))


def test_period_and_batch_mismatch():
    with pytest.raises(rc.ParameterError, match="whole number of periods"):
        rc.simulate(P, K, [1.0, 0.0], t_final=1.05, Ts=0.1)
    with pytest.raises(rc.ParameterError, match="batch size"):
        rc.simulate([P, P], [K, K, K], [1.0, 0.0], t_final=1.0, Ts=0.1)
    with pytest.raises(rc.ParameterError, match="outputs 4 controls"):
        rc.simulate(P, RiseQuadrotor(), [1.0, 0.0], t_final=1.0, Ts=0.1)


def test_unknown_method_lists_valid():
    with pytest.raises(rc.UnknownNameError, match="valid: euler, heun, rk3, rk4"):
        rc.simulate(P, K, [1.0, 0.0], t_final=1.0, Ts=0.1, method="rk45")


def test_memory_guard():
    with pytest.raises(rc.ParameterError, match="record_every"):
        rc.simulate([P] * 100000, K, [1.0, 0.0], t_final=100.0, Ts=1e-3)


def test_noise_std_must_be_a_standard_deviation():
    with pytest.raises(rc.ParameterError, match="noise.std"):
        rc.GaussianNoise(std=(-1.0, 0.5))
    with pytest.raises(rc.ParameterError, match="noise.every"):
        rc.GaussianNoise(std=1.0, every=0)
