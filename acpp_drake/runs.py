"""Picklable joint-space run specifications and a process-parallel executor for sweeps.

pydrake's ``MonteCarloSimulation`` is serial; here each run is a frozen dataclass that a worker process
turns into its own diagram (:func:`execute`), so sweeps use every core and give the same numbers as a
serial run.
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
    IDFLController,
    PDController,
    SampledInverseDynamicsController,
)
from acpp_drake.diagrams import build_joint_space_loop, simulate

CONTROLLERS = ("idfl", "pd", "acpp", "adaptive", "drake_idc")


@dataclass(frozen=True)
class JointSpaceRun:
    """One closed-loop run: controller kind and gains, true plant, set-point, horizon.

    ``controller`` is one of :data:`CONTROLLERS`: ``"acpp"`` is the adaptive law with the positive
    projection (``beta``), ``"adaptive"`` the plain law (9)-(10), ``"drake_idc"`` Drake's C++
    InverseDynamicsController sampled through a ZeroOrderHold.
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
    initial_estimate: tuple[float, ...] = ()
    model: str = "lbr4p"
    actuator_set: str | None = None
    reflected_inertia_scale: float = 1.0
    accuracy: float = 1e-8
    replay_html: str | None = None


def make_controller(run: JointSpaceRun) -> System:
    """The controller of ``run`` on a fresh link-only control plant (raises on bad gains)."""
    plant = models.make_control_plant(run.model)
    gains = dict(kp=run.kp, kv=run.kv, period=run.period)
    if run.controller == "idfl":
        return IDFLController(plant, **gains)
    if run.controller == "pd":
        return PDController(plant, **gains)
    if run.controller == "drake_idc":
        return SampledInverseDynamicsController(plant, **gains)
    if run.controller in ("acpp", "adaptive"):
        positive = run.controller == "acpp"
        return AdaptiveActuatorInertiaController(
            plant,
            alpha=run.alpha,
            adaptation_gain=run.adaptation_gain,
            initial_estimate=np.array(run.initial_estimate),
            projection="positive" if positive else "none",
            beta=run.beta if positive else None,
            **gains,
        )
    raise ValueError(f"controller: expected one of {CONTROLLERS}, got {run.controller!r}")


def execute(run: JointSpaceRun) -> dict[str, np.ndarray]:
    """Builds and simulates ``run``; returns its logs (see :func:`acpp_drake.diagrams.simulate`)."""
    meshcat = None
    if run.replay_html is not None:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
    controller = make_controller(run)
    controller.set_name(run.name)
    loop = build_joint_space_loop(
        controller,
        np.array(run.q_d),
        model=run.model,
        actuator_set=run.actuator_set,
        reflected_inertia_scale=run.reflected_inertia_scale,
        meshcat=meshcat,
    )
    return simulate(loop, np.array(run.q0), run.duration, accuracy=run.accuracy, replay_html=run.replay_html)


def _timed(run: JointSpaceRun):
    start = time.perf_counter()
    logs = execute(run)
    return logs, time.perf_counter() - start


def execute_all(
    runs: list[JointSpaceRun], workers: int = 2, progress: Callable[[str], None] | None = print
) -> dict[str, dict[str, np.ndarray]]:
    """Runs every spec in ``workers`` processes (1: in this process); results keyed by name, in input order.

    ``progress`` gets one line per finished run. The first failing run cancels the rest and re-raises.
    """
    names = [run.name for run in runs]
    if len(set(names)) != len(names):
        raise ValueError("runs: every run needs a distinct name")
    results: dict[str, dict[str, np.ndarray]] = {}

    def report(run, logs, wall):
        results[run.name] = logs
        if progress is not None:
            error = np.linalg.norm(logs["q"][-1] - np.array(run.q_d))
            progress(f"[{len(results)}/{len(runs)}] {run.name}: {wall:.2f} s wall, final |q - q_d| = {error:.3g} rad")

    if workers <= 1:
        for run in runs:
            report(run, *_timed(run))
    else:
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures = {pool.submit(_timed, run): run for run in runs}
            try:
                for future in concurrent.futures.as_completed(futures):
                    report(futures[future], *future.result())
            except BaseException:
                for future in futures:
                    future.cancel()
                raise
    return {name: results[name] for name in names}
