"""Desired joint trajectories as Drake systems.

A Drake System belongs to one Diagram, so every source here has :meth:`~ReusableSource.copy` (a new one
with the same arguments), and the loop builders take a copy when a source was already built into
another loop: one source object serves any number of loops."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    Demultiplexer,
    MatrixGain,
    Multiplexer,
    Sine,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial, Trajectory

from acpp_drake import validation

__all__ = [
    "CircleTaskTrajectory",
    "JointTrajectorySource",
    "ReusableSource",
    "SinusoidalJointTrajectory",
    "SinusoidalTorque",
    "as_joint_trajectory",
]


class ReusableSource(Diagram):
    """A source Diagram that records its constructor's arguments, so that :meth:`copy` builds an equal one."""

    def __init__(self, *arguments, **options):
        super().__init__()
        self._arguments = (arguments, options)
        self.used = False
        """Set by the loop builders once this source is built into a loop (a System belongs to one Diagram)."""

    def copy(self) -> ReusableSource:
        """A new source with the same arguments (and the same name)."""
        source = type(self)(*self._arguments[0], **self._arguments[1])
        source.set_name(self.get_name())
        return source


def as_joint_trajectory(desired, num_positions: int) -> Trajectory:
    """A Drake ``Trajectory`` of ``q_d(t)``: ``desired`` itself, or a constant one for a set-point vector.

    Args:
        desired: a Drake ``Trajectory`` (``num_positions x 1``) or a set-point (a vector, or a scalar for
            every joint).
        num_positions: the size of ``q``.

    Returns:
        ``desired``, or a constant ``PiecewisePolynomial`` at the set-point.

    Raises:
        ValueError: for a trajectory of the wrong shape, a set-point of the wrong length or a non-finite entry.
        TypeError: for a set-point that is not numeric.
    """
    if isinstance(desired, Trajectory):
        if desired.rows() != num_positions or desired.cols() != 1:
            raise ValueError(
                f"desired: the trajectory must be {num_positions}x1, got {desired.rows()}x{desired.cols()}"
            )
        return desired
    set_point = validation.vector(desired, num_positions, "desired")
    return PiecewisePolynomial(set_point.reshape(-1, 1))


class JointTrajectorySource(ReusableSource):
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
        super().__init__(desired, num_positions)
        n = num_positions
        self.trajectory = as_joint_trajectory(desired, n)
        builder = DiagramBuilder()
        source = builder.AddNamedSystem("q_d", TrajectorySource(self.trajectory, output_derivative_order=2))
        split = builder.AddNamedSystem("split", Demultiplexer([2 * n, n]))
        builder.Connect(source.get_output_port(), split.get_input_port())
        builder.ExportOutput(split.GetOutputPort("y0"), "desired_state")
        builder.ExportOutput(split.GetOutputPort("y1"), "desired_acceleration")
        builder.BuildInto(self)
        self.set_name("joint_trajectory_source")


class SinusoidalJointTrajectory(ReusableSource):
    """``q_d,j(t) = c_j + sum_k A_jk sin(w_k t + p_jk)`` with its exact derivatives, from Drake's ``Sine``: a
    persistently exciting joint trajectory (``K`` frequencies per joint).

    .. pydrake_system::

        name: SinusoidalJointTrajectory
        output_ports:
        - desired_state
        - desired_acceleration

    Args:
        center: ``c`` [rad] (``n``).
        amplitudes: ``A`` [rad] (``n x K``).
        angular_frequencies: ``w`` [rad/s] (``K``, > 0, shared by the joints, or ``n x K``).
        phases: ``p`` [rad] (``n x K``).

    Raises:
        ValueError: for an amplitude array whose size is not a multiple of ``n``, a frequency that is not > 0,
            the wrong number of frequencies or phases, or a non-finite entry.
        TypeError: for an argument that is not numeric.

    Every ``q_d,j`` stays within ``c_j +- sum_k |A_jk|`` (:attr:`reach`).
    """

    def __init__(self, center, amplitudes, angular_frequencies, phases):
        super().__init__(center, amplitudes, angular_frequencies, phases)
        center = validation.vector(center, np.size(center), "center")
        n = center.size
        amplitudes = validation.vector(np.ravel(amplitudes), np.size(amplitudes), "amplitudes")
        if amplitudes.size == 0 or amplitudes.size % n:
            raise ValueError(f"amplitudes: expected an n x K array with n = {n}, got {amplitudes.size} entries")
        K = amplitudes.size // n
        frequencies = np.asarray(angular_frequencies, dtype=float)
        if frequencies.shape == (K,):
            frequencies = np.tile(frequencies, (n, 1))
        frequencies = validation.positive_vector(np.ravel(frequencies), n * K, "angular_frequencies")
        phases = validation.vector(np.ravel(phases), n * K, "phases")
        self.reach = np.abs(amplitudes.reshape(n, K)).sum(axis=1)
        """``sum_k |A_jk|`` per joint: ``|q_d,j - c_j|`` never exceeds it."""
        builder = DiagramBuilder()
        sine = builder.AddNamedSystem(
            "sines", Sine(amplitudes=amplitudes, frequencies=frequencies, phases=phases, is_time_based=True)
        )
        total = np.kron(np.eye(n), np.ones((1, K)))  # sums the K sinusoids of each joint
        sums = [builder.AddNamedSystem(f"sum_{order}", MatrixGain(total)) for order in range(3)]
        for order, gain in enumerate(sums):
            builder.Connect(sine.GetOutputPort(f"y{order}"), gain.get_input_port())
        offset = builder.AddNamedSystem("center", ConstantVectorSource(center))
        position = builder.AddNamedSystem("position", Adder(2, n))
        builder.Connect(sums[0].get_output_port(), position.GetInputPort("u0"))
        builder.Connect(offset.get_output_port(), position.GetInputPort("u1"))
        state = builder.AddNamedSystem("state", Multiplexer([n, n]))
        builder.Connect(position.get_output_port(), state.GetInputPort("u0"))
        builder.Connect(sums[1].get_output_port(), state.GetInputPort("u1"))
        builder.ExportOutput(state.get_output_port(), "desired_state")
        builder.ExportOutput(sums[2].get_output_port(), "desired_acceleration")
        builder.BuildInto(self)
        self.set_name("sinusoidal_joint_trajectory")


class CircleTaskTrajectory(ReusableSource):
    """A circle ``x_d(t) = c + r (cos(w t + p) u + sin(w t + p) v)`` with its first two derivatives, from
    Drake's ``Sine`` systems. In the plane (``c`` of 2 entries) ``u, v`` are the coordinate axes (the AOSC
    paper's section IV: ``c = (0, 2)``, ``r = 0.1``, ``w = 1/4``); in space (``c`` of 3 entries) ``axes`` =
    ``(u, v)`` are two orthonormal vectors spanning the circle's plane.

    .. pydrake_system::

        name: CircleTaskTrajectory
        output_ports:
        - desired_task_trajectory

    The output is ``[x_d; xdot_d; xddot_d]`` (``3 d`` entries, ``d`` the size of ``c``).

    Args:
        center: ``c`` [m] (2 or 3 coordinates).
        radius: ``r`` [m] (> 0).
        angular_frequency: ``w`` [rad/s] (> 0).
        phase: ``p`` [rad].
        axes: ``(u, v)``, two orthonormal vectors of ``d`` coordinates (needed in space; None in the plane: the
            coordinate axes).

    Raises:
        ValueError: for a centre of other than 2 or 3 coordinates, a radius or frequency not > 0, a circle in
            space without ``axes``, or axes of the wrong shape or not orthonormal.
        TypeError: for an argument that is not numeric.
    """

    def __init__(
        self, center=(0.0, 2.0), radius: float = 0.1, angular_frequency: float = 0.25, phase: float = 0.0, axes=None
    ):
        super().__init__(center, radius, angular_frequency, phase, axes=axes)
        center = np.asarray(center, dtype=float)
        if center.shape not in ((2,), (3,)):
            raise ValueError(f"center: expected 2 or 3 coordinates, got shape {center.shape}")
        d = center.size
        center = validation.vector(center, d, "center")
        radius = validation.positive_scalar(radius, "radius")
        frequency = validation.positive_scalar(angular_frequency, "angular_frequency")
        phase = float(validation.vector(phase, 1, "phase")[0])
        if axes is None:
            if d == 3:
                raise ValueError("axes: a circle in space needs the two orthonormal vectors (u, v) of its plane")
            plane = np.eye(2)
        else:
            plane = np.asarray(axes, dtype=float).T
            if plane.shape != (d, 2) or not np.all(np.isfinite(plane)):
                raise ValueError(f"axes: expected two vectors of {d} coordinates, got {np.asarray(axes).tolist()}")
            if not np.allclose(plane.T @ plane, np.eye(2), atol=1e-9):
                raise ValueError(f"axes: the two vectors must be orthonormal, got {plane.T.tolist()}")
        builder = DiagramBuilder()
        # cos(w t + p) = sin(w t + p + pi/2); Sine's outputs are the value and its two time derivatives.
        sine = builder.AddNamedSystem(
            "circle",
            Sine(
                amplitudes=np.full(2, radius),
                frequencies=np.full(2, frequency),
                phases=np.array([phase + np.pi / 2, phase]),
                is_time_based=True,
            ),
        )
        offset = builder.AddNamedSystem("center", ConstantVectorSource(center))
        position = builder.AddNamedSystem("position", Adder(2, d))
        stack = builder.AddNamedSystem("stack", Multiplexer([d, d, d]))
        for k in range(3):  # the value and its first and second time derivatives, mapped into the plane
            output = sine.GetOutputPort(f"y{k}")
            if axes is not None:
                gain = builder.AddNamedSystem(f"plane{k}", MatrixGain(plane))
                builder.Connect(output, gain.get_input_port())
                output = gain.get_output_port()
            builder.Connect(output, position.GetInputPort("u0") if k == 0 else stack.GetInputPort(f"u{k}"))
        builder.Connect(offset.get_output_port(), position.GetInputPort("u1"))
        builder.Connect(position.get_output_port(), stack.GetInputPort("u0"))
        builder.ExportOutput(stack.get_output_port(), "desired_task_trajectory")
        builder.BuildInto(self)
        self.set_name("circle_task_trajectory")


class SinusoidalTorque(ReusableSource):
    """``tau_i(t) = a_i sin(w_i t + p_i)`` from Drake's ``Sine`` (the AOSC paper's null-space torque is
    ``a = (0.1, 0.1, 0.02)``, ``w = 1``, ``p = (0, pi/2, pi/2)``).

    .. pydrake_system::

        name: SinusoidalTorque
        output_ports:
        - nullspace_torque

    Args:
        amplitudes: ``a`` [N m], one per joint.
        angular_frequencies: ``w`` [rad/s] (> 0; a scalar or one per joint).
        phases: ``p`` [rad] (a scalar or one per joint).

    Raises:
        ValueError: for a frequency that is not > 0, a vector of the wrong length or a non-finite entry.
        TypeError: for an argument that is not numeric.
    """

    def __init__(self, amplitudes, angular_frequencies, phases):
        super().__init__(amplitudes, angular_frequencies, phases)
        amplitudes = validation.vector(amplitudes, np.size(amplitudes), "amplitudes")
        n = amplitudes.size
        builder = DiagramBuilder()
        sine = builder.AddNamedSystem(
            "sine",
            Sine(
                amplitudes=amplitudes,
                frequencies=validation.positive_vector(angular_frequencies, n, "angular_frequencies"),
                phases=validation.vector(phases, n, "phases"),
                is_time_based=True,
            ),
        )
        builder.ExportOutput(sine.GetOutputPort("y0"), "nullspace_torque")
        builder.BuildInto(self)
        self.set_name("sinusoidal_torque")
