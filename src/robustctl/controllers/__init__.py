"""Control laws: one per file, each built from a nominal model only."""
from .base import Controller

__all__ = ["Controller"]
