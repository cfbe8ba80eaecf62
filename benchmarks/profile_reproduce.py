"""Where `robustctl reproduce` spends its time: per scenario, wall and CPU seconds, and how much of it
is kernel building (linking, numba compiling or loading from the on-disk cache).

    ROBUSTCTL_CACHE_DIR=$(mktemp -d) python benchmarks/profile_reproduce.py            # cold: every compile
    ROBUSTCTL_CACHE_DIR=/path/to/warm/cache python benchmarks/profile_reproduce.py     # warm: loads only
    python benchmarks/profile_reproduce.py --only quadrotor-rise rise --quick

Prints one line per scenario (wall s, CPU s, kernel-preparation wall s, kernels prepared, the
kernels' templates) and the totals; ``--json FILE`` writes the same as JSON. Runs the scenarios in
this process one after another (no figures or files are written), so its wall total is the serial
reproduce's compute time; the figures and the report come on top.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections import Counter


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", help="scenario names (default: all)")
    ap.add_argument("--quick", action="store_true", help="the scenarios' quick parameter sets")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="write the table here as JSON")
    args = ap.parse_args(argv)

    from robustctl.engine import kernels
    from robustctl.studies import registry

    log: list[tuple[str, float]] = []
    prepare = kernels.Kernel.prepare

    def timed_prepare(self, fn, *a):
        import numba
        sig = tuple(numba.typeof(x) for x in a)
        if (fn, sig) in self._ready:
            return self._ready[(fn, sig)]
        t = time.perf_counter()
        try:
            return prepare(self, fn, *a)
        finally:
            log.append((f"{self.template.__name__.rsplit('.', 1)[-1]}.{fn}", time.perf_counter() - t))

    kernels.Kernel.prepare = timed_prepare
    chosen = [registry.get(n) for n in args.only] if args.only else registry.all_scenarios()
    rows = []
    print(f"cache: {kernels.cache_root()}", flush=True)
    print(f"{'scenario':30s} {'wall s':>8s} {'cpu s':>8s} {'kernel s':>9s} {'kernels':>7s}  templates", flush=True)
    for sc in chosen:
        params = sc.resolve(dict(sc.quick) if args.quick else {})
        del log[:]
        w, c = time.perf_counter(), time.process_time()
        sc.execute(params, args.seed)
        w, c = time.perf_counter() - w, time.process_time() - c
        ks = sum(dt for _, dt in log)
        kinds = Counter(name for name, _ in log)
        rows.append({"scenario": sc.name, "wall_s": w, "cpu_s": c, "kernel_s": ks, "kernels": len(log),
                     "templates": dict(kinds)})
        print(f"{sc.name:30s} {w:8.1f} {c:8.1f} {ks:9.1f} {len(log):7d}  "
              + ", ".join(f"{k} x{n}" for k, n in sorted(kinds.items())), flush=True)
        import matplotlib.pyplot as plt
        plt.close("all")
    tw, tc, tk = (sum(r[k] for r in rows) for k in ("wall_s", "cpu_s", "kernel_s"))
    print(f"{'total':30s} {tw:8.1f} {tc:8.1f} {tk:9.1f} {sum(r['kernels'] for r in rows):7d}", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"cache": str(kernels.cache_root()), "cpus": os.cpu_count(), "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
