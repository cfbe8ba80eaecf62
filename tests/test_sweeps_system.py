"""Sweeps of a system of your own (robustctl.sweeps.system): examples/mymotor named by import path in a sweep
file, here and on a two-worker Dask LocalCluster (identical tables), resumed, and refused before anything runs."""
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from robustctl.cli import main
from robustctl.errors import ParameterError, UnknownNameError
from robustctl.sweeps import load_sweep, parse_sweep, run_sweep

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

SMALL = """
plant = "mymotor.motor:DCMotor"
controller = "mymotor.laws:SuperTwisting"
x0 = [0.0, 0.0]
t_final = 0.3
Ts = 0.001
metrics = ["status", "iae", "peak_error", "settle", "peak_u", "success"]
samples = 6
seed = 11
chunk = 4

[controller_params]
lam = 20.0

[reference]
class = "robustctl.references.ramp_sine:RampSine"
offset = [0.0]
amplitude = [1.0]
omega = [2.0]

[simulate]
noise_std = [0.0, 20.0]

[metric_params]
tol = 0.1

[grid]
"controller.k1" = [20.0, 40.0]

[random."plant.J"]
dist = "uniform"
low = 0.007
high = 0.013

[trajectories]
every = 5
dt = 0.05
"""


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    import sys
    tmp = tmp_path_factory.mktemp("own")
    if str(EXAMPLES) not in sys.path:
        sys.path.append(str(EXAMPLES))              # mymotor importable (a package outside src/)
    (tmp / "sweep.toml").write_text(SMALL)
    spec = load_sweep(tmp / "sweep.toml")
    o = run_sweep(spec, tmp / "out", progress=False)
    return spec, o.table, tmp


def test_own_system_sweeps_from_a_file(local):
    import robustctl as rc
    from robustctl.references.ramp_sine import RampSine
    spec, table, _ = local
    assert spec.scenario == "DCMotor + SuperTwisting" and spec.n_rows == 12 and spec.n_chunks == 3
    assert list(table.columns[:6]) == ["sample", "point", "draw", "controller.k1", "plant.J", "seed"]
    assert (table["status"] == "ok").all()
    a, b = table[table.point == 0], table[table.point == 1]
    np.testing.assert_array_equal(a["plant.J"].to_numpy(), b["plant.J"].to_numpy())      # common random numbers
    np.testing.assert_array_equal(a["seed"].to_numpy(), b["seed"].to_numpy())
    assert (b["iae"].to_numpy() != a["iae"].to_numpy()).all()
    # row 7 recomputed alone from its own inputs (plant.J, controller.k1, seed): the same metrics
    import mymotor
    row = table.iloc[7]
    res = rc.simulate(mymotor.DCMotor(J=float(row["plant.J"])), mymotor.SuperTwisting(k1=float(row["controller.k1"])),
                      [0.0, 0.0], t_final=0.3, Ts=1e-3, reference=RampSine(offset=(0.0,), amplitude=(1.0,),
                                                                          omega=(2.0,)),
                      noise=rc.GaussianNoise(std=(0.0, 20.0)), seeds=[int(row["seed"])])
    from robustctl.analysis import metrics
    assert np.isclose(row["iae"], metrics.iae(res.t, np.abs(res.error())).sum(-1)[0], rtol=0, atol=0)


def test_two_worker_dask_cluster_gives_the_identical_table(local, tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    spec, table, tmp = local
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(EXAMPLES), os.environ.get("PYTHONPATH", "")]))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=40) as cluster:
        o = run_sweep(spec, tmp_path / "out", scheduler=cluster.scheduler_address, progress=False)
    pd.testing.assert_frame_equal(o.table, table)
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "out" / "trajectories.parquet"),
                                  pd.read_parquet(tmp / "out" / "trajectories.parquet"))
    workers = {c["worker"] for c in o.store.manifest["chunks"].values()}
    assert workers and all(w.startswith("tcp://") for w in workers)


def test_resume_recomputes_only_a_missing_chunk(local, tmp_path):
    import shutil
    spec, table, tmp = local
    shutil.copytree(tmp / "out", tmp_path / "out")
    (tmp_path / "out" / "chunks" / "chunk-00001.parquet").unlink()
    o = run_sweep(parse_sweep(spec.as_dict()), tmp_path / "out", progress=False)
    assert (o.computed, o.kept) == (1, 2)
    pd.testing.assert_frame_equal(o.table, table)


def _spec(**changes):
    import tomllib
    data = tomllib.loads(SMALL)
    for k, v in changes.items():
        if v is None:
            data.pop(k)
        else:
            data[k] = v
    return parse_sweep(data, source=str(EXAMPLES / "x.toml"))


@pytest.mark.parametrize("changes, match", [
    ({"controller": "mymotor.laws:SuperTwistng"}, "did you mean 'SuperTwisting'"),
    ({"controller": "mymotor.motor:DCMotor"}, "is not a Controller class"),
    ({"plant": "nopkg.motor:DCMotor"}, "module 'nopkg' is not found"),
    ({"metrics": ["status", "overshoot"]}, "unknown metric 'overshoot'"),
    ({"metric_set": "fast"}, "unknown metric_set 'fast'"),
    ({"grid": {"controller": ["mymotor.laws:SuperTwisting", "mymotor.laws:Twisting"]}}, "'Twisting'"),
    ({"grid": {"controller.kk": [1.0]}}, "neither a field of the plant or law"),
    ({"grid": {"controller.k1": ["fast"]}}, "grid.controller.k1"),
    ({"controller_params": {"k3": 1.0}}, "field of SuperTwisting 'k3'"),
    ({"reference": None, "metric_set": "tracking"}, "needs a \\[reference\\]"),
    ({"Ts": None}, "`Ts` is missing"),
    ({"simulate": {"substep": 2}}, "unknown simulate key 'substep'"),
    ({"scenario": "quadrotor-montecarlo"}, "describe a system of your own"),
])
def test_bad_names_are_errors_before_anything_runs(changes, match):
    with pytest.raises((ParameterError, UnknownNameError), match=match):
        _spec(**changes)


def test_cli_dry_run_and_the_example_file(tmp_path, capsys):
    assert main(["sweep", str(EXAMPLES / "mymotor_sweep.toml"), "--out", str(tmp_path / "o"), "--dry-run"]) == 0
    assert "DCMotor + SuperTwisting, 400 samples in 4 chunks" in capsys.readouterr().out
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL.replace('"mymotor.laws:SuperTwisting"', '"mymotor.laws:Nope"'))
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o2")]) == 2
    assert not (tmp_path / "o2").exists()
