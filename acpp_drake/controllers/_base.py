"""Sampled controllers: the LeafSystem skeleton shared by every law in this package."""

from __future__ import annotations

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from acpp_drake import validation
from acpp_drake.arms.dynamics import RigidBodyTerms

__all__ = ["DIVERGENCE_FACTOR", "LONGEST_PERIOD", "JointSpaceController", "SampledController", "torque_runaway_message"]

_sum = np.add.reduce  # ndarray.sum without its Python wrapper (this runs on every sample)

DIVERGENCE_FACTOR = 1.0e4
"""A torque beyond this many times its actuator's effort limit, or an estimate beyond this many times its model
scale (:class:`~acpp_drake.controllers.InertialParameterAdaptiveController`), has run away: the law raises,
naming it and the time, instead of commanding or computing with it."""

LONGEST_PERIOD = 1.0
"""[s] The longest sampling period a law takes: a joint's sampled velocity loop needs ``K_v T / H < 2``, and the
largest stable periods measured here are tenths of a second (the LBR4+'s PD 0.46 s); a longer one is a unit
mistake (``period: 25`` meant milliseconds)."""


def torque_runaway_message(name: str, time: float, generalized_force: np.ndarray, torque_limit: np.ndarray) -> str:
    """What a law says when its torque is non-finite or beyond ``torque_limit`` (:data:`DIVERGENCE_FACTOR`
    times the effort limits), the same words for a Python law and its compiled Diagram.

    Args:
        name: the law's name.
        time: the sample's time [s].
        generalized_force: the torque, one entry per generalized velocity.
        torque_limit: the bounds it broke, likewise.

    Returns:
        the message.
    """
    if not np.all(np.isfinite(generalized_force)):
        return f"{name}: the torque became non-finite at t = {time:.6g} s (diverging run?)"
    j = int(np.argmax(np.abs(generalized_force) / torque_limit))
    return (
        f"{name}: the torque of generalized velocity {j} ran away at t = {time:.6g} s: {generalized_force[j]:.6g}, "
        f"beyond {DIVERGENCE_FACTOR:g} x its effort limit {torque_limit[j] / DIVERGENCE_FACTOR:.3g} (diverging run)"
    )


class SampledController(LeafSystem):
    """A controller sampled at period ``T`` whose torque and estimates live in discrete state.

    Sampling semantics: the periodic update at ``t_k = k T`` (``k = 0, 1, ...``) reads every input at
    ``t_k``, computes the torque ``u_k`` and the next estimates, and stores them. The ``actuation`` output
    is that stored torque, so ``u_k`` acts on the plant over ``[t_k, t_k+1)``: a zero-order hold without
    computational delay, the same as sampling a continuous controller through Drake's ``ZeroOrderHold``
    at ``T``. Outputs have no direct feedthrough. Estimates follow an Euler step ``a[k+1] = a[k] + T adot[k]``
    and ``u_k`` uses ``a[k]``. A non-finite value on an input port, or a torque that is non-finite or beyond
    :data:`DIVERGENCE_FACTOR` times the control plant's effort limit (where it declares one), raises a
    ``RuntimeError`` naming the controller, the port or joint and the sample time.

    What a logger sees at ``t_k`` (Drake publishes before the discrete update at the same time): the
    ``actuation`` held over ``[t_k-1, t_k)`` (zero at ``t_0``: nothing was held before, as with Drake's
    ``ZeroOrderHold``), the estimates ``a[k]`` that ``u_k`` uses, and each *reported* quantity (a value
    the law computes for its outputs only, e.g. a task error) as computed at ``t_k-1``. At ``t_0`` there is
    no earlier sample, so an initialization event (Drake's convention) evaluates the law once at the
    initial state and stores its reported quantities only: a log reads truthful values from sample 0 on
    (the reported values at ``t_0`` and ``t_1`` are then both those of ``t_0``), and the torque and the
    estimates are not touched.

    Subclasses declare their inputs (:meth:`_declare_input`) and extra state groups
    (:meth:`declare_state`) and implement ``_control(context, inputs) -> (tau, [next value per group])``
    with ``inputs`` every input port's value stacked in declaration order (an unconnected optional port
    reads as zeros) and ``tau`` in generalized forces; it is mapped to the plant's actuator order here.
    Stacking costs one copy and buys one finiteness check for all ports and, for the laws that are linear
    in their inputs, one matrix product for every linear quantity of the law.

    Args:
        control_plant: the model the law computes with: a finalized, fully actuated MultibodyPlant (kept
            alive by the controller).
        period: the sampling period ``T`` [s].

    Raises:
        TypeError: if ``control_plant`` is not a MultibodyPlant or ``period`` not a real number.
        ValueError: if ``control_plant`` is not finalized, not fully actuated (one actuator per velocity) or
            has more positions than velocities, or ``period`` is not > 0 or is longer than ``LONGEST_PERIOD`` (1 s).
    """

    def __init__(self, control_plant: MultibodyPlant, period: float):
        super().__init__()
        self._terms = RigidBodyTerms(control_plant)
        self.set_name(type(self).__name__)
        self._n = self._terms.num_velocities
        self._period = validation.positive_scalar(period, "period")
        if self._period > LONGEST_PERIOD:
            raise ValueError(
                f"period: {self._period:g} s is longer than any sampled arm loop is stable at ({LONGEST_PERIOD:g} s at most); "
                f"periods are in seconds ({self._period:g} ms is {self._period * 1e-3:g} s)"
            )
        self._inputs: list = []
        self._groups: list = []
        # The actuation matrix B is a permutation (checked); None when it is the identity.
        B_transpose = self._terms.actuation_from_generalized
        self._to_actuation = None if np.array_equal(B_transpose, np.eye(self._n)) else B_transpose
        self._torque_index = self.DeclareDiscreteState(self._n)
        self.DeclareStateOutputPort("actuation", self._torque_index)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self._reported: list = []
        plant = control_plant
        limits = np.array([plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()])
        # Per generalized force (tau is mapped to actuator order after the check): inf where none is declared.
        self._torque_limit = DIVERGENCE_FACTOR * limits[np.argmax(B_transpose, axis=0)]

    @property
    def period(self) -> float:
        """The sampling period ``T`` [s]."""
        return self._period

    @property
    def control_plant(self) -> MultibodyPlant:
        """The model this controller computes with (kept alive by the controller)."""
        return self._terms.plant

    @property
    def rigid_body_terms(self) -> RigidBodyTerms:
        """The control plant's rigid-body terms this controller computes with."""
        return self._terms

    @property
    def to_actuation(self) -> np.ndarray | None:
        """The permutation ``B^T`` that orders generalized forces as actuators (a copy), or None when the plant's
        actuators are in joint-velocity order."""
        return None if self._to_actuation is None else self._to_actuation.copy()

    @property
    def torque_limit(self) -> np.ndarray:
        """Per generalized force, the torque [N m] above which a sample is a runaway (``DIVERGENCE_FACTOR`` x the
        actuator's effort limit; inf where none is declared), a copy."""
        return self._torque_limit.copy()

    def _declare_input(self, name: str, size: int, optional: bool = False):
        """Declares a vector input; an ``optional`` one reads as zero when left unconnected."""
        port = self.DeclareVectorInputPort(name, size)
        self._inputs.append((port, np.zeros(size) if optional else None))
        return port

    def declare_state(self, initial, output: str | None = None, reported: bool = False):
        """Declares a discrete state group updated by ``_control`` (and an output port showing it): for the law
        itself and for a component that keeps estimates on its behalf (``SlotineLiAdaptation``). Call it in
        ``__init__`` only; the groups follow the held torque in the order they are declared.

        A ``reported`` group holds a quantity computed for the outputs only (not fed back into the law);
        it is also set at initialization (class docstring).

        Args:
            initial: the group's initial value.
            output: the name of an output port showing the group, or None.
            reported: whether the group holds a quantity computed for the outputs only (not fed back into the
                law); such a group is also set at initialization.

        Returns:
            the group's discrete state index.
        """
        index = self.DeclareDiscreteState(np.asarray(initial, dtype=float))
        self._groups.append(index)
        if output is not None:
            self.DeclareStateOutputPort(output, index)
        if reported:
            if not self._reported:
                self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
            self._reported.append(len(self._groups) - 1)
        return index

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        generalized_force, next_values = self._evaluate(context)
        discrete_state.set_value(self._torque_index, generalized_force)
        for index, value in zip(self._groups, next_values):
            discrete_state.set_value(index, value)

    def _initialize(self, context: Context, discrete_state: DiscreteValues) -> None:
        _, next_values = self._evaluate(context)
        for group in self._reported:
            discrete_state.set_value(self._groups[group], next_values[group])

    def _evaluate(self, context: Context):
        """``(torque in actuator order, [next value of each state group])`` from the inputs at this sample."""
        inputs = np.concatenate(
            [
                default if default is not None and not port.HasValue(context) else port.Eval(context)
                for port, default in self._inputs
            ]
        )
        if not math.isfinite(_sum(inputs)):  # NaN and inf propagate through the sum: one check for every port
            self._raise_non_finite(context, inputs)
        generalized_force, next_values = self._control(context, inputs)
        if not (np.abs(generalized_force) <= self._torque_limit).all():  # False for NaN too
            self._raise_torque(context, generalized_force)
        if self._to_actuation is not None:
            generalized_force = self._to_actuation @ generalized_force
        return generalized_force, next_values

    def _raise_torque(self, context, generalized_force):
        raise RuntimeError(
            torque_runaway_message(self.get_name(), context.get_time(), generalized_force, self._torque_limit)
        )

    def _raise_non_finite(self, context, inputs):
        start = 0
        for port, _ in self._inputs:
            stop = start + port.size()
            if not np.all(np.isfinite(inputs[start:stop])):
                raise RuntimeError(
                    f"{self.get_name()}: input port '{port.get_name()}' holds a non-finite value at t = {context.get_time():.6g} s"
                )
            start = stop
        # Every entry is finite: the sum overflowed on huge values, which the torque check judges.

    def _control(self, context, inputs):
        """Returns ``(tau, [next value of each declared state group])`` for one sample; ``inputs`` is every
        input port's value stacked in declaration order."""
        raise NotImplementedError


class JointSpaceController(SampledController):
    """Joint-space ports: ``estimated_state`` ``[q; v]``, ``desired_state`` ``[q_d; v_d]`` and the optional
    ``desired_acceleration`` (zero when unconnected); output ``actuation``. Sampling: :class:`SampledController`.

    Subclasses implement ``_control(context, u) -> (tau, [next group values])`` with the stacked inputs
    ``u = [q; v; q_d; v_d; qddot_d]`` (``5 n``); :meth:`_input_map` builds the matrices that act on it.

    Args:
        control_plant: the model the law computes with: a finalized, fully actuated MultibodyPlant (kept alive
            by the controller).
        period: the sampling period ``T`` [s].

    Raises:
        TypeError: as :class:`SampledController`.
        ValueError: as :class:`SampledController`.
    """

    def __init__(self, control_plant: MultibodyPlant, period: float):
        super().__init__(control_plant, period)
        n = self._n
        self._declare_input("estimated_state", 2 * n)
        self._declare_input("desired_state", 2 * n)
        self._declare_input("desired_acceleration", n, optional=True)

    def input_map(self, q, v, q_d, v_d, a_d) -> np.ndarray:
        """The ``(rows, 5 n)`` matrix ``[q, v, q_d, v_d, a_d]`` acting on the stacked inputs
        ``u = [q; v; q_d; v_d; qddot_d]``: how a law that is linear in its inputs is described.

        Args:
            q: the block on ``q``: a scalar (times the identity) or an ``(rows, n)`` matrix.
            v: the block on ``v``, alike.
            q_d: the block on ``q_d``, alike.
            v_d: the block on ``v_d``, alike.
            a_d: the block on ``qddot_d``, alike.

        Returns:
            the matrix.
        """
        blocks = [
            block * np.eye(self._n) if np.ndim(block) == 0 else np.asarray(block, dtype=float)
            for block in (q, v, q_d, v_d, a_d)
        ]
        return np.hstack(blocks)
