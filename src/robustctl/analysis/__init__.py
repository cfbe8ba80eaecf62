"""Analysis tools: metrics on batches, LTI design (python-control), linearisation, equivalent control, Filippov,
chattering behind an actuator (describing functions and LPRS).

Each tool is importable from here (``from robustctl.analysis import settling_time``); its module is imported
on first use, so ``dir()`` and tab completion list them without importing any.
"""
from .._lazy import lazy as _lazy

__getattr__, __dir__, __all__ = _lazy(__name__, {
    "AccuracyOrder": "accuracy_order", "LagOrder": "accuracy_order",
    "accuracy_orders": "accuracy_order", "lag_order": "accuracy_order",
    "LinearizationVerdict": "linearization", "jacobian": "linearization", "classify": "linearization",
    "controllability_rank": "lti", "place_gain": "lti", "closed_loop_eigenvalues": "lti", "lqr_gain": "lti",
    "settling_time": "metrics", "joint_settling_time": "metrics", "rms": "metrics", "iae": "metrics",
    "ise": "metrics", "peak": "metrics", "reaching_time": "metrics", "chattering": "metrics",
    "max_increment": "metrics",
    "run_chunked": "montecarlo", "tracking_summary": "montecarlo", "settled_by": "montecarlo",
    "GainCheck": "rise_gain", "estimate_bounds": "rise_gain", "check_gain": "rise_gain", "Assumption4": "rise_gain",
    "check_assumption4": "rise_gain", "nd_along_reference": "rise_gain",
    "Assumption3": "sja", "check_assumption3": "sja",
    "equivalent_control": "sliding", "sliding_dynamics": "sliding", "filippov_velocity": "sliding",
    "reversal_overshoot": "sliding", "sign_law_band": "sliding",
    "ConditionCheck": "srsmc_condition", "check_condition": "srsmc_condition", "sampling_check": "srsmc_condition",
    "recapture_check": "srsmc_condition", "quadrotor_terms": "srsmc_condition", "scalar_terms": "srsmc_condition",
    "LagCheck": "srsmc_lag", "lag_check": "srsmc_lag", "lag_table": "srsmc_lag", "lag_ratios": "srsmc_lag",
    "chattering_ratio": "srsmc_lag", "decide": "srsmc_lag",
    "Loop": "limit_cycle", "LimitCycle": "limit_cycle", "first_order_actuator": "limit_cycle",
    "second_order_actuator": "limit_cycle", "sampling_delay": "limit_cycle", "relay_df": "limit_cycle",
    "saturation_df": "limit_cycle", "super_twisting_df": "limit_cycle", "lprs": "limit_cycle",
    "relay_lprs": "limit_cycle", "measure_cycle": "limit_cycle", "relay_df_gain": "limit_cycle",
    "saturation_df_gain": "limit_cycle", "super_twisting_df_gain": "limit_cycle",
    "STAGainCheck": "sta_gain", "lyapunov_margin": "sta_gain", "check_super_twisting": "sta_gain",
    "UnitVectorSTACheck": "sta_gain", "check_unit_vector_sta": "sta_gain",
})
