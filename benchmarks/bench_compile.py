"""CPU seconds of a first compile of a new plant/law pair, per path, in fresh processes; and of a pair defined
in a script's ``__main__``, in a first and a second process.

    python benchmarks/bench_compile.py [--rounds 3]

Each child imports robustctl and runs one 1 s quadrotor + RISE closed loop, and reports the CPU time of
``simulate`` *including its child processes* (the C compiler runs as one): ``resource.getrusage`` of the
process and of its children. Paths: ``c`` (``kernel="scalar"``, the default: the C build of the loop,
:mod:`robustctl.engine.cloop`), ``numba`` (``kernel="scalar"`` with ``ROBUSTCTL_SCALAR=numba``),
``blocked`` (``kernel="blocked"``: its C build, :mod:`robustctl.engine.cblocked`) and ``blocked-numba``
(``ROBUSTCTL_BLOCKED=numba``), ``step`` (the open-loop step API: ``open_loop`` and one observe/advance on its
C build) and ``step-numba`` (``ROBUSTCTL_SCALAR=numba``). For each round and path, three children: an empty cache (a fresh install), a cache holding
only what any first run leaves (numba's shared engine functions: "a machine that has run robustctl
before"; for the C path nothing is shared, so it is the empty case again), and the whole cache (the
pair cached). Then a pair defined in ``__main__`` (a script's own plant and law): its first process and a
second one with the cache the first left. Ends with one JSON line.
"""
import argparse, json, os, shutil, statistics, subprocess, sys, tempfile

HEAD = """
import resource, sys
def cpu():
    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime
import robustctl as rc
"""
LIBRARY = HEAD + """
from robustctl.plants.quadrotor import Quadrotor
from robustctl.controllers.rise_quadrotor import RiseQuadrotor
from robustctl.references.ramp_sine import quadrotor_trajectory
ARGS = (Quadrotor(b=(0.8, 0.5, 0.7, 0.6)), RiseQuadrotor(), [0, .1, .1, .1, 0, 0, 0, 0])
KW = dict(t_final=1.0, Ts=1e-3, reference=quadrotor_trajectory())
{run}"""
MAIN = HEAD + """
import math
from dataclasses import dataclass

def deriv(t, x, u, d, p, dx):
    dx[0] = x[1]
    dx[1] = -p.g * math.sin(x[0]) - p.c * x[1] + u[0] + d[1]

def step(t, Ts, y, r, c, z, u, znew):
    s = y[1] + c.lam * y[0]
    u[0] = -c.k * (1.0 if s > 0 else -1.0) - c.lam * y[1]

@dataclass(frozen=True)
class Pend(rc.Plant):
    g: float = 9.81
    c: float = 0.1
    state_names = ("q", "qd")
    input_names = ("tau",)
    deriv = staticmethod(deriv)

@dataclass(frozen=True)
class Smc(rc.Controller):
    lam: float = 3.0
    k: float = 20.0
    nu, ny = 1, 2
    step = staticmethod(step)

ARGS = (Pend(), Smc(), [1.0, 0.0])
KW = dict(t_final=1.0, Ts=1e-3)
{run}"""
#: what a child times: simulate, or the step API (open_loop and one period)
RUN = """c1 = cpu()
res = rc.simulate(*ARGS, **KW, kernel={kernel!r})
print(cpu() - c1, res.info["kernel"], res.info["build"])
"""
STEP = """from robustctl.engine.stepping import open_loop
c1 = cpu()
ol = open_loop(plant=ARGS[0], controller=ARGS[1], x0=ARGS[2], **KW)
ol.observe()
ol.advance(ol.u * 0.0)
print(cpu() - c1, "step", ol.build)
"""


def child(code: str, cache: str, path: str) -> float:
    env = {**os.environ, "ROBUSTCTL_CACHE_DIR": cache}
    env.pop("ROBUSTCTL_SCALAR", None)
    env.pop("ROBUSTCTL_BLOCKED", None)
    if path in ("numba", "step-numba"):
        env["ROBUSTCTL_SCALAR"] = "numba"
    if path == "blocked-numba":
        env["ROBUSTCTL_BLOCKED"] = "numba"
    kernel = "blocked" if path.startswith("blocked") else "scalar"
    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as f:
        f.write(code.format(run=(STEP if path.startswith("step") else RUN).format(kernel=kernel)))
    try:
        out = subprocess.run([sys.executable, f.name], env=env, check=True, capture_output=True, text=True)
    finally:
        os.unlink(f.name)
    cpu, kern, build = out.stdout.split()[-3:]
    want = {"c": ("scalar", "c"), "numba": ("scalar", "numba"), "blocked": ("blocked", "c"),
            "blocked-numba": ("blocked", "numba"), "step": ("step", "c"), "step-numba": ("step", "numba")}[path]
    if (kern, build) != want:
        raise SystemExit(f"{path}: ran {kern}/{build}")
    return float(cpu)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--paths", default="c,numba,blocked,blocked-numba,step,step-numba")
    a = ap.parse_args()
    out = {}
    with tempfile.TemporaryDirectory() as root:
        for path in a.paths.split(","):
            empty, used, cached, main1, main2 = [], [], [], [], []
            for r in range(a.rounds):
                cache = os.path.join(root, f"{path}-{r}")
                empty.append(child(LIBRARY, cache, path))
                eng = os.path.join(root, f"{path}-{r}-engine")
                os.makedirs(os.path.join(eng, "kernels"))
                for d in os.listdir(os.path.join(cache, "kernels")):      # numba's shared engine functions alone
                    if d.startswith("engine-"):
                        shutil.copytree(os.path.join(cache, "kernels", d), os.path.join(eng, "kernels", d))
                used.append(child(LIBRARY, eng, path))
                cached.append(child(LIBRARY, cache, path))
                main1.append(child(MAIN, eng, path))
                main2.append(child(MAIN, eng, path))
                print(f"{path} round {r + 1}: new pair {empty[-1]:.2f} CPU s (empty cache), {used[-1]:.2f} (engine "
                      f"cached), {cached[-1]:.2f} (pair cached); __main__ pair {main1[-1]:.2f} first process, "
                      f"{main2[-1]:.2f} second", flush=True)
            med = statistics.median
            out[path] = {"new_pair_empty_cache": round(med(empty), 2), "new_pair": round(med(used), 2),
                         "pair_cached": round(med(cached), 2), "main_first_process": round(med(main1), 2),
                         "main_second_process": round(med(main2), 2)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
