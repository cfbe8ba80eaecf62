"""Running a sweep's chunks: here (each chunk one batch-engine call on every core) or on Dask.

:func:`evaluate_chunk` is the unit of work, a pure function of the sweep and the chunk's rows:
the same rows give the same table whether it runs here, on a Dask worker, or again after a
worker died (Dask reschedules the chunk of a lost worker; nothing else is recomputed).
:func:`run_sweep` skips the chunks the store already has, shows a progress bar, writes each
chunk as it completes, and on Ctrl-C keeps every finished chunk and returns.
"""
from __future__ import annotations

import json
import os
import pickle
import socket
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..engine.result import Status
from ..engine.simulate import default_kernel
from ..errors import ParameterError, RobustCtlError, RunFault
from .spec import SweepSpec, parse_sweep
from .store import SweepStore, tidy

ERROR = "error"


@dataclass
class SweepOutcome:
    """The outcome of :func:`run_sweep`: the store, the table when complete, and what this run did.

    Parameters
    ----------
    store : SweepStore
        The result folder.
    table : pandas.DataFrame or None
        ``samples.parquet`` when every chunk is done.
    computed : int
        Chunks computed in this run.
    kept : int
        Chunks found done and skipped.
    interrupted : bool
        Stopped by Ctrl-C (finished chunks kept).
    wall_s : float
        Wall-clock time of the run [s].
    """

    store: SweepStore
    table: pd.DataFrame | None       # the assembled table when complete
    computed: int                    # chunks computed in this run
    kept: int                        # chunks found done and skipped
    interrupted: bool
    wall_s: float

    @property
    def complete(self) -> bool:
        return self.table is not None


def _scalar(v):
    if isinstance(v, str) and v[:1] in "[{":
        return json.loads(v)                     # a grid value that is a whole vector
    return v.item() if isinstance(v, np.generic) else v


def evaluate_chunk(spec: SweepSpec | dict, rows: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame | None, dict]:
    """The metrics of ``rows`` (a slice of :meth:`SweepSpec.design`), their kept trajectories,
    and timing info. A sample whose inputs raise (a bad combination of values, a singular matrix)
    gets status ``error`` and the message in ``error``; it never fails the chunk, nor the other
    samples of its batch (a batch that raises is split until the samples that raise are alone, so
    a row's outcome does not depend on ``chunk``). A fault of the run (:func:`is_fault`: disk,
    memory, kernel cache) is raised instead: no row records it."""
    spec = spec if isinstance(spec, SweepSpec) else parse_sweep(spec, check_reads=False)
    with default_kernel(spec.kernel):
        return _evaluate_chunk(spec, rows)


def _evaluate_chunk(spec: SweepSpec, rows: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame | None, dict]:
    t0 = time.perf_counter()
    sc = spec.target()
    target = sc.sweep_target()
    varied = [*spec.grid, *spec.random]
    by = [c for c in varied if c not in target.batch]
    groups = rows.groupby(by, sort=False, dropna=False) if by else [((), rows)]
    parts, trajs = [], []
    for _, g in groups:
        first = g.iloc[0]
        over = {c: _scalar(first[c]) for c in by if c not in target.variables}
        try:
            sc.resolve({**spec.set, **over})       # a parameter of the whole batch: every row of it
            outcomes = _outcomes(sc, target, spec.set, over, g, [c for c in varied if c in target.variables])
        except Exception as e:
            if is_fault(e):
                raise
            outcomes = [(g, e)]
        for rows_, got in outcomes:
            part = pd.DataFrame(index=rows_.index)
            if isinstance(got, BaseException):
                part["status"], part["error"] = ERROR, f"{type(got).__name__}: {got}"
            else:
                metrics, res = got
                part["status"], part["error"] = [Status(int(s)).name.lower() for s in metrics["status"]], ""
                for name in spec.metrics:
                    if name != "status":
                        part[name] = np.asarray(metrics[name])
                if spec.trajectories:
                    trajs.append(_trajectories(res, rows_["sample"].to_numpy(), spec.trajectories))
            parts.append(part)
    cols = ["status", "error", *[m for m in spec.metrics if m != "status"]]
    out = tidy(pd.concat(parts).reindex(index=rows.index, columns=cols))      # a metric no group made: NaN
    table = pd.concat([rows, out], axis=1)
    traj = pd.concat(trajs, ignore_index=True) if trajs else None
    info = {"elapsed_s": round(time.perf_counter() - t0, 3), "host": socket.gethostname(), "worker": _worker()}
    return table.reset_index(drop=True), traj, info


def batch(sc, target, fixed: dict, over: dict, varied: dict, seeds, wrap=None):
    """One call of ``target.evaluate``: the scenario's parameters with ``fixed`` and ``over`` (constant
    in the batch), every target variable at its default but those in ``varied`` (name -> one value
    per sample). ``wrap`` receives the resolved parameters first (:class:`~.reads.Reads`)."""
    p = sc.resolve({**fixed, **over})
    if wrap is not None:
        p = wrap(p)
    n = len(seeds)
    values = {name: np.full(n, default(p), dtype=object) for name, default in target.variables.items()}
    values.update(varied)
    return target.evaluate(p, values, seeds)


def _outcomes(sc, target, fixed, over, g: pd.DataFrame, names: list):
    """[(rows, (metrics, result) or the exception)] for the rows ``g`` of one batch: the whole batch,
    or where it raises, its halves, down to the single samples that raise."""
    try:
        got = batch(sc, target, fixed, over, {c: g[c].to_numpy() for c in names}, g["seed"].to_numpy(dtype=np.uint64))
    except Exception as e:                        # the samples' own inputs: reported per row, the batch goes on
        if is_fault(e):
            raise                                 # a fault of the run: the chunk stops and is not stored
        if len(g) == 1:
            return [(g, e)]
        h = len(g) // 2
        return _outcomes(sc, target, fixed, over, g.iloc[:h], names) + \
            _outcomes(sc, target, fixed, over, g.iloc[h:], names)
    return [(g, got)]


#: exceptions that are faults of the run (machine, disk, memory, cache, import), never a sample's result
FAULTS = (RunFault, OSError, MemoryError, EOFError, ImportError, SystemError, RecursionError, pickle.UnpicklingError)
#: an exception raised from these files is a fault too (the kernel build and its disk cache, numba)
FAULT_FILES = (os.path.join("robustctl", "engine", "kernels.py"), os.sep + "numba" + os.sep)


def is_fault(e: BaseException) -> bool:
    """A fault of the run rather than an outcome of the sample: one of :data:`FAULTS`, or raised in
    the kernel build/cache or numba. Invalid parameters of the sample (ParameterError, ValueError,
    ArithmeticError...) raised elsewhere are the sample's outcome."""
    if isinstance(e, FAULTS):
        return True
    tb = e.__traceback__
    while tb is not None:
        name = tb.tb_frame.f_code.co_filename
        if any(f in name for f in FAULT_FILES):
            return True
        tb = tb.tb_next
    return False


def _worker() -> str:
    """The Dask worker running this chunk, or "local"."""
    try:
        from distributed import get_worker
        return get_worker().address
    except (ImportError, ValueError):
        return "local"


def _trajectories(res, samples: np.ndarray, opt: dict) -> pd.DataFrame:
    keep = np.flatnonzero(samples % opt["every"] == 0)
    stride = max(1, int(round(opt["dt"] / res.dt)))
    frames = []
    for i in keep:
        df = res.sample(int(i)).to_dataframe().iloc[::stride]
        df["sample"] = int(samples[i])
        frames.append(df)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame({"sample": []})


def run_sweep(spec: SweepSpec, out, *, scheduler: str | None = None, progress: bool = True,
              on_chunk=None) -> SweepOutcome:
    """Run every chunk ``out`` does not hold yet, then assemble the table.

    ``scheduler``: address of a running Dask distributed scheduler (``tcp://host:8786``); ``None``
    runs here. ``on_chunk(k)`` is called after chunk ``k`` is stored (progress hooks, tests).
    Ctrl-C (KeyboardInterrupt) stops after keeping every stored chunk: the outcome says
    ``interrupted`` and rerunning resumes. A fault of the run (disk, memory, kernel cache, see
    :func:`is_fault`) stops it too: the chunk it hit is not stored, the run is recorded ``failed``,
    and :class:`~robustctl.errors.RunFault` says what happened; the next run computes that chunk.

    Everything is checked before anything is written; ``out/.lock`` keeps a second writer out.
    """
    from contextlib import nullcontext

    from .._progress import tqdm

    from .._fs import Lock, check_out
    from ..output import _missing_parents

    root = check_out(out)
    with (_connect(scheduler) if scheduler else nullcontext()) as client:     # fails before anything is written
        store = SweepStore(root, spec)                                        # reads only; may refuse the folder
        design = spec.design()
        created = _missing_parents(root)
        root.mkdir(parents=True, exist_ok=True)
        lock = Lock(root / ".lock", f"--out {str(root)!r}")
        try:
            lock.acquire()
            store = SweepStore(root, spec)               # again, under the lock: what another writer left
            store.open(design)
        except BaseException:
            lock.release()
            for d in created:
                try:
                    d.rmdir()
                except OSError:
                    break
            raise
        try:
            return _run_locked(spec, store, design, client, scheduler, progress, on_chunk, tqdm)
        finally:
            lock.release()


def _run_locked(spec, store, design, client, scheduler, progress, on_chunk, tqdm) -> SweepOutcome:
    done = store.done()
    pending = [k for k in range(spec.n_chunks) if k not in done]
    t0 = time.perf_counter()
    store.begin_run(scheduler or "local", len(done))
    bar = tqdm(total=spec.n_rows, initial=sum(spec.chunk_range(k)[1] - spec.chunk_range(k)[0] for k in done),
               unit="sample", desc=spec.scenario, disable=not progress, mininterval=1.0, smoothing=0.1,
               dynamic_ncols=True)
    computed, current = 0, None

    def stored(k, result):
        nonlocal computed
        rows, traj, info = result
        store.write_chunk(k, rows, traj, info)
        computed += 1
        bar.update(len(rows))
        if on_chunk is not None:
            on_chunk(k)
        _hold_for_tests(k)

    chunks = {k: design.iloc[slice(*spec.chunk_range(k))] for k in pending}
    try:
        if client is None:
            for k in pending:
                current = f"chunk {k}"
                stored(k, evaluate_chunk(spec, chunks[k]))
        else:
            current = "a chunk"
            _run_dask(spec, chunks, client, stored)
        bar.close()
        current = "assembling samples.parquet"
        table = store.assemble()
    except KeyboardInterrupt:
        bar.close()
        store.end_run("interrupted", computed)
        return SweepOutcome(store, None, computed, len(done), True, time.perf_counter() - t0)
    except BaseException as e:
        bar.close()
        what = f"{type(e).__name__}: {e}"
        try:
            store.end_run("failed", computed, what)
        except Exception:                     # the disk that failed may refuse this too: the next run marks it
            pass
        if isinstance(e, ParameterError):
            raise
        where = current or "the sweep"
        raise RunFault(f"{where} stopped by a fault of the run ({what}); {len(store.done())} of {spec.n_chunks} "
                       f"chunks are stored and kept, and the next run computes the rest. Fix: "
                       f"{_fault_fix(e)}, then rerun the same command") from e
    store.end_run("complete", computed)
    return SweepOutcome(store, table, computed, len(done), False, time.perf_counter() - t0)


def _fault_fix(e: BaseException) -> str:
    if isinstance(e, OSError):
        from .._fs import FIXES
        return FIXES.get(e.errno, "check the disk and the path")
    if isinstance(e, MemoryError):
        return "use a smaller chunk (samples per kernel call; it never changes a result)"
    return "see the message (a kernel cache: delete $ROBUSTCTL_CACHE_DIR or ~/.cache/robustctl)"


def _hold_for_tests(k: int) -> None:
    """``ROBUSTCTL_TEST_HOLD=K:PATH``: after chunk K is stored, write PATH (``-``: a line on stdout) and wait
    for a signal, so that a test interrupts (or kills) the sweep at a known point, whatever the
    machine's speed."""
    hold = os.environ.get("ROBUSTCTL_TEST_HOLD")
    if not hold or ":" not in hold:
        return
    at, path = hold.split(":", 1)
    if at.strip() == str(k):
        import time
        from pathlib import Path
        if path == "-":
            print(f"robustctl-test: held after chunk {k}", flush=True)
        else:
            Path(path).write_text(str(os.getpid()))
        # until SIGINT (KeyboardInterrupt) or SIGKILL; short sleeps, not signal.pause(), so that a SIGINT
        # landing between the line above and the wait is not lost
        while True:
            time.sleep(0.05)


SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")


def _connect(address: str):
    from distributed import Client
    scheme = address.split("://", 1)[0] if "://" in address else "tcp"
    if scheme not in SCHEMES or not address.rsplit(":", 1)[-1].isdigit():
        raise RobustCtlError(f"`--scheduler {address}`: not a Dask scheduler address. Fix: give SCHEME://HOST:PORT "
                             f"with SCHEME one of {', '.join(SCHEMES)}, e.g. tcp://10.0.0.5:8786")
    try:
        return Client(address, set_as_default=False, timeout=15)
    except (OSError, TimeoutError, ValueError) as e:
        raise RobustCtlError(f"`--scheduler {address}`: cannot reach a Dask scheduler there ({type(e).__name__}: "
                             f"{e}). Fix: start one (`dask scheduler`, then `dask worker ADDRESS` on each machine) "
                             "and give the address it prints, e.g. tcp://10.0.0.5:8786") from None


def _run_dask(spec, chunks: dict, client, stored) -> None:
    from distributed import as_completed

    payload = client.scatter(spec.as_dict(), broadcast=True)
    futures = {client.submit(evaluate_chunk, payload, rows, key=f"robustctl-{spec.digest}-chunk-{k:05d}",
                             retries=2, pure=False): k for k, rows in chunks.items()}
    try:
        for fut in as_completed(futures, loop=client.loop):
            stored(futures[fut], fut.result())
    except BaseException:
        client.cancel(list(futures))
        raise


def summarize(table: pd.DataFrame, spec: SweepSpec) -> pd.DataFrame:
    """Per grid point: rows, share ok, share of each boolean metric, median of each numeric one."""
    skip = {"sample", "point", "draw", "seed", "status", "error", *spec.grid, *spec.random}
    agg = {"rows": ("sample", "size"), "ok (share)": ("ok", "mean")}
    for name, col in table.items():
        if name in skip:
            continue
        if col.dtype == bool:
            agg[f"{name} (share)"] = (name, "mean")
        elif pd.api.types.is_numeric_dtype(col):
            agg[f"{name} (median)"] = (name, "median")
    t = table.assign(ok=table["status"] == "ok")
    keys = list(spec.grid) or ["all"]
    if not spec.grid:
        t = t.assign(all="all samples")
    return t.groupby(keys, sort=False).agg(**agg)
