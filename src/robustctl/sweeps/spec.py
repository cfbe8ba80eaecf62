"""A sweep as data: a TOML file naming a scenario, what to vary, how many samples, what to keep.

::

    scenario = "quadrotor-montecarlo"
    samples = 100000          # random draws (per grid point)
    seed = 2013               # root of every seed: per-sample noise seeds and distribution seeds
    chunk = 1000              # samples per task (one kernel call); never changes a result
    kernel = "blocked"        # default "scalar" (the reference path); "blocked" for large batches
    metrics = ["status", "settle", "success"]     # default: every metric the scenario offers

    [set]                     # fixed overrides of the scenario's parameters, as `--set`
    t_final = 30.0

    [grid]                    # Cartesian product; every point gets the same `samples` draws
    law = ["rise", "pid"]

    [random.b1]               # one table per random variable
    dist = "uniform"          # uniform(low, high) | normal(mean, std) | truncnorm(mean, std, low, high)
                              # | loguniform(low, high) | choice(values)
    low = 0.0
    high = 1.0
    # seed = 7                # default: derived from `seed` and the variable's name (recorded)

    [trajectories]            # optional decimated trajectories of some samples
    every = 1000              # samples 0, 1000, 2000, ...
    dt = 0.1                  # s between kept records

Instead of ``scenario``, a sweep file may name a system of your own by import path (``plant =
"mypkg.motor:DCMotor"``, ``controller = "mypkg.laws:SuperTwisting"``, with x0, t_final, Ts and
a named metric set; see :mod:`robustctl.sweeps.system`): every field of the plant and the law is
then a per-sample variable (``plant.J``, ``controller.k1``).

A variable is either one the scenario's :class:`~robustctl.studies.base.SweepTarget` names
(plant parameters such as ``b1``, which vary within one kernel call) or any scenario
parameter by its dotted key (``rise.beta``, ``Ts``), constant within a call. Draw ``d`` of
every grid point uses the same random values and the same noise seed (common random numbers:
grid points are compared on the same samples). Row ``i = point * samples + d``.

Every draw is a value the variable allows: a distribution's support must lie in the variable's
rule (a ``normal`` only where every real number is allowed; ``truncnorm``, the normal truncated
to [low, high], where the rule is bounded), and a varied scenario parameter must be one the
target reads (:mod:`robustctl.sweeps.reads`); both are refused before anything runs.
"""
from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import tomllib
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .._validate import choice, count, fail, fits_in_memory, positive
from .._validate import seed as check_seed
from ..build import flatten
from ..engine.rng import derive_seeds
from ..errors import ParameterError

KEYS = ("scenario", "samples", "seed", "chunk", "kernel", "metrics", "set", "grid", "random", "trajectories")
DISTS = {"uniform": ("low", "high"), "normal": ("mean", "std"), "truncnorm": ("mean", "std", "low", "high"),
         "loguniform": ("low", "high"), "choice": ("values",)}


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep. Build with :func:`load_sweep` (a file) or :func:`parse_sweep` (a dict)."""

    scenario: str
    samples: int
    seed: int
    chunk: int
    metrics: tuple
    set: dict
    grid: dict                       # name -> list of values (TOML order)
    random: dict                     # name -> {"dist": ..., params..., "seed": int (effective)}
    trajectories: dict | None        # {"every": int, "dt": float} or None
    text: str = ""                   # the TOML it came from (recorded in the manifest)
    source: str = ""
    system: dict | None = None       # a system of your own (robustctl.sweeps.system), instead of a scenario
    kernel: str = "scalar"           # the kernel of every chunk (robustctl.simulate's kernel="auto" within it)

    # -- derived ---------------------------------------------------------------------------
    @property
    def grid_points(self) -> list[dict]:
        names = list(self.grid)
        return [dict(zip(names, combo)) for combo in itertools.product(*(self.grid[k] for k in names))]

    @property
    def n_rows(self) -> int:
        return math.prod(len(v) for v in self.grid.values()) * self.samples

    @property
    def n_chunks(self) -> int:
        return -(-self.n_rows // self.chunk)

    def chunk_range(self, k: int) -> tuple[int, int]:
        return k * self.chunk, min(self.n_rows, (k + 1) * self.chunk)

    def as_dict(self) -> dict:
        """The canonical content (what the hash covers): everything that changes a row."""
        head = dict(self.system) if self.system is not None else {"scenario": self.scenario}
        return {**head, "samples": self.samples, "seed": self.seed, "chunk": self.chunk,
                "metrics": list(self.metrics), "set": self.set, "grid": self.grid, "random": self.random,
                "trajectories": self.trajectories, **({"kernel": self.kernel} if self.kernel != "scalar" else {})}

    @property
    def digest(self) -> str:
        return hashlib.sha256(json.dumps(self.as_dict(), sort_keys=True, default=str).encode()).hexdigest()[:16]

    def target(self):
        if self.system is not None:
            from .system import System
            return System(self.system)
        from ..studies import registry
        return registry.get(self.scenario)

    def design(self) -> pd.DataFrame:
        """Every row's inputs: ``sample``, ``point``, ``draw``, the varied variables, ``seed``."""
        pts, n = self.grid_points, self.samples
        cols = {"sample": np.arange(len(pts) * n, dtype=np.int64),
                "point": np.repeat(np.arange(len(pts), dtype=np.int64), n),
                "draw": np.tile(np.arange(n, dtype=np.int64), len(pts))}
        for name in self.grid:
            vals = [p[name] for p in pts]
            cols[name] = _column([v for v in vals for _ in range(n)])
        for name, r in self.random.items():
            cols[name] = np.tile(draw(r, n), len(pts))
        cols["seed"] = np.tile(derive_seeds(self.seed, n), len(pts))
        return pd.DataFrame(cols)


def _column(values):
    if all(isinstance(v, (list, dict)) for v in values):
        return pd.Series([json.dumps(v) for v in values], dtype=object)        # a whole vector per grid value
    return np.asarray(values)


def draw(r: dict, n: int) -> np.ndarray:
    """``n`` values of random variable ``r`` from its own seed."""
    rng = np.random.default_rng(int(r["seed"]))
    if r["dist"] == "uniform":
        return rng.uniform(r["low"], r["high"], n)
    if r["dist"] == "normal":
        return rng.normal(r["mean"], r["std"], n)
    if r["dist"] == "truncnorm":
        from scipy.stats import truncnorm
        m, s, lo, hi = r["mean"], r["std"], r["low"], r["high"]
        x = truncnorm((lo - m) / s, (hi - m) / s, loc=m, scale=s).rvs(size=n, random_state=rng)
        return np.clip(x, lo, hi)                  # the support's ends, also after rounding
    if r["dist"] == "loguniform":
        return np.clip(np.exp(rng.uniform(np.log(r["low"]), np.log(r["high"]), n)), r["low"], r["high"])
    return np.asarray(r["values"])[rng.integers(0, len(r["values"]), n)]


def default_seed(root: int, name: str) -> int:
    """Seed of a random variable that names none: from the sweep's seed and the variable's name."""
    return int(np.random.SeedSequence([int(root), zlib.crc32(name.encode())]).generate_state(1, np.uint64)[0] >> 1)


def load_sweep(path) -> SweepSpec:
    """Read and validate a sweep file; every error names the key, the value and the fix."""
    data, text = read_toml(path, "sweep")
    return parse_sweep(data, text=text, source=str(path))


def read_toml(path, what: str) -> tuple[dict, str]:
    """The tables and the text of the ``what`` file (``sweep``, ``tuning``) at ``path``; a folder, a missing
    or unreadable file, text that is not UTF-8 or not TOML is one error naming the file and the fix."""
    path = Path(path)
    if path.is_dir():
        raise ParameterError(f"{what} file {str(path)!r} is a folder. Fix: give the path of a .toml {what} file in "
                             "it" + (f", e.g. {str(next(iter(sorted(path.glob('*.toml')))))!r}"
                                     if any(path.glob("*.toml")) else ""))
    if not path.is_file():
        raise ParameterError(f"{what} file {str(path)!r} does not exist. Fix: give the path of a .toml {what} file")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as e:
        raise ParameterError(f"{what} file {str(path)!r} is not UTF-8 text (byte {e.start}: {e.reason}). "
                             "Fix: save it as UTF-8 (TOML files are UTF-8)") from None
    except OSError as e:
        raise ParameterError(f"{what} file {str(path)!r} cannot be read ({e.strerror}). Fix: check its permissions") \
            from None
    try:
        return tomllib.loads(text), text
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"{what} file {str(path)!r} is not valid TOML: {e}. Fix: correct the syntax") from None


def parse_sweep(data: dict, *, text: str = "", source: str = "", check_reads: bool = True) -> SweepSpec:
    """Validate a sweep given as a dict (a parsed TOML file) into a :class:`SweepSpec`.

    Every key, grid value and each end of a distribution's range is checked against the scenario's
    (or your system's) rules before anything runs; an error names the key, the value and the fix.

    Parameters
    ----------
    data : dict
        The sweep: ``scenario`` (or ``plant`` and ``controller`` by import path), ``samples``,
        optional ``seed``, ``chunk``, ``metrics``, ``[set]``, ``[grid]``, ``[random.NAME]``,
        ``[trajectories]`` (docs/sweeps.md).
    text : str
        The TOML it came from, recorded in the manifest.
    source : str
        The file's path (names it in errors; a system's relative imports resolve from its folder).
    check_reads : bool
        Refuse a varied scenario parameter that the target never reads (one dry batch per probe;
        a worker given a checked sweep skips it).

    Returns
    -------
    SweepSpec
        The validated design: ``n_rows`` samples in ``n_chunks`` chunks, ``grid_points``, the
        distributions with their effective seeds.

    Raises
    ------
    ParameterError
        A key, value or size the sweep cannot run, in one line with the fix.
    UnknownNameError
        An unknown scenario, metric or variable (the valid names listed).

    Examples
    --------
    >>> from robustctl.sweeps import parse_sweep
    >>> spec = parse_sweep({"scenario": "quadrotor-montecarlo", "samples": 100, "chunk": 50,
    ...                     "grid": {"law": ["rise", "pid"]},
    ...                     "random": {"b1": {"dist": "uniform", "low": 0.5, "high": 1.0}}})
    >>> spec.n_rows, spec.n_chunks, spec.grid_points
    (200, 4, [{'law': 'rise'}, {'law': 'pid'}])
    """
    from .system import SYSTEM_KEYS, System, is_system
    own = is_system(data)
    for k in data:
        choice("sweep key", k, KEYS[1:] + SYSTEM_KEYS if own else KEYS + SYSTEM_KEYS)
    if not own and any(k in data for k in SYSTEM_KEYS):
        extra = [k for k in data if k in SYSTEM_KEYS]
        raise ParameterError(f"sweep: {', '.join(extra)} describe a system of your own, which a scenario sweep does "
                             f"not take. Fix: drop `scenario` (and name plant and controller) or drop {extra[0]}")
    for k in ("scenario", "samples")[own:]:
        if k not in data:
            raise ParameterError(f"sweep: `{k}` is missing. Fix: add e.g. "
                                 + ('scenario = "quadrotor-montecarlo" (or plant = "mypkg.motor:DCMotor" and '
                                    'controller = "mypkg.laws:SuperTwisting")' if k == "scenario"
                                    else "samples = 1000"))
    if own:
        sc = System(data, where=f"sweep {source}".strip(), folder=str(Path(source).parent) if source else None)
    else:
        from ..studies import registry
        sc = registry.get(data["scenario"])
    target = sc.sweep_target()
    if target is None:
        sweepable = [s.name for s in registry.all_scenarios() if s.sweep_target() is not None]
        raise ParameterError(f"sweep: `scenario` = {sc.name!r} has no sweep target. "
                             f"Fix: use one of {', '.join(sweepable)}")
    samples = count("samples", data["samples"])
    seed = check_seed("seed", data.get("seed", 0))
    chunk = count("chunk", data.get("chunk", 1000))
    kernel = choice("kernel", data.get("kernel", "scalar"), ("scalar", "blocked"))
    metrics = data.get("metrics", list(target.metrics))
    if not isinstance(metrics, list) or not metrics:
        fail("metrics", metrics, "is not a non-empty list", f"list some of {', '.join(target.metrics)}")
    for m in metrics:
        choice("metric", m, target.metrics)
    twice = sorted({m for m in metrics if metrics.count(m) > 1})
    if twice:
        fail("metrics", metrics, f"lists {', '.join(map(repr, twice))} more than once", "list each metric once")
    fixed = _table(data, "set")
    params = sc.resolve(fixed)                     # unknown keys, types and the scenario's schema fail here
    keys = sc.keys() if own else None
    grid = _table(data, "grid")
    for name, vals in grid.items():
        _variable(name, target, params, f"grid.{name}", keys)
        if not isinstance(vals, list) or not vals:
            fail(f"grid.{name}", vals, "is not a non-empty list", f"give the values, e.g. {name} = [1.0, 2.0]")
        for i, v in enumerate(vals):               # each distinct value once: cost ~ sum, not product, of sizes
            _check_value(sc, target, fixed, name, v, f"grid.{name}[{i}]")
    n_points = math.prod(len(v) for v in grid.values())
    scenario_vars = [k for k in grid if k not in target.variables]
    if len(scenario_vars) > 1 and n_points <= MAX_CHECKED_POINTS:   # combinations (cross-field rules)
        for point in itertools.product(*[[(k, v) for v in grid[k]] for k in scenario_vars]):
            _check_point(sc, target, fixed, dict(point))
    random = {}
    for name, r in _table(data, "random").items():
        where = f"random.{name}"
        _variable(name, target, params, where, keys)
        if name in grid:
            raise ParameterError(f"`{where}`: {name!r} is also in [grid]. Fix: vary it one way only")
        if not isinstance(r, dict):
            fail(where, r, "is not a table", 'write [random.NAME] with dist = "uniform", low = 0.0, high = 1.0')
        dist = choice(f"{where}.dist", r.get("dist", "<missing>"), list(DISTS))
        for k in r:
            choice(f"{where} key", k, ("dist", "seed") + DISTS[dist])
        for k in DISTS[dist]:
            if k not in r:
                raise ParameterError(f"`{where}`: {dist} needs `{k}`. Fix: add {k} = ...")
        out = {"dist": dist}
        if dist == "choice":
            if not isinstance(r["values"], list) or not r["values"]:
                fail(f"{where}.values", r["values"], "is not a non-empty list", "list the values to choose from")
            for i, v in enumerate(r["values"]):
                _check_value(sc, target, fixed, name, v, f"{where}.values[{i}]")
            out["values"] = r["values"]
        else:
            got = {k: float(_number(f"{where}.{k}", r[k])) for k in DISTS[dist]}
            if "std" in got:
                positive(f"{where}.std", got["std"])
            if "low" in got and not got["low"] < got["high"]:
                fail(f"{where}.high", got["high"], f"is not greater than low = {got['low']}", "give low < high")
            if dist == "loguniform":
                positive(f"{where}.low", got["low"])
            if dist == "normal":                   # support: every real number
                _check_unbounded(sc, target, fixed, name, got, where)
            else:                                  # the support's ends (its closure) must be allowed values
                for k in ("low", "high"):
                    _check_value(sc, target, fixed, name, got[k], f"{where}.{k}", closure=True)
            out.update(got)
        out["seed"] = check_seed(f"{where}.seed", r.get("seed", default_seed(seed, name)))
        random[name] = out
    traj = data.get("trajectories")
    if traj is not None:
        if not isinstance(traj, dict):
            fail("trajectories", traj, "is not a table", "write [trajectories] with every = 1000, dt = 0.1")
        for k in traj:
            choice("trajectories key", k, ("every", "dt"))
        traj = {"every": count("trajectories.every", traj.get("every", 1)),
                "dt": float(positive("trajectories.dt", _number("trajectories.dt", traj.get("dt", 0.1))))}
    spec = SweepSpec(sc.name, samples, int(seed), chunk, tuple(metrics), fixed, grid, random, traj, text, source,
                     sc.canonical() if own else None, kernel)
    _check_size(spec, sc, params)
    if check_reads:
        _check_reads(spec, sc, target, params)
    return spec


#: grids with at most this many points of scenario parameters also have every combination checked
MAX_CHECKED_POINTS = 1000


def _check_size(spec, sc, params) -> None:
    """The design table and one chunk's records fit in this machine's memory (before anything is written)."""
    ncols = 4 + len(spec.grid) + len(spec.random) + len(spec.metrics) + 2
    fits_in_memory("samples", spec.samples, 3.0 * spec.n_rows * ncols * 8,
                   f"use fewer samples or grid values ({spec.n_rows} rows), or split the sweep into several files")
    if spec.system is not None:
        fits_in_memory("chunk", spec.chunk, sc.chunk_bytes(params, spec.chunk),
                       "lower chunk (samples per kernel call; it never changes a result)")
        return
    sch = sc.schema
    if sch.size is not None:
        fits_in_memory("chunk", spec.chunk, float(sch.size({**params, "n_samples": spec.chunk, "chunk": spec.chunk})),
                       "lower chunk (samples per kernel call; it never changes a result)")


def _table(data, key) -> dict:
    t = data.get(key, {})
    if not isinstance(t, dict):
        fail(key, t, "is not a table", f"write a TOML table [{key}]")
    return t


def _number(where, v):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        fail(where, v, "is not a number", "give a number")
    if not math.isfinite(v):
        fail(where, v, "is not finite", "give a finite number")
    return v


def _variable(name, target, params, where, keys=None):
    """``name`` is a target variable or an existing scenario parameter (dotted key; ``keys``: the valid
    ones of a system of your own)."""
    if name in target.variables:
        return
    if keys is not None:
        if name not in keys:
            raise ParameterError(f"`{where}`: {name!r} is neither a field of the plant or law nor a setting of the "
                                 f"system. Fix: use one of {', '.join(keys)}")
        return
    node = params
    for part in name.split("."):
        if not isinstance(node, dict) or part not in node:
            valid = list(target.variables) + list(flatten(params))
            raise ParameterError(f"`{where}`: {name!r} is neither a sweep variable of this scenario nor one of its "
                                 f"parameters. Fix: use one of {', '.join(valid)}")
        node = node[part]


def _check_value(sc, target, fixed, name, value, where, closure=False):
    """One value of a varied variable: a target variable's declared rule, or the scenario's schema.
    ``closure``: an end of a distribution's range (drawn with probability ~0) may sit on an open bound."""
    if name in target.variables:
        rule = target.checks.get(name)
        if closure and hasattr(rule, "open_lo"):
            rule = dataclasses.replace(rule, open_lo=False, open_hi=False)
        if rule is not None:
            default = target.variables[name](sc.resolve(fixed))
            try:
                rule.check(name, value, default)
            except ParameterError as e:
                raise ParameterError(f"`{where}`: {e}") from None
        return
    try:
        sc.resolve({**fixed, name: value})
    except ParameterError as e:
        raise ParameterError(f"`{where}`: {e}") from None


def _check_point(sc, target, fixed, point):
    """A grid point's scenario parameters resolve (types match the defaults)."""
    over = {k: v for k, v in point.items() if k not in target.variables}
    sc.resolve({**fixed, **over})


#: the largest normal draw a rule is asked about: a rule that refuses +-this bounds the variable
FAR = 1e300


def _check_unbounded(sc, target, fixed, name, r, where):
    """A ``normal`` draws any real number: the variable's rule must allow every one (it is asked about
    -FAR and +FAR); else the sweep names the truncated form."""
    for v in (-FAR, FAR):
        try:
            _check_value(sc, target, fixed, name, v, where)
        except ParameterError as e:
            raise ParameterError(
                f"`{where}`: normal(mean = {r['mean']:g}, std = {r['std']:g}) draws any real number, and {name} does "
                f"not allow all of them ({str(e).split('. Fix:')[0]}). Fix: use dist = \"truncnorm\" with mean, std, low and high (a normal "
                f"truncated to [low, high], inside the allowed values), or a uniform") from None


#: at most this many combinations of the constant target variables (law, setup) are probed for reads
MAX_PROBES = 64


def _check_reads(spec, sc, target, params) -> None:
    """Every varied scenario parameter is read by the target in at least one probe (a dry batch of one
    sample for each combination of the varied constant target variables: ``law``, ``setup``...)."""
    from .reads import Reads, dry, read
    from .runner import batch
    varied = [*spec.grid, *spec.random]
    scenario = [k for k in varied if k not in target.variables]
    if not scenario:
        return

    def values(k):
        if k in spec.grid:
            return [_plain(v) for v in spec.grid[k]]
        r = spec.random[k]
        return list(r["values"]) if r["dist"] == "choice" else [float(draw(r, 1)[0])]
    const = [k for k in varied if k in target.variables and k not in target.batch]
    combos = list(itertools.islice(itertools.product(*(values(k) for k in const)), MAX_PROBES + 1))
    if len(combos) > MAX_PROBES:                   # each value once (with the others' first)
        combos = [tuple(vals[0] for vals in map(values, const))]
        for i, k in enumerate(const):
            combos += [combos[0][:i] + (v,) + combos[0][i + 1:] for v in values(k)[1:]]
    over = {k: values(k)[0] for k in scenario}
    per_sample = {k: np.asarray(values(k)[:1], dtype=object) for k in varied if k in target.batch}
    seeds = derive_seeds(spec.seed, 1)
    log = set()
    for combo in combos:
        probe = {**per_sample, **{k: np.asarray([v], dtype=object) for k, v in zip(const, combo)}}
        try:
            with dry():
                batch(sc, target, spec.set, over, probe, seeds, wrap=lambda p: Reads(p, log))
        except Exception:                          # a probe that does not finish proves nothing: refuse nothing
            return
    unread = [k for k in scenario if not read(k, log)]
    if unread:
        k = unread[0]
        where = f"grid.{k}" if k in spec.grid else f"random.{k}"
        when = f" with {' and '.join(f'{c} in {values(c)}' for c in const)}" if const else ""
        used = [q for q in flatten(params) if read(q, log)]
        shown = ", ".join(used[:12]) + (", ..." if len(used) > 12 else "")
        raise ParameterError(f"`{where}`: the sweep of {sc.name} never reads {k!r}{when}: every value of it would "
                             f"give the same rows. Fix: drop it from [{where.split('.')[0]}], or vary a parameter the "
                             f"batches read ({shown}" + (f"; or the variables {', '.join(target.variables)}" if
                                                        target.variables else "") + ")")


def _plain(v):
    return v.item() if isinstance(v, np.generic) else v
