#!/usr/bin/env python3
"""Benchmark: per-step cost of each chapter's controller, from Python and as generated C.

For each closed loop of :mod:`robustctl.codegen.examples` (a recorded 0.3 s run at 1 kHz):
Python ``Stepper.step`` and ``Controller.step_once`` in microseconds per step (best of
``--reps`` passes over the recorded measurements), the generated C step in nanoseconds
(gcc -O2, float64 and float32, timed inside C), the object size (text bytes), and the
golden-vector errors (max |u_C - u_python| / max |u|). Ends with one JSON line.

    python benchmarks/bench_step.py [--reps 5]
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from robustctl.codegen.examples import CASES, record
from robustctl.codegen.harness import build, replay, time_step


def python_us(ctrl, res, r, reps):
    n = res.t.size - 1
    Y = [np.ascontiguousarray(res.x[0, k]) for k in range(n)]
    Rk = [np.ascontiguousarray(r[k]) for k in range(n)]
    st = ctrl.stepper(res.Ts)
    best_st, best_once = np.inf, np.inf
    for _ in range(reps):
        st.init(0.0, Y[0], Rk[0])
        t0 = time.perf_counter()
        for k in range(n):
            st.step(k * res.Ts, Y[k], Rk[k])
        best_st = min(best_st, (time.perf_counter() - t0) / n * 1e6)
        z = ctrl.initial_state(0.0, Y[0], Rk[0])
        t0 = time.perf_counter()
        for k in range(n):
            _, z = ctrl.step_once(z, k * res.Ts, Y[k], Rk[k], res.Ts)
        best_once = min(best_once, (time.perf_counter() - t0) / n * 1e6)
    return best_st, best_once


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in CASES:
            case, res, r = record(name)
            ctrl, n = case["controller"], res.t.size - 1
            Y, R, U = res.x[0, :n], r[:n], res.u[0, :n]
            st_us, once_us = python_us(ctrl, res, r, a.reps)
            row = {"controller": name, "python_stepper_us": round(st_us, 3), "python_step_once_us": round(once_us, 3)}
            for prec in ("float64", "float32"):
                b = build(ctrl, Path(tmp) / f"{len(rows)}{prec}", Ts=res.Ts, ny=Y.shape[1], nr=R.shape[1], precision=prec)
                err = float(np.max(np.abs(replay(b, Y, R) - U)) / np.max(np.abs(U)))
                row[f"c_{prec}_ns"] = round(time_step(b, Y, R, reps=200), 1)
                row[f"c_{prec}_text_bytes"] = b.text_bytes
                row[f"c_{prec}_max_rel_err"] = float(f"{err:.3g}")
            rows.append(row)
            print(f"{name:36s} Stepper {st_us:6.2f} us  step_once {once_us:6.2f} us  C f64 {row['c_float64_ns']:7.1f} ns "
                  f"({row['c_float64_text_bytes']} B, err {row['c_float64_max_rel_err']:.1e})  C f32 "
                  f"{row['c_float32_ns']:7.1f} ns (err {row['c_float32_max_rel_err']:.1e})", flush=True)
    print(json.dumps({"rows": rows, "max_python_stepper_us": max(r["python_stepper_us"] for r in rows)}))


if __name__ == "__main__":
    main()
