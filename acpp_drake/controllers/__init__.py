"""The control laws as Drake LeafSystems (joint space: IDFL, PD, ACPP, the full-parameter laws, Drake's IDC; task and operational space: the task-space Slotine-Li law, Khatib's and Tee & Yan's), all sampled at a period T with the torque held in state."""

from acpp_drake.controllers._base import DIVERGENCE_FACTOR, JointSpaceController, SampledController
from acpp_drake.controllers.acpp import PROJECTIONS, AdaptiveActuatorInertiaController, BelowBetaWarning
from acpp_drake.controllers.compiled import (
    COMPILABLE,
    CompiledController,
    compile_controller,
)  # last: it builds on the laws
from acpp_drake.controllers.drake_idc import SampledInverseDynamicsController
from acpp_drake.controllers.idfl import IDFLController
from acpp_drake.controllers.inertial_adaptive import InertialParameterAdaptiveController
from acpp_drake.controllers.joint_pd import PDController
from acpp_drake.controllers.operational_space import (
    AdaptiveOperationalSpaceController,
    OperationalSpaceController,
)
from acpp_drake.controllers.slotine_li import RULES, AdaptationOptions
from acpp_drake.controllers.task_space_adaptive import NULLSPACE_OBJECTIVES, TaskSpaceAdaptiveController

__all__ = [
    "COMPILABLE",
    "DIVERGENCE_FACTOR",
    "NULLSPACE_OBJECTIVES",
    "PROJECTIONS",
    "RULES",
    "AdaptationOptions",
    "AdaptiveActuatorInertiaController",
    "AdaptiveOperationalSpaceController",
    "BelowBetaWarning",
    "CompiledController",
    "IDFLController",
    "InertialParameterAdaptiveController",
    "JointSpaceController",
    "OperationalSpaceController",
    "PDController",
    "SampledController",
    "SampledInverseDynamicsController",
    "TaskSpaceAdaptiveController",
    "compile_controller",
]
