"""The committed runs' numbers (``docs/<name>/results.json``) against their smoke references (tests/published.py):
that every committed run has one, that the comparison fails where it should, that each test the comparison is
folded into runs the committed config, and the smoke runs of the folders no other test runs."""

import copy
import dataclasses
import importlib
import sys

import pytest
from published import FOLDERS, ROOT, assert_matches, differences, reference, run_smoke

from acpp_drake import cli


def test_every_committed_run_has_a_smoke_reference_and_its_config():
    committed = {path.parent.name for path in (ROOT / "docs").glob("*/results.json")}
    assert committed == set(FOLDERS)  # a new docs folder needs its entry in published.FOLDERS and a reference
    for name, folder in FOLDERS.items():
        assert (ROOT / "docs" / name / "config.yaml").is_file() and (ROOT / "experiments" / folder.program).is_file()
        assert isinstance(reference(name), dict) and reference(name), name


def perturbed(results: dict, path: tuple, change) -> dict:
    """A deep copy of ``results`` with the value at ``path`` (keys and indices) replaced by ``change(value)``."""
    copied = copy.deepcopy(results)
    parent = copied
    for key in path[:-1]:
        parent = parent[key]
    parent[path[-1]] = change(parent[path[-1]])
    return copied


def test_the_comparison_fails_on_a_moved_number_a_changed_key_string_or_length_and_nothing_else():
    """On the ACPP reproduction's reference: each kind of change a published number could undergo is found,
    named by its path; a change inside the tolerance (rtol 1e-6) and a wall-clock field are not."""
    expected = reference("acpp_lbr4p")
    assert differences(copy.deepcopy(expected), expected) == []
    cond = ("model", "cond_M_qd")
    assert differences(perturbed(expected, cond, lambda x: x * (1 + 1e-7)), expected) == []  # inside rtol 1e-6
    (moved,) = differences(perturbed(expected, cond, lambda x: x * (1 + 1e-5)), expected)
    assert moved.startswith(".model.cond_M_qd: expected ") and "relative change 1e-05" in moved
    torque = ("simulation_3", "pd", "max_abs_torque")
    assert differences(perturbed(expected, (*torque, 3), lambda x: -x), expected)[0].startswith(
        ".simulation_3.pd.max_abs_torque[3]: "
    )
    assert differences(perturbed(expected, torque, lambda x: x[:-1]), expected) == [
        ".simulation_3.pd.max_abs_torque: expected 7 entries, got 6"
    ]
    added = perturbed(expected, ("model",), lambda entry: {**entry, "new_number": 1.0})
    assert differences(added, expected) == [".model: keys added ['new_number'], removed []"]
    removed = perturbed(expected, ("model",), lambda entry: {k: v for k, v in entry.items() if k != "cond_M_qd"})
    assert differences(removed, expected) == [".model: keys added [], removed ['cond_M_qd']"]
    assert differences(perturbed(expected, ("model", "name"), lambda _: "iiwa14"), expected) == [
        ".model.name: expected 'lbr4p', got 'iiwa14'"
    ]
    count = ("simulation_3", "acpp", "samples_below_beta")
    assert differences(perturbed(expected, count, lambda n: n + 1), expected)  # counts exactly
    assert differences(perturbed(expected, count, float), expected)  # an int turned float is a change
    never = ("simulation_3", "idfl", "settling_time_1e-3")  # IDFL never settles: None
    assert expected[never[0]][never[1]][never[2]] is None
    assert differences(perturbed(expected, never, lambda _: 50.0), expected)
    faults = reference("lcm_faults")
    assert differences(perturbed(faults, ("wall_time_s",), lambda t: 10 * t), faults) == []  # a wall time
    assert differences(perturbed(faults, ("wall_time_s",), str), faults) == [
        ".wall_time_s: expected a number (a wall-clock measurement), got " + repr(str(faults["wall_time_s"]))
    ]
    assert (
        differences(1e-13, 0.0) == [] and differences([float("nan"), float("inf")], [float("nan"), float("inf")]) == []
    )
    assert differences(1e-11, 0.0) == ["(top level): expected 0.0, got 1e-11 (expected zero)"]  # the floor is 1e-12
    with pytest.raises(AssertionError, match=r"docs/acpp_lbr4p: the smoke run differs .* in 1 place"):
        assert_matches("acpp_lbr4p", perturbed(expected, cond, lambda x: 2 * x))


def resolved_config(folder, argv, tmp_path):
    """The program's config for a command line, as it runs (``--smoke``), as a dict."""
    sys.path.insert(0, str(ROOT / "experiments"))
    module = importlib.import_module(folder.program.removesuffix(".py"))
    schema = getattr(module, folder.schema)
    _, config = cli.load_experiment(
        schema, module.DEFAULT_CONFIG, "out", "", ["--smoke", *argv, "--out", str(tmp_path / "out")]
    )
    return module, dataclasses.asdict(config)


@pytest.mark.filterwarnings("ignore::acpp_drake.analysis.GainRuleWarning")  # the LBR4+'s rule, as documented
@pytest.mark.parametrize("name", sorted(name for name, folder in FOLDERS.items() if folder.folded))
def test_each_fold_runs_the_committed_config(name, tmp_path):
    """The existing smoke test a comparison is folded into runs the program with the config of the committed
    run (its --config resolves, in --smoke, to what ``--config docs/<name>/config.yaml`` resolves to), but for
    the keys the fold names with the reason the compared numbers do not depend on them."""
    folder = FOLDERS[name]
    if folder.config.endswith(".yaml"):
        argv = ["--config", str(ROOT / folder.config)]
    elif folder.config:
        (tmp_path / "fold.yaml").write_text(folder.config)
        argv = ["--config", str(tmp_path / "fold.yaml")]
    else:
        argv = []
    module, committed = resolved_config(folder, ["--config", str(ROOT / "docs" / name / "config.yaml")], tmp_path)
    _, folded = resolved_config(folder, argv, tmp_path)
    assert set(folded) == set(committed)
    differing = {key for key in committed if folded[key] != committed[key]}
    assert differing <= set(folder.unused), {key: (folded[key], committed[key]) for key in differing}
    if "durations" in differing:  # the run lengths, min(durations[i], duration), are the same
        lengths = []
        for config_argv in (argv, ["--config", str(ROOT / "docs" / name / "config.yaml")]):
            config = module.prepare(["--smoke", *config_argv, "--out", str(tmp_path / "out")])[0]
            lengths.append([min(duration, config.duration) for duration in config.durations])
        assert lengths[0] == lengths[1] == [3.0] * 5


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(name for name, folder in FOLDERS.items() if not folder.folded))
def test_the_smoke_run_of_a_committed_config_gives_the_reference_numbers(name, tmp_path):
    """The folders no other smoke test runs: the program with ``--smoke --config docs/<name>/config.yaml``."""
    assert_matches(name, run_smoke(name, tmp_path / "out"))
