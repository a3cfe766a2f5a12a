"""Running many run specs: a process-parallel (or Dask) executor that stores each finished run at once
(:class:`RunStore`, keyed by :func:`run_key`), records a failed run as a :class:`RunFailure`, and reports
progress.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import functools
import hashlib
import json
import multiprocessing
import os
import sys
import tempfile
import time
import types
from collections.abc import Callable
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from acpp_drake import __version__

__all__ = ["STORE_VERSION", "RunFailure", "RunStore", "execute_all", "progress_printer", "run_key", "timed"]


@dataclass(frozen=True)
class RunFailure:
    """A run whose simulation failed (``RuntimeError``: a diverging run, a non-finite torque, an integrator
    that gave up): its name and the message, in place of its logs.

    Args:
        name: the run's name.
        message: the error's message, on one line.
    """

    name: str
    message: str


def timed(run, record_failures: bool = False, reduce: Callable | None = None):
    """``(logs, wall time, outcome line)`` of one run, where it runs (a worker): ``logs`` reduced by
    ``reduce`` when given, so that only what the caller keeps travels back and is stored.

    Args:
        run: the run spec (its ``execute()`` gives the logs).
        record_failures: return a :class:`RunFailure` for a run that raises ``RuntimeError`` instead of raising.
        reduce: ``logs -> what is kept``, or None.

    Returns:
        ``(logs or RunFailure, wall time [s], outcome line)``.
    """
    start = time.perf_counter()
    try:
        logs = run.execute()
    except RuntimeError as error:
        if not record_failures:
            raise
        failure = RunFailure(run.name, " ".join(str(error).split()))
        return failure, time.perf_counter() - start, f"FAILED: {failure.message}"
    except Exception as error:  # a bug: keep it, and say which run met it
        error.add_note(f"in run {run.name!r}")
        raise
    wall = time.perf_counter() - start
    try:
        return (logs if reduce is None else reduce(logs)), wall, run.describe(logs)
    except Exception as error:
        error.add_note(f"in run {run.name!r} (reduce or describe)")
        raise


STORE_VERSION = 2
"""The version of what a stored run means: raised when a change of the library changes the result of a run whose
spec is the same (not at every release), so a store survives releases that change nothing it holds."""


def run_key(run, reduce: Callable | None = None) -> str:
    """A hash of what decides the run's result: its type, :data:`STORE_VERSION`, every field of its spec that is
    not at its default (a field added later with a default that changes nothing leaves every key as it was;
    nested dataclasses likewise) and, when there is one, the ``reduce`` of :func:`execute_all` by name, code and
    bound arguments. The run's file name in a :class:`RunStore`.

    Args:
        run: a run spec (a dataclass).
        reduce: the reducer of :func:`execute_all`, or None.

    Returns:
        20 hexadecimal digits.

    Raises:
        TypeError: if ``reduce`` is a lambda or a local function (its key would not be stable).
    """
    fields = {"type": type(run).__name__, "store": STORE_VERSION, "spec": _given_fields(run)}
    if reduce is not None:
        fields["reduce"] = _reducer_name(reduce)
    return hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()[:20]


def _given_fields(value):
    """A dataclass as the plain mapping of its fields that differ from their defaults (recursively); anything
    else as :func:`_plain` gives it."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        given = {}
        for field in dataclasses.fields(value):
            item = getattr(value, field.name)
            if field.default is not dataclasses.MISSING:
                default = field.default
            elif field.default_factory is not dataclasses.MISSING:
                default = field.default_factory()
            else:
                default = dataclasses.MISSING
            if default is dataclasses.MISSING or _plain(_given_fields(item)) != _plain(_given_fields(default)):
                given[field.name] = _given_fields(item)
        return given
    if isinstance(value, (list, tuple)):
        return [_given_fields(item) for item in value]
    if isinstance(value, dict):
        return {key: _given_fields(item) for key, item in value.items()}
    return _plain(value)


def _reducer_name(reduce) -> str:
    """The reducer's module, name, bound arguments and a hash of its code: an edited reducer keys new runs
    (so a resumed study never reuses what another version of it kept)."""
    if isinstance(reduce, functools.partial):
        bound = json.dumps([_plain(list(reduce.args)), _plain(dict(sorted(reduce.keywords.items())))])
        return f"{_reducer_name(reduce.func)}{bound}"
    code = getattr(reduce, "__code__", None)
    qualname = getattr(reduce, "__qualname__", "")
    if code is None or "<lambda>" in qualname or "<locals>" in qualname:
        raise TypeError(f"reduce: expected a module-level function or a functools.partial of one, got {reduce!r}")
    return f"{reduce.__module__}.{qualname}@{hashlib.sha256(_code_bytes(code)).hexdigest()[:12]}"


def _code_bytes(code) -> bytes:
    """The bytecode, names and constants of ``code``, nested code objects (a generator expression, a lambda)
    by their own bytes: the ``repr`` of a code object holds its memory address, which differs between
    processes, so it would key the same reducer differently in each."""
    constants = b"".join(_code_bytes(c) if isinstance(c, types.CodeType) else repr(c).encode() for c in code.co_consts)
    return code.co_code + constants + repr(code.co_names).encode()


def _plain(value):
    """``value`` with tuples as lists and numpy scalars as floats (a JSON-stable form of a spec)."""
    if isinstance(value, dict):
        return {key: _plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(item) for item in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


class RunStore:
    """Every finished run written at once to ``folder/<key>.npz`` (its logs, or what a ``reduce`` kept of
    them; :func:`run_key` with that ``reduce``) and ``folder/<key>.json`` (its
    spec, outcome and wall time), each atomically (a temporary file renamed into place), so an interrupted
    study loses no finished run and never leaves a half-written one. ``computed`` and ``reused`` list the
    run names of this session.

    Args:
        folder: the store's folder (created if needed).

    Raises:
        ValueError: if the folder cannot be created.
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise ValueError(f"folder: cannot create {str(self.folder)!r}: {error.strerror}") from None
        self.computed: list[str] = []
        self.reused: list[str] = []

    def _paths(self, run, reduce=None) -> tuple[Path, Path]:
        key = run_key(run, reduce)
        return self.folder / f"{key}.npz", self.folder / f"{key}.json"

    def has(self, run, reduce: Callable | None = None) -> bool:
        """Whether the store holds ``run`` (reduced by ``reduce``): its logs, or its recorded failure.

        Args:
            run: a run spec.
            reduce: the reducer it was stored with, or None.

        Returns:
            True when it can be loaded.
        """
        logs, meta = self._paths(run, reduce)
        return meta.is_file() and (logs.is_file() or json.loads(meta.read_text())["failed"] is not None)

    def save(self, run, logs, wall: float, reduce: Callable | None = None) -> None:
        """Writes ``run``'s logs (or failure) and its spec, outcome and wall time, each atomically.

        Args:
            run: a run spec.
            logs: its logs (a dict of arrays, reduced by ``reduce`` if given), or its :class:`RunFailure`.
            wall: its wall time [s].
            reduce: the reducer that made ``logs``, or None.
        """
        logs_path, meta_path = self._paths(run, reduce)
        failed = logs.message if isinstance(logs, RunFailure) else None
        if failed is None:
            with tempfile.NamedTemporaryFile(dir=self.folder, suffix=".npz", delete=False) as handle:
                np.savez_compressed(handle, **logs)
            os.replace(handle.name, logs_path)
        meta = {
            "name": run.name,
            "type": type(run).__name__,
            "spec": _plain(dataclasses.asdict(run)),
            "version": __version__,
            "failed": failed,
            "wall_s": wall,
        }
        with tempfile.NamedTemporaryFile(
            "w", dir=self.folder, suffix=".json", delete=False, encoding="utf-8"
        ) as handle:
            json.dump(meta, handle, indent=1, sort_keys=True)
        os.replace(handle.name, meta_path)

    def load(self, run, reduce: Callable | None = None):
        """What :meth:`save` wrote for ``run``.

        Args:
            run: a run spec.
            reduce: the reducer it was stored with, or None.

        Returns:
            its logs (a dict of arrays), or its :class:`RunFailure`.
        """
        logs_path, meta_path = self._paths(run, reduce)
        failed = json.loads(meta_path.read_text())["failed"]
        if failed is not None:
            return RunFailure(run.name, failed)
        with np.load(logs_path) as data:
            return {key: data[key] for key in data.files}


def execute_all(
    runs: list,
    workers: int = 2,
    progress: Callable[[str], None] | None = print,
    record_failures: bool = False,
    *,
    executor: concurrent.futures.Executor | None = None,
    store: RunStore | None = None,
    resume: bool = False,
    retries: int = 2,
    reduce: Callable[[dict], dict] | None = None,
) -> dict[str, dict[str, np.ndarray] | RunFailure]:
    """Runs every spec (a :class:`JointSpaceRun`, :class:`OperationalSpaceRun` or :class:`TaskSpaceRun`, or
    anything with ``name``, ``execute()`` and ``describe(logs)``); returns the logs keyed by run name, in input order.

    Where: ``executor`` (any ``concurrent.futures.Executor``, e.g. a Dask cluster's
    ``Client(address).get_executor(pure=False)``), else ``workers`` local processes (1: in this process).
    ``progress`` gets one line per finished run. A run whose simulation fails raises, and cancels the rest;
    with ``record_failures`` it is returned as a :class:`RunFailure` and the others go on (any other exception
    is a bug and still raises). With ``store`` every finished run is written at once (:class:`RunStore`),
    and with ``resume`` the runs already in it are read instead of computed. When a local worker process
    dies, its unfinished runs are submitted again to a new pool, up to ``retries`` times (a Dask cluster
    retries them itself). Ctrl-C cancels what has not started; every finished run is already stored.
    ``reduce`` (picklable: a module-level function or a ``functools.partial`` of one) maps each run's logs
    to what the caller keeps (a dict of arrays), in the worker: only that travels back and is stored, which
    a study that keeps a few numbers per run needs (a 25 s log at 1 kHz is ~10 MB to send and compress).
    The store keys a reduced run by its spec and its ``reduce`` (:func:`run_key`).

    Args:
        runs: the run specs (distinct names).
        workers: the local processes (an integer >= 1; ignored with ``executor``).
        progress: called with one line per finished run, or None.
        record_failures: return a failed run as a :class:`RunFailure` instead of raising.
        executor: any ``concurrent.futures.Executor`` to run on (e.g. a Dask cluster's
            ``Client(address).get_executor(pure=False)``), or None (``workers`` local processes).
        store: a :class:`RunStore` to write every finished run to, or None.
        resume: read the runs already in ``store`` instead of computing them.
        retries: how many times the unfinished runs of a dead local pool are submitted again.
        reduce: a picklable function (module-level, or a ``functools.partial`` of one) that maps each run's logs
            to the dict of arrays kept, in the worker; or None (the whole logs).

    Returns:
        each run's logs (or reduced logs, or :class:`RunFailure`), by name, in input order.

    Raises:
        ValueError: for a bad ``workers`` or ``retries``, ``resume`` without a store, or repeated run names.
        TypeError: for an ``executor`` or ``store`` of the wrong type, or a ``reduce`` that cannot be keyed in
            a store.
        RuntimeError: a run's failure, without ``record_failures``.
        concurrent.futures.process.BrokenProcessPool: when the local pool still dies after ``retries``.

    Example:
        One PD run of 2 s on the LBR4+, in this process:

        >>> import numpy as np
        >>> from acpp_drake import studies
        >>> q_d = (0.0, 1.0, 0.0, -1.2, 0.0, 0.5, 0.0)
        >>> run = studies.JointSpaceRun(name="pd", controller="pd", q0=(0.0,) * 7, q_d=q_d, duration=2.0,
        ...                             period=0.005, kp=50.0, kv=10.0)
        >>> logs = studies.execute_all([run], workers=1, progress=None)["pd"]
        >>> logs["q"].shape[1], bool(np.abs(logs["q"][-1] - q_d).max() < np.abs(q_d).max())
        (7, True)
    """
    if executor is None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers: expected an integer >= 1, got {workers!r}")
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ValueError(f"retries: expected an integer >= 0, got {retries!r}")
    if executor is not None and not isinstance(executor, concurrent.futures.Executor):
        raise TypeError(f"executor: expected a concurrent.futures.Executor, got {type(executor).__name__}")
    if store is not None and not isinstance(store, RunStore):
        raise TypeError(f"store: expected a RunStore, got {type(store).__name__}")
    if resume and store is None:
        raise ValueError("resume: needs a store to resume from")
    if store is not None and reduce is not None:
        _reducer_name(reduce)  # a stored reduced run is keyed by its reducer's code: refuse one without, now
    names = [run.name for run in runs]
    if len(set(names)) != len(names):
        raise ValueError("runs: every run needs a distinct name")
    results: dict = {}

    def report(run, logs, wall, outcome):
        results[run.name] = logs
        if store is not None:
            store.save(run, logs, wall, reduce)
            store.computed.append(run.name)
        if progress is not None:
            progress(f"[{len(results)}/{len(runs)}] {run.name}: {wall:.2f} s wall, {outcome}")

    pending = []
    for run in runs:
        if resume and store.has(run, reduce):
            results[run.name] = store.load(run, reduce)
            store.reused.append(run.name)
        else:
            pending.append(run)
    if executor is not None:
        _gather(executor, pending, record_failures, reduce, report)
    elif workers <= 1:
        for run in pending:
            report(run, *timed(run, record_failures, reduce))
    else:
        context = multiprocessing.get_context("spawn")
        for attempt in range(retries + 1):
            with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
                try:
                    _gather(pool, pending, record_failures, reduce, report)
                    break
                except BrokenProcessPool:
                    pending = [run for run in pending if run.name not in results]
                    if attempt == retries:
                        raise
    return {name: results[name] for name in names}


def _gather(executor, runs, record_failures, reduce, report) -> None:
    """Submits ``runs`` to ``executor`` and reports each as it finishes; cancels the rest on any exception."""
    futures = {executor.submit(timed, run, record_failures, reduce): run for run in runs}
    try:
        for future in concurrent.futures.as_completed(futures):
            report(futures[future], *future.result())
    except BaseException:
        for future in futures:
            future.cancel()
        raise


def progress_printer(total: int) -> Callable[[str], None]:
    """The ``progress`` of :func:`execute_all`: a tqdm bar with an ETA when tqdm is installed, else ``print``
    (one line per finished run).

    Args:
        total: the number of runs.

    Returns:
        A function of each finished run's line.
    """
    try:
        from tqdm import tqdm
    except ImportError:
        return print
    bar = tqdm(total=total, unit="run", file=sys.stdout, mininterval=1.0)

    def update(line: str) -> None:
        bar.update(1)
        bar.set_postfix_str(line.split(":")[0])

    return update
