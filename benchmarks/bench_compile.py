"""CPU seconds of a first compile: fresh processes, each with an empty kernel cache, and one with it cached.

    python benchmarks/bench_compile.py [--rounds 5] [--kernel auto|scalar|blocked]

Each child imports robustctl and runs one 1 s quadrotor + RISE closed loop (a new plant/law pair for an
empty cache); it reports ``time.process_time`` around the imports and around ``simulate``. Each round
runs two children: one with an empty cache (a fresh install), then one with a cache that holds only the
engine's own shared functions the first one compiled (``engine-<key>``: the arithmetic cos/sin/log, the
noise generator, the blocked loop's helpers), which is what a new plant/law pair meets on a machine that
has run robustctl before. The last child reuses a whole cache: its ``simulate`` is what a fresh process
pays with the kernel cached (mostly numba importing SciPy's linear algebra the first time it compiles or
loads anything), so the compile proper is the difference. Run two installs alternately to compare them
(rounds move by 10-20 % on a shared machine). Ends with one JSON line.
"""
import argparse, json, os, shutil, statistics, subprocess, sys, tempfile

CHILD = """
import time
c0 = time.process_time()
import robustctl as rc
from robustctl.plants.quadrotor import Quadrotor
from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.references.ramp_sine import quadrotor_trajectory
c1 = time.process_time()
rc.simulate(Quadrotor(b=(0.8, 0.5, 0.7, 0.6)), RiseQuadrotor(), [0, .1, .1, .1, 0, 0, 0, 0], t_final=1.0,
            Ts=1e-3, reference=quadrotor_trajectory(), kernel={kernel!r})
print(c1 - c0, time.process_time() - c1)
"""


def child(kernel: str, cache: str) -> tuple[float, float]:
    env = {**os.environ, "ROBUSTCTL_CACHE_DIR": cache}
    out = subprocess.run([sys.executable, "-c", CHILD.format(kernel=kernel)], env=env, check=True,
                         capture_output=True, text=True).stdout.split()
    return float(out[-2]), float(out[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--kernel", default="auto", choices=("auto", "scalar", "blocked"))
    a = ap.parse_args()
    imports, sims, engs = [], [], []
    with tempfile.TemporaryDirectory() as root:
        for r in range(a.rounds):
            cache = os.path.join(root, str(r))
            imp, sim = child(a.kernel, cache)
            used = os.path.join(root, f"{r}-engine")
            for d in os.listdir(os.path.join(cache, "kernels")):      # the engine's functions alone
                if d.startswith("engine-"):
                    shutil.copytree(os.path.join(cache, "kernels", d), os.path.join(used, "kernels", d))
            _, eng = child(a.kernel, used)
            imports.append(imp)
            sims.append(sim)
            engs.append(eng)
            print(f"round {r + 1}: imports {imp:.2f} CPU s, simulate {sim:.2f} CPU s (empty cache), "
                  f"{eng:.2f} CPU s (engine functions cached)", flush=True)
        _, cached = child(a.kernel, cache)
    print(f"simulate with the kernel cached: {cached:.2f} CPU s")
    print(json.dumps({"kernel": a.kernel, "import_cpu_s": [round(v, 2) for v in imports],
                      "first_simulate_cpu_s": [round(v, 2) for v in sims],
                      "first_simulate_median": round(statistics.median(sims), 2),
                      "engine_cached_simulate_cpu_s": [round(v, 2) for v in engs],
                      "engine_cached_simulate_median": round(statistics.median(engs), 2),
                      "cached_simulate_cpu_s": round(cached, 2),
                      "compile_median": round(statistics.median(sims) - cached, 2),
                      "engine_cached_compile_median": round(statistics.median(engs) - cached, 2)}))


if __name__ == "__main__":
    main()
