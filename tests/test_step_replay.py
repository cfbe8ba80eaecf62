"""Every chapter's controller: a recorded engine run replayed through the step API gives identical controls."""
import numpy as np
import pytest

from robustctl.codegen.examples import CASES, record


@pytest.mark.parametrize("name", list(CASES))
def test_replay_through_step_api(name):
    case, res, r = record(name)
    ctrl = case["controller"]
    z = ctrl.initial_state(0.0, res.x[0, 0], r[0])
    for k in range(res.t.size - 1):
        u, z = ctrl.step_once(z, res.t[k], res.x[0, k], r[k], res.Ts)
        np.testing.assert_array_equal(u, res.u[0, k])


@pytest.mark.parametrize("name", list(CASES))
def test_replay_through_stepper(name):
    case, res, r = record(name)
    st = case["controller"].stepper(res.Ts)
    st.init(0.0, res.x[0, 0], r[0])
    for k in range(res.t.size - 1):
        u = st.step(float(res.t[k]), np.ascontiguousarray(res.x[0, k]), np.ascontiguousarray(r[k]))
        np.testing.assert_array_equal(u, res.u[0, k])
