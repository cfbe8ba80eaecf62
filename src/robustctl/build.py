"""Components named by import path and configured from tables (the CLI, sweep files, your scripts).

    from robustctl.build import load, configure
    cls = load("mypkg.laws:SuperTwisting", kind=rc.Controller)    # the class, checked to be a Controller
    law = configure(cls, {"k1": 40.0})                             # the defaults with k1 replaced
    law = configure(RiseQuadrotor(), {"nominal.m": 0.5})           # a dotted key reaches a nested Params

A value may be given by a dotted key (``"nominal.m"``) or as a nested table
(``{"nominal": {"m": 0.5}}``); every key must be a field of the dataclass (a misspelt one is an
error listing the valid fields); TOML lists become tuples (vectors, matrices). The component's
own checks (shapes, ranges) run on construction.
"""
from __future__ import annotations

import dataclasses
import importlib
import os
import sys

from ._validate import choice
from .errors import ParameterError

__all__ = ["load", "configure", "nest", "flatten"]


def load(path: str, *, kind: type | None = None, what: str = "component", search=()):
    """The object ``path`` = ``"package.module:Name"`` names (``Name`` may be dotted: ``Outer.Inner``).

    ``kind``: a class the object must be a subclass of (``rc.Plant``, ``rc.Controller``...). A module
    that is not importable is also looked for in the current folder and in the folders ``search``
    (e.g. the folder of the sweep file that names it), as ``python -m`` would.
    """
    if not isinstance(path, str) or ":" not in path or not all(path.split(":", 1)):
        raise ParameterError(f"`{what}` = {path!r}: not an import path. Fix: write MODULE:CLASS, "
                             f"e.g. \"mypkg.laws:SuperTwisting\" (MODULE importable from the current folder or "
                             f"PYTHONPATH)")
    mod_name, attr = path.split(":", 1)
    try:
        obj = _import(mod_name, search)
    except ModuleNotFoundError as e:
        raise ParameterError(f"`{what}` = {path!r}: module {e.name!r} is not found. Fix: check the spelling, or put "
                             f"the folder holding {mod_name.split('.')[0]!r} on PYTHONPATH (or run from it)") from None
    for part in attr.split("."):
        if not hasattr(obj, part):
            names = [n for n in dir(obj) if not n.startswith("_")]
            choice(f"name in {mod_name!r} ({what} = {path!r})", part, names)
        obj = getattr(obj, part)
    if kind is not None and not (isinstance(obj, type) and issubclass(obj, kind)):
        raise ParameterError(f"`{what}` = {path!r}: {obj!r} is not a {kind.__name__} class. Fix: name a subclass "
                             f"of robustctl.{kind.__name__}")
    return obj


def _import(mod_name: str, search=()):
    """Import ``mod_name``; a package in the current folder (or one of ``search``) is found as ``python -m``
    would find it."""
    try:
        return importlib.import_module(mod_name)
    except ModuleNotFoundError as e:
        top = mod_name.split(".")[0]
        if e.name != top:
            raise
        for folder in (os.getcwd(), *search):
            folder = os.path.abspath(folder)
            if folder not in sys.path and (os.path.isdir(os.path.join(folder, top))
                                           or os.path.isfile(os.path.join(folder, top + ".py"))):
                sys.path.append(folder)
                return importlib.import_module(mod_name)
        raise


def nest(values: dict | None) -> dict:
    """Dotted keys (``"nominal.m"``) as nested tables; a key given twice (both ways) is an error."""
    out: dict = {}
    for key, v in (values or {}).items():
        parts = str(key).split(".")
        node = out
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ParameterError(f"`{key}`: {p!r} is given a value and a table. Fix: give one of them")
        if isinstance(v, dict):
            v = nest(v)
            if isinstance(node.get(parts[-1]), dict):
                _merge(node[parts[-1]], v, str(key))
                continue
        if parts[-1] in node:
            raise ParameterError(f"`{key}` is given twice. Fix: give it once")
        node[parts[-1]] = v
    return out


def flatten(table: dict, prefix: str = "") -> dict:
    """Nested tables as dotted keys (``{"nominal": {"m": 1}}`` -> ``{"nominal.m": 1}``): the inverse of :func:`nest`."""
    out = {}
    for k, v in table.items():
        if isinstance(v, dict):
            out.update(flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _merge(dst: dict, src: dict, where: str) -> None:
    for k, v in src.items():
        if isinstance(v, dict) and isinstance(dst.get(k), dict):
            _merge(dst[k], v, f"{where}.{k}")
        elif k in dst:
            raise ParameterError(f"`{where}.{k}` is given twice. Fix: give it once")
        else:
            dst[k] = v


def _tuples(v):
    if isinstance(v, list):
        return tuple(_tuples(e) for e in v)
    return v


def _default(cls, f: dataclasses.Field):
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def configure(target, values: dict | None = None, *, where: str | None = None):
    """An instance of ``target`` (a dataclass class, or an instance whose values are the starting point)
    with ``values`` (dotted keys or nested tables) replacing its fields."""
    cls = target if isinstance(target, type) else type(target)
    base = None if isinstance(target, type) else target
    if not dataclasses.is_dataclass(cls):
        raise ParameterError(f"{cls.__name__} is not a dataclass: its parameters cannot be set by name. Fix: declare "
                             "it as a @dataclass(frozen=True) subclass of a robustctl component")
    return _apply(cls, base, nest(values), where or cls.__name__)


def _apply(cls, base, tree: dict, where: str):
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init and not f.name.startswith("_")}
    kw = {}
    for name, v in tree.items():
        choice(f"field of {where}", name, list(fields))
        cur = getattr(base, name) if base is not None else _default(cls, fields[name])
        if isinstance(v, dict) and cur is not dataclasses.MISSING and dataclasses.is_dataclass(cur) \
                and not isinstance(cur, type):
            kw[name] = _apply(type(cur), cur, v, f"{where}.{name}")
        else:
            kw[name] = _tuples(v)
    if base is None:
        return cls(**kw)
    return dataclasses.replace(base, **kw) if kw else base
