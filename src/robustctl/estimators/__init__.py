"""State and disturbance estimators that a law composes with (:func:`robustctl.controllers.observed.observed`).

Every estimator is importable from here; its module is imported on first use.
"""
from .._lazy import lazy as _lazy
from .base import Estimator

__getattr__, __dir__, __all__ = _lazy(__name__, {
    "DisturbanceObserver": "dob", "ExtendedStateObserver": "eso", "HighGainObserver": "high_gain",
    "ImplicitLevantDifferentiator": "implicit_levant",
    "LevantDifferentiator": "levant", "SuperTwistingObserver": "sta_observer", "UtkinObserver": "utkin_observer",
}, eager=("Estimator",))
