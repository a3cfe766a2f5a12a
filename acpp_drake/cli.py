"""The command-line conventions shared by the experiment programs."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import re
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

from acpp_drake import arms
from acpp_drake.config import load_config, read_config
from acpp_drake.validation import positive_scalar

__all__ = [
    "check_output_folder",
    "config_keys",
    "load_experiment",
    "parse_arguments",
    "prepare_output_folder",
    "resolve_model",
    "run_program",
    "write_json",
]


def parse_arguments(description: str, default_out: str, argv=None, extra: Callable | None = None) -> argparse.Namespace:
    """The common options; ``extra(parser)`` may add a program's own.

    Args:
        description: the program's description (``--help``).
        default_out: the default output folder (``--out``).
        argv: the arguments to parse (None: ``sys.argv[1:]``).
        extra: a function of the ``argparse.ArgumentParser`` that adds the program's own options (optional).

    Returns:
        the parsed options (``config``, ``out``, ``smoke``, ``meshcat`` and the program's own).
    """
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument(
        "--config",
        type=Path,
        help="YAML file overriding keys of the shipped config (unknown keys rejected); a model: other than the "
        "shipped one derives the arm-specific keys it does not give from that model",
    )
    parser.add_argument("--out", type=Path, default=Path(default_out), help=f"output folder (default {default_out})")
    parser.add_argument("--smoke", action="store_true", help="short horizons, for a quick check of the pipeline")
    parser.add_argument(
        "--meshcat",
        action="store_true",
        help="also write Meshcat replays (replay_<run>.html): self-contained web pages that play the logged motion "
        "in any browser, offline; drawn from the logs after the runs, so they do not change any result",
    )
    if extra is not None:
        extra(parser)
    return parser.parse_args(argv)


def load_experiment(
    schema: type, default_config: Path, default_out: str, description: str, argv=None, extra: Callable | None = None
):
    """Parses the command line and loads the experiment's config: ``(arguments, config)``.

    ``--config`` overrides the keys of ``default_config`` (the shipped one) that it gives. A ``model`` in
    it other than the shipped config's (a relative path is read from the config file's folder) resets the
    schema's ``MODEL_KEYS`` (the arm-specific keys: start, target, estimates, ...) that it does not give to
    the schema's defaults, null: derived from the model (:mod:`acpp_drake.arms.setups`), so that a config of one
    line, ``model: my_arm.urdf``, runs the program on that arm. ``--smoke`` caps ``config.duration`` at ``config.smoke_duration``.
    Checks the keys every experiment config has (``duration``, ``accuracy``, ``workers``) and that the
    output folder could be created; nothing is written: the program creates the folder
    (:func:`prepare_output_folder`) once every check has passed, so a rejected command line leaves nothing.

    Args:
        schema: the experiment's config dataclass.
        default_config: the shipped config file.
        default_out: the default output folder (``--out``).
        description: the program's description (``--help``).
        argv: the arguments to parse (None: ``sys.argv[1:]``).
        extra: a function of the ``argparse.ArgumentParser`` that adds the program's own options (optional).

    Returns:
        ``(arguments, config)``, the parsed options and an instance of ``schema``.

    Raises:
        ValueError: for an unknown key, a missing or unreadable config file or model, a ``duration``,
            ``accuracy`` or ``smoke_duration`` not > 0, ``workers`` below 1, or an output folder that cannot be
            created.
        TypeError: for a config value of the wrong type.
    """
    arguments = parse_arguments(description, default_out, argv, extra)
    config = load_config(schema, default_config)
    if arguments.config:
        given = read_config(schema, arguments.config)
        shipped_model = getattr(config, "model", None)
        config = dataclasses.replace(config, **given)
        if "model" in given:
            config.model = resolve_model(config.model, Path(arguments.config).parent)
            if config.model != shipped_model:  # the shipped config's arm-specific keys are not this arm's
                for field in dataclasses.fields(schema):
                    if field.name in getattr(schema, "MODEL_KEYS", ()) and field.name not in given:
                        setattr(config, field.name, _default(field))
    if arguments.smoke:
        config.duration = min(config.duration, positive_scalar(config.smoke_duration, "smoke_duration"))
    positive_scalar(config.duration, "duration")
    positive_scalar(config.accuracy, "accuracy")
    if config.workers < 1:
        raise ValueError(f"workers: must be >= 1, got {config.workers}")
    check_output_folder(arguments.out)
    return arguments, config


def _default(field: dataclasses.Field):
    return field.default_factory() if field.default_factory is not dataclasses.MISSING else field.default


def resolve_model(model: str, folder: Path) -> str:
    """The config's ``model``: a shipped name as it is, a relative path read from ``folder`` (the config
    file's) if the file is there, else from the working directory; checked to exist (ValueError naming
    ``model``).

    Args:
        model: the config's ``model`` value.
        folder: the config file's folder.

    Returns:
        the shipped name, or the model file's absolute path.

    Raises:
        ValueError: if the file does not exist or is not a .urdf/.sdf/.yaml file.
    """
    if model in arms.MODEL_FILES:
        return model
    path = Path(model).expanduser()
    if not path.is_absolute() and (folder / path).is_file():
        path = folder / path
    arms.model_file(str(path))
    return str(path.resolve())


@contextlib.contextmanager
def config_keys(keys: dict[str, str]) -> Iterator[None]:
    """Reports bad values under the config key they came from.

    Inside the block, a ``ValueError``/``TypeError`` whose message starts with a library parameter of
    ``keys`` (``{"period": "sweep_periods[1]"}``) is raised again starting with the config key instead:
    ``sweep_periods[1]: must be finite and > 0, got -1.0``, not ``period: ...``.

    Args:
        keys: the config key to report for each library parameter's name.

    Yields:
        None, to the ``with`` block.

    Raises:
        ValueError: raised again, renamed, from a ``ValueError`` of the block that names a parameter of
            ``keys``.
        TypeError: likewise, from a ``TypeError``.
    """
    try:
        yield
    except (ValueError, TypeError) as error:
        match = re.match(r"([A-Za-z_][A-Za-z0-9_]*): ", str(error))
        if match is None or match.group(1) not in keys:
            raise
        raise type(error)(f"{keys[match.group(1)]}: {str(error)[match.end() :]}") from None


def check_output_folder(path: Path) -> Path:
    """Checks, without creating anything, that ``path`` is a writable folder or could be created as one.

    Args:
        path: the output folder.

    Returns:
        ``path`` itself.

    Raises:
        ValueError: if the nearest existing ancestor (or ``path``) is not a folder, or not writable.
    """
    existing = path
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if existing != path and existing.is_dir() and os.access(existing, os.W_OK | os.X_OK):
        return path
    if not existing.is_dir():
        raise ValueError(f"--out: cannot create {str(path)!r}: {str(existing)!r} is not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ValueError(f"--out: {str(existing)!r} is not a writable folder")
    return path


def prepare_output_folder(path: Path) -> Path:
    """Creates ``path`` if needed and checks that it can be written; raises ValueError naming it otherwise.

    Args:
        path: the output folder.

    Returns:
        ``path`` itself.

    Raises:
        ValueError: if the folder cannot be created or is not writable.
    """
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ValueError(f"--out: cannot create {str(path)!r}: {error.strerror}") from None
    if not path.is_dir() or not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"--out: {str(path)!r} is not a writable folder")
    return path


def write_json(data, path: Path) -> None:
    """Writes ``data`` deterministically (same input, same bytes).

    Args:
        data: JSON-serialisable data (no NaN or infinity: they raise ``ValueError``).
        path: the file to write (UTF-8, indented by 2, a final newline).
    """
    path.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")


def run_program(program: str, prepare: Callable[[], object], execute: Callable[[object], None]) -> None:
    """``execute(prepare())``. Bad input found by ``prepare`` (ValueError/TypeError) exits 2, and a failed
    simulation in ``execute`` (RuntimeError) exits 1, each with a single line on stderr. Anything else is
    a bug and keeps its traceback.

    Args:
        program: the program's name, the start of the message on stderr.
        prepare: checks the input and returns what ``execute`` takes.
        execute: runs the program on what ``prepare`` returned.

    Raises:
        SystemExit: with code 2 after a ``ValueError``/``TypeError`` in ``prepare``, code 1 after a
            ``RuntimeError`` in ``execute``.
    """
    try:
        prepared = prepare()
    except (ValueError, TypeError) as error:
        print(f"{program}: error: {error}", file=sys.stderr)
        sys.exit(2)
    try:
        execute(prepared)
    except RuntimeError as error:
        print(f"{program}: run failed: {' '.join(str(error).split())}", file=sys.stderr)
        sys.exit(1)
