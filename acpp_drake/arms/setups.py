"""Set-ups derived from a model: what an experiment needs of an arm when the user gives only the arm.

Every experiment program takes ``model:`` (a shipped name, a URDF/SDFormat path or a YAML arm spec, see
:mod:`acpp_drake.arms`). Its keys that depend on the arm (start, target, trajectory centre, initial
estimates, end-effector frame, task rows, circle) default to ``null``, which means "derived from the model
by the rules here"; the shipped configs state the papers' values explicitly. The rules, each stated once:

- **joint range**: the file's position limits; a joint without finite limits counts as ``[-pi, pi]``
  (:func:`joint_ranges`);
- **set-point**: ``q_d = c + f (u - l)`` with ``c`` the range centres and ``f = 0.1`` (:data:`STEP_FRACTION`),
  away from the centre, which for arms whose zero is a stretched-out posture is a kinematic singularity; and
  ``q0 = q_d - min(2 f (u - l), d_max)``: a step of a fifth of each joint's range, at most ``d_max = 0.5``
  rad (:data:`STEP_LIMIT`), towards the centre (:func:`set_point`). The cap: on a 7-joint arm with +-2 pi
  limits a fifth of the range is a 2.51 rad step on every joint, which saturated the shoulders and left
  the light wrist links 1-4 mrad off after 120 s (their gravity error decays at about
  ``Y_g Gamma Y_g^T / K_v``, ~0.01 /s); capped at 0.5 rad every draw of the same study settled (0.75 rad:
  6 and 5 of 8, 1 rad: 6 and 2 of 8);
- **working posture**: ``q_d`` of the set-point, the centre of sinusoids and the seed of task-space
  postures (:func:`working_posture`);
- **initial rotor estimates**: ``beta + 0.1 diag M(q0)``, a tenth of the link inertia each joint sees at
  the start, strictly above ``beta`` (inside the projection's set, where the sampled map is differentiable:
  an estimate at ``beta`` is the projection's kink); it does not look at the true reflected inertia, which
  is what the laws are to find (:func:`initial_rotor_estimate`);
- **end effector**: the origin of the body farthest from the world in joints (the tip of the longest
  chain) (:func:`tip_body`); a payload goes on :func:`acpp_drake.arms.plants.payload_body`;
- **task rows**: the position rows of the tip's Jacobian that are not zero at the working posture (2 for
  a planar arm), at most ``n`` (``n - 1`` for Tee & Yan's law), the largest first (:func:`task_rows`);
- **null-space torque** (Tee & Yan's experiment): amplitudes ``1e-3`` x the effort limits (the paper's
  0.1 N m on the planar arm's 100 N m), phases ``0, pi/2, pi/2, ...`` (:func:`nullspace_torque`);
- **circle**: through the tip at the working posture, radius :data:`CIRCLE_RADIUS_FRACTION` of the tip's
  distance from the first joint, in the plane of the two best-manipulable task directions (the leading
  left singular vectors of the task Jacobian there) (:func:`circle_through_tip`).
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, JacobianWrtVariable

from acpp_drake import validation
from acpp_drake.arms.parsing import rated_effort_limits
from acpp_drake.arms.plants import make_control_plant

__all__ = [
    "CIRCLE_RADIUS_FRACTION",
    "ESTIMATE_FRACTION",
    "STEP_FRACTION",
    "STEP_LIMIT",
    "check_circle",
    "circle_through_tip",
    "complete_circle",
    "initial_rotor_estimate",
    "joint_ranges",
    "nullspace_torque",
    "set_point",
    "task_rows",
    "tip_body",
    "working_posture",
]

STEP_FRACTION = 0.1
STEP_LIMIT = 0.5
ESTIMATE_FRACTION = 0.1
CIRCLE_RADIUS_FRACTION = 0.05


def _plant(model) -> MultibodyPlant:
    return model if isinstance(model, MultibodyPlant) else make_control_plant(model)


def joint_ranges(model) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)``: the position limits of every position, ``[-pi, pi]`` where a limit is not finite.

    Args:
        model: a model source (:data:`~acpp_drake.arms.specs.ModelSource`) or a finalized plant (for a model source, its
            control plant).

    Returns:
        ``(lower, upper)`` [rad or m], one entry per position each.
    """
    plant = _plant(model)
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    unlimited = ~(np.isfinite(lower) & np.isfinite(upper))
    return np.where(unlimited, -np.pi, lower), np.where(unlimited, np.pi, upper)


def set_point(
    model, fraction: float = STEP_FRACTION, largest_step: float = STEP_LIMIT
) -> tuple[np.ndarray, np.ndarray]:
    """``(q0, q_d)``: ``q_d = c + fraction (u - l)`` about the range centres ``c``, ``q0 = q_d - min(2 fraction
    (u - l), largest_step)``.

    Args:
        model: a model source (:data:`~acpp_drake.arms.specs.ModelSource`) or a finalized plant.
        fraction: ``f``, the target's offset from the centre as a fraction of each joint's range.
        largest_step: ``d_max`` [rad or m], the largest step of any joint (> 0).

    Returns:
        ``(q0, q_d)``, one entry per position each.

    Raises:
        ValueError: for a ``largest_step`` that is not > 0.
    """
    largest_step = validation.positive_scalar(largest_step, "largest_step")
    lower, upper = joint_ranges(model)
    q_d = (lower + upper) / 2 + fraction * (upper - lower)
    return q_d - np.minimum(2 * fraction * (upper - lower), largest_step), q_d


def working_posture(model) -> np.ndarray:
    """The set-point's target ``q_d``: a posture away from the range centres.

    Args:
        model: a model source (:data:`~acpp_drake.arms.specs.ModelSource`) or a finalized plant.

    Returns:
        ``q_d`` of :func:`set_point`.
    """
    return set_point(model)[1]


def initial_rotor_estimate(model, q, beta: float, fraction: float = ESTIMATE_FRACTION) -> np.ndarray:
    """``beta + fraction diag M(q)`` with ``M`` the links' mass matrix (no rotor inertia) at ``q``.

    Args:
        model: a model source (:data:`~acpp_drake.arms.specs.ModelSource`) or a finalized plant (a plant's own
            reflected inertia, if any, is in its ``M``).
        q: the posture (the start, ``q0``).
        beta: the projection's lower bound [kg m^2].
        fraction: the share of ``diag M(q)``.

    Returns:
        the estimates [kg m^2], one per velocity.
    """
    plant = _plant(model)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.asarray(q, dtype=float))
    return float(beta) + fraction * np.diag(plant.CalcMassMatrix(context))


def _depths(plant: MultibodyPlant) -> dict[str, tuple[int, int]]:
    """Per body name: (joints between it and the world, body index)."""
    parent = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        parent[int(joint.child_body().index())] = int(joint.parent_body().index())
    depths = {}
    for child in parent:
        depth, body = 0, child
        while body in parent:
            depth, body = depth + 1, parent[body]
        depths[plant.get_body(BodyIndex(child)).name()] = (depth, child)
    return depths


def tip_body(model) -> str:
    """The name of the body farthest from the world in joints (the later one in the file on a tie).

    Args:
        model: a model source (:data:`~acpp_drake.arms.specs.ModelSource`) or a finalized plant.

    Returns:
        the body's name.
    """
    depths = _depths(_plant(model))
    return max(depths, key=depths.get)


def _tip_jacobian(plant: MultibodyPlant, frame: str, q) -> tuple[np.ndarray, np.ndarray]:
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.asarray(q, dtype=float))
    body = plant.GetFrameByName(frame)
    world = plant.world_frame()
    J = plant.CalcJacobianTranslationalVelocity(context, JacobianWrtVariable.kV, body, np.zeros(3), world, world)
    return J, plant.CalcPointsPositions(context, body, np.zeros(3), world)[:, 0]


def task_rows(model, frame: str | None = None, q=None, most: int | None = None) -> tuple[int, ...]:
    """The world position rows (0 x, 1 y, 2 z) the tip can move along at the working posture, at most
    ``most`` (default ``n``): the ones of the largest Jacobian rows where there are more.

    Args:
        model: a model source (:data:`~acpp_drake.arms.specs.ModelSource`) or a finalized plant.
        frame: the task frame's name (None: :func:`tip_body`).
        q: the posture (None: :func:`working_posture`).
        most: the largest number of rows (None: the number of velocities).

    Returns:
        the rows, increasing.

    Raises:
        ValueError: if fewer than 2 rows move.
    """
    plant = _plant(model)
    frame = tip_body(plant) if frame is None else frame
    q = working_posture(plant) if q is None else q
    most = plant.num_velocities() if most is None else most
    J, _ = _tip_jacobian(plant, frame, q)
    norms = np.linalg.norm(J, axis=1)
    moving = [row for row in range(3) if norms[row] > 1e-9 * max(norms.max(), 1e-300)]
    if len(moving) > most:
        moving = sorted(sorted(moving, key=lambda row: -norms[row])[:most])
    if len(moving) < 2:
        raise ValueError(
            f"frame: the tip {frame!r} moves along {len(moving)} world axis at the working posture; a circle needs 2"
        )
    return tuple(moving)


def circle_through_tip(model, frame: str | None = None, rows=None, q=None) -> dict:
    """``dict(center, radius, axes)`` of a circle through the tip's position at ``q`` (default: the working
    posture): ``x_d(0)`` is that position; ``axes`` is None in the plane (2 rows).

    Args:
        model: a model source (:data:`~acpp_drake.arms.specs.ModelSource`) or a finalized plant.
        frame: the task frame's name (None: :func:`tip_body`).
        rows: the task rows (None: :func:`task_rows`).
        q: the posture (None: :func:`working_posture`).

    Returns:
        ``center`` [m] (a tuple), ``radius`` [m] and ``axes`` (two tuples, or None), for
        :class:`~acpp_drake.trajectories.CircleTaskTrajectory`.

    Raises:
        ValueError: as :func:`task_rows`, when ``rows`` is None.
    """
    plant = _plant(model)
    frame = tip_body(plant) if frame is None else frame
    q = working_posture(plant) if q is None else np.asarray(q, dtype=float)
    rows = task_rows(plant, frame, q) if rows is None else tuple(rows)
    J, tip = _tip_jacobian(plant, frame, q)
    first_joint = next(plant.get_joint(i) for i in plant.GetJointIndices() if plant.get_joint(i).num_velocities() > 0)
    base = first_joint.frame_on_parent().CalcPoseInWorld(plant.CreateDefaultContext()).translation()
    radius = CIRCLE_RADIUS_FRACTION * max(float(np.linalg.norm((tip - base)[list(rows)])), 1e-3)
    point = tip[list(rows)]
    if len(rows) == 2:
        return dict(center=tuple(float(x) for x in point - radius * np.array([1.0, 0.0])), radius=radius, axes=None)
    U, _, _ = np.linalg.svd(J[list(rows)])
    u, v = U[:, 0], U[:, 1]
    circle = dict(
        center=tuple(float(x) for x in point - radius * u),
        radius=radius,
        axes=(tuple(float(x) for x in u), tuple(float(x) for x in v)),
    )
    check_circle(plant, frame, rows, q, circle, base)
    return circle


def check_circle(plant: MultibodyPlant, frame: str, rows, q, circle: dict, base) -> None:
    """Refuses a derived 3-D circle that the arm cannot follow: a circle with a point at or below the base
    (``z`` of the first joint's frame, when ``z`` is a task row), or one whose points the tip cannot reach within
    the joint limits (inverse kinematics by continuation from ``q``, 16 points round the circle:
    :func:`~acpp_drake.adaptation.task_kinematics.posture_reaching`).

    Args:
        plant: the finalized plant.
        frame: the task frame's name.
        rows: the task rows (3).
        q: the posture the circle starts from [rad].
        circle: ``center``, ``radius``, ``axes`` (:func:`circle_through_tip`).
        base: the base's position in the world [m].

    Raises:
        ValueError: naming ``circle``, with the point and what to give instead.
    """
    from acpp_drake.adaptation.task_kinematics import TaskKinematics, posture_reaching

    rows = list(rows)
    center, radius = np.asarray(circle["center"]), circle["radius"]
    u, v = (np.asarray(axis) for axis in circle["axes"])
    angles = np.linspace(0.0, 2 * np.pi, 17)[:-1]
    points = center + radius * (np.cos(angles)[:, None] * u + np.sin(angles)[:, None] * v)
    if 2 in rows:
        lowest = float(points[:, rows.index(2)].min())
        if lowest <= base[2]:
            raise ValueError(
                f"circle: the derived circle reaches z = {lowest:.3g} m, at or below the base (z = {base[2]:.3g} m): the working posture "
                "puts the tip there; give center, radius and axes, or a posture q_d whose tip is above the base"
            )
    kinematics = TaskKinematics(plant, frame, rows, backend="drake")
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    posture = np.asarray(q, dtype=float)
    for k, point in enumerate(points):
        try:
            posture = posture_reaching(kinematics, point, posture)
        except ValueError:
            posture = None
        if posture is None or np.any(posture < lower - 1e-9) or np.any(posture > upper + 1e-9):
            raise ValueError(
                f"circle: the tip cannot reach point {k} of the derived circle ({np.round(point, 4).tolist()} m) within the joint limits "
                f"from the working posture; give center, radius and axes, or another posture"
            )


def nullspace_torque(model) -> dict:
    """``dict(amplitudes, phases)`` of a null-space test torque: ``1e-3`` x the effort limits, ``0, pi/2, ...``.

    Args:
        model: a model source (:data:`~acpp_drake.arms.specs.ModelSource`) or a finalized plant (its actuators'
            limits).

    Returns:
        ``amplitudes`` [N m] and ``phases`` [rad], tuples with one entry per actuator, for
        :class:`~acpp_drake.trajectories.SinusoidalTorque`.

    Raises:
        ValueError: if an actuator has no finite, positive effort limit (the amplitudes are scaled by them), or
            as :func:`~acpp_drake.arms.parsing.rated_effort_limits` for a bad model source.
    """
    if isinstance(model, MultibodyPlant):
        plant = validation.finalized_plant(model)
        limits = np.array([plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()])
    else:
        limits = rated_effort_limits(model)
    if not np.all(np.isfinite(limits) & (limits > 0)):
        raise ValueError(
            f"model: nullspace_torque scales its amplitudes by the effort limits, and actuators {np.flatnonzero(~(np.isfinite(limits) & (limits > 0))).tolist()} "
            f"have none (limits {limits.tolist()} N m): declare <limit effort=...> in the file"
        )
    return dict(
        amplitudes=tuple(float(x) for x in 1e-3 * limits),
        phases=tuple(0.0 if j == 0 else np.pi / 2 for j in range(limits.size)),
    )


def complete_circle(
    model, frame: str, rows, q, center=None, radius=None, axes=None, keys=("center", "radius")
) -> tuple:
    """``(center, radius, axes)``: the given ones, with :func:`circle_through_tip` filling a null ``center``
    (and a null ``radius`` or ``axes`` with it); a null ``radius`` with a given ``center`` raises ValueError
    naming ``keys[1]``.

    Args:
        model: a model source (:data:`~acpp_drake.arms.specs.ModelSource`) or a finalized plant.
        frame: the task frame's name.
        rows: the task rows (None: :func:`task_rows`).
        q: the posture the circle goes through (None: :func:`working_posture`).
        center: the circle's centre [m], or None (derived).
        radius: its radius [m], or None (derived with a null ``center``).
        axes: its plane's two orthonormal vectors, or None.
        keys: the config keys of ``center`` and ``radius``, for the error message.

    Returns:
        ``(center, radius, axes)``.

    Raises:
        ValueError: if ``radius`` is None while ``center`` is given, or as :func:`circle_through_tip`.
    """
    if center is None:
        circle = circle_through_tip(model, frame, rows, q)
        center = list(circle["center"])
        radius = circle["radius"] if radius is None else radius
        if axes is None and circle["axes"] is not None:
            axes = [list(axis) for axis in circle["axes"]]
    if radius is None:
        raise ValueError(f"{keys[1]}: give the circle's radius with its {keys[0]}")
    return center, radius, axes
