"""Chapter 3 study: region of attraction of sequential SMC, as maps over grids of starts.

Two slices of the 4-D start space, each one batch through the engine: (theta0, thetadot0) with
the dissertation's (z0, zdot0), and (z0, zdot0) with its (theta0, thetadot0). Each start is
classified (:func:`.common.classify`): converged within the horizon; returning (pendulum caught,
the cart on its way back along sigma = 0 at up to k2 m/s, so it converges later); or failed.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ...studies.base import ScenarioOutput, SweepTarget
from ...studies.schema import Num
from ..scenario import scenario
from ...studies.plotting import plt
from .common import CONVERGED, FAILED, OUTCOMES, RETURNING, classify, setup, x0

SLICES = (("theta0 [deg]", "thetadot0 [deg/s]", 2, 3), ("z0 [m]", "zdot0 [m/s]", 0, 1))


def grid_starts(p: dict, which: int):
    """Starts of slice ``which`` (0: angles, 1: cart), their axes, shape (n, n)."""
    base = np.array(x0(p))
    key = ("theta_grid", "z_grid")[which]
    a_rng, b_rng, n = p[key]["a"], p[key]["b"], int(p[key]["n"])
    a, b = np.linspace(*a_rng, n), np.linspace(*b_rng, n)
    A, B = np.meshgrid(a, b, indexing="ij")
    X = np.tile(base, (n * n, 1))
    ia, ib = SLICES[which][2], SLICES[which][3]
    scale = math.pi / 180 if which == 0 else 1.0
    X[:, ia], X[:, ib] = A.ravel() * scale, B.ravel() * scale
    return X, a, b


def grid_setups(p: dict, controller=None) -> dict:
    """``angles`` and ``cart``: ``controller`` (default the sequential SMC of ``p``) on the true plant
    from every start of each slice (one batch each)."""
    return {name: setup(p, controller, record_every=p["record_every"]).replace(x0=grid_starts(p, which)[0])
            for which, name in enumerate(("angles", "cart"))}


def near_upright_starts(p: dict):
    """The near-upright starts of :func:`near_upright_study` (degrees on the axes, radians in X)."""
    n = int(p["near_upright_n"])
    a = np.linspace(-p["small_theta_deg"], p["small_theta_deg"], n)
    b = np.linspace(-p["small_thetadot_deg"], p["small_thetadot_deg"], n)
    A, B = np.meshgrid(a, b, indexing="ij")
    X = np.tile(np.array(x0(p)), (n * n, 1))
    X[:, 2], X[:, 3] = np.radians(A.ravel()), np.radians(B.ravel())
    return X


def build(p: dict) -> dict:
    """``angles``, ``cart`` (:func:`grid_setups`) and ``near_upright``: the law from each start of a slice."""
    return {**grid_setups(p), "near_upright": setup(p, record_every=p["record_every"]).replace(x0=near_upright_starts(p))}


#: the study's kernel (its sweep target's too, so a sweep's sample has the scenario's bits), a setting of the
#: study, never of how many samples one call holds: the scalar one, since the cart-pole's plant and law make
#: arrays in the time loop (the blocked kernel would run them scalar anyway, as fast: docs/performance.md)
KERNEL = "scalar"


def grid_study(p: dict, controller, seed: int):
    maps = []
    for which, s in enumerate(grid_setups(p, controller).values()):
        X, a, b = grid_starts(p, which)
        res = s.simulate(seed=seed, kernel=KERNEL)
        cls = classify(res, p["conv_tol"], p["window"], p["k2"]).reshape(a.size, b.size)
        maps.append({"a": a, "b": b, "ok": cls == CONVERGED, "class": cls, "X": X, "status": res.status,
                     "peak_u": res.u_peak[:, 0]})
    return maps


def near_upright_study(p: dict, controller, seed: int) -> dict:
    """An n x n grid (n = ``near_upright_n``) over |theta0| <= small_theta_deg, |thetadot0| <=
    small_thetadot_deg with the dissertation's (z0, zdot0), one batch: the starts the claim "catches the
    pendulum near upright" is about (the coarse angle grid holds only a few of them)."""
    res = setup(p, controller, record_every=p["record_every"]).replace(x0=near_upright_starts(p)).simulate(seed=seed)
    cls = classify(res, p["conv_tol"], p["window"], p["k2"])
    return {"n_starts": int(cls.size), "caught_fraction": float(np.mean(cls != FAILED)),
            "converged_fraction": float(np.mean(cls == CONVERGED))}


def map_figure(maps_by_law: dict, title: str):
    n = len(maps_by_law)
    fig, axes = plt.subplots(n, 2, figsize=(10, 4.2 * n), squeeze=False)
    for row, (name, maps) in enumerate(maps_by_law.items()):
        for col, mp in enumerate(maps):
            ax = axes[row, col]
            ax.pcolormesh(mp["a"], mp["b"], mp["class"].T.astype(float), cmap="RdYlGn", vmin=0, vmax=2,
                          shading="nearest")
            ax.set_xlabel(SLICES[col][0])
            ax.set_ylabel(SLICES[col][1])
            ax.set_title(f"{name}: converged {100 * mp['ok'].mean():.1f} % (green), returning "
                         f"{100 * np.mean(mp['class'] == RETURNING):.1f} % (yellow), failed (red)", fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def table(maps_by_law: dict) -> pd.DataFrame:
    rows = []
    for name, maps in maps_by_law.items():
        for which, mp in enumerate(maps):
            rows.append(pd.DataFrame({"law": name, "slice": ("angles", "cart")[which], "z0": mp["X"][:, 0],
                                      "zdot0": mp["X"][:, 1], "theta0": mp["X"][:, 2], "thetadot0": mp["X"][:, 3],
                                      "status": mp["status"], "peak_u": mp["peak_u"],
                                      "outcome": np.array(OUTCOMES)[mp["class"].ravel()]}))
    return pd.concat(rows, ignore_index=True)


def run(p: dict, seed: int) -> ScenarioOutput:
    ctrl = build(p)["angles"].controller
    maps = grid_study(p, ctrl, seed)
    m = {"n_starts": int(sum(mp["ok"].size for mp in maps))}
    for name, mp in zip(("angles", "cart"), maps):
        m[name] = {o: float(np.mean(mp["class"] == c)) for o, c in
                   (("converged", CONVERGED), ("returning", RETURNING), ("failed", FAILED))}
    m["n_starts_per_grid"] = [int(mp["ok"].size) for mp in maps]
    m["cart"]["recoverable"] = float(np.mean(maps[1]["class"] != FAILED))
    m["near_upright"] = near_upright_study(p, ctrl, seed)
    return ScenarioOutput(metrics=m, claims=[],
                          figures={"region_of_attraction": map_figure({"sequential SMC": maps},
                                                                      "Region of attraction (green: converged)")},
                          tables={"starts": table({"sequential SMC": maps})})


#: the sweep's per-sample start: name -> (state index, factor to SI units); defaults: the dissertation's start
START = {"z0": (0, 1.0), "zdot0": (1, 1.0), "theta0_deg": (2, math.pi / 180), "thetadot0_deg": (3, math.pi / 180)}


def sweep_evaluate(p: dict, values: dict, seeds) -> tuple[dict, object]:
    """One batch of a sweep: the law of ``p`` on the true plant from one start per sample (z0 [m],
    zdot0 [m/s], theta0_deg [deg], thetadot0_deg [deg/s]), classified as the maps are."""
    X = np.tile(np.array(x0(p)), (len(seeds), 1))
    for name, (j, scale) in START.items():
        X[:, j] = np.asarray(values[name], dtype=float) * scale
    res = setup(p, record_every=p["record_every"]).simulate(x0=X, seeds=seeds, kernel=KERNEL)
    cls = classify(res, p["conv_tol"], p["window"], p["k2"])
    return {"status": res.status, "t_fail": res.t_fail, "outcome": np.asarray(OUTCOMES)[cls],
            "converged": cls == CONVERGED, "peak_u": res.u_peak[:, 0]}, res


SWEEP = SweepTarget(                   # outcome: failed / returning / converged (as the maps); peak_u [N]
    variables={"z0": lambda p: p["z0"], "zdot0": lambda p: p["zdot0"], "theta0_deg": lambda p: p["theta0_deg"],
               "thetadot0_deg": lambda p: p["thetadot0_deg"]},
    batch=frozenset(START), metrics=("status", "t_fail", "outcome", "converged", "peak_u"), evaluate=sweep_evaluate,
    checks={k: Num(why="a start of the cart-pole") for k in START})

SCENARIO = scenario("cartpole-roa", 3, "Cart-pole sequential SMC: region of attraction maps",
                    "batch over grids of (theta0, thetadot0) and (z0, zdot0); converged fraction", run,
                    quick={"theta_grid.n": 7, "z_grid.n": 7, "near_upright_n": 5}, build=build, sweep=SWEEP)
