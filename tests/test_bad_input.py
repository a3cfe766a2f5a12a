"""A catalogue of bad inputs: each is refused at once, with a ValueError/TypeError naming the parameter
(library) or exit code 2 and one line on stderr (programs); and numerical faults are reported, not drawn."""

import dataclasses
import importlib
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.trajectories import PiecewisePolynomial

from acpp_drake import arms, diagrams
from acpp_drake.arms.effects import PlantEffects
from acpp_drake.config import load_config
from acpp_drake.controllers import (
    AdaptiveActuatorInertiaController,
    AdaptiveOperationalSpaceController,
    IDFLController,
    OperationalSpaceController,
    PDController,
    SampledInverseDynamicsController,
)
from acpp_drake.controllers.compiled import CompiledController
from acpp_drake.diagrams import build_joint_space_loop, simulate
from acpp_drake.studies.executor import execute_all
from acpp_drake.studies.specs import JointSpaceRun
from acpp_drake.trajectories import CircleTaskTrajectory, JointTrajectorySource, SinusoidalTorque

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"


def lbr4p():
    return arms.make_control_plant("lbr4p")


def unfinalized():
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModels(str(arms.model_file("lbr4p")))
    return plant


def floating():
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModelsFromString(
        "<robot name='box'><link name='box'><inertial><mass value='1'/>"
        "<inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='1'/></inertial></link></robot>",
        "urdf",
    )
    plant.Finalize()
    return plant


ADAPTIVE = dict(kp=9, kv=6, alpha=1.5, adaptation_gain=0.15, initial_estimate=0.05, period=0.025, beta=0.015)
AOSC = dict(
    frame="planar3_tip",
    task_rows=(0, 1),
    kz=2,
    knu=4,
    gamma=0.5,
    gamma_d=0.1,
    gamma_n=0.8,
    epsilon=1.6,
    initial_beta=0.01,
    initial_phi_d=0.5,
    phi_d_min=0.01,
)


def adaptive(**change):
    return lambda: AdaptiveActuatorInertiaController(lbr4p(), **{**ADAPTIVE, **change})


def aosc(**change):
    return lambda: AdaptiveOperationalSpaceController(arms.make_control_plant("planar3"), **{**AOSC, **change})


LIBRARY = [
    ("kp <= 0", lambda: IDFLController(lbr4p(), kp=0.0, kv=6, period=0.025), ValueError, "kp"),
    ("kv of the wrong size", lambda: PDController(lbr4p(), kp=9, kv=np.ones(6), period=0.025), ValueError, "kv"),
    (
        "non-symmetric kp",
        lambda: IDFLController(lbr4p(), kp=np.triu(np.ones((7, 7))) + 7 * np.eye(7), kv=6, period=0.025),
        ValueError,
        "kp",
    ),
    (
        "indefinite kv",
        lambda: PDController(lbr4p(), kp=9, kv=np.diag([1, 1, 1, 1, 1, 1, -1.0]), period=0.025),
        ValueError,
        "kv",
    ),
    ("kp as text", lambda: IDFLController(lbr4p(), kp="nine", kv=6, period=0.025), TypeError, "kp"),
    ("T <= 0", lambda: IDFLController(lbr4p(), kp=9, kv=6, period=0.0), ValueError, "period"),
    ("T not a number", lambda: PDController(lbr4p(), kp=9, kv=6, period="25 ms"), TypeError, "period"),
    ("beta <= 0", adaptive(beta=-0.01), ValueError, "beta"),
    ("beta missing for ACPP", adaptive(beta=None), ValueError, "beta"),
    ("a_m_hat(0) < beta", adaptive(initial_estimate=[0.05] * 6 + [0.01]), ValueError, "initial_estimate"),
    ("non-finite a_m_hat(0)", adaptive(initial_estimate=[np.inf] * 7), ValueError, "initial_estimate"),
    ("unknown projection", adaptive(projection="clip"), ValueError, "projection"),
    ("projection not a string", adaptive(projection=1), TypeError, "projection"),
    ("alpha a bool", adaptive(alpha=True), TypeError, "alpha"),
    (
        "plant not finalized",
        lambda: IDFLController(unfinalized(), kp=9, kv=6, period=0.025),
        ValueError,
        "control_plant",
    ),
    (
        "plant not fully actuated",
        lambda: PDController(arms.make_control_plant(DATA / "no_actuators.urdf"), kp=9, kv=6, period=0.025),
        ValueError,
        "control_plant",
    ),
    ("floating base", lambda: IDFLController(floating(), kp=9, kv=6, period=0.025), ValueError, "control_plant"),
    ("not a plant", lambda: IDFLController("lbr4p", kp=9, kv=6, period=0.025), TypeError, "control_plant"),
    (
        "Drake IDC kp <= 0",
        lambda: SampledInverseDynamicsController(lbr4p(), kp=-9, kv=6, period=0.025),
        ValueError,
        "kp",
    ),
    ("missing model file", lambda: arms.make_control_plant(ROOT / "models" / "missing.urdf"), ValueError, "model"),
    ("unknown model name", lambda: arms.make_true_plant("kuka"), ValueError, "model"),
    ("unknown actuator set", lambda: arms.make_true_plant("lbr4p", actuator_set="ott2009"), ValueError, "actuator_set"),
    (
        "negative reflected-inertia scale",
        lambda: arms.make_true_plant("lbr4p", reflected_inertia_scale=-2.0),
        ValueError,
        "reflected_inertia_scale",
    ),
    (
        "reflected inertia of the wrong size",
        lambda: arms.make_control_plant("lbr4p", reflected_inertia=[0.1] * 6),
        ValueError,
        "reflected_inertia",
    ),
    ("set-point of the wrong size", lambda: JointTrajectorySource(np.zeros(6), 7), ValueError, "desired"),
    (
        "trajectory of the wrong size",
        lambda: JointTrajectorySource(PiecewisePolynomial(np.zeros((3, 1))), 7),
        ValueError,
        "desired",
    ),
    ("eps >= lambda_min(K_nu)", aosc(epsilon=4.0), ValueError, "epsilon"),
    ("phi_d(0) below its bound", aosc(initial_phi_d=0.0), ValueError, "initial_phi_d"),
    ("beta_hat(0) <= 0", aosc(initial_beta=0.0), ValueError, "initial_beta"),
    ("adapt not a bool", aosc(adapt="yes"), TypeError, "adapt"),
    ("circle radius <= 0", lambda: CircleTaskTrajectory(radius=0.0), ValueError, "radius"),
    ("null-space frequency <= 0", lambda: SinusoidalTorque([0.1] * 3, 0.0, 0.0), ValueError, "angular_frequencies"),
    (
        "unknown run controller",
        lambda: JointSpaceRun("x", "lqr", (0,) * 7, (0,) * 7, 1.0, 0.025, 9, 6).make_controller(),
        ValueError,
        "controller",
    ),
    (
        "controller for another model",
        lambda: build_joint_space_loop(
            PDController(arms.make_control_plant("planar3"), kp=9, kv=6, period=0.025), np.zeros(7)
        ),
        ValueError,
        "controller",
    ),
    (
        "uncontrollable task rows",
        lambda: OperationalSpaceController(
            arms.make_control_plant("planar3"), frame="planar3_tip", task_rows=(0, 1, 2), kz=2, knu=4
        ),
        ValueError,
        "task_rows",
    ),
    ("uncontrollable task rows, adaptive", aosc(task_rows=(0, 2)), ValueError, "task_rows"),
    ("workers not an integer", lambda: execute_all([], workers="2"), ValueError, "workers"),
    ("negative retries", lambda: execute_all([], workers=1, retries=-1), ValueError, "retries"),
    (
        "a law CompiledController does not know",
        lambda: CompiledController(SampledInverseDynamicsController(lbr4p(), kp=9, kv=6, period=0.025), True),
        TypeError,
        "source",
    ),
]


@pytest.mark.parametrize("build, error, name", [case[1:] for case in LIBRARY], ids=[case[0] for case in LIBRARY])
def test_library_refuses_bad_input(build, error, name):
    with pytest.raises(error, match=rf"^{re.escape(name)}:"):  # the message starts with the parameter
        build()


def program(script, *arguments):
    return subprocess.run(
        [sys.executable, str(ROOT / "experiments" / script), *map(str, arguments)],
        capture_output=True,
        text=True,
        timeout=900,
    )


PROGRAMS = [
    ("unknown YAML key", "acpp_lbr4p.py", "kp: 9\nkq: 3\n", "config: unknown key(s) ['kq']"),
    ("wrongly typed YAML key", "acpp_lbr4p.py", "kp: nine\n", "config key 'kp': expected a number"),
    ("list where a number goes", "acpp_lbr4p.py", "beta: [0.01]\n", "config key 'beta': expected a number"),
    ("YAML syntax error", "acpp_lbr4p.py", "kp: [1, 2\n", "config: "),
    ("negative T in YAML", "acpp_lbr4p.py", "period: -0.025\n", "period: "),
    ("a_m_hat(0) below beta in YAML", "acpp_lbr4p.py", "beta: 0.5\n", "initial_estimate: "),
    ("q_d of the wrong size", "acpp_lbr4p.py", "q_d: [0, 1, 2]\n", "q_d: "),
    ("run shorter than 10 periods", "acpp_lbr4p.py", "duration: 0.1\n", "duration: "),
    (
        "unknown actuator set in YAML",
        "acpp_lbr4p.py",
        "sensitivity_actuator_sets: [ott2009]\n",
        "sensitivity_actuator_sets[0]: expected one of",
    ),
    ("not a mapping", "acpp_lbr4p.py", "- 1\n- 2\n", "config: "),
    ("AOSC unknown key", "aosc_planar3.py", "Kz: 2\n", "config: unknown key(s) ['Kz']"),
    ("AOSC eps >= lambda_min(K_nu)", "aosc_planar3.py", "epsilon: 5.0\n", "epsilon: "),
    ("AOSC log period not a multiple of T", "aosc_planar3.py", "log_period: 0.0015\n", "log_period: "),
    ("AOSC circle radius 0", "aosc_planar3.py", "radius: 0.0\n", "radius: "),
    (
        "AOSC null-space amplitudes of the wrong size",
        "aosc_planar3.py",
        "nullspace_amplitudes: [0.1]\n",
        "nullspace_amplitudes: ",
    ),
]


@pytest.mark.parametrize("script, text, message", [case[1:] for case in PROGRAMS], ids=[case[0] for case in PROGRAMS])
def test_programs_exit_2_with_one_line(tmp_path, script, text, message):
    config = tmp_path / "config.yaml"
    config.write_text(text)
    result = program(script, "--smoke", "--config", config, "--out", tmp_path / "out")
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert f"{script}: error: {message}" in result.stderr


def test_programs_refuse_a_missing_config_and_an_unwritable_output(tmp_path):
    result = program("acpp_lbr4p.py", "--config", tmp_path / "missing.yaml")
    assert result.returncode == 2 and "error: config: file" in result.stderr and "Traceback" not in result.stderr
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    result = program("aosc_planar3.py", "--smoke", "--out", blocker / "out")
    assert result.returncode == 2 and "error: --out: " in result.stderr and "Traceback" not in result.stderr


def test_diverging_run_stops_with_the_controller_and_the_time():
    """ERRATA A8: with T = 0.2 s and every true reflected inertia scaled by 0.25, the sampled PD loop goes
    unstable (at the wrist)."""
    run = JointSpaceRun(
        name="pd_T0.2",
        controller="pd",
        q0=(0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0),
        q_d=(0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0),
        duration=50.0,
        period=0.2,
        kp=9,
        kv=6,
        true_reflected_inertia_scale=0.25,
    )
    with pytest.raises(RuntimeError, match=r"pd_T0\.2: simulation failed at t = [0-9.]+ s.*diverging run: joint 5"):
        run.execute()


def test_the_speed_check_covers_the_initial_and_the_final_state(monkeypatch):
    """Between the initial and the final state the speed is checked every SPEED_CHECK_STRIDE steps only."""
    plant = arms.make_control_plant("lbr4p")
    limit = plant.GetVelocityUpperLimits()[4]
    push = np.zeros(7)
    push[4] = 3.0  # the set-point drives joint 5 faster
    # The effort limits keep the push moderate (the true plant itself applies whatever it is given).
    loop = build_joint_space_loop(
        PDController(plant, kp=1e4, kv=1.0, period=1e-3),
        push,
        monitor_plant=False,
        effects=PlantEffects(effort_limits=True),
    )
    v0 = np.zeros(7)
    v0[4] = 5 * limit  # the check's factor is 3
    with pytest.raises(RuntimeError, match=r"PDController: simulation failed at t = 0 s: .*diverging run: joint 5"):
        simulate(loop, np.zeros(7), 0.0005, v0=v0)  # one step: never reaches a periodic check
    monkeypatch.setattr(diagrams, "SPEED_CHECK_STRIDE", 10**9)  # only the initial and the final check remain
    v0[4] = 2.99 * limit  # below 3x at the start, 3.09x after 5 ms
    with pytest.raises(RuntimeError, match=r"simulation failed at t = 0\.005 s: diverging run: joint 5 speed"):
        simulate(loop, np.zeros(7), 0.005, v0=v0)
    simulate(loop, np.zeros(7), 0.005, v0=v0, speed_limit_factor=3.2)  # stays below 3.2x: no error


def test_diverging_experiment_exits_1_with_one_line(tmp_path):
    """The paper's own set-up (simulations 1 and 3) must run: at T = 0.6 s, above every law's largest stable
    period (docs/stability_lbr4p), the program stops with one line naming the run."""
    config = tmp_path / "config.yaml"
    config.write_text(
        "period: 0.6\nsweep_periods: [0.6]\nsensitivity_scales: [2.0]\nsensitivity_actuator_sets: []\nduration: 30.0\n"
    )
    result = program("acpp_lbr4p.py", "--config", config, "--out", tmp_path / "out")
    assert result.returncode == 1
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert "T0.6" in result.stderr and "diverging run" in result.stderr and "t = " in result.stderr
    assert not (tmp_path / "out" / "results.json").exists()


def test_a_diverging_variant_is_a_result(tmp_path):
    """A sweep's or a sensitivity variant's divergence (here x0.25 of the reflected inertia at T = 0.2 s) is
    what the program reports, with the simulator's message, in results.json and REPORT.md."""
    config = tmp_path / "config.yaml"
    config.write_text(
        "period: 0.2\nsweep_periods: [0.2]\nsensitivity_scales: [0.25]\nsensitivity_actuator_sets: []\nduration: 10.0\n"
    )
    result = program("acpp_lbr4p.py", "--config", config, "--out", tmp_path / "out")
    assert result.returncode == 0, result.stderr
    variant = json.loads((tmp_path / "out" / "results.json").read_text())["sensitivity"]["x0.25"]
    diverged = [name for name, entry in variant.items() if isinstance(entry, dict) and "diverged" in entry]
    assert diverged and all("diverging run" in variant[name]["diverged"] for name in diverged)
    assert "diverged" in (tmp_path / "out" / "REPORT.md").read_text()


def test_nan_on_an_input_port_is_reported_at_that_sample():
    controller = PDController(lbr4p(), kp=9, kv=6, period=0.025)
    loop = build_joint_space_loop(
        controller,
        PiecewisePolynomial.FirstOrderHold(
            [0.0, 0.1, 0.2], np.column_stack([np.zeros(7), np.zeros(7), np.full(7, np.nan)])
        ),
    )
    with pytest.raises(RuntimeError, match=r"input port 'desired_state' holds a non-finite value at t = 0\.1"):
        simulate(loop, np.zeros(7), 0.5)


def _bad_values(schema, shipped):
    """``(config key, bad value, key the message must start with)`` for every key of an experiment config
    (its value in the ``shipped`` config): NaN for numbers (the last entry of a list), 0 for integers, an
    unknown name for strings, a string for a key that is null (derived) there."""
    for field in dataclasses.fields(schema):
        value = getattr(shipped, field.name)
        if value is None:
            yield field.name, "bogus", (f"config key '{field.name}': expected", f"{field.name}:")
        elif isinstance(value, list) and value and isinstance(value[0], float):
            yield field.name, [*value[:-1], float("nan")], (f"{field.name}[{len(value) - 1}]:", f"{field.name}:")
        elif isinstance(value, list):
            yield field.name, ["bogus"], (f"{field.name}[0]:", f"config key '{field.name}[0]': expected")
        elif isinstance(value, float):
            yield field.name, float("nan"), (f"{field.name}:",)
        elif isinstance(value, bool):
            yield field.name, "bogus", (f"config key '{field.name}': expected bool",)
        elif isinstance(value, int):
            yield field.name, 0, (f"{field.name}:",)
        else:
            yield field.name, "bogus", (f"{field.name}:",)


def _experiment(script):
    sys.path.insert(0, str(ROOT / "experiments"))
    module = importlib.import_module(script)
    return module, next(v for k, v in vars(module).items() if k.endswith("ExperimentConfig"))


@pytest.mark.parametrize("script", ["acpp_lbr4p", "aosc_planar3"])
def test_every_config_key_is_named_in_its_own_error_and_nothing_is_written(tmp_path, script):
    """A bad value is reported under the config key it was given as (``sweep_periods[1]``, not the
    library's ``period``), and a rejected command line leaves no output folder behind."""
    module, schema = _experiment(script)
    out = tmp_path / "out"
    checked = 0
    for key, value, prefixes in _bad_values(schema, load_config(schema, module.DEFAULT_CONFIG)):
        config = tmp_path / f"{key}.yaml"
        config.write_text(yaml.safe_dump({key: value}))
        with pytest.raises((ValueError, TypeError)) as error:
            module.prepare(["--smoke", "--config", str(config), "--out", str(out)])
        assert str(error.value).startswith(prefixes), (key, value, str(error.value))
        assert not out.exists(), key
        checked += 1
    assert checked == len(dataclasses.fields(schema))


def test_a_rejected_program_run_creates_no_folder(tmp_path):
    config = tmp_path / "config.yaml"
    config.write_text("sweep_periods: [0.05, -1]\n")
    result = program("acpp_lbr4p.py", "--smoke", "--config", config, "--out", tmp_path / "new" / "out")
    assert result.returncode == 2 and "error: sweep_periods[1]: must be finite and > 0" in result.stderr
    assert not (tmp_path / "new").exists()


def test_a_failing_run_is_recorded_and_the_others_complete():
    from acpp_drake.studies.executor import RunFailure

    diverging = JointSpaceRun(
        name="pd_T0.2",
        controller="pd",
        q0=(0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0),
        q_d=(0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0),
        duration=50.0,
        period=0.2,
        kp=9,
        kv=6,
        true_reflected_inertia_scale=0.25,
    )
    fine = dataclasses.replace(
        diverging, name="pd_T0.025", period=0.025, duration=1.0, true_reflected_inertia_scale=1.0
    )
    lines = []
    results = execute_all([diverging, fine], workers=1, progress=lines.append, record_failures=True)
    assert isinstance(results["pd_T0.2"], RunFailure) and "diverging run: joint 5" in results["pd_T0.2"].message
    assert results["pd_T0.025"]["q"].shape[1] == 7
    assert "FAILED: pd_T0.2: simulation failed at t = " in lines[0]
    with pytest.raises(RuntimeError, match="diverging run"):
        execute_all([diverging], workers=1, progress=None)


def test_a_period_no_arm_loop_is_stable_at_is_refused_as_a_unit_mistake():
    from acpp_drake.controllers import PDController

    with pytest.raises(
        ValueError,
        match=r"^period: 25 s is longer than any sampled arm loop is stable at \(1 s at most\); periods are in seconds \(25 ms is 0.025 s\)",
    ):
        PDController(arms.make_control_plant("lbr4p"), kp=9.0, kv=6.0, period=25)
    PDController(arms.make_control_plant("lbr4p"), kp=9.0, kv=6.0, period=0.8)  # the stability study's longest
