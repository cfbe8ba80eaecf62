"""A user's own package: a DC motor with Coulomb friction and a super-twisting law (robustctl's seam)."""
from .laws import SuperTwisting
from .motor import DCMotor

__all__ = ["DCMotor", "SuperTwisting"]
