"""Drake's C++ ``InverseDynamicsController`` sampled at T, as a reference for the Python laws."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ZeroOrderHold

from acpp_drake import validation

__all__ = ["SampledInverseDynamicsController"]


class SampledInverseDynamicsController(Diagram):
    """Drake's ``InverseDynamicsController`` (``ki = 0``) followed by a ``ZeroOrderHold`` at ``period``.

    The hold samples the continuous law at ``t_k`` and holds it over ``[t_k, t_k+1)``, the sampling
    semantics of :class:`~acpp_drake.controllers.SampledController`, so this diagram computes the same
    torque as :class:`~acpp_drake.controllers.IDFLController` with diagonal gains. The control plant is
    kept referenced here: Drake's controller does not keep it alive.

    .. pydrake_system::

        name: SampledInverseDynamicsController
        input_ports:
        - estimated_state
        - desired_state
        - desired_acceleration
        output_ports:
        - actuation

    Args:
        control_plant: finalized, fully actuated MultibodyPlant.
        kp: the diagonal position gain ``K_p`` [1/s^2]: a positive scalar or one per joint (Drake's ``kp``).
        kv: the diagonal velocity gain ``K_v`` [1/s], alike (Drake's ``kd``).
        period: sampling period ``T`` [s].
    """

    def __init__(self, control_plant: MultibodyPlant, *, kp, kv, period: float):
        super().__init__()
        n = validation.fully_actuated_plant(control_plant, "control_plant").shape[0]
        self.period = validation.positive_scalar(period, "period")
        self.control_plant = control_plant
        builder = DiagramBuilder()
        idc = builder.AddNamedSystem(
            "inverse_dynamics_controller",
            InverseDynamicsController(
                control_plant,
                kp=validation.positive_vector(kp, n, "kp"),
                ki=np.zeros(n),
                kd=validation.positive_vector(kv, n, "kv"),
                has_reference_acceleration=True,
            ),
        )
        hold = builder.AddNamedSystem("zero_order_hold", ZeroOrderHold(self.period, n))
        builder.Connect(idc.get_output_port_control(), hold.get_input_port())
        builder.ExportInput(idc.get_input_port_estimated_state(), "estimated_state")
        builder.ExportInput(idc.get_input_port_desired_state(), "desired_state")
        builder.ExportInput(idc.get_input_port_desired_acceleration(), "desired_acceleration")
        builder.ExportOutput(hold.get_output_port(), "actuation")
        builder.BuildInto(self)
        self.set_name("SampledInverseDynamicsController")
