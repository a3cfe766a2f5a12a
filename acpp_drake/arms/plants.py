"""The shipped robot models and the two plants built from each: the *true* plant and the *control* plant.

One URDF serves both. The true plant is what the simulator integrates: links plus the reflected rotor
inertia ``eta_i r_i^2`` that Drake adds to the mass-matrix diagonal from ``drake:rotor_inertia`` and
``drake:gear_ratio``. The control plant is the controller's model: the same links with the reflected
inertia set to zero (the paper's nominal model, eq 1) or to a given estimate.

The true reflected inertia of the LBR4+ is not given by the ACPP paper (ERRATA A3, ``docs/ERRATA.md``).
The default is the Ott 2008 set that Drake ships for the iiwa7 (``ACTUATOR_SETS["lbr4p"]["ott2008"]``, the
URDF's own values); ``actuator_set`` selects the alternative iiwa14 estimate and ``reflected_inertia_scale``
scales whichever set is chosen. Every sourced value is in :data:`ACTUATOR_SETS` with its source.

Your own arm: every function here takes the path of a URDF/SDFormat file in place of a shipped model's
name. Its true plant's reflected inertia is the file's own (:func:`file_reflected_inertia`); in a URDF,
``drake:rotor_inertia`` and ``drake:gear_ratio`` count only inside ``<transmission><actuator>`` (under
``<joint>`` Drake ignores them: a warning names the joint and the line).

A description as it comes from its makers (a floating base, fingers, joints without actuators, no rotor
inertia, ``package://`` meshes) becomes an arm with :func:`load_arm` (or a YAML spec file with the same keys,
:func:`read_arm_spec`): the :class:`ArmSpec` it returns is a model like any other, for the true and the
control plant alike.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ElementTree
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import BodyIndex, RotationalInertia, SpatialInertia
from pydrake.systems.framework import DiagramBuilder

from acpp_drake import validation
from acpp_drake.arms.parsing import add_model
from acpp_drake.arms.specs import (
    ACTUATOR_SETS,
    DEFAULT_ACTUATOR_SET,
    ArmSpec,
    ModelSource,
    arm_spec,
    check_packages,
    make_arm_spec,
    model_file,
)

__all__ = [
    "CAMERA_POSES",
    "Payload",
    "add_true_plant",
    "file_reflected_inertia",
    "joint_names",
    "load_arm",
    "make_control_plant",
    "make_true_plant",
    "payload_body",
    "plant_reflected_inertia",
    "true_reflected_inertia",
]
# Meshcat camera (position, target) in world coordinates [m] that frames each shipped arm (checked on
# screenshots of the replays; a camera straight above its target is degenerate for Meshcat, hence the tilt).
CAMERA_POSES = {"lbr4p": ((0.65, -0.85, 0.8), (0.05, 0.0, 0.5)), "planar3": ((0.0, 0.0, 3.6), (0.0, 1.2, 0.0))}


@dataclass(frozen=True)
class Payload:
    """A rigid payload welded to a body of the true plant (an unknown the controller's model lacks).

    ``mass`` [kg], ``center_of_mass`` [m] in the frame of ``body`` (default: the model's last body with a
    mass, so that a massless tool frame welded after it does not take it),
    ``inertia`` the principal moments [kg m^2] about its centre of mass along that frame's axes (default: a
    solid sphere of radius ``radius``, ``2/5 m r^2``); ``radius`` also sizes its visual sphere. Its body,
    ``"payload"``, has its frame at ``body``'s origin, so its 10 inertial parameters
    (:mod:`acpp_drake.adaptation`) add to ``body``'s.

    Args:
        mass: the payload's mass [kg] (> 0).
        center_of_mass: its centre of mass [m] in the frame of ``body``.
        inertia: its principal moments [kg m^2] about its centre of mass along that frame's axes, or None (a
            solid sphere of radius ``radius``, ``2/5 m r^2``).
        body: the body it is welded to, or None (the model's last body with a mass).
        radius: the radius [m] of the default solid sphere and of the visual sphere (> 0; default 0.05).

    The values are checked where it is used (:meth:`spatial_inertia`).
    """

    mass: float
    center_of_mass: tuple[float, float, float]
    inertia: tuple[float, float, float] | None = None
    body: str | None = None
    radius: float = 0.05

    def spatial_inertia(self) -> SpatialInertia:
        """About the payload's frame origin (``body``'s origin), expressed in ``body``'s frame."""
        mass = validation.positive_scalar(self.mass, "payload.mass")
        com = validation.vector(self.center_of_mass, 3, "payload.center_of_mass")
        radius = validation.positive_scalar(self.radius, "payload.radius")
        moments = (
            np.full(3, 0.4 * mass * radius**2)
            if self.inertia is None
            else validation.vector(self.inertia, 3, "payload.inertia")
        )
        if np.any(moments < 0) or np.any(2 * moments.max() > moments.sum() * (1 + 1e-12)):
            raise ValueError(
                f"payload.inertia: principal moments must be >= 0 and satisfy the triangle inequality, got {moments.tolist()}"
            )
        return SpatialInertia.MakeFromCentralInertia(mass, com, RotationalInertia(*moments))


def joint_names(plant: MultibodyPlant) -> tuple[str, ...]:
    """The names of a finalized plant's generalized velocities, in velocity order: each one-velocity joint's
    name (``name[k]`` for the velocities of a joint with several).

    Args:
        plant: the finalized plant.

    Returns:
        one name per velocity.
    """
    names = [""] * plant.num_velocities()
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        for k in range(joint.num_velocities()):
            names[joint.velocity_start() + k] = joint.name() if joint.num_velocities() == 1 else f"{joint.name()}[{k}]"
    return tuple(names)


def payload_body(plant: MultibodyPlant) -> str:
    """The body a :class:`Payload` is welded to by default: the child body of the last joint with a velocity (in
    velocity order; before ``Finalize``, the last joint that is not a weld: the arm's flange) when it has a positive mass; otherwise the last body (in Drake's body
    order, the order of :class:`~acpp_drake.adaptation.regressor.InertialRegressor`'s parameters) with a positive mass; the
    last body when none has one. (The last body with a mass alone put a payload on a gripper's finger tip.)

    Args:
        plant: the plant (finalized or not).

    Returns:
        the body's name.
    """
    if plant.is_finalized():
        moving = sorted(
            (plant.get_joint(i) for i in plant.GetJointIndices() if plant.get_joint(i).num_velocities() > 0),
            key=lambda j: j.velocity_start(),
        )
    else:  # before Finalize a joint has no velocities yet: its kind and declaration order instead
        moving = [plant.get_joint(i) for i in plant.GetJointIndices() if plant.get_joint(i).type_name() != "weld"]
    if moving:
        flange = moving[-1].child_body()
        if flange.default_mass() > 0:
            return flange.name()
    massive = [i for i in range(1, plant.num_bodies()) if plant.get_body(BodyIndex(i)).default_mass() > 0]
    return plant.get_body(BodyIndex(massive[-1] if massive else plant.num_bodies() - 1)).name()


def _add_payload(plant: MultibodyPlant, payload: Payload) -> None:
    """Welds ``payload`` to its body (before ``Finalize``), with a visual sphere if the plant has geometry."""
    if not isinstance(payload, Payload):
        raise TypeError(f"payload: expected a models.Payload, got {type(payload).__name__}")
    name = payload_body(plant) if payload.body is None else payload.body
    if not plant.HasBodyNamed(name):
        raise ValueError(f"payload: the model has no body named {name!r}")
    parent = plant.GetBodyByName(name)
    body = plant.AddRigidBody("payload", parent.model_instance(), payload.spatial_inertia())
    plant.WeldFrames(parent.body_frame(), body.body_frame(), RigidTransform())
    if plant.geometry_source_is_registered():
        X = RigidTransform(np.asarray(payload.center_of_mass, dtype=float))
        plant.RegisterVisualGeometry(body, X, Sphere(payload.radius), "payload_visual", np.array([0.85, 0.1, 0.1, 1.0]))


def load_arm(
    file: str | Path,
    *,
    base: str | None = None,
    arm_joints: Sequence[str] | None = None,
    lock: Mapping[str, float] | None = None,
    reflected_inertia: Mapping[str, float] | Sequence[float] | None = None,
    rotor_inertia: Mapping[str, float] | Sequence[float] | None = None,
    gear_ratio: Mapping[str, float] | Sequence[float] | None = None,
    packages: Mapping[str, str | Path] | None = None,
) -> ArmSpec:
    """A robot description as it comes (e.g. ``example-robot-data``'s Panda, UR5, Z1, Kinova), as an arm.

    Welds ``base`` to the world; keeps ``arm_joints`` and welds every other moving joint at its ``lock``
    value (default 0; revolute and prismatic joints: Drake's ``RemoveJoint`` + ``WeldFrames`` before
    ``Finalize``); adds an actuator with the URDF's ``<limit effort>`` to each kept joint that has none; sets
    the reflected inertia from ``reflected_inertia`` or ``rotor_inertia`` x ``gear_ratio``^2 (each a mapping
    by joint name, or a sequence in the order of ``arm_joints``, or of the joints when ``arm_joints`` is
    None); resolves ``package://`` URIs from ``packages`` (name -> folder). The result is a model for every
    function that takes one (the true and the control plant are built from the same spec); it is checked
    here by building the control plant once.

    Args:
        file: the URDF/SDFormat file.
        base: the body to weld to the world, or None.
        arm_joints: the joints that stay, or None (every joint stays).
        lock: values of the welded joints [rad or m].
        reflected_inertia: per kept joint [kg m^2] (>= 0).
        rotor_inertia: ``eta`` per kept joint [kg m^2], with ``gear_ratio`` the alternative to
            ``reflected_inertia`` (both or neither).
        gear_ratio: ``r`` per kept joint, with ``rotor_inertia`` (both or neither).
        packages: package name -> folder.

    Returns:
        The :class:`ArmSpec`.

    Raises:
        ValueError: naming the argument, for an unknown body or joint, a joint that cannot be welded, values
            of the wrong size or sign.

    Example:
        A description with its own reflected inertia, by joint name (the shipped LBR4+ file stands in for
        one from its makers):

        >>> from acpp_drake import arms
        >>> spec = arms.load_arm(arms.model_file("lbr4p"), reflected_inertia={"lbr4p_joint_1": 0.5})
        >>> arms.true_reflected_inertia(spec).tolist()
        [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        >>> arms.make_control_plant(spec).num_velocities()
        7
    """
    spec = make_arm_spec(
        file=str(file),
        base=base,
        arm_joints=arm_joints,
        lock=lock,
        reflected_inertia=reflected_inertia,
        rotor_inertia=rotor_inertia,
        gear_ratio=gear_ratio,
        packages=packages,
    )
    check_packages(spec)
    make_control_plant(spec)  # every check that needs the parsed model
    return spec


def file_reflected_inertia(model: ModelSource) -> np.ndarray:
    """The reflected inertia ``rotor_inertia * gear_ratio^2`` [kg m^2] that a model file declares, in joint
    (generalized-velocity) order, whatever order its actuators are declared in; zero for a joint whose
    actuator declares none. Drake reads both values only inside ``<transmission><actuator>`` of a URDF
    (``drake:rotor_inertia``, ``drake:gear_ratio``; under ``<joint>`` they are silently ignored) and from
    ``<drake:rotor_inertia>`` / ``<drake:gear_ratio>`` of an SDFormat joint.

    Args:
        model: a model file's path, a shipped model's name or an :class:`ArmSpec`.

    Returns:
        the reflected inertia per generalized velocity [kg m^2].

    Raises:
        TypeError: as :func:`model_file`.
        ValueError: as :func:`model_file`.
    """
    plant = MultibodyPlant(0.0)
    _load(plant, model, None)
    values = plant_reflected_inertia(plant)
    actuated = {plant.get_joint_actuator(index).joint().index() for index in plant.GetJointActuatorIndices()}
    bare = [
        plant.get_joint(index).name()
        for index in plant.GetJointIndices()
        if plant.get_joint(index).num_velocities() > 0 and plant.get_joint(index).index() not in actuated
    ]
    if bare:
        warnings.warn(
            f"model: {str(model)!r} has joints without an actuator {bare}: their reflected inertia reads as 0 (load_arm adds actuators)",
            stacklevel=2,
        )
    return values


def plant_reflected_inertia(plant: MultibodyPlant) -> np.ndarray:
    """The reflected rotor inertia that ``CalcMassMatrix`` of a finalized ``plant`` adds to its diagonal
    (the actuators' defaults), per generalized velocity.

    Args:
        plant: a finalized plant.

    Returns:
        the reflected inertia per generalized velocity [kg m^2] (0 where no actuator declares one).
    """
    values = np.zeros(plant.num_velocities())
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        values[actuator.joint().velocity_start()] += actuator.default_reflected_inertia()
    return values


def _check_scale(scale):
    """A finite scale >= 0: a number, or one per joint (a tuple or array)."""
    if isinstance(scale, (tuple, list, np.ndarray)):
        values = np.asarray(scale, dtype=float)
        if values.ndim != 1 or not np.all(np.isfinite(values)) or np.any(values < 0):
            raise ValueError(f"reflected_inertia_scale: every entry must be a finite number >= 0, got {list(scale)!r}")
        return values
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not np.isfinite(scale) or scale < 0:
        raise ValueError(f"reflected_inertia_scale: must be a finite number >= 0, got {scale!r}")
    return float(scale)


def true_reflected_inertia(
    model: ModelSource = "lbr4p", actuator_set: str | None = None, scale: float = 1.0
) -> np.ndarray:
    """The diagonal of the true ``M_m`` [kg m^2], ``scale * eta_i r_i^2``, in joint order.

    For a shipped model the values come from ``actuator_set`` (default: the model's default set, see
    :data:`ACTUATOR_SETS`); for a model file given by path, from the file itself
    (:func:`file_reflected_inertia`), and ``actuator_set`` must be None.

    Args:
        model: any model source (:data:`ModelSource`).
        actuator_set: a key of ``ACTUATOR_SETS[model]`` for a shipped model, or None: the model's default set
            (for a model file, whose values come from the file, it must be None).
        scale: a finite factor >= 0, a number or one per joint.

    Returns:
        the reflected inertia per joint [kg m^2].

    Raises:
        ValueError: for a bad ``scale``, an unknown ``actuator_set``, or one given for a model file.
    """
    scale = _check_scale(scale)
    sets = ACTUATOR_SETS.get(str(model)) if isinstance(model, str) else None
    if sets is None:
        if actuator_set is not None:
            raise ValueError(
                f"actuator_set: named actuator sets exist only for the shipped models {sorted(ACTUATOR_SETS)}; "
                f"a model file ({str(model)!r}) carries its own rotor inertias and gear ratios: leave actuator_set=None"
            )
        return scale * file_reflected_inertia(model)
    name = DEFAULT_ACTUATOR_SET[str(model)] if actuator_set is None else actuator_set
    if name not in sets:
        raise ValueError(f"actuator_set: expected one of {sorted(sets)} for {model!r}, got {name!r}")
    return scale * sets[name].reflected_inertia


def _urdf_text(path: Path, mass_scale: float = 1.0, inertia_scale: float = 1.0, collisions: bool = True) -> str:
    """The URDF text of ``path`` with every link mass and rotational inertia (about the CoM) scaled, without
    its ``<collision>`` elements unless ``collisions``, a material defined twice differently renamed, and every
    relative mesh ``filename`` made absolute (the text is parsed from a string, which has no folder)."""
    root = ElementTree.parse(path).getroot()
    for inertial in root.iter("inertial"):
        mass = inertial.find("mass")
        mass.set("value", repr(float(mass.get("value")) * mass_scale))
        inertia = inertial.find("inertia")
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            inertia.set(key, repr(float(inertia.get(key, "0")) * inertia_scale))
    if not collisions:
        for link in root.iter("link"):
            for collision in link.findall("collision"):
                link.remove(collision)
    defined = {}  # a material name defined twice, differently (Kinova's URDF): Drake refuses, so the later is renamed
    for material in root.iter("material"):
        name, body = material.get("name"), ElementTree.tostring(material)
        if name is None or not len(material):
            continue
        if defined.setdefault(name, body) != body:
            material.set("name", f"{name}_{sum(key.startswith(name) for key in defined)}")
            defined[material.get("name")] = body
    for element in root.iter():
        filename = element.get("filename")
        if filename is not None and "://" not in filename and not Path(filename).is_absolute():
            element.set("filename", str(path.resolve().parent / filename))
    return ElementTree.tostring(root, encoding="unicode")


def _load(
    plant: MultibodyPlant,
    model: ModelSource,
    reflected_inertia,
    mass_scale: float = 1.0,
    inertia_scale: float = 1.0,
    payload: Payload | None = None,
    keep_effort_limits: bool = True,
):
    """Parses the model into ``plant``, finalizes it, and sets every actuator's default reflected inertia.

    ``keep_effort_limits=False`` removes the file's effort limits before ``Finalize``: Drake 1.51's
    MultibodyPlant clamps actuation at them in every mode, continuous included, so a true plant that keeps
    them is limited whatever the caller wants (the true plants here never clamp: limits are the explicit
    ``Saturation`` of :class:`~acpp_drake.arms.effects.PlantEffects`).

    ``reflected_inertia`` is None (keep the file's values), a scalar for every actuator, or one value per
    generalized velocity (joint order, whatever order the actuators were declared in). ``mass_scale`` and
    ``inertia_scale`` multiply every link's mass and rotational inertia (URDF files only).
    """
    path = model_file(model)
    mass_scale = validation.positive_scalar(mass_scale, "mass_scale")
    inertia_scale = validation.positive_scalar(inertia_scale, "inertia_scale")
    # A described arm (ArmSpec) has no collision geometry: the library's arms never touch anything, and the
    # meshes robots ship for it (e.g. Collada) are often ones Drake cannot make convex hulls of.
    spec = arm_spec(model)
    urdf = path.suffix.lower() == ".urdf"
    if mass_scale == 1.0 and inertia_scale == 1.0 and not (spec is not None and urdf):
        add_model(plant, model)
    elif urdf:
        add_model(plant, model, _urdf_text(path, mass_scale, inertia_scale, collisions=spec is None))
    else:
        raise ValueError("mass_scale: scaling the inertial parameters needs a URDF model")
    if payload is not None:
        _add_payload(plant, payload)
    if not keep_effort_limits:
        plant.RemoveAllJointActuatorEffortLimits()
    plant.Finalize()
    floating = sorted(plant.get_body(index).name() for index in plant.GetFloatingBaseBodies())
    if floating:
        raise ValueError(
            f"model: {str(path)!r} has a floating base ({floating[0]!r} is free: 7 positions, 6 velocities, no actuator), so it is "
            f"not a fixed-base arm; weld it to the world: models.load_arm(file, base={floating[0]!r}) or base: {floating[0]} in an arm spec"
        )
    if reflected_inertia is None and spec is not None and spec.reflected_inertia:
        reflected_inertia = plant_reflected_inertia(plant)  # the file's own where the spec names no value
        for name, value in spec.reflected_inertia:
            reflected_inertia[plant.GetJointByName(name).velocity_start()] = value
    if reflected_inertia is None:
        return
    values = validation.vector(reflected_inertia, plant.num_velocities(), "reflected_inertia")
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        # Gear ratio 1 makes the reflected inertia exactly the given value.
        actuator.set_default_gear_ratio(1.0)
        actuator.set_default_rotor_inertia(float(values[actuator.joint().velocity_start()]))


def _true_plant_reflected_inertia(model: ModelSource, actuator_set: str | None, reflected_inertia_scale: float):
    """The reflected inertia the true plant gets, or None to keep a model file's own values unchanged."""
    if (
        not (isinstance(model, str) and model in ACTUATOR_SETS) and actuator_set is None
    ):  # a file or spec: its own values
        if np.all(_check_scale(reflected_inertia_scale) == 1.0):
            return None
    return true_reflected_inertia(model, actuator_set, reflected_inertia_scale)


def _check_time_step(time_step) -> float:
    if isinstance(time_step, bool) or not isinstance(time_step, (int, float)) or not time_step >= 0:
        raise ValueError(f"time_step: must be a number >= 0, got {time_step!r}")
    return float(time_step)


def add_true_plant(
    builder: DiagramBuilder,
    model: ModelSource = "lbr4p",
    *,
    time_step: float = 0.0,
    actuator_set: str | None = None,
    reflected_inertia_scale: float = 1.0,
    payload: Payload | None = None,
    mass_scale: float = 1.0,
    inertia_scale: float = 1.0,
):
    """Adds the true plant (links + reflected rotor inertia, and ``payload`` if given) and a SceneGraph to
    ``builder``. ``reflected_inertia_scale`` is a number or one per joint; ``mass_scale`` and
    ``inertia_scale`` make the true links differ from the file's (every link mass, and every rotational
    inertia about the centre of mass, scaled; URDF only), as a robustness study needs.

    The true plant applies whatever torque it receives: the file's effort limits are removed from it (Drake
    would clamp at them even when a caller wants no limits); :func:`~acpp_drake.arms.parsing.rated_effort_limits` gives them, and
    :class:`~acpp_drake.arms.effects.PlantEffects` applies them as a system of its own when asked.

    Returns ``(plant, scene_graph)``. ``time_step = 0`` gives a continuous-time plant. ``model`` is a
    shipped model's name or the path of your own URDF/SDFormat file; for a file, the reflected inertia is
    the file's own (:func:`file_reflected_inertia`) times ``reflected_inertia_scale``, and ``actuator_set``
    must stay None.

    Args:
        builder: the DiagramBuilder to add to.
        model: any model source (:data:`ModelSource`).
        time_step: the plant's discrete time step [s] (0: continuous).
        actuator_set: the named set of the true reflected inertia (:func:`true_reflected_inertia`), or None.
        reflected_inertia_scale: a factor (finite, >= 0) on the true reflected inertia, a number or one per joint.
        payload: a :class:`Payload` to weld, or None.
        mass_scale: a factor (> 0) on every link mass.
        inertia_scale: a factor (> 0) on every link's rotational inertia about its centre of mass.

    Returns:
        ``(plant, scene_graph)``, the finalized true plant and its SceneGraph.

    Raises:
        TypeError: for a bad model source, scale type or payload type.
        ValueError: for a bad model, time step, scale or actuator set, a scale other than 1 of a model that is
            not a URDF, or a payload on an unknown body or with bad values.
    """
    reflected = _true_plant_reflected_inertia(model, actuator_set, reflected_inertia_scale)
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=_check_time_step(time_step))
    _load(plant, model, reflected, mass_scale, inertia_scale, payload=payload, keep_effort_limits=False)
    return plant, scene_graph


def make_true_plant(
    model: ModelSource = "lbr4p",
    *,
    time_step: float = 0.0,
    actuator_set: str | None = None,
    reflected_inertia_scale: float = 1.0,
    payload: Payload | None = None,
    mass_scale: float = 1.0,
    inertia_scale: float = 1.0,
) -> MultibodyPlant:
    """A standalone finalized true plant, without geometry and without effort limits (the options are those of
    :func:`add_true_plant`).

    Args:
        model: any model source (:data:`ModelSource`).
        time_step: the plant's discrete time step [s] (0: continuous).
        actuator_set: the named set of the true reflected inertia (:func:`true_reflected_inertia`), or None.
        reflected_inertia_scale: a factor (finite, >= 0) on the true reflected inertia, a number or one per joint.
        payload: a :class:`Payload` to weld, or None.
        mass_scale: a factor (> 0) on every link mass.
        inertia_scale: a factor (> 0) on every link's rotational inertia about its centre of mass.

    Returns:
        the finalized true plant.

    Raises:
        TypeError: as :func:`add_true_plant`.
        ValueError: as :func:`add_true_plant`.

    Example:
        The plant a simulation integrates: links plus the reflected rotor inertia ``eta_i r_i^2`` of the
        file's ``drake:rotor_inertia`` and ``drake:gear_ratio``.

        >>> import numpy as np
        >>> from acpp_drake import arms
        >>> plant = arms.make_true_plant("lbr4p")
        >>> reflected = [plant.get_joint_actuator(i).default_reflected_inertia() for i in plant.GetJointActuatorIndices()]
        >>> bool(np.allclose(reflected, arms.true_reflected_inertia("lbr4p")))
        True
    """
    reflected = _true_plant_reflected_inertia(model, actuator_set, reflected_inertia_scale)
    plant = MultibodyPlant(_check_time_step(time_step))
    _load(plant, model, reflected, mass_scale, inertia_scale, payload=payload, keep_effort_limits=False)
    return plant


def make_control_plant(
    model: ModelSource = "lbr4p",
    *,
    reflected_inertia=None,
    mass_scale: float = 1.0,
    inertia_scale: float = 1.0,
    time_step: float = 0.0,
) -> MultibodyPlant:
    """The controller's model: the same links, with reflected inertia zero (default) or as given [kg m^2].

    ``mass_scale`` and ``inertia_scale`` make a deliberately wrong model (every link mass, and every
    rotational inertia about the centre of mass, scaled). The result is finalized and standalone; a
    controller keeps a reference to it, so it lives as long as the controller does.

    Args:
        model: any model source (:data:`ModelSource`).
        reflected_inertia: None (zero), a scalar for every joint, or one value per generalized velocity
            [kg m^2].
        mass_scale: a factor (> 0) on every link mass (URDF only unless 1).
        inertia_scale: a factor (> 0) on every link's rotational inertia about its centre of mass (likewise).
        time_step: the plant's discrete time step [s] (0: continuous).

    Returns:
        the finalized control plant.

    Raises:
        TypeError: for a bad model source or a non-numeric value.
        ValueError: for a bad model, time step or scale, a scale other than 1 of a model that is not a URDF, or
            a ``reflected_inertia`` of the wrong length.

    Example:
        The controller's model of the LBR4+: the links without the reflected rotor inertia (the paper's
        nominal model), or with a given estimate of it on the mass-matrix diagonal.

        >>> import numpy as np
        >>> from acpp_drake import arms
        >>> links = arms.make_control_plant("lbr4p")
        >>> with_rotors = arms.make_control_plant("lbr4p", reflected_inertia=arms.true_reflected_inertia("lbr4p"))
        >>> M = [plant.CalcMassMatrix(plant.CreateDefaultContext()) for plant in (links, with_rotors)]
        >>> bool(np.allclose(np.diag(M[1] - M[0]), arms.true_reflected_inertia("lbr4p")))
        True
    """
    plant = MultibodyPlant(_check_time_step(time_step))
    _load(plant, model, 0.0 if reflected_inertia is None else reflected_inertia, mass_scale, inertia_scale)
    return plant
