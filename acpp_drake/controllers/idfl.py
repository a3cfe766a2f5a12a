"""Inverse dynamics with feedback linearisation, ACPP paper eqs (3)-(4)."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from acpp_drake import validation
from acpp_drake.controllers._base import JointSpaceController

__all__ = ["IDFLController"]


class IDFLController(JointSpaceController):
    """``u = M(q) a_q + C(q, qdot) qdot + g(q)`` (3) with ``a_q = qddot_d - K_v qtilde_dot - K_p qtilde`` (4).

    ``qtilde = q - q_d``. ``M``, ``C`` and ``g`` come from the control plant given here (the paper's
    nominal model: links only). With ``K_p``, ``K_v`` diagonal this is Drake's ``InverseDynamicsController``
    with ``ki = 0``, sampled at ``period`` (sampling semantics: :class:`~acpp_drake.controllers.SampledController`).

    .. pydrake_system::

        name: IDFLController
        input_ports:
        - estimated_state
        - desired_state
        - desired_acceleration (optional)
        output_ports:
        - actuation

    Args:
        control_plant: finalized, fully actuated MultibodyPlant the law computes with.
        kp: the outer loop's position gain ``K_p`` [1/s^2]: a positive scalar, a positive diagonal, or a
            symmetric positive-definite matrix.
        kv: the outer loop's velocity gain ``K_v`` [1/s], alike.
        period: sampling period ``T`` [s].
    """

    def __init__(self, control_plant: MultibodyPlant, *, kp, kv, period: float):
        super().__init__(control_plant, period)
        Kp, Kv = validation.gain_matrix(kp, self._n, "kp"), validation.gain_matrix(kv, self._n, "kv")
        self._outer_loop = self.input_map(-Kp, -Kv, Kp, Kv, 1.0)  # qddot_d - K_p qtilde - K_v qtilde_dot

    @property
    def outer_loop(self) -> np.ndarray:
        """The outer loop ``a_q = qddot_d - K_v qtilde_dot - K_p qtilde`` (eq 4) as a matrix on the stacked inputs
        (:meth:`~acpp_drake.controllers.JointSpaceController.input_map`), a copy."""
        return self._outer_loop.copy()

    def _control(self, context, u):
        self._terms.set_full_state(u[: 2 * self._n])
        return self._terms.inverse_dynamics(self._outer_loop @ u), []
