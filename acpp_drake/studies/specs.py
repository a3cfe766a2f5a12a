"""Picklable run specifications and a process-parallel executor for sweeps.

pydrake's ``MonteCarloSimulation`` is serial; here each run is a frozen dataclass that a worker process
turns into its own diagram (its ``execute`` method), so sweeps use every core and give the same numbers
as a serial run.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import InitVar, dataclass

import numpy as np
from pydrake.systems.framework import System

from acpp_drake import arms, validation
from acpp_drake.arms.effects import PlantEffects
from acpp_drake.controllers import (
    AdaptiveActuatorInertiaController,
    AdaptiveOperationalSpaceController,
    BelowBetaWarning,
    IDFLController,
    InertialParameterAdaptiveController,
    OperationalSpaceController,
    PDController,
    SampledInverseDynamicsController,
    TaskSpaceAdaptiveController,
)
from acpp_drake.diagrams import build_joint_space_loop, build_operational_space_loop, simulate
from acpp_drake.trajectories import CircleTaskTrajectory, SinusoidalJointTrajectory, SinusoidalTorque

__all__ = [
    "CONTROLLERS",
    "FULL_PARAMETER_CONTROLLERS",
    "TASK_CONTROLLERS",
    "TASK_SPACE_KINDS",
    "JointSpaceRun",
    "OperationalSpaceRun",
    "TaskSpaceRun",
]

CONTROLLERS = ("idfl", "pd", "acpp", "acpp_box", "acpp_natural", "adaptive", "drake_idc")
FULL_PARAMETER_CONTROLLERS = ("slotine_li_gradient", "slotine_li_natural")
_PROJECTIONS = {"acpp": "positive", "acpp_box": "box", "acpp_natural": "natural", "adaptive": "none"}
TASK_CONTROLLERS = ("aosc", "aosc_frozen", "osc")


@dataclass(frozen=True)
class JointSpaceRun:
    """One closed-loop run: controller kind and gains, true plant, set-point, horizon.

    ``controller`` is one of :data:`CONTROLLERS`: ``"acpp"`` is the adaptive law with the positive
    projection (``beta``), ``"acpp_box"`` with the box ``[beta, beta_max]``, ``"acpp_natural"`` with the
    natural (log-det) step, ``"adaptive"`` the plain law (9)-(10), ``"drake_idc"`` Drake's C++
    InverseDynamicsController sampled through a ZeroOrderHold; or one of :data:`FULL_PARAMETER_CONTROLLERS`,
    :class:`~acpp_drake.controllers.InertialParameterAdaptiveController` by the gradient or the natural rule
    on ``bodies`` (``"all"`` or names) with ``parameter_gain``, the rotor inertias (if
    ``adapt_rotor_inertia``) from ``initial_estimate`` with ``adaptation_gain``, its trust region ``max_step``
    (per sample) or ``max_rate`` (per second), and the robust options ``upper_parameters``,
    ``lower_fraction``, ``rotor_bounds``, ``metric`` and ``backend`` (the regressor's: ``"auto"``, ``"drake"``,
    ``"numba"``) of that class.

    The desired motion is the set-point ``q_d``, or, with ``amplitudes`` (``n`` rows of ``K``), the
    :class:`~acpp_drake.trajectories.SinusoidalJointTrajectory` about ``q_d`` with ``frequencies`` (``K``) and
    ``phases``. The run starts from ``[q0; v0]`` (``v0`` empty: at rest). ``payload`` is welded into the
    true plant, ``effects`` (:class:`~acpp_drake.arms.effects.PlantEffects`) its imperfections. ``compiled`` runs the law as Drake C++ systems (:mod:`acpp_drake.controllers.compiled`; IDFL, PD and
    the adaptive laws), equal to the Python law to round-off. ``monitor`` logs the
    :class:`~acpp_drake.analysis.monitors.InertiaConditioningMonitor` (conditioning of ``M``, in Python at every
    logged sample: ~60 us, close to half of a compiled 1 kHz run); a study that needs only the smallest
    eigenvalue of ``M + diag(a_hat)`` leaves it out and computes that from the logs
    (:func:`~acpp_drake.analysis.monitors.estimated_min_eigenvalues`, the same numbers).

    Args:
        name: the run's name (the controller's, and the key of :func:`execute_all`'s result).
        controller: the law: one of :data:`CONTROLLERS` or :data:`FULL_PARAMETER_CONTROLLERS`.
        q0: the start posture [rad].
        q_d: the set-point [rad] (the trajectory's centre with ``amplitudes``).
        duration: the simulated time [s].
        period: the law's sampling period [s].
        kp: ``K_p`` [N m / rad].
        kv: ``K_v`` [N m s / rad].
        alpha: the sliding-variable gain [1/s] (the adaptive laws).
        adaptation_gain: the rotor-inertia gain ``L`` (the full-parameter laws' ``rotor_gain``).
        beta: the projections' lower bound [kg m^2].
        beta_max: the box's upper bound [kg m^2] (``"acpp_box"``).
        initial_estimate: the rotor-inertia estimates at the start [kg m^2], one per joint.
        model: the arm, for the control and the true plant.
        actuator_set: the true plant's actuator set (:func:`acpp_drake.arms.plants.add_true_plant`).
        true_reflected_inertia_scale: the factor on the true plant's reflected inertia, a number or one per joint.
        accuracy: the integrator's target accuracy.
        replay_html: the path of a Meshcat replay to write, or None.
        v0: the start velocity [rad/s] (empty: at rest).
        amplitudes: the amplitudes [rad] of the sinusoidal trajectory about ``q_d`` (``n`` rows of ``K``), or
            empty (the set-point ``q_d``).
        frequencies: the trajectory's angular frequencies [rad/s] (``K``).
        phases: the trajectory's phases [rad] (``n`` rows of ``K``).
        payload: a :class:`~acpp_drake.arms.plants.Payload` welded into the true plant, or None.
        bodies: the full-parameter laws' adapted bodies: ``"all"`` or names.
        parameter_gain: the full-parameter laws' parameter gain.
        adapt_rotor_inertia: whether the full-parameter laws adapt the rotor inertias (from ``initial_estimate``
            with ``adaptation_gain``).
        max_step: the full-parameter laws' trust region per sample [nepers].
        max_rate: the same per second [nepers/s] (instead of ``max_step``), or None.
        upper_parameters: the full-parameter laws' largest plausible parameters (10 per adapted body), or None.
        lower_fraction: the floor of their bounded set as a fraction of ``P_up``, in (0, 1].
        metric: their gradient rule's metric: ``"euclidean"`` or ``"upper"``.
        rotor_bounds: ``(low, high)`` [kg m^2] of their rotor estimates, or None.
        compiled: run the law as Drake C++ systems (:mod:`acpp_drake.controllers.compiled`; IDFL, PD and the
            adaptive laws), equal to the Python law to round-off.
        effects: the true plant's imperfections (:class:`~acpp_drake.arms.effects.PlantEffects`), or None.
        true_mass_scale: the factor on the true plant's link masses.
        true_inertia_scale: the factor on the true plant's rotational inertias.
        monitor: log the :class:`~acpp_drake.analysis.monitors.InertiaConditioningMonitor` (a bool; default True).
        backend: the full-parameter laws' regressor backend: ``"auto"``, ``"drake"`` or ``"numba"``.
        reflected_inertia_scale: the former name of ``true_reflected_inertia_scale`` (deprecated: a FutureWarning).

    The fields are checked where the run is built (:meth:`make_controller`, :meth:`execute`), not here.
    """

    name: str
    controller: str
    q0: tuple[float, ...]
    q_d: tuple[float, ...]
    duration: float
    period: float
    kp: float
    kv: float
    alpha: float = 1.5
    adaptation_gain: float = 0.15
    beta: float = 0.015
    beta_max: float = 5.0
    initial_estimate: tuple[float, ...] = ()
    model: str = "lbr4p"
    actuator_set: str | None = None
    true_reflected_inertia_scale: float | tuple[float, ...] = 1.0
    accuracy: float = 1e-8
    replay_html: str | None = None
    v0: tuple[float, ...] = ()
    amplitudes: tuple[tuple[float, ...], ...] = ()
    frequencies: tuple[float, ...] = ()
    phases: tuple[tuple[float, ...], ...] = ()
    payload: arms.Payload | None = None
    bodies: str | tuple[str, ...] = "all"
    parameter_gain: float = 1.0
    adapt_rotor_inertia: bool = True
    max_step: float = 0.2
    max_rate: float | None = None
    upper_parameters: tuple[float, ...] | None = None
    lower_fraction: float = 1e-4
    metric: str = "euclidean"
    rotor_bounds: tuple[float, float] | None = None
    compiled: bool = False
    effects: PlantEffects | None = None
    true_mass_scale: float = 1.0
    true_inertia_scale: float = 1.0
    monitor: bool = True
    backend: str = "auto"
    reflected_inertia_scale: InitVar[float | tuple[float, ...] | None] = None

    def __post_init__(self, reflected_inertia_scale):
        _renamed(self, {"reflected_inertia_scale": reflected_inertia_scale})

    def make_controller(self) -> System:
        """The controller of this run on a fresh link-only control plant (raises on bad gains)."""
        plant = arms.make_control_plant(self.model)
        gains = dict(kp=self.kp, kv=self.kv, period=self.period)
        if self.controller == "idfl":
            return IDFLController(plant, **gains)
        if self.controller == "pd":
            return PDController(plant, **gains)
        if self.controller == "drake_idc":
            return SampledInverseDynamicsController(plant, **gains)
        if self.controller in _PROJECTIONS:
            projection = _PROJECTIONS[self.controller]
            return AdaptiveActuatorInertiaController(
                plant,
                alpha=self.alpha,
                adaptation_gain=self.adaptation_gain,
                initial_estimate=np.array(self.initial_estimate),
                projection=projection,
                beta=self.beta if projection in ("positive", "box") else None,
                beta_max=self.beta_max if projection == "box" else None,
                **gains,
            )
        if self.controller in FULL_PARAMETER_CONTROLLERS:
            return InertialParameterAdaptiveController(
                plant,
                alpha=self.alpha,
                bodies=self.bodies,
                rule=self.controller.removeprefix("slotine_li_"),
                parameter_gain=self.parameter_gain,
                adapt_rotor_inertia=self.adapt_rotor_inertia,
                rotor_gain=self.adaptation_gain,
                initial_rotor_inertia=np.array(self.initial_estimate),
                max_step=self.max_step,
                max_rate=self.max_rate,
                upper_parameters=self.upper_parameters,
                lower_fraction=self.lower_fraction,
                rotor_bounds=self.rotor_bounds,
                metric=self.metric,
                backend=self.backend,
                **gains,
            )
        raise ValueError(
            f"controller: expected one of {CONTROLLERS + FULL_PARAMETER_CONTROLLERS}, got {self.controller!r}"
        )

    def make_desired(self):
        """The desired motion: the set-point ``q_d`` or the sinusoidal trajectory about it."""
        if not self.amplitudes:
            return np.array(self.q_d)
        return SinusoidalJointTrajectory(
            np.array(self.q_d), np.array(self.amplitudes), np.array(self.frequencies), np.array(self.phases)
        )

    def execute(self) -> dict[str, np.ndarray]:
        """Builds and simulates the run; returns its logs (see :func:`acpp_drake.diagrams.simulate`)."""
        if not isinstance(self.monitor, bool):
            raise TypeError(f"monitor: expected a bool, got {type(self.monitor).__name__}")
        with warnings.catch_warnings():  # a run chose the paper's projection on purpose; its logs measure the crossings
            warnings.simplefilter("ignore", BelowBetaWarning)
            return self._execute()

    def _execute(self) -> dict[str, np.ndarray]:
        controller = self.make_controller()
        controller.set_name(self.name)
        loop = build_joint_space_loop(
            controller,
            self.make_desired(),
            model=self.model,
            actuator_set=self.actuator_set,
            true_reflected_inertia_scale=self.true_reflected_inertia_scale,
            payload=self.payload,
            compiled=self.compiled,
            effects=self.effects,
            true_mass_scale=self.true_mass_scale,
            true_inertia_scale=self.true_inertia_scale,
            monitor_plant=None if self.monitor else False,
        )
        v0 = np.array(self.v0) if self.v0 else None
        return simulate(
            loop, np.array(self.q0), self.duration, v0=v0, accuracy=self.accuracy, replay_html=self.replay_html
        )

    def describe(self, logs) -> str:
        """The run's line of :func:`execute_all`'s progress report: the final error, and a saturation note.

        Args:
            logs: :meth:`execute`'s logs.

        Returns:
            the line.
        """
        n = len(self.q_d)
        return (
            f"final |q - q_d| = {np.linalg.norm(logs['q'][-1] - logs['desired_state'][-1, :n]):.3g} rad"
            + _saturation(logs)
        )


@dataclass(frozen=True)
class OperationalSpaceRun:
    """One task-space run on the planar arm: the circle of the AOSC paper and its null-space torque (the
    paper's values are the defaults of ``experiments/aosc_planar3.py``).

    ``controller``: ``"aosc"`` (adaptive law), ``"aosc_frozen"`` (the same with adaptation off), or
    ``"osc"`` (Khatib's law with the model scaled by ``model_mass_scale``, ``model_inertia_scale``; 1, 1 is exact).
    Another arm: ``model``, its ``frame`` and ``task_rows`` (``n = m + 1``), a circle in space with ``axes``.

    Args:
        name: the run's name.
        controller: ``"aosc"`` (the adaptive law), ``"aosc_frozen"`` (the same with adaptation off) or ``"osc"``
            (Khatib's law).
        q0: the start posture [rad].
        duration: the simulated time [s].
        period: the law's sampling period [s].
        kz: ``K_z`` [1/s] of both laws.
        knu: ``K_nu`` [1/s] of both laws.
        gamma: the adaptive law's ``gamma`` of (41)
            (:class:`~acpp_drake.controllers.AdaptiveOperationalSpaceController`).
        gamma_d: the adaptive law's diagonal of ``Gamma_d``.
        gamma_n: the adaptive law's diagonal of ``Gamma_n``.
        epsilon: the adaptive law's ``eps`` of (37).
        initial_beta: the adaptive law's ``beta_hat(0)``.
        initial_phi_d: the adaptive law's ``phi_d_hat(0)`` (a number or one per parameter).
        initial_phi_n: the adaptive law's ``phi_n_hat(0)``.
        phi_d_min: the adaptive law's lower bound of ``phi_d_hat`` (a number or one per parameter).
        center: the circle's centre [m].
        radius: its radius [m].
        angular_frequency: its angular frequency [rad/s].
        nullspace_amplitudes: the null-space torque's amplitudes [N m]
            (:class:`~acpp_drake.trajectories.SinusoidalTorque`).
        nullspace_frequency: its angular frequency [rad/s].
        nullspace_phases: its phases [rad].
        model_mass_scale: the ``"osc"`` model's factor on the link masses (1 with ``model_inertia_scale`` 1: the
            exact model).
        model_inertia_scale: its factor on the rotational inertias.
        model: the arm.
        frame: the task frame.
        task_rows: the world coordinates of the task.
        axes: ``(u, v)``, two orthonormal vectors of the circle's plane in space, or None (in the plane: the
            coordinate axes).
        denominator_tolerance: the adaptive law's (see its class).
        log_period: the loggers' period [s].
        accuracy: the integrator's target accuracy.
        replay_html: the path of a Meshcat replay to write, or None.
    """

    name: str
    controller: str
    q0: tuple[float, ...]
    duration: float
    period: float
    kz: float
    knu: float
    gamma: float
    gamma_d: float
    gamma_n: float
    epsilon: float
    initial_beta: float
    initial_phi_d: float | tuple[float, ...]
    initial_phi_n: float
    phi_d_min: float | tuple[float, ...]
    center: tuple[float, ...]
    radius: float
    angular_frequency: float
    nullspace_amplitudes: tuple[float, ...]
    nullspace_frequency: float
    nullspace_phases: tuple[float, ...]
    model_mass_scale: float = 1.0
    model_inertia_scale: float = 1.0
    model: str = "planar3"
    frame: str = "planar3_tip"
    task_rows: tuple[int, ...] = (0, 1)
    axes: tuple[tuple[float, ...], ...] | None = None
    denominator_tolerance: float = 1e-3
    log_period: float = 0.001
    accuracy: float = 1e-8
    replay_html: str | None = None

    def make_controller(self) -> System:
        """The controller of this run (raises on bad gains)."""
        task = dict(frame=self.frame, task_rows=self.task_rows, kz=self.kz, knu=self.knu, period=self.period)
        if self.controller == "osc":
            plant = arms.make_control_plant(
                self.model, mass_scale=self.model_mass_scale, inertia_scale=self.model_inertia_scale
            )
            return OperationalSpaceController(plant, **task)
        if self.controller in ("aosc", "aosc_frozen"):
            return AdaptiveOperationalSpaceController(
                arms.make_control_plant(self.model),
                gamma=self.gamma,
                gamma_d=self.gamma_d,
                gamma_n=self.gamma_n,
                epsilon=self.epsilon,
                initial_beta=self.initial_beta,
                initial_phi_d=self.initial_phi_d,
                initial_phi_n=self.initial_phi_n,
                phi_d_min=self.phi_d_min,
                denominator_tolerance=self.denominator_tolerance,
                adapt=self.controller == "aosc",
                **task,
            )
        raise ValueError(f"controller: expected one of {TASK_CONTROLLERS}, got {self.controller!r}")

    def make_sources(self):
        """``(task trajectory, null-space torque)`` systems of this run (raises on bad parameters)."""
        return (
            CircleTaskTrajectory(self.center, self.radius, self.angular_frequency, axes=self.axes),
            SinusoidalTorque(self.nullspace_amplitudes, self.nullspace_frequency, self.nullspace_phases),
        )

    def execute(self) -> dict[str, np.ndarray]:
        controller = self.make_controller()
        controller.set_name(self.name)
        trajectory, torque = self.make_sources()
        loop = build_operational_space_loop(
            controller, trajectory, torque, model=self.model, log_period=self.log_period
        )
        return simulate(loop, np.array(self.q0), self.duration, accuracy=self.accuracy, replay_html=self.replay_html)

    def describe(self, logs) -> str:
        """The run's line of :func:`execute_all`'s progress report: the final task error.

        Args:
            logs: :meth:`execute`'s logs.

        Returns:
            the line.
        """
        m = len(self.task_rows)
        return f"final |z| = {np.linalg.norm(logs['task_error'][-1, :m]):.3g} m"


_RATED_LIMITS = PlantEffects(effort_limits=True)
"""A task-space run's default effects: the actuators saturate at the model file's efforts."""


def _renamed(spec, old_values: dict, prefix: str = "true_") -> None:
    """Moves the values given under a field's former name (an ``InitVar``) to the field ``prefix + name``, with a
    FutureWarning; a value given under both names raises."""
    for old, value in old_values.items():
        if value is not None:
            new = prefix + old
            default = next(f.default for f in dataclasses.fields(spec) if f.name == new)
            given = validation.renamed_argument(getattr(spec, new), default, value, old, new, stacklevel=5)
            object.__setattr__(spec, new, given)


def _saturation(logs) -> str:
    """The summary line's note of a run that saturated its actuators (empty otherwise)."""
    if "saturated_samples" in logs and logs["saturated_samples"].any():
        return f", SATURATED: {int(logs['saturated_samples'].sum())} actuator-samples at the effort limit"
    return ""


TASK_SPACE_KINDS = ("slotine_li", "tee_yan", "khatib")


@dataclass(frozen=True)
class TaskSpaceRun:
    """One task-space run on a circle (``experiments/task_space_planar3.py``).

    ``kind``: ``"slotine_li"`` (:class:`~acpp_drake.controllers.TaskSpaceAdaptiveController`), ``"tee_yan"``
    (:class:`~acpp_drake.controllers.AdaptiveOperationalSpaceController`) or ``"khatib"``
    (:class:`~acpp_drake.controllers.OperationalSpaceController`), each given ``options`` (keyword
    arguments as ``(name, value)`` pairs, sequences as tuples) on the control plant of ``model`` scaled by
    ``model_mass_scale`` and ``model_inertia_scale`` (1, 1: the true links), with the true reflected rotor
    inertias times ``model_reflected_inertia_scale`` in its mass matrix (0: links only; the Slotine-Li law keeps
    the rotor inertias in its own estimate instead, ``initial_rotor_inertia``). The circle: ``center`` (2 or 3
    entries), ``radius``, ``angular_frequency`` and, in space, ``axes``. ``effects`` are the true plant's
    imperfections (:class:`~acpp_drake.arms.effects.PlantEffects`; the default saturates its actuators at the
    model file's efforts), as in :class:`JointSpaceRun`.

    Args:
        name: the run's name.
        kind: the law: ``"slotine_li"``, ``"tee_yan"`` or ``"khatib"`` (:data:`TASK_SPACE_KINDS`).
        model: the arm.
        frame: the task frame.
        task_rows: the world coordinates of the task.
        q0: the start posture [rad].
        duration: the simulated time [s].
        period: the law's sampling period [s].
        center: the circle's centre [m] (2 or 3 entries).
        radius: the circle's radius [m].
        angular_frequency: the circle's angular frequency [rad/s].
        axes: ``(u, v)``, two orthonormal vectors of the circle's plane in space, or None (in the plane).
        model_mass_scale: the control plant's factor on the link masses (1, with ``model_inertia_scale`` 1: the
            true links).
        model_inertia_scale: its factor on the rotational inertias.
        model_reflected_inertia_scale: its factor on the true reflected rotor inertias in its mass matrix (0, the
            default: links only; must be 0 for ``"slotine_li"``, which keeps them in ``initial_rotor_inertia``).
        options: the law's keyword arguments as ``(name, value)`` pairs, sequences as tuples.
        effects: the true plant's imperfections (:class:`~acpp_drake.arms.effects.PlantEffects`; default: the
            actuators saturate at the model file's efforts), or None (a perfect plant).
        log_period: the loggers' period [s].
        accuracy: the integrator's target accuracy.
        replay_html: the path of a Meshcat replay to write, or None.
        mass_scale: the former name of ``model_mass_scale`` (deprecated: a FutureWarning).
        inertia_scale: the former name of ``model_inertia_scale`` (deprecated).
        reflected_inertia_scale: the former name of ``model_reflected_inertia_scale`` (deprecated).
        effort_limits: the former bool of ``effects`` (deprecated: True is the default ``effects``, False None).
    """

    name: str
    kind: str
    model: str
    frame: str
    task_rows: tuple[int, ...]
    q0: tuple[float, ...]
    duration: float
    period: float
    center: tuple[float, ...]
    radius: float
    angular_frequency: float
    axes: tuple[tuple[float, ...], ...] | None = None
    model_mass_scale: float = 1.0
    model_inertia_scale: float = 1.0
    model_reflected_inertia_scale: float = 0.0
    options: tuple[tuple[str, object], ...] = ()
    effects: PlantEffects | None = _RATED_LIMITS
    log_period: float = 0.001
    accuracy: float = 1e-8
    replay_html: str | None = None
    mass_scale: InitVar[float | None] = None
    inertia_scale: InitVar[float | None] = None
    reflected_inertia_scale: InitVar[float | None] = None
    effort_limits: InitVar[bool | None] = None

    def __post_init__(self, mass_scale, inertia_scale, reflected_inertia_scale, effort_limits):
        _renamed(
            self,
            {
                "mass_scale": mass_scale,
                "inertia_scale": inertia_scale,
                "reflected_inertia_scale": reflected_inertia_scale,
            },
            prefix="model_",
        )
        if effort_limits is not None:
            warnings.warn(
                "TaskSpaceRun: effort_limits is deprecated; give effects (PlantEffects(effort_limits=True) is the default, None a perfect plant)",
                FutureWarning,
                stacklevel=3,
            )
            object.__setattr__(self, "effects", PlantEffects(effort_limits=True) if effort_limits else None)

    def make_controller(self) -> System:
        """The controller of this run (raises on bad gains)."""
        if self.kind == "slotine_li" and self.model_reflected_inertia_scale:
            raise ValueError(
                "model_reflected_inertia_scale: the Slotine-Li law keeps the rotor inertias in initial_rotor_inertia, not in its model"
            )
        reflected = (
            arms.true_reflected_inertia(self.model, scale=self.model_reflected_inertia_scale)
            if self.model_reflected_inertia_scale
            else None
        )
        plant = arms.make_control_plant(
            self.model,
            reflected_inertia=reflected,
            mass_scale=self.model_mass_scale,
            inertia_scale=self.model_inertia_scale,
        )
        options = dict(self.options)
        task = dict(frame=self.frame, task_rows=self.task_rows, period=self.period)
        if self.kind == "slotine_li":
            return TaskSpaceAdaptiveController(plant, **task, **options)
        if self.kind == "tee_yan":
            return AdaptiveOperationalSpaceController(plant, **task, **options)
        if self.kind == "khatib":
            return OperationalSpaceController(plant, **task, **options)
        raise ValueError(f"kind: expected one of {TASK_SPACE_KINDS}, got {self.kind!r}")

    def make_trajectory(self) -> CircleTaskTrajectory:
        return CircleTaskTrajectory(self.center, self.radius, self.angular_frequency, axes=self.axes)

    def execute(self) -> dict[str, np.ndarray]:
        controller = self.make_controller()
        controller.set_name(self.name)
        loop = build_operational_space_loop(
            controller, self.make_trajectory(), model=self.model, log_period=self.log_period, effects=self.effects
        )
        return simulate(loop, np.array(self.q0), self.duration, accuracy=self.accuracy, replay_html=self.replay_html)

    def describe(self, logs) -> str:
        """The run's line of :func:`execute_all`'s progress report: the final task error, and a saturation note.

        Args:
            logs: :meth:`execute`'s logs.

        Returns:
            the line.
        """
        m = len(self.task_rows)
        return f"final |x - x_d| = {np.linalg.norm(logs['task_error'][-1, :m]):.3g} m" + _saturation(logs)
