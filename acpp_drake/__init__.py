"""Adaptive manipulator control on Drake's systems framework: the ACPP controller of Fonseca, Adorno and
Fraisse, its baselines, and the adaptive operational-space controller of Tee and Yan.

The package is laid out by area, each a subpackage that exports its public names:

- :mod:`acpp_drake.arms`: a model by name, file or spec, the true and the control plant, plant effects;
- :mod:`acpp_drake.adaptation`: inertial parameters, regressors and their compiled kernels, update rules;
- :mod:`acpp_drake.controllers`: the laws as LeafSystems, and their compiled form;
- :mod:`acpp_drake.analysis`: metrics, conditioning monitors, sampled-loop stability, the gain rule;
- :mod:`acpp_drake.hardware`: the LCM controller, station and loop, safety checks;
- :mod:`acpp_drake.studies`: run specs, the executor and its store, the robustness study;

and :mod:`acpp_drake.diagrams` (the loop builders), :mod:`acpp_drake.trajectories`, :mod:`acpp_drake.config`,
:mod:`acpp_drake.cli`, :mod:`acpp_drake.reports`. The entry points are importable from the package itself:

>>> import acpp_drake
>>> plant = acpp_drake.make_control_plant("lbr4p")
>>> plant.num_velocities()
7

Docstrings cite the papers' errata by label (``ERRATA A1`` ... ``B8``): each is explained, with the code
that handles it and the test that shows it, in ``docs/ERRATA.md`` of the project.
"""

__version__ = "0.2.0.dev0"

from acpp_drake.adaptation import InertialRegressor
from acpp_drake.analysis import (
    Gains,
    InertiaConditioningMonitor,
    SampledLoop,
    largest_stable_period,
    natural_body_gains,
    rule_gains,
)
from acpp_drake.arms import (
    ArmSpec,
    Payload,
    PlantEffects,
    add_true_plant,
    load_arm,
    make_control_plant,
    make_true_plant,
    read_arm_spec,
)
from acpp_drake.controllers import (
    AdaptiveActuatorInertiaController,
    AdaptiveOperationalSpaceController,
    IDFLController,
    InertialParameterAdaptiveController,
    OperationalSpaceController,
    PDController,
    SampledInverseDynamicsController,
    TaskSpaceAdaptiveController,
    compile_controller,
)
from acpp_drake.diagrams import build_joint_space_loop, build_operational_space_loop, simulate
from acpp_drake.hardware import build_lcm_controller, build_lcm_station, simulate_lcm_loop
from acpp_drake.studies import JointSpaceRun, draw_true_plants, execute_all, recommend, summarize_laws
from acpp_drake.trajectories import CircleTaskTrajectory, SinusoidalJointTrajectory

__all__ = [
    "AdaptiveActuatorInertiaController",
    "AdaptiveOperationalSpaceController",
    "ArmSpec",
    "CircleTaskTrajectory",
    "Gains",
    "IDFLController",
    "InertiaConditioningMonitor",
    "InertialParameterAdaptiveController",
    "InertialRegressor",
    "JointSpaceRun",
    "OperationalSpaceController",
    "PDController",
    "Payload",
    "PlantEffects",
    "SampledInverseDynamicsController",
    "SampledLoop",
    "SinusoidalJointTrajectory",
    "TaskSpaceAdaptiveController",
    "__version__",
    "add_true_plant",
    "build_joint_space_loop",
    "build_lcm_controller",
    "build_lcm_station",
    "build_operational_space_loop",
    "compile_controller",
    "draw_true_plants",
    "execute_all",
    "largest_stable_period",
    "load_arm",
    "make_control_plant",
    "make_true_plant",
    "natural_body_gains",
    "read_arm_spec",
    "recommend",
    "rule_gains",
    "simulate",
    "simulate_lcm_loop",
    "summarize_laws",
]
