"""A robustctl law in a fixed-rate loop talking to an external process over a pipe.

The child process stands for a simulator or a hardware bridge: it reads one command line
``u0 u1 ...`` and answers one measurement line ``y0 y1 ...``. The controller loop runs at a
fixed period (deadline-scheduled with ``time.perf_counter``) and reports missed deadlines.

    python examples/step_over_pipe.py [--seconds 2] [--rate 200]
"""
import argparse
import subprocess
import sys
import time

import numpy as np

from robustctl.controllers.sequential_smc_cartpole import SequentialSmcCartPole

CHILD = r"""
import sys, numpy as np
from robustctl.plants.cartpole import CartPole
p, x, dt = CartPole(), np.array([0.725, 0.715, np.radians(-3.61), np.radians(-11.75)]), float(sys.argv[1])
print(" ".join(repr(float(v)) for v in x), flush=True)
for line in sys.stdin:
    u = float(line.split()[0])
    for _ in range(10):                                   # RK1 substeps of the true plant
        x = x + dt / 10 * p.rhs(0.0, x, u)
    print(" ".join(repr(float(v)) for v in x), flush=True)
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--rate", type=float, default=200.0, help="loop rate [Hz]")
    a = ap.parse_args()
    Ts = 1.0 / a.rate
    child = subprocess.Popen([sys.executable, "-c", CHILD, repr(Ts)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             text=True, bufsize=1)
    law = SequentialSmcCartPole().stepper(Ts)
    y = np.array(child.stdout.readline().split(), dtype=float)
    law.init(0.0, y)
    missed, t0 = 0, time.perf_counter()
    n = int(a.seconds * a.rate)
    for k in range(n):
        u = law.step(k * Ts, y)
        child.stdin.write(f"{float(u[0])!r}\n")
        y = np.array(child.stdout.readline().split(), dtype=float)
        deadline = t0 + (k + 1) * Ts
        slack = deadline - time.perf_counter()
        if slack > 0:
            time.sleep(slack)
        else:
            missed += 1
    child.stdin.close()
    child.wait()
    print(f"{n} periods at {a.rate:g} Hz, {missed} missed deadlines; theta = {y[2]:.4f} rad, z = {y[0]:.3f} m")


if __name__ == "__main__":
    main()
