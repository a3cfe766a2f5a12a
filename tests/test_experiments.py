"""Each experiment program in its smoke configuration, run as a user runs it (a subprocess). Where the run is
the smoke form of a committed docs/<name> run, its results.json is also compared with the committed smoke
reference (tests/published.py: a published number cannot move silently)."""

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from published import FOLDERS, assert_matches, reference

from acpp_drake.config import load_config

ROOT = Path(__file__).resolve().parents[1]

# Every test that runs a program in a subprocess is marked slow (`pytest -m 'not slow'` leaves them out); the
# unit tests of the programs' set-up (prepare, config keys) are not, so that quick runs keep them.


def run(script, *arguments, timeout=900):  # a hang guard, not a time bar
    """The program as a user runs it. No wall time is asserted: a shared machine's load decides it."""
    result = subprocess.run(
        [sys.executable, str(ROOT / "experiments" / script), *map(str, arguments)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    return result


@pytest.fixture(scope="module")
def acpp_smoke(tmp_path_factory):
    out = tmp_path_factory.mktemp("acpp") / "out"
    result = run("acpp_lbr4p.py", "--smoke", "--meshcat", "--out", out)
    assert result.returncode == 0, result.stderr
    return out, result


@pytest.mark.slow
def test_acpp_smoke_writes_every_output(acpp_smoke):
    out, result = acpp_smoke
    assert "[29/29]" in result.stdout  # one progress line per finished run
    for name in ["results.json", "REPORT.md", "sensitivity.png"] + [
        f"fig{i}_{s}.png"
        for i, s in [
            (1, "estimates"),
            (2, "sampling_sweep"),
            (3, "error_norm"),
            (4, "joint_configurations"),
            (5, "singular_values_idfl"),
            (6, "condition_numbers"),
        ]
    ]:
        assert (out / name).stat().st_size > 1000, name
    for controller in ["idfl", "pd", "acpp", "adaptive", "drake_idc"]:
        assert (out / f"replay_{controller}.html").stat().st_size > 100_000
    sys.path.insert(0, str(ROOT / "experiments"))
    from acpp_lbr4p import AcppExperimentConfig

    resolved = load_config(AcppExperimentConfig, out / "config.yaml")
    assert resolved.duration == 2.0 and resolved.kp == 9.0 and resolved.period == 0.025
    results = json.loads((out / "results.json").read_text())
    assert_matches("acpp_lbr4p", results)  # the shipped config is docs/acpp_lbr4p's (test_published_numbers)
    assert list(results) == ["model", "simulation_1", "simulation_2", "simulation_3", "sensitivity", "comparisons"]
    assert list(results["simulation_3"]) == ["idfl", "pd", "acpp", "adaptive", "drake_idc"]
    assert 2.0e4 < results["model"]["cond_M_qd"] < 2.3e4
    assert results["model"]["true_reflected_inertia"][0] == pytest.approx(1.836)
    for name in ["idfl", "pd", "acpp", "adaptive", "drake_idc"]:
        run_result = results["simulation_3"][name]
        for key in ["final_error_norm", "settling_time_1e-3", "settling_time_1e-6", "max_abs_torque", "cond_M_final"]:
            assert key in run_result, (name, key)
        assert len(run_result["max_abs_torque"]) == 7
    for name in ["acpp", "adaptive"]:
        for key in [
            "cond_M_plus_estimate_final",
            "negative_joints",
            "min_estimate",
            "samples_below_beta",
            "min_eig_M_plus_estimate",
            "samples_not_positive_definite",
        ]:
            assert key in results["simulation_3"][name], (name, key)
    for setup in ["paper_setup", "beta_1e-3"]:
        sweep = results["simulation_2"][setup]
        assert sweep["T"] == [0.05, 0.025, 0.01, 0.005] and len(sweep["negative_joints"]) == 4
    assert set(results["sensitivity"]) == {"x0.25", "x0.5", "x2", "iiwa14_estimate"}
    logs = np.load(out / "logs" / f"{results_run_name(out)}.npz")
    assert logs["t"][-1] == pytest.approx(2.0) and logs["q"].shape[1] == 7
    assert "| paper's claim | ours | verdict |" in (out / "REPORT.md").read_text()


def results_run_name(out):
    return sorted(p.stem for p in (out / "logs").glob("acpp_T0.025_ott2008_x1_*_beta0.015.npz"))[0]


@pytest.mark.slow
def test_acpp_smoke_results_are_byte_identical_when_repeated(acpp_smoke, tmp_path):
    out, _ = acpp_smoke
    serial = tmp_path / "serial.yaml"
    serial.write_text("workers: 1\n")
    again = run("acpp_lbr4p.py", "--smoke", "--config", serial, "--out", tmp_path / "again")  # no replay, one process
    assert again.returncode == 0, again.stderr
    assert (tmp_path / "again" / "results.json").read_bytes() == (out / "results.json").read_bytes()


@pytest.mark.slow
def test_aosc_smoke_writes_every_output(tmp_path):
    out = tmp_path / "aosc"
    result = run("aosc_planar3.py", "--smoke", "--meshcat", "--out", out)
    assert result.returncode == 0, result.stderr
    assert "[4/4]" in result.stdout
    for name in [
        "fig1_task_errors",
        "fig2_estimate_norms",
        "fig3_joint_velocities",
        "fig4_joint_torques",
        "fig5_d_hat",
        "comparison_task_error",
    ]:
        assert (out / f"{name}.png").stat().st_size > 10_000, name
    results = json.loads((out / "results.json").read_text())
    assert_matches("aosc_planar3", results)
    assert results["model"]["robust_regressor_columns"] == 27
    assert set(results["runs"]) == {"aosc", "osc_exact", "osc_wrong", "aosc_frozen"}
    for name, entry in results["runs"].items():
        for key in [
            "max_abs_z_after_20s",
            "rms_z_after_20s",
            "max_norm_z_last_10s",
            "max_abs_torque",
            "max_abs_joint_velocity",
        ]:
            assert key in entry, (name, key)
        assert (out / f"replay_{name}.html").stat().st_size > 100_000
    for name in ["osc_exact", "osc_wrong"]:
        assert results["runs"][name]["estimate_norms_final"] is None and results["runs"][name]["beta_hat_final"] is None
    for name in ["aosc", "aosc_frozen"]:
        entry = results["runs"][name]
        assert entry["min_psi_d_phi_d_hat"] > 0 and entry["samples_psi_d_phi_d_hat_not_positive"] == 0
        assert set(entry["estimate_norms_final"]) == {"phi_d_hat", "phi_n_hat"} and entry["beta_hat_final"] > 0
    assert "| paper's claim | ours | verdict |" in (out / "REPORT.md").read_text()
    again = run("aosc_planar3.py", "--smoke", "--out", tmp_path / "again")
    assert again.returncode == 0, again.stderr
    assert (tmp_path / "again" / "results.json").read_bytes() == (out / "results.json").read_bytes()


@pytest.mark.slow
def test_benchmark_program_runs_and_writes_every_figure(tmp_path):
    """Benchmarks are not tests: this keeps benchmarks/run.py working and asserts no timing."""
    figures = tmp_path / "benchmarks.json"
    result = subprocess.run(
        [
            sys.executable,
            str(ROOT / "benchmarks" / "run.py"),
            "--quick",
            "--json",
            str(figures),
            "--programs",
            "stability_lbr4p.py",
        ],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert result.returncode == 0, result.stderr
    data = json.loads(figures.read_text())
    controllers = {"idfl", "pd", "acpp", "acpp_box", "acpp_natural", "adaptive", "drake_idc"}
    assert all(data[f"{name}_over_drake_idc"] > 0 for name in controllers) and data["quick"] is True
    assert set(data["compiled_over_drake_idc"]) == {"idfl", "pd", "acpp", "acpp_box", "acpp_natural", "adaptive"}
    full = {"slotine_li_gradient_77", "slotine_li_natural_77", "task_space_gradient_77", "task_space_natural_77"}
    assert set(data["update_us"]) == controllers | {"aosc_planar3", "osc_planar3"} | full
    assert [row["n"] for row in data["scaling"]] == [3, 7, 14, 28]
    assert "experiment_wall_s" not in data and set(data["smoke_wall_s"]) == {
        "stability_lbr4p"
    }  # the smoke runs the tests make: timed there
    assert set(data["floor"]) == {
        "python_update_us",
        "acpp_drake_calls_us",
        "drake_idc_loop_step_us",
        "drake_update_us",
        "budget_1.2x_us",
    }
    assert set(data["natural_update_parts"]) == {"drake", "numba"}
    assert all(
        set(parts) == {"update_us", "wrench_maps_us", "pseudo_inertia_steps_us"}
        for parts in data["natural_update_parts"].values()
    )
    updates = data["full_parameter_update_us"]
    assert updates["default_backend"] == "numba" and updates["natural"] == updates["natural_numba"] > 0
    assert {
        f"{rule}_{backend}"
        for rule in ("natural", "gradient", "task_space_natural", "natural_bounded")
        for backend in ("drake", "numba")
    } < set(updates)
    assert data["natural_full_parameter_over_drake_idc"] > 0


@pytest.mark.slow
def test_payload_smoke_writes_every_output_and_the_natural_law_stays_physical(tmp_path):
    out = tmp_path / "out"
    result = run("payload_lbr4p.py", "--smoke", "--meshcat", "--out", out)
    assert result.returncode == 0, result.stderr
    for name in [
        "results.json",
        "REPORT.md",
        "config.yaml",
        "fig1_tracking_error.png",
        "fig2_payload_mass.png",
        "fig3_pseudo_inertia_eigenvalues.png",
        "fig4_min_eig_M_hat.png",
    ]:
        assert (out / name).stat().st_size > 500, name
    for name in ("natural_link7", "pd"):
        assert (out / f"replay_{name}.html").stat().st_size > 100_000
    results = json.loads((out / "results.json").read_text())
    assert_matches("payload_lbr4p", results)
    assert results["payload"]["mass"] == 3.0 and results["payload"]["center_of_mass_in_link7"] == [0.08, 0.0, 0.04]
    runs = results["runs"]
    assert set(runs) == {
        "idfl",
        "pd",
        "acpp",
        "gradient_all",
        "natural_all",
        "natural_link7",
        "gradient_all_high_gain",
        "natural_all_high_gain",
        "natural_all_high_gain_wide_step",
    }
    for name in ("natural_all", "natural_link7", "natural_all_high_gain"):
        assert runs[name]["samples_physically_inconsistent"] == 0 and runs[name]["min_eig_M_hat"] > 0
    assert runs["gradient_all"]["samples_physically_inconsistent"] > 0
    assert runs["pd"]["samples_physically_inconsistent"] is None and runs["pd"]["payload_mass_estimate_final"] is None
    assert runs["natural_all"]["rms_joint_error_last_20s"] < runs["acpp"]["rms_joint_error_last_20s"]
    identifiability = results["identifiability"]
    assert identifiability["link7_and_rotors"]["rank"] == 17 and identifiability["all_bodies_and_rotors"]["rank"] < 77


@pytest.mark.slow
def test_stability_smoke_predicts_and_checks_the_largest_stable_periods(tmp_path):
    out = tmp_path / "out"
    result = run("stability_lbr4p.py", "--smoke", "--out", out)
    assert result.returncode == 0, result.stderr
    results = json.loads((out / "results.json").read_text())
    assert_matches("stability_lbr4p", results)
    assert set(results["laws"]) == {"idfl", "pd", "acpp"}
    for law in ("pd", "acpp"):
        entry = results["laws"][law]
        assert 0.3 < entry["largest_stable_period"] < 0.6
        assert entry["simulation_below"]["stable"] and not entry["simulation_above"]["stable"]
    assert (out / "spectral_radius.png").stat().st_size > 1000 and "| law | largest stable T [s] |" in (
        out / "REPORT.md"
    ).read_text()


@pytest.mark.slow
def test_robustness_smoke_on_processes_and_dask_gives_the_same_results_and_resumes(tmp_path):
    pytest.importorskip("distributed")
    local, cluster = tmp_path / "local", tmp_path / "dask"
    result = run("robustness_lbr4p.py", "--smoke", "--out", local)
    assert result.returncode == 0, result.stderr
    result = run("robustness_lbr4p.py", "--smoke", "--dask", "local:2", "--out", cluster)
    assert result.returncode == 0, result.stderr
    assert (local / "results.json").read_bytes() == (cluster / "results.json").read_bytes()
    stored_runs = sorted((local / "runs").glob("*.npz"))
    assert len(stored_runs) == 24  # one per run: 2 draws x (4 + 8 laws) of the two designs
    for stored in stored_runs:  # what each worker kept of its run, identical too (NaN: no settling)
        a, b = np.load(stored), np.load(cluster / "runs" / stored.name)
        assert set(a.files) == {
            "settling_time",
            "final_error",
            "saturated_samples",
            "min_estimate",
            "min_eig_M_plus_estimate",
            "min_pseudo_inertia_eig",
        }
        assert all(np.array_equal(a[key], b[key], equal_nan=True) for key in a.files)
    results = json.loads((local / "results.json").read_text())
    assert_matches("robustness_lbr4p", results)
    assert results["study"] == {"computed": 24, "reused": 0, "failed": results["study"]["failed"]}
    designs = results["designs"]
    assert set(designs) == {"actuator_inertia", "model_errors"}
    assert set(designs["actuator_inertia"]["per_controller"]) == {"idfl", "pd", "acpp", "acpp_box"}
    laws = {"idfl", "pd", "acpp", "acpp_box", "acpp_natural", "adaptive", "slotine_li_gradient", "slotine_li_natural"}
    assert set(designs["model_errors"]["per_controller"]) == laws
    for design in designs.values():  # 3 s runs settle nothing: no law qualifies, and the report says why
        assert (
            design["recommended"] is None
            and design["per_period"]["recommended"] == [None] * 5
            and design["runner_up"] is None
        )
        assert design["recommended_reason"].startswith("no law qualifies on this arm at these periods")
    assert "**No law is recommended**: no law qualifies" in (local / "REPORT.md").read_text()
    for design in designs.values():
        assert design["per_period"]["T"] == [0.001, 0.005, 0.01, 0.025, 0.05]
        for law, entry in design["per_controller"].items():
            assert 0.0 <= entry["success_rate_ci95"][0] <= entry["success_rate"] <= entry["success_rate_ci95"][1] <= 1.0
            assert len(design["per_period"][law]) == 5
            assert (entry["min_eig_estimate_min"] is None) == (law in ("idfl", "pd"))
    natural = designs["model_errors"]["per_controller"]["slotine_li_natural"]
    assert (
        natural["failed_runs"] == 0
        and natural["min_eig_estimate_min"] > 0
        and natural["min_pseudo_inertia_eig_min"] > 0
    )
    assert set(designs["actuator_inertia"]["paired_settling_differences"]) == {"acpp_minus_pd", "acpp_minus_idfl"}
    assert set(designs["model_errors"]["rule_gains"]) == {"0.001", "0.005", "0.01", "0.025", "0.05"}
    for rule in designs["model_errors"]["rule_gains"].values():  # one gain per joint, K_p = alpha K_v
        assert len(rule["kp"]) == len(rule["kv"]) == 7 and np.allclose(
            rule["kp"], 1.5 * np.array(rule["kv"]), rtol=1e-12
        )
    counts = designs["model_errors"]["per_period"]["draws"]
    assert sum(counts) == 2 and max(counts) == 1  # balanced: two draws at two different periods
    assert len((local / "runs.csv").read_text().splitlines()) == 25
    for name in (
        "success_rate.png",
        "settling_times.png",
        "paired_differences.png",
        "min_eigenvalue_cdf.png",
        "REPORT.md",
    ):
        assert (local / name).stat().st_size > 500
    resumed = run("robustness_lbr4p.py", "--smoke", "--resume", "--out", local)
    assert resumed.returncode == 0, resumed.stderr
    again = json.loads((local / "results.json").read_text())
    assert again["study"]["computed"] == 0 and again["study"]["reused"] == 24
    assert again["designs"] == results["designs"]


@pytest.mark.slow
@pytest.mark.parametrize("config", [None, "task_space_lbr4p.yaml"])
def test_task_space_smoke_writes_every_output_and_the_natural_law_stays_physical(tmp_path, config):
    out = tmp_path / "out"
    options = ["--config", ROOT / "experiments" / "configs" / config] if config else ["--meshcat"]
    result = run("task_space_planar3.py", "--smoke", *options, "--out", out)
    assert result.returncode == 0, result.stderr
    for name in [
        "results.json",
        "REPORT.md",
        "config.yaml",
        "fig1_task_error.png",
        "fig2_nullspace_motion.png",
        "fig3_estimates.png",
    ]:
        assert (out / name).stat().st_size > 500, name
    results = json.loads((out / "results.json").read_text())
    assert_matches("task_space_lbr4p" if config else "task_space_planar3", results)
    runs = results["runs"]
    expected = {
        "slotine_li_natural",
        "slotine_li_gradient",
        "slotine_li_frozen",
        "slotine_li_exact",
        "task_space_acpp",
        "khatib_exact",
        "khatib_wrong",
    }
    assert set(runs) == (expected if config else expected | {"tee_yan"})
    if not config:
        assert (out / "replay_slotine_li_natural.html").stat().st_size > 100_000
    assert runs["slotine_li_natural"]["samples_physically_inconsistent"] == 0
    assert runs["slotine_li_exact"]["rms_task_error_last_5s"] < runs["slotine_li_frozen"]["rms_task_error_last_5s"]
    assert runs["khatib_exact"]["rms_task_error_last_5s"] < runs["khatib_wrong"]["rms_task_error_last_5s"]
    assert (
        runs["slotine_li_frozen"]["relative_model_error_final"]
        == runs["slotine_li_frozen"]["relative_model_error_initial"]
        > 0.3
    )
    assert runs["slotine_li_exact"]["relative_model_error_final"] == 0.0


@pytest.mark.slow
def test_robustness_smoke_on_a_separate_dask_scheduler_and_worker(tmp_path):
    """The README's cluster recipe: a worker that has not imported the experiment script unpickles its
    reducer by value (a module-level cache in the script once broke every run there)."""
    pytest.importorskip("distributed")
    scheduler_file = tmp_path / "scheduler.json"
    scheduler = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "distributed.cli.dask_scheduler",
            "--scheduler-file",
            str(scheduler_file),
            "--port",
            "0",
            "--no-dashboard",
        ],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    worker = None
    try:
        deadline = time.perf_counter() + 60.0
        while not scheduler_file.exists() and time.perf_counter() < deadline:
            time.sleep(0.2)
        address = json.loads(scheduler_file.read_text())["address"]
        worker = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1", "--no-dashboard"],
            cwd=tmp_path,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        result = run("robustness_lbr4p.py", "--smoke", "--dask", address, "--out", tmp_path / "out")
        assert result.returncode == 0, result.stderr
        results = json.loads((tmp_path / "out" / "results.json").read_text())
        assert results["study"]["computed"] == 24
        assert "serializ" not in (tmp_path / "out" / "runs.csv").read_text()
        entry = results["designs"]["model_errors"]["per_controller"]["slotine_li_natural"]
        assert entry["failed_runs"] == 0 and entry["min_eig_estimate_min"] is not None
    finally:
        for process in (worker, scheduler):
            if process is not None:
                process.terminate()
                process.wait(timeout=30)


@pytest.mark.parametrize(
    "config", sorted((ROOT / "experiments" / "configs" / "robustness_variants").glob("*.yaml")), ids=lambda p: p.stem
)
def test_every_robustness_variant_config_prepares_its_runs(config, tmp_path):
    """Each variant (ablations, the held-out seed) loads, passes every check and builds its laws."""
    sys.path.insert(0, str(ROOT / "experiments"))
    import robustness_lbr4p

    _, _, studies, _ = robustness_lbr4p.prepare(["--config", str(config), "--out", str(tmp_path / "out")])
    draws, laws, specs = studies["model_errors"]
    assert len(specs) == len(draws) * len(laws) and set(laws) <= {"slotine_li_gradient", "slotine_li_natural"}


def robustness_prepared(tmp_path, text: str):
    """The robustness program's prepared study for a config's text (nothing runs)."""
    sys.path.insert(0, str(ROOT / "experiments"))
    import robustness_lbr4p

    config = tmp_path / "study.yaml"
    config.write_text(text)
    return robustness_lbr4p, robustness_lbr4p.prepare(["--config", str(config), "--out", str(tmp_path / "out")])


def test_the_derived_payload_keeps_its_gravity_torque_a_fifth_of_every_limit_at_any_posture(tmp_path):
    """m = min_j 0.2 tau_j / (g d_j), d_j the chain from joint j's origin through every later joint origin (the
    URDF's <origin xyz> of each joint) to the payload's centre of mass: read here from the file's text."""
    import xml.etree.ElementTree as ElementTree

    module, (config, *_) = robustness_prepared(
        tmp_path, f"model: {ROOT / 'tests' / 'data' / 'arm4_limits.urdf'}\nperiods: [0.005]\n"
    )
    joints = [
        j
        for j in ElementTree.parse(ROOT / "tests" / "data" / "arm4_limits.urdf").getroot().iter("joint")
        if j.get("type") == "revolute"
    ]
    offsets = [np.linalg.norm([float(x) for x in j.find("origin").get("xyz").split()]) for j in joints]
    com = np.linalg.norm(config.payload_center_of_mass)
    levers = np.array([sum(offsets[j + 1 :]) + com for j in range(len(joints))])
    limits = np.array([float(j.find("limit").get("effort")) for j in joints])
    np.testing.assert_allclose(module.lever_arms(config.model, config.payload_center_of_mass), levers, rtol=1e-12)
    assert config.payload_mass_range == [
        0.0,
        np.floor(100 * (0.2 * limits / (9.81 * levers)).min()) / 100,
    ]  # 1.91 kg: the levers bind here
    _, (planar, *_) = robustness_prepared(tmp_path, "model: planar3\nperiods: [0.005]\n")
    assert planar.payload_mass_range == [0.0, 0.0]  # a horizontal arm: gravity loads no joint


def test_the_derived_durations_follow_the_periods_and_cover_the_integral_action(tmp_path):
    module, (config, _, plan, rules) = robustness_prepared(
        tmp_path, f"model: {ROOT / 'tests' / 'data' / 'arm4_limits.urdf'}\nperiods: [0.005, 0.02]\ndraws: 4\n"
    )
    assert [sum(d["period"] == T for d in plan["model_errors"][0]) for T in (0.005, 0.02)] == [2, 2]
    for T, duration in zip(config.periods, config.durations):
        integral = module.analysis.integral_settling_time(
            config.model,
            config.q_d,
            rules[T].kp,
            config.alpha,
            plan["model_errors"][2][-1].upper_parameters,
            config.gradient_parameter_gain,
            module.expected_error(config),
            horizon=config.duration,
        )
        assert duration == min(
            config.duration, np.ceil(max(15.0, 12_000 * T, 20 * rules[T].time_constant, 3 * integral))
        )
    _, (lbr4p, *_) = robustness_prepared(tmp_path, "design: model_errors\n")
    assert lbr4p.durations == [15.0, 60.0, 120.0, 300.0, 600.0]  # the LBR4+'s: 12 000 samples (at least 15 s)


def test_a_config_key_of_several_types_takes_the_first_that_fits(tmp_path):
    from dataclasses import dataclass

    from acpp_drake.config import read_config

    @dataclass
    class Schema:
        rotor_bounds: str | list[float] | None = "arm"

    for text, value in (
        ("rotor_bounds: arm", "arm"),
        ("rotor_bounds: [0.1, 2]", [0.1, 2.0]),
        ("rotor_bounds: null", None),
    ):
        (tmp_path / "c.yaml").write_text(text)
        assert read_config(Schema, tmp_path / "c.yaml") == {"rotor_bounds": value}
    (tmp_path / "c.yaml").write_text("rotor_bounds: 3")
    with pytest.raises(TypeError, match=r"^config key 'rotor_bounds': expected str or list\[float\], got int 3"):
        read_config(Schema, tmp_path / "c.yaml")


@pytest.mark.slow
def test_the_arms_study_smoke_writes_a_recommendation_per_arm(tmp_path):
    pytest.importorskip("distributed")
    config = tmp_path / "arms.yaml"
    config.write_text(FOLDERS["robustness_arms"].config)  # two of the seven arms: planar3, ur5
    result = run("robustness_arms.py", "--smoke", "--config", config, "--out", tmp_path / "out")
    assert result.returncode == 0, result.stderr[-3000:]
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    assert list(results["arms"]) == ["planar3", "ur5"] and results["periods"] == [0.005, 0.01]
    committed = reference("robustness_arms")  # seven arms; each arm's study is a run of its own, same seed
    assert_matches(
        "robustness_arms", results, {**committed, "arms": {arm: committed["arms"][arm] for arm in results["arms"]}}
    )
    laws = {"idfl", "pd", "acpp", "acpp_box", "acpp_natural", "adaptive", "slotine_li_gradient", "slotine_li_natural"}
    for arm, entry in results["arms"].items():
        assert (tmp_path / "out" / arm / "REPORT.md").is_file() and set(entry["per_controller"]) == laws
        assert entry["recommended"] is None or entry["recommended"] in entry["per_controller"]
        assert isinstance(entry["recommended_reason"], str) and len(entry["per_period_recommended"]) == 2
    assert results["arms"]["ur5"]["name"] == "ur5" and results["arms"]["planar3"]["name"] == "planar 3-link arm"
    report = (tmp_path / "out" / "REPORT.md").read_text()
    assert "| [ur5](ur5/REPORT.md) |" in report and "LBR4+" not in report
    assert (tmp_path / "out" / "success_by_arm.png").stat().st_size > 10_000 and (
        tmp_path / "out" / "specs" / "ur5.yaml"
    ).is_file()
