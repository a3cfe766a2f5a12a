"""Arms by name, file or spec: the shipped models, the package folders robot descriptions need, and
:class:`ArmSpec`, a description as it comes from its makers shaped into an arm.

A model is a shipped name (:data:`MODEL_FILES`), the path of a URDF/SDFormat file, or an :class:`ArmSpec`
(:func:`acpp_drake.arms.load_arm`, or a YAML spec file read by :func:`read_arm_spec`). The reflected actuator
inertia sets of the LBR4+ with their sources are in :data:`ACTUATOR_SETS` (ERRATA A3: the ACPP paper gives none).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import tempfile
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pydrake
from pydrake.common.yaml import yaml_load

__all__ = [
    "ACTUATOR_SETS",
    "ARM_NAMES",
    "DEFAULT_ACTUATOR_SET",
    "LARGEST_REFLECTED_INERTIA",
    "MODEL_FILES",
    "SPEC_KEYS",
    "ActuatorSet",
    "ArmSpec",
    "ModelSource",
    "arm_name",
    "arm_spec",
    "check_packages",
    "example_robot_data_folder",
    "make_arm_spec",
    "model_file",
    "models_directory",
    "offline_package_cache",
    "read_arm_spec",
]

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
        file: the URDF/SDFormat file.
        base: the body welded to the world, or None (a floating base otherwise stays floating).
        arm_joints: the joints that stay (every other joint that moves is welded), or None: every joint stays.
        lock: ``(joint, value)`` pairs [rad or m]: the values the welded joints are locked at (default 0).
        reflected_inertia: ``(joint, value)`` pairs [kg m^2] (joints not named: the file's own, usually 0).
        packages: ``(name, folder)`` pairs that resolve ``package://name/...`` URIs.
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
        folder = Path(
            importlib.metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data")
        )
    except importlib.metadata.PackageNotFoundError:
        raise ValueError(
            "example-robot-data is not installed: pip install example-robot-data (it is in the test extra)"
        ) from None
    if not folder.is_dir():
        raise ValueError(f"example-robot-data is installed but its share folder {str(folder)!r} is missing")
    return folder


def models_directory() -> Path:
    """The folder holding the URDF files, from a checkout (``<repo>/models``) or an installed wheel."""
    package = Path(__file__).resolve().parent.parent  # acpp_drake/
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
    spec = make_arm_spec(**data)
    check_packages(spec)
    return spec


def check_packages(spec: ArmSpec) -> None:
    """Every ``package://NAME/`` the file refers to has a folder in ``packages`` (Drake's own packages aside): the
    control plant parses no geometry, so without this check a missing folder shows only when a true plant with
    its SceneGraph is built, as a parser error that names no remedy.

    Args:
        spec: the arm spec to check.

    Raises:
        ValueError: naming ``packages`` and the first package without a folder.
    """
    path = Path(spec.file)
    given = {name for name, _ in spec.packages} | {"drake", "drake_models"}
    missing = sorted(
        set(re.findall(r"package://([^/\"'\s]+)/", path.read_text(encoding="utf-8", errors="replace"))) - given
    )
    if missing:
        raise ValueError(
            f"packages: {str(path)!r} refers to package://{missing[0]}/... and no folder is given for "
            f"{'it' if len(missing) == 1 else missing}; add packages: {{{missing[0]}: <its folder>}} to the arm spec (load_arm(..., packages=...))"
        )


def make_arm_spec(
    file,
    base=None,
    arm_joints=None,
    lock=None,
    reflected_inertia=None,
    rotor_inertia=None,
    gear_ratio=None,
    packages=None,
) -> ArmSpec:
    """An :class:`ArmSpec` from :func:`~acpp_drake.arms.plants.load_arm`'s arguments, normalised to plain tuples
    and checked (without parsing the file: :func:`~acpp_drake.arms.plants.load_arm` also builds the plant).

    Args:
        file: the URDF/SDFormat file.
        base: the body to weld to the world, or None.
        arm_joints: the joints that stay, or None (every joint stays).
        lock: values of the welded joints [rad or m], by name.
        reflected_inertia: per kept joint [kg m^2] (>= 0), by name or in the order of ``arm_joints``.
        rotor_inertia: per kept joint [kg m^2], with ``gear_ratio``, in place of ``reflected_inertia``.
        gear_ratio: per kept joint, with ``rotor_inertia``.
        packages: package name -> folder.

    Returns:
        The :class:`ArmSpec`.

    Raises:
        ValueError: naming the argument, for values of the wrong size or sign.
        TypeError: naming the argument and the joint, for a value that is not a number.
    """
    if not isinstance(file, str) or Path(file).suffix.lower() not in (".urdf", ".sdf") or not Path(file).is_file():
        raise ValueError(f"file: expected an existing .urdf or .sdf file, got {file!r}")
    if base is not None and not isinstance(base, str):
        raise TypeError(f"base: expected a body name or None, got {type(base).__name__}")
    if arm_joints is not None:
        if (
            isinstance(arm_joints, str)
            or not all(isinstance(name, str) for name in arm_joints)
            or len(set(arm_joints)) != len(arm_joints)
        ):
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
        rotors, gears = (
            _by_joint(rotor_inertia, "rotor_inertia", arm_joints),
            _by_joint(gear_ratio, "gear_ratio", arm_joints),
        )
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
            "a rotor inertia given where its reflected value was meant, or a gear ratio squared twice?",
            stacklevel=3,
        )
    return ArmSpec(file, base, arm_joints, pairs["lock"], tuple(sorted(reflected.items())), pairs["packages"])


def _number(value, name: str, joint) -> float:
    """``value`` as a finite float, or a TypeError/ValueError naming the argument and the joint."""
    where = f"{name}[{joint!r}]" if isinstance(joint, str) else f"{name}[{joint}]"
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(
            f"{where}: expected a number, got {type(value).__name__} {value!r}; write the joint's value as a number"
        )
    if not math.isfinite(float(value)):
        raise ValueError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def _by_joint(values, name: str, arm_joints) -> dict[str, float]:
    """``{joint: value}`` from a mapping, or from a sequence in the order of ``arm_joints``; a value that is not a
    number raises naming the argument and the joint."""
    if isinstance(values, Mapping):
        return {str(key): _number(value, name, str(key)) for key, value in values.items()}
    if arm_joints is None:
        raise ValueError(
            f"{name}: a sequence needs arm_joints to say which joint each value is for; give a mapping by joint name"
        )
    if isinstance(values, (str, bytes)):
        raise TypeError(
            f"{name}: expected a mapping by joint name or a sequence of numbers, got {type(values).__name__} {values!r}"
        )
    values = (
        [_number(value, name, joint) for joint, value in zip(arm_joints, values)]
        if len(values) == len(arm_joints)
        else list(values)
    )
    if len(values) != len(arm_joints):
        raise ValueError(f"{name}: expected {len(arm_joints)} values (one per arm joint), got {len(values)}")
    return dict(zip(arm_joints, values))
