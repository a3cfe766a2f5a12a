"""The examples under examples/: each script run as a user runs it (a subprocess, shortened where it has a
``--duration``), its figures and results.json, one physical number each; and the tutorial notebook executed
cell by cell."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

pytestmark = pytest.mark.slow  # subprocess runs of whole programs: `pytest -m 'not slow'` leaves them out


def run_example(script, out, *arguments, timeout=900):  # a hang guard, not a time bar: a loaded 2-core machine is slow
    """Runs ``examples/<script> --out <out> <arguments>`` and returns ``(stdout, results.json)``."""
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / script), "--out", str(out), *map(str, arguments)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout, json.loads((out / "results.json").read_text())


def assert_figure(path):
    assert path.is_file(), path
    assert path.stat().st_size > 1000, path


def test_acpp_own_arm_identifies_the_urdf_reflected_inertia(tmp_path):
    stdout, results = run_example("acpp_own_arm.py", tmp_path, "--duration", 8)
    assert_figure(tmp_path / "acpp_own_arm.png")
    assert "true eta r^2" in stdout and "final estimate" in stdout
    # The URDF's rotor_inertia * gear_ratio^2 (5e-5, 4e-5, 2e-5 kg m^2 x 100^2), read back by the library.
    assert results["true_reflected_inertia"] == pytest.approx([0.5, 0.4, 0.2])
    # A moving trajectory excites every joint: the estimate approaches the truth (within 15 % in 8 s,
    # from 0.05 kg m^2), and the tracking error is small.
    assert np.allclose(results["final_estimate"], results["true_reflected_inertia"], rtol=0.15)
    assert results["final_error_norm"] < 2e-3


def test_conditioning_monitor_shows_the_estimate_improves_conditioning(tmp_path):
    stdout, results = run_example("conditioning_monitor.py", tmp_path, "--duration", 5)
    assert_figure(tmp_path / "condition_numbers.png")
    assert "cond(M(q) + diag(a_hat))" in stdout
    assert 2.0e4 < results["cond_M_qd"] < 2.3e4  # the link-only LBR4+ at the paper's q_d (README, ERRATA A4)
    assert results["cond_true_final"] < 10.0  # links + true reflected inertia: well conditioned
    # ACPP's estimate lowers cond(M + diag(a_hat)) by more than two orders of magnitude, and keeps
    # M + diag(a_hat) positive definite along the whole run.
    assert results["cond_M_plus_estimate_final"] < results["cond_M_final"] / 100
    assert results["min_eig_M_plus_estimate"] > 0.0


def test_task_space_circle_exact_model_is_far_better_than_the_wrong_one(tmp_path):
    stdout, results = run_example("task_space_circle.py", tmp_path, "--duration", 12)
    assert_figure(tmp_path / "task_space_circle.png")
    assert "wrong model" in stdout
    exact, wrong = results["exact"], results["wrong"]
    assert exact["max_error_norm_after_settling"] < 1e-4  # only the 1 ms sampling floor is left
    assert exact["max_error_norm_after_settling"] < wrong["max_error_norm_after_settling"] / 100


def test_task_space_circle_refuses_a_circle_out_of_reach(tmp_path):
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / "task_space_circle.py"), "--out", str(tmp_path), "--center", "2.9", "0"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert result.returncode == 2 and "must lie between" in result.stderr


def test_parameter_sweep_prints_a_table_and_every_period_settles(tmp_path):
    stdout, results = run_example("parameter_sweep.py", tmp_path, "--duration", 12, "--periods", 0.05, 0.01)
    assert_figure(tmp_path / "parameter_sweep.png")
    assert "[2/2]" in stdout and "settles to 1e-3 [s]" in stdout
    assert list(results) == ["acpp_T0.05", "acpp_T0.01"]
    for row in results.values():
        # The paper's set-up settles to 1e-3 rad in about 9.6 s whatever T (README: 9.6 s at 25 ms).
        assert 9.0 < row["settling_time_1e-3"] < 10.5
        assert row["final_error_norm"] < 1e-3


def test_tutorial_notebook_executes_without_errors(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    notebook = nbformat.read(EXAMPLES / "tutorial.ipynb", as_version=4)
    nbformat.validate(notebook)
    for cell in notebook.cells:  # committed with every output stripped
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None
    client = nbclient.NotebookClient(
        notebook, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()  # raises CellExecutionError on the first failing cell
    errors = [
        output
        for cell in notebook.cells
        if cell.cell_type == "code"
        for output in cell.outputs
        if output.output_type == "error"
    ]
    assert errors == []
    text = "".join(
        output.get("text", "") for cell in notebook.cells if cell.cell_type == "code" for output in cell.outputs
    )
    assert "cond(M(q_d)), links only" in text and "final ||q - q_d||" in text
    assert (tmp_path / "out" / "tutorial" / "replay_acpp.html").stat().st_size > 100_000


def test_task_space_adaptive_closes_the_gap_to_the_exact_model(tmp_path):
    stdout, results = run_example("task_space_adaptive.py", tmp_path, "--duration", 15)
    assert_figure(tmp_path / "task_space_adaptive.png")
    assert "adaptation lowers the error" in stdout
    natural, frozen, exact = results["natural"], results["frozen"], results["exact"]
    # 12 s of natural adaptation from a x0.5 model: far below the frozen estimates, physical throughout.
    assert natural["rms_error_last_5s"] < frozen["rms_error_last_5s"] / 10
    assert exact["rms_error_last_5s"] < natural["rms_error_last_5s"]
    assert natural["min_pseudo_inertia_eigenvalue"] > 0
    assert frozen["final_link_masses"] == [0.25, 0.25, 0.25] and exact["final_link_masses"] == [0.5, 0.5, 0.5]
