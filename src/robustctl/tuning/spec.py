"""A tuning as data: a sweep file (what to run, the distribution of plants, disturbances, noise and
starts) with a ``[tune]`` table (which gains, in which bounds, against which objective).

::

    plant = "mymotor.motor:DCMotor"             # or scenario = "quadrotor-montecarlo"
    controller = "mymotor.laws:SuperTwisting"
    x0 = [0.0, 0.0]
    t_final = 2.0
    Ts = 0.001
    samples = 200                               # training draws: every candidate runs on these
    seed = 11                                   # the training draws' root seed
    chunk = 2000                                # rows per kernel call (never changes a result)
    [reference]                                 # the motor tracks a sine (the error is measured - r)
    class = "robustctl.references.ramp_sine:RampSine"
    offset = [0.0]
    amplitude = [1.0]
    omega = [2.0]
    [random."plant.J"]                          # the uncertainty, as in any sweep
    dist = "uniform"
    low = 0.007
    high = 0.013

    [tune]
    objective = "p95(settle) + 0.1 * mean(iae)" # robustctl.tuning.objective
    constraints = ["max(peak_u) <= 12"]
    generations = 12                            # CMA-ES generations
    popsize = 8                                 # candidates per generation (default CMA-ES's 4 + 3 ln n)
    sigma0 = 0.25                               # initial step, in units of each gain's (log-)range
    seed = 3                                    # the optimiser's seed
    [tune.gains."controller.k1"]                # any declared gain: a field of the law, a scenario
    low = 1.0                                   # parameter ("rise.beta[0]": one entry of a vector)
    high = 100.0
    log = true                                  # search log(k1) (default false)
    start = 20.0                                # default: the law's own value
    [tune.heldout]                              # the check on draws the tuning never saw
    samples = 2000                              # default 10 x samples
    seed = 12                                   # default: derived from seed (never equal to it)
    [tune.condition]                            # optional: a sufficient condition to check the result against
    kind = "super-twisting"                     # or "rise", or "srsmc"
    k1 = "controller.k1"                        # a gain, a parameter's dotted key, or a number
    k2 = "controller.k2"
    L = 2.0

Every candidate of every generation is judged on the same training draws and noise seeds
(common random numbers), so two candidates differ by their gains only.
"""
from __future__ import annotations

import copy
import difflib
import hashlib
import json
import math
import re
from dataclasses import dataclass

import numpy as np

from .._validate import choice, count, fail, positive
from .._validate import seed as check_seed
from ..errors import ParameterError
from ..build import flatten
from ..sweeps.spec import SweepSpec, _number, default_seed, parse_sweep, read_toml
from .objective import Expr, parse_constraint, parse_objective

TUNE_KEYS = ("objective", "constraints", "gains", "generations", "popsize", "sigma0", "seed", "heldout",
             "condition", "pareto")
GAIN_KEYS = ("low", "high", "log", "start")
CONDITIONS = {"super-twisting": ("k1", "k2", "L"), "rise": ("beta", "a2", "zeta_Nd", "zeta_Nddot"),
              "srsmc": ("M0", "lam", "eps", "Ts", "Gb_min", "Gb_max", "Gf_max")}
CONDITION_OPTIONAL = {"rise": {"eps": 0.0}, "super-twisting": {}, "srsmc": {"tau": 0.0, "dist": 0.0}}
#: condition arguments that are bounds given as numbers: positive, one per channel or one for all
_BOUNDS = ("Gb_min", "Gb_max", "Gf_max", "dist")
_ENTRY = re.compile(r"^(?P<base>[A-Za-z_][\w.]*)\[(?P<i>\d+)\]$")


@dataclass(frozen=True)
class Gain:
    """One tuned gain: ``name`` as written, the sweep ``column`` it sets (``index`` into a vector, or None)."""

    name: str
    column: str
    index: int | None
    low: float
    high: float
    log: bool
    start: float

    def to_unit(self, x: float) -> float:
        """``x`` mapped to [0, 1] (linearly, or in log(x) where ``log``)."""
        if self.log:
            return (math.log(x) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        return (x - self.low) / (self.high - self.low)

    def from_unit(self, u: float) -> float:
        u = min(1.0, max(0.0, float(u)))
        if self.log:
            return float(math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low))))
        return float(self.low + u * (self.high - self.low))


@dataclass(frozen=True)
class TuneSpec:
    """A validated tuning. Build with :func:`load_tuning` (a file) or :func:`parse_tuning` (a dict)."""

    train: SweepSpec                 # the training draws (its grid holds each tuned column's start value)
    heldout: SweepSpec               # the held-out draws: other seeds, more samples
    gains: tuple                     # Gain, ...
    objective: Expr
    constraints: tuple               # Constraint, ...
    generations: int
    popsize: int
    sigma0: float
    seed: int
    condition: dict | None           # {"kind": ..., argument: gain name | dotted key | number}
    defaults: dict                   # column -> its value before tuning (a vector column: the whole vector)
    pareto: tuple = ()               # two Exprs recorded for every candidate (the Pareto plot), or ()
    text: str = ""
    source: str = ""

    @property
    def metrics(self) -> tuple:
        return tuple(dict.fromkeys(m for e in (self.objective, *[c.lhs for c in self.constraints], *self.pareto)
                                   for m in e.metrics))

    @property
    def columns(self) -> tuple:
        return tuple(dict.fromkeys(g.column for g in self.gains))

    def as_dict(self) -> dict:
        """Everything that changes a result (what the digest covers)."""
        return {"train": self.train.as_dict(), "heldout": self.heldout.as_dict(),
                "gains": [g.__dict__ for g in self.gains], "objective": self.objective.text,
                "constraints": [c.text for c in self.constraints], "generations": self.generations,
                "popsize": self.popsize, "sigma0": self.sigma0, "seed": self.seed, "condition": self.condition,
                "pareto": [e.text for e in self.pareto]}

    @property
    def digest(self) -> str:
        return hashlib.sha256(json.dumps(self.as_dict(), sort_keys=True, default=str).encode()).hexdigest()[:16]

    def values(self, x) -> dict:
        """The gains ``x`` (one value per gain, in order) as ``{column: value}`` (vectors filled in from the
        defaults)."""
        out = {c: copy.deepcopy(self.defaults[c]) for c in self.columns}
        for g, v in zip(self.gains, x):
            if g.index is None:
                out[g.column] = float(v)
            else:
                out[g.column][g.index] = float(v)
        return out


def load_tuning(path) -> TuneSpec:
    """Read and validate a tuning file; every error names the key, the value and the fix."""
    data, text = read_toml(path, "tuning")
    return parse_tuning(data, text=text, source=str(path))


def _default(sc, target, params, column: str, setup=None):
    """The value of ``column`` before tuning: the target's default for a per-sample variable (for a
    scenario's generated target, the field of the chosen Setup's component), else the resolved
    parameter (a scenario's dotted key, a system's field)."""
    head, _, rest = column.partition(".")
    if column in target.variables:
        v = target.variables[column](params)
        if v is None and head in ("plant", "controller") and hasattr(sc, "build"):
            from ..studies.base import setups
            from ..sweeps.system import _field
            built = setups(sc.build(params))
            name = setup if setup is not None else target.variables["setup"](params)
            v = _field(getattr(built[name], head), rest)
        if v is not None:
            return v.tolist() if isinstance(v, np.ndarray) else v
    v = flatten(params).get(column)
    if v is None and rest and head in ("plant", "controller") and f"{head}_params" in params:
        from ..sweeps.system import _field                 # a system's field (vector fields too)
        try:
            v = _field(sc.component(head, params), rest)
        except (AttributeError, ParameterError):
            v = None
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, tuple):
        v = list(v)
    return v


def parse_tuning(data: dict, *, text: str = "", source: str = "") -> TuneSpec:
    """A :class:`TuneSpec` from the file's tables (see the module docstring)."""
    if not isinstance(data, dict) or "tune" not in data:
        raise ParameterError("tuning: the [tune] table is missing. Fix: add [tune] with objective = \"...\" and "
                             "[tune.gains.NAME] tables (see docs/tuning.md)")
    data = dict(data)
    t = data.pop("tune")
    if not isinstance(t, dict):
        fail("tune", t, "is not a table", "write [tune] with objective, gains and settings")
    if "grid" in data:
        raise ParameterError("tuning: [grid] is not taken (a tuning varies the gains, and every candidate runs on "
                             "the same draws). Fix: give each fixed setting (a law, a Setup too) one value in [set], "
                             "and tune each grid point in a file of its own")
    for k, why in (("metrics", "follow from the objective, the constraints and pareto"),
                   ("trajectories", "are not kept (the held-out rows and the generations are)")):
        if k in data:
            raise ParameterError(f"tuning: `{k}` is not taken (a tuning's metrics {why}). Fix: remove it"
                                 if k == "metrics" else f"tuning: [{k}] is not taken (trajectories {why}). "
                                 f"Fix: remove it, and sweep the tuned gains (tuned.toml) to record them")
    for k in t:
        choice("tune key", k, TUNE_KEYS)
    for k in ("objective", "gains"):
        if k not in t:
            raise ParameterError(f"tune: `{k}` is missing. Fix: add " + (
                'objective = "p95(settle) + 0.1 * mean(iae)"' if k == "objective"
                else '[tune.gains."controller.k1"] with low = ..., high = ...'))
    first = parse_sweep({**data, "set": {}, "metrics": ["status"]}, text=text, source=source)
    target = first.target().sweep_target()
    fixed = data.get("set", {})
    if not isinstance(fixed, dict):
        fail("set", fixed, "is not a table", "write a TOML table [set]")
    # a variable of the target in [set] (a law, a Setup) is one value for every row: a grid of one point
    points = {k: [v] for k, v in fixed.items() if k in target.variables}
    data["set"] = {k: v for k, v in fixed.items() if k not in points}
    base = parse_sweep({**data, "metrics": ["status"], **({"grid": points} if points else {})}, text=text,
                       source=source)                                  # names, seeds, draws
    sc = base.target()
    known = tuple(m for m in target.metrics)
    objective = parse_objective(t["objective"], known)
    cons = t.get("constraints", [])
    if not isinstance(cons, list):
        fail("tune.constraints", cons, "is not a list", 'give a list, e.g. ["max(peak_u) <= 38"]')
    constraints = tuple(parse_constraint(c, known, f"tune.constraints[{i}]") for i, c in enumerate(cons))
    pareto = t.get("pareto", [])
    if not isinstance(pareto, list) or len(pareto) not in (0, 2):
        fail("tune.pareto", pareto, "is not a list of two statistics", 'give e.g. ["mean(iae)", "max(peak_u)"]')
    pareto = tuple(parse_objective(e, known, f"tune.pareto[{i}]") for i, e in enumerate(pareto))
    params = sc.resolve(base.set)
    gains_t = t["gains"]
    if not isinstance(gains_t, dict) or not gains_t:
        fail("tune.gains", gains_t, "is not a non-empty table", 'add [tune.gains."controller.k1"] with low, high')
    gains, defaults = [], {}
    for name, g in gains_t.items():
        where = f"tune.gains.{name}"
        if not isinstance(g, dict):
            fail(where, g, "is not a table", "give low = ..., high = ... (and optionally log, start)")
        for k in g:
            choice(f"{where} key", k, GAIN_KEYS)
        for k in ("low", "high"):
            if k not in g:
                raise ParameterError(f"`{where}`: `{k}` is missing. Fix: add {k} = ...")
        m = _ENTRY.match(name)
        column, index = (m["base"], int(m["i"])) if m else (name, None)
        if name in base.random:
            raise ParameterError(f"`{where}`: {name!r} is also a [random] variable. Fix: tune it or draw it, not both")
        if column in points:
            raise ParameterError(f"`{where}`: {column!r} is also fixed in [set] (= {points[column][0]!r}), which the "
                                 f"tuning would not start from. Fix: give its start as {where}.start and remove it "
                                 f"from [set], or keep it fixed and do not tune it")
        if column not in defaults:
            cur = _default(sc, target, params, column, points.get("setup", [None])[0])
            if cur is None:
                valid = [*target.variables, *flatten(params)]
                close = difflib.get_close_matches(column, valid, n=3)
                raise ParameterError(f"`{where}`: {column!r} is not a gain of this target (no such field or "
                                     f"parameter). Fix: name a field of the law or a parameter"
                                     + (f", e.g. {', '.join(map(repr, close))}" if close else
                                        f"; valid names include {', '.join(valid[:12])}"))
            defaults[column] = cur
        cur = defaults[column]
        if index is not None:
            if not isinstance(cur, list):
                fail(where, name, f"indexes {column!r}, which is not a vector ({cur!r})", f"write {column!r}")
            if index >= len(cur):
                fail(where, name, f"indexes entry {index} of {column!r}, which has {len(cur)}",
                     f"use an index below {len(cur)}")
            cur_v = cur[index]
        else:
            if isinstance(cur, list):
                fail(where, name, f"is a vector of {len(cur)} entries", f"tune one entry at a time, e.g. {name}[0]")
            cur_v = cur
        lo, hi = (float(_number(f"{where}.{k}", g[k])) for k in ("low", "high"))
        if not lo < hi:
            fail(f"{where}.high", hi, f"is not greater than low = {lo}", "give low < high")
        log = g.get("log", False)
        if not isinstance(log, bool):
            fail(f"{where}.log", log, "is not true or false", "write log = true or log = false")
        if log:
            positive(f"{where}.low", lo)
        start = float(_number(f"{where}.start", g.get("start", cur_v)))
        if not lo <= start <= hi:
            fail(f"{where}.start", start, ("the start" if "start" in g else "the start (the law's own value)")
                 + f" lies outside the bounds [{lo:g}, {hi:g}]", "widen the bounds to include the start, or give a "
                 "start inside them")
        gains.append(Gain(name, column, index, lo, hi, log, start))
        if index is None:
            defaults[column] = start
        else:
            defaults[column][index] = start
    names = [g.name for g in gains]
    for col in defaults:
        if col in base.random:
            raise ParameterError(f"`tune.gains.{col}`: {col!r} is also a [random] variable. "
                                 "Fix: tune it or draw it, not both")
    n = len(gains)
    gens = count("tune.generations", t.get("generations", 20))
    pop = count("tune.popsize", t.get("popsize", 4 + int(3 * math.log(n))), minimum=2)
    sigma0 = float(_number("tune.sigma0", t.get("sigma0", 0.25)))
    if not 0 < sigma0 <= 1:
        fail("tune.sigma0", sigma0, "is not in (0, 1]", "give the initial step as a share of each range, e.g. 0.25")
    opt_seed = check_seed("tune.seed", t.get("seed", default_seed(base.seed, "tune")))
    held = t.get("heldout", {})
    if not isinstance(held, dict):
        fail("tune.heldout", held, "is not a table", "write [tune.heldout] with samples and seed")
    for k in held:
        choice("tune.heldout key", k, ("samples", "seed"))
    h_samples = count("tune.heldout.samples", held.get("samples", 10 * base.samples))
    h_seed = check_seed("tune.heldout.seed", held.get("seed", default_seed(base.seed, "heldout")))
    if h_seed == base.seed:
        fail("tune.heldout.seed", h_seed, "equals the training seed, so the held-out draws would be the training "
             "draws", "give another seed")
    cond = _condition(t.get("condition"), names, defaults,
                      lambda name: _default(sc, target, params, name, points.get("setup", [None])[0]))
    metrics = ["status", *dict.fromkeys(m for e in (objective, *[c.lhs for c in constraints], *pareto)
                                        for m in e.metrics)]
    grid = {**points, **{c: [defaults[c]] for c in defaults}}
    train = parse_sweep({**data, "metrics": metrics, "grid": grid}, text=text, source=source)
    held_random = {}
    for name in data.get("random", {}):            # every draw of its own: no explicit seed survives
        held_random[name] = {**data["random"][name], "seed": default_seed(h_seed, name)}
    heldout = parse_sweep({**data, "metrics": metrics, "grid": grid, "samples": h_samples, "seed": h_seed,
                           **({"random": held_random} if held_random else {})}, text=text, source=source)
    spec = TuneSpec(train, heldout, tuple(gains), objective, constraints, gens, pop, sigma0, opt_seed, cond,
                    defaults, pareto, text, source)
    if cond is not None:         # the condition's own checks (L >= 0, 0 <= eps < 1, Ts > 0 ...) when read, not after the run
        from .run import condition_verdict
        try:
            condition_verdict(spec, [g.start for g in gains])
        except ParameterError as e:
            raise ParameterError(f"tune.condition: {e}") from None
    return spec


def _condition(c, names, tuned_columns, resolve):
    """The condition's table checked: each argument a tuned gain (or a column holding one), kept by name,
    else a parameter resolved to its value now (``resolve``), or a number."""
    if c is None:
        return None
    if not isinstance(c, dict):
        fail("tune.condition", c, "is not a table", 'write [tune.condition] with kind = "super-twisting", "rise" or "srsmc"')
    kind = choice("tune.condition.kind", c.get("kind", "<missing>"), list(CONDITIONS))
    allowed = ("kind",) + CONDITIONS[kind] + tuple(CONDITION_OPTIONAL[kind])
    for k in c:
        choice(f"tune.condition key (for {kind})", k, allowed)
    out = {"kind": kind}
    for k in CONDITIONS[kind] + tuple(CONDITION_OPTIONAL[kind]):
        if k not in c:
            if k in CONDITION_OPTIONAL[kind]:
                out[k] = CONDITION_OPTIONAL[kind][k]
                continue
            raise ParameterError(f"tune.condition: `{k}` is missing for {kind}. Fix: give a tuned gain's name, a "
                                 f"parameter's dotted key or a number, e.g. {k} = "
                                 + (f'"{names[0]}"' if names else "1.0"))
        v = c[k]
        if isinstance(v, str):
            m = _ENTRY.match(v)
            if v in names or v in tuned_columns or (m and m["base"] in tuned_columns):
                out[k] = v                           # read from the candidate's gains
                continue
            try:
                val = resolve(m["base"] if m else v)
            except (AttributeError, KeyError, ParameterError):
                val = None
            if m and isinstance(val, list) and int(m["i"]) < len(val):
                val = val[int(m["i"])]
            if val is None or isinstance(val, (str, dict)):
                fail(f"tune.condition.{k}", v, "is neither a tuned gain nor a parameter",
                     f"name one of {', '.join(names)}, a parameter, or give a number")
            out[k] = val
        elif isinstance(v, list):
            out[k] = [float(_number(f"tune.condition.{k}[{i}]", x)) for i, x in enumerate(v)]
        else:
            out[k] = float(_number(f"tune.condition.{k}", v))
        if k in _BOUNDS:
            vals = np.atleast_1d(np.asarray(out[k], dtype=float))
            if vals.ndim != 1 or np.any(vals < 0.0) or (k != "dist" and np.any(vals == 0.0)):
                fail(f"tune.condition.{k}", out[k], "is not a bound (a positive number per channel)",
                     f"give {k} = [..] with one positive number per channel, measured along a run")
    if kind == "srsmc":
        lo, hi = (np.atleast_1d(np.asarray(out[k], dtype=float)) for k in ("Gb_min", "Gb_max"))
        if lo.shape == hi.shape and np.any(lo > hi):
            fail("tune.condition.Gb_min", out["Gb_min"], f"exceeds Gb_max = {out['Gb_max']} somewhere",
                 "give Gb_min <= Gb_max channel by channel")
    return out
