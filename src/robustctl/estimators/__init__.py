"""State and disturbance estimators that a law composes with (:func:`robustctl.controllers.observed.observed`)."""
from .base import Estimator

__all__ = ["Estimator"]
