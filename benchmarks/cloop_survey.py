"""Survey: a kernel's C build against its numba build, bit for bit, over the library's combinations.

Every plant and law of the library that builds with its defaults, paired where the sizes agree (at most
``--per-plant`` laws per plant and ``--per-law`` plants per law), each pair under four settings (defaults;
RK4 with 2 substeps, held disturbance noise, sensor noise and a 1-period delay, saturation and a rate limit;
Euler with 3 substeps and a 3-period delay; Heun with saturation), a batch of two samples; then every
estimator composed with a law (``observed``), the quadrotor laws through ``RotorMixer`` and on a lagged
plant, every plant with a disturbance under ``SumOfSines``, and the cases of ``robustctl.codegen.examples``.
Prints one line per run (``ok`` / ``DIFF`` with the fields that differ / ``ERR``) and exits 1 on any DIFF.

    python benchmarks/cloop_survey.py [--per-plant 3] [--per-law 2] [--t-final 0.5] [--kernel blocked]

``--kernel scalar`` (default) compares the scalar kernel's builds (``ROBUSTCTL_SCALAR=numba``), ``--kernel
blocked`` the blocked kernel's (``ROBUSTCTL_BLOCKED=numba``; a combination the blocked kernel cannot rewrite
runs scalar in both and says so). Each new combination costs a numba compile (about 4 CPU s scalar, 10-15
blocked); the C builds about 0.3 s scalar, 1 s blocked.
"""
from __future__ import annotations

import argparse
import importlib
import inspect
import os
import pkgutil
import sys
import warnings

import numpy as np

import robustctl as rc

FIELDS = ("x", "u", "v", "r", "z", "u_peak", "status", "t_fail", "y")


def instances(pkg: str, base) -> list:
    """One default instance of every public class of ``robustctl.<pkg>`` that is a ``base`` and builds."""
    out, mod = [], importlib.import_module(f"robustctl.{pkg}")
    for info in pkgutil.iter_modules(mod.__path__):
        m = importlib.import_module(f"robustctl.{pkg}.{info.name}")
        for name, cls in vars(m).items():
            if inspect.isclass(cls) and cls.__module__ == m.__name__ and not name.startswith("_") \
                    and issubclass(cls, base) and cls is not base:
                try:
                    obj = cls()
                    if isinstance(obj, (rc.Plant, rc.Controller)):
                        obj.nu, obj.ny                  # noqa: B018 (an abstract base declares no sizes)
                except Exception:                  # noqa: BLE001 (needs arguments, or a base class)
                    continue
                out.append(obj)
    return out


KERNEL = ["scalar"]


def both(*args, **kw):
    """(C build, numba build) of the same run, on the kernel of ``--kernel``."""
    env = "ROBUSTCTL_SCALAR" if KERNEL[0] == "scalar" else "ROBUSTCTL_BLOCKED"
    os.environ.pop(env, None)
    c = rc.simulate(*args, kernel=KERNEL[0], **kw)
    os.environ[env] = "numba"
    try:
        n = rc.simulate(*args, kernel=KERNEL[0], **kw)
    finally:
        os.environ.pop(env, None)
    return c, n


BAD = []


def check(label, *args, **kw) -> None:
    try:
        c, n = both(*args, **kw)
    except Exception as e:                          # noqa: BLE001 (a survey: report and go on)
        print(f"ERR  {label}: {type(e).__name__}: {str(e)[:160]}", flush=True)
        return
    bad = [f for f in FIELDS if getattr(c, f) is not None
           and not np.array_equal(getattr(c, f), getattr(n, f), equal_nan=True)]
    if bad:
        BAD.append(label)
    print(f"{'DIFF' if bad else 'ok  '} {label} [{c.info['kernel']} {c.info['build']} / {n.info['kernel']} "
          f"{n.info['build']}] {' '.join(bad)}", flush=True)


def runs(plant, law, **kw) -> bool:
    """The pair builds and runs (a plant with every slot, a law whose reference is the default)."""
    try:
        rc.simulate(plant, law, np.full(plant.nx, 0.1), t_final=0.01, Ts=1e-3, **kw)
    except Exception:                              # noqa: BLE001
        return False
    return True


def settings(plant):
    noise = rc.GaussianNoise(std=0.3, every=2) if plant.nd else None
    yield "defaults", {}
    yield "rk4x2 noise sensor limits", dict(method="rk4", substeps=2, sensor=rc.Sensor(noise_std=1e-2, delay=1),
                                            limits=rc.Limits(umin=-1.0, umax=1.0, rate=50.0), seed=3,
                                            **({"noise": noise} if noise else {}))
    yield "euler x3 delay 3", dict(method="euler", substeps=3, sensor=rc.Sensor(delay=3))
    yield "heun saturated", dict(method="heun", limits=rc.Limits(umin=-0.5, umax=0.5))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-plant", type=int, default=3)
    ap.add_argument("--per-law", type=int, default=2)
    ap.add_argument("--t-final", type=float, default=0.5)
    ap.add_argument("--kernel", choices=("scalar", "blocked"), default="scalar")
    a = ap.parse_args(argv)
    KERNEL[0] = a.kernel
    warnings.simplefilter("ignore")
    plants, laws = instances("plants", rc.Plant), instances("controllers", rc.Controller)
    T = dict(t_final=a.t_final, Ts=1e-3)
    per_plant, per_law = {}, {}
    for law in laws:
        for p in plants:
            pn, ln = type(p).__name__, type(law).__name__
            if law.nu != p.nu or (law.ny is not None and law.ny != p.ny):
                continue
            if per_plant.get(pn, 0) >= a.per_plant or per_law.get(ln, 0) >= a.per_law:
                continue
            if not runs(p, law):                   # needs a reference, not a full plant, ...
                continue
            x0 = np.full(p.nx, 0.1)
            per_plant[pn] = per_plant.get(pn, 0) + 1
            per_law[ln] = per_law.get(ln, 0) + 1
            for name, kw in settings(p):
                check(f"{pn} + {ln} ({name})", [p, p], law, [x0, -2 * x0], **T, **kw)
    from robustctl.controllers.observed import observed
    from robustctl.estimators.base import Estimator
    for est in instances("estimators", Estimator):
        for law in laws:
            try:
                ob = observed(est, law)
            except Exception:                      # noqa: BLE001
                continue
            p = next((p for p in plants if ob.nu == p.nu and (ob.ny is None or ob.ny == p.ny)), None)
            if p is None:
                continue
            if not runs(p, ob):
                continue
            x0 = np.full(p.nx, 0.1)
            check(f"observed({type(est).__name__}, {type(law).__name__}) on {type(p).__name__}", p, ob, [x0, -x0],
                  **T, sensor=rc.Sensor(noise_std=1e-3, delay=1), seed=5)
            break
    from robustctl.actuators.rotor_mixer import RotorMixer
    from robustctl.controllers.pid_quadrotor import PidQuadrotor
    from robustctl.controllers.rise_quadrotor import RiseQuadrotor
    from robustctl.controllers.rise_quadrotor_aw import RiseQuadrotorAW
    from robustctl.controllers.smc_quadrotor import SmcQuadrotor
    from robustctl.plants.lagged import lagged
    from robustctl.plants.quadrotor import Quadrotor
    from robustctl.references.ramp_sine import quadrotor_trajectory
    q0 = [0.0, 0.1, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0]
    for law in (RiseQuadrotor(), RiseQuadrotorAW(), SmcQuadrotor(), SmcQuadrotor(switching="sat"), PidQuadrotor()):
        ln = type(law).__name__
        check(f"Quadrotor + {ln} + RotorMixer, noise", Quadrotor(), law, q0, **T, reference=quadrotor_trajectory(),
              actuator=RotorMixer(f_max=38.0), noise=rc.GaussianNoise(std=0.2), seed=2)
        lq = lagged(Quadrotor(), tau=0.02, rate=50.0)
        check(f"lagged Quadrotor + {ln}, rk3 x2", lq, law, lq.lagged_x0(q0), **T, reference=quadrotor_trajectory(),
              substeps=2, method="rk3")
    from robustctl.disturbances.sines import SumOfSines
    for p in plants:
        if not p.nd:
            continue
        dist = SumOfSines(amplitude=((0.5,),) * p.nd, omega=((3.0,),) * p.nd, offset=(0.1,) * p.nd)
        law = next((law for law in laws if law.nu == p.nu and (law.ny is None or law.ny == p.ny)
                    and runs(p, law, disturbance=dist)), None)
        if law is None:
            continue
        check(f"{type(p).__name__} + {type(law).__name__} + SumOfSines, heun", p, law, np.full(p.nx, 0.1), **T,
              disturbance=dist, method="heun", noise=rc.GaussianNoise(std=0.1, every=4), seed=9)
    from robustctl.codegen.examples import CASES
    for name, make in CASES.items():
        case = make()
        extra = dict(reference=case.get("reference"), actuator=case.get("actuator"))
        check(f"example {name}", case["plant"], case["controller"], case["x0"], **T, **extra)
        check(f"example {name}, delay 2, rate limit, rk3 x2, t0 0.5", case["plant"], case["controller"], case["x0"],
              **T, **extra, sensor=rc.Sensor(noise_std=1e-3, delay=2), limits=rc.Limits(rate=100.0), method="rk3",
              substeps=2, record_every=3, seed=4, t0=0.5)
    print(f"\n{len(BAD)} combination(s) differ" + (": " + "; ".join(BAD) if BAD else ""))
    return 1 if BAD else 0


if __name__ == "__main__":
    sys.exit(main())
