"""The compiled backend of :class:`~acpp_drake.inertial.InertialRegressor` (numba): the wrench maps of the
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
:meth:`~acpp_drake.inertial.InertialRegressor.wrench_maps_at`, polarised the same way.

Compilation: ``cache=True`` (numba's on-disk cache, next to this file or in ``NUMBA_CACHE_DIR``), so a
process pays it once per machine, a few seconds; :func:`warm_up` compiles it ahead of a study's runs.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, PrismaticJoint, RevoluteJoint, WeldJoint

try:
    import numba
except ImportError:  # the optional extra is not installed: InertialRegressor falls back to Drake
    numba = None

WELD, REVOLUTE, PRISMATIC = 0, 1, 2


class UnsupportedTree(ValueError):
    """The plant has a joint (or a structure) this backend does not model; the message says which."""


def available() -> bool:
    """Whether numba is importable (the ``fast`` extra)."""
    return numba is not None


def _pose(transform) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(transform.rotation().matrix(), dtype=float), np.asarray(transform.translation(), dtype=float)


def tree_of(plant: MultibodyPlant, bodies) -> dict:
    """The arrays the kernel reads: every joint in parent-before-child order with its type, parent and child
    slots, velocity index, fixed poses ``X_PF`` and ``X_MC`` (weld: ``X_PF X_FM X_MC``) and axis; ``bodies``
    (the regressor's, in its order) as slots. Raises :class:`UnsupportedTree` naming what it cannot model."""
    world = int(plant.world_body().index())
    parent_joint = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        child = int(joint.child_body().index())
        if child in parent_joint:
            raise UnsupportedTree(f"body {joint.child_body().name()!r} has two parent joints (a loop)")
        if not isinstance(joint, (RevoluteJoint, PrismaticJoint, WeldJoint)):
            raise UnsupportedTree(f"joint {joint.name()!r} is a {joint.type_name()} joint (the compiled backend models revolute, prismatic and weld joints)")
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
    return dict(kind=kind, parent=parent, velocity=velocity, R_PF=R_PF, p_PF=p_PF, R_MC=R_MC, p_MC=p_MC, axis=axis, bodies=body_slots)


def _rotation(k, angle):
    """Rodrigues: the rotation by ``angle`` about the unit vector ``k``."""
    c, s = np.cos(angle), np.sin(angle)
    x, y, z = k[0], k[1], k[2]
    t = 1.0 - c
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = c + x * x * t, x * y * t - z * s, x * z * t + y * s
    R[1, 0], R[1, 1], R[1, 2] = y * x * t + z * s, c + y * y * t, y * z * t - x * s
    R[2, 0], R[2, 1], R[2, 2] = z * x * t - y * s, z * y * t + x * s, c + z * z * t
    return R


def _cross(a, b):
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


def _mv(R, x):
    """``R x`` for a 3x3 ``R``."""
    out = np.empty(3)
    for i in range(3):
        out[i] = R[i, 0] * x[0] + R[i, 1] * x[1] + R[i, 2] * x[2]
    return out


def _mtv(R, x):
    """``R^T x`` for a 3x3 ``R``."""
    out = np.empty(3)
    for i in range(3):
        out[i] = R[0, i] * x[0] + R[1, i] * x[1] + R[2, i] * x[2]
    return out


def _mm(A, B):
    """``A B`` for 3x3 matrices."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
    return out


def _transform(R, p, m):
    """The motion vector ``m`` (in ``P``) in the coordinates of ``C``, where ``(R, p)`` is ``X_PC``."""
    out = np.empty(6)
    out[:3] = _mtv(R, m[:3])
    out[3:] = _mtv(R, m[3:] + _cross(m[:3], p))
    return out


def _wrench_maps(kind, parent, velocity, R_PF, p_PF, R_MC, p_MC, axis, bodies, gravity, wrench, q, v_plus, v_minus, a):
    """``(J (B, 6, n), K (B, 6, 10))`` of the regressor's bodies (:meth:`InertialRegressor.wrench_maps_at`)."""
    count, n = kind.size, q.size
    slots = count + 1
    R_W = np.zeros((slots, 3, 3))
    R_W[0] = np.eye(3)
    V = np.zeros((2, slots, 6))  # V+ and V-
    A = np.zeros((2, slots, 6))  # (v+, a) and (v-, 0)
    J = np.zeros((slots, 6, n))
    S = np.zeros(6)
    for k in range(count):
        c, P = k + 1, parent[k]
        if kind[k] == REVOLUTE:
            R_FM = _rotation(axis[k], q[velocity[k]])
            R = _mm(_mm(R_PF[k], R_FM), R_MC[k])
            p = p_PF[k] + _mv(R_PF[k], _mv(R_FM, p_MC[k]))
        elif kind[k] == PRISMATIC:
            R = _mm(R_PF[k], R_MC[k])
            p = p_PF[k] + _mv(R_PF[k], axis[k] * q[velocity[k]] + p_MC[k])
        else:
            R = _mm(R_PF[k], R_MC[k])
            p = p_PF[k] + _mv(R_PF[k], p_MC[k])
        R_W[c] = _mm(R_W[P], R)
        if kind[k] != WELD:
            k_C = _mtv(R_MC[k], axis[k])  # R_CM = R_MC^T
            if kind[k] == REVOLUTE:
                S[:3] = k_C
                S[3:] = _cross(-_mtv(R_MC[k], p_MC[k]), k_C)  # p_CM x k_C, p_CM = -R_CM p_MC
            else:
                S[:3] = 0.0
                S[3:] = k_C
        for column in range(n):
            J[c, :, column] = _transform(R, p, J[P, :, column])
        if kind[k] != WELD:
            J[c, :, velocity[k]] += S
        for side in range(2):
            V[side, c] = _transform(R, p, V[side, P])
            A[side, c] = _transform(R, p, A[side, P])
            if kind[k] != WELD:
                rate = (v_plus if side == 0 else v_minus)[velocity[k]]
                V[side, c] += S * rate
                if side == 0:
                    A[side, c] += S * a[velocity[k]]
                w, u = V[side, c, :3], V[side, c, 3:]
                A[side, c, :3] += _cross(w, S[:3]) * rate  # V x S qdot (motion cross product)
                A[side, c, 3:] += (_cross(u, S[:3]) + _cross(w, S[3:])) * rate
    B = bodies.size
    J_out = np.empty((B, 6, n))
    K = np.empty((B, 6, 10))
    z = np.empty(12)
    for i in range(B):
        c = bodies[i]
        J_out[i] = J[c]
        w_p, w_m = V[0, c, :3], V[1, c, :3]
        a_p = A[0, c, 3:] + _cross(w_p, V[0, c, 3:])  # classical accelerations of the body origin
        a_m = A[1, c, 3:] + _cross(w_m, V[1, c, 3:])
        z[:3] = A[0, c, :3] - A[1, c, :3]
        z[3:6] = a_p - a_m - _mtv(R_W[c], gravity)
        z[6], z[7], z[8] = w_p[0] * w_p[0] - w_m[0] * w_m[0], w_p[1] * w_p[1] - w_m[1] * w_m[1], w_p[2] * w_p[2] - w_m[2] * w_m[2]
        z[9], z[10], z[11] = w_p[0] * w_p[1] - w_m[0] * w_m[1], w_p[0] * w_p[2] - w_m[0] * w_m[2], w_p[1] * w_p[2] - w_m[1] * w_m[2]
        for e in range(60):
            total = 0.0
            for r in range(12):
                total += z[r] * wrench[r, e]
            K[i, e // 10, e % 10] = total
    return J_out, K


if numba is not None:
    _rotation = numba.njit(cache=True)(_rotation)
    _cross = numba.njit(cache=True)(_cross)
    _mv = numba.njit(cache=True)(_mv)
    _mtv = numba.njit(cache=True)(_mtv)
    _mm = numba.njit(cache=True)(_mm)
    _transform = numba.njit(cache=True)(_transform)
    _wrench_maps = numba.njit(cache=True)(_wrench_maps)


class WrenchMaps:
    """The compiled wrench maps of one plant's regressor bodies: ``maps(x, w, a) -> (J, K)``."""

    def __init__(self, plant: MultibodyPlant, bodies, gravity: np.ndarray, wrench: np.ndarray):
        if numba is None:
            raise UnsupportedTree("numba is not installed (pip install 'acpp-drake[fast]')")
        self._tree = tree_of(plant, bodies)
        self._gravity = np.ascontiguousarray(gravity, dtype=float)
        self._wrench = np.ascontiguousarray(wrench, dtype=float)
        self._n = plant.num_velocities()
        t = self._tree
        self._arguments = (t["kind"], t["parent"], t["velocity"], t["R_PF"], t["p_PF"], t["R_MC"], t["p_MC"], t["axis"], t["bodies"], self._gravity, self._wrench)

    def __call__(self, x: np.ndarray, w: np.ndarray, a: np.ndarray):
        n = self._n
        q, v = x[:n], x[n:]
        return _wrench_maps(*self._arguments, np.ascontiguousarray(q), 0.5 * (v + w), 0.5 * (v - w), np.ascontiguousarray(a, dtype=float))
