"""Adaptation of every inertial parameter: Slotine-Li with the full regressor, by the gradient or the
natural (physically consistent) rule."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from acpp_drake import validation
from acpp_drake.adaptation.regressor import InertialRegressor
from acpp_drake.controllers._base import JointSpaceController
from acpp_drake.controllers.slotine_li import AdaptationOptions, SlotineLiAdaptation

__all__ = ["InertialParameterAdaptiveController"]


class InertialParameterAdaptiveController(JointSpaceController):
    """Slotine-Li adaptive control with every inertial parameter of the chosen bodies and the rotor inertias.

    With ``qtilde = q - q_d``, ``qdot_r = qdot_d - alpha qtilde``, ``qddot_r = qddot_d - alpha qtilde_dot``
    and ``s = qdot - qdot_r`` (the ACPP law's, eq 6), and ``Y`` the regressor of
    :class:`~acpp_drake.adaptation.regressor.InertialRegressor` (``Y pi = M qddot_r + C(q, qdot) qdot_r + g``),

        u = Y(q, qdot, qdot_r, qddot_r) pi_hat + diag(qddot_r) a_hat - K_v qtilde_dot - K_p qtilde,

    where ``pi_hat`` holds the estimates of the adapted bodies and the control plant's own values for the
    others, and ``a_hat`` the reflected rotor inertias (adapted or held). The estimates follow, per sample,

    - ``rule="gradient"``: ``pi_hat[k+1] = pi_hat[k] - T Gamma Y^T s`` and ``a_hat[k+1] = a_hat[k] - T L_m
      diag(qddot_r) s``: the textbook law; nothing keeps the estimates physical (masses may go negative,
      inertias violate the triangle inequality, the estimated mass matrix may lose definiteness);
    - ``rule="natural"``: the log-det (Bregman) geometry (Lee, Kwon & Park 2018; Wensing & Slotine 2020):
      for each adapted body ``dP_i/dt = -gamma_i P_i S_i P_i`` with ``P_i`` its pseudo-inertia and ``S_i``
      the symmetric matrix with ``<S_i, V_k> = (Y_i^T s)_k``, stepped along the exponential map
      (:func:`~acpp_drake.adaptation.update_rules.natural_pseudo_inertia_step`), so that every ``P_i`` is positive
      definite at EVERY sample, not only in continuous time; rotor inertias by the scalar form
      ``da/dt = -(L_m / a_hat[0]^2) a^2 qddot_r s`` (the gradient law's rate at the initial estimate), stepped
      as ``a exp(.)`` (positive without projection). Both limit one sample's geodesic step to ``max_step``
      (nepers per eigen-direction): a trust region that prevents overflow and collapse to zero; how often it
      acted is the ``limited_steps`` output.

    Robust options (off by default, so the textbook laws stay available):

    - ``upper_parameters`` (both rules): every adapted body's pseudo-inertia is kept in ``lower_fraction
      P_up <= P <= P_up`` (Loewner order), ``P_up`` the pseudo-inertia of ``upper_parameters`` (the largest
      body the user finds plausible, e.g. :func:`acpp_drake.analysis.model_error.largest_plausible_parameters`), by clipping
      the eigenvalues of ``L_up^-1 P L_up^-T`` (:func:`~acpp_drake.adaptation.update_rules.project_pseudo_inertias`); and
      ``rotor_bounds = (low, high)`` keeps the rotor estimates in ``[low, high]`` (a clip). For the natural
      rule both are the log-det (Bregman) projection, so with the truth inside the bounds the Lyapunov
      function below does not grow by a projection; for the gradient rule they are the projection in the
      ``P_up``-weighted Frobenius metric (not the ``Gamma`` metric the argument needs: no Lyapunov claim is
      made for it), and they keep every sample physically consistent and ``M(pi_hat) + diag(a_hat)``
      positive definite where the plain Euler step of a large ``|s(0)|`` at a long period leaves the set in
      one sample. The set is an upper bound with a loose floor, not a ball about the prior: a ball wide
      enough for a payload on a light last link (its pseudo-inertia grows 2000-fold along one direction on
      the LBR4+) would allow hundreds of kilograms along the others, and a gradient law with such room
      diverges. Either way no estimate
      can run away however long ``|s|`` stays large (parameter drift under noise and sampling is what the
      unprojected rules suffer from on a real arm: ``experiments/robustness_lbr4p.py``).

    Divergence guard: an estimate that becomes non-finite or exceeds :data:`DIVERGENCE_FACTOR` times its
    model scale (a rotor: the larger of its prior and the largest diagonal entry of ``M``; a body: its prior's
    largest parameter) raises ``RuntimeError`` naming the estimate, its value and the time.

    Lyapunov argument (continuous time, symmetric gains, ``H = M + M_m`` the true inertia). With
    ``V = s^T H s / 2 + qtilde^T (K_p + alpha K_v) qtilde / 2 + W``, the closed loop
    ``H sdot + C s = Y pi_tilde + diag(qddot_r) a_tilde - K_v qtilde_dot - K_p qtilde`` (``pi_tilde = pi_hat -
    pi``) and ``Hdot - 2C`` skew give ``Vdot = -qtilde_dot^T K_v qtilde_dot - alpha qtilde^T K_p qtilde +
    s^T (Y pi_tilde + diag(qddot_r) a_tilde) + Wdot``. The gradient rule with ``W = pi_tilde^T Gamma^-1
    pi_tilde / 2 + ...`` and the natural rule with ``W = sum_i D(P_i || P_hat_i) / gamma_i + sum_j (a_j^0)^2 /
    L_j d(a_j || a_hat_j)`` (``D`` the log-det Bregman divergence ``log det(P_hat P^-1) + tr(P_hat^-1 P) - 4``,
    ``d`` the scalar one; ``dD/dt = -gamma <S, P_hat - P> = -gamma (Y_i^T s)^T pi_tilde_i``) both cancel the
    cross term: ``Vdot = -qtilde_dot^T K_v qtilde_dot - alpha qtilde^T K_p qtilde <= 0``, so ``qtilde`` and
    ``qtilde_dot`` converge to zero along a bounded smooth reference (Barbalat). ``W`` bounded keeps the
    natural estimates inside the cone (``D`` grows without bound at its boundary). The estimates converge
    to the truth only under persistent excitation, and then only in the identifiable combinations (the
    regressor along a trajectory is rank deficient for a serial arm). At ``T > 0`` the argument holds up to
    ``O(T)`` terms; the exponential steps keep every sample physically consistent regardless.

    .. pydrake_system::

        name: InertialParameterAdaptiveController
        input_ports:
        - estimated_state
        - desired_state
        - desired_acceleration (optional)
        output_ports:
        - actuation
        - inertial_parameter_estimate
        - actuator_inertia_estimate
        - limited_steps

    ``inertial_parameter_estimate`` lines up one to one with :attr:`parameter_names` (10 per adapted
    body, ``[m, m c, I_Bo]`` in the body frame: :data:`acpp_drake.adaptation.parameters.PARAMETER_NAMES`); it and
    ``actuator_inertia_estimate`` are the estimates the next torque uses. ``limited_steps`` counts the
    natural steps that the trust region shortened so far (per body or rotor and sample). Sampling
    semantics: :class:`~acpp_drake.controllers.SampledController`.

    Args:
        control_plant: finalized, fully actuated model; it supplies the kinematics, the values of the bodies
            that are not adapted and the default initial estimates of those that are.
        kp: the position gain ``K_p`` [N m / rad] (positive scalar, diagonal, or SPD matrix).
        kv: the velocity gain ``K_v`` [N m s / rad], alike.
        alpha: ``alpha`` > 0 [1/s].
        period: sampling period ``T`` [s].
        bodies: ``"all"`` (every body a joint moves and that has mass: massless ones are skipped with a
            notice), a sequence of body names, or ``()`` (none: with
            ``adapt_rotor_inertia`` this is ACPP's structure with the full regressor's model terms).
        rule: ``"gradient"`` or ``"natural"``.
        parameter_gain: gradient: the diagonal of ``Gamma`` (scalar, or one per adapted parameter);
            natural: ``gamma_i`` (scalar, or one per adapted body).
        initial_parameters: the adapted bodies' initial ``pi_hat`` (``10 x`` adapted bodies); default the
            control plant's. Natural: every body's pseudo-inertia must be positive definite.
        adapt_rotor_inertia: adapt ``a_hat`` (else it is held at ``initial_rotor_inertia``).
        rotor_gain: ``L_m`` (scalar or per joint).
        initial_rotor_inertia: ``a_hat[0]`` [kg m^2], scalar or per joint (> 0 for the natural rule, >= 0
            otherwise).
        max_step: the natural rule's largest step per sample (> 0) [nepers].
        max_rate: the same limit per second instead (> 0) [nepers/s]: ``max_step = max_rate T``, so that the
            trust region allows the same change per second at every period; it replaces ``max_step``.
        upper_parameters: the parameters of the largest plausible body, per adapted body (``10 x`` adapted
            bodies; each pseudo-inertia positive definite, and above the initial one), or None (no bound).
        lower_fraction: the floor of the bounded set as a fraction of ``P_up``, in (0, 1]; the initial
            pseudo-inertias must be above it.
        metric: gradient rule: ``"euclidean"`` (``Gamma`` diagonal, ``parameter_gain`` one per parameter) or
            ``"upper"`` (``Gamma_b = gamma_b G(P_up)^-1``, ``parameter_gain`` one per body; needs
            ``upper_parameters``).
        rotor_bounds: ``(low, high)`` [kg m^2] of the rotor estimates, each a number or one per joint (``0 < low <=
            a_hat[0] <= high`` on every joint), or None.
        backend: the regressor's (:class:`~acpp_drake.adaptation.regressor.InertialRegressor`): ``"auto"`` (compiled where
            it applies), ``"drake"`` or ``"numba"``; the same numbers to rounding.

    Raises:
        TypeError: for a plant that is not a MultibodyPlant, a gain or estimate that is not numeric, a flag that
            is not a bool, or ``bodies`` neither ``"all"`` nor a sequence.
        ValueError: for a plant that is not finalized or not fully actuated, a gain that is not positive (or a
            matrix not symmetric positive definite), a vector of the wrong length, an unknown rule, metric,
            backend or body name, or initial estimates, bounds or a ``lower_fraction`` the checks above reject.
    """

    def __init__(
        self,
        control_plant: MultibodyPlant,
        *,
        kp,
        kv,
        alpha: float,
        period: float,
        bodies: str | Sequence[str] = "all",
        rule: str = "natural",
        parameter_gain=1.0,
        initial_parameters=None,
        adapt_rotor_inertia: bool = True,
        rotor_gain=0.15,
        initial_rotor_inertia=0.05,
        max_step: float = 0.2,
        max_rate: float | None = None,
        upper_parameters=None,
        lower_fraction: float = 1e-4,
        rotor_bounds=None,
        metric: str = "euclidean",
        backend: str = "auto",
    ):
        n = validation.fully_actuated_plant(control_plant, "control_plant").shape[0]
        super().__init__(control_plant, period)
        self._adaptation = SlotineLiAdaptation(
            self,
            AdaptationOptions(
                bodies=bodies,
                rule=rule,
                parameter_gain=parameter_gain,
                initial_parameters=initial_parameters,
                adapt_rotor_inertia=adapt_rotor_inertia,
                rotor_gain=rotor_gain,
                initial_rotor_inertia=initial_rotor_inertia,
                max_step=max_step,
                max_rate=max_rate,
                upper_parameters=upper_parameters,
                lower_fraction=lower_fraction,
                rotor_bounds=rotor_bounds,
                metric=metric,
                backend=backend,
            ),
        )
        self.parameter_names: tuple[str, ...] = self._adaptation.parameter_names
        """Names of the entries of ``inertial_parameter_estimate``, one to one."""
        self.actuator_names: tuple[str, ...] = self._adaptation.actuator_names
        """Names of the entries of ``actuator_inertia_estimate`` (in joint-velocity order), one to one."""
        Kp, Kv = validation.gain_matrix(kp, n, "kp"), validation.gain_matrix(kv, n, "kv")
        alpha = validation.positive_scalar(alpha, "alpha")
        # [q; v], qdot_r, qddot_r, -(K_p qtilde + K_v qtilde_dot) and s in one product with the stacked inputs.
        self._linear = np.vstack(
            [
                self.input_map(1.0, 0.0, 0.0, 0.0, 0.0),
                self.input_map(0.0, 1.0, 0.0, 0.0, 0.0),
                self.input_map(-alpha, 0.0, alpha, 1.0, 0.0),
                self.input_map(0.0, -alpha, 0.0, alpha, 1.0),
                self.input_map(-Kp, -Kv, Kp, Kv, 0.0),
                self.input_map(alpha, 1.0, -alpha, -1.0, 0.0),
            ]
        )

    @property
    def rule(self) -> str:
        return self._adaptation.rule

    @property
    def regressor(self) -> InertialRegressor:
        return self._adaptation.regressor

    @property
    def adapted_bodies(self) -> tuple[str, ...]:
        """Names of the adapted bodies, in the order of ``inertial_parameter_estimate``."""
        return self._adaptation.adapted_bodies

    @property
    def max_step(self) -> float:
        """The natural rule's trust region per sample [nepers] (``max_rate T`` when given per second)."""
        return self._adaptation.max_step

    def _control(self, context, u):
        n = self._n
        y = self._linear @ u
        x, qdot_r, qddot_r, feedback, s = y[: 2 * n], y[2 * n : 3 * n], y[3 * n : 4 * n], y[4 * n : 5 * n], y[5 * n :]
        tau, next_values = self._adaptation.evaluate(context, x, qdot_r, qddot_r, s)
        tau += feedback
        return tau, next_values
