"""mkdocs hook and check: the API reference is complete. Every public class and function has a numpydoc
docstring of its own and is on one of the API pages (docs/api*.md, ``::: identifier`` blocks rendered by
mkdocstrings); what a user constructs or calls in the toolbox (``FULL``) documents every argument (numeric
ones with a unit in brackets), what it returns, an example, and its equation with the source; a base class
names its slots. ``mkdocs build`` logs each problem as a warning, so ``--strict`` fails on it;
tests/test_api_docs.py runs the same checks and the toolbox's examples.

The public API is the ``__all__`` of the package and of each subpackage, plus every class and function
defined in the modules of the component folders (``PUBLIC_FOLDERS``) and ``PUBLIC_MODULES`` (the
``__all__`` of a module that declares one) that is not a slot function or a function compiled into a
kernel (those are documented on their component class; a docstring inside one would be part of the
kernel's key). ``tests/test_docs_site.py`` builds the pages with ``mkdocs build --strict``.
"""
import dataclasses
import enum
import importlib
import inspect
import logging
import pkgutil
import re
import types
from pathlib import Path

import griffe
from numba.core.dispatcher import Dispatcher

import robustctl
from robustctl.component import Component

ROOT = Path(__file__).resolve().parents[2]
PAGES = sorted((ROOT / "docs").glob("api*.md"))

#: packages that are not the library's API: the dissertation and the gallery (scenario packages on top of it,
#: found through entry points) and the aliases of moved modules (docs/migration.md)
NOT_API = ("ton", "gallery", "scenarios", "report")
PACKAGES = ["robustctl"] + [f"robustctl.{m.name}" for m in pkgutil.iter_modules(robustctl.__path__)
                            if m.ispkg and not m.name.startswith("_") and m.name not in NOT_API]
PUBLIC_FOLDERS = ["actuators", "analysis", "continuous", "controllers", "disturbances", "estimators", "plants",
                  "references"]
PUBLIC_MODULES = ["robustctl.component", "robustctl.build", "robustctl.errors", "robustctl.sensor",
                  "robustctl.studies.base", "robustctl.studies.registry", "robustctl.sweeps.spec",
                  "robustctl.codegen.harness", "robustctl.engine.result", "robustctl.engine.simulate",
                  "robustctl.engine.stepping", "robustctl.codegen.sil"]

#: what a user constructs or calls in the toolbox: every section, every argument; True: it states its
#: equation (a Notes section) and its source (a References section)
FULL = {
    "robustctl.controllers.composed_smc.ComposedSMC": True,
    "robustctl.controllers.state_smc.StateSMC": True,
    "robustctl.controllers.state_smc.StateSMC.from_poles": True,
    "robustctl.controllers.hierarchical_smc.HierarchicalSMC": True,
    "robustctl.controllers.twisting.Twisting": True,
    "robustctl.controllers.adaptive_smc.AdaptiveSMC": True,
    "robustctl.controllers.adaptive_smc.adaptive_smc_bounds": True,
    "robustctl.controllers.adaptive_super_twisting.AdaptiveSuperTwisting": True,
    "robustctl.controllers.continuous_twisting.ContinuousTwisting": True,
    "robustctl.controllers.generalized_super_twisting.GeneralizedSuperTwisting": True,
    "robustctl.analysis.gsta_lyapunov.gsta_lyapunov": True,
    "robustctl.controllers.implicit_super_twisting.ImplicitSuperTwisting": True,
    "robustctl.estimators.implicit_levant.ImplicitLevantDifferentiator": True,
    "robustctl.controllers.nested_hosm.NestedHOSM": True,
    "robustctl.controllers.quasi_continuous.QuasiContinuousHOSM": True,
    "robustctl.controllers.observed.check_differentiation_order": True,
    "robustctl.controllers.discrete_smc.DiscreteSMC": True,
    "robustctl.controllers.event_triggered_smc.EventTriggeredSMC": True,
    "robustctl.controllers.event_triggered_smc.event_triggered_bounds": True,
    "robustctl.controllers.observed.observed": True,
    "robustctl.estimators.levant.LevantDifferentiator": True,
    "robustctl.estimators.high_gain.HighGainObserver": True,
    "robustctl.estimators.eso.ExtendedStateObserver": True,
    "robustctl.estimators.dob.DisturbanceObserver": True,
    "robustctl.continuous.ideal.simulate_ideal": True,
    "robustctl.references.set_point.SetPoint": True,
    "robustctl.references.ramp_sine.RampSine": True,
    "robustctl.references.ramp_sine.quadrotor_trajectory": True,
    "robustctl.references.reference_model.ReferenceModel": True,
    "robustctl.plants.lagged.lagged": True,
    "robustctl.analysis.sliding.equivalent_control": True,
    "robustctl.analysis.sliding.sliding_dynamics": True,
    "robustctl.analysis.sliding.filippov_velocity": True,
    "robustctl.analysis.sliding.reversal_overshoot": True,
    "robustctl.analysis.sliding.sign_law_band": True,
    "robustctl.analysis.srsmc_condition.check_condition": True,
    "robustctl.analysis.srsmc_condition.sampling_check": True,
    "robustctl.analysis.srsmc_condition.recapture_check": True,
    "robustctl.analysis.limit_cycle.relay_df": True,
    "robustctl.analysis.limit_cycle.saturation_df": True,
    "robustctl.analysis.limit_cycle.super_twisting_df": True,
    "robustctl.analysis.limit_cycle.lprs": True,
    "robustctl.analysis.limit_cycle.relay_lprs": True,
    "robustctl.analysis.sta_gain.check_super_twisting": True,
    "robustctl.analysis.sta_gain.check_unit_vector_sta": True,
    "robustctl.controllers.unit_vector_sta.UnitVectorSTA": True,
    "robustctl.controllers.integral_smc.IntegralSMC": True,
    "robustctl.sweeps.spec.parse_sweep": False,
    "robustctl.studies.registry.get": False,
    "robustctl.studies.registry.names": False,
    "robustctl.engine.simulate.simulate": False,
}
#: base classes: their docstring states the contract, naming every slot a subclass fills
BASES = ["robustctl.plants.base.Plant", "robustctl.controllers.base.Controller",
         "robustctl.references.base.Reference", "robustctl.disturbances.base.Disturbance",
         "robustctl.actuators.base.Actuator", "robustctl.estimators.base.Estimator",
         "robustctl.component.Component"]


def _pyfunc(o):
    if isinstance(o, (staticmethod, classmethod)):
        o = o.__func__
    if isinstance(o, Dispatcher):
        o = o.py_func
    return o if isinstance(o, types.FunctionType) else None


def _codes(code):
    yield code
    for k in code.co_consts:
        if isinstance(k, types.CodeType):
            yield from _codes(k)


def _modules():
    mods = []
    for folder in PUBLIC_FOLDERS:
        pkg = importlib.import_module(f"robustctl.{folder}")
        mods += [importlib.import_module(f"{pkg.__name__}.{m.name}") for m in pkgutil.iter_modules(pkg.__path__)
                 if not m.name.startswith("_")]
    return mods + [importlib.import_module(m) for m in PUBLIC_MODULES]


def _compiled(mods) -> set[int]:
    """ids of the slot functions of every component class in ``mods`` and of everything they call; and of
    any function with a slot's argument list (slots bound at run time, as ``observed`` and ``lagged`` do)."""
    todo, shapes = [], set()
    for m in mods:
        for o in vars(m).values():
            if isinstance(o, type) and issubclass(o, Component):
                for s in o.slots:
                    try:
                        f = _pyfunc(o.slot_function(s))
                    except (AttributeError, NotImplementedError):     # a base class declares no function
                        continue
                    todo.append(f)
                    if f is not None:
                        shapes.add(f.__code__.co_argcount)
    signatures = {tuple(_pyfunc(f).__code__.co_varnames[:_pyfunc(f).__code__.co_argcount])[:3] for f in todo if _pyfunc(f)}
    seen: set[int] = set()
    while todo:
        f = todo.pop()
        if f is None or id(f) in seen:
            continue
        seen.add(id(f))
        for code in _codes(f.__code__):
            for name in code.co_names:
                g = _pyfunc(f.__globals__.get(name))
                if g is not None:
                    todo.append(g)
    for m in mods:
        for o in vars(m).values():
            f = _pyfunc(o)
            if f is not None and f.__module__ == m.__name__:
                c = f.__code__
                if c.co_argcount in shapes and tuple(c.co_varnames[:c.co_argcount])[:3] in signatures:
                    seen.add(id(f))
    return seen


def _defined(m, compiled):
    return [k for k, v in vars(m).items() if not k.startswith("_") and getattr(v, "__module__", None) == m.__name__
            and (isinstance(v, type) or _pyfunc(v) is not None) and id(_pyfunc(v) or v) not in compiled]


def public_api() -> dict[str, object]:
    """{'module.name': object} of every public class and function (one entry per object)."""
    mods = _modules()
    compiled = _compiled(mods)
    out, seen = {}, set()
    for name in PACKAGES + [m.__name__ for m in mods]:
        m = importlib.import_module(name)
        names = list(m.__all__) if hasattr(m, "__all__") else _defined(m, compiled)
        for k in names:
            obj = getattr(m, k)
            if not (isinstance(obj, type) or callable(obj)) or id(obj) in seen:
                continue
            seen.add(id(obj))
            home = getattr(obj, "__module__", name) or name
            out[f"{home}.{getattr(obj, '__qualname__', k)}" if home.startswith("robustctl") else f"{name}.{k}"] = obj
    return out


def own_doc(obj) -> str | None:
    """The object's own docstring (not inherited, not the signature dataclasses writes in when there is none)."""
    if isinstance(obj, type):
        doc = obj.__dict__.get("__doc__")
        if doc and dataclasses.is_dataclass(obj) and doc.startswith(obj.__name__ + "("):
            return None
        if doc and issubclass(obj, enum.Enum) and doc in ("An enumeration.", enum.IntEnum.__doc__):
            return None
        return inspect.cleandoc(doc) if doc else None
    doc = getattr(_pyfunc(obj) or obj, "__doc__", None)
    return inspect.cleandoc(doc) if doc else None


def sections(doc: str, where: str):
    """griffe's numpydoc sections of ``doc`` and the warnings it logged while parsing (collected here, not
    printed: mkdocs would count them as warnings of the build)."""
    records = []
    mine = logging.getLogger("api_check.griffe")
    mine.propagate = False
    handler = logging.Handler()
    handler.emit = records.append
    mine.handlers = [handler]
    kept = griffe.logger._logger
    griffe.logger._logger = mine
    try:
        parsed = griffe.Docstring(doc, parser="numpy").parse()
    finally:
        griffe.logger._logger = kept
    warns = [r.getMessage() for r in records if "No types or annotations" not in r.getMessage()]
    return parsed, [f"{where}: {w}" for w in warns]


def _resolve(path: str):
    parts = path.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for p in parts[i:]:
            obj = getattr(obj, p)
        return obj
    raise ImportError(path)


def listed() -> dict[int, str]:
    """id(object) -> the page listing it: every ``::: identifier`` of the API pages (a module's members:
    its ``members`` option, else all its public names; a class's methods come with it)."""
    mods = _modules()
    compiled = _compiled(mods)
    out = {}
    for page in PAGES:
        text = page.read_text()
        for m in re.finditer(r"^::: ([\w.]+)\n((?:    .*\n)*)", text, flags=re.M):
            obj = _resolve(m.group(1))
            out[id(obj)] = page.name
            if isinstance(obj, types.ModuleType):
                members = re.search(r"members: \[([^\]]*)\]", m.group(2))
                names = ([x.strip() for x in members.group(1).split(",")] if members else
                         (obj.__all__ if hasattr(obj, "__all__") else _defined(obj, compiled)))
                for k in names:
                    out[id(getattr(obj, k))] = page.name
            elif isinstance(obj, type):
                for v in vars(obj).values():
                    out[id(_pyfunc(v) or v)] = page.name
    return out


def _arguments(obj):
    """The arguments a user gives: a dataclass's init fields, a function's parameters (not self/cls)."""
    if isinstance(obj, type) and dataclasses.is_dataclass(obj):
        return [(f.name, f.type) for f in dataclasses.fields(obj) if f.init]
    f = _pyfunc(obj) or obj
    sig = inspect.signature(f)
    return [(p.name, p.annotation) for p in sig.parameters.values()
            if p.name not in ("self", "cls") and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]


def _numeric(annotation) -> bool:
    text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", repr(annotation))
    return bool(re.match(r"^(float|Vec|Mat)\b", str(text)))


def docstring_problems() -> list[str]:
    """Public names without a docstring of their own, and what griffe's numpydoc parser warns about."""
    out = []
    for name, obj in public_api().items():
        doc = own_doc(obj)
        out += [f"{name}: no docstring of its own"] if not doc else sections(doc, name)[1]
    return out


def listing_problems() -> list[str]:
    """Public names on no API page."""
    pages = listed()
    return [f"{name}: on no API page (docs/api*.md)" for name, obj in public_api().items()
            if id(_pyfunc(obj) or obj) not in pages and id(obj) not in pages]


def full_problems(name: str) -> list[str]:
    """What the toolbox name's docstring lacks: a section, an argument, a unit."""
    obj = _resolve(name)
    doc = own_doc(obj)
    if not doc:
        return [f"{name}: no docstring"]
    parsed, out = sections(doc, name)
    kinds = {s.kind.value: s for s in parsed}
    titles = {s.title for s in parsed if s.kind.value == "admonition"}
    args = _arguments(obj)
    if args and "parameters" not in kinds:
        out.append(f"{name}: no Parameters section")
    elif args:
        documented = {p.name: p for p in kinds["parameters"].value}
        for given in list(documented):                               # "beta, gamma : float" names two
            for part in given.split(","):
                documented[part.strip()] = documented[given]
        undocumented = [a for a, _ in args if a not in documented]
        if undocumented:
            out.append(f"{name}: arguments not in Parameters: {undocumented}")
        unitless = [a for a, t in args if a in documented and _numeric(t) and "[" not in documented[a].description]
        if unitless:
            out.append(f"{name}: numeric arguments without a [unit] ([-]: none): {unitless}")
    if not isinstance(obj, type) and "returns" not in kinds and "yields" not in kinds:
        out.append(f"{name}: no Returns section")
    if "examples" not in kinds:
        out.append(f"{name}: no Examples section")
    if FULL[name] and "Notes" not in titles:
        out.append(f"{name}: no Notes section (the equation)")
    if FULL[name] and "References" not in titles:
        out.append(f"{name}: no References section (the source of the equation)")
    return out


def base_problems(name: str) -> list[str]:
    """A base class's docstring must state the contract, naming every slot."""
    cls = _resolve(name)
    doc = own_doc(cls) or ""
    if len(doc.splitlines()) <= 3:
        return [f"{name}: a base class's docstring states the contract"]
    missing = [s for s in cls.slots if f"``{s}" not in doc and f"`{s}" not in doc]
    return [f"{name}: its docstring does not name the slots {missing}"] if missing else []


def problems() -> list[str]:
    return (docstring_problems() + listing_problems() + [p for n in FULL for p in full_problems(n)]
            + [p for n in BASES for p in base_problems(n)])


def on_post_build(config):
    log = logging.getLogger("mkdocs.hooks.api_check")
    for p in problems():
        log.warning(f"API reference: {p}")
