"""A model into a MultibodyPlant: Drake's parser, the shaping an :class:`~acpp_drake.arms.specs.ArmSpec` asks
for (a welded base, locked joints, added actuators, reflected inertia), and the file's own effort limits.

In a URDF, ``drake:rotor_inertia`` and ``drake:gear_ratio`` count only inside ``<transmission><actuator>``
(under ``<joint>`` Drake ignores them: a warning names the joint and the line).
"""

from __future__ import annotations

import collections
import contextlib
import logging
import math
import re
import warnings
import xml.etree.ElementTree as ElementTree
import xml.parsers.expat
from pathlib import Path

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex

from acpp_drake.arms.specs import ArmSpec, ModelSource, arm_spec, model_file

__all__ = ["add_model", "rated_effort_limits"]


def _ignored_rotor_tags(path: Path) -> list[tuple[str, str, int]]:
    """``(joint, tag, line)`` of every ``drake:rotor_inertia`` / ``drake:gear_ratio`` placed directly under a
    URDF ``<joint>``, where Drake ignores them."""
    found, stack = [], []
    parser = xml.parsers.expat.ParserCreate()

    def start(tag, attributes):
        if tag in ("drake:rotor_inertia", "drake:gear_ratio") and stack and stack[-1][0] == "joint":
            found.append((stack[-1][1], tag, parser.CurrentLineNumber))
        stack.append((tag, attributes.get("name", "")))

    parser.StartElementHandler = start
    parser.EndElementHandler = lambda tag: stack.pop()
    parser.Parse(path.read_bytes(), True)
    return found


def _urdf_efforts(path: Path) -> dict[str, float]:
    """``{joint: <limit effort>}`` of a URDF (empty for SDFormat)."""
    if path.suffix.lower() != ".urdf":
        return {}
    efforts = {}
    for joint in ElementTree.parse(path).getroot().iter("joint"):
        limit = joint.find("limit")
        if limit is not None and limit.get("effort") is not None:
            efforts[joint.get("name")] = float(limit.get("effort"))
    return efforts


def add_model(plant: MultibodyPlant, model: ModelSource, text: str | None = None) -> None:
    """Adds ``model`` to ``plant`` (before ``Finalize``): the file (or its edited ``text``), shaped by its
    :class:`~acpp_drake.arms.specs.ArmSpec` if it has one; warns about rotor tags that Drake ignores.

    Args:
        plant: a plant not yet finalized.
        model: any model source (:data:`~acpp_drake.arms.specs.ModelSource`).
        text: the URDF text to parse in place of the file's, or None.

    Raises:
        ValueError: for a ``package://`` URI whose folder the spec does not give.
    """
    spec = arm_spec(model)
    path = model_file(model)
    parser = Parser(plant)
    for name, folder in spec.packages if spec is not None else ():
        parser.package_map().Add(name, folder)
    if path.suffix.lower() == ".urdf":
        for joint, tag, line in _ignored_rotor_tags(path):
            warnings.warn(
                f"{path}:{line}: {tag} under <joint name='{joint}'> is ignored by Drake (it counts only inside "
                "<transmission><actuator>): that joint's reflected inertia reads as 0",
                stacklevel=1,
            )
    with _collapsed_parser_warnings(path):
        try:
            if text is None:
                parser.AddModels(str(path))
            else:
                parser.AddModelsFromString(text, "urdf")
        except RuntimeError as error:
            missing = re.search(r"package://([^/'\"\s]+)", str(error))
            if missing is None or "package" not in str(error).lower():
                raise
            raise ValueError(
                f"model: {str(path)!r} refers to package://{missing.group(1)}/... and no folder is given for it; add "
                f"packages: {{{missing.group(1)}: <its folder>}} to the arm spec (load_arm(..., packages=...)). Drake said: {' '.join(str(error).split())}"
            ) from None
    if spec is not None:
        _shape(plant, spec, path)


_REPORTED_PARSER_WARNINGS: set[str] = set()


class _ParserWarnings(logging.Filter):
    """Keeps Drake's parser warnings of one parse instead of letting them through, one message per record."""

    def __init__(self):
        super().__init__()
        self.messages: list[str] = []

    def filter(self, record: logging.LogRecord) -> bool:
        if record.levelno == logging.WARNING:
            self.messages.append(record.getMessage())
            return False
        return True


@contextlib.contextmanager
def _collapsed_parser_warnings(path: Path):
    """Drake's parser warns once per element it ignores (56 lines for one arm, in every process that loads it):
    collapsed here into one line per file per process that counts what was ignored and why."""
    logger = logging.getLogger("drake")
    kept = _ParserWarnings()
    logger.addFilter(kept)
    try:
        yield
    finally:
        logger.removeFilter(kept)
    if kept.messages and str(path) not in _REPORTED_PARSER_WARNINGS:
        _REPORTED_PARSER_WARNINGS.add(str(path))
        counts = collections.Counter(re.sub(r"^.*?warning: ", "", message) for message in kept.messages)
        summary = "; ".join(f"{count} x {text.rstrip('.')}" for text, count in counts.most_common())
        logger.warning(
            f"{path}: Drake's parser ignored {len(kept.messages)} element(s) (once per file and process): {summary}"
        )


def _joint_pose(joint, value: float) -> RigidTransform:
    """``X_FM`` of a revolute or prismatic joint at ``value`` (raises for other joint types)."""
    if joint.type_name() == "revolute":
        return RigidTransform(AngleAxis(value, joint.revolute_axis()), np.zeros(3))
    if joint.type_name() == "prismatic":
        return RigidTransform(value * np.asarray(joint.translation_axis()))
    raise ValueError(
        f"arm_joints: joint {joint.name()!r} ({joint.type_name()}) cannot be welded here; list it in arm_joints"
    )


def _shape(plant: MultibodyPlant, spec: ArmSpec, path: Path) -> None:
    """Welds the base, drops constraints, welds every moving joint that is not an arm joint, adds the missing
    actuators."""
    if spec.base is not None:
        if not plant.HasBodyNamed(spec.base):
            names = [plant.get_body(BodyIndex(index)).name() for index in range(plant.num_bodies())]
            raise ValueError(f"base: {str(path)!r} has no body named {spec.base!r}; its bodies: {names}")
        body = plant.GetBodyByName(spec.base)
        held = [
            plant.get_joint(index)
            for index in plant.GetJointIndices()
            if plant.get_joint(index).child_body().index() == body.index()
        ]
        if held:
            raise ValueError(
                f"base: {spec.base!r} of {str(path)!r} is already attached by the file's joint {held[0].name()!r} "
                f"({held[0].type_name()} from {held[0].parent_body().name()!r}); leave base out"
            )
        plant.WeldFrames(plant.world_frame(), body.body_frame(), RigidTransform())
    if plant.num_constraints():  # e.g. a mimic finger joint: a continuous plant cannot hold it, and Drake
        # removes no joint while any constraint exists
        warnings.warn(
            f"model: dropped {plant.num_constraints()} constraint(s) of {str(path)!r} (mimic joints): the arm's plant is continuous",
            stacklevel=1,
        )
        for constraint in list(plant.GetConstraintIds()):
            plant.RemoveConstraint(constraint)
    moving = [
        plant.get_joint(index) for index in plant.GetJointIndices() if plant.get_joint(index).num_velocities() > 0
    ]
    if spec.arm_joints is not None:
        names = [joint.name() for joint in moving]
        unknown = [name for name in spec.arm_joints if name not in names]
        if unknown:
            raise ValueError(
                f"arm_joints: {unknown} are not moving joints of {str(path)!r}; its moving joints: {names}"
            )
        lock = dict(spec.lock)
        stray = [name for name in lock if name not in names or name in spec.arm_joints]
        if stray:
            raise ValueError(f"lock: {stray} are not joints to weld (moving joints outside arm_joints)")
        welded = [joint for joint in moving if joint.name() not in spec.arm_joints]
        moving = [joint for joint in moving if joint.name() in spec.arm_joints]  # before the others are removed
        for joint in welded:
            value = lock.get(joint.name(), 0.0)
            lower, upper = float(joint.position_lower_limits()[0]), float(joint.position_upper_limits()[0])
            if joint.name() in lock and not lower <= value <= upper:
                raise ValueError(
                    f"lock[{joint.name()!r}]: {value:g} is outside the joint's limits [{lower:g}, {upper:g}] in {str(path)!r}"
                )
            pose = _joint_pose(joint, value)
            for index in list(plant.GetJointActuatorIndices()):
                if plant.get_joint_actuator(index).joint().index() == joint.index():
                    plant.RemoveJointActuator(plant.get_joint_actuator(index))
            parent, child = joint.frame_on_parent(), joint.frame_on_child()
            plant.RemoveJoint(joint)
            plant.WeldFrames(parent, child, pose)
    actuated = {plant.get_joint_actuator(index).joint().index() for index in plant.GetJointActuatorIndices()}
    efforts = _urdf_efforts(path)
    for joint in moving:
        if joint.index() not in actuated:
            plant.AddJointActuator(f"{joint.name()}_actuator", joint, efforts.get(joint.name(), math.inf))
    missing = [name for name, _ in spec.reflected_inertia if name not in {joint.name() for joint in moving}]
    if missing:
        raise ValueError(f"reflected_inertia: {missing} are not arm joints of {str(path)!r}")


def rated_effort_limits(model: ModelSource) -> np.ndarray:
    """The effort limit [N m] of every actuator that the model file declares (``<limit effort>``), in actuator
    order; ``inf`` where it declares none. The true plants do not apply them (:func:`add_true_plant`).

    Args:
        model: any model source (:data:`ModelSource`).

    Returns:
        the limits [N m], one per actuator.

    Raises:
        TypeError: as :func:`model_file`.
        ValueError: as :func:`model_file`.
    """
    plant = MultibodyPlant(0.0)
    add_model(plant, model)
    plant.Finalize()
    return np.array([plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()])
