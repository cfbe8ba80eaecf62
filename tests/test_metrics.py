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
