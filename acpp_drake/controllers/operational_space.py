"""Operational-space control of a redundant arm: Tee & Yan's adaptive law and Khatib's classic law."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from acpp_drake import validation
from acpp_drake.adaptation.operational_space import KNOWN_PARAMETER, OperationalSpaceRegressors
from acpp_drake.adaptation.robust_regressor import robust_products
from acpp_drake.adaptation.task_kinematics import TaskKinematics, adjugate, determinant
from acpp_drake.adaptation.update_rules import box_euler_step
from acpp_drake.controllers._base import SampledController

__all__ = ["AdaptiveOperationalSpaceController", "OperationalSpaceController"]


class _OperationalSpaceController(SampledController):
    """Task-space ports shared by both laws; ``m`` is the task size, ``n`` the number of joints.

    Inputs ``estimated_state`` ``[q; v]``, ``desired_task_trajectory`` ``[x_d; xdot_d; xddot_d]`` (3m) and
    ``nullspace_torque`` ``tau_n`` (n, zero when unconnected), stacked for ``_control(context, u)``; outputs
    ``actuation`` and ``task_error`` ``[z; nu]`` with ``z = x - x_d``, ``nu = xdot - alpha``,
    ``alpha = xdot_d - K_z z`` (eqs 18-19), both as computed at the last sample (at ``t = 0``, at the initial
    state). Sampling semantics and what a log reads: :class:`~acpp_drake.controllers.SampledController`.
    """

    def __init__(self, control_plant, period, m, kz, knu, singularity_tolerance):
        super().__init__(control_plant, period)
        self._tolerance = validation.positive_scalar(singularity_tolerance, "singularity_tolerance")
        self._m = m
        Kz = validation.gain_matrix(kz, m, "kz")
        self._knu = validation.gain_matrix(knu, m, "knu")
        # [z; nu; alphadot] in one product with [x; xdot; x_d; xdot_d; xddot_d] (eqs 18-19, 21).
        I, O = np.eye(m), np.zeros((m, m))
        self._error_map = np.block([[I, O, -I, O, O], [Kz, I, -Kz, -I, O], [O, -Kz, O, Kz, I]])
        self._declare_input("estimated_state", 2 * self._n)
        self._declare_input("desired_task_trajectory", 3 * m)
        self._declare_input("nullspace_torque", self._n, optional=True)
        self._task_error = self.declare_state(np.zeros(2 * m), output="task_error", reported=True)
        n = self._n
        # Where v, the task trajectory and tau_n sit in the stacked inputs (the state [q; v] is u[:2n]).
        self._parts = (slice(n, 2 * n), slice(2 * n, 2 * n + 3 * m), slice(2 * n + 3 * m, 3 * n + 3 * m))

    def _check_singularity(self, context, det_JJt: float) -> None:
        if det_JJt < self._tolerance:
            raise RuntimeError(
                f"{self.get_name()}: kinematic singularity at t = {context.get_time():.6g} s "
                f"(det(J J^T) = {det_JJt:.3g} < singularity_tolerance)"
            )

    def _errors(self, x, xdot, trajectory):
        """``(z, nu, alphadot, [z; nu])`` with ``z = x - x_d``, ``nu = xdot - xdot_d + K_z z`` and
        ``alphadot = xddot_d - K_z (xdot - xdot_d)``; all four are views of one new array."""
        m = self._m
        errors = self._error_map @ np.concatenate([x, xdot, trajectory])
        return errors[:m], errors[m : 2 * m], errors[2 * m :], errors[: 2 * m]


class OperationalSpaceController(_OperationalSpaceController):
    """Khatib's operational-space law with the model of ``control_plant`` (exact, or deliberately wrong).

    With ``Lambda = (J M^-1 J^T)^-1`` and ``Jbar = M^-1 J^T Lambda`` (eqs 5, 7) of the model,

        f   = Lambda (alphadot - K_nu nu - z - Jdot qdot) + Jbar^T (C qdot + G)
        tau = J^T f + (I - J^T Jbar^T) tau_n                                          (eq 4)

    so that with an exact model the task closes as ``zdot = nu - K_z z``, ``nudot = -K_nu nu - z``: the
    error dynamics the adaptive law aims at, with the same gains.

    .. pydrake_system::

        name: OperationalSpaceController
        input_ports:
        - estimated_state
        - desired_task_trajectory
        - nullspace_torque (optional)
        output_ports:
        - actuation
        - task_error

    Args:
        control_plant: the model (finalized, fully actuated, ``n = m + 1`` not required).
        frame: name of the task frame.
        task_rows: world coordinates of its origin that form ``x`` (distinct, among 0, 1, 2).
        kz: the task-position gain ``K_z`` of ``alpha = xdot_d - K_z z`` [1/s] (positive scalar, diagonal, or SPD
            matrix).
        knu: the task-velocity gain ``K_nu`` [1/s], alike.
        period: sampling period ``T`` [s].
        singularity_tolerance: a sample with ``det(J J^T)`` below it raises ``RuntimeError``.

    Raises:
        TypeError: for a plant that is not a MultibodyPlant, a frame that is not a name, ``task_rows`` that are
            not integers, or a gain that is not numeric.
        ValueError: for a plant that is not finalized or not fully actuated, an unknown frame, bad task rows
            (see :class:`~acpp_drake.adaptation.task_kinematics.TaskKinematics`), a gain that is not positive definite or
            of the wrong size, or a period or tolerance not > 0.
    """

    def __init__(
        self,
        control_plant: MultibodyPlant,
        *,
        frame: str,
        task_rows: Sequence[int],
        kz,
        knu,
        period: float = 1e-3,
        singularity_tolerance: float = 1e-6,
    ):
        kinematics = TaskKinematics(control_plant, frame, task_rows)
        super().__init__(control_plant, period, kinematics.num_task, kz, knu, singularity_tolerance)
        self._kinematics = kinematics
        self._zero = np.zeros(self._n)

    def _control(self, context, u):
        n, terms, kinematics = self._n, self._terms, self._kinematics
        v, trajectory, tau_n = (u[part] for part in self._parts)
        terms.set_full_state(u[: 2 * n])
        J = kinematics.jacobian(terms.context)
        self._check_singularity(context, determinant(J @ J.T))
        z, nu, alphadot, task_error = self._errors(kinematics.position(terms.context), J @ v, trajectory)
        Minv_Jt = np.linalg.solve(terms.mass_matrix(), J.T)
        Lambda_inverse = J @ Minv_Jt
        # With Jbar^T = Lambda (M^-1 J^T)^T, eq (4) is tau = J^T f' + tau_n with one product by Lambda:
        # f' = f - Jbar^T tau_n = Lambda [alphadot - K_nu nu - z - Jdot qdot + (M^-1 J^T)^T (C qdot + G - tau_n)].
        r = alphadot - self._knu @ nu - z - kinematics.bias_acceleration(terms.context)
        r += Minv_Jt.T @ (terms.inverse_dynamics(self._zero) - tau_n)  # inverse_dynamics(0) = C qdot + G
        f = adjugate(Lambda_inverse) @ r  # Lambda (7), explicit for the small m of a task
        f /= determinant(Lambda_inverse)
        return J.T @ f + tau_n, [task_error]


class AdaptiveOperationalSpaceController(_OperationalSpaceController):
    """Tee & Yan's adaptive operational-space law for an arm with one degree of redundancy (``n = m + 1``).

    Per sample, with the regressors of :class:`~acpp_drake.adaptation.operational_space.OperationalSpaceRegressors`
    (ERRATA B2: ``d = psi_d phi_d``, ``Jbar_n^T rho = psi_n(rho) phi_n``, both linear; B1: Property 4 and
    eq 48 are not used) and ``psi = [psi_A psi_B psi_C](nu, qdot, alphadot)`` (eqs 29-30, B6)::

        f_u = (-K_nu nu - z - psi_ng phi_ng_hat - psi psi^T nu beta_hat^2 / (|nu^T psi| beta_hat + eps |nu|^2))
              / (psi_d phi_d_hat)                                                                   (37)
        tau = J^T f_u + tau_n                                                     (10) with (22), B4

    (eq 10 with ``f = Jbar_hat^T tau_n + f_u`` collapses exactly: the estimated inverse never reaches the
    motors), and the Euler steps at ``T`` of::

        beta_hat'  = gamma |nu^T psi|                                                              (41)
        phi_d_hat' = Gamma_d psi_d^T (nu^T f_u), projected on phi_d_hat >= phi_d_min > 0      (42), B3, B5
        phi_n_hat' = Gamma_n psi_n(tau_n)^T nu,   phi_g_hat' = Gamma_g psi_g^T nu                   (44), (43)

    where ``psi_ng phi_ng = psi_n(tau_n) phi_n + psi_g phi_g`` and eq 25's ``psi_g phi_g = -Jbar_n^T G``.
    ``phi_g`` (products of parameters, :meth:`OperationalSpaceRegressors.psi_g`) exists only when gravity
    does work; on a horizontal arm it is empty. The coefficient of the ``"known"`` basis matrix (products
    of inertia, rotor inertia), if any, is known to be 1 and is not adapted. The robust term is taken as 0
    when its denominator is 0 (``nu = 0``), its limit along any direction being bounded by ``|psi|^2 beta``.

    ``parameter_estimates`` is ``[beta_hat, phi_d_hat, phi_n_hat, phi_g_hat]`` (see :attr:`estimate_slices`);
    ``denominator_estimate`` is the ``d_hat = psi_d phi_d_hat`` that the last torque was divided by (at
    ``t = 0``, the one the first torque divides by).

    .. pydrake_system::

        name: AdaptiveOperationalSpaceController
        input_ports:
        - estimated_state
        - desired_task_trajectory
        - nullspace_torque (optional)
        output_ports:
        - actuation
        - task_error
        - parameter_estimates
        - denominator_estimate

    Args:
        control_plant: supplies the kinematics and the structure of the parameter basis: its centres of
            mass, products of inertia and rotor inertias are taken as known (built into the ``M_k`` and the
            ``"known"`` matrix); only its masses and principal rotational inertias are estimated, so their
            values in this plant are not used.
        frame: name of the task frame, whose origin is the task point.
        task_rows: world coordinates of its origin that form ``x`` (``m = n - 1`` of them, distinct, among 0, 1, 2).
        kz: the task-position gain ``K_z`` of ``alpha = xdot_d - K_z z`` [1/s] (positive scalar, diagonal, or SPD
            matrix).
        knu: the task-velocity gain ``K_nu`` [1/s], alike.
        gamma: ``gamma`` > 0 of (41).
        gamma_d: the diagonal of ``Gamma_d`` of (42) (positive scalar or one per entry of ``phi_d``).
        gamma_n: the diagonal of ``Gamma_n`` of (44) (positive scalar or one per entry of ``phi_n``).
        gamma_g: the diagonal of ``Gamma_g`` of (43) (positive scalar or one per entry of ``phi_g``; default 1).
        epsilon: ``eps`` of (37), ``0 < eps < lambda_min(K_nu)`` (38).
        initial_beta: ``beta_hat(0)`` > 0.
        initial_phi_d: ``phi_d_hat(0)`` (scalar or vector, every entry >= ``phi_d_min``); the ``"known"``
            coefficient's entry is set to 1 whatever is given.
        initial_phi_n: ``phi_n_hat(0)`` (scalar or vector; default 0); the ``"known"`` coefficient's entry is set
            to 1 whatever is given.
        initial_phi_g: ``phi_g_hat(0)`` (scalar or one per entry of ``phi_g``; default 0).
        phi_d_min: the lower bound of the ``phi_d`` box (> 0, scalar or vector).
        period: sampling period ``T`` [s] (default 1 ms).
        adapt: False freezes every estimate at its initial value (the baseline of a non-adaptive law).
        singularity_tolerance: a sample with ``det(J J^T)`` below it raises ``RuntimeError``.
        denominator_tolerance: a sample with ``d_hat = psi_d phi_d_hat`` below it raises ``RuntimeError``.
            ``d`` vanishes like ``det(J J^T)^2`` near a kinematic singularity and ``f_u`` grows like
            ``1 / d_hat``: this bounds the torque instead of letting it reach 1e9 N m near a singularity.

    Raises:
        TypeError: as :class:`OperationalSpaceController`, and for an ``adapt`` that is not a bool.
        ValueError: as :class:`OperationalSpaceController`, and for an arm without exactly one degree of
            redundancy, an ``epsilon`` not below ``lambda_min(K_nu)``, a gain, bound or ``initial_beta`` not
            > 0, an estimate vector of the wrong length, or ``initial_phi_d`` below ``phi_d_min``.
    """

    def __init__(
        self,
        control_plant: MultibodyPlant,
        *,
        frame: str,
        task_rows: Sequence[int],
        kz,
        knu,
        gamma: float,
        gamma_d,
        gamma_n,
        epsilon: float,
        initial_beta: float,
        initial_phi_d,
        phi_d_min,
        initial_phi_n=0.0,
        gamma_g=1.0,
        initial_phi_g=0.0,
        period: float = 1e-3,
        adapt: bool = True,
        singularity_tolerance: float = 1e-6,
        denominator_tolerance: float = 1e-3,
    ):
        regressors = OperationalSpaceRegressors(control_plant, frame, task_rows)
        m, l = regressors.num_task, regressors.num_parameters
        super().__init__(control_plant, period, m, kz, knu, singularity_tolerance)
        self._regressors = regressors
        self._gamma = validation.positive_scalar(gamma, "gamma")
        self._epsilon = validation.positive_scalar(epsilon, "epsilon")
        lambda_min = float(np.linalg.eigvalsh(self._knu)[0])
        if self._epsilon >= lambda_min:
            raise ValueError(f"epsilon: must be < lambda_min(K_nu) = {lambda_min:g} (eq 38), got {self._epsilon:g}")
        self._d_tolerance = validation.positive_scalar(denominator_tolerance, "denominator_tolerance")
        if not isinstance(adapt, bool):
            raise TypeError(f"adapt: expected a bool, got {type(adapt).__name__}")
        adapted = np.array([name != KNOWN_PARAMETER for name in regressors.parameter_names])
        self._gamma_d = np.where(adapted, validation.positive_vector(gamma_d, l, "gamma_d"), 0.0)
        self._gamma_n = np.where(adapted, validation.positive_vector(gamma_n, l, "gamma_n"), 0.0)
        lg = len(regressors.gravity_parameter_names)
        self._gamma_g = validation.positive_vector(gamma_g, lg, "gamma_g")
        self._phi_d_min = np.where(adapted, validation.positive_vector(phi_d_min, l, "phi_d_min"), -np.inf)
        phi_d0 = np.where(adapted, validation.vector(initial_phi_d, l, "initial_phi_d"), 1.0)
        if np.any(phi_d0 < self._phi_d_min):
            raise ValueError(f"initial_phi_d: every entry must be >= phi_d_min, got {phi_d0.tolist()}")
        phi_n0 = np.where(adapted, validation.vector(initial_phi_n, l, "initial_phi_n"), 1.0)
        phi_g0 = validation.vector(initial_phi_g, lg, "initial_phi_g")
        beta0 = validation.positive_scalar(initial_beta, "initial_beta")
        self._adapt = adapt
        self.estimate_slices = {
            "beta_hat": slice(0, 1),
            "phi_d_hat": slice(1, 1 + l),
            "phi_n_hat": slice(1 + l, 1 + 2 * l),
            "phi_g_hat": slice(1 + 2 * l, 1 + 2 * l + lg),
        }
        self._estimates = self.declare_state(
            np.concatenate([[beta0], phi_d0, phi_n0, phi_g0]), output="parameter_estimates"
        )
        self._phi_d_slice, self._phi_n_slice, self._phi_g_slice = (
            self.estimate_slices[key] for key in ("phi_d_hat", "phi_n_hat", "phi_g_hat")
        )
        self._has_gravity = regressors.has_gravity
        self.declare_state([0.0], output="denominator_estimate", reported=True)
        # One box Euler step for the whole estimate vector: its rate gains and lower bounds.
        self._rate_gains = np.concatenate([[self._gamma], self._gamma_d, self._gamma_n, self._gamma_g])
        self._lower = np.concatenate([[-np.inf], self._phi_d_min, np.full(l + lg, -np.inf)])

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the entries of ``phi_d_hat`` and ``phi_n_hat`` (the inertial parameters); the output
        ``parameter_estimates`` holds more: its names, one to one, are :attr:`estimate_names`."""
        return self._regressors.parameter_names

    @property
    def estimate_names(self) -> tuple[str, ...]:
        """One name per entry of ``parameter_estimates``: ``beta_hat``, ``phi_d_hat[<parameter>]``,
        ``phi_n_hat[<parameter>]`` and ``phi_g_hat[<pair>]`` (:attr:`estimate_slices` gives the blocks)."""
        names = self._regressors.parameter_names
        gravity = self._regressors.gravity_parameter_names
        return (
            "beta_hat",
            *(f"phi_d_hat[{p}]" for p in names),
            *(f"phi_n_hat[{p}]" for p in names),
            *(f"phi_g_hat[{p}]" for p in gravity),
        )

    @property
    def regressors(self) -> OperationalSpaceRegressors:
        return self._regressors

    def _control(self, context, u):
        n, regressors, T = self._n, self._regressors, self._period
        v, trajectory, tau_n = (u[part] for part in self._parts)
        regressors.set_full_state(u[: 2 * n])
        self._check_singularity(context, regressors.det_JJt)
        J = regressors.J
        z, nu, alphadot, task_error = self._errors(regressors.x, J @ v, trajectory)
        estimates = context.get_discrete_state(self._estimates).get_value()
        beta = float(estimates[0])
        phi_d, phi_n, phi_g = estimates[self._phi_d_slice], estimates[self._phi_n_slice], estimates[self._phi_g_slice]
        psi_d = regressors.psi_d()
        compensation = regressors.psi_n_times(tau_n, phi_n)  # psi_n(tau_n) phi_n_hat, eq (15)
        if self._has_gravity:
            psi_g = -regressors.psi_g()  # eq 25: Jbar_n^T (tau_n - G) = psi_n phi_n + psi_g phi_g
            compensation += psi_g @ phi_g
        d_hat = float(psi_d @ phi_d)
        if d_hat < self._d_tolerance:
            raise RuntimeError(
                f"{self.get_name()}: d_hat = psi_d phi_d_hat = {d_hat:.3g} < denominator_tolerance at "
                f"t = {context.get_time():.6g} s (det(J J^T) = {regressors.det_JJt:.3g}: near a kinematic singularity)"
            )
        w_norm, psi_w = robust_products(nu, v, alphadot)  # |psi^T nu| and psi psi^T nu
        denominator = w_norm * beta + self._epsilon * float(nu @ nu)
        f_u = self._knu @ nu
        f_u += z
        f_u += compensation
        if denominator > 0.0:  # the robust term is 0 at nu = 0 (class docstring)
            f_u += psi_w * (beta * beta / denominator)
        f_u *= -1.0 / d_hat  # eq (37)
        tau = J.T @ f_u + tau_n
        if self._adapt:  # eqs (41), (42) with the box, (44), (43)
            rates = [[w_norm], psi_d * float(nu @ f_u), regressors.psi_n_transpose_times(tau_n, nu)]
            if self._has_gravity:
                rates.append(psi_g.T @ nu)
            rate = np.concatenate(rates)
            rate *= self._rate_gains
            estimates = box_euler_step(estimates, rate, self._lower, T)
        return tau, [task_error, estimates, [d_hat]]
