"""Picklable run specifications and a process-parallel executor for sweeps.

pydrake's ``MonteCarloSimulation`` is serial; here each run is a frozen dataclass that a worker process
turns into its own diagram (its ``execute`` method), so sweeps use every core and give the same numbers
as a serial run.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
from pydrake.systems.framework import System

from acpp_drake import models
from acpp_drake.controllers import (
    AdaptiveActuatorInertiaController,
    AdaptiveOperationalSpaceController,
    IDFLController,
    InertialParameterAdaptiveController,
    OperationalSpaceController,
    PDController,
    SampledInverseDynamicsController,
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
    ``adapt_rotor_inertia``) from ``initial_estimate`` with ``adaptation_gain``.

    The desired motion is the set-point ``q_d``, or, with ``amplitudes`` (``n`` rows of ``K``), the
    :class:`~acpp_drake.trajectories.SinusoidalJointTrajectory` about ``q_d`` with ``frequencies`` (``K``) and
    ``phases``. The run starts from ``[q0; v0]`` (``v0`` empty: at rest). ``payload`` is welded into the
    true plant, ``effects`` (:class:`~acpp_drake.plant_effects.PlantEffects`) its imperfections. ``compiled`` runs the law as Drake C++ systems (:mod:`acpp_drake.compiled`; IDFL, PD and
    the adaptive laws), equal to the Python law to round-off.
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
    reflected_inertia_scale: float = 1.0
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
    compiled: bool = False
    effects: PlantEffects | None = None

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
                max_step=self.max_step, **gains,
            )  # fmt: skip
        raise ValueError(f"controller: expected one of {CONTROLLERS + FULL_PARAMETER_CONTROLLERS}, got {self.controller!r}")

    def make_desired(self):
        """The desired motion: the set-point ``q_d`` or the sinusoidal trajectory about it."""
        if not self.amplitudes:
            return np.array(self.q_d)
        return SinusoidalJointTrajectory(np.array(self.q_d), np.array(self.amplitudes), np.array(self.frequencies), np.array(self.phases))

    def execute(self) -> dict[str, np.ndarray]:
        """Builds and simulates the run; returns its logs (see :func:`acpp_drake.diagrams.simulate`)."""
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
        )
        v0 = np.array(self.v0) if self.v0 else None
        return simulate(loop, np.array(self.q0), self.duration, v0=v0, accuracy=self.accuracy, replay_html=self.replay_html)

    def describe(self, logs) -> str:
        n = len(self.q_d)
        text = f"final |q - q_d| = {np.linalg.norm(logs['q'][-1] - logs['desired_state'][-1, :n]):.3g} rad"
        if "saturated_samples" in logs and logs["saturated_samples"].any():
            text += f", SATURATED: {int(logs['saturated_samples'].sum())} actuator-samples at the effort limit"
        return text


@dataclass(frozen=True)
class OperationalSpaceRun:
    """One task-space run on the planar arm: the circle of the AOSC paper and its null-space torque (the
    paper's values are the defaults of ``experiments/aosc_planar3.py``).

    ``controller``: ``"aosc"`` (adaptive law), ``"aosc_frozen"`` (the same with adaptation off), or
    ``"osc"`` (Khatib's law with the model scaled by ``mass_scale``, ``inertia_scale``; 1, 1 is exact).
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
    initial_phi_d: float
    initial_phi_n: float
    phi_d_min: float
    center: tuple[float, float]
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
                initial_phi_n=self.initial_phi_n, phi_d_min=self.phi_d_min,
                adapt=self.controller == "aosc", **task,
            )  # fmt: skip
        raise ValueError(f"controller: expected one of {TASK_CONTROLLERS}, got {self.controller!r}")

    def make_sources(self):
        """``(task trajectory, null-space torque)`` systems of this run (raises on bad parameters)."""
        return (
            CircleTaskTrajectory(self.center, self.radius, self.angular_frequency),
            SinusoidalTorque(self.nullspace_amplitudes, self.nullspace_frequency, self.nullspace_phases),
        )

    def execute(self) -> dict[str, np.ndarray]:
        controller = self.make_controller()
        controller.set_name(self.name)
        trajectory, torque = self.make_sources()
        loop = build_operational_space_loop(controller, trajectory, torque, model=self.model, log_period=self.log_period)
        return simulate(loop, np.array(self.q0), self.duration, accuracy=self.accuracy, replay_html=self.replay_html)

    def describe(self, logs) -> str:
        m = len(self.task_rows)
        return f"final |z| = {np.linalg.norm(logs['task_error'][-1, :m]):.3g} m"


@dataclass(frozen=True)
class RunFailure:
    """A run whose simulation failed (``RuntimeError``: a diverging run, a non-finite torque, an integrator
    that gave up): its name and the message, in place of its logs."""

    name: str
    message: str


def _timed(run, record_failures: bool = False):
    start = time.perf_counter()
    try:
        logs = run.execute()
    except RuntimeError as error:
        if not record_failures:
            raise
        logs = RunFailure(run.name, " ".join(str(error).split()))
    return logs, time.perf_counter() - start


def execute_all(
    runs: list, workers: int = 2, progress: Callable[[str], None] | None = print, record_failures: bool = False
) -> dict[str, dict[str, np.ndarray] | RunFailure]:
    """Runs every spec (a :class:`JointSpaceRun` or :class:`OperationalSpaceRun`) in ``workers`` processes
    (1: in this process); returns the logs keyed by run name, in input order.

    ``progress`` gets one line per finished run. A run whose simulation fails raises, and cancels the rest;
    with ``record_failures`` it is returned as a :class:`RunFailure` instead and the others go on (any other
    exception is a bug and still raises).
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: expected an integer >= 1, got {workers!r}")
    names = [run.name for run in runs]
    if len(set(names)) != len(names):
        raise ValueError("runs: every run needs a distinct name")
    results: dict = {}

    def report(run, logs, wall):
        results[run.name] = logs
        if progress is not None:
            outcome = f"FAILED: {logs.message}" if isinstance(logs, RunFailure) else run.describe(logs)
            progress(f"[{len(results)}/{len(runs)}] {run.name}: {wall:.2f} s wall, {outcome}")

    if workers <= 1:
        for run in runs:
            report(run, *_timed(run, record_failures))
    else:
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures = {pool.submit(_timed, run, record_failures): run for run in runs}
            try:
                for future in concurrent.futures.as_completed(futures):
                    report(futures[future], *future.result())
            except BaseException:
                for future in futures:
                    future.cancel()
                raise
    return {name: results[name] for name in names}
