"""Task-space Slotine-Li adaptive control of redundant arms: every inertial parameter (physically consistent
by the natural rule), a null-space objective, and task-space ACPP (rotor inertias only, projected)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from acpp_drake import validation
from acpp_drake.adaptation.task_kinematics import TaskKinematics, adjugate, determinant
from acpp_drake.controllers._base import SampledController
from acpp_drake.controllers.slotine_li import AdaptationOptions, SlotineLiAdaptation

__all__ = ["NULLSPACE_OBJECTIVES", "TaskSpaceAdaptiveController"]

NULLSPACE_OBJECTIVES = ("joint_limit_centring", "none", "input")


class TaskSpaceAdaptiveController(SampledController):
    """Slotine-Li adaptive control with a task-space reference, for an arm with ``n >= m`` joints.

    With the task point ``x = S p_WF(q)`` (:class:`~acpp_drake.adaptation.task_kinematics.TaskKinematics`), ``J = dx/dq``,
    ``e = x - x_d`` and ``Lambda`` symmetric positive definite, the reference is

        xdot_r  = xdot_d - Lambda e,            xddot_r = xddot_d - Lambda (xdot - xdot_d),
        qdot_r  = J^+ xdot_r + (I - J^+ J) nu_0 = J^T A^-1 (xdot_r - J nu_0) + nu_0,    A = J J^T + lambda^2 I,
        s       = qdot - qdot_r,

    and ``qddot_r`` is the exact time derivative of ``qdot_r`` along the measured motion (no acceleration
    enters it): with ``y = A^-1 (xdot_r - J nu_0)``,

        qddot_r = Jdot^T y + J^T A^-1 (xddot_r - Jdot nu_0 - J nudot_0 - Adot y) + nudot_0,
        Adot    = Jdot J^T + J Jdot^T + d(lambda^2)/dt I,

    ``Jdot`` from :meth:`~acpp_drake.adaptation.task_kinematics.TaskKinematics.jacobian_and_derivative`. The torque is

        tau = Y(q, qdot, qdot_r, qddot_r) pi_hat + diag(qddot_r) a_hat - K s + (I - J^T A^-1 J) tau_n,

    with ``Y`` the Slotine-Li regressor (:class:`~acpp_drake.adaptation.regressor.InertialRegressor`) and the estimates
    stepped per sample by the rules of :class:`~acpp_drake.controllers.InertialParameterAdaptiveController`
    (the shared :class:`~acpp_drake.controllers.slotine_li.SlotineLiAdaptation`): ``"gradient"``
    (textbook, unconstrained) or ``"natural"`` (every pseudo-inertia positive definite at every sample).
    ``bodies=()`` with ``rule="gradient"`` and ``rotor_beta`` is task-space ACPP: only the rotor inertias
    adapt, projected to ``a_hat >= beta`` (ACPP eqs 15-17; the ACPP paper's future work).

    Null-space objective ``nu_0``: ``"joint_limit_centring"`` (default): ``nu_0 = -k_0 grad w(q)``,
    ``w = 1/2 sum_i ((q_i - qbar_i) / (qmax_i - qmin_i))^2`` with ``qbar`` the middle of the joint limits
    (the control plant's, or ``joint_limits``), so ``nudot_0 = -k_0 (qdot - 0) / (qmax - qmin)^2``
    elementwise; ``"none"``: ``nu_0 = 0`` (the minimum-norm reference); ``"input"``: ``[nu_0; nudot_0]`` from
    the ``nullspace_reference`` input (2n), which must supply the derivative too.

    Singularities. ``lambda = 0`` while the manipulability ``w_J = sqrt(det(J J^T))`` is at least
    ``damping_threshold``: the law is then exactly the undamped one. Below it, ``lambda^2 = max_damping^2
    (1 - w_J / damping_threshold)^2`` (continuously differentiable, its derivative from ``d w_J/dt = w_J/2
    tr((J J^T)^-1 (Jdot J^T + J Jdot^T))`` enters ``Adot``), which bounds ``|J^+|_2 = max_i sigma_i /
    (sigma_i^2 + lambda^2) <= 1 / (2 lambda)``; a sample with ``w_J < singularity_tolerance`` raises
    ``RuntimeError`` (never a NaN or an unbounded torque).

    Lyapunov argument (continuous time, ``lambda = 0``, ``tau_n = 0``, ``H = M + M_m`` the true inertia).
    ``H sdot + C s + K s = Y pi_tilde + diag(qddot_r) a_tilde`` and ``Hdot - 2C`` skew give, with
    ``V = s^T H s / 2 + W`` (``W`` the gradient rule's quadratic form or the natural rule's log-det
    divergence, :class:`~acpp_drake.controllers.InertialParameterAdaptiveController`), ``Vdot = -s^T K s
    <= 0``: ``s`` is square integrable and bounded, and, with ``x_d`` and its two derivatives bounded and the
    arm away from singularities (``J^+`` and ``qddot_r`` bounded), ``sdot`` is bounded, so ``s -> 0``
    (Barbalat). Then ``J s = edot + Lambda e`` (``J J^+ = I``, ``J (I - J^+ J) = 0``), so the task error
    ``e -> 0``, and ``(I - J^+ J) s -> 0``: the self-motion follows the null-space objective. Nothing here
    needs the estimates to converge; they approach the truth only under persistent excitation, in the
    identifiable combinations. In the damped region ``J s = edot + Lambda e + lambda^2 A^-1 (xdot_r - J
    nu_0)``: the task error stays bounded, not zero. ``Vdot = -s^T K s`` is for the plain rules: the ACPP
    projection (``rotor_beta``) makes it ``<=``; a sample whose step the trust region shortened does not
    cancel the cross term; before ``adaptation_start`` ``V`` need not decrease (the argument starts then). A ``nullspace_torque`` adds ``s^T (I - J^+ J)^T tau_n``
    to ``Vdot``, which has no sign: it voids the argument (it is the port of the other task-space laws; a
    convergent null-space motion goes through ``nu_0`` instead). At ``T > 0`` all of this holds up to
    ``O(T)`` terms.

    .. pydrake_system::

        name: TaskSpaceAdaptiveController
        input_ports:
        - estimated_state
        - desired_task_trajectory
        - nullspace_torque (optional)
        - nullspace_reference (nullspace_objective "input" only)
        output_ports:
        - actuation
        - inertial_parameter_estimate
        - actuator_inertia_estimate
        - limited_steps
        - task_error
        - sliding_variable
        - pseudo_inverse_damping

    ``desired_task_trajectory`` is ``[x_d; xdot_d; xddot_d]`` (3m); ``nullspace_torque`` (n) is optional (zero
    when unconnected); ``nullspace_reference`` exists only with ``nullspace_objective="input"``.
    ``task_error`` is ``[e; edot] = [x - x_d; xdot - xdot_d]`` (2m), ``sliding_variable`` is ``s`` (n),
    ``pseudo_inverse_damping`` is ``lambda``; the three as computed at the last sample (at ``t = 0``, at the
    initial state). ``inertial_parameter_estimate`` lines up one to one with :attr:`parameter_names`, and
    ``actuator_inertia_estimate`` with :attr:`actuator_names`; both are the estimates the next torque uses.
    Sampling semantics: :class:`~acpp_drake.controllers.SampledController`.

    Args:
        control_plant: finalized, fully actuated model (``qdot = v``): kinematics, the values of the bodies
            that are not adapted and the default initial estimates of those that are.
        frame: name of the task frame; its origin is the task point.
        task_rows: the world coordinates of that point that form ``x`` (distinct, among 0, 1, 2; ``m <= n``).
        task_gain: ``Lambda`` [1/s] (positive scalar, diagonal or SPD ``m x m``).
        kd: ``K`` [N m s / rad] (same, ``n x n``).
        period: sampling period ``T`` [s].
        rotor_beta: with ``rule="gradient"``, project the rotor estimates to ``>= rotor_beta`` (ACPP).
        adapt: False holds every estimate at its initial value (the frozen or the exact-model baseline).
        adaptation_start: the estimates are held at every sample before this time [s] (default 0): a start
            after the start-up transient, whose large ``s`` (``Lambda`` times the initial task offset) would
            otherwise throw the estimates far off while the excitation that brings them back is weak.
        nullspace_objective: ``"joint_limit_centring"``, ``"none"`` or ``"input"``.
        nullspace_gain: ``k_0 >= 0`` [rad^2/s] of the joint-limit centring (default 1; only with it).
        joint_limits: ``(lower, upper)`` for the centring (default: the control plant's, which must be finite).
        damping_threshold: manipulability below which the pseudo-inverse is damped (> singularity_tolerance).
        max_damping: ``lambda`` as ``w_J`` reaches 0 (> 0).
        singularity_tolerance: a sample with ``w_J`` below it raises ``RuntimeError``.
        bodies: the adapted bodies: ``"all"`` (every body a joint moves and that has mass), a sequence of body
            names, or ``()`` (none); as for :class:`~acpp_drake.controllers.InertialParameterAdaptiveController`.
        rule: ``"natural"`` (default) or ``"gradient"``.
        parameter_gain: gradient: the diagonal of ``Gamma`` (scalar, or one per adapted parameter); natural:
            ``gamma_i`` (scalar, or one per adapted body). Default 1.
        initial_parameters: the adapted bodies' initial ``pi_hat`` (``10 x`` adapted bodies), or None (the
            control plant's).
        adapt_rotor_inertia: adapt ``a_hat`` (else it is held at ``initial_rotor_inertia``).
        rotor_gain: ``L_m`` (scalar or per joint; default 0.15).
        initial_rotor_inertia: ``a_hat[0]`` [kg m^2], scalar or per joint (default 0.05).
        max_step: the natural rule's largest step per sample [nepers] (> 0; default 0.2).
        max_rate: the same limit per second [nepers/s] (> 0), which replaces ``max_step``, or None.
        upper_parameters: the parameters of the largest plausible body, per adapted body (``10 x`` adapted
            bodies), or None (no bound).
        lower_fraction: the floor of the bounded set as a fraction of ``P_up``, in (0, 1] (default 1e-4).
        rotor_bounds: ``(low, high)`` [kg m^2] of the rotor estimates, each a number or one per joint, or None.
        metric: the gradient rule's metric: ``"euclidean"`` (default) or ``"upper"`` (needs ``upper_parameters``).
        backend: ``"auto"``, ``"drake"`` or ``"numba"``, for the regressor
            (:class:`~acpp_drake.adaptation.regressor.InertialRegressor`) and for the task kinematics
            (:class:`~acpp_drake.adaptation.task_kinematics.TaskKinematics`).

    Raises:
        TypeError: for a plant that is not a MultibodyPlant, a frame, task rows, gain, estimate or flag of the
            wrong kind, or ``joint_limits`` that is not a pair.
        ValueError: for a plant that is not finalized, not fully actuated or with ``qdot != v``, more task
            coordinates than joints, bad task rows or frame, a gain or tolerance that is not positive, a
            ``damping_threshold`` not above ``singularity_tolerance``, an unknown null-space objective (or
            ``nullspace_gain``/``joint_limits`` given with another one), infinite or empty joint limits for the
            centring, or the checks of :class:`~acpp_drake.controllers.InertialParameterAdaptiveController`.
    """

    def __init__(
        self,
        control_plant: MultibodyPlant,
        *,
        frame: str,
        task_rows: Sequence[int],
        task_gain,
        kd,
        period: float = 1e-3,
        bodies: str | Sequence[str] = "all",
        rule: str = "natural",
        parameter_gain=1.0,
        initial_parameters=None,
        adapt_rotor_inertia: bool = True,
        rotor_gain=0.15,
        initial_rotor_inertia=0.05,
        rotor_beta: float | None = None,
        max_step: float = 0.2,
        max_rate: float | None = None,
        upper_parameters=None,
        lower_fraction: float = 1e-4,
        rotor_bounds=None,
        metric: str = "euclidean",
        backend: str = "auto",
        adapt: bool = True,
        adaptation_start: float = 0.0,
        nullspace_objective: str = "joint_limit_centring",
        nullspace_gain: float | None = None,
        joint_limits=None,
        damping_threshold: float = 1e-2,
        max_damping: float = 0.05,
        singularity_tolerance: float = 1e-4,
    ):
        n = validation.fully_actuated_plant(control_plant, "control_plant").shape[0]
        if control_plant.num_positions() != n:
            raise ValueError("control_plant: the task-space law needs qdot = v (revolute and prismatic joints only)")
        kinematics = TaskKinematics(control_plant, frame, task_rows, backend=backend)
        super().__init__(control_plant, period)
        m = self._m = kinematics.num_task
        if m > n:
            raise ValueError(f"task_rows: {m} task coordinates for {n} joints (needs n >= m)")
        self._kinematics = kinematics
        self._Lambda = validation.gain_matrix(task_gain, m, "task_gain")
        self._K = validation.gain_matrix(kd, n, "kd")
        self._tolerance = validation.positive_scalar(singularity_tolerance, "singularity_tolerance")
        self._threshold = validation.positive_scalar(damping_threshold, "damping_threshold")
        if self._threshold <= self._tolerance:
            raise ValueError(
                f"damping_threshold: must be > singularity_tolerance = {self._tolerance:g}, got {self._threshold:g}"
            )
        self._max_damping2 = validation.positive_scalar(max_damping, "max_damping") ** 2
        self._objective = self._nullspace_objective(control_plant, nullspace_objective, nullspace_gain, joint_limits)
        self._declare_input("estimated_state", 2 * n)
        self._declare_input("desired_task_trajectory", 3 * m)
        self._declare_input("nullspace_torque", n, optional=True)
        if nullspace_objective == "input":
            self._declare_input("nullspace_reference", 2 * n)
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
                rotor_beta=rotor_beta,
                adapt=adapt,
                adaptation_start=adaptation_start,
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
        """Names of the entries of ``actuator_inertia_estimate``, one to one."""
        self.declare_state(np.zeros(2 * m), output="task_error", reported=True)
        self.declare_state(np.zeros(n), output="sliding_variable", reported=True)
        self.declare_state([0.0], output="pseudo_inverse_damping", reported=True)

    def _nullspace_objective(self, plant, objective, gain, joint_limits):
        """``None`` (no centring) or ``(k_0 / range^2, centre)`` of the joint-limit centring."""
        if not isinstance(objective, str) or objective not in NULLSPACE_OBJECTIVES:
            raise ValueError(f"nullspace_objective: expected one of {NULLSPACE_OBJECTIVES}, got {objective!r}")
        self._objective_name = objective
        if objective != "joint_limit_centring":
            for value, name in ((joint_limits, "joint_limits"), (gain, "nullspace_gain")):
                if value is not None:
                    raise ValueError(f"{name}: only the 'joint_limit_centring' objective uses it, not {objective!r}")
            return None
        gain = 1.0 if gain is None else validation.nonnegative_scalar(gain, "nullspace_gain")
        n = self._n
        if joint_limits is None:
            lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
            if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
                raise ValueError(
                    "nullspace_objective: 'joint_limit_centring' needs finite joint limits; the control plant has "
                    f"{lower.tolist()} to {upper.tolist()}: pass joint_limits=(lower, upper) or another objective"
                )
        else:
            if not isinstance(joint_limits, Sequence) or len(joint_limits) != 2:
                raise TypeError("joint_limits: expected (lower, upper)")
            lower, upper = (validation.vector(value, n, "joint_limits") for value in joint_limits)
        if np.any(upper <= lower):
            raise ValueError(
                f"joint_limits: every upper limit must exceed its lower one, got {lower.tolist()} to {upper.tolist()}"
            )
        return gain / (upper - lower) ** 2, 0.5 * (lower + upper)

    @property
    def rule(self) -> str:
        return self._adaptation.rule

    @property
    def regressor(self):
        """The :class:`~acpp_drake.adaptation.regressor.InertialRegressor` of the control plant."""
        return self._adaptation.regressor

    @property
    def kinematics(self) -> TaskKinematics:
        return self._kinematics

    @property
    def adapted_bodies(self) -> tuple[str, ...]:
        """Names of the adapted bodies, in the order of ``inertial_parameter_estimate``."""
        return self._adaptation.adapted_bodies

    def reference(self, q, v, trajectory, nullspace_reference=None) -> tuple[np.ndarray, np.ndarray, float]:
        """``(qdot_r, qddot_r, lambda)`` at the state ``(q, v)`` and ``[x_d; xdot_d; xddot_d]`` (class
        docstring); ``nullspace_reference`` ``[nu_0; nudot_0]`` with the ``"input"`` objective. Raises
        ``RuntimeError`` past the singularity tolerance.

        Args:
            q: the positions [rad or m], ``(n,)``.
            v: the velocities, ``(n,)``.
            trajectory: ``[x_d; xdot_d; xddot_d]``, ``(3 m,)`` [m, m/s, m/s^2].
            nullspace_reference: ``[nu_0; nudot_0]``, ``(2 n,)``; read only with the ``"input"`` objective.

        Returns:
            ``(qdot_r, qddot_r, lambda)``, two ``(n,)`` arrays and the pseudo-inverse's damping.

        Raises:
            TypeError: if an argument is not numeric (or ``nullspace_reference`` is None with ``"input"``).
            ValueError: if an argument has the wrong length or a non-finite entry.
            RuntimeError: if the manipulability is below ``singularity_tolerance``.
        """
        n, m = self._n, self._m
        arguments = [
            validation.vector(q, n, "q"),
            validation.vector(v, n, "v"),
            validation.vector(trajectory, 3 * m, "trajectory"),
        ]
        if self._objective_name == "input":
            arguments.append(validation.vector(nullspace_reference, 2 * n, "nullspace_reference"))
        qdot_r, qddot_r, damping, _ = self._reference(0.0, *arguments)
        return qdot_r, qddot_r, damping

    def _reference(self, time, q, v, trajectory, nullspace_reference=None):
        """``(qdot_r, qddot_r, lambda, (x, xdot, J, A^-1))``: :meth:`reference` and what the torque reuses."""
        n, m = self._n, self._m
        kinematics = self._kinematics
        x, J, Jdot = kinematics.task_state(q, v)
        xdot = J @ v
        x_d, xdot_d, xddot_d = trajectory[:m], trajectory[m : 2 * m], trajectory[2 * m :]
        xdot_r = xdot_d - self._Lambda @ (x - x_d)
        xddot_r = xddot_d - self._Lambda @ (xdot - xdot_d)
        A = J @ J.T
        w = float(np.sqrt(max(determinant(A), 0.0)))
        if w < self._tolerance:
            raise RuntimeError(
                f"{self.get_name()}: kinematic singularity at t = {time:.6g} s (manipulability "
                f"sqrt(det(J J^T)) = {w:.3g} < singularity_tolerance = {self._tolerance:g})"
            )
        JdotJt = Jdot @ J.T
        Adot = JdotJt + JdotJt.T
        damping2 = 0.0
        if w < self._threshold:
            wdot = 0.5 * float(np.sum(adjugate(A) * Adot.T)) / w  # w/2 tr(A^-1 Adot), A^-1 = adj(A) / w^2
            gap = 1.0 - w / self._threshold
            damping2 = self._max_damping2 * gap * gap
            A = A + damping2 * np.eye(m)
            Adot = Adot - (2.0 * self._max_damping2 * gap * wdot / self._threshold) * np.eye(m)
        if self._objective is not None:
            weights, centre = self._objective
            nu0, nudot0 = -weights * (q - centre), -weights * v
        elif nullspace_reference is not None:
            nu0, nudot0 = nullspace_reference[:n], nullspace_reference[n:]
        else:
            nu0 = nudot0 = np.zeros(n)
        A_inverse = np.linalg.inv(A)
        y = A_inverse @ (xdot_r - J @ nu0)
        ydot = A_inverse @ (xddot_r - Jdot @ nu0 - J @ nudot0 - Adot @ y)
        qdot_r = J.T @ y + nu0
        qddot_r = Jdot.T @ y + J.T @ ydot + nudot0
        return qdot_r, qddot_r, float(np.sqrt(damping2)), (x, xdot, J, A_inverse)

    def _control(self, context, u):
        n, m = self._n, self._m
        q, v = u[:n], u[n : 2 * n]
        trajectory, tau_n = u[2 * n : 2 * n + 3 * m], u[2 * n + 3 * m : 3 * n + 3 * m]
        nullspace_reference = u[3 * n + 3 * m :] if self._objective_name == "input" else None
        qdot_r, qddot_r, damping, (x, xdot, J, A_inverse) = self._reference(
            context.get_time(), q, v, trajectory, nullspace_reference
        )
        s = v - qdot_r
        tau, estimates = self._adaptation.evaluate(context, u[: 2 * n], qdot_r, qddot_r, s)
        tau -= self._K @ s
        if tau_n.any():
            tau += tau_n - J.T @ (A_inverse @ (J @ tau_n))  # (I - J^+ J)^T tau_n, symmetric since J^+ = J^T A^-1
        errors = np.concatenate([x - trajectory[:m], xdot - trajectory[m : 2 * m]])
        return tau, [*estimates, errors, s, [damping]]
