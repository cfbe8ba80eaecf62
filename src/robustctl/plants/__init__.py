"""True plant models: one per file, each a frozen dataclass plus a numba ``deriv``."""
from .base import Plant
from .statespace import StateSpace

__all__ = ["Plant", "StateSpace"]
