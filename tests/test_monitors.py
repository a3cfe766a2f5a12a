"""condition_number_bound and the monitor's bound output.

The checks use Drake's own M(q) (CalcMassMatrix) and numpy's SVD-based cond, never the bound's derivation:
the bound must hold at random q within the limits with random estimates and every corner of the box, and
it is compared with formulas derived by hand for one revolute joint, a revolute-prismatic arm and planar3.
"""

import itertools

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, RevoluteJoint, RotationalInertia, SpatialInertia
from reference import ROOT_ARM3

from acpp_drake import arms
from acpp_drake.analysis import monitors
from acpp_drake.analysis.monitors import ConditionBound, InertiaConditioningMonitor, condition_number_bound

BETA, BETA_MAX = 0.015, 5.0


def parse(urdf: str) -> MultibodyPlant:
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModelsFromString(urdf, "urdf")
    plant.Finalize()
    return plant


def isotropic(mass, inertia, xyz="0 0 0"):
    return (
        f'<inertial><origin xyz="{xyz}"/><mass value="{mass}"/>'
        f'<inertia ixx="{inertia}" iyy="{inertia}" izz="{inertia}" ixy="0" ixz="0" iyz="0"/></inertial>'
    )


def one_joint_urdf(mass, inertia, r, h, transmission="", tool=""):
    """One revolute joint (axis z of a tilted, offset joint frame) carrying a body with isotropic inertia
    about its centre of mass, which sits at distance r from the axis and h along it (and ``tool``)."""
    return f"""<robot name="one" xmlns:drake="http://drake.mit.edu"><link name="world"/>
      <link name="base"/>
      <joint name="weld" type="fixed"><parent link="world"/><child link="base"/><origin xyz="0.3 -0.2 0.5" rpy="0.4 0 0"/></joint>
      <link name="arm">{isotropic(mass, inertia, f"{r} 0 {h}")}</link>
      <joint name="hinge" type="revolute"><parent link="base"/><child link="arm"/>
        <origin xyz="0.1 0.2 0.3" rpy="0.3 0.2 0.1"/><axis xyz="0 0 1"/><limit effort="1" velocity="1" lower="-1" upper="2"/></joint>
      {tool}{transmission}</robot>"""


def revolute_prismatic_urdf(limit):
    """Revolute z at the origin, then a prismatic joint along the radial x axis carrying a body of mass 2 and
    isotropic inertia 0.1 at its origin: M(q) = diag(2 q2^2 + 0.1, 2)."""
    return f"""<robot name="rp"><link name="world"/><link name="l1"/>
      <link name="l2">{isotropic(2.0, 0.1)}</link>
      <joint name="j1" type="revolute"><parent link="world"/><child link="l1"/><axis xyz="0 0 1"/>
        <limit effort="1" velocity="1" lower="-3" upper="3"/></joint>
      <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/><axis xyz="1 0 0"/>{limit}</joint>
    </robot>"""


def sampling_limits(plant):
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    return np.where(np.isfinite(lower), lower, -np.pi), np.where(np.isfinite(upper), upper, np.pi)


def mass_matrices(plant, count, seed):
    rng = np.random.default_rng(seed)
    lower, upper = sampling_limits(plant)
    context = plant.CreateDefaultContext()
    for _ in range(count):
        q = rng.uniform(lower, upper)
        plant.SetPositions(context, q)
        yield q, plant.CalcMassMatrix(context)


def check_bound_holds(plant, result, count=40, seed=1):
    """At random q: cond(M + diag(a)) <= bound for random a in the box and at every corner; the eigenvalue
    bounds hold; and every random a is beaten by a corner (the corners argument of sampled_max)."""
    n = plant.num_velocities()
    rng = np.random.default_rng(seed + 100)
    corners = np.array(list(itertools.product((result.beta, result.beta_max), repeat=n)))
    worst_seen = 0.0
    for _, M in mass_matrices(plant, count, seed):
        eigenvalues = np.linalg.eigvalsh(M)
        assert eigenvalues[-1] + result.beta_max <= result.lambda_max_bound
        assert eigenvalues[0] >= result.links_lambda_min_bound
        inside = rng.uniform(result.beta, result.beta_max, (20, n))
        at_corners = np.linalg.cond(M[None] + np.einsum("ki,ij->kij", corners, np.eye(n)))
        in_box = np.linalg.cond(M[None] + np.einsum("ki,ij->kij", inside, np.eye(n)))
        assert at_corners.max() <= result.bound and in_box.max() <= result.bound
        assert in_box.max() <= at_corners.max() * (1 + 1e-9)
        for a in np.vstack([corners, inside]):
            estimated = M + np.diag(a)
            assert np.linalg.eigvalsh(estimated)[0] >= result.lambda_min_bound * (1 - 1e-12)
            assert np.linalg.eigvalsh(estimated)[-1] <= result.lambda_max_bound
        worst_seen = max(worst_seen, at_corners.max())
    assert result.sampled_max <= result.bound
    return worst_seen


def check_sampled_max_is_attained(plant, result):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.array(result.sampled_argmax_q))
    M = plant.CalcMassMatrix(context)
    assert np.all(np.isin(result.sampled_argmax_a, (result.beta, result.beta_max)))
    assert np.linalg.cond(M + np.diag(result.sampled_argmax_a)) == pytest.approx(result.sampled_max, rel=1e-9)
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    assert np.all(np.array(result.sampled_argmax_q) >= np.minimum(lower, -np.pi))
    assert np.all(np.array(result.sampled_argmax_q) <= np.maximum(upper, np.pi))


CASES = {
    "lbr4p": lambda: arms.make_control_plant("lbr4p"),
    "lbr4p_true": lambda: arms.make_true_plant("lbr4p"),
    "planar3": lambda: arms.make_control_plant("planar3"),
    "arm3": lambda: arms.make_control_plant(ROOT_ARM3),
    "arm3_true": lambda: arms.make_true_plant(ROOT_ARM3),
    "revolute_prismatic": lambda: parse(
        revolute_prismatic_urdf('<limit effort="1" velocity="1" lower="0.2" upper="0.5"/>')
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bound_holds_at_random_q_and_estimates_and_at_the_corners(case):
    plant = CASES[case]()
    result = condition_number_bound(plant, BETA, BETA_MAX, num_samples=150, seed=0)
    assert isinstance(result, ConditionBound)
    assert (result.beta, result.beta_max, result.num_samples, result.seed, result.corners) == (
        BETA,
        BETA_MAX,
        150,
        0,
        "all",
    )
    worst_seen = check_bound_holds(plant, result)
    check_sampled_max_is_attained(plant, result)
    assert result.lambda_max_bound <= result.trace_bound
    assert 1.0 <= result.sampled_max and worst_seen <= result.bound
    # The plant's own reflected inertia R (true plants) adds to the lower bound: mu + beta + min R.
    reflected = np.zeros(plant.num_velocities())
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        reflected[actuator.joint().velocity_start()] = actuator.default_reflected_inertia()
    assert result.lambda_min_bound == pytest.approx(result.links_lambda_min_bound + BETA + reflected.min(), rel=1e-12)


def test_lbr4p_bound_for_the_acpp_box_and_a_smaller_beta_max():
    plant = arms.make_control_plant("lbr4p")
    small = condition_number_bound(plant, BETA, 0.5, num_samples=150)
    large = condition_number_bound(plant, BETA, BETA_MAX, num_samples=150)
    check_bound_holds(plant, small, count=20, seed=5)
    # The box widens: both the bound and the worst sampled corner grow; cond(M) alone (~1e4) is far above.
    assert small.bound < large.bound and small.sampled_max < large.sampled_max
    assert 1e2 < small.sampled_max <= small.bound < 1e3
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, [0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])  # the ACPP paper's q_d
    assert np.linalg.cond(plant.CalcMassMatrix(context)) > 1e4 > 10 * large.bound


TOOL_MASS, TOOL_INERTIA, TOOL_OFFSET, TOOL_ROLL, TOOL_COM = 0.8, 0.005, (0.25, -0.1, 0.4), 0.7, (0.15, 0.0, 0.3)
TOOL = f"""<link name="tool">{isotropic(TOOL_MASS, TOOL_INERTIA, " ".join(map(str, TOOL_COM)))}</link>
  <joint name="tool_weld" type="fixed"><parent link="arm"/><child link="tool"/>
    <origin xyz="{" ".join(map(str, TOOL_OFFSET))}" rpy="{TOOL_ROLL} 0 0"/></joint>"""


@pytest.mark.parametrize(
    "rotor_inertia, gear_ratio, with_tool",
    [(None, None, False), (3e-4, 20.0, False), (None, None, True), (3e-4, 20.0, True)],
)
def test_one_revolute_joint_matches_the_hand_formula(rotor_inertia, gear_ratio, with_tool):
    mass, inertia, r, h = 1.7, 0.02, 0.35, 0.6
    transmission = ""
    reflected = 0.0
    if rotor_inertia is not None:
        transmission = f"""<transmission name="t" type="SimpleTransmission"><joint name="hinge"/><actuator name="m">
          <drake:rotor_inertia value="{rotor_inertia}"/><drake:gear_ratio value="{gear_ratio}"/></actuator></transmission>"""
        reflected = rotor_inertia * gear_ratio**2
    plant = parse(one_joint_urdf(mass, inertia, r, h, transmission, TOOL if with_tool else ""))
    # By hand: kinetic energy (m r^2 + I) qdot^2 / 2 (the offset h along the axis does not count), plus R.
    M = mass * r**2 + inertia + reflected
    if with_tool:
        # The tool's CoM in the arm frame: offset + R_x(roll) com = (a + d, b - e sin(roll), c + e cos(roll)),
        # at distance sqrt((a + d)^2 + (b - e sin(roll))^2) from the arm's z axis; it turns with the arm.
        (a, b, _), (d, _, e) = TOOL_OFFSET, TOOL_COM
        tool_r2 = (a + d) ** 2 + (b - e * np.sin(TOOL_ROLL)) ** 2
        M += TOOL_MASS * tool_r2 + TOOL_INERTIA
        inertia += TOOL_INERTIA  # the rotational floor counts both bodies of the rigid segment
    context = plant.CreateDefaultContext()
    for q in (-1.0, 0.3, 2.0):
        plant.SetPositions(context, [q])
        assert plant.CalcMassMatrix(context)[0, 0] == pytest.approx(M, rel=1e-12)
    result = condition_number_bound(plant, BETA, BETA_MAX, num_samples=20)
    # lambda_max <= m r^2 + I + R + beta_max and lambda_min >= I + R + beta (the rotational inertia alone).
    assert result.lambda_max_bound == pytest.approx(M + BETA_MAX, rel=1e-8)
    assert result.links_lambda_min_bound == pytest.approx(inertia, rel=1e-8)
    assert result.lambda_min_bound == pytest.approx(inertia + reflected + BETA, rel=1e-8)
    assert result.bound == pytest.approx((M + BETA_MAX) / (inertia + reflected + BETA), rel=1e-8)
    assert result.bound >= (M + BETA_MAX) / (inertia + reflected + BETA)  # rounded up, never down
    assert result.sampled_max == pytest.approx(1.0)  # a 1 x 1 matrix


def test_anisotropic_inertia_uses_its_largest_and_smallest_principal_moments():
    # About the axis z the body shows izz = 0.03 (its largest moment): lambda_max is exact; the rotational
    # floor may use only the smallest moment, ixx = 0.01, whatever the axis.
    mass, r = 1.2, 0.3
    urdf = one_joint_urdf(mass, 0.0, r, 0.1).replace(
        'ixx="0.0" iyy="0.0" izz="0.0"', 'ixx="0.01" iyy="0.02" izz="0.03"'
    )
    plant = parse(urdf)
    context = plant.CreateDefaultContext()
    assert plant.CalcMassMatrix(context)[0, 0] == pytest.approx(mass * r**2 + 0.03, rel=1e-12)
    result = condition_number_bound(plant, BETA, BETA_MAX, num_samples=5)
    assert result.lambda_max_bound == pytest.approx(mass * r**2 + 0.03 + BETA_MAX, rel=1e-8)
    assert result.links_lambda_min_bound == pytest.approx(0.01, rel=1e-8)


@pytest.mark.parametrize("reversed_joint", [False, True])
def test_joint_frames_offset_from_the_body_frame_and_a_reversed_joint(reversed_joint):
    """A joint built in code, its frame on the body rotated and shifted from the body frame (URDF joints
    never are), and once declared with the moving body as its parent: M = m d^2 + I by hand, d the distance
    from the axis (z of the frame M, through its origin) to the centre of mass."""
    mass, inertia, p_com = 1.3, 0.02, np.array([0.2, -0.1, 0.3])
    X_BM = RigidTransform(RollPitchYaw(0.5, -0.3, 0.2), [0.05, 0.1, -0.2])
    plant = MultibodyPlant(0.0)
    body = plant.AddRigidBody(
        "B", SpatialInertia.MakeFromCentralInertia(mass, p_com, RotationalInertia(inertia, inertia, inertia))
    )
    on_body = plant.AddFrame(FixedOffsetFrame("M", body.body_frame(), X_BM))
    on_world = plant.AddFrame(FixedOffsetFrame("F", plant.world_frame(), RigidTransform([0.3, 0.0, 0.1])))
    frames = (on_body, on_world) if reversed_joint else (on_world, on_body)
    plant.AddJoint(RevoluteJoint("j", *frames, [0.0, 0.0, 1.0]))
    plant.Finalize()
    axis = X_BM.rotation().matrix()[:, 2]
    d = np.linalg.norm(np.cross(axis, p_com - X_BM.translation()))
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, [0.4])
    assert plant.CalcMassMatrix(context)[0, 0] == pytest.approx(mass * d**2 + inertia, rel=1e-12)
    result = condition_number_bound(plant, BETA, BETA_MAX, num_samples=5)
    assert result.lambda_max_bound == pytest.approx(mass * d**2 + inertia + BETA_MAX, rel=1e-8)
    assert result.links_lambda_min_bound == pytest.approx(inertia, rel=1e-8)


def test_two_parallel_axes_with_offsets_along_them_attain_the_lambda_max_bound():
    """Axes z, the second 0.5 along x and 0.7 up z from the first, the first body's CoM 0.2 along x and 0.3
    up, the second's 0.4 along its x: offsets along an axis do not count for that axis (0.2 and 0.5 + 0.4
    from axis 1, 0.4 from axis 2), and the bound is attained stretched (q2 = 0), where lambda_max(M) is
    largest. (An axial offset of the second CoM would count for axis 1: axes need not stay parallel.)"""
    urdf = f"""<robot name="two"><link name="world"/>
      <link name="l1">{isotropic(1.0, 0.01, "0.2 0 0.3")}</link>
      <link name="l2">{isotropic(0.6, 0.004, "0.4 0 0")}</link>
      <joint name="j1" type="revolute"><parent link="world"/><child link="l1"/><axis xyz="0 0 1"/>
        <limit effort="1" velocity="1" lower="-3" upper="3"/></joint>
      <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0.7"/><axis xyz="0 0 1"/>
        <limit effort="1" velocity="1" lower="-3" upper="3"/></joint></robot>"""
    plant = parse(urdf)
    result = condition_number_bound(plant, BETA, BETA_MAX, num_samples=50)
    K = 0.01 * np.outer([1, 0], [1, 0]) + 1.0 * 0.2**2 * np.outer([1, 0], [1, 0])
    K += 0.004 * np.outer([1, 1], [1, 1]) + 0.6 * np.outer([0.9, 0.4], [0.9, 0.4])
    assert result.lambda_max_bound == pytest.approx(np.linalg.eigvalsh(K)[-1] + BETA_MAX, rel=1e-8)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, [1.0, 0.0])
    assert result.lambda_max_bound == pytest.approx(
        np.linalg.eigvalsh(plant.CalcMassMatrix(context))[-1] + BETA_MAX, rel=1e-8
    )
    check_bound_holds(plant, result, count=20)


def test_revolute_prismatic_arm_matches_the_hand_formula_and_an_unbounded_travel_gives_inf():
    plant = parse(revolute_prismatic_urdf('<limit effort="1" velocity="1" lower="0.2" upper="0.5"/>'))
    result = condition_number_bound(plant, BETA, BETA_MAX, num_samples=50)
    # Joint 1's axis is at most 0.5 (travel) from the mass; the prismatic column has norm 1, angular 0:
    # K' = 0.1 e1 e1^T + 2 [0.5, 1][0.5, 1]^T + beta_max I; no rotational floor through a prismatic joint.
    K = np.array([[0.1 + 2 * 0.25, 2 * 0.5], [2 * 0.5, 2.0]]) + BETA_MAX * np.eye(2)
    assert result.lambda_max_bound == pytest.approx(np.linalg.eigvalsh(K)[-1], rel=1e-8)
    assert result.links_lambda_min_bound == 0.0 and result.lambda_min_bound == BETA
    # At the outer limit q2 = 0.5, M = diag(0.6, 2): lambda_max(M) = 2 is below the bound.
    assert np.all(np.diff(np.array([q for q, _ in mass_matrices(plant, 5, 0)])[:, 1]) != 0)
    unbounded = condition_number_bound(
        parse(revolute_prismatic_urdf('<limit effort="1" velocity="1"/>')), BETA, BETA_MAX, num_samples=5
    )
    assert unbounded.bound == np.inf and unbounded.lambda_max_bound == np.inf
    assert np.isfinite(unbounded.sampled_max)


def test_planar3_lambda_max_bound_is_attained_stretched_and_its_floor_is_the_hand_one():
    plant = arms.make_control_plant("planar3")
    result = condition_number_bound(plant, BETA, BETA_MAX, num_samples=100)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.zeros(3))  # stretched: every CoM on one line, all axes parallel
    stretched = np.linalg.eigvalsh(plant.CalcMassMatrix(context))[-1]
    assert result.lambda_max_bound == pytest.approx(stretched + BETA_MAX, rel=1e-8)
    # Rotational floor by hand: segment j turns at s_j = v_1 + ... + v_j, c = lambda_min(I_j) = 1.5, 1, 0.5,
    # so mu = lambda_min(sum_j c_j e_j e_j^T), e_1 = (1,0,0), e_2 = (1,1,0), e_3 = (1,1,1).
    by_hand = np.array([[3.0, 1.5, 0.5], [1.5, 1.5, 0.5], [0.5, 0.5, 0.5]])
    assert result.links_lambda_min_bound == pytest.approx(np.linalg.eigvalsh(by_hand)[0], rel=1e-8)
    assert result.links_lambda_min_bound <= min(np.linalg.eigvalsh(M)[0] for _, M in mass_matrices(plant, 200, 3))
    assert result.bound < 50  # the floor makes planar3's bound ~40 (it would be ~790 with beta alone)


def test_sampled_max_is_reproducible_and_the_greedy_corner_search_is_a_lower_bound(monkeypatch):
    plant = arms.make_control_plant(ROOT_ARM3)
    exact = condition_number_bound(plant, BETA, BETA_MAX, num_samples=60, seed=4)
    assert condition_number_bound(plant, BETA, BETA_MAX, num_samples=60, seed=4) == exact
    assert condition_number_bound(plant, BETA, BETA_MAX, num_samples=60, seed=5).sampled_max != exact.sampled_max
    monkeypatch.setattr(monitors, "MAX_ENUMERATED_CORNERS_DIMENSION", 2)
    greedy = condition_number_bound(plant, BETA, BETA_MAX, num_samples=60, seed=4)
    assert greedy.corners == "greedy" and greedy.bound == exact.bound
    assert greedy.sampled_max <= exact.sampled_max * (1 + 1e-12)
    check_sampled_max_is_attained(plant, greedy)


def test_bad_inputs_name_the_parameter():
    plant = arms.make_control_plant("planar3")
    cases = [
        (dict(beta=0.0), ValueError, "beta: "),
        (dict(beta=-1.0), ValueError, "beta: "),
        (dict(beta=float("nan")), ValueError, "beta: "),
        (dict(beta="0.1"), TypeError, "beta: "),
        (dict(beta=True), TypeError, "beta: "),
        (dict(beta_max=0.01), ValueError, "beta_max: must be >= beta"),
        (dict(beta_max=float("inf")), ValueError, "beta_max: "),
        (dict(beta_max=None), TypeError, "beta_max: "),
        (dict(num_samples=0), ValueError, "num_samples: "),
        (dict(num_samples=2.5), TypeError, "num_samples: "),
        (dict(num_samples=True), TypeError, "num_samples: "),
        (dict(seed=-1), ValueError, "seed: "),
    ]
    for change, error, message in cases:
        arguments = dict(beta=BETA, beta_max=BETA_MAX, num_samples=2) | change
        with pytest.raises(error, match="^" + message):
            condition_number_bound(plant, **arguments)
    unfinalized = MultibodyPlant(0.0)
    with pytest.raises(ValueError, match="^plant: .*finalized"):
        condition_number_bound(unfinalized, BETA, BETA_MAX)
    with pytest.raises(TypeError, match="^plant: "):
        condition_number_bound("lbr4p", BETA, BETA_MAX)
    planar_joint = parse(
        f"""<robot name="p"><link name="world"/><link name="slab">{isotropic(1.0, 0.1)}</link>
        <joint name="slide_and_turn" type="planar"><parent link="world"/><child link="slab"/></joint></robot>"""
    )
    with pytest.raises(ValueError, match="^plant: joint 'slide_and_turn' is of type 'planar'"):
        condition_number_bound(planar_joint, BETA, BETA_MAX)


def test_monitor_reports_the_bound_as_a_constant_output_only_when_asked():
    plant = arms.make_control_plant("lbr4p")
    result = condition_number_bound(plant, BETA, BETA_MAX, num_samples=50)
    existing = ["singular_values", "condition_number", "estimated_condition_number", "estimated_min_eigenvalue"]
    plain = InertiaConditioningMonitor(plant)
    assert [plain.get_output_port(i).get_name() for i in range(plain.num_output_ports())] == existing
    assert not plain.HasOutputPort("estimated_condition_number_bound") and plain.condition_bound is None
    assert not InertiaConditioningMonitor(plant, with_estimate=False).HasOutputPort("estimated_condition_number_bound")

    for given in (result, result.bound, 123.0):
        monitor = InertiaConditioningMonitor(plant, condition_bound=given)
        names = [monitor.get_output_port(i).get_name() for i in range(monitor.num_output_ports())]
        assert names == [*existing, "estimated_condition_number_bound"]
        port = monitor.GetOutputPort("estimated_condition_number_bound")
        assert port.size() == 1
        context = monitor.CreateDefaultContext()  # no input fixed: the constant depends on none
        expected = given.bound if isinstance(given, ConditionBound) else given
        assert port.Eval(context)[0] == expected and monitor.condition_bound == expected
        for i in range(monitor.num_input_ports()):
            assert not monitor.HasDirectFeedthrough(i, port.get_index())

    # Along states and estimates in the box, the measured condition number stays below the bound port.
    monitor = InertiaConditioningMonitor(plant, condition_bound=result)
    context = monitor.CreateDefaultContext()
    rng = np.random.default_rng(8)
    for q, _ in mass_matrices(plant, 10, 9):
        monitor.GetInputPort("estimated_state").FixValue(context, np.concatenate([q, rng.normal(size=7)]))
        monitor.GetInputPort("actuator_inertia_estimate").FixValue(context, rng.choice([BETA, BETA_MAX], 7))
        measured = monitor.GetOutputPort("estimated_condition_number").Eval(context)[0]
        assert 1.0 < measured <= monitor.GetOutputPort("estimated_condition_number_bound").Eval(context)[0]


def test_monitor_rejects_a_bad_condition_bound():
    plant = arms.make_control_plant("planar3")
    with pytest.raises(ValueError, match="^condition_bound: needs with_estimate=True"):
        InertiaConditioningMonitor(plant, with_estimate=False, condition_bound=10.0)
    for value, error in (
        (0.5, ValueError),
        (float("inf"), ValueError),
        (float("nan"), ValueError),
        ("10", TypeError),
        (True, TypeError),
    ):
        with pytest.raises(error, match="^condition_bound: "):
            InertiaConditioningMonitor(plant, condition_bound=value)


def test_the_joint_space_loop_logs_the_bound_beside_the_measured_condition_number():
    from acpp_drake.controllers import AdaptiveActuatorInertiaController
    from acpp_drake.diagrams import build_joint_space_loop, simulate

    plant = arms.make_control_plant("lbr4p")
    bound = monitors.condition_number_bound(plant, 0.015, 5.0, num_samples=50)
    controller = AdaptiveActuatorInertiaController(
        arms.make_control_plant("lbr4p"),
        kp=9,
        kv=6,
        alpha=1.5,
        adaptation_gain=0.15,
        initial_estimate=[0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02],
        period=0.025,
        projection="box",
        beta=0.015,
        beta_max=5.0,
    )
    q_d = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])
    logs = simulate(
        build_joint_space_loop(controller, q_d, condition_bound=bound),
        np.array([0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0]),
        3.0,
    )
    np.testing.assert_array_equal(logs["estimated_condition_number_bound"], bound.bound)
    assert np.all(logs["estimated_condition_number"] <= bound.bound) and logs["estimate"].min() >= 0.015


def test_estimated_min_eigenvalues_from_the_logs_equal_the_monitor_bit_for_bit_and_the_eigenvalues_of_the_matrix():
    from acpp_drake.controllers import AdaptiveActuatorInertiaController
    from acpp_drake.diagrams import build_joint_space_loop, simulate

    controller = AdaptiveActuatorInertiaController(
        arms.make_control_plant("lbr4p"),
        kp=9,
        kv=6,
        alpha=1.5,
        adaptation_gain=0.15,
        initial_estimate=[0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02],
        period=0.01,
        projection="none",
    )
    q_d = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])
    logs = simulate(build_joint_space_loop(controller, q_d), np.array([0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0]), 1.0)
    plant = arms.make_control_plant("lbr4p")
    minimum = monitors.estimated_min_eigenvalues(plant, logs["q"], logs["estimate"])
    np.testing.assert_array_equal(minimum, logs["estimated_min_eigenvalue"])
    context = plant.CreateDefaultContext()
    for k in (0, 37, len(minimum) - 1):  # the definition, one sample at a time: lambda_min(M(q_k) + diag(a_k))
        plant.SetPositions(context, logs["q"][k])
        eigenvalues = np.linalg.eigvals(plant.CalcMassMatrix(context) + np.diag(logs["estimate"][k])).real
        assert minimum[k] == pytest.approx(eigenvalues.min(), rel=1e-12)
    with pytest.raises(ValueError, match="^estimate: "):
        monitors.estimated_min_eigenvalues(plant, logs["q"], logs["estimate"][:-1])
    with pytest.raises(ValueError, match="^q: "):
        monitors.estimated_min_eigenvalues(plant, logs["q"][:, :6], logs["estimate"])


def test_monitor_outputs_equal_numpy_on_drakes_mass_matrix_and_follow_each_input():
    plant = arms.make_control_plant("lbr4p")
    monitor = InertiaConditioningMonitor(plant)
    context = monitor.CreateDefaultContext()
    rng = np.random.default_rng(3)
    reference = plant.CreateDefaultContext()

    def expect(x, a):
        plant.SetPositionsAndVelocities(reference, x)
        M = plant.CalcMassMatrix(reference)
        outputs = {
            name: monitor.GetOutputPort(name).Eval(context)
            for name in (
                "singular_values",
                "condition_number",
                "estimated_condition_number",
                "estimated_min_eigenvalue",
            )
        }
        np.testing.assert_array_equal(outputs["singular_values"], np.linalg.svd(M, compute_uv=False))
        assert outputs["condition_number"][0] == np.linalg.cond(M)
        assert outputs["estimated_condition_number"][0] == np.linalg.cond(M + np.diag(a))
        assert outputs["estimated_min_eigenvalue"][0] == np.linalg.eigvalsh(M + np.diag(a))[0]

    for _ in range(3):  # both inputs, the estimate alone, the state alone: every output follows each input
        x, a = rng.uniform(-1, 1, 14), rng.uniform(-0.5, 0.5, 7)
        monitor.GetInputPort("estimated_state").FixValue(context, x)
        monitor.GetInputPort("actuator_inertia_estimate").FixValue(context, a)
        expect(x, a)
        a = rng.uniform(0.0, 0.5, 7)
        monitor.GetInputPort("actuator_inertia_estimate").FixValue(context, a)
        expect(x, a)
        x = rng.uniform(-1, 1, 14)
        monitor.GetInputPort("estimated_state").FixValue(context, x)
        expect(x, a)
    M = plant.CalcMassMatrix(reference)
    indefinite = np.full(7, -np.linalg.eigvalsh(M)[3])  # M + diag(a) indefinite: cond is still sigma_max / sigma_min
    monitor.GetInputPort("actuator_inertia_estimate").FixValue(context, indefinite)
    expect(x, indefinite)
    assert monitor.GetOutputPort("estimated_min_eigenvalue").Eval(context)[0] < 0


@pytest.mark.parametrize(
    "matrix",
    [
        np.diag([3.0, 2.0, 0.0]),
        np.zeros((3, 3)),
        np.ones((3, 3)),
        np.array([[1e-310]]),
        np.diag([1.0, np.inf, 2.0]),
        np.diag([5.0, 1.0, 1e-300]),
    ],
    ids=["singular", "zero", "rank_one", "denormal_1x1", "infinite", "tiny"],
)
def test_condition_from_singular_values_equals_numpys_cond(matrix):
    with np.errstate(all="ignore"):
        expected = np.linalg.cond(matrix)
        got = monitors._condition(np.linalg.svd(matrix, compute_uv=False), matrix)
    assert got == expected or (np.isnan(got) and np.isnan(expected))
