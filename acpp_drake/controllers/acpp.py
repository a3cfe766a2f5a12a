"""The adaptive actuator-inertia controller, ACPP paper eqs (6)-(10), with the ACPP projection, a box, the
natural (log-det) step, or none."""

from __future__ import annotations

import warnings

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from acpp_drake import validation
from acpp_drake.adaptation.update_rules import acpp_euler_step, natural_positive_step
from acpp_drake.controllers._base import JointSpaceController

__all__ = ["PROJECTIONS", "AdaptiveActuatorInertiaController", "BelowBetaWarning"]


class BelowBetaWarning(UserWarning):
    """The ``"positive"`` projection let an ACPP estimate fall below ``beta`` (issued once per controller). A
    program that runs the paper's law on purpose and measures this (``samples_below_beta``) may filter it."""


PROJECTIONS = ("none", "positive", "box", "natural")


class AdaptiveActuatorInertiaController(JointSpaceController):
    """Adaptive tracking control that estimates the reflected actuator inertia ``a_m = (eta_i r_i^2)``.

    With ``qtilde = q - q_d``, ``qdot_r = qdot_d - alpha qtilde``, ``qddot_r = qddot_d - alpha qtilde_dot``
    and the sliding vector ``s = qdot - qdot_r`` (6), the torque is eq (9) with ERRATA A1 (the velocity
    *error*, which the Lyapunov argument (11)-(14) needs; the printed ``-K_v qdot`` only agrees for a
    constant set-point):

        u = -K_v qtilde_dot - K_p qtilde + M(q) qddot_r + C(q, qdot) qdot_r + g(q) + diag(qddot_r) a_hat,

    where ``C`` is the Christoffel form recovered by polarisation (ERRATA A2, :mod:`acpp_drake.arms.dynamics`).
    The nominal adaptation rate is eq (10), ``nu = -L_m diag(qddot_r) s``, integrated by Euler at ``T``:

    - ``projection="none"``: ``a_hat[k+1] = a_hat[k] + T nu[k]``, the paper's plain law (9)-(10), which
      lets estimates go negative;
    - ``projection="positive"``: ACPP, eqs (15)-(17) (ERRATA A7, :func:`acpp_drake.adaptation.update_rules.acpp_euler_step`):
      an estimate at or below ``beta`` whose rate points further down lands exactly on ``beta``; one from
      above may end a step below ``beta``, and even below zero (Remark 3);
    - ``projection="box"``: the Euler step projected onto ``[beta, beta_max]``, ``a_hat[k+1] =
      clip(a_hat[k] + T nu[k], beta, beta_max)``: every sample lies in the box, so
      ``M(q) + diag(a_hat) >= beta`` and :func:`acpp_drake.analysis.monitors.condition_number_bound` bounds its
      condition number at every sample. The projection onto a convex set containing the true ``a_m`` does
      not increase the distance to it, so the Lyapunov argument (11)-(14) holds for the sampled law too;
    - ``projection="natural"``: the log-det geometry of a positive number, ``da/dt = (a / a_hat[0])^2 nu``
      (the plain law's rate at the initial estimate, scaled by ``(a / a_hat[0])^2``; its Lyapunov function
      uses the Bregman divergence of ``-log a`` instead of ``(a - a_m)^2 / 2``), stepped exactly along the
      exponential map, ``a[k+1] = a[k] exp(T a[k] nu[k] / a_hat[0]^2)``
      (:func:`acpp_drake.adaptation.update_rules.natural_positive_step`): positive at every sample without any
      projection; each exponent is limited to ``+-max_step`` so that no sample changes an estimate by
      more than a factor ``exp(max_step)``.

    ``M``, ``C`` and ``g`` come from the control plant (the paper's nominal model, links only; a control
    plant that already carries some reflected inertia makes ``a_hat`` estimate the remainder).

    .. pydrake_system::

        name: AdaptiveActuatorInertiaController
        input_ports:
        - estimated_state
        - desired_state
        - desired_acceleration (optional)
        output_ports:
        - actuation
        - actuator_inertia_estimate

    ``actuator_inertia_estimate`` is ``a_hat[k+1]`` from the last update, i.e. the estimate the next torque
    will use. Sampling semantics: :class:`~acpp_drake.controllers.SampledController`.

    Args:
        control_plant: finalized, fully actuated MultibodyPlant the law computes with.
        kp: the position gain ``K_p`` [N m / rad]: a positive scalar, a positive diagonal, or a symmetric
            positive-definite matrix.
        kv: the velocity gain ``K_v`` [N m s / rad], alike.
        alpha: the sliding-surface slope ``alpha`` > 0.
        adaptation_gain: diagonal of ``L_m`` (a positive scalar or vector).
        initial_estimate: ``a_hat[0]`` [kg m^2], a scalar or one per joint.
        period: sampling period ``T`` [s].
        projection: ``"none"``, ``"positive"``, ``"box"`` or ``"natural"``.
        beta: the lower bound ``beta`` > 0 of ``"positive"`` and ``"box"``; must be None otherwise. Every
            initial estimate must be >= ``beta``.
        beta_max: the upper bound of ``"box"`` (> ``beta``); None for the other projections.
        max_step: the largest exponent of one ``"natural"`` step (default 0.2); only for ``"natural"``,
            whose initial estimates must be > 0.

    Example:
        One update of the law from a fixed state, as a unit test of it would evaluate it (``a_hat`` moves by
        ``-T L_m qddot_r s`` per eq 15, kept above ``beta`` by eqs 16-17):

        >>> import numpy as np
        >>> from acpp_drake import arms
        >>> from acpp_drake.controllers import AdaptiveActuatorInertiaController
        >>> law = AdaptiveActuatorInertiaController(
        ...     arms.make_control_plant("lbr4p"), kp=9, kv=6, alpha=1.5, adaptation_gain=0.15,
        ...     initial_estimate=[0.1] * 7, period=0.025, projection="positive", beta=0.015)
        >>> context = law.CreateDefaultContext()
        >>> _ = law.GetInputPort("estimated_state").FixValue(context, np.zeros(14))
        >>> _ = law.GetInputPort("desired_state").FixValue(context, np.r_[np.full(7, 0.1), np.zeros(7)])
        >>> update = law.EvalUniquePeriodicDiscreteUpdate(context)
        >>> [update.get_vector(i).size() for i in range(update.num_groups())]  # [held torque, a_hat]
        [7, 7]
    """

    def __init__(
        self,
        control_plant: MultibodyPlant,
        *,
        kp,
        kv,
        alpha: float,
        adaptation_gain,
        initial_estimate,
        period: float,
        projection: str = "positive",
        beta: float | None = None,
        beta_max: float | None = None,
        max_step: float | None = None,
    ):
        if not isinstance(projection, str):
            raise TypeError(f"projection: expected one of {PROJECTIONS}, got {type(projection).__name__}")
        if projection not in PROJECTIONS:
            raise ValueError(f"projection: expected one of {PROJECTIONS}, got {projection!r}")
        n = validation.fully_actuated_plant(control_plant, "control_plant").shape[0]
        a0 = validation.vector(initial_estimate, n, "initial_estimate")
        if projection in ("positive", "box"):
            if beta is None:
                raise ValueError(f"beta: the {projection!r} projection needs a lower bound beta > 0")
            beta = validation.positive_scalar(beta, "beta")
            if np.any(a0 < beta):
                raise ValueError(f"initial_estimate: every entry must be >= beta = {beta}, got {a0.tolist()}")
        elif beta is not None:
            raise ValueError(
                f"beta: only the 'positive' and 'box' projections use beta; pass beta=None with {projection!r}"
            )
        if projection == "box":
            if beta_max is None:
                raise ValueError("beta_max: the 'box' projection needs an upper bound beta_max > beta")
            beta_max = validation.positive_scalar(beta_max, "beta_max")
            if beta_max <= beta:
                raise ValueError(f"beta_max: must be > beta = {beta}, got {beta_max}")
            if np.any(a0 > beta_max):
                raise ValueError(f"initial_estimate: every entry must be <= beta_max = {beta_max}, got {a0.tolist()}")
        elif beta_max is not None:
            raise ValueError(
                f"beta_max: only the 'box' projection uses beta_max; pass beta_max=None with {projection!r}"
            )
        self._max_step = self._natural_scale = None
        if projection == "natural":
            if np.any(a0 <= 0.0):
                raise ValueError(f"initial_estimate: the 'natural' law needs every entry > 0, got {a0.tolist()}")
            self._max_step = validation.positive_scalar(0.2 if max_step is None else max_step, "max_step")
            self._natural_scale = 1.0 / (a0 * a0)
        elif max_step is not None:
            raise ValueError(f"max_step: only the 'natural' law uses max_step; pass max_step=None with {projection!r}")
        super().__init__(control_plant, period)
        self._estimate_index = self.declare_state(a0, output="actuator_inertia_estimate")
        Kp, Kv = validation.gain_matrix(kp, n, "kp"), validation.gain_matrix(kv, n, "kv")
        alpha = validation.positive_scalar(alpha, "alpha")
        minus_gamma = -np.diag(validation.positive_vector(adaptation_gain, n, "adaptation_gain"))
        # Every quantity of the law that is linear in u = [q; v; q_d; v_d; qddot_d], in one product per
        # sample: [q; (v + qdot_r) / 2], (v - qdot_r) / 2 (the polarisation of C(q, v) qdot_r),
        # qddot_r = qddot_d - alpha qtilde_dot, -(K_p qtilde + K_v qtilde_dot) and -L_m s.
        self._linear = np.vstack(
            [
                self.input_map(1.0, 0.0, 0.0, 0.0, 0.0),
                self.input_map(-alpha / 2, 0.5, alpha / 2, 0.5, 0.0),
                self.input_map(alpha / 2, 0.5, -alpha / 2, -0.5, 0.0),
                self.input_map(0.0, -alpha, 0.0, alpha, 1.0),
                self.input_map(-Kp, -Kv, Kp, Kv, 0.0),
                self.input_map(alpha * minus_gamma, minus_gamma, -alpha * minus_gamma, -minus_gamma, 0.0),
            ]
        )
        self._projection = projection
        self._warned_below_beta = False  # a notice only (warnings.warn once), not state of the law
        self._beta = beta
        self._beta_max = beta_max

    @property
    def projection(self) -> str:
        """The projection of the update (:data:`PROJECTIONS`)."""
        return self._projection

    @property
    def beta(self) -> float | None:
        """The lower bound ``beta`` of the estimates (None for ``"none"`` and ``"natural"``)."""
        return self._beta

    @property
    def beta_max(self) -> float | None:
        """The upper bound of the ``"box"`` projection, else None."""
        return self._beta_max

    @property
    def linear_maps(self) -> np.ndarray:
        """Every quantity of the law that is linear in the stacked inputs ``u = [q; v; q_d; v_d; qddot_d]``, as one
        ``(6 n, 5 n)`` matrix (a copy): rows ``[q; (v + qdot_r) / 2]`` (2 n), ``(v - qdot_r) / 2``, ``qddot_r``,
        ``-(K_p qtilde + K_v qtilde_dot)`` and ``-L_m s`` (n each). The compiled law is built from it."""
        return self._linear.copy()

    @property
    def max_step(self) -> float | None:
        """The ``"natural"`` update's trust region per sample [nepers], else None."""
        return self._max_step

    @property
    def natural_scale(self) -> np.ndarray | None:
        """The ``"natural"`` update's metric ``1 / a_hat(0)^2`` per joint (a copy), else None."""
        return None if self._natural_scale is None else self._natural_scale.copy()

    def _warn_below_beta(self, context, a_next):
        """Once per controller: the 'positive' projection let an estimate below beta (eqs 16-17 project only
        estimates already below beta, so one Euler step from above can cross it: the paper's Remark 3)."""
        self._warned_below_beta = True
        j = int(np.argmin(a_next))
        warnings.warn(
            BelowBetaWarning(
                f"{self.get_name()}: projection='positive' let the estimate of joint {j + 1} reach {a_next[j]:.4g} < beta = {self._beta:g} "
                f"at t = {context.get_time():.6g} s (eqs 16-17 allow it between samples, Remark 3; M + diag(a_hat) may lose "
                "definiteness): projection='box' keeps every estimate in [beta, beta_max]"
            ),
            stacklevel=2,
        )

    def _control(self, context, u):
        a_hat = context.get_discrete_state(self._estimate_index).get_value()
        n = self._n
        y = self._linear @ u
        mean_state, half_difference, qddot_r = y[: 2 * n], y[2 * n : 3 * n], y[3 * n : 4 * n]
        feedback, minus_gamma_s = y[4 * n : 5 * n], y[5 * n :]
        tau = self._terms.polarised_terms(mean_state, qddot_r, half_difference)  # M qddot_r + C qdot_r + g
        tau += feedback
        tau += qddot_r * a_hat
        nu = qddot_r * minus_gamma_s  # eq (10): -L_m diag(qddot_r) s
        if self._projection == "positive":
            a_next = acpp_euler_step(a_hat, nu, self._beta, self._period)
            if not self._warned_below_beta and (a_next < self._beta).any():
                self._warn_below_beta(context, a_next)
            return tau, [a_next]
        if self._projection == "box":
            return tau, [np.clip(a_hat + self._period * nu, self._beta, self._beta_max)]
        if self._projection == "natural":  # da/dt = -gamma a^2 (qddot_r s) with gamma = L_m / a_hat[0]^2
            gradient = -nu * self._natural_scale
            return tau, [natural_positive_step(a_hat, gradient, self._period, self._max_step)[0]]
        return tau, [a_hat + self._period * nu]
