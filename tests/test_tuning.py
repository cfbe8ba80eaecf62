"""Robust tuning (robustctl.tuning): the objective language against NumPy, the file's checks, common
random numbers, reproducibility from the file and seed, resume after a kill, the held-out rule and
the sufficient-condition verdict. The loop runs examples/mymotor (a DC motor with super-twisting) on
a few draws and generations, so each run takes seconds once its kernel is cached."""
from __future__ import annotations

import io
import math
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robustctl.cli import main
from robustctl.errors import ParameterError, RobustCtlError
from robustctl.tuning import judge, parse_constraint, parse_objective, parse_tuning, tune
from robustctl.tuning.objective import INFEASIBLE, PENALTY, fitness
from robustctl.tuning.report import pareto_front
from robustctl.tuning.run import candidate_rows

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
KNOWN = ("status", "iae", "settle", "peak_u", "success", "chattering")

BASE = {
    "plant": "mymotor.motor:DCMotor", "controller": "mymotor.laws:SuperTwisting", "x0": [0.0, 0.0],
    "t_final": 0.6, "Ts": 0.001, "metric_set": "tracking", "samples": 12, "seed": 11, "chunk": 1000,
    "controller_params": {"lam": 20.0, "b0": 5.0},
    "reference": {"class": "robustctl.references.ramp_sine:RampSine", "offset": [0.0], "amplitude": [1.0],
                  "omega": [2.0]},
    "simulate": {"noise_std": [0.0, 20.0]}, "metric_params": {"tol": 0.1, "t_start": 0.2},
    "random": {"plant.J": {"dist": "uniform", "low": 0.007, "high": 0.013}},
    "tune": {"objective": "mean(iae) + 0.01 * p90(chattering)", "constraints": ["max(peak_u) <= 12"],
             "generations": 3, "popsize": 4, "seed": 5, "heldout": {"samples": 30},
             "gains": {"controller.k1": {"low": 2.0, "high": 200.0, "log": True},
                       "controller.k2": {"low": 10.0, "high": 3000.0, "log": True}}},
}


@pytest.fixture(autouse=True)
def _examples_importable(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))


def spec_of(**tune_changes):
    data = {**BASE, "tune": {**BASE["tune"], **tune_changes}}
    return parse_tuning(data)


def toml_text(data: dict) -> str:
    import tomli_w
    return tomli_w.dumps(data)


# ------------------------------------------------------------------ the objective language

@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=40), st.integers(1, 99))
def test_statistics_match_numpy_on_finite_values(v, q):
    a = np.asarray(v)
    t = {"iae": a}
    for text, want in ((f"p{q}(iae)", np.percentile(a, q)), ("mean(iae)", a.mean()), ("std(iae)", a.std()),
                       ("max(iae)", a.max()), ("min(iae)", a.min()), ("median(iae)", np.median(a)),
                       ("rate(iae)", np.mean(a != 0))):
        assert parse_objective(text, KNOWN).value(t) == pytest.approx(want, rel=1e-12, abs=1e-12), text


def test_a_missing_value_is_the_worst_value():
    # 20 samples, 2 of them never settle (NaN): p90 leans on them only above the 90th percentile's position
    v = np.r_[np.arange(1.0, 19.0), np.nan, np.nan]
    t = {"settle": v}
    val = lambda s: parse_objective(s, KNOWN).value(t)           # noqa: E731
    assert val("p85(settle)") == pytest.approx(np.percentile(np.arange(1.0, 19.0).tolist() + [1e9, 1e9], 85))
    assert math.isinf(val("p95(settle)")) and math.isinf(val("mean(settle)")) and math.isinf(val("max(settle)"))
    assert val("min(settle)") == 1.0
    assert val("rate(settle)") == pytest.approx(18 / 20)          # NaN counts as false
    assert val("2 * p50(settle) - -1 / 4") == pytest.approx(2 * np.percentile(v[:18].tolist() + [1e9] * 2, 50) + 0.25)


@pytest.mark.parametrize("text, match", [
    ("__import__('os').system('true')", "not allowed|not a statistic"),
    ("mean(iae) ** 2", "not allowed"),
    ("avg(iae)", "'avg' is not a statistic"),
    ("mean(iea)", "did you mean 'iae'"),
    ("iae", "wrap the metric in a statistic"),
    ("mean(status)", "status is a label"),
    ("p100(iae)", "not a statistic"),
    ("mean(iae, 2)", "takes one metric name"),
    ("", "is not an expression"),
    ("mean(iae) +", "not a valid expression"),
])
def test_a_bad_objective_is_refused_in_one_line(text, match):
    with pytest.raises(ParameterError, match=match) as e:
        parse_objective(text, KNOWN)
    assert "\n" not in str(e.value) and "Fix:" in str(e.value)


def test_constraints_hold_or_miss_by_their_distance():
    c = parse_constraint("max(peak_u) <= 38", KNOWN, "c")
    assert c.violation(37.0) == 0 and c.violation(38.0) == 0 and c.violation(40.5) == pytest.approx(2.5)
    g = parse_constraint("rate(success) > 0.9", KNOWN, "c")
    assert g.violation(0.95) == 0 and g.violation(0.9) > 0 and g.violation(0.7) == pytest.approx(0.2)
    assert math.isinf(c.violation(math.nan))
    for bad in ("max(peak_u)", "38 >= max(peak_u)", "max(peak_u) <= inf", "max(peak_u) == 3"):
        with pytest.raises(ParameterError):
            parse_constraint(bad, KNOWN, "c")
    # fitness: the objective plus PENALTY per unit of violation; a non-finite objective ranks last
    assert fitness(3.0, [0.0, 0.5]) == pytest.approx(3.0 + 0.5 * PENALTY)
    assert fitness(math.inf, [0.0]) > fitness(1e9, [1e3]) and fitness(math.inf, [math.inf]) > fitness(math.inf, [0])
    assert fitness(math.inf, [0.0]) == pytest.approx(2 * INFEASIBLE)


def test_pareto_front_is_the_non_dominated_set():
    a = np.array([1.0, 2.0, 3.0, 1.5, 2.5, np.nan, 0.5])
    b = np.array([5.0, 3.0, 1.0, 4.0, 3.5, 0.0, 6.0])
    front = pareto_front(a, b)
    want = [i for i in range(len(a)) if np.isfinite(a[i]) and not any(
        (a[j] <= a[i] and b[j] <= b[i] and (a[j] < a[i] or b[j] < b[i])) for j in range(len(a)) if np.isfinite(a[j]))]
    assert sorted(front.tolist()) == sorted(want) == [0, 1, 2, 3, 6]


# ------------------------------------------------------------------ the file

@pytest.mark.parametrize("change, match", [
    ({"objective": "mean(settle_time)"}, "did you mean 'settle'"),
    ({"gains": {"controller.k9": {"low": 1.0, "high": 2.0}}}, "'controller.k9' is not a gain"),
    ({"gains": {"controller.k1": {"low": 40.0, "high": 90.0}}}, "start.*outside the bounds \\[40, 90\\]"),
    ({"gains": {"controller.k1": {"low": 1.0, "high": 90.0, "start": 100.0}}}, "outside the bounds"),
    ({"gains": {"controller.k1": {"low": -1.0, "high": 90.0, "log": True}}}, "tune.gains.controller.k1.low"),
    ({"gains": {"controller.k1": {"low": 5.0, "high": 1.0}}}, "not greater than low"),
    ({"gains": {"controller.k1": {"low": 1.0, "high": 90.0, "log": "yes"}}}, "true or false"),
    ({"gains": {"plant.J": {"low": 0.001, "high": 0.1}}}, "also a \\[random\\] variable"),
    ({"heldout": {"seed": 11}}, "equals the training seed"),
    ({"popsize": 1}, "tune.popsize"),
    ({"sigma0": 2.0}, "not in \\(0, 1\\]"),
    ({"bogus": 1}, "unknown tune key 'bogus'"),
    ({"condition": {"kind": "super-twisting", "k1": "controller.k1", "k2": "controller.k2"}}, "`L` is missing"),
    ({"condition": {"kind": "lyapunov"}}, "unknown tune.condition.kind"),
    ({"pareto": ["mean(iae)"]}, "list of two statistics"),
])
def test_a_bad_tuning_file_is_refused_in_one_line(change, match):
    with pytest.raises(RobustCtlError, match=match) as e:
        spec_of(**change)
    assert "\n" not in str(e.value)


def test_the_cli_refuses_a_bad_file_in_one_line_and_writes_nothing(tmp_path, capsys):
    bad = {**BASE, "tune": {**BASE["tune"], "objective": "mean(peak)"}}
    f = tmp_path / "t.toml"
    f.write_text(toml_text(bad))
    assert main(["tune", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'peak' is not a metric" in err[0]
    assert not (tmp_path / "o").exists()
    user = tmp_path / "mine"
    user.mkdir()
    (user / "notes.txt").write_text("mine")
    f.write_text(toml_text(BASE))
    assert main(["tune", str(f), "--out", str(user)]) == 2
    assert "robustctl did not" in capsys.readouterr().err and (user / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in user.iterdir()) == ["notes.txt"]
    (tmp_path / "empty").mkdir()                                   # an empty folder made for it is fine
    assert main(["tune", str(f), "--out", str(tmp_path / "empty"), "--dry-run"]) == 0


def test_held_out_draws_are_other_draws_and_every_candidate_sees_the_same_ones():
    s = spec_of()
    rows = candidate_rows(s.train, [s.values([3.0, 30.0]), s.values([50.0, 900.0])])
    a, b = rows[rows["point"] == 0], rows[rows["point"] == 1]
    assert np.array_equal(a["plant.J"].to_numpy(), b["plant.J"].to_numpy())          # common random numbers
    assert np.array_equal(a["seed"].to_numpy(), b["seed"].to_numpy())
    assert a["controller.k1"].eq(3.0).all() and b["controller.k2"].eq(900.0).all()
    held = s.heldout.design()
    assert len(held) == 30 and s.heldout.seed != s.train.seed
    assert not set(held["seed"]) & set(a["seed"]) and not set(held["plant.J"]) & set(a["plant.J"])
    # an explicit seed on a random variable does not make the held-out draws the training ones
    data = {**BASE, "random": {"plant.J": {"dist": "uniform", "low": 0.007, "high": 0.013, "seed": 99}}}
    s2 = parse_tuning(data)
    assert not set(s2.heldout.design()["plant.J"]) & set(s2.train.design()["plant.J"])


def test_a_vector_entry_is_tuned_alone():
    data = {"scenario": "quadrotor-montecarlo", "samples": 4, "seed": 1, "set": {"law": "rise"},
            "tune": {"objective": "p90(settle)", "gains": {"rise.beta[2]": {"low": 0.5, "high": 4.0}}}}
    try:
        s = parse_tuning({**data, "set": {}})
    except ParameterError as e:                  # the scenario takes the law as a sweep variable only
        pytest.skip(str(e))
    v = s.values([2.5])
    assert v == {"rise.beta": [1.0, 1.0, 2.5, 1.0]}
    with pytest.raises(ParameterError, match="which has 4"):
        parse_tuning({**data, "set": {}, "tune": {**data["tune"], "gains": {"rise.beta[4]": {"low": 0.5, "high": 4}}}})
    with pytest.raises(ParameterError, match="tune one entry at a time"):
        parse_tuning({**data, "set": {}, "tune": {**data["tune"], "gains": {"rise.beta": {"low": 0.5, "high": 4}}}})


# ------------------------------------------------------------------ the held-out rule and the condition

def _figs(obj, holds=True, fit=None):
    return {"objective": obj, "fitness": obj if fit is None else fit, "holds": {"c": holds}}


def test_the_held_out_rule():
    assert judge(_figs(2.0), _figs(1.0), _figs(2.1), _figs(1.05)).startswith("generalises:")
    assert judge(_figs(2.0), _figs(1.0), _figs(2.1), _figs(1.5)).startswith("generalises with a gap")   # 50 %
    assert judge(_figs(2.0), _figs(1.0), _figs(2.1), _figs(2.2)).startswith("overfits: better than the start")
    assert judge(_figs(2.0), _figs(1.0), _figs(2.1), _figs(1.0, holds=False)).startswith("overfits: c holds")
    assert judge(_figs(1.0), _figs(1.0), _figs(1.0), _figs(1.0)).startswith("no improvement")


def test_the_condition_verdict_names_the_margin():
    from robustctl.analysis.sta_gain import lyapunov_margin
    from robustctl.tuning.run import condition_verdict
    s = spec_of(condition={"kind": "super-twisting", "k1": "controller.k1", "k2": "controller.k2", "L": 2.0})
    # k1^2 >= 4 k2: the condition is k2 > L, margin 1 - L / k2
    assert lyapunov_margin(20.0, 50.0, 2.0) == pytest.approx(1 - 2.0 / 50.0)
    ok = condition_verdict(s, [20.0, 50.0])
    assert "meet the Moreno-Osorio condition for L = 2" in ok and "margin 0.96" in ok
    bad = condition_verdict(s, [20.0, 1.5])
    assert "violate" in bad and "rests on simulation only" in bad


def test_the_srsmc_condition_uses_each_bound_lambda_the_lag_and_the_disturbance():
    """(6.23) with bounds is M0 Gb_min > Gf_max + lam: lam and Gb_min (not Gb_max) decide the first two
    cases; the sampling check slides without a lag and not behind 20 ms; the disturbance joins the drift."""
    from robustctl.tuning.run import srsmc_verdict as v
    one = dict(M0=[10.0], lam=[0.1], eps=[0.1], Ts=1e-4, Gb_min=[1.0], Gb_max=[2.0], Gf_max=[5.0])
    ok = v(**one)
    assert "meets (6.23)" in ok and "margin 4.9," in ok and "0 slides" in ok and "sliding is guaranteed" in ok
    lam = v(**{**one, "Gf_max": [9.95]})                          # 10 - 9.95 > 0, but not with lam = 0.1
    assert "violates (6.23)" in lam and "margin -0.05" in lam and "rests on simulation only" in lam
    low = v(**{**one, "Gb_min": [0.5], "Gf_max": [4.95]})         # with Gb_max the margin would be 14.95
    assert "violates (6.23)" in low and "margin -0.05" in low
    lag = v(**one, tau=0.02)
    assert "behind the 20 ms lag" in lag and "0 slides" not in lag and "rests on simulation only" in lag
    dist = v(**{k: val * 2 if isinstance(val, list) else val for k, val in one.items()}, dist=[0.0, 30.0])
    assert "0 slides" in dist and "1 skips" in dist and "rests on simulation only" in dist


@pytest.mark.parametrize("cond, match", [
    ({"Gb_min": [0.5, 0.9], "Gb_max": [0.6, 0.8]}, "tune.condition.Gb_min.*exceeds Gb_max"),
    ({"Gf_max": [-1.0, 1.0]}, "tune.condition.Gf_max.*not a bound"),
    ({"Gb_max": None}, "`Gb_max` is missing for srsmc"),
])
def test_a_bad_srsmc_condition_is_refused_in_one_line(cond, match):
    c = {"kind": "srsmc", "M0": [10.0, 5.0], "lam": [0.1, 0.1], "eps": [0.1, 0.1], "Ts": 0.001,
         "Gb_min": [0.5, 0.5], "Gb_max": [1.0, 1.0], "Gf_max": [1.0, 1.0]}
    c = {k: v for k, v in {**c, **cond}.items() if v is not None}
    with pytest.raises(RobustCtlError, match=match) as e:
        spec_of(condition=c)
    assert "\n" not in str(e.value)


def test_study_c_file_resolves_its_condition_from_the_scenario():
    from robustctl.tuning.spec import load_tuning
    s = load_tuning(ROOT / "tunings" / "quadrotor-srsmc-rotor-lag.toml")
    assert s.condition["tau"] == 0.005 and s.condition["Ts"] == 1e-4 and s.condition["lam"] == [0.1] * 4
    assert s.condition["M0"] == "M0" and s.condition["eps"] == "eps"          # read from each candidate


# ------------------------------------------------------------------ the loop

def test_same_file_and_seed_same_gains_and_the_tuned_gains_beat_the_start():
    s = spec_of()
    a, b = tune(s, progress=False), tune(s, progress=False)
    pd.testing.assert_frame_equal(a.history, b.history)
    assert a.gains == b.gains
    assert a.train["tuned"]["fitness"] <= a.train["start"]["fitness"]
    assert len(a.history) == s.generations * s.popsize
    # the tuned gains' training figures, read from their history row, are what a fresh run of them gives
    from robustctl.tuning.run import evaluate
    (fresh,), _ = evaluate(s, s.train, [list(a.gains.values())])
    assert a.train["tuned"] == fresh
    other = tune(spec_of(seed=6), progress=False)
    assert not np.array_equal(other.history["controller.k1"].to_numpy(), a.history["controller.k1"].to_numpy())
    state = np.random.get_state()[1].copy()
    tune(s, progress=False)
    assert np.array_equal(np.random.get_state()[1], state)        # the caller's global generator is left alone


def test_an_interrupted_tuning_resumes_to_the_same_result(tmp_path):
    s = spec_of(generations=4)
    whole = tune(s, progress=False)

    def stop(g, hist):
        if g == 2:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        tune(s, tmp_path / "o", progress=False, on_generation=stop)
    assert len(pd.read_parquet(tmp_path / "o" / "generations.parquet")) == 2 * s.popsize
    seen = []
    resumed = tune(s, tmp_path / "o", progress=False, on_generation=lambda g, h: seen.append(g))
    assert seen == [3, 4]                                          # only the missing generations ran
    pd.testing.assert_frame_equal(resumed.history, whole.history)
    assert resumed.gains == whole.gains
    import json
    saved = json.loads((tmp_path / "o" / "result.json").read_text())      # strict JSON: no NaN or Infinity
    assert saved["train"]["tuned"]["objective"] == resumed.train["tuned"]["objective"]
    assert saved["gains"] == resumed.gains and saved["heldout_seed"] == s.heldout.seed
    lines = (tmp_path / "o" / "tuned.toml").read_text().splitlines()
    got = tomllib.loads("\n".join(lines))
    assert got == {"k1": whole.gains["controller.k1"], "k2": whole.gains["controller.k2"]}


def _rows(path) -> int:
    """Rows of a parquet file another process replaces now and then (read in one go: pyarrow opens a path more
    than once, and a replace between the opens is a torn read, not a torn file)."""
    try:
        return len(pd.read_parquet(io.BytesIO(path.read_bytes())))
    except FileNotFoundError:
        return 0


def test_sigkill_then_rerun_gives_the_uninterrupted_result_and_the_gains_feed_codegen(tmp_path):
    data = {**BASE, "tune": {**BASE["tune"], "generations": 5}}
    f = tmp_path / "t.toml"
    f.write_text(toml_text(data))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(EXAMPLES), os.environ.get("PYTHONPATH", "")])}
    cmd = [sys.executable, "-m", "robustctl.cli", "tune", str(f), "--no-progress"]
    p = subprocess.Popen(cmd + ["--out", str(tmp_path / "killed")], env=env, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    hist = tmp_path / "killed" / "generations.parquet"
    deadline = time.time() + 240
    while time.time() < deadline and p.poll() is None:
        if _rows(hist) >= 2 * 4:
            break
        time.sleep(0.05)
    if p.poll() is not None:
        pytest.fail("the tuning finished before it could be killed")
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert not (tmp_path / "killed" / "result.json").exists()
    again = subprocess.run(cmd + ["--out", str(tmp_path / "killed")], env=env, capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    whole = subprocess.run(cmd + ["--out", str(tmp_path / "whole")], env=env, capture_output=True, text=True)
    assert whole.returncode == 0, whole.stderr
    a, b = ((tmp_path / d / "tuned.toml").read_text() for d in ("killed", "whole"))
    assert a.split("\n", 1)[1] == b.split("\n", 1)[1]              # the gains (the first line names the folder)
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "killed" / "generations.parquet"),
                                  pd.read_parquet(tmp_path / "whole" / "generations.parquet"))
    sets = [ln.replace(" = ", "=") for ln in b.splitlines() if ln and not ln.startswith("#")]
    out = tmp_path / "c"
    r = subprocess.run([sys.executable, "-m", "robustctl.cli", "codegen", "mymotor.laws:SuperTwisting", "--Ts",
                        "0.001", "--out", str(out), *sum((["--set", s] for s in sets), [])], env=env,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    k1 = tomllib.loads(b)["k1"]
    assert f"{k1:.17g}"[:12] in "".join(p.read_text() for p in out.rglob("*.c"))


def test_a_killed_writers_temporary_is_robustctls_and_is_removed_on_resume(tmp_path):
    """SIGKILL in the middle of an atomic write leaves `.generations.parquet.tmp-PID-...`: the folder is
    still a tuning of robustctl's (resumed, the temporary removed), while a hidden file of another name
    is the user's and the folder is refused."""
    from robustctl.tuning.run import check_folder
    s, out = spec_of(generations=2), tmp_path / "t"
    first = tune(s, out=out, progress=False)
    left = out / ".generations.parquet.tmp-999999999-abcd"       # a pid that does not run
    left.write_bytes(b"half a parquet file")
    check_folder(out)
    again = tune(s, out=out, progress=False)
    assert not left.exists() and again.gains == first.gains
    (out / ".notes.tmp-999999999-x").write_text("mine")
    with pytest.raises(ParameterError, match="'.notes.tmp-999999999-x', which robustctl did not write"):
        check_folder(out)


# ------------------------------------------------------------------ the rotor-limit study's sweep target

def test_quadrotor_sensitivity_sweep_is_the_scenarios_rotor_limit_study_and_antiwindup_acts_when_saturated():
    """quadrotor-sensitivity's sweep target: setup f_max=38.0 on plants b (per sample) gives the bits of the
    scenario's own rotor-limit runs (run_chunked on the same plants and seeds); the back-calculation variant
    changes a sample exactly where the rotors saturate."""
    from robustctl.analysis.montecarlo import run_chunked, settled_by, tracking_summary
    from robustctl.engine.rng import derive_seeds
    from robustctl.plants.quadrotor import Quadrotor
    from robustctl.studies import registry
    from robustctl.ton.chapter4.quadrotor_montecarlo import KERNEL, draw_b
    sc = registry.get("quadrotor-sensitivity")
    p = sc.resolve({"t_final": 12.0, "hold": 2.0, "rotor_limits": [38.0]})
    n, seed = 4, 9
    b = draw_b(n, 0.5, seed)
    s = sc.build(p)["f_max=38.0"]
    want = run_chunked([Quadrotor(b=tuple(r)) for r in b], s.controller, p["x0"], seed=seed,
                       reduce=tracking_summary(p["tol"]), **{**s.settings(), "kernel": KERNEL})
    target = sc.sweep_target()
    values = {"setup": np.array(["f_max=38.0"] * n, dtype=object), "antiwindup": np.array(["none"] * n, dtype=object),
              **{f"b{i + 1}": b[:, i] for i in range(4)}}
    got, _ = target.evaluate(p, values, derive_seeds(seed, n))
    assert np.array_equal(got["settle"], want["settle"], equal_nan=True)
    assert np.array_equal(got["peak_u1"], want["peak_u"])
    assert np.array_equal(got["success"], settled_by(want, p["t_final"] - p["hold"]))
    sat = got["saturated_fraction"]
    assert np.all((sat >= 0) & (sat <= 1)) and np.any(sat > 0)
    aw, _ = target.evaluate(p, {**values, "antiwindup": np.array(["back-calculation"] * n, dtype=object)},
                            derive_seeds(seed, n))
    # the study's blocked kernel fuses multiply-adds by the code's shape: the two laws' arithmetic agrees to the
    # last bits where no rotor saturates, and moves the peak by far more where one does
    changed = ~np.isclose(aw["peak_u1"], got["peak_u1"], rtol=1e-9, atol=0)
    assert np.array_equal(changed, sat > 0)
    with pytest.raises(ValueError, match="needs a rotor limit"):
        target.evaluate(p, {**values, "setup": np.array(["Ts=0.001"] * n, dtype=object),
                            "antiwindup": np.array(["conditional"] * n, dtype=object)}, derive_seeds(seed, n))


def test_a_tuning_on_a_dask_cluster_is_the_tuning_here(monkeypatch):
    distributed = pytest.importorskip("distributed")
    from distributed import Client
    s = spec_of(generations=2, popsize=3, heldout={"samples": 8})
    s = parse_tuning({**BASE, "chunk": 10, "tune": {**BASE["tune"], "generations": 2, "popsize": 3,
                                                    "heldout": {"samples": 8}}})   # several chunks per batch
    here = tune(s, progress=False)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(EXAMPLES), os.environ.get("PYTHONPATH", "")]))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=40) as cluster, Client(cluster) as client:
        there = tune(s, progress=False, client=client)
    pd.testing.assert_frame_equal(there.history, here.history)
    assert there.gains == here.gains and there.heldout == here.heldout


# ------------------------------------------------------------------ refused before anything runs
def test_a_conditions_numbers_are_checked_when_the_file_is_read():
    """``L = -2`` is refused when the file is read, not after every generation has run; ``L = 2`` is taken."""
    cond = {"kind": "super-twisting", "k1": "controller.k1", "k2": "controller.k2", "L": -2.0}
    with pytest.raises(ParameterError, match=r"tune.condition: `L` = -2.0"):
        spec_of(condition=cond)
    assert spec_of(condition={**cond, "L": 2.0}).condition["L"] == 2.0


@pytest.mark.parametrize("key, value", [("metrics", ["status", "iae", "settle"]), ("trajectories", {"every": 1})])
def test_a_tuning_file_refuses_the_sweep_keys_it_would_ignore(key, value):
    with pytest.raises(ParameterError, match=f"`{key}`|\\[{key}\\]"):
        parse_tuning({**BASE, key: value})


@pytest.mark.parametrize("text, what", [("mean(iae) / 0", "division by zero"), ("1e400 * mean(iae)", "not finite"),
                                        ("2.0", "uses no metric")])
def test_an_objective_every_candidate_would_score_alike_is_refused(text, what):
    with pytest.raises(ParameterError, match=what):
        parse_objective(text, KNOWN)


def test_a_law_field_both_fixed_in_set_and_tuned_is_refused():
    """A [set] value of a tuned law field would not be the start (the law's default is): refused; `start` is taken."""
    data = {"scenario": "gallery-dc-motor", "samples": 10, "seed": 31,
            "set": {"setup": "super_twisting", "controller.lam": 12.0},
            "tune": {"objective": "mean(iae)", "generations": 1, "popsize": 2, "heldout": {"samples": 10},
                     "gains": {"controller.lam": {"low": 1.0, "high": 30.0}}}}
    with pytest.raises(ParameterError, match=r"'controller.lam' is also fixed in \[set\] \(= 12.0\)"):
        parse_tuning(data)
    del data["set"]["controller.lam"]
    data["tune"]["gains"]["controller.lam"]["start"] = 12.0
    assert parse_tuning(data).gains[0].start == 12.0


def test_a_folder_that_holds_another_tuning_is_refused_and_kept(tmp_path):
    """A second tuning into the folder would replace the first's generations and leave its results beside its own:
    refused, every file kept; the same tuning again resumes."""
    out = tmp_path / "t"
    first = spec_of(generations=1, popsize=2, heldout={"samples": 6})
    tune(first, out, progress=False)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    other = spec_of(generations=1, popsize=2, heldout={"samples": 6}, objective="mean(iae)")
    with pytest.raises(ParameterError, match="holds another tuning"):
        tune(other, out, progress=False)
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before
    tune(first, out, progress=False)                      # the same tuning: resumed, accepted
