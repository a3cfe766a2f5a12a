"""The hardware path over Drake's iiwa LCM interface (acpp_drake.hardware), on in-memory LCM only (memq://): no
test sends network traffic.

Each check is against independent numbers: the gravity torque of a separate plant, the law evaluated on its
own, the messages decoded from the bus, the direct diagram with the same one-sample delay."""

import gc
import json
import logging
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from drake import lcmt_iiwa_command
from published import FOLDERS, assert_matches
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from acpp_drake import arms, hardware
from acpp_drake.analysis.metrics import joint_space_summary
from acpp_drake.arms.effects import MeasuredState, PlantEffects
from acpp_drake.controllers import PDController
from acpp_drake.controllers.compiled import compile_controller
from acpp_drake.studies.specs import JointSpaceRun

ROOT = Path(__file__).resolve().parents[1]
Q0 = np.array([0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0])
QD = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])
T = hardware.STATUS_PERIOD  # the law at the driver's period, as in the ACPP experiment over LCM


def acpp_spec(duration=20.0, period=T, effects=None) -> JointSpaceRun:
    return JointSpaceRun(
        name="acpp",
        controller="acpp",
        q0=tuple(Q0),
        q_d=tuple(QD),
        duration=duration,
        period=period,
        kp=9.0,
        kv=6.0,
        alpha=1.5,
        adaptation_gain=0.15,
        beta=0.015,
        initial_estimate=(0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02),
        actuator_set="ott2008",
        effects=effects,
    )


def gravity(q) -> np.ndarray:
    """``g(q)`` of M qddot + C qdot + g = tau, from a plant of the file's links (Drake returns -g)."""
    plant = arms.make_control_plant("lbr4p")
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return -plant.CalcGravityGeneralizedForces(context)


@pytest.fixture(scope="module")
def acpp_over_lcm():
    """The ACPP set-point task over LCM, 20 s at 5 ms, and the direct diagram without and with a one-sample delay."""
    loop = hardware.build_lcm_loop(acpp_spec().make_controller(), QD)
    run = hardware.simulate_lcm_loop(loop, Q0, 20.0)
    return loop, run, acpp_spec().execute(), acpp_spec(effects=PlantEffects(delay=True)).execute()


def test_the_lcm_loop_settles_like_the_direct_loop_with_the_same_delay(acpp_over_lcm):
    _, run, direct, delayed = acpp_over_lcm
    lcm_summary, direct_summary, delayed_summary = (
        joint_space_summary(logs, QD) for logs in (run.logs, direct, delayed)
    )
    assert lcm_summary["final_error_norm"] < 1e-6
    # Over LCM a torque is computed from the status of the previous sample: the direct diagram with a one-sample
    # delay is the same loop, but for the gravity term, which the driver evaluates at the current q.
    assert abs(lcm_summary["settling_time_1e-3"] - delayed_summary["settling_time_1e-3"]) <= hardware.STATUS_PERIOD
    assert abs(lcm_summary["settling_time_1e-6"] - delayed_summary["settling_time_1e-6"]) <= hardware.STATUS_PERIOD
    # Against the ideal direct diagram (no latency at all) the delay costs a few status periods, not more.
    assert abs(lcm_summary["settling_time_1e-3"] - direct_summary["settling_time_1e-3"]) <= 6 * hardware.STATUS_PERIOD
    assert np.abs(run.logs["q"] - delayed["q"]).max() < 0.02


def test_every_message_decodes_and_is_received(acpp_over_lcm):
    loop, run, _, _ = acpp_over_lcm
    statuses = 1 + int(
        (20.0 - hardware.PHASE) // hardware.STATUS_PERIOD
    )  # the initial one, then one every 5 ms + PHASE
    commands = int(round(20.0 / T))  # one per law sample, PHASE after it
    assert (
        run.messages_published
        == {hardware.STATUS_CHANNEL: statuses, hardware.COMMAND_CHANNEL: commands}
        == run.messages_received
    )
    assert run.decode_errors == {hardware.STATUS_CHANNEL: 0, hardware.COMMAND_CHANNEL: 0}
    assert run.watchdog == {"tripped": False, "trip_time": None, "last_status_seen_at": pytest.approx(20.0 - T)}
    stamps = np.array([m.utime for m in loop.tap.messages[hardware.STATUS_CHANNEL]])
    np.testing.assert_allclose(
        stamps, np.concatenate([[0.0], np.arange(1, statuses) * hardware.STATUS_PERIOD + hardware.PHASE]), atol=1e-6
    )
    np.testing.assert_allclose(
        [m.utime for m in loop.tap.messages[hardware.COMMAND_CHANNEL]],
        np.arange(commands) * T + hardware.PHASE,
        atol=1e-6,
    )


def test_which_status_a_torque_uses_and_what_the_arm_receives(acpp_over_lcm):
    """The documented semantics, sample by sample: u_k from the status of t_k-1 + PHASE (u_0, u_1 from that of
    t_0); the command u_k - g(q_s) on the bus from t_k + PHASE; the arm gets it plus g at its current q."""
    loop, run, _, _ = acpp_over_lcm
    logs = run.logs
    statuses = [m.values for m in loop.tap.messages[hardware.STATUS_CHANNEL]]
    commands = [m.values for m in loop.tap.messages[hardware.COMMAND_CHANNEL]]
    law = acpp_spec().make_controller()
    context = law.CreateDefaultContext()
    law.GetInputPort("desired_state").FixValue(context, np.concatenate([QD, np.zeros(7)]))
    law.GetInputPort("desired_acceleration").FixValue(context, np.zeros(7))
    for k in range(0, 40):
        used = statuses[max(k - 1, 0)]
        np.testing.assert_array_equal(logs["measured_state"][k], used)  # logged at t_k, before the update
        law.GetInputPort("estimated_state").FixValue(context, used)
        update = law.EvalUniquePeriodicDiscreteUpdate(context)
        np.testing.assert_allclose(logs["torque"][k + 1], update.get_vector(0).CopyToVector(), rtol=1e-12, atol=1e-12)
        context.SetDiscreteState(update)  # the estimate moves on as in the loop
        np.testing.assert_allclose(commands[k], logs["torque"][k + 1] - gravity(used[:7]), rtol=1e-12, atol=1e-10)
        np.testing.assert_array_equal(logs["command"][k + 1], commands[k])
        np.testing.assert_allclose(
            logs["applied_torque"][k + 1], commands[k] + gravity(logs["q"][k + 1]), rtol=1e-12, atol=1e-10
        )
    assert np.abs(logs["torque"]).max() < 40.0  # well inside the effort limits: nothing was clipped


def test_the_compiled_law_over_lcm_equals_the_python_law():
    python = hardware.simulate_lcm_loop(hardware.build_lcm_loop(acpp_spec().make_controller(), QD), Q0, 1.0)
    compiled = hardware.simulate_lcm_loop(
        hardware.build_lcm_loop(compile_controller(acpp_spec().make_controller()), QD), Q0, 1.0
    )
    np.testing.assert_allclose(compiled.logs["q"], python.logs["q"], rtol=0, atol=1e-10)
    np.testing.assert_allclose(compiled.logs["command"], python.logs["command"], rtol=0, atol=1e-8)
    assert compiled.messages_published == python.messages_published


def test_the_command_is_the_clipped_law_torque_minus_the_drivers_gravity():
    """One status by hand; the controller alone: the command on the bus is clip(u_0) - g(q) with the law's u_0."""
    bus = DrakeLcm("memq://")
    limits = np.full(7, 2.0)
    controller = hardware.build_lcm_controller(
        acpp_spec(period=0.01).make_controller(), bus, QD, effort_limits=tuple(limits), status_wait=1.0
    )
    tap = hardware.LcmTap(bus, 7)
    q, v = Q0 + 0.05, np.linspace(-0.2, 0.2, 7)
    bus.Publish(hardware.STATUS_CHANNEL, hardware.status_message(q, v, utime=123_000))
    simulator = Simulator(controller)
    simulator.Initialize()  # receives the status
    simulator.AdvanceTo(0.005)  # past the update at 0 and the command at PHASE
    context = simulator.get_context()
    law = acpp_spec(period=0.01).make_controller()
    law_context = law.CreateDefaultContext()
    law.GetInputPort("estimated_state").FixValue(law_context, np.concatenate([q, v]))
    law.GetInputPort("desired_state").FixValue(law_context, np.concatenate([QD, np.zeros(7)]))
    law.GetInputPort("desired_acceleration").FixValue(law_context, np.zeros(7))
    u0 = law.EvalUniquePeriodicDiscreteUpdate(law_context).get_vector(0).CopyToVector()
    assert np.abs(u0).max() > 2.0 and np.abs(u0).min() < 2.0  # some joints clipped, some not
    expected = np.clip(u0, -limits, limits) - gravity(q)
    (message,) = tap.messages[hardware.COMMAND_CHANNEL]
    np.testing.assert_allclose(message.values, expected, rtol=1e-12, atol=1e-12)
    assert message.utime == pytest.approx(hardware.PHASE, abs=1e-6)  # stamped with the controller's clock
    np.testing.assert_allclose(controller.GetOutputPort("command").Eval(context), expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(controller.GetOutputPort("estimated_state").Eval(context), np.concatenate([q, v]))
    assert controller.status_received() == 1 and controller.watchdog_report(context)["tripped"] is False


def test_a_stopped_station_trips_the_watchdog_and_the_command_goes_to_zero(caplog):
    """Station and controller as two simulators on one bus, advanced in turn 5 ms at a time, like two
    processes; the station stops at 0.3 s and the controller goes on alone."""
    bus, timeout = DrakeLcm("memq://"), 0.022
    station = hardware.build_lcm_station("lbr4p", bus)
    controller = hardware.build_lcm_controller(
        acpp_spec().make_controller(), bus, QD, watchdog_timeout=timeout, status_wait=1.0
    )
    builder = DiagramBuilder()
    builder.AddSystem(controller)
    tripped_log = LogVectorOutput(controller.GetOutputPort("watchdog_tripped"), builder, T)
    tap = hardware.LcmTap(bus, 7)
    station_sim, controller_sim = Simulator(station), Simulator(builder.Build())
    station.prepare(station_sim.get_mutable_context(), Q0)
    station.publish_status(station_sim.get_mutable_context())
    station_sim.Initialize()
    controller_sim.Initialize()
    stop = 0.3
    with caplog.at_level(logging.WARNING, logger="acpp_drake.hardware"):
        for t in np.arange(1, 121) * T:
            if t <= stop + 1e-9:
                station_sim.AdvanceTo(t)
            controller_sim.AdvanceTo(t)
    context = controller_sim.get_context()
    report = controller.watchdog_report(context)
    last_status = tap.messages[hardware.STATUS_CHANNEL][-1].utime
    assert last_status == pytest.approx(stop - T + hardware.PHASE, abs=1e-6)  # the status of 0.3 + PHASE was never sent
    assert report["tripped"] and report["last_status_seen_at"] > last_status
    # The first update more than the timeout after the newest status was first seen; within the timeout of
    # the last status, up to the sampling (one period to see it, one to notice).
    assert timeout < report["trip_time"] - report["last_status_seen_at"] <= timeout + T + 1e-9
    assert report["trip_time"] - last_status <= timeout + 2 * T
    commands = tap.messages[hardware.COMMAND_CHANNEL]
    after = [m.values for m in commands if m.utime > report["trip_time"]]
    before = [m.values for m in commands if m.utime < report["trip_time"]]
    assert len(after) > 10 and all(np.array_equal(values, np.zeros(7)) for values in after)
    assert all(np.abs(values).max() > 0.1 for values in before)
    tripped = tripped_log.FindLog(context)
    assert tripped.data()[0, tripped.sample_times() > report["trip_time"] + 1e-9].min() == 1.0
    assert any("watchdog: no new status on IIWA_STATUS" in record.message for record in caplog.records)


def test_the_station_holds_still_on_gravity_compensation_and_its_status_carries_the_seeded_noise():
    bus = DrakeLcm("memq://")
    effects = PlantEffects(position_noise=1e-3, velocity_noise=1e-2, seed=7, damping=(0.5,) * 7)
    station = hardware.build_lcm_station("lbr4p", bus, effects=effects)
    tap = hardware.LcmTap(bus, 7)
    builder = DiagramBuilder()
    builder.AddSystem(station)
    applied = LogVectorOutput(station.GetOutputPort("applied_torque"), builder, T)
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    station.prepare(context, Q0)
    station.publish_status(context)
    simulator.AdvanceTo(0.1)
    np.testing.assert_array_equal(
        station.GetOutputPort("state").Eval(station.GetMyContextFromRoot(context)), np.concatenate([Q0, np.zeros(7)])
    )  # no command: held
    np.testing.assert_allclose(
        applied.FindLog(context).data().T, np.tile(gravity(Q0), (21, 1)), rtol=1e-12, atol=1e-12
    )  # t = 0, 5, ..., 100 ms
    sensor = MeasuredState(7, 7, hardware.STATUS_PERIOD, effects)
    for message in tap.messages[hardware.STATUS_CHANNEL]:
        np.testing.assert_array_equal(message.values, sensor.measure(np.concatenate([Q0, np.zeros(7)]), message.utime))
    joint = station.plant.GetJointByName("lbr4p_joint_2")
    assert joint.GetDamping(station.plant.GetMyContextFromRoot(context)) == 0.5


def test_lowered_effort_limits_clip_what_the_driver_applies():
    bus = DrakeLcm("memq://")
    station = hardware.build_lcm_station("lbr4p", bus, effects=PlantEffects(effort_limits=(5.0,) * 7))
    np.testing.assert_array_equal(station.effort_limits, np.full(7, 5.0))
    simulator = Simulator(station)
    station.prepare(simulator.get_mutable_context(), Q0)
    np.testing.assert_allclose(
        station.GetOutputPort("applied_torque").Eval(simulator.get_context()),
        np.clip(gravity(Q0), -5.0, 5.0),
        atol=1e-12,
    )
    assert hardware.build_lcm_station("lbr4p", bus).effort_limits.tolist() == [
        176.0,
        176.0,
        100.0,
        100.0,
        100.0,
        38.0,
        38.0,
    ]  # the URDF's


def test_bad_arguments_name_the_parameter():
    bus = DrakeLcm("memq://")
    with pytest.raises(ValueError, match="^watchdog_timeout: must exceed the law's period"):
        hardware.build_lcm_controller(acpp_spec(period=0.01).make_controller(), bus, QD, watchdog_timeout=0.008)
    with pytest.raises(ValueError, match="^watchdog_timeout: must exceed the driver's status period"):
        hardware.build_lcm_controller(acpp_spec(period=0.001).make_controller(), bus, QD, watchdog_timeout=0.004)
    with pytest.raises(ValueError, match="^status_wait: must be finite and > 0"):
        hardware.build_lcm_controller(acpp_spec().make_controller(), bus, QD, status_wait=0.0)
    with pytest.raises(ValueError, match="^effort_limits: every entry must be > 0"):
        hardware.build_lcm_controller(acpp_spec().make_controller(), bus, QD, effort_limits=(-1.0,) * 7)
    with pytest.raises(ValueError, match="^command_channel: expected a non-empty channel name"):
        hardware.build_lcm_controller(acpp_spec().make_controller(), bus, QD, command_channel="")
    with pytest.raises(TypeError, match="^lcm: expected a DrakeLcm"):
        hardware.build_lcm_controller(acpp_spec().make_controller(), "memq://", QD)
    with pytest.raises(ValueError, match="^desired: expected a scalar or a vector of length 7"):
        hardware.build_lcm_controller(acpp_spec().make_controller(), bus, QD[:3])
    with pytest.raises(ValueError, match="^effects: delay is not offered by the station"):
        hardware.build_lcm_station("lbr4p", bus, effects=PlantEffects(delay=True))
    with pytest.raises(ValueError, match="^status_period: must be finite and > 0"):
        hardware.build_lcm_station("lbr4p", bus, status_period=-0.005)


SWAPPED = """<?xml version="1.0"?>
<robot name="two_joints">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="weld" type="fixed"><parent link="world"/><child link="base"/></joint>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/><limit effort="10" velocity="2" lower="-3" upper="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit effort="10" velocity="2" lower="-3" upper="3"/></joint>
  <transmission type="SimpleTransmission" name="t2"><joint name="j2"/><actuator name="a2"/></transmission>
  <transmission type="SimpleTransmission" name="t1"><joint name="j1"/><actuator name="a1"/></transmission>
</robot>
"""


def test_a_model_whose_actuators_are_not_in_joint_order_is_refused(tmp_path):
    path = tmp_path / "swapped.urdf"
    path.write_text(SWAPPED)
    law = PDController(arms.make_control_plant(path), kp=1.0, kv=1.0, period=0.01)
    with pytest.raises(ValueError, match="^model: .* declares its actuators in another order than its joints"):
        hardware.build_lcm_controller(law, DrakeLcm("memq://"), [0.0, 0.0], model=path)


def test_the_watchdog_alone_against_ages_counted_in_periods():
    """pydrake style: FixValue the inputs, one update at a time, against the rule restated here."""
    period, timeout = 0.01, 0.03
    watchdog = hardware.StatusWatchdog(2, period=period, watchdog_timeout=timeout)
    context = watchdog.CreateDefaultContext()
    watchdog.GetInputPort("torque").FixValue(context, [1.5, -2.0])
    watchdog.GetInputPort("status_time").FixValue(context, [7.0])
    watchdog.ExecuteInitializationEvents(context)  # the status present at start counts as seen at t = 0
    last, seen, tripped, trip_time = 7.0, 0, False, None
    for k, stamp in enumerate([7.0, 7.01, 7.01, 7.01, 7.01, 7.01, 7.02, 7.03], start=1):  # no new status for a while
        context.SetTime(k * period)
        watchdog.GetInputPort("status_time").FixValue(context, [stamp])
        context.SetDiscreteState(watchdog.EvalUniquePeriodicDiscreteUpdate(context))
        if stamp != last:
            last, seen = stamp, k
        if not tripped and (k - seen) * period > timeout + 1e-12:
            tripped, trip_time = True, k * period
        np.testing.assert_array_equal(
            watchdog.GetOutputPort("actuation").Eval(context), [0.0, 0.0] if tripped else [1.5, -2.0]
        )
        assert watchdog.GetOutputPort("tripped").Eval(context)[0] == float(tripped)
    assert trip_time == pytest.approx(0.06)  # 4 periods after 7.01 was first seen; latched though 7.02 came
    assert watchdog.report(context) == {
        "tripped": True,
        "trip_time": pytest.approx(trip_time),
        "last_status_seen_at": pytest.approx(seen * period),
    }


def test_paced_runs_leave_the_objects_alive_at_their_start_to_the_garbage_collector():
    assert gc.get_freeze_count() == 0
    with pytest.raises(RuntimeError):
        with hardware.frozen_garbage():
            assert gc.get_freeze_count() > 1000  # every object alive now, pydrake's included
            raise RuntimeError("a failed run")
    assert gc.get_freeze_count() == 0


def run_program(script, *arguments, timeout=900):  # a hang guard, not a time bar
    return subprocess.run(
        [sys.executable, str(ROOT / "experiments" / script), *map(str, arguments)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.mark.slow
def test_the_station_program_runs_on_memq_and_the_controller_program_waits_then_gives_up(tmp_path):
    short = tmp_path / "short.yaml"
    short.write_text("smoke_duration: 0.3\nstation_lead: 0.0\nstatus_wait: 0.3\n")
    station = run_program(
        "lcm_station.py",
        "--smoke",
        "--meshcat",
        "--config",
        short,
        "--lcm-url",
        "memq://",
        "--out",
        tmp_path / "station",
    )
    assert station.returncode == 0, station.stderr
    assert (tmp_path / "station" / "replay_station.html").stat().st_size > 100_000
    results = json.loads((tmp_path / "station" / "results.json").read_text())
    assert results["messages_published"] == {"IIWA_STATUS": 1 + int((0.3 - hardware.PHASE) // hardware.STATUS_PERIOD)}
    assert results["messages_received"] == {"IIWA_COMMAND": 0} and results["lcm_url"] == "memq://"
    assert results["final_error_norm"] == pytest.approx(np.linalg.norm(Q0 - QD))  # gravity compensation holds it
    waiting = run_program(
        "lcm_controller.py", "--smoke", "--config", short, "--lcm-url", "memq://", "--out", tmp_path / "controller"
    )
    assert waiting.returncode == 1
    assert (
        "lcm_controller.py: run failed: Timed out without receiving any message on channel IIWA_STATUS at url memq://"
        in waiting.stderr
    )
    bad = tmp_path / "bad.yaml"
    bad.write_text("watchdog_timeout: 0.004\n")
    rejected = run_program("lcm_controller.py", "--config", bad, "--lcm-url", "memq://", "--out", tmp_path / "rejected")
    assert rejected.returncode == 2 and "watchdog_timeout: must exceed period = 0.005 s" in rejected.stderr
    assert not (tmp_path / "rejected").exists()


def test_the_controller_program_commands_a_scripted_driver_until_it_stops(tmp_path, monkeypatch, capsys, caplog):
    """The program in this process on a memq:// bus shared with a driver that answers each of the first 60
    commands with a new status (as FRI answers each cycle), then falls silent: the program commands in
    real time, its watchdog trips, and its last command is zero torque."""
    monkeypatch.syspath_prepend(str(ROOT / "experiments"))
    import lcm_controller

    bus = DrakeLcm("memq://")
    monkeypatch.setattr(lcm_controller, "make_lcm", lambda url: bus)
    received = []

    def driver(data):
        received.append(lcmt_iiwa_command.decode(data))
        if len(received) <= 60:
            bus.Publish(hardware.STATUS_CHANNEL, hardware.status_message(Q0, np.zeros(7), utime=5000 * len(received)))

    bus.Subscribe(hardware.COMMAND_CHANNEL, driver)
    spy = hardware.LcmTap(bus, 7)  # memq keeps a message only for a channel somebody listens to
    bus.Publish(hardware.STATUS_CHANNEL, hardware.status_message(Q0, np.zeros(7), utime=0))
    config = tmp_path / "config.yaml"
    config.write_text("smoke_duration: 0.6\nstatus_wait: 1.0\nwatchdog_timeout: 0.05\n")
    with caplog.at_level(logging.WARNING, logger="acpp_drake.hardware"):
        lcm_controller.main(
            ["--smoke", "--meshcat", "--config", str(config), "--lcm-url", "memq://", "--out", str(tmp_path / "out")]
        )
    assert "WATCHDOG TRIPPED" in capsys.readouterr().out
    assert (tmp_path / "out" / "replay_measured.html").stat().st_size > 100_000
    bus.HandleSubscriptions(0)  # the last, zero-torque command
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    assert results["messages_received"] == {"IIWA_STATUS": 61} and results["watchdog_trips"] == 1
    assert (
        119 <= results["messages_published"]["IIWA_COMMAND"] <= 120
        and len(received) == results["messages_published"]["IIWA_COMMAND"] + 1
    )
    assert (
        0.3 + 0.05 < results["watchdog"]["trip_time"] <= 0.3 + 0.05 + 2 * T
    )  # the 61st status came just after 0.295 s
    trip = results["watchdog"]["trip_time"]
    torques = np.array([command.joint_torque for command in received[:-1]])
    stamps = np.array([command.utime for command in received[:-1]]) * 1e-6
    assert np.abs(torques[stamps < trip]).max() > 1.0  # the law pulls towards q_d
    assert np.count_nonzero(stamps > trip) > 40 and np.all(torques[stamps > trip] == 0.0)
    assert list(received[-1].joint_torque) == [0.0] * 7
    assert all(command.num_joints == 0 and command.num_torques == 7 for command in received)  # torque-only
    assert any("watchdog: no new status" in record.message for record in caplog.records)
    assert len(spy.messages[hardware.STATUS_CHANNEL]) == 61 and not spy.errors[hardware.STATUS_CHANNEL]
    np.testing.assert_array_equal(
        np.load(tmp_path / "out" / "logs" / "controller.npz")["measured_state"][-1], np.concatenate([Q0, np.zeros(7)])
    )


@pytest.mark.slow
def test_the_lcm_loop_experiment_in_smoke_mode_writes_every_output(tmp_path):
    config = tmp_path / "fast.yaml"
    config.write_text(FOLDERS["lcm_loop"].config)  # shorter real-time settings, the shipped config otherwise
    result = run_program(
        "lcm_loop.py", "--smoke", "--realtime", "--meshcat", "--config", config, "--out", tmp_path / "out", timeout=900
    )
    assert result.returncode == 0, result.stderr
    out = tmp_path / "out"
    assert (out / "replay_lcm.html").stat().st_size > 100_000
    for name in [
        "fig1_error_norm",
        "fig2_difference_from_direct",
        "fig3_joint_configurations",
        "fig4_estimates",
        "fig5_torques",
        "fig6_realtime_lateness",
    ]:
        assert (out / f"{name}.png").stat().st_size > 10_000, name
    results = json.loads((out / "results.json").read_text())
    # The smoke form of docs/lcm_loop (tests/published.py), but for --realtime: that section holds wall-clock
    # measurements only (the reference, run without --realtime, has it null); the shorter real-time settings of
    # fast.yaml are read by that section alone (test_published_numbers checks the rest).
    assert_matches("lcm_loop", {**results, "realtime": None})
    for key in ["final_error_norm", "settling_time_1e-3", "messages_received", "messages_published", "watchdog_trips"]:
        assert key in results, key
    assert results["watchdog_trips"] == 0 and results["messages_published"] == results["messages_received"]
    assert set(results["realtime"]["runs"]) == {"python_200hz", "compiled_200hz"}
    for entry in results["realtime"]["runs"].values():
        assert entry["same_logs_as_unpaced"] and entry["paced"]["commands"] == 40 and entry["attempts"] == 1
        assert set(entry["paced"]["command_lateness_ms"]) == {"p50", "p99", "max"}
        alone = entry["controller_alone"]
        # Counts only: how fast the controller runs unpaced (unpaced_realtime_rate) is a wall time, which the
        # machine and its load decide; benchmarks/ measures it, no test asserts it.
        assert alone["paced"]["commands"] == 40 and alone["paced"]["watchdog_trips"] == 0
    assert results["differences"]["lcm_compiled_minus_lcm"]["max_abs_q_difference"] < 1e-10
    assert "| run | final error [rad] | settling 1e-3 | settling 1e-6 |" in (out / "REPORT.md").read_text()


def test_the_lcm_programs_run_the_full_parameter_laws_with_their_settings(tmp_path):
    """configs/lcm_loop_natural.yaml: the natural law with the study's gamma, trust region per second and rotor
    bounds reaches the law the LCM controller runs."""
    sys.path.insert(0, str(ROOT / "experiments"))
    import lcm_loop

    from acpp_drake.controllers import InertialParameterAdaptiveController

    config, _ = lcm_loop.prepare(
        ["--config", str(ROOT / "experiments" / "configs" / "lcm_loop_natural.yaml"), "--out", str(tmp_path / "out")]
    )
    law = lcm_loop.make_law(config, False)
    assert isinstance(law, InertialParameterAdaptiveController) and law.rule == "natural"
    assert law.max_step == pytest.approx(4.0 * config.period) and config.rotor_bounds == [0.015, 20.0]
    assert law.regressor.backend == "numba"


def test_the_summary_measures_after_the_first_latch_whichever_guard_it_was():
    """A watchdog trip at 0.2 s before a status fault (kind 0) at 0.5 s: 'after' starts at the trip (synthetic logs)."""
    from acpp_drake.hardware.lossy_link import FATES

    t = np.arange(0.0, 1.0, 0.1)
    q = np.tile(np.array(QD, dtype=float), (t.size, 1))
    q[3:, 0] += np.arange(t.size - 3) * 0.01  # moves from the trip on, 0.03 rad by the fault, and then holds
    q[6:, 0] = q[6, 0]
    logs = {
        "t": t,
        "q": q,
        "v": np.zeros_like(q),
        "command": np.zeros_like(q),
        "sampled_gravity": np.zeros_like(q),
        "faults": np.array([[0, 0.5, np.nan, 0, 1.0]]),
        "watchdog": np.array([1.0, 0.2]),
        "messages": np.array([10, 10]),
        "link_fates": np.zeros(len(FATES)),
        "stop_damping": np.ones(7),
    }
    run = hardware.LcmLoopRun(
        "latch",
        JointSpaceRun(
            name="x", controller="pd", q0=tuple(QD), q_d=tuple(QD), duration=1.0, period=0.005, kp=9.0, kv=6.0
        ),
    )
    summary = run.summary(logs)
    assert summary["watchdog_trip_time"] == 0.2 and summary["faults"][0]["time"] == 0.5
    assert summary["max_motion_after"] == pytest.approx(0.03)  # from t = 0.3 (the first log after 0.2) to 0.6


def test_random_and_truncated_bytes_on_both_channels_crash_neither_side():
    """Station and controller as two simulators on one bus, advanced in turn. After some of the controller's
    commands a random or truncated message follows on the command channel: the station (which decodes in
    Python: Drake's C++ decoder aborts the process) rejects each, keeps the last good torque and keeps
    publishing statuses. A random status latches the controller's 'malformed' fault; it keeps running,
    commanding its damped stop."""
    rng = np.random.default_rng(7)
    bus = DrakeLcm("memq://")
    station = hardware.build_lcm_station("lbr4p", bus)
    controller = hardware.build_lcm_controller(
        acpp_spec().make_controller(), bus, QD, watchdog_timeout=0.05, status_wait=1.0
    )
    tap = hardware.LcmTap(bus, 7)
    station_sim, controller_sim = Simulator(station), Simulator(controller)
    station.prepare(station_sim.get_mutable_context(), Q0)
    station.publish_status(station_sim.get_mutable_context())
    station_sim.Initialize()
    controller_sim.Initialize()
    good = lcmt_iiwa_command()
    good.num_torques, good.joint_torque = 7, [0.0] * 7
    bad_commands = 0
    for k, t in enumerate(np.arange(1, 81) * T):
        station_sim.AdvanceTo(t)
        if k == 60:  # a status that does not decode
            bus.Publish(hardware.STATUS_CHANNEL, rng.bytes(int(rng.integers(1, 200))))
        controller_sim.AdvanceTo(t)
        if k % 4 == 1 and k < 50:
            data = good.encode()[: int(rng.integers(1, 60))] if k % 8 == 1 else rng.bytes(int(rng.integers(0, 300)))
            bus.Publish(hardware.COMMAND_CHANNEL, data)
            bad_commands += 1
    assert station.commands_rejected(station_sim.get_context()) == bad_commands
    statuses = tap.messages[hardware.STATUS_CHANNEL]
    assert statuses[-1].utime == pytest.approx(79 * T + hardware.PHASE, abs=1e-6)  # the station published to the end
    faults = controller.faults(controller_sim.get_context())
    assert [fault.kind for fault in faults] == ["malformed"] and faults[0].time == pytest.approx(61 * T, abs=T + 1e-9)
    after = np.array([m.values for m in tap.messages[hardware.COMMAND_CHANNEL] if m.utime > 62 * T])
    assert (
        len(after) >= 15
        and np.all(np.isfinite(after))
        and np.all(np.abs(after) <= 2 * arms.rated_effort_limits("lbr4p"))
    )
