#!/usr/bin/env python3
"""Benchmark: the blocked kernel's C build with a substep's private buffers in the lane loops' locals
(``cblocked.PRIVATE``, the default) against the same module translated with every buffer in the block,
on the Chapter 4 Monte Carlo, one thread, alternating in one process (a shared machine moves both alike).

    python benchmarks/bench_private.py [--n 1024] [--t-final 20] [--rounds 5] [--noise 0]

Prints, per translation, M sample-steps per CPU second of each round, the best and the median, and the
ratio of the medians; checks first that both give the same bits. Ends with one JSON line.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import robustctl as rc  # noqa: E402
from robustctl.controllers.rise_quadrotor import RiseQuadrotor  # noqa: E402
from robustctl.engine import cblocked  # noqa: E402
from robustctl.plants.quadrotor import Quadrotor  # noqa: E402
from robustctl.references.ramp_sine import quadrotor_trajectory  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--t-final", type=float, default=20.0)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--noise", type=int, default=0)
    a = ap.parse_args(argv)
    b = np.random.default_rng(12345).uniform(0.5, 1.0, (a.n, 4))
    plants = [Quadrotor(b=tuple(row)) for row in b]
    x0 = [0, .1, .1, .1, 0, 0, 0, 0]
    kw = dict(t_final=a.t_final, Ts=1e-3, reference=quadrotor_trajectory(), record_every=int(a.t_final * 1000) // 3,
              seed=12345, kernel="blocked", noise=rc.GaussianNoise(std=(1.0, 0.5, 0.5, 0.5) if a.noise else 0.0))
    modes = {"private": True, "block": False}
    first = {}
    for name, flag in modes.items():            # compile (or load) both; the same bits
        cblocked.PRIVATE = flag
        r = rc.simulate(plants[:64], RiseQuadrotor(), x0, **{**kw, "t_final": 0.5, "record_every": 1})
        assert r.info["build"] == "c", r.info
        first[name] = r
    same = all(np.array_equal(getattr(first["private"], f), getattr(first["block"], f), equal_nan=True)
               for f in ("x", "u", "v", "z", "u_peak", "status"))
    print(f"same bits: {same}")
    rates = {name: [] for name in modes}
    for _ in range(a.rounds):
        for name, flag in modes.items():
            cblocked.PRIVATE = flag
            c = time.process_time()
            rc.simulate(plants, RiseQuadrotor(), x0, **kw)
            rates[name].append(a.n * a.t_final * 1000 / (time.process_time() - c) / 1e6)
    cblocked.PRIVATE = True
    for name, v in rates.items():
        print(f"{name}: {' '.join(f'{x:.1f}' for x in v)} M sample-steps per CPU s (best {max(v):.1f}, "
              f"median {statistics.median(v):.1f})")
    ratio = statistics.median(rates["private"]) / statistics.median(rates["block"])
    print(f"private / block, medians: {ratio:.3f}")
    print(json.dumps({"n": a.n, "t_final": a.t_final, "noise": a.noise, "same_bits": same, "rates": rates,
                      "ratio_median": round(ratio, 4)}))
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
