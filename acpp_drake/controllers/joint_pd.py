"""PD control with Coriolis and gravity compensation, ACPP paper eq (5), extended to tracking."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from acpp_drake import validation
from acpp_drake.controllers._base import JointSpaceController

__all__ = ["PDController"]


class PDController(JointSpaceController):
    """``u = -K_p qtilde - K_v qtilde_dot + M(q) qddot_d + C(q, qdot) qdot + g(q)``.

    For a set-point (``qddot_d = 0``) this is eq (5) of the ACPP paper (Shen & Featherstone's law), whose
    second term is printed ``-K_v qtilde``, without the dot: a typo, since with two position terms there is
    no damping and the set-point loop does not converge (ERRATA A9, ``docs/ERRATA.md``):
    the PD feedback reaches the motors unscaled by ``M``, which is why it is insensitive to the
    ill-conditioning of ``M``. The paper's law is for regulation only; to track a moving ``q_d(t)`` the
    feedforward ``M(q) qddot_d`` is added, which gives the nominal closed loop
    ``M(q) qtilde_ddot + K_v qtilde_dot + K_p qtilde = 0``. That loop is not covered by a global Lyapunov
    proof when ``M`` varies fast (``Mdot`` is not cancelled); keep ``K_v`` large against ``Mdot / 2``.

    .. pydrake_system::

        name: PDController
        input_ports:
        - estimated_state
        - desired_state
        - desired_acceleration (optional)
        output_ports:
        - actuation

    Args:
        control_plant: finalized, fully actuated MultibodyPlant the law computes with.
        kp: the position gain ``K_p`` [N m / rad]: a positive scalar, a positive diagonal, or a symmetric
            positive-definite matrix.
        kv: the velocity gain ``K_v`` [N m s / rad], alike.
        period: sampling period ``T`` [s].
    """

    def __init__(self, control_plant: MultibodyPlant, *, kp, kv, period: float):
        super().__init__(control_plant, period)
        Kp, Kv = validation.gain_matrix(kp, self._n, "kp"), validation.gain_matrix(kv, self._n, "kv")
        self._feedback = self.input_map(-Kp, -Kv, Kp, Kv, 0.0)  # -K_p qtilde - K_v qtilde_dot

    @property
    def feedback(self) -> np.ndarray:
        """The feedback ``-K_p qtilde - K_v qtilde_dot`` of eq 5 as a matrix on the stacked inputs
        (:meth:`~acpp_drake.controllers.JointSpaceController.input_map`), a copy."""
        return self._feedback.copy()

    def _control(self, context, u):
        n = self._n
        # inverse_dynamics(qddot_d) = M(q) qddot_d + C(q, qdot) qdot + g(q).
        self._terms.set_full_state(u[: 2 * n])
        return self._terms.inverse_dynamics(u[4 * n :]) + self._feedback @ u, []
