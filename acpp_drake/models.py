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

import collections
import contextlib
import hashlib
import json
import logging
import math
import os
import re
import tempfile
import warnings
import xml.etree.ElementTree as ElementTree
import xml.parsers.expat
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pydrake
from pydrake.geometry import Sphere
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.yaml import yaml_load
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import BodyIndex, RotationalInertia, SpatialInertia
from pydrake.systems.framework import DiagramBuilder

from acpp_drake import validation

MODEL_FILES = {"lbr4p": "lbr4p.urdf", "planar3": "planar3.urdf"}
LARGEST_REFLECTED_INERTIA = 200.0
"""[kg m^2] Above this a reflected inertia of a spec is warned about as unphysical (a likely unit mistake)."""


@dataclass(frozen=True)
class ArmSpec:
    """A robot description turned into a fixed-base, fully actuated arm (:func:`load_arm` builds and checks
    one; every field is plain data, so a spec pickles and hashes into a run's key).

    ``file``: the URDF/SDFormat file. ``base``: the body welded to the world (a floating base otherwise stays
    floating). ``arm_joints``: the joints that stay; every other joint that moves is welded at its ``lock``
    value (default 0), so fingers become part of the last link. Each kept joint without an actuator gets one,
    with the file's ``<limit effort>`` (URDF; none: unlimited). ``reflected_inertia``: ``(joint, value)``
    pairs [kg m^2] (joints not named: the file's own, usually 0). ``packages``: ``(name, folder)`` pairs
    that resolve ``package://name/...`` URIs.

    Args:
        file: see above.
        base: see above.
        arm_joints: see above (None: every joint stays).
        lock: ``(joint, value)`` pairs [rad or m] (see above).
        reflected_inertia: see above.
        packages: see above.
    """

    file: str
    base: str | None = None
    arm_joints: tuple[str, ...] | None = None
    lock: tuple[tuple[str, float], ...] = ()
    reflected_inertia: tuple[tuple[str, float], ...] = ()
    packages: tuple[tuple[str, str], ...] = ()

    def __str__(self) -> str:
        return self.file


ModelSource = str | Path | ArmSpec
"""A shipped model's name (``"lbr4p"``, ``"planar3"``), the path of a URDF/SDFormat file or of a YAML arm
spec (:func:`read_arm_spec`), or an :class:`ArmSpec`."""


@dataclass(frozen=True)
class ActuatorSet:
    """Rotor inertias ``eta`` [kg m^2] and gear ratios ``r`` of one arm, with where they came from.

    Args:
        rotor_inertia: ``eta`` per joint [kg m^2].
        gear_ratio: ``r`` per joint.
        source: where the values came from.
    """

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

    ``mass`` [kg], ``center_of_mass`` [m] in the frame of ``body`` (default: the model's last body with a
    mass, so that a massless tool frame welded after it does not take it),
    ``inertia`` the principal moments [kg m^2] about its centre of mass along that frame's axes (default: a
    solid sphere of radius ``radius``, ``2/5 m r^2``); ``radius`` also sizes its visual sphere. Its body,
    ``"payload"``, has its frame at ``body``'s origin, so its 10 inertial parameters
    (:mod:`acpp_drake.inertial`) add to ``body``'s.

    Args:
        mass: see above (> 0).
        center_of_mass: see above.
        inertia: see above (None: a solid sphere).
        body: the body it is welded to (None: see above).
        radius: see above [m] (> 0).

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
        moments = np.full(3, 0.4 * mass * radius**2) if self.inertia is None else validation.vector(self.inertia, 3, "payload.inertia")
        if np.any(moments < 0) or np.any(2 * moments.max() > moments.sum() * (1 + 1e-12)):
            raise ValueError(f"payload.inertia: principal moments must be >= 0 and satisfy the triangle inequality, got {moments.tolist()}")
        return SpatialInertia.MakeFromCentralInertia(mass, com, RotationalInertia(*moments))


ARM_NAMES = {"lbr4p": "LBR4+", "planar3": "planar 3-link arm"}
"""The display names of the shipped models."""


def arm_name(model) -> str:
    """The name a report gives the arm: a shipped model's display name (:data:`ARM_NAMES`), a spec file's or a
    description file's stem, or the stem of an :class:`ArmSpec`'s file.

    Args:
        model: any model source.

    Returns:
        the name.
    """
    if isinstance(model, str) and model in ARM_NAMES:
        return ARM_NAMES[model]
    if isinstance(model, ArmSpec):
        return Path(model.file).stem
    return Path(str(model)).stem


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
    order, the order of :class:`~acpp_drake.inertial.InertialRegressor`'s parameters) with a positive mass; the
    last body when none has one. (The last body with a mass alone put a payload on a gripper's finger tip.)

    Args:
        plant: the plant (finalized or not).

    Returns:
        the body's name.
    """
    if plant.is_finalized():
        moving = sorted((plant.get_joint(i) for i in plant.GetJointIndices() if plant.get_joint(i).num_velocities() > 0), key=lambda j: j.velocity_start())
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


def offline_package_cache() -> Path:
    """Points Drake's download cache (``TEST_TMPDIR``, which Drake looks at first) to a new folder holding an
    empty stand-in of the remote ``drake_models`` package, and returns the folder.

    Drake 1.51's ``Parser`` declares ``drake_models`` when it is constructed, and under a
    ``DRAKE_ALLOW_NETWORK`` that forbids ``package_map`` (``meshcat`` only, as in the tests and CI) that
    declaration throws unless the cache holds the package. The shipped models reference no ``package://`` URI,
    so the stand-in is never read: nothing can be downloaded, and a use of ``drake_models`` fails loudly. The
    test session and the documentation build (which executes the tutorial) call it; processes they start
    inherit it.
    """
    manifest = Path(pydrake.__file__).parent / "share" / "drake" / "multibody" / "parsing" / "drake_models.json"
    remote = json.loads(manifest.read_text())
    root = Path(tempfile.mkdtemp(prefix="acpp_drake_offline_"))
    # Drake 1.51 names a cached package "<archive sha256>-<sha256 of strip_prefix>".
    stand_in = f"{remote['sha256']}-{hashlib.sha256(remote['strip_prefix'].encode()).hexdigest()}"
    (root / ".cache" / "drake" / "package_map" / stand_in).mkdir(parents=True)
    os.environ["TEST_TMPDIR"] = str(root)
    return root


def example_robot_data_folder() -> Path:
    """The ``share/example-robot-data`` folder of the installed ``example-robot-data`` wheel (a test dependency:
    the robot descriptions its makers ship, with ``package://example-robot-data/...`` URIs), found through the
    package's own metadata (the wheel has no Python module), so it is right wherever pip put it.

    Returns:
        the folder (its ``robots/`` holds the descriptions; pass it as ``packages={"example-robot-data": folder}``).

    Raises:
        ValueError: when example-robot-data is not installed (``pip install '.[test]'``).
    """
    import importlib.metadata

    try:
        folder = Path(importlib.metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data"))
    except importlib.metadata.PackageNotFoundError:
        raise ValueError("example-robot-data is not installed: pip install example-robot-data (it is in the test extra)") from None
    if not folder.is_dir():
        raise ValueError(f"example-robot-data is installed but its share folder {str(folder)!r} is missing")
    return folder


def models_directory() -> Path:
    """The folder holding the URDF files, from a checkout (``<repo>/models``) or an installed wheel."""
    package = Path(__file__).resolve().parent
    for candidate in (package / "_models", package.parent / "models"):
        if (candidate / MODEL_FILES["lbr4p"]).is_file():
            return candidate
    raise FileNotFoundError(f"acpp_drake model files not found next to {package}")


def model_file(model: ModelSource) -> Path:
    """Path of a shipped model (``"lbr4p"`` or ``"planar3"``), of a URDF/SDF file given by path, or the
    description file of an :class:`ArmSpec` (or of a YAML spec file).

    Args:
        model: a shipped model's name, a URDF/SDFormat/YAML spec path, or an :class:`ArmSpec`.

    Returns:
        the description file's path.

    Raises:
        TypeError: if ``model`` is neither a name, a path nor an :class:`ArmSpec`.
        ValueError: if it names no shipped model and no existing .urdf/.sdf file (or a bad spec file).
    """
    spec = arm_spec(model)
    if spec is not None:
        model = spec.file
    if not isinstance(model, (str, Path)):
        raise TypeError(f"model: expected a model name, a file path or an ArmSpec, got {type(model).__name__}")
    if str(model) in MODEL_FILES:
        return models_directory() / MODEL_FILES[str(model)]
    path = Path(model)
    if path.suffix.lower() not in (".urdf", ".sdf"):
        raise ValueError(f"model: {str(model)!r} is neither one of {sorted(MODEL_FILES)} nor a .urdf/.sdf/.yaml file")
    if not path.is_file():
        raise ValueError(f"model: file {str(path)!r} does not exist")
    return path


SPEC_KEYS = ("file", "base", "arm_joints", "lock", "reflected_inertia", "rotor_inertia", "gear_ratio", "packages")


def arm_spec(model) -> ArmSpec | None:
    """The :class:`ArmSpec` of ``model`` (itself, or read from a ``.yaml``/``.yml`` spec file), or None.

    Args:
        model: any model source (:data:`ModelSource`) or other value.

    Returns:
        the spec, or None when ``model`` is neither a spec nor a YAML path.

    Raises:
        ValueError: as :func:`read_arm_spec`, for a YAML path.
    """
    if isinstance(model, ArmSpec):
        return model
    if isinstance(model, (str, Path)) and Path(model).suffix.lower() in (".yaml", ".yml"):
        return read_arm_spec(model)
    return None


def read_arm_spec(path: str | Path) -> ArmSpec:
    """An :class:`ArmSpec` from a YAML file with the keys of :func:`load_arm` (``file`` required; ``file``
    and the ``packages`` folders relative to the YAML file's folder; ``lock``, ``reflected_inertia``,
    ``rotor_inertia``, ``gear_ratio`` and ``packages`` as mappings by name)::

        file: franka/panda.urdf
        base: panda_link0
        arm_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
        lock: {panda_finger_joint1: 0.02, panda_finger_joint2: 0.02}
        reflected_inertia: {panda_joint1: 0.6, panda_joint2: 0.6}
        packages: {example-robot-data: share/example-robot-data}

    Args:
        path: the YAML spec file.

    Returns:
        the spec, with ``file`` and the ``packages`` folders made absolute.

    Raises:
        ValueError: for a missing file, unknown keys, or values :func:`load_arm` refuses.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"model: spec file {str(path)!r} does not exist")
    data = yaml_load(filename=str(path))
    if not isinstance(data, dict) or "file" not in data:
        raise ValueError(f"model: the spec {str(path)!r} must be a mapping with a 'file' key")
    unknown = sorted(set(data) - set(SPEC_KEYS))
    if unknown:
        raise ValueError(f"model: the spec {str(path)!r} has unknown keys {unknown}; known: {list(SPEC_KEYS)}")
    folder = path.resolve().parent
    data["file"] = str(folder / data["file"])
    if data.get("packages") is not None:
        if not isinstance(data["packages"], dict):
            raise ValueError(f"packages: expected a mapping of package names to folders in {str(path)!r}")
        data["packages"] = {name: str(folder / location) for name, location in data["packages"].items()}
    spec = _spec(**data)
    _check_packages(spec)
    return spec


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
        rotor_inertia, gear_ratio: the alternative to ``reflected_inertia`` (both or neither).
        packages: package name -> folder.

    Returns:
        The :class:`ArmSpec`.

    Raises:
        ValueError: naming the argument, for an unknown body or joint, a joint that cannot be welded, values
            of the wrong size or sign.
    """
    spec = _spec(file=str(file), base=base, arm_joints=arm_joints, lock=lock, reflected_inertia=reflected_inertia,
                 rotor_inertia=rotor_inertia, gear_ratio=gear_ratio, packages=packages)  # fmt: skip
    _check_packages(spec)
    make_control_plant(spec)  # every check that needs the parsed model
    return spec


def _check_packages(spec: ArmSpec) -> None:
    """Every ``package://NAME/`` the file refers to has a folder in ``packages`` (Drake's own packages aside): the
    control plant parses no geometry, so without this check a missing folder shows only when a true plant with
    its SceneGraph is built, as a parser error that names no remedy."""
    path = Path(spec.file)
    given = {name for name, _ in spec.packages} | {"drake", "drake_models"}
    missing = sorted(set(re.findall(r"package://([^/\"'\s]+)/", path.read_text(encoding="utf-8", errors="replace"))) - given)
    if missing:
        raise ValueError(
            f"packages: {str(path)!r} refers to package://{missing[0]}/... and no folder is given for "
            f"{'it' if len(missing) == 1 else missing}; add packages: {{{missing[0]}: <its folder>}} to the arm spec (load_arm(..., packages=...))"
        )


def _spec(file, base=None, arm_joints=None, lock=None, reflected_inertia=None, rotor_inertia=None, gear_ratio=None, packages=None) -> ArmSpec:
    """An :class:`ArmSpec` from :func:`load_arm`'s arguments, normalised to plain tuples and checked."""
    if not isinstance(file, str) or Path(file).suffix.lower() not in (".urdf", ".sdf") or not Path(file).is_file():
        raise ValueError(f"file: expected an existing .urdf or .sdf file, got {file!r}")
    if base is not None and not isinstance(base, str):
        raise TypeError(f"base: expected a body name or None, got {type(base).__name__}")
    if arm_joints is not None:
        if isinstance(arm_joints, str) or not all(isinstance(name, str) for name in arm_joints) or len(set(arm_joints)) != len(arm_joints):
            raise ValueError(f"arm_joints: expected distinct joint names, got {arm_joints!r}")
        arm_joints = tuple(arm_joints)
    pairs = {}
    for name, values in (("lock", lock), ("packages", packages)):
        if values is None:
            pairs[name] = ()
        elif not isinstance(values, Mapping):
            raise ValueError(f"{name}: expected a mapping by name, got {type(values).__name__}")
        else:
            pairs[name] = tuple(sorted((str(key), float(v) if name == "lock" else str(v)) for key, v in values.items()))
    for key, value in pairs["lock"]:
        if not math.isfinite(value):
            raise ValueError(f"lock: the value of {key} must be finite, got {value}")
    if pairs["lock"] and arm_joints is None:
        raise ValueError("lock: welds joints that are not arm_joints; give arm_joints too")
    if (rotor_inertia is None) != (gear_ratio is None):
        raise ValueError("rotor_inertia: give rotor_inertia and gear_ratio together, or reflected_inertia")
    if reflected_inertia is not None and rotor_inertia is not None:
        raise ValueError("reflected_inertia: give reflected_inertia or rotor_inertia and gear_ratio, not both")
    if rotor_inertia is not None:
        rotors, gears = _by_joint(rotor_inertia, "rotor_inertia", arm_joints), _by_joint(gear_ratio, "gear_ratio", arm_joints)
        if set(rotors) != set(gears):
            raise ValueError(f"gear_ratio: expected the joints of rotor_inertia {sorted(rotors)}, got {sorted(gears)}")
        reflected = {name: rotors[name] * gears[name] ** 2 for name in rotors}
    else:
        reflected = {} if reflected_inertia is None else _by_joint(reflected_inertia, "reflected_inertia", arm_joints)
    negative = [name for name, value in reflected.items() if not value >= 0 or not math.isfinite(value)]
    if negative:
        raise ValueError(f"reflected_inertia: every value must be finite and >= 0; not for {negative}")
    huge = {name: value for name, value in reflected.items() if value > LARGEST_REFLECTED_INERTIA}
    if huge:
        warnings.warn(
            f"reflected_inertia: {huge} kg m^2 is far beyond any arm's (the LBR4+'s largest is 4.4, a heavy industrial arm's tens): "
            "a rotor inertia given where its reflected value was meant, or a gear ratio squared twice?", stacklevel=3,
        )  # fmt: skip
    return ArmSpec(file, base, arm_joints, pairs["lock"], tuple(sorted(reflected.items())), pairs["packages"])


def _number(value, name: str, joint) -> float:
    """``value`` as a finite float, or a TypeError/ValueError naming the argument and the joint."""
    where = f"{name}[{joint!r}]" if isinstance(joint, str) else f"{name}[{joint}]"
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{where}: expected a number, got {type(value).__name__} {value!r}; write the joint's value as a number")
    if not math.isfinite(float(value)):
        raise ValueError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def _by_joint(values, name: str, arm_joints) -> dict[str, float]:
    """``{joint: value}`` from a mapping, or from a sequence in the order of ``arm_joints``; a value that is not a
    number raises naming the argument and the joint."""
    if isinstance(values, Mapping):
        return {str(key): _number(value, name, str(key)) for key, value in values.items()}
    if arm_joints is None:
        raise ValueError(f"{name}: a sequence needs arm_joints to say which joint each value is for; give a mapping by joint name")
    if isinstance(values, (str, bytes)):
        raise TypeError(f"{name}: expected a mapping by joint name or a sequence of numbers, got {type(values).__name__} {values!r}")
    values = [_number(value, name, joint) for joint, value in zip(arm_joints, values)] if len(values) == len(arm_joints) else list(values)
    if len(values) != len(arm_joints):
        raise ValueError(f"{name}: expected {len(arm_joints)} values (one per arm joint), got {len(values)}")
    return dict(zip(arm_joints, values))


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


def _parse(plant: MultibodyPlant, model: ModelSource, text: str | None = None) -> None:
    """Adds ``model`` to ``plant`` (before ``Finalize``): the file (or its edited ``text``), shaped by its
    :class:`ArmSpec` if it has one; warns about rotor tags that Drake ignores."""
    spec = arm_spec(model)
    path = model_file(model)
    parser = Parser(plant)
    for name, folder in spec.packages if spec is not None else ():
        parser.package_map().Add(name, folder)
    if path.suffix.lower() == ".urdf":
        for joint, tag, line in _ignored_rotor_tags(path):
            warnings.warn(
                f"{path}:{line}: {tag} under <joint name='{joint}'> is ignored by Drake (it counts only inside "
                "<transmission><actuator>): that joint's reflected inertia reads as 0", stacklevel=1,
            )  # fmt: skip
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
        logger.warning(f"{path}: Drake's parser ignored {len(kept.messages)} element(s) (once per file and process): {summary}")


def _joint_pose(joint, value: float) -> RigidTransform:
    """``X_FM`` of a revolute or prismatic joint at ``value`` (raises for other joint types)."""
    if joint.type_name() == "revolute":
        return RigidTransform(AngleAxis(value, joint.revolute_axis()), np.zeros(3))
    if joint.type_name() == "prismatic":
        return RigidTransform(value * np.asarray(joint.translation_axis()))
    raise ValueError(f"arm_joints: joint {joint.name()!r} ({joint.type_name()}) cannot be welded here; list it in arm_joints")


def _shape(plant: MultibodyPlant, spec: ArmSpec, path: Path) -> None:
    """Welds the base, drops constraints, welds every moving joint that is not an arm joint, adds the missing
    actuators."""
    if spec.base is not None:
        if not plant.HasBodyNamed(spec.base):
            names = [plant.get_body(BodyIndex(index)).name() for index in range(plant.num_bodies())]
            raise ValueError(f"base: {str(path)!r} has no body named {spec.base!r}; its bodies: {names}")
        body = plant.GetBodyByName(spec.base)
        held = [plant.get_joint(index) for index in plant.GetJointIndices() if plant.get_joint(index).child_body().index() == body.index()]
        if held:
            raise ValueError(
                f"base: {spec.base!r} of {str(path)!r} is already attached by the file's joint {held[0].name()!r} "
                f"({held[0].type_name()} from {held[0].parent_body().name()!r}); leave base out"
            )
        plant.WeldFrames(plant.world_frame(), body.body_frame(), RigidTransform())
    if plant.num_constraints():  # e.g. a mimic finger joint: a continuous plant cannot hold it, and Drake
        # removes no joint while any constraint exists
        warnings.warn(f"model: dropped {plant.num_constraints()} constraint(s) of {str(path)!r} (mimic joints): the arm's plant is continuous", stacklevel=1)
        for constraint in list(plant.GetConstraintIds()):
            plant.RemoveConstraint(constraint)
    moving = [plant.get_joint(index) for index in plant.GetJointIndices() if plant.get_joint(index).num_velocities() > 0]
    if spec.arm_joints is not None:
        names = [joint.name() for joint in moving]
        unknown = [name for name in spec.arm_joints if name not in names]
        if unknown:
            raise ValueError(f"arm_joints: {unknown} are not moving joints of {str(path)!r}; its moving joints: {names}")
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
                raise ValueError(f"lock[{joint.name()!r}]: {value:g} is outside the joint's limits [{lower:g}, {upper:g}] in {str(path)!r}")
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
    bare = [plant.get_joint(index).name() for index in plant.GetJointIndices()
            if plant.get_joint(index).num_velocities() > 0 and plant.get_joint(index).index() not in actuated]  # fmt: skip
    if bare:
        warnings.warn(f"model: {str(model)!r} has joints without an actuator {bare}: their reflected inertia reads as 0 (load_arm adds actuators)", stacklevel=2)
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


def effort_limits(model: ModelSource) -> np.ndarray:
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
    _parse(plant, model)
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

    Args:
        model: any model source (:data:`ModelSource`).
        actuator_set: a key of ``ACTUATOR_SETS[model]`` for a shipped model, or None (see above).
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
    # A described arm (ArmSpec) has no collision geometry: the library's arms never touch anything, and the
    # meshes robots ship for it (e.g. Collada) are often ones Drake cannot make convex hulls of.
    spec = arm_spec(model)
    urdf = path.suffix.lower() == ".urdf"
    if mass_scale == 1.0 and inertia_scale == 1.0 and not (spec is not None and urdf):
        _parse(plant, model)
    elif urdf:
        _parse(plant, model, _urdf_text(path, mass_scale, inertia_scale, collisions=spec is None))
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
    if not (isinstance(model, str) and model in ACTUATOR_SETS) and actuator_set is None:  # a file or spec: its own values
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

    Args:
        builder: the DiagramBuilder to add to.
        model: any model source (:data:`ModelSource`).
        time_step: the plant's discrete time step [s] (0: continuous).
        actuator_set: the named set of the true reflected inertia (:func:`true_reflected_inertia`), or None.
        reflected_inertia_scale: a factor on the true reflected inertia (see above).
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
        model, time_step, actuator_set, reflected_inertia_scale, payload, mass_scale, inertia_scale: as
            :func:`add_true_plant`.

    Returns:
        the finalized true plant.

    Raises:
        TypeError: as :func:`add_true_plant`.
        ValueError: as :func:`add_true_plant`.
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
    """
    plant = MultibodyPlant(_check_time_step(time_step))
    _load(plant, model, 0.0 if reflected_inertia is None else reflected_inertia, mass_scale, inertia_scale)
    return plant
