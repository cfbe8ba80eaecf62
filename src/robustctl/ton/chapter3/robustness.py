"""Chapter 3 study: the law designed on the nominal cart-pole, run on true plants whose M, m, l are
off by up to +-``spread`` (independent uniform factors), from the dissertation's start."""
from __future__ import annotations

import numpy as np
import pandas as pd

from ...analysis.metrics import joint_settling_time
from ...plants.cartpole import CartPole, CartPoleParams
from ...studies.base import ScenarioOutput, Setup, SweepTarget
from ..scenario import scenario
from ...studies.plotting import plt
from ...studies.schema import Num
from .common import CONVERGED, FAILED, OUTCOMES, classify, law, x0


def setup(p: dict) -> Setup:
    """The law of ``p`` (its M1, k, ...) on the nominal cart-pole (factors 1) from the study's start."""
    return Setup(CartPole(CartPoleParams(**p["nominal"])), law(p), x0(p), t_final=p["t_final"], Ts=p["Ts"],
                 record_every=p["record_every"])


def build(p: dict) -> dict:
    """``M1=VALUE``: the law for each M1 studied, on the nominal plant (the study replaces it by the
    perturbed plants)."""
    return {f"M1={M1}": setup({**p, "M1": M1}) for M1 in p["M1_values"]}


def run(p: dict, seed: int) -> ScenarioOutput:
    n, w = int(p["n_samples"]), p["spread"]
    f = 1.0 + w * (2.0 * np.random.default_rng(seed).random((n, 3)) - 1.0)      # factors on M, m, l
    m, rows, out = {"n_samples": n, "spread": w, "per_M1": []}, [], {}
    for M1 in p["M1_values"]:
        res, cls, settle = evaluate({**p, "M1": M1}, f, seed=seed)
        ok = cls == CONVERGED
        out[M1] = (cls, settle)
        m["per_M1"].append({"M1": M1, "success_rate": float(ok.mean()), "failed": float(np.mean(cls == FAILED)),
                           "settle_median": float(np.nanmedian(settle)) if ok.any() else float("nan"),
                           "settle_p95": float(np.nanpercentile(settle, 95)) if ok.any() else float("nan"),
                           "peak_u_max": float(np.nanmax(res.u_peak[:, 0]))})
        rows.append(pd.DataFrame({"M1": M1, "M_factor": f[:, 0], "m_factor": f[:, 1], "l_factor": f[:, 2],
                                  "outcome": cls, "settle": settle, "peak_u": res.u_peak[:, 0], "status": res.status}))
    first, last = m["per_M1"][0], m["per_M1"][-1]       # the dissertation's M1 and the largest one studied
    m["success_rate_dissertation_M1"] = first["success_rate"]
    m["success_rate_largest_M1"] = last["success_rate"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    for M1, (cls, settle) in out.items():
        axes[0].hist(settle[cls == CONVERGED], bins=30, histtype="step", label=f"M1 = {M1:g}")
    axes[0].set_xlabel("settling time [s]")
    axes[0].set_ylabel("plants")
    axes[0].legend(fontsize=8)
    cls0 = out[p["M1_values"][0]][0]
    sc = axes[1].scatter(f[:, 0], f[:, 2], c=cls0, cmap="RdYlGn", vmin=0, vmax=2, s=8)
    axes[1].set_xlabel("M true / nominal")
    axes[1].set_ylabel("l true / nominal")
    axes[1].set_title(f"outcome with M1 = {p['M1_values'][0]:g}", fontsize=9)
    fig.colorbar(sc, ax=axes[1], label="0 failed, 1 returning, 2 converged")
    fig.suptitle(f"Sequential SMC on {n} plants with M, m, l off by up to +-{100 * w:.0f} %", fontsize=10)
    fig.tight_layout()
    return ScenarioOutput(metrics=m, claims=[], figures={"robustness": fig},
                          tables={"samples": pd.concat(rows, ignore_index=True)})


#: the study's kernel (its sweep target's too, so a sweep's sample has the scenario's bits), a setting of the
#: study, never of how many samples one call holds: the scalar one, since the cart-pole's plant and law make
#: arrays in the time loop (the blocked kernel would run them scalar anyway, as fast: docs/performance.md)
KERNEL = "scalar"


def evaluate(p: dict, f: np.ndarray, **seeding):
    """The law of ``p`` (its M1, k, ...) from the study's start on plants whose M, m, l are the nominal
    ones times the rows of ``f``: the result, outcome codes and settling times (NaN unless converged)."""
    nominal = CartPoleParams(**p["nominal"])
    res = setup(p).simulate(plant=[CartPole(nominal.scaled(*row)) for row in f], kernel=KERNEL, **seeding)
    cls = classify(res, p["conv_tol"], p["window"], p["k2"])
    return res, cls, np.where(cls == CONVERGED, joint_settling_time(res.t, res.x, p["conv_tol"]), np.nan)


def sweep_evaluate(p: dict, values: dict, seeds) -> tuple[dict, object]:
    """One batch of a sweep: :func:`evaluate` on the factors ``M_factor``, ``m_factor``, ``l_factor``."""
    f = np.column_stack([np.asarray(values[k], dtype=float) for k in ("M_factor", "m_factor", "l_factor")])
    res, cls, settle = evaluate(p, f, seeds=seeds)
    return {"status": res.status, "t_fail": res.t_fail, "outcome": np.asarray(OUTCOMES)[cls], "settle": settle,
            "peak_u": res.u_peak[:, 0], "converged": cls == CONVERGED}, res


SWEEP = SweepTarget(                   # settle [s]: every state within conv_tol for good; peak_u [N]
    variables={k: (lambda p: 1.0) for k in ("M_factor", "m_factor", "l_factor")},
    batch=frozenset({"M_factor", "m_factor", "l_factor"}),
    metrics=("status", "t_fail", "outcome", "settle", "peak_u", "converged"), evaluate=sweep_evaluate,
    checks={k: Num(0.0, open_lo=True, why="a factor on the true M, m or l") for k in ("M_factor", "m_factor", "l_factor")})

SCENARIO = scenario("cartpole-robustness", 3, "Cart-pole sequential SMC: Monte Carlo over M, m, l (+-30 %)",
                    "nominal design on perturbed true plants: success rate and settling times", run,
                    quick={"n_samples": 100}, sweep=SWEEP, build=build)
