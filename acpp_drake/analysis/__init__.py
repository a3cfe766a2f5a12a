"""What is computed about a loop: metrics of a run, the conditioning monitors, the stability of the sampled
loop, the model error a law starts from, and the gain rule.
"""

from acpp_drake.analysis.gain_rule import (
    PAPER_GAINS,
    GainRuleWarning,
    Gains,
    coupled_ratio,
    joint_inertia_bounds,
    rule_gains,
    task_postures,
)
from acpp_drake.analysis.metrics import joint_space_summary, settling_time
from acpp_drake.analysis.model_error import (
    adapted_parameters,
    gravity_error_bound,
    gravity_terms,
    gravity_torque,
    integral_settling_time,
    largest_plausible_parameters,
    natural_body_gains,
)
from acpp_drake.analysis.monitors import (
    EIGENVALUE_MARGIN,
    MAX_ENUMERATED_CORNERS_DIMENSION,
    ROUNDING_MARGIN,
    ConditionBound,
    InertiaConditioningMonitor,
    condition_number_bound,
    estimated_min_eigenvalues,
)
from acpp_drake.analysis.stability import (
    OnePeriodMap,
    SampledLoop,
    largest_stable_period,
    one_period_map,
    spectral_radius_curve,
)

__all__ = [
    "EIGENVALUE_MARGIN",
    "MAX_ENUMERATED_CORNERS_DIMENSION",
    "PAPER_GAINS",
    "ROUNDING_MARGIN",
    "ConditionBound",
    "GainRuleWarning",
    "Gains",
    "InertiaConditioningMonitor",
    "OnePeriodMap",
    "SampledLoop",
    "adapted_parameters",
    "condition_number_bound",
    "coupled_ratio",
    "estimated_min_eigenvalues",
    "gravity_error_bound",
    "gravity_terms",
    "gravity_torque",
    "integral_settling_time",
    "joint_inertia_bounds",
    "joint_space_summary",
    "largest_plausible_parameters",
    "largest_stable_period",
    "natural_body_gains",
    "one_period_map",
    "rule_gains",
    "settling_time",
    "spectral_radius_curve",
    "task_postures",
]
