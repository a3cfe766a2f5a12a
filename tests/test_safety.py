"""The hardware path under faults: the controller's status and command checks (acpp_drake.hardware.safety) and the
station's lossy link (acpp_drake.hardware.lossy_link), on in-memory LCM only (memq://).

Each check is against independent numbers: messages built with lcm-gen's own type, the limits read from the
URDF's XML, the gravity torque of a separate plant, the bytes of Drake's own IiwaStatusSender."""

import json
import logging
import math
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from drake import lcmt_iiwa_command, lcmt_iiwa_status
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from published import assert_matches
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from acpp_drake import arms, hardware
from acpp_drake.controllers import PDController
from acpp_drake.controllers.compiled import compile_controller
from acpp_drake.hardware.command_guard import CommandGuard
from acpp_drake.hardware.lossy_link import CORRUPTIONS, LinkFaults
from acpp_drake.hardware.safety import FIELDS, StatusChecks, StatusGuard

ROOT = Path(__file__).resolve().parents[1]
N = 7
T = hardware.STATUS_PERIOD
Q0 = np.array([0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0])
QD = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])


def urdf_limits():
    """``(lower, upper, velocity, effort)`` of the LBR4+'s joints, read from the URDF's XML."""
    root = ET.parse(arms.model_file("lbr4p")).getroot()
    limits = [joint.find("limit") for joint in root.iter("joint") if joint.get("type") == "revolute"]
    return tuple(
        np.array([float(limit.get(key)) for limit in limits]) for key in ("lower", "upper", "velocity", "effort")
    )


LOWER, UPPER, VELOCITY, EFFORT = urdf_limits()


V0 = np.zeros(N)


def message(q=Q0, v=V0, utime=5000, **fields) -> bytes:
    """An ``lcmt_iiwa_status`` built with lcm-gen's type: every field zero but those given."""
    status = lcmt_iiwa_status()
    status.utime, status.num_joints = utime, len(q)
    for name in FIELDS:
        setattr(status, name, [0.0] * len(q))
    status.joint_position_measured, status.joint_velocity_estimated = list(q), list(v)
    for name, values in fields.items():
        setattr(status, name, list(values))
    return status.encode()


@pytest.fixture(scope="module")
def guard():
    return StatusGuard(
        arms.make_control_plant("lbr4p"), T, StatusChecks(position_margin=0.05, velocity_margin=0.1, max_stamp_step=1.0)
    )


def outputs(guard, context):
    return (
        guard.GetOutputPort("measured_state").Eval(context),
        guard.GetOutputPort("fault").Eval(context)[0],
        guard.GetOutputPort("state_selector").Eval(context),
        guard.GetOutputPort("status_time").Eval(context)[0],
    )


def step(guard, context, data):
    """Fixes ``data`` on the guard's input and applies one periodic update; returns the outputs before it."""
    guard.GetInputPort("status").FixValue(context, data)
    before = outputs(guard, context)
    context.SetDiscreteState(guard.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).value())
    return before


def test_a_good_status_reaches_the_law_as_it_is(guard):
    context = guard.CreateDefaultContext()
    q, v = Q0 + 0.01, np.linspace(-1, 1, N)
    measured, fault, selector, stamp = step(guard, context, message(q, v, utime=123_000))
    np.testing.assert_array_equal(measured, np.concatenate([q, v]))
    assert fault == 0.0 and selector == StatusGuard.MEASURED and stamp == 0.123
    assert guard.fault(context) is None
    # the same stamp again is no new status; the law keeps the last one
    measured, fault, _, stamp = step(guard, context, message(q + 1.0, v, utime=123_000))
    np.testing.assert_array_equal(measured, np.concatenate([q, v]))
    assert fault == 0.0 and stamp == 0.123


def bad_statuses():
    """``(label, bytes, kind, field, joint)``: one status per check, each just past its bound (the bounds from the XML)."""
    q_high, v_fast = Q0.copy(), np.zeros(N)
    q_high[3] = UPPER[3] + 0.05 + 1e-9
    v_fast[5] = -VELOCITY[5] * 1.1 * (1 + 1e-9)
    yield "garbage", b"\x00" * 40, "malformed", None, None
    yield "truncated", message()[:-3], "malformed", None, None
    yield "six joints", message(Q0[:6], np.zeros(6)), "joint_count", None, None
    for name in FIELDS:
        values = np.zeros(N) if name not in ("joint_position_measured",) else Q0.copy()
        values[2] = np.nan if "torque" in name else np.inf
        yield f"non-finite {name}", message(**{name: values}), "non_finite", name, 3
    yield "position past the margin", message(q_high), "position_limit", "joint_position_measured", 4
    yield "speed past the margin", message(Q0, v_fast), "velocity_limit", "joint_velocity_estimated", 6


@pytest.mark.parametrize(
    "label, data, kind, field, joint", list(bad_statuses()), ids=[case[0] for case in bad_statuses()]
)
def test_every_check_latches_its_fault_and_parks_the_law(guard, label, data, kind, field, joint, caplog):
    context = guard.CreateDefaultContext()
    good = np.concatenate([Q0, np.zeros(N)])
    step(guard, context, message(Q0, np.zeros(N), utime=0))
    context.SetTime(0.005)
    with caplog.at_level(logging.WARNING, logger="acpp_drake.hardware.safety"):
        measured, fault, selector, _ = step(guard, context, data)
    np.testing.assert_array_equal(measured, good)  # the faulty values never leave the guard
    assert fault == 1.0 and selector == StatusGuard.PARKED
    latched = guard.fault(context)
    assert (latched.kind, latched.field, latched.joint, latched.time) == (kind, field, joint, 0.005)
    assert f"status fault on IIWA_STATUS: {kind}" in caplog.text
    # a good status after the latch is reported, but the fault stays and the law stays parked
    measured, fault, selector, _ = step(guard, context, message(Q0 + 0.01, np.zeros(N), utime=10_000))
    np.testing.assert_array_equal(measured, np.concatenate([Q0 + 0.01, np.zeros(N)]))
    assert fault == 1.0 and selector == StatusGuard.PARKED and guard.fault(context).kind == kind


def test_statuses_inside_the_margins_pass(guard):
    context = guard.CreateDefaultContext()
    q, v = Q0.copy(), np.zeros(N)
    q[3], v[5] = UPPER[3] + 0.05 - 1e-9, VELOCITY[5] * 1.1 * (1 - 1e-9)
    _, fault, selector, _ = step(guard, context, message(q, v))
    assert fault == 0.0 and selector == StatusGuard.MEASURED


@pytest.mark.parametrize(
    "step_us, kind", [(-1, "stamp_backwards"), (1_000_001, "stamp_jump"), (1_000_000, None), (0, None)]
)
def test_stamps_may_repeat_and_advance_but_not_go_back_or_jump(guard, step_us, kind):
    context = guard.CreateDefaultContext()
    step(guard, context, message(utime=2_000_000))
    _, fault, _, _ = step(guard, context, message(Q0 + 0.01, utime=2_000_000 + step_us))
    assert fault == (0.0 if kind is None else 1.0)
    assert (guard.fault(context) and guard.fault(context).kind) == kind
    if kind is not None:
        assert guard.fault(context).value == pytest.approx(step_us * 1e-6) and guard.fault(
            context
        ).stamp == pytest.approx(2.0 + step_us * 1e-6)


def gravity(q):
    plant = arms.make_control_plant("lbr4p")
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return -plant.CalcGravityGeneralizedForces(context)


def test_the_command_is_the_clipped_torque_minus_gravity_and_a_rate_limit_keeps_it_within_the_limits():
    rng = np.random.default_rng(3)
    rate = np.full(N, 400.0)
    limited = CommandGuard(EFFORT, T, tuple(rate))
    context = limited.CreateDefaultContext()
    previous, counted = np.zeros(N), 0
    for _k in range(200):
        torque, g = rng.normal(0, 120, N), gravity(rng.uniform(LOWER, UPPER))
        limited.GetInputPort("torque").FixValue(context, torque)
        limited.GetInputPort("gravity").FixValue(context, g)
        limited.GetInputPort("status_fault").FixValue(context, [0.0])
        wanted = np.minimum(np.maximum(torque, -EFFORT), EFFORT) - g
        expected = np.clip(previous + np.clip(wanted - previous, -rate * T, rate * T), -EFFORT - g, EFFORT - g)
        command = limited.GetOutputPort("command").Eval(context)
        np.testing.assert_allclose(command, expected, rtol=0, atol=1e-12)
        assert np.all(np.abs(command + g) <= EFFORT + 1e-12) and np.all(np.abs(command - previous) <= rate * T + 1e-12)
        counted += not np.array_equal(command, wanted)
        context.SetDiscreteState(limited.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).value())
        previous = command
    assert limited.rate_limited_samples(context) == counted > 100
    free = CommandGuard(EFFORT, T)
    context = free.CreateDefaultContext()
    torque, g = rng.normal(0, 300, N), gravity(Q0)
    free.GetInputPort("torque").FixValue(context, torque)
    free.GetInputPort("gravity").FixValue(context, g)
    free.GetInputPort("status_fault").FixValue(context, [0.0])
    np.testing.assert_array_equal(free.GetOutputPort("command").Eval(context), np.clip(torque, -EFFORT, EFFORT) - g)
    free.GetInputPort("status_fault").FixValue(context, [1.0])
    assert not free.GetOutputPort("command").Eval(context).any() and free.GetOutputPort("fault").Eval(context)[0] == 1.0


def test_on_a_fault_the_guard_commands_a_damped_stop_then_holds_where_the_arm_stopped():
    """-D v (kept in [-e - g, e - g]) while any speed is above stop_speed, then -2 D (q - q_stop) - D v from the
    first update that sees every speed below it."""
    D = np.linspace(50.0, 10.0, N)
    guard = CommandGuard(EFFORT, T, stop_damping=D, stop_speed=0.01)
    context = guard.CreateDefaultContext()
    g = gravity(Q0)
    guard.GetInputPort("torque").FixValue(context, np.full(N, 5.0))
    guard.GetInputPort("gravity").FixValue(context, g)
    guard.GetInputPort("status_fault").FixValue(context, [1.0])
    v = np.linspace(-1.0, 1.0, N)
    v[0] = 10.0  # asks 500 N m of joint 1: clipped
    guard.GetInputPort("measured_state").FixValue(context, np.concatenate([Q0, v]))
    np.testing.assert_allclose(
        guard.GetOutputPort("command").Eval(context), np.clip(-D * v, -EFFORT - g, EFFORT - g), rtol=0, atol=1e-12
    )
    assert guard.GetOutputPort("command").Eval(context)[0] == -EFFORT[0] - g[0] and guard.stop_time(context) is None
    context.SetTime(0.5)
    slow = np.full(N, 0.005)
    guard.GetInputPort("measured_state").FixValue(context, np.concatenate([Q0 + 0.1, slow]))
    context.SetDiscreteState(guard.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).value())
    assert guard.stop_time(context) == 0.5  # stopped at Q0 + 0.1: held there
    q = Q0 + 0.1 + np.linspace(0.0, 0.01, N)
    guard.GetInputPort("measured_state").FixValue(context, np.concatenate([q, slow]))
    np.testing.assert_allclose(
        guard.GetOutputPort("command").Eval(context), -2 * D * (q - Q0 - 0.1) - D * slow, rtol=0, atol=1e-12
    )
    guard.GetInputPort("status_fault").FixValue(context, [0.0])
    assert guard.GetOutputPort("fault").Eval(context)[0] == 0.0  # no fault: the law's torque again
    np.testing.assert_allclose(guard.GetOutputPort("command").Eval(context), np.full(N, 5.0) - g, atol=1e-12)


def test_a_non_finite_torque_commands_zero_and_latches():
    guard = CommandGuard(EFFORT, T)
    context = guard.CreateDefaultContext()
    torque = np.ones(N)
    torque[4] = np.nan
    guard.GetInputPort("torque").FixValue(context, torque)
    guard.GetInputPort("gravity").FixValue(context, np.zeros(N))
    guard.GetInputPort("status_fault").FixValue(context, [0.0])
    assert not guard.GetOutputPort("command").Eval(context).any()
    context.SetDiscreteState(guard.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).value())
    guard.GetInputPort("torque").FixValue(context, np.ones(N))
    assert not guard.GetOutputPort("command").Eval(context).any()  # latched
    fault = guard.fault(context)
    assert (fault.kind, fault.joint, math.isnan(fault.value)) == ("non_finite_torque", 5, True)


def test_bad_options_name_the_parameter():
    with pytest.raises(ValueError, match="torque_rate_limit"):
        CommandGuard(EFFORT, T, -1.0)
    with pytest.raises(TypeError, match="torque_rate_limit"):
        CommandGuard(EFFORT, T, "fast")
    with pytest.raises(ValueError, match="position_margin"):
        StatusChecks(position_margin=-0.1)
    with pytest.raises(ValueError, match="max_stamp_step"):
        StatusChecks(max_stamp_step=0.0)
    with pytest.raises(TypeError, match="checks"):
        hardware.build_lcm_controller(
            PDController(arms.make_control_plant("lbr4p"), kp=1.0, kv=1.0, period=T),
            DrakeLcm("memq://"),
            QD,
            checks={"position_margin": 1},
        )
    for faults, name in (
        (LinkFaults(drop=1.5), "drop"),
        (LinkFaults(max_delay=-1), "max_delay"),
        (LinkFaults(corruption="bitrot"), "corruption"),
        (LinkFaults(corrupt_at=1.0), "corruption"),
        (LinkFaults(seed=-2), "seed"),
    ):
        with pytest.raises(ValueError, match=f"^{name}:"):
            faults.check()


def raw_statuses(link_faults, duration=1.0):
    """The raw status bytes a station publishes over ``duration`` s (controller-less, zero commands)."""
    bus = DrakeLcm("memq://")
    got = []
    bus.Subscribe(hardware.STATUS_CHANNEL, got.append)
    station = hardware.build_lcm_station("lbr4p", bus, link_faults=link_faults)
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    station.prepare(context, Q0 + 0.1, np.linspace(-0.2, 0.2, N))
    station.publish_status(context)
    simulator.AdvanceTo(duration)
    bus.HandleSubscriptions(0)
    return got, station


def stamps(statuses):
    return np.array([lcmt_iiwa_status.decode(data).utime for data in statuses])


def test_a_perfect_link_publishes_the_bytes_of_drakes_status_sender():
    drake, _ = raw_statuses(None)
    perfect, _ = raw_statuses(LinkFaults())
    assert len(drake) == len(perfect) == 1 + int((1.0 - hardware.PHASE) // T) and drake == perfect


def test_the_lossy_link_is_deterministic_per_seed_and_does_what_it_says():
    first, station = raw_statuses(LinkFaults(seed=4, drop=0.2, max_delay=3), 2.0)
    again, _ = raw_statuses(LinkFaults(seed=4, drop=0.2, max_delay=3), 2.0)
    other, _ = raw_statuses(LinkFaults(seed=5, drop=0.2, max_delay=3), 2.0)
    assert first == again and first != other
    periodic = int((2.0 - hardware.PHASE) // T)  # the statuses at j T + PHASE <= 2 s, j >= 1
    fates = station.link.fates
    assert fates["dropped"] + fates["kept"] == periodic and abs(fates["dropped"] - 0.2 * periodic) < 4 * np.sqrt(
        periodic * 0.16
    )
    sent = stamps(first)
    assert np.all(np.diff(sent) > 0) and fates["delayed"] > 0  # held back in order: never overtaken
    reordered, _ = raw_statuses(LinkFaults(seed=1, reorder=0.1), 1.0)
    assert np.any(np.diff(stamps(reordered)) < 0)
    silent, _ = raw_statuses(LinkFaults(outage_start=0.3, outage_duration=0.2), 1.0)
    sent = stamps(silent) * 1e-6
    assert not np.any((sent >= 0.3) & (sent < 0.5)) and np.count_nonzero(sent >= 0.5) > 90
    twice, _ = raw_statuses(LinkFaults(seed=2, duplicate=0.3), 1.0)
    assert len(twice) > len(raw_statuses(None)[0]) and len(set(twice)) == len(raw_statuses(None)[0])


class NaNLaw(LeafSystem):
    """A joint-space law whose torque turns NaN at ``t_nan``: a broken law."""

    def __init__(self, period, t_nan):
        super().__init__()
        self.period, self.t_nan = period, t_nan
        self.DeclareVectorInputPort("estimated_state", 2 * N)
        self.DeclareVectorInputPort("desired_state", 2 * N)
        state = self.DeclareDiscreteState(N)
        self.DeclareStateOutputPort("actuation", state)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def _update(self, context, discrete_state):
        discrete_state.set_value(np.full(N, np.nan) if context.get_time() >= self.t_nan - 1e-9 else np.ones(N))


def scripted(law, statuses, **options):
    """The controller alone on memq://, answered by ``statuses`` (one per period, the first at start);
    returns the decoded commands it published and the controller's faults."""
    bus = DrakeLcm("memq://")
    controller = hardware.build_lcm_controller(law, bus, QD, status_wait=1.0, **options)
    commands = []
    bus.Subscribe(hardware.COMMAND_CHANNEL, lambda data: commands.append(lcmt_iiwa_command.decode(data)))
    bus.Publish(hardware.STATUS_CHANNEL, statuses[0])
    simulator = Simulator(controller)
    simulator.Initialize()
    for k, data in enumerate(statuses[1:], start=1):
        simulator.AdvanceTo(k * law.period - hardware.PHASE / 2)
        bus.Publish(hardware.STATUS_CHANNEL, data)
    simulator.AdvanceTo(len(statuses) * law.period)
    bus.HandleSubscriptions(0)
    return commands, controller.faults(simulator.get_context())


def pd_law(period=T):
    return PDController(
        arms.make_control_plant("lbr4p"), kp=9.0, kv=6.0, period=period
    )  # the paper's gains: well inside the speed limits


@pytest.mark.parametrize("field", FIELDS)
def test_a_nan_in_any_field_of_a_status_never_reaches_the_command_channel(field):
    good = [message(Q0 + 0.02 * np.sin(k), np.full(N, 0.1), utime=5000 * k) for k in range(12)]
    bad = np.zeros(N) if field != "joint_position_measured" else Q0.copy()
    bad[6] = np.nan
    good[6] = message(Q0, np.zeros(N), utime=30_000, **{field: bad})
    commands, faults = scripted(pd_law(), good)
    torques = np.array([command.joint_torque for command in commands])
    assert np.all(np.isfinite(torques)) and len(commands) >= 12
    assert [(fault.kind, fault.field) for fault in faults] == [("non_finite", field)]
    # From the command after the bad status, the damped stop from the newest good status (v = 0.1 on every joint,
    # above the stop speed): -D v with D = e / v_max, the file's effort and velocity limits.
    stop = -arms.rated_effort_limits("lbr4p") / arms.make_control_plant("lbr4p").GetVelocityUpperLimits() * 0.1
    assert np.abs(torques[:6] - stop).max() > 1.0
    np.testing.assert_allclose(torques[6:], np.tile(stop, (len(torques) - 6, 1)), rtol=1e-12, atol=1e-12)


def test_a_law_whose_torque_turns_nan_is_stopped_before_the_bus():
    statuses = [message(Q0, np.zeros(N), utime=5000 * k) for k in range(12)]
    commands, faults = scripted(NaNLaw(T, 0.03), statuses)
    torques = np.array([command.joint_torque for command in commands])
    assert np.all(np.isfinite(torques))
    assert [fault.kind for fault in faults] == ["non_finite_torque"] and faults[0].time == pytest.approx(0.035)
    stamps_s = np.array([command.utime for command in commands]) * 1e-6
    assert np.any(torques[stamps_s < 0.03]) and not torques[stamps_s > 0.03].any()


def test_the_rate_limit_bounds_every_step_of_the_command_on_the_bus():
    statuses = [message(Q0, np.zeros(N), utime=5000 * k) for k in range(40)]
    commands, _ = scripted(pd_law(), statuses, torque_rate_limit=200.0)
    torques = np.array([command.joint_torque for command in commands])
    assert np.all(np.abs(np.diff(np.vstack([np.zeros(N), torques]), axis=0)) <= 200.0 * T + 1e-9)
    assert np.abs(torques).max() > 5.0  # it does reach the law's torque in a few periods


@pytest.mark.parametrize("kind", list(CORRUPTIONS))
def test_each_corruption_over_the_loop_latches_its_fault_within_one_status_period(kind):
    loop = hardware.build_lcm_loop(
        pd_law(), QD, station_options=dict(link_faults=LinkFaults(corruption=kind, corrupt_at=0.2))
    )
    run = hardware.simulate_lcm_loop(loop, Q0, 0.4)
    bad_status = 0.2 + hardware.PHASE
    assert [fault.kind for fault in run.faults] == [CORRUPTIONS[kind]]
    assert bad_status < run.faults[0].time <= bad_status + T
    published = loop.tap.messages[hardware.COMMAND_CHANNEL]
    assert all(np.all(np.isfinite(m.values)) for m in published) and not loop.tap.errors[hardware.COMMAND_CHANNEL]
    assert any(m.values.any() for m in published if m.utime < bad_status)
    # after it the damped stop: the speed decays at about H / D (0.08 s on joint 3, 3.2 kg m^2 against 45 N m s/rad)
    speed = np.abs(run.logs["v"][run.logs["t"] > 0.35]).max()
    assert speed < 0.2 * np.abs(run.logs["v"][np.argmin(np.abs(run.logs["t"] - 0.2))]).max()
    assert not run.watchdog["tripped"]


def test_a_200_ms_outage_trips_the_watchdog_within_its_timeout_and_two_periods():
    loop = hardware.build_lcm_loop(
        pd_law(), QD, station_options=dict(link_faults=LinkFaults(outage_start=0.2, outage_duration=0.2))
    )
    run = hardware.simulate_lcm_loop(loop, Q0, 0.5)
    assert run.watchdog["tripped"] and 0.2 + 0.05 < run.watchdog["trip_time"] <= 0.2 + 0.05 + 2 * T
    assert not run.faults  # statuses that stop are the watchdog's, not a check's


def gravity_bound():
    """An upper bound of every |g_i(q)| over all q: g0 times the links' mass times the distance bound from
    any joint to any link's centre of mass (the sum of the URDF's joint offsets and the largest com offset)."""
    root = ET.parse(arms.model_file("lbr4p")).getroot()
    offsets = sum(
        np.linalg.norm([float(x) for x in joint.find("origin").get("xyz").split()])
        for joint in root.iter("joint")
        if joint.find("origin") is not None
    )
    inertials = [link.find("inertial") for link in root.iter("link") if link.find("inertial") is not None]
    mass = sum(float(inertial.find("mass").get("value")) for inertial in inertials)
    com = max(np.linalg.norm([float(x) for x in inertial.find("origin").get("xyz").split()]) for inertial in inertials)
    return 9.81 * mass * (offsets + com)


FUZZ_MESSAGES = 20 * 1000
PER_EXAMPLE = 50
GARBLINGS = ("valid", "values", "joints", "stamp", "truncated", "flipped", "random")
SPECIALS = np.array([np.nan, np.inf, -np.inf, 1e308, -1e308, 5e-324, 0.0, -0.0])


def garbled(kind: str, seed: int, stamp: int) -> bytes:
    """A status as a real link can garble it (``kind``), its contents drawn from ``seed``: valid; random
    values (specials among them) in random fields; a random joint count; a stamp from anywhere in int64;
    truncated; bytes flipped; random bytes. Hypothesis draws the kind, the seed and the order of the stamps."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-2.0, 2.0, N)
    valid = message(q, rng.uniform(-1.0, 1.0, N), utime=stamp)
    if kind == "valid":
        return valid
    if kind == "values":
        fields = {}
        for name in rng.choice(FIELDS, size=rng.integers(1, len(FIELDS) + 1), replace=False):
            values = rng.normal(0.0, 10.0 ** rng.integers(0, 300), N)
            picks = rng.random(N) < 0.3
            values[picks] = rng.choice(SPECIALS, size=picks.sum())
            fields[str(name)] = values
        return message(q, np.zeros(N), utime=stamp, **fields)
    if kind == "joints":
        count = int(rng.integers(0, 13))
        return message(rng.uniform(-2, 2, count), np.zeros(count), utime=stamp)
    if kind == "stamp":
        return message(q, np.zeros(N), utime=int(rng.integers(-(2**63), 2**63 - 1)))
    if kind == "truncated":
        return valid[: int(rng.integers(0, len(valid)))]
    if kind == "flipped":
        data = bytearray(valid)
        for index in rng.integers(0, len(data), size=rng.integers(1, 9)):
            data[index] ^= int(rng.integers(1, 256))
        return bytes(data)
    return rng.bytes(int(rng.integers(0, 600)))


def test_fuzz_tens_of_thousands_of_malformed_statuses_never_make_a_bad_command():
    """Hypothesis feeds the controller (the paper's PD law, compiled, behind every check) sequences of
    statuses in random orders; each sequence starts from a fresh Simulator. No exception escapes it, every
    command on the bus is finite, has one torque per joint and asks for at most the effort limits plus the
    largest gravity torque, and the controller's logged command + sampled gravity is within the effort
    limits exactly."""
    bus = DrakeLcm("memq://")
    builder = DiagramBuilder()
    controller = builder.AddSystem(
        hardware.build_lcm_controller(compile_controller(pd_law()), bus, QD, status_wait=1.0)
    )
    loggers = {
        name: LogVectorOutput(controller.GetOutputPort(name), builder, T) for name in ("command", "sampled_gravity")
    }
    diagram = builder.Build()
    commands = []
    bus.Subscribe(hardware.COMMAND_CHANNEL, commands.append)
    bound = EFFORT + gravity_bound()
    fed = []

    @settings(
        max_examples=FUZZ_MESSAGES // PER_EXAMPLE,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
    @given(
        st.permutations(range(PER_EXAMPLE)),
        st.lists(
            st.tuples(st.sampled_from(GARBLINGS), st.integers(0, 2**32 - 1)), min_size=PER_EXAMPLE, max_size=PER_EXAMPLE
        ),
    )
    def feed(order, draws):
        bus.Publish(hardware.STATUS_CHANNEL, message(Q0, np.zeros(N), utime=0))
        simulator = Simulator(diagram)
        simulator.Initialize()
        for k, (position, (kind, seed)) in enumerate(zip(order, draws), start=1):
            bus.Publish(hardware.STATUS_CHANNEL, garbled(kind, seed, 5000 * (position + 1)))
            simulator.AdvanceTo(k * T)
        context = simulator.get_context()
        asked = sum(loggers[name].FindLog(context).data() for name in loggers)
        assert np.all(np.abs(asked) <= EFFORT[:, None] * (1 + 1e-12))
        fed.extend(draws)

    feed()
    bus.HandleSubscriptions(0)
    assert len(fed) >= FUZZ_MESSAGES and {kind for kind, _ in fed} == set(GARBLINGS)
    for data in commands:
        command = lcmt_iiwa_command.decode(data)
        torque = np.array(command.joint_torque)
        assert command.num_torques == N and np.all(np.isfinite(torque)) and np.all(np.abs(torque) <= bound)
    assert len(commands) >= FUZZ_MESSAGES


@pytest.mark.slow
def test_the_fault_study_in_smoke_mode(tmp_path):
    result = subprocess.run(
        [
            sys.executable,
            str(ROOT / "experiments" / "lcm_faults.py"),
            "--smoke",
            "--meshcat",
            "--out",
            str(tmp_path / "out"),
        ],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert result.returncode == 0, result.stderr
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    assert_matches("lcm_faults", results)  # the smoke form of docs/lcm_faults (tests/published.py)
    assert set(results["faults"]) == set(CORRUPTIONS)
    assert all(
        fault["fault_kind"] == fault["expected_kind"] and fault["within_one_status_period"]
        for fault in results["faults"].values()
    )
    assert (
        results["non_finite_commands"] == 0
        and results["commands_over_limits"] == 0
        and results["outage"]["within_bound"]
    )
    for key in ("drop_rates", "settling_time_1e-3", "faults", "watchdog_trips"):
        assert key in results
    for name in (
        "REPORT.md",
        "fig1_settling.png",
        "fig2_latch.png",
        "config.yaml",
        "logs/fault_free.npz",
        "logs/outage.npz",
    ):
        assert (tmp_path / "out" / name).stat().st_size > 0
    assert (tmp_path / "out" / "replay_corrupt_while_moving.html").stat().st_size > 100_000


def test_the_controller_program_exits_non_zero_naming_the_fault(tmp_path, monkeypatch, capsys):
    monkeypatch.syspath_prepend(str(ROOT / "experiments"))
    import lcm_controller

    bus = DrakeLcm("memq://")
    monkeypatch.setattr(lcm_controller, "make_lcm", lambda url: bus)
    answered = []

    def driver(data):
        answered.append(data)
        q = Q0.copy()
        if len(answered) == 10:
            q[1] = np.nan
        bus.Publish(hardware.STATUS_CHANNEL, message(q, np.zeros(N), utime=5000 * len(answered)))

    bus.Subscribe(hardware.COMMAND_CHANNEL, driver)
    bus.Subscribe(
        hardware.STATUS_CHANNEL, lambda data: None
    )  # memq keeps a message only for a channel somebody listens to
    bus.Publish(hardware.STATUS_CHANNEL, message(Q0, np.zeros(N), utime=0))
    config = tmp_path / "config.yaml"
    config.write_text("smoke_duration: 0.2\nstatus_wait: 1.0\n")
    with pytest.raises(SystemExit) as exit_code:
        lcm_controller.main(
            ["--smoke", "--config", str(config), "--lcm-url", "memq://", "--out", str(tmp_path / "out")]
        )
    assert exit_code.value.code == 1
    assert "run failed: FAULT latched, zero torque since: non_finite at t = 0.05" in capsys.readouterr().err
    (fault,) = json.loads((tmp_path / "out" / "results.json").read_text())["faults"]
    assert (fault["kind"], fault["field"], fault["joint"], fault["value"]) == (
        "non_finite",
        "joint_position_measured",
        2,
        "nan",
    )


def test_a_config_gives_the_station_a_lossy_link_and_names_a_bad_key(tmp_path):
    from acpp_drake.config import load_config
    from acpp_drake.hardware.config import LcmLoopConfig

    good = tmp_path / "good.yaml"
    good.write_text("link_faults:\n  seed: 3\n  drop: 0.1\n  corruption: garbage\n  corrupt_at: 1.0\n")
    config = load_config(LcmLoopConfig, good)
    assert config.link_faults == LinkFaults(seed=3, drop=0.1, corruption="garbage", corrupt_at=1.0)
    bad = tmp_path / "bad.yaml"
    bad.write_text("link_faults:\n  drops: 0.1\n")
    with pytest.raises(ValueError, match=r"config key 'link_faults': unknown key\(s\) \['drops'\]"):
        load_config(LcmLoopConfig, bad)
    bad.write_text("link_faults:\n  drop: lots\n")
    with pytest.raises(TypeError, match="config key 'link_faults.drop': expected a number"):
        load_config(LcmLoopConfig, bad)


@pytest.mark.slow
def test_the_station_program_takes_a_lossy_link_from_its_config_and_writes_it_back(tmp_path):
    from acpp_drake.config import load_config
    from acpp_drake.hardware.config import LcmLoopConfig

    config = tmp_path / "lossy.yaml"
    config.write_text("smoke_duration: 0.3\nstation_lead: 0.0\nlink_faults:\n  seed: 2\n  drop: 0.3\n")
    result = subprocess.run(
        [
            sys.executable,
            str(ROOT / "experiments" / "lcm_station.py"),
            "--smoke",
            "--config",
            str(config),
            "--lcm-url",
            "memq://",
            "--out",
            str(tmp_path / "out"),
        ],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert result.returncode == 0, result.stderr
    link = json.loads((tmp_path / "out" / "results.json").read_text())["link_faults"]
    periodic = int((0.3 - hardware.PHASE) // T)
    assert (
        link["kept"] + link["dropped"] == periodic and link["statuses_sent"] == 1 + link["kept"] and link["dropped"] > 0
    )
    assert load_config(LcmLoopConfig, tmp_path / "out" / "config.yaml").link_faults == LinkFaults(seed=2, drop=0.3)
