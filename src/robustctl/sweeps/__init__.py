"""Sweeps: studies as data (TOML), run in chunks here or on Dask, stored as Parquet with a manifest."""
from .runner import SweepOutcome, evaluate_chunk, run_sweep, summarize
from .spec import SweepSpec, load_sweep, parse_sweep
from .store import SweepStore

__all__ = ["SweepSpec", "SweepStore", "SweepOutcome", "load_sweep", "parse_sweep", "run_sweep", "evaluate_chunk", "summarize"]
