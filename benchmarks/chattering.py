#!/usr/bin/env python3
"""Chattering with the actuator in the loop: the DF and LPRS predictions of analysis/limit_cycle.py against the
engine (issue 33, part 7).

    PYTHONPATH=src python benchmarks/chattering.py [--out docs/figures/chattering_prediction.png]

A double integrator x2' = b v (b = 2) behind a first-order actuator 1 / (tau s + 1) (tau = 1-40 ms) or a
second-order one wn^2 / (s^2 + 2 zeta wn s + wn^2); ComposedSMC on sigma = lam x1 + x2 (lam = 1) with its
equivalent part, so the commanded sigma-dot w reaches sigma through W = b (s + lam) A / (s (s + lam b A)); the
law sampled at Ts = 1e-4 s (the delay Ts / 2 in the loop). Laws: the relay w = -k sgn(sigma) (k = 3), the boundary
layer -k sat(sigma / phi) and super-twisting (k1 = 3, k2 = 4). Measured: sigma over t in [1.5, 2] s of a 2 s run
from x1 = 0.01 (measure_cycle: the median cycle's half peak-to-peak, the mean period).
Prints the agreement table of docs/catalogue.md and saves the figure.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import control
import numpy as np

import robustctl as rc
from robustctl.analysis.limit_cycle import (Loop, first_order_actuator, measure_cycle, relay_df, relay_lprs,
                                            sampling_delay, saturation_df, second_order_actuator, super_twisting_df)
from robustctl.controllers.composed_smc import ComposedSMC
from robustctl.plants.statespace import StateSpace

B, LAM, TS, K1, K2 = 2.0, 1.0, 1e-4, 3.0, 4.0
TAUS = (1e-3, 2e-3, 5e-3, 10e-3, 20e-3, 40e-3)
SECOND = ((100.0, 0.5), (300.0, 0.3), (1000.0, 0.7))


def plant(kind, p):
    """[x1, x2, two actuator states], y = [x1, x2] (the first-order actuator's second state is unused)."""
    if kind == "lag":
        A = ((0, 1, 0, 0), (0, 0, B, 0), (0, 0, -1 / p[0], 0), (0, 0, 0, -1.0))
        Bu = ((0,), (0,), (1 / p[0],), (0,))
    else:
        wn, z = p
        A = ((0, 1, 0, 0), (0, 0, B, 0), (0, 0, 0, 1), (0, 0, -wn ** 2, -2 * z * wn))
        Bu = ((0,), (0,), (0,), (wn ** 2,))
    return StateSpace(A=A, B=Bu, C=((1, 0, 0, 0), (0, 1, 0, 0)), D=((0,), (0,)))


def loop(kind, p):
    """The loop from w to sigma, the sampling as the delay Ts / 2."""
    act = first_order_actuator(*p) if kind == "lag" else second_order_actuator(*p)
    s = control.tf("s")
    return Loop(B * (s + LAM) * act / (s * (s + LAM * B * act)), delay=sampling_delay(TS))


def phi_for(kind, p):
    """A boundary layer half as wide as the relay's k abs(W) at the phase crossover (so a cycle remains)."""
    L = loop(kind, p)
    return 0.5 * K1 * abs(L.response(L.phase_crossover()))


def run():
    """(case rows, predictions): every actuator x law, simulated in one batch."""
    acts = [("lag", (tau,)) for tau in TAUS] + [("second", p) for p in SECOND]
    cases = []
    for kind, p in acts:
        cases += [(kind, p, "relay", ComposedSMC(lam=LAM, reaching="constant", k=K1)),
                  (kind, p, "boundary layer", ComposedSMC(lam=LAM, reaching="saturation", k=K1, phi=phi_for(kind, p))),
                  (kind, p, "super-twisting", ComposedSMC(lam=LAM, reaching="super-twisting", k=K1, k2=K2))]
    x0 = np.zeros((len(cases), 4))
    x0[:, 0] = 0.01
    res = rc.simulate([plant(k, p) for k, p, _, _ in cases], [c[3] for c in cases], x0, t_final=2.0, Ts=TS)
    rows = []
    for i, (kind, p, name, law) in enumerate(cases):
        m = measure_cycle(res.t, LAM * res.x[i, :, 0] + res.x[i, :, 1], t_start=1.5)
        L = loop(kind, p)
        if name == "relay":
            pred = {"DF": relay_df(L, K1), "LPRS": relay_lprs(L, K1)}
        elif name == "boundary layer":
            pred = {"DF": saturation_df(L, K1, float(np.ravel(law.phi)[0]))}
        else:
            pred = {"DF": super_twisting_df(L, K1, K2)}
        rows.append((kind, p, name, m, pred))
    return rows


def table(rows) -> str:
    out = ["| actuator | law | measured a [m/s] | measured w [rad/s] | method | predicted a | a error | predicted w "
           "| w error |", "|---|---|---|---|---|---|---|---|---|"]
    for kind, p, name, m, pred in rows:
        act = f"lag {1e3 * p[0]:g} ms" if kind == "lag" else f"wn {p[0]:g}, zeta {p[1]:g}"
        for method, c in pred.items():
            out.append(f"| {act} | {name} | {m.amplitude:.3g} | {m.frequency:.4g} | {method} | {c.amplitude:.3g} | "
                       f"{100 * (c.amplitude / m.amplitude - 1):+.1f} % | {c.frequency:.4g} | "
                       f"{100 * (c.frequency / m.frequency - 1):+.1f} % |")
    return "\n".join(out)


def figure(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    styles = {"relay": "C0", "boundary layer": "C2", "super-twisting": "C3"}
    for name, color in styles.items():
        sel = [r for r in rows if r[0] == "lag" and r[2] == name]
        tau = np.array([1e3 * r[1][0] for r in sel])
        for j, q in enumerate(("amplitude", "frequency")):
            ax[j].plot(tau, [getattr(r[3], q) for r in sel], "o", color=color, label=f"{name}: simulated")
            ax[j].plot(tau, [getattr(r[4]["DF"], q) for r in sel], "--", color=color, label=f"{name}: DF")
            if name == "relay":
                ax[j].plot(tau, [getattr(r[4]["LPRS"], q) for r in sel], "-", color=color, label=f"{name}: LPRS")
    for a, lab in zip(ax, ("chattering amplitude of sigma [m/s]", "chattering frequency [rad/s]")):
        a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlabel("actuator time constant tau [ms]")
        a.set_ylabel(lab)
        a.grid(True, which="both", alpha=0.3)
    ax[0].legend(fontsize=7)
    fig.suptitle(f"Double integrator (b = {B:g}) behind 1/(tau s + 1), Ts = {TS:g} s: predicted vs simulated")
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs" / "figures"
                                         / "chattering_prediction.png"))
    a = ap.parse_args()
    rows = run()
    print(table(rows))
    figure(rows, a.out)
    print(f"figure: {a.out}")


if __name__ == "__main__":
    main()
