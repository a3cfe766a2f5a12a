"""Picklable run specifications and a process-parallel executor for sweeps.

pydrake's ``MonteCarloSimulation`` is serial; here each run is a frozen dataclass that a worker process
turns into its own diagram (its ``execute`` method), so sweeps use every core and give the same numbers
as a serial run.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import dataclasses
import functools
import hashlib
import json
import multiprocessing
import os
import sys
import tempfile
import time
import types
import warnings
from dataclasses import dataclass
from pathlib import Path
from concurrent.futures.process import BrokenProcessPool
from typing import Callable

import numpy as np
from pydrake.systems.framework import System

from acpp_drake import __version__, models
from acpp_drake.controllers import (
    AdaptiveActuatorInertiaController,
    BelowBetaWarning,
    AdaptiveOperationalSpaceController,
    IDFLController,
    InertialParameterAdaptiveController,
    OperationalSpaceController,
    PDController,
    SampledInverseDynamicsController,
    TaskSpaceAdaptiveController,
)
from acpp_drake.diagrams import build_joint_space_loop, build_operational_space_loop, simulate
from acpp_drake.plant_effects import PlantEffects
from acpp_drake.trajectories import CircleTaskTrajectory, SinusoidalJointTrajectory, SinusoidalTorque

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
    true plant, ``effects`` (:class:`~acpp_drake.plant_effects.PlantEffects`) its imperfections. ``compiled`` runs the law as Drake C++ systems (:mod:`acpp_drake.compiled`; IDFL, PD and
    the adaptive laws), equal to the Python law to round-off. ``monitor`` logs the
    :class:`~acpp_drake.monitors.InertiaConditioningMonitor` (conditioning of ``M``, in Python at every
    logged sample: ~60 us, close to half of a compiled 1 kHz run); a study that needs only the smallest
    eigenvalue of ``M + diag(a_hat)`` leaves it out and computes that from the logs
    (:func:`~acpp_drake.monitors.estimated_min_eigenvalues`, the same numbers).

    Args:
        name: the run's name (the controller's, and the key of :func:`execute_all`'s result).
        controller: the law (see above).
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
        actuator_set, reflected_inertia_scale: the true plant's reflected inertia
            (:func:`acpp_drake.models.add_true_plant`).
        accuracy: the integrator's target accuracy.
        replay_html: the path of a Meshcat replay to write, or None.
        v0: the start velocity [rad/s] (see above).
        amplitudes: [rad] see above.
        frequencies: the angular frequencies [rad/s] (see above).
        phases: [rad] see above.
        payload: see above, or None.
        bodies, parameter_gain, adapt_rotor_inertia, max_step, max_rate: the full-parameter laws' (see above).
        upper_parameters, lower_fraction, metric, rotor_bounds, backend: likewise.
        compiled: see above.
        effects: see above, or None.
        true_mass_scale, true_inertia_scale: factors on the true plant's link masses and rotational inertias.
        monitor: see above.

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
    reflected_inertia_scale: float | tuple[float, ...] = 1.0
    accuracy: float = 1e-8
    replay_html: str | None = None
    v0: tuple[float, ...] = ()
    amplitudes: tuple[tuple[float, ...], ...] = ()
    frequencies: tuple[float, ...] = ()
    phases: tuple[tuple[float, ...], ...] = ()
    payload: models.Payload | None = None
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

    def make_controller(self) -> System:
        """The controller of this run on a fresh link-only control plant (raises on bad gains)."""
        plant = models.make_control_plant(self.model)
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
                plant, alpha=self.alpha, bodies=self.bodies, rule=self.controller.removeprefix("slotine_li_"),
                parameter_gain=self.parameter_gain, adapt_rotor_inertia=self.adapt_rotor_inertia,
                rotor_gain=self.adaptation_gain, initial_rotor_inertia=np.array(self.initial_estimate),
                max_step=self.max_step, max_rate=self.max_rate,
                upper_parameters=self.upper_parameters, lower_fraction=self.lower_fraction,
                rotor_bounds=self.rotor_bounds, metric=self.metric, backend=self.backend, **gains,
            )  # fmt: skip
        raise ValueError(f"controller: expected one of {CONTROLLERS + FULL_PARAMETER_CONTROLLERS}, got {self.controller!r}")

    def make_desired(self):
        """The desired motion: the set-point ``q_d`` or the sinusoidal trajectory about it."""
        if not self.amplitudes:
            return np.array(self.q_d)
        return SinusoidalJointTrajectory(np.array(self.q_d), np.array(self.amplitudes), np.array(self.frequencies), np.array(self.phases))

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
            reflected_inertia_scale=self.reflected_inertia_scale,
            payload=self.payload,
            compiled=self.compiled,
            effects=self.effects,
            true_mass_scale=self.true_mass_scale,
            true_inertia_scale=self.true_inertia_scale,
            monitor_plant=None if self.monitor else False,
        )
        v0 = np.array(self.v0) if self.v0 else None
        return simulate(loop, np.array(self.q0), self.duration, v0=v0, accuracy=self.accuracy, replay_html=self.replay_html)

    def describe(self, logs) -> str:
        """The run's line of :func:`execute_all`'s progress report: the final error, and a saturation note.

        Args:
            logs: :meth:`execute`'s logs.

        Returns:
            the line.
        """
        n = len(self.q_d)
        return f"final |q - q_d| = {np.linalg.norm(logs['q'][-1] - logs['desired_state'][-1, :n]):.3g} rad" + _saturation(logs)


@dataclass(frozen=True)
class OperationalSpaceRun:
    """One task-space run on the planar arm: the circle of the AOSC paper and its null-space torque (the
    paper's values are the defaults of ``experiments/aosc_planar3.py``).

    ``controller``: ``"aosc"`` (adaptive law), ``"aosc_frozen"`` (the same with adaptation off), or
    ``"osc"`` (Khatib's law with the model scaled by ``mass_scale``, ``inertia_scale``; 1, 1 is exact).
    Another arm: ``model``, its ``frame`` and ``task_rows`` (``n = m + 1``), a circle in space with ``axes``.

    Args:
        name: the run's name.
        controller: see above.
        q0: the start posture [rad].
        duration: the simulated time [s].
        period: the law's sampling period [s].
        kz, knu: ``K_z``, ``K_nu`` of both laws.
        gamma, gamma_d, gamma_n, epsilon, initial_beta, initial_phi_d, initial_phi_n, phi_d_min: the adaptive
            law's (:class:`~acpp_drake.controllers.AdaptiveOperationalSpaceController`).
        center: the circle's centre [m].
        radius: its radius [m].
        angular_frequency: its angular frequency [rad/s].
        nullspace_amplitudes: the null-space torque's amplitudes [N m]
            (:class:`~acpp_drake.trajectories.SinusoidalTorque`).
        nullspace_frequency: its angular frequency [rad/s].
        nullspace_phases: its phases [rad].
        mass_scale, inertia_scale: the ``"osc"`` model's factors (see above).
        model: the arm.
        frame: the task frame.
        task_rows: the world coordinates of the task.
        axes: the circle's plane in space, or None (see above).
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
    mass_scale: float = 1.0
    inertia_scale: float = 1.0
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
            plant = models.make_control_plant(self.model, mass_scale=self.mass_scale, inertia_scale=self.inertia_scale)
            return OperationalSpaceController(plant, **task)
        if self.controller in ("aosc", "aosc_frozen"):
            return AdaptiveOperationalSpaceController(
                models.make_control_plant(self.model),
                gamma=self.gamma, gamma_d=self.gamma_d, gamma_n=self.gamma_n, epsilon=self.epsilon,
                initial_beta=self.initial_beta, initial_phi_d=self.initial_phi_d,
                initial_phi_n=self.initial_phi_n, phi_d_min=self.phi_d_min, denominator_tolerance=self.denominator_tolerance,
                adapt=self.controller == "aosc", **task,
            )  # fmt: skip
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
        loop = build_operational_space_loop(controller, trajectory, torque, model=self.model, log_period=self.log_period)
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
    ``mass_scale`` and ``inertia_scale`` (1, 1: the true links), with the true reflected rotor inertias
    times ``reflected_inertia_scale`` in its mass matrix (0: links only; the Slotine-Li law keeps the rotor
    inertias in its own estimate instead, ``initial_rotor_inertia``). The circle: ``center`` (2 or 3 entries),
    ``radius``, ``angular_frequency`` and, in space, ``axes``. ``effort_limits`` saturates the true plant's
    actuators at the model file's efforts.

    Args:
        name: the run's name.
        kind: see above.
        model: the arm.
        frame: the task frame.
        task_rows: the world coordinates of the task.
        q0: the start posture [rad].
        duration: the simulated time [s].
        period: the law's sampling period [s].
        center: [m] see above.
        radius: [m] see above.
        angular_frequency: [rad/s] see above.
        axes: see above, or None.
        mass_scale, inertia_scale: see above.
        reflected_inertia_scale: see above.
        options: see above.
        effort_limits: see above.
        log_period: the loggers' period [s].
        accuracy: the integrator's target accuracy.
        replay_html: the path of a Meshcat replay to write, or None.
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
    mass_scale: float = 1.0
    inertia_scale: float = 1.0
    reflected_inertia_scale: float = 0.0
    options: tuple[tuple[str, object], ...] = ()
    effort_limits: bool = True
    log_period: float = 0.001
    accuracy: float = 1e-8
    replay_html: str | None = None

    def make_controller(self) -> System:
        """The controller of this run (raises on bad gains)."""
        if self.kind == "slotine_li" and self.reflected_inertia_scale:
            raise ValueError("reflected_inertia_scale: the Slotine-Li law keeps the rotor inertias in initial_rotor_inertia, not in its model")
        reflected = models.true_reflected_inertia(self.model, scale=self.reflected_inertia_scale) if self.reflected_inertia_scale else None
        plant = models.make_control_plant(self.model, reflected_inertia=reflected, mass_scale=self.mass_scale, inertia_scale=self.inertia_scale)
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
        effects = PlantEffects(effort_limits=True) if self.effort_limits else None
        loop = build_operational_space_loop(controller, self.make_trajectory(), model=self.model, log_period=self.log_period, effects=effects)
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


@dataclass(frozen=True)
class RunFailure:
    """A run whose simulation failed (``RuntimeError``: a diverging run, a non-finite torque, an integrator
    that gave up): its name and the message, in place of its logs.

    Args:
        name: the run's name.
        message: the error's message, on one line.
    """

    name: str
    message: str


def _timed(run, record_failures: bool = False, reduce: Callable | None = None):
    """``(logs, wall time, outcome line)`` of one run, where it runs (a worker): ``logs`` reduced by
    ``reduce`` when given, so that only what the caller keeps travels back and is stored."""
    start = time.perf_counter()
    try:
        logs = run.execute()
    except RuntimeError as error:
        if not record_failures:
            raise
        failure = RunFailure(run.name, " ".join(str(error).split()))
        return failure, time.perf_counter() - start, f"FAILED: {failure.message}"
    except Exception as error:  # a bug: keep it, and say which run met it
        error.add_note(f"in run {run.name!r}")
        raise
    wall = time.perf_counter() - start
    try:
        return (logs if reduce is None else reduce(logs)), wall, run.describe(logs)
    except Exception as error:
        error.add_note(f"in run {run.name!r} (reduce or describe)")
        raise


STORE_VERSION = 2
"""The version of what a stored run means: raised when a change of the library changes the result of a run whose
spec is the same (not at every release), so a store survives releases that change nothing it holds."""


def run_key(run, reduce: Callable | None = None) -> str:
    """A hash of what decides the run's result: its type, :data:`STORE_VERSION`, every field of its spec that is
    not at its default (a field added later with a default that changes nothing leaves every key as it was;
    nested dataclasses likewise) and, when there is one, the ``reduce`` of :func:`execute_all` by name, code and
    bound arguments. The run's file name in a :class:`RunStore`.

    Args:
        run: a run spec (a dataclass).
        reduce: the reducer of :func:`execute_all`, or None.

    Returns:
        20 hexadecimal digits.

    Raises:
        TypeError: if ``reduce`` is a lambda or a local function (its key would not be stable).
    """
    fields = {"type": type(run).__name__, "store": STORE_VERSION, "spec": _given_fields(run)}
    if reduce is not None:
        fields["reduce"] = _reducer_name(reduce)
    return hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()[:20]


def _given_fields(value):
    """A dataclass as the plain mapping of its fields that differ from their defaults (recursively); anything
    else as :func:`_plain` gives it."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        given = {}
        for field in dataclasses.fields(value):
            item = getattr(value, field.name)
            if field.default is not dataclasses.MISSING:
                default = field.default
            elif field.default_factory is not dataclasses.MISSING:
                default = field.default_factory()
            else:
                default = dataclasses.MISSING
            if default is dataclasses.MISSING or _plain(_given_fields(item)) != _plain(_given_fields(default)):
                given[field.name] = _given_fields(item)
        return given
    if isinstance(value, (list, tuple)):
        return [_given_fields(item) for item in value]
    if isinstance(value, dict):
        return {key: _given_fields(item) for key, item in value.items()}
    return _plain(value)


def _reducer_name(reduce) -> str:
    """The reducer's module, name, bound arguments and a hash of its code: an edited reducer keys new runs
    (so a resumed study never reuses what another version of it kept)."""
    if isinstance(reduce, functools.partial):
        bound = json.dumps([_plain(list(reduce.args)), _plain(dict(sorted(reduce.keywords.items())))])
        return f"{_reducer_name(reduce.func)}{bound}"
    code = getattr(reduce, "__code__", None)
    qualname = getattr(reduce, "__qualname__", "")
    if code is None or "<lambda>" in qualname or "<locals>" in qualname:
        raise TypeError(f"reduce: expected a module-level function or a functools.partial of one, got {reduce!r}")
    return f"{reduce.__module__}.{qualname}@{hashlib.sha256(_code_bytes(code)).hexdigest()[:12]}"


def _code_bytes(code) -> bytes:
    """The bytecode, names and constants of ``code``, nested code objects (a generator expression, a lambda)
    by their own bytes: the ``repr`` of a code object holds its memory address, which differs between
    processes, so it would key the same reducer differently in each."""
    constants = b"".join(_code_bytes(c) if isinstance(c, types.CodeType) else repr(c).encode() for c in code.co_consts)
    return code.co_code + constants + repr(code.co_names).encode()


def _plain(value):
    """``value`` with tuples as lists and numpy scalars as floats (a JSON-stable form of a spec)."""
    if isinstance(value, dict):
        return {key: _plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(item) for item in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


class RunStore:
    """Every finished run written at once to ``folder/<key>.npz`` (its logs, or what a ``reduce`` kept of
    them; :func:`run_key` with that ``reduce``) and ``folder/<key>.json`` (its
    spec, outcome and wall time), each atomically (a temporary file renamed into place), so an interrupted
    study loses no finished run and never leaves a half-written one. ``computed`` and ``reused`` list the
    run names of this session.

    Args:
        folder: the store's folder (created if needed).

    Raises:
        ValueError: if the folder cannot be created.
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise ValueError(f"folder: cannot create {str(self.folder)!r}: {error.strerror}") from None
        self.computed: list[str] = []
        self.reused: list[str] = []

    def _paths(self, run, reduce=None) -> tuple[Path, Path]:
        key = run_key(run, reduce)
        return self.folder / f"{key}.npz", self.folder / f"{key}.json"

    def has(self, run, reduce: Callable | None = None) -> bool:
        """Whether the store holds ``run`` (reduced by ``reduce``): its logs, or its recorded failure.

        Args:
            run: a run spec.
            reduce: the reducer it was stored with, or None.

        Returns:
            True when it can be loaded.
        """
        logs, meta = self._paths(run, reduce)
        return meta.is_file() and (logs.is_file() or json.loads(meta.read_text())["failed"] is not None)

    def save(self, run, logs, wall: float, reduce: Callable | None = None) -> None:
        """Writes ``run``'s logs (or failure) and its spec, outcome and wall time, each atomically.

        Args:
            run: a run spec.
            logs: its logs (a dict of arrays, reduced by ``reduce`` if given), or its :class:`RunFailure`.
            wall: its wall time [s].
            reduce: the reducer that made ``logs``, or None.
        """
        logs_path, meta_path = self._paths(run, reduce)
        failed = logs.message if isinstance(logs, RunFailure) else None
        if failed is None:
            with tempfile.NamedTemporaryFile(dir=self.folder, suffix=".npz", delete=False) as handle:
                np.savez_compressed(handle, **logs)
            os.replace(handle.name, logs_path)
        meta = {"name": run.name, "type": type(run).__name__, "spec": _plain(dataclasses.asdict(run)),
                "version": __version__, "failed": failed, "wall_s": wall}  # fmt: skip
        with tempfile.NamedTemporaryFile("w", dir=self.folder, suffix=".json", delete=False, encoding="utf-8") as handle:
            json.dump(meta, handle, indent=1, sort_keys=True)
        os.replace(handle.name, meta_path)

    def load(self, run, reduce: Callable | None = None):
        """What :meth:`save` wrote for ``run``.

        Args:
            run: a run spec.
            reduce: the reducer it was stored with, or None.

        Returns:
            its logs (a dict of arrays), or its :class:`RunFailure`.
        """
        logs_path, meta_path = self._paths(run, reduce)
        failed = json.loads(meta_path.read_text())["failed"]
        if failed is not None:
            return RunFailure(run.name, failed)
        with np.load(logs_path) as data:
            return {key: data[key] for key in data.files}


def execute_all(
    runs: list,
    workers: int = 2,
    progress: Callable[[str], None] | None = print,
    record_failures: bool = False,
    *,
    executor: concurrent.futures.Executor | None = None,
    store: RunStore | None = None,
    resume: bool = False,
    retries: int = 2,
    reduce: Callable[[dict], dict] | None = None,
) -> dict[str, dict[str, np.ndarray] | RunFailure]:
    """Runs every spec (a :class:`JointSpaceRun`, :class:`OperationalSpaceRun` or :class:`TaskSpaceRun`, or
    anything with ``name``, ``execute()`` and ``describe(logs)``); returns the logs keyed by run name, in input order.

    Where: ``executor`` (any ``concurrent.futures.Executor``, e.g. a Dask cluster's
    ``Client(address).get_executor(pure=False)``), else ``workers`` local processes (1: in this process).
    ``progress`` gets one line per finished run. A run whose simulation fails raises, and cancels the rest;
    with ``record_failures`` it is returned as a :class:`RunFailure` and the others go on (any other exception
    is a bug and still raises). With ``store`` every finished run is written at once (:class:`RunStore`),
    and with ``resume`` the runs already in it are read instead of computed. When a local worker process
    dies, its unfinished runs are submitted again to a new pool, up to ``retries`` times (a Dask cluster
    retries them itself). Ctrl-C cancels what has not started; every finished run is already stored.
    ``reduce`` (picklable: a module-level function or a ``functools.partial`` of one) maps each run's logs
    to what the caller keeps (a dict of arrays), in the worker: only that travels back and is stored, which
    a study that keeps a few numbers per run needs (a 25 s log at 1 kHz is ~10 MB to send and compress).
    The store keys a reduced run by its spec and its ``reduce`` (:func:`run_key`).

    Args:
        runs: the run specs (distinct names).
        workers: the local processes (an integer >= 1; ignored with ``executor``).
        progress: called with one line per finished run, or None.
        record_failures: return a failed run as a :class:`RunFailure` instead of raising.
        executor: where to run (see above), or None.
        store: a :class:`RunStore` to write every finished run to, or None.
        resume: read the runs already in ``store`` instead of computing them.
        retries: how many times the unfinished runs of a dead local pool are submitted again.
        reduce: see above, or None.

    Returns:
        each run's logs (or reduced logs, or :class:`RunFailure`), by name, in input order.

    Raises:
        ValueError: for a bad ``workers`` or ``retries``, ``resume`` without a store, or repeated run names.
        TypeError: for an ``executor`` or ``store`` of the wrong type, or a ``reduce`` that cannot be keyed in
            a store.
        RuntimeError: a run's failure, without ``record_failures``.
        concurrent.futures.process.BrokenProcessPool: when the local pool still dies after ``retries``.
    """
    if executor is None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers: expected an integer >= 1, got {workers!r}")
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ValueError(f"retries: expected an integer >= 0, got {retries!r}")
    if executor is not None and not isinstance(executor, concurrent.futures.Executor):
        raise TypeError(f"executor: expected a concurrent.futures.Executor, got {type(executor).__name__}")
    if store is not None and not isinstance(store, RunStore):
        raise TypeError(f"store: expected a RunStore, got {type(store).__name__}")
    if resume and store is None:
        raise ValueError("resume: needs a store to resume from")
    if store is not None and reduce is not None:
        _reducer_name(reduce)  # a stored reduced run is keyed by its reducer's code: refuse one without, now
    names = [run.name for run in runs]
    if len(set(names)) != len(names):
        raise ValueError("runs: every run needs a distinct name")
    results: dict = {}

    def report(run, logs, wall, outcome):
        results[run.name] = logs
        if store is not None:
            store.save(run, logs, wall, reduce)
            store.computed.append(run.name)
        if progress is not None:
            progress(f"[{len(results)}/{len(runs)}] {run.name}: {wall:.2f} s wall, {outcome}")

    pending = []
    for run in runs:
        if resume and store.has(run, reduce):
            results[run.name] = store.load(run, reduce)
            store.reused.append(run.name)
        else:
            pending.append(run)
    if executor is not None:
        _gather(executor, pending, record_failures, reduce, report)
    elif workers <= 1:
        for run in pending:
            report(run, *_timed(run, record_failures, reduce))
    else:
        context = multiprocessing.get_context("spawn")
        for attempt in range(retries + 1):
            with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
                try:
                    _gather(pool, pending, record_failures, reduce, report)
                    break
                except BrokenProcessPool:
                    pending = [run for run in pending if run.name not in results]
                    if attempt == retries:
                        raise
    return {name: results[name] for name in names}


def _gather(executor, runs, record_failures, reduce, report) -> None:
    """Submits ``runs`` to ``executor`` and reports each as it finishes; cancels the rest on any exception."""
    futures = {executor.submit(_timed, run, record_failures, reduce): run for run in runs}
    try:
        for future in concurrent.futures.as_completed(futures):
            report(futures[future], *future.result())
    except BaseException:
        for future in futures:
            future.cancel()
        raise


LOCAL_WORKER_CONFIG = {"distributed.worker.profile.enabled": False}
"""Dask settings of a ``local:N`` cluster (:func:`executor_for`): no statistical profiler (it samples each task's
stack every 10 ms, and on 2 cores that is CPU the runs lose)."""


def check_dask_address(address: str | None) -> str | None:
    """A program's ``--dask`` option, checked before any run starts.

    Args:
        address: None, ``local:N``, or a scheduler's address (``host:port``, ``tcp://...``).

    Returns:
        ``address``, unchanged.

    Raises:
        ValueError: an address that is none of those.
    """
    if address is not None and not (address.startswith("local:") and address[6:].isdigit() or ":" in address):
        raise ValueError(f"--dask: expected a scheduler address (host:port, tcp://...) or local:N, got {address!r}")
    return address


@contextlib.contextmanager
def executor_for(address: str | None):
    """The executor of :func:`execute_all` for a program's ``--dask`` option (Dask is imported only here).

    Args:
        address: None (local processes: :func:`execute_all` makes its own pool), ``local:N`` (a Dask
            ``LocalCluster`` of ``N`` single-threaded worker processes, closed on exit), or a running Dask
            scheduler's address (``host:port``, ``tcp://...``).

    Yields:
        None, or a Dask ``Client``'s executor.

    Raises:
        ValueError: an address that is neither, or Dask not installed (``pip install '.[cluster]'``).
    """
    if check_dask_address(address) is None:
        yield None
        return
    try:
        import dask
        import distributed
    except ImportError:
        raise ValueError("--dask: needs Dask: pip install '.[cluster]'") from None
    with contextlib.ExitStack() as stack:
        if address.startswith("local:"):
            stack.enter_context(dask.config.set(LOCAL_WORKER_CONFIG))  # the worker processes inherit it
            cluster = stack.enter_context(distributed.LocalCluster(n_workers=int(address[6:]), threads_per_worker=1, processes=True, dashboard_address=None))
            client = stack.enter_context(distributed.Client(cluster))
        else:
            client = stack.enter_context(distributed.Client(address))
        yield client.get_executor(pure=False)


def progress_printer(total: int) -> Callable[[str], None]:
    """The ``progress`` of :func:`execute_all`: a tqdm bar with an ETA when tqdm is installed, else ``print``
    (one line per finished run).

    Args:
        total: the number of runs.

    Returns:
        A function of each finished run's line.
    """
    try:
        from tqdm import tqdm
    except ImportError:
        return print
    bar = tqdm(total=total, unit="run", file=sys.stdout, mininterval=1.0)

    def update(line: str) -> None:
        bar.update(1)
        bar.set_postfix_str(line.split(":")[0])

    return update
