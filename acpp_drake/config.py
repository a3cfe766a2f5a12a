"""Experiment configs: dataclasses read from YAML with every key checked by name and type (a field whose type
is a dataclass is a nested mapping, checked the same way)."""

import dataclasses
import types
import typing
import warnings
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load

from acpp_drake import arms, validation
from acpp_drake.arms import setups

__all__ = ["RENAMED_KEYS", "AcppSetPointGains", "dump_config", "fill_set_point", "load_config", "read_config"]

RENAMED_KEYS = {"reflected_inertia_scale": "true_reflected_inertia_scale"}
"""Config keys that were renamed (former -> current): a file with the former name still loads, with a
FutureWarning. A factor on a plant names its plant (``true_`` or ``model_``) wherever both plants meet."""


@dataclasses.dataclass
class AcppSetPointGains:
    """The ACPP paper's section 4 set-point and gains (angles in rad, inertias in kg m^2): the keys every
    experiment on that task shares; each experiment's config dataclass derives from it and adds its own.

    ``model`` is the arm (a shipped name, a URDF/SDFormat file or a YAML arm spec; a relative path is read
    from the config file's folder). ``q_d`` and ``initial_estimate`` (and ``q0`` where a program has it) are
    null by default: derived from the model by :mod:`acpp_drake.arms.setups` (the set-point about the joint-range
    centres, the estimates a tenth of the links' inertia at the start); the shipped configs give the paper's.

    Args:
        model: the arm: a shipped name, a URDF/SDFormat file or a YAML arm spec (a relative path is read from the
            config file's folder); default ``"lbr4p"``.
        q_d: the set-point [rad], one entry per joint (None: derived from the model).
        kp: the position gain ``K_p`` [N m / rad].
        kv: the velocity gain ``K_v`` [N m s / rad].
        alpha: the sliding-variable gain [1/s].
        adaptation_gain: the rotor-inertia adaptation gain ``L``.
        beta: the lower bound of the rotor-inertia estimates [kg m^2].
        initial_estimate: the rotor-inertia estimates at the start [kg m^2], one per joint (None: derived from
            the model).
    """

    model: str = "lbr4p"
    q_d: list[float] | None = None
    kp: float = 9.0
    kv: float = 6.0
    alpha: float = 1.5
    adaptation_gain: float = 0.15
    beta: float = 0.015
    initial_estimate: list[float] | None = None


def fill_set_point(config) -> None:
    """Replaces a null ``q0``/``q_d``/``initial_estimate`` of ``config`` by the values derived from
    ``config.model`` (:mod:`acpp_drake.arms.setups`) and checks every one has one entry per joint, naming the key.

    Args:
        config: an experiment config (an :class:`AcppSetPointGains` or one that derives from it), changed in
            place.

    Raises:
        ValueError: if one of the three keys has the wrong number of entries or a non-finite one.
        TypeError: if one of them holds something other than numbers.
    """
    plant = arms.make_control_plant(config.model)
    n = plant.num_velocities()
    q0, q_d = setups.set_point(plant)
    derived = {"q0": q0, "q_d": q_d}
    for name in ("q0", "q_d"):
        if hasattr(config, name) and getattr(config, name) is None:
            setattr(config, name, [float(x) for x in derived[name]])
    for name in ("q0", "q_d", "initial_estimate"):
        value = getattr(config, name, None)
        if value is not None and len(value) != n:
            raise ValueError(
                f"{name}: {len(value)} entries for the {n} joints of model {config.model!r}; "
                "leave the key out (null) to derive it from the model"
            )
        if value is not None:
            validation.vector(value, n, name)
    if config.initial_estimate is None:
        start = config.q0 if hasattr(config, "q0") else config.q_d
        config.initial_estimate = [float(x) for x in setups.initial_rotor_estimate(plant, start, config.beta)]


def _describe(value) -> str:
    return f"{type(value).__name__} {value!r}"


def _convert(key: str, value, annotation):
    """Returns ``value`` converted to ``annotation`` or raises a TypeError naming ``key``."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(annotation)
        if value is None and type(None) in options:
            return None
        kinds = [option for option in options if option is not type(None)]
        if len(kinds) > 1:  # e.g. str | list[float]: the first kind the value converts to
            for kind in kinds:
                try:
                    return _convert(key, value, kind)
                except TypeError:
                    continue
            names = " or ".join(kind.__name__ if isinstance(kind, type) else str(kind) for kind in kinds)
            raise TypeError(f"config key '{key}': expected {names}, got {_describe(value)}")
        (annotation,) = kinds
        origin = typing.get_origin(annotation)
    if origin is list:
        (item,) = typing.get_args(annotation)
        if not isinstance(value, list):
            raise TypeError(f"config key '{key}': expected a list, got {_describe(value)}")
        return [_convert(f"{key}[{i}]", entry, item) for i, entry in enumerate(value)]
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TypeError(f"config key '{key}': expected a number, got {_describe(value)}")
        return float(value)
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"config key '{key}': expected an integer, got {_describe(value)}")
        return value
    if annotation in (str, bool):
        if not isinstance(value, annotation):
            raise TypeError(f"config key '{key}': expected {annotation.__name__}, got {_describe(value)}")
        return value
    if dataclasses.is_dataclass(annotation):  # a nested mapping: every key checked as the top level's
        if not isinstance(value, dict):
            raise TypeError(
                f"config key '{key}': expected a mapping of {annotation.__name__}'s keys, got {_describe(value)}"
            )
        hints, fields = typing.get_type_hints(annotation), {f.name for f in dataclasses.fields(annotation)}
        unknown = sorted(set(value) - fields)
        if unknown:
            raise ValueError(f"config key '{key}': unknown key(s) {unknown}; known keys: {sorted(fields)}")
        return annotation(**{name: _convert(f"{key}.{name}", entry, hints[name]) for name, entry in value.items()})
    raise TypeError(f"config key '{key}': unsupported field type {annotation}")


def read_config(schema: type, path: str | Path) -> dict:
    """The YAML mapping in ``path`` with every value converted to the field type of the dataclass ``schema``.

    Unknown keys raise ``ValueError``; a value of the wrong type raises ``TypeError``; both name the key.

    Args:
        schema: the config dataclass.
        path: the YAML file.

    Returns:
        the converted values of the keys the file gives, by key (empty for an empty file).

    Raises:
        ValueError: for a missing file, invalid YAML, a file that does not hold a mapping, or an unknown key.
        TypeError: for a value of the wrong type.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"config: file {str(path)!r} does not exist")
    try:
        data = yaml_load(filename=str(path))
    except yaml.YAMLError as error:
        raise ValueError(f"config: {str(path)!r} is not valid YAML: {' '.join(str(error).split())}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ValueError(f"config: {str(path)!r} must hold a mapping of keys, got {type(data).__name__}")
    hints = typing.get_type_hints(schema)
    fields = {f.name for f in dataclasses.fields(schema)}
    for old, new in RENAMED_KEYS.items():
        if old in data and old not in fields and new in fields:
            if new in data:
                raise ValueError(f"config key '{old}': the former name of '{new}'; give '{new}' only ({str(path)!r})")
            warnings.warn(
                f"config key '{old}' is deprecated; it is now '{new}' ({str(path)!r})", FutureWarning, stacklevel=2
            )
            data[new] = data.pop(old)
    unknown = sorted(set(data) - fields)
    if unknown:
        raise ValueError(f"config: unknown key(s) {unknown} in {str(path)!r}; known keys: {sorted(fields)}")
    return {key: _convert(key, value, hints[key]) for key, value in data.items()}


def load_config(schema: type, path: str | Path | None = None):
    """An instance of the dataclass ``schema``: its defaults, overridden by the YAML mapping in ``path``
    (:func:`read_config`).

    Args:
        schema: the config dataclass.
        path: the YAML file (None: the defaults).

    Returns:
        the config.

    Raises:
        ValueError: as :func:`read_config`.
        TypeError: as :func:`read_config`.
    """
    config = schema()
    if path is None:
        return config
    return dataclasses.replace(config, **read_config(schema, path))


def dump_config(config, path: str | Path) -> None:
    """Writes the resolved config as YAML that :func:`load_config` reads back.

    Args:
        config: the config dataclass instance.
        path: the file to write.
    """
    Path(path).write_text(yaml_dump_typed(config), encoding="utf-8")
