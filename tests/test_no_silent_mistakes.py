"""What used to go wrong without a word: rotor tags Drake ignores, joints without actuators, the ACPP
'positive' projection letting an estimate below beta, a trajectory source used for a second loop."""

import warnings

import numpy as np
import pytest

from acpp_drake import arms
from acpp_drake.controllers import AdaptiveActuatorInertiaController, PDController
from acpp_drake.diagrams import build_joint_space_loop, simulate
from acpp_drake.trajectories import SinusoidalJointTrajectory

LINK = '<link name="{0}"><inertial><mass value="1"/><origin xyz="0 0 0.2"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>'


def two_links(tmp_path, joint2_extra="", transmissions=True):
    text = f"""<?xml version="1.0"?>
<robot name="two" xmlns:drake="http://drake.mit.edu">
  <link name="base"/>{LINK.format("l1")}{LINK.format("l2")}
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/><limit effort="10" velocity="5" lower="-3" upper="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.4"/><axis xyz="0 1 0"/><limit effort="10" velocity="5" lower="-3" upper="3"/>
    {joint2_extra}
  </joint>
  <joint name="fix" type="fixed"><parent link="world"/><child link="base"/></joint>
  <transmission name="t1" type="SimpleTransmission"><actuator name="m1"><drake:rotor_inertia value="1e-4"/><drake:gear_ratio value="100"/></actuator><joint name="j1"/></transmission>
  {'<transmission name="t2" type="SimpleTransmission"><actuator name="m2"/><joint name="j2"/></transmission>' if transmissions else ""}
</robot>"""
    path = tmp_path / "two.urdf"
    path.write_text(text)
    return path


def test_rotor_tags_under_a_joint_warn_naming_the_joint_and_the_line(tmp_path):
    path = two_links(tmp_path, '<drake:rotor_inertia value="1e-4"/>\n    <drake:gear_ratio value="100"/>')
    with pytest.warns(
        UserWarning, match=r"two.urdf:6: drake:rotor_inertia under <joint name='j2'> is ignored by Drake"
    ) as caught:
        reflected = arms.true_reflected_inertia(path)
    assert any("two.urdf:7: drake:gear_ratio under <joint name='j2'>" in str(w.message) for w in caught)
    np.testing.assert_allclose(reflected, [1.0, 0.0])  # the transmission's counts, the joint's does not
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        arms.true_reflected_inertia(two_links(tmp_path))  # well-formed: no warning


def test_a_joint_without_an_actuator_warns_in_true_reflected_inertia(tmp_path):
    path = two_links(tmp_path, transmissions=False)
    with pytest.warns(UserWarning, match=r"joints without an actuator \['j2'\]: their reflected inertia reads as 0"):
        arms.true_reflected_inertia(path)


def test_acpp_positive_warns_once_when_an_estimate_falls_below_beta():
    """The paper's projection acts only on estimates already below beta (eqs 16-17, Remark 3): from just above
    beta one Euler step crosses it; the warning says when, which joint and points to 'box'."""
    plant = arms.make_control_plant("lbr4p")
    q_d = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])
    law = AdaptiveActuatorInertiaController(
        plant,
        kp=9.0,
        kv=6.0,
        alpha=1.5,
        period=0.01,
        adaptation_gain=0.15,
        initial_estimate=np.full(7, 0.0151),
        projection="positive",
        beta=0.015,
    )
    with pytest.warns(
        UserWarning,
        match=r"projection='positive' let the estimate of joint \d reach .* < beta = 0.015 at t = .*projection='box'",
    ) as caught:
        logs = simulate(
            build_joint_space_loop(law, q_d, monitor_plant=False),
            np.array([0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0]),
            1.0,
        )
    assert len([w for w in caught if "projection='positive'" in str(w.message)]) == 1
    assert logs["estimate"].min() < 0.015
    box = AdaptiveActuatorInertiaController(
        plant,
        kp=9.0,
        kv=6.0,
        alpha=1.5,
        period=0.01,
        adaptation_gain=0.15,
        initial_estimate=np.full(7, 0.0151),
        projection="box",
        beta=0.015,
        beta_max=5.0,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(
            build_joint_space_loop(box, q_d, monitor_plant=False),
            np.array([0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0]),
            1.0,
        )


def test_a_trajectory_source_serves_a_second_loop():
    q_d = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])
    source = SinusoidalJointTrajectory(q_d, np.full((7, 1), 0.1), [1.0], np.zeros((7, 1)))
    runs = []
    for _ in range(2):
        law = PDController(arms.make_control_plant("lbr4p"), kp=100.0, kv=20.0, period=0.005)
        runs.append(simulate(build_joint_space_loop(law, source, monitor_plant=False), q_d, 0.5))
    np.testing.assert_array_equal(runs[0]["q"], runs[1]["q"])
    np.testing.assert_array_equal(runs[0]["desired_state"], runs[1]["desired_state"])
