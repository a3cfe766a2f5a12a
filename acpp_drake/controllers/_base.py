"""The sampled joint-space controller skeleton shared by the IDFL, PD and adaptive laws."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from acpp_drake import validation
from acpp_drake.dynamics import RigidBodyTerms


class JointSpaceController(LeafSystem):
    """A controller sampled at period ``T`` whose torque is held in discrete state.

    Sampling semantics: the periodic update at ``t_k = k T`` (``k = 0, 1, ...``) reads every input at
    ``t_k``, computes the torque ``u_k`` and the next estimates, and stores them. The ``actuation`` output
    is that stored torque, so ``u_k`` acts on the plant over ``[t_k, t_k+1)``: a zero-order hold without
    computational delay, the same as sampling a continuous controller through Drake's ``ZeroOrderHold``
    at ``T``. The output has no direct feedthrough, so the controller closes an algebraic-loop-free
    feedback loop around any plant. Estimates follow the paper's Euler update ``a[k+1] = a[k] + T adot[k]``
    and ``u_k`` uses ``a[k]``. A non-finite value on an input port, or a non-finite torque, raises a
    ``RuntimeError`` naming the controller, the port and the sample time.

    Subclasses implement ``_control``. Ports are sized from the plant; ``desired_acceleration`` may be left
    unconnected, and is then zero.
    """

    def __init__(self, control_plant: MultibodyPlant, period: float, initial_estimate: np.ndarray | None = None):
        super().__init__()
        self._terms = RigidBodyTerms(control_plant)
        self.set_name(type(self).__name__)
        n = self._terms.num_velocities
        self._n = n
        self._period = validation.positive_scalar(period, "period")
        self._zeros = np.zeros(n)
        self._estimated_state = self.DeclareVectorInputPort("estimated_state", 2 * n)
        self._desired_state = self.DeclareVectorInputPort("desired_state", 2 * n)
        self._desired_acceleration = self.DeclareVectorInputPort("desired_acceleration", n)
        self._torque_index = self.DeclareDiscreteState(n)
        self.DeclareStateOutputPort("actuation", self._torque_index)
        self._estimate_index = None
        if initial_estimate is not None:
            self._estimate_index = self.DeclareDiscreteState(initial_estimate)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

    @property
    def period(self) -> float:
        """The sampling period ``T`` [s]."""
        return self._period

    @property
    def control_plant(self) -> MultibodyPlant:
        """The model this controller computes with (kept alive by the controller)."""
        return self._terms.plant

    def _checked(self, context: Context, name: str, value: np.ndarray) -> np.ndarray:
        if not np.all(np.isfinite(value)):
            raise RuntimeError(
                f"{self.get_name()}: input port '{name}' holds a non-finite value at t = {context.get_time():.6g} s"
            )
        return value

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        n = self._n
        x = self._checked(context, "estimated_state", self._estimated_state.Eval(context))
        x_d = self._checked(context, "desired_state", self._desired_state.Eval(context))
        if self._desired_acceleration.HasValue(context):
            a_d = self._checked(context, "desired_acceleration", self._desired_acceleration.Eval(context))
        else:
            a_d = self._zeros
        q, v = x[:n], x[n:]
        self._terms.set_state(q, v)
        generalized_force, next_estimate = self._control(context, q, v, x_d[:n], x_d[n:], a_d)
        if not np.all(np.isfinite(generalized_force)):
            raise RuntimeError(
                f"{self.get_name()}: the torque became non-finite at t = {context.get_time():.6g} s (diverging run?)"
            )
        discrete_state.get_mutable_vector(self._torque_index).SetFromVector(
            self._terms.actuation_from_generalized @ generalized_force
        )
        if next_estimate is not None:
            discrete_state.get_mutable_vector(self._estimate_index).SetFromVector(next_estimate)

    def _control(self, context, q, v, q_d, v_d, a_d):
        """Returns ``(tau, next_estimate or None)`` for one sample; the state is already in the model."""
        raise NotImplementedError
