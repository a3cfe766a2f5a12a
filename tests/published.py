"""The published numbers, guarded: each committed ``docs/<name>/results.json`` has a smoke reference here.

Every folder of ``docs/`` with a ``results.json`` was written by one program with the ``config.yaml`` beside it
(:data:`FOLDERS`). Its smoke form, ``experiments/<program>.py --smoke --config docs/<name>/config.yaml``, runs the
same code on short horizons; its ``results.json`` is committed as ``tests/published_smoke/<name>.json``. The
tests compare a fresh smoke run with it (:func:`assert_matches`), so a change that moves a number the docs
publish fails a test instead of passing CI: a moved smoke number is how a moved published number shows before
the long run is redone.

Tolerances (:func:`differences`): every float within ``rtol`` 1e-6 of the reference, with an absolute floor of
1e-12 (quantities that are rounding noise, e.g. the difference between the compiled and the Python law, 4e-16);
integers (counts), booleans, None and strings exactly; the structure exactly (the same keys, the same list
lengths: a key added or removed fails). Only wall-clock measurements (:data:`WALL_CLOCK`) are exempt from the
value check (they must still be numbers): no path, date or version is written to any ``results.json``.

Where the comparison runs (:data:`FOLDERS`): folded into the existing smoke test of the same program and
config where there is one (the program's shipped config resolves to the committed run's ``config.yaml``;
``test_published_numbers`` checks that for every fold, so a fold that stopped testing the committed config
fails there), else in a smoke run of its own in ``test_published_numbers`` (the second circle, the held-out
seed, the natural law over LCM: about 40 s on 2 cores). Two folds compare part of the run, by their nature:

- ``lcm_loop``: its test also runs ``--realtime`` (on shorter real-time settings); that section holds
  wall-clock measurements only and is left out (the reference, without ``--realtime``, has it null);
- ``robustness_arms``: its test runs two of the seven arms (the planar arm, the UR5), and the study's keys and
  those two arms' entries are compared. Each arm's study is a separate run of ``robustness_lbr4p.py`` with
  the same seed, so they are the committed run's; the other five arms' smoke runs (about 70 s on 2 cores) are
  not run, and their entries in the reference are not compared. The per-arm ``docs/robustness_arms/<arm>/
  results.json`` have no reference: the top-level file's entry per arm summarises them.

Regenerate the references on purpose, after a change that is meant to move the numbers (then redo the
docs' full runs, or say in the commit why not), from the repository's root:

    DRAKE_ALLOW_NETWORK=meshcat .venv/bin/python tests/published.py [NAME ...]

(all folders without a NAME); it runs each smoke form above and writes ``tests/published_smoke/<name>.json``.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REFERENCES = ROOT / "tests" / "published_smoke"


@dataclass(frozen=True)
class Folder:
    """How a committed ``docs/<name>`` run is reproduced in smoke form and where that is compared.

    Args:
        program: the program that wrote it (``experiments/<program>``).
        schema: the program's config dataclass.
        folded: the existing smoke test that compares it (``file::test``), or None: a run of its own in
            ``test_published_numbers``.
        config: what that test passes as ``--config``: a repository path, or the text of the file it writes
            ("" for no ``--config``: the shipped config).
        unused: the config keys where the folded test's config differs from ``docs/<name>/config.yaml``, each
            with why the compared numbers do not depend on it.
    """

    program: str
    schema: str
    folded: str | None = None
    config: str = ""
    unused: dict = field(default_factory=dict)


SHORT_REALTIME = "realtime_duration: 0.2\nrealtime_periods: [0.005]\nrealtime_attempts: 1\n"
TWO_ARMS = "arms: [planar3, ur5]\n"

FOLDERS = {
    "acpp_lbr4p": Folder(
        "acpp_lbr4p.py", "AcppExperimentConfig", "test_experiments::test_acpp_smoke_writes_every_output"
    ),
    "aosc_planar3": Folder(
        "aosc_planar3.py", "AoscExperimentConfig", "test_experiments::test_aosc_smoke_writes_every_output"
    ),
    "payload_lbr4p": Folder(
        "payload_lbr4p.py",
        "PayloadExperimentConfig",
        "test_experiments::test_payload_smoke_writes_every_output_and_the_natural_law_stays_physical",
    ),
    "stability_lbr4p": Folder(
        "stability_lbr4p.py",
        "StabilityExperimentConfig",
        "test_experiments::test_stability_smoke_predicts_and_checks_the_largest_stable_periods",
    ),
    "task_space_planar3": Folder(
        "task_space_planar3.py",
        "TaskSpaceExperimentConfig",
        "test_experiments::test_task_space_smoke_writes_every_output_and_the_natural_law_stays_physical[None]",
    ),
    "task_space_lbr4p": Folder(
        "task_space_planar3.py",
        "TaskSpaceExperimentConfig",
        "test_experiments::test_task_space_smoke_writes_every_output_and_the_natural_law_stays_physical"
        "[task_space_lbr4p.yaml]",
        "experiments/configs/task_space_lbr4p.yaml",
    ),
    "task_space_planar3_second_circle": Folder("task_space_planar3.py", "TaskSpaceExperimentConfig"),
    "robustness_lbr4p": Folder(
        "robustness_lbr4p.py",
        "RobustnessExperimentConfig",
        "test_experiments::test_robustness_smoke_on_processes_and_dask_gives_the_same_results_and_resumes",
        unused={
            "durations": "the committed run gives the durations its shipped config derives; each run's length is "
            "min(durations[i], duration) and --smoke sets duration to smoke_duration, so both run 3 s "
            "(test_published_numbers checks the lengths)"
        },
    ),
    "robustness_heldout_seed1": Folder("robustness_lbr4p.py", "RobustnessExperimentConfig"),
    "robustness_arms": Folder(
        "robustness_arms.py",
        "RobustnessArmsConfig",
        "test_experiments::test_the_arms_study_smoke_writes_a_recommendation_per_arm",
        TWO_ARMS,
        unused={
            "arms": "two of the seven arms run; each arm's study is a run of its own with the same seed, and "
            "only their entries are compared"
        },
    ),
    "lcm_loop": Folder(
        "lcm_loop.py",
        "LcmLoopConfig",
        "test_lcm::test_the_lcm_loop_experiment_in_smoke_mode_writes_every_output",
        SHORT_REALTIME,
        unused={
            key: "read by --realtime only, whose section (wall-clock measurements) is left out of the comparison"
            for key in ("realtime_duration", "realtime_periods", "realtime_attempts")
        },
    ),
    "lcm_loop_natural": Folder("lcm_loop.py", "LcmLoopConfig"),
    "lcm_faults": Folder("lcm_faults.py", "LcmFaultsConfig", "test_safety::test_the_fault_study_in_smoke_mode"),
}

RTOL, ATOL = 1e-6, 1e-12

WALL_CLOCK = {  # key: why its value is not compared
    "wall_time_s": "the run's wall time: the machine and its load decide it",
    "achieved_realtime_rate": "simulated over wall time of an unpaced run: the machine and its load decide it",
}


def reference(name: str) -> dict:
    """The committed smoke reference of ``docs/<name>``."""
    return json.loads((REFERENCES / f"{name}.json").read_text())


def differences(fresh, expected, path: str = "") -> list[str]:
    """Every difference of ``fresh`` from ``expected`` beyond the tolerances (module docstring), one line each."""
    where = path or "(top level)"
    if isinstance(expected, dict):
        if not isinstance(fresh, dict):
            return [f"{where}: expected an object, got {type(fresh).__name__}"]
        found = []
        if set(fresh) != set(expected):
            added, removed = sorted(set(fresh) - set(expected)), sorted(set(expected) - set(fresh))
            found.append(f"{where}: keys added {added}, removed {removed}")
        for key in expected:
            if key in fresh:
                if key in WALL_CLOCK:
                    if not isinstance(fresh[key], (int, float)) or isinstance(fresh[key], bool):
                        found.append(f"{path}.{key}: expected a number (a wall-clock measurement), got {fresh[key]!r}")
                    continue
                found += differences(fresh[key], expected[key], f"{path}.{key}")
        return found
    if isinstance(expected, list):
        if not isinstance(fresh, list):
            return [f"{where}: expected a list, got {type(fresh).__name__}"]
        if len(fresh) != len(expected):
            return [f"{where}: expected {len(expected)} entries, got {len(fresh)}"]
        return [line for i, (a, b) in enumerate(zip(fresh, expected)) for line in differences(a, b, f"{path}[{i}]")]
    if type(fresh) is not type(expected):
        return [f"{where}: expected {expected!r} ({type(expected).__name__}), got {fresh!r} ({type(fresh).__name__})"]
    if isinstance(expected, float):
        if fresh == expected or (math.isnan(expected) and math.isnan(fresh)):  # the same, infinities too
            return []
        if abs(fresh - expected) <= ATOL + RTOL * abs(expected):
            return []
        change = f"relative change {(fresh - expected) / expected:.3g}" if expected else "expected zero"
        return [f"{where}: expected {expected!r}, got {fresh!r} ({change})"]
    return [] if fresh == expected else [f"{where}: expected {expected!r}, got {fresh!r}"]


def assert_matches(name: str, fresh: dict, expected: dict | None = None) -> None:
    """Fails, listing the first differences, unless ``fresh`` matches ``expected`` (default: the committed
    smoke reference of ``docs/<name>``)."""
    found = differences(fresh, reference(name) if expected is None else expected)
    assert not found, (
        f"docs/{name}: the smoke run differs from tests/published_smoke/{name}.json in {len(found)} place(s) "
        "(a published number moved: if on purpose, regenerate the reference, tests/published.py, and redo the "
        "docs' run):\n" + "\n".join(found[:30])
    )


def smoke_command(name: str, out: Path) -> list[str]:
    """The smoke form of the committed run of ``docs/<name>``."""
    program = FOLDERS[name].program
    config = ROOT / "docs" / name / "config.yaml"
    return [sys.executable, str(ROOT / "experiments" / program), "--smoke", "--config", str(config), "--out", str(out)]


def run_smoke(name: str, out: Path, timeout: float = 900) -> dict:
    """Runs the smoke form of ``docs/<name>`` into ``out`` and returns its results (a hang guard, no time bar)."""
    result = subprocess.run(smoke_command(name, out), capture_output=True, text=True, timeout=timeout)
    assert result.returncode == 0, result.stderr[-3000:]
    return json.loads((out / "results.json").read_text())


def main(argv: list[str]) -> None:
    """Regenerates the references of the folders named (all without a name)."""
    from acpp_drake.arms.specs import offline_package_cache

    os.environ.setdefault("DRAKE_ALLOW_NETWORK", "meshcat")
    offline_package_cache()  # as the test session: the programs it starts inherit it
    unknown = sorted(set(argv) - set(FOLDERS))
    if unknown:
        raise SystemExit(f"published.py: no such docs folder {unknown}; expected some of {sorted(FOLDERS)}")
    REFERENCES.mkdir(exist_ok=True)
    for name in argv or FOLDERS:
        with tempfile.TemporaryDirectory() as folder:
            results = run_smoke(name, Path(folder) / "out")
        (REFERENCES / f"{name}.json").write_text(json.dumps(results, indent=1) + "\n")
        print(f"tests/published_smoke/{name}.json: {FOLDERS[name].program} --smoke --config docs/{name}/config.yaml")


if __name__ == "__main__":
    main(sys.argv[1:])
