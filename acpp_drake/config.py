"""Experiment configs: flat dataclasses read from YAML with every key checked by name and type."""

import dataclasses
import types
import typing
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load


@dataclasses.dataclass
class AcppSetPointGains:
    """The ACPP paper's section 4 set-point and gains (angles in rad, inertias in kg m^2): the keys every
    experiment on that task shares; each experiment's config dataclass derives from it and adds its own."""

    q_d: list[float] = dataclasses.field(default_factory=lambda: [0.0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0.0, 0.0, 0.0])
    kp: float = 9.0
    kv: float = 6.0
    alpha: float = 1.5
    adaptation_gain: float = 0.15
    beta: float = 0.015
    initial_estimate: list[float] = dataclasses.field(default_factory=lambda: [0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02])


def _describe(value) -> str:
    return f"{type(value).__name__} {value!r}"


def _convert(key: str, value, annotation):
    """Returns ``value`` converted to ``annotation`` or raises a TypeError naming ``key``."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(annotation)
        if value is None and type(None) in options:
            return None
        (annotation,) = [option for option in options if option is not type(None)]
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
    raise TypeError(f"config key '{key}': unsupported field type {annotation}")


def load_config(schema: type, path: str | Path | None = None):
    """An instance of the dataclass ``schema``: its defaults, overridden by the YAML mapping in ``path``.

    Unknown keys raise ``ValueError``; a value of the wrong type raises ``TypeError``; both name the key.
    """
    config = schema()
    if path is None:
        return config
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"config: file {str(path)!r} does not exist")
    try:
        data = yaml_load(filename=str(path))
    except yaml.YAMLError as error:
        raise ValueError(f"config: {str(path)!r} is not valid YAML: {' '.join(str(error).split())}") from None
    if data is None:
        return config
    if not isinstance(data, dict):
        raise ValueError(f"config: {str(path)!r} must hold a mapping of keys, got {type(data).__name__}")
    hints = typing.get_type_hints(schema)
    unknown = sorted(set(data) - set(hints))
    if unknown:
        raise ValueError(f"config: unknown key(s) {unknown} in {str(path)!r}; known keys: {sorted(hints)}")
    converted = {key: _convert(key, value, hints[key]) for key, value in data.items()}
    return dataclasses.replace(config, **converted)


def dump_config(config, path: str | Path) -> None:
    """Writes the resolved config as YAML that :func:`load_config` reads back."""
    Path(path).write_text(yaml_dump_typed(config), encoding="utf-8")
