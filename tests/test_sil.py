"""Software in the loop (codegen/sil.py): the generated C of a law as the law of a batch; float64 bit-identical
to the Python law on the same engine, float32 reported per channel."""
import numpy as np
import pytest

import robustctl as rc
from robustctl.codegen.sil import compare, sil
from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.engine import cloop
from robustctl.errors import ParameterError
from robustctl.plants.quadrotor import Quadrotor
from robustctl.references.ramp_sine import quadrotor_trajectory

pytestmark = pytest.mark.skipif(cloop.compiler() is None, reason="no C compiler")

X0 = [0.0, 0.1, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0]
PLANTS = [Quadrotor(b=tuple(0.5 + 0.5 * np.random.default_rng(i).random(4))) for i in range(12)]
KW = dict(t_final=2.0, Ts=1e-3, reference=quadrotor_trajectory(), noise=rc.GaussianNoise(std=(1.0, .5, .5, .5)),
          seed=3, record_every=5)


def _same(a, b):
    for k in ("x", "u", "v", "z", "u_peak", "status", "t_fail"):
        assert np.array_equal(getattr(a, k), getattr(b, k), equal_nan=True), k


def test_generated_float64_law_gives_the_python_laws_bits_over_a_noisy_batch():
    law = RiseQuadrotor(k1=(2.0, 6.0, 3.0, 3.0), beta=(1.5, 1.0, 0.7, 0.9))
    py = rc.simulate(PLANTS, law, X0, **KW)
    c = rc.simulate(PLANTS, sil(law), X0, **KW)
    assert c.info["build"] == "c"
    _same(py, c)


def test_generated_switching_law_with_sensor_noise():
    from robustctl.controllers.smc_quadrotor import SmcQuadrotor
    law = SmcQuadrotor(switching="sign")
    kw = dict(KW, t_final=1.0, sensor=rc.Sensor(noise_std=1e-4))
    py = rc.simulate(PLANTS[:4], law, X0, **kw)
    c = rc.simulate(PLANTS[:4], sil(law, name="smc"), X0, **kw)
    _same(py, c)


def test_float32_differences_are_reported_per_channel_and_stay_small():
    table, res = compare(PLANTS, RiseQuadrotor(), X0, **KW)
    assert list(table.index) == [*PLANTS[0].state_names, *PLANTS[0].input_names, "status"]
    moved = table.loc[list(PLANTS[0].input_names), "max_abs"]
    assert (moved > 0).all()                     # float32 is not float64 ...
    assert (table.loc[list(PLANTS[0].input_names), "max_rel"] < 0.05).all()       # ... and close to it
    assert table.loc["status", "max_abs"] == 0
    assert not np.array_equal(res["python"].u, res["c"].u)


def test_generated_law_refuses_the_blocked_kernel_and_differing_laws():
    with pytest.raises(ParameterError, match="kernel"):
        rc.simulate(PLANTS[:2], sil(RiseQuadrotor()), X0, kernel="blocked", **KW)
    with pytest.raises(ParameterError, match="compiled in"):
        rc.simulate(PLANTS[:2], [sil(RiseQuadrotor()), sil(RiseQuadrotor(k1=(2.0, 6.0, 3.0, 3.0)))], X0, **KW)
    with pytest.raises(ParameterError, match="identifier"):
        sil(RiseQuadrotor(), name="../x")
    for clash in ("rc_ctrl", "rcc", "RC"):        # rc_ctrl_init, the struct rcc_params, RC_NU ... are the loop's
        with pytest.raises(ParameterError, match="prefix of the C loop"):
            sil(RiseQuadrotor(), name=clash)


def test_generated_law_without_a_compiler_is_an_error_not_the_python_law(monkeypatch):
    from robustctl.engine.kernels import KernelBuildError
    monkeypatch.setattr(cloop, "_CC", [None])
    monkeypatch.setattr(cloop, "_BUILT", {})
    with pytest.raises(KernelBuildError, match="C compiler"):
        rc.simulate(PLANTS[0], sil(RiseQuadrotor(k1=(3.0, 6.0, 3.0, 3.0))), X0, **KW)


def test_the_files_run_are_the_files_codegen_writes(tmp_path):
    from robustctl.codegen import generate
    law = RiseQuadrotor(k1=(2.5, 6.0, 3.0, 3.0))
    c = rc.simulate(PLANTS[0], sil(law, name="quad"), X0, **KW)
    from pathlib import Path
    folder = Path(c.info["sil"])
    h, src = generate(law, Ts=KW["Ts"], ny=8, nr=8, name="quad")
    assert (folder / "quad.h").read_text() == h and (folder / "quad.c").read_text() == src
    assert c.info["build"] == "c"


from dataclasses import dataclass  # noqa: E402


def _half_step(t, Ts, y, r, c, z, u, znew):
    u[0] = -c.k * y[0] - y[1]
    if y[0] > 0.2:
        u[1] = 0.5 * y[0]            # written in some periods only: kept otherwise, as the engine keeps it
    u[2] += 0.01                     # reads the previous command


@dataclass(frozen=True)
class _HalfLaw(rc.Controller):
    k: float = 2.0
    step = staticmethod(_half_step)
    nu, ny = 3, 2


def _three_inputs(t, x, u, d, p, dx):
    dx[0] = x[1]
    dx[1] = u[0] + 0.3 * u[1] - 0.1 * u[2] - 0.2 * x[0]


@dataclass(frozen=True)
class _ThreeInputs(rc.Plant):
    state_names = ("a", "b")
    input_names = ("u1", "u2", "u3")
    deriv = staticmethod(_three_inputs)


def test_command_entries_the_law_does_not_write_keep_their_values_in_the_generated_law():
    """The generated law's command buffer holds the engine's command in every period: u[1], which the law writes
    only in some periods, and u[2], which it adds to, give the Python law's bits (not the stack's contents)."""
    x0 = [[0.5, -0.7], [0.1, 0.3]]
    kw = dict(t_final=0.5, Ts=1e-3)
    py = rc.simulate(_ThreeInputs(), _HalfLaw(), x0, **kw)
    c = rc.simulate(_ThreeInputs(), sil(_HalfLaw(), name="half"), x0, **kw)
    assert c.info["build"] == "c"
    _same(py, c)
    assert (py.u[..., 1] == 0).any() and (py.u[..., 1] != 0).any() and py.u[0, -1, 2] > 0.4


def _while_step(t, Ts, y, r, c, z, u, znew):
    k = 0
    while k < 2:
        k += 1
    u[0] = -y[0] * k


@dataclass(frozen=True)
class _WhileLaw(rc.Controller):
    step = staticmethod(_while_step)
    nu, ny = 1, 2


def test_a_law_the_generator_refuses_names_the_construct_and_not_a_missing_compiler():
    from robustctl.engine.linker import KernelBuildError
    from robustctl.plants.double_integrator import DoubleIntegrator
    with pytest.raises(KernelBuildError, match=r"While.*Fix: write the law in the Python the C generator translates"):
        rc.simulate(DoubleIntegrator(), sil(_WhileLaw(), name="wl"), [0.5, 0.0], t_final=0.01, Ts=1e-3)
