"""Sampled controllers: the LeafSystem skeleton shared by every law in this package."""

from __future__ import annotations

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from acpp_drake import validation
from acpp_drake.dynamics import RigidBodyTerms

_sum = np.add.reduce  # ndarray.sum without its Python wrapper (this runs on every sample)


class SampledController(LeafSystem):
    """A controller sampled at period ``T`` whose torque and estimates live in discrete state.

    Sampling semantics: the periodic update at ``t_k = k T`` (``k = 0, 1, ...``) reads every input at
    ``t_k``, computes the torque ``u_k`` and the next estimates, and stores them. The ``actuation`` output
    is that stored torque, so ``u_k`` acts on the plant over ``[t_k, t_k+1)``: a zero-order hold without
    computational delay, the same as sampling a continuous controller through Drake's ``ZeroOrderHold``
    at ``T``. Outputs have no direct feedthrough. Estimates follow an Euler step ``a[k+1] = a[k] + T adot[k]``
    and ``u_k`` uses ``a[k]``. A non-finite value on an input port, or a non-finite torque, raises a
    ``RuntimeError`` naming the controller, the port and the sample time.

    Subclasses declare their inputs (:meth:`_declare_input`) and extra state groups
    (:meth:`_declare_state`) and implement ``_control(context, *inputs) -> (tau, [next value per group])``
    with ``tau`` in generalized forces; it is mapped to the plant's actuator order here.
    """

    def __init__(self, control_plant: MultibodyPlant, period: float):
        super().__init__()
        self._terms = RigidBodyTerms(control_plant)
        self.set_name(type(self).__name__)
        self._n = self._terms.num_velocities
        self._period = validation.positive_scalar(period, "period")
        self._inputs: list = []
        self._groups: list = []
        # The actuation matrix B is a permutation (checked); None when it is the identity.
        B_transpose = self._terms.actuation_from_generalized
        self._to_actuation = None if np.array_equal(B_transpose, np.eye(self._n)) else B_transpose
        self._torque_index = self.DeclareDiscreteState(self._n)
        self.DeclareStateOutputPort("actuation", self._torque_index)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

    @property
    def period(self) -> float:
        """The sampling period ``T`` [s]."""
        return self._period

    @property
    def control_plant(self) -> MultibodyPlant:
        """The model this controller computes with (kept alive by the controller)."""
        return self._terms.plant

    def _declare_input(self, name: str, size: int, optional: bool = False):
        """Declares a vector input; an ``optional`` one reads as zero when left unconnected."""
        port = self.DeclareVectorInputPort(name, size)
        self._inputs.append((port, np.zeros(size) if optional else None))
        return port

    def _declare_state(self, initial, output: str | None = None):
        """Declares a discrete state group updated by ``_control`` (and an output port showing it)."""
        index = self.DeclareDiscreteState(np.asarray(initial, dtype=float))
        self._groups.append(index)
        if output is not None:
            self.DeclareStateOutputPort(output, index)
        return index

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        values = []
        for port, default in self._inputs:
            if default is not None and not port.HasValue(context):
                values.append(default)
                continue
            value = port.Eval(context)
            if not math.isfinite(_sum(value)):  # NaN and inf propagate through the sum
                self._raise_non_finite(context, port, value)
            values.append(value)
        generalized_force, next_values = self._control(context, *values)
        if not math.isfinite(_sum(generalized_force)):
            raise RuntimeError(
                f"{self.get_name()}: the torque became non-finite at t = {context.get_time():.6g} s (diverging run?)"
            )
        if self._to_actuation is not None:
            generalized_force = self._to_actuation @ generalized_force
        discrete_state.get_mutable_vector(self._torque_index).SetFromVector(generalized_force)
        for index, value in zip(self._groups, next_values):
            discrete_state.get_mutable_vector(index).SetFromVector(value)

    def _raise_non_finite(self, context, port, value):
        if np.all(np.isfinite(value)):
            return  # the sum overflowed on huge but finite entries
        raise RuntimeError(
            f"{self.get_name()}: input port '{port.get_name()}' holds a non-finite value at t = {context.get_time():.6g} s"
        )

    def _control(self, context, *inputs):
        """Returns ``(tau, [next value of each declared state group])`` for one sample."""
        raise NotImplementedError


class JointSpaceController(SampledController):
    """Joint-space ports: ``estimated_state`` ``[q; v]``, ``desired_state`` ``[q_d; v_d]`` and the optional
    ``desired_acceleration`` (zero when unconnected); output ``actuation``. Sampling: :class:`SampledController`.

    Subclasses implement ``_control(context, x, x_d, a_d) -> (tau, [next group values])``.
    """

    def __init__(self, control_plant: MultibodyPlant, period: float):
        super().__init__(control_plant, period)
        n = self._n
        self._declare_input("estimated_state", 2 * n)
        self._declare_input("desired_state", 2 * n)
        self._declare_input("desired_acceleration", n, optional=True)

    def _control(self, context, x, x_d, a_d):
        """Returns ``(tau, [next group values])`` from ``x = [q; v]``, ``x_d = [q_d; v_d]`` and ``a_d``;
        the subclass writes the state into ``self._terms``."""
        raise NotImplementedError
