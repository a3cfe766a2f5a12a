"""The shipped models: kinematics against the DH chain, reflected inertia, conditioning, packaging."""

import shutil
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pytest

from acpp_drake import arms

ROOT = Path(__file__).resolve().parents[1]
Q_D = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])

# DQ Robotics KukaLwr4Robot, standard DH (the chain models/lbr4p.urdf reproduces): theta offsets 0, a = 0.
DH_D = [0.310, 0, 0.4, 0, 0.39, 0, 0]
DH_ALPHA = [np.pi / 2, -np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, 0]


def dh_frames(q):
    """World poses of DH frames 1..7 of the standard-DH chain."""
    pose, frames = np.eye(4), []
    for theta, d, alpha in zip(q, DH_D, DH_ALPHA):
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        pose = pose @ np.array([[ct, -st * ca, st * sa, 0], [st, ct * ca, -ct * sa, 0], [0, sa, ca, d], [0, 0, 0, 1]])
        frames.append(pose)
    return frames


def test_forward_kinematics_equals_dh_chain():
    plant = arms.make_control_plant("lbr4p")
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 7)
        plant.SetPositions(context, q)
        dh = dh_frames(q)
        link = lambda i: plant.GetBodyByName(f"lbr4p_link_{i}").EvalPoseInWorld(context)  # noqa: E731
        # Shoulder (DH frames 1, 2), elbow (3, 4) and wrist centre (5, 6, 7) are URDF link origins 2, 4, 6.
        np.testing.assert_allclose(link(2).translation(), dh[0][:3, 3], atol=1e-14)
        np.testing.assert_allclose(link(4).translation(), dh[2][:3, 3], atol=1e-14)
        np.testing.assert_allclose(link(6).translation(), dh[6][:3, 3], atol=1e-14)
        # The flange frame is DH frame 7 moved 0.078 m along its z axis, with the same orientation.
        np.testing.assert_allclose(link(7).rotation().matrix(), dh[6][:3, :3], atol=1e-14)
        np.testing.assert_allclose(link(7).translation(), dh[6][:3, 3] + 0.078 * dh[6][:3, 2], atol=1e-14)


@pytest.mark.parametrize(
    "actuator_set, scale", [(None, 1.0), ("ott2008", 0.25), ("iiwa14_estimate", 1.0), ("iiwa14_estimate", 2.0)]
)
def test_true_minus_control_mass_matrix_is_reflected_inertia(actuator_set, scale):
    true = arms.make_true_plant("lbr4p", actuator_set=actuator_set, reflected_inertia_scale=scale)
    control = arms.make_control_plant("lbr4p")
    table = arms.ACTUATOR_SETS["lbr4p"][actuator_set or "ott2008"]
    expected = scale * np.array(table.rotor_inertia) * np.array(table.gear_ratio) ** 2
    rng = np.random.default_rng(2)
    true_context, control_context = true.CreateDefaultContext(), control.CreateDefaultContext()
    for _ in range(5):
        q = rng.uniform(-2, 2, 7)
        true.SetPositions(true_context, q)
        control.SetPositions(control_context, q)
        difference = true.CalcMassMatrix(true_context) - control.CalcMassMatrix(control_context)
        np.testing.assert_allclose(np.diag(difference), expected, rtol=1e-12)
        assert np.all(difference[~np.eye(7, dtype=bool)] == 0.0)
    # The default set is the one written in the URDF (Ott 2008, r = 160): 1.836 ... 1.392 kg m^2.
    np.testing.assert_allclose(arms.true_reflected_inertia()[[0, 1, 6]], [1.836, 4.447, 1.392], atol=1e-3)
    root = ElementTree.parse(arms.model_file("lbr4p")).getroot()
    in_file = [
        float(actuator.find("{http://drake.mit.edu}rotor_inertia").get("value"))
        * float(actuator.find("{http://drake.mit.edu}gear_ratio").get("value")) ** 2
        for actuator in root.iter("actuator")
    ]
    np.testing.assert_allclose(in_file, arms.true_reflected_inertia(), rtol=1e-12)


def test_control_plant_with_estimate_in_joint_order():
    """An estimate is per joint even where actuators are declared out of joint order (tests/data arm)."""
    path = ROOT / "tests" / "data" / "arm3_spatial.urdf"
    estimate = np.array([0.3, 0.2, 0.1])
    with_estimate = arms.make_control_plant(path, reflected_inertia=estimate)
    links_only = arms.make_control_plant(path)
    c1, c0 = with_estimate.CreateDefaultContext(), links_only.CreateDefaultContext()
    np.testing.assert_allclose(
        with_estimate.CalcMassMatrix(c1) - links_only.CalcMassMatrix(c0), np.diag(estimate), atol=1e-15
    )


def test_condition_numbers_of_the_lbr4p():
    """ERRATA A4: cond(M(q_d)) of the CAD link set is about 2.1e4 (the paper says 8e3); M + M_m about 4."""
    control = arms.make_control_plant("lbr4p")
    true = arms.make_true_plant("lbr4p")
    c, t = control.CreateDefaultContext(), true.CreateDefaultContext()
    control.SetPositions(c, Q_D)
    true.SetPositions(t, Q_D)
    M = control.CalcMassMatrix(c)
    assert 2.0e4 < np.linalg.cond(M) < 2.3e4
    assert np.linalg.eigvalsh(M)[0] == pytest.approx(7.0e-5, rel=0.05)  # link 7's axial inertia (A4)
    assert 3.0 < np.linalg.cond(true.CalcMassMatrix(t)) < 5.0


def test_planar3_matches_errata_b7():
    plant = arms.make_true_plant("planar3")
    context = plant.CreateDefaultContext()
    for q1, q3 in [(0.0, 0.0), (1.0, -2.0)]:
        plant.SetPositions(context, [q1, 0.7, q3])
        M = plant.CalcMassMatrix(context)
        c2 = np.cos(0.7)
        # CoM at each proximal joint, l = 1, no rotor inertia: link 1's mass never moves, m2 sits on joint
        # 2 and m3 on joint 3; M depends on q2 only.
        m2, m3, i1, i2, i3 = 0.5, 0.5, 1.5, 1.0, 0.5
        expected = np.array(
            [
                [i1 + i2 + i3 + m2 + m3 * (2 + 2 * c2), i2 + i3 + m3 * (1 + c2), i3],
                [i2 + i3 + m3 * (1 + c2), i2 + i3 + m3, i3],
                [i3, i3, i3],
            ]
        )
        np.testing.assert_allclose(M, expected, atol=1e-14)
        np.testing.assert_allclose(plant.CalcGravityGeneralizedForces(context), 0.0, atol=1e-14)


def test_unknown_model_is_a_value_error():
    with pytest.raises(ValueError, match="model"):
        arms.make_control_plant("no_such_arm")
    with pytest.raises(ValueError, match="model"):
        arms.make_control_plant("/no/such/file.urdf")
    with pytest.raises(ValueError, match="actuator_set"):
        arms.make_true_plant("lbr4p", actuator_set="bogus")
    with pytest.raises(ValueError, match="reflected_inertia_scale"):
        arms.make_true_plant("lbr4p", reflected_inertia_scale=-1.0)


def test_models_found_from_a_non_editable_install(tmp_path):
    """``pip install .`` (not editable) ships the URDFs inside the package."""
    source, target = tmp_path / "source", tmp_path / "site"
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "acpp_drake", "models"):  # a copy: the build writes next to it
        (shutil.copytree if (ROOT / name).is_dir() else shutil.copy)(ROOT / name, source / name)
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(target), str(source)],
        check=True,
        capture_output=True,
    )
    code = "from acpp_drake import arms; print(arms.model_file('lbr4p')); print(arms.model_file('planar3'))"
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env={"PYTHONPATH": str(target)}, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    for line in result.stdout.split():
        assert Path(line).is_file() and Path(line).is_relative_to(target)


ARM3 = ROOT / "tests" / "data" / "arm3_spatial.urdf"
# tests/data/arm3_spatial.urdf declares its transmissions in the order 3, 1, 2 (rotor inertia, gear ratio 100).
ARM3_REFLECTED = np.array([5e-5, 4e-5, 2e-5]) * 100.0**2


def test_true_reflected_inertia_of_a_file_is_read_from_the_file_in_joint_order():
    np.testing.assert_allclose(arms.true_reflected_inertia(ARM3), ARM3_REFLECTED, rtol=1e-15)
    np.testing.assert_allclose(arms.true_reflected_inertia(str(ARM3), scale=0.5), 0.5 * ARM3_REFLECTED, rtol=1e-15)
    with pytest.raises(ValueError, match="^actuator_set: named actuator sets exist only for the shipped models"):
        arms.true_reflected_inertia(ARM3, actuator_set="ott2008")


@pytest.mark.parametrize("scale", [1.0, 0.5, 3.0])
def test_true_plant_of_a_file_adds_the_scaled_reflected_inertia(scale):
    true = arms.make_true_plant(ARM3, reflected_inertia_scale=scale)
    control = arms.make_control_plant(ARM3)
    true_context, control_context = true.CreateDefaultContext(), control.CreateDefaultContext()
    q = np.array([0.3, -0.7, 1.1])
    true.SetPositions(true_context, q)
    control.SetPositions(control_context, q)
    difference = true.CalcMassMatrix(true_context) - control.CalcMassMatrix(control_context)
    np.testing.assert_allclose(difference, np.diag(scale * ARM3_REFLECTED), atol=1e-14)


def test_a_payload_adds_its_parameters_to_the_body_it_is_welded_to():
    """The payload (welded at link 7's origin) moves with link 7: the true plant's dynamics are those of the
    plain arm whose link 7 carries both sets of inertial parameters (acpp_drake.adaptation)."""
    from acpp_drake.adaptation.parameters import parameters_from_spatial_inertia
    from acpp_drake.adaptation.regressor import InertialRegressor
    from acpp_drake.arms.dynamics import RigidBodyTerms

    payload = arms.Payload(mass=3.0, center_of_mass=(0.08, 0.0, 0.05))
    loaded = arms.make_true_plant("lbr4p", payload=payload, reflected_inertia_scale=0.0)
    assert loaded.HasBodyNamed("payload") and loaded.num_velocities() == 7
    regressor = InertialRegressor(arms.make_control_plant("lbr4p"))
    pi = regressor.parameters()
    pi[60:70] += parameters_from_spatial_inertia(payload.spatial_inertia())
    np.testing.assert_allclose(parameters_from_spatial_inertia(payload.spatial_inertia())[:4], [3.0, 0.24, 0.0, 0.15])
    terms = RigidBodyTerms(loaded)
    rng = np.random.default_rng(0)
    for _ in range(3):
        q, v, w, a = (rng.uniform(-1, 1, 7) for _ in range(4))
        np.testing.assert_allclose(
            regressor.regressor(q, v, w, a) @ pi, terms.passivity_terms(np.concatenate([q, v]), a, w), atol=1e-11
        )
    with pytest.raises(ValueError, match="^payload: the model has no body named 'hand'"):
        arms.make_true_plant("lbr4p", payload=arms.Payload(1.0, (0, 0, 0), body="hand"))
    with pytest.raises(ValueError, match="^payload.mass:"):
        arms.make_true_plant("lbr4p", payload=arms.Payload(-1.0, (0, 0, 0)))
    with pytest.raises(ValueError, match="^payload.inertia:"):
        arms.make_true_plant("lbr4p", payload=arms.Payload(1.0, (0, 0, 0), inertia=(1.0, 0.1, 0.1)))


def test_true_plant_scales_per_joint_and_its_links():
    scales = np.array([0.25, 0.5, 1.0, 2.0, 4.0, 1.5, 0.75])
    true = arms.make_true_plant("lbr4p", reflected_inertia_scale=tuple(scales))
    control = arms.make_control_plant("lbr4p")
    q = np.linspace(-1, 1, 7)
    a, b = true.CreateDefaultContext(), control.CreateDefaultContext()
    true.SetPositions(a, q)
    control.SetPositions(b, q)
    difference = true.CalcMassMatrix(a) - control.CalcMassMatrix(b)
    np.testing.assert_allclose(difference, np.diag(scales * arms.true_reflected_inertia("lbr4p")), atol=1e-13)
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    heavy, _ = arms.add_true_plant(builder, "lbr4p", reflected_inertia_scale=0.0, mass_scale=1.2, inertia_scale=0.9)
    reference = arms.make_control_plant("lbr4p", mass_scale=1.2, inertia_scale=0.9)
    c, d = heavy.CreateDefaultContext(), reference.CreateDefaultContext()
    heavy.SetPositions(c, q)
    reference.SetPositions(d, q)
    np.testing.assert_allclose(heavy.CalcMassMatrix(c), reference.CalcMassMatrix(d), atol=1e-14)
    with pytest.raises(ValueError, match="^reflected_inertia_scale: every entry"):
        arms.make_true_plant("lbr4p", reflected_inertia_scale=(1.0, -1.0, 1, 1, 1, 1, 1))
