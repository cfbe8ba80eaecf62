"""The library as a user meets it (issue 34, parts 3-5): completion without imports, one-sentence errors for
missing declarations, short reprs, plots with units, per-plant divergence bounds, parameters instead of
constants, the lag check's drift from the model, the actuators' start at the operating point, packaging."""
import importlib
import inspect
import math
import pkgutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import robustctl as rc

ROOT = Path(__file__).resolve().parents[1]


def _run(code):
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip()


# ------------------------------------------------------------------ completion (part 3)
PACKAGES = {"controllers": "robustctl.controllers.base:Controller", "plants": "robustctl.plants.base:Plant",
            "estimators": "robustctl.estimators.base:Estimator", "references": "robustctl.references.base:Reference",
            "actuators": "robustctl.actuators.base:Actuator"}      # disturbances: every one imported by the package


def test_completion_lists_laws_plants_and_estimators_without_importing_them():
    out = _run("import sys, robustctl as rc\n"
               "print('StateSMC' in dir(rc.controllers), 'CartPole' in dir(rc.plants), "
               "'LevantDifferentiator' in dir(rc.estimators), 'settling_time' in dir(rc.analysis), "
               "'RampSine' in dir(rc.references))\n"
               "print(sorted(m for m in sys.modules if m.startswith(('robustctl.controllers.state_smc', "
               "'robustctl.plants.cartpole', 'robustctl.estimators.levant', 'robustctl.analysis.'))))")
    assert out.splitlines() == ["True True True True True", "[]"]


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_every_component_of_a_package_is_in_its_namespace(package):
    """Each public subclass of the package's base defined in one of its modules is in ``__all__`` and
    ``dir()`` and resolves to the class itself (a new law left out of the list fails here)."""
    mod = importlib.import_module(f"robustctl.{package}")
    base_mod, base_name = PACKAGES[package].split(":")
    base = getattr(importlib.import_module(base_mod), base_name)
    missing = []
    for info in pkgutil.iter_modules(mod.__path__):
        sub = importlib.import_module(f"robustctl.{package}.{info.name}")
        for name, obj in vars(sub).items():
            if (inspect.isclass(obj) and issubclass(obj, base) and obj.__module__ == sub.__name__
                    and not name.startswith("_")):
                if name not in mod.__all__ or name not in dir(mod) or getattr(mod, name) is not obj:
                    missing.append(f"{info.name}.{name}")
    assert not missing


def test_lazy_names_resolve_and_never_shadow_a_submodule():
    import robustctl.plants.lagged as lagged_module          # `import a.b as m` gives the module, not a function
    assert inspect.ismodule(lagged_module)
    for package in ("controllers", "plants", "estimators", "references", "actuators", "disturbances", "analysis"):
        mod = importlib.import_module(f"robustctl.{package}")
        for name in mod.__all__:
            assert getattr(mod, name) is not None
        assert "lazy" not in dir(mod) and mod.__all__ == sorted(mod.__all__)
    from robustctl.controllers import SlidingMode, StateSMC     # noqa: F401
    from robustctl.analysis import lag_check, settling_time     # noqa: F401
    with pytest.raises(AttributeError, match="robustctl.controllers.*NoSuchLaw"):
        rc.controllers.NoSuchLaw
    assert "analysis" in dir(rc) and "ton" not in dir(rc) and inspect.ismodule(rc.analysis)


# ------------------------------------------------------------------ defaults (part 5)
def test_quadrotor_trajectory_offset_and_slope_are_parameters_with_the_dissertations_defaults():
    from robustctl.references.ramp_sine import quadrotor_trajectory
    ref = quadrotor_trajectory(math.radians(20))
    assert ref(10.0)[0] == pytest.approx(6.0 + 0.1 * 10.0) and ref(10.0)[4] == pytest.approx(0.1)
    other = quadrotor_trajectory(math.radians(20), offset=2.5, slope=-0.3, omega=0.4)
    r = other(3.0)
    assert r[0] == pytest.approx(2.5 - 0.3 * 3.0) and r[4] == pytest.approx(-0.3)
    assert r[1] == pytest.approx(math.radians(20) * math.sin(0.4 * 3.0))
    assert r[5] == pytest.approx(math.radians(20) * 0.4 * math.cos(0.4 * 3.0))
    with pytest.raises(rc.ParameterError, match="`offset`"):
        quadrotor_trajectory(offset=float("nan"))


def test_lagged_x0_starts_the_actuators_at_the_operating_point():
    from robustctl.plants.lagged import lagged
    from robustctl.plants.quadrotor import Quadrotor
    quad = lagged(Quadrotor(b=(0.8, 0.5, 0.7, 0.6)), tau=0.005)
    hover = [0.0, 0.1, -0.2, 0.3, 0.0, 0.0, 0.0, 0.0]
    x0 = quad.lagged_x0(hover)
    m, g = 6.804, 9.81
    assert x0[8] == pytest.approx(m * g / (0.8 * math.cos(0.1) * math.cos(-0.2)))
    assert np.allclose(x0[9:], 0.0) and np.array_equal(x0[:8], hover)
    assert np.abs(quad.rhs(0.0, x0, x0[8:])).max() < 1e-9          # it stays: the operating point
    climbing = quad.lagged_x0([0, 0, 0, 0, 1.0, 0, 0, 0])             # no input holds a climb: rotors at rest
    assert np.array_equal(climbing[8:], np.zeros(4))
    assert np.array_equal(quad.lagged_x0(hover, 0.0)[8:], np.zeros(4))   # an explicit v0 wins
    assert np.array_equal(quad.lagged_x0(hover, (1, 2, 3, 4))[8:], [1, 2, 3, 4])


def test_lag_check_computes_the_drift_from_the_model():
    """Model drift (max abs(G f) + lambda + abs(d) dist_bound along the lag-free run) unless given: at tau = 2 ms,
    eps = 0.03 the altitude may skip, which drift = 0 (the bare sampling_check default) calls sliding."""
    from robustctl.analysis.srsmc_lag import (channel_verdicts, lag_check, lag_free_terms, model_drift,
                                              predict, verdict)
    from robustctl.plants.quadrotor import Quadrotor
    from robustctl.studies import registry
    from robustctl.ton.chapter6.common import disturbance, law, reference
    p = registry.get("quadrotor-srsmc").resolve({})
    p["M0"] = [150.0] + list(p["M0"][1:])
    plant, ctrl = Quadrotor(b=tuple(p["b_mag"])), law(p)
    run = dict(Ts=p["Ts"], t_final=1.0, reference=reference(p), disturbance=disturbance(p))
    got = lag_check(plant, ctrl, p["x0"], tau=2e-3, eps=0.03, dist_bound=p["dist_amp"], **run)
    terms = lag_free_terms(plant, ctrl, p["x0"], **run)
    drift = terms[2] + np.asarray(ctrl.lam) + np.abs(np.asarray(ctrl.d)) * np.asarray(p["dist_amp"])
    assert np.allclose(got.drift, drift) and np.allclose(model_drift(terms, ctrl, p["dist_amp"]), drift)
    ratio, again = predict(terms, ctrl, p["Ts"], 2e-3, 0.03, drift=drift)
    assert np.allclose(got.ratio, ratio) and np.allclose(got.recapture, again)
    assert got.channels == ("may skip", "slides", "slides", "slides") and got.verdict == "may skip"
    # the chattering analysis decides it: the steady cycle stays well within eps of the manifold (the loop settles)
    assert np.all(got.chatter < 0.2) and got.decided_channels == ("slides",) * 4 and got.decided == "slides"
    bare = lag_check(plant, ctrl, p["x0"], tau=2e-3, eps=0.03, drift=0.0, **run)
    assert bare.verdict == "slides" and bare.ratio[0] < 1.0 < got.ratio[0]
    # the rule, channel by channel and for the loop
    assert channel_verdicts([0.5, 1.0, 2.0, 0.99], [5.0, 1.0, 0.5, 0.1]) == ["slides", "skips", "may skip", "slides"]
    assert verdict([0.5, 0.9], [3.0, 3.0]) == "slides"
    assert verdict([0.5, 2.0, 1.5], [0.0, 0.2, 1.0]) == "skips"
    assert verdict([0.5, 2.0], [0.0, 0.2]) == "may skip"


def test_pyproject_declares_the_license_as_an_spdx_string():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert meta["project"]["license"] == "MIT"
    assert all((ROOT / f).is_file() for f in meta["project"]["license-files"])
    assert "MIT License" in (ROOT / "LICENSE").read_text()
    req = next(r for r in meta["build-system"]["requires"] if r.startswith("setuptools"))
    assert int(req.split(">=")[1].split(".")[0]) >= 77          # the SPDX form needs setuptools 77


# ------------------------------------------------------------------ declarations and reprs (part 3)
def _step(t, Ts, y, r, c, z, u, znew):
    u[0] = -y[0] - y[1]


def _deriv(t, x, u, d, p, dx):
    dx[0] = x[1]
    dx[1] = u[0]


def _ref(t, p, out):
    out[0] = 1.0


def _dist(t, x, p, out):
    out[0] = 0.0


def _classes():
    from dataclasses import dataclass
    from typing import ClassVar

    from robustctl.actuators.base import Actuator

    @dataclass(frozen=True)
    class NoNu(rc.Controller):
        step = staticmethod(_step)

    @dataclass(frozen=True)
    class NoStep(rc.Controller):
        nu = property(lambda self: 1)

    @dataclass(frozen=True)
    class NoStates(rc.Plant):
        deriv = staticmethod(_deriv)
        input_names: ClassVar[tuple] = ("u",)

    @dataclass(frozen=True)
    class NoInputs(rc.Plant):
        deriv = staticmethod(_deriv)
        state_names: ClassVar[tuple] = ("q", "qd")

    @dataclass(frozen=True)
    class NoDeriv(rc.Plant):
        state_names: ClassVar[tuple] = ("q", "qd")
        input_names: ClassVar[tuple] = ("u",)

    @dataclass(frozen=True)
    class NoNr(rc.Reference):
        ref = staticmethod(_ref)

    @dataclass(frozen=True)
    class NoNd(rc.Disturbance):
        dist = staticmethod(_dist)

    @dataclass(frozen=True)
    class NoAct(Actuator):
        pass
    return locals()


@pytest.mark.parametrize("case, what", [
    ("NoNu", r"NoNu does not declare `nu`, the number of controls it outputs\. Fix: add `nu = property"),
    ("NoStep", r"NoStep has no `step` function\. Fix: define `def step\(t, Ts, y, r, c, z, u, znew\)`"),
    ("NoStates", r"NoStates declares no `state_names`\. Fix: name its states .*\(nx follows\)"),
    ("NoInputs", r"NoInputs declares no `input_names`\. Fix: name its inputs .*\(nu follows\)"),
    ("NoDeriv", r"NoDeriv has no `deriv` function\. Fix: define `def deriv\(t, x, u, d, p, dx\)`"),
    ("NoNr", r"NoNr does not declare `nr`, the length of the vector its `ref` writes\. Fix: add `nr = "),
    ("NoNd", r"NoNd does not declare `nd`, the length of the vector its `dist` writes\. Fix: add `nd = "),
    ("NoAct", r"NoAct has no `act` function\. Fix: define `def act\(u, p, v\)`")])
def test_a_missing_declaration_is_one_sentence_with_the_fix(case, what):
    from robustctl.errors import DeclarationError
    from robustctl.controllers.state_feedback import StateFeedback
    from robustctl.plants.double_integrator import DoubleIntegrator
    cls = _classes()[case]
    plant, law, kw = DoubleIntegrator(), StateFeedback(K=[[1.0, 2.0]]), {}
    if issubclass(cls, rc.Controller):
        law = cls()
    elif issubclass(cls, rc.Plant):
        plant = cls()
    else:
        kw = {rc.Reference: "reference", rc.Disturbance: "disturbance", rc.Actuator: "actuator"}
        kw = {next(v for k, v in kw.items() if issubclass(cls, k)): cls()}
    with pytest.raises(DeclarationError, match=what) as e:
        rc.simulate(plant, law, [1.0, 0.0], t_final=0.02, Ts=0.01, **kw)
    assert isinstance(e.value, NotImplementedError) and isinstance(e.value, rc.RobustCtlError)
    assert str(e.value).count("Fix:") == 1 and "\n" not in str(e.value)


def test_step_api_and_evaluation_say_the_same():
    from robustctl.errors import DeclarationError
    c = _classes()
    with pytest.raises(DeclarationError, match="`nu`"):
        c["NoNu"]().step_once([], 0.0, [1.0, 0.0], None, 0.01)
    with pytest.raises(DeclarationError, match="`nr`"):
        c["NoNr"]()(0.0)
    with pytest.raises(DeclarationError, match="`deriv`"):
        c["NoDeriv"]().rhs(0.0, [0.0, 0.0], [0.0])


def test_reprs_are_short_and_show_what_differs_from_the_defaults():
    from robustctl.controllers import ComposedSMC, StateSMC
    from robustctl.plants import CartPole, CartPoleParams, Quadrotor
    from robustctl.plants.lagged import lagged
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [0, -1.2, 0, 0], [0, 24.5, 0, 0]])
    B = np.array([[0.0], [0.0], [1.0], [-2.3]])
    law = StateSMC.from_poles(A, B, [-2, -3, -4], k=3.0, reaching="super-twisting", k2=2.0)
    text = repr(law)
    assert len(text) < 200 and "np.float64" not in text, text
    assert text.startswith("StateSMC(C=((-1.10396, -4.39302, -1.19595, -0.954762),), A_nominal=<4x4 -1.2 .. 24.5>, "
                           "B_nominal=((0,), (0,), (1,), (-2.3,)), reaching=Reaching.SUPER_TWISTING, k=3, k2=2)")
    assert repr(StateSMC()) == "StateSMC()" and repr(CartPole()) == "CartPole()"
    assert repr(CartPole(params=CartPoleParams(M=2.0))) == "CartPole(params=CartPoleParams(M=2))"
    assert repr(ComposedSMC(lam=2.0, reaching="super-twisting", k=3.0, k2=4.0)) == \
        "ComposedSMC(reaching=Reaching.SUPER_TWISTING, lam=2, k=3, k2=4)"
    assert repr(lagged(Quadrotor(b=(0.8, 0.5, 0.7, 0.6)), tau=0.005)) == \
        "Lagged_Quadrotor(plant=Quadrotor(b=(0.8, 0.5, 0.7, 0.6)), tau=0.005)"


# ------------------------------------------------------------------ progress bars and plots (part 4)
NOTEBOOK = """
import sys, types, warnings
sys.modules["ipykernel.zmqshell"] = types.ModuleType("ipykernel.zmqshell")      # what tqdm reads as Jupyter
sys.modules["IPython"] = types.SimpleNamespace(get_ipython=lambda: types.SimpleNamespace())
sys.modules["ipywidgets"] = None                                                 # not installed
warnings.simplefilter("always")
with warnings.catch_warnings(record=True) as seen:
    exec(CODE)
print(type(tqdm(total=3, disable=True)).__module__, [str(w.message)[:19] for w in seen])
"""


def test_progress_bars_are_clean_text_in_a_notebook_without_ipywidgets():
    """tqdm.auto in a notebook without ipywidgets warns ("IProgress not found") and falls back to text;
    robustctl's bar is the text one there, with no warning."""
    run = lambda code: _run(f"CODE = {code!r}" + NOTEBOOK)       # noqa: E731
    assert run("from robustctl._progress import tqdm") == "tqdm.std []"
    assert run("from tqdm.auto import tqdm") == "tqdm.asyncio ['IProgress not found']"   # what it avoids
    assert "from .._progress import tqdm" in (ROOT / "src/robustctl/sweeps/runner.py").read_text()


def _motor_run():
    from robustctl.studies import registry
    from robustctl.studies.base import setups
    return setups(registry.get("gallery-dc-motor").build())["sign"].simulate()


def test_plot_groups_states_by_unit_with_the_reference_beside_and_the_command_apart(tmp_path):
    res = _motor_run()                                           # DC motor: theta [rad], omega [rad/s], i [A]
    assert res.units == {"theta": "rad", "omega": "rad/s", "i": "A"}
    fig = res.plot()
    assert [ax.get_ylabel() for ax in fig.axes] == ["theta [rad]", "omega [rad/s]", "command i [A]"]
    state, ref = fig.axes[0].lines
    assert (state.get_label(), ref.get_label()) == ("theta", "theta reference")
    assert state.get_linestyle() == "-" and ref.get_linestyle() == "--" and state.get_color() == ref.get_color()
    np.testing.assert_array_equal(ref.get_ydata(), res.r[0, :, 0])
    assert [ln.get_label() for ln in fig.axes[2].lines] == ["i"]              # the command alone on its axis
    zoomed = res.plot(zoom=(1.0, 1.05))
    main, side = zoomed.axes[4], zoomed.axes[5]
    assert side.get_xlim() == (1.0, 1.05) and "zoom" in side.get_title() and len(main.patches) == 1
    assert np.all((side.lines[0].get_xdata() >= 1.0) & (side.lines[0].get_xdata() <= 1.05))
    zoomed.savefig(tmp_path / "motor.png")
    assert (tmp_path / "motor.png").stat().st_size > 10_000
    assert list(res.to_xarray()["x_units"].values) == ["rad", "rad/s"]      # the plant's units by default
    assert list(res.to_xarray(units={"omega": "rpm"})["x_units"].values) == ["rad", "rpm"]
    with pytest.raises(rc.ParameterError, match="`zoom`"):
        res.plot(zoom=(3.0, 9.0))


# ------------------------------------------------------------------ divergence bounds per plant (part 5a)
def test_a_fallen_cartpole_is_diverged_not_ok():
    """No force: the pendulum falls from +-0.3 rad, swings through the hanging position and up the other side
    (theta past +-pi): DIVERGED at the first record beyond, earlier records as without the bounds."""
    from robustctl.controllers.constant import ConstantControl
    from robustctl.plants import CartPole
    kw = dict(t_final=4.0, Ts=1e-3, record_every=10)
    x0 = [[0.0, 0.0, 0.3, 0.0], [0.0, 0.0, -0.3, 0.0], [0.0, 0.0, 0.0, 0.0]]       # the last at rest upright
    res = rc.simulate(CartPole(), ConstantControl(value=(0.0,)), x0, **kw)
    free = rc.simulate(CartPole(), ConstantControl(value=(0.0,)), x0, bounds=False, **kw)
    assert free.status_counts() == {"ok": 3}
    assert np.nanmax(free.x[0, :, 2]) > math.pi and np.nanmin(free.x[1, :, 2]) < -math.pi
    assert res.status.tolist() == [1, 1, 0] and "left the plant's bounds" in res.messages()[0]
    for i in (0, 1):
        k = int(np.argmax(np.abs(free.x[i, :, 2]) > math.pi))
        assert res.t_fail[i] == free.t[k]
        np.testing.assert_array_equal(res.x[i, :k], free.x[i, :k])
        assert np.isnan(res.x[i, k:]).all() and np.isnan(res.u[i, k:]).all()
    np.testing.assert_array_equal(res.x[2], free.x[2])


def test_plants_declare_physical_bounds():
    from robustctl.plants import CartPole, CartPoleRod, DoublePendulumCrane, GantryCrane, Quadrotor
    from robustctl.plants.lagged import lagged
    lo, hi = CartPole().bounds()
    assert np.array_equal(lo, [-np.inf, -np.inf, -math.pi, -np.inf]) and hi[2] == math.pi
    assert CartPoleRod().state_bounds == {"theta": (-math.pi, math.pi)}                     # upright link
    assert GantryCrane().state_bounds == {"theta": (-math.pi / 2, math.pi / 2)}              # a taut rope
    assert DoublePendulumCrane().bounds()[1][1:3].tolist() == [math.pi / 2, math.pi / 2]
    assert np.isinf(Quadrotor().bounds()).all()                                            # none declared
    lo, hi = lagged(CartPole(), tau=0.01).bounds()
    assert lo.size == 5 and lo[2] == -math.pi and np.isinf(lo[4])
    from dataclasses import dataclass
    from typing import ClassVar

    @dataclass(frozen=True)
    class Bad(CartPole):
        state_bounds: ClassVar[dict] = {"phi": (-1.0, 1.0)}
    with pytest.raises(rc.ParameterError, match="`state_bounds` = 'phi': is not a state of Bad"):
        Bad().bounds()
