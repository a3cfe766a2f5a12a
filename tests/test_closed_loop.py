"""Short closed-loop runs on the LBR4+: every controller reduces the error; sampling; Meshcat replay."""

import base64
import re
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.tree import BodyIndex
from pydrake.trajectories import PiecewisePolynomial

from acpp_drake import arms, recording
from acpp_drake.analysis.metrics import joint_space_summary
from acpp_drake.controllers import (
    AdaptiveActuatorInertiaController,
    IDFLController,
    PDController,
    SampledInverseDynamicsController,
)
from acpp_drake.diagrams import build_joint_space_loop, simulate

Q0 = np.array([0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0])
QD = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])
A0 = [0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02]
T = 0.025


def make(name):
    plant = arms.make_control_plant("lbr4p")
    adaptive = dict(kp=9, kv=6, alpha=1.5, adaptation_gain=0.15, initial_estimate=A0, period=T)
    return {
        "idfl": lambda: IDFLController(plant, kp=9, kv=6, period=T),
        "pd": lambda: PDController(plant, kp=9, kv=6, period=T),
        "acpp": lambda: AdaptiveActuatorInertiaController(plant, projection="positive", beta=0.015, **adaptive),
        "adaptive": lambda: AdaptiveActuatorInertiaController(plant, projection="none", **adaptive),
        "drake_idc": lambda: SampledInverseDynamicsController(plant, kp=9, kv=6, period=T),
    }[name]()


@pytest.mark.parametrize(
    "name, ratio", [("idfl", 0.7), ("pd", 0.05), ("acpp", 0.05), ("adaptive", 0.05), ("drake_idc", 0.7)]
)
def test_five_seconds_reduce_the_joint_error(name, ratio):
    logs = simulate(build_joint_space_loop(make(name), QD), Q0, 5.0)
    error = np.linalg.norm(logs["q"] - QD, axis=1)
    assert error[0] == pytest.approx(np.linalg.norm(Q0 - QD))
    assert error[-1] < ratio * error[0]
    assert logs["t"][1] == pytest.approx(T)
    assert logs["torque"].shape == (len(logs["t"]), 7)
    assert np.all(logs["condition_number"] > 1e4)  # the link-only M (ERRATA A4)
    if name in ("acpp", "adaptive"):
        assert np.all(logs["estimated_condition_number"] < 200)


def test_plain_law_goes_negative_and_acpp_does_not():
    """Fig 1 set-up: the plain law (9)-(10) drives two estimates below zero; ACPP keeps all positive."""
    plain = simulate(build_joint_space_loop(make("adaptive"), QD), Q0, 3.0)["estimate"]
    acpp = simulate(build_joint_space_loop(make("acpp"), QD), Q0, 3.0)["estimate"]
    assert (np.flatnonzero(plain.min(axis=0) < 0) + 1).tolist() == [2, 3]
    assert np.all(acpp > 0)


def test_torque_over_the_first_period_is_computed_from_the_initial_state():
    """The update at t_k uses x(t_k), and its torque is held over [t_k, t_k+1) (no extra delay)."""
    logs = simulate(build_joint_space_loop(make("pd"), QD), Q0, 3 * T)
    reference = make("pd")
    context = reference.CreateDefaultContext()
    reference.GetInputPort("estimated_state").FixValue(context, np.concatenate([Q0, np.zeros(7)]))
    reference.GetInputPort("desired_state").FixValue(context, np.concatenate([QD, np.zeros(7)]))
    reference.GetInputPort("desired_acceleration").FixValue(context, np.zeros(7))
    u0 = reference.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).CopyToVector()
    np.testing.assert_allclose(logs["torque"][1], u0, rtol=1e-12)  # logged at t_1: held over [t_0, t_1)
    np.testing.assert_array_equal(logs["torque"][0], 0.0)  # before the first update


def test_adaptive_law_tracks_a_moving_trajectory():
    """With the true M_m as its estimate the law (9) with A1 tracks q_d(t) up to the sampling error; the
    printed -K_v qdot (no velocity error) would leave a lag of about K_v qdot_d / K_p."""
    times = np.linspace(0.0, 6.0, 61)
    samples = QD[:, None] + 0.2 * np.sin(times)[None, :]
    trajectory = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        times, samples, np.full(7, 0.2), np.full(7, 0.2 * np.cos(6.0))
    )
    controller = AdaptiveActuatorInertiaController(
        arms.make_control_plant("lbr4p"),
        kp=9,
        kv=6,
        alpha=1.5,
        adaptation_gain=0.15,
        initial_estimate=arms.true_reflected_inertia(),
        period=0.005,
        projection="positive",
        beta=0.015,
    )
    loop = build_joint_space_loop(controller, trajectory)
    logs = simulate(loop, trajectory.value(0.0).ravel(), 5.0, v0=trajectory.EvalDerivative(0.0, 1).ravel())
    desired = np.array([trajectory.value(t).ravel() for t in logs["t"]])
    np.testing.assert_allclose(logs["desired_state"][:, :7], desired, atol=1e-15)  # the loop logs q_d(t), v_d(t)
    np.testing.assert_allclose(
        logs["desired_state"][:, 7:], [trajectory.EvalDerivative(t, 1).ravel() for t in logs["t"]], atol=1e-15
    )
    error = np.linalg.norm(logs["q"] - desired, axis=1)
    assert error[0] == 0.0
    assert error.max() < 5e-3


def test_meshcat_replay_is_written_self_contained_and_changes_nothing(tmp_path):
    path = tmp_path / "replay.html"
    with_replay = simulate(build_joint_space_loop(make("acpp"), QD), Q0, 1.0, replay_html=path)
    without = simulate(build_joint_space_loop(make("acpp"), QD), Q0, 1.0)
    np.testing.assert_array_equal(with_replay["q"], without["q"])
    html = path.read_text()
    # The scene and the animation are embedded as base64 msgpack blobs.
    blobs = [base64.b64decode(b) for b in re.findall(r"[A-Za-z0-9+/]{1000,}={0,2}", html)]
    assert any(b"lbr4p_link_7" in blob for blob in blobs)
    assert any(b"animation" in blob or b"clip" in blob for blob in blobs)
    loaded = re.findall(r"<(?:script|link|img|iframe)\b[^>]*\b(?:src|href)\s*=\s*[\"']\s*(?:https?:)?//", html)
    assert loaded == []


@pytest.mark.parametrize("model, q", [("lbr4p", Q0), ("planar3", np.full(3, np.pi / 4))])
def test_replay_frames_the_arm_and_starts_quietly(tmp_path, model, q):
    """The replay carries the model's camera (position and target, in Meshcat's y-up frame), and building
    it prints nothing (the localhost server's "listening" message is silenced)."""
    code = (
        "import numpy as np, sys; from acpp_drake.recording import write_replay; "
        f"write_replay({model!r}, np.array([0.0, 1.0]), np.array([{list(q)}] * 2), sys.argv[1])"
    )
    result = subprocess.run([sys.executable, "-c", code, str(tmp_path / "r.html")], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout == "" and "listening" not in result.stderr
    blobs = [base64.b64decode(b) for b in re.findall(r"base64,([A-Za-z0-9+/=]+)", (tmp_path / "r.html").read_text())]
    position, target = arms.CAMERA_POSES[model]
    (camera,) = [b for b in blobs if b"/Cameras/default/rotated/<object>" in b and b"position" in b]
    (set_target,) = [b for b in blobs if b"set_target" in b]
    assert _command_value(camera) == pytest.approx([position[0], position[2], -position[1]])
    assert _command_value(set_target) == pytest.approx([target[0], target[2], -target[1]])


def _command_value(blob: bytes) -> list[float]:
    """The 3-vector ``value`` of a msgpack-encoded Meshcat command (an array of three float64)."""
    start = blob.index(b"value\x93") + len(b"value\x93")
    assert blob[start : start + 27 : 9] == b"\xcb\xcb\xcb"
    return list(struct.unpack(">xdxdxd", blob[start : start + 27]))


def test_summary_of_a_loop_without_monitor_leaves_the_monitor_fields_out():
    loop = build_joint_space_loop(make("acpp"), QD, monitor_plant=False)
    logs = simulate(loop, Q0, 0.5)
    summary = joint_space_summary(logs, QD, beta=0.015)
    assert "cond_M_final" not in summary and "min_eig_M_plus_estimate" not in summary
    assert summary["final_estimate"] == pytest.approx(list(logs["estimate"][-1]))
    with_monitor = joint_space_summary(simulate(build_joint_space_loop(make("acpp"), QD), Q0, 0.5), QD, beta=0.015)
    assert with_monitor["final_error_norm"] == summary["final_error_norm"]
    assert with_monitor["cond_M_final"] > 1e4


def test_replay_of_a_model_file_frames_every_body_over_the_motion(tmp_path):
    """A model without a shipped camera gets one that sees every body origin of every frame inside
    Meshcat's 75-degree field of view."""
    arm = Path(__file__).resolve().parent / "data" / "arm3_spatial.urdf"
    t = np.linspace(0.0, 2.0, 41)
    q = np.column_stack([np.sin(2 * t), 0.8 * np.cos(t), 1.5 * t - 1.0])
    path = recording.write_replay(arm, t, q, tmp_path / "r.html")
    blobs = [base64.b64decode(b) for b in re.findall(r"base64,([A-Za-z0-9+/=]+)", path.read_text())]
    (camera,) = [b for b in blobs if b"/Cameras/default/rotated/<object>" in b and b"position" in b]
    (set_target,) = [b for b in blobs if b"set_target" in b]
    from_y_up = lambda p: np.array([p[0], -p[2], p[1]])  # noqa: E731
    position, target = from_y_up(_command_value(camera)), from_y_up(_command_value(set_target))
    plant = arms.make_control_plant(arm)
    context = plant.CreateDefaultContext()
    axis = (target - position) / np.linalg.norm(target - position)
    for sample in q:
        plant.SetPositions(context, sample)
        for index in range(plant.num_bodies()):
            p = plant.EvalBodyPoseInWorld(context, plant.get_body(BodyIndex(index))).translation() - position
            assert np.degrees(np.arccos(p @ axis / np.linalg.norm(p))) < 30.0


def test_sinusoidal_joint_trajectory_is_the_sum_with_exact_derivatives():
    from acpp_drake.trajectories import SinusoidalJointTrajectory

    A = np.array([[0.3, 0.1], [0.2, -0.05]])
    w, p = np.array([0.7, 2.1]), np.array([[0.0, 1.0], [0.5, -0.3]])
    source = SinusoidalJointTrajectory([0.1, -0.2], A, w, p)
    context = source.CreateDefaultContext()
    for t in (0.0, 0.37, 5.2):
        context.SetTime(t)
        phase = w * t + p
        expected_q = np.array([0.1, -0.2]) + (A * np.sin(phase)).sum(axis=1)
        np.testing.assert_allclose(
            source.GetOutputPort("desired_state").Eval(context),
            np.concatenate([expected_q, (A * w * np.cos(phase)).sum(axis=1)]),
            atol=1e-15,
        )
        np.testing.assert_allclose(
            source.GetOutputPort("desired_acceleration").Eval(context),
            -(A * w**2 * np.sin(phase)).sum(axis=1),
            atol=1e-15,
        )
    np.testing.assert_allclose(source.reach, [0.4, 0.25])


def test_a_run_with_a_payload_and_an_exciting_trajectory_keeps_the_natural_estimates_physical():
    from acpp_drake import adaptation
    from acpp_drake.studies.specs import JointSpaceRun

    amplitudes = tuple(tuple(row) for row in 0.2 * np.ones((7, 2)))
    run = JointSpaceRun(
        name="natural",
        controller="slotine_li_natural",
        q0=tuple(QD),
        q_d=tuple(QD),
        duration=1.0,
        period=0.005,
        kp=100.0,
        kv=20.0,
        alpha=2.0,
        initial_estimate=tuple(np.full(7, 0.5)),
        amplitudes=amplitudes,
        frequencies=(0.5, 1.3),
        phases=tuple(tuple(row) for row in np.zeros((7, 2))),
        parameter_gain=2.0,
        payload=arms.Payload(3.0, (0.08, 0.0, 0.05)),
        v0=tuple((amplitudes * np.array([0.5, 1.3])).sum(axis=1)),
    )
    logs = run.execute()
    estimates = logs["inertial_parameter_estimate"].reshape(-1, 10)
    assert np.linalg.eigvalsh(adaptation.pseudo_inertias(estimates))[:, 0].min() > 0
    assert np.linalg.norm(logs["q"][-1] - logs["desired_state"][-1, :7]) < 0.1
