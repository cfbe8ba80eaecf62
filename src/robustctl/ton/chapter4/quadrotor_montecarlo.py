"""Chapter 4 robustness: Monte Carlo over Dg (each b_i in (b_min, 1]) and noise seeds, RISE beside
PID and sign / boundary-layer SMC on the same samples, plus the continuity of each law's u."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ...analysis.metrics import chattering, max_increment
from ...analysis.montecarlo import run_chunked, settled_by, tracking_summary
from ...disturbances import GaussianNoise
from ...plants.quadrotor import Quadrotor
from ...references.ramp_sine import quadrotor_trajectory
from ...studies.base import ScenarioOutput, Setup, SweepTarget, nan_quiet, one_value
from ..scenario import scenario
from ...studies.plotting import plt
from ...studies.schema import OneOf
from ..schemas import B_GAIN
from .laws import LABELS, LAWS
from .laws import build as build_law

CHATTER_HZ = 20.0


#: the study's kernel: a Monte Carlo batch on the blocked one (its sweep target too, so a sweep's sample
#: has the scenario's bits); a setting of the study, never of how many samples one call holds
KERNEL = "blocked"


def draw_b(n: int, b_min: float, seed: int) -> np.ndarray:
    """b_i uniform on (b_min, 1], (n, 4), from ``seed``."""
    u = np.random.default_rng(seed).random((n, 4))          # [0, 1)
    return 1.0 - (1.0 - b_min) * u


def min_b_bins(b, ok, edges):
    mb = b.min(1)
    idx = np.clip(np.digitize(mb, edges) - 1, 0, len(edges) - 2)
    return [float(ok[idx == k].mean()) if np.any(idx == k) else float("nan") for k in range(len(edges) - 1)]


def setup(p: dict, law: str) -> Setup:
    """Law ``law`` on the nominal-case plant (Dg = diag(b_nominal)) with the study's reference (amplitude
    from degrees), noise, horizon and records; the Monte Carlo replaces the plant by the drawn ones."""
    return Setup(Quadrotor(b=tuple(p["b_nominal"])), build_law(law, p), p["x0"], t_final=p["t_final"], Ts=p["Ts"],
                 reference=quadrotor_trajectory(math.radians(p["amplitude_deg"])),
                 noise=GaussianNoise(std=tuple(p["noise_std"]), every=p["noise_every"]), record_every=p["record_every"])


def continuity_setup(p: dict, law: str, Ts: float) -> Setup:
    """Law ``law`` on the nominal-case plant without noise over ``t_detail`` at period ``Ts``."""
    return setup(p, law).replace(t_final=p["t_detail"], Ts=Ts, noise=None, record_every=1)


def build(p: dict) -> dict:
    """``LAW`` (the Monte Carlo's loop, nominal plant) and ``LAW/continuity``, ``LAW/continuity_half_Ts``
    for each law of ``laws``."""
    out = {}
    for law in p["laws"]:
        out[law] = setup(p, law)
        out[f"{law}/continuity"] = continuity_setup(p, law, p["Ts"])
        out[f"{law}/continuity_half_Ts"] = continuity_setup(p, law, p["Ts"] / 2)
    return out


def reduction(p: dict):
    """The study's per-sample reduction (status, settling, peak thrust, final error)."""
    return tracking_summary(p["tol"], channels=slice(0, 4))


def deadline(p: dict) -> float:
    """Success: settled (and staying) within tol by this time."""
    return p["t_final"] - p["hold"]


@nan_quiet()                     # a bin or a law with no sample gives NaN (its claim then says so)
def run(p: dict, seed: int) -> ScenarioOutput:
    n = int(p["n_samples"])
    b = draw_b(n, p["b_min"], seed)
    plants = [Quadrotor(b=tuple(row)) for row in b]
    reduce, setups = reduction(p), build(p)
    study = {law: run_chunked(plants, setups[law].controller, p["x0"], seed=seed, reduce=reduce, chunk=p["chunk"],
                              **{**setups[law].settings(), "kernel": KERNEL}) for law in p["laws"]}
    edges = np.linspace(0.0, 1.0, 11)
    half = b.min(1) >= 0.5                                    # the dissertation's "up to 50 %"
    m, rows = {"n_samples": n, "b_min": p["b_min"], "tol": p["tol"], "min_b_bin_edges": edges.tolist()}, []
    for law, s in study.items():
        ok = settled_by(s, deadline(p))
        st = s["settle"][ok]
        m[law] = {"success_rate": float(ok.mean()), "success_rate_b_ge_0.5": float(ok[half].mean()),
                  "failed_numerically": int(np.sum(s["status"] != 0)),
                  "settle_median": float(np.median(st)) if st.size else float("nan"),
                  "settle_p95": float(np.percentile(st, 95)) if st.size else float("nan"),
                  "peak_u1_median": float(np.nanmedian(s["peak_u"])), "peak_u1_max": float(np.nanmax(s["peak_u"])),
                  "frac_peak_above_limit": float(np.mean(s["peak_u"] > p["thrust_limit"])),
                  "success_by_min_b": min_b_bins(b, ok, edges)}
        study[law]["ok"] = ok
        rows.append(pd.DataFrame({"law": law, "b1": b[:, 0], "b2": b[:, 1], "b3": b[:, 2], "b4": b[:, 3],
                                  "seed": s["seeds"].astype(np.uint64).astype(str), "status": s["status"],
                                  "settle": s["settle"], "peak_u1": s["peak_u"], "success": ok}))
    cont = continuity(p, setups, seed)
    m["continuity"] = cont
    r = m["rise"]
    sb = np.asarray(r["success_by_min_b"], float)
    m.update({"n_b_ge_half": int(half.sum()), "rise_success_rate_b_ge_half": r["success_rate_b_ge_0.5"],
              "rise_success_worst_bin_min_b_ge_half": float(np.nanmin(sb[5:])),
              "rise_success_bin_min_b_below_0_1": float(np.nanmax(sb[:1])),
              "du_ratio_rise": cont["rise"]["du_ratio"], "du_ratio_smc_sign": cont["smc-sign"]["du_ratio"],
              "chattering_ratio_rise_to_smc_sign": cont["rise"]["chattering_u1"] / cont["smc-sign"]["chattering_u1"]})
    return ScenarioOutput(metrics=m, claims=[], figures=figures(p, b, study, m),
                          tables={"samples": pd.concat(rows, ignore_index=True),
                                  "summary": pd.DataFrame({k: v for k, v in m.items() if k in study}).T.drop(
                                      columns="success_by_min_b")})


def continuity(p, setups, seed) -> dict:
    """Each law on the nominal-case plant (Dg of Section 4.5), no noise, at Ts and Ts/2."""
    out = {}
    for law in p["laws"]:
        du, chat = [], None
        for Ts, key in ((p["Ts"], "continuity"), (p["Ts"] / 2, "continuity_half_Ts")):
            res = setups[f"{law}/{key}"].simulate(seed=seed)
            du.append(float(max_increment(res.u[0, int(1.0 / Ts):, 0])))      # after the first second
            if chat is None:
                chat = float(chattering(res.t, res.u[0, :, 0], cutoff_hz=CHATTER_HZ, t_start=2.0))
        out[law] = {"max_du1": du[0], "max_du1_half_Ts": du[1], "du_ratio": du[0] / du[1], "chattering_u1": chat}
    return out


def figures(p, b, study, m):
    laws = list(study)
    fig1, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    centers = 0.5 * (np.array(m["min_b_bin_edges"][1:]) + np.array(m["min_b_bin_edges"][:-1]))
    for law in laws:
        axes[0].plot(centers, m[law]["success_by_min_b"], "o-", label=LABELS[law])
        st = study[law]["settle"][study[law]["ok"]]
        if st.size:
            axes[1].hist(st, bins=40, histtype="step", label=LABELS[law])
        axes[2].hist(np.clip(study[law]["peak_u"], 0, 1000), bins=60, histtype="step", label=LABELS[law])
    axes[2].axvline(p["thrust_limit"], color="k", ls="--", lw=1, label="152 N")
    for ax, xl in zip(axes, ("min_i b_i", "settling time [s]", "peak |u1| [N] (clipped at 1000)")):
        ax.set_xlabel(xl)
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("success rate")
    axes[1].set_ylabel("samples")
    axes[0].legend(fontsize=7)
    axes[2].legend(fontsize=7)
    fig1.suptitle(f"Monte Carlo over Dg, {m['n_samples']} samples, b_i ~ U({p['b_min']:g}, 1], noise seeds", fontsize=10)
    fig1.tight_layout()
    ok = study["rise"]["ok"] if "rise" in study else study[laws[0]]["ok"]
    fig2, ax = plt.subplots(figsize=(5.5, 4.5))
    ax.scatter(b[ok, 0], b[ok, 1:].min(1), s=2, c="tab:green", label="converged")
    ax.scatter(b[~ok, 0], b[~ok, 1:].min(1), s=6, c="tab:red", label="failed")
    ax.set_xlabel("b1 (thrust gain)")
    ax.set_ylabel("min(b2, b3, b4) (attitude gains)")
    ax.set_title("Where RISE fails (each point one sample)", fontsize=10)
    ax.legend(fontsize=8)
    fig2.tight_layout()
    return {"montecarlo_distributions": fig1, "montecarlo_failure_region": fig2}


def sweep_evaluate(p: dict, values: dict, seeds) -> tuple[dict, object]:
    """One batch of a sweep: law ``values["law"]`` (constant) on the plants b1..b4 (per sample),
    with this study's :func:`setup` and success test; one noise seed per sample."""
    b = np.column_stack([np.asarray(values[f"b{i}"], dtype=float) for i in range(1, 5)])
    res = setup(p, one_value(values, "law")).simulate(plant=[Quadrotor(b=tuple(row)) for row in b], seeds=seeds,
                                                      kernel=KERNEL)
    s = reduction(p)(res)
    return {"status": s["status"], "t_fail": res.t_fail, "settle": s["settle"], "peak_u1": s["peak_u"],
            "final_err": s["final_err"], "success": settled_by(s, deadline(p))}, res


SWEEP = SweepTarget(       # law: one of LABELS; b1..b4 default b_nominal; settle [s], peak_u1 [N], final_err (e/tol)
    variables={"law": lambda p: "rise", **{f"b{i}": (lambda p, i=i: p["b_nominal"][i - 1]) for i in range(1, 5)}},
    batch=frozenset({"b1", "b2", "b3", "b4"}),
    metrics=("status", "t_fail", "settle", "peak_u1", "final_err", "success"),
    evaluate=sweep_evaluate,
    checks={"law": OneOf(LAWS), **{f"b{i}": B_GAIN for i in range(1, 5)}})

SCENARIO = scenario("quadrotor-montecarlo", 4, "Monte Carlo over Dg: RISE vs PID vs sign / boundary-layer SMC",
                    "10,000 samples of b_i in (0, 1] with noise; success, settling, peak thrust, failure region",
                    run, quick={"n_samples": 200, "chunk": 100}, sweep=SWEEP, build=build)
