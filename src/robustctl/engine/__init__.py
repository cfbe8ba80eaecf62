"""The sampled-data engine: the one owner of the time loop."""
from .result import SimResult, Status
from .simulate import simulate
from .tableaus import METHODS, ButcherTableau

__all__ = ["simulate", "SimResult", "Status", "METHODS", "ButcherTableau"]
