"""Chapter 4 sensitivity: RISE on uncertain plants (b_i ~ U(b_min, 1]) versus the controller period
and versus the per-rotor thrust limit (mixed to total thrust and torques by :class:`RotorMixer`)."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ...actuators import RotorMixer
from ...analysis.montecarlo import run_chunked, settled_by, tracking_summary
from ...disturbances import GaussianNoise
from ...plants.quadrotor import Quadrotor
from ...references.ramp_sine import quadrotor_trajectory
from ...controllers.rise_quadrotor_aw import RiseQuadrotorAW
from ...studies.base import ScenarioOutput, Setup, SweepTarget, one_value
from ..scenario import scenario
from ...studies.plotting import plt
from ...studies.schema import OneOf
from ..schemas import B_GAIN
from .laws import build as build_law
from .quadrotor_montecarlo import KERNEL, draw_b

ANTIWINDUP = ("none", "back-calculation", "conditional")


def build(p: dict) -> dict:
    """RISE on the plant with Dg = I (the study replaces it by the drawn plants) with the Section 4.5
    reference and noise: ``Ts=PERIOD`` for each controller period (the plant integrated in steps <= 1 ms,
    noise held per period) and ``f_max=LIMIT`` for each per-rotor thrust limit (mixed at Ts)."""
    base = Setup(Quadrotor(), build_law("rise", p), p["x0"], t_final=p["t_final"], Ts=p["Ts"],
                 reference=quadrotor_trajectory(math.radians(p["amplitude_deg"])),
                 noise=GaussianNoise(std=tuple(p["noise_std"]), every=1))
    out = {f"Ts={Ts}": base.replace(Ts=Ts, substeps=max(1, int(round(Ts / p["max_step"]))),
                                    record_every=max(1, int(round(p["record_dt"] / Ts)))) for Ts in p["periods"]}
    for f_max in p["rotor_limits"]:
        out[f"f_max={f_max}"] = base.replace(actuator=RotorMixer(f_max=f_max, kappa=p["kappa"]),
                                             record_every=int(round(p["record_dt"] / p["Ts"])))
    return out


def run(p: dict, seed: int) -> ScenarioOutput:
    b = draw_b(int(p["n_samples"]), p["b_min"], seed)
    plants = [Quadrotor(b=tuple(row)) for row in b]
    setups = build(p)
    track = tracking_summary(p["tol"])

    def study(reduce, s):
        s = run_chunked(plants, s.controller, p["x0"], seed=seed, reduce=reduce, chunk=p["chunk"],
                        **{**s.settings(), "kernel": KERNEL})
        ok = settled_by(s, p["t_final"] - p["hold"])
        return s, ok

    rows = []
    for Ts in p["periods"]:
        s, ok = study(track, setups[f"Ts={Ts}"])
        rows.append({"study": "period", "Ts": Ts, "f_max": np.inf, **summarise(s, ok)})
    for f_max in p["rotor_limits"]:
        mixer = setups[f"f_max={f_max}"].actuator

        def reduce(res, mixer=mixer):
            out = track(res)
            out["saturated_fraction"] = mixer.saturated(res.u).mean(1)
            return out
        s, ok = study(reduce, setups[f"f_max={f_max}"])
        rows.append({"study": "rotor limit", "Ts": p["Ts"], "f_max": f_max, **summarise(s, ok),
                     "mean_saturated_fraction": float(np.nanmean(s["saturated_fraction"]))})
    table = pd.DataFrame(rows)
    per = table[table.study == "period"]
    lim = table[table.study == "rotor limit"]
    base = per[np.isclose(per.Ts, p["Ts"])].success_rate.iloc[0]
    broken = per[per.success_rate < 0.5]
    at38 = lim[np.isclose(lim.f_max, 38.0)]
    m = {"n_samples": int(p["n_samples"]), "b_min": p["b_min"], "table": table.to_dict(orient="records"),
         "first_period_below_50pct": float(broken.Ts.min()) if len(broken) else None}
    slowest = per[np.isclose(per.Ts, per.Ts.max())]
    m.update({"success_rate_design_period": float(base),
              "success_rate_slowest_period": float(slowest.success_rate.iloc[0]),
              # NaN (the claim fails) when rotor_limits holds no 38 N entry
              "success_rate_38N": float(at38.success_rate.iloc[0]) if len(at38) else float("nan"),
              "saturated_fraction_38N": float(at38.mean_saturated_fraction.iloc[0]) if len(at38) else float("nan")})
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    axes[0].semilogx(per.Ts * 1e3, per.success_rate, "o-", label="success rate")
    axes[0].semilogx(per.Ts * 1e3, per.settle_median / p["t_final"], "s--", label="median settling / t_final")
    axes[0].set_xlabel("controller period [ms]")
    axes[1].plot(lim.f_max, lim.success_rate, "o-", label="success rate")
    axes[1].plot(lim.f_max, lim.mean_saturated_fraction, "s--", label="time saturated (mean fraction)")
    axes[1].axvline(38.0, color="k", ls=":", lw=1)
    axes[1].set_xlabel("per-rotor thrust limit [N]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_ylim(-0.02, 1.02)
    fig.suptitle(f"RISE sensitivity, {p['n_samples']} plants b_i ~ U({p['b_min']:g}, 1], Section 4.5 noise", fontsize=10)
    fig.tight_layout()
    return ScenarioOutput(metrics=m, claims=[], figures={"sensitivity": fig}, tables={"sensitivity": table})


def summarise(s, ok) -> dict:
    st = s["settle"][ok]
    return {"success_rate": float(ok.mean()), "failed_numerically": int(np.sum(s["status"] != 0)),
            "settle_median": float(np.median(st)) if st.size else float("nan"),
            "peak_u1_max": float(np.nanmax(s["peak_u"]))}


def sweep_evaluate(p: dict, values: dict, seeds) -> tuple[dict, object]:
    """One batch of a sweep: Setup ``values["setup"]`` (a period or a rotor limit of :func:`build`, constant)
    on the plants b1..b4 (per sample), RISE as the Setup has it or, with ``antiwindup`` other than "none",
    :class:`RiseQuadrotorAW` with the same gains, the Setup's rotor limit and ``aw.kb``; one noise seed per
    sample. ``saturated_fraction`` is the share of periods some rotor is at its limit (NaN without one)."""
    name, aw = (one_value(values, k) for k in ("setup", "antiwindup"))
    s = build(p)[name]
    law = s.controller
    if aw != "none":
        if s.actuator is None:
            raise ValueError(f"`antiwindup` = {aw!r} needs a rotor limit: give setup = one of the f_max=... Setups")
        q = p["rise"]
        law = RiseQuadrotorAW(k1=tuple(q["k1"]), beta=tuple(q["beta"]), a1=tuple(q["a1"]), a2=tuple(q["a2"]),
                              antiwindup=aw, f_max=s.actuator.f_max, kappa=p["kappa"], kb=tuple(p["aw"]["kb"]))
    b = np.column_stack([np.asarray(values[f"b{i}"], dtype=float) for i in range(1, 5)])
    res = s.simulate(plant=[Quadrotor(b=tuple(row)) for row in b], controller=law, seeds=seeds, kernel=KERNEL)
    out = tracking_summary(p["tol"])(res)
    sat = s.actuator.saturated(res.u).mean(1) if s.actuator is not None else np.full(len(b), np.nan)
    return {"status": out["status"], "t_fail": res.t_fail, "settle": out["settle"], "peak_u1": out["peak_u"],
            "final_err": out["final_err"], "success": settled_by(out, p["t_final"] - p["hold"]),
            "saturated_fraction": sat}, res


SWEEP = SweepTarget(       # setup: a key of build(); b1..b4 default 1; antiwindup of the RISE law
    variables={"setup": lambda p: f"f_max={p['rotor_limits'][-1]}" if p["rotor_limits"] else f"Ts={p['Ts']}",
               **{f"b{i}": (lambda p: 1.0) for i in range(1, 5)}, "antiwindup": lambda p: "none"},
    batch=frozenset({"b1", "b2", "b3", "b4"}),
    metrics=("status", "t_fail", "settle", "peak_u1", "final_err", "success", "saturated_fraction"),
    evaluate=sweep_evaluate,
    checks={**{f"b{i}": B_GAIN for i in range(1, 5)}, "antiwindup": OneOf(ANTIWINDUP)})

SCENARIO = scenario("quadrotor-sensitivity", 4, "RISE quadrotor: sensitivity to controller period and rotor limits",
                    "success and settling vs period (0.5-50 ms) and per-rotor thrust limit (mixed)", run,
                    quick={"n_samples": 40, "periods": [0.001, 0.01, 0.05], "rotor_limits": [20.0, 38.0]}, build=build,
                    sweep=SWEEP)
