"""The tuning loop: CMA-ES over the gains, each generation one batch of candidates x draws, stored
generation by generation so that a killed tuning resumes where it stopped.

A generation asks CMA-ES (the ``cma`` package) for ``popsize`` points of the unit box (each gain
mapped linearly, or in log, onto [0, 1]), runs every candidate on the same training draws and noise
seeds (the rows of :meth:`SweepSpec.design`, one block of rows per candidate, in chunks of
``chunk`` rows: a per-sample gain varies within one kernel call), reduces each candidate's metrics
by the objective and constraints, and tells CMA-ES the fitness
(:func:`~robustctl.tuning.objective.fitness`). The folder holds:

* ``generations.parquet``: one row per candidate (generation, candidate, gains, fitness, objective,
  each constraint's value), rewritten atomically after each generation;
* ``state.pkl``: the optimiser and its random state after the last stored generation;
* ``manifest.json``: the tuning file, its digest, the versions, the seeds, per-generation timings;
* after the last generation, ``result.json`` (training and held-out figures of the start and the
  tuned gains, the verdicts), ``tuned.toml`` (the gains, as ``robustctl run --set`` and
  ``codegen --set`` take them), ``heldout.parquet`` (every held-out row) and the figures.

CMA-ES draws from NumPy's global generator (its ``seed`` option seeds it); the loop keeps that
generator's state with the optimiser's, restores it around every ask and tell, and gives the
caller's state back at the end, so the tuned gains depend on the file and its seeds alone.
"""
from __future__ import annotations

import json
import math
import pickle
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .._fs import Lock, check_out, check_replaceable, clean_leftovers, write_marker
from ..errors import ParameterError
from ..output import atomic_text, atomic_write
from ..sweeps.runner import evaluate_chunk
from ..sweeps.store import tidy, versions
from .objective import fitness
from .spec import TuneSpec

#: every entry a tuning folder holds (its marker lists them; anything else in the folder is refused)
FILES = ("generations.parquet", "state.pkl", "manifest.json", "result.json", "tuned.toml", "heldout.parquet",
         "convergence.png", "distribution.png", "pareto.png")


@dataclass
class TuneResult:
    """What :func:`tune` returns: the tuned gains and the figures on training and held-out draws."""

    spec: TuneSpec
    gains: dict                      # gain name -> tuned value
    start: dict                      # gain name -> start value
    history: pd.DataFrame            # one row per evaluated candidate
    train: dict                      # {"start": figures, "tuned": figures} on the training draws
    heldout: dict                    # the same on the held-out draws
    verdict: str                     # generalises / overfits / ...
    condition: str | None            # the sufficient condition's verdict, or None
    folder: Path | None
    heldout_rows: pd.DataFrame | None = None

    def summary(self) -> str:
        lines = [f"tuned {len(self.gains)} gain(s) over {self.spec.generations} generation(s) x "
                 f"{self.spec.popsize} candidates, {self.spec.train.samples} training draws"]
        for name in self.gains:
            lines.append(f"  {name}: {self.start[name]:.6g} -> {self.gains[name]:.6g}")
        for label, figs in (("training", self.train), (f"held-out ({self.spec.heldout.samples} draws)",
                                                      self.heldout)):
            s, t = figs["start"], figs["tuned"]
            lines.append(f"  {label}: objective {s['objective']:.6g} -> {t['objective']:.6g}"
                         + "".join(f"; {c}: {s['constraints'][c]:.6g} -> {t['constraints'][c]:.6g}"
                                   f" ({'holds' if t['holds'][c] else 'VIOLATED'})" for c in t["constraints"]))
        lines.append(f"  verdict: {self.verdict}")
        if self.condition:
            lines.append(f"  sufficient condition: {self.condition}")
        return "\n".join(lines)


# ------------------------------------------------------------------ one batch of candidates

def candidate_rows(spec, values: list[dict]) -> pd.DataFrame:
    """The rows of ``len(values)`` candidates on the draws of ``spec`` (a SweepSpec): candidate ``c``'s
    block is the design's rows with the tuned columns set to ``values[c]``; ``point`` is ``c``."""
    base = spec.design()
    n = len(base)
    blocks = []
    for c, vals in enumerate(values):
        b = base.copy()
        b["sample"] = np.arange(c * n, (c + 1) * n, dtype=np.int64)
        b["point"] = np.int64(c)
        for col, v in vals.items():
            b[col] = json.dumps(v) if isinstance(v, list) else float(v)
        blocks.append(b)
    return pd.concat(blocks, ignore_index=True)


def run_rows(spec, rows: pd.DataFrame, *, client=None) -> pd.DataFrame:
    """Every row's metrics: chunks of ``spec.chunk`` rows through the sweep runner's
    :func:`~robustctl.sweeps.runner.evaluate_chunk`, here or on a Dask ``client``."""
    bounds = [(a, min(len(rows), a + spec.chunk)) for a in range(0, len(rows), spec.chunk)]
    parts = [rows.iloc[a:b] for a, b in bounds]
    if client is None:
        out = [evaluate_chunk(spec, p)[0] for p in parts]
    else:
        payload = spec.as_dict()               # in every task (small): a chunk retried elsewhere lacks nothing
        futures = [client.submit(evaluate_chunk, payload, p, pure=False, retries=2) for p in parts]
        out = [f.result()[0] for f in futures]
    return pd.concat(out, ignore_index=True)


def figures(spec: TuneSpec, table: pd.DataFrame) -> dict:
    """The objective, each constraint's value and verdict, and the fitness of one candidate's rows."""
    cols = {m: pd.to_numeric(table[m], errors="coerce").to_numpy(dtype=float) for m in spec.metrics}
    obj = spec.objective.value(cols)
    cons = {c.text: c.value(cols) for c in spec.constraints}
    viol = [c.violation(cons[c.text]) for c in spec.constraints]
    status = table["status"].astype(str)
    return {"objective": obj, "constraints": cons,
            "holds": {c.text: v == 0.0 for c, v in zip(spec.constraints, viol)},
            "fitness": fitness(obj, viol), "pareto": {e.text: e.value(cols) for e in spec.pareto},
            "n": int(len(table)), "ok": int((status == "ok").sum()),
            "errors": int((status == "error").sum())}


def row_figures(spec: TuneSpec, row) -> dict:
    """:func:`figures` of a candidate from its row of the history (what the training draws gave it)."""
    cons = {c.text: float(row[f"constraint: {c.text}"]) for c in spec.constraints}
    return {"objective": float(row["objective"]), "constraints": cons,
            "holds": {c.text: c.holds(cons[c.text]) for c in spec.constraints}, "fitness": float(row["fitness"]),
            "pareto": {e.text: float(row[f"pareto: {e.text}"]) for e in spec.pareto},
            "n": spec.train.n_rows, "ok": int(row["ok"]), "errors": int(row["errors"])}


def evaluate(spec: TuneSpec, sweep, candidates, *, client=None) -> tuple[list[dict], pd.DataFrame]:
    """Figures of each candidate (gain vectors) on the draws of ``sweep`` (``spec.train`` or
    ``spec.heldout``), all candidates in one batch, and the rows."""
    rows = run_rows(sweep, candidate_rows(sweep, [spec.values(x) for x in candidates]), client=client)
    return [figures(spec, g) for _, g in rows.groupby("point", sort=True)], rows


# ------------------------------------------------------------------ the optimiser and its store

class _Store:
    def __init__(self, folder: Path, spec: TuneSpec):
        self.folder, self.spec = folder, spec
        self.state, self.history, self.manifest = folder / "state.pkl", folder / "generations.parquet", \
            folder / "manifest.json"

    def check(self) -> None:
        """Refuse a folder that holds anything but a tuning of robustctl's (nothing is touched)."""
        if self.folder.is_dir() and not self.folder.is_symlink() and not any(self.folder.iterdir()):
            return                                   # an empty folder the user made for it
        check_replaceable(self.folder, "--out", self.folder, "tuning", also=(".lock",))
        try:
            held = json.loads(self.manifest.read_text())
        except (OSError, ValueError):
            return                                   # no readable manifest: nothing finished to keep
        if self.spec is not None and isinstance(held, dict) and held.get("digest") not in (None, self.spec.digest):
            raise ParameterError(
                f"--out {str(self.folder)!r} holds another tuning ({held.get('tuning') or 'unknown file'}, digest "
                f"{held.get('digest')}; this one is {self.spec.digest}): starting over would discard its results and "
                f"leave them beside this one's. Fix: give another --out, or delete that folder to start over")

    def open(self, resume: bool) -> dict | None:
        """The stored state when it belongs to this tuning (else None, and the folder is started anew)."""
        clean_leftovers(self.folder, "*", f"--out {str(self.folder)!r}")     # a killed writer's temporaries
        write_marker(self.folder, "tuning", FILES, digest=self.spec.digest)
        if not resume or not self.state.exists():
            return None
        try:
            with open(self.state, "rb") as fh:
                st = pickle.load(fh)
        except Exception:                           # unreadable: start again (nothing else depends on it)
            return None
        if st.get("digest") != self.spec.digest:
            return None
        return st

    def save(self, state: dict, history: pd.DataFrame, manifest: dict) -> None:
        """History first, then the state that points into it, then the manifest: a kill between any two
        leaves a state whose generations are all in the history."""
        atomic_write(self.history, lambda p: tidy(history).to_parquet(p, index=False))
        atomic_write(self.state, lambda p: Path(p).write_bytes(pickle.dumps(state)))
        atomic_text(self.manifest, json.dumps(manifest, indent=2, default=str) + "\n")


def check_folder(out, spec: TuneSpec | None = None) -> Path:
    """``out`` can hold a tuning: absent, empty, or a tuning folder of robustctl's (of ``spec``, where given:
    one of another tuning is refused; nothing is touched)."""
    folder = check_out(out)
    _Store(folder, spec).check()
    return folder


def _es(spec: TuneSpec):
    import cma
    x0 = [g.to_unit(g.start) for g in spec.gains]
    opts = cma.CMAOptions()
    opts.set({"bounds": [0.0, 1.0], "popsize": spec.popsize, "seed": spec.seed, "verbose": -9,
              "verb_log": 0, "verb_disp": 0, "maxiter": spec.generations, "tolfun": 0, "tolx": 1e-12,
              "tolflatfitness": 10 ** 6})
    if len(x0) == 1:                              # CMA-ES needs two dimensions: a second, ignored one
        x0 = x0 + [0.5]
    return cma.CMAEvolutionStrategy(x0, spec.sigma0, opts)


def tune(spec: TuneSpec, out=None, *, client=None, resume: bool = True, progress: bool = True,
         on_generation=None) -> TuneResult:
    """Tune ``spec``'s gains (CMA-ES over the training draws), then judge the start and the tuned gains on
    the held-out draws. ``out``: the folder for the store (resumed when it holds this tuning), or None
    to keep everything in memory. ``on_generation(g, history)`` is called after each stored generation."""
    folder = check_folder(out, spec) if out is not None else None
    store = _Store(folder, spec) if folder is not None else None
    lock = Lock(folder / ".lock", f"--out {str(folder)!r}") if folder is not None else None
    saved_global = np.random.get_state()
    try:
        if lock is not None:
            folder.mkdir(parents=True, exist_ok=True)
            lock.acquire()
        return _tune(spec, store, client, resume, progress, on_generation)
    finally:
        np.random.set_state(saved_global)
        if lock is not None:
            lock.release()


def _tune(spec, store, client, resume, progress, on_generation) -> TuneResult:
    from tqdm.auto import tqdm
    st = store.open(resume) if store is not None else None
    if st is not None:
        es, rng, gen, hist = st["es"], st["rng"], st["generation"], pd.read_parquet(store.history)
        hist = hist[hist["generation"] < gen].reset_index(drop=True)
        timings = st["timings"]
    else:
        np.random.seed(spec.seed)                   # cma's own seeding, done here so the state is ours
        es = _es(spec)
        rng, gen, hist, timings = np.random.get_state(), 0, None, []
    manifest = {"tuning": spec.source, "text": spec.text, "digest": spec.digest, "versions": versions(),
                "train_seed": spec.train.seed, "heldout_seed": spec.heldout.seed, "optimiser_seed": spec.seed}
    bar = tqdm(total=spec.generations, initial=gen, desc="tune", unit="gen", disable=not progress, leave=True)
    try:
        while gen < spec.generations:
            t0 = time.perf_counter()
            np.random.set_state(rng)
            U = es.ask()
            rng = np.random.get_state()
            X = [[g.from_unit(u[i]) for i, g in enumerate(spec.gains)] for u in U]
            figs, _ = evaluate(spec, spec.train, X, client=client)
            np.random.set_state(rng)
            es.tell(U, [f["fitness"] for f in figs])
            rng = np.random.get_state()
            rows = pd.DataFrame([{"generation": gen, "candidate": c, **{g.name: x[i] for i, g in enumerate(spec.gains)},
                                  "fitness": f["fitness"], "objective": f["objective"],
                                  **{f"constraint: {k}": v for k, v in f["constraints"].items()},
                                  **{f"pareto: {k}": v for k, v in f["pareto"].items()},
                                  "ok": f["ok"], "errors": f["errors"]}
                                 for c, (x, f) in enumerate(zip(X, figs))])
            hist = rows if hist is None else pd.concat([hist, rows], ignore_index=True)
            gen += 1
            timings.append(round(time.perf_counter() - t0, 3))
            if store is not None:
                store.save({"digest": spec.digest, "es": es, "rng": rng, "generation": gen, "timings": timings},
                           hist, {**manifest, "generations_done": gen, "seconds_per_generation": timings})
            best = hist.loc[hist["fitness"].idxmin()]
            bar.set_postfix(best=f"{best['fitness']:.4g}")
            bar.update(1)
            if on_generation is not None:
                on_generation(gen, hist)
    finally:
        bar.close()
    best = hist.loc[hist["fitness"].idxmin()]
    x_best = [float(best[g.name]) for g in spec.gains]
    x_start = [g.start for g in spec.gains]
    (train_start,), _ = evaluate(spec, spec.train, [x_start], client=client)
    train_tuned = row_figures(spec, best)                  # the best candidate ran on these draws already
    (held_start, held_tuned), held_rows = evaluate(spec, spec.heldout, [x_start, x_best], client=client)
    verdict = judge(train_start, train_tuned, held_start, held_tuned)
    cond = condition_verdict(spec, x_best)
    res = TuneResult(spec, dict(zip([g.name for g in spec.gains], x_best)),
                     dict(zip([g.name for g in spec.gains], x_start)), hist,
                     {"start": train_start, "tuned": train_tuned}, {"start": held_start, "tuned": held_tuned},
                     verdict, cond, store.folder if store is not None else None, held_rows)
    if store is not None:
        from .report import write_outputs
        write_outputs(res, store)
    return res


#: a held-out objective worse than the training one by more than this share reads as a generalisation gap
GAP = 0.10


def judge(train_start: dict, train_tuned: dict, held_start: dict, held_tuned: dict) -> str:
    """The held-out rule, in words (docs/tuning.md): the tuned gains *generalise* when on the held-out
    draws they beat the start and meet every constraint they met on the training draws, with a
    held-out objective within GAP of the training one; they *overfit* when what they gained on the
    training draws is lost on the held-out ones (no better than the start there, or a constraint met
    in training and violated held out)."""
    lost = [c for c, ok in train_tuned["holds"].items() if ok and not held_tuned["holds"][c]]
    better_train = train_tuned["fitness"] < train_start["fitness"]
    better_held = held_tuned["fitness"] < held_start["fitness"]
    if lost:
        return f"overfits: {', '.join(lost)} holds on the training draws and not on the held-out ones"
    if better_train and not better_held:
        return ("overfits: better than the start on the training draws "
                f"({train_tuned['objective']:.4g} against {train_start['objective']:.4g}), not on the held-out ones "
                f"({held_tuned['objective']:.4g} against {held_start['objective']:.4g})")
    if not better_train:
        return "no improvement: the start was not beaten on the training draws"
    tr, he = train_tuned["objective"], held_tuned["objective"]
    gap = (he - tr) / abs(tr) if math.isfinite(tr) and math.isfinite(he) and tr != 0 else (0.0 if he == tr else math.inf)
    unmet = [c for c, ok in held_tuned["holds"].items() if not ok]
    tail = f"; {', '.join(unmet)} violated on both" if unmet else ""
    if gap > GAP:
        return (f"generalises with a gap: better than the start on the held-out draws, but its held-out objective "
                f"{he:.4g} is {100 * gap:.0f} % above the training {tr:.4g}{tail}")
    return f"generalises: held-out objective {he:.4g} against training {tr:.4g} (start {held_start['objective']:.4g})" \
        + tail


def _arg(spec: TuneSpec, v, x):
    """A condition's argument: a tuned gain's value, an entry or the whole of a tuned column, or the value
    the file resolved (a parameter, a number)."""
    if not isinstance(v, str):
        return v
    names = [g.name for g in spec.gains]
    if v in names:
        return x[names.index(v)]
    from .spec import _ENTRY
    cols, m = spec.values(x), _ENTRY.match(v)
    return cols[m["base"]][int(m["i"])] if m else cols[v]


def condition_verdict(spec: TuneSpec, x) -> str | None:
    """The tuned gains against the sufficient condition of ``[tune.condition]``, as a sentence."""
    c = spec.condition
    if c is None:
        return None
    a = {k: _arg(spec, v, x) for k, v in c.items() if k != "kind"}
    if c["kind"] == "super-twisting":
        from ..analysis.sta_gain import check_super_twisting
        r = check_super_twisting(float(a["k1"]), float(a["k2"]), float(a["L"]))
        if r.lyapunov:
            return (f"tuned k1 = {r.k1:.4g}, k2 = {r.k2:.4g} meet the Moreno-Osorio condition for L = {r.L:g} "
                    f"with margin {r.margin:.3g}")
        return (f"tuned k1 = {r.k1:.4g}, k2 = {r.k2:.4g} violate the Moreno-Osorio condition for L = {r.L:g} "
                f"(margin {r.margin:.3g}): the result rests on simulation only")
    if c["kind"] == "srsmc":
        return srsmc_verdict(**a)
    from ..analysis.rise_gain import check_gain
    r = check_gain(a["beta"], a["a2"], a["zeta_Nd"], a["zeta_Nddot"], eps=float(a.get("eps", 0.0)))
    eq = "(4.19)" if float(a.get("eps", 0.0)) > 0 else "(2.101)"
    if bool(np.all(r.satisfied)):
        return f"tuned beta meets {eq} with margin {float(np.min(r.margin)):.3g} ({r.summary()})"
    return f"tuned beta violates {eq}: the result rests on simulation only ({r.summary()})"


def srsmc_verdict(M0, lam, eps, Ts, Gb_min, Gb_max, Gf_max, tau=0.0, dist=0.0) -> str:
    """SR-SMC's sufficient conditions for bounds that hold over the distribution, as a sentence.

    (6.23) with the bounds: ``M0 Gb_min > Gf_max + lam`` per channel (abs(G b) >= Gb_min, abs(G f) <=
    Gf_max along every run), and the sampling check behind a first-order actuator lag ``tau``
    (:func:`~robustctl.analysis.srsmc_lag.lag_ratios` with the drift ``Gf_max + lam + dist``, ``dist``
    bounding the disturbance's share of sigma'; verdicts per channel as
    :func:`~robustctl.analysis.srsmc_lag.channel_verdicts`). Sliding is guaranteed only where (6.23) holds
    and every channel "slides"; otherwise the result rests on simulation only."""
    from ..analysis.srsmc_lag import channel_verdicts, lag_ratios
    M0, lam, eps, gmin, gmax, gf, dist = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, dtype=float)) for v in
                                                               (M0, lam, eps, Gb_min, Gb_max, Gf_max, dist)))
    margin = M0 * gmin - gf - lam
    drift = gf + lam + dist
    ratio, again = lag_ratios(gmax, gmin, M0, float(Ts), float(tau), eps, drift)
    verdicts = channel_verdicts(ratio, again)
    j = int(np.argmin(margin))
    if np.all(margin > 0):
        head = (f"tuned M0 meets (6.23) for the given bounds on every channel (smallest margin {margin[j]:.3g}, "
                f"channel {j})")
    else:
        bad = ", ".join(f"{i} (margin {margin[i]:.3g})" for i in np.flatnonzero(margin <= 0))
        head = f"tuned M0 violates (6.23) for the given bounds on channel(s) {bad}"
    behind = f"behind the {1e3 * float(tau):g} ms lag " if float(tau) > 0 else ""
    checks = "; ".join(f"{i} {v} (ratio {ratio[i]:.3g}, recapture {again[i]:.3g})" for i, v in enumerate(verdicts))
    tail = ("sliding is guaranteed for these bounds" if np.all(margin > 0) and all(v == "slides" for v in verdicts)
            else "the result rests on simulation only")
    return f"{head}; the sampling check {behind}per channel: {checks}: {tail}"
