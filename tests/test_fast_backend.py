"""The compiled regressor backend (acpp_drake.adaptation) against Drake's path: per evaluation on every shipped
arm, the test arms and random trees (branches, prismatic joints, welds, links declared children first), and
over a closed loop; the fallback and its notice."""

import warnings
from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from acpp_drake import arms, studies
from acpp_drake.adaptation import kernels, step_kernels, update_rules
from acpp_drake.adaptation.backends import BackendNotice
from acpp_drake.adaptation.regressor import InertialRegressor, moving_bodies
from acpp_drake.adaptation.task_kinematics import TaskKinematics

ROOT = Path(__file__).resolve().parents[1]
ARMS = [
    "lbr4p",
    "planar3",
    ROOT / "tests/data/arm3_spatial.urdf",
    ROOT / "tests/data/arm4_limits.urdf",
    ROOT / "examples/models/my_arm.urdf",
]
pytestmark = pytest.mark.skipif(not kernels.available(), reason="numba (the fast extra) is not installed")


def _rpy(rng):
    return " ".join(f"{x:.17g}" for x in rng.uniform(-np.pi, np.pi, 3))


def random_tree_urdf(seed: int, bodies: int = 7) -> str:
    """A random tree: each body's parent an earlier body (or the base), its joint revolute, prismatic or
    fixed about a random axis at a random pose, random inertials; links written in reverse order."""
    rng = np.random.default_rng(seed)
    links, joints = (
        ['<link name="base"/>'],
        ['<joint name="root" type="fixed"><parent link="world"/><child link="base"/></joint>'],
    )
    for i in range(bodies):
        m = rng.uniform(0.2, 3.0)
        spread = rng.uniform(0.005, 0.05, 3)  # second moments along the axes: moments b + c, a + c, a + b
        moments = spread.sum() - spread
        links.append(
            f'<link name="b{i}"><inertial><origin xyz="{" ".join(f"{x:.17g}" for x in rng.uniform(-0.2, 0.2, 3))}" rpy="{_rpy(rng)}"/>'
            f'<mass value="{m:.17g}"/><inertia ixx="{moments[0]:.17g}" iyy="{moments[1]:.17g}" izz="{moments[2]:.17g}" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        )
        parent = "base" if i == 0 else (f"b{rng.integers(i)}" if rng.uniform() < 0.5 else f"b{i - 1}")
        kind = "revolute" if i == 0 else str(rng.choice(["revolute", "revolute", "prismatic", "fixed"]))
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        limit = '<limit effort="100" velocity="5" lower="-3" upper="3"/>' if kind != "fixed" else ""
        joints.append(
            f'<joint name="j{i}" type="{kind}"><parent link="{parent}"/><child link="b{i}"/>'
            f'<origin xyz="{" ".join(f"{x:.17g}" for x in rng.uniform(-0.4, 0.4, 3))}" rpy="{_rpy(rng)}"/>'
            f'<axis xyz="{" ".join(f"{x:.17g}" for x in axis)}"/>{limit}</joint>'
        )
    return f'<?xml version="1.0"?><robot name="tree{seed}"><link name="world"/>{"".join(reversed(links))}{"".join(joints)}</robot>'


def plant_of(text: str) -> MultibodyPlant:
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModelsFromString(text, "urdf")
    plant.Finalize()
    return plant


def assert_backends_agree(plant, states: int, seed: int = 0):
    drake, fast = InertialRegressor(plant, backend="drake"), InertialRegressor(plant, backend="numba")
    assert drake.backend == "drake" and fast.backend == "numba"
    rng = np.random.default_rng(seed)
    n, pi = plant.num_velocities(), drake.parameters()
    worst = 0.0
    for _ in range(states):
        q, v, w, a = (rng.uniform(-2.0, 2.0, n) for _ in range(4))
        Y, Y_fast = drake.regressor(q, v, w, a), fast.regressor(q, v, w, a)
        worst = max(worst, np.abs(Y - Y_fast).max() / np.abs(Y).max())
        M = drake.mass_matrix(q, pi)
        assert np.abs(fast.mass_matrix(q, pi) - M).max() <= 1e-12 * np.abs(M).max()
    assert worst <= 1e-12, worst
    Q, P = rng.uniform(-2.0, 2.0, (50, n)), pi * rng.uniform(0.5, 1.5, (50, pi.size))  # a run's logs: batched
    M = drake.mass_matrices(Q, P)
    assert np.abs(fast.mass_matrices(Q, P) - M).max() <= 1e-12 * np.abs(M).max()


@pytest.mark.parametrize("model", ARMS, ids=lambda m: Path(str(m)).stem)
def test_the_compiled_regressor_equals_drakes_on_every_arm(model):
    assert_backends_agree(arms.make_control_plant(model), 1000)


@pytest.mark.parametrize("seed", range(5))
def test_the_compiled_regressor_equals_drakes_on_random_trees(seed):
    assert_backends_agree(plant_of(random_tree_urdf(seed)), 200, seed)


def test_bad_backend_names_the_parameter():
    plant = arms.make_control_plant("planar3")
    with pytest.raises(ValueError, match=r"backend: expected one of \('auto', 'drake', 'numba'\), got 'cuda'"):
        InertialRegressor(plant, backend="cuda")


def test_an_unsupported_joint_falls_back_with_a_notice():
    text = random_tree_urdf(0)
    start = text.index('<joint name="j1" type="') + len('<joint name="j1" type="')
    plant = plant_of(text[:start] + "planar" + text[text.index('"', start) :])  # Drake's PlanarJoint: 3 velocities
    with pytest.warns(BackendNotice, match=r"does not apply \(joint 'j1' is a planar joint .*\); using Drake's"):
        assert InertialRegressor(plant).backend == "drake"
    with pytest.raises(ValueError, match=r"backend: 'numba' cannot evaluate this plant: joint 'j1' is a planar joint"):
        InertialRegressor(plant, backend="numba")


def test_the_default_is_the_compiled_backend_without_a_notice():
    with warnings.catch_warnings():
        warnings.simplefilter("error", BackendNotice)
        assert InertialRegressor(arms.make_control_plant("lbr4p")).backend == "numba"


@pytest.mark.parametrize("controller", ["slotine_li_natural", "slotine_li_gradient"])
def test_a_closed_loop_is_the_same_with_either_backend(controller):
    """10 s of the full-parameter law on the LBR4+ (T = 5 ms): every log equal to 1e-9 relative."""
    base = studies.JointSpaceRun(
        name="loop",
        controller=controller,
        q0=(0.0, 0.5, 0.0, -1.7, 0.0, 0.0, 0.0),
        q_d=(0.0, 1.5, -1.5, -1.7, 0.0, 0.3, 0.0),
        duration=10.0,
        period=0.005,
        kp=9.0,
        kv=6.0,
        initial_estimate=(0.5,) * 7,
        parameter_gain=1.0 if controller.endswith("natural") else 0.1,
        max_rate=4.0,
        monitor=False,
    )
    logs = {
        backend: studies.JointSpaceRun(**{**base.__dict__, "backend": backend}).execute()
        for backend in ("drake", "numba")
    }
    for key, value in logs["drake"].items():
        scale = max(np.abs(value).max(), 1e-300)
        assert np.abs(logs["numba"][key] - value).max() <= 1e-9 * scale, key
    assert (
        np.abs(logs["drake"]["inertial_parameter_estimate"][-1] - logs["drake"]["inertial_parameter_estimate"][0]).max()
        > 1e-3
    )  # it adapted


def test_the_compiled_steps_equal_numpys():
    """The pseudo-inertia and rotor steps (with and without the trust region acting) and the regressor's
    two products against the numpy forms of acpp_drake.adaptation."""
    regressor = InertialRegressor(arms.make_control_plant("lbr4p"), backend="drake")
    pi = regressor.parameters().reshape(-1, 10)
    rng = np.random.default_rng(3)
    for size in (1e-3, 1.0, 30.0):  # small steps, and steps the trust region limits
        y, step = size * rng.normal(size=(7, 10)), rng.uniform(0.001, 0.1, 7)
        expected, limited = update_rules.natural_parameter_step(pi, y, step, 0.02)
        got, got_limited = update_rules.natural_parameter_step(pi, y, step, 0.02, compiled=True)
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
        np.testing.assert_array_equal(got_limited, limited)
        a, g = rng.uniform(0.1, 2.0, 7), size * rng.normal(size=7)
        np.testing.assert_allclose(
            update_rules.natural_positive_step(a, g, 0.05, 0.02, compiled=True)[0],
            update_rules.natural_positive_step(a, g, 0.05, 0.02)[0],
            rtol=1e-15,
        )
    with pytest.raises(np.linalg.LinAlgError):
        update_rules.natural_parameter_step(-pi, y, step, 0.02, compiled=True)
    x, w, a = rng.uniform(-1, 1, 14), rng.uniform(-1, 1, 7), rng.uniform(-1, 1, 7)
    J, K = regressor.wrench_maps_at(x, w, a)
    s, a_hat, rows = rng.normal(size=7), rng.uniform(0.1, 1, 7), np.array([1, 4, 6])
    tau, gradient = np.empty(7), np.empty((3, 10))
    step_kernels.products(J, K, pi, rows, s, a, a_hat, tau, gradient)
    Y = regressor.regressor_at(x, w, a)
    np.testing.assert_allclose(tau, Y @ pi.reshape(-1) + a * a_hat, rtol=1e-13, atol=1e-13 * np.abs(tau).max())
    np.testing.assert_allclose(
        gradient, (Y.T @ s).reshape(-1, 10)[rows], rtol=1e-12, atol=1e-13 * np.abs(gradient).max()
    )


def test_the_compiled_projection_equals_numpys():
    """step_kernels.project_parameters against update_rules.project_pseudo_inertias (from and to parameters) on
    bodies inside the set (copied bit for bit), above it, below it and indefinite; and against the set's
    definition: the projected L_r^-1 P L_r^-T has its eigenvalues in [low, high]."""
    from acpp_drake.adaptation.parameters import (
        BASIS_FLAT,
        BASIS_INVERSE_C,
        parameters_from_pseudo_inertias,
        pseudo_inertias,
    )

    reference = InertialRegressor(arms.make_control_plant("lbr4p"), backend="drake").parameters().reshape(-1, 10)
    factor = np.linalg.cholesky(pseudo_inertias(reference))
    rng = np.random.default_rng(5)
    low, high = 1e-3, 1.0
    for scale, outside in ((0.5, False), (3.0, True), (1e-4, True), (-0.2, True)):  # inside; above; below; indefinite
        Q = np.linalg.qr(rng.normal(size=(7, 4, 4)))[0]  # L_r^-1 P L_r^-T = scale Q diag(d) Q^T, d in [0.6, 1.4]
        d = rng.uniform(0.6, 1.4, (7, 4)) * (np.array([1.0, 1.0, 1.0, -1.0]) if scale < 0 else 1.0)
        pi = parameters_from_pseudo_inertias(
            factor @ (abs(scale) * (Q * d[:, None, :]) @ Q.swapaxes(-1, -2)) @ factor.swapaxes(-1, -2)
        )
        P, expected_projected = update_rules.project_pseudo_inertias(pseudo_inertias(pi), factor, low, high)
        assert (expected_projected == outside).all()
        expected = parameters_from_pseudo_inertias(P) if expected_projected.any() else pi
        out, projected = np.empty_like(pi), np.empty(len(pi), dtype=bool)
        step_kernels.project_parameters(pi, factor, low, high, BASIS_FLAT, BASIS_INVERSE_C, out, projected)
        np.testing.assert_array_equal(projected, expected_projected)
        np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
        np.testing.assert_array_equal(out[~projected], pi[~projected])
        inverse = np.linalg.inv(factor)
        mu = np.linalg.eigvalsh(inverse @ pseudo_inertias(out) @ inverse.swapaxes(-1, -2))
        assert mu.min() >= low * (1 - 1e-9) and mu.max() <= high * (1 + 1e-9)


def assert_task_backends_agree(plant, frame, rows, states: int, seed: int = 0):
    drake, fast = (
        TaskKinematics(plant, frame, rows, backend="drake"),
        TaskKinematics(plant, frame, rows, backend="numba"),
    )
    assert drake.backend == "drake" and fast.backend == "numba"
    rng = np.random.default_rng(seed)
    n = plant.num_velocities()
    for _ in range(states):
        q, v = rng.uniform(-2.0, 2.0, n), rng.uniform(-2.0, 2.0, n)
        for name, expected, got in zip(("x", "J", "Jdot"), drake.task_state(q, v), fast.task_state(q, v)):
            assert np.abs(got - expected).max() <= 1e-12 * max(np.abs(expected).max(), 1e-12), name


@pytest.mark.parametrize("model", ARMS, ids=lambda m: Path(str(m)).stem)
def test_the_compiled_task_kinematics_equal_drakes_on_every_arm(model):
    """x, J and Jdot of the last body's origin (a point offset from it on the planar arm's tip frame)."""
    plant = arms.make_control_plant(model)
    frame = "planar3_tip" if model == "planar3" else moving_bodies(plant)[-1].body_frame()
    assert_task_backends_agree(plant, frame, (0, 1, 2) if plant.num_velocities() >= 4 else (0, 1), 300)


@pytest.mark.parametrize("seed", range(5))
def test_the_compiled_task_kinematics_equal_drakes_on_random_trees(seed):
    """A frame offset from a random body of a random tree (branches, prismatic joints, welds)."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.tree import FixedOffsetFrame

    plant = MultibodyPlant(0.0)
    Parser(plant).AddModelsFromString(random_tree_urdf(seed), "urdf")
    body = plant.GetBodyByName(f"b{np.random.default_rng(seed).integers(3, 7)}")
    frame = plant.AddFrame(
        FixedOffsetFrame("task", body.body_frame(), RigidTransform(np.random.default_rng(seed).uniform(-0.3, 0.3, 3)))
    )
    plant.Finalize()
    assert_task_backends_agree(plant, frame, (0, 1, 2), 100, seed)


def test_the_task_kinematics_backend_is_checked_and_falls_back_with_a_notice():
    with pytest.raises(ValueError, match=r"backend: expected one of \('auto', 'drake', 'numba'\), got 'gpu'"):
        TaskKinematics(arms.make_control_plant("planar3"), "planar3_tip", (0, 1), backend="gpu")
    text = random_tree_urdf(0)
    start = text.index('<joint name="j3" type="') + len('<joint name="j3" type="')
    plant = plant_of(text[:start] + "planar" + text[text.index('"', start) :])
    with pytest.warns(
        BackendNotice, match=r"TaskKinematics: the compiled backend does not apply \(joint 'j3' is a planar joint"
    ):
        assert TaskKinematics(plant, "b2", (0, 1)).backend == "drake"  # j3, off its path, is planar
    with pytest.raises(ValueError, match=r"backend: 'numba' cannot evaluate this plant"):
        TaskKinematics(plant, "b2", (0, 1), backend="numba")


def test_a_task_space_closed_loop_is_the_same_with_either_backend():
    """4 s of the task-space natural law on the planar arm (compiled regressor and task kinematics against
    Drake's path for both): every log equal to 1e-9 relative, and the estimates moved."""
    logs = {}
    for backend in ("drake", "numba"):
        logs[backend] = studies.TaskSpaceRun(
            name="circle",
            kind="slotine_li",
            model="planar3",
            frame="planar3_tip",
            task_rows=(0, 1),
            q0=(0.75, 0.8, 0.8),
            duration=4.0,
            period=0.001,
            center=(0.0, 2.0),
            radius=0.1,
            angular_frequency=0.25,
            options=(
                ("task_gain", 10.0),
                ("kd", 50.0),
                ("rule", "natural"),
                ("parameter_gain", 1e7),
                ("max_step", 0.2),
                ("adaptation_start", 1.0),
                ("nullspace_objective", "none"),
                ("backend", backend),
            ),
        ).execute()
    for key, value in logs["drake"].items():
        scale = max(np.abs(value).max(), 1e-300)
        assert np.abs(logs["numba"][key] - value).max() <= 1e-9 * scale, key
    estimate = logs["drake"]["inertial_parameter_estimate"]
    assert np.abs(estimate[-1] - estimate[0]).max() > 1e-3
