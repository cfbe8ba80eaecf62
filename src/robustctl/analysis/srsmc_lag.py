"""SR-SMC behind a lagging actuator: the sampling check's prediction beside the simulation (issue 16, part 5).

:func:`lag_table` runs, for every (tau, eps) of a grid, the quadrotor under self-reconfigurable SMC
with manifold spacing eps behind first-order rotor lags tau (:func:`robustctl.plants.lagged.lagged`),
and sets the outcome (the errors settle within ``tol`` by ``settle_by``) beside what
:func:`~robustctl.analysis.srsmc_condition.sampling_check` predicts from terms measured once on the
lag-free loop: abs(G b) (its max and min per channel) and abs(G f), plus lambda and the disturbance
bound, as the drift (:func:`model_drift`). :func:`lag_check` is the same prediction for one lag and
spacing, the drift computed from the model unless given. The rule (:func:`channel_verdicts`,
:func:`verdict`): a channel "slides" where its ratio is below 1 (no manifold can be skipped),
"skips" where its ratio and its :func:`~.srsmc_condition.recapture_check` ratio are both at least 1
(it can skip, and a skip cannot end), "may skip" otherwise (skips may happen and end: the check
decides nothing there, and the agreement is counted over the decided rows). The loop is predicted
to slide where every channel slides, to skip where any channel skips, and "may skip" otherwise.

Where a channel "may skip", :func:`chattering_ratio` and :func:`decide` settle it from the steady chattering
(:mod:`robustctl.analysis.limit_cycle`): a skip that ends leaves sigma_tilde on some manifold, where the sampled
relay ``M0 sgn`` behind the lag keeps a cycle; if that cycle's excursion from the manifold stays below eps (the
repelling manifolds are eps away) the channel stays and slides, else it is thrown off again and skips. The
verdicts of :func:`channel_verdicts` and :func:`verdict` are unchanged; the decision is a further column.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..engine import simulate
from ..plants.lagged import lagged
from .metrics import joint_settling_time
from .._validate import positive
from .srsmc_condition import quadrotor_terms, recapture_check, sampling_check


def lag_free_terms(plant, law, x0, *, Ts, t_final, reference, disturbance, record_every=10):
    """(Gb_max, Gb_min, Gf_max) per channel along the lag-free run of ``law`` on ``plant``."""
    res = simulate(plant, law, x0, t_final=t_final, Ts=Ts, reference=reference, disturbance=disturbance,
                   record_every=record_every)
    Gb, Gf = quadrotor_terms(res, plant, law, 0)
    return np.abs(Gb).max(0), np.abs(Gb).min(0), np.abs(Gf).max(0)


def model_drift(terms, law, dist_bound=0.0) -> np.ndarray:
    """The drift bound of each channel from the model: max abs(G f) of the lag-free run (``terms`` of
    :func:`lag_free_terms`) + lambda + abs(d) ``dist_bound`` (the disturbance through G), (n,)."""
    gf = terms[2]
    return gf + np.asarray(law.lam, float) + np.abs(np.asarray(law.d, float)) * np.asarray(dist_bound, float)


def lag_ratios(Gb_max, Gb_min, M0, Ts, tau, eps, drift, rate=np.inf):
    """Per-channel (ratio of :func:`sampling_check`, ratio of :func:`recapture_check`) of spacing ``eps``
    and command ``M0`` behind lag ``tau`` [s] (rate limit ``rate``), for abs(G b) within [Gb_min, Gb_max]
    and the drift bound ``drift``, each (n,) or one for all."""
    Gb_max = np.asarray(Gb_max, float)
    eps = np.broadcast_to(np.asarray(eps, float), Gb_max.shape)
    return (sampling_check(Gb_max, M0, Ts, eps, tau=tau, rate=rate, drift=drift, Gb_min=Gb_min, warn=False),
            recapture_check(Gb_min, M0, Ts, eps, tau=tau, rate=rate, drift=drift))


def predict(terms, law, Ts, tau, eps, *, dist_bound=0.0, rate=np.inf, drift=None):
    """Per-channel (ratio of :func:`sampling_check`, ratio of :func:`recapture_check`) for lag ``tau``
    and spacing ``eps`` (all channels); ``drift`` (n,) default :func:`model_drift`."""
    gmax, gmin, _ = terms
    drift = model_drift(terms, law, dist_bound) if drift is None else drift
    return lag_ratios(gmax, gmin, law.M0, Ts, tau, eps, drift, rate)


def channel_verdicts(ratio, recapture) -> list[str]:
    """Per channel: "slides" (ratio < 1), "skips" (ratio >= 1 and recapture >= 1), else "may skip"."""
    ratio, recapture = np.broadcast_arrays(np.atleast_1d(ratio), np.atleast_1d(recapture))
    return ["slides" if r < 1.0 else ("skips" if a >= 1.0 else "may skip") for r, a in zip(ratio, recapture)]


def verdict(ratio, recapture) -> str:
    """"slides" where every channel slides, "skips" where any channel skips, else "may skip" (see
    :func:`channel_verdicts`)."""
    return _loop_verdict(channel_verdicts(ratio, recapture))


def chattering_ratio(Gb_max, Gb_min, M0, Ts, tau, eps, drift, rate=np.inf) -> np.ndarray:
    """Per channel: the excursion of the steady chattering cycle of sigma_tilde from its manifold, over eps.

    Parameters
    ----------
    Gb_max, Gb_min : array_like
        Largest and smallest ``abs(G b)`` per channel (n,) [units of sigma / s per unit of u].
    M0 : array_like
        Switching amplitude (n,) [units of u].
    Ts : float
        Sample period [s].
    tau : float
        First-order actuator lag [s]; >= 0.
    eps : array_like
        Spacing of the manifolds (n,) or one for all [units of sigma].
    drift : array_like
        Bound on ``abs(G f) + lambda`` (n,) or one for all [units of sigma / s].
    rate : float
        Actuator rate limit [units of u / s]; the analysis is linear in the actuator: NaN (does not apply)
        unless ``inf``.

    Returns
    -------
    numpy.ndarray
        ``excursion / eps`` (n,) [-] of the relay cycle of :func:`~robustctl.analysis.limit_cycle.relay_lprs` on
        the loop ``abs(G b) / s * 1 / (tau s + 1) * e^(-s Ts / 2)`` with amplitude ``M0`` and the drift as a
        bias ``drift / abs(G b)`` (the worse of ``Gb_max`` and ``Gb_min``); ``inf`` where the bias reaches M0
        ((6.23) fails); NaN where the analysis does not apply (a rate limit).

    Notes
    -----
    Near an attracting manifold, sigma_tilde' = G f + lambda sgn(sigma) + G b v with v the lagged command
    ``+-M0``: a relay on an integrator behind the lag, the sampled switch as the delay Ts / 2
    (:func:`~robustctl.analysis.limit_cycle.sampling_delay`), the drift a constant bias. The manifolds on either
    side, eps away, repel: a cycle that reaches them leaves.

    References
    ----------
    Ton (2013), Chapter 6, (6.20)-(6.23); Boiko (2009), Chapters 2-3 (the LPRS, biased relay cycles).

    Examples
    --------
    >>> from robustctl.analysis.srsmc_lag import chattering_ratio
    >>> chattering_ratio([2.0], [2.0], [1.0], 1e-3, 0.0, [0.01], [0.0]).round(3).tolist()    # b M0 Ts/2 / eps
    [0.1]
    """
    from .limit_cycle import Loop, first_order_actuator, relay_lprs, sampling_delay
    gmax = np.atleast_1d(np.abs(np.asarray(Gb_max, float)))
    gmin, M0, eps, drift = (np.broadcast_to(np.abs(np.asarray(v, float)), gmax.shape)
                            for v in (Gb_min, M0, eps, drift))
    tau = positive("tau", tau, strict=False)
    out = np.empty(gmax.shape)
    for j in range(gmax.size):
        if np.isfinite(rate):
            out[j] = np.nan
            continue
        worst = 0.0
        for g in {float(gmax[j]), float(gmin[j])}:
            if drift[j] >= g * M0[j]:
                worst = np.inf
                break
            act = first_order_actuator(tau) if tau > 0 else None
            c = relay_lprs(Loop(([g], [1.0, 0.0]), act, sampling_delay(Ts)), float(M0[j]), bias=float(drift[j] / g))
            worst = max(worst, c.excursion)
        out[j] = worst / eps[j]
    return out


def decide(channels, chatter) -> list[str]:
    """Per channel: the verdict of :func:`channel_verdicts`, with "may skip" decided by :func:`chattering_ratio`.

    Parameters
    ----------
    channels : sequence of str
        "slides" / "skips" / "may skip" per channel.
    chatter : array_like
        :func:`chattering_ratio` per channel [-] (NaN: the analysis does not apply).

    Returns
    -------
    list of str
        "slides" and "skips" kept; "may skip" becomes "slides" where ``chatter < 1`` (the cycle stays between
        the repelling manifolds), "skips" where ``chatter >= 1``, and stays "may skip" where it is NaN.

    Examples
    --------
    >>> from robustctl.analysis.srsmc_lag import decide
    >>> decide(["slides", "may skip", "may skip", "may skip"], [0.1, 0.4, 1.7, float("nan")])
    ['slides', 'slides', 'skips', 'may skip']
    """
    chatter = np.broadcast_to(np.asarray(chatter, float), (len(channels),))
    return [v if v != "may skip" or np.isnan(c) else ("slides" if c < 1.0 else "skips")
            for v, c in zip(channels, chatter)]


def _loop_verdict(ch) -> str:
    return "slides" if all(v == "slides" for v in ch) else ("skips" if "skips" in ch else "may skip")


@dataclass(frozen=True)
class LagCheck:
    """:func:`lag_check`'s prediction: per-channel ratios, the drift they used, the verdicts."""

    ratio: np.ndarray          # (n,) sampling_check: overshoot past a manifold / eps
    recapture: np.ndarray      # (n,) recapture_check: turn from the drift speed / eps
    drift: np.ndarray          # (n,) the drift bound used
    channels: tuple            # (n,) "slides" / "skips" / "may skip"
    verdict: str               # the loop's: see :func:`verdict`
    chatter: np.ndarray = None     # (n,) chattering_ratio: steady cycle's excursion / eps (NaN: does not apply)
    decided_channels: tuple = ()   # (n,) decide(channels, chatter)
    decided: str = ""              # the loop's verdict over decided_channels


def lag_check(plant, law, x0, *, Ts, t_final, tau, eps=None, rate=np.inf, drift=None, reference=None,
              disturbance=None, dist_bound=0.0, record_every=10) -> LagCheck:
    """Whether SR-SMC ``law`` slides on ``plant`` behind first-order actuator lags ``tau`` [s] (rate limit
    ``rate``): :func:`sampling_check` and :func:`recapture_check` on abs(G b) and abs(G f) measured along
    the lag-free run from ``x0`` (``t_final``, ``Ts``, ``reference``, ``disturbance``), with the law's
    spacing ``eps`` unless given. ``drift`` (n,) default: :func:`model_drift` of that run (``dist_bound``
    bounds the disturbance). The verdicts follow :func:`channel_verdicts` and :func:`verdict`."""
    eps = np.asarray(law.eps if eps is None else eps, float)
    terms = lag_free_terms(plant, law, x0, Ts=Ts, t_final=t_final, reference=reference, disturbance=disturbance,
                           record_every=record_every)
    drift = model_drift(terms, law, dist_bound) if drift is None else np.broadcast_to(np.asarray(drift, float),
                                                                                       terms[0].shape)
    ratio, again = predict(terms, law, Ts, tau, eps, rate=rate, drift=drift)
    channels = channel_verdicts(ratio, again)
    chatter = chattering_ratio(terms[0], terms[1], law.M0, Ts, tau, eps, drift, rate)
    decided = decide(channels, chatter)
    return LagCheck(ratio, again, np.asarray(drift, float), tuple(channels), verdict(ratio, again), chatter,
                    tuple(decided), _loop_verdict(decided))


def lag_table(plant, law, x0, *, cases, Ts, t_final, reference, disturbance, dist_bound, tol, settle_by,
              v0=0.0, record_every=100) -> pd.DataFrame:
    """One row per (tau, eps) of ``cases``: the worst channel's ratios, the prediction, settling time, outcome.

    ``x0`` is the inner plant's start, ``v0`` the delivered inputs' (default 0: rotors at rest).
    Numerical failure of a run is an outcome ("fails"), never an exception."""
    cases = [(float(tau), float(eps)) for tau, eps in cases]
    terms = lag_free_terms(plant, dataclasses.replace(law, eps=tuple(np.full(law.n, cases[0][1]))), x0, Ts=Ts,
                           t_final=t_final, reference=reference, disturbance=disturbance)
    plants = [lagged(plant, tau=tau) for tau, _ in cases]
    laws = [dataclasses.replace(law, eps=tuple(np.full(law.n, eps))) for _, eps in cases]
    x0s = np.array([lp.lagged_x0(x0, v0) for lp in plants])
    res = simulate(plants, laws, x0s, t_final=t_final, Ts=Ts, reference=reference, disturbance=disturbance,
                   record_every=record_every)
    settle = np.where(res.ok, joint_settling_time(res.t, res.error()[:, :, :law.n], tol), np.nan)
    rows = []
    drift = model_drift(terms, law, dist_bound)
    excursion = {}                              # the cycle does not depend on eps: one per lag
    for k, (tau, eps) in enumerate(cases):
        ratio, again = predict(terms, law, Ts, tau, eps, dist_bound=dist_bound)
        j = int(np.argmax(ratio))
        pred = verdict(ratio, again)
        ok = bool(np.isfinite(settle[k]) and settle[k] <= settle_by)
        if tau not in excursion:
            excursion[tau] = chattering_ratio(terms[0], terms[1], law.M0, Ts, tau, 1.0, drift)
        chatter = excursion[tau] / eps
        decided = _loop_verdict(decide(channel_verdicts(ratio, again), chatter))
        rows.append({"tau_ms": 1e3 * tau, "eps": eps, "ratio": float(ratio[j]), "recapture": float(again[j]),
                     "channel": j, "predicted": pred, "settle_s": float(settle[k]),
                     "outcome": "settles" if ok else "fails",
                     "agree": None if pred == "may skip" else (pred == "slides") == ok,
                     "chatter": float(np.max(chatter)), "decided": decided,
                     "decided_agree": None if decided == "may skip" else (decided == "slides") == ok})
    return pd.DataFrame(rows)
