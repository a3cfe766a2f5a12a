"""The task point of a plant frame and its Jacobians (:class:`TaskKinematics`), with the small dense helpers
of one degree of redundancy: the generalised cross product of a Jacobian's rows, determinant and adjugate
(ERRATA B1, B2; used by :mod:`acpp_drake.adaptation` and the task-space law)."""

from __future__ import annotations

import functools
import numbers
from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, FrameIndex, JacobianWrtVariable

from acpp_drake import validation
from acpp_drake.adaptation import kernels
from acpp_drake.adaptation.backends import check_backend, compiled_backend

__all__ = [
    "TaskKinematics",
    "adjugate",
    "determinant",
    "generalized_cross_product",
    "posture_reaching",
    "probe_positions",
]

# --------------------------------------------------------------------------------------------------------
# Small dense helpers
# --------------------------------------------------------------------------------------------------------


@functools.cache
def _minor_columns(n: int) -> np.ndarray:
    """``(n, n-1)`` column indices: row ``i`` lists every column except ``i``."""
    return np.array([[j for j in range(n) if j != i] for i in range(n)], dtype=int).reshape(n, n - 1)


def generalized_cross_product(J: np.ndarray) -> np.ndarray:
    """The generalised cross product ``nv`` of the ``m`` rows of an ``m x (m+1)`` matrix (ERRATA B2).

    ``nv_i = (-1)^i det(J without column i)``, i.e. ``det([x^T; J]) = x . nv`` for every ``x``; hence
    ``J nv = 0`` and, by Cauchy-Binet, ``|nv|^2 = det(J J^T)``. For ``m = 2`` it is ``J[0] x J[1]``.

    Args:
        J: an ``(m, m + 1)`` matrix (a task Jacobian with one degree of redundancy).

    Returns:
        ``nv``, ``(m + 1,)``.

    Raises:
        ValueError: if ``J`` is not of shape ``(m, m + 1)``.
    """
    J = np.asarray(J, dtype=float)
    if J.ndim != 2 or J.shape[1] != J.shape[0] + 1:
        raise ValueError(f"J: expected an m x (m+1) matrix, got shape {J.shape}")
    m, n = J.shape
    if m == 1:
        return np.array([J[0, 1], -J[0, 0]])
    if m == 2:  # J[0] x J[1], written out in floats (np.cross is slow on tiny vectors)
        (a1, a2, a3), (b1, b2, b3) = J.tolist()
        return np.array([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1])
    minors = np.transpose(J[:, _minor_columns(n)], (1, 0, 2))  # (n, m, m)
    signs = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    return signs * np.linalg.det(minors)


_NEXT, _AFTER = np.array([1, 2, 0]), np.array([2, 0, 1])


def _cross_columns(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross products of the columns of two ``(3, k)`` arrays (``np.cross`` costs ~25 us in overhead)."""
    return a[_NEXT] * b[_AFTER] - a[_AFTER] * b[_NEXT]


def determinant(A: np.ndarray) -> float:
    """``det(A)``, written out for the 1x1 and 2x2 matrices of planar tasks (numpy is slow on those).

    Args:
        A: a square numpy array.

    Returns:
        the determinant.
    """
    if A.shape == (1, 1):
        return float(A[0, 0])
    if A.shape == (2, 2):
        return float(A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0])
    return float(np.linalg.det(A))


def adjugate(A: np.ndarray) -> np.ndarray:
    """The adjugate (transposed cofactor matrix) of a square matrix, defined also when it is singular.

    Args:
        A: a non-empty ``(m, m)`` matrix.

    Returns:
        ``adj(A)``, ``(m, m)`` (``A adj(A) = det(A) I``).

    Raises:
        ValueError: if ``A`` is not a non-empty square matrix.
    """
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0:
        raise ValueError(f"A: expected a non-empty square matrix, got shape {A.shape}")
    m = A.shape[0]
    if m == 1:
        return np.ones((1, 1))
    if m == 2:
        (a, b), (c, d) = A.tolist()
        return np.array([[d, -b], [-c, a]])
    keep = _minor_columns(m)
    minors = A[keep[:, None, :, None], keep[None, :, None, :]]  # (m, m, m-1, m-1): minor (i, j)
    cofactors = np.linalg.det(minors) * np.where(np.add.outer(np.arange(m), np.arange(m)) % 2 == 0, 1.0, -1.0)
    return cofactors.T


def probe_positions(plant: MultibodyPlant, count: int, seed: int) -> list[np.ndarray]:
    """``count`` random configurations inside the joint limits (``[-pi, pi]`` where a limit is infinite).

    Args:
        plant: the finalized plant whose limits bound the draws.
        count: how many configurations.
        seed: the seed of numpy's generator.

    Returns:
        ``count`` position vectors.
    """
    lower = np.maximum(plant.GetPositionLowerLimits(), -np.pi)
    upper = np.minimum(plant.GetPositionUpperLimits(), np.pi)
    degenerate = ~(upper > lower)
    lower[degenerate], upper[degenerate] = -np.pi, np.pi
    rng = np.random.default_rng(seed)
    return [rng.uniform(lower, upper) for _ in range(count)]


# --------------------------------------------------------------------------------------------------------
# a) Task kinematics
# --------------------------------------------------------------------------------------------------------


class TaskKinematics:
    """The task point ``x = S p_WF(q)``: the origin of a plant frame F, rows ``task_rows`` of its world position.

    ``x`` (eq 2's ``F(q)``), ``J = dx/dq`` (``m x n``, with respect to ``v``) and ``Jdot v`` (eq 3) are
    evaluated at whatever state the given context holds; the caller sets the state once per step.

    Args:
        plant: a finalized MultibodyPlant with as many positions as velocities.
        frame: the task frame F: its name or the Frame itself (of ``plant``).
        task_rows: the world coordinates of F's origin that form ``x`` (distinct, among 0, 1, 2).
        backend: :meth:`task_state`'s: ``"numba"`` compiled (:class:`~acpp_drake.adaptation.kernels.TaskPoint`, a tree of
            revolute, prismatic and weld joints; numba is a core dependency), ``"drake"`` Drake's calls, ``"auto"``
            the compiled one where it applies, else Drake's with a one-line
            :class:`~acpp_drake.adaptation.backends.BackendNotice`; :attr:`backend` says which one runs.

    Raises:
        TypeError: if ``plant`` is not a MultibodyPlant, ``frame`` neither a name nor a Frame, or ``task_rows``
            not a sequence of integers.
        ValueError: for an unknown ``backend`` or ``"numba"`` where it does not apply; if the plant is not
            finalized or has more positions than velocities, the frame is unknown
            or not of this plant, its path from the world passes a joint other than revolute, prismatic or
            weld, ``task_rows`` is empty, repeated or out of range, or the task Jacobian is rank deficient at
            every probed configuration.
    """

    def __init__(self, plant: MultibodyPlant, frame: str | Frame, task_rows: Sequence[int], backend: str = "auto"):
        check_backend(backend)
        self.plant = validation.finalized_plant(plant)
        self.frame = self._resolve_frame(plant, frame)
        self.task_rows = self._check_task_rows(task_rows)
        self.num_task = len(self.task_rows)
        self.num_velocities = plant.num_velocities()
        self._rows = np.array(self.task_rows, dtype=int)
        self._origin = np.zeros(3)
        self._world = plant.world_frame()
        self._path = self._kinematic_path(plant, self.frame)
        self._fast = compiled_backend(
            backend, "TaskKinematics", lambda: kernels.TaskPoint(plant, self.frame, self._rows, self._path)
        )
        self.backend = "drake" if self._fast is None else "numba"
        context = self._context = plant.CreateDefaultContext()  # the probes' here, task_state's on Drake's path
        ranks = []
        for q in probe_positions(plant, 3, 0):
            plant.SetPositions(context, q)
            ranks.append(int(np.linalg.matrix_rank(self.jacobian(context))))
        if max(ranks) < self.num_task:
            raise ValueError(
                f"task_rows: the task Jacobian has rank {max(ranks)} < m = {self.num_task} at every probed "
                "configuration: some task rows cannot be controlled"
            )

    @staticmethod
    def _resolve_frame(plant: MultibodyPlant, frame) -> Frame:
        if isinstance(frame, Frame):
            if frame.GetParentPlant() is not plant:
                raise ValueError(f"frame: {frame.name()!r} does not belong to this plant")
            return frame
        if not isinstance(frame, str):
            raise TypeError(f"frame: expected a frame name or a Frame, got {type(frame).__name__}")
        if not plant.HasFrameNamed(frame):
            names = sorted({plant.get_frame(FrameIndex(i)).name() for i in range(plant.num_frames())})
            raise ValueError(f"frame: the plant has no frame named {frame!r} (frames: {names})")
        return plant.GetFrameByName(frame)

    @staticmethod
    def _kinematic_path(plant: MultibodyPlant, frame: Frame) -> np.ndarray:
        """Velocity indices of the joints from the world to ``frame``'s body, base first (each revolute or
        prismatic; welds are skipped): the order :meth:`jacobian_and_derivative` sums along."""
        inbound = {
            int(plant.get_joint(index).child_body().index()): plant.get_joint(index)
            for index in plant.GetJointIndices()
        }
        path, body = [], frame.body()
        while int(body.index()) != int(plant.world_body().index()):
            joint = inbound[int(body.index())]
            if joint.type_name() not in ("revolute", "prismatic", "weld"):
                raise ValueError(
                    f"frame: the path to {frame.name()!r} passes a {joint.type_name()} joint ({joint.name()!r}); "
                    "only revolute, prismatic and weld joints are supported"
                )
            if joint.num_velocities():
                path.append(joint.velocity_start())
            body = joint.parent_body()
        return np.array(path[::-1], dtype=int)

    @staticmethod
    def _check_task_rows(task_rows) -> tuple[int, ...]:
        if isinstance(task_rows, (str, bytes)) or not isinstance(task_rows, Sequence):
            raise TypeError(f"task_rows: expected a sequence of world coordinates (0, 1, 2), got {task_rows!r}")
        rows = tuple(task_rows)
        if any(isinstance(row, bool) or not isinstance(row, numbers.Integral) for row in rows):
            raise TypeError(f"task_rows: every entry must be an integer, got {rows!r}")
        rows = tuple(int(row) for row in rows)
        if not rows or len(set(rows)) != len(rows) or any(row not in (0, 1, 2) for row in rows):
            raise ValueError(f"task_rows: expected distinct world coordinates among 0, 1, 2, got {rows!r}")
        return rows

    def position(self, context) -> np.ndarray:
        """``x = S p_WF`` [m].

        Args:
            context: a context of the plant, holding the positions.

        Returns:
            ``x``, ``(m,)`` [m].
        """
        p_WF = self.plant.CalcPointsPositions(context, self.frame, self._origin, self._world)
        return p_WF[self._rows, 0]

    def jacobian(self, context) -> np.ndarray:
        """``J`` (``m x n``): ``xdot = J v`` (eq 2).

        Args:
            context: a context of the plant, holding the positions.

        Returns:
            ``J``, ``(m, n)``.
        """
        Jv = self.plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, self.frame, self._origin, self._world, self._world
        )
        return Jv[self._rows]

    def jacobian_and_derivative(self, context, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(J, Jdot)`` (both ``m x n``) at the context's positions and the velocity ``v``, from one Drake call.

        ``Jdot = d/dt J(q)`` along ``qdot = v``. With ``z_j`` and ``J_j`` the angular and translational
        columns of joint j (world frame) on the path from the world to the task frame, ``omega_j`` the
        angular velocity of joint j's parent body (the sum of ``z_k v_k`` over the path's joints before j)
        and ``S_j`` the sum of ``J_k v_k`` over joint j and the joints after it,

            Jdot_j = omega_j x J_j + z_j x S_j,

        which is ``d/dt (z_j x (p - o_j))`` for a revolute joint (``zdot_j = omega_j x z_j``, ``pdot - odot_j
        = omega_j x (p - o_j) + S_j``, and the Jacobi identity) and ``d/dt z_j = omega_j x z_j`` for a
        prismatic one (``z_j = 0`` in the angular rows). Joints off the path have zero columns. The context's
        velocities are not read (``v`` is given), so a caller may pass any ``v``.

        Args:
            context: a context of the plant, holding the positions.
            v: the generalized velocities, ``(n,)``.

        Returns:
            ``(J, Jdot)``, each ``(m, n)``.
        """
        Js = self.plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, self.frame, self._origin, self._world, self._world
        )
        path = self._path
        z, Jp = Js[:3, path], Js[3:, path]
        spin = z * v[path]
        omega = np.cumsum(spin, axis=1) - spin  # the angular velocity of each joint's parent body
        S = np.cumsum((Jp * v[path])[:, ::-1], axis=1)[:, ::-1]  # sum over k >= j of J_k v_k
        Jdot = np.zeros((3, self.num_velocities))
        Jdot[:, path] = _cross_columns(omega, Jp) + _cross_columns(z, S)
        return Js[3:][self._rows], Jdot[self._rows]

    def task_state(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(x, J, Jdot)`` at positions ``q`` and velocities ``v``: :meth:`position` and
        :meth:`jacobian_and_derivative` in one call, compiled with ``backend`` ``"numba"`` (the same numbers to
        rounding), else on Drake's path in this object's own context.

        Args:
            q: the positions, ``(n,)``, a float array (not checked: the hot path).
            v: the velocities, ``(n,)``, a float array.

        Returns:
            ``x`` ``(m,)`` [m], ``J`` and ``Jdot`` ``(m, n)``.
        """
        if self._fast is not None:
            return self._fast(q, v)
        self.plant.SetPositions(self._context, q)
        return (self.position(self._context), *self.jacobian_and_derivative(self._context, v))

    def bias_acceleration(self, context) -> np.ndarray:
        """``Jdot v`` (``m``): ``xddot = J vdot + Jdot v`` (eq 3).

        Args:
            context: a context of the plant, holding the positions and velocities.

        Returns:
            ``Jdot v``, ``(m,)`` [m/s^2].
        """
        a = self.plant.CalcBiasTranslationalAcceleration(
            context, JacobianWrtVariable.kV, self.frame, self._origin, self._world, self._world
        )
        return a[self._rows, 0]


def posture_reaching(
    kinematics: TaskKinematics,
    target,
    seed,
    nullspace_gain: float = 0.1,
    iterations: int = 100,
    tolerance: float = 1e-12,
) -> np.ndarray:
    """A posture whose task point is ``target``, near ``seed``: Newton steps on the task with the seed as the
    null-space target, ``q += J^+ (x_target - x(q)) + nullspace_gain (1 - J^+ J) (seed - q)``.

    An undamped Gauss-Newton projection, deterministic to rounding (a reproduction's start posture must not
    move with a solver's tolerances); for constraints (joint limits, collisions) use Drake's
    ``InverseKinematics`` instead.

    Args:
        kinematics: the task point's kinematics.
        target: the task point to reach, ``(m,)`` [m].
        seed: the starting posture and the null-space target, ``(n,)`` [rad].
        nullspace_gain: the pull towards ``seed`` in the null space per step, in [0, 1].
        iterations: the most Newton steps.
        tolerance: the task error at which to stop [m].

    Returns:
        The posture ``(n,)`` [rad].

    Raises:
        ValueError: no posture within ``tolerance`` after ``iterations`` steps (the target out of reach, or a
            singular path from this seed).
    """
    plant = kinematics.plant
    context = plant.CreateDefaultContext()
    target = np.asarray(target, dtype=float)
    seed = np.asarray(seed, dtype=float)
    q = seed.copy()
    for _ in range(iterations):
        plant.SetPositions(context, q)
        J = kinematics.jacobian(context)
        error = target - kinematics.position(context)
        if np.linalg.norm(error) < tolerance:
            return q
        Jp = np.linalg.pinv(J)
        q = q + Jp @ error + nullspace_gain * (np.eye(len(q)) - Jp @ J) @ (seed - q)
    raise ValueError(f"target: no posture reaches {target.tolist()} from this seed in {iterations} Newton steps")
