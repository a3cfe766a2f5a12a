"""Stability of the sampled closed loop: the exact one-period map's Jacobian, by AutoDiff through one period.

The loop is the true plant (continuous) and a compiled law (:mod:`acpp_drake.controllers.compiled`) at a set-point.
Its state just before the update at ``t_k`` is ``z_k = [q; v; tau_held; a_hat]``; one period maps ``z_k``
to ``z_k+1``: the update computes the torque from ``z_k`` and holds it while the plant is integrated over
``[t_k, t_k+1)``. Drake's ``Linearize`` cannot do this for a mixed discrete/continuous diagram (it aborts);
here the whole loop is converted to ``AutoDiffXd`` and simulated over one period from ``z*`` seeded with
the identity, so the gradient of ``z_1`` is the Jacobian ``Phi = dz_1/dz_0`` (as exact as the integration,
whose accuracy is set here).

At a set-point ``z* = [q_d; 0; g(q_d); a_hat]`` is a fixed point for every ``a_hat``: the adaptation rate
``diag(qddot_r) s`` is a product of two quantities that vanish there, so ``Phi`` is block triangular with
an identity block for the estimates (eigenvalue 1: neutral, the estimates may sit anywhere). Stability is
therefore judged on the arm's block ``[q; v; tau_held]``: the loop is locally asymptotically stable when
its spectral radius is below 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.systems.analysis import Simulator_
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from acpp_drake import arms, validation
from acpp_drake.controllers.compiled import CompiledController, compile_controller

__all__ = ["OnePeriodMap", "SampledLoop", "largest_stable_period", "one_period_map", "spectral_radius_curve"]


@dataclass(frozen=True)
class OnePeriodMap:
    """``Phi = dz_1/dz_0`` at the fixed point ``z*`` (layout ``[q; v; tau_held; a_hat]``; ``a_hat`` only for an
    adaptive law), its arm block (``[q; v; tau_held]``), the arm block's eigenvalues and spectral radius, and
    ``residual = |z_1 - z*|`` (0 at an exact fixed point, up to the integration error).

    Args:
        period: the law's sampling period ``T`` [s].
        jacobian: ``Phi``, ``(N, N)`` with ``N`` the size of ``z``.
        arm_block: the block of ``Phi`` on ``[q; v; tau_held]``.
        eigenvalues: the arm block's eigenvalues (complex).
        spectral_radius: the largest modulus of those eigenvalues (stable below 1).
        residual: the largest entry of ``|z_1 - z*|`` (0 at an exact fixed point, up to the integration error).
    """

    period: float
    jacobian: np.ndarray
    arm_block: np.ndarray
    eigenvalues: np.ndarray
    spectral_radius: float
    residual: float


def _loop(controller, model, q_d, true_plant):
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", arms.make_true_plant(model, **(true_plant or {})))
    compiled = (
        controller
        if isinstance(controller, CompiledController)
        else compile_controller(controller, has_desired_acceleration=False)
    )
    law = builder.AddNamedSystem("controller", compiled)
    target = builder.AddNamedSystem("target", ConstantVectorSource(np.concatenate([q_d, np.zeros(len(q_d))])))
    builder.Connect(plant.get_state_output_port(), law.GetInputPort("estimated_state"))
    builder.Connect(target.get_output_port(), law.GetInputPort("desired_state"))
    builder.Connect(law.GetOutputPort("actuation"), plant.get_actuation_input_port())
    return builder.Build(), compiled


def _advance_one_period(
    diagram, z, n: int, adaptive: bool, period: float, accuracy: float, steps_per_period: int, scalar
):
    """Sets ``z = [q; v; tau_held; a_hat]`` into a (double or AutoDiff) loop, advances one period, returns z_1."""
    root = diagram.CreateDefaultContext()
    plant = diagram.GetSubsystemByName("plant")
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(root), z[: 2 * n])
    register = diagram.GetSubsystemByName("controller").GetSubsystemByName(
        "register" if adaptive else "zero_order_hold"
    )
    register_context = register.GetMyMutableContextFromRoot(root)
    register_context.SetDiscreteState(z[2 * n :])  # [tau_held] or the adaptive register [tau; a_hat]
    simulator = Simulator_[scalar](diagram, root)
    integrator = simulator.get_mutable_integrator()
    integrator.set_target_accuracy(accuracy)
    # At the fixed point the values do not move, so error control alone would take one step per period and
    # leave the derivatives to that one step: bound the step.
    integrator.set_maximum_step_size(period / steps_per_period)
    integrator.request_initial_step_size_target(period / steps_per_period)
    simulator.AdvanceTo(period)
    discrete = register.GetMyContextFromRoot(root).get_discrete_state_vector().CopyToVector()
    return np.concatenate([plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(root)), discrete])


class SampledLoop:
    """The true plant of ``model`` and a compiled law (``controller``: a Python law it compiles, or a
    compiled one) at the set-point ``q_d``, with the fixed point ``z_star`` (module docstring).

    Args:
        controller: a compilable joint-space law of the library, or a
            :class:`~acpp_drake.controllers.compiled.CompiledController` (compiled without ``desired_acceleration``).
        q_d: the set-point [rad], ``(n,)``.
        model: the arm whose true plant closes the loop (a shipped model's name, a path or an
            :class:`~acpp_drake.arms.specs.ArmSpec`), with every effect its file gives (joint damping included).
        true_plant: options of :func:`~acpp_drake.arms.plants.make_true_plant` for that plant (``reflected_inertia_scale``,
            ``mass_scale``, ``inertia_scale``, ``payload``), or None: the model's own.
    """

    def __init__(self, controller, q_d, *, model: arms.ModelSource = "lbr4p", true_plant: dict | None = None):
        if true_plant is not None and not isinstance(true_plant, dict):
            raise TypeError(
                f"true_plant: expected a mapping of make_true_plant's options or None, got {type(true_plant).__name__}"
            )
        self.diagram, self.compiled = _loop(controller, model, validation.vector(q_d, np.size(q_d), "q_d"), true_plant)
        plant = self.diagram.GetSubsystemByName("plant")
        self.n = n = plant.num_velocities()
        self.period = self.compiled.period
        self.adaptive = self.compiled.HasOutputPort("actuator_inertia_estimate")
        context = plant.CreateDefaultContext()
        plant.SetPositions(context, validation.vector(q_d, n, "q_d"))
        self.held = plant.get_actuation_input_port().size()
        gravity = np.linalg.solve(plant.MakeActuationMatrix(), -plant.CalcGravityGeneralizedForces(context))
        self.a0 = self.compiled.initial_estimate if self.adaptive else np.zeros(0)
        self.z_star = np.concatenate([q_d, np.zeros(n), gravity, self.a0])
        self._autodiff = None

    def step(self, z, *, accuracy: float = 1e-10, steps_per_period: int = 200) -> np.ndarray:
        """``z_1`` from ``z_0 = z`` (doubles): one period of the loop.

        Args:
            z: the state just before an update, ``[q; v; tau_held; a_hat]`` (``a_hat`` only for an adaptive law).
            accuracy: the integrator's target accuracy.
            steps_per_period: the period over the largest integration step.

        Returns:
            ``z_1``, the state one period later, in the same layout.
        """
        return _advance_one_period(
            self.diagram,
            np.asarray(z, dtype=float),
            self.n,
            self.adaptive,
            self.period,
            accuracy,
            steps_per_period,
            float,
        )

    def one_period_map(self, *, accuracy: float = 1e-10, steps_per_period: int = 200) -> OnePeriodMap:
        """``Phi = dz_1/dz_0`` at ``z_star`` by AutoDiff through one period (at least ``steps_per_period``
        integration steps).

        Args:
            accuracy: the integrator's target accuracy (> 0).
            steps_per_period: the period over the largest integration step (an integer >= 1).

        Returns:
            the map, its arm block, eigenvalues and residual.

        Raises:
            TypeError: if ``accuracy`` is not a real number.
            ValueError: if ``accuracy`` is not > 0 or ``steps_per_period`` is not an integer >= 1.
        """
        accuracy = validation.positive_scalar(accuracy, "accuracy")
        if isinstance(steps_per_period, bool) or not isinstance(steps_per_period, int) or steps_per_period < 1:
            raise ValueError(f"steps_per_period: expected an integer >= 1, got {steps_per_period!r}")
        if self._autodiff is None:
            self._autodiff = self.diagram.ToAutoDiffXd()
        seeds = InitializeAutoDiff(self.z_star).reshape(-1)
        z1 = _advance_one_period(
            self._autodiff, seeds, self.n, self.adaptive, self.period, accuracy, steps_per_period, AutoDiffXd
        )
        N = self.z_star.size
        jacobian = ExtractGradient(z1).reshape(N, N)
        arm = slice(0, 2 * self.n + self.held)
        block = jacobian[arm, arm]
        eigenvalues = np.linalg.eigvals(block)
        return OnePeriodMap(
            period=self.period,
            jacobian=jacobian,
            arm_block=block,
            eigenvalues=eigenvalues,
            spectral_radius=float(np.abs(eigenvalues).max()),
            residual=float(np.abs(ExtractValue(z1).reshape(-1) - self.z_star).max()),
        )


def one_period_map(
    controller, q_d, *, model: arms.ModelSource = "lbr4p", true_plant: dict | None = None, **options
) -> OnePeriodMap:
    """:meth:`SampledLoop.one_period_map` of ``controller`` at ``q_d`` on the true plant of ``model``.

    Args:
        controller: a compilable joint-space law of the library, or a
            :class:`~acpp_drake.controllers.compiled.CompiledController` (as :class:`SampledLoop`).
        q_d: the set-point [rad], ``(n,)``.
        model: the arm whose true plant closes the loop (any model source).
        true_plant: options of :func:`~acpp_drake.arms.plants.make_true_plant` for that plant, or None: the
            model's own.
        **options: ``accuracy`` and ``steps_per_period`` of :meth:`SampledLoop.one_period_map`.

    Returns:
        the one-period map at the fixed point.
    """
    return SampledLoop(controller, q_d, model=model, true_plant=true_plant).one_period_map(**options)


def spectral_radius_curve(make_controller, periods, q_d, *, model: arms.ModelSource = "lbr4p") -> list[float]:
    """The arm block's spectral radius for each period; ``make_controller(T)`` builds the law at ``T``.

    Args:
        make_controller: a function of the period ``T`` [s] that returns the law (as :class:`SampledLoop`).
        periods: the periods [s] to evaluate.
        q_d: the set-point [rad], ``(n,)``.
        model: the arm whose true plant closes the loop.

    Returns:
        the spectral radius at each period, in the order of ``periods``.
    """
    return [one_period_map(make_controller(float(T)), q_d, model=model).spectral_radius for T in periods]


def largest_stable_period(
    make_controller,
    q_d,
    lower: float,
    upper: float,
    *,
    model: arms.ModelSource = "lbr4p",
    tolerance: float = 1e-3,
    expand: bool = False,
) -> float:
    """Bisection on ``[lower, upper]`` for the period where the spectral radius crosses 1 (stable at
    ``lower``, unstable at ``upper``, checked); relative ``tolerance``. With ``expand`` a bracket that does
    not hold the crossing is widened first (``lower`` halved, ``upper`` doubled, up to 20 times each), as an
    arm other than the one the bracket was chosen for needs.

    Args:
        make_controller: a function of the period ``T`` [s] that returns the law (as :class:`SampledLoop`).
        q_d: the set-point [rad], ``(n,)``.
        lower: a period [s] at which the loop is stable.
        upper: a period [s] at which the loop is unstable.
        model: the arm whose true plant closes the loop.
        tolerance: the bracket's final width relative to its upper end.
        expand: widen a bracket that does not hold the crossing first (``lower`` halved, ``upper`` doubled, up
            to 20 times each); default False.

    Returns:
        the largest period [s] found stable (the final bracket's lower end).

    Raises:
        ValueError: if the loop is not stable at ``lower`` or still stable at ``upper`` (after the widening,
            with ``expand``).
    """

    def radius(T):
        return one_period_map(make_controller(T), q_d, model=model).spectral_radius

    for _ in range(20 if expand else 0):
        if radius(lower) < 1.0:
            break
        lower, upper = lower / 2, lower
    if not radius(lower) < 1.0:
        raise ValueError(f"lower: the loop is not stable at T = {lower:g} s")
    for _ in range(20 if expand else 0):
        if radius(upper) >= 1.0:
            break
        lower, upper = upper, 2 * upper
    if not radius(upper) >= 1.0:
        raise ValueError(f"upper: the loop is still stable at T = {upper:g} s")
    while upper - lower > tolerance * upper:
        middle = 0.5 * (lower + upper)
        if radius(middle) < 1.0:
            lower = middle
        else:
            upper = middle
    return lower
