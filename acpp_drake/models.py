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
``drake:rotor_inertia`` and ``drake:gear_ratio`` count only inside ``<transmission><actuator>``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import BodyIndex, RotationalInertia, SpatialInertia
from pydrake.systems.framework import DiagramBuilder

from acpp_drake import validation

MODEL_FILES = {"lbr4p": "lbr4p.urdf", "planar3": "planar3.urdf"}
ModelSource = str | Path
"""A shipped model's name (``"lbr4p"``, ``"planar3"``) or the path of a URDF/SDFormat file."""


@dataclass(frozen=True)
class ActuatorSet:
    """Rotor inertias ``eta`` [kg m^2] and gear ratios ``r`` of one arm, with where they came from."""

    rotor_inertia: tuple[float, ...]
    gear_ratio: tuple[float, ...]
    source: str

    @property
    def reflected_inertia(self) -> np.ndarray:
        """``eta_i r_i^2`` per joint [kg m^2]."""
        return np.asarray(self.rotor_inertia) * np.asarray(self.gear_ratio) ** 2


ACTUATOR_SETS: dict[str, dict[str, ActuatorSet]] = {
    "lbr4p": {
        "ott2008": ActuatorSet(
            rotor_inertia=(7.171875e-5, 1.737109e-4, 1.266406e-4, 7.09765e-5, 5.4375e-5, 5.4765e-5, 5.4375e-5),
            gear_ratio=(160.0,) * 7,
            source="Ott 2008 Tab. A.2 via Drake iiwa7_no_collision.sdf (PR #20420); the URDF's own values",
        ),
        "iiwa14_estimate": ActuatorSet(
            rotor_inertia=(1.321e-4, 1.321e-4, 1.321e-4, 1.321e-4, 1.321e-4, 4.54e-5, 4.54e-5),
            gear_ratio=(160.0, 160.0, 160.0, 160.0, 100.0, 160.0, 160.0),
            source="Drake iiwa14 README estimate from DLR LWR III motors and gears (PR #19344)",
        ),
    },
    "planar3": {
        "none": ActuatorSet(rotor_inertia=(0.0,) * 3, gear_ratio=(1.0,) * 3, source="AOSC paper: no actuator model"),
    },
}
DEFAULT_ACTUATOR_SET = {"lbr4p": "ott2008", "planar3": "none"}
# Meshcat camera (position, target) in world coordinates [m] that frames each shipped arm (checked on
# screenshots of the replays; a camera straight above its target is degenerate for Meshcat, hence the tilt).
CAMERA_POSES = {"lbr4p": ((0.65, -0.85, 0.8), (0.05, 0.0, 0.5)), "planar3": ((0.0, 0.0, 3.6), (0.0, 1.2, 0.0))}


@dataclass(frozen=True)
class Payload:
    """A rigid payload welded to a body of the true plant (an unknown the controller's model lacks).

    ``mass`` [kg], ``center_of_mass`` [m] in the frame of ``body`` (default: the model's last body),
    ``inertia`` the principal moments [kg m^2] about its centre of mass along that frame's axes (default: a
    solid sphere of radius ``radius``, ``2/5 m r^2``); ``radius`` also sizes its visual sphere. Its body,
    ``"payload"``, has its frame at ``body``'s origin, so its 10 inertial parameters
    (:mod:`acpp_drake.inertial`) add to ``body``'s.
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
        moments = np.full(3, 0.4 * mass * radius**2) if self.inertia is None else validation.vector(self.inertia, 3, "payload.inertia")
        if np.any(moments < 0) or np.any(2 * moments.max() > moments.sum() * (1 + 1e-12)):
            raise ValueError(f"payload.inertia: principal moments must be >= 0 and satisfy the triangle inequality, got {moments.tolist()}")
        return SpatialInertia.MakeFromCentralInertia(mass, com, RotationalInertia(*moments))


def _add_payload(plant: MultibodyPlant, payload: Payload) -> None:
    """Welds ``payload`` to its body (before ``Finalize``), with a visual sphere if the plant has geometry."""
    if not isinstance(payload, Payload):
        raise TypeError(f"payload: expected a models.Payload, got {type(payload).__name__}")
    name = payload.body
    if name is None:
        name = plant.get_body(BodyIndex(plant.num_bodies() - 1)).name()
    if not plant.HasBodyNamed(name):
        raise ValueError(f"payload: the model has no body named {name!r}")
    parent = plant.GetBodyByName(name)
    body = plant.AddRigidBody("payload", parent.model_instance(), payload.spatial_inertia())
    plant.WeldFrames(parent.body_frame(), body.body_frame(), RigidTransform())
    if plant.geometry_source_is_registered():
        X = RigidTransform(np.asarray(payload.center_of_mass, dtype=float))
        plant.RegisterVisualGeometry(body, X, Sphere(payload.radius), "payload_visual", np.array([0.85, 0.1, 0.1, 1.0]))


def models_directory() -> Path:
    """The folder holding the URDF files, from a checkout (``<repo>/models``) or an installed wheel."""
    package = Path(__file__).resolve().parent
    for candidate in (package / "_models", package.parent / "models"):
        if (candidate / MODEL_FILES["lbr4p"]).is_file():
            return candidate
    raise FileNotFoundError(f"acpp_drake model files not found next to {package}")


def model_file(model: ModelSource) -> Path:
    """Path of a shipped model (``"lbr4p"`` or ``"planar3"``) or of a URDF/SDF file given by path."""
    if not isinstance(model, (str, Path)):
        raise TypeError(f"model: expected a model name or a file path, got {type(model).__name__}")
    if str(model) in MODEL_FILES:
        return models_directory() / MODEL_FILES[str(model)]
    path = Path(model)
    if path.suffix.lower() not in (".urdf", ".sdf"):
        raise ValueError(f"model: {model!r} is neither one of {sorted(MODEL_FILES)} nor a .urdf/.sdf file")
    if not path.is_file():
        raise ValueError(f"model: file {str(path)!r} does not exist")
    return path


def file_reflected_inertia(model: ModelSource) -> np.ndarray:
    """The reflected inertia ``rotor_inertia * gear_ratio^2`` [kg m^2] that a model file declares, in joint
    (generalized-velocity) order, whatever order its actuators are declared in; zero for a joint whose
    actuator declares none. Drake reads both values only inside ``<transmission><actuator>`` of a URDF
    (``drake:rotor_inertia``, ``drake:gear_ratio``; under ``<joint>`` they are silently ignored) and from
    ``<drake:rotor_inertia>`` / ``<drake:gear_ratio>`` of an SDFormat joint."""
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModels(str(model_file(model)))
    plant.Finalize()
    return plant_reflected_inertia(plant)


def plant_reflected_inertia(plant: MultibodyPlant) -> np.ndarray:
    """The reflected rotor inertia that ``CalcMassMatrix`` of a finalized ``plant`` adds to its diagonal
    (the actuators' defaults), per generalized velocity."""
    values = np.zeros(plant.num_velocities())
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        values[actuator.joint().velocity_start()] += actuator.default_reflected_inertia()
    return values


def effort_limits(model: ModelSource) -> np.ndarray:
    """The effort limit [N m] of every actuator that the model file declares (``<limit effort>``), in actuator
    order; ``inf`` where it declares none. The true plants do not apply them (:func:`add_true_plant`)."""
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModels(str(model_file(model)))
    plant.Finalize()
    return np.array([plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()])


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


def true_reflected_inertia(model: ModelSource = "lbr4p", actuator_set: str | None = None, scale: float = 1.0) -> np.ndarray:
    """The diagonal of the true ``M_m`` [kg m^2], ``scale * eta_i r_i^2``, in joint order.

    For a shipped model the values come from ``actuator_set`` (default: the model's default set, see
    :data:`ACTUATOR_SETS`); for a model file given by path, from the file itself
    (:func:`file_reflected_inertia`), and ``actuator_set`` must be None.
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


def _scaled_urdf(path: Path, mass_scale: float, inertia_scale: float) -> str:
    """The URDF text of ``path`` with every link mass and rotational inertia (about the CoM) scaled."""
    root = ElementTree.parse(path).getroot()
    for inertial in root.iter("inertial"):
        mass = inertial.find("mass")
        mass.set("value", repr(float(mass.get("value")) * mass_scale))
        inertia = inertial.find("inertia")
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            inertia.set(key, repr(float(inertia.get(key, "0")) * inertia_scale))
    return ElementTree.tostring(root, encoding="unicode")


def _load(
    plant: MultibodyPlant, model: ModelSource, reflected_inertia, mass_scale: float = 1.0, inertia_scale: float = 1.0,
    payload: Payload | None = None, keep_effort_limits: bool = True,
):  # fmt: skip
    """Parses the model into ``plant``, finalizes it, and sets every actuator's default reflected inertia.

    ``keep_effort_limits=False`` removes the file's effort limits before ``Finalize``: Drake 1.51's
    MultibodyPlant clamps actuation at them in every mode, continuous included, so a true plant that keeps
    them is limited whatever the caller wants (the true plants here never clamp: limits are the explicit
    ``Saturation`` of :class:`~acpp_drake.plant_effects.PlantEffects`).

    ``reflected_inertia`` is None (keep the file's values), a scalar for every actuator, or one value per
    generalized velocity (joint order, whatever order the actuators were declared in). ``mass_scale`` and
    ``inertia_scale`` multiply every link's mass and rotational inertia (URDF files only).
    """
    path = model_file(model)
    mass_scale = validation.positive_scalar(mass_scale, "mass_scale")
    inertia_scale = validation.positive_scalar(inertia_scale, "inertia_scale")
    if mass_scale == 1.0 and inertia_scale == 1.0:
        Parser(plant).AddModels(str(path))
    elif path.suffix.lower() == ".urdf":
        Parser(plant).AddModelsFromString(_scaled_urdf(path, mass_scale, inertia_scale), "urdf")
    else:
        raise ValueError("mass_scale: scaling the inertial parameters needs a URDF model")
    if payload is not None:
        _add_payload(plant, payload)
    if not keep_effort_limits:
        plant.RemoveAllJointActuatorEffortLimits()
    plant.Finalize()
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
    if not (isinstance(model, str) and model in ACTUATOR_SETS) and actuator_set is None:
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
    would clamp at them even when a caller wants no limits); :func:`effort_limits` gives them, and
    :class:`~acpp_drake.plant_effects.PlantEffects` applies them as a system of its own when asked.

    Returns ``(plant, scene_graph)``. ``time_step = 0`` gives a continuous-time plant. ``model`` is a
    shipped model's name or the path of your own URDF/SDFormat file; for a file, the reflected inertia is
    the file's own (:func:`file_reflected_inertia`) times ``reflected_inertia_scale``, and ``actuator_set``
    must stay None.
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
) -> MultibodyPlant:
    """A standalone finalized true plant, without geometry and without effort limits (the options are those of
    :func:`add_true_plant`)."""
    reflected = _true_plant_reflected_inertia(model, actuator_set, reflected_inertia_scale)
    plant = MultibodyPlant(_check_time_step(time_step))
    _load(plant, model, reflected, payload=payload, keep_effort_limits=False)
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
    """
    plant = MultibodyPlant(_check_time_step(time_step))
    _load(plant, model, 0.0 if reflected_inertia is None else reflected_inertia, mass_scale, inertia_scale)
    return plant
