"""Mutation test: hand-made single-line bugs in the laws, the engine and the metrics; each must
fail at least one test or claim.

Each mutant replaces one exact line fragment (it must occur exactly once in its file) in a
temporary copy of ``src/`` and ``tests/`` (never the real tree), then runs the tests and scenario
claims that should catch it, with the copy first on ``PYTHONPATH`` and a dedicated kernel cache
(the cache key covers the source of every compiled function, so a mutated law never reuses a
kernel of the real one). A mutant is *killed* when that run fails (a failing test or claim; an
import error or a timeout is counted as killed and named so). The unmutated copy runs the union
of all targets first: kills only count if the baseline passes.

    python benchmarks/mutants.py                 # every mutant: kill rate and survivors
    python benchmarks/mutants.py --only rise-sgn-sign --only rk4-weights
    python benchmarks/mutants.py --rev HEAD      # a snapshot of the last commit (keep editing meanwhile)
    python benchmarks/mutants.py --check         # each mutant applies cleanly (fast; the suite runs it)

Slow (every mutant recompiles the kernels it touches): about a minute per mutant on 2 cores.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = "src/robustctl/"


@dataclass(frozen=True)
class Mutant:
    id: str
    path: str          # under src/robustctl/
    old: str           # exact fragment, once in the file
    new: str
    tests: tuple       # pytest arguments (files or node ids) that should catch it
    what: str


def claims(*names):
    return tuple(f"tests/test_scenarios.py::test_claims_hold[{n}]" for n in names)


ENGINE = ("tests/test_engine.py", "tests/test_invariants.py")
METRICS = ("tests/test_metrics.py",)

MUTANTS = (
    # ---- laws ----
    Mutant("rise-sgn-sign", "controllers/rise.py", "beta[j] * sgn(e2))", "beta[j] * sgn(-e2))",
           claims("rise") + ("tests/test_engine.py::test_chapter4_check_values",), "sign of the RISE sgn term"),
    Mutant("rise-k1-plus-1", "controllers/rise.py", "kp = k1[j] + 1.0", "kp = k1[j]",
           claims("rise") + ("tests/test_engine.py::test_chapter4_check_values", "tests/test_chapter4.py"),
           "the (k1 + 1) factor of (2.98)"),
    Mutant("rise-e2-initial", "controllers/rise.py", "- kp * (e2 - z[n + j]) - z[j]", "- kp * e2 - z[j]",
           claims("rise") + ("tests/test_engine.py::test_chapter4_check_values",), "drops e2(0) of the integrated form"),
    Mutant("smc-sat-vs-sign", "controllers/smc.py", "if kind == Switching.SIGN:", "if kind != Switching.SIGN:",
           claims("sat-vs-sign", "equivalent-control", "rise"), "sat and sign swapped"),
    Mutant("smc-sat-eps", "controllers/smc.py", "w = s / eps", "w = s * eps",
           claims("sat-vs-sign"), "sat(sigma * eps) for sat(sigma / eps)"),
    Mutant("smc-surface-slope", "controllers/smc.py", "u[0] = -s1 * e2 - k * switch", "u[0] = s1 * e2 - k * switch",
           claims("equivalent-control", "sliding-slope"), "sign of the equivalent part -s1 e2"),
    Mutant("srsmc-argument", "controllers/srsmc.py", "math.sin(math.pi * st / p.eps[j])", "math.sin(st / p.eps[j])",
           claims("srsmc-scalar", "quadrotor-srsmc") + ("tests/test_chapter6.py",), "sin(sigma/eps) without pi (as extracted)"),
    Mutant("srsmc-lambda-sign", "controllers/srsmc.py", "st = sig + p.lam[j] * z[j]", "st = sig - p.lam[j] * z[j]",
           claims("srsmc-scalar") + ("tests/test_chapter6.py",), "sign of lambda integral sgn(sigma) (6.21)"),
    Mutant("cartpole-guard", "controllers/sequential_smc_cartpole.py", "if abs(gamma) < abs(delta):",
           "if abs(gamma) > abs(delta):", claims("cartpole-sequential-smc") + ("tests/test_chapter3.py",),
           "the singularity guard (3.31) inverted"),
    Mutant("cartpole-nominal-vs-true", "ton/chapter3/common.py", 'nominal=CartPoleParams(**p["nominal"])',
           'nominal=CartPoleParams(**p["true"])', ("tests/test_chapter3.py",) + claims("cartpole-robustness"),
           "the law built on the true plant instead of the nominal one"),
    Mutant("cartpole-plant-b22", "plants/cartpole.py", "out[3] = -c / (l * D)", "out[3] = c / (l * D)",
           claims("cartpole-sequential-smc") + ("tests/test_chapter3.py",), "sign of b22 of the cart-pole"),
    Mutant("sja-inverse-params", "controllers/rise_sja.py", "t1, t2 = c.theta1_hat, c.theta2_hat",
           "t1, t2 = c.theta2_hat, c.theta1_hat", claims("aircraft-sja-rise") + ("tests/test_chapter5.py",),
           "theta1_hat and theta2_hat swapped in the robust inverse (5.4)"),
    Mutant("sja-mu0-sign", "controllers/rise_sja.py", "s0 = 1.0 if c.mu0_sign == Mu0Sign.CORRECTED else -1.0",
           "s0 = -1.0 if c.mu0_sign == Mu0Sign.CORRECTED else 1.0", ("tests/test_chapter5.py",) + claims("aircraft-sja-rise"),
           "the corrected mu0 sign (5.25) reverted"),
    Mutant("sja-alpha", "controllers/rise_sja.py", "znew[j] = z[j] + Ts * alpha * g * e",
           "znew[j] = z[j] + Ts * g * e", ("tests/test_chapter5.py",) + claims("aircraft-sja-rise"),
           "alpha dropped from the integral of (5.25)"),
    Mutant("sja-actuator", "actuators/sja.py", "v[i] = p.theta2[i] - p.theta1[i] / max(u[i], floor)",
           "v[i] = p.theta1[i] - p.theta2[i] / max(u[i], floor)", ("tests/test_chapter5.py",) + claims("aircraft-sja-rise"),
           "theta1* and theta2* swapped in the SJA model (5.2)"),
    Mutant("backstepping-gain", "controllers/backstepping.py", "(1.0 if c.as_printed else 2.0)",
           "(1.0 if c.as_printed else 1.0)", claims("backstepping") + ("tests/test_scenarios.py::test_backstepping_lyapunov_identity",),
           "the corrected (k + 2) reverted to the printed (k + 1)"),
    Mutant("adaptive-projection", "controllers/adaptive.py", "znew[0] = min(max(thn, lo), hi)", "znew[0] = thn",
           claims("adaptive") + ("tests/test_invariants.py",), "projection of theta_hat removed"),
    Mutant("vsc-switch", "controllers/vsc_switch.py", "if y[0] * y[1] > 0.0 else", "if y[0] * y[1] < 0.0 else",
           claims("vsc"), "the VSC switching rule inverted"),
    Mutant("state-feedback-sign", "controllers/state_feedback.py", "acc -= c.K[i, j] * e", "acc += c.K[i, j] * e",
           claims("lti-pole-placement", "cartpole-lqr"), "u = +K x"),
    Mutant("quadrotor-pid-integral", "controllers/pid_quadrotor.py", "znew[j] = z[j] + Ts * e", "znew[j] = z[j] + e",
           ("tests/test_chapter4.py", "tests/test_invariants.py"), "PID integral without the period"),
    Mutant("quadrotor-smc-gain", "controllers/smc_quadrotor.py", "u[j] = v / gain(y, m, Jx, Jy, Jz, l, j)",
           "u[j] = v * gain(y, m, Jx, Jy, Jz, l, j)", claims("quadrotor-srsmc-baselines", "quadrotor-montecarlo")
           + ("tests/test_chapter4.py",), "input gain multiplied, not divided"),
    Mutant("monitoring-switch-flip", "controllers/monitoring_switch.py", "znew[4 * j] = -z[4 * j]",
           "znew[4 * j] = z[4 * j]", claims("quadrotor-srsmc-baselines") + ("tests/test_chapter6.py",),
           "the monitoring-function baseline never flips its direction"),
    Mutant("nussbaum-cos", "controllers/nussbaum.py", "k * k * math.cos(k)", "k * k * math.sin(k)",
           claims("quadrotor-srsmc-baselines", "srsmc-scalar") + ("tests/test_chapter6.py", "tests/test_invariants.py"),
           "Nussbaum function k^2 sin k"),
    # ---- engine ----
    Mutant("rk4-weights", "engine/tableaus.py", "(1 / 6, 1 / 3, 1 / 3, 1 / 6)", "(1 / 6, 1 / 6, 1 / 3, 1 / 3)",
           ENGINE, "RK4 weights"),
    Mutant("rk4-nodes", "engine/tableaus.py", "(0.0, 0.5, 0.5, 1.0), 4)", "(0.0, 0.5, 0.5, 0.5), 4)",
           ENGINE, "RK4 nodes (time of the last stage)"),
    Mutant("dist-once-per-period", "engine/loop.py", "ts = tm + TC[s] * h", "ts = tm",
           ENGINE, "the disturbance evaluated once per substep instead of at each RK stage"),
    Mutant("substep-time", "engine/loop.py", "tm = t + m * h", "tm = t",
           ENGINE, "every substep starts at the period's start (time-varying terms per substep)"),
    Mutant("zoh-limit", "engine/loop.py", "uj = min(max(u[j], umin[j]), umax[j])", "uj = max(u[j], umin[j])",
           ENGINE, "the upper input limit ignored"),
    Mutant("delay-ignored", "engine/loop.py", "src = (k - delay) % (delay + 1) if k >= delay else 0", "src = slot",
           ENGINE, "the measurement delay ignored"),
    Mutant("noise-variance", "engine/loop.py", "dn[j] *= noise_std[j]", "dn[j] *= noise_std[j] ** 2",
           ENGINE + ("tests/test_chapter4.py",), "noise scaled by the variance instead of the std"),
    Mutant("noise-not-held", "engine/loop.py", "normals(seed, k // noise_every, dn)", "normals(seed, k, dn)",
           ENGINE + ("tests/test_chapter4.py",), "noise redrawn every period instead of held over noise_every"),
    Mutant("same-seed-batch", "engine/rng.py", "idx = np.arange(1, n + 1, dtype=np.uint64)",
           "idx = np.ones(n, dtype=np.uint64)", ENGINE, "every sample of a batch gets the same seed"),
    Mutant("record-unlimited-u", "engine/loop.py", "out_u[i, rec, j] = ulim[j]", "out_u[i, rec, j] = u[j]",
           ENGINE, "records the command before limits"),
    Mutant("sines-phase", "disturbances/sines.py", "math.sin(p.omega[j, k] * t + p.phi[j, k])",
           "math.cos(p.omega[j, k] * t + p.phi[j, k])", claims("rise") + ENGINE, "disturbance cos for sin"),
    Mutant("ramp-sine-derivative", "references/ramp_sine.py", "out[n + j] = v + a * w * math.cos(w * t + ph)",
           "out[n + j] = v + a * math.cos(w * t + ph)", ("tests/test_chapter4.py",) + claims("quadrotor-rise"),
           "the reference's derivative loses its factor w"),
    # ---- metrics ----
    Mutant("settling-tolerance", "analysis/metrics.py", "inside = np.abs(y - target) <= tol",
           "inside = np.abs(y - target) <= 2 * tol", METRICS, "settling_time uses twice its tolerance"),
    Mutant("joint-settling-ignores-tol", "analysis/metrics.py",
           "ne = np.max(np.abs(np.asarray(y, dtype=float)) / tol, axis=-1)",
           "ne = np.max(np.abs(np.asarray(y, dtype=float)), axis=-1)", METRICS, "joint_settling_time ignores its tolerance"),
    Mutant("reaching-tolerance", "analysis/metrics.py", "inside = np.moveaxis(np.abs(s) <= tol, ax, -1)",
           "inside = np.moveaxis(np.abs(s) <= 10 * tol, ax, -1)", METRICS, "reaching_time uses ten times its tolerance"),
    Mutant("chattering-cutoff", "analysis/metrics.py", 'sos = butter(4, cutoff_hz, fs=fs, output="sos")',
           'sos = butter(4, 10 * cutoff_hz, fs=fs, output="sos")', METRICS, "chattering filters at ten times the cutoff"),
    Mutant("max-increment", "analysis/metrics.py", "return np.max(np.abs(np.diff(y, axis=ax)), axis=ax)",
           "return np.max(np.abs(y), axis=ax)", METRICS + claims("rise"), "max_increment is the peak, not the jump"),
)


def apply(tree: Path, m: Mutant) -> None:
    f = tree / PKG / m.path
    text = f.read_text()
    n = text.count(m.old)
    if n != 1:
        raise SystemExit(f"mutant {m.id}: {m.old!r} occurs {n} times in {m.path} (must be once)")
    f.write_text(text.replace(m.old, m.new))


SOURCE = ROOT        # where copies come from (main() may point it at a snapshot of a commit)


def copy_tree() -> Path:
    tmp = Path(tempfile.mkdtemp(prefix="robustctl-mutant-"))
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache")
    shutil.copytree(SOURCE / "src", tmp / "src", ignore=ignore)
    shutil.copytree(SOURCE / "tests", tmp / "tests", ignore=ignore)
    shutil.copy(SOURCE / "pyproject.toml", tmp / "pyproject.toml")
    return tmp


def snapshot(rev: str) -> Path:
    """``src``, ``tests`` and ``pyproject.toml`` of commit ``rev`` (edits made while the run goes on
    cannot leak into it)."""
    snap = Path(tempfile.mkdtemp(prefix="robustctl-mutant-snapshot-"))
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "src", "tests", "pyproject.toml"],
                             capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(snap)], input=archive, check=True)
    return snap


def run_tests(tree: Path, tests, cache: str, timeout: float) -> tuple[str, float]:
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), ROBUSTCTL_CACHE_DIR=cache, MPLBACKEND="Agg")
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-o", "addopts=", "-p", "no:cacheprovider",
           "--deselect", "tests/test_invariants.py::test_the_mutant_list_applies_cleanly", *tests]
    t0 = time.perf_counter()
    try:
        r = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "killed (timeout)", time.perf_counter() - t0
    dt = time.perf_counter() - t0
    if r.returncode == 0:
        return "survived", dt
    if r.returncode == 1:
        return "killed", dt
    return f"killed (pytest exit {r.returncode}: {r.stdout.strip().splitlines()[-1][:80] if r.stdout.strip() else ''})", dt


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", action="append", metavar="ID")
    ap.add_argument("--check", action="store_true", help="only check that every mutant applies cleanly")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--no-baseline", action="store_true", help="skip the unmutated run of every target")
    ap.add_argument("--cache", default=os.path.join(tempfile.gettempdir(), "robustctl-mutants-cache"))
    ap.add_argument("--timeout", type=float, default=1200.0, help="seconds per mutant (default 1200)")
    ap.add_argument("--rev", help="test this commit (a snapshot of it) instead of the working tree")
    a = ap.parse_args(argv)
    global SOURCE
    if a.rev and not (a.check or a.list):
        SOURCE = snapshot(a.rev)
        print(f"testing commit {a.rev} (snapshot {SOURCE})", flush=True)
    ids = [m.id for m in MUTANTS]
    assert len(set(ids)) == len(ids), "duplicate mutant ids"
    chosen = [m for m in MUTANTS if not a.only or m.id in a.only]
    if a.list:
        for m in chosen:
            print(f"{m.id:28s} {m.path:40s} {m.what}")
        return 0
    for m in chosen:                                   # every fragment present exactly once (read only)
        _check(ROOT, m)
    if a.check:
        print(f"{len(chosen)} mutants apply cleanly")
        return 0
    tree = copy_tree()
    try:
        if not a.no_baseline:
            targets = sorted({t for m in chosen for t in m.tests})
            verdict, dt = run_tests(tree, targets, a.cache, a.timeout * 3)
            print(f"baseline (no mutation, {len(targets)} targets): {'passes' if verdict == 'survived' else 'FAILS'} "
                  f"({dt:.0f} s)", flush=True)
            if verdict != "survived":
                return 2
    finally:
        shutil.rmtree(tree, ignore_errors=True)
    results = []
    for m in chosen:
        tree = copy_tree()
        try:
            apply(tree, m)
            verdict, dt = run_tests(tree, m.tests, a.cache, a.timeout)
        finally:
            shutil.rmtree(tree, ignore_errors=True)
        results.append((m, verdict))
        print(f"{m.id:28s} {verdict:20s} {dt:6.0f} s  {m.what}", flush=True)
    if SOURCE != ROOT:
        shutil.rmtree(SOURCE, ignore_errors=True)
    killed = [m for m, v in results if v.startswith("killed")]
    survivors = [m for m, v in results if v == "survived"]
    print(f"\nkilled {len(killed)} of {len(results)} mutants ({len(killed) / len(results):.1%})")
    for m in survivors:
        print(f"  SURVIVED {m.id}: {m.what} ({m.path}: {m.old!r} -> {m.new!r})")
    return 0 if not survivors else 1


def _check(tree: Path, m: Mutant) -> None:
    f = tree / PKG / m.path
    n = f.read_text().count(m.old)
    if n != 1:
        raise SystemExit(f"mutant {m.id}: {m.old!r} occurs {n} times in {m.path} (must be once)")


if __name__ == "__main__":
    sys.exit(main())
