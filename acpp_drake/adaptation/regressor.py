"""Every inertial parameter of a manipulator: the Slotine-Li regressor from Drake, pseudo-inertias and physical
consistency (the natural steps that keep the estimates consistent are in :mod:`acpp_drake.adaptation.update_rules`).

Parameters. For each body that a joint moves (bodies welded to the world are left out), in
``plant.GetBodyIndices`` order, the 10 values

    pi_i = [m, m c_x, m c_y, m c_z, I_xx, I_yy, I_zz, I_xy, I_xz, I_yz]

with ``c`` the centre of mass and ``I`` the rotational inertia about the body frame's origin ``Bo``, both
expressed in the body frame ``B`` (Drake's ``SpatialInertia`` about ``Bo`` in ``B``; ``I_xy`` is the matrix
entry, i.e. ``-integral(x y dm)``). The dynamics are linear in them: with ``V_B = [w; v]`` the spatial
velocity of ``Bo`` and ``A_B = [alpha; a]`` its spatial acceleration (in the world, expressed in ``B``),
``h = m c`` and ``g`` gravity in ``B``, Newton-Euler about ``Bo`` gives the wrench the joints must supply,

    F_B = [ I alpha + w x (I w) + h x (a - g) ;  m (a - g) + alpha x h + w x (w x h) ],

linear in ``pi_i``, and the body's share of the generalized force is ``J_B^T F_B`` (``J_B`` the Jacobian of
``V_B`` with respect to ``v``). Summing bodies gives the one-velocity regressor ``Yrnea(q, v, a) pi =
M(q) a + C(q, v) v + g(q)``.

Slotine-Li form. ``C(q, v) w`` with the Christoffel ``C`` (the one for which ``Mdot - 2C`` is skew, as the
Lyapunov argument needs) is a symmetric bilinear form in ``(v, w)``, so polarisation gives it from two
one-velocity evaluations (as in :mod:`acpp_drake.arms.dynamics`, ERRATA A2):

    Y(q, v, w, a) = Yrnea(q, (v + w)/2, a) - Yrnea(q, (v - w)/2, 0) + Yrnea(q, 0, 0),
    Y(q, v, w, a) pi = M(q) a + C(q, v) w + g(q).

Everything is numeric from Drake (body Jacobians and spatial accelerations), exact to rounding; no
symbolic expansion (Drake has no regressor API; a symbolic regressor of a 7-DoF arm is impractical).
Reflected rotor inertias are not in ``pi``: they enter through the separate column block
``diag(qddot_r)``, as in the ACPP law.

Physical consistency. A body's pseudo-inertia (the second moments of its mass distribution)

    P_i = [[Sigma, h], [h^T, m]],    Sigma = 0.5 tr(I) 1 - I    (= integral of r r^T dm about Bo)

is positive definite for every physical body with a non-degenerate mass distribution, and conversely
(Wensing, Kim & Slotine 2017); :func:`is_physically_consistent` checks it.

Relation to :class:`acpp_drake.adaptation.operational_space.InertialParameterBasis` (the AOSC law's ``M = sum_k pi_k M_k``).
That basis is a reduced form of these parameters: a body's mass with its centre of mass held at the
model's (so ``m c`` moves with ``m``), and its principal inertias ``Ixx, Iyy, Izz`` *about the centre of
mass*; products of inertia and rotor inertia go into one fixed ``"known"`` term. In this module's terms,
the basis' ``mass`` of body i multiplies ``[1, c, I_cm -> I_Bo shift]``, i.e. ``(m, m c, m (|c|^2 1 - c c^T))``,
and its ``Izz`` multiplies ``e_z e_z^T`` of the rotational inertia. Both take the bodies from
:func:`moving_bodies` and their Jacobians from :func:`body_jacobians`.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from acpp_drake import validation
from acpp_drake.adaptation import kernels
from acpp_drake.adaptation.backends import check_backend, compiled_backend
from acpp_drake.adaptation.parameters import PARAMETER_NAMES, parameters_from_spatial_inertia, rotational_inertia_matrix

__all__ = ["InertialRegressor", "body_jacobians", "identifiability", "moving_bodies", "stacked_regressor"]


# --------------------------------------------------------------------------------------------------------
# Bodies and their Jacobians (shared with operational_space_parameters.InertialParameterBasis)
# --------------------------------------------------------------------------------------------------------


def moving_bodies(plant: MultibodyPlant) -> list:
    """The bodies that some joint moves, in ``plant.GetBodyIndices`` order (the world and every body welded
    to it are left out; a body welded to a moving body, e.g. a payload, counts).

    Args:
        plant: a finalized MultibodyPlant with as many positions as velocities.

    Returns:
        the bodies (Drake ``RigidBody`` objects).

    Raises:
        TypeError: if ``plant`` is not a MultibodyPlant.
        ValueError: if it is not finalized, has more positions than velocities or no degree of freedom.
    """
    validation.finalized_plant(plant)
    joints = [index for index in plant.GetJointIndices() if plant.get_joint(index).num_velocities() > 0]
    moved = plant.GetBodiesKinematicallyAffectedBy(joints) if joints else []
    return [plant.get_body(index) for index in sorted(moved, key=int)]


def body_jacobians(plant: MultibodyPlant, context, frames, points) -> np.ndarray:
    """``(B, 6, n)``: for each body frame ``F`` and point ``p`` (in ``F``), the Jacobian of
    ``[w_WF; v_WP]`` with respect to ``v``, expressed in ``F`` (angular rows first).

    Args:
        plant: the finalized plant.
        context: its context, holding the positions.
        frames: the body frames ``F``, ``B`` of them.
        points: one point [m] per frame, in that frame, ``(3,)`` each.

    Returns:
        the Jacobians, ``(B, 6, n)``.
    """
    world, kV = plant.world_frame(), JacobianWrtVariable.kV
    out = np.empty((len(frames), 6, plant.num_velocities()))
    for i, (frame, p) in enumerate(zip(frames, points)):
        out[i] = plant.CalcJacobianSpatialVelocity(context, kV, frame, p, world, frame)
    return out


# --------------------------------------------------------------------------------------------------------
# The regressor
# --------------------------------------------------------------------------------------------------------


_LEVI_CIVITA = np.zeros((3, 3, 3))
for _i, _j, _k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
    _LEVI_CIVITA[_i, _j, _k], _LEVI_CIVITA[_i, _k, _j] = 1.0, -1.0
_PAIRS = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))  # the 6 entries of a symmetric 3x3 matrix


def _wrench_map(b: np.ndarray, alpha: np.ndarray, O: np.ndarray) -> np.ndarray:
    """``(6, 10)`` K with ``F_B = K pi_i`` for ``b = a - g``, ``alpha`` and ``O = w w^T`` (module docstring):

        F_B = [ I alpha + w x (I w) + h x b ;  m b + alpha x h + w x (w x h) ],

    using ``w x (w x h) = (O - tr(O) 1) h`` and ``(w x (I w))_i = eps_ijk I_kl O_jl``: linear in
    ``(b, alpha, O)``, so that a polarised ``O+ - O-`` gives the Christoffel form."""
    K = np.zeros((6, 10))
    K[3:, 0] = b
    K[:3, 1:4] = np.cross(np.eye(3), b).T  # column c: e_c x b = h x b for h = e_c
    K[3:, 1:4] = -np.cross(np.eye(3), alpha).T + O - np.trace(O) * np.eye(3)  # alpha x e_c, w x (w x e_c)
    for column, (k, l) in enumerate(_PAIRS):
        unit = np.zeros((3, 3))
        unit[k, l] = unit[l, k] = 1.0  # the rotational inertia with I_kl = I_lk = 1
        K[:3, 4 + column] = unit @ alpha + np.einsum("ijk,kl,jl->i", _LEVI_CIVITA, unit, O)
    return K


def _wrench_tensor() -> np.ndarray:
    """``(12, 60)`` T with ``K = z T`` for ``z = [alpha; b; O_11, O_22, O_33, O_12, O_13, O_23]`` (the order
    of Drake's spatial accelerations, rotational part first)."""
    rows = []
    for k in range(12):
        z = np.zeros(12)
        z[k] = 1.0
        O = np.zeros((3, 3))
        if k >= 6:
            i, j = _PAIRS[k - 6]
            O[i, j] = O[j, i] = 1.0  # the symmetric unit: O_ij = O_ji = z_k
        rows.append(_wrench_map(z[3:6], z[:3], O).reshape(60))
    return np.array(rows)


_WRENCH = _wrench_tensor()


def _spatial_inertia_tensor() -> np.ndarray:
    """``(10, 36)``: the 6x6 spatial inertia about ``Bo`` (angular first) is ``pi_i`` times it."""
    rows = []
    for e in np.eye(10):
        Phi = np.zeros((6, 6))
        Phi[:3, :3] = rotational_inertia_matrix(e)
        hx, hy, hz = e[1:4]
        Phi[:3, 3:] = [[0.0, -hz, hy], [hz, 0.0, -hx], [-hy, hx, 0.0]]  # [h]x: [h]x v = h x v
        Phi[3:, :3] = Phi[:3, 3:].T
        Phi[3:, 3:] = e[0] * np.eye(3)
        rows.append(Phi.reshape(36))
    return np.array(rows)


_SPATIAL_INERTIA = _spatial_inertia_tensor()


def _vector_of(value, size: int, name: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise ValueError(f"{name}: expected a vector of length {size}, got shape {array.shape}")
    return array


_FIRST, _SECOND = np.array([pair[0] for pair in _PAIRS]), np.array([pair[1] for pair in _PAIRS])
_PLUS_MINUS = np.array([1.0, -1.0])


class InertialRegressor:
    """The Slotine-Li regressor ``Y(q, v, qdot_r, qddot_r)`` of a finalized MultibodyPlant (module docstring).

    ``Y pi = M(q) qddot_r + C(q, v) qdot_r + g(q)`` with the Christoffel ``C`` and ``pi`` the 10 parameters
    of every body of :meth:`body_names`; ``Y`` is ``n x 10 B``. The plant is kept referenced and one
    context is created here; each evaluation writes the state into it. Bodies' parameters in the plant are
    used only by :meth:`parameters` (the structure of ``Y`` depends on the kinematics alone).

    ``backend``: ``"drake"`` evaluates the kinematics with Drake's calls (the reference); ``"numba"`` with
    the compiled recursion of :mod:`acpp_drake.adaptation` over the same tree (read from the plant once; the
    same numbers to rounding, ~10x faster; needs numba (a core dependency) and a tree of revolute, prismatic and
    weld joints); ``"auto"`` (default) the compiled one where it applies, else Drake's with a one-line
    :class:`BackendNotice`. :attr:`backend` says which one runs.

    Args:
        plant: a finalized MultibodyPlant with as many positions as velocities.
        backend: ``"drake"`` (Drake's calls), ``"numba"`` (the compiled recursion) or ``"auto"`` (default: the
            compiled one where it applies, else Drake's).

    Raises:
        TypeError: if ``plant`` is not a MultibodyPlant.
        ValueError: for an unknown backend, a plant that is not finalized, has more positions than velocities
            or no body moved by a joint, or ``"numba"`` where the compiled backend does not apply.
    """

    def __init__(self, plant: MultibodyPlant, backend: str = "auto"):
        check_backend(backend)
        self.plant = validation.finalized_plant(plant)
        self._bodies = moving_bodies(plant)
        if not self._bodies:
            raise ValueError("plant: no body is moved by a joint")
        self._context = plant.CreateDefaultContext()
        self._frames = [body.body_frame() for body in self._bodies]
        self._indices = [int(body.index()) for body in self._bodies]
        self._origins = [np.zeros(3)] * len(self._bodies)
        self._zero = np.zeros(plant.num_velocities())
        self._state = np.empty(2 * plant.num_velocities())  # written at each evaluation (Drake copies it)
        self._gravity = np.asarray(plant.gravity_field().gravity_vector(), dtype=float)
        self.num_velocities = plant.num_velocities()
        self.num_bodies = len(self._bodies)
        self.num_parameters = 10 * self.num_bodies
        self._fast = compiled_backend(
            backend, "InertialRegressor", lambda: kernels.WrenchMaps(plant, self._bodies, self._gravity, _WRENCH)
        )
        self.backend = "drake" if self._fast is None else "numba"

    def body_names(self) -> tuple[str, ...]:
        """The bodies whose parameters ``pi`` holds, in order (model instance prefixed where names repeat)."""
        plant = self.plant
        names = []
        for body in self._bodies:
            if plant.NumBodiesWithName(body.name()) > 1:
                names.append(f"{plant.GetModelInstanceName(body.model_instance())}::{body.name()}")
            else:
                names.append(body.name())
        return tuple(names)

    def parameter_names(self) -> tuple[str, ...]:
        """``"<body>.<parameter>"`` for every entry of ``pi``."""
        return tuple(f"{body}.{name}" for body in self.body_names() for name in PARAMETER_NAMES)

    def parameters(self, context=None) -> np.ndarray:
        """The plant's own ``pi`` (from ``context``, default the plant's default parameters).

        Args:
            context: a context of the plant, or None (its default parameters).

        Returns:
            ``pi``, ``(10 B,)``, SI units.
        """
        context = self.plant.CreateDefaultContext() if context is None else context
        return np.concatenate(
            [parameters_from_spatial_inertia(b.CalcSpatialInertiaInBodyFrame(context)) for b in self._bodies]
        )

    def regressor_at(self, x: np.ndarray, w: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``Y`` (``n x 10 B``) at the state ``x = [q; v]``, reference velocity ``w = qdot_r`` and
        acceleration ``a = qddot_r``: ``Y = sum_b J_B^T K_b`` from :meth:`wrench_maps_at`.

        Args:
            x: the state ``[q; v]``, ``(2 n,)``.
            w: the reference velocity ``qdot_r``, ``(n,)``.
            a: the reference acceleration ``qddot_r``, ``(n,)``.

        Returns:
            ``Y``, ``(n, 10 B)``.
        """
        J, K = self.wrench_maps_at(x, w, a)
        return np.matmul(J.transpose(0, 2, 1), K).transpose(1, 0, 2).reshape(self.num_velocities, self.num_parameters)

    def wrench_maps_at(self, x: np.ndarray, w: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(J, K)``: the body Jacobians ``(B, 6, n)`` at ``Bo`` in ``B`` and the wrench maps ``(B, 6, 10)``
        (``F_B = K_b pi_b``), so that ``Y pi = sum_b J_b^T K_b pi_b`` and ``Y^T s`` is ``K_b^T (J_b s)`` per
        body: a law that needs only those two products never forms ``Y``.

        Per body, in its own frame: ``z = [alpha; b; O+ - O-]`` with ``alpha``, ``b = a_Bo - g`` the
        differences of the spatial accelerations at ``((v + w)/2, a)`` and ``((v - w)/2, 0)`` (gravity
        once) and ``O = w_B w_B^T`` at the two velocities; the wrench map is ``z`` times a constant tensor
        (:func:`_wrench_map`).

        Args:
            x: the state ``[q; v]``, ``(2 n,)`` (not checked: the hot path).
            w: the reference velocity ``qdot_r``, ``(n,)``.
            a: the reference acceleration ``qddot_r``, ``(n,)``.

        Returns:
            ``(J, K)``, new arrays ``(B, 6, n)`` and ``(B, 6, 10)``.
        """
        if self._fast is not None:
            return self._fast(x, w, a)
        plant, context, n, count = self.plant, self._context, self.num_velocities, self.num_bodies
        velocities = 0.5 * (x[n:, None] + w[:, None] * _PLUS_MINUS)  # (n, 2): [(v + w)/2, (v - w)/2]
        state = self._state
        state[:n], state[n:] = x[:n], velocities[:, 0]
        plant.SetPositionsAndVelocities(context, state)
        J = body_jacobians(plant, context, self._frames, self._origins)
        rotations = np.array([plant.EvalBodyPoseInWorld(context, body).GetAsMatrix34()[:, :3] for body in self._bodies])
        accelerations_plus = plant.CalcSpatialAccelerationsFromVdot(context, a)
        plant.SetVelocities(context, velocities[:, 1])
        accelerations_minus = plant.CalcSpatialAccelerationsFromVdot(context, self._zero)
        coefficients = np.array(
            [accelerations_plus[i].get_coeffs() for i in self._indices]
            + [accelerations_minus[i].get_coeffs() for i in self._indices]
        )
        difference = coefficients[:count] - coefficients[count:]
        difference[:, 3:] -= self._gravity
        z = np.empty((count, 12))
        z[:, :6] = np.matmul(difference.reshape(count, 2, 3), rotations).reshape(count, 6)  # R^T [alpha, b]: in B
        omega = J[:, :3] @ velocities  # (B, 3, 2): w_B at the two velocities
        products = omega[:, _FIRST] * omega[:, _SECOND]  # (B, 6, 2): O_kl at both
        z[:, 6:] = products[:, :, 0] - products[:, :, 1]
        return J, (z @ _WRENCH).reshape(count, 6, 10)

    def wrench_maps_into(self, x: np.ndarray, w: np.ndarray, a: np.ndarray, J: np.ndarray, K: np.ndarray) -> None:
        """:meth:`wrench_maps_at` written into a law's own float arrays ``J`` ``(B, 6, n)`` and ``K`` ``(B, 6, 10)``
        (the compiled backend only: no allocation per sample).

        Args:
            x: the state ``[q; v]``, ``(2 n,)``, a float array.
            w: the reference velocity ``qdot_r``, ``(n,)``, a float array.
            a: the reference acceleration ``qddot_r``, ``(n,)``, a float array.
            J: written with the body Jacobians, ``(B, 6, n)``.
            K: written with the wrench maps, ``(B, 6, 10)``.
        """
        self._fast.into(x, w, a, J, K)

    def mass_matrix(self, q, pi) -> np.ndarray:
        """``M(q, pi) = sum_b J_b^T Phi_b J_b`` with ``Phi_b = [[I, [h]x], [[h]x^T, m 1]]`` the spatial inertia
        of body b's parameters about ``Bo`` (the estimated mass matrix of an adaptive law, rotors not included).

        Args:
            q: the positions, ``(n,)``.
            pi: the parameters, ``(10 B,)``.

        Returns:
            ``M(q, pi)`` [kg m^2], ``(n, n)``.

        Raises:
            ValueError: if ``q`` or ``pi`` has the wrong size, or ``q`` a non-finite entry.
            TypeError: if ``q`` is not numeric.
        """
        n, count = self.num_velocities, self.num_bodies
        pi = np.reshape(_vector_of(pi, self.num_parameters, "pi"), (count, 10))
        q = validation.vector(q, n, "q")
        J = self._body_jacobians(q)
        Phi = (pi @ _SPATIAL_INERTIA).reshape(count, 6, 6)
        return np.einsum("bsn,bst,btm->nm", J, Phi, J)

    def _body_jacobians(self, q: np.ndarray) -> np.ndarray:
        """The bodies' Jacobians ``(B, 6, n)`` at ``Bo`` in ``B`` at positions ``q`` (either backend)."""
        if self._fast is not None:
            return self._fast(np.concatenate([q, self._zero]), self._zero, self._zero)[0]
        self.plant.SetPositions(self._context, q)
        return body_jacobians(self.plant, self._context, self._frames, self._origins)

    def mass_matrices(self, q, pi) -> np.ndarray:
        """:meth:`mass_matrix` at every row of ``q`` and ``pi`` (a run's logs), in one batched product (on the
        compiled backend one compiled loop over the samples, ~3 us each at 7 DoF; equal to round-off).

        Args:
            q: the positions, ``(samples, n)``.
            pi: the parameters, ``(samples, 10 B)``.

        Returns:
            ``M(q_k, pi_k)`` [kg m^2], ``(samples, n, n)``.

        Raises:
            ValueError: if ``q`` or ``pi`` has the wrong shape or a non-finite entry.
        """
        n, count = self.num_velocities, self.num_bodies
        q, pi = np.asarray(q, dtype=float), np.asarray(pi, dtype=float)
        if q.ndim != 2 or q.shape[1] != n or pi.shape != (len(q), self.num_parameters):
            raise ValueError(
                f"q, pi: expected shapes (samples, {n}) and (samples, {self.num_parameters}), got {q.shape} and {pi.shape}"
            )
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(pi))):
            raise ValueError("q, pi: every entry must be finite")
        if self._fast is not None:
            return self._fast.mass_matrices(q, pi, _SPATIAL_INERTIA)
        J = np.array([self._body_jacobians(row) for row in q]).reshape(len(q), count, 6, n)
        Phi = (pi.reshape(-1, 10) @ _SPATIAL_INERTIA).reshape(len(q), count, 6, 6)
        PhiJ = np.matmul(Phi, J)  # (samples, B, 6, n)
        return np.matmul(J.swapaxes(-1, -2), PhiJ).sum(axis=1)

    def regressor(self, q, v, qdot_r, qddot_r) -> np.ndarray:
        """``Y(q, v, qdot_r, qddot_r)`` (``n x 10 B``) with ``Y pi = M(q) qddot_r + C(q, v) qdot_r + g(q)``.

        Args:
            q: the positions, ``(n,)``.
            v: the velocities, ``(n,)``.
            qdot_r: the reference velocity, ``(n,)``.
            qddot_r: the reference acceleration, ``(n,)``.

        Returns:
            ``Y``, ``(n, 10 B)``.

        Raises:
            ValueError: if an argument has the wrong length or a non-finite entry.
            TypeError: if an argument is not numeric.
        """
        n = self.num_velocities
        q, v, w, a = (
            validation.vector(value, n, name)
            for value, name in ((q, "q"), (v, "v"), (qdot_r, "qdot_r"), (qddot_r, "qddot_r"))
        )
        return self.regressor_at(np.concatenate([q, v]), w, a)


def stacked_regressor(regressor: InertialRegressor, states, rotor_columns: bool = True) -> np.ndarray:
    """The regressor stacked over states: what a motion excites of the parameters (identifiability).

    One block of rows per state ``(q, v, a)``: ``Y(q, v, v, a)`` (:meth:`InertialRegressor.regressor` with
    ``qdot_r = v``, ``qddot_r = a``), followed by the rotor columns ``diag(a)`` (the reflected inertias'
    share ``a_j qddot_j``) when ``rotor_columns``. ``W [pi; a_rotor]`` is then the inverse dynamics along the
    states.

    Args:
        regressor: the model's regressor.
        states: ``(q, v, a)`` triples, each ``(n,)`` [rad, rad/s, rad/s^2] (e.g. a desired motion sampled).
        rotor_columns: append the ``n`` rotor columns.

    Returns:
        ``W``, ``(n x len(states), 10 B + n)`` (without the rotor columns ``10 B``).
    """
    rows = []
    for q, v, a in states:
        Y = regressor.regressor(q, v, v, a)
        rows.append(np.hstack([Y, np.diag(a)]) if rotor_columns else Y)
    return np.vstack(rows)


def identifiability(W: np.ndarray, columns, parameter: int) -> dict:
    """Whether one parameter is identifiable from a stacked regressor restricted to some of its columns.

    The rank is the number of singular values of ``W[:, columns]`` above ``sigma_max max(shape) eps``; the
    parameter is identifiable when its unit vector lies in the row space of ``W[:, columns]`` (then some
    combination of the measured torques gives it alone). The residual is its distance from that row space.

    Args:
        W: the stacked regressor (:func:`stacked_regressor`).
        columns: the indices of the adapted parameters' columns.
        parameter: an index into ``columns``.

    Returns:
        ``columns`` (their number), ``rank``, ``residual`` (0: identifiable; up to 1).
    """
    columns = np.asarray(columns)
    sub = W[:, columns]
    _, sigma, Vt = np.linalg.svd(sub, full_matrices=False)
    tolerance = sigma[0] * max(sub.shape) * np.finfo(float).eps
    rank = int(np.count_nonzero(sigma > tolerance))
    basis = Vt[:rank]
    unit = np.zeros(len(columns))
    unit[parameter] = 1.0
    return {
        "columns": len(columns),
        "rank": rank,
        "residual": float(np.linalg.norm(unit - basis.T @ (basis @ unit))),
    }
