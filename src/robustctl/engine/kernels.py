"""Build, cache and load compiled kernels: a template module with its slots bound to component functions.

A *template* is an ordinary module (:mod:`.loop`, :mod:`.calls`) that names its slots in
``SLOTS`` and the functions to compile in ``JIT``. :func:`build` links the slot functions by
identity (:class:`.linker.Linker`: fresh copies of them and of everything they call), then

* if every linked function lives in an importable module, writes the template, with its slot
  block replaced by the bindings, to ``$ROBUSTCTL_CACHE_DIR/kernels/<template>-<key>/kernel.py``
  (default ``~/.cache/robustctl``) and compiles it with numba's on-disk cache, so a new process
  loads the machine code instead of compiling. The key covers the whole call graph, compile-time
  globals and library versions, so an edited helper in any file gets a new kernel, never a stale one;
* otherwise (``__main__``, a notebook cell, stdin, a closure) or when the cache folder is not
  writable, builds it in memory: compiled once per process, no file written. A write into the
  cache that fails later (a full disk, a quota, a file system gone read-only) does the same, with a
  :class:`CacheWarning`: the kernel compiled is used, and this process builds in memory from then on.

The engine's own functions that kernels call (the arithmetic cos/sin/log, the noise generator, the
blocked loop's helpers: ``linker.ENGINE_MODULES``) are not copied into each kernel: one set of copies per
process is shared by every kernel and cached on its own in ``kernels/engine-<key>/`` (the key covers
those modules' sources), so a new plant/law pair compiles only its own functions and its loop.

Each cache folder has a ``manifest.json`` with the checksum of every file numba wrote; a folder
whose files do not match (truncated, corrupted, foreign) is rebuilt with a warning, and an error
while loading a cached kernel does the same. Each holds the marker ``.robustctl``
(:func:`robustctl._fs.write_marker`); :func:`clear_cache` removes only folders that carry it (or
robustctl's layout of a version before it: a ``<template>-<key>`` folder whose ``info.json`` names
its template) and hold nothing else, and leaves a folder another process holds the lock of (one
compiling into it). A process whose folder is removed between its steps makes it again. A component function numba cannot compile is
reported as :class:`KernelBuildError` naming the component, the function and what to change.
"""
from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import re
import shutil
import sys
import tempfile
import time
import types
import warnings
from pathlib import Path

import numba
from numba.core.errors import NumbaError

from .._fs import MARKER, read_marker, write_marker
from ..errors import RobustCtlError
from .contract import BY_TEMPLATE, TEMPLATE, TEMPLATE_OF, numba_types
from .linker import ENGINE_MODULES, KernelBuildError, Linker, _globals_used, python_function, versions

__all__ = ["build", "cache_root", "cache_info", "clear_cache", "component_calls", "KernelBuildError",
           "CacheWarning", "BlockedFallback"]

_BEGIN, _END = "# <slots>", "# </slots>"


class CacheWarning(RobustCtlError, RuntimeWarning):
    """The kernel cache could not be used as it was (rebuilt or bypassed); results are unaffected."""


class BlockedFallback(RobustCtlError, RuntimeWarning):
    """A combination the blocked kernel cannot be generated for runs on the scalar kernel (said once)."""


def cache_root() -> Path:
    root = os.environ.get("ROBUSTCTL_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "robustctl")
    return Path(root) / "kernels"


_WRITABLE: dict[str, bool] = {}


def _writable(root: Path) -> bool:
    key = str(root)
    if key not in _WRITABLE:
        try:
            root.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryFile(dir=root):
                pass
            _WRITABLE[key] = True
        except OSError as e:
            warnings.warn(f"the kernel cache {root} is not writable ({e.strerror or e}); compiling in memory "
                          f"(every new process compiles again). Fix: set ROBUSTCTL_CACHE_DIR to a writable "
                          f"folder.", CacheWarning, stacklevel=4)
            _WRITABLE[key] = False
    return _WRITABLE[key]


def _cache_unusable(root: Path, e: OSError) -> None:
    """A write into the cache ``root`` failed (a full disk, a quota, a file system gone read-only): this
    process builds kernels in memory from now on; said once per root."""
    if _WRITABLE.get(str(root)) is not False:
        warnings.warn(f"the kernel cache {root} cannot be written ({e.strerror or e}); compiling in memory "
                      f"(every new process compiles again). Fix: free some disk space (or quota), or set "
                      f"ROBUSTCTL_CACHE_DIR to a writable folder on another disk.", CacheWarning, stacklevel=4)
    _WRITABLE[str(root)] = False


class Kernel:
    """A built template: its compiled functions as attributes, plus how it was built."""

    def __init__(self, name: str, template, ns: dict, folder: Path | None, descriptions: dict, bound: dict,
                 originals: dict, generated=None):
        self.name, self.template, self.folder = name, template, folder
        self.descriptions, self.bound, self.originals = descriptions, bound, originals
        self.generated = generated
        self._ns = ns
        self._ready: dict = {}
        for fn in template.JIT:
            setattr(self, fn, ns[fn])

    def prepare(self, fn: str, *args):
        """The compiled function ``fn`` for these argument types (compiled or loaded once, checked)."""
        disp = self._ns[fn]
        sig = tuple(numba.typeof(a) for a in args)
        got = self._ready.get((fn, sig))
        if got is not None:
            return got
        with self._locked():
            try:
                entry = self._compile(fn, sig, args)
            except OSError as e:                   # writing the cache files failed: the disk, not the kernel
                if self.folder is None:
                    raise
                entry = self._off_disk(fn, sig, e)
        # the compiled entry point itself: no type dispatch per call (about 0.8 us saved on a structured
        # argument), so callers pass exactly these types (the step API checks y and r first)
        self._ready[(fn, sig)] = entry
        return entry

    def _compile(self, fn: str, sig: tuple, args):
        disp = self._ns[fn]
        try:
            entry = disp.compile(sig)              # numba returns the compiled entry point
        except (KernelBuildError, OSError):
            raise
        except Exception as e:
            culprit = _diagnose(self, fn, args, e)      # a component function that does not compile?
            if culprit is not None or self.folder is None:
                if self.folder is not None:
                    with contextlib.suppress(OSError):
                        _write_manifest(self.folder)   # what numba did write is sound
                raise (culprit or _kernel_error(self, e)) from None
            # otherwise a cache file numba could not read: rebuild it once
            warnings.warn(f"the cached kernel {self.folder.name} could not be loaded ({type(e).__name__}: "
                          f"{e}); rebuilding it", CacheWarning, stacklevel=4)
            _wipe(self.folder)
            self._reload()
            disp = self._ns[fn]
            try:
                entry = disp.compile(sig)          # numba returns the compiled entry point
            except OSError:
                raise
            except Exception as e2:
                raise _kernel_error(self, e2) from None
        if self.folder is not None:
            _write_manifest(self.folder)
        return entry

    def _off_disk(self, fn: str, sig: tuple, e: OSError):
        """After a failed write into the cache: the entry compiled in memory, and this kernel's functions
        rebuilt to compile in memory from now on (with a :class:`CacheWarning`, once)."""
        _cache_unusable(self.folder.parent, e)
        done = self._ns[fn].overloads.get(tuple(sig))   # numba compiles, then saves: only saving failed
        self.folder = None
        self._reload()                                  # in memory: the cache is marked unwritable
        return done.entry_point if done is not None else self._ns[fn].compile(sig)

    def _reload(self):
        fresh = build(self.template, self.originals, self.descriptions, generated=self.generated, _force=True)
        self._ns = fresh._ns
        for f in self.template.JIT:
            setattr(self, f, self._ns[f])

    def _locked(self):
        return _folder_lock(self.folder)


_HELD: dict[str, int] = {}


@contextlib.contextmanager
def _folder_lock(folder: Path | None):
    """An exclusive lock on a kernel folder across processes (re-entrant within one process). A folder
    that is not there (removed by a `cache clear` of another process) is made again, with its marker;
    one whose lock file cannot be made (a full or read-only disk) is used unlocked: the writes that
    follow fail and fall back to memory."""
    if folder is None:
        yield
        return
    key = str(folder)
    if _HELD.get(key):
        _HELD[key] += 1
        try:
            yield
        finally:
            _HELD[key] -= 1
        return
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fh = open(folder / ".lock", "a+")
    except OSError:
        yield
        return
    with fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        _HELD[key] = 1
        try:
            if not (folder / MARKER).exists():
                with contextlib.suppress(OSError):
                    write_marker(folder, "engine" if folder.name.startswith("engine-") else "kernel")
            yield
        finally:
            _HELD[key] = 0
            fcntl.flock(fh, fcntl.LOCK_UN)


_BUILT: dict[str, Kernel] = {}
#: (template, ((slot, function object), ...)) -> kernel: the functions are held, so identities stay unique.
#: Like numba, a kernel sees the globals its functions read as they were when it was built.
_BY_IDENTITY: dict[tuple, Kernel] = {}


def _text(template, bound: dict, key: str, generated=None) -> str:
    src = Path(template.__file__).read_text()
    a, b = src.index(_BEGIN), src.index(_END) + len(_END)
    lines = [f"# bound by robustctl.engine.kernels (key {key})"]
    for s in template.SLOTS:
        if s in bound:
            lines.append(f"{s} = __rc_slots__[{s!r}]")   # no description: a subclass shares the same kernel
        else:
            lines.append(f"{s} = None   # not bound")
    if generated is not None:
        text, glob = generated
        lines.append("# generated by robustctl.engine.lanes from the component functions")
        lines += [f"{g} = __rc_globals__[{g!r}]   # {_short_repr(v)}" for g, v in sorted(glob.items())]
        lines.append(text)
    head = f"# generated from {template.__name__} by robustctl: do not edit (the source is {template.__name__})\n"
    return head + src[:a] + "\n".join(lines) + src[b:]


def _short_repr(v) -> str:
    r = repr(v).replace("\n", " ")
    return r if " at 0x" not in r and len(r) < 80 else type(v).__qualname__


def build(template, slots: dict, descriptions: dict | None = None, *, generated=None,
          _force: bool = False) -> Kernel:
    """Compile ``template`` with ``slots`` ({slot name: function}) bound; one build per key and process.

    ``generated``: (source, globals) of functions written into the template's slot block (the lane
    functions of :mod:`.lanes`); every slot function given is linked, so the key covers them too."""
    descriptions = dict(descriptions or {})
    gen_bytes = b"" if generated is None else generated[0].encode()
    memo = (template.__name__, tuple(sorted(slots.items(), key=lambda kv: kv[0])), hashlib.sha256(gen_bytes).hexdigest())
    if not _force and memo in _BY_IDENTITY:
        return _BY_IDENTITY[memo]                 # same function objects in this process: same kernel
    linker = Linker(engine=engine_linker().link_engine)
    bound = {}
    for s in template.SLOTS:
        if s in slots:
            bound[s] = linker.link(slots[s], descriptions.get(s, s))
    for s in sorted(set(slots) - set(template.SLOTS)):
        linker.link(slots[s], descriptions.get(s, s))        # rewritten into `generated`: keyed, not bound
    helpers = {}                                   # what the template itself reads (noise generator, Status)
    own = set(template.SLOTS) | set(template.JIT) | set(getattr(template, "GENERATED", ()))
    # (code, whether only the engine's functions among the template globals it reads are taken): the
    # template's entries and a generated loop read its helpers; any generated function, its engine functions
    codes = [(getattr(template, fn).__code__, False) for fn in template.JIT
             if fn not in getattr(template, "GENERATED", ())]
    if generated is not None:
        codes += [(co, not (co.co_name in getattr(template, "GENERATED", ())
                            and co.co_name not in getattr(template, "LANES", ())))
                  for co in compile(generated[0], "<generated>", "exec").co_consts if isinstance(co, types.CodeType)]
    for code, engine_only in codes:
        for name, attrs in _globals_used(code).items():
            if name in vars(template) and name not in own and name not in helpers \
                    and (not engine_only or _is_engine_function(vars(template)[name])):
                helpers[name] = linker._value(vars(template)[name], attrs, f"{template.__name__}.{name}")
    if generated is not None:                      # engine functions the generated code reads by alias: shared
        generated_globals = {g: (linker.link(v, f"generated {g}") if _is_engine_function(v) else v)
                             for g, v in generated[1].items()}
    src = Path(template.__file__).read_bytes()
    key = linker.digest(src, repr(sorted(bound)).encode(), gen_bytes,
                        *(Path(m.__file__).read_bytes() for m in getattr(template, "SOURCES", ())))
    short = template.__name__.rsplit(".", 1)[-1]
    name = f"rcl_{short}_{key}"
    if name in _BUILT and not _force:
        _BY_IDENTITY[memo] = _BUILT[name]
        return _BUILT[name]
    linker.name_for(key)                           # kernel-unique symbols (numba issue 10486)
    text = _text(template, bound, key, generated)
    folder = cache_root() / f"{short}-{key}" if linker.cacheable and _writable(cache_root()) else None
    with _folder_lock(folder):                     # numba's cache finds kernel.py: no `cache clear` in between
        if folder is not None:
            try:
                _prepare_folder(folder, text, template, descriptions, linker)
            except OSError as e:                   # a full disk: this kernel, and the next ones, in memory
                _cache_unusable(folder.parent, e)
                folder = None
        if folder is not None:
            filename = str(folder / "kernel.py")
        else:
            filename = (f"<robustctl {short} kernel {key} in memory: "
                        f"{linker.why_not_cacheable or 'cache not writable'}>")
        mod = types.ModuleType(name)
        mod.__file__ = filename
        mod.__dict__["__rc_slots__"] = bound
        mod.__dict__["__rc_globals__"] = {} if generated is None else generated_globals
        exec(compile(text, filename, "exec"), mod.__dict__)
        ns = mod.__dict__
        ns.update(helpers)
        for fn, opts in template.JIT.items():     # none is a C callback
            ns[fn] = numba.njit(cache=folder is not None, no_cfunc_wrapper=True, **opts)(ns[fn])
    if folder is not None:
        sys.modules[name] = mod          # numba's cached environments re-import the module by name
    k = Kernel(name, template, ns, folder, descriptions, bound, dict(slots), generated)
    _BUILT[name] = k
    _BY_IDENTITY[memo] = k
    return k


# ------------------------------------------------------------------ the cache folder
def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _numba_files(folder: Path) -> dict[str, Path]:
    pc = folder / "__pycache__"
    return {p.name: p for p in sorted(pc.iterdir())} if pc.is_dir() else {}


def _write_manifest(folder: Path) -> None:
    files = {n: _sha(p) for n, p in _numba_files(folder).items()}
    man = folder / "manifest.json"
    try:
        old = json.loads(man.read_text()).get("files")
    except (OSError, ValueError):
        old = None
    if old == files:
        return
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump({"files": files, "written": time.time()}, f, indent=1)
        os.replace(tmp, man)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _wipe(folder: Path) -> None:
    shutil.rmtree(folder / "__pycache__", ignore_errors=True)
    with contextlib.suppress(FileNotFoundError):
        (folder / "manifest.json").unlink()


def _verify(folder: Path) -> str | None:
    """Why the cached files of ``folder`` cannot be trusted, or None."""
    files = _numba_files(folder)
    try:
        listed = json.loads((folder / "manifest.json").read_text())["files"]
    except FileNotFoundError:
        return "it has no manifest" if files else None
    except (OSError, ValueError, KeyError, TypeError):
        return "its manifest is unreadable"
    for n in files:
        if n not in listed:
            return f"{n} is not in its manifest"
    for n, digest in listed.items():
        if n not in files:
            return f"{n} is missing"
        if _sha(files[n]) != digest:
            return f"{n} does not match its checksum"
    return None


def _prepare_folder(folder: Path, text: str, template, descriptions: dict, linker: Linker) -> None:
    with _folder_lock(folder):
        path = folder / "kernel.py"
        try:
            same = path.read_text() == text
        except (OSError, UnicodeDecodeError):
            same = False
        if not same:
            if path.exists():
                warnings.warn(f"the cached kernel {folder.name} had a different kernel.py; rebuilding it",
                              CacheWarning, stacklevel=4)
            _wipe(folder)
            _atomic_write(path, text)
            info = {"template": template.__name__, "slots": descriptions,
                    "functions": [f"{f.__module__}.{f.__qualname__}" for f in linker.functions()],
                    "created": time.time()}
            _atomic_write(folder / "info.json", json.dumps(info, indent=1))
        else:
            why = _verify(folder)
            if why:
                warnings.warn(f"the cached kernel {folder.name} is damaged ({why}); rebuilding it",
                              CacheWarning, stacklevel=4)
                _wipe(folder)
    for leftover in folder.glob("*.tmp"):
        with contextlib.suppress(OSError):
            if time.time() - leftover.stat().st_mtime > 3600:
                leftover.unlink()


def _atomic_write(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)              # concurrent builders never see half a file
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def cache_info() -> dict:
    """What the kernel cache holds: folder, count, bytes, and one entry per folder (``foreign``: why
    robustctl did not write it, or None)."""
    root = cache_root()
    out = {"folder": str(root), "kernels": [], "bytes": 0}
    if not root.is_dir():
        return out
    for d in sorted(p for p in root.iterdir() if p.is_dir()):
        size = sum(f.stat().st_size for f in d.rglob("*") if f.is_file())
        try:
            info = json.loads((d / "info.json").read_text())
        except (OSError, ValueError):
            info = {}
        used = max((f.stat().st_mtime for f in d.rglob("*") if f.is_file()), default=0.0)
        out["kernels"].append({"name": d.name, "bytes": size, "slots": info.get("slots", {}),
                               "label": info.get("label", ""), "damaged": _verify(d), "last_used": used,
                               "foreign": _not_ours(d)})
        out["bytes"] += size
    return out


#: what a kernel or engine folder holds (and temporaries); its ``__pycache__`` holds numba's files, a C build
#: (:mod:`.cloop`, :mod:`.cblocked`) its ``kernel.c`` and ``kernel.so``
_ENTRIES = {"kernel.py", "kernel.c", "kernel.so", "info.json", "manifest.json", ".lock", MARKER, "__pycache__"}
_TEMPORARY = re.compile(r".*\.tmp(\..*)?|.*\.tmp-\d+-.*")


def _not_ours(d: Path) -> str | None:
    """Why ``d``, an entry of the cache's folder, is not a kernel folder robustctl may delete; None if it is."""
    if d.is_symlink() or not d.is_dir():
        return "not a folder robustctl wrote"
    m = read_marker(d)
    if m is None or m.get("kind") not in ("kernel", "engine"):
        try:
            legacy = isinstance(json.loads((d / "info.json").read_text()).get("template"), str)
        except (OSError, ValueError, AttributeError):
            legacy = False
        if not (legacy and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*-[0-9a-f]{24}", d.name)):
            return f"no {MARKER} marker: robustctl did not write it"
    listed = set(m.get("files", [])) if m is not None and m.get("template") == "cloop" else set()   # a law's files
    extra = [p.name for p in d.iterdir() if p.name not in _ENTRIES and p.name not in listed
             and not _TEMPORARY.fullmatch(p.name)]
    pc = d / "__pycache__"
    if pc.is_symlink() or (pc.exists() and not pc.is_dir()):
        extra.append("__pycache__")
    elif pc.is_dir():
        extra += [f"__pycache__/{p.name}" for p in pc.iterdir() if p.is_symlink() or not p.is_file()
                  or not (p.suffix in (".nbi", ".nbc") or _TEMPORARY.fullmatch(p.name))]
    if extra:
        return f"holds {', '.join(sorted(extra)[:3])}, which robustctl did not write"
    return None


def clear_cache() -> tuple[int, list[str]]:
    """Delete the cached kernels robustctl wrote: ``(how many folders were removed, what was left and
    why)``. Left: an entry without robustctl's marker (or earlier layout), a folder holding files
    robustctl did not write, and a folder whose lock another process holds (compiling into it)."""
    root = cache_root()
    n, left = 0, []
    for d in sorted(root.iterdir()) if root.is_dir() else ():
        why = _not_ours(d)
        if why is None:
            try:
                fh = open(d / ".lock", "a+")
            except OSError as e:
                why = f"cannot be locked ({e.strerror or e})"
            else:
                with fh:
                    try:
                        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    except BlockingIOError:
                        why = "in use by another process (compiling); run `cache clear` again later"
                    else:
                        shutil.rmtree(d, ignore_errors=True)
                        n += 1
        if why is not None:
            left.append(f"{d.name} ({why})")
    _BUILT.clear()
    _BY_IDENTITY.clear()
    _ENGINES.clear()
    return n, left


# ------------------------------------------------------------------ the engine's own functions
def _is_engine_function(v) -> bool:
    py, _ = python_function(v)
    return py is not None and py.__module__ in ENGINE_MODULES


class _EngineLinker:
    """The functions of ``ENGINE_MODULES`` (the arithmetic cos/sin/log, the noise generator, the blocked
    loop's helpers) as one set of fresh copies that every kernel of this process links, each cached on
    disk on its own under ``<cache>/engine-<key>/``: a new plant/law pair compiles its own functions and
    its loop, not these again (about 3 CPU s of a blocked kernel's first compile, 0.4 of a scalar one's).

    The key covers the engine modules' sources and the versions (:func:`.linker.versions`); every copy is
    named ``<qualname>__e<key>``, so equal symbols mean equal code (numba issue 10486), and a kernel's own
    key covers the engine key. Reads and writes of the folder hold its lock; a file numba cannot read is
    dropped with a :class:`CacheWarning` and compiled again, and the folder is checked against its
    manifest once per process, like a kernel's."""

    def __init__(self, root: Path):
        import importlib
        h = hashlib.sha256(versions())
        for m in ENGINE_MODULES:
            h.update(m.encode() + b"\0" + Path(importlib.import_module(m).__file__).read_bytes())
        self.key = h.hexdigest()[:24]
        self.folder = root / f"engine-{self.key}" if _writable(root) else None
        if self.folder is not None:
            try:
                self._prepare()
            except OSError as e:                   # a full disk: the engine's functions in memory
                _cache_unusable(root, e)
                self.folder = None
        cache = None if self.folder is None else _engine_cache(self.folder, self.key)
        self._linker = Linker(suffix=f"__e{self.key}", cache_with=cache)

    def link_engine(self, obj, where: str):
        """(the shared copy of engine function ``obj``, the engine key)."""
        return self._linker.link(obj, where), self.key

    def _prepare(self) -> None:
        f = self.folder
        with _folder_lock(f):
            why = _verify(f)
            if why:
                warnings.warn(f"the cached engine functions {f.name} are damaged ({why}); rebuilding them",
                              CacheWarning, stacklevel=6)
                _wipe(f)
            if not (f / "info.json").is_file():
                _atomic_write(f / "info.json", json.dumps(
                    {"template": "engine", "slots": {}, "label": "the engine's own functions, shared by every kernel",
                     "modules": list(ENGINE_MODULES), "created": time.time()}, indent=1))


def _engine_cache(folder: Path, key: str):
    """A numba cache class for the engine's copies: files in ``folder/__pycache__``, stamped with the
    engine key (not the source file's time), each read and write under the folder's lock."""
    from numba.core import caching
    pc = folder / "__pycache__"

    class Locator(caching._CacheLocator):
        def ensure_cache_path(self):
            pc.mkdir(parents=True, exist_ok=True)

        def get_cache_path(self):
            return str(pc)

        def get_source_stamp(self):
            return key

        def get_disambiguator(self):
            return "e"

        @classmethod
        def from_function(cls, py_func, py_file):
            return cls()

    class Impl(caching.CompileResultCacheImpl):
        _locator_classes = [Locator]

    class EngineCache(caching.FunctionCache):
        _impl_class = Impl

        def load_overload(self, sig, target_context):
            folder.mkdir(parents=True, exist_ok=True)
            with _folder_lock(folder):
                try:
                    return super().load_overload(sig, target_context)
                except Exception as e:        # a file numba cannot read: drop this function's entries
                    warnings.warn(f"the cached engine function {self._py_func.__qualname__} could not be "
                                  f"loaded ({type(e).__name__}: {e}); rebuilding it", CacheWarning, stacklevel=2)
                    self.flush()
                    _write_manifest(folder)
                    return None

        def save_overload(self, sig, data):
            if _WRITABLE.get(str(folder.parent)) is False:
                return                        # a write failed before: compiled in memory only
            try:
                with _folder_lock(folder):
                    super().save_overload(sig, data)
                    _write_manifest(folder)
            except OSError as e:              # numba compiled it (in memory) before saving: a full disk
                _cache_unusable(folder.parent, e)

    return EngineCache


_ENGINES: dict[str, _EngineLinker] = {}


def engine_linker() -> _EngineLinker:
    """The engine's shared functions for the current cache root (one set per root and process)."""
    root = cache_root()
    eng = _ENGINES.get(str(root))
    if eng is None:
        eng = _ENGINES[str(root)] = _EngineLinker(root)
    return eng


# ------------------------------------------------------------------ components called from Python
_SLOT_OF = TEMPLATE_OF


def component_slots(cls) -> tuple[dict, dict]:
    """({template slot: function}, {template slot: description}) of a component class."""
    slots, desc = {}, {}
    for s, fn in cls.slot_functions().items():
        slots[_SLOT_OF[s]] = fn
        desc[_SLOT_OF[s]] = f"{cls.__module__}.{cls.__qualname__}.{s}"
    return slots, desc


def component_calls(cls) -> Kernel:
    """The :mod:`.calls` kernel of one component class (its slots callable from Python)."""
    from . import calls
    slots, desc = component_slots(cls)
    return build(calls, slots, desc)


# ------------------------------------------------------------------ compile errors in one sentence
def _slot_signatures(kernel: Kernel, fn: str, args) -> dict:
    """Argument types each bound slot receives inside ``fn`` (for compiling them one by one)."""
    def rec(a):
        return numba.typeof(a).dtype

    if fn == "run_range":                         # (P, C, Q, AP, ...): the records of plant, law, disturbance, actuator
        P, C, Q, AP = args[:4]
        by = {"plant": P, "controller": C, "disturbance": Q, "actuator": AP}
        return {t: numba_types(t, rec(by[BY_TEMPLATE[t].kind])) for t in TEMPLATE if t != "ref_eval"}
    if fn == "tabulate":
        return {"ref_eval": numba_types("ref_eval", rec(args[0]))}
    if fn.startswith("call_"):                    # calls.call_<slot name>: the record at the slot's place
        t = TEMPLATE_OF.get(fn[len("call_"):])
        if t is not None:
            return {t: numba_types(t, rec(args[BY_TEMPLATE[t].record]))}
    return {}


def _numba_summary(e: Exception) -> str:
    if not isinstance(e, NumbaError):
        return f"{type(e).__name__}: {e}"[:400]
    keep, where = [], ""
    for line in str(e).splitlines():
        s = line.strip()
        if not s or s.startswith(("Failed in", "During:", "<source", "^", "- ", "There are", "Of which")):
            continue
        if s.startswith("File \"") and "robustctl" + os.sep + "engine" not in s and "kernel" not in s:
            where = where or s.rstrip(":")
            continue
        if s.startswith("File \""):
            continue
        keep.append(s)
        if len(keep) >= 2:
            break
    msg = " ".join(keep)[:400]
    return msg + (f" ({where})" if where else "")


def _diagnose(kernel: Kernel, fn: str, args, err: Exception) -> KernelBuildError | None:
    """The slot function that fails to compile on its own, as one sentence; None if each compiles."""
    sigs = _slot_signatures(kernel, fn, args)
    for slot, sig in sigs.items():
        disp = kernel.bound.get(slot)
        if disp is None:
            continue
        try:
            disp.compile(sig)
        except Exception as e:
            what = kernel.descriptions.get(slot, slot)
            return KernelBuildError(
                f"{what} cannot be compiled by numba for the engine: {_numba_summary(e)}. Fix: write it with "
                f"the slot's arguments ({', '.join(str(t) for t in sig)}), using only numbers, NumPy arrays, "
                f"math/NumPy functions numba supports and the parameter record's fields, and write results into "
                f"the output array instead of returning them.")
    return None


def _kernel_error(kernel: Kernel, err: Exception) -> KernelBuildError:
    return KernelBuildError(f"the {kernel.template.__name__} kernel for "
                            f"{', '.join(kernel.descriptions.values()) or 'these components'} cannot be compiled: "
                            f"{_numba_summary(err)}. Fix: check that each function writes outputs of the declared "
                            f"sizes (nx, nu, nz, nr, nd).")
