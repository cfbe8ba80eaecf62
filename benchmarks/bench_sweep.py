"""A sweep here and on a Dask LocalCluster: rates, and whether the two tables are identical.

    python benchmarks/bench_sweep.py sweeps/quadrotor-montecarlo-100k.toml --workers 2

Runs ``robustctl sweep FILE --out LOCAL`` (resumes: a finished folder costs nothing), then starts a
``LocalCluster`` with ``--workers`` worker processes (one thread each, numba on one thread each)
and runs the same command with ``--scheduler`` into CLUSTER, then compares the two
``samples.parquet`` tables cell for cell and prints the rate of each run (samples / wall second,
from the manifests). Compare rates from one run only: the machines are shared.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import pandas as pd


def sweep(file, out, *extra):
    cmd = [sys.executable, "-m", "robustctl.cli", "sweep", str(file), "--out", str(out), *extra]
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)
    m = json.loads((Path(out) / "manifest.json").read_text())
    computed = [r for r in m["runs"] if r["chunks_computed"]]
    wall = sum(r["wall_s"] for r in computed)
    rows = sum(c["rows"][1] - c["rows"][0] for c in m["chunks"].values())
    return m, wall, rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--local-out", default=None)
    ap.add_argument("--cluster-out", default=None)
    a = ap.parse_args()
    stem = Path(a.file).stem
    local = Path(a.local_out or f"results/sweeps/{stem}")
    cluster_out = Path(a.cluster_out or f"results/sweeps/{stem}-cluster")
    _, wall_l, rows = sweep(a.file, local, "--no-progress")
    from distributed import LocalCluster
    with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                      env={"NUMBA_NUM_THREADS": "1"}) as cluster:
        _, wall_c, _ = sweep(a.file, cluster_out, "--scheduler", cluster.scheduler_address)
    t_l, t_c = pd.read_parquet(local / "samples.parquet"), pd.read_parquet(cluster_out / "samples.parquet")
    try:
        pd.testing.assert_frame_equal(t_l, t_c)
        same = "identical (every cell, dtypes, order)"
    except AssertionError as e:
        same = f"DIFFERENT: {e}"
    print(f"\n{rows} samples; here: {wall_l:.1f} s wall ({rows / wall_l:.1f} samples/s); "
          f"LocalCluster x{a.workers}: {wall_c:.1f} s ({rows / wall_c:.1f} samples/s); "
          f"ratio {wall_c / wall_l:.2f}\ntables: {same}")
    return 0 if same.startswith("identical") else 1


if __name__ == "__main__":
    sys.exit(main())
