"""Your arm through every program: the set-up rules of acpp_drake.arms.setups against the model's own numbers,
the config overlay (a one-line ``model:`` config), and every experiment program and example run on a test
arm no program ships a setting for (tests/data/arm4_limits.urdf)."""

import json
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from acpp_drake import arms, cli
from acpp_drake.arms import setups

ROOT = Path(__file__).resolve().parents[1]
ARM4 = ROOT / "tests" / "data" / "arm4_limits.urdf"
sys.path.insert(0, str(ROOT / "experiments"))


def urdf_limits(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The revolute joints' limits read from the file's text, in file order (independent of Drake)."""
    joints = [j for j in ElementTree.parse(path).getroot().iter("joint") if j.get("type") == "revolute"]
    lower = [float(j.find("limit").get("lower", "nan")) for j in joints]
    upper = [float(j.find("limit").get("upper", "nan")) for j in joints]
    return np.array(lower), np.array(upper)


def test_set_point_is_a_fifth_of_each_range_at_most_half_a_radian_towards_the_centre():
    lower, upper = urdf_limits(ARM4)
    q0, q_d = setups.set_point(ARM4)
    np.testing.assert_allclose(q_d, (lower + upper) / 2 + 0.1 * (upper - lower), rtol=0, atol=1e-15)
    np.testing.assert_allclose(q_d - q0, np.minimum(0.2 * (upper - lower), 0.5), rtol=0, atol=1e-15)
    q0, q_d = setups.set_point(ROOT / "examples" / "models" / "my_arm.urdf")  # no position limits: [-pi, pi]
    np.testing.assert_allclose(q_d, np.full(3, 0.2 * np.pi))
    np.testing.assert_allclose(q_d - q0, np.full(3, 0.5))  # a fifth of 2 pi (1.26 rad) capped
    q0, q_d = setups.set_point(ARM4, largest_step=10.0)
    np.testing.assert_allclose(q_d - q0, 0.2 * (upper - lower), atol=1e-15)
    with pytest.raises(ValueError, match="largest_step"):
        setups.set_point(ARM4, largest_step=0.0)


def test_initial_estimate_is_beta_plus_a_tenth_of_the_link_inertia():
    plant = arms.make_control_plant(ARM4)
    q = np.array([0.3, -0.2, 0.5, 0.1])
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    expected = 0.02 + 0.1 * np.diag(plant.CalcMassMatrix(context))
    np.testing.assert_allclose(setups.initial_rotor_estimate(ARM4, q, 0.02), expected, rtol=1e-14)
    assert np.all(setups.initial_rotor_estimate(ARM4, q, 0.02) > 0.02)  # strictly inside the projection's set


def test_tip_task_rows_and_circle():
    assert setups.tip_body(ARM4) == "arm4_tool" and arms.payload_body(arms.make_control_plant(ARM4)) == "arm4_link_4"
    assert setups.tip_body("planar3") == "planar3_tip" and setups.task_rows("planar3") == (0, 1)
    assert setups.task_rows(ARM4) == (0, 1, 2) and len(setups.task_rows(ARM4, most=2)) == 2
    plant = arms.make_control_plant(ARM4)
    q = setups.working_posture(plant)
    circle = setups.circle_through_tip(plant)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    frame = plant.GetFrameByName("arm4_tool")
    tip = plant.CalcPointsPositions(context, frame, np.zeros(3), plant.world_frame())[:, 0]
    u, v = (np.array(axis) for axis in circle["axes"])
    np.testing.assert_allclose(np.array(circle["center"]) + circle["radius"] * u, tip, atol=1e-14)  # x_d(0) is the tip
    np.testing.assert_allclose([u @ u, v @ v, u @ v], [1, 1, 0], atol=1e-12)
    J = plant.CalcJacobianTranslationalVelocity(
        context, JacobianWrtVariable.kV, frame, np.zeros(3), plant.world_frame(), plant.world_frame()
    )
    sigma = np.linalg.svd(J, compute_uv=False)
    assert np.linalg.norm(J.T @ u) == pytest.approx(sigma[0], rel=1e-9)  # the best-manipulable direction


def test_a_derived_circle_the_tip_cannot_follow_is_refused():
    """check_circle runs inverse kinematics round the circle: one 3 m across is out of the LBR4+'s reach."""
    plant = arms.make_control_plant("lbr4p")
    circle = setups.circle_through_tip(plant)  # the derived one passes
    base = np.zeros(3)
    setups.check_circle(plant, setups.tip_body(plant), (0, 1, 2), setups.working_posture(plant), circle, base)
    wide = dict(circle, radius=1.5)
    with pytest.raises(ValueError, match=r"^circle: the (tip cannot reach point \d+|derived circle reaches z)"):
        setups.check_circle(plant, setups.tip_body(plant), (0, 1, 2), setups.working_posture(plant), wide, base)
    far = dict(circle, radius=0.5, center=tuple([*np.array(circle["center"]), 0, 0, 0.6]))
    with pytest.raises(ValueError, match=r"^circle: the tip cannot reach point \d+ of the derived circle"):
        setups.check_circle(plant, setups.tip_body(plant), (0, 1, 2), setups.working_posture(plant), far, base)


def test_nullspace_torque_is_a_thousandth_of_the_limits_and_refuses_an_arm_without_them(tmp_path):
    limits = arms.rated_effort_limits("planar3")
    torque = setups.nullspace_torque("planar3")
    assert torque["amplitudes"] == tuple(1e-3 * limits) and torque["phases"] == (0.0, np.pi / 2, np.pi / 2)
    assert setups.nullspace_torque(arms.make_control_plant("planar3")) == torque
    unlimited = tmp_path / "unlimited.urdf"
    text = arms.model_file("planar3").read_text()
    unlimited.write_text(text.replace('effort="', 'unused="'))
    assert not np.isfinite(arms.rated_effort_limits(unlimited)).any()
    with pytest.raises(
        ValueError,
        match=r"model: nullspace_torque scales its amplitudes by the effort limits, and actuators \[0, 1, 2\] have none",
    ):
        setups.nullspace_torque(unlimited)


def test_payload_goes_on_the_last_body_with_a_mass():
    plant = arms.make_true_plant(ARM4, payload=arms.Payload(1.0, (0.0, 0.0, 0.0)))
    weld = [plant.get_joint(i) for i in plant.GetJointIndices() if plant.get_joint(i).child_body().name() == "payload"]
    assert weld[0].parent_body().name() == "arm4_link_4"


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_a_config_overrides_the_shipped_one_and_another_model_resets_its_arm_keys(tmp_path):
    from acpp_lbr4p import DEFAULT_CONFIG, AcppExperimentConfig

    def load(path):
        return cli.load_experiment(
            AcppExperimentConfig, DEFAULT_CONFIG, str(tmp_path / "o"), "", ["--config", str(path)]
        )[1]

    kept = load(write(tmp_path / "workers.yaml", "workers: 1\n"))
    assert kept.q0[1] == pytest.approx(np.pi / 6) and kept.actuator_set == "ott2008" and kept.workers == 1
    shutil.copy(ARM4, tmp_path / "arm4.urdf")
    arm = load(write(tmp_path / "arm.yaml", "model: arm4.urdf\n"))  # relative: from the config's folder
    assert arm.model == str((tmp_path / "arm4.urdf").resolve())
    assert arm.q0 is None and arm.q_d is None and arm.initial_estimate is None and arm.actuator_set is None
    assert arm.sensitivity_actuator_sets == [] and arm.kp == 9.0  # keys that are not the arm's are kept
    given = load(write(tmp_path / "given.yaml", "model: arm4.urdf\nq0: [0.1, 0.2, 0.3, 0.4]\n"))
    assert given.q0 == [0.1, 0.2, 0.3, 0.4]
    with pytest.raises(ValueError, match=r"model: file .*missing.urdf' does not exist"):
        load(write(tmp_path / "missing.yaml", "model: missing.urdf\n"))


def test_a_set_point_of_the_wrong_size_names_its_key(tmp_path):
    import acpp_lbr4p

    shutil.copy(ARM4, tmp_path / "arm4.urdf")
    config = write(tmp_path / "bad.yaml", "model: arm4.urdf\nq_d: [0.0, 0.1, 0.2]\n")
    with pytest.raises(ValueError, match=r"q_d: 3 entries for the 4 joints of model .*arm4.urdf'; leave the key out"):
        acpp_lbr4p.prepare(["--config", str(config), "--out", str(tmp_path / "out")])


def run(path: Path, *arguments) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(path), *map(str, arguments)], capture_output=True, text=True, timeout=600
    )


# A config of the arm and nothing arm-specific; the shorter horizons only keep the suite's time down (the
# same programs with `model:` alone are run in the closing note).
SHORT = {
    "acpp_lbr4p.py": "smoke_duration: 1.0\nsweep_periods: [0.01]\nsensitivity_scales: [2.0]\n",
    "stability_lbr4p.py": "smoke_duration: 2.0\nperiods: [0.01, 0.05]\n",
    "robustness_lbr4p.py": "smoke_duration: 1.0\nsmoke_draws: 1\nperiods: [0.005]\ndurations: [25.0]\n",
    "payload_lbr4p.py": "smoke_duration: 1.0\n",
    "aosc_planar3.py": "smoke_duration: 0.5\n",
    "task_space_planar3.py": "smoke_duration: 1.0\nadaptation_start: 0.5\n",
    "lcm_loop.py": "smoke_duration: 1.0\n",
}


@pytest.mark.slow
@pytest.mark.parametrize("program", sorted(SHORT))
def test_every_program_runs_on_an_arm_it_ships_nothing_for(program, tmp_path):
    shutil.copy(ARM4, tmp_path / "arm4.urdf")
    config = write(tmp_path / "arm.yaml", "model: arm4.urdf\n" + SHORT[program])
    result = run(ROOT / "experiments" / program, "--smoke", "--config", config, "--out", tmp_path / "out")
    assert result.returncode == 0, result.stderr[-3000:]
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    resolved = (tmp_path / "out" / "config.yaml").read_text()
    assert "arm4.urdf" in resolved
    assert results
    report = (tmp_path / "out" / "REPORT.md").read_text()
    assert "LBR4+" not in report and "link 7" not in report  # the report speaks of the arm that ran
    if program == "robustness_lbr4p.py":
        assert "on the arm4 (generated" in report and "kg on arm4_link_4" in report and "{'0.005 s': '25 s'}" in report


@pytest.mark.slow
def test_the_lcm_station_and_controller_take_the_arm(tmp_path):
    """Each on its own in-process bus (tests may not open a network; lcm_loop.py runs the two together): the
    station simulates the arm, the controller loads its law for the arm and waits for a status."""
    shutil.copy(ARM4, tmp_path / "arm4.urdf")
    config = write(
        tmp_path / "arm.yaml", "model: arm4.urdf\nsmoke_duration: 0.5\nstation_lead: 0.5\nstatus_wait: 0.5\n"
    )
    station = run(
        ROOT / "experiments" / "lcm_station.py",
        "--smoke",
        "--config",
        config,
        "--lcm-url",
        "memq://",
        "--out",
        tmp_path / "station",
    )
    assert station.returncode == 0, station.stderr[-3000:]
    assert json.loads((tmp_path / "station" / "results.json").read_text())
    controller = run(
        ROOT / "experiments" / "lcm_controller.py",
        "--smoke",
        "--config",
        config,
        "--lcm-url",
        "memq://",
        "--out",
        tmp_path / "controller",
    )
    assert "Timed out without receiving any message on channel IIWA_STATUS" in controller.stderr, controller.stderr[
        -3000:
    ]


@pytest.mark.slow
@pytest.mark.parametrize("example", ["acpp_own_arm.py", "conditioning_monitor.py", "parameter_sweep.py"])
def test_every_joint_space_example_takes_the_model(example, tmp_path):
    extra = ["--periods", "0.01"] if example == "parameter_sweep.py" else []
    result = run(ROOT / "examples" / example, "--model", ARM4, "--duration", 1.0, "--out", tmp_path, *extra)
    assert result.returncode == 0, result.stderr[-3000:]
    assert len(json.loads((tmp_path / "results.json").read_text())) > 0
