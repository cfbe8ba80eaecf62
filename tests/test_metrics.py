import numpy as np
import pytest

from robustctl.analysis import metrics as m


def test_settling_time_explicit_tolerance():
    t = np.linspace(0, 10, 1001)
    y = np.exp(-t)
    assert m.settling_time(t, y, 0.01) == pytest.approx(np.log(100), abs=0.011)
    batch = np.stack([y, 2 * y, np.ones_like(y)])[:, :, None]          # (sample, time, channel)
    ts = m.settling_time(t, batch, 0.01)
    assert ts.shape == (3, 1) and np.isnan(ts[2, 0]) and ts[1, 0] > ts[0, 0]


def test_rms_iae_ise_peak():
    t = np.linspace(0, 2 * np.pi, 20001)
    s = np.sin(t)
    assert m.rms(t, s) == pytest.approx(1 / np.sqrt(2), rel=1e-6)
    assert m.iae(t, s) == pytest.approx(4.0, rel=1e-6)
    assert m.ise(t, s) == pytest.approx(np.pi, rel=1e-6)
    assert m.peak(t, s) == pytest.approx(1.0, rel=1e-6)


def test_reaching_time():
    t = np.linspace(0, 5, 501)
    s = np.maximum(2 - t, 0)
    assert m.reaching_time(t, s, 1e-9) == pytest.approx(2.0)


@pytest.mark.parametrize("Ts", [1e-3, 2.5e-4])
def test_chattering_independent_of_sample_period(Ts):
    """A +-1 switching at 100 Hz on a slow signal measures ~1 whatever the sample period."""
    t = np.arange(0, 4, Ts)
    u = np.sin(0.5 * t) + np.sign(np.sin(2 * np.pi * 100 * t + 0.1))
    assert m.chattering(t, u, cutoff_hz=5.0, t_start=0.5) == pytest.approx(1.0, abs=0.02)
    assert m.chattering(t, np.sin(0.5 * t), cutoff_hz=5.0, t_start=0.5) < 1e-3


def test_chattering_rejects_cutoff_above_nyquist():
    t = np.arange(0, 1, 0.1)
    with pytest.raises(ValueError, match="Nyquist"):
        m.chattering(t, t, cutoff_hz=10.0)


def test_joint_settling_time_uses_each_channels_tolerance():
    """Channel 0 decays as exp(-t) (tol 0.1: inside from ln 10), channel 1 sits at 0.5 (tol 1: always
    inside); with the tolerances ignored channel 0 would count from t = 0 (|y| <= 1)."""
    import numpy as np
    from robustctl.analysis.metrics import joint_settling_time
    t = np.linspace(0.0, 10.0, 10001)
    y = np.stack([np.exp(-t), np.full_like(t, 0.5)], axis=-1)
    assert float(joint_settling_time(t, y, [0.1, 1.0])) == pytest.approx(np.log(10.0), abs=2e-3)
    assert np.isnan(joint_settling_time(t, y, [0.1, 0.4]))         # channel 1 never inside 0.4


def test_reaching_time_is_the_first_entry_into_the_band():
    import numpy as np
    from robustctl.analysis.metrics import reaching_time
    t = np.linspace(0.0, 10.0, 100001)
    assert float(reaching_time(t, np.exp(-t), 0.01)) == pytest.approx(np.log(100.0), abs=1e-3)


def test_chattering_is_the_content_above_the_cutoff():
    """A 5 Hz sine of amplitude 1: all of it lies above a 2 Hz cutoff (RMS 1/sqrt 2), none above 20 Hz."""
    import numpy as np
    from robustctl.analysis.metrics import chattering
    t = np.arange(0.0, 20.0, 1e-3)
    u = np.sin(2 * np.pi * 5.0 * t)
    assert float(chattering(t, u, cutoff_hz=2.0, t_start=5.0)) == pytest.approx(1 / np.sqrt(2), rel=0.02)
    assert float(chattering(t, u, cutoff_hz=20.0, t_start=5.0)) < 0.02
