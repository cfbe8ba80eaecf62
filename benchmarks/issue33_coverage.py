#!/usr/bin/env python3
"""Every law and estimator of issue 33 through the engine, the step API and generated C (issue 33, part 9).

    PYTHONPATH=src python benchmarks/issue33_coverage.py        # about 40 CPU s with an empty kernel cache

Each case is a gallery law (robustctl.gallery, built from its parameter file with the defaults) or, for
IntegralSMC (no reference, so no gallery set-point task), a regulation of the same DC motor from theta = 0.5 rad.
Per case: ``simulate`` over 0.5 s at Ts = 1 ms (status, max |u|); the step API (``law.stepper(Ts)`` and
``law.step_once``) fed the run's measurements and references, its commands against the engine's (max relative
difference); the generated C (``robustctl.codegen.harness.build``, gcc -O2 -Wall -Wextra -Werror; replayed the
same way). Prints one markdown row per case (the columns of the table in docs/catalogue.md).
"""
from __future__ import annotations

import subprocess
import tempfile
from pathlib import Path

import numpy as np

import robustctl as rc
from robustctl.codegen import generate
from robustctl.codegen.harness import build, replay
from robustctl.controllers.integral_smc import IntegralSMC
from robustctl.gallery.registry import scenarios
from robustctl.plants.dc_motor import DCMotorFriction

T_FINAL, TS = 0.5, 1e-3
GALLERY = {"gallery-dc-motor": ("dc_motor", ["adaptive_smc", "adaptive_super_twisting", "event_triggered",
                                             "continuous_twisting", "generalized_super_twisting",
                                             "implicit_super_twisting", "quasi_continuous_r2", "nested_r2_levant",
                                             "quasi_continuous_r2_implicit_levant", "super_twisting_sta_observer",
                                             "super_twisting_utkin_observer"]),
           "gallery-two-link-arm": ("two_link_arm", ["unit_vector_sta"])}
STRICT = ("-O2", "-Wall", "-Wextra", "-Werror")


def cases():
    sc = {s.name: s for s in scenarios()}
    for name, (mod, laws) in GALLERY.items():
        m = __import__(f"robustctl.gallery.{mod}", fromlist=["build"])
        built = m.build(sc[name].resolve())
        for law in laws:
            s = built[law]
            yield f"{name}: {law}", s.plant, s.controller, s.x0, s.reference
    motor = DCMotorFriction(J=0.01, Kt=0.05, b=0.001, Tc=0.02)    # a_v = -0.1, b = 5; poles -5, -5; M > Tc/J = 2
    law = IntegralSMC(m=1, C=((5.0, 1.0),), A_nominal=((0.0, 1.0), (0.0, -0.1)), B_nominal=((0.0,), (5.0,)),
                      K=((5.0, 1.98),), M=(3.0,))
    yield "DC motor, regulation from 0.5 rad: IntegralSMC", motor, law, [0.5, 0.0], None


def check(label, plant, law, x0, ref) -> dict:
    row = {"case": label}
    res = rc.simulate(plant, law, x0, t_final=T_FINAL, Ts=TS, reference=ref)
    n = res.t.size - 1
    Y, U = np.asarray(res.measured[0, :n]), res.u[0, :n]
    R = res.r[0, :n] if ref is not None else np.zeros((n, 0))
    rk = (lambda k: R[k]) if R.shape[1] else (lambda k: None)
    scale = max(float(np.max(np.abs(U))), 1e-300)
    row["engine"] = f"status {int(res.status[0])}, max abs(u) {np.max(np.abs(U)):.3g}"
    st = law.stepper(Ts=TS)
    st.init(0.0, Y[0], rk(0))
    Us = np.array([st.step(k * TS, Y[k], rk(k)).copy() for k in range(n)])
    z = law.initial_state(0.0, Y[0], rk(0))
    Uo = []
    for k in range(n):
        u, z = law.step_once(z, k * TS, Y[k], rk(k), TS)
        Uo.append(np.array(u, copy=True))
    row["step"] = (f"Stepper {np.max(np.abs(Us - U)) / scale:.1e}, "
                   f"step_once {np.max(np.abs(np.array(Uo) - U)) / scale:.1e}")
    with tempfile.TemporaryDirectory() as d:
        try:
            Uc = replay(build(law, Path(d) / "s", Ts=TS, ny=Y.shape[1], nr=R.shape[1], cflags=STRICT), Y, R)
            row["C"] = f"{np.max(np.abs(Uc - U)) / scale:.1e} (harness -Werror)"
        except rc.errors.RobustCtlError as e:
            # the law's own .c alone with the strict flags, then the harness with its default -O2
            h, c = generate(law, TS, name="law")
            (Path(d) / "law.h").write_text(h)
            (Path(d) / "law.c").write_text(c)
            own = subprocess.run(["gcc", "-std=c99", *STRICT, "-c", str(Path(d) / "law.c"), "-o",
                                  str(Path(d) / "law.o")], capture_output=True, text=True).returncode
            Uc = replay(build(law, Path(d) / "o", Ts=TS, ny=Y.shape[1], nr=R.shape[1]), Y, R)
            first = str(e).splitlines()[2].strip() if len(str(e).splitlines()) > 2 else str(e)
            row["C"] = (f"{np.max(np.abs(Uc - U)) / scale:.1e} (harness -O2); law.c -Werror rc {own}; "
                        f"harness -Werror failed: {first}")
    return row


def main():
    print("| case | engine (simulate) | step API (rel. to engine) | generated C (rel. to engine) |")
    print("|---|---|---|---|")
    for case in cases():
        r = check(*case)
        print(f"| {r['case']} | {r['engine']} | {r['step']} | {r['C']} |")


if __name__ == "__main__":
    main()
