"""Benchmarks: controller cost against Drake's C++ controllers, and how it grows with the number of joints.

    python benchmarks/run.py [--json FILE] [--quick] [--programs NAME ...]

1. Closed loop: LBR4+, control at 1 kHz, 10 s simulated; wall time of each controller's loop over the same
   loop with Drake's C++ InverseDynamicsController (+ ZeroOrderHold, same control plant and gains), runs
   interleaved, medians of repeats (9; 3 with ``--quick``).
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
   backend's and each backend's) and the natural law's closed loop at 1 kHz, 10 s, over Drake's
   InverseDynamicsController (``natural_full_parameter_over_drake_idc``; medians of 5 runs, 3 with ``--quick``).

The per-call figures (2, 3, 5, 6, 7) are measured the same way in the quick and the full run, all together in
one interleaved measurement (:func:`per_call_figures`, :func:`measure`): every call has a fresh state, set on its
own context (or drawn as its own arguments) before its repeat, outside the timed region, so that no call finds
a cached value; a repeat is up to :data:`CALLS` calls in a row (as many as fit in :data:`REPEAT_S`), timed whole
with ``time.perf_counter_ns`` with the garbage collector off; each of :data:`ROUNDS` rounds runs every batch in
turn, :data:`WARMUP` untimed repeat and then :data:`REPEATS_PER_ROUND` timed ones, after a first untimed repeat
of every batch. A figure is the median of its 800 repeats [us per call], printed with their interquartile range
and range and with its ratio over Drake's IDC update measured in the same rounds (``x IDC``); every spread is in
the JSON (``per_call_timings``), with the load average before and after. ``--quick`` makes fewer closed loops
and runs only the smoke experiments. Every ratio is measured inside this one process run. Not a test: it prints
figures and asserts nothing.
"""

import argparse
import dataclasses
import functools
import gc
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


CLOSED_LOOP_S = 10.0
"""[s] Simulated time of every closed loop (sections 1 and 7), in the quick run as in the full one: ``--quick``
makes fewer of them."""
SIZES = (3, 7, 14, 28)
"""The n-link chains of section 3."""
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
        "repeats": repeats,
    }


ROUNDS = 200
"""Rounds of the per-call measurement: each round runs every batch of every per-call section in turn, each with
:data:`WARMUP` untimed and :data:`REPEATS_PER_ROUND` timed repeats back to back, so that a slow spell of the
machine hits all of them alike and each figure's repeats spread over the whole measurement (14-21 s on the
2-vCPU VM of benchmarks/README.md, whose own speed changes by up to 1.8x in phases of 1 to 40 s)."""
REPEATS_PER_ROUND = 4
"""Timed repeats of a batch in one round: ``ROUNDS x REPEATS_PER_ROUND`` (800) repeats make each per-call
figure, in the quick run as in the full one."""
CALLS = 10
"""The most calls in one repeat, each at its own fresh state."""
REPEAT_S = 5e-4
"""[s] What one repeat should last at most: a batch makes as many calls a repeat (1 to :data:`CALLS`) as fit in
it by a timed repeat after a first untimed one, as ``timeit``'s ``autorange`` picks its number. Much shorter
than the time slice of a busy core (3 ms and more), so that few repeats are interrupted by another process."""
WARMUP = 1
"""Untimed repeats of a batch before its timed ones in every round: the caches that the batch before it left
cold stay out of the figures, which are the costs of updates in a row (the first calls, numba's dispatch and
cache load, pydrake's first conversions and each context's first evaluation, are the untimed repeat before
the choice of calls)."""


@dataclasses.dataclass(frozen=True)
class Timing:
    """The per-call cost [us] of one batch: the median over ``repeats`` timed repeats of ``calls`` calls each,
    its spread across the repeats (quartiles, extremes) and ``over_reference``, its ratio over the reference
    batch's (Drake's IDC update): the median over the rounds of the two batches' medians in the round, so that
    both sides of each ratio ran within the same fraction of a second."""

    median: float
    q1: float
    q3: float
    min: float
    max: float
    repeats: int
    calls: int
    over_reference: float

    @classmethod
    def of(cls, rounds: list[list[float]], reference: list[list[float]], calls: int) -> "Timing":
        """From the per-call costs [us] of each round's repeats, this batch's and the reference's."""
        per_call_us = [cost for repeats in rounds for cost in repeats]
        q1, _, q3 = statistics.quantiles(per_call_us, n=4)
        ratio = statistics.median(
            statistics.median(mine) / statistics.median(theirs) for mine, theirs in zip(rounds, reference)
        )
        return cls(
            statistics.median(per_call_us), q1, q3, min(per_call_us), max(per_call_us), len(per_call_us), calls, ratio
        )


class UpdateBatch:
    """``calls`` periodic discrete updates of ``system`` as the Simulator calls them, each on its own context
    whose ``estimated_state`` (within 1e-3 of the fixed one: far from any singularity it avoids) and time
    :meth:`prepare` sets anew before each repeat, outside the timed region: no update finds a cached value
    (with the same inputs and only the time advanced, Drake's C++ controllers keep their inverse dynamics
    cached) and the timed region holds the updates alone."""

    def __init__(self, system, fix_inputs, calls: int = CALLS, seed: int = 0):
        self.system, self.calls = system, calls
        self.contexts = [system.CreateDefaultContext() for _ in range(calls)]
        for context in self.contexts:
            fix_inputs(system, context)
        self.port = system.GetInputPort("estimated_state")
        self.state = self.port.Eval(self.contexts[0]).copy()
        self.rng = np.random.default_rng(seed)
        self.time = 0.0

    def prepare(self) -> None:
        states = self.state + 1e-3 * self.rng.uniform(-1, 1, (self.calls, self.state.size))
        for context, state in zip(self.contexts, states):  # the first ``calls`` contexts
            self.time += 1e-3
            context.SetTime(self.time)
            self.port.FixValue(context, state)

    def run(self) -> None:
        update = self.system.EvalUniquePeriodicDiscreteUpdate
        for context in self.contexts[: self.calls]:
            update(context)


class CallBatch:
    """``calls`` calls ``function(*arguments)``, each with its own arguments, which ``make(rng)`` draws anew
    for every call before each repeat, outside the timed region."""

    def __init__(self, function, make, calls: int = CALLS, seed: int = 0):
        self.function, self.make, self.calls = function, make, calls
        self.rng = np.random.default_rng(seed)
        self.arguments = []

    def prepare(self) -> None:
        self.arguments = [self.make(self.rng) for _ in range(self.calls)]

    def run(self) -> None:
        function = self.function
        for arguments in self.arguments:
            function(*arguments)


def measure(
    batches: dict, reference, rounds: int = ROUNDS, repeats: int = REPEATS_PER_ROUND, warmup: int = WARMUP
) -> dict:
    """Each batch's per-call cost (a :class:`Timing`) over ``rounds x repeats`` timed repeats. First each batch
    makes two repeats of :data:`CALLS` calls, the first untimed (first calls), the second timed to choose its
    calls a repeat (:data:`REPEAT_S`); then every round runs every batch in turn, ``warmup`` untimed repeats
    and ``repeats`` timed ones, each timed whole with ``time.perf_counter_ns`` and the cyclic garbage collector
    off inside it, as ``timeit`` does. States are prepared before each repeat, outside its timing. ``reference``:
    the key of the batch every ratio is over."""
    for batch in batches.values():
        batch.calls = CALLS
        batch.prepare()
        batch.run()
        batch.prepare()
        start = time.perf_counter_ns()
        batch.run()
        per_call_s = (time.perf_counter_ns() - start) / CALLS / 1e9
        batch.calls = max(1, min(CALLS, int(REPEAT_S / per_call_s)))
    costs = {name: [] for name in batches}  # per round, per repeat
    for _ in range(rounds):
        for name, batch in batches.items():
            costs[name].append([])
            for _ in range(warmup):
                batch.prepare()
                batch.run()
            for _ in range(repeats):
                batch.prepare()
                collecting = gc.isenabled()
                gc.disable()
                try:
                    start = time.perf_counter_ns()
                    batch.run()
                    stop = time.perf_counter_ns()
                finally:
                    if collecting:
                        gc.enable()
                costs[name][-1].append((stop - start) / batch.calls / 1e3)
    return {name: Timing.of(values, costs[reference], batches[name].calls) for name, values in costs.items()}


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


def full_parameter_update_batches() -> dict:
    """The natural and gradient laws, the natural law with the robustness study's bounds and the task-space
    natural law, by backend (``<rule>_<backend>``)."""
    batches = {}
    for backend in BACKENDS:
        for rule in ("natural", "gradient"):
            batches[f"{rule}_{backend}"] = UpdateBatch(
                full_parameter_run(f"slotine_li_{rule}", backend).make_controller(), fix_joint_inputs(7)
            )
        batches[f"natural_bounded_{backend}"] = UpdateBatch(
            full_parameter_run("slotine_li_natural", backend, bounded=True).make_controller(), fix_joint_inputs(7)
        )
        batches[f"task_space_natural_{backend}"] = UpdateBatch(task_space_law("natural", backend), fix_lbr_task_inputs)
    return batches


def default_backend() -> str:
    return full_parameter_run("slotine_li_natural").make_controller().regressor.backend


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
    return {
        "wall_s": wall,
        "natural_full_parameter_over_drake_idc": wall["slotine_li_natural"] / wall["drake_idc"],
        "repeats": repeats,
    }


def update_batches() -> dict:
    """Every joint-space law (Drake's IDC, ``drake_idc``, the reference of every section), the
    operational-space laws on the planar arm and the full-parameter laws at 77 parameters."""
    batches = {
        name: UpdateBatch(joint_space_run(name, 1e-3).make_controller(), fix_joint_inputs(7)) for name in CONTROLLERS
    }
    task = dict(frame="planar3_tip", task_rows=(0, 1), kz=2.0, knu=4.0)
    batches["aosc_planar3"] = UpdateBatch(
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
    )
    batches["osc_planar3"] = UpdateBatch(
        OperationalSpaceController(arms.make_control_plant("planar3"), **task), fix_task_inputs
    )
    for name in FULL_PARAMETER_CONTROLLERS:
        batches[f"{name}_77"] = UpdateBatch(full_parameter_run(name).make_controller(), fix_joint_inputs(7))
    for rule in ("gradient", "natural"):
        batches[f"task_space_{rule}_77"] = UpdateBatch(task_space_law(rule), fix_lbr_task_inputs)
    return batches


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


def scaling_batches(sizes) -> dict:
    """ACPP's update on n-link chains and ``CalcMassMatrix`` of the same plant, each on its own context at a
    fresh state (``CalcMassMatrix`` would otherwise find the position kinematics cached)."""
    batches = {}
    with tempfile.TemporaryDirectory() as folder:  # read when the plants are made
        for n in sizes:
            path = Path(folder) / f"chain{n}.urdf"
            path.write_text(chain_urdf(n))
            run = joint_space_run("acpp", 1e-3, model=str(path), n=n)
            batches[("acpp", n)] = UpdateBatch(run.make_controller(), fix_joint_inputs(n))
            batches[("mass_matrix", n)] = MassMatrixBatch(arms.make_control_plant(path))
    return batches


class MassMatrixBatch:
    """``calls`` ``CalcMassMatrix`` calls, each on its own context, whose positions :meth:`prepare` sets anew
    (uniform in [-1, 1]) before each repeat, outside the timed region."""

    def __init__(self, plant, calls: int = CALLS, seed: int = 0):
        self.plant, self.calls = plant, calls
        self.contexts = [plant.CreateDefaultContext() for _ in range(calls)]
        self.rng = np.random.default_rng(seed)

    def prepare(self) -> None:
        positions = self.rng.uniform(-1, 1, (self.calls, self.plant.num_positions()))
        for context, q in zip(self.contexts, positions):  # the first ``calls`` contexts
            self.plant.SetPositions(context, q)

    def run(self) -> None:
        calculate = self.plant.CalcMassMatrix
        for context in self.contexts[: self.calls]:
            calculate(context)


class _NoOpController(JointSpaceController):
    """Reads its three ports and writes a zero torque: the cost of any Python discrete update."""

    def _control(self, context, u):
        return np.zeros(self._n), []


def floor_batches() -> dict:
    """The Python floor (a no-op discrete update) and ACPP's five Drake calls alone (``polarised_terms`` at a
    fresh state each call)."""
    terms = RigidBodyTerms(arms.make_control_plant("lbr4p"))
    return {
        "python_update": UpdateBatch(_NoOpController(arms.make_control_plant("lbr4p"), 1e-3), fix_joint_inputs(7)),
        "acpp_drake_calls": CallBatch(
            terms.polarised_terms, lambda rng: (rng.uniform(-1, 1, 14), *rng.uniform(-1, 1, (2, 7))), seed=1
        ),
    }


def floor_figures(timings: dict, drake_update: Timing, loop: dict) -> dict:
    """The floor's figures [us] and the budget of a 1.2x closed loop from this run's Drake IDC loop (section 1)."""
    step_us = loop["wall_s"]["drake_idc"] / loop["steps"] * 1e6
    return {
        "python_update_us": timings["python_update"].median,
        "acpp_drake_calls_us": timings["acpp_drake_calls"].median,
        "drake_idc_loop_step_us": step_us,
        "drake_update_us": drake_update.median,
        "budget_1.2x_us": drake_update.median + 0.2 * step_us,
    }


def natural_update_part_batches(backend: str = "drake") -> dict:
    """The natural full-parameter update at 7 DoF (every body and the rotors) and its two largest parts, each
    called alone at fresh arguments: the regressor's wrench maps and the 7 pseudo-inertia steps (at the
    gradient ``K^T (J s)`` of a fresh state, formed outside the timed region)."""
    run = full_parameter_run("slotine_li_natural", backend)
    controller = run.make_controller()
    compiled = backend == "numba"
    regressor, period = controller.regressor, controller.period
    step = period * np.full(regressor.num_bodies, run.parameter_gain)  # gamma_i T of every body (all are adapted)
    pi = regressor.parameters().reshape(-1, 10)

    def kinematics_arguments(rng):
        return rng.uniform(-1, 1, 14), *rng.uniform(-1, 1, (2, 7))

    def step_arguments(rng):
        state, velocity, acceleration = kinematics_arguments(rng)
        J, K = regressor.wrench_maps_at(state, velocity, acceleration)
        gradient = np.matmul((J @ rng.uniform(-1, 1, 7))[:, None, :], K)[:, 0, :]
        return pi, gradient, step, controller.max_step, compiled

    return {
        "update": UpdateBatch(controller, fix_joint_inputs(7)),
        "wrench_maps": CallBatch(regressor.wrench_maps_at, kinematics_arguments, seed=2),
        "pseudo_inertia_steps": CallBatch(natural_parameter_step, step_arguments, seed=3),
    }


def per_call_figures() -> dict:
    """Every per-call figure of sections 2, 3, 5, 6 and 7, measured together (:func:`measure`): the section's
    name -> ``{batch: Timing}``; Drake's IDC update (``update`` / ``drake_idc``) is the reference of them all."""
    sections = {
        "update": update_batches(),
        "scaling": scaling_batches(SIZES),
        "floor": floor_batches(),
        **{f"natural_update_parts_{backend}": natural_update_part_batches(backend) for backend in BACKENDS},
        "full_parameter_update": full_parameter_update_batches(),
    }
    timings = measure(
        {(section, name): batch for section, batches in sections.items() for name, batch in batches.items()},
        reference=("update", "drake_idc"),
    )
    return {section: {name: timings[section, name] for name in batches} for section, batches in sections.items()}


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


def print_timings(title: str, timings: dict, label=str) -> None:
    """One section's per-call figures: median, interquartile range and range across the repeats [us per call],
    and the ratio over Drake's IDC update measured in the same rounds (:class:`Timing`)."""
    print(f"\n{title}")
    print(f"   {'':28s} {'median':>8s}  {'IQR':>15s}  {'min-max':>17s}  {'x IDC':>6s}")
    for name, timing in timings.items():
        spread = f"{timing.q1:.2f}-{timing.q3:.2f}"
        extremes = f"{timing.min:.2f}-{timing.max:.2f}"
        print(
            f"   {label(name):28s} {timing.median:8.2f}  {spread:>15s}  {extremes:>17s}  {timing.over_reference:6.2f}"
        )


def load_average() -> list[float]:
    """The 1, 5 and 15 min load averages: how busy the machine was (2 cores: above 1 another process competes)."""
    return [round(x, 2) for x in os.getloadavg()]


def processor() -> str:
    """The CPU's model name (Linux), else what ``platform`` knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    parser.add_argument(
        "--quick",
        action="store_true",
        help="fewer closed-loop repeats, smoke experiments only; the per-call figures are measured as in the full run",
    )
    parser.add_argument(
        "--programs", nargs="+", choices=SMOKE_RUNS, help="section 4: time only these programs (default: every one)"
    )
    arguments = parser.parse_args(argv)
    quick = arguments.quick
    machine = {
        "processor": processor(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "drake": version("drake"),
        "load_average_at_start": load_average(),
    }
    print(
        f"machine: {machine['processor']}, {machine['cpus']} CPUs, {platform.python_implementation()} {machine['python']}, "
        f"drake {machine['drake']}, load average {' '.join(map(str, machine['load_average_at_start']))}"
    )
    loop = closed_loop(CLOSED_LOOP_S, 3 if quick else 9)
    print(
        f"\n1. closed loop, LBR4+, 1 kHz, {CLOSED_LOOP_S:g} s, median wall time [s] of {loop['repeats']} interleaved runs "
        "and ratio over Drake's InverseDynamicsController"
    )
    for name in CONTROLLERS:
        print(f"   {name:10s} {loop['wall_s'][name]:7.3f} s   x{loop['ratios'][f'{name}_over_drake_idc']:.2f}")
    for name in COMPILED:
        print(
            f"   compiled {name:10s} {loop['compiled_wall_s'][name]:7.3f} s   x{loop['compiled_over_drake_idc'][name]:.2f}"
        )
    load_before, start = load_average(), time.perf_counter()
    timings = per_call_figures()
    method = {
        "rounds": ROUNDS,
        "repeats_per_round": REPEATS_PER_ROUND,
        "most_calls_a_repeat": CALLS,
        "repeat_s": REPEAT_S,
        "warmup_repeats_a_round": WARMUP,
        "unit": "us per call",
        "wall_s": time.perf_counter() - start,
        "load_average_before": load_before,
        "load_average_after": load_average(),
    }
    print(
        f"\nper-call figures (sections 2, 3, 5, 6, 7), measured together in {method['wall_s']:.1f} s, load average "
        f"{' '.join(map(str, method['load_average_before']))} before, {' '.join(map(str, method['load_average_after']))} "
        f"after:\n   {ROUNDS} rounds, each running every batch in turn: {WARMUP} untimed and {REPEATS_PER_ROUND} timed "
        f"repeats of up to {CALLS} calls (as many as fit in {REPEAT_S * 1e3:g} ms), a fresh state each call;\n"
        f"   median, interquartile range and range over the {ROUNDS * REPEATS_PER_ROUND} repeats [us per call]; "
        "x IDC: the ratio over Drake's IDC update in the same rounds"
    )
    reference = timings["update"]["drake_idc"]
    costs = timings["update"]
    print_timings("2. per-step update cost [us]", costs)
    chains = timings["scaling"]
    print_timings(
        "3. scaling with n-link chains: ACPP update and CalcMassMatrix [us]",
        chains,
        label=lambda key: f"{key[0]} n={key[1]}",
    )
    rows = [
        {"n": n, "acpp_us": chains["acpp", n].median, "mass_matrix_us": chains["mass_matrix", n].median} for n in SIZES
    ]
    for row in rows:
        print(f"   n = {row['n']:2d}: ACPP / CalcMassMatrix {row['acpp_us'] / row['mass_matrix_us']:5.1f}")
    growth = rows[-1]["acpp_us"] / rows[0]["acpp_us"], rows[-1]["mass_matrix_us"] / rows[0]["mass_matrix_us"]
    print(
        f"   growth from n = {rows[0]['n']} to {rows[-1]['n']}: ACPP x{growth[0]:.2f}, CalcMassMatrix x{growth[1]:.2f}"
    )
    walls, smoke_walls = experiment_wall(quick, arguments.programs)
    if walls:
        print("\n4. experiment wall time [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in walls.items()))
    print("\n4. smoke runs (--smoke), wall time [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in smoke_walls.items()))
    limits = floor_figures(timings["floor"], reference, loop)
    print_timings("5. floor [us]", {**timings["floor"], "drake_update": reference})
    print(
        f"   Drake IDC loop step {limits['drake_idc_loop_step_us']:.1f} us (section 1), "
        f"budget of a 1.2x loop {limits['budget_1.2x_us']:.1f} us"
    )
    parts = {}
    for backend in BACKENDS:
        part = timings[f"natural_update_parts_{backend}"]
        print_timings(f"6. natural full-parameter update at 7 DoF and its parts alone [us], {backend}", part)
        parts[backend] = {f"{name}_us": timing.median for name, timing in part.items()}
    default = default_backend()
    update_timings = timings["full_parameter_update"]
    print_timings(f"7. full-parameter update [us] by backend (default: {default})", update_timings)
    updates = {
        **{
            name: update_timings[f"{name}_{default}"].median
            for name in ("natural", "gradient", "task_space_natural", "natural_bounded")
        },
        "default_backend": default,
        **{name: timing.median for name, timing in update_timings.items()},
    }
    natural_loop = natural_closed_loop(CLOSED_LOOP_S, 3 if quick else 5)
    print(
        f"   natural full-parameter law, closed loop at 1 kHz, {CLOSED_LOOP_S:g} s, median of {natural_loop['repeats']}: "
        f"{natural_loop['wall_s']['slotine_li_natural']:.2f} s, x{natural_loop['natural_full_parameter_over_drake_idc']:.2f} "
        f"Drake's IDC ({natural_loop['wall_s']['drake_idc']:.2f} s)"
    )
    machine["load_average_at_end"] = load_average()
    print(f"\nload average at the end: {' '.join(map(str, machine['load_average_at_end']))}")
    if arguments.json:
        figures = {
            **loop["ratios"],
            "compiled_over_drake_idc": loop["compiled_over_drake_idc"],
            "closed_loop_wall_s": loop["wall_s"],
            "compiled_closed_loop_wall_s": loop["compiled_wall_s"],
            "update_us": {name: timing.median for name, timing in costs.items()},
            "scaling": rows,
            **({"experiment_wall_s": walls} if walls else {}),
            "smoke_wall_s": smoke_walls,
            "floor": limits,
            "natural_update_parts": parts,
            "full_parameter_update_us": updates,
            "natural_full_parameter_over_drake_idc": natural_loop["natural_full_parameter_over_drake_idc"],
            "natural_full_parameter_closed_loop_wall_s": natural_loop["wall_s"],
            "per_call_timings": {
                "method": method,
                **{
                    section: {
                        "_".join(map(str, name)) if isinstance(name, tuple) else name: dataclasses.asdict(timing)
                        for name, timing in batches.items()
                    }
                    for section, batches in timings.items()
                },
            },
            "quick": quick,
            "machine": machine,
        }
        arguments.json.write_text(json.dumps(figures, indent=2) + "\n")


if __name__ == "__main__":
    main()
