"""Mutation test: hand-made single-line bugs in the laws, the engine, the metrics and the toolbox built
on them (surfaces, reaching laws, channel laws, the lagged plant, estimators, the ideal mode, the
blocked kernels, sweep designs, the C generator, the claims judge); each must fail at least one test
or claim.

Each mutant replaces one exact line fragment (it must occur exactly once in its file) in a
temporary copy of ``src/`` and ``tests/`` (never the real tree), then runs the tests and scenario
claims that should catch it, with the copy first on ``PYTHONPATH`` and a dedicated kernel cache
(the cache key covers the source of every compiled function, so a mutated law never reuses a
kernel of the real one). A mutant is *killed* when that run fails (a failing test or claim; an
import error or a timeout is counted as killed and named so). The unmutated copy runs the union
of all targets first: kills only count if the baseline passes. The summary gives the kill rate
per area of the code (``AREAS``) and names every survivor.

    python benchmarks/mutants.py                 # every mutant: kill rate per area and survivors
    python benchmarks/mutants.py --only rise-sgn-sign --only rk4-weights
    python benchmarks/mutants.py --area toolbox --area "claims judge"     # one area's mutants
    python benchmarks/mutants.py --rev HEAD      # a snapshot of the last commit (keep editing meanwhile)
    python benchmarks/mutants.py --check         # each mutant applies cleanly (fast; the suite runs it)
    python benchmarks/mutants.py --list          # id, area, file and what each mutant breaks

Cost: a mutant of the toolbox, the estimators, the ideal mode, the claims judge, the sweep design or
the C generator runs a few test nodes that call the slot functions directly (about 10 s each on 2
cores, most of it pytest's start); a blocked-kernel mutant recompiles one blocked kernel (about
30 s); a mutant of a Chapter law or of the scalar engine recompiles its kernels and runs a
scenario's claims or a test file (about a minute).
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

    @property
    def area(self) -> str:
        return area_of(self.path)


#: the area of the code a mutant's file belongs to (first matching prefix), for the kill table
AREAS = (
    ("toolbox", ("controllers/smc_surfaces.py", "controllers/smc_reaching.py", "controllers/composed_smc.py",
                 "controllers/smc_channels.py", "controllers/twisting.py", "controllers/surface.py",
                 "controllers/state_smc.py", "controllers/hierarchical_smc.py", "controllers/discrete_smc.py",
                 "plants/lagged.py")),
    ("estimators", ("estimators/",)),
    ("ideal mode", ("continuous/",)),
    ("blocked kernels", ("engine/blocked", "engine/blockgen.py", "engine/lanes.py")),
    ("sweeps", ("sweeps/",)),
    ("codegen", ("codegen/",)),
    ("claims judge", ("studies/claims.py",)),
    ("metrics", ("analysis/",)),
    ("engine", ("engine/", "disturbances/", "references/")),
    ("laws", ("",)),
)


def area_of(path: str) -> str:
    return next(name for name, prefixes in AREAS if path.startswith(prefixes))


def claims(*names):
    return tuple(f"tests/test_scenarios.py::test_claims_hold[{n}]" for n in names)


ENGINE = ("tests/test_invariants.py", "tests/test_engine.py")     # the invariants first: they kill fastest
METRICS = ("tests/test_metrics.py",)


def _nodes(file):
    return lambda *names: tuple(f"tests/{file}::{n}" for n in names)


TF, TE = _nodes("test_toolbox_formulas.py"), _nodes("test_toolbox_estimators.py")
SWEEP, CLAIMS = _nodes("test_toolbox_sweep_spec.py"), _nodes("test_toolbox_claims.py")
CLOOP = ("tests/test_toolbox_loops.py::test_c_build_of_the_scalar_loop_is_its_numba_build_with_every_option",)
TRIG_CONST = "tests/test_cblocked.py::test_trig_of_run_constants_beyond_three_radians_is_right_on_both_builds"
BLOCKGEN = ("tests/test_blocked.py::test_blocked_matches_scalar_with_sensor_limits_rate_substeps_and_tableau",)
CBLOCKED = ("tests/test_cblocked.py", "tests/test_cvmath.py")
RAISED = ("tests/test_cloop.py::test_a_division_by_zero_stops_only_its_sample_at_the_phase_that_raised",)
AUGMENTED = ("tests/test_cloop.py::test_augmented_division_by_zero_and_64_bit_loop_bounds_on_both_builds",)
OPEN_LOOP = ("tests/test_cloop.py::test_the_open_loop_step_api_stops_only_the_sample_whose_plant_divides_by_zero",)
ZIG = ("tests/test_cloop.py::test_without_a_system_compiler_the_ziglang_package_builds_both_kernels_with_the_same_bits",)


def CORPUS(*cases):
    return tuple(f"tests/test_codegen_corpus.py::test_construct_matches_python[{c}]" for c in cases)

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
    Mutant("delay-ignored", "engine/loop.py", "src = (k + 1) % (delay + 1) if k >= delay else 0", "src = slot",
           ENGINE, "the measurement delay ignored"),
    Mutant("noise-variance", "engine/loop.py", "dn[j] *= noise_std[j]", "dn[j] *= noise_std[j] ** 2",
           ENGINE + ("tests/test_chapter4.py",), "noise scaled by the variance instead of the std"),
    Mutant("noise-not-held", "engine/loop.py", "normals(seed, k // noise_every, dn)", "normals(seed, k, dn)",
           ENGINE + ("tests/test_chapter4.py",), "noise redrawn every period instead of held over noise_every"),
    Mutant("raised-t-fail", "engine/loop.py", "tf[0] = t + Ts if advancing else t\n            return Status.RAISED",
           "tf[0] = t\n            return Status.RAISED", RAISED,
           "a sample whose plant divided by zero fails one period early"),
    Mutant("same-seed-batch", "engine/rng.py", "idx = np.arange(1, n + 1, dtype=np.uint64)",
           "idx = np.ones(n, dtype=np.uint64)", ENGINE, "every sample of a batch gets the same seed"),
    Mutant("record-unlimited-u", "engine/loop.py", "ru[rec, j] = ulim[j]", "ru[rec, j] = u[j]",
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
    # ---- toolbox: surfaces, reaching laws, channel laws, the lagged plant ----
    Mutant("surf-integral-ki", "controllers/smc_surfaces.py", "return ed + lam * e + ki * ie",
           "return ed + lam * e + ie", TF("test_surface_sigma_and_its_equivalent_acceleration"),
           "the integral surface loses its gain ki"),
    Mutant("surf-nonsingular-eq", "controllers/smc_surfaces.py", "return -(beta / gamma) * sig_pow(ed, 2.0 - gamma)",
           "return -(gamma / beta) * sig_pow(ed, 2.0 - gamma)", TF("test_surface_sigma_and_its_equivalent_acceleration"),
           "nonsingular terminal eddot_eq with gamma / beta inverted"),
    Mutant("surf-terminal-exponent", "controllers/smc_surfaces.py", "return beta * gamma * a ** (gamma - 1.0) * ed",
           "return beta * gamma * a ** gamma * ed", TF("test_surface_sigma_and_its_equivalent_acceleration"),
           "terminal rate |e|^gamma for |e|^(gamma - 1)"),
    Mutant("surf-fast-terminal-lam", "controllers/smc_surfaces.py",
           "return -lam * ed - terminal_rate(e, ed, beta, gamma, e_min)", "return -terminal_rate(e, ed, beta, gamma, e_min)",
           TF("test_surface_sigma_and_its_equivalent_acceleration"), "fast terminal eddot_eq drops -lam ed"),
    Mutant("surf-int-terminal-g1", "controllers/smc_surfaces.py", "ki * sig_pow(e, gamma / (2.0 - gamma))",
           "ki * sig_pow(e, gamma)", TF("test_surface_sigma_and_its_equivalent_acceleration"),
           "integral terminal position exponent g for g / (2 - g)"),
    Mutant("surf-global-exact-decay", "controllers/smc_surfaces.py", "return ie * math.exp(-decay * Ts)",
           "return ie * (1.0 - decay * Ts)", TF("test_surface_state_start_and_update"),
           "global surface offset advanced by Euler instead of exactly"),
    Mutant("surf-global-start", "controllers/smc_surfaces.py", "    if kind == Surface.GLOBAL:\n        return ed + lam * e\n",
           "    if kind == Surface.GLOBAL:\n        return ed - lam * e\n", TF("test_surface_state_start_and_update"),
           "global surface F(0) with the wrong sign of lam e"),
    Mutant("surf-predefined-slope", "controllers/smc_surfaces.py", "(gamma + (1.0 - gamma) * a ** (-gamma))",
           "(gamma + (1.0 - gamma) * a ** gamma)", TF("test_surface_sigma_and_its_equivalent_acceleration"),
           "predefined-time Phi' with |e|^g for |e|^-g"),
    Mutant("surf-predefined-phi", "controllers/smc_surfaces.py", "a ** (1.0 - gamma) * sgn(e) / (gamma * Tc)",
           "a ** (1.0 - gamma) * sgn(e) / Tc", TF("test_surface_sigma_and_its_equivalent_acceleration"),
           "predefined-time Phi without its 1 / gamma"),
    Mutant("reach-exponential-sign", "controllers/smc_reaching.py", "return -k * sgn(s) - kq * s",
           "return -k * sgn(s) + kq * s", TF("test_reaching_law_is_its_published_rate"),
           "exponential reaching law with +kq sigma"),
    Mutant("reach-saturation-phi", "controllers/smc_reaching.py", "max(-1.0, s / phi))", "max(-1.0, s * phi))",
           TF("test_reaching_law_is_its_published_rate"), "sat(sigma * phi) for sat(sigma / phi)"),
    Mutant("reach-st-integral-sign", "controllers/smc_reaching.py", "math.sqrt(abs(s)) * sgn(s) + v",
           "math.sqrt(abs(s)) * sgn(s) - v", TF("test_reaching_law_is_its_published_rate"),
           "super-twisting integral subtracted"),
    Mutant("reach-fixed-time-pf", "controllers/smc_reaching.py", "kq * (abs(s) ** pf)", "kq * (abs(s) ** alpha)",
           TF("test_reaching_law_is_its_published_rate"), "fixed-time fast term with the slow exponent"),
    Mutant("composed-no-qdd", "controllers/composed_smc.py", "mu[j] = ref_entry(r, 2 * n + j) + (eq + w)",
           "mu[j] = (eq + w)", TF("test_composed_step_inverts_the_nominal_model"),
           "the reference acceleration qdd_d left out of the equivalent control"),
    Mutant("composed-st-no-period", "controllers/composed_smc.py", "znew[n + j] = z[n + j] - Ts * c.k2[j] * sgn(s)",
           "znew[n + j] = z[n + j] - c.k2[j] * sgn(s)", TF("test_composed_step_inverts_the_nominal_model"),
           "super-twisting integral without the period"),
    Mutant("channels-drift-velocity", "controllers/smc_channels.py", "c.A_v[j, l] * y[n + l]", "c.A_v[j, l] * y[l]",
           TF("test_composed_step_inverts_the_nominal_model", "test_twisting_step"),
           "nominal drift A_v applied to q instead of q'"),
    Mutant("channels-binv-transposed", "controllers/smc_channels.py", "acc += c.Binv[j, l] * mu[l]",
           "acc += c.Binv[l, j] * mu[l]", TF("test_composed_step_inverts_the_nominal_model"),
           "B^-1 applied transposed"),
    Mutant("twisting-r2-on-e", "controllers/twisting.py", "- c.r2[j] * sgn(ed)", "- c.r2[j] * sgn(e)",
           TF("test_twisting_step"), "twisting r2 term switches on e, not ed"),
    Mutant("twisting-conditions", "controllers/twisting.py", "return (r1 - r2 > C) & (r2 > C)", "return (r1 > C) & (r2 > C)",
           TF("test_twisting_conditions"), "Levant's condition r1 - r2 > C read as r1 > C"),
    Mutant("surface-order2-no-ref", "controllers/surface.py",
           "sig += dd * (y[n + j] - (r[n + j] if r.shape[0] > n + j else 0.0))", "sig += dd * y[n + j]",
           TF("test_channel_surface_of_order_2_with_and_without_reference"), "the rate surface ignores qd_d"),
    Mutant("state-smc-no-setpoint", "controllers/state_smc.py", "s += c.C[j, i] * (y[i] - (r[i] if nr > i else 0.0))",
           "s += c.C[j, i] * y[i]", TF("test_state_smc_step_is_the_equivalent_control_plus_reaching"),
           "the full-state surface ignores the set point"),
    Mutant("state-smc-st-period", "controllers/state_smc.py", "znew[j] = z[j] - Ts * c.k2[j] * sgn(s)",
           "znew[j] = z[j] - c.k2[j] * sgn(s)", TF("test_state_smc_step_is_the_equivalent_control_plus_reaching"),
           "state SMC super-twisting integral without the period"),
    Mutant("ackermann-poles", "controllers/state_smc.py", "P = sum(cf * np.linalg.matrix_power(A, n - 1 - i)",
           "P = sum(cf * np.linalg.matrix_power(A, n - 2 - i)", TF("test_from_poles_places_the_sliding_poles"),
           "Ackermann's P(A) with every power one lower"),
    Mutant("hier-den-alpha", "controllers/hierarchical_smc.py", "den = c.alpha * w[1] + w[3]", "den = w[1] + w[3]",
           TF("test_hierarchical_step_makes_s_dot_the_reaching_rate"), "hierarchical denominator without alpha"),
    Mutant("hier-cb-rate", "controllers/hierarchical_smc.py", "- c.c_b * thd - w[2]) / den", "- c.c_b * th - w[2]) / den",
           TF("test_hierarchical_step_makes_s_dot_the_reaching_rate"), "c_b theta for c_b thetadot in S'"),
    Mutant("hier-guard-count", "controllers/hierarchical_smc.py", "znew[1] = z[1] + 1.0", "znew[1] = 1.0",
           TF("test_hierarchical_guard_holds_zero_and_counts"), "the guard counter resets instead of counting"),
    Mutant("discrete-gao-period", "controllers/discrete_smc.py", "return (1.0 - kq * Ts) * s - k * Ts * sgn(s)",
           "return (1.0 - kq * Ts) * s - k * sgn(s)", TF("test_discrete_law_puts_s_next_on_its_target"),
           "Gao's discrete law without Ts on the switching term"),
    Mutant("discrete-ref-accel", "controllers/discrete_smc.py", "qd1 = qd + Ts * vd + 0.5 * Ts * Ts * ad",
           "qd1 = qd + Ts * vd", TF("test_discrete_law_puts_s_next_on_its_target"),
           "the predicted reference drops qdd_d Ts^2 / 2"),
    Mutant("discrete-zoh-gamma", "controllers/discrete_smc.py", "g0 += t01 * b * h", "g0 += t00 * b * h",
           TF("test_discrete_law_puts_s_next_on_its_target"), "ZOH Gamma from the wrong column of exp(A t)"),
    Mutant("discrete-zoh-av", "controllers/discrete_smc.py", "n11 = (t10 + t11 * av) * h", "n11 = (t10 + t11 * aq) * h",
           TF("test_discrete_law_puts_s_next_on_its_target"), "ZOH series with a_q where a_v belongs"),
    Mutant("lagged-rate-floor", "plants/lagged.py", "            rate = -p.rate[j]", "            rate = p.rate[j]",
           TE("test_lagged_derivative_drives_the_plant_by_the_delivered_input"), "the lower rate limit with the wrong sign"),
    Mutant("lagged-drives-by-command", "plants/lagged.py", "inner_deriv(t, x[0:nx], x[nx:nx + nu], d, p.plant, dx[0:nx])",
           "inner_deriv(t, x[0:nx], u, d, p.plant, dx[0:nx])",
           TE("test_lagged_derivative_drives_the_plant_by_the_delivered_input"), "the plant driven by u, not the lagged v"),
    Mutant("lagged-step-check", "plants/lagged.py", "if np.any(tau < 0.5 * h):", "if np.any(tau < 0.5 * Ts):",
           TE("test_lagged_step_check_refuses_below_half_the_step"), "the lag check ignores the substeps"),
    # ---- estimators ----
    Mutant("levant-lambda-index", "estimators/levant.py", "v = -c.lam[p] * c.L[j]", "v = -c.lam[i] * c.L[j]",
           TE("test_levant_order_2_and_3_updates"), "Levant's lam_(m-i) read as lam_i"),
    Mutant("levant-taylor-factorial", "estimators/levant.py", "h = h * Ts / l", "h = h * Ts",
           TE("test_levant_order_2_and_3_updates"), "Taylor terms without their 1 / l!"),
    Mutant("levant-exponent", "estimators/levant.py", "abs(d) ** (p / (p + 1.0))", "abs(d) ** (1.0 / (p + 1.0))",
           TE("test_levant_order_2_and_3_updates"), "Levant's exponent (m-i)/(m-i+1) as 1/(m-i+1)"),
    Mutant("levant-recursion-target", "estimators/levant.py", "            target = v", "            target = zeta[b + i]",
           TE("test_levant_order_2_and_3_updates"), "each stage differentiates the previous estimate, not v"),
    Mutant("eso-second-gain", "estimators/eso.py", "c.b0[j] * u[j] + 3.0 * w * w * e", "c.b0[j] * u[j] + 3.0 * w * e",
           TE("test_eso_update_has_its_poles_at_minus_w0_and_the_input_gain_b0"), "ESO gain 3 w0 for 3 w0^2"),
    Mutant("eso-correct-b0", "estimators/eso.py", "u[j] = u[j] - zeta[3 * j + 2] / c.b0[j]", "u[j] = u[j] - zeta[3 * j + 2]",
           TE("test_eso_start_estimate_and_rejection"), "disturbance rejection without 1 / b0"),
    Mutant("dob-phi0-velocity", "estimators/dob.py", "phi0 = c.a_q[j] * y[j] + c.a_v[j] * qd", "phi0 = c.a_q[j] * y[j]",
           TE("test_dob_estimate_follows_its_exact_recursion"), "the DOB's nominal model drops a_v q'"),
    Mutant("dob-start", "estimators/dob.py", "zeta[j] = -c.l * y[c.n + j]", "zeta[j] = 0.0",
           TE("test_dob_estimate_follows_its_exact_recursion"), "d^(0) = l q'(0) instead of 0"),
    Mutant("hgo-alpha2-eps", "estimators/high_gain.py", "c.alpha2 / (c.eps * c.eps) * e", "c.alpha2 / c.eps * e",
           TE("test_high_gain_update_is_the_nominal_model_plus_its_injection"), "high-gain injection alpha2 / eps"),
    Mutant("hgo-model-at-measurement", "estimators/high_gain.py", "phi0 = c.a_q[j] * x1 + c.a_v[j] * x2",
           "phi0 = c.a_q[j] * y[j] + c.a_v[j] * x2",
           TE("test_high_gain_update_is_the_nominal_model_plus_its_injection"), "nominal model at q, not at q^"),
    # ---- ideal mode ----
    Mutant("switching-fast-terminal-grad", "continuous/switching.py", "de[j] = lam + term", "de[j] = lam",
           TE("test_switching_gradient_time_derivative_and_control"), "fast terminal gradient drops the terminal term"),
    Mutant("switching-sigma-t-sign", "continuous/switching.py", "return -(de * rd[:n] + ded * rd[n:2 * n])",
           "return (de * rd[:n] + ded * rd[n:2 * n])", TE("test_switching_gradient_time_derivative_and_control"),
           "sigma's time derivative from the reference with the wrong sign"),
    Mutant("switching-nonsingular-grad", "continuous/switching.py", "ded[j] = g / beta * max(", "ded[j] = beta / g * max(",
           TE("test_switching_gradient_time_derivative_and_control"), "nonsingular terminal gradient beta / g"),
    Mutant("switching-exp-reach-sign", "continuous/switching.py", "reach = -p[\"k\"][j] * w[j] - (p[\"kq\"][j]",
           "reach = -p[\"k\"][j] * w[j] + (p[\"kq\"][j]", TE("test_switching_gradient_time_derivative_and_control"),
           "ideal exponential reaching with +kq sigma"),
    Mutant("ideal-weq-sign", "continuous/ideal.py", "w[S] = np.linalg.solve(A, -b)", "w[S] = np.linalg.solve(A, b)",
           TE("test_ideal_exponential_reaching_with_drift_input_gain_ramp_and_disturbance"),
           "the equivalent value solves sigma' = 2 b instead of 0"),
    Mutant("ideal-cross-direction", "continuous/ideal.py", "cross.direction = -1.0 if wfix[j] > 0 else 1.0",
           "cross.direction = 1.0 if wfix[j] > 0 else -1.0",
           TE("test_ideal_exponential_reaching_with_drift_input_gain_ramp_and_disturbance"),
           "the crossing event looks for the wrong direction"),
    Mutant("ideal-off-surface-sign", "continuous/ideal.py", "w = np.where(s >= 0, 1.0, -1.0)",
           "w = np.where(s >= 0, -1.0, 1.0)", TE("test_ideal_exponential_reaching_with_drift_input_gain_ramp_and_disturbance"),
           "off the surface w = -sgn(sigma)"),
    # ---- blocked kernels ----
    Mutant("cloop-no-zig", "engine/cloop.py", 'cmd = [sys.executable, "-m", "ziglang", "cc"]', "cmd = None", ZIG,
           "no system compiler and ziglang installed: the numba builds run instead of zig cc's C builds"),
    Mutant("cloop-phase-rows", "codegen/c.py", 'self.strides[p] = f"{p}_cols"', 'self.strides[p] = "1"', CLOOP,
           "a 2-D parameter of a translated phase indexed with rows one element apart (the stages overlap)"),
    Mutant("cloop-u64-xor", "codegen/c.py", 'ast.BitXor: "^", ast.BitAnd', 'ast.BitXor: "|", ast.BitAnd',
           CLOOP + CORPUS("hash64"), "the translated noise hash ORs where numba XORs"),
    Mutant("cloop-u64-constant", "codegen/c.py", 'return f"{int(v)}ULL"', 'return f"{int(v) & 0xFFFFFFFF}ULL"',
           CLOOP + CORPUS("hash64"), "a uint64 constant (the hash's multipliers) truncated to 32 bits"),
    Mutant("cg-floordiv-floor", "codegen/c.py", "q -= 1; return q;", "q -= 0; return q;", CORPUS("divmod_signed"),
           "integer // by a divisor of unknown sign truncates (C) instead of flooring (Python)"),
    Mutant("cg-mod-sign", "codegen/c.py", "r += b; return r;", "r += 0; return r;", CORPUS("divmod_signed"),
           "integer % by a divisor of unknown sign keeps the dividend's sign (C) instead of the divisor's"),
    Mutant("cloop-record-column", "engine/cloop.py",
           "RC_P_T *p = (RC_P_T *)(P + i * sP);\n        RC_C_T *c", "RC_P_T *p = (RC_P_T *)(P + 0 * sP);\n        RC_C_T *c", CLOOP, "every sample reads the first sample's plant"),
    Mutant("cloop-t-fail", "engine/cloop.py", "t_fail[i] = tf[0];\n        }\n    }\n    free(work);",
           "t_fail[i] = tf[0] - Ts;\n        }\n    }\n    free(work);",
           CLOOP, "the C loop reports a failed sample's time one period early"),
    Mutant("cloop-raised-after-law", "codegen/c.py",
           "if self._try and isinstance(s, (ast.Expr, ast.Assign, ast.AugAssign)) and self.may_raise(s):",
           "if self._try and isinstance(s, ast.AugAssign) and self.may_raise(s):", RAISED,
           "the translated try tests no call: a sample whose component divided by zero runs on"),
    Mutant("cloop-raised-flag-kept", "codegen/c.py", 'ind + "    rc_zerodiv = 0;"] + handler', '] + handler', RAISED,
           "the translated handler keeps the zero-division flag: the samples after one that raised stop too"),
    Mutant("cloop-raised-nested", "codegen/c.py", "if self._try and self.may_raise(s.test):",
           "if False and self._try and self.may_raise(s.test):",
           ("tests/test_codegen_corpus.py::test_try_except_in_the_c_loop_is_numbas_zero_division_exception",),
           "a translated try takes the branch of an if whose test divided by zero (numba jumps to the handler)"),
    Mutant("cloop-augmented-division", "codegen/c.py", 'if op == "/=" and self.tr.zero_division:',
           'if op == "/=" and not self.tr.zero_division:', AUGMENTED,
           "the C loop's a /= b divides without the zero check (C and numba disagree where b is 0)"),
    Mutant("cloop-range-int", "codegen/c.py", 'f"for ({self.tr.integer} {k} = {lo}', 'f"for (int {k} = {lo}',
           AUGMENTED, "the C loop's range counter a C int (a bound beyond 2**31 wraps)"),
    Mutant("observe-raised", "engine/loop.py",
           "        if code != Status.OK and status[i] == Status.OK:",
           "        if code != Status.OK and status[i] == Status.NONFINITE:", OPEN_LOOP,
           "the step API's measurement that raises leaves the sample running"),
    Mutant("cloop-sil-state", "engine/cloop.py", "for (j = 0; j < RC_NZ; j++) znew[j] = (double)s.z[j];",
           "for (j = 0; j < RC_NZ; j++) znew[j] = z[j];",
           ("tests/test_sil.py::test_generated_float64_law_gives_the_python_laws_bits_over_a_noisy_batch",),
           "a generated law's state never advances in the loop"),
    Mutant("cblocked-unfused", "engine/cblocked.py",
           'return f"fma({\', \'.join(self._as_float(a, self.expr(a)) for a in args)})"',
           'return "(({}) * ({}) + ({}))".format(*(self._as_float(a, self.expr(a)) for a in args))',
           CBLOCKED, "the blocked C build rounds a fused multiply-add twice"),
    Mutant("blockgen-kill-alive", "engine/blockgen.py", 'kill = (["alive[l] = False"] + ', "kill = ([] + ",
           ("tests/test_blocked.py::test_divergence_is_reported_per_sample",
            "tests/test_blocked.py::test_a_diverging_sample_does_not_rerun_the_batch"),
           "the generated blocked loop never marks a diverging lane stopped (counted out again each period)"),
    Mutant("blockgen-kill-zero", "engine/blockgen.py", 'lambda o, j: f"x[{o} + l] = 0.0"', 'lambda o, j: f"x[{o} + l] = x[{o} + l]"',
           ("tests/test_blocked.py::test_a_stopped_lane_is_zeroed_so_it_never_overflows",),
           "a stopped lane's state is not zeroed: it goes on diverging until it overflows"),
    Mutant("blockgen-fill-lane", "engine/blockgen.py", "else i0 + min(l, nb - 1)]", "else i0]",
           ("tests/test_blocked.py::test_blocked_matches_scalar_on_the_chapter4_loop",),
           "every lane of a block gets its first sample's parameters"),
    Mutant("cblocked-table-stride", "engine/cblocked.py", " * tab->cols_{v.attr} + ", " * tab->rows_{v.attr} + ",
           CBLOCKED, "the blocked C build reads a parameter table's rows with the wrong stride"),
    Mutant("lanes-constant-trig", "engine/lanes.py", "and modattr in _VMATH and all(self.invariant(a) for a in e.args):",
           "and modattr in _VMATH and False:", (TRIG_CONST,),
           "a cosine of a constant takes the small form: numba folds it, and its flag, into a silent NaN"),
    Mutant("lanes-invariant-ts", "engine/lanes.py", 'INVARIANT if a == "Ts" else PLAIN)', "PLAIN)", (TRIG_CONST,),
           "a cosine of the period takes the small form: numba computes it before the time loop, a silent NaN"),
    Mutant("blocked-noise-odd", "engine/blocked.py", "a = _u01(mix64(base + np.uint64(n)))",
           "a = _u01(mix64(base + np.uint64(n + 2)))",
           ("tests/test_blocked.py::test_odd_counts_of_noise_draw_the_scalar_kernels_numbers",),
           "the blocked kernel's last number of an odd count drawn from the wrong key"),
    Mutant("blocked-noise-pair", "engine/blocked.py", "out[(2 * p + 1) * BLOCK + l] = r * s",
           "out[(2 * p + 1) * BLOCK + l] = r * c", BLOCKGEN,
           "the blocked kernel's second number of a Box-Muller pair is the first one again"),
    Mutant("cblocked-fuse-sign", "engine/cblocked.py", "{a if isinstance(node.op, ast.Add) else '-(' + a + ')'}",
           "{a}", CBLOCKED, "c - a * b fused as c + a * b (in both builds alike)"),
    Mutant("cblocked-private-reads", "engine/cblocked.py",
           "        if row is None or row not in self.wrote[name]:\n            self.bad.add(name)\n", "", CBLOCKED,
           "a lane loop's buffer read before the loop writes it is kept in the loop's locals (uninitialised)"),
    Mutant("cblocked-private-stop", "engine/cblocked.py", "if row is not None and not self.stopped:",
           "if row is not None:", CBLOCKED,
           "rows a lane function writes after a possible early return count as written"),
    Mutant("cblocked-private-rebound", "engine/cblocked.py", "<= 64 and not rebound:", "<= 64:", CBLOCKED,
           "a loop whose body rebinds its name is walked with the name's range values (rows it never wrote)"),
    Mutant("cblocked-private-branch", "engine/cblocked.py", "if not (self.stopped or self.cond):",
           "if not self.stopped:", CBLOCKED, "a write in one branch of a conditional expression counts as certain"),
    Mutant("cvmath-flag", "engine/cvmath.py", "return (v & 9u) == 9u;", "return (v & 9u) != 0u;", CBLOCKED,
           "the C build's flag check takes either flag for both (reruns blocks the numba build does not)"),
    Mutant("cg-select-arms", "codegen/c.py", '"selr": "static inline {R} rc_selr({I} c, {R} a, {R} b) {{ return c ? a : b; }}"',
           '"selr": "static inline {R} rc_selr({I} c, {R} a, {R} b) {{ return c ? b : a; }}"', CBLOCKED,
           "vmath's conditional expressions in C take the other arm (its C build differs from numba's)"),
    Mutant("cg-lshift-signed", "codegen/c.py", 'return f"(({self.tr.integer})((unsigned {self.tr.integer})({a}) << {n}))"',
           'return f"(({self.tr.integer})((unsigned {self.tr.integer})({a}) << {max(n - 1, 0)}))"', CBLOCKED,
           "an int64 << in C shifts one bit short (vmath's logarithm and sign flip)"),
    Mutant("cg-tuple-return-order", "codegen/c.py", 'lines += [ind + f"    *rc_out{i} = _rv{n}_{i};" for i in range(len(ks))]',
           'lines += [ind + f"    *rc_out{i} = _rv{n}_{len(ks) - 1 - i};" for i in range(len(ks))]', CBLOCKED,
           "return a, b in C hands the caller b, a (vmath's sine-cosine pair)"),
    Mutant("vmath-sincos-turn-quadrant", "engine/vmath.py", "return _pick(q, s, c), _pick(q + 1, s, c)",
           "return _pick(q, s, c), _pick(q + 3, s, c)", CBLOCKED,
           "the noise's cosine taken from the wrong quadrant (numba and C alike)"),
    Mutant("blockgen-delay-slot", "engine/blockgen.py", "so = (k % (delay + 1))", "so = ((k + 1) % (delay + 1))",
           BLOCKGEN, "generated blocked loop writes the measurement where it reads it (no delay)"),
    Mutant("blockgen-noise-held", "engine/blockgen.py", "kn = k // noise_every", "kn = k",
           BLOCKGEN, "generated blocked loop redraws the noise every period"),
    Mutant("blockgen-measurement-seed", "engine/blockgen.py", "msd[l] = seeds[li] ^ _MSEED", "msd[l] = seeds[li]",
           BLOCKGEN, "generated blocked loop: measurement noise from the disturbance noise's seed"),
    # ---- sweeps ----
    Mutant("sweep-point-column", "sweeps/spec.py", '"point": np.repeat(np.arange(len(pts), dtype=np.int64), n)',
           '"point": np.tile(np.arange(len(pts), dtype=np.int64), n)', SWEEP("test_design_rows_points_draws_and_common_random_numbers"),
           "row i's grid point interleaved instead of blocked"),
    Mutant("sweep-loguniform", "sweeps/spec.py", 'np.exp(rng.uniform(np.log(r["low"]), np.log(r["high"]), n))',
           'rng.uniform(r["low"], r["high"], n)', SWEEP("test_loguniform_is_uniform_in_log"),
           "loguniform drawn uniform"),
    Mutant("sweep-n-chunks", "sweeps/spec.py", "return -(-self.n_rows // self.chunk)", "return self.n_rows // self.chunk",
           SWEEP("test_chunks_cover_every_row_once"), "the last partial chunk dropped"),
    Mutant("sweep-common-draws", "sweeps/spec.py", "cols[name] = np.tile(draw(r, n), len(pts))",
           "cols[name] = draw(r, n * len(pts))", SWEEP("test_design_rows_points_draws_and_common_random_numbers"),
           "fresh draws at every grid point (no common random numbers)"),
    Mutant("sweep-common-seeds", "sweeps/spec.py", 'cols["seed"] = np.tile(derive_seeds(self.seed, n), len(pts))',
           'cols["seed"] = derive_seeds(self.seed, n * len(pts))', SWEEP("test_design_rows_points_draws_and_common_random_numbers"),
           "fresh noise seeds at every grid point"),
    # ---- codegen ----
    Mutant("cg-square", "codegen/c.py", 'return f"(({a}) * ({a}))"', 'return f"(({a}) + ({a}))"', CORPUS("arith"),
           "x ** 2 written as x + x"),
    Mutant("cg-pow-arguments", "codegen/c.py", "return f\"{mathf('pow')}({a}, {b})\"",
           "return f\"{mathf('pow')}({b}, {a})\"", CORPUS("power"), "pow with its arguments swapped"),
    Mutant("cg-less-equal", "codegen/c.py", 'ast.LtE: "<="', 'ast.LtE: "<"', CORPUS("compare"), "<= written as <"),
    Mutant("cg-ifexp-branches", "codegen/c.py", "? {self.expr(e.body)} : {self.expr(e.orelse)})",
           "? {self.expr(e.orelse)} : {self.expr(e.body)})", CORPUS("branches"), "a if c else b with its branches swapped"),
    Mutant("cg-augmented-sub", "codegen/c.py", 'ast.Sub: "-="', 'ast.Sub: "+="', CORPUS("augmented"), "-= written as +="),
    Mutant("cg-range-start", "codegen/c.py", '("0", a[0], "1") if len(a) == 1', '("1", a[0], "1") if len(a) == 1',
           CORPUS("loops", "arrays"), "range(n) starts at 1"),
    Mutant("cg-sign-of-zero", "codegen/c.py", "(a < 0 ? ({R})-1 : a)", "(a < 0 ? ({R})-1 : ({R})1)", CORPUS("sign"),
           "sign(0) = 1 in C"),
    Mutant("cg-rmin", "codegen/c.py", "rc_rmin({R} a, {R} b) {{ return b < a ? b : a; }}",
           "rc_rmin({R} a, {R} b) {{ return b > a ? b : a; }}", CORPUS("minmax"), "min written as max"),
    # ---- claims judge ----
    Mutant("claims-factor", "studies/claims.py", "th = float(th) * c.factor + float(", "th = float(th) + float(",
           CLAIMS("test_threshold_is_reference_times_factor_plus_offset"), "the threshold's factor ignored"),
    Mutant("claims-offset", "studies/claims.py", "th = float(th) * c.factor + float(_value(c.offset",
           "th = float(th) * c.factor - float(_value(c.offset", CLAIMS("test_threshold_is_reference_times_factor_plus_offset"),
           "the threshold's offset subtracted"),
    Mutant("claims-finite", "studies/claims.py", "holds = bool(OPS[c.op](m, th)) and math.isfinite(m)",
           "holds = bool(OPS[c.op](m, th))", CLAIMS("test_each_operator_at_its_boundary_and_equality"),
           "an infinite measurement can pass"),
    Mutant("claims-margin-sign", "studies/claims.py", 'margin = (th - m) if c.op in ("<", "<=")',
           'margin = (m - th) if c.op in ("<", "<=")', CLAIMS("test_threshold_is_reference_times_factor_plus_offset"),
           "the margin of an upper bound with the wrong sign"),
    Mutant("claims-design-check-excused", "studies/claims.py", 'else "not reproduced" if spec.kind == "not reproduced"',
           'else "not reproduced" if spec.kind != "closed-loop"',
           CLAIMS("test_every_criterion_must_hold_and_the_kinds_decide_the_verdict"), "a failed design check excused"),
    Mutant("claims-wilson", "studies/claims.py", "z * z / (4 * n * n)) / den", "z * z / (4 * n)) / den",
           CLAIMS("test_wilson_bounds_solve_the_score_equation"), "Wilson half-width with z^2 / 4n"),
    Mutant("claims-min-n", "studies/claims.py", "if n < c.min_n or not finite:", "if n <= c.min_n or not finite:",
           CLAIMS("test_proportion_interval_and_min_n"), "a proportion on exactly min_n samples not judged"),
    Mutant("claims-ci-count", "studies/claims.py", 'd["ci"] = list(wilson(round(float(m) * n), n))',
           'd["ci"] = list(wilson(float(m), n))', CLAIMS("test_proportion_interval_and_min_n"),
           "the interval of a proportion given as a count"),
    Mutant("claims-list-index", "studies/claims.py", "node = node[int(part)]", "node = node[int(part) - 1]",
           CLAIMS("test_lookup_reads_nested_tables_and_list_entries"), "a list entry read one position early"),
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
    ap.add_argument("--area", action="append", metavar="AREA", help="only the mutants of this area (repeatable)")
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
    areas = [name for name, _ in AREAS]
    for name in a.area or ():
        if name not in areas:
            raise SystemExit(f"--area {name!r} is not one of {', '.join(areas)}")
    unknown = sorted(set(a.only or ()) - set(ids))
    if unknown:
        raise SystemExit(f"--only {unknown[0]!r} is not a mutant id (see --list)")
    chosen = [m for m in MUTANTS if (not a.only or m.id in a.only) and (not a.area or m.area in a.area)]
    if a.list:
        for m in chosen:
            print(f"{m.id:30s} {m.area:16s} {m.path:36s} {m.what}")
        return 0
    for m in chosen:                                   # every fragment present exactly once (read only)
        _check(ROOT, m)
    if a.check:
        print(f"{len(chosen)} mutants apply cleanly")
        return 0
    # area by area, cheapest first (AREAS order): each area's unmutated baseline, then its mutants, so a
    # run cut short still has valid verdicts for the areas it finished
    results, broken = [], []
    for name in areas:
        group = [m for m in chosen if m.area == name]
        if not group:
            continue
        if not a.no_baseline:
            tree = copy_tree()
            try:
                targets = sorted({t for m in group for t in m.tests})
                verdict, dt = run_tests(tree, targets, a.cache, a.timeout * 3)
            finally:
                shutil.rmtree(tree, ignore_errors=True)
            print(f"baseline of {name} (no mutation, {len(targets)} targets): "
                  f"{'passes' if verdict == 'survived' else 'FAILS'} ({dt:.0f} s)", flush=True)
            if verdict != "survived":
                broken.append(name)
                continue
        for m in group:
            tree = copy_tree()
            try:
                apply(tree, m)
                verdict, dt = run_tests(tree, m.tests, a.cache, a.timeout)
            finally:
                shutil.rmtree(tree, ignore_errors=True)
            results.append((m, verdict))
            print(f"{m.id:30s} {m.area:16s} {verdict:20s} {dt:6.0f} s  {m.what}", flush=True)
    if SOURCE != ROOT:
        shutil.rmtree(SOURCE, ignore_errors=True)
    killed = [m for m, v in results if v.startswith("killed")]
    survivors = [m for m, v in results if v == "survived"]
    if results:
        print(f"\nkilled {len(killed)} of {len(results)} mutants ({len(killed) / len(results):.1%})")
    print(f"\n{'area':16s} {'mutants':>8s} {'killed':>7s} {'rate':>7s}")
    for name, _ in AREAS:
        got = [v for m, v in results if m.area == name]
        if got:
            k = sum(v.startswith("killed") for v in got)
            print(f"{name:16s} {len(got):8d} {k:7d} {k / len(got):7.1%}")
    for m in survivors:
        print(f"  SURVIVED {m.id}: {m.what} ({m.path}: {m.old!r} -> {m.new!r})")
    for name in broken:
        print(f"  NOT RUN: the baseline of {name} fails (its mutants would count as killed)")
    if not results:
        return 2
    return 0 if not survivors and not broken else 1


def _check(tree: Path, m: Mutant) -> None:
    """The fragment occurs once, and every target names a test file and function that exist (a target that
    pytest cannot find would fail the run and count as a kill)."""
    f = tree / PKG / m.path
    n = f.read_text().count(m.old)
    if n != 1:
        raise SystemExit(f"mutant {m.id}: {m.old!r} occurs {n} times in {m.path} (must be once)")
    for t in m.tests:
        file, _, node = t.partition("::")
        path = tree / file
        if not path.is_file():
            raise SystemExit(f"mutant {m.id}: target {t!r}: no file {file}")
        func = node.split("[", 1)[0]
        if func and f"def {func}(" not in path.read_text():
            raise SystemExit(f"mutant {m.id}: target {t!r}: {file} has no test {func}")


if __name__ == "__main__":
    sys.exit(main())
