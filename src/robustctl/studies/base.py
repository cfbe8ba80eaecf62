"""Scenario contract: a named, parameterised, reproducible experiment with checked claims.

A scenario module defines ``SCENARIO = Scenario(...)`` whose ``run(params, seed)`` returns a
:class:`ScenarioOutput`. Its default parameters are data, in ``params/<name>.toml`` of the package
named by ``package``; they are validated on load against ``rules`` (a :class:`~.schema.Schema`:
unknown keys list the valid ones, types must match the defaults) and again by the components built
from them. A package of scenarios makes them known to ``robustctl list/run/reproduce/sweep`` through
the ``robustctl.scenarios`` entry point (:mod:`.registry`).

``Scenario.build(params)`` gives the closed loops a scenario simulates as :class:`Setup` objects
(components and simulate settings, units converted): its run function, its sweep target and its
code-generation target use the same builder, and so can a user.
"""
from __future__ import annotations

import contextlib
import dataclasses
import math
import tomllib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from .._validate import choice
from ..errors import ParameterError

if TYPE_CHECKING:
    from .schema import Schema


@dataclass
class ScenarioOutput:
    """What a scenario's run returns: its metrics, judged claims, figures and tables.

    Parameters
    ----------
    metrics : dict
        Name -> measured value (what the ``[claims]`` table's criteria read).
    claims : list
        The verdicts, one per criterion (filled by :meth:`Scenario.execute`).
    figures : dict
        Name -> matplotlib Figure.
    tables : dict
        Name -> pandas DataFrame (written as Parquet).
    results : dict
        Name -> SimResult (for tests; not written).
    notes : list of str
        Lines for the summary.
    units : dict
        ``{table: {column: unit}}``, written into the Parquet schema.
    """

    metrics: dict[str, float]
    claims: list                 # claims.Verdict, one per criterion of the scenario's [claims] table
    figures: dict[str, Any] = field(default_factory=dict)      # name -> matplotlib Figure
    tables: dict[str, Any] = field(default_factory=dict)       # name -> pandas DataFrame
    results: dict[str, Any] = field(default_factory=dict)      # name -> SimResult (for tests, not written)
    notes: list[str] = field(default_factory=list)
    #: units of table columns ({table: {column: unit}}), written into the Parquet schema
    units: dict[str, dict[str, str]] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.claims)


@dataclass(frozen=True)
class Setup:
    """One closed loop as a study runs it: the components and the settings of
    :func:`robustctl.engine.simulate`, every unit already converted (angles in radians...).

    ``setup.simulate(seed=0)`` runs it (``N=``: that many samples of it, each with its own noise seed
    derived from ``seed`` as a batch of N gets them; ``seeds=``: explicit per-sample seeds; any other
    keyword replaces a field for that run, e.g. ``plant=[...]`` for a batch of true plants);
    ``simulate(**setup.kwargs())`` is the same call; ``setup.replace(Ts=...)`` gives a changed copy.
    """

    plant: Any
    controller: Any
    x0: Any
    t_final: float
    Ts: float
    reference: Any = None
    disturbance: Any = None
    noise: Any = None
    sensor: Any = None
    limits: Any = None
    actuator: Any = None
    substeps: int = 1
    method: str = "rk4"
    record_every: int = 1
    divergence_limit: float = 1e6
    kernel: str = "auto"               # the study's kernel ("blocked" for a Monte Carlo batch), never the batch size's

    def kwargs(self) -> dict:
        """The keywords of :func:`~robustctl.engine.simulate` (all but the seeds)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def settings(self) -> dict:
        """:meth:`kwargs` without plant, controller and x0 (for helpers that take those apart)."""
        kw = self.kwargs()
        for k in ("plant", "controller", "x0"):
            kw.pop(k)
        return kw

    def replace(self, **changes) -> "Setup":
        return dataclasses.replace(self, **changes)

    def simulate(self, *, seed: int = 0, seeds=None, N: int | None = None, **changes):
        """Run it (after ``changes``) and return the :class:`~robustctl.engine.result.SimResult`."""
        from ..engine import simulate
        if N is not None:
            from .._validate import positive_int
            from ..engine.rng import derive_seeds
            if seeds is not None:
                raise ParameterError("`N` and `seeds` both given. Fix: give N (seeds derived from seed) or seeds")
            seeds = derive_seeds(seed, positive_int("N", N))
        return simulate(**(self.replace(**changes) if changes else self).kwargs(), seed=seed, seeds=seeds)


def int_or_nan(value) -> int | float:
    """A whole number read from a run (a counter in a controller's state, a manifold index): an int, or
    NaN where the run failed or never got there and left it NaN."""
    v = float(value)
    return int(v) if math.isfinite(v) else float("nan")


def one_value(values: dict, name: str):
    """The one value of sweep variable ``name`` in a batch (``values`` as a :class:`SweepTarget`'s ``evaluate``
    gets it); a batch holding several is an error (the runner groups rows by a variable outside ``batch``)."""
    vals = set(np.asarray(values[name]).tolist())
    if len(vals) != 1:
        raise ValueError(f"one {name} per batch, got {sorted(vals)}")
    return vals.pop()


@contextlib.contextmanager
def nan_quiet():
    """Within: NumPy's warnings for a statistic of no samples (the mean of an empty slice, the minimum of
    an all-NaN one, 0 / 0) are not printed. The statistic is NaN, which the metrics report as it is and
    the claims judge (a failed criterion, or "not judged" with its reason)."""
    with warnings.catch_warnings(), np.errstate(invalid="ignore", divide="ignore"):
        for message in ("Mean of empty slice", "All-NaN slice encountered", "Degrees of freedom <= 0"):
            warnings.filterwarnings("ignore", message, RuntimeWarning)
        yield


def setups(built) -> dict:
    """A builder's result as a mapping name -> :class:`Setup` (a lone Setup is named ``main``)."""
    if isinstance(built, Setup):
        return {"main": built}
    if not isinstance(built, Mapping) or not all(isinstance(v, Setup) for v in built.values()):
        raise TypeError(f"a scenario's build gave {type(built).__name__}, not a Setup or a mapping name -> Setup. "
                        "Fix: return Setup(...) or {name: Setup(...)}")
    return dict(built)


@dataclass(frozen=True)
class Scenario:
    """A named, parameterised, reproducible experiment with claims judged from a table.

    A scenario module defines ``SCENARIO = Scenario(...)``; its default parameters are
    ``params/<name>.toml`` of ``package`` (their ``[claims]`` table judges the metrics ``run_fn``
    returns). :meth:`build` gives the closed loops it simulates as :class:`Setup` objects,
    :meth:`resolve` the parameters with overrides applied and checked, :meth:`run` runs and judges.

    Parameters
    ----------
    name : str
        The name ``robustctl run NAME`` takes.
    chapter : int
        The chapter it reproduces (0: none).
    title, summary : str
        One line each for ``robustctl list`` and the report.
    run_fn : Callable
        ``run_fn(params, seed) -> ScenarioOutput`` (metrics, figures, tables; never verdicts).
    quick : dict
        Overrides that shrink a large study for the test suite (same code path).
    sweep : SweepTarget, optional
        How ``robustctl sweep`` runs a batch of its samples (None: generated from ``builder``, if any).
    package : str
        The package whose ``params/<name>.toml`` holds the defaults and the claims.
    rules : Schema, optional
        The parameters' declared rules (:mod:`robustctl.studies.schema`).
    codegen : Callable, optional
        ``codegen(params) -> (controller, Ts[, nr])``: the law ``robustctl codegen NAME`` writes.
    builder : Callable, optional
        ``build(params) -> Setup | {name: Setup}``: the closed loops ``run_fn`` simulates.
    cost : float
        Rough CPU seconds of a cold full run [s] (only the order of ``reproduce --jobs`` uses it).
    """

    name: str
    chapter: int
    title: str
    summary: str
    run_fn: Callable[[dict, int], ScenarioOutput]
    #: overrides that shrink a large study for the test suite (same code path, fewer samples);
    #: ``robustctl reproduce`` and ``run`` use the full defaults
    quick: dict = field(default_factory=dict)
    #: how ``robustctl sweep`` runs one batch of this scenario's samples (None: not sweepable)
    sweep: "SweepTarget | None" = None
    #: the package whose ``params/<name>.toml`` holds the defaults and the ``[claims]`` table
    package: str = ""
    #: the parameters' declared rules (None: only the rules their defaults imply)
    rules: "Schema | None" = None
    #: ``codegen(params) -> (controller, Ts[, nr])``: the law ``robustctl codegen NAME`` generates (None: none)
    codegen: Callable | None = None
    #: ``build(params) -> Setup | {name: Setup}``: the closed loops ``run_fn`` simulates (None: none declared)
    builder: Callable | None = None
    #: rough CPU seconds of a cold full-size run (kernel compiles included); only the order of
    #: ``robustctl reproduce --jobs N`` uses it (the costliest start first)
    cost: float = 0.0

    def sweep_target(self) -> "SweepTarget | None":
        """What ``robustctl sweep`` runs: the declared ``sweep``, else a target generated from
        :meth:`build` (:func:`robustctl.sweeps.setups.setup_target`); None when neither exists."""
        if self.sweep is not None:
            return self.sweep
        if self.name not in _GENERATED:
            from ..sweeps.setups import setup_target
            _GENERATED[self.name] = setup_target(self) if self.builder is not None else None
        return _GENERATED[self.name]

    def build(self, params: dict | None = None):
        """The :class:`Setup` (or mapping name -> Setup) this scenario simulates with ``params``
        (resolved parameters; ``None``: the defaults). A scenario that only evaluates formulas
        gives ``{}``."""
        if self.builder is None:
            return {}
        return self.builder(self.resolve() if params is None else params)

    def _file(self) -> dict:
        if not self.package:
            raise ValueError(f"scenario {self.name!r} names no package. Fix: Scenario(..., package=\"mypkg\") "
                             f"with mypkg/params/{self.name}.toml")
        text = resources.files(self.package).joinpath("params", f"{self.name}.toml").read_text()
        return tomllib.loads(text)

    @property
    def schema(self) -> "Schema":
        from .schema import Schema
        return self.rules if self.rules is not None else Schema()

    def defaults(self) -> dict:
        """The parameters of ``params/<name>.toml`` (its ``[claims]`` table is not a parameter)."""
        params = self._file()
        params.pop("claims", None)
        return params

    def criteria(self):
        """The parsed ``[claims]`` table (:mod:`robustctl.studies.claims`); empty if the file has none."""
        from .claims import parse
        return parse(self.name, self._file().get("claims", {}))

    def execute(self, params: dict, seed: int) -> ScenarioOutput:
        """Run on resolved ``params`` and judge the metrics by the ``[claims]`` table: every verdict comes
        from a criterion in the table (a run function returns metrics, never verdicts of its own)."""
        from .claims import judge
        out = self.run_fn(params, seed)
        if out.claims:
            raise RuntimeError(f"scenario {self.name!r} returned claims of its own ({[c.name for c in out.claims]}): "
                               f"every claim must be in the [claims] table of params/{self.name}.toml")
        out.claims = judge(self.name, self.criteria(), out.metrics, params)
        return out

    def resolve(self, overrides: dict | None = None) -> dict:
        """Defaults with ``overrides`` ({"dotted.key": value}) applied, type-checked and validated
        against the scenario's declared schema (:mod:`robustctl.studies.schema`). An inline table
        (``known_sign = {b = 3.0}``) sets those keys of the table and keeps the others."""
        from . import schema
        if overrides is not None and not isinstance(overrides, dict):
            raise ParameterError(f"`overrides` = {overrides!r}: is not a dict. Fix: give {{\"key\": value}}")
        params = self.defaults()
        schema.remember_defaults(self.name, params)
        for key, value in (overrides or {}).items():
            if not isinstance(key, str) or not key:
                raise ParameterError(f"`{key!r}`: a parameter name must be a non-empty string. Fix: e.g. t_final")
            node, parts = params, key.split(".")
            for i, part in enumerate(parts):
                valid = sorted(k for k in node)
                choice(f"parameter of scenario {self.name!r}", ".".join(parts[:i] + [part]) if i else part,
                       [".".join(parts[:i] + [k]) if i else k for k in valid])
                if i < len(parts) - 1:
                    node = node[part]
                    if not isinstance(node, dict):
                        raise ParameterError(f"`{key}`: {'.'.join(parts[:i + 1])} is not a table. "
                                             "Fix: set it directly")
            node[parts[-1]] = _merge(self.name, key, node[parts[-1]], value)
        return schema.check(self.schema, params, self.name)

    def run(self, overrides: dict | None = None, seed: int = 0) -> ScenarioOutput:
        from .._validate import seed as check_seed
        s = check_seed("seed", seed)
        return self.execute(self.resolve(overrides), s)


#: sweep targets generated from a scenario's build, by scenario name
_GENERATED: dict = {}


def _merge(name, key, default, value):
    """``value`` over ``default``: a table updates the default table key by key (unknown keys refused)."""
    if isinstance(default, dict) and isinstance(value, dict):
        out = dict(default)
        for k, v in value.items():
            if k not in default:
                import difflib
                close = difflib.get_close_matches(k, list(default), n=1)
                raise ParameterError(f"`{key}.{k}` = {v!r}: table `{key}` of scenario {name!r} has no key {k!r}"
                                     + (f" (did you mean {close[0]!r}?)" if close else "")
                                     + f". Fix: use one of {', '.join(sorted(default))}")
            out[k] = _merge(name, f"{key}.{k}", default[k], v)
        return out
    return _coerce(key, default, value)


@dataclass(frozen=True)
class SweepTarget:
    """What a sweep may vary in a scenario and how one batch of samples is evaluated.

    ``variables`` maps each per-sample variable the scenario understands to its default
    (a callable of the resolved parameters); those in ``batch`` may differ within one kernel
    call (plant parameters), the others are constant per call (the runner groups rows by them,
    as it does for varied scenario parameters). ``evaluate(params, values, seeds)`` gets the
    resolved scenario parameters, one array per variable and the per-sample seeds, and returns
    ``(metrics, result)``: one array per name in ``metrics`` (``status`` holds engine
    :class:`~robustctl.engine.result.Status` codes) and the :class:`SimResult` (for decimated
    trajectories). ``checks`` maps a variable to its rule (a :mod:`~robustctl.studies.schema`
    rule: an enumeration, a range): a sweep validates every grid value and every distribution's
    support against it before anything runs.
    """

    variables: dict[str, Callable[[dict], Any]]
    batch: frozenset
    metrics: tuple[str, ...]
    evaluate: Callable
    checks: dict = field(default_factory=dict)


def _coerce(key, default, value):
    def kind(v):
        if isinstance(v, bool):
            return "boolean"
        if isinstance(v, (int, float)):
            return "number"
        if isinstance(v, str):
            return "string"
        if isinstance(v, list):
            return "list"
        return "table"
    if kind(default) != kind(value):
        raise ParameterError(f"`{key}` = {value!r}: is a {kind(value)}, expected a {kind(default)} like the default "
                             f"{default!r}. Fix: give a {kind(default)}")
    if kind(default) == "list" and default and value and kind(default[0]) != kind(value[0]):
        raise ParameterError(f"`{key}` = {value!r}: entries are {kind(value[0])}s, expected {kind(default[0])}s. "
                             f"Fix: give a list like {default!r}")
    if isinstance(default, float) and isinstance(value, int):
        return float(value)
    return value
