"""Reference trajectories."""
from .base import Reference
from .zero import Zero

__all__ = ["Reference", "Zero"]
