"""Sweeps: spec validation, the Parquet store, per-row errors, interruption and resume, Dask."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from robustctl.cli import main
from robustctl.errors import ParameterError
from robustctl.sweeps import load_sweep, parse_sweep, run_sweep

SMALL = """
scenario = "quadrotor-montecarlo"
samples = 120
seed = 11
chunk = 20
metrics = ["status", "settle", "peak_u1", "final_err", "success"]

[set]
t_final = 12.0
hold = 2.0

[grid]
law = ["rise"]

[random.b1]
dist = "uniform"
low = 0.3
high = 1.0

[random.b2]
dist = "uniform"
low = 0.3
high = 1.0

[random.b3]
dist = "truncnorm"
mean = 0.7
std = 0.1
low = 0.0
high = 1.0

[trajectories]
every = 50
dt = 0.5
"""


def write(tmp_path, text, name="sweep.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The small sweep, uninterrupted, here."""
    d = tmp_path_factory.mktemp("sweep")
    spec = load_sweep(write(d, SMALL))
    o = run_sweep(spec, d / "out", progress=False)
    assert o.complete and o.computed == spec.n_chunks
    return spec, o.table, d


def test_table_layout_and_manifest(reference):
    spec, table, d = reference
    assert len(table) == spec.n_rows == 120 and table["sample"].tolist() == list(range(120))
    assert list(table.columns[:4]) == ["sample", "point", "draw", "law"]
    assert table["status"].eq("ok").all() and table["error"].eq("").all()
    assert table["success"].dtype == bool and table["success"].any()
    pd.testing.assert_frame_equal(table, pd.read_parquet(d / "out" / "samples.parquet"))
    m = json.loads((d / "out" / "manifest.json").read_text())
    assert m["complete"] and m["digest"] == spec.digest and m["sweep_text"] == SMALL
    assert m["seeds"]["root"] == 11 and set(m["seeds"]["random"]) == {"b1", "b2", "b3"}
    assert len(m["chunks"]) == spec.n_chunks and all(c["elapsed_s"] >= 0 for c in m["chunks"].values())
    assert {c["worker"] for c in m["chunks"].values()} == {"local"}
    assert m["versions"]["robustctl"] and m["status_counts"] == {"ok": 120}
    tr = pd.read_parquet(d / "out" / "trajectories.parquet")
    assert sorted(tr["sample"].unique()) == [0, 50, 100]
    assert np.allclose(np.diff(tr[tr["sample"] == 0]["t"]), 0.5)


def test_rows_are_the_engine_run_of_their_sample(reference):
    """Row i is exactly what simulate gives for its plant and seed alone (no mix-up of rows)."""
    from robustctl.studies import registry
    spec, table, _ = reference
    sc = registry.get(spec.scenario)
    p = sc.resolve(spec.set)
    for i in (0, 37, 119):
        row = table.iloc[i]
        values = {"law": np.array(["rise"], dtype=object), "b4": np.array([p["b_nominal"][3]]),
                  **{k: np.array([row[k]]) for k in ("b1", "b2", "b3")}}
        metrics, res = sc.sweep.evaluate(p, values, np.array([row["seed"]], dtype=np.uint64))
        assert res.n_samples == 1
        assert metrics["peak_u1"][0] == row["peak_u1"]
        assert np.array_equal(metrics["settle"], [row["settle"]], equal_nan=True)
    # seeds: common random numbers, derived from the root seed and recorded
    from robustctl.engine.rng import derive_seeds
    assert np.array_equal(table["seed"].to_numpy(), derive_seeds(11, 120))


def test_grid_points_share_draws_and_seeds(tmp_path):
    text = SMALL.replace('law = ["rise"]', 'law = ["rise", "pid"]').replace("samples = 120", "samples = 10") \
        .replace("chunk = 20", "chunk = 7")
    spec = load_sweep(write(tmp_path, text))
    d = spec.design()
    assert spec.n_rows == 20 and spec.n_chunks == 3 and d["law"].tolist() == ["rise"] * 10 + ["pid"] * 10
    for c in ("b1", "b2", "b3", "seed", "draw"):
        assert np.array_equal(d[c][:10].to_numpy(), d[c][10:].to_numpy())
    o = run_sweep(spec, tmp_path / "out", progress=False)      # chunk 1 holds rows of both laws
    assert o.table["status"].eq("ok").all()
    assert not np.allclose(o.table["peak_u1"][:10], o.table["peak_u1"][10:])


def test_a_failing_group_is_reported_per_row(tmp_path):
    text = SMALL.replace('[grid]\nlaw = ["rise"]', '[grid]\n"rise.beta" = [[1.0, 1.0, 1.0, 1.0], [-1.0, 1.0, 1.0, 1.0]]') \
        .replace("samples = 120", "samples = 6")
    o = run_sweep(load_sweep(write(tmp_path, text)), tmp_path / "out", progress=False)
    t = o.table
    assert t["status"][:6].eq("ok").all() and t["status"][6:].eq("error").all()
    assert t["error"][6:].str.contains("beta").all() and t["peak_u1"][6:].isna().all()
    assert json.loads((tmp_path / "out" / "manifest.json").read_text())["status_counts"] == {"ok": 6, "error": 6}


def test_a_chunk_whose_every_group_fails_is_stored_and_assembled(tmp_path):
    """Chunk 0 mixes ok and failed rows, chunk 1 holds only failed ones: one dtype per column."""
    text = SMALL.replace('[grid]\nlaw = ["rise"]', '[grid]\n"rise.beta" = [[1.0, 1.0, 1.0, 1.0], [-1.0, 1.0, 1.0, 1.0]]') \
        .replace("samples = 120", "samples = 15")
    o = run_sweep(load_sweep(write(tmp_path, text)), tmp_path / "out", progress=False)
    t = o.table
    assert t["status"].tolist() == ["ok"] * 15 + ["error"] * 15
    assert str(t["success"].dtype) == "boolean" and t["success"][15:].isna().all()
    assert t["success"][:15].notna().all()


@pytest.mark.parametrize("edit, words", [
    (("samples = 120", "samples = 0"), ["samples", "0"]),
    (('scenario = "quadrotor-montecarlo"', 'scenario = "quadrotor-montecarl"'), ["scenario", "quadrotor-montecarl",
                                                                               "quadrotor-montecarlo"]),
    (("[random.b1]", "[random.b9]"), ["b9", "b1"]),
    (('dist = "truncnorm"', 'dist = "gauss"'), ["dist", "gauss", "truncnorm"]),
    (("std = 0.1", "std = -0.1"), ["random.b3.std", "-0.1"]),
    (("high = 1.0\n\n[random.b2]", "high = 0.1\n\n[random.b2]"), ["random.b1.high", "low"]),
    (('metrics = ["status",', 'metrics = ["stat",'), ["metric", "stat", "status"]),
    (("t_final = 12.0", "t_final = \"long\""), ["t_final", "number"]),
    (("[set]", "colour = 1\n[set]"), ["sweep key", "colour"]),
    (("every = 50", "every = 0"), ["trajectories.every"]),
])
def test_bad_sweep_files_name_the_field_and_write_nothing(tmp_path, capsys, edit, words):
    f = write(tmp_path, SMALL.replace(*edit))
    assert main(["sweep", str(f), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert all(w in err for w in words), err
    assert ("Fix" in err or "valid:" in err) and not (tmp_path / "out").exists()


def test_a_bad_scheduler_address_is_refused_before_anything_is_written(tmp_path, capsys):
    f = write(tmp_path, SMALL)
    for addr in ("nonsense://x:1", "tcp://localhost"):
        assert main(["sweep", str(f), "--out", str(tmp_path / "out"), "--scheduler", addr]) == 2
        assert "not a Dask scheduler address" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_missing_file(tmp_path):          # a scenario without a sweep target: tests/test_sweeps_studies.py
    with pytest.raises(ParameterError, match="does not exist"):
        load_sweep(tmp_path / "nope.toml")


def test_out_folder_of_another_sweep_is_refused(reference, tmp_path):
    spec, _, d = reference
    other = load_sweep(write(tmp_path, SMALL.replace("seed = 11", "seed = 12")))
    with pytest.raises(ParameterError, match="holds another sweep"):
        run_sweep(other, d / "out", progress=False)
    again = run_sweep(spec, d / "out", progress=False)         # the same sweep: nothing left to compute
    assert again.computed == 0 and again.kept == spec.n_chunks


def test_interrupted_sweep_resumes_to_the_same_table(reference, tmp_path):
    """Ctrl-C after chunk 2 keeps chunks 0-2; the rerun computes only the rest; same table."""
    spec, table, _ = reference
    out = tmp_path / "out"

    def stop(k):
        if k == 2:
            raise KeyboardInterrupt
    first = run_sweep(spec, out, progress=False, on_chunk=stop)
    assert first.interrupted and first.table is None and sorted(first.store.done()) == [0, 1, 2]
    assert not (out / "samples.parquet").exists()
    mtimes = {k: first.store.chunk_path(k).stat().st_mtime_ns for k in range(3)}
    second = run_sweep(spec, out, progress=False)
    assert second.kept == 3 and second.computed == spec.n_chunks - 3
    assert {k: second.store.chunk_path(k).stat().st_mtime_ns for k in range(3)} == mtimes   # not rewritten
    pd.testing.assert_frame_equal(second.table, table)
    runs = json.loads((out / "manifest.json").read_text())["runs"]
    assert [r["outcome"] for r in runs] == ["interrupted", "complete"]
    assert [r["chunks_computed"] for r in runs] == [3, spec.n_chunks - 3]


def _held(proc, k):
    """Read the sweep's stdout until it says it holds after chunk ``k`` (ROBUSTCTL_TEST_HOLD)."""
    lines = []
    for line in proc.stdout:
        lines.append(line)
        if line.strip() == f"robustctl-test: held after chunk {k}":
            return
    raise AssertionError(f"the sweep ended before chunk {k}: {''.join(lines)} {proc.stderr.read()}")


def test_ctrl_c_on_the_command_line_keeps_chunks_and_resumes(reference, tmp_path):
    """A real SIGINT to `robustctl sweep`, sent while it holds after chunk 1 (ROBUSTCTL_TEST_HOLD: no
    timing): exit 130, chunks 0-1 kept; rerun: the same table."""
    spec, table, _ = reference
    big = SMALL.replace("samples = 120", "samples = 600").replace("t_final = 12.0", "t_final = 20.0")
    f, out = write(tmp_path, big), tmp_path / "out"
    cmd = [sys.executable, "-m", "robustctl.cli", "sweep", str(f), "--out", str(out), "--no-progress"]
    # Ctrl-C as a terminal delivers it: a suite started in the background by a shell without job control
    # (`bash -c '... &'`) runs with SIGINT ignored, which a child inherits and Python keeps
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "ROBUSTCTL_TEST_HOLD": "1:-"},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    _held(proc, 1)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    kept = len(list((out / "chunks").glob("chunk-*.parquet")))
    assert kept == 2 and "rerun the same command to resume" in err
    assert not list((out / "chunks").glob(".*.tmp*")) and not (out / ".lock").exists()   # no half-written chunk
    assert subprocess.run(cmd, capture_output=True, text=True).returncode == 0
    full = pd.read_parquet(out / "samples.parquet")
    runs = json.loads((out / "manifest.json").read_text())["runs"]
    assert [r["outcome"] for r in runs] == ["interrupted", "complete"]
    assert runs[1]["chunks_kept"] == kept and runs[1]["chunks_computed"] == 30 - kept
    direct = run_sweep(load_sweep(write(tmp_path, big, "again.toml")), tmp_path / "direct", progress=False)
    pd.testing.assert_frame_equal(full, direct.table)


def test_dask_local_cluster_gives_the_identical_table(reference, tmp_path):
    distributed = pytest.importorskip("distributed")
    spec, table, _ = reference
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=40) as cluster:
        rc = main(["sweep", str(write(tmp_path, SMALL)), "--out", str(tmp_path / "out"), "--no-progress",
                   "--scheduler", cluster.scheduler_address])
        assert rc == 0
        chunks = json.loads((tmp_path / "out" / "manifest.json").read_text())["chunks"].values()
        workers = {c["worker"] for c in chunks}
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "out" / "samples.parquet"), table)
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "out" / "trajectories.parquet"),
                                  pd.read_parquet(reference[2] / "out" / "trajectories.parquet"))
    assert workers and all(w.startswith("tcp://") for w in workers)        # ran on the cluster's workers


def test_cartpole_sweep_matches_the_scenario_classification(tmp_path):
    text = """
scenario = "cartpole-robustness"
samples = 8
seed = 1
chunk = 8
[set]
t_final = 30.0
[grid]
M1 = [0.1, 2.0]
[random.M_factor]
dist = "uniform"
low = 0.8
high = 1.2
"""
    o = run_sweep(load_sweep(write(tmp_path, text)), tmp_path / "out", progress=False)
    t = o.table
    assert set(t["outcome"]) <= {"failed", "returning", "converged"}
    fell = t["status"].eq("diverged")                    # the pendulum past half a turn: the plant's bounds
    assert t["status"][~fell].eq("ok").all() and t["outcome"][fell].eq("failed").all()
    assert t[t["M1"] == 2.0]["converged"].mean() >= t[t["M1"] == 0.1]["converged"].mean()
    assert t[t["M1"] == 2.0]["converged"].all()


def test_a_worker_killed_mid_sweep_costs_only_its_chunk(reference, tmp_path):
    """SIGKILL one of two workers after the first chunk (the other chunks in flight): Dask reruns the
    lost chunk elsewhere; every chunk is stored once and the table is the local one."""
    distributed = pytest.importorskip("distributed")
    spec, table, _ = reference
    spec10 = parse_sweep({**spec.as_dict(), "chunk": 10})
    stored = []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=50) as cluster, distributed.Client(cluster) as client:
        pids = list(client.run(os.getpid).values())

        def kill_once(k):
            stored.append(k)
            if len(stored) == 1:
                os.kill(pids[0], signal.SIGKILL)
        o = run_sweep(spec10, tmp_path / "out", scheduler=cluster.scheduler_address, progress=False,
                      on_chunk=kill_once)
    assert o.complete and sorted(stored) == list(range(spec10.n_chunks))
    pd.testing.assert_frame_equal(o.table, table)


def test_shipped_sweep_files_are_valid():
    root = Path(__file__).resolve().parents[1] / "sweeps"
    specs = {p.stem: load_sweep(p) for p in sorted(root.glob("*.toml"))}
    assert specs["quadrotor-montecarlo-100k"].n_rows == 100_000
    assert specs["quadrotor-laws"].n_rows == 8000 and specs["cartpole-robustness"].n_rows == 2000
    d = specs["quadrotor-montecarlo-100k"].design()
    assert d["b1"].between(0.0, 1.0).all() and d["seed"].is_unique


def test_ctrl_c_on_dask_keeps_chunks_and_resumes_here(reference, tmp_path):
    """Interrupted while chunks run on a cluster: the stored chunks are kept and the rest of the
    sweep can finish here; the table is the same."""
    distributed = pytest.importorskip("distributed")
    spec, table, _ = reference

    def stop(k):
        raise KeyboardInterrupt
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=50) as cluster:
        first = run_sweep(spec, tmp_path / "out", scheduler=cluster.scheduler_address, progress=False, on_chunk=stop)
    assert first.interrupted and len(first.store.done()) == 1
    second = run_sweep(spec, tmp_path / "out", progress=False)
    assert second.kept == 1 and second.computed == spec.n_chunks - 1
    pd.testing.assert_frame_equal(second.table, table)


def test_a_metric_listed_twice_is_refused_before_anything_is_written(tmp_path):
    """Refused when the file is read (parquet refuses the duplicated column mid-run, as "a fault of the run")."""
    from pathlib import Path
    spec = load_sweep(Path(__file__).resolve().parents[1] / "sweeps" / "sat-vs-sign-gains.toml")
    with pytest.raises(ParameterError, match=r"`metrics` .*lists 'iae' more than once"):
        parse_sweep({**spec.as_dict(), "metrics": ["iae", "iae"]})
