"""The objective language of a tuning: statistics of a sweep's metrics over one candidate's draws.

An objective is an arithmetic expression of *statistics*, each a function of one metric over the
candidate's samples::

    objective = "p95(settle) + 0.05 * mean(iae)"
    constraints = ["max(peak_u) <= 38", "rate(success) >= 0.95"]

=====================  =========================================================================
statistic              value over the N samples of one candidate
=====================  =========================================================================
``mean(m)``            the mean of metric ``m``
``median(m)``          the median (``p50``)
``pNN(m)``             the NN-th percentile, NN in 1..99 (``p95(settle)``), linear interpolation
``max(m)``, ``min(m)`` the largest / smallest value
``std(m)``             the standard deviation (population, ddof = 0)
``rate(m)``            the fraction of samples where ``m`` is true (non-zero and finite)
=====================  =========================================================================

A metric that is NaN for a sample (a run that diverged, a settling time that never came) counts
as the worst value there is, ``+inf``, in every statistic but ``rate`` (where it counts as false):
``p95(settle)`` is finite only when at least 95 % of the samples settle, and ``mean(iae)`` is
finite only when every sample finishes. Lower is better for the objective; a constraint is
``STAT OP NUMBER`` with ``OP`` one of ``<=``, ``<``, ``>=``, ``>``.

The expression is parsed with :mod:`ast` into a fixed set of nodes (numbers, ``+ - * /``, unary
minus, the statistics above): nothing is evaluated as Python.
"""
from __future__ import annotations

import ast
import difflib
import math
import re
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError

STATS = ("mean", "median", "max", "min", "std", "rate")
_PCT = re.compile(r"^p([1-9][0-9]?)$")
_OPS = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide}
_CMP = {ast.LtE: "<=", ast.Lt: "<", ast.GtE: ">=", ast.Gt: ">"}


def _stat_value(name: str, v: np.ndarray) -> float:
    """Statistic ``name`` of the values ``v`` (NaN as +inf, or as false for ``rate``)."""
    v = np.asarray(v, dtype=float)
    if not v.size:
        return math.nan
    if name == "rate":
        return float(np.mean(np.isfinite(v) & (v != 0)))
    w = np.sort(np.where(np.isnan(v), np.inf, v))
    if name in ("mean", "std"):
        return (float(np.mean(w)) if name == "mean" else float(np.std(w))) if np.isfinite(w[-1]) else math.inf
    if name in ("max", "min"):
        return float(w[-1] if name == "max" else w[0])
    q = 50.0 if name == "median" else float(_PCT.match(name).group(1))
    pos = q / 100.0 * (w.size - 1)          # numpy's "linear" percentile; inf where it leans on an inf
    lo, frac = int(math.floor(pos)), pos - math.floor(pos)
    if frac == 0.0 or not np.isfinite(w[lo + 1]):
        return float(w[lo]) if frac == 0.0 else math.inf
    return float(w[lo] + frac * (w[lo + 1] - w[lo]))


@dataclass(frozen=True)
class Expr:
    """A parsed objective: ``value(metrics)`` for one candidate; ``metrics`` names what it reads."""

    text: str
    tree: ast.AST
    metrics: tuple

    def value(self, table: dict) -> float:
        """The expression over ``table`` (metric name -> per-sample values of one candidate)."""
        with np.errstate(all="ignore"):
            return float(_eval(self.tree, table))


@dataclass(frozen=True)
class Constraint:
    """``stat OP bound``; :meth:`violation` is 0 when it holds, else how far it misses (>= 0)."""

    text: str
    lhs: Expr
    op: str
    bound: float

    def value(self, table: dict) -> float:
        return self.lhs.value(table)

    def violation(self, value: float) -> float:
        if math.isnan(value):
            return math.inf
        miss = value - self.bound if self.op in ("<=", "<") else self.bound - value
        strict = self.op in ("<", ">")
        if miss < 0 or (miss == 0 and not strict):
            return 0.0
        return math.inf if math.isinf(miss) else (miss if miss > 0 else 1e-300)

    def holds(self, value: float) -> bool:
        return self.violation(value) == 0.0


def _eval(node, table):
    if isinstance(node, ast.Constant):
        return float(node.value)
    if isinstance(node, ast.UnaryOp):
        return -_eval(node.operand, table)
    if isinstance(node, ast.BinOp):
        return _OPS[type(node.op)](_eval(node.left, table), _eval(node.right, table))
    return _stat_value(node.func.id, table[node.args[0].id])


def _check(node, where: str, text: str, metrics: list, known) -> None:
    """Only numbers, + - * /, unary minus and STAT(metric) calls; metric names from ``known``."""
    def bad(what, fix):
        raise ParameterError(f"`{where}` = {text!r}: {what}. Fix: {fix}")
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            bad(f"{node.value!r} is not a number", "use numbers, + - * / and statistics such as p95(settle)")
        if not math.isfinite(node.value):
            bad(f"the number {node.value!r} is not finite (every candidate would score it)", "use a finite number")
        return
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        return _check(node.operand, where, text, metrics, known)
    if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
        if isinstance(node.op, ast.Div) and isinstance(node.right, ast.Constant) and node.right.value == 0:
            bad("a division by zero (every candidate would score inf)", "divide by a non-zero number")
        _check(node.left, where, text, metrics, known)
        return _check(node.right, where, text, metrics, known)
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        name = node.func.id
        if name not in STATS and not _PCT.match(name):
            bad(f"{name!r} is not a statistic", f"use one of {', '.join(STATS)} or pNN (p95, p50, ...)")
        if len(node.args) != 1 or node.keywords or not isinstance(node.args[0], ast.Name):
            bad(f"{name}(...) takes one metric name", f"write e.g. {name}(settle)")
        m = node.args[0].id
        if m not in known:
            close = difflib.get_close_matches(m, known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            bad(f"{m!r} is not a metric of this target{hint}", f"use one of {', '.join(known)}")
        if m == "status":
            bad("status is a label, not a number", "use rate(success) for the fraction of good runs")
        metrics.append(m)
        return
    if isinstance(node, ast.Name):
        bad(f"{node.id!r} alone is not a statistic", f"wrap the metric in a statistic, e.g. mean({node.id})")
    bad(f"{ast.unparse(node)!r} is not allowed", "use numbers, + - * / and statistics such as p95(settle)")


def _parse_tree(text, where: str):
    if not isinstance(text, str) or not text.strip():
        raise ParameterError(f"`{where}` = {text!r}: is not an expression. Fix: write e.g. \"p95(settle) + "
                             "0.1 * mean(iae)\"")
    try:
        return ast.parse(text.strip(), mode="eval").body
    except SyntaxError as e:
        raise ParameterError(f"`{where}` = {text!r}: is not a valid expression ({e.msg}). "
                             "Fix: write e.g. \"p95(settle) + 0.1 * mean(iae)\"") from None


def parse_objective(text, known, where: str = "tune.objective") -> Expr:
    """``text`` as an :class:`Expr` over the metrics ``known``; an error names the part and the fix."""
    tree = _parse_tree(text, where)
    used: list = []
    _check(tree, where, text, used, tuple(known))
    if not used:
        raise ParameterError(f"`{where}` = {text!r}: uses no metric, so every candidate scores the same. Fix: write it "
                             f"of statistics of metrics, e.g. mean(iae) or p95(settle)")
    return Expr(text.strip(), tree, tuple(dict.fromkeys(used)))


def parse_constraint(text, known, where: str) -> Constraint:
    """``"STAT OP NUMBER"`` (``max(peak_u) <= 38``) as a :class:`Constraint`."""
    tree = _parse_tree(text, where)
    if not (isinstance(tree, ast.Compare) and len(tree.ops) == 1 and type(tree.ops[0]) in _CMP):
        raise ParameterError(f"`{where}` = {text!r}: is not a comparison. Fix: write e.g. \"max(peak_u) <= 38\" "
                             "(one of <=, <, >=, >)")
    rhs = tree.comparators[0]
    try:
        bound = float(ast.literal_eval(rhs))
    except (ValueError, TypeError, SyntaxError):
        raise ParameterError(f"`{where}` = {text!r}: the right side {ast.unparse(rhs)!r} is not a number. "
                             "Fix: put the statistic on the left and a number on the right") from None
    if not math.isfinite(bound):
        raise ParameterError(f"`{where}` = {text!r}: the bound is not finite. Fix: give a finite number")
    used: list = []
    _check(tree.left, where, text, used, tuple(known))
    lhs = Expr(ast.unparse(tree.left), tree.left, tuple(dict.fromkeys(used)))
    return Constraint(text.strip(), lhs, _CMP[type(tree.ops[0])], bound)


#: the fitness of a candidate whose objective is not finite (never better than a finite one)
INFEASIBLE = 1e12
#: the weight of a constraint's violation against the objective
PENALTY = 1e6


def fitness(objective: float, violations) -> float:
    """What the optimiser minimises: the objective, plus PENALTY per unit of violation; a
    non-finite objective or violation ranks below every finite one, ordered by how much is infinite."""
    v = [float(x) for x in violations]
    bad = sum(math.isinf(x) for x in v) + (not math.isfinite(objective))
    if bad:
        return INFEASIBLE * (1 + bad) + sum(x for x in v if math.isfinite(x)) * PENALTY
    return objective + PENALTY * sum(v)
