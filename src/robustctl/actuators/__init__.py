"""Actuator models between controller and plant."""
from .base import Actuator, Limits
from .identity import Identity
from .rotor_mixer import RotorMixer

__all__ = ["Actuator", "Identity", "Limits", "RotorMixer"]
