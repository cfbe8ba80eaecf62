"""The comparison every gallery scenario runs: a few laws on one benchmark plant, nominal and Monte Carlo.

Each law drives the plant from ``x0`` to the constant ``set_point`` (a :class:`~robustctl.references.
set_point.SetPoint`; the laws are built from the *nominal* plant). Every law runs in one batch on the
nominal plant, and in one batch on ``n_samples`` true plants drawn with the root ``seed``
(:meth:`~robustctl.plants.benchmark.BenchmarkPlant.perturbed`: each uncertain parameter times
U(1 - spread, 1 + spread); the same plants for every law). An optional ``bias`` (nd numbers) is a constant
disturbance d on every plant. Per law (metrics ``laws.NAME.*``):

- ``settling_time`` [s]: first time after which every judged state (``settle_states``) stays within its
  tolerance (``settle_tol``) of the set point (NaN: never);
- ``chattering``: the largest input's RMS above ``chatter_hz`` over t >= ``t_chatter``
  (:func:`robustctl.analysis.metrics.chattering`);
- ``peak_u``: max |u| over the run and the inputs;
- ``late_error``: max over t >= ``t_chatter`` of the judged states' |x - x_r| / tol (< 1: inside);
- ``mc_success``: fraction of the true plants that run without a numerical failure and settle by
  ``settle_within``; ``mc_worst_late_error``: the largest ``late_error`` over the true plants (inf when one
  failed numerically).

``n_samples`` and ``seed`` are metrics too (a claim on ``mc_success`` names its sample size).
"""
from __future__ import annotations

import numpy as np

from ..analysis.metrics import chattering, joint_settling_time
from ..engine import simulate
from ..references.set_point import SetPoint
from ..studies.base import ScenarioOutput, Setup
from ..studies.plotting import stacked

UNITS = {"settling_time": "s", "chattering": "input units (RMS above chatter_hz)", "peak_u": "input units",
         "late_error": "x tolerance", "mc_success": "fraction", "mc_worst_late_error": "x tolerance"}


def _bias(bias):
    """A constant disturbance d = ``bias`` (a sine of zero frequency at phase pi/2), or None."""
    if bias is None:
        return None
    from ..disturbances import SumOfSines
    return SumOfSines(amplitude=tuple((b,) for b in bias), omega=tuple((0.0,) for _ in bias),
                      phase=tuple((np.pi / 2,) for _ in bias))


def _judged(res, p):
    """|x - x_r| / tol of the judged states: (samples, time, judged)."""
    idx = p["settle_states"]
    target = np.asarray(p["set_point"], float)[idx]
    return np.abs(res.x[:, :, idx] - target) / np.asarray(p["settle_tol"], float)


def _per_law(res, p, names):
    err = _judged(res, p)
    ts = joint_settling_time(res.t, err, np.ones(err.shape[-1]))
    late = res.t >= p["t_chatter"]
    out = {}
    for i, name in enumerate(names):
        u = res.u[i]
        out[name] = {"settling_time": float(ts[i]),
                     "chattering": float(np.max(chattering(res.t, u, cutoff_hz=p["chatter_hz"], t_start=p["t_chatter"],
                                                            axis=0))),
                     "peak_u": float(np.max(np.abs(u))),
                     "late_error": float(np.max(err[i, late]))}
    return out


def _groups(built: dict) -> list:
    """The laws' names grouped by controller class, in order of first appearance (one engine batch holds one
    class): the first group is the gallery's ComposedSMC / StateSMC laws, whose batch is unchanged."""
    groups: dict = {}
    for name, setup in built.items():
        groups.setdefault(type(setup.controller), []).append(name)
    return list(groups.values())


def setups(plant, laws: dict, p: dict) -> dict:
    """One :class:`~robustctl.studies.base.Setup` per law on the nominal ``plant`` (the scenario's ``build``):
    from ``x0`` to the set point, with the optional constant ``bias``."""
    ref = SetPoint(value=tuple(p["set_point"]))
    return {name: Setup(plant=plant, controller=law, x0=p["x0"], t_final=p["t_final"], Ts=p["Ts"], reference=ref,
                        disturbance=_bias(p.get("bias"))) for name, law in laws.items()}


def compare(built: dict, p: dict, seed: int, *, title: str, input_label: str) -> ScenarioOutput:
    """Run the laws of ``built`` ({name: Setup}, from :func:`setups`) on its nominal plant and on the true
    plants drawn around it; see the module. Laws of different classes run in separate batches (one per
    class, the same seed and the same true plants); figure ``comparison`` shows the first class's laws,
    ``comparison_more`` (when there are others) the rest."""
    import pandas as pd
    names = list(built)
    first = built[names[0]]
    plant, kw = first.plant, first.settings()
    metrics = {"laws": {}, "n_samples": p["n_samples"], "seed": seed}
    rng = np.random.default_rng(seed)
    n = p["n_samples"]
    trues = [plant.perturbed(rng, p["spread"]) for _ in range(n)]
    results, curves = {}, {}
    for g, group in enumerate(_groups(built)):
        nom = simulate([plant] * len(group), [built[name].controller for name in group], first.x0, **kw, seed=seed)
        metrics["laws"].update(_per_law(nom, p, group))
        mc = simulate(trues * len(group), [built[name].controller for name in group for _ in range(n)], first.x0,
                      **{**kw, "record_every": p["record_every"]}, seed=seed)
        err = _judged(mc, p)
        ts = joint_settling_time(mc.t, err, np.ones(err.shape[-1]))
        ok = (mc.status == 0) & (ts <= p["settle_within"])
        after = mc.t >= p["t_chatter"]                        # no record there: a record_every past t_chatter
        late = np.max(err[:, after], axis=(1, 2)) if after.any() else np.full(err.shape[0], np.nan)
        for i, name in enumerate(group):
            part = slice(i * n, (i + 1) * n)
            metrics["laws"][name]["mc_success"] = float(np.mean(ok[part]))
            metrics["laws"][name]["mc_worst_late_error"] = float(np.max(np.where(mc.status[part] == 0, late[part],
                                                                                  np.inf)))
        e = _judged(nom, p).max(axis=2)
        for i, name in enumerate(group):
            curves[name] = (nom.t, e[i], nom.u[i, :, 0])
        suffix = "" if g == 0 else f":{type(built[group[0]].controller).__name__}"
        results.update({f"nominal{suffix}": nom, f"montecarlo{suffix}": mc})
    metrics["laws"] = {name: metrics["laws"][name] for name in names}
    table = pd.DataFrame([{"law": name, **metrics["laws"][name]} for name in names])
    t = curves[names[0]][0]
    first = _groups(built)[0]
    rest = [name for name in names if name not in first]

    def figure(which, heading):
        return stacked(t, [("max |x - x_r| / tol (log)", [(curves[name][1] + 1e-12, name) for name in which]),
                           (input_label, [(curves[name][2], name) for name in which])], title=heading)
    figures = {"comparison": figure(first, title)}
    if rest:                                              # the other classes' laws, in a figure of their own
        figures["comparison_more"] = figure(rest, f"{title} (the other laws)")
    note = (f"Monte Carlo: {n} true plants per law, each of {', '.join(plant.uncertain)} times "
            f"U({1 - p['spread']:g}, {1 + p['spread']:g}), seed {seed}")
    return ScenarioOutput(metrics=metrics, claims=[], figures=figures, tables={"laws": table},
                          results=results, notes=[note], units={"laws": UNITS})


#: the laws a ``[laws.NAME]`` table may name with ``law = "CLASS"`` (instead of a ComposedSMC's surface and
#: reaching law): module under robustctl, and which nominal model it takes: "nominal" (``A_v``, ``B_nominal``,
#: as ComposedSMC), "scalar" (per-channel ``a_v``, ``b``), "none" (the r-sliding laws, which read
#: [sigma, sigma', ...] = the plant's [q, q'] against the set point's [q_r, 0])
LAWS = {"ComposedSMC": ("controllers.composed_smc", "nominal"),
        "AdaptiveSMC": ("controllers.adaptive_smc", "nominal"),
        "AdaptiveSuperTwisting": ("controllers.adaptive_super_twisting", "nominal"),
        "UnitVectorSTA": ("controllers.unit_vector_sta", "nominal"),
        "EventTriggeredSMC": ("controllers.event_triggered_smc", "nominal"),
        "ContinuousTwisting": ("controllers.continuous_twisting", "nominal"),
        "GeneralizedSuperTwisting": ("controllers.generalized_super_twisting", "nominal"),
        "ImplicitSuperTwisting": ("controllers.implicit_super_twisting", "scalar"),
        "NestedHOSM": ("controllers.nested_hosm", "none"),
        "QuasiContinuousHOSM": ("controllers.quasi_continuous", "none")}
#: the estimators an ``estimator = {class = "CLASS", ...}`` subtable may name (the law then runs on the
#: estimate, ``observed(estimator, law)``): module, and whether it takes the nominal ``a_v``, ``b``
ESTIMATORS = {"SuperTwistingObserver": ("estimators.sta_observer", True),
              "UtkinObserver": ("estimators.utkin_observer", True),
              "LevantDifferentiator": ("estimators.levant", False),
              "ImplicitLevantDifferentiator": ("estimators.implicit_levant", False)}


def _cls(table: dict, name: str):
    import importlib
    mod, kind = table[name]
    return getattr(importlib.import_module(f"{__package__.rsplit('.', 1)[0]}.{mod}"), name), kind


def _channel_law(n: int, gains: dict, nominal: dict, scalar: dict | None):
    gains = dict(gains)
    est = gains.pop("estimator", None)
    cls, kind = _cls(LAWS, gains.pop("law", "ComposedSMC"))
    model = nominal if kind == "nominal" else scalar if kind == "scalar" else {}
    if model is None:
        raise ValueError(f"{cls.__name__} needs the plant's per-channel a_v and b")
    law = cls(n=n, **gains, **model)
    if est is None:
        return law
    from ..controllers.observed import observed
    est = dict(est)
    ecls, wants_model = _cls(ESTIMATORS, est.pop("class"))
    return observed(ecls(n=n, **est, **(scalar if wants_model else {})), law)


def channel_laws(p: dict, nominal: dict, scalar: dict | None = None) -> dict:
    """One law per ``[laws.NAME]`` table, each with ``n`` channels and the plant's nominal channel model
    ``nominal`` (``A_v``, ``B_nominal``): a :class:`~robustctl.controllers.composed_smc.ComposedSMC` (its
    surface, reaching law and gains), or, with ``law = "CLASS"``, that class of :data:`LAWS` with its gains;
    an ``estimator = {class = "CLASS", ...}`` subtable (:data:`ESTIMATORS`) feeds the law its estimate
    through :func:`~robustctl.controllers.observed.observed`. ``scalar``: the per-channel ``a_v``, ``b`` the
    "scalar" laws and the model-based observers take."""
    return {name: _channel_law(p["channels"], gains, nominal, scalar) for name, gains in p["laws"].items()}


def state_laws(p: dict, A, B) -> dict:
    """One :class:`~robustctl.controllers.state_smc.StateSMC` per ``[laws.NAME]`` table (reaching law and
    gains) on one surface: ``C`` (rows of the surface matrix) or, single input, the sliding ``poles``."""
    from ..controllers.state_smc import StateSMC
    if "poles" in p:
        return {name: StateSMC.from_poles(A, B, p["poles"], **gains) for name, gains in p["laws"].items()}
    C = tuple(map(tuple, p["C"]))
    A, B = tuple(map(tuple, A)), tuple(map(tuple, B))
    return {name: StateSMC(m=len(C), C=C, A_nominal=A, B_nominal=B, **gains) for name, gains in p["laws"].items()}


def build_state(plant_cls, p: dict) -> dict:
    """The Setups of the comparison on ``plant_cls(**p["plant"])`` with :func:`state_laws` on its ``linear_model()``."""
    plant = plant_cls(**p["plant"])
    return setups(plant, state_laws(p, *plant.linear_model()), p)


def run_state(plant_cls, p: dict, seed: int, *, title: str, input_label: str) -> ScenarioOutput:
    """The comparison of :func:`build_state`."""
    return compare(build_state(plant_cls, p), p, seed, title=title, input_label=input_label)
