"""Build (once) and load the compiled kernel for a combination of component functions.

The kernel source is the template of :mod:`kernel_template` with the component imports
filled in. It is written to ``$ROBUSTCTL_CACHE_DIR`` (default ``~/.cache/robustctl``) under a
name that hashes the template and the source files of every component involved, so an
edited plant or law gets a fresh kernel, and numba's on-disk cache (``cache=True``) lets a
new process load the machine code instead of compiling it again.
"""
from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import sys
import tempfile
from functools import lru_cache
from pathlib import Path

from .kernel_template import TEMPLATE

_SLOTS = ("plant", "init", "step", "ref", "dist", "act")


def cache_dir() -> Path:
    root = os.environ.get("ROBUSTCTL_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "robustctl")
    p = Path(root) / "kernels"
    p.mkdir(parents=True, exist_ok=True)
    return p


def _source_digest(modules: tuple[str, ...]) -> str:
    h = hashlib.sha256(TEMPLATE.encode())
    for name in sorted(set(modules)) + ["robustctl.engine.rng"]:
        mod = importlib.import_module(name)
        h.update(name.encode())
        h.update(Path(mod.__file__).read_bytes())
    return h.hexdigest()[:20]


@lru_cache(maxsize=None)
def load_kernel(refs: tuple[tuple[str, str], ...]):
    """``refs``: (module, function) for plant deriv, controller init, step, reference, disturbance, actuator."""
    fill = {}
    for slot, (mod, fn) in zip(_SLOTS, refs):
        fill[f"{slot}_mod"], fill[f"{slot}_fn"] = mod, fn
    src = TEMPLATE.format(**fill)
    digest = _source_digest(tuple(m for m, _ in refs))
    name = f"rcl_kernel_{digest}"
    path = cache_dir() / f"{name}.py"
    if not path.exists() or path.read_text() != src:
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            f.write(src)
        os.replace(tmp, path)  # atomic: concurrent builders never see half a file
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod
