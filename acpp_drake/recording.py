"""What a closed loop records: loggers for a system's vector outputs (:func:`log_outputs`), their logs as arrays
(:func:`read_logs`), and a Meshcat replay drawn from the logs after a run (:func:`write_replay`), so that a
replay never changes a run's numbers.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import DiagramBuilder, PortDataType, System
from pydrake.systems.primitives import LogVectorOutput

from acpp_drake import arms

__all__ = ["log_outputs", "read_logs", "write_replay"]


def log_outputs(builder: DiagramBuilder, system: System, period: float, skip=(), names=None) -> dict:
    """A logger at ``period`` on every vector output of ``system`` but those named in ``skip``, keyed by the
    port's name (or ``names[port name]`` where ``names`` renames it).

    Args:
        builder: the builder that holds ``system``.
        system: the System whose outputs are logged.
        period: the loggers' period [s].
        skip: names of the output ports not to log.
        names: the logger's name for a port's name (None: every port's own name).

    Returns:
        the ``VectorLogSink`` of each logged port, by name.
    """
    names = names or {}
    loggers = {}
    for index in range(system.num_output_ports()):
        port = system.get_output_port(index)
        if port.get_name() not in skip and port.get_data_type() == PortDataType.kVectorValued:
            loggers[names.get(port.get_name(), port.get_name())] = LogVectorOutput(port, builder, period)
    return loggers


def read_logs(loggers: dict, root_context, num_positions: int) -> dict[str, np.ndarray]:
    """The loggers' data as numpy arrays: ``t``, a ``state`` log split into ``q`` and ``v`` (``num_positions``
    first), every other log under its name, a one-column log as a 1-D array.

    Args:
        loggers: the loggers by name (``ClosedLoop.loggers``).
        root_context: the simulated Diagram's root context.
        num_positions: the size of ``q`` in the ``state`` log.

    Returns:
        the sample times and the logs (samples along the first axis).
    """
    logs = {}
    for name, logger in loggers.items():
        log = logger.FindLog(root_context)
        logs.setdefault("t", log.sample_times().copy())
        data = log.data().T.copy()
        if name == "state":
            logs["q"], logs["v"] = data[:, :num_positions], data[:, num_positions:]
        else:
            logs[name] = data[:, 0] if data.shape[1] == 1 else data
    return logs


def write_replay(
    model: arms.ModelSource,
    t: np.ndarray,
    q: np.ndarray,
    path: str | Path,
    frames_per_second: float = 32.0,
    payload: arms.Payload | None = None,
) -> Path:
    """Writes the motion ``q(t)`` of ``model`` as a self-contained Meshcat HTML replay (headless).

    The frames are drawn from the samples nearest to a ``frames_per_second`` grid, through a visualizer of
    the model's geometry outside any simulated diagram. The camera is the shipped model's
    (:data:`arms.CAMERA_POSES`); for a model file it frames the body origins over the whole motion. The page needs no server: the Meshcat server this
    starts on localhost only builds it, and its "listening for connections" message is not shown.

    Args:
        model: the arm (as the loop's).
        t: the sample times [s], increasing.
        q: the positions at those times, ``(samples, n)``.
        path: the HTML file to write.
        frames_per_second: the replay's frame rate.
        payload: drawn welded to the arm, or None.

    Returns:
        ``path`` as a ``Path``.
    """
    builder = DiagramBuilder()
    plant, scene_graph = arms.add_true_plant(builder, model, payload=payload)
    drake_logger = logging.getLogger("drake")  # pydrake routes Drake's C++ log messages here
    level = drake_logger.level
    drake_logger.setLevel(max(level, logging.WARNING))
    try:
        meshcat = Meshcat()
    finally:
        drake_logger.setLevel(level)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, MeshcatVisualizerParams())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    visualizer_context = visualizer.GetMyContextFromRoot(context)
    frames = np.arange(t[0], t[-1] + 0.5 / frames_per_second, 1.0 / frames_per_second)
    samples = [q[min(np.searchsorted(t, time), len(t) - 1)] for time in frames]
    if str(model) in arms.CAMERA_POSES:
        position, target = arms.CAMERA_POSES[str(model)]
    else:
        position, target = _framing_camera(plant, plant_context, samples)
    meshcat.SetCameraPose(np.array(position), np.array(target))
    meshcat.StartRecording(frames_per_second, set_visualizations_while_recording=False)
    for time, sample in zip(frames, samples):
        plant.SetPositions(plant_context, sample)
        context.SetTime(time)
        visualizer.ForcedPublish(visualizer_context)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    path = Path(path)
    path.write_text(meshcat.StaticHtml(), encoding="utf-8")
    return path


def _framing_camera(plant: MultibodyPlant, context, samples) -> tuple[np.ndarray, np.ndarray]:
    """A camera (position, target) that sees every body origin of ``plant`` at the configurations in
    ``samples`` (at most about 50 of them; Meshcat's 75-degree field of view; from the front right, above)."""
    bodies = [plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies())]
    points = []
    for sample in samples[:: max(1, len(samples) // 50)] + samples[-1:]:
        plant.SetPositions(context, sample)
        points += [plant.EvalBodyPoseInWorld(context, body).translation() for body in bodies]
    points = np.array(points)
    target = 0.5 * (points.min(axis=0) + points.max(axis=0))
    radius = max(float(np.linalg.norm(points - target, axis=1).max()), 0.1)
    direction = np.array([0.6, -0.75, 0.3]) / np.linalg.norm([0.6, -0.75, 0.3])
    return target + 2.2 * radius * direction, target
