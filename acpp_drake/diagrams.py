"""Closed-loop diagrams: true plant, desired trajectory, controller, monitor, loggers, Meshcat recording."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, EventStatus, System
from pydrake.systems.primitives import LogVectorOutput, Saturation, VectorLogSink

from acpp_drake import arms, validation
from acpp_drake.analysis.monitors import InertiaConditioningMonitor
from acpp_drake.arms.effects import MeasuredState, PlantEffects, applied_effort_limits, apply_damping, saturated_samples
from acpp_drake.controllers import SampledInverseDynamicsController
from acpp_drake.controllers.compiled import CompiledController, compile_controller
from acpp_drake.recording import log_outputs, read_logs, write_replay
from acpp_drake.trajectories import JointTrajectorySource, ReusableSource

__all__ = [
    "ESTIMATE_PORT",
    "SPEED_CHECK_STRIDE",
    "ClosedLoop",
    "build_joint_space_loop",
    "build_operational_space_loop",
    "simulate",
]

ESTIMATE_PORT = "actuator_inertia_estimate"
SPEED_CHECK_STRIDE = 10
"""``simulate`` checks the joint speeds after every this many integration steps."""


@dataclass
class ClosedLoop:
    """A built closed loop and the handles a run needs. Keep it alive while the diagram is used.

    Args:
        diagram: the built Diagram.
        plant: the true plant in it.
        controller: the controller in it (a compiled Diagram when built with ``compiled``).
        loggers: the loggers by name (:func:`build_joint_space_loop`, :func:`build_operational_space_loop`).
        model: the arm the true plant was built from.
        monitor: the conditioning monitor, or None.
        payload: the payload welded into the true plant, or None.
        effort_limits: the effort limits [N m] applied by a ``Saturation`` (actuator order), or None.
        damping: the joint damping [N m s / rad] set on the true plant at the start, or None.
        rated_effort_limits: the limits [N m] ``saturated_samples`` counts against (``effort_limits`` where applied,
            else the file's), or None.
    """

    diagram: Diagram
    plant: MultibodyPlant
    controller: System
    loggers: dict[str, VectorLogSink]
    model: arms.ModelSource
    monitor: InertiaConditioningMonitor | None = None
    payload: arms.Payload | None = None
    effort_limits: np.ndarray | None = None
    damping: np.ndarray | None = None
    rated_effort_limits: np.ndarray | None = None
    """The limits ``saturated_samples`` counts against: ``effort_limits`` where applied, else the file's."""


def _add_source(builder: DiagramBuilder, source: System, name: str):
    """Adds ``source`` to ``builder``; a library source already built into another loop is copied."""
    if isinstance(source, ReusableSource):
        if source.used:
            source = source.copy()
        source.used = True
    try:
        return builder.AddSystem(source)
    except RuntimeError as error:
        if "already" not in str(error):
            raise
        raise ValueError(
            f"{name}: this System is already part of another Diagram (a System belongs to one); pass a new one"
        ) from None


def _check_controller(controller: System, inputs: tuple[str, ...], log_period) -> float:
    if not isinstance(controller, System):
        raise TypeError(f"controller: expected a Drake System, got {type(controller).__name__}")
    for name in inputs:
        if not controller.HasInputPort(name):
            raise ValueError(f"controller: has no input port named '{name}'")
    if not controller.HasOutputPort("actuation"):
        raise ValueError("controller: has no output port named 'actuation'")
    if log_period is None:
        log_period = getattr(controller, "period", None)
        if log_period is None:
            raise ValueError("log_period: the controller has no 'period'; give log_period explicitly")
    return validation.positive_scalar(log_period, "log_period")


def _check_same_arm(controller, plant, model) -> None:
    """Refuses a controller whose control plant is another arm than the true plant (its moving joints' names in
    velocity order differ): the same joint count of another arm runs silently and wrongly (an LBR4+ control
    plant on another 7-joint arm ended 1.51 rad off)."""
    source = getattr(controller, "source", controller)  # a compiled law: the law it was compiled from
    control = getattr(source, "control_plant", None)
    if control is None:
        return
    mine, theirs = list(arms.joint_names(control)), list(arms.joint_names(plant))
    if mine != theirs:
        raise ValueError(
            f"controller: its control plant's joints {mine} are not those of model {str(model)!r} {theirs}: it was built for another "
            "arm; build the control plant with arms.make_control_plant(model) of the same model"
        )


def _plant_in_loop(builder, controller, model, log_period, effects: PlantEffects | None = None, **plant_options):
    """Adds the true plant and ``controller`` in feedback (through the imperfections of ``effects``, if
    any), and the state and torque loggers (``torque`` commanded, ``applied_torque`` received by the plant).
    Returns ``(plant, loggers, effort limits or None, the limits saturation counts against, damping or None,
    the measured-state output port that feeds the controller)``."""
    plant, _ = arms.add_true_plant(builder, model, **plant_options)
    size = controller.GetInputPort("estimated_state").size()
    if size != plant.num_multibody_states():
        raise ValueError(
            f"controller: its estimated_state input has {size} entries but model {str(model)!r} has "
            f"{plant.num_multibody_states()} states (was it built for another model?)"
        )
    _check_same_arm(controller, plant, model)
    builder.AddSystem(controller)
    limits = None
    rated = arms.rated_effort_limits(model)
    measured = plant.get_state_output_port()
    actuation = controller.GetOutputPort("actuation")
    if effects is None:
        builder.Connect(measured, controller.GetInputPort("estimated_state"))
        builder.Connect(actuation, plant.get_actuation_input_port())
    else:
        if not isinstance(effects, PlantEffects):
            raise TypeError(f"effects: expected a PlantEffects, got {type(effects).__name__}")
        effects.check(plant.num_velocities(), plant.num_actuators())
        if effects.measures:
            period = getattr(controller, "period", None)  # noise per control sample, delay of one control sample
            if period is None:
                raise ValueError("effects: noise, quantisation and delay need a controller with a 'period'")
            sensor = builder.AddSystem(MeasuredState(plant.num_positions(), plant.num_velocities(), period, effects))
            builder.Connect(measured, sensor.get_input_port())
            measured = sensor.get_output_port()
        builder.Connect(measured, controller.GetInputPort("estimated_state"))
        if effects.effort_limits is not False:
            limits = applied_effort_limits(rated, effects)
            saturation = builder.AddNamedSystem("effort_limits", Saturation(-limits, limits))
            builder.Connect(actuation, saturation.get_input_port())
            actuation = saturation.get_output_port()
        builder.Connect(actuation, plant.get_actuation_input_port())
    loggers = {
        "state": LogVectorOutput(plant.get_state_output_port(), builder, log_period),
        "torque": LogVectorOutput(controller.GetOutputPort("actuation"), builder, log_period),
        "applied_torque": LogVectorOutput(actuation, builder, log_period),
    }
    damping = None if effects is None or effects.damping is None else np.array(effects.damping, dtype=float)
    return plant, loggers, limits, rated if limits is None else limits, damping, measured


def build_joint_space_loop(
    controller: System,
    desired,
    *,
    model: arms.ModelSource = "lbr4p",
    actuator_set: str | None = None,
    true_reflected_inertia_scale: float = 1.0,
    payload: arms.Payload | None = None,
    true_mass_scale: float = 1.0,
    true_inertia_scale: float = 1.0,
    effects: PlantEffects | None = None,
    monitor_plant: MultibodyPlant | Literal[False] | None = None,
    condition_bound=None,
    log_period: float | None = None,
    compiled: bool = False,
    reflected_inertia_scale: float | None = None,
) -> ClosedLoop:
    """Wires the true plant of ``model`` in closed loop with a joint-space ``controller``.

    ``controller`` is any System with inputs ``estimated_state``, ``desired_state`` (and optionally
    ``desired_acceleration``) and output ``actuation``: the library's controllers,
    :class:`SampledInverseDynamicsController`, or a user's own. If it has an ``actuator_inertia_estimate``
    output, the estimate is logged and fed to the monitor. ``desired`` is a set-point vector, a Drake
    ``Trajectory`` of ``q_d(t)``, or a System with outputs ``desired_state`` and ``desired_acceleration``
    (e.g. :class:`~acpp_drake.trajectories.SinusoidalJointTrajectory`). ``payload``
    (:class:`~acpp_drake.arms.plants.Payload`) is welded into the true plant only, ``true_mass_scale`` and
    ``true_inertia_scale`` scale its links (:func:`~acpp_drake.arms.plants.add_true_plant`); ``effects``
    (:class:`~acpp_drake.arms.effects.PlantEffects`) adds effort limits, damping and an imperfect
    measurement. Every loop logs the commanded ``torque`` and the ``applied_torque`` (equal without limits:
    the true plant never clamps) and counts, per actuator, the samples whose command exceeded the limits in
    ``saturated_samples`` (the model file's limits when none are applied).

    Loggers (period ``log_period``, default the controller's ``period``): ``state`` ([q; v] of the true
    plant), ``torque`` (the held actuation), ``desired_state`` ([q_d; v_d]), ``estimate`` (the
    ``actuator_inertia_estimate``), every other vector output of the controller under its port's name (e.g.
    ``inertial_parameter_estimate``), and the monitor's ``singular_values``,
    ``condition_number``, ``estimated_condition_number``, ``estimated_min_eigenvalue``. The monitor reports
    ``M`` of ``monitor_plant`` (default: the link-only control plant of ``model``); ``monitor_plant=False``
    leaves it out. ``condition_bound`` (a number or a :class:`~acpp_drake.analysis.monitors.ConditionBound`, e.g.
    from :func:`~acpp_drake.analysis.monitors.condition_number_bound` for a ``"box"`` law) is logged beside the
    measured condition number as ``estimated_condition_number_bound``. With ``compiled``, the controller (a
    law :func:`~acpp_drake.controllers.compiled.compile_controller` accepts) runs as a Diagram of Drake's C++ systems;
    ``loop.controller`` is then that Diagram.

    Args:
        controller: the joint-space controller: a System with inputs ``estimated_state``, ``desired_state``
            (and optionally ``desired_acceleration``) and output ``actuation``.
        desired: a set-point vector, a Drake ``Trajectory`` of ``q_d(t)``, or a System with outputs
            ``desired_state`` and ``desired_acceleration``.
        model: the arm of the true plant (a shipped name, a URDF/SDFormat path or an
            :class:`~acpp_drake.arms.specs.ArmSpec`).
        actuator_set: the true reflected inertia's named set (shipped models only; None: the model's default).
        true_reflected_inertia_scale: a factor on the true reflected inertia (a number or one per joint).
        payload: a :class:`~acpp_drake.arms.plants.Payload` welded into the true plant only, or None.
        true_mass_scale: a factor on every true link mass (URDF only).
        true_inertia_scale: a factor on every true link's rotational inertia (URDF only).
        effects: the plant's imperfections, or None (none).
        monitor_plant: the plant whose ``M`` the monitor reports (None: the link-only control plant of
            ``model``; False: no monitor).
        condition_bound: a number or a :class:`~acpp_drake.analysis.monitors.ConditionBound`, logged beside the
            measured condition number as ``estimated_condition_number_bound``, or None.
        log_period: the loggers' period [s] (None: the controller's ``period``).
        compiled: run the controller (a law :func:`~acpp_drake.controllers.compiled.compile_controller` accepts)
            as a Diagram of Drake's C++ systems, which ``loop.controller`` then is (default False).
        reflected_inertia_scale: the former name of ``true_reflected_inertia_scale`` (deprecated: a
            FutureWarning).

    Returns:
        the loop and its handles.

    Raises:
        TypeError: if ``controller`` is not a System (or not compilable with ``compiled``), ``compiled`` is not
            a bool, or ``effects`` is not a :class:`~acpp_drake.arms.effects.PlantEffects`.
        ValueError: if the controller lacks a port, does not fit the model's state size or has no period
            (without ``log_period``), ``desired`` does not fit or is already in another Diagram, ``effects``
            does not fit the plant, or ``condition_bound`` is given for a controller without an estimate; also
            for a bad model, scale or payload.

    Example:
        ACPP on the LBR4+ with the paper's gains, 5 s of its set-point task:

        >>> import numpy as np
        >>> from acpp_drake import arms, diagrams
        >>> from acpp_drake.controllers import AdaptiveActuatorInertiaController
        >>> law = AdaptiveActuatorInertiaController(
        ...     arms.make_control_plant("lbr4p"), kp=9, kv=6, alpha=1.5, adaptation_gain=0.15,
        ...     initial_estimate=[0.1] * 7, period=0.025, projection="positive", beta=0.015)
        >>> q0 = np.array([0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0])
        >>> q_d = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])
        >>> logs = diagrams.simulate(diagrams.build_joint_space_loop(law, q_d, monitor_plant=False), q0, 5.0)
        >>> sorted(logs)
        ['applied_torque', 'desired_state', 'estimate', 'q', 'saturated_samples', 't', 'torque', 'v']
        >>> print(f"|q - q_d|: {np.linalg.norm(q0 - q_d):.2f} rad at 0 s, {np.linalg.norm(logs['q'][-1] - q_d):.3f} rad at 5 s")
        |q - q_d|: 1.89 rad at 0 s, 0.025 rad at 5 s
    """
    true_reflected_inertia_scale = validation.renamed_argument(
        true_reflected_inertia_scale,
        1.0,
        reflected_inertia_scale,
        "reflected_inertia_scale",
        "true_reflected_inertia_scale",
    )
    if not isinstance(compiled, bool):
        raise TypeError(f"compiled: expected a bool, got {type(compiled).__name__}")
    if compiled:
        if not isinstance(controller, (CompiledController, SampledInverseDynamicsController)):  # those are C++ already
            name = controller.get_name() if isinstance(controller, System) else None
            controller = compile_controller(controller)
            if name is not None:
                controller.set_name(name)
    log_period = _check_controller(controller, ("estimated_state", "desired_state"), log_period)
    builder = DiagramBuilder()
    plant, loggers, limits, rated, damping, _ = _plant_in_loop(
        builder,
        controller,
        model,
        log_period,
        effects,
        actuator_set=actuator_set,
        reflected_inertia_scale=true_reflected_inertia_scale,
        payload=payload,
        mass_scale=true_mass_scale,
        inertia_scale=true_inertia_scale,
    )
    n = plant.num_positions()
    if isinstance(desired, System):
        for name in ("desired_state", "desired_acceleration"):
            if not desired.HasOutputPort(name):
                raise ValueError(f"desired: a source System needs an output named '{name}'")
        if desired.GetOutputPort("desired_state").size() != 2 * n:
            raise ValueError(
                f"desired: its desired_state has {desired.GetOutputPort('desired_state').size()} entries, expected {2 * n}"
            )
        source = _add_source(builder, desired, "desired")
    else:
        source = builder.AddSystem(JointTrajectorySource(desired, n))
    builder.Connect(source.GetOutputPort("desired_state"), controller.GetInputPort("desired_state"))
    loggers["desired_state"] = LogVectorOutput(source.GetOutputPort("desired_state"), builder, log_period)
    if controller.HasInputPort("desired_acceleration"):
        builder.Connect(source.GetOutputPort("desired_acceleration"), controller.GetInputPort("desired_acceleration"))
    has_estimate = controller.HasOutputPort(ESTIMATE_PORT)
    if has_estimate:
        loggers["estimate"] = LogVectorOutput(controller.GetOutputPort(ESTIMATE_PORT), builder, log_period)
    loggers.update(log_outputs(builder, controller, log_period, skip=("actuation", ESTIMATE_PORT)))

    monitor = None
    if monitor_plant is not False:
        if monitor_plant is None:
            monitor_plant = arms.make_control_plant(model)  # the monitor keeps it alive
        if condition_bound is not None and not has_estimate:
            raise ValueError("condition_bound: the controller has no actuator_inertia_estimate to bound")
        monitor = builder.AddSystem(
            InertiaConditioningMonitor(monitor_plant, with_estimate=has_estimate, condition_bound=condition_bound)
        )
        builder.Connect(plant.get_state_output_port(), monitor.GetInputPort("estimated_state"))
        outputs = ["singular_values", "condition_number"]
        if has_estimate:
            builder.Connect(controller.GetOutputPort(ESTIMATE_PORT), monitor.GetInputPort(ESTIMATE_PORT))
            outputs += ["estimated_condition_number", "estimated_min_eigenvalue"]
            if condition_bound is not None:
                outputs.append("estimated_condition_number_bound")
        for name in outputs:
            loggers[name] = LogVectorOutput(monitor.GetOutputPort(name), builder, log_period)
    return ClosedLoop(builder.Build(), plant, controller, loggers, model, monitor, payload, limits, damping, rated)


def _named_output(system: System, name: str, parameter: str):
    """The output ``name`` of ``system``, or its only output."""
    if not isinstance(system, System):
        raise TypeError(f"{parameter}: expected a Drake System, got {type(system).__name__}")
    if system.HasOutputPort(name):
        return system.GetOutputPort(name)
    if system.num_output_ports() == 1:
        return system.get_output_port()
    raise ValueError(f"{parameter}: needs an output named '{name}' or a single output")


def build_operational_space_loop(
    controller: System,
    task_trajectory: System,
    nullspace_torque: System | None = None,
    *,
    model: arms.ModelSource = "planar3",
    log_period: float | None = None,
    effects: PlantEffects | None = None,
    nullspace_reference: System | None = None,
) -> ClosedLoop:
    """Wires the true plant of ``model`` in closed loop with a task-space ``controller``.

    ``controller`` has inputs ``estimated_state``, ``desired_task_trajectory`` (and optionally
    ``nullspace_torque``) and output ``actuation``. ``task_trajectory`` is a System with an output
    ``desired_task_trajectory`` = ``[x_d; xdot_d; xddot_d]`` (e.g.
    :class:`~acpp_drake.trajectories.CircleTaskTrajectory`) or a single output; ``nullspace_torque`` one
    with an output ``nullspace_torque`` = ``tau_n(t)`` (e.g.
    :class:`~acpp_drake.trajectories.SinusoidalTorque`) or a single output, or None for zero;
    ``nullspace_reference`` one with an output ``nullspace_reference`` = ``[nu_0; nudot_0]`` (or a single
    output) for a :class:`~acpp_drake.controllers.TaskSpaceAdaptiveController` with the ``"input"`` objective.
    A source with an input port ``estimated_state`` is fed the state the controller measures (after
    ``effects``), so it may be a feedback (e.g. null-space joint damping ``-D qdot``).

    Loggers: ``state``, ``torque``, ``desired_task_trajectory``, where present ``nullspace_torque`` and
    ``nullspace_reference``, and
    every other vector output of the controller under its port's name (e.g. ``task_error``,
    ``parameter_estimates``, ``inertial_parameter_estimate``).

    Args:
        controller: the task-space controller: a System with inputs ``estimated_state``,
            ``desired_task_trajectory`` (and optionally ``nullspace_torque``) and output ``actuation``.
        task_trajectory: a System with an output ``desired_task_trajectory`` = ``[x_d; xdot_d; xddot_d]``, or
            a single output.
        nullspace_torque: the source of ``tau_n(t)``, or None (zero).
        model: the arm of the true plant.
        log_period: the loggers' period [s] (None: the controller's ``period``).
        effects: the plant's imperfections, or None (none).
        nullspace_reference: the source of ``[nu_0; nudot_0]``, or None.

    Returns:
        the loop and its handles.

    Raises:
        TypeError: if ``controller`` or a source is not a System, or ``effects`` is not a
            :class:`~acpp_drake.arms.effects.PlantEffects`.
        ValueError: if the controller lacks a port (or one a given source feeds), does not fit the model's state
            size or has no period (without ``log_period``), a source has neither the named output nor a single
            one or is already in another Diagram, or ``effects`` does not fit the plant.
    """
    log_period = _check_controller(controller, ("estimated_state", "desired_task_trajectory"), log_period)
    builder = DiagramBuilder()
    plant, loggers, limits, rated, damping, measured = _plant_in_loop(builder, controller, model, log_period, effects)
    _named_output(task_trajectory, "desired_task_trajectory", "task_trajectory")  # checked before it is added
    task_trajectory = _add_source(builder, task_trajectory, "task_trajectory")
    desired = _named_output(task_trajectory, "desired_task_trajectory", "task_trajectory")
    builder.Connect(desired, controller.GetInputPort("desired_task_trajectory"))
    loggers["desired_task_trajectory"] = LogVectorOutput(desired, builder, log_period)
    for source, name in ((nullspace_torque, "nullspace_torque"), (nullspace_reference, "nullspace_reference")):
        if source is None:
            continue
        if not controller.HasInputPort(name):
            raise ValueError(f"{name}: the controller has no {name!r} input")
        _named_output(source, name, name)
        source = _add_source(builder, source, name)
        output = _named_output(source, name, name)
        builder.Connect(output, controller.GetInputPort(name))
        if source.HasInputPort(
            "estimated_state"
        ):  # a state feedback (e.g. null-space damping): what the controller measures
            builder.Connect(measured, source.GetInputPort("estimated_state"))
        loggers[name] = LogVectorOutput(output, builder, log_period)
    loggers.update(log_outputs(builder, controller, log_period, skip=("actuation",)))
    return ClosedLoop(
        builder.Build(),
        plant,
        controller,
        loggers,
        model,
        effort_limits=limits,
        damping=damping,
        rated_effort_limits=rated,
    )


def simulate(
    loop: ClosedLoop,
    q0,
    duration: float,
    *,
    v0=None,
    accuracy: float = 1e-8,
    speed_limit_factor: float | None = 3.0,
    replay_html: str | Path | None = None,
) -> dict[str, np.ndarray]:
    """Simulates ``loop`` from ``[q0; v0]`` for ``duration`` seconds and returns the logs as numpy arrays.

    The true plant is integrated by Drake's default error-controlled integrator at ``accuracy``. Keys:
    ``t`` (sample times), ``q``, ``v`` (samples x n), ``torque`` and every other logger by name (a
    one-column log as a 1-D array). Every logger samples at the same times; at ``t_k`` a logger sees the
    discrete state *before* the update at ``t_k``: the torque held over ``[t_k-1, t_k)``, the estimate
    ``a_hat[k]``. With ``replay_html``, the logged motion is written there as a self-contained Meshcat page
    (:func:`write_replay`); the replay is drawn after the run, so it cannot change the run's numbers.

    A failure inside the run raises ``RuntimeError`` naming the controller and the simulated time: a
    non-finite input or torque, an integrator that gives up, or a diverging run: a joint speed above
    ``speed_limit_factor`` times that joint's velocity limit in the model (joints without a finite limit
    are not checked; None disables the check), checked at the initial state, at the end of every
    ``SPEED_CHECK_STRIDE``-th integration step (the check costs more than the rest of the monitor call)
    and at the final state. Every run of the shipped experiments stays below 1x.

    Args:
        loop: the loop to run (a :class:`ClosedLoop`).
        q0: the initial positions, ``(n,)``.
        duration: the simulated time [s].
        v0: the initial velocities, ``(n,)`` (None: zero).
        accuracy: the integrator's target accuracy.
        speed_limit_factor: the divergence check's factor on the velocity limits (None: no check).
        replay_html: the path of a Meshcat replay to write, or None.

    Returns:
        the logs (keys above), plus ``saturated_samples`` per actuator.

    Raises:
        TypeError: if an argument is not numeric.
        ValueError: for a ``q0`` or ``v0`` of the wrong length, or a ``duration``, ``accuracy`` or
            ``speed_limit_factor`` not > 0.
        RuntimeError: if the run fails (a non-finite input or torque, an integrator that gives up, a joint
            speed above ``speed_limit_factor`` times its limit) or a log holds non-finite values.
    """
    n = loop.plant.num_positions()
    q0 = validation.vector(q0, n, "q0")
    v0 = np.zeros(n) if v0 is None else validation.vector(v0, n, "v0")
    duration = validation.positive_scalar(duration, "duration")
    accuracy = validation.positive_scalar(accuracy, "accuracy")

    simulator = Simulator(loop.diagram)
    simulator.get_mutable_integrator().set_target_accuracy(accuracy)
    context = simulator.get_mutable_context()
    torque_guard = (
        loop.controller.held_torque_guard(context) if isinstance(loop.controller, CompiledController) else None
    )
    speeding = None
    if speed_limit_factor is not None:
        factor = validation.positive_scalar(speed_limit_factor, "speed_limit_factor")
        plant = loop.plant
        bound = factor * plant.GetVelocityUpperLimits()
        plant_context = plant.GetMyContextFromRoot(context)  # the monitor sees this same root context

        def too_fast():
            """The divergence message if a joint is too fast now, else None."""
            speed = np.abs(plant.GetVelocities(plant_context))
            if not (speed > bound).any():
                return None
            joint = int(np.argmax(speed / bound))
            return (
                f"diverging run: joint {joint + 1} speed {speed[joint]:.3g} exceeds "
                f"{factor:g} x its velocity limit {bound[joint] / factor:.3g}"
            )

        speeding = too_fast

    failure = []  # the monitor's message, reported as it is (not inside the Simulator's own sentence)
    if speeding is not None or torque_guard is not None:
        succeeded, calls = EventStatus.Succeeded(), itertools.count()

        def monitor(root_context):
            message = None if torque_guard is None else torque_guard()
            if (
                message is None and speeding is not None and not next(calls) % SPEED_CHECK_STRIDE
            ):  # call 0: the initial state
                message = speeding()
            if message is None:
                return succeeded
            failure.append(message)
            return EventStatus.Failed(
                loop.diagram, message
            )  # (a Python Diagram subclass here crashes the Simulator's report)

        simulator.set_monitor(monitor)
    plant_context = loop.plant.GetMyMutableContextFromRoot(context)
    if loop.damping is not None:
        apply_damping(loop.plant, plant_context, loop.damping)
    loop.plant.SetPositionsAndVelocities(plant_context, np.concatenate([q0, v0]))
    try:
        simulator.AdvanceTo(duration)
        message = speeding() if speeding is not None else None  # the last steps may fall between checks
        if message is not None:
            raise RuntimeError(message)
    except RuntimeError as error:
        raise RuntimeError(
            f"{loop.controller.get_name()}: simulation failed at t = {context.get_time():.6g} s: {failure[0] if failure else error}"
        ) from error

    logs = read_logs(loop.loggers, context, n)
    if loop.rated_effort_limits is not None:  # samples at which each actuator's commanded torque exceeds its limit
        logs["saturated_samples"] = saturated_samples(logs["torque"], loop.rated_effort_limits)
    for name, values in logs.items():
        if not np.all(np.isfinite(values)):
            raise RuntimeError(f"{loop.controller.get_name()}: the log '{name}' holds non-finite values")
    if replay_html is not None:
        write_replay(loop.model, logs["t"], logs["q"], replay_html, payload=loop.payload)
    return logs
