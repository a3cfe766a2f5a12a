"""What the adaptive laws estimate and how: inertial parameters and the regressor, the compute backends and
their compiled kernels, the task-point kinematics, the update rules, and the operational-space
parameterisations of Tee & Yan.
"""

from acpp_drake.adaptation.backends import BACKENDS, BackendNotice, check_backend, compiled_backend
from acpp_drake.adaptation.kernels import (
    PRISMATIC,
    REVOLUTE,
    WELD,
    TaskPoint,
    UnsupportedTree,
    WrenchMaps,
    available,
    tree_of,
)
from acpp_drake.adaptation.operational_space import KNOWN_PARAMETER, InertialParameterBasis, OperationalSpaceRegressors
from acpp_drake.adaptation.parameters import (
    BASIS,
    BASIS_FLAT,
    BASIS_INVERSE,
    BASIS_INVERSE_C,
    DUAL_FLAT,
    PARAMETER_NAMES,
    dual_matrices,
    dual_matrix,
    is_physically_consistent,
    parameters_from_pseudo_inertia,
    parameters_from_pseudo_inertias,
    parameters_from_spatial_inertia,
    pseudo_inertia,
    pseudo_inertias,
    rotational_inertia_matrix,
    spatial_inertia,
)
from acpp_drake.adaptation.regressor import (
    InertialRegressor,
    body_jacobians,
    identifiability,
    moving_bodies,
    stacked_regressor,
)
from acpp_drake.adaptation.robust_regressor import (
    num_robust_parameters,
    psi_A,
    psi_B,
    psi_C,
    quadratic_monomials,
    robust_products,
    robust_regressor,
)
from acpp_drake.adaptation.step_kernels import natural_steps, positive_steps, products, project_parameters, within
from acpp_drake.adaptation.task_kinematics import (
    TaskKinematics,
    adjugate,
    determinant,
    generalized_cross_product,
    posture_reaching,
    probe_positions,
)
from acpp_drake.adaptation.update_rules import (
    acpp_euler_step,
    box_euler_step,
    log_det_metrics,
    natural_parameter_step,
    natural_positive_step,
    natural_pseudo_inertia_step,
    project_pseudo_inertias,
)

__all__ = ["BASIS", "BASIS_FLAT", "BASIS_INVERSE", "BASIS_INVERSE_C", "DUAL_FLAT", "PARAMETER_NAMES", "dual_matrices", "dual_matrix", "is_physically_consistent", "parameters_from_pseudo_inertia", "parameters_from_pseudo_inertias", "parameters_from_spatial_inertia", "pseudo_inertia", "pseudo_inertias", "rotational_inertia_matrix", "spatial_inertia", "BACKENDS", "BackendNotice", "check_backend", "compiled_backend", "PRISMATIC", "REVOLUTE", "TaskPoint", "UnsupportedTree", "WELD", "WrenchMaps", "available", "tree_of", "natural_steps", "positive_steps", "products", "project_parameters", "within", "InertialRegressor", "body_jacobians", "identifiability", "moving_bodies", "stacked_regressor", "TaskKinematics", "adjugate", "determinant", "generalized_cross_product", "posture_reaching", "probe_positions", "acpp_euler_step", "box_euler_step", "log_det_metrics", "natural_parameter_step", "natural_positive_step", "natural_pseudo_inertia_step", "project_pseudo_inertias", "InertialParameterBasis", "KNOWN_PARAMETER", "OperationalSpaceRegressors", "num_robust_parameters", "psi_A", "psi_B", "psi_C", "quadratic_monomials", "robust_products", "robust_regressor"]
