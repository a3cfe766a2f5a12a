"""The compiled backend of :class:`~acpp_drake.adaptation.regressor.InertialRegressor` (numba): the wrench maps of the
Slotine-Li regressor from a kinematic tree read once from Drake, for ``backend="numba"`` (and ``"auto"``).

Why a second kinematics. The Drake path costs ~100 us per wrench-map evaluation at 7 DoF, most of it in the
per-body pydrake calls and their conversions; the same numbers from a compiled recursion over the tree take a
few microseconds. Drake stays the reference: :func:`tree_of` reads every joint's frames and axis from the
finalized plant, the tests compare this backend with Drake's to 1e-12 on every shipped arm, the test arms
and random trees, and anything this recursion does not model falls back to Drake with a one-line notice.

What it models: a tree of revolute, prismatic and weld joints (each body's parent joint one of these, the
root welded to the world), with ``v = qdot``. For each body ``C`` with parent ``P``, joint frames ``F`` (on
``P``) and ``M`` (on ``C``), ``X_PC = X_PF X_FM(q) X_MC``; in body coordinates (angular part first, the
linear part the velocity of the body's origin, Featherstone's motion vectors)

    V_C = X_CP V_P + S_C qdot_j,      A_C = X_CP A_P + S_C qddot_j + V_C x S_C qdot_j,

with ``S_C`` the joint's motion subspace in ``C`` (revolute: ``[R_CM k; p_CM x R_CM k]``, prismatic:
``[0; R_CM k]``), ``J_C = X_CP J_P + S_C e_j`` the body Jacobian, and Drake's classical acceleration of
the body origin ``a = A_lin + w x v``. From these the per-body ``z = [alpha; a - g; O+ - O-]`` of
:meth:`~acpp_drake.adaptation.regressor.InertialRegressor.wrench_maps_at`, polarised the same way.

Also compiled, for the laws of :mod:`acpp_drake.controllers.inertial_adaptive`: the two products ``Y pi`` and
``Y^T s`` from the wrench maps (:func:`products`), the natural steps of the pseudo-inertias and of the rotor
inertias (:func:`natural_steps`, :func:`positive_steps`, called by :mod:`acpp_drake.adaptation` with
``compiled=True``), the divergence guard's bound check (:func:`within`), the pseudo-inertia projection
(:func:`project_parameters`) and the task point's ``x``, ``J`` and ``Jdot`` of the task-space law
(:class:`TaskPoint`, for :class:`~acpp_drake.adaptation.task_kinematics.TaskKinematics`).

Compilation: ``cache=True`` (numba's on-disk cache, next to this file or in ``NUMBA_CACHE_DIR``): the first
process on a machine compiles (a few seconds), every later one loads the cache (under a second).
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, PrismaticJoint, RevoluteJoint, WeldJoint

try:
    import numba
except ImportError:  # the optional extra is not installed: InertialRegressor falls back to Drake
    numba = None

__all__ = ["PRISMATIC", "REVOLUTE", "WELD", "TaskPoint", "UnsupportedTree", "WrenchMaps", "available", "tree_of"]

WELD, REVOLUTE, PRISMATIC = 0, 1, 2


class UnsupportedTree(ValueError):
    """The plant has a joint (or a structure) this backend does not model; the message says which."""


def available() -> bool:
    """Whether numba is importable (a core dependency; a user may still run without it)."""
    return numba is not None


def _pose(transform) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(transform.rotation().matrix(), dtype=float), np.asarray(transform.translation(), dtype=float)


def tree_of(plant: MultibodyPlant, bodies) -> dict:
    """The arrays the kernel reads: every joint in parent-before-child order with its type, parent and child
    slots, velocity index, fixed poses ``X_PF`` and ``X_MC`` (weld: ``X_PF X_FM X_MC``) and axis; ``bodies``
    (the regressor's, in its order) as slots. Raises :class:`UnsupportedTree` naming what it cannot model.

    Args:
        plant: the finalized plant.
        bodies: the regressor's bodies (Drake ``RigidBody`` objects of ``plant``), in its order.

    Returns:
        the arrays by name (``kind``, ``parent``, ``velocity``, ``R_PF``, ``p_PF``, ``R_MC``, ``p_MC``,
        ``axis``, ``bodies``).

    Raises:
        UnsupportedTree: for a loop, a joint other than revolute, prismatic or weld, a joint whose position
            and velocity indices differ, or a free (floating) body.
    """
    world = int(plant.world_body().index())
    parent_joint = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        child = int(joint.child_body().index())
        if child in parent_joint:
            raise UnsupportedTree(f"body {joint.child_body().name()!r} has two parent joints (a loop)")
        if not isinstance(joint, (RevoluteJoint, PrismaticJoint, WeldJoint)):
            raise UnsupportedTree(
                f"joint {joint.name()!r} is a {joint.type_name()} joint (the compiled backend models revolute, prismatic and weld joints)"
            )
        if joint.num_velocities() and joint.position_start() != joint.velocity_start():
            raise UnsupportedTree(f"joint {joint.name()!r}: its position and velocity indices differ")
        parent_joint[child] = joint
    for index in range(plant.num_bodies()):
        if index != world and index not in parent_joint:
            raise UnsupportedTree(f"body {plant.get_body(BodyIndex(index)).name()!r} is free (a floating base)")
    order, placed = [], {world}
    while len(order) < len(parent_joint):
        ready = [c for c, j in parent_joint.items() if c not in placed and int(j.parent_body().index()) in placed]
        for child in sorted(ready):
            order.append(parent_joint[child])
            placed.add(child)
    slot = {world: 0}
    for k, joint in enumerate(order):
        slot[int(joint.child_body().index())] = k + 1
    count = len(order)
    kind, parent, velocity = np.zeros(count, np.int64), np.zeros(count, np.int64), np.full(count, -1, np.int64)
    R_PF, p_PF = np.zeros((count, 3, 3)), np.zeros((count, 3))
    R_MC, p_MC = np.zeros((count, 3, 3)), np.zeros((count, 3))
    axis = np.zeros((count, 3))
    for k, joint in enumerate(order):
        parent[k] = slot[int(joint.parent_body().index())]
        X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
        X_MC = joint.frame_on_child().GetFixedPoseInBodyFrame().inverse()
        if isinstance(joint, WeldJoint):
            X_PF = X_PF.multiply(joint.X_FM())
            kind[k] = WELD
        elif isinstance(joint, RevoluteJoint):
            kind[k], axis[k], velocity[k] = REVOLUTE, joint.revolute_axis(), joint.velocity_start()
        else:
            kind[k], axis[k], velocity[k] = PRISMATIC, joint.translation_axis(), joint.velocity_start()
        R_PF[k], p_PF[k] = _pose(X_PF)
        R_MC[k], p_MC[k] = _pose(X_MC)
    body_slots = np.array([slot[int(body.index())] for body in bodies], np.int64)
    return dict(
        kind=kind,
        parent=parent,
        velocity=velocity,
        R_PF=R_PF,
        p_PF=p_PF,
        R_MC=R_MC,
        p_MC=p_MC,
        axis=axis,
        bodies=body_slots,
    )


def _pose_of(kind, R_PF, p_PF, R_MC, p_MC, axis, angle, R, p):
    """Writes ``X_PC = X_PF X_FM(q) X_MC`` into ``R`` (3x3) and ``p`` (3): revolute ``R_FM`` by Rodrigues'
    formula, prismatic ``p_FM = q k``, weld the identity (its ``X_FM`` is in ``X_PF``)."""
    F = np.empty((3, 3))
    t = np.zeros(3)
    if kind == REVOLUTE:
        c, s_ = np.cos(angle), np.sin(angle)
        x, y, z = axis[0], axis[1], axis[2]
        v = 1.0 - c
        G = np.empty((3, 3))
        G[0, 0], G[0, 1], G[0, 2] = c + x * x * v, x * y * v - z * s_, x * z * v + y * s_
        G[1, 0], G[1, 1], G[1, 2] = y * x * v + z * s_, c + y * y * v, y * z * v - x * s_
        G[2, 0], G[2, 1], G[2, 2] = z * x * v - y * s_, z * y * v + x * s_, c + z * z * v
        for i in range(3):
            for j in range(3):
                F[i, j] = R_PF[i, 0] * G[0, j] + R_PF[i, 1] * G[1, j] + R_PF[i, 2] * G[2, j]
        for i in range(3):
            t[i] = G[i, 0] * p_MC[0] + G[i, 1] * p_MC[1] + G[i, 2] * p_MC[2]
    else:
        for i in range(3):
            for j in range(3):
                F[i, j] = R_PF[i, j]
        for i in range(3):
            t[i] = p_MC[i] + (axis[i] * angle if kind == PRISMATIC else 0.0)
    for i in range(3):
        for j in range(3):
            R[i, j] = F[i, 0] * R_MC[0, j] + F[i, 1] * R_MC[1, j] + F[i, 2] * R_MC[2, j]
        p[i] = p_PF[i] + R_PF[i, 0] * t[0] + R_PF[i, 1] * t[1] + R_PF[i, 2] * t[2]


def _transform(R, p, m, out):
    """Writes the motion vector ``m`` (in ``P``) in the coordinates of ``C`` into ``out``, ``(R, p) = X_PC``:
    ``[R^T w; R^T (v + w x p)]``."""
    w0, w1, w2 = m[0], m[1], m[2]
    u0 = m[3] + w1 * p[2] - w2 * p[1]
    u1 = m[4] + w2 * p[0] - w0 * p[2]
    u2 = m[5] + w0 * p[1] - w1 * p[0]
    for i in range(3):
        out[i] = R[0, i] * w0 + R[1, i] * w1 + R[2, i] * w2
        out[3 + i] = R[0, i] * u0 + R[1, i] * u1 + R[2, i] * u2


def _motion_subspace(kind, R_MC, p_MC, axis, S):
    """Writes the motion subspace ``S`` (6) of a revolute or prismatic joint in its child body ``C``:
    revolute ``[k_C; p_CM x k_C]``, prismatic ``[0; k_C]``, with ``k_C = R_CM k = R_MC^T k`` and ``p_CM =
    -R_MC^T p_MC``."""
    for i in range(3):
        S[i] = R_MC[0, i] * axis[0] + R_MC[1, i] * axis[1] + R_MC[2, i] * axis[2]
    if kind == REVOLUTE:
        m0 = -(R_MC[0, 0] * p_MC[0] + R_MC[1, 0] * p_MC[1] + R_MC[2, 0] * p_MC[2])
        m1 = -(R_MC[0, 1] * p_MC[0] + R_MC[1, 1] * p_MC[1] + R_MC[2, 1] * p_MC[2])
        m2 = -(R_MC[0, 2] * p_MC[0] + R_MC[1, 2] * p_MC[1] + R_MC[2, 2] * p_MC[2])
        S[3], S[4], S[5] = m1 * S[2] - m2 * S[1], m2 * S[0] - m0 * S[2], m0 * S[1] - m1 * S[0]
    else:
        S[3], S[4], S[5] = S[0], S[1], S[2]
        S[0], S[1], S[2] = 0.0, 0.0, 0.0


def _child_jacobian(kind, R_MC, p_MC, axis, j, R, p, J_P, J_C, S):
    """Writes the body Jacobian ``J_C`` (6 x n, at ``Co`` in ``C``) of a joint's child from its parent's ``J_P``:
    ``X_CP J_P`` (``(R, p) = X_PC``) plus, but for a weld, the joint's motion subspace ``S`` (written too) in
    velocity column ``j``."""
    for column in range(J_P.shape[1]):
        _transform(R, p, J_P[:, column], J_C[:, column])
    if kind != WELD:
        _motion_subspace(kind, R_MC, p_MC, axis, S)
        for i in range(6):
            J_C[i, j] += S[i]


def _wrench_maps(
    kind, parent, velocity, R_PF, p_PF, R_MC, p_MC, axis, bodies, gravity, wrench, x, w, a, R_W, V, A, J, J_out, K
):
    """Writes ``J_out (B, 6, n)`` and ``K (B, 6, 10)`` of the regressor's bodies
    (:meth:`InertialRegressor.wrench_maps_at`) through the work arrays ``R_W``, ``V``, ``A``, ``J`` (slot 0
    the world: identity, zero)."""
    count, n = kind.size, w.size
    R, p, S, z = np.empty((3, 3)), np.empty(3), np.empty(6), np.empty(12)
    q, v_plus, v_minus = x[:n], 0.5 * (x[n:] + w), 0.5 * (x[n:] - w)
    for k in range(count):
        c, P, j = k + 1, parent[k], velocity[k]
        _pose_of(kind[k], R_PF[k], p_PF[k], R_MC[k], p_MC[k], axis[k], q[j] if j >= 0 else 0.0, R, p)
        for i in range(3):
            for l in range(3):
                R_W[c, i, l] = R_W[P, i, 0] * R[0, l] + R_W[P, i, 1] * R[1, l] + R_W[P, i, 2] * R[2, l]
        _child_jacobian(kind[k], R_MC[k], p_MC[k], axis[k], j, R, p, J[P], J[c], S)
        for side in range(2):
            _transform(R, p, V[side, P], V[side, c])
            _transform(R, p, A[side, P], A[side, c])
            if kind[k] != WELD:
                rate = v_plus[j] if side == 0 else v_minus[j]
                accel = a[j] if side == 0 else 0.0
                for i in range(6):
                    V[side, c, i] += S[i] * rate
                    A[side, c, i] += S[i] * accel
                w0, w1, w2 = V[side, c, 0], V[side, c, 1], V[side, c, 2]
                u0, u1, u2 = V[side, c, 3], V[side, c, 4], V[side, c, 5]
                # + V x S qdot (the motion cross product): [w x s_w; u x s_w + w x s_u]
                A[side, c, 0] += (w1 * S[2] - w2 * S[1]) * rate
                A[side, c, 1] += (w2 * S[0] - w0 * S[2]) * rate
                A[side, c, 2] += (w0 * S[1] - w1 * S[0]) * rate
                A[side, c, 3] += (u1 * S[2] - u2 * S[1] + w1 * S[5] - w2 * S[4]) * rate
                A[side, c, 4] += (u2 * S[0] - u0 * S[2] + w2 * S[3] - w0 * S[5]) * rate
                A[side, c, 5] += (u0 * S[1] - u1 * S[0] + w0 * S[4] - w1 * S[3]) * rate
    for b in range(bodies.size):
        c = bodies[b]
        for i in range(6):
            for column in range(n):
                J_out[b, i, column] = J[c, i, column]
        for i in range(12):
            z[i] = 0.0
        for side in range(2):
            sign = 1.0 if side == 0 else -1.0
            w0, w1, w2 = V[side, c, 0], V[side, c, 1], V[side, c, 2]
            u0, u1, u2 = V[side, c, 3], V[side, c, 4], V[side, c, 5]
            for i in range(6):
                z[i] += sign * A[side, c, i]
            z[3] += sign * (w1 * u2 - w2 * u1)  # classical acceleration of the origin: A_lin + w x v
            z[4] += sign * (w2 * u0 - w0 * u2)
            z[5] += sign * (w0 * u1 - w1 * u0)
            z[6] += sign * w0 * w0
            z[7] += sign * w1 * w1
            z[8] += sign * w2 * w2
            z[9] += sign * w0 * w1
            z[10] += sign * w0 * w2
            z[11] += sign * w1 * w2
        for i in range(3):
            z[3 + i] -= R_W[c, 0, i] * gravity[0] + R_W[c, 1, i] * gravity[1] + R_W[c, 2, i] * gravity[2]
        for e in range(60):
            total = 0.0
            for r in range(12):
                total += z[r] * wrench[r, e]
            K[b, e // 10, e % 10] = total


def _mass_matrices(kind, parent, velocity, R_PF, p_PF, R_MC, p_MC, axis, bodies, spatial, q, pi, J, M):
    """Writes ``M[s] = sum_b J_b^T Phi_b J_b`` (:meth:`InertialRegressor.mass_matrices`) at each row ``s`` of
    ``q`` ``(samples, n)`` with that row of ``pi`` ``(samples, 10 B)``: ``J_b`` the body Jacobian at ``Bo`` in
    ``B`` (as :func:`_wrench_maps` forms it, in the work array ``J``, slot 0 the world: zero) and ``Phi_b`` the
    spatial inertia about ``Bo`` in ``B``, its 36 entries ``pi_b spatial`` (``spatial`` ``(10, 36)``); ``M[s]``
    exactly symmetric."""
    count, n = kind.size, q.shape[1]
    R, p, S = np.empty((3, 3)), np.empty(3), np.empty(6)
    Phi, PhiJ = np.empty(36), np.empty((6, n))
    for s in range(q.shape[0]):
        for k in range(count):
            c, P, j = k + 1, parent[k], velocity[k]
            _pose_of(kind[k], R_PF[k], p_PF[k], R_MC[k], p_MC[k], axis[k], q[s, j] if j >= 0 else 0.0, R, p)
            _child_jacobian(kind[k], R_MC[k], p_MC[k], axis[k], j, R, p, J[P], J[c], S)
        for row in range(n):
            for column in range(n):
                M[s, row, column] = 0.0
        for b in range(bodies.size):
            c = bodies[b]
            for e in range(36):
                total = 0.0
                for r in range(10):
                    total += pi[s, 10 * b + r] * spatial[r, e]
                Phi[e] = total
            for i in range(6):
                for column in range(n):
                    total = 0.0
                    for l in range(6):
                        total += Phi[6 * i + l] * J[c, l, column]
                    PhiJ[i, column] = total
            for row in range(n):
                for column in range(row, n):  # the upper triangle; the lower one mirrors it below
                    total = 0.0
                    for i in range(6):
                        total += J[c, i, row] * PhiJ[i, column]
                    M[s, row, column] += total
        for row in range(n):
            for column in range(row):
                M[s, row, column] = M[s, column, row]


def _task_point(
    kind,
    parent,
    velocity,
    R_PF,
    p_PF,
    R_MC,
    p_MC,
    axis,
    q,
    v,
    slot,
    p_BF,
    rows,
    path,
    R_W,
    p_W,
    J,
    x_out,
    J_out,
    Jdot_out,
):
    """Writes the task point's ``x`` (rows ``rows`` of ``p_WF``), ``J`` and ``Jdot`` (``m x n``, along
    ``qdot = v``) for the point F fixed at ``p_BF`` in the body at ``slot``, through the work arrays ``R_W``,
    ``p_W`` and ``J`` (slot 0 the world: identity, zero): :meth:`acpp_drake.adaptation.task_kinematics.TaskKinematics.task_state`.

    The body Jacobian ``J_B`` as in :func:`_wrench_maps`; the point's world columns ``J_j = R_WB (J_B,lin e_j
    + J_B,ang e_j x p_BF)``, the joint axes ``z_j = R_WB J_B,ang e_j``, and along the path (base first)
    ``Jdot_j = omega_j x J_j + z_j x S_j`` with ``omega_j`` the sum of ``z_k v_k`` before j and ``S_j`` that
    of ``J_k v_k`` from j on (:meth:`~acpp_drake.adaptation.task_kinematics.TaskKinematics.jacobian_and_derivative`).
    """
    count, n = kind.size, v.size
    R, p, S = np.empty((3, 3)), np.empty(3), np.empty(6)
    for k in range(count):
        c, P, j = k + 1, parent[k], velocity[k]
        _pose_of(kind[k], R_PF[k], p_PF[k], R_MC[k], p_MC[k], axis[k], q[j] if j >= 0 else 0.0, R, p)
        for i in range(3):
            p_W[c, i] = p_W[P, i] + R_W[P, i, 0] * p[0] + R_W[P, i, 1] * p[1] + R_W[P, i, 2] * p[2]
            for l in range(3):
                R_W[c, i, l] = R_W[P, i, 0] * R[0, l] + R_W[P, i, 1] * R[1, l] + R_W[P, i, 2] * R[2, l]
        _child_jacobian(kind[k], R_MC[k], p_MC[k], axis[k], j, R, p, J[P], J[c], S)
    b = slot
    Z, Jp = np.empty((3, n)), np.empty((3, n))
    for column in range(n):
        w0, w1, w2 = J[b, 0, column], J[b, 1, column], J[b, 2, column]
        u0 = J[b, 3, column] + w1 * p_BF[2] - w2 * p_BF[1]  # v_Bo + w x p_BF
        u1 = J[b, 4, column] + w2 * p_BF[0] - w0 * p_BF[2]
        u2 = J[b, 5, column] + w0 * p_BF[1] - w1 * p_BF[0]
        for i in range(3):
            Z[i, column] = R_W[b, i, 0] * w0 + R_W[b, i, 1] * w1 + R_W[b, i, 2] * w2
            Jp[i, column] = R_W[b, i, 0] * u0 + R_W[b, i, 1] * u1 + R_W[b, i, 2] * u2
    Jdot = np.zeros((3, n))
    omega, tail = np.zeros(3), np.zeros(3)
    for e in range(path.size):  # tail = sum over the whole path of J_k v_k, then S_j = tail - (sum before j)
        j = path[e]
        for i in range(3):
            tail[i] += Jp[i, j] * v[j]
    for e in range(path.size):
        j = path[e]
        a0, a1, a2 = Jp[0, j], Jp[1, j], Jp[2, j]
        z0, z1, z2 = Z[0, j], Z[1, j], Z[2, j]
        Jdot[0, j] = omega[1] * a2 - omega[2] * a1 + z1 * tail[2] - z2 * tail[1]
        Jdot[1, j] = omega[2] * a0 - omega[0] * a2 + z2 * tail[0] - z0 * tail[2]
        Jdot[2, j] = omega[0] * a1 - omega[1] * a0 + z0 * tail[1] - z1 * tail[0]
        for i in range(3):
            omega[i] += Z[i, j] * v[j]
            tail[i] -= Jp[i, j] * v[j]
    for r in range(rows.size):
        i = rows[r]
        x_out[r] = p_W[b, i] + R_W[b, i, 0] * p_BF[0] + R_W[b, i, 1] * p_BF[1] + R_W[b, i, 2] * p_BF[2]
        for column in range(n):
            J_out[r, column] = Jp[i, column]
            Jdot_out[r, column] = Jdot[i, column]


class WrenchMaps:
    """The compiled wrench maps of one plant's regressor bodies: ``maps(x, w, a) -> (J, K)``.

    Args:
        plant: the finalized plant.
        bodies: the regressor's bodies, in its order (:func:`tree_of`).
        gravity: the world's gravity vector [m/s^2], ``(3,)``.
        wrench: the constant ``(12, 60)`` tensor ``T`` with ``K = z T``
            (:class:`~acpp_drake.adaptation.regressor.InertialRegressor`'s).

    Raises:
        UnsupportedTree: if numba is not installed, or as :func:`tree_of`.
    """

    def __init__(self, plant: MultibodyPlant, bodies, gravity: np.ndarray, wrench: np.ndarray):
        if numba is None:
            raise UnsupportedTree("numba is not installed (a core dependency: pip install numba)")
        self._tree = tree_of(plant, bodies)
        self._gravity = np.ascontiguousarray(gravity, dtype=float)
        self._wrench = np.ascontiguousarray(wrench, dtype=float)
        self._n = plant.num_velocities()
        t = self._tree
        self._arguments = (
            t["kind"],
            t["parent"],
            t["velocity"],
            t["R_PF"],
            t["p_PF"],
            t["R_MC"],
            t["p_MC"],
            t["axis"],
            t["bodies"],
            self._gravity,
            self._wrench,
        )
        slots = t["kind"].size + 1
        R_W = np.zeros((slots, 3, 3))
        R_W[0] = np.eye(3)
        self._work = (R_W, np.zeros((2, slots, 6)), np.zeros((2, slots, 6)), np.zeros((slots, 6, self._n)))

    def __call__(self, x: np.ndarray, w: np.ndarray, a: np.ndarray):
        """``(J, K)`` at the state ``x = [q; v]``, reference velocity ``w`` and acceleration ``a`` (new arrays)."""
        count = self._tree["bodies"].size
        x, w, a = (np.ascontiguousarray(value, dtype=float) for value in (x, w, a))
        return self.into(x, w, a, np.empty((count, 6, self._n)), np.empty((count, 6, 10)))

    def into(self, x, w, a, J, K):
        """:meth:`__call__` writing into ``J`` and ``K`` (a law's own buffers); returns them. ``x``, ``w``, ``a``
        float arrays (numba compiles once more for another memory layout).

        Args:
            x: the state ``[q; v]``, ``(2 n,)``.
            w: the reference velocity ``qdot_r``, ``(n,)``.
            a: the reference acceleration ``qddot_r``, ``(n,)``.
            J: written with the body Jacobians, ``(B, 6, n)``.
            K: written with the wrench maps, ``(B, 6, 10)``.

        Returns:
            ``(J, K)``, the arrays given.
        """
        _wrench_maps(*self._arguments, x, w, a, *self._work, J, K)
        return J, K

    def mass_matrices(self, q: np.ndarray, pi: np.ndarray, spatial: np.ndarray) -> np.ndarray:
        """The mass matrices ``M(q_s, pi_s)`` of the regressor's bodies at every sample, in one compiled call.

        Args:
            q: the positions, ``(samples, n)``.
            pi: the parameters, ``(samples, 10 B)``.
            spatial: the ``(10, 36)`` map of a body's parameters to its spatial inertia about ``Bo`` in ``B``
                (row-major 6 x 6, angular first; :class:`~acpp_drake.adaptation.regressor.InertialRegressor`'s).

        Returns:
            ``M``, a new ``(samples, n, n)`` array.
        """
        q, pi = (np.ascontiguousarray(value, dtype=float) for value in (q, pi))
        M = np.empty((len(q), self._n, self._n))
        _mass_matrices(
            *self._arguments[:9], np.ascontiguousarray(spatial, dtype=float), q, pi, np.zeros_like(self._work[3]), M
        )
        return M


class TaskPoint:
    """The compiled task kinematics of :class:`~acpp_drake.adaptation.task_kinematics.TaskKinematics`: ``point(q, v) ->
    (x, J, Jdot)`` for the origin of ``frame``, rows ``rows`` of its world position.

    Args:
        plant: the finalized plant.
        frame: the task frame (a Frame of ``plant``).
        rows: the world coordinates that form ``x``.
        path: the velocity indices of the joints from the world to the frame's body, base first.

    Raises:
        UnsupportedTree: if numba is not installed, or as :func:`tree_of`.
    """

    def __init__(self, plant: MultibodyPlant, frame, rows, path):
        if numba is None:
            raise UnsupportedTree("numba is not installed (a core dependency: pip install numba)")
        t = tree_of(plant, [frame.body()])
        self._n = n = plant.num_velocities()
        slots = t["kind"].size + 1
        R_W = np.zeros((slots, 3, 3))
        R_W[0] = np.eye(3)
        p_BF = np.ascontiguousarray(frame.GetFixedPoseInBodyFrame().translation(), dtype=float)
        self._arguments = (t["kind"], t["parent"], t["velocity"], t["R_PF"], t["p_PF"], t["R_MC"], t["p_MC"], t["axis"])
        self._frame = (int(t["bodies"][0]), p_BF, np.array(rows, np.int64), np.array(path, np.int64))
        self._work = (R_W, np.zeros((slots, 3)), np.zeros((slots, 6, n)))

    def __call__(self, q: np.ndarray, v: np.ndarray):
        """``(x, J, Jdot)`` at positions ``q`` and velocities ``v`` (float arrays; new arrays returned)."""
        m = self._frame[2].size
        x, J, Jdot = np.empty(m), np.empty((m, self._n)), np.empty((m, self._n))
        _task_point(*self._arguments, q, v, *self._frame, *self._work, x, J, Jdot)
        return x, J, Jdot


if numba is not None:  # compiled on first call, then read from numba's on-disk cache
    _pose_of = numba.njit(cache=True)(_pose_of)
    _transform = numba.njit(cache=True)(_transform)
    _motion_subspace = numba.njit(cache=True)(_motion_subspace)
    _child_jacobian = numba.njit(cache=True)(_child_jacobian)
    _wrench_maps = numba.njit(cache=True)(_wrench_maps)
    _mass_matrices = numba.njit(cache=True)(_mass_matrices)
    _task_point = numba.njit(cache=True)(_task_point)
