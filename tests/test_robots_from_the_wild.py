"""Robot descriptions as their makers ship them (example-robot-data: Franka Panda, UR5, Unitree Z1, Kinova Gen2),
loaded as arms with arms.load_arm, and each law of the library on them for a few seconds."""

import subprocess
import sys
import warnings

import numpy as np
import pytest

from acpp_drake import arms
from acpp_drake.arms import setups
from acpp_drake.controllers import (
    AdaptiveActuatorInertiaController,
    IDFLController,
    InertialParameterAdaptiveController,
    TaskSpaceAdaptiveController,
)
from acpp_drake.controllers.compiled import compile_controller
from acpp_drake.diagrams import build_joint_space_loop, build_operational_space_loop, simulate
from acpp_drake.trajectories import CircleTaskTrajectory

try:
    SHARE = arms.example_robot_data_folder()
except ValueError:
    SHARE = None
pytestmark = pytest.mark.skipif(SHARE is None, reason="example-robot-data is a test dependency: pip install '.[test]'")

PANDA = [f"panda_joint{i}" for i in range(1, 8)]
ARMS = {  # file under robots/, base, arm joints (None: all), lock, the task frame
    "panda": (
        "panda_description/urdf/panda.urdf",
        "panda_link0",
        PANDA,
        {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02},
        "panda_link7",
    ),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None, None, {}, "wrist_3_link"),
    "z1": ("z1_description/urdf/z1.urdf", None, [f"joint{i}" for i in range(1, 7)], {"jointGripper": -0.5}, "link06"),
    "kinova": ("kinova_description/robots/kinova.urdf", "base", None, {}, "j2s6s200_link_6"),
}
JOINTS = {  # every arm's joints, for its reflected inertia (arm_joints None keeps them all)
    "panda": PANDA,
    "ur5": [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ],
    "z1": [f"joint{i}" for i in range(1, 7)],
    "kinova": [f"j2s6s200_joint_{i}" for i in range(1, 7)],
}


def arm(name):
    file, base, joints, lock, _ = ARMS[name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the Panda's mimic finger constraint is dropped, with a notice
        return arms.load_arm(
            SHARE / "robots" / file,
            base=base,
            arm_joints=joints,
            lock=lock or None,
            reflected_inertia={joint: 0.4 for joint in JOINTS[name]},
            packages={"example-robot-data": SHARE},
        )


def start(plant):
    """The joint-limit centres (0 for an unlimited joint), and a target 0.15 rad away on every joint."""
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    centre = np.where(np.isfinite(lower) & np.isfinite(upper), 0.5 * (lower + upper), 0.0) + 0.3
    return centre, centre + 0.15


@pytest.mark.parametrize("name", sorted(ARMS))
def test_each_description_loads_as_a_fixed_base_fully_actuated_arm(name):
    spec = arm(name)
    plant = arms.make_control_plant(spec)
    n = plant.num_velocities()
    assert plant.num_positions() == n == plant.num_actuators() == {"panda": 7, "ur5": 6, "z1": 6, "kinova": 6}[name]
    assert np.array_equal(plant.MakeActuationMatrix(), np.eye(n))
    true = arms.make_true_plant(spec)
    added = np.diag(true.CalcMassMatrix(true.CreateDefaultContext())) - np.diag(
        plant.CalcMassMatrix(plant.CreateDefaultContext())
    )
    np.testing.assert_allclose(added, 0.4, rtol=1e-12)  # the reflected inertia the user gave, on the true plant only
    limits = arms.rated_effort_limits(spec)
    assert np.all(np.isfinite(limits)) and np.all(limits > 0)  # each added actuator has the URDF's effort


def test_the_panda_fingers_are_welded_into_the_hand_at_their_lock_value():
    closed, opened = (
        arm("panda"),
        arms.load_arm(
            SHARE / "robots" / ARMS["panda"][0],
            base="panda_link0",
            arm_joints=PANDA,
            lock={"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04},
            packages={"example-robot-data": SHARE},
        ),
    )
    plants = [arms.make_control_plant(spec) for spec in (closed, opened)]
    poses = [
        p.EvalBodyPoseInWorld(p.CreateDefaultContext(), p.GetBodyByName("panda_leftfinger")).translation()
        for p in plants
    ]
    hand = [p.EvalBodyPoseInWorld(p.CreateDefaultContext(), p.GetBodyByName("panda_hand")) for p in plants]
    offsets = [h.inverse() @ x for h, x in zip(hand, poses)]
    assert np.linalg.norm(offsets[1] - offsets[0]) == pytest.approx(
        0.02, abs=1e-12
    )  # 0.04 - 0.02 along the finger axis


@pytest.mark.parametrize("name", sorted(ARMS))
def test_acpp_box_the_natural_full_parameter_law_and_the_task_space_law_run_on_each_arm(name):
    spec = arm(name)
    plant = arms.make_control_plant(spec)
    n = plant.num_velocities()
    q0, q_d = start(plant)
    gains = dict(kp=60.0, kv=15.0, alpha=2.0, period=0.005)
    laws = [
        AdaptiveActuatorInertiaController(
            arms.make_control_plant(spec),
            **gains,
            adaptation_gain=0.15,
            initial_estimate=np.full(n, 0.1),
            projection="box",
            beta=0.015,
            beta_max=5.0,
        ),
        InertialParameterAdaptiveController(
            arms.make_control_plant(spec), **gains, rule="natural", initial_rotor_inertia=0.1, max_rate=4.0
        ),
    ]
    for law in laws:
        logs = simulate(build_joint_space_loop(law, q_d, model=spec, monitor_plant=False), q0, 2.0)
        assert np.linalg.norm(logs["q"][-1] - q_d) < np.linalg.norm(q0 - q_d)  # on its way to the target
    task = TaskSpaceAdaptiveController(
        arms.make_control_plant(spec),
        frame=ARMS[name][4],
        task_rows=(0, 1, 2),
        task_gain=10.0,
        kd=10.0,
        period=0.005,
        initial_rotor_inertia=0.1,
        max_rate=4.0,
    )
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q0)
    x0 = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(ARMS[name][4])).translation()
    circle = CircleTaskTrajectory(x0 - np.array([0.03, 0.0, 0.0]), 0.03, 1.0, axes=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)))
    logs = simulate(build_operational_space_loop(task, circle, model=spec), q0, 2.0)
    assert np.abs(logs["task_error"][-1, :3]).max() < 0.05


def test_the_compiled_acpp_equals_the_python_law_on_the_panda():
    spec = arm("panda")
    plant = arms.make_control_plant(spec)
    q0, q_d = start(plant)

    def make():
        return AdaptiveActuatorInertiaController(
            arms.make_control_plant(spec),
            kp=60.0,
            kv=15.0,
            alpha=2.0,
            period=0.005,
            adaptation_gain=0.15,
            initial_estimate=np.full(7, 0.1),
            projection="box",
            beta=0.015,
            beta_max=5.0,
        )

    python = simulate(build_joint_space_loop(make(), q_d, model=spec, monitor_plant=False), q0, 1.0)
    compiled = simulate(
        build_joint_space_loop(compile_controller(make()), q_d, model=spec, monitor_plant=False), q0, 1.0
    )
    np.testing.assert_allclose(compiled["q"], python["q"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(compiled["estimate"], python["estimate"], rtol=0, atol=1e-9)


def test_bad_specs_are_refused_naming_the_argument(tmp_path):
    file = SHARE / "robots" / ARMS["panda"][0]
    packages = {"example-robot-data": SHARE}
    for options, message in [
        (dict(base="no_such_link"), "^base:"),
        (dict(arm_joints=["panda_joint1", "no_such_joint"]), "^arm_joints:"),
        (dict(lock={"panda_finger_joint1": 0.0}), "^lock:"),  # lock without arm_joints
        (dict(arm_joints=PANDA, lock={"panda_joint1": 0.0}), "^lock:"),  # an arm joint cannot be locked
        (dict(arm_joints=PANDA, reflected_inertia=[0.1] * 3), "^reflected_inertia:"),
        (dict(arm_joints=PANDA, reflected_inertia={"panda_joint1": -1.0}), "^reflected_inertia:"),
        (dict(arm_joints=PANDA, rotor_inertia=[1e-4] * 7), "^rotor_inertia:"),
    ]:
        with pytest.raises(ValueError, match=message), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            arms.load_arm(file, packages=packages, **options)
    with pytest.raises(ValueError, match="^file:"):
        arms.load_arm(tmp_path / "missing.urdf")


def test_a_yaml_spec_is_a_model_everywhere(tmp_path):
    spec_file = tmp_path / "panda.yaml"
    spec_file.write_text(
        f"file: {SHARE / 'robots' / ARMS['panda'][0]}\nbase: panda_link0\narm_joints: {PANDA}\n"
        "lock: {panda_finger_joint1: 0.02, panda_finger_joint2: 0.02}\n"
        "rotor_inertia: {panda_joint1: 1.0e-4, panda_joint7: 2.0e-5}\ngear_ratio: {panda_joint1: 100.0, panda_joint7: 100.0}\n"
        f"packages: {{example-robot-data: {SHARE}}}\n"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        np.testing.assert_allclose(arms.true_reflected_inertia(spec_file), [1.0, 0, 0, 0, 0, 0, 0.2], rtol=1e-12)
        assert arms.make_control_plant(str(spec_file)).num_actuators() == 7
    spec_file.write_text(spec_file.read_text() + "colour: red\n")
    with pytest.raises(ValueError, match="unknown keys"):
        arms.make_control_plant(spec_file)


def test_a_derived_circle_below_the_base_is_refused():
    """The UR5's working posture (range centres + a tenth of +-2 pi) points the tip 0.6 m below its base."""
    plant = arms.make_control_plant(arm("ur5"))
    with pytest.raises(ValueError, match=r"^circle: the derived circle reaches z = -0.6\d* m, at or below the base"):
        setups.circle_through_tip(plant)


def test_mistakes_in_a_description_are_named_before_anything_runs():
    """A word for a number names the argument and the joint; a floating base says so and how to weld it; a base
    the file already attaches says to leave it out."""
    ur5, panda = SHARE / "robots" / ARMS["ur5"][0], SHARE / "robots" / ARMS["panda"][0]
    packages = {"example-robot-data": SHARE}
    with pytest.raises(
        TypeError, match=r"^reflected_inertia\['shoulder_pan_joint'\]: expected a number, got str 'abc'"
    ):
        arms.load_arm(ur5, reflected_inertia={"shoulder_pan_joint": "abc"}, packages=packages)
    with pytest.raises(TypeError, match=r"^gear_ratio\['elbow_joint'\]: expected a number"):
        arms.load_arm(
            ur5,
            arm_joints=JOINTS["ur5"],
            rotor_inertia=[1e-4] * 6,
            gear_ratio=[100, 100, None, 100, 100, 100],
            packages=packages,
        )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the mimic finger constraint
        with pytest.raises(
            ValueError, match=r"has a floating base \('panda_link0' is free.*load_arm\(file, base='panda_link0'\)"
        ):
            arms.load_arm(panda, packages=packages)
    with pytest.raises(
        ValueError,
        match=r"^base: 'base_link' of .* is already attached by the file's joint 'world_joint' \(weld from 'world'\); leave base out",
    ):
        arms.load_arm(ur5, base="base_link", packages=packages)


def test_a_description_whose_meshes_need_a_package_says_which_at_load_time(tmp_path):
    spec = tmp_path / "xarm7.yaml"
    spec.write_text(f"file: {SHARE / 'robots' / 'xarm_description' / 'urdf' / 'xarm7.urdf'}\n")
    with pytest.raises(
        ValueError,
        match=r"^packages: .*xarm7.urdf' refers to package://example-robot-data/\.\.\. and no folder is given for it; add packages: \{example-robot-data: <its folder>\}",
    ):
        arms.make_control_plant(spec)


def test_drakes_parser_warnings_are_one_line_per_file_and_process():
    """The xArm7's URDF makes Drake warn 14 times per parse (joint friction, mechanical reductions) and the study
    parses it for every plant: one line in all, which counts them."""
    code = (
        "from acpp_drake import arms\n"
        f"spec = arms.load_arm({str(SHARE / 'robots' / 'xarm_description' / 'urdf' / 'xarm7.urdf')!r}, packages={{'example-robot-data': {str(SHARE)!r}}})\n"
        "arms.make_control_plant(spec); arms.make_true_plant(spec); arms.make_control_plant(spec, mass_scale=1.1)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    lines = [line for line in result.stderr.splitlines() if "drake" in line.lower() and "warning" in line.lower()]
    assert (
        len(lines) == 1
        and "Drake's parser ignored 14 element(s)" in lines[0]
        and "7 x A joint has specified a non-zero value for the 'friction'" in lines[0]
    )


def test_a_control_plant_of_another_arm_with_as_many_joints_is_refused():
    """The LBR4+'s control plant on the Panda (7 joints each) ran silently and ended 1.51 rad off."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        panda = arm("panda")
    law = IDFLController(arms.make_control_plant("lbr4p"), kp=9.0, kv=6.0, period=0.01)
    with pytest.raises(
        ValueError,
        match=r"^controller: its control plant's joints \['lbr4p_joint_1'.* are not those of model .*\['panda_joint1'",
    ):
        build_joint_space_loop(law, np.zeros(7), model=panda)
    build_joint_space_loop(
        IDFLController(arms.make_control_plant(panda), kp=9.0, kv=6.0, period=0.01), np.zeros(7), model=panda
    )


def test_a_lock_outside_the_joints_limits_is_refused_and_an_unphysical_inertia_is_warned_about():
    panda = SHARE / "robots" / ARMS["panda"][0]
    options = dict(base="panda_link0", arm_joints=PANDA, packages={"example-robot-data": SHARE})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the mimic finger constraint
        with pytest.raises(
            ValueError, match=r"^lock\['panda_finger_joint1'\]: 100 is outside the joint's limits \[0, 0.04\]"
        ):
            arms.load_arm(panda, lock={"panda_finger_joint1": 100.0, "panda_finger_joint2": 0.02}, **options)
    with pytest.warns(
        UserWarning, match=r"^reflected_inertia: \{'panda_joint1': 2000.0\} kg m\^2 is far beyond any arm's"
    ):
        arms.load_arm(
            panda,
            lock={"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02},
            reflected_inertia={"panda_joint1": 2000.0},
            **options,
        )
