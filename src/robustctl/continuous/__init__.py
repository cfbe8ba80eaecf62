"""Ideal (unsampled) sliding-mode simulation with located switching events and Filippov sliding."""
from .ideal import IdealResult, simulate_ideal
from .switching import SwitchingLaw, switching_law

__all__ = ["simulate_ideal", "IdealResult", "SwitchingLaw", "switching_law"]
