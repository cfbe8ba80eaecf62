"""Disturbances acting on the true plant (never seen by controllers)."""
from .base import Disturbance, GaussianNoise
from .sines import SumOfSines
from .zero import NoDisturbance

__all__ = ["Disturbance", "GaussianNoise", "NoDisturbance", "SumOfSines"]
