"""Every joint-space law of the library as a Diagram of Drake's C++ systems: no Python per sample, and the
whole closed loop converts to ``AutoDiffXd`` and ``Expression`` (:mod:`acpp_drake.analysis.stability` uses that).

:func:`compile_controller` reads a built Python controller (the readable reference) and wires the same law
from Drake primitives, with the controller's own gains, control plant and the matrices it applies to its
stacked inputs ``u = [q; v; q_d; v_d; qddot_d]`` (so each law's linear algebra is written once):

- IDFL (3)-(4): ``MatrixGain`` (``a_q``) -> ``InverseDynamics`` (``M a_q + C qdot + g``) -> ``ZeroOrderHold``.
- PD (5): ``MatrixGain`` (``qddot_d`` and the feedback) -> ``InverseDynamics`` + ``Adder`` -> ``ZeroOrderHold``.
  Both put a ``MatrixGain`` (``actuator_order``) before the hold when the plant's actuators are not in joint
  order.
- The adaptive law (9) with every projection: one ``MatrixGain`` forms the inputs of one ``InverseDynamics``
  of a *doubled* plant (two copies of the control plant, gravity off in the second) whose output is
  ``ID(qddot_r, (v + qdot_r)/2) + g`` and ``C((v - qdot_r)/2) (v - qdot_r)/2``, so their difference is
  ``M qddot_r + C(q, v) qdot_r + g`` (the polarisation of :mod:`acpp_drake.arms.dynamics`, ERRATA A2). A
  ``SymbolicVectorSystem`` computes only the nonlinear part, ``qddot_r a_hat`` (elementwise) and the next
  ``a_hat``, from ``[qddot_r; -L_m s; a_hat]``; a discrete ``AffineSystem`` register ``[tau; a_hat]`` (period
  T, ``x+ = B input``, no algebraic loop) adds the linear rest as its ``B``. The register holds ``a_hat``
  itself, so the positive projection's "exactly beta" survives (a deviation from ``a_hat[0]`` would round
  it), and feeds it back to the symbolic system. The positive projection is a nested ``if_then_else`` of
  single conditions (an AND is not differentiable under AutoDiff); the box is ``min``/``max``; the natural
  step ``a exp(.)``.

In every law one ``Selector`` (named ``signals``, :func:`_add_signals`) does every concatenation and split:
it stacks the inputs into ``u``, splits the ``MatrixGain``'s output among its readers and, in the adaptive
law, forms the update's and the register's inputs and splits the register into the two outputs. Each of its
outputs depends only on the inputs it selects from, so it closes no algebraic loop. In the adaptive law it
replaces two ``Multiplexer`` and two ``Demultiplexer`` systems (eight systems -> five), and that matters: in
a closed loop, every system that depends on the plant's state costs ~1-2 us per sample at 1 kHz just by
existing (its cache entries are invalidated at every integration stage), measured by adding one that
nothing reads; the compiled ACPP has four such systems (``signals``, ``linear_maps``, the doubled
``InverseDynamics``, the update) and the register.

Sampling semantics are those of :class:`~acpp_drake.controllers.SampledController`: the update at
``t_k`` reads the inputs at ``t_k``, the torque acts over ``[t_k, t_k+1)``, zero before ``t_0``. Differences
from the Python laws: Drake's C++ systems have no optional inputs, so ``desired_acceleration`` must be
connected (``build_joint_space_loop`` does), or compile with ``has_desired_acceleration=False`` (no such port,
zero; Drake's ``InverseDynamicsController`` has the same flag); a non-finite input is not reported at its
sample (``simulate``'s divergence check still stops the run).
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, FixedOffsetFrame, PrismaticJoint, RevoluteJoint, WeldJoint
from pydrake.symbolic import Expression, Variable, if_then_else
from pydrake.symbolic import exp as symbolic_exp
from pydrake.symbolic import max as symbolic_max
from pydrake.symbolic import min as symbolic_min
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import Diagram, DiagramBuilder, System
from pydrake.systems.primitives import (
    Adder,
    AffineSystem,
    MatrixGain,
    Selector,
    SelectorParams,
    SymbolicVectorSystem,
    ZeroOrderHold,
)

from acpp_drake.adaptation import kernels, step_kernels
from acpp_drake.controllers._base import torque_runaway_message
from acpp_drake.controllers.acpp import AdaptiveActuatorInertiaController
from acpp_drake.controllers.idfl import IDFLController
from acpp_drake.controllers.joint_pd import PDController

__all__ = ["COMPILABLE", "CompiledController", "compile_controller"]

COMPILABLE = (IDFLController, PDController, AdaptiveActuatorInertiaController)


class CompiledController(Diagram):
    """A law of the library as a Diagram of Drake's C++ systems (see :func:`compile_controller`).

    .. pydrake_system::

        name: CompiledController
        input_ports:
        - estimated_state
        - desired_state
        - desired_acceleration (unless compiled without it)
        output_ports:
        - actuation
        - actuator_inertia_estimate (the adaptive law)

    Keeps its plants referenced (Drake's ``InverseDynamics`` does not keep its plant alive). ``period``,
    ``source`` (the Python controller it was compiled from) and, for the adaptive law, ``initial_estimate``
    (``a_hat[0]``, the register's default) are attributes.

    Args:
        source: the Python law to compile: an :class:`~acpp_drake.controllers.IDFLController`,
            :class:`~acpp_drake.controllers.PDController` or
            :class:`~acpp_drake.controllers.AdaptiveActuatorInertiaController`.
        has_desired_acceleration: whether the Diagram has a ``desired_acceleration`` input (False: the law
            reads zero there).

    Raises:
        TypeError: if ``source`` is none of these laws.
        ValueError: for the adaptive law, if its control plant has more positions than velocities or a joint
            other than revolute, prismatic or weld.
    """

    def __init__(self, source: System, has_desired_acceleration: bool):
        if not isinstance(source, COMPILABLE):
            raise TypeError(
                f"source: expected one of {[law.__name__ for law in COMPILABLE]}, got {type(source).__name__}"
            )
        super().__init__()
        self.period = source.period
        self.source = source
        self.initial_estimate = None
        self._plants = [source.control_plant]
        builder = DiagramBuilder()
        n = source.control_plant.num_velocities()
        # The compiled Diagram's inputs, stacked as u = [q; v; q_d; v_d; qddot_d] (without qddot_d when there is
        # no such port: the matrices lose its columns, the law reads zero there).
        self._inputs = {"estimated_state": 2 * n, "desired_state": 2 * n}
        if has_desired_acceleration:
            self._inputs["desired_acceleration"] = n
        if isinstance(source, AdaptiveActuatorInertiaController):
            self._adaptive(builder, source, n)
        else:
            self._model_based(builder, source, n)
        builder.BuildInto(self)
        self.set_name(f"compiled_{source.get_name()}")

    def _model_based(self, builder, source, n) -> None:
        plant, to_actuation = _without_damping(source.control_plant), source.to_actuation
        self._plants.append(plant)
        dynamics = builder.AddNamedSystem(
            "inverse_dynamics", InverseDynamics(plant, InverseDynamics.InverseDynamicsMode.kInverseDynamics)
        )
        stacked = self._stacked()
        if isinstance(source, IDFLController):  # u = ID(q, v, a_q), a_q = qddot_d - K_v qtilde_dot - K_p qtilde (4)
            outer = builder.AddNamedSystem("outer_loop", MatrixGain(self._on_u(source.outer_loop)))
            _add_signals(builder, self._exported(), {"stacked": (stacked, outer.get_input_port())})
            builder.Connect(outer.get_output_port(), dynamics.get_input_port_desired_acceleration())
            torque = dynamics.get_output_port_generalized_force()
        else:  # PD (5) with the feedforward: ID(q, v, qddot_d) - K_p qtilde - K_v qtilde_dot
            maps = builder.AddNamedSystem(
                "linear_maps",
                MatrixGain(self._on_u(np.vstack([source.input_map(0.0, 0.0, 0.0, 0.0, 1.0), source.feedback]))),
            )
            total = builder.AddNamedSystem("sum", Adder(2, n))
            _add_signals(
                builder,
                {**self._exported(), "linear_maps": (2 * n, maps.get_output_port())},
                {
                    "stacked": (stacked, maps.get_input_port()),
                    "acceleration": ([("linear_maps", 0, n)], dynamics.get_input_port_desired_acceleration()),
                    "feedback": ([("linear_maps", n, 2 * n)], total.get_input_port(1)),
                },
            )
            builder.Connect(dynamics.get_output_port_generalized_force(), total.get_input_port(0))
            torque = total.get_output_port()
        builder.ConnectInput("estimated_state", dynamics.get_input_port_estimated_state())
        if to_actuation is not None:
            order = builder.AddNamedSystem("actuator_order", MatrixGain(to_actuation))
            builder.Connect(torque, order.get_input_port())
            torque = order.get_output_port()
        hold = self._held = builder.AddNamedSystem("zero_order_hold", ZeroOrderHold(source.period, n))
        builder.Connect(torque, hold.get_input_port())
        builder.ExportOutput(hold.get_output_port(), "actuation")

    def _adaptive(self, builder, source, n) -> None:
        doubled, position_map, velocity_map, force_map = _doubled_plant(source.control_plant)
        self._plants.append(doubled)
        L = self._on_u(source.linear_maps)  # rows: [q; (v + w)/2] (2n), (v - w)/2, qddot_r, feedback, -L_m s (n each)
        mean, half, qddot_r, feedback, minus_gamma_s = (
            L[: 2 * n],
            L[2 * n : 3 * n],
            L[3 * n : 4 * n],
            L[4 * n : 5 * n],
            L[5 * n :],
        )
        # The doubled plant's state [q1; q2; v1; v2] = [q; q; (v + w)/2; (v - w)/2], acceleration [qddot_r; 0].
        state = np.vstack([position_map @ np.vstack([mean[:n], mean[:n]]), velocity_map @ np.vstack([mean[n:], half])])
        acceleration = velocity_map @ np.vstack([qddot_r, np.zeros_like(qddot_r)])
        # One MatrixGain maps u to the doubled plant's inputs, the update's linear inputs [qddot_r; -L_m s] and
        # the feedback, in this order (9 n rows).
        maps = builder.AddNamedSystem(
            "linear_maps", MatrixGain(np.vstack([state, acceleration, qddot_r, minus_gamma_s, feedback]))
        )
        dynamics = builder.AddNamedSystem(
            "doubled_inverse_dynamics", InverseDynamics(doubled, InverseDynamics.InverseDynamicsMode.kInverseDynamics)
        )
        update = builder.AddNamedSystem("update", _adaptive_update(source, n))
        # The register [tau; a_hat] is a discrete AffineSystem: x+ = B [f; feedback; qddot_r a_hat; a_hat[k+1]]
        # with tau = F f + feedback + qddot_r a_hat (in actuator order), y = x, x(0) = [0; a_hat[0]].
        order = np.eye(n) if source.to_actuation is None else source.to_actuation
        B = np.zeros((2 * n, 5 * n))
        B[:n, : 2 * n] = order @ force_map
        B[:n, 2 * n : 3 * n] = B[:n, 3 * n : 4 * n] = order
        B[n:, 4 * n :] = np.eye(n)
        a0 = self.initial_estimate = source.GetOutputPort("actuator_inertia_estimate").Eval(
            source.CreateDefaultContext()
        )
        register = self._held = builder.AddNamedSystem(
            "register",
            AffineSystem(
                A=np.zeros((2 * n, 2 * n)),
                B=B,
                f0=np.zeros(2 * n),
                C=np.eye(2 * n),
                D=np.zeros((2 * n, 5 * n)),
                y0=np.zeros(2 * n),
                time_period=source.period,
            ),
        )
        register.configure_default_state(np.concatenate([np.zeros(n), a0]))  # a_hat itself: its projection is exact
        # The Selector of the module docstring: u for the MatrixGain, the split of its output, the update's
        # input [qddot_r; -L_m s; a_hat], the register's input and the two outputs.
        _add_signals(
            builder,
            {
                **self._exported(),
                "linear_maps": (9 * n, maps.get_output_port()),
                "inverse_dynamics": (2 * n, dynamics.get_output_port_generalized_force()),
                "update": (2 * n, update.get_output_port()),
                "register": (2 * n, register.get_output_port()),
            },
            {
                "stacked": (self._stacked(), maps.get_input_port()),
                "doubled_state": ([("linear_maps", 0, 4 * n)], dynamics.get_input_port_estimated_state()),
                "doubled_acceleration": (
                    [("linear_maps", 4 * n, 6 * n)],
                    dynamics.get_input_port_desired_acceleration(),
                ),
                "update_input": ([("linear_maps", 6 * n, 8 * n), ("register", n, 2 * n)], update.get_input_port()),
                "register_input": (
                    [("inverse_dynamics", 0, 2 * n), ("linear_maps", 8 * n, 9 * n), ("update", 0, 2 * n)],
                    register.get_input_port(),
                ),
                "actuation": ([("register", 0, n)], None),
                "actuator_inertia_estimate": ([("register", n, 2 * n)], None),
            },
        )

    def held_torque_guard(self, root_context):
        """The source law's torque guard (:class:`~acpp_drake.controllers.SampledController`: a torque
        non-finite or beyond :data:`~acpp_drake.controllers.DIVERGENCE_FACTOR` times its effort limit raises),
        which Drake's systems cannot raise, as a check of the torque this Diagram holds in ``root_context``:
        :func:`~acpp_drake.diagrams.simulate` calls it after every integration step, so it sees every held
        sample and fails the run with the Python law's message at the same sample.

        Args:
            root_context: the root context of the simulation holding this Diagram.

        Returns:
            a function of no arguments returning that message, or None while the held torque is within bounds.
        """
        source = self.source
        held = self._held.GetMyContextFromRoot(root_context)
        n, period, name = source.control_plant.num_velocities(), self.period, source.get_name()
        order = np.eye(n) if source.to_actuation is None else source.to_actuation
        limit = np.ascontiguousarray(order @ source.torque_limit)  # the bounds in actuator order, as the torque is held
        # A view of the held torque in the context's own storage, read at every step without a Drake call.
        torque = held.get_discrete_state_vector().get_value()[:n]
        within = (
            step_kernels.within
            if kernels.available()
            else (lambda values, limits, _: bool((np.abs(values) <= limits).all()))
        )

        def check():
            if within(torque, limit, 1):  # False for NaN too
                return None
            sample = period * (np.ceil(held.get_time() / period - 1e-9) - 1)  # the update that computed it
            return torque_runaway_message(name, sample, order.T @ torque, source.torque_limit)

        return check

    def _exported(self) -> dict:
        """The compiled Diagram's inputs, as :func:`_add_signals` takes them."""
        return {name: (size, None) for name, size in self._inputs.items()}

    def _stacked(self) -> list:
        """The pieces of ``u``, as :func:`_add_signals` takes them."""
        return [(name, 0, size) for name, size in self._inputs.items()]

    def _on_u(self, matrix: np.ndarray) -> np.ndarray:
        """A law's ``matrix`` acting on ``[q; v; q_d; v_d; qddot_d]``, as it acts on the stacked ``u``."""
        if "desired_acceleration" in self._inputs:
            return matrix
        n = matrix.shape[1] // 5
        return np.delete(matrix, np.s_[4 * n : 5 * n], axis=1)


def _add_signals(builder: DiagramBuilder, inputs: dict, outputs: dict) -> None:
    """Adds the ``Selector`` named ``signals`` that does every concatenation and split of a compiled law
    (module docstring). ``inputs``: name -> ``(size, source)``, the source an output port to connect, or
    ``None`` for an input of the compiled Diagram (exported under that name). ``outputs``: name ->
    ``(pieces, sink)``, the output the concatenation of the pieces ``(input name, start, stop)``, the sink an
    input port to connect, or ``None`` for an output of the compiled Diagram (exported under that name)."""
    index = {name: k for k, name in enumerate(inputs)}
    selections = {
        name: [
            SelectorParams.OutputSelection(input_port_index=index[piece], input_offset=i)
            for piece, start, stop in pieces
            for i in range(start, stop)
        ]
        for name, (pieces, _) in outputs.items()
    }
    signals = builder.AddNamedSystem(
        "signals",
        Selector(
            SelectorParams(
                inputs=[SelectorParams.InputPortParams(name=name, size=size) for name, (size, _) in inputs.items()],
                outputs=[
                    SelectorParams.OutputPortParams(name=name, selections=chosen) for name, chosen in selections.items()
                ],
            )
        ),
    )
    for name, (_, source) in inputs.items():
        if source is None:
            builder.ExportInput(signals.GetInputPort(name), name)
        else:
            builder.Connect(source, signals.GetInputPort(name))
    for name, (_, sink) in outputs.items():
        if sink is None:
            builder.ExportOutput(signals.GetOutputPort(name), name)
        else:
            builder.Connect(signals.GetOutputPort(name), sink)


def _adaptive_update(source: AdaptiveActuatorInertiaController, n: int) -> SymbolicVectorSystem:
    """The law's nonlinear part, ``[qddot_r a_hat; a_hat[k+1]]`` (elementwise) from ``[qddot_r; -L_m s;
    a_hat[k]]``; the register adds the linear rest. Only these ``3 n`` variables enter: Drake's
    ``SymbolicVectorSystem`` copies its whole variable environment at every evaluation, also for the time
    derivatives that a Diagram asks every subsystem for (measured in a 1 kHz loop with 3 derivative evaluations
    per sample: ~0.25 us per variable and sample; the earlier 42-variable form cost ~6 us more per sample).

    ``DoCalcTimeDerivatives`` demands a non-empty ``dynamics`` list, even for a system without state. So
    the system has no state and one constant dynamics expression, which writes nothing (there is no
    derivative to write): no continuous state is added to the loop (a dummy one would be integrated at
    every step and would block ``Linearize``), and the dynamics never evaluate the input."""
    qddot_r = np.array([Variable(f"qddot_r_{i}") for i in range(n)])
    minus_gamma_s = np.array([Variable(f"mgs_{i}") for i in range(n)])
    a_hat = np.array([Variable(f"a_{i}") for i in range(n)])
    products = [qr * a for qr, a in zip(qddot_r, a_hat)]  # diag(qddot_r) a_hat of eq (9)
    nu = [qr * g for qr, g in zip(qddot_r, minus_gamma_s)]  # eq (10)
    T, projection = source.period, source.projection
    nominal = [a + T * r for a, r in zip(a_hat, nu)]
    if projection == "none":
        a_next = nominal
    elif projection == "positive":  # (16)-(17), A7: at or below beta and pushed down -> exactly beta
        beta = source.beta
        a_next = [if_then_else(a <= beta, if_then_else(r <= 0.0, beta, x), x) for a, r, x in zip(a_hat, nu, nominal)]
    elif projection == "box":
        a_next = [symbolic_min(symbolic_max(x, source.beta), source.beta_max) for x in nominal]
    else:  # natural: a exp(T a nu / a0^2), exponent within +-max_step
        limit = source.max_step
        exponent = [T * scale * a * r for a, r, scale in zip(a_hat, nu, source.natural_scale)]
        a_next = [a * symbolic_exp(symbolic_min(symbolic_max(e, -limit), limit)) for a, e in zip(a_hat, exponent)]
    return SymbolicVectorSystem(
        state=[],
        input=np.concatenate([qddot_r, minus_gamma_s, a_hat]),
        dynamics=[Expression(0.0)],
        output=np.concatenate([products, a_next]),
    )


def _doubled_plant(plant: MultibodyPlant):
    """Two copies of ``plant`` in one finalized plant, gravity off in the second, and the maps between its
    ordering and the original's: ``(doubled, P, V, F)`` with ``q_doubled = P [q1; q2]``, ``v_doubled = V [v1;
    v2]`` and ``F f_doubled = f1 - f2`` (generalized forces, in the original's joint order)."""
    n = plant.num_velocities()
    if plant.num_positions() != n:
        raise ValueError("controller: compiling needs a plant with as many positions as velocities")
    doubled = MultibodyPlant(0.0)
    copies = [_copy_into(plant, doubled, f"copy_{k}") for k in range(2)]
    doubled.set_gravity_enabled(copies[1][0], False)
    doubled.Finalize()
    P, V = np.zeros((2 * n, 2 * n)), np.zeros((2 * n, 2 * n))
    F = np.zeros((n, 2 * n))
    for k, (_instance, joints) in enumerate(copies):
        for original, copy in joints:
            i, j = original.velocity_start(), doubled.get_joint(copy).velocity_start()
            P[doubled.get_joint(copy).position_start(), k * n + original.position_start()] = 1.0
            V[j, k * n + i] = 1.0
            F[i, j] = 1.0 if k == 0 else -1.0
    return doubled, P, V, F


def _without_damping(plant: MultibodyPlant) -> MultibodyPlant:
    """``plant`` itself, or, when a joint has damping, a finalized copy without it: Drake's ``InverseDynamics``
    adds the joint damping ``D v`` to ``M vdot + C v + g``, which the Python laws (``CalcInverseDynamics``)
    do not, so a compiled law on an arm with joint damping compensated it (on an arm with URDF damping, PD
    was stable in simulation where its compiled one-period map was not, and the reverse)."""
    moving = [
        plant.get_joint(index) for index in plant.GetJointIndices() if plant.get_joint(index).num_velocities() > 0
    ]
    damped = any(np.any(joint.default_damping_vector() != 0) for joint in moving)
    if not damped:
        return plant
    copy = MultibodyPlant(0.0)
    _, joints = _copy_into(plant, copy, "undamped")
    copy.Finalize()
    if any(copy.get_joint(index).velocity_start() != joint.velocity_start() for joint, index in joints):
        raise ValueError("controller: compiling an arm with joint damping needs its joints in velocity order")
    return copy


def _copy_into(plant: MultibodyPlant, target: MultibodyPlant, name: str):
    """Re-adds every body, joint and actuator of ``plant`` to ``target`` as model instance ``name``; returns
    ``(instance, [(original joint, copied joint index), ...])`` for the joints with velocities."""
    instance = target.AddModelInstance(name)
    bodies = {int(plant.world_body().index()): target.world_body()}
    for index in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(index))
        if int(body.index()) not in bodies:
            bodies[int(body.index())] = target.AddRigidBody(body.name(), instance, body.default_spatial_inertia())

    def frame(original):
        body = bodies[int(original.body().index())]
        X = original.GetFixedPoseInBodyFrame()
        if original.is_body_frame():
            return body.body_frame()
        return target.AddFrame(FixedOffsetFrame(f"{original.name()}_{name}", body.body_frame(), X))

    moving = []
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        parent, child = frame(joint.frame_on_parent()), frame(joint.frame_on_child())
        kind = joint.type_name()
        if kind == "revolute":
            copy = target.AddJoint(RevoluteJoint(joint.name(), parent, child, joint.revolute_axis(), 0.0))
        elif kind == "prismatic":
            copy = target.AddJoint(PrismaticJoint(joint.name(), parent, child, joint.translation_axis()))
        elif kind == "weld":
            copy = target.AddJoint(WeldJoint(joint.name(), parent, child, joint.X_FM()))
        else:
            raise ValueError(
                f"controller: its plant has a {kind!r} joint ({joint.name()!r}); compiling supports revolute, prismatic and weld joints"
            )
        if joint.num_velocities() > 0:
            moving.append((joint, copy.index()))
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        copied = target.AddJointActuator(actuator.name(), target.GetJointByName(actuator.joint().name(), instance))
        copied.set_default_rotor_inertia(actuator.default_rotor_inertia())
        copied.set_default_gear_ratio(actuator.default_gear_ratio())
    return instance, moving


def compile_controller(controller: System, *, has_desired_acceleration: bool = True) -> CompiledController:
    """The same law as ``controller`` (an :class:`~acpp_drake.controllers.IDFLController`,
    :class:`~acpp_drake.controllers.PDController` or :class:`~acpp_drake.controllers.AdaptiveActuatorInertiaController`
    with any projection) as a Diagram of Drake's C++ systems, with the same ports, names and sampling
    semantics (module docstring). Other laws raise ``TypeError``: the full-parameter and operational-space
    laws use numpy linear algebra (regressors, eigendecompositions) that Drake has no system for.

    Args:
        controller: the built Python law.
        has_desired_acceleration: whether the compiled Diagram has a ``desired_acceleration`` input (False: no
            such port, the law reads zero).

    Returns:
        the compiled law.

    Raises:
        TypeError: if ``controller`` is not one of the three laws above, or ``has_desired_acceleration`` is not
            a bool.
        ValueError: as :class:`CompiledController`.
    """
    if not isinstance(controller, COMPILABLE):
        names = ", ".join(kind.__name__ for kind in COMPILABLE)
        raise TypeError(f"controller: only {names} can be compiled, got {type(controller).__name__}")
    if not isinstance(has_desired_acceleration, bool):
        raise TypeError(f"has_desired_acceleration: expected a bool, got {type(has_desired_acceleration).__name__}")
    return CompiledController(controller, has_desired_acceleration)
