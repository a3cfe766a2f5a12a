"""Closed-loop diagrams: true plant, desired trajectory, controller, monitor, loggers, Meshcat recording."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, System
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from acpp_drake import models, validation
from acpp_drake.monitors import InertiaConditioningMonitor
from acpp_drake.trajectories import JointTrajectorySource

ESTIMATE_PORT = "actuator_inertia_estimate"


@dataclass
class JointSpaceLoop:
    """A built closed loop and the handles a run needs. Keep it alive while the diagram is used."""

    diagram: Diagram
    plant: MultibodyPlant
    controller: System
    loggers: dict[str, VectorLogSink]
    monitor: InertiaConditioningMonitor | None
    meshcat: Meshcat | None = None
    keep_alive: list = field(default_factory=list)


def build_joint_space_loop(
    controller: System,
    desired,
    *,
    model: str = "lbr4p",
    actuator_set: str | None = None,
    reflected_inertia_scale: float = 1.0,
    monitor_plant: MultibodyPlant | None = None,
    log_period: float | None = None,
    meshcat: Meshcat | None = None,
) -> JointSpaceLoop:
    """Wires the true plant of ``model`` in closed loop with ``controller``.

    ``controller`` is any System with inputs ``estimated_state``, ``desired_state``, ``desired_acceleration``
    and output ``actuation`` (the library's controllers, :class:`SampledInverseDynamicsController`, or a
    user's own). If it has an ``actuator_inertia_estimate`` output, the estimate is logged and fed to the
    monitor. ``desired`` is a set-point vector or a Drake ``Trajectory`` of ``q_d(t)``.

    Loggers (period ``log_period``, default the controller's ``period``): ``state`` ([q; v] of the true
    plant), ``torque`` (the held actuation), ``estimate``, and the monitor's ``singular_values``,
    ``condition_number``, ``estimated_condition_number``, ``estimated_min_eigenvalue``. The monitor reports
    ``M`` of ``monitor_plant`` (default: the link-only control plant of ``model``); ``monitor_plant=False``
    leaves it out. With ``meshcat``, a MeshcatVisualizer is added for a recording (see :func:`simulate`).
    """
    if not isinstance(controller, System):
        raise TypeError(f"controller: expected a Drake System, got {type(controller).__name__}")
    for name in ("estimated_state", "desired_state", "actuation"):
        has = controller.HasInputPort(name) if name != "actuation" else controller.HasOutputPort(name)
        if not has:
            raise ValueError(f"controller: has no port named '{name}'")
    if log_period is None:
        log_period = getattr(controller, "period", None)
        if log_period is None:
            raise ValueError("log_period: the controller has no 'period'; give log_period explicitly")
    log_period = validation.positive_scalar(log_period, "log_period")

    builder = DiagramBuilder()
    plant, scene_graph = models.add_true_plant(
        builder, model, actuator_set=actuator_set, reflected_inertia_scale=reflected_inertia_scale
    )
    n = plant.num_positions()
    builder.AddSystem(controller)
    source = builder.AddSystem(JointTrajectorySource(desired, n))
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("estimated_state"))
    builder.Connect(source.GetOutputPort("desired_state"), controller.GetInputPort("desired_state"))
    if controller.HasInputPort("desired_acceleration"):
        builder.Connect(source.GetOutputPort("desired_acceleration"), controller.GetInputPort("desired_acceleration"))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port())

    loggers = {
        "state": LogVectorOutput(plant.get_state_output_port(), builder, log_period),
        "torque": LogVectorOutput(controller.GetOutputPort("actuation"), builder, log_period),
    }
    has_estimate = controller.HasOutputPort(ESTIMATE_PORT)
    if has_estimate:
        loggers["estimate"] = LogVectorOutput(controller.GetOutputPort(ESTIMATE_PORT), builder, log_period)

    monitor = None
    keep_alive = []
    if monitor_plant is not False:
        if monitor_plant is None:
            monitor_plant = models.make_control_plant(model)
        keep_alive.append(monitor_plant)
        monitor = builder.AddSystem(InertiaConditioningMonitor(monitor_plant, with_estimate=has_estimate))
        builder.Connect(plant.get_state_output_port(), monitor.GetInputPort("estimated_state"))
        outputs = ["singular_values", "condition_number"]
        if has_estimate:
            builder.Connect(controller.GetOutputPort(ESTIMATE_PORT), monitor.GetInputPort(ESTIMATE_PORT))
            outputs += ["estimated_condition_number", "estimated_min_eigenvalue"]
        for name in outputs:
            loggers[name] = LogVectorOutput(monitor.GetOutputPort(name), builder, log_period)

    if meshcat is not None:
        # A whole number of logging periods, about 1/32 s: the recording then adds no integration break
        # points, so a run gives the same numbers with and without a replay.
        frame_period = log_period * max(1, round((1 / 32) / log_period))
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, MeshcatVisualizerParams(publish_period=frame_period))
        if str(model) in models.CAMERA_POSES:
            position, target = models.CAMERA_POSES[str(model)]
            meshcat.SetCameraPose(np.array(position), np.array(target))
    diagram = builder.Build()
    return JointSpaceLoop(diagram, plant, controller, loggers, monitor, meshcat, keep_alive)


def simulate(
    loop: JointSpaceLoop,
    q0,
    duration: float,
    *,
    v0=None,
    accuracy: float = 1e-8,
    replay_html: str | Path | None = None,
) -> dict[str, np.ndarray]:
    """Simulates ``loop`` from ``[q0; v0]`` for ``duration`` seconds and returns the logs as numpy arrays.

    The true plant is integrated by Drake's default error-controlled integrator at ``accuracy``. Keys:
    ``t`` (sample times), ``q``, ``v`` (samples x n), ``torque`` and, where logged, ``estimate``,
    ``singular_values``, and the scalars ``condition_number``, ``estimated_condition_number``,
    ``estimated_min_eigenvalue`` (1-D). Every logger samples at the same times; at ``t_k`` a logger sees
    the discrete state *before* the update at ``t_k``: the torque held over ``[t_k-1, t_k)`` and the
    estimate ``a_hat[k]``. With ``replay_html`` (and a loop built with ``meshcat``), the run is recorded
    and written there as a self-contained HTML page.

    A failure inside the run (a non-finite input or torque, an integrator that gives up on a diverging
    run) raises ``RuntimeError`` naming the controller and the simulated time.
    """
    n = loop.plant.num_positions()
    q0 = validation.vector(q0, n, "q0")
    v0 = np.zeros(n) if v0 is None else validation.vector(v0, n, "v0")
    duration = validation.positive_scalar(duration, "duration")
    if replay_html is not None and loop.meshcat is None:
        raise ValueError("replay_html: the loop was built without meshcat")
    accuracy = validation.positive_scalar(accuracy, "accuracy")

    simulator = Simulator(loop.diagram)
    simulator.get_mutable_integrator().set_target_accuracy(accuracy)
    context = simulator.get_mutable_context()
    loop.plant.SetPositionsAndVelocities(loop.plant.GetMyMutableContextFromRoot(context), np.concatenate([q0, v0]))
    if replay_html is not None:
        loop.meshcat.StartRecording(set_visualizations_while_recording=False)
    try:
        simulator.AdvanceTo(duration)
    except RuntimeError as error:
        raise RuntimeError(
            f"{loop.controller.get_name()}: simulation failed at t = {context.get_time():.6g} s: {error}"
        ) from error
    if replay_html is not None:
        loop.meshcat.StopRecording()
        loop.meshcat.PublishRecording()
        Path(replay_html).write_text(loop.meshcat.StaticHtml(), encoding="utf-8")

    logs = {}
    for name, logger in loop.loggers.items():
        log = logger.FindLog(context)
        logs.setdefault("t", log.sample_times().copy())
        data = log.data().T.copy()
        if name == "state":
            logs["q"], logs["v"] = data[:, :n], data[:, n:]
        elif data.shape[1] == 1:
            logs[name] = data[:, 0]
        else:
            logs[name] = data
    for name, values in logs.items():
        if not np.all(np.isfinite(values)):
            raise RuntimeError(f"{loop.controller.get_name()}: the log '{name}' holds non-finite values")
    return logs
