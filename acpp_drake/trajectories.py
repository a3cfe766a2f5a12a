"""Desired joint trajectories as Drake systems."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial, Trajectory

from acpp_drake import validation


def as_joint_trajectory(desired, num_positions: int) -> Trajectory:
    """A Drake ``Trajectory`` of ``q_d(t)``: ``desired`` itself, or a constant one for a set-point vector."""
    if isinstance(desired, Trajectory):
        if desired.rows() != num_positions or desired.cols() != 1:
            raise ValueError(
                f"desired: the trajectory must be {num_positions}x1, got {desired.rows()}x{desired.cols()}"
            )
        return desired
    set_point = validation.vector(desired, num_positions, "desired")
    return PiecewisePolynomial(set_point.reshape(-1, 1))


class JointTrajectorySource(Diagram):
    """Outputs ``[q_d; qdot_d]`` and ``qddot_d`` of a joint trajectory or a constant set-point.

    .. pydrake_system::

        name: JointTrajectorySource
        output_ports:
        - desired_state
        - desired_acceleration

    Args:
        desired: a Drake ``Trajectory`` with ``num_positions`` rows (differentiated twice by Drake), or a
            set-point vector (velocity and acceleration zero).
        num_positions: the size of ``q``.
    """

    def __init__(self, desired, num_positions: int):
        super().__init__()
        n = num_positions
        self.trajectory = as_joint_trajectory(desired, n)
        builder = DiagramBuilder()
        source = builder.AddNamedSystem("q_d", TrajectorySource(self.trajectory, output_derivative_order=2))
        split = builder.AddNamedSystem("split", Demultiplexer([2 * n, n]))
        builder.Connect(source.get_output_port(), split.get_input_port())
        builder.ExportOutput(split.get_output_port(0), "desired_state")
        builder.ExportOutput(split.get_output_port(1), "desired_acceleration")
        builder.BuildInto(self)
        self.set_name("joint_trajectory_source")
