"""The arm and its plants: a model by name, file or spec, the true plant (links + reflected rotor inertia)
and the control plant, their rigid-body terms, the effects a real arm adds, and the set-ups derived from an arm.
"""

from acpp_drake.arms.dynamics import RigidBodyTerms
from acpp_drake.arms.effects import MeasuredState, PlantEffects, applied_effort_limits, apply_damping, saturated_samples
from acpp_drake.arms.parsing import add_model, rated_effort_limits
from acpp_drake.arms.plants import (
    CAMERA_POSES,
    Payload,
    add_true_plant,
    file_reflected_inertia,
    joint_names,
    load_arm,
    make_control_plant,
    make_true_plant,
    payload_body,
    plant_reflected_inertia,
    true_reflected_inertia,
)
from acpp_drake.arms.setups import (
    CIRCLE_RADIUS_FRACTION,
    ESTIMATE_FRACTION,
    STEP_FRACTION,
    STEP_LIMIT,
    check_circle,
    circle_through_tip,
    complete_circle,
    initial_rotor_estimate,
    joint_ranges,
    nullspace_torque,
    set_point,
    task_rows,
    tip_body,
    working_posture,
)
from acpp_drake.arms.specs import (
    ACTUATOR_SETS,
    ARM_NAMES,
    DEFAULT_ACTUATOR_SET,
    LARGEST_REFLECTED_INERTIA,
    MODEL_FILES,
    SPEC_KEYS,
    ActuatorSet,
    ArmSpec,
    ModelSource,
    arm_name,
    arm_spec,
    check_packages,
    example_robot_data_folder,
    make_arm_spec,
    model_file,
    models_directory,
    offline_package_cache,
    read_arm_spec,
)

__all__ = ["ACTUATOR_SETS", "ARM_NAMES", "ActuatorSet", "ArmSpec", "DEFAULT_ACTUATOR_SET", "LARGEST_REFLECTED_INERTIA", "MODEL_FILES", "ModelSource", "SPEC_KEYS", "arm_name", "arm_spec", "check_packages", "example_robot_data_folder", "make_arm_spec", "model_file", "models_directory", "offline_package_cache", "read_arm_spec", "add_model", "rated_effort_limits", "CAMERA_POSES", "Payload", "add_true_plant", "file_reflected_inertia", "joint_names", "load_arm", "make_control_plant", "make_true_plant", "payload_body", "plant_reflected_inertia", "true_reflected_inertia", "RigidBodyTerms", "MeasuredState", "PlantEffects", "apply_damping", "applied_effort_limits", "saturated_samples", "CIRCLE_RADIUS_FRACTION", "ESTIMATE_FRACTION", "STEP_FRACTION", "STEP_LIMIT", "check_circle", "circle_through_tip", "complete_circle", "initial_rotor_estimate", "joint_ranges", "nullspace_torque", "set_point", "task_rows", "tip_body", "working_posture"]
