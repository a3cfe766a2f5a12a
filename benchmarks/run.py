"""Benchmarks: controller cost against Drake's C++ controllers, and how it grows with the number of joints.

    python benchmarks/run.py [--json FILE] [--quick] [--programs NAME ...]

1. Closed loop: LBR4+, control at 1 kHz, 10 s simulated; wall time of each controller's loop over the same
   loop with Drake's C++ InverseDynamicsController (+ ZeroOrderHold, same control plant and gains), runs
   interleaved, medians of repeats.
2. Per-step update cost [us] of each controller (the discrete update as the Simulator calls it), including
   the operational-space laws on the planar 3-link arm.
3. Scaling with n-link chains (n = 3, 7, 14, 28): ACPP per-step cost against CalcMassMatrix.
4. Wall time of the experiment programs: every program's smoke run (``smoke_wall_s``, the runs the tests make,
   timed here and never asserted there) and, without ``--quick``, three programs' shipped runs
   (``experiment_wall_s``); ``--programs`` restricts it.
5. The floor of a Python controller: a discrete update that only reads its ports and writes its state, and
   ACPP's five Drake calls alone, against the budget that a 1.2x closed loop would leave.
6. The natural full-parameter update at 7 DoF (77 parameters) and its two largest parts, each called alone:
   the regressor's wrench maps (the kinematics) and the 7 pseudo-inertia steps, by backend.
7. The full-parameter updates by backend (``full_parameter_update_us``: natural, gradient, task-space
   natural, and the natural law with the robustness study's bounds, ``natural_bounded``; the default
   backend's and each backend's) and the natural law's closed loop at 1 kHz over Drake's
   InverseDynamicsController (``natural_full_parameter_over_drake_idc``).

Every ratio is measured inside this one process run; the per-step figures (2, 3, 5, 6) are medians over
rounds in which every compared batch runs once, in turn. Not a test: it prints figures and asserts nothing.
"""

import argparse
import dataclasses
import functools
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from importlib.metadata import version
from pathlib import Path

import numpy as np

from acpp_drake import analysis, arms
from acpp_drake.adaptation import kernels
from acpp_drake.adaptation.update_rules import natural_parameter_step
from acpp_drake.arms.dynamics import RigidBodyTerms
from acpp_drake.controllers import (
    AdaptiveOperationalSpaceController,
    JointSpaceController,
    OperationalSpaceController,
    TaskSpaceAdaptiveController,
)
from acpp_drake.diagrams import build_joint_space_loop, simulate
from acpp_drake.studies.specs import CONTROLLERS, FULL_PARAMETER_CONTROLLERS, JointSpaceRun

ROOT = Path(__file__).resolve().parents[1]
Q0 = (0.0, np.pi / 6, 0.0, -5 * np.pi / 9, 0.0, 0.0, 0.0)
QD = (0.0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0.0, 0.0, 0.0)
A0 = (0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02)


def joint_space_run(controller: str, period: float, model: str = "lbr4p", n: int = 7) -> JointSpaceRun:
    q0 = Q0 if n == 7 else tuple(np.full(n, 0.1))
    q_d = QD if n == 7 else tuple(np.full(n, 0.3))
    estimate = A0 if n == 7 else tuple(np.full(n, 0.05))
    return JointSpaceRun(
        name=controller,
        controller=controller,
        q0=q0,
        q_d=q_d,
        duration=1.0,
        period=period,
        kp=9.0,
        kv=6.0,
        initial_estimate=estimate,
        model=model,
    )


COMPILED = ("idfl", "pd", "acpp", "acpp_box", "acpp_natural", "adaptive")


def closed_loop(duration: float, repeats: int) -> dict:
    """Wall time of each controller's closed loop (no monitor), Python and compiled (acpp_drake.controllers.compiled),
    interleaved, median of ``repeats``."""
    variants = [(name, False) for name in CONTROLLERS] + [(name, True) for name in COMPILED]
    times = {variant: [] for variant in variants}
    for _ in range(repeats):
        for name, compiled in variants:
            loop = build_joint_space_loop(
                joint_space_run(name, 1e-3).make_controller(), np.array(QD), monitor_plant=False, compiled=compiled
            )
            start = time.perf_counter()
            simulate(loop, np.array(Q0), duration)
            times[name, compiled].append(time.perf_counter() - start)
    median = {variant: statistics.median(values) for variant, values in times.items()}
    wall = {name: median[name, False] for name in CONTROLLERS}
    base = wall["drake_idc"]
    ratios = {f"{name}_over_drake_idc": wall[name] / base for name in CONTROLLERS}
    compiled = {name: median[name, True] / base for name in COMPILED}
    return {
        "wall_s": wall,
        "ratios": ratios,
        "compiled_over_drake_idc": compiled,
        "compiled_wall_s": {name: median[name, True] for name in COMPILED},
        "steps": round(duration / 1e-3),
    }


def interleaved(batches: dict, rounds: int) -> dict:
    """Median over ``rounds`` of each batch's cost [us per call]; every round runs every batch once, in
    turn, so a slow spell of this shared machine hits all of them alike."""
    costs = {name: [] for name in batches}
    for round_index in range(rounds):
        for name, batch in batches.items():
            costs[name].append(batch(round_index))
    return {name: statistics.median(values) for name, values in costs.items()}


def update_batch(system, fix_inputs, samples: int):
    """A batch of ``samples`` periodic discrete updates, each at a new time and a new ``estimated_state``
    (with fixed inputs and only the time advanced, Drake's C++ controllers keep their inverse dynamics
    cached); returns us per update, less the cost of writing the new state (:func:`state_write_batch`)."""
    context = system.CreateDefaultContext()
    fix_inputs(system, context)
    port = system.GetInputPort("estimated_state")
    states = _new_states(port.Eval(context), samples)
    write = state_write_batch(system, fix_inputs, samples)

    def batch(round_index: int) -> float:
        start = time.perf_counter()
        for i in range(samples):
            context.SetTime((round_index * samples + i) * 1e-3)
            port.FixValue(context, states[i])
            system.EvalUniquePeriodicDiscreteUpdate(context)
        return (time.perf_counter() - start) / samples * 1e6 - write(round_index)

    return batch


def _new_states(state: np.ndarray, samples: int) -> np.ndarray:
    """``samples`` states within 1e-3 of the fixed one (far from any singularity it avoids)."""
    return state + 1e-3 * np.random.default_rng(0).uniform(-1, 1, (samples, state.size))


def state_write_batch(system, fix_inputs, samples: int):
    """The cost [us] of the new time and ``estimated_state`` that :func:`update_batch` writes per update."""
    context = system.CreateDefaultContext()
    fix_inputs(system, context)
    port = system.GetInputPort("estimated_state")
    states = _new_states(port.Eval(context), samples)

    def batch(round_index: int) -> float:
        start = time.perf_counter()
        for i in range(samples):
            context.SetTime((round_index * samples + i) * 1e-3)
            port.FixValue(context, states[i])
        return (time.perf_counter() - start) / samples * 1e6

    return batch


def call_batch(function, samples: int):
    """A batch of ``samples`` calls ``function(i)``; returns us per call."""

    def batch(round_index: int) -> float:
        start = time.perf_counter()
        for i in range(samples):
            function(round_index * samples + i)
        return (time.perf_counter() - start) / samples * 1e6

    return batch


def fix_joint_inputs(n):
    rng = np.random.default_rng(0)
    state, desired = rng.uniform(-1, 1, 2 * n), rng.uniform(-1, 1, 2 * n)

    def fix(system, context):
        system.GetInputPort("estimated_state").FixValue(context, state)
        system.GetInputPort("desired_state").FixValue(context, desired)
        system.GetInputPort("desired_acceleration").FixValue(context, np.zeros(n))

    return fix


def fix_task_inputs(system, context):
    system.GetInputPort("estimated_state").FixValue(context, np.array([0.7, 0.8, 0.7, 0.1, -0.1, 0.2]))
    system.GetInputPort("desired_task_trajectory").FixValue(context, np.array([0.1, 2.0, 0.0, 0.025, -0.006, 0.0]))
    system.GetInputPort("nullspace_torque").FixValue(context, np.array([0.1, 0.1, 0.02]))


BACKENDS = ("drake", "numba") if kernels.available() else ("drake",)


def full_parameter_run(controller: str, backend: str = "auto", bounded: bool = False) -> JointSpaceRun:
    """A full-parameter law on the LBR4+ at T = 5 ms: every body (70 parameters) and the 7 rotor inertias;
    ``bounded``: with the robustness study's bounds (pseudo-inertias under 4 x the largest plausible body,
    rotor box, 4 nepers/s), so that every update also projects."""
    run = dataclasses.replace(
        joint_space_run(controller, 5e-3), initial_estimate=tuple(np.full(7, 0.5)), backend=backend
    )
    if not bounded:
        return run
    upper = tuple(
        float(x)
        for x in analysis.largest_plausible_parameters(
            "lbr4p", mass_spread=0.2, payload_mass=3.0, payload_center_of_mass=(0.0, 0.0, 0.05), margin=4.0
        )
    )
    return dataclasses.replace(
        run, upper_parameters=upper, lower_fraction=1e-5, rotor_bounds=(0.015, 20.0), max_rate=4.0
    )


def task_space_law(rule: str, backend: str = "auto") -> TaskSpaceAdaptiveController:
    """The task-space law on the LBR4+: 70 link parameters, 7 rotors, m = 3."""
    return TaskSpaceAdaptiveController(
        arms.make_control_plant("lbr4p"),
        frame="lbr4p_link_7",
        task_rows=(0, 1, 2),
        task_gain=10.0,
        kd=50.0,
        rule=rule,
        bodies=[f"lbr4p_link_{i}" for i in range(1, 8)],
        initial_rotor_inertia=0.5,
        backend=backend,
    )


def full_parameter_updates(samples: int, rounds: int) -> dict:
    """Per-update cost [us] (fresh states) of the natural and gradient laws and the task-space natural law,
    by backend; the default backend's under their own names (``full_parameter_update_us``)."""
    batches = {}
    for backend in BACKENDS:
        for rule in ("natural", "gradient"):
            batches[f"{rule}_{backend}"] = update_batch(
                full_parameter_run(f"slotine_li_{rule}", backend).make_controller(), fix_joint_inputs(7), samples
            )
        batches[f"natural_bounded_{backend}"] = update_batch(
            full_parameter_run("slotine_li_natural", backend, bounded=True).make_controller(),
            fix_joint_inputs(7),
            samples,
        )
        batches[f"task_space_natural_{backend}"] = update_batch(
            task_space_law("natural", backend), fix_lbr_task_inputs, samples
        )
    costs = interleaved(batches, rounds)
    default = full_parameter_run("slotine_li_natural").make_controller().regressor.backend
    return {
        **{
            name: costs[f"{name}_{default}"]
            for name in ("natural", "gradient", "task_space_natural", "natural_bounded")
        },
        "default_backend": default,
        **costs,
    }


def natural_closed_loop(duration: float, repeats: int) -> dict:
    """The natural full-parameter law's closed loop at 1 kHz (LBR4+, default backend) against Drake's IDC on
    the same diagram, interleaved, medians of ``repeats``."""
    times = {"slotine_li_natural": [], "drake_idc": []}
    for _ in range(repeats):
        for name in times:
            run = (
                dataclasses.replace(full_parameter_run(name), period=1e-3)
                if name != "drake_idc"
                else joint_space_run(name, 1e-3)
            )
            loop = build_joint_space_loop(run.make_controller(), np.array(QD), monitor_plant=False)
            start = time.perf_counter()
            simulate(loop, np.array(Q0), duration)
            times[name].append(time.perf_counter() - start)
    wall = {name: statistics.median(values) for name, values in times.items()}
    return {"wall_s": wall, "natural_full_parameter_over_drake_idc": wall["slotine_li_natural"] / wall["drake_idc"]}


def update_costs(samples: int, rounds: int) -> dict:
    batches = {
        name: update_batch(joint_space_run(name, 1e-3).make_controller(), fix_joint_inputs(7), samples)
        for name in CONTROLLERS
    }
    task = dict(frame="planar3_tip", task_rows=(0, 1), kz=2.0, knu=4.0)
    batches["aosc_planar3"] = update_batch(
        AdaptiveOperationalSpaceController(
            arms.make_control_plant("planar3"),
            gamma=0.5,
            gamma_d=0.1,
            gamma_n=0.8,
            epsilon=1.6,
            initial_beta=0.01,
            initial_phi_d=0.5,
            phi_d_min=0.01,
            **task,
        ),
        fix_task_inputs,
        samples,
    )
    batches["osc_planar3"] = update_batch(
        OperationalSpaceController(arms.make_control_plant("planar3"), **task), fix_task_inputs, samples
    )
    for name in FULL_PARAMETER_CONTROLLERS:
        batches[f"{name}_77"] = update_batch(full_parameter_run(name).make_controller(), fix_joint_inputs(7), samples)
    for rule in ("gradient", "natural"):
        batches[f"task_space_{rule}_77"] = update_batch(task_space_law(rule), fix_lbr_task_inputs, samples)
    return interleaved(batches, rounds)


def fix_lbr_task_inputs(system, context):
    system.GetInputPort("estimated_state").FixValue(
        context, np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.1, *np.full(7, 0.1)])
    )
    system.GetInputPort("desired_task_trajectory").FixValue(
        context, np.array([-0.6, 0.0, 0.5, 0.0, 0.04, 0.0, 0.0, 0.0, -0.016])
    )


def chain_urdf(n: int) -> str:
    """An n-link serial chain (axes alternating z, y), one transmission with rotor inertia per joint."""
    links, joints = ['<link name="world"/>', '<link name="chain_base"/>'], []
    joints.append('<joint name="weld" type="fixed"><parent link="world"/><child link="chain_base"/></joint>')
    parent = "chain_base"
    for i in range(1, n + 1):
        mass = 2.0 * 0.9**i
        links.append(
            f'<link name="chain_link_{i}"><inertial><origin xyz="0 0 0.1"/><mass value="{mass:.4f}"/>'
            f'<inertia ixx="{0.01 * mass:.5f}" ixy="0" ixz="0" iyy="{0.01 * mass:.5f}" iyz="0" izz="{0.004 * mass:.5f}"/>'
            "</inertial></link>"
        )
        axis = "0 0 1" if i % 2 else "0 1 0"
        joints.append(
            f'<joint name="chain_joint_{i}" type="revolute"><parent link="{parent}"/><child link="chain_link_{i}"/>'
            f'<origin xyz="0 0 0.2"/><axis xyz="{axis}"/><limit effort="100" velocity="3"/></joint>'
            f'<transmission name="chain_t{i}" type="SimpleTransmission"><joint name="chain_joint_{i}"/>'
            f'<actuator name="chain_motor_{i}"><drake:rotor_inertia value="5e-5"/><drake:gear_ratio value="100"/>'
            "</actuator></transmission>"
        )
        parent = f"chain_link_{i}"
    return (
        '<?xml version="1.0"?><robot name="chain" xmlns:drake="http://drake.mit.edu">'
        + "".join(links + joints)
        + "</robot>"
    )


def scaling(sizes, samples: int, rounds: int) -> list[dict]:
    batches = {}
    with tempfile.TemporaryDirectory() as folder:
        for n in sizes:
            path = Path(folder) / f"chain{n}.urdf"
            path.write_text(chain_urdf(n))
            run = joint_space_run("acpp", 1e-3, model=str(path), n=n)
            batches[("acpp", n)] = update_batch(run.make_controller(), fix_joint_inputs(n), samples)
            plant = arms.make_control_plant(path)
            context = plant.CreateDefaultContext()
            q = np.random.default_rng(0).uniform(-1, 1, n)

            def mass_matrix(i, plant=plant, context=context, q=q):
                plant.SetPositions(context, q + 1e-9 * i)  # a new state each time
                plant.CalcMassMatrix(context)

            batches[("mass_matrix", n)] = call_batch(mass_matrix, samples)
        costs = interleaved(batches, rounds)
    return [{"n": n, "acpp_us": costs[("acpp", n)], "mass_matrix_us": costs[("mass_matrix", n)]} for n in sizes]


class _NoOpController(JointSpaceController):
    """Reads its three ports and writes a zero torque: the cost of any Python discrete update."""

    def _control(self, context, u):
        return np.zeros(self._n), []


def floor(samples: int, rounds: int, loop: dict) -> dict:
    terms = RigidBodyTerms(arms.make_control_plant("lbr4p"))
    mean_state, half_difference, a = np.random.default_rng(1).uniform(-1, 1, (3, 14))

    def drake_calls(i):
        mean_state[0] = 1e-9 * i  # a new state each time, as in a simulation
        terms.polarised_terms(mean_state, a[:7], half_difference[:7])

    costs = interleaved(
        {
            "python_update": update_batch(
                _NoOpController(arms.make_control_plant("lbr4p"), 1e-3), fix_joint_inputs(7), samples
            ),
            "acpp_drake_calls": call_batch(drake_calls, samples),
            "drake_update": update_batch(
                joint_space_run("drake_idc", 1e-3).make_controller(), fix_joint_inputs(7), samples
            ),
        },
        rounds,
    )
    step_us = loop["wall_s"]["drake_idc"] / loop["steps"] * 1e6
    return {
        "python_update_us": costs["python_update"],
        "acpp_drake_calls_us": costs["acpp_drake_calls"],
        "drake_idc_loop_step_us": step_us,
        "drake_update_us": costs["drake_update"],
        "budget_1.2x_us": costs["drake_update"] + 0.2 * step_us,
    }


def natural_update_parts(samples: int, rounds: int, backend: str = "drake") -> dict:
    """The natural full-parameter update at 7 DoF (every body and the rotors) and its two largest parts, each
    called alone at new arguments: the regressor's wrench maps and the 7 pseudo-inertia steps."""
    run = full_parameter_run("slotine_li_natural", backend)
    controller = run.make_controller()
    compiled = backend == "numba"
    regressor, period = controller.regressor, controller.period
    gain = np.full(regressor.num_bodies, run.parameter_gain)  # gamma_i of every body (all are adapted)
    rng = np.random.default_rng(2)
    states, velocities, accelerations, sliding = rng.uniform(-1, 1, (samples, 14)), *rng.uniform(-1, 1, (3, samples, 7))
    pi = regressor.parameters().reshape(-1, 10)
    gradients = []
    for i in range(samples):
        J, K = regressor.wrench_maps_at(states[i], velocities[i], accelerations[i])
        gradients.append(np.matmul((J @ sliding[i])[:, None, :], K)[:, 0, :])

    def wrench_maps(i):
        k = i % samples
        regressor.wrench_maps_at(states[k], velocities[k], accelerations[k])

    def pseudo_inertia_steps(i):
        natural_parameter_step(pi, gradients[i % samples], period * gain, controller.max_step, compiled)

    costs = interleaved(
        {
            "update": update_batch(controller, fix_joint_inputs(7), samples),
            "wrench_maps": call_batch(wrench_maps, samples),
            "pseudo_inertia_steps": call_batch(pseudo_inertia_steps, samples),
        },
        rounds,
    )
    return {f"{name}_us": value for name, value in costs.items()}


FULL_RUNS = ("acpp_lbr4p.py", "aosc_planar3.py", "payload_lbr4p.py")
"""The experiments section 4 times in their shipped configuration (without ``--quick``)."""
SMOKE_RUNS = (
    "acpp_lbr4p.py",
    "aosc_planar3.py",
    "payload_lbr4p.py",
    "stability_lbr4p.py",
    "task_space_planar3.py",
    "robustness_lbr4p.py",
    "lcm_loop.py",
    "lcm_faults.py",
)
"""Every experiment program with a ``--smoke`` configuration (the station and controller programs run inside
``lcm_loop.py``'s): the smoke runs the tests make, timed here instead of asserted there."""


@functools.cache
def offline_cache() -> str:
    """Drake's download cache with the stand-in of ``drake_models`` (:func:`acpp_drake.arms.specs.offline_package_cache`),
    without which a program cannot parse a model under ``DRAKE_ALLOW_NETWORK=meshcat`` on a new machine."""
    before = os.environ.get("TEST_TMPDIR")
    folder = str(arms.offline_package_cache())
    if before is None:  # for the programs this starts, not for this process
        del os.environ["TEST_TMPDIR"]
    else:
        os.environ["TEST_TMPDIR"] = before
    return folder


def program_wall(script: str, smoke: bool) -> float:
    """Wall time [s] of one experiment program run as a user runs it (a subprocess writing to a scratch folder,
    no network: ``DRAKE_ALLOW_NETWORK=meshcat`` with :func:`offline_cache`)."""
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        arguments = [sys.executable, str(ROOT / "experiments" / script), "--out", folder] + (
            ["--smoke"] if smoke else []
        )
        environment = {**os.environ, "DRAKE_ALLOW_NETWORK": "meshcat", "TEST_TMPDIR": offline_cache()}
        result = subprocess.run(arguments, capture_output=True, text=True, env=environment)
        if result.returncode:
            raise RuntimeError(f"{script} exited with {result.returncode}:\n{result.stderr[-2000:]}")
        return time.perf_counter() - start


def experiment_wall(quick: bool, programs=None) -> tuple[dict, dict]:
    """``(full, smoke)``: the shipped runs of :data:`FULL_RUNS` (none with ``quick``) and the smoke runs of
    :data:`SMOKE_RUNS`, wall time [s] by program name; ``programs`` (names) restricts both to those."""
    chosen = lambda scripts: [s for s in scripts if programs is None or s in programs]  # noqa: E731
    full = (
        {} if quick else {script.removesuffix(".py"): program_wall(script, smoke=False) for script in chosen(FULL_RUNS)}
    )
    smoke = {script.removesuffix(".py"): program_wall(script, smoke=True) for script in chosen(SMOKE_RUNS)}
    return full, smoke


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    parser.add_argument("--quick", action="store_true", help="shorter runs and fewer repeats (smoke experiments)")
    parser.add_argument(
        "--programs", nargs="+", choices=SMOKE_RUNS, help="section 4: time only these programs (default: every one)"
    )
    arguments = parser.parse_args(argv)
    quick = arguments.quick
    samples, rounds = (300, 3) if quick else (500, 15)
    print(
        f"machine: {platform.processor() or platform.machine()}, {platform.python_implementation()} {platform.python_version()}"
    )
    loop = closed_loop(2.0 if quick else 10.0, 3 if quick else 9)
    print("\n1. closed loop, LBR4+, 1 kHz, median wall time [s] and ratio over Drake's InverseDynamicsController")
    for name in CONTROLLERS:
        print(f"   {name:10s} {loop['wall_s'][name]:7.3f} s   x{loop['ratios'][f'{name}_over_drake_idc']:.2f}")
    for name in COMPILED:
        print(
            f"   compiled {name:10s} {loop['compiled_wall_s'][name]:7.3f} s   x{loop['compiled_over_drake_idc'][name]:.2f}"
        )
    costs = update_costs(samples, rounds)
    print("\n2. per-step update cost [us]")
    for name, value in costs.items():
        print(f"   {name:14s} {value:7.1f}")
    rows = scaling([3, 7, 14, 28], samples, rounds)
    print("\n3. scaling: n, ACPP update [us], CalcMassMatrix [us], ratio")
    for row in rows:
        print(
            f"   {row['n']:3d} {row['acpp_us']:8.1f} {row['mass_matrix_us']:8.2f} {row['acpp_us'] / row['mass_matrix_us']:7.1f}"
        )
    growth = rows[-1]["acpp_us"] / rows[0]["acpp_us"], rows[-1]["mass_matrix_us"] / rows[0]["mass_matrix_us"]
    print(
        f"   growth from n = {rows[0]['n']} to {rows[-1]['n']}: ACPP x{growth[0]:.2f}, CalcMassMatrix x{growth[1]:.2f}"
    )
    walls, smoke_walls = experiment_wall(quick, arguments.programs)
    if walls:
        print("\n4. experiment wall time [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in walls.items()))
    print("\n4. smoke runs (--smoke), wall time [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in smoke_walls.items()))
    limits = floor(samples, rounds, loop)
    print("\n5. floor [us]: " + ", ".join(f"{k.removesuffix('_us')} {v:.1f}" for k, v in limits.items()))
    parts = {backend: natural_update_parts(samples, rounds, backend) for backend in BACKENDS}
    for backend, part in parts.items():
        print(
            f"\n6. natural full-parameter update at 7 DoF and its parts alone [us], {backend}: "
            + ", ".join(f"{k.removesuffix('_us')} {v:.1f}" for k, v in part.items())
        )
    updates = full_parameter_updates(samples, rounds)
    natural_loop = natural_closed_loop(2.0 if quick else 10.0, 3 if quick else 5)
    print(
        "\n7. full-parameter update [us] by backend: "
        + ", ".join(f"{k} {v:.1f}" if isinstance(v, float) else f"{k} {v}" for k, v in updates.items())
    )
    print(
        f"   natural full-parameter law, closed loop at 1 kHz: {natural_loop['wall_s']['slotine_li_natural']:.2f} s, "
        f"x{natural_loop['natural_full_parameter_over_drake_idc']:.2f} Drake's IDC ({natural_loop['wall_s']['drake_idc']:.2f} s)"
    )
    if arguments.json:
        figures = {
            **loop["ratios"],
            "compiled_over_drake_idc": loop["compiled_over_drake_idc"],
            "closed_loop_wall_s": loop["wall_s"],
            "compiled_closed_loop_wall_s": loop["compiled_wall_s"],
            "update_us": costs,
            "scaling": rows,
            **({"experiment_wall_s": walls} if walls else {}),
            "smoke_wall_s": smoke_walls,
            "floor": limits,
            "natural_update_parts": parts,
            "full_parameter_update_us": updates,
            "natural_full_parameter_over_drake_idc": natural_loop["natural_full_parameter_over_drake_idc"],
            "natural_full_parameter_closed_loop_wall_s": natural_loop["wall_s"],
            "quick": quick,
            "machine": {
                "processor": platform.processor() or platform.machine(),
                "python": platform.python_version(),
                "drake": version("drake"),
            },
        }
        arguments.json.write_text(json.dumps(figures, indent=2) + "\n")


if __name__ == "__main__":
    main()
