"""Control laws: one per file, each built from a nominal model only.

Every law is importable from here (``from robustctl.controllers import SlidingMode``); its module is
imported on first use, so ``dir()`` and tab completion list them all without importing any.
"""
from .._lazy import lazy as _lazy
from .base import Controller

__getattr__, __dir__, __all__ = _lazy(__name__, {
    "AdaptiveInputGain": "adaptive", "AdaptiveSMC": "adaptive_smc",
    "adaptive_smc_bounds": "adaptive_smc", "AdaptiveSuperTwisting": "adaptive_super_twisting", "Backstepping": "backstepping", "ComposedSMC": "composed_smc",
    "ConstantControl": "constant", "DiscreteReaching": "discrete_smc", "DiscreteSMC": "discrete_smc",
    "EventTriggeredSMC": "event_triggered_smc", "event_triggered_bounds": "event_triggered_smc",
    "HierarchicalSMC": "hierarchical_smc", "RSlidingChannels": "hosm_channels", "MonitoringSwitch": "monitoring_switch",
    "NestedHOSM": "nested_hosm", "Nussbaum": "nussbaum", "Observed": "observed",
    "check_differentiation_order": "observed", "PidQuadrotor": "pid_quadrotor",
    "QuasiContinuousHOSM": "quasi_continuous",
    "pid_gains_by_placement": "pid_quadrotor", "Rise": "rise", "RiseQuadrotor": "rise_quadrotor",
    "AntiWindup": "rise_quadrotor_aw", "RiseQuadrotorAW": "rise_quadrotor_aw", "Inverse": "rise_sja",
    "Mu0Sign": "rise_sja", "RiseSja": "rise_sja", "SequentialSMC": "sequential_smc",
    "SequentialSmcCartPole": "sequential_smc_cartpole", "SlidingMode": "smc", "Switching": "smc",
    "Channels": "smc_channels", "NominalChannels": "smc_channels", "SmcQuadrotor": "smc_quadrotor", "Reaching": "smc_reaching",
    "Surface": "smc_surfaces", "SelfReconfiguringSMC": "srsmc", "StateFeedback": "state_feedback",
    "StateSMC": "state_smc", "Stepper": "stepper", "SurfaceLaw": "surface", "Twisting": "twisting",
    "twisting_conditions": "twisting", "VscSwitch": "vsc_switch", "UnitVectorSTA": "unit_vector_sta",
    "IntegralSMC": "integral_smc", "ContinuousTwisting": "continuous_twisting",
    "continuous_twisting_gains": "continuous_twisting", "GeneralizedSuperTwisting": "generalized_super_twisting",
    "ImplicitSuperTwisting": "implicit_super_twisting",
}, eager=("Controller",))
