"""The Slotine-Li adaptation shared by the joint-space and the task-space full-parameter laws: its options
(:class:`AdaptationOptions`) and one sample of its estimates (:class:`SlotineLiAdaptation`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from acpp_drake import validation
from acpp_drake.adaptation import step_kernels
from acpp_drake.adaptation.parameters import (
    BASIS_FLAT,
    BASIS_INVERSE_C,
    parameters_from_pseudo_inertias,
    pseudo_inertias,
)
from acpp_drake.adaptation.regressor import InertialRegressor
from acpp_drake.adaptation.update_rules import (
    acpp_euler_step,
    log_det_metrics,
    natural_parameter_step,
    natural_positive_step,
    project_pseudo_inertias,
)
from acpp_drake.controllers._base import DIVERGENCE_FACTOR

__all__ = ["RULES", "AdaptationOptions", "SlotineLiAdaptation"]

_sum = np.add.reduce

RULES = ("gradient", "natural")


@dataclass(frozen=True)
class AdaptationOptions:
    """The options of a Slotine-Li adaptation (:class:`SlotineLiAdaptation`), one field per option: what the
    joint-space (:class:`InertialParameterAdaptiveController`) and the task-space
    (:class:`~acpp_drake.controllers.TaskSpaceAdaptiveController`) full-parameter laws take as keywords, checked
    when the adaptation is built. The defaults are the joint-space law's.

    Args:
        bodies: ``"all"`` (every body with mass) or the names of the adapted bodies.
        rule: ``"natural"`` or ``"gradient"`` (:data:`RULES`).
        parameter_gain: the parameter gain: per body (natural rule, or the gradient rule with the ``"upper"``
            metric) or per parameter (gradient rule).
        initial_parameters: the adapted bodies' initial parameters (10 per body), or None (the model's).
        adapt_rotor_inertia: whether the reflected rotor inertias are adapted too.
        rotor_gain: the rotor estimates' gain, one per joint or a scalar.
        initial_rotor_inertia: the initial rotor estimates [kg m^2], one per joint or a scalar.
        max_step: the natural rule's trust region per sample [nepers].
        max_rate: the same per second (overrides ``max_step``), or None.
        upper_parameters: the largest plausible parameters (10 per adapted body), bounding the estimates, or None.
        lower_fraction: with ``upper_parameters``, the lower bound ``lower_fraction P_up <= P``, in (0, 1].
        rotor_bounds: ``(low, high)`` bounds of the rotor estimates (each a number or one per joint), or None.
        metric: the gradient rule's metric: ``"euclidean"`` or ``"upper"`` (from ``upper_parameters``).
        backend: the regressor's: ``"auto"``, ``"drake"`` or ``"numba"``.
        rotor_beta: the lower bound [kg m^2] of the ACPP projection of the rotor estimates (gradient rule, with
            ``adapt_rotor_inertia``; not with ``rotor_bounds``), or None (none).
        adapt: False holds every estimate at its initial value.
        adaptation_start: the time [s] before which the estimates are held (>= 0).
    """

    bodies: str | Sequence[str] = "all"
    rule: str = "natural"
    parameter_gain: object = 1.0
    initial_parameters: object = None
    adapt_rotor_inertia: bool = True
    rotor_gain: object = 0.15
    initial_rotor_inertia: object = 0.05
    max_step: float = 0.2
    max_rate: float | None = None
    upper_parameters: object = None
    lower_fraction: float = 1e-4
    rotor_bounds: object = None
    metric: str = "euclidean"
    backend: str = "auto"
    rotor_beta: float | None = None
    adapt: bool = True
    adaptation_start: float = 0.0


class SlotineLiAdaptation:
    """The model term ``Y(q, qdot, qdot_r, qddot_r) pi_hat + diag(qddot_r) a_hat`` of a Slotine-Li law and
    one sample of its estimates, shared by the joint-space and the task-space law (which differ only in how
    they form ``qdot_r``, ``qddot_r`` and ``s``).

    It declares three state groups on ``system`` (a :class:`~acpp_drake.controllers.SampledController`,
    in this order): ``inertial_parameter_estimate`` (one to one with :attr:`parameter_names`),
    ``actuator_inertia_estimate`` and ``limited_steps``; :meth:`evaluate` returns their next values.
    The rules, gains and their checks: :class:`InertialParameterAdaptiveController`; ``rotor_beta`` (the
    gradient rule only) projects the rotor estimates as ACPP does (eqs 15-17,
    :func:`~acpp_drake.adaptation.update_rules.acpp_euler_step`); ``adapt=False`` holds every estimate (a frozen law), and
    ``adaptation_start`` holds them at every sample before that time [s] (a start after the start-up
    transient: the Lyapunov argument holds from then on, with ``V`` at that time).

    Args:
        system: the controller that owns the state groups (its control plant and period are read).
        options: the adaptation's options (:class:`AdaptationOptions`).

    Raises:
        TypeError: as :class:`InertialParameterAdaptiveController`.
        ValueError: as :class:`InertialParameterAdaptiveController`, and for a ``rotor_beta`` not > 0, above an
            initial rotor estimate, or given with the natural rule or without ``adapt_rotor_inertia``, or a
            negative ``adaptation_start``.
    """

    def __init__(self, system, options: AdaptationOptions):
        if not isinstance(options, AdaptationOptions):
            raise TypeError(f"options: expected an AdaptationOptions, got {type(options).__name__}")
        bodies, rule, parameter_gain, initial_parameters = (
            options.bodies,
            options.rule,
            options.parameter_gain,
            options.initial_parameters,
        )
        adapt_rotor_inertia, rotor_gain, initial_rotor_inertia = (
            options.adapt_rotor_inertia,
            options.rotor_gain,
            options.initial_rotor_inertia,
        )
        max_step, max_rate, upper_parameters, lower_fraction = (
            options.max_step,
            options.max_rate,
            options.upper_parameters,
            options.lower_fraction,
        )
        rotor_bounds, metric, backend = options.rotor_bounds, options.metric, options.backend
        rotor_beta, adapt, adaptation_start = options.rotor_beta, options.adapt, options.adaptation_start
        if not isinstance(rule, str) or rule not in RULES:
            raise ValueError(f"rule: expected one of {RULES}, got {rule!r}")
        for value, name in ((adapt_rotor_inertia, "adapt_rotor_inertia"), (adapt, "adapt")):
            if not isinstance(value, bool):
                raise TypeError(f"{name}: expected a bool, got {type(value).__name__}")
        plant, period = system.control_plant, system.period
        n = self._n = plant.num_velocities()
        self._regressor = InertialRegressor(plant, backend=backend)
        # The compiled products and steps with the compiled regressor (the same numbers to rounding).
        self._compiled = self._regressor.backend == "numba"
        self._rule, self._period, self._adapt = rule, period, adapt
        self._start = validation.nonnegative_scalar(adaptation_start, "adaptation_start")
        self._owner_name = system.get_name  # read at an error: runs rename their controllers after construction
        self._adapted = self._adapted_bodies(bodies)
        count = len(self._adapted)
        self._columns = np.array([10 * b + k for b in self._adapted for k in range(10)], dtype=int)
        contiguous = count > 0 and self._adapted == list(range(self._adapted[0], self._adapted[-1] + 1))
        self._adapted_rows = (
            slice(self._adapted[0], self._adapted[-1] + 1) if contiguous else self._adapted
        )  # a view when it can
        if self._compiled:  # the compiled path's J, K, tau and gradient, written at every update
            self._rows = np.array(self._adapted, dtype=np.int64)
            bodies_count = self._regressor.num_bodies
            self._buffers = (
                np.empty((bodies_count, 6, n)),
                np.empty((bodies_count, 6, 10)),
                np.empty(n),
                np.empty((count, 10)),
            )
        self._pi = self._regressor.parameters()
        names = self._regressor.parameter_names()
        self.parameter_names: tuple[str, ...] = tuple(names[c] for c in self._columns)
        pi0 = self._pi[self._columns]
        if initial_parameters is not None:
            pi0 = validation.vector(initial_parameters, 10 * count, "initial_parameters")
        if not isinstance(metric, str) or metric not in ("euclidean", "upper"):
            raise ValueError(f"metric: expected 'euclidean' or 'upper', got {metric!r}")
        if metric == "upper" and (rule != "gradient" or upper_parameters is None):
            raise ValueError(
                "metric: 'upper' is the gradient rule's Gamma from upper_parameters; give rule='gradient' and upper_parameters"
            )
        self._metric = None
        if rule == "gradient" and metric == "upper":
            self._gain = validation.positive_vector(parameter_gain, count, "parameter_gain") if count else np.zeros(0)
        elif rule == "gradient":
            self._gain = (
                validation.positive_vector(parameter_gain, 10 * count, "parameter_gain") if count else np.zeros(0)
            )
        else:
            self._gain = validation.positive_vector(parameter_gain, count, "parameter_gain") if count else np.zeros(0)
            singular = (
                [self.adapted_bodies[b] for b in np.flatnonzero(np.linalg.eigvalsh(pseudo_inertias(pi0))[:, 0] <= 0.0)]
                if count
                else []
            )
            if singular:
                raise ValueError(
                    "initial_parameters: the natural rule needs every adapted body's pseudo-inertia positive definite; "
                    f"it is not for {singular} (a massless body cannot be adapted: leave it out of bodies)"
                )
        a0 = validation.vector(initial_rotor_inertia, n, "initial_rotor_inertia")
        self._rotor_beta = None
        if rotor_beta is not None:
            if not adapt_rotor_inertia:
                raise ValueError("rotor_beta: projects adapted rotor estimates; adapt_rotor_inertia is False")
            if rule != "gradient":
                raise ValueError("rotor_beta: the ACPP projection of the rotor estimates goes with rule='gradient'")
            self._rotor_beta = validation.positive_scalar(rotor_beta, "rotor_beta")
            if np.any(a0 < self._rotor_beta):
                raise ValueError(
                    f"initial_rotor_inertia: every entry must be >= rotor_beta = {self._rotor_beta}, got {a0.tolist()}"
                )
        if rule == "natural" and adapt_rotor_inertia and np.any(a0 <= 0.0):
            raise ValueError(f"initial_rotor_inertia: the natural rule needs every entry > 0, got {a0.tolist()}")
        if rule == "gradient" and np.any(a0 < 0.0):
            raise ValueError(f"initial_rotor_inertia: every entry must be >= 0, got {a0.tolist()}")
        self._adapt_rotor = adapt_rotor_inertia
        self._rotor_gain = validation.positive_vector(rotor_gain, n, "rotor_gain")
        self._rotor_scale = 1.0 / np.where(a0 > 0.0, a0 * a0, 1.0)
        self._max_step = validation.positive_scalar(max_step, "max_step")
        if max_rate is not None:  # the same trust region in nepers per second, whatever the period
            self._max_step = validation.positive_scalar(max_rate, "max_rate") * period
        self._upper = None
        if upper_parameters is not None:
            upper = pseudo_inertias(validation.vector(upper_parameters, 10 * count, "upper_parameters"))
            floor = validation.positive_scalar(lower_fraction, "lower_fraction")
            if floor > 1:
                raise ValueError(f"lower_fraction: must be in (0, 1], got {floor}")
            if count and np.any(np.linalg.eigvalsh(upper)[:, 0] <= 0):
                raise ValueError("upper_parameters: every pseudo-inertia must be positive definite")
            if count:
                factor = np.linalg.cholesky(upper)
                _, outside = project_pseudo_inertias(pseudo_inertias(pi0), factor, floor * (1 - 1e-12), 1 + 1e-12)
                if outside.any():
                    names = [self.adapted_bodies[b] for b in np.flatnonzero(outside)]
                    raise ValueError(
                        f"upper_parameters: the initial estimates of {names} are not in lower_fraction P_up <= P <= P_up"
                    )
                self._upper = (factor, floor)
                if metric == "upper":  # Gamma_b = gamma_b G_b^-1, applied as one (B, 10, 10) product
                    self._metric = self._gain[:, None, None] * np.linalg.inv(log_det_metrics(upper))
        self._rotor_bounds = None
        if rotor_bounds is not None:
            if not adapt_rotor_inertia or rotor_beta is not None:
                raise ValueError(
                    "rotor_bounds: bounds adapted rotor estimates (adapt_rotor_inertia=True, and not with rotor_beta)"
                )
            if isinstance(rotor_bounds, (str, bytes)) or not hasattr(rotor_bounds, "__len__") or len(rotor_bounds) != 2:
                raise ValueError(
                    f"rotor_bounds: expected (low, high), each a number or one per joint, got {rotor_bounds!r}"
                )
            low, high = (
                validation.positive_vector(bound, n, f"rotor_bounds[{i}]") for i, bound in enumerate(rotor_bounds)
            )
            if np.any(low > high) or np.any(a0 < low) or np.any(a0 > high):
                raise ValueError(
                    f"rotor_bounds: expected (low, high) with 0 < low <= initial_rotor_inertia <= high on every joint, got {low.tolist()}, "
                    f"{high.tolist()} for initial estimates {a0.tolist()}"
                )
            self._rotor_bounds = (low, high)
        # The natural steps' constant inputs, made once: gamma_b T per body and the rotors' gamma T / a0^2.
        self._steps = (
            np.ascontiguousarray(period * self._gain),
            np.ascontiguousarray(period * self._rotor_gain * self._rotor_scale),
        )
        # The divergence guard's bounds (DIVERGENCE_FACTOR): per rotor, per adapted body's pseudo-inertia.
        scale = float(np.max(np.diag(plant.CalcMassMatrix(plant.CreateDefaultContext()))))
        self._rotor_limit = DIVERGENCE_FACTOR * np.maximum(np.abs(a0), scale)
        # Per adapted body, its largest |parameter| (mass, first moment, inertia about Bo: SI units).
        sizes = np.abs(pi0.reshape(-1, 10)).max(axis=1, initial=0.0)
        self._parameter_limit = DIVERGENCE_FACTOR * np.maximum(sizes, 1e-3 * max(sizes.max(initial=0.0), 1e-9))
        order = np.argmax(system.rigid_body_terms.actuation_from_generalized.T, axis=1)  # the actuator of each velocity
        actuators = [plant.get_joint_actuator(index).name() for index in plant.GetJointActuatorIndices()]
        self.actuator_names: tuple[str, ...] = tuple(actuators[i] for i in order)
        self._parameters = system.declare_state(pi0, output="inertial_parameter_estimate")
        self._rotor = system.declare_state(a0, output="actuator_inertia_estimate")
        self._limited = system.declare_state([0.0], output="limited_steps")

    def _adapted_bodies(self, bodies) -> list[int]:
        names = self._regressor.body_names()
        if isinstance(bodies, str):
            if bodies != "all":
                raise ValueError(f"bodies: expected 'all' or a sequence of body names, got {bodies!r}")
            # A massless body (a tool frame, a welded marker) has nothing to adapt and no pseudo-inertia to
            # start the natural rule from: "all" means every body with mass.
            massless = np.linalg.eigvalsh(pseudo_inertias(self._regressor.parameters()))[:, 0] <= 0.0
            if massless.any():
                warnings.warn(
                    f"bodies='all': {[names[b] for b in np.flatnonzero(massless)]} have no mass and are not adapted "
                    "(their parameters stay the model's)",
                    stacklevel=4,
                )
            return [b for b in range(len(names)) if not massless[b]]
        if not isinstance(bodies, Sequence):
            raise TypeError(f"bodies: expected 'all' or a sequence of body names, got {type(bodies).__name__}")
        unknown = [name for name in bodies if name not in names]
        if unknown or len(set(bodies)) != len(bodies):
            raise ValueError(f"bodies: expected distinct names among {list(names)}, got {list(bodies)}")
        return sorted(names.index(name) for name in bodies)

    @property
    def rule(self) -> str:
        return self._rule

    @property
    def regressor(self) -> InertialRegressor:
        return self._regressor

    @property
    def adapted_bodies(self) -> tuple[str, ...]:
        """Names of the adapted bodies, in the order of ``inertial_parameter_estimate``."""
        names = self._regressor.body_names()
        return tuple(names[b] for b in self._adapted)

    @property
    def max_step(self) -> float:
        return self._max_step

    def evaluate(self, context, x, qdot_r, qddot_r, s):
        """``(Y(x, qdot_r, qddot_r) pi_hat + diag(qddot_r) a_hat, [next pi_hat, next a_hat, [limited]])`` at
        the state ``x = [q; v]`` and the sliding variable ``s = v - qdot_r`` (none of them is modified).

        Args:
            context: the owning system's context (its estimates and time are read).
            x: the state ``[q; v]``, ``(2 n,)``.
            qdot_r: the reference velocity, ``(n,)``.
            qddot_r: the reference acceleration, ``(n,)``.
            s: the sliding variable, ``(n,)``.

        Returns:
            ``(tau, next_values)``, the model term in generalized forces ``(n,)`` and the next value of each of
            the three state groups.

        Raises:
            RuntimeError: if an estimate becomes non-finite or exceeds :data:`DIVERGENCE_FACTOR` times its
                model scale, or a pseudo-inertia is no longer numerically positive definite.
        """
        T, n = self._period, self._n
        pi_hat = context.get_discrete_state(self._parameters).get_value()
        a_hat = context.get_discrete_state(self._rotor).get_value()
        limited = context.get_discrete_state(self._limited).get_value()[0]
        if len(pi_hat) == len(self._pi):  # every body adapted
            pi = pi_hat
        else:
            pi = self._pi.copy()
            pi[self._columns] = pi_hat
        rows = self._adapted_rows
        if self._compiled:  # the same products (below) in one call
            J, K, tau, gradient = self._buffers
            self._regressor.wrench_maps_into(x, qdot_r, qddot_r, J, K)
            step_kernels.products(J, K, pi.reshape(-1, 10), self._rows, s, qddot_r, a_hat, tau, gradient)
            tau = tau.copy()
        else:
            J, K = self._regressor.wrench_maps_at(x, qdot_r, qddot_r)  # Y = sum_b J_b^T K_b, never formed
            wrenches = np.matmul(K, pi.reshape(-1, 10, 1))  # (B, 6, 1): F_b = K_b pi_b
            tau = J.reshape(-1, n).T @ wrenches.reshape(-1)  # Y pi = sum_b J_b^T F_b
            tau += qddot_r * a_hat
            # Y^T s per body: K_b^T (J_b s), for the adapted bodies only.
            gradient = np.matmul((J[rows] @ s)[:, None, :], K[rows])[:, 0, :]
        if not self._adapt or context.get_time() < self._start:
            return tau, [pi_hat, a_hat, [limited]]
        rotor_gradient = qddot_r * s
        if self._rule == "gradient":
            if self._metric is None:
                step = -T * self._gain * gradient.reshape(-1)
            else:
                step = -T * np.matmul(self._metric, gradient[:, :, None]).reshape(-1)
            a_next = a_hat
            if self._adapt_rotor and self._rotor_beta is not None:
                a_next = acpp_euler_step(a_hat, -self._rotor_gain * rotor_gradient, self._rotor_beta, T)
            elif self._adapt_rotor:
                a_next = a_hat - T * self._rotor_gain * rotor_gradient
                if self._rotor_bounds is not None:  # the Euclidean projection on the box (ACPP's eqs 16-17 per entry)
                    clipped = np.clip(a_next, *self._rotor_bounds)
                    limited += np.count_nonzero(clipped != a_next)
                    a_next = clipped
            pi_next, projected = self._project(pi_hat + step)
            limited += np.count_nonzero(projected)
            self._guard(context, pi_next, a_next)
            return tau, [pi_next, a_next, [limited]]
        pi_next = pi_hat
        if self._adapted:
            try:
                pi_next, bodies_limited = natural_parameter_step(
                    pi_hat.reshape(-1, 10), gradient, self._steps[0], self._max_step, self._compiled
                )
            except np.linalg.LinAlgError:  # exact arithmetic keeps P positive definite; rounding cannot past cond ~1e16
                self._raise_collapsed(context, pi_hat)
            pi_next, projected = self._project(pi_next.reshape(-1))
            limited += np.count_nonzero(projected | bodies_limited)
        a_next = a_hat
        if self._adapt_rotor:
            a_next, rotors_limited = natural_positive_step(
                a_hat, rotor_gradient, self._steps[1], self._max_step, self._compiled
            )
            if self._rotor_bounds is not None:
                clipped = np.clip(a_next, *self._rotor_bounds)
                rotors_limited = rotors_limited | (clipped != a_next)
                a_next = clipped
            limited += np.count_nonzero(rotors_limited)
        self._guard(context, pi_next, a_next)
        return tau, [pi_next, a_next, [limited]]

    def _project(self, pi_next):
        """``(pi_next inside the bounds of upper_parameters, projected per body)``."""
        if self._upper is None:
            return pi_next, np.zeros(len(pi_next) // 10, dtype=bool)
        if self._compiled:
            count = len(pi_next) // 10
            out, projected = np.empty((count, 10)), np.empty(count, dtype=bool)
            step_kernels.project_parameters(
                pi_next.reshape(count, 10),
                self._upper[0],
                float(self._upper[1]),
                1.0,
                BASIS_FLAT,
                BASIS_INVERSE_C,
                out,
                projected,
            )
            return out.reshape(-1), projected
        P, projected = project_pseudo_inertias(pseudo_inertias(pi_next), self._upper[0], self._upper[1], 1.0)
        return (parameters_from_pseudo_inertias(P).reshape(-1) if projected.any() else pi_next), projected

    def _raise_collapsed(self, context, pi_hat):
        """Raises the message of a pseudo-inertia that rounding no longer keeps positive definite."""
        smallest = np.linalg.eigvalsh(pseudo_inertias(pi_hat))
        body = int(np.argmin(smallest[:, 0] / smallest[:, -1]))
        raise RuntimeError(
            f"{self._owner_name()}: the pseudo-inertia of {self.adapted_bodies[body]} is no longer numerically positive "
            f"definite at t = {context.get_time():.6g} s (eigenvalues {smallest[body].tolist()}): its condition number "
            f"{smallest[body][-1] / abs(smallest[body][0]):.3g} is past double precision; lower parameter_gain or max_step, or "
            "bound the estimates (upper_parameters)"
        ) from None

    def _guard(self, context, pi_next, a_next) -> None:
        """Raises when an estimate is non-finite or beyond :data:`DIVERGENCE_FACTOR` times its model scale."""
        if (
            self._compiled
            and step_kernels.within(a_next, self._rotor_limit, 1)
            and step_kernels.within(pi_next, self._parameter_limit, 10)
        ):
            return
        sizes = np.abs(pi_next.reshape(-1, 10)).max(axis=1, initial=0.0)
        rotors_ok = np.all(np.abs(a_next) <= self._rotor_limit)  # False for NaN too
        bodies_ok = np.all(sizes <= self._parameter_limit)
        if rotors_ok and bodies_ok and math.isfinite(_sum(pi_next)):
            return
        t = context.get_time()
        if not rotors_ok:
            j = int(np.argmax(np.where(np.isfinite(a_next), np.abs(a_next) / self._rotor_limit, np.inf)))
            raise RuntimeError(
                f"{self._owner_name()}: the rotor-inertia estimate of {self.actuator_names[j]} ran away at t = {t:.6g} s: "
                f"{a_next[j]:.6g} kg m^2, beyond {DIVERGENCE_FACTOR:g} x its model scale {self._rotor_limit[j] / DIVERGENCE_FACTOR:.3g} "
                "(lower the adaptation gains, bound the estimates: rotor_bounds, or raise the feedback gains: acpp_drake.analysis)"
            )
        ratio = np.where(np.isfinite(sizes), sizes / self._parameter_limit, np.inf)
        b = int(np.argmax(ratio))
        k = int(
            np.argmax(
                np.where(np.isfinite(pi_next[10 * b : 10 * b + 10]), np.abs(pi_next[10 * b : 10 * b + 10]), np.inf)
            )
        )
        raise RuntimeError(
            f"{self._owner_name()}: the inertial-parameter estimate of {self.adapted_bodies[b]} ran away at t = {t:.6g} s: "
            f"{self.parameter_names[10 * b + k]} = {pi_next[10 * b + k]:.6g}, beyond {DIVERGENCE_FACTOR:g} x its prior's largest parameter "
            f"{self._parameter_limit[b] / DIVERGENCE_FACTOR:.3g} (SI units) "
            "(lower parameter_gain, bound the estimates: upper_parameters, or raise the feedback gains: acpp_drake.analysis)"
        )
