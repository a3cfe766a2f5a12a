"""The linear parameterisations of the adaptive operational-space law (Tee & Yan), computed numerically.

Everything here is numeric, evaluated from a finalized ``MultibodyPlant`` in one reused context; no Drake
symbolic types (the symbolic route does not scale beyond three links, ERRATA B8).

Inertial parameters (ERRATA B2, B3). The mass matrix is written exactly as a linear combination

    M(q) = sum_k pi_k M_k(q),

where the parameters of each body are its mass (with the centre of mass fixed at the model's) and its
rotational inertias ``Ixx, Iyy, Izz`` about the centre of mass in the body frame. With ``J_v`` the
translational Jacobian of the centre of mass and ``J_w^B`` the angular-velocity Jacobian expressed in the
body frame,

    M_mass = J_v^T J_v,        M_Iii = (J_w^B)^T e_i e_i^T J_w^B        (each positive semidefinite, B3).

Everything else the model puts into ``M`` (products of inertia, reflected rotor inertia) is gathered in one
extra basis matrix ``M_known(q)`` whose coefficient is a parameter with true value 1 (named ``"known"``).
Parameters whose ``M_k`` vanishes identically (a body welded to the world, a centre of mass on a fixed
axis, ``Ixx``/``Iyy`` of a planar arm) are dropped, as is ``M_known`` when it vanishes.

Generalised inverse for one degree of redundancy, ``n = m + 1`` (ERRATA B1, B2). Property 4 of the paper,
``d = det(M)^(n-1) det(J J^T)``, is false for ``m < n`` (B1) and eq (48) built on it must not be used. With
``nv`` the generalised cross product of the rows of ``J`` (``J nv = 0``, ``|nv|^2 = det(J J^T)``),

    Jbar = M^-1 J^T (J M^-1 J^T)^-1 = Jbar_n / d                                        (eqs 5, 12)
    d    = det(J J^T) nv^T M nv                             = psi_d(q) phi_d            (eq 13)
    Jbar_n = [(nv^T M nv) I - nv nv^T M] J^T adj(J J^T),    Jbar_n^T rho = psi_n(q, rho) phi_n   (eqs 14, 15)

both linear in the inertial parameters, so ``phi_d`` and ``phi_n`` are each the vector ``pi`` (estimated
separately by the controller). Eq (17)'s ``d = det(J adj(M) J^T)`` is correct but not linear: for
``n = m + 1`` it equals ``det(M)^(m-1) nv^T M nv`` (degree ``m^2`` in ``pi``); B2's ``d`` is it times
``det(J J^T) / det(M)^(m-1)``, and vanishes like ``det(J J^T)^2`` at kinematic singularities.
The centre of mass of each body is fixed at the model's value: an error in a CoM position is not
representable in this basis (it would need the first moments ``m c`` as parameters). Gravity (eq 25): ``G = sum_k pi_k G_k`` is linear in the masses, so
``Jbar_n^T G = psi_g(q) phi_g`` with ``phi_g`` the products ``pi_k pi_l`` (unordered pairs that involve a
mass doing work); on a horizontal arm ``G = 0`` and ``psi_g`` has no columns.

Robust regressor (eqs 28-30, ERRATA B5, B6): ``psi = [psi_A psi_B psi_C]`` has
``L = m^2 n + m n(n+1)/2 + m(m+1)/2`` columns (27 for ``n = 3, m = 2``).
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, JacobianWrtVariable

from acpp_drake import validation
from acpp_drake.adaptation.regressor import body_jacobians, moving_bodies
from acpp_drake.adaptation.task_kinematics import TaskKinematics, adjugate, generalized_cross_product, probe_positions

__all__ = ["KNOWN_PARAMETER", "InertialParameterBasis", "OperationalSpaceRegressors"]

KNOWN_PARAMETER = "known"
"""Name of the coefficient of ``M_known`` (true value 1)."""

_AXES = ("Ixx", "Iyy", "Izz")
_KINDS = ("mass", *_AXES)


# --------------------------------------------------------------------------------------------------------
# Argument checks
# --------------------------------------------------------------------------------------------------------


def _vector(value, size: int, name: str) -> np.ndarray:
    """A shape-only check for the per-step hot path (the controllers check finiteness of their inputs)."""
    array = np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise ValueError(f"{name}: expected a vector of length {size}, got shape {array.shape}")
    return array


# --------------------------------------------------------------------------------------------------------
# b) Inertial parameter basis
# --------------------------------------------------------------------------------------------------------


class InertialParameterBasis:
    """``M(q) = sum_k pi_k M_k(q)`` exactly, with ``M_k`` from body Jacobians (module docstring; ERRATA B2, B3, B8).

    A reduced form of the full parameters of :mod:`acpp_drake.adaptation` (``[m, m c, I_Bo]`` per body, whose
    regressor also gives ``C`` and ``g``): here a body's ``mass`` parameter scales ``(m, m c, m (|c|^2 1 -
    c c^T))`` together with ``c`` held at the model's, and ``Ixx``, ``Iyy``, ``Izz`` are its principal moments
    about the centre of mass; the products of inertia and the rotor inertia form the fixed ``"known"`` term.
    Both take their bodies from :func:`~acpp_drake.adaptation.regressor.moving_bodies` and their Jacobians from
    :func:`~acpp_drake.adaptation.regressor.body_jacobians`.

    The structure (which bodies, their centres of mass, products of inertia, reflected rotor inertia) and
    ``pi_true`` are read once, from the plant's default context. Construction checks at ``num_probes``
    random configurations which ``M_k`` vanish (those parameters are dropped) and that the basis
    reproduces ``CalcMassMatrix``; a model with a mass-matrix contribution it does not know raises.
    Massless bodies (zero spatial inertia, e.g. a tip marker) get no parameters.

    Args:
        plant: a finalized MultibodyPlant with as many positions as velocities.
        num_probes: the number of random configurations probed (an integer >= 1).
        seed: the seed of the probes' random generator.

    Raises:
        TypeError: if ``plant`` is not a MultibodyPlant.
        ValueError: if the plant is not finalized or has more positions than velocities, ``num_probes`` is
            not an integer >= 1, no parameter enters the mass matrix, or the basis does not reproduce
            ``CalcMassMatrix``.
    """

    def __init__(self, plant: MultibodyPlant, *, num_probes: int = 3, seed: int = 0):
        self.plant = validation.finalized_plant(plant)
        if isinstance(num_probes, bool) or not isinstance(num_probes, numbers.Integral) or num_probes < 1:
            raise ValueError(f"num_probes: must be an integer >= 1, got {num_probes!r}")
        n = plant.num_velocities()
        self.num_velocities = n
        context = plant.CreateDefaultContext()

        bodies, com, true_values, products = [], [], [], []
        for body in moving_bodies(plant):  # the bodies of the full regressor (acpp_drake.adaptation)
            inertia = body.CalcSpatialInertiaInBodyFrame(context)
            mass, p = inertia.get_mass(), np.asarray(inertia.get_com()).reshape(3)
            I_Bo = inertia.CalcRotationalInertia().CopyToFullMatrix3()
            I_cm = I_Bo - mass * (p @ p * np.eye(3) - np.outer(p, p))  # parallel-axis theorem
            if mass == 0.0 and not np.any(I_cm):
                continue
            bodies.append(body)
            com.append(p)
            true_values.append([mass, I_cm[0, 0], I_cm[1, 1], I_cm[2, 2]])
            products.append(I_cm - np.diag(np.diag(I_cm)))
        self._all_com = np.array(com).reshape(-1, 3)
        self._all_products = np.array(products).reshape(-1, 3, 3)
        all_true = np.array(true_values, dtype=float).reshape(-1)

        self._reflected = np.zeros(n)
        for actuator_index in plant.GetJointActuatorIndices():
            actuator = plant.get_joint_actuator(actuator_index)
            self._reflected[actuator.joint().velocity_start()] += actuator.calc_reflected_inertia(context)

        # Probe: which candidate matrices vanish identically?
        self._bodies, self._com, self._products = bodies, self._all_com, self._all_products
        self._frames = [body.body_frame() for body in bodies]
        probes = probe_positions(plant, int(num_probes), seed)
        samples = []
        for q in probes:
            plant.SetPositions(context, q)
            samples.append(self._candidates(context))
        candidates = np.array([s[0] for s in samples])  # (probes, 4B, n, n)
        known = np.array([s[1] for s in samples])  # (probes, n, n)
        size = np.abs(candidates).max(axis=(0, 2, 3)) if candidates.size else np.zeros(0)
        scale = max(1.0, float(size.max()) if size.size else 0.0, float(np.abs(known).max()))
        kept = np.flatnonzero(size > 1e-12 * scale)
        has_known = bool(np.abs(known).max() > 1e-12 * scale)

        names = [f"{self._body_label(bodies[k // 4])}.{_KINDS[k % 4]}" for k in kept]
        values = list(all_true[kept])
        if has_known:
            names.append(KNOWN_PARAMETER)
            values.append(1.0)
        if not names:
            raise ValueError("plant: no inertial parameter enters the mass matrix")
        self.parameter_names: tuple[str, ...] = tuple(names)
        self.pi_true: np.ndarray = np.array(values)
        self.num_parameters = len(names)

        # Keep only the bodies that carry a kept parameter (the others have zero Jacobians).
        active = sorted({int(k) // 4 for k in kept})
        remap = {body: i for i, body in enumerate(active)}
        self._bodies = [bodies[i] for i in active]
        self._frames = [body.body_frame() for body in self._bodies]
        self._com = self._all_com[active]
        self._products = self._all_products[active]
        self._kept = np.array([4 * remap[int(k) // 4] + int(k) % 4 for k in kept], dtype=int)
        self._has_known = has_known
        # For products(): row k of the selection picks the rows of the stacked body Jacobians [J_w; J_v]
        # whose squares make M_k (a mass: the 3 translational rows of its body; Iii: angular row i).
        self._selection = np.zeros((self._kept.size, 6 * len(active)))
        for row, candidate in enumerate(self._kept):
            body, kind = divmod(int(candidate), 4)
            self._selection[row, 6 * body + (np.arange(3, 6) if kind == 0 else kind - 1)] = 1.0
        self._angular_products = np.zeros((6 * len(active), 6 * len(active)))  # block-diag I_products
        for body, products in enumerate(self._products):
            self._angular_products[6 * body : 6 * body + 3, 6 * body : 6 * body + 3] = products
        self._mass_parameters = np.array([i for i, k in enumerate(kept) if k % 4 == 0], dtype=int)

        # Check that the basis is the plant's mass matrix, and find the masses on which gravity does work.
        gravity = np.zeros(self._mass_parameters.size)
        for q in probes:
            plant.SetPositions(context, q)
            M = plant.CalcMassMatrix(context)
            error = np.abs(np.tensordot(self.pi_true, self.matrices(context), axes=1) - M).max()
            if error > 1e-9 * max(1.0, np.abs(M).max()):
                raise ValueError(
                    f"plant: the inertial basis does not reproduce CalcMassMatrix (error {error:.3g}); the model "
                    "has a mass-matrix contribution other than rigid bodies and reflected rotor inertia"
                )
            G = self._mass_gravity(context)
            if G.size:
                gravity = np.maximum(gravity, np.abs(G).max(axis=1))
        tiny = 1e-12 * max(1.0, float(gravity.max()) if gravity.size else 0.0)
        self.gravity_parameters: np.ndarray = self._mass_parameters[gravity > tiny]
        """Indices into ``pi`` of the masses on which gravity does work (``G_k`` not identically zero)."""

    def _body_label(self, body) -> str:
        if self.plant.NumBodiesWithName(body.name()) > 1:
            return f"{self.plant.GetModelInstanceName(body.model_instance())}::{body.name()}"
        return body.name()

    def _jacobians(self, context) -> np.ndarray:
        """``(B, 6, n)``: per body, ``[J_w; J_v]`` of its centre of mass, expressed in the body frame."""
        return body_jacobians(self.plant, context, self._frames, self._com)

    def _candidates(self, context, with_known: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """All ``4B`` candidate matrices (mass, Ixx, Iyy, Izz per body) and ``M_known`` (if asked for)."""
        J = self._jacobians(context)
        Jw, Jv = J[:, :3], J[:, 3:]
        n, count = self.num_velocities, len(self._bodies)
        out = np.empty((count, 4, n, n))
        out[:, 0] = np.matmul(Jv.transpose(0, 2, 1), Jv)
        out[:, 1:] = Jw[:, :, :, None] * Jw[:, :, None, :]
        known = None
        if with_known:
            known = (Jw.transpose(0, 2, 1) @ self._products @ Jw).sum(axis=0) + np.diag(self._reflected)
        return out.reshape(4 * count, n, n), known

    def products(self, context, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(l, n)`` rows ``M_k(q) u`` and ``(l,)`` entries ``u^T M_k(q) u``, in the order of ``parameter_names``.

        From the body Jacobians, without forming any ``M_k``: with ``J_b u = [omega_b; v_b]`` (the CoM's
        angular velocity in the body frame and translational velocity for the joint velocity ``u``),
        ``M_mass u = J_v^T v_b``, ``u^T M_mass u = |v_b|^2``, ``M_Iii u = (e_i^T J_w^B)^T omega_b,i`` and
        ``u^T M_Iii u = omega_b,i^2``: sums of squares, so exactly ``>= 0`` (B3).

        Args:
            context: a context of the plant, holding the positions.
            u: a joint velocity, ``(n,)``.

        Returns:
            ``(rows, values)``, ``(l, n)`` and ``(l,)``.
        """
        J = self._jacobians(context).reshape(-1, self.num_velocities)  # (6B, n): [J_w; J_v] of each body
        Ju = J @ u
        rows, values = self._selection @ (J * Ju[:, None]), self._selection @ (Ju * Ju)
        if self._has_known:  # M_known u = sum_b J_w^T I_products J_w u + diag(reflected) u
            known = (self._angular_products @ Ju) @ J + self._reflected * u
            rows, values = np.vstack([rows, known]), np.append(values, known @ u)
        return rows, values

    def matrices(self, context) -> np.ndarray:
        """``(l, n, n)``: the ``M_k(q)`` at the context's positions, in the order of ``parameter_names``.

        Args:
            context: a context of the plant, holding the positions.

        Returns:
            the basis matrices, ``(l, n, n)``.
        """
        candidates, known = self._candidates(context, with_known=self._has_known)
        kept = candidates[self._kept]
        return np.concatenate([kept, known[None]]) if self._has_known else kept

    def mass_matrix(self, context, pi: np.ndarray) -> np.ndarray:
        """``M(q, pi) = sum_k pi_k M_k(q)``.

        Args:
            context: a context of the plant, holding the positions.
            pi: the parameters, ``(l,)``, in the order of ``parameter_names``.

        Returns:
            ``M``, ``(n, n)``.

        Raises:
            ValueError: if ``pi`` is not of shape ``(l,)``.
        """
        return np.tensordot(_vector(pi, self.num_parameters, "pi"), self.matrices(context), axes=1)

    def _gravity_rows(self, context, rows: np.ndarray) -> np.ndarray:
        """``(len(rows), n)``: ``G_k = -J_v,k^T g_W`` for the mass parameters ``rows`` (indices into ``pi``)."""
        plant, world = self.plant, self.plant.world_frame()
        g = plant.gravity_field().gravity_vector()
        out = np.empty((len(rows), self.num_velocities))
        for i, row in enumerate(rows):
            k = self._kept[row]
            frame, p = self._bodies[k // 4].body_frame(), self._com[k // 4]
            Jv = plant.CalcJacobianTranslationalVelocity(context, JacobianWrtVariable.kV, frame, p, world, world)
            out[i] = -Jv.T @ g
        return out

    def _mass_gravity(self, context) -> np.ndarray:
        return self._gravity_rows(context, self._mass_parameters)

    def gravity_vectors(self, context) -> np.ndarray:
        """``(l, n)``: ``G_k(q)`` with ``G(q) = sum_k pi_k G_k(q)`` (zero rows for the other parameters).

        ``G`` is in the paper's sign convention (``M qddot + C qdot + G = tau``), i.e.
        ``-CalcGravityGeneralizedForces``. Only masses on which gravity does work are evaluated.

        Args:
            context: a context of the plant, holding the positions.

        Returns:
            ``G_k`` for each parameter, ``(l, n)`` [N m per unit of the parameter].
        """
        G = np.zeros((self.num_parameters, self.num_velocities))
        G[self.gravity_parameters] = self._gravity_rows(context, self.gravity_parameters)
        return G


# --------------------------------------------------------------------------------------------------------
# c) The AOSC parameterisation for n = m + 1
# --------------------------------------------------------------------------------------------------------


class OperationalSpaceRegressors:
    """``d``, ``Jbar_n``, their regressors ``psi_d``, ``psi_n``, ``psi_g`` and the true ``Jbar`` (eqs 12-15, 25).

    For an arm with one degree of redundancy in position, ``n = m + 1`` (ERRATA B2): with ``nv`` the
    generalised cross product of the rows of ``J``,

        d(q, pi)      = det(J J^T) nv^T M(q, pi) nv                   = psi_d(q) pi
        Jbar_n(q, pi) = [(nv^T M nv) I - nv nv^T M] J^T adj(J J^T)    (linear in pi)
        Jbar_n^T rho  = psi_n(q, rho) pi,   Jbar_n^T G = psi_g(q) phi_g(pi)

    and ``Jbar = Jbar_n / d = M^-1 J^T (J M^-1 J^T)^-1``. Property 4 / eq (48) of the paper are not used
    (ERRATA B1). Every ``M_k`` is PSD, so ``psi_d >= 0`` elementwise (B3).

    One context is created here; ``set_state`` writes ``[q; v]`` into it once per step and evaluates the
    kinematics and the products of the basis with ``nv``; every other method reads those cached values.
    After ``set_state`` the attributes ``x``, ``J`` (task kinematics, eq 2), ``nv``, ``det_JJt``
    (``= |nv|^2``) and ``M_k`` (``(l, n, n)`` basis, evaluated when first read) hold the values at that state.

    ``psi_d`` is ``>= 0`` in every mass / rotational-inertia entry; the entry of the ``"known"`` parameter
    (products of inertia, reflected rotor inertia) may have either sign, but ``d = psi_d pi`` is ``> 0``
    away from kinematic singularities for any ``pi`` that gives a positive-definite ``M``.

    Args:
        plant: a finalized MultibodyPlant with ``n = m + 1`` velocities.
        frame: the task frame (its name or the Frame itself).
        task_rows: the world coordinates of the frame's origin that form ``x`` (``m`` of them).
        basis: the inertial parameter basis of ``plant`` (None: built here).

    Raises:
        TypeError: as :class:`~acpp_drake.adaptation.task_kinematics.TaskKinematics`, or if ``basis`` is not an
            :class:`InertialParameterBasis`.
        ValueError: as :class:`~acpp_drake.adaptation.task_kinematics.TaskKinematics` and :class:`InertialParameterBasis`,
            if ``n != m + 1``, or if ``basis`` was built for another plant.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        frame: str | Frame,
        task_rows: Sequence[int],
        *,
        basis: InertialParameterBasis | None = None,
    ):
        self.kinematics = TaskKinematics(plant, frame, task_rows)
        self.plant = plant
        n, m = plant.num_velocities(), self.kinematics.num_task
        if n != m + 1:
            raise ValueError(
                f"task_rows: the AOSC parameterisation (ERRATA B2) needs one degree of redundancy, n = m + 1; "
                f"the plant has n = {n} velocities and task_rows {self.kinematics.task_rows} give m = {m}"
            )
        if basis is None:
            basis = InertialParameterBasis(plant)
        elif not isinstance(basis, InertialParameterBasis):
            raise TypeError(f"basis: expected an InertialParameterBasis, got {type(basis).__name__}")
        elif basis.plant is not plant:
            raise ValueError("basis: was built for a different plant")
        self.basis = basis
        self.num_velocities, self.num_task = n, m
        self.num_parameters = basis.num_parameters
        self.parameter_names = basis.parameter_names
        self.pi_true = basis.pi_true
        self._context = plant.CreateDefaultContext()

        # Unordered pairs {k, l}, k <= l, that involve at least one mass on which gravity does work.
        gravity = np.zeros(self.num_parameters, dtype=bool)
        gravity[basis.gravity_parameters] = True
        rows, cols = np.triu_indices(self.num_parameters)
        pair = gravity[rows] | gravity[cols]
        self._pair_rows, self._pair_cols = rows[pair], cols[pair]
        self.gravity_parameter_names: tuple[str, ...] = tuple(
            f"{self.parameter_names[i]}*{self.parameter_names[j]}" for i, j in zip(self._pair_rows, self._pair_cols)
        )
        self.set_state(np.zeros(n), np.zeros(n))

    @property
    def context(self):
        """The regressors' own plant context (holds the state of the last ``set_state``)."""
        return self._context

    def set_state(self, q: np.ndarray, v: np.ndarray) -> None:
        """Writes ``[q; v]`` (one call) and evaluates ``x``, ``J``, ``nv`` and the products ``M_k nv``.

        Args:
            q: the positions, ``(n,)``.
            v: the velocities, ``(n,)``.

        Raises:
            ValueError: if ``q`` or ``v`` is not of shape ``(n,)``.
        """
        n = self.num_velocities
        self.set_full_state(np.concatenate([_vector(q, n, "q"), _vector(v, n, "v")]))

    def set_full_state(self, state: np.ndarray) -> None:
        """:meth:`set_state` from ``state = [q; v]`` in one vector.

        Args:
            state: ``[q; v]``, ``(2 n,)``.

        Raises:
            ValueError: if ``state`` is not of shape ``(2 n,)``.
        """
        context, kinematics = self._context, self.kinematics
        self.plant.SetPositionsAndVelocities(context, _vector(state, 2 * self.num_velocities, "state"))
        self.x = kinematics.position(context)
        self.J = kinematics.jacobian(context)
        self.nv = generalized_cross_product(self.J)
        self.det_JJt = float(self.nv @ self.nv)  # Cauchy-Binet: exactly >= 0, unlike det() near singularities
        self._P = self.J.T @ adjugate(self.J @ self.J.T)  # (n, m): J^T adj(J J^T)
        self._W, self._s = self.basis.products(context, self.nv)  # (l, n) M_k nv and (l,) nv^T M_k nv (>= 0, B3)
        self._M_k = self._gravity = None  # evaluated on first use at this state

    @property
    def M_k(self) -> np.ndarray:
        """``(l, n, n)``: the basis matrices at the state of the last ``set_state``, evaluated from
        :attr:`context` when first read (so leave that context at that state); the law itself only needs
        their products with ``nv``."""
        if self._M_k is None:
            self._M_k = self.basis.matrices(self._context)
        return self._M_k

    # -- d, eq (13) ----------------------------------------------------------------------------------------
    def psi_d(self) -> np.ndarray:
        """``(l,)``: ``psi_d(q)_k = det(J J^T) nv^T M_k nv`` (eq 13; ERRATA B2), ``>= 0`` for PSD ``M_k`` (B3)."""
        return self.det_JJt * self._s

    def d(self, phi_d: np.ndarray) -> float:
        """``d(q, phi_d) = psi_d(q) phi_d``.

        Args:
            phi_d: the parameters, ``(l,)``.

        Returns:
            ``d`` at the current state.

        Raises:
            ValueError: if ``phi_d`` is not of shape ``(l,)``.
        """
        return float(self.psi_d() @ _vector(phi_d, self.num_parameters, "phi_d"))

    # -- Jbar_n, eqs (14)-(15) -----------------------------------------------------------------------------
    def psi_n(self, rho: np.ndarray) -> np.ndarray:
        """``(m, l)``: ``Jbar_n^T(q, pi) rho = psi_n(q, rho) pi``; column k is ``Jbar_{n,k}^T rho`` (eq 15).

        Args:
            rho: a joint-space vector, ``(n,)`` (the law's ``tau_n``).

        Returns:
            ``psi_n(q, rho)``, ``(m, l)``.

        Raises:
            ValueError: if ``rho`` is not of shape ``(n,)``.
        """
        rho = _vector(rho, self.num_velocities, "rho")
        # Jbar_{n,k}^T rho = P^T [(nv^T M_k nv) rho - M_k nv (nv . rho)]
        return self._P.T @ (np.outer(rho, self._s) - float(self.nv @ rho) * self._W.T)

    def psi_n_times(self, rho: np.ndarray, phi_n: np.ndarray) -> np.ndarray:
        """``(m,)``: ``psi_n(q, rho) phi_n = Jbar_n(q, phi_n)^T rho`` without forming ``psi_n``:
        ``(s . phi_n) P^T rho - (nv . rho) P^T W^T phi_n`` with ``P = J^T adj(J J^T)``, ``W_k = M_k nv``.

        Args:
            rho: a joint-space vector, ``(n,)`` (not checked: the hot path).
            phi_n: the parameters, ``(l,)`` (not checked).

        Returns:
            ``psi_n(q, rho) phi_n``, ``(m,)``.
        """
        P = self._P
        return float(self._s @ phi_n) * (rho @ P) - float(self.nv @ rho) * ((phi_n @ self._W) @ P)

    def psi_n_transpose_times(self, rho: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """``(l,)``: ``psi_n(q, rho)^T nu = s (rho . P nu) - (nv . rho) W P nu`` without forming ``psi_n``.

        Args:
            rho: a joint-space vector, ``(n,)`` (not checked: the hot path).
            nu: a task-space vector, ``(m,)`` (not checked).

        Returns:
            ``psi_n(q, rho)^T nu``, ``(l,)``.
        """
        P_nu = self._P @ nu
        return float(rho @ P_nu) * self._s - float(self.nv @ rho) * (self._W @ P_nu)

    def jbar_n(self, phi_n: np.ndarray) -> np.ndarray:
        """``(n, m)``: ``Jbar_n = [(nv^T M nv) I - nv nv^T M] J^T adj(J J^T)`` with ``M = M(q, phi_n)`` (B2).

        Args:
            phi_n: the parameters, ``(l,)``.

        Returns:
            ``Jbar_n``, ``(n, m)``.

        Raises:
            ValueError: if ``phi_n`` is not of shape ``(l,)``.
        """
        phi_n = _vector(phi_n, self.num_parameters, "phi_n")
        s, w = float(self._s @ phi_n), phi_n @ self._W
        return s * self._P - np.outer(self.nv, w @ self._P)

    def jbar_estimate(self, phi_d: np.ndarray, phi_n: np.ndarray) -> np.ndarray:
        """``Jbar_hat = Jbar_n(q, phi_n) / d(q, phi_d)`` (eq 12 with estimates, as in eq 22).

        Args:
            phi_d: the parameters of ``d``, ``(l,)``.
            phi_n: the parameters of ``Jbar_n``, ``(l,)``.

        Returns:
            ``Jbar_hat``, ``(n, m)``.

        Raises:
            ValueError: if ``phi_d`` or ``phi_n`` is not of shape ``(l,)``.
        """
        return self.jbar_n(phi_n) / self.d(phi_d)

    def jbar_true(self) -> np.ndarray:
        """``Jbar = M^-1 J^T (J M^-1 J^T)^-1`` (eq 5) with the plant's own ``CalcMassMatrix``."""
        M = self.plant.CalcMassMatrix(self._context)
        MinvJt = np.linalg.solve(M, self.J.T)
        return MinvJt @ np.linalg.inv(self.J @ MinvJt)

    def mass_matrix(self, pi: np.ndarray) -> np.ndarray:
        """``M(q, pi) = sum_k pi_k M_k(q)`` at the current state.

        Args:
            pi: the parameters, ``(l,)``.

        Returns:
            ``M``, ``(n, n)``.

        Raises:
            ValueError: if ``pi`` is not of shape ``(l,)``.
        """
        return np.tensordot(_vector(pi, self.num_parameters, "pi"), self.M_k, axes=1)

    # -- gravity, eq (25) ----------------------------------------------------------------------------------
    @property
    def has_gravity(self) -> bool:
        """Whether gravity does work on the arm (otherwise ``psi_g`` has no columns)."""
        return self._pair_rows.size > 0

    def gravity_vectors(self) -> np.ndarray:
        """``(l, n)``: ``G_k(q)``, ``G = sum_k pi_k G_k`` (paper's sign, ``= -CalcGravityGeneralizedForces``)."""
        if self._gravity is None:
            self._gravity = self.basis.gravity_vectors(self._context)
        return self._gravity

    def psi_g(self) -> np.ndarray:
        """``(m, l_g)``: ``Jbar_n^T G = psi_g(q) phi_g`` with ``phi_g = gravity_parameters(pi)`` (eq 25).

        ``Jbar_n^T G = sum_{k,l} pi_k pi_l Jbar_{n,k}^T G_l``; the column of the pair ``{k, l}`` is
        ``Jbar_{n,k}^T G_l + Jbar_{n,l}^T G_k`` (``k < l``) or ``Jbar_{n,k}^T G_k``. Empty when ``G = 0``.
        """
        m = self.num_task
        if not self.has_gravity:
            return np.zeros((m, 0))
        G = self.gravity_vectors()
        GP, WP, Gnv = G @ self._P, self._W @ self._P, G @ self.nv
        T = self._s[:, None, None] * GP[None, :, :] - WP[:, None, :] * Gnv[None, :, None]  # T[k, l] = Jbar_{n,k}^T G_l
        i, j = self._pair_rows, self._pair_cols
        columns = T[i, j] + np.where((i != j)[:, None], T[j, i], 0.0)
        return columns.T

    def gravity_parameters(self, pi: np.ndarray) -> np.ndarray:
        """``phi_g(pi)``: the products ``pi_k pi_l`` in the column order of ``psi_g`` (``gravity_parameter_names``).

        Args:
            pi: the parameters, ``(l,)``.

        Returns:
            ``phi_g``, ``(l_g,)``.

        Raises:
            ValueError: if ``pi`` is not of shape ``(l,)``.
        """
        pi = _vector(pi, self.num_parameters, "pi")
        return pi[self._pair_rows] * pi[self._pair_cols]
