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


def urdf_set_point(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """``(q0, q_d)`` of the set-up rule from the file's limits: ``q_d`` a tenth of each range above its centre,
    ``q0`` a fifth of the range (at most 0.5 rad) below ``q_d`` (the rule the next test checks setups against)."""
    lower, upper = urdf_limits(path)
    q_d = (lower + upper) / 2 + 0.1 * (upper - lower)
    return q_d - np.minimum(0.2 * (upper - lower), 0.5), q_d


def urdf_links(path: Path) -> dict:
    """Each link's mass, centre of mass and inertia about it as the file's text gives them (links with a mass)."""
    links = {}
    for link in ElementTree.parse(path).getroot().iter("link"):
        inertial = link.find("inertial")
        if inertial is not None:
            inertia = inertial.find("inertia")
            links[link.get("name")] = {
                "mass": float(inertial.find("mass").get("value")),
                "com": np.array([float(x) for x in inertial.find("origin").get("xyz").split()]),
                **{axis: float(inertia.get(axis.lower())) for axis in ("Ixx", "Iyy", "Izz")},
            }
    return links


def urdf_transmissions(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """``(rotor_inertia * gear_ratio^2, effort limits)`` per revolute joint, in file order, from the file's text."""
    root = ElementTree.parse(path).getroot()
    tag = "{http://drake.mit.edu}"
    joints = [j for j in root.iter("joint") if j.get("type") == "revolute"]
    actuators = {t.find("joint").get("name"): t.find("actuator") for t in root.iter("transmission")}
    reflected = [
        float(actuators[j.get("name")].find(f"{tag}rotor_inertia").get("value"))
        * float(actuators[j.get("name")].find(f"{tag}gear_ratio").get("value")) ** 2
        for j in joints
    ]
    return np.array(reflected), np.array([float(j.find("limit").get("effort")) for j in joints])


def test_the_test_arms_numbers_read_from_its_file():
    """The values the checks below expect, as the file's comments and text state them."""
    reflected, limits = urdf_transmissions(ARM4)
    np.testing.assert_allclose(reflected, [0.4, 0.4, 0.2, 0.2], rtol=1e-12)  # 4e-5 x 100^2, 2e-5 x 100^2
    assert limits.tolist() == [80.0, 80.0, 50.0, 20.0] and list(urdf_links(ARM4))[-1] == "arm4_link_4"
    q0, q_d = urdf_set_point(ARM4)
    np.testing.assert_allclose([q0, q_d], [[0.0, -0.5, -0.1, 0.1], [0.5, 0.0, 0.4, 0.6]], atol=1e-15)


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
    # 0.6 m above the derived centre (an array sum: the list unpacking ruff's RUF005 fix wrote here gave a
    # 6-entry centre, and the check failed on its shape instead of on the reach)
    far = dict(circle, radius=0.5, center=tuple(np.array(circle["center"]) + np.array([0.0, 0.0, 0.6])))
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


def mass_matrix(q) -> np.ndarray:
    """``M(q)`` of the test arm's links (a plant of its own)."""
    plant = arms.make_control_plant(ARM4)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return plant.CalcMassMatrix(context)


# The keys of each program's resolved config that the set-up rule derives from the file: q_d (or its
# program's name for it) and, where the program has it, q0.
SET_POINT_KEYS = {
    "acpp_lbr4p.py": ("q_d", "q0"),
    "stability_lbr4p.py": ("q_d", None),
    "robustness_lbr4p.py": ("q_d", "q0"),
    "payload_lbr4p.py": ("center", None),
    "aosc_planar3.py": ("q0", None),  # the task starts at the rule's target posture
    "task_space_planar3.py": ("q_seed", None),
    "lcm_loop.py": ("q_d", "q0"),
}


def check_arm4_results(program: str, results: dict, q0: np.ndarray, q_d: np.ndarray) -> None:
    """What each program reports of the test arm, against numbers from the file's text (or a plant of its own)."""
    reflected, limits = urdf_transmissions(ARM4)
    links = urdf_links(ARM4)
    if program == "acpp_lbr4p.py":
        np.testing.assert_allclose(results["model"]["true_reflected_inertia"], reflected, rtol=1e-12)
        assert results["model"]["cond_M_q0"] == pytest.approx(np.linalg.cond(mass_matrix(q0)), rel=1e-9)
        true_at_target = mass_matrix(q_d) + np.diag(reflected)
        assert results["model"]["cond_M_plus_true_Mm_qd"] == pytest.approx(np.linalg.cond(true_at_target), rel=1e-9)
        assert results["simulation_2"]["paper_setup"]["T"] == [0.01] and set(results["sensitivity"]) == {"x2"}
        assert all(len(run["max_abs_torque"]) == 4 for run in results["simulation_3"].values())
    elif program == "stability_lbr4p.py":
        np.testing.assert_allclose(results["q_d"], q_d, atol=1e-15)
        assert all(law["periods"] == [0.01] for law in results["laws"].values())  # --smoke keeps periods[::3]
    elif program == "robustness_lbr4p.py":
        assert results["study"] == {"computed": 12, "reused": 0, "failed": 0}  # 1 draw x (4 + 8 laws)
        rule = results["designs"]["model_errors"]["rule_gains"]["0.005"]
        assert rule["joints"] == [f"arm4_joint_{i}" for i in range(1, 5)]
        # joint 4 turns link 4 about its x axis through its centre of mass: H_lo = 0.8 Ixx + 0.25 x reflected,
        # and the sampling bound gives K_v = 0.25 H_lo / T
        low = 0.8 * links["arm4_link_4"]["Ixx"] + 0.25 * reflected[3]
        assert rule["inertia_low"][3] == pytest.approx(low, rel=1e-12)
        assert rule["kv"][3] == pytest.approx(0.25 * low / 0.005, rel=1e-12)
        np.testing.assert_allclose(rule["kp"], 1.5 * np.array(rule["kv"]), rtol=1e-12)
    elif program == "payload_lbr4p.py":
        payload = results["payload"]  # on the last body with a mass; the 3 kg at (0.08, 0, 0.04) in its frame
        body = links["arm4_link_4"]
        assert payload["body"] == "arm4_link_4" and payload["link7_nominal_mass"] == body["mass"]
        first_moment = body["mass"] * body["com"] + 3.0 * np.array([0.08, 0.0, 0.04])
        np.testing.assert_allclose(
            payload["true_link7_parameters"][:4], [body["mass"] + 3.0, *first_moment], rtol=1e-12
        )
    elif program == "aosc_planar3.py":
        names, values = results["model"]["parameter_names"], results["model"]["true_parameters"]
        assert len(names) == len(values) and names[-1] == "known" and values[-1] == 1.0
        for name, value in zip(names[:-1], values[:-1]):  # each a link's mass or inertia about its centre of mass
            link, quantity = name.split(".")
            assert value == pytest.approx(links[link][quantity], rel=1e-12), name
        assert {name.split(".")[0] for name in names[:-1]} == set(links)
    elif program == "task_space_planar3.py":
        assert results["effort_limits"] == limits.tolist() and len(results["q0"]) == 4
    elif program == "lcm_loop.py":
        assert (
            results["messages_published"] == results["messages_received"] == {"IIWA_STATUS": 200, "IIWA_COMMAND": 200}
        )
        np.testing.assert_allclose([results["task"]["q0"], results["task"]["q_d"]], [q0, q_d], atol=1e-15)
        assert results["watchdog_trips"] == 0  # 1 s at 5 ms: one status and one command per period


@pytest.mark.slow
@pytest.mark.parametrize("program", sorted(SHORT))
def test_every_program_runs_on_an_arm_it_ships_nothing_for(program, tmp_path):
    """Each program derives its set-up from the file alone and reports that arm's numbers."""
    import yaml

    shutil.copy(ARM4, tmp_path / "arm4.urdf")
    config = write(tmp_path / "arm.yaml", "model: arm4.urdf\n" + SHORT[program])
    result = run(ROOT / "experiments" / program, "--smoke", "--config", config, "--out", tmp_path / "out")
    assert result.returncode == 0, result.stderr[-3000:]
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    resolved = yaml.safe_load((tmp_path / "out" / "config.yaml").read_text())
    assert resolved["model"] == str((tmp_path / "arm4.urdf").resolve())  # relative: from the config's folder
    q0, q_d = urdf_set_point(ARM4)
    target, start = SET_POINT_KEYS[program]
    np.testing.assert_allclose(resolved[target], q_d, atol=1e-15)
    if start is not None:
        np.testing.assert_allclose(resolved[start], q0, atol=1e-15)
    if "initial_estimate" in resolved:  # beta + a tenth of diag M at the start (at q_d where there is no q0)
        expected = resolved["beta"] + 0.1 * np.diag(mass_matrix(q_d if start is None else q0))
        np.testing.assert_allclose(resolved["initial_estimate"], expected, rtol=1e-12)
    check_arm4_results(program, results, q0, q_d)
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
    results = json.loads((tmp_path / "station" / "results.json").read_text())
    q0, q_d = urdf_set_point(ARM4)
    # 0.5 s of station lead + 0.5 s of run, one status per 5 ms; no controller: gravity compensation holds q0
    assert results["messages_published"] == {"IIWA_STATUS": 200} and results["messages_received"] == {"IIWA_COMMAND": 0}
    np.testing.assert_allclose(results["final_q"], q0, atol=1e-9)
    assert results["final_error_norm"] == pytest.approx(np.linalg.norm(q0 - q_d), rel=1e-9)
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
    results = json.loads((tmp_path / "results.json").read_text())
    reflected, _ = urdf_transmissions(ARM4)
    if example == "acpp_own_arm.py":
        np.testing.assert_allclose(results["true_reflected_inertia"], reflected, rtol=1e-12)
        assert results["duration"] == 1.0 and len(results["final_estimate"]) == 4
    elif example == "conditioning_monitor.py":  # the rule's set-point, from the file
        q0, q_d = urdf_set_point(ARM4)
        assert results["cond_M_q0"] == pytest.approx(np.linalg.cond(mass_matrix(q0)), rel=1e-9)
        assert results["cond_M_qd"] == pytest.approx(np.linalg.cond(mass_matrix(q_d)), rel=1e-9)
        assert results["duration"] == 1.0 and len(results["final_estimate"]) == 4
    else:
        assert list(results) == ["acpp_T0.01"] and results["acpp_T0.01"]["period"] == 0.01
        assert len(results["acpp_T0.01"]["max_abs_torque"]) == len(results["acpp_T0.01"]["final_estimate"]) == 4
