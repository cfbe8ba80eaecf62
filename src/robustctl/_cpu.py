"""512-bit vectors for the compiled kernels on a processor with AVX-512 (set before numba compiles).

LLVM's tuning for Intel processors with AVX-512 prefers 256-bit vectors (the ``prefer-256-bit``
feature; wider ones lowered the clock on early parts). The blocked kernel runs 32 samples per block
in straight-line arithmetic, where 8 lanes per instruction instead of 4 measured 1.1-1.25x faster
on this project's benchmark (``benchmarks/bench_ch4.py``). numba chooses its processor features once
per process, when it first compiles, from ``NUMBA_CPU_FEATURES`` or the host; this module, run by
``import robustctl`` before anything compiles, sets them to the host's without ``prefer-256-bit``.

It does nothing when ``NUMBA_CPU_FEATURES`` is set (yours wins), when ``ROBUSTCTL_VECTOR_WIDTH=256``,
when the processor has no AVX-512, or when numba has already compiled something in this process
(then the features are fixed; the kernels are only slower). Results do not depend on it: the
vector width changes which lanes share an instruction, never the arithmetic of one lane. It
applies to every numba function of the process, which is the only way numba offers.
"""
from __future__ import annotations

import os

#: what was decided at import: "512", or why not
STATE = "not run"


def prefer_wide_vectors() -> str:
    global STATE
    STATE = _decide()
    return STATE


def _decide() -> str:
    if os.environ.get("NUMBA_CPU_FEATURES"):
        return "NUMBA_CPU_FEATURES is set"
    want = os.environ.get("ROBUSTCTL_VECTOR_WIDTH", "auto").strip()
    if want == "256":
        return "ROBUSTCTL_VECTOR_WIDTH=256"
    if want not in ("auto", "512", ""):
        return f"ROBUSTCTL_VECTOR_WIDTH={want!r} is not 256 or 512 (ignored)"
    import numba
    from numba.core import registry
    if "_toplevel_target_context" in registry.cpu_target.__dict__:
        return "numba compiled before robustctl was imported"
    if numba.config.CPU_NAME not in (None, "host"):
        return "NUMBA_CPU_NAME is set"
    import llvmlite.binding as ll
    features = ll.get_host_cpu_features()
    if not features.get("avx512f", False):
        return "no AVX-512"
    numba.config.CPU_FEATURES = features.flatten() + ",-prefer-256-bit"
    return "512"
