"""Actuator models between controller and plant."""
from .base import Actuator, Limits
from .identity import Identity

__all__ = ["Actuator", "Identity", "Limits"]
