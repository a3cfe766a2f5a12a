"""Sweeps on any executor: every finished run stored at once, resumed studies compute only what is
missing, a dead worker's runs are retried, and a Dask cluster gives the same bytes as local processes."""

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest
from runs_helpers import DiesOnce

from acpp_drake import studies
from acpp_drake.arms.effects import PlantEffects
from acpp_drake.studies.executor import RunStore, execute_all, run_key
from acpp_drake.studies.specs import JointSpaceRun

Q0 = (0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0)
QD = (0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0)


def specs(count=3):
    base = JointSpaceRun(name="pd", controller="pd", q0=Q0, q_d=QD, duration=0.3, period=0.01, kp=9.0, kv=6.0)
    return [dataclasses.replace(base, name=f"pd_{k}", kp=9.0 + k) for k in range(count)]


def same_logs(a, b):
    return set(a) == set(b) and all(np.array_equal(a[key], b[key]) for key in a)


def test_a_resumed_study_computes_only_the_missing_runs(tmp_path):
    runs = specs()
    store = RunStore(tmp_path / "runs")
    first = execute_all(runs, workers=1, progress=None, store=store)
    assert store.computed == ["pd_0", "pd_1", "pd_2"] and len(list((tmp_path / "runs").glob("*.npz"))) == 3
    (tmp_path / "runs" / f"{run_key(runs[1])}.json").unlink()  # as if the study had stopped before it
    again = RunStore(tmp_path / "runs")
    resumed = execute_all(runs, workers=1, progress=None, store=again, resume=True)
    assert again.computed == ["pd_1"] and again.reused == ["pd_0", "pd_2"]
    assert all(same_logs(first[name], resumed[name]) for name in first)  # identical to the uninterrupted study
    assert not list((tmp_path / "runs").glob("*.tmp*"))  # atomic writes leave no temporary file
    other = dataclasses.replace(runs[0], kv=7.0)
    assert run_key(other) != run_key(runs[0]) and run_key(dataclasses.replace(runs[0])) == run_key(runs[0])


def test_a_killed_worker_process_still_yields_every_run(tmp_path):
    runs = specs(3)
    dying = DiesOnce(name="dies_once", run=dataclasses.replace(runs[0], name="dies_once"), flag=str(tmp_path / "flag"))
    store = RunStore(tmp_path / "runs")
    results = execute_all([dying, *runs[1:]], workers=2, progress=None, store=store)
    assert (tmp_path / "flag").exists()  # the worker did die once
    assert set(results) == {"dies_once", "pd_1", "pd_2"} and all("q" in logs for logs in results.values())
    assert sorted(store.computed) == ["dies_once", "pd_1", "pd_2"]


def test_processes_and_a_dask_cluster_give_the_same_bytes(tmp_path):
    distributed = pytest.importorskip("distributed")
    os.environ.setdefault("DASK_TEMPORARY_DIRECTORY", str(tmp_path / "dask"))
    runs = specs(4)
    local = execute_all(runs, workers=2, progress=None)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            remote = execute_all(runs, progress=None, executor=client.get_executor(pure=False))
    assert all(same_logs(local[name], remote[name]) for name in local)


def test_an_error_names_its_run_and_bad_arguments_are_refused(tmp_path):
    broken = dataclasses.replace(specs(1)[0], name="no_such_law", controller="bogus")
    with pytest.raises(ValueError, match="controller") as error:
        execute_all([broken], workers=1, progress=None)
    assert "in run 'no_such_law'" in error.value.__notes__[0]
    with pytest.raises(ValueError, match="^resume: needs a store"):
        execute_all(specs(1), workers=1, resume=True)
    with pytest.raises(TypeError, match="^executor: "):
        execute_all(specs(1), executor="cluster")
    with pytest.raises(TypeError, match="^monitor: expected a bool"):
        dataclasses.replace(specs(1)[0], monitor="no").execute()


def final_state(scale, logs):
    """A reducer for the test: what a study would keep of a run (module level, so it pickles)."""
    return {"final_q": scale * logs["q"][-1], "samples": np.array(len(logs["t"]))}


def test_a_reduce_runs_in_the_workers_and_keys_the_store(tmp_path):
    import functools

    runs = specs(3)
    full = execute_all(runs, workers=1, progress=None)
    reduce = functools.partial(final_state, 2.0)
    store = RunStore(tmp_path / "runs")
    kept = execute_all(runs, workers=2, progress=None, store=store, reduce=reduce)
    for name in full:
        assert same_logs(kept[name], final_state(2.0, full[name]))
    assert run_key(runs[0], reduce) != run_key(runs[0]) != run_key(runs[0], functools.partial(final_state, 3.0))
    again = RunStore(tmp_path / "runs")
    resumed = execute_all(runs, workers=1, progress=None, store=again, resume=True, reduce=reduce)
    assert again.reused == ["pd_0", "pd_1", "pd_2"] and all(same_logs(kept[name], resumed[name]) for name in kept)
    other = RunStore(tmp_path / "runs")
    execute_all(runs[:1], workers=1, progress=None, store=other, resume=True)  # no reduce: another run
    assert other.computed == ["pd_0"]


def test_a_reducer_that_cannot_be_keyed_by_its_code_is_refused_before_any_run(tmp_path):
    with pytest.raises(TypeError, match="^reduce: expected a module-level function"):
        run_key(specs(1)[0], lambda logs: logs)
    store = RunStore(tmp_path / "runs")
    with pytest.raises(TypeError, match="^reduce: expected a module-level function"):
        execute_all(specs(1), workers=1, progress=None, reduce=lambda logs: logs, store=store)
    assert store.computed == [] and not list((tmp_path / "runs").iterdir())


def test_a_run_without_the_monitor_logs_the_same_motion_and_estimates_and_no_conditioning():
    spec = dataclasses.replace(
        specs(1)[0], name="acpp", controller="acpp", initial_estimate=(0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02)
    )
    watched, bare = spec.execute(), dataclasses.replace(spec, monitor=False).execute()
    assert set(watched) - set(bare) == {
        "singular_values",
        "condition_number",
        "estimated_condition_number",
        "estimated_min_eigenvalue",
    }
    assert set(bare) <= set(watched)
    for key in ("q", "v", "torque", "estimate"):
        np.testing.assert_array_equal(bare[key], watched[key])


def test_a_reducer_with_a_generator_expression_keys_the_same_in_every_process():
    """A nested code object's repr holds its address: the key must not depend on it."""
    import subprocess
    import sys

    code = (
        f"import functools, sys; sys.path.insert(0, {str(Path(__file__).resolve().parent)!r}); import runs_helpers; from acpp_drake.studies import executor;"
        "print(executor._reducer_name(functools.partial(runs_helpers.reduce_with_generator, 2.0)))"
    )
    names = {
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
        for _ in range(2)
    }
    assert len(names) == 1 and "reduce_with_generator" in names.pop()


def test_a_dask_address_is_checked_before_any_run():
    assert studies.check_dask_address(None) is None
    assert (
        studies.check_dask_address("local:2") == "local:2"
        and studies.check_dask_address("tcp://10.0.0.1:8786") == "tcp://10.0.0.1:8786"
    )
    for bad in ("scheduler", "8786"):  # neither local:N nor host:port
        with pytest.raises(ValueError, match="^--dask: expected a scheduler address"):
            studies.check_dask_address(bad)
    with studies.executor_for(None) as executor:
        assert executor is None


def test_a_store_written_before_a_new_defaulted_field_is_reused(tmp_path):
    """The key holds the fields that differ from their defaults and the store version, not the library version:
    a spec class that gains a field whose default changes nothing keys its runs as before; a field set away from
    its default, a nested change or a new store version keys them anew."""
    from acpp_drake.studies import executor as module

    @dataclasses.dataclass(frozen=True)
    class Spec:
        name: str
        gain: float = 1.0
        effects: PlantEffects | None = None

    @dataclasses.dataclass(frozen=True)
    class SpecWithNewField:
        name: str
        gain: float = 1.0
        effects: PlantEffects | None = None
        friction: float = 0.0  # added in a later release

    SpecWithNewField.__name__ = Spec.__name__  # the same class, a release later
    old, new = (
        Spec("a", 2.0, PlantEffects(position_noise=1e-4)),
        SpecWithNewField("a", 2.0, PlantEffects(position_noise=1e-4)),
    )
    assert run_key(old) == run_key(new)
    assert run_key(SpecWithNewField("a", 2.0, PlantEffects(position_noise=1e-4), friction=0.1)) != run_key(old)
    assert run_key(Spec("a", 2.0, PlantEffects(position_noise=2e-4))) != run_key(old) != run_key(Spec("a"))
    assert run_key(Spec("a", 1.0)) == run_key(Spec("a"))  # a value given at its default is the default
    version = module.STORE_VERSION
    try:
        module.STORE_VERSION = version + 1
        bumped = run_key(old)
    finally:
        module.STORE_VERSION = version
    assert bumped != run_key(old)
