"""The result store of a sweep: Parquet chunks, the assembled table, and a manifest.

Layout of ``OUT/``::

    manifest.json            sweep file (text and parsed), digest, versions, seeds, per-chunk timings, runs
    chunks/chunk-00042.parquet   the rows of chunk 42 (written whole, then renamed: never partial)
    trajectories/chunk-00042.parquet   decimated trajectories of the kept samples (optional)
    samples.parquet          every row, in sample order, once every chunk is done
    trajectories.parquet     every kept trajectory (optional)

A chunk file is the record that the chunk is done: a rerun skips it, so an interrupted sweep
resumes where it stopped and never computes or writes a sample twice. The manifest is rewritten
(atomically) after every chunk. ``pandas.read_parquet(OUT / "samples.parquet")`` or DuckDB's
``SELECT * FROM 'OUT/samples.parquet'`` open the table.
"""
from __future__ import annotations

import json
import platform
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import ParameterError
from ..output import atomic_text, atomic_write

FORMAT = 1


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def versions() -> dict:
    import numba
    import numpy
    import scipy

    from .. import __version__
    return {"robustctl": __version__, "python": platform.python_version(), "numpy": numpy.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__, "pandas": pd.__version__}


def tidy(df: pd.DataFrame) -> pd.DataFrame:
    """Object columns of booleans with gaps (rows of a failed group) become nullable booleans, so
    every chunk, and the assembled table, has one dtype per column."""
    for name, col in df.items():
        if col.dtype == object:
            vals = col.dropna()
            if len(vals) and all(isinstance(v, (bool, np.bool_)) for v in vals):
                df[name] = col.astype("boolean")
    return df


class SweepStore:
    """The folder of one sweep. Opening checks that it holds this sweep (or nothing)."""

    def __init__(self, out, spec):
        self.root, self.spec = Path(out), spec
        self.manifest_path = self.root / "manifest.json"
        if self.root.exists() and not self.root.is_dir():
            raise ParameterError(f"--out {str(self.root)!r} is a file. Fix: give a folder")
        if self.manifest_path.exists():
            m = json.loads(self.manifest_path.read_text())
            if m.get("digest") != spec.digest:
                raise ParameterError(
                    f"--out {str(self.root)!r} holds another sweep ({m.get('sweep_file') or 'unknown file'}, "
                    f"digest {m.get('digest')}; this one is {spec.digest}): resuming would mix their rows. "
                    "Fix: give another --out, or delete that folder to start over")
            self.manifest = m
        else:
            if self.root.exists() and any(p.name != ".DS_Store" for p in self.root.iterdir()):
                raise ParameterError(f"--out {str(self.root)!r} is not empty and holds no sweep manifest. "
                                     "Fix: give a new or empty folder")
            self.manifest = {"format": FORMAT, "digest": spec.digest, "sweep_file": spec.source,
                             "sweep_text": spec.text, "sweep": spec.as_dict(), "created": _now(),
                             "versions": versions(),
                             "seeds": {"root": spec.seed, "per_sample": "derive_seeds(root, samples)[draw] "
                                       "(column seed; the same for every grid point)",
                                       "random": {k: v["seed"] for k, v in spec.random.items()}},
                             "n_rows": spec.n_rows, "n_chunks": spec.n_chunks, "chunk": spec.chunk,
                             "chunks": {}, "runs": [], "complete": False}
        (self.root / "chunks").mkdir(parents=True, exist_ok=True)
        if spec.trajectories:
            (self.root / "trajectories").mkdir(exist_ok=True)
        self.save()

    # -- chunks --------------------------------------------------------------------------
    def chunk_path(self, k: int) -> Path:
        return self.root / "chunks" / f"chunk-{k:05d}.parquet"

    def traj_path(self, k: int) -> Path:
        return self.root / "trajectories" / f"chunk-{k:05d}.parquet"

    def done(self) -> set[int]:
        return {k for k in range(self.spec.n_chunks) if self.chunk_path(k).exists()}

    def write_chunk(self, k: int, rows: pd.DataFrame, traj: pd.DataFrame | None, info: dict) -> None:
        if traj is not None:                           # trajectories first: the chunk file marks "done"
            atomic_write(self.traj_path(k), lambda p: traj.to_parquet(p, index=False))
        atomic_write(self.chunk_path(k), lambda p: rows.to_parquet(p, index=False))
        self.manifest["chunks"][f"{k:05d}"] = {"rows": list(self.spec.chunk_range(k)), "finished": _now(),
                                               "run": len(self.manifest["runs"]) - 1, **info}
        self.save()

    # -- runs ------------------------------------------------------------------------------
    def begin_run(self, scheduler: str, kept: int) -> None:
        self.manifest["runs"].append({"started": _now(), "scheduler": scheduler, "chunks_kept": kept,
                                      "chunks_computed": 0, "outcome": "running"})
        self._t0 = time.time()
        self.save()

    def end_run(self, outcome: str, computed: int) -> None:
        run = self.manifest["runs"][-1]
        run.update(finished=_now(), outcome=outcome, chunks_computed=computed,
                   wall_s=round(time.time() - self._t0, 3))
        self.save()

    def save(self) -> None:
        text = json.dumps(self.manifest, indent=2, default=str)
        atomic_text(self.manifest_path, text)

    # -- the table ---------------------------------------------------------------------------
    def assemble(self) -> pd.DataFrame:
        """Concatenate every chunk into ``samples.parquet`` (and ``trajectories.parquet``)."""
        table = tidy(pd.concat([pd.read_parquet(self.chunk_path(k)) for k in range(self.spec.n_chunks)],
                               ignore_index=True))
        atomic_write(self.root / "samples.parquet", lambda p: table.to_parquet(p, index=False))
        if self.spec.trajectories:
            parts = [pd.read_parquet(self.traj_path(k)) for k in range(self.spec.n_chunks)
                     if self.traj_path(k).exists()]
            if parts:
                tr = pd.concat(parts, ignore_index=True)
                atomic_write(self.root / "trajectories.parquet", lambda p: tr.to_parquet(p, index=False))
        chunks = self.manifest["chunks"].values()
        self.manifest.update(complete=True, assembled=_now(),
                             status_counts={str(k): int(v) for k, v in table["status"].value_counts().items()},
                             compute_s=round(sum(c.get("elapsed_s", 0.0) for c in chunks), 3))
        self.save()
        return table
