"""Inertia-conditioning monitor: how ill-conditioned M(q) is, and how much an estimate of M_m helps.

:func:`condition_number_bound` bounds ``cond_2(M(q) + diag(a_hat))`` over the whole workspace and the whole
estimate box ``beta <= a_hat_i <= beta_max`` of ACPP, from the model alone; the monitor can show that bound
beside the measured condition number along a run (``condition_bound``).
"""

from __future__ import annotations

import itertools
import numbers
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import BasicVector, Context, LeafSystem, ValueProducer

from acpp_drake import validation
from acpp_drake.arms.dynamics import RigidBodyTerms
from acpp_drake.arms.plants import plant_reflected_inertia

__all__ = [
    "EIGENVALUE_MARGIN",
    "MAX_ENUMERATED_CORNERS_DIMENSION",
    "ROUNDING_MARGIN",
    "ConditionBound",
    "InertiaConditioningMonitor",
    "condition_number_bound",
    "estimated_min_eigenvalues",
]

ROUNDING_MARGIN = 1e-9
"""Relative margin added to :attr:`ConditionBound.lambda_max_bound`: it covers the floating-point rounding of
the few hundred sums, products and norms behind it (each ~1e-16 relative), so the reported bound is an
upper bound of the exact-arithmetic one, not only of its rounded value."""
EIGENVALUE_MARGIN = 1e-12
"""Absolute margin, relative to the matrix's norm, taken off a computed smallest eigenvalue used as a lower
bound (:attr:`ConditionBound.links_lambda_min_bound`): ``eigvalsh`` is backward stable, its error a small
multiple of ``n eps ||A||`` (~1e-15 here)."""
MAX_ENUMERATED_CORNERS_DIMENSION = 10
"""Up to this many velocities, :func:`condition_number_bound` evaluates every corner of the estimate box
(``2^n``) at each sampled ``q``; above it, a greedy corner search (still a lower bound of the maximum)."""
_SUPPORTED_JOINTS = ("revolute", "prismatic", "weld")


@dataclass(frozen=True)
class ConditionBound:
    """What :func:`condition_number_bound` found: ``sampled_max <= max cond(M(q) + diag(a)) <= bound``.

    ``bound`` is rigorous for every ``q`` within the joint limits and every ``a`` in the box
    ``[beta, beta_max]^n``: ``bound = lambda_max_bound / lambda_min_bound`` (rounded up).
    ``lambda_max_bound >= lambda_max(M(q) + diag(a))`` and ``lambda_min_bound <= lambda_min(M(q) + diag(a))``
    for all of them (``lambda_min_bound = links_lambda_min_bound + beta + min R``, ``links_lambda_min_bound``
    a q-independent lower bound of ``lambda_min`` of the links' mass matrix, ``R`` the plant's own reflected
    inertia); ``trace_bound`` is the looser, trace-based ``lambda_max`` bound, for comparison.
    ``sampled_max`` is the largest condition number found at ``num_samples`` random ``q`` (seed ``seed``)
    with ``a`` at the worst corner of the box for that ``q`` (``corners``: ``"all"`` = every corner
    evaluated, exact for that ``q``; ``"greedy"`` = a local corner search); ``sampled_argmax_q`` and
    ``sampled_argmax_a`` are where it was found. The true maximum lies between ``sampled_max`` and ``bound``.

    Args:
        bound: the rigorous upper bound ``lambda_max_bound / lambda_min_bound`` of the condition number (rounded
            up).
        sampled_max: the largest condition number found at the ``num_samples`` random ``q``, with ``a`` at the
            worst corner of the box for that ``q`` (as ``corners`` finds it).
        lambda_max_bound: an upper bound [kg m^2] of ``lambda_max(M(q) + diag(a))`` over the joint limits and
            the box.
        lambda_min_bound: a lower bound [kg m^2] of ``lambda_min(M(q) + diag(a))``, ``links_lambda_min_bound +
            beta + min R``.
        links_lambda_min_bound: a q-independent lower bound [kg m^2] of ``lambda_min`` of the links' mass matrix.
        trace_bound: the looser, trace-based bound [kg m^2] of ``lambda_max``, for comparison.
        beta: the box's lower end [kg m^2].
        beta_max: the box's upper end [kg m^2].
        num_samples: the number of sampled ``q``.
        seed: the sampling's seed.
        corners: how the worst corner was found at each ``q``: ``"all"`` (every corner evaluated, exact for that
            ``q``) or ``"greedy"`` (a local corner search).
        sampled_argmax_q: the ``q`` [rad] where ``sampled_max`` was found.
        sampled_argmax_a: the ``a`` [kg m^2] (a corner of the box) where ``sampled_max`` was found.
    """

    bound: float
    sampled_max: float
    lambda_max_bound: float
    lambda_min_bound: float
    links_lambda_min_bound: float
    trace_bound: float
    beta: float
    beta_max: float
    num_samples: int
    seed: int
    corners: str
    sampled_argmax_q: tuple[float, ...]
    sampled_argmax_a: tuple[float, ...]


def _check_box(beta, beta_max) -> tuple[float, float]:
    beta = validation.positive_scalar(beta, "beta")
    if isinstance(beta_max, bool) or not isinstance(beta_max, numbers.Real):
        raise TypeError(f"beta_max: expected a real number, got {type(beta_max).__name__}")
    beta_max = float(beta_max)
    if not np.isfinite(beta_max):
        raise ValueError(f"beta_max: must be finite, got {beta_max}")
    if beta_max < beta:
        raise ValueError(f"beta_max: must be >= beta ({beta}), got {beta_max}")
    return beta, beta_max


def _check_count(value, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__}")
    if value < minimum:
        raise ValueError(f"{name}: must be >= {minimum}, got {value}")
    return int(value)


def _central_inertia(body) -> tuple[float, np.ndarray, float, float]:
    """``(m, p_BoBcm in B, lambda_max, lambda_min)`` of ``body``'s rotational inertia about its centre of mass
    (default parameters); ``lambda_min`` is lowered by ``EIGENVALUE_MARGIN`` times ``lambda_max`` (kept >= 0)."""
    inertia = body.default_spatial_inertia()
    mass = float(inertia.get_mass())
    com = np.asarray(inertia.get_com(), dtype=float)
    if mass == 0.0:  # no parallel-axis term: the rotational inertia is the same about every point
        com = np.zeros(3)
        rotational = inertia.CalcRotationalInertia().CopyToFullMatrix3()
    else:
        rotational = inertia.Shift(com).CalcRotationalInertia().CopyToFullMatrix3()
    if not (np.isfinite(mass) and np.all(np.isfinite(com)) and np.all(np.isfinite(rotational))):
        raise ValueError(f"plant: body {body.name()!r} has a non-finite (NaN) spatial inertia")
    eigenvalues = np.linalg.eigvalsh(0.5 * (rotational + rotational.T))
    largest = max(float(eigenvalues[-1]), 0.0)
    smallest = max(float(eigenvalues[0]) - EIGENVALUE_MARGIN * largest, 0.0)
    return mass, com, largest, smallest


def _joint_travel(joint) -> float:
    """The largest ``|q|`` a prismatic joint reaches within its limits (inf without a finite limit)."""
    return float(max(abs(joint.position_lower_limits()[0]), abs(joint.position_upper_limits()[0])))


def _link_inertia_bounds(plant: MultibodyPlant) -> tuple[np.ndarray, float]:
    """``(K, mu)``, both independent of q: ``K`` (n x n, entries >= 0) with ``v^T M_L(q) v <= |v|^T K |v|`` and
    ``mu >= 0`` with ``lambda_min(M_L(q)) >= mu``, for every q (``M_L``: the links' part of the mass matrix).

    Walks the kinematic tree outward from the world (a depth-first search over the joints, each crossed in
    whichever direction leads away from the world). Between two movable joints the bodies form one rigid
    "segment" (welds are composed exactly); a segment starts at the origin of the outboard frame of the
    movable joint that opened it (a point on a revolute axis), and the current start point ``S`` and the
    opening revolute axis are kept expressed in the current body's frame. Each movable joint ``j`` inboard of
    the current segment carries ``base_j``, a bound on the distance from its axis to ``S``: the perpendicular
    component of its own segment, plus the full length of every later segment and every prismatic travel
    (triangle inequality). At each body ``b`` the bound ``r_jb`` on the distance from axis ``j`` to the
    centre of mass ``c_b`` is ``|u_j x (c_b - S)|`` if ``j`` opened the current segment, otherwise
    ``base_j + |c_b - S|``; a prismatic column has norm 1 exactly. ``K += lambda_max(I_b) e_b e_b^T + m_b
    r_b r_b^T`` with ``e_b`` the indicator of the revolute joints inboard of ``b``. ``mu`` is
    ``lambda_min(E^T C E)`` (see :func:`condition_number_bound`, step 2) when every movable joint is
    revolute, else 0.
    """
    n = plant.num_velocities()
    K = np.zeros((n, n))
    floor = np.zeros(n)  # C: per opening joint, the sum of lambda_min(I_b) over the bodies of its segment
    paths = np.zeros((n, n))  # E: E[j, k] = 1 if joint k is joint j or inboard of it
    all_revolute = True
    joints_at: dict[int, list] = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.type_name() not in _SUPPORTED_JOINTS:
            raise ValueError(
                f"plant: joint {joint.name()!r} is of type {joint.type_name()!r}; condition_number_bound handles "
                f"only {', '.join(_SUPPORTED_JOINTS)} joints"
            )
        for body in (joint.parent_body(), joint.child_body()):
            joints_at.setdefault(int(body.index()), []).append(joint)

    world = plant.world_body()
    visited = {int(world.index())}
    used_joints: set[int] = set()
    # Stack entries: (body, S in the body's frame, opening axis in the body's frame or None,
    #                 opening joint's velocity index or None, ancestors [(velocity index, is revolute, base)]).
    stack = [(world, np.zeros(3), None, None, [])]
    while stack:
        body, start, axis, opener, ancestors = stack.pop()
        if ancestors:  # the world and the bodies welded to it have J = 0: nothing to add
            mass, com, largest, smallest = _central_inertia(body)
            r = np.zeros(n)
            e = np.zeros(n)
            offset = float(np.linalg.norm(com - start))
            for velocity, revolute, base in ancestors:
                if not revolute:
                    r[velocity] = 1.0
                    continue
                e[velocity] = 1.0
                if velocity == opener:  # c_b lies in the segment this joint opened: its perpendicular distance
                    r[velocity] = float(np.linalg.norm(np.cross(axis, com - start)))
                else:
                    r[velocity] = base + offset
            K += largest * np.outer(e, e)
            if mass > 0.0:
                with np.errstate(invalid="ignore"):  # inf * 0 (unbounded prismatic travel): that entry is 0
                    K += mass * np.nan_to_num(np.outer(r, r), nan=0.0, posinf=np.inf)
            floor[opener] += smallest
        for joint in joints_at.get(int(body.index()), []):
            if int(joint.index()) in used_joints:
                continue
            used_joints.add(int(joint.index()))
            outward = joint.parent_body().index() == body.index()
            inboard_frame, outboard_frame = (joint.frame_on_parent(), joint.frame_on_child())
            if not outward:  # a joint declared with the outboard body as its parent
                inboard_frame, outboard_frame = outboard_frame, inboard_frame
            child = outboard_frame.body()
            if int(child.index()) in visited:
                raise ValueError(f"plant: joint {joint.name()!r} closes a kinematic loop; only trees are handled")
            visited.add(int(child.index()))
            X_BI = inboard_frame.GetFixedPoseInBodyFrame()  # B = this body, I = the joint's frame on it
            X_CO = outboard_frame.GetFixedPoseInBodyFrame()  # C = the outboard body, O = its joint frame
            kind = joint.type_name()
            if kind == "weld":
                X_IO = joint.X_FM() if outward else joint.X_FM().inverse()
                X_CB = X_CO.multiply(X_IO.inverse()).multiply(X_BI.inverse())
                new_axis = None if axis is None else X_CB.rotation().multiply(axis)
                stack.append((child, X_CB.multiply(start), new_axis, opener, ancestors))
                continue
            exit_point = X_BI.translation()
            segment = float(np.linalg.norm(exit_point - start))
            travel = _joint_travel(joint) if kind == "prismatic" else 0.0
            grown = []
            for velocity, revolute, base in ancestors:
                if revolute and velocity == opener:
                    base = float(np.linalg.norm(np.cross(axis, exit_point - start)))
                else:
                    base = base + segment
                grown.append((velocity, revolute, base + travel))
            velocity = joint.velocity_start()
            new_axis = None
            if kind == "revolute":
                # The axis has the same components in the joint's frames F and M.
                new_axis = X_CO.rotation().multiply(np.asarray(joint.revolute_axis(), dtype=float))
                new_axis = new_axis / np.linalg.norm(new_axis)
            else:
                all_revolute = False
            grown.append((velocity, kind == "revolute", 0.0))
            for inboard, _, _ in grown:
                paths[velocity, inboard] = 1.0
            stack.append((child, X_CO.translation(), new_axis, velocity, grown))
    for index in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(index))
        if int(body.index()) not in visited:
            raise ValueError(f"plant: body {body.name()!r} is not connected to the world by joints")
    mu = 0.0
    if all_revolute:
        A = paths.T @ np.diag(floor) @ paths
        eigenvalues = np.linalg.eigvalsh(A)
        mu = max(float(eigenvalues[0]) - EIGENVALUE_MARGIN * float(eigenvalues[-1]), 0.0)
    return K, mu


def _sampling_box(plant: MultibodyPlant) -> tuple[np.ndarray, np.ndarray]:
    """The joint-limit box that ``q`` is sampled in; an infinite side is replaced by a 2 pi span (both
    infinite: ``[-pi, pi]``; one finite: ``[lower, lower + 2 pi]`` or ``[upper - 2 pi, upper]``)."""
    lower = np.array(plant.GetPositionLowerLimits(), dtype=float)
    upper = np.array(plant.GetPositionUpperLimits(), dtype=float)
    both = ~np.isfinite(lower) & ~np.isfinite(upper)
    lower[both], upper[both] = -np.pi, np.pi
    lower = np.where(np.isfinite(lower), lower, upper - 2.0 * np.pi)
    upper = np.where(np.isfinite(upper), upper, lower + 2.0 * np.pi)
    return lower, upper


def _conditions(matrices: np.ndarray) -> np.ndarray:
    """``lambda_max / lambda_min`` of a stack of symmetric positive-definite matrices (= their cond_2)."""
    eigenvalues = np.linalg.eigvalsh(matrices)
    return eigenvalues[..., -1] / eigenvalues[..., 0]


def _worst_corner(M: np.ndarray, beta: float, beta_max: float, corners: np.ndarray | None) -> tuple[float, np.ndarray]:
    """The largest ``cond(M + diag(a))`` over the corners ``a`` of the box, and that corner."""
    n = M.shape[0]
    diagonal = np.arange(n)
    if corners is not None:
        stack = np.repeat(M[None], len(corners), axis=0)
        stack[:, diagonal, diagonal] += corners
        values = _conditions(stack)
        best = int(np.argmax(values))
        return float(values[best]), corners[best]
    # Greedy: from the better of all-beta / all-beta_max, flip the coordinate that helps most, while one does.
    candidates = [np.full(n, beta), np.full(n, beta_max)]
    values = [_conditions(M + np.diag(a)) for a in candidates]
    corner, value = (candidates[0], values[0]) if values[0] >= values[1] else (candidates[1], values[1])
    while True:
        flips = np.repeat(corner[None], n, axis=0)
        flips[diagonal, diagonal] = np.where(corner[diagonal] == beta, beta_max, beta)
        stack = np.repeat(M[None], n, axis=0)
        stack[:, diagonal, diagonal] += flips
        flip_values = _conditions(stack)
        best = int(np.argmax(flip_values))
        if flip_values[best] <= value:
            return float(value), corner
        corner, value = flips[best], float(flip_values[best])


def condition_number_bound(
    plant: MultibodyPlant, beta, beta_max, *, num_samples: int = 2000, seed: int = 0
) -> ConditionBound:
    """A rigorous upper bound of ``cond_2(M(q) + diag(a))`` over every ``q`` within the joint limits and every
    ``a`` with ``beta <= a_i <= beta_max`` (ACPP's estimate box), and the sampled maximum beside it.

    ``plant`` is a finalized MultibodyPlant with revolute, prismatic and weld joints only (any other type:
    ``ValueError`` naming it), a tree rooted at the world; ``M(q)`` is its ``CalcMassMatrix`` with default
    parameters: the links plus the diagonal reflected rotor inertia ``R`` of its actuators (zero for the
    link-only control plant). Revolute joints may turn without limit; a prismatic joint's travel comes from
    its limits (an infinite one gives ``bound = inf``).

    Derivation (``M = M_L(q) + diag(R)``, ``M_L`` the links' part, ``D = diag(a)``, ``n`` velocities):

    1. ``M_L + diag(R) + D`` is symmetric positive definite (``M_L`` is PSD, ``R >= 0``, ``a >= beta > 0``), so
       ``cond_2 = lambda_max / lambda_min`` and the two can be bounded apart.
    2. Lower: ``lambda_min(M_L + diag(R + a)) >= lambda_min(M_L) + min_i (R_i + a_i) >= mu + beta + min_i R_i``
       (Weyl), with ``mu <= lambda_min(M_L(q))`` for all q from the rotational kinetic energy alone, when every
       movable joint is revolute (else ``mu = 0``, from ``M_L >= 0``): ``v^T M_L v >= sum_j c_j |s_j|^2``,
       where ``s_j = sum_{k in path(j)} u_k v_k`` is the angular velocity of the rigid segment that joint ``j``
       opens and ``c_j`` the sum of ``lambda_min(I_b)`` over its bodies; and ``|v|^2 = sum_j |s_j -
       s_parent(j)|^2`` since ``s_j - s_parent(j) = u_j v_j`` with ``|u_j| = 1``. Per Cartesian component ``x``
       of the ``s_j``, ``x^T C x >= mu |D x|^2`` with ``(D x)_j = x_j - x_parent(j)``, ``D^-1 = E`` (``E_jk = 1``
       if ``k`` is ``j`` or inboard of it), so ``mu = lambda_min(E^T C E)``, whatever the axes' directions
       (parallel axes attain it). This needs no sampling; it is near ``min_q lambda_min(M_L)`` when rotational
       inertia dominates the smallest eigenvalue (planar3: 0.280 vs 0.313 sampled) and tiny otherwise
       (LBR4+: 4.1e-5, with its link 7's ``lambda_min(I) = 4e-5``).
    3. Upper: ``v^T M_L v = sum_b (w_b^T I_b w_b + m_b |c'_b|^2)`` over the bodies ``b``, with ``I_b`` the
       rotational inertia about the centre of mass ``c_b``, ``w_b = J_w,b v`` and ``c'_b = J_v,b v`` (no cross
       term about the centre of mass). ``w_b`` is a sum of unit revolute axes times ``v_j``, so
       ``|w_b| <= e_b . |v|`` (``e_b``: 1 at each revolute joint inboard of ``b``). Column ``j`` of ``J_v,b`` is
       the unit axis (prismatic) or ``u_j x (c_b - o_j)`` (revolute, ``o_j`` on the axis), of norm at most
       ``r_jb``, a q-independent bound of the distance from axis ``j`` to ``c_b``: the perpendicular part of the
       rigid offset to the next movable joint, plus the lengths of every later rigid offset (welds composed)
       and every prismatic travel ``max |q|`` on the way to ``c_b`` (triangle inequality). So
       ``|c'_b| <= r_b . |v|``.
    4. Hence ``v^T (M + D) v <= |v|^T K' |v|`` with ``K' = sum_b [lambda_max(I_b) e_b e_b^T + m_b r_b r_b^T] +
       diag(R) + beta_max I``, a non-negative matrix, and ``lambda_max(M + D) <= lambda_max(K')`` (the maximum
       of ``x^T K' x`` over unit ``x`` is attained at ``x >= 0``, Perron-Frobenius). ``lambda_max(K')`` is
       itself bounded rigorously by Collatz-Wielandt, ``max_i (K' x)_i / x_i`` for the computed Perron
       vector ``x > 0``, times ``1 + ROUNDING_MARGIN``: that is ``lambda_max_bound``.
    5. ``bound = lambda_max_bound / (mu + beta + min_i R_i)``. ``trace(K')`` (the trace route: ``lambda_max(M_L) <=
       trace(M_L) <= sum_b [lambda_max(I_b) |J_w,b|_F^2 + m_b |J_v,b|_F^2]``) is the looser ``trace_bound``.

    Both eigenvalue bounds are exact for one revolute joint carrying an isotropic inertia ``I`` at distance
    ``r`` (``M = m r^2 + I``, ``mu = I``), and ``lambda_max_bound`` is attained by a stretched planar arm
    (planar3 at ``q = 0``); ``bound`` itself is loose, as the extremes of ``lambda_max`` and ``lambda_min`` are
    taken apart (one joint: ``bound = (m r^2 + I + beta_max) / (I + beta)``, the true value is 1). For the
    LBR4+ link-only model, ``beta = 0.015``: 427 (``beta_max = 0.5``) and 726 (``beta_max = 5``), against
    sampled maxima 224 and 523; ``lambda_max_bound - beta_max`` is 5.9 against a sampled
    ``max lambda_max(M) = 2.9``, ``mu = 4.1e-5`` against a sampled ``min lambda_min(M) = 6.9e-5``.

    Sampled maximum: ``q`` uniform in the limits (infinite: see below) at ``num_samples`` points (generator
    ``numpy.random.default_rng(seed)``). For a fixed ``q``, ``a -> cond(M + diag(a))`` is quasiconvex (its
    sublevel set ``{a : lambda_max - t lambda_min <= 0}`` is convex: ``lambda_max`` is convex in ``a``,
    ``lambda_min`` concave), so its maximum over the box is at a corner; no single corner is the worst for
    every ``q`` (all-beta beats all-beta_max, since adding ``c I`` lowers ``(l_max + c) / (l_min + c)``, but a
    mixed corner with ``beta_max`` on the heavy joints is worse still). Up to
    ``MAX_ENUMERATED_CORNERS_DIMENSION`` velocities every one of the ``2^n`` corners is evaluated (the exact
    maximum over ``a`` at that ``q``), above it a greedy corner search. Either way ``sampled_max`` is a lower
    bound of the true maximum. A joint with both limits infinite is sampled in ``[-pi, pi]`` (which covers a
    revolute joint), one with one infinite limit in a ``2 pi`` span from the finite one.

    Raises ``TypeError``/``ValueError`` naming the parameter: ``beta`` finite and > 0, ``beta_max`` finite and
    ``>= beta``, ``num_samples`` an integer >= 1, ``seed`` an integer >= 0, ``plant`` finalized (q and v of
    equal size).

    Args:
        plant: the finalized plant whose ``M(q)`` is bounded (q and v of equal size; revolute, prismatic and weld
            joints).
        beta: the box's lower end [kg m^2] (> 0).
        beta_max: the box's upper end [kg m^2] (``>= beta``).
        num_samples: the number of sampled ``q`` (an integer >= 1).
        seed: the sampling's seed (an integer >= 0).

    Returns:
        the bound, the sampled maximum and their ingredients.

    Raises:
        TypeError: for an argument of the wrong kind (a ``plant`` that is not a MultibodyPlant, a ``beta`` or
            ``beta_max`` that is not a real number, a ``num_samples`` or ``seed`` that is not an integer).
        ValueError: for a bad value (``beta`` not finite and > 0, ``beta_max`` not finite and ``>= beta``,
            ``num_samples`` below 1, ``seed`` below 0, a ``plant`` not finalized or with q and v of unequal size),
            a joint other than revolute, prismatic or weld, a kinematic loop, a body not connected to the world,
            or a non-finite spatial inertia.
    """
    validation.finalized_plant(plant, "plant")
    beta, beta_max = _check_box(beta, beta_max)
    num_samples = _check_count(num_samples, "num_samples", 1)
    seed = _check_count(seed, "seed", 0)
    n = plant.num_velocities()
    reflected = plant_reflected_inertia(plant)

    K, mu = _link_inertia_bounds(plant)
    K = K + np.diag(np.maximum(reflected, 0.0)) + beta_max * np.eye(n)  # diag(R) <= diag(max(R, 0))
    trace_bound = float(np.trace(K)) * (1.0 + ROUNDING_MARGIN)  # inf with an unbounded prismatic travel
    if np.all(np.isfinite(K)):
        _eigenvalues, eigenvectors = np.linalg.eigh(K)
        perron = np.abs(eigenvectors[:, -1])
        perron = np.maximum(perron, 1e-3 * perron.max())  # Collatz-Wielandt needs x > 0 (any such x is valid)
        lambda_max_bound = float(np.max(K @ perron / perron)) * (1.0 + ROUNDING_MARGIN)
        lambda_max_bound = min(lambda_max_bound, trace_bound)
    else:
        lambda_max_bound = float("inf")
    lambda_min_bound = mu + beta + float(reflected.min())
    # (R < 0, which Drake should not allow, could make the lower bound useless: then no finite bound.)
    bound = float(np.nextafter(lambda_max_bound / lambda_min_bound, np.inf)) if lambda_min_bound > 0.0 else float("inf")

    lower, upper = _sampling_box(plant)
    samples = np.random.default_rng(seed).uniform(lower, upper, size=(num_samples, plant.num_positions()))
    corners = None
    if n <= MAX_ENUMERATED_CORNERS_DIMENSION:
        corners = np.array(list(itertools.product((beta, beta_max), repeat=n)), dtype=float)
    context = plant.CreateDefaultContext()
    sampled_max, argmax_q, argmax_a = -np.inf, samples[0], np.full(n, beta)
    for q in samples:
        plant.SetPositions(context, q)
        value, corner = _worst_corner(plant.CalcMassMatrix(context), beta, beta_max, corners)
        if value > sampled_max:
            sampled_max, argmax_q, argmax_a = value, q, corner
    return ConditionBound(
        bound=bound,
        sampled_max=float(sampled_max),
        lambda_max_bound=lambda_max_bound,
        lambda_min_bound=lambda_min_bound,
        links_lambda_min_bound=mu,
        trace_bound=trace_bound,
        beta=beta,
        beta_max=beta_max,
        num_samples=num_samples,
        seed=seed,
        corners="all" if corners is not None else "greedy",
        sampled_argmax_q=tuple(float(x) for x in argmax_q),
        sampled_argmax_a=tuple(float(x) for x in argmax_a),
    )


def _check_condition_bound(value, with_estimate: bool) -> float | None:
    if value is None:
        return None
    if not with_estimate:
        raise ValueError("condition_bound: needs with_estimate=True (it bounds cond(M + diag(a_m_hat)))")
    if isinstance(value, ConditionBound):
        value = value.bound
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"condition_bound: expected a real number or a ConditionBound, got {type(value).__name__}")
    value = float(value)
    if not np.isfinite(value) or value < 1.0:
        raise ValueError(f"condition_bound: must be finite and >= 1 (a condition number), got {value}")
    return value


class InertiaConditioningMonitor(LeafSystem):
    """Reports the singular values and the 2-norm condition number of ``M(q)`` of ``plant``, and, with
    ``with_estimate``, the condition number and smallest eigenvalue of ``M(q) + diag(a_m_hat)``.

    ``plant`` is the model whose ``M`` is reported (for the ACPP paper's figs 5-6: the nominal, link-only
    model). Outputs are computed when evaluated (e.g. by a logger), with direct feedthrough; all of one sample
    come from one evaluation of ``M`` and one SVD of each matrix (a cache entry on the inputs).

    .. pydrake_system::

        name: InertiaConditioningMonitor
        input_ports:
        - estimated_state
        - actuator_inertia_estimate (with_estimate only)
        output_ports:
        - singular_values
        - condition_number
        - estimated_condition_number (with_estimate only)
        - estimated_min_eigenvalue (with_estimate only)
        - estimated_condition_number_bound (condition_bound only)

    ``singular_values`` are sorted in decreasing order. ``M + diag(a_m_hat)`` may be indefinite when an
    estimate is negative; its condition number is then still ``sigma_max / sigma_min`` and
    ``estimated_min_eigenvalue`` is negative.

    ``condition_bound`` (with ``with_estimate`` only; a number >= 1, or a :class:`ConditionBound`, whose
    ``bound`` is used) adds the output ``estimated_condition_number_bound``: that constant, to log beside
    ``estimated_condition_number`` (e.g. the :func:`condition_number_bound` of ``plant`` for the projection's
    box, which ``estimated_condition_number`` then never exceeds while the estimate stays in the box). It
    depends on no input.

    Args:
        plant: the model whose ``M`` is reported (finalized, fully actuated).
        with_estimate: add the ``actuator_inertia_estimate`` input and the estimated outputs.
        condition_bound: a number >= 1 or a :class:`ConditionBound` (its ``bound``), output as
            ``estimated_condition_number_bound`` (with ``with_estimate`` only), or None.

    Raises:
        TypeError: for a plant that is not a MultibodyPlant or a ``condition_bound`` that is not a number.
        ValueError: for a plant that is not finalized or not fully actuated, or a ``condition_bound`` given
            without ``with_estimate``, not finite or below 1.
    """

    def __init__(
        self, plant: MultibodyPlant, with_estimate: bool = True, condition_bound: float | ConditionBound | None = None
    ):
        super().__init__()
        self.set_name("inertia_conditioning_monitor")
        condition_bound = _check_condition_bound(condition_bound, with_estimate)
        self._terms = RigidBodyTerms(plant)
        n = self._terms.num_velocities
        self._state = self.DeclareVectorInputPort("estimated_state", 2 * n)
        self._estimate = self.DeclareVectorInputPort("actuator_inertia_estimate", n) if with_estimate else None
        inputs = {
            self.input_port_ticket(port.get_index()) for port in (self._state, self._estimate) if port is not None
        }
        producer = ValueProducer(
            allocate=lambda: Value[object](None),
            calc=lambda context, value: value.set_value(self._calc_spectra(context)),
        )
        self._spectra = self.DeclareCacheEntry("spectra", producer, inputs)
        self.DeclareVectorOutputPort("singular_values", n, self._output("singular_values"))
        self.DeclareVectorOutputPort("condition_number", 1, self._output("condition_number"))
        if with_estimate:
            self.DeclareVectorOutputPort("estimated_condition_number", 1, self._output("estimated_condition_number"))
            self.DeclareVectorOutputPort("estimated_min_eigenvalue", 1, self._output("estimated_min_eigenvalue"))
        self._condition_bound = condition_bound
        if condition_bound is not None:
            self.DeclareVectorOutputPort(
                "estimated_condition_number_bound",
                1,
                self._calc_condition_bound,
                prerequisites_of_calc={self.nothing_ticket()},
            )

    @property
    def condition_bound(self) -> float | None:
        """The constant of ``estimated_condition_number_bound``, or None without that output."""
        return self._condition_bound

    def _calc_spectra(self, context: Context) -> dict:
        """Every output of one sample from one ``M`` and one SVD of each matrix (a cache entry on the inputs)."""
        self._terms.set_full_state(self._state.Eval(context))
        M = self._terms.mass_matrix()
        sigma = np.linalg.svd(M, compute_uv=False)
        spectra = {"singular_values": sigma, "condition_number": [_condition(sigma, M)]}
        if self._estimate is not None:
            M_hat = M + np.diag(self._estimate.Eval(context))
            spectra["estimated_condition_number"] = [_condition(np.linalg.svd(M_hat, compute_uv=False), M_hat)]
            spectra["estimated_min_eigenvalue"] = [np.linalg.eigvalsh(M_hat)[0]]
        return spectra

    def _output(self, name: str):
        def calc(context: Context, output: BasicVector) -> None:
            output.SetFromVector(self._spectra.Eval(context)[name])

        return calc

    def _calc_condition_bound(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector([self._condition_bound])


def _condition(singular_values: np.ndarray, matrix: np.ndarray) -> float:
    """``numpy.linalg.cond(matrix)`` from its singular values (the same division, the same inf for a
    singular matrix): the monitor computes the SVD once for both outputs."""
    with np.errstate(all="ignore"):
        ratio = singular_values[0] / singular_values[-1]
    return float("inf") if np.isnan(ratio) and not np.isnan(matrix).any() else float(ratio)


def estimated_min_eigenvalues(plant: MultibodyPlant, q, estimate) -> np.ndarray:
    """The smallest eigenvalue of ``M(q_k) + diag(a_hat_k)`` at every sample ``k`` (rows of ``q`` and
    ``estimate``), with ``M`` of ``plant``: the :class:`InertiaConditioningMonitor`'s
    ``estimated_min_eigenvalue`` computed after a run from its ``q`` and ``estimate`` logs, equal to it bit for
    bit (the same matrices, the same ``eigvalsh``). A loop run without the monitor (whose Python outputs cost
    ~60 us per logged sample) gets the same number this way, for ~5-10 us per sample.

    Args:
        plant: the finalized plant whose ``M`` is used.
        q: the positions [rad], ``(samples, n)``.
        estimate: the rotor-inertia estimates [kg m^2], ``(samples, n)``.

    Returns:
        the smallest eigenvalue at each sample [kg m^2], ``(samples,)``.

    Raises:
        TypeError: if ``plant`` is not a MultibodyPlant.
        ValueError: if it is not finalized, or ``q`` or ``estimate`` has the wrong shape.
    """
    validation.finalized_plant(plant)
    n = plant.num_positions()
    q, estimate = np.asarray(q, dtype=float), np.asarray(estimate, dtype=float)
    if q.ndim != 2 or q.shape[1] != n:
        raise ValueError(f"q: expected shape (samples, {n}), got {q.shape}")
    if estimate.shape != (q.shape[0], plant.num_velocities()):
        raise ValueError(f"estimate: expected shape ({q.shape[0]}, {plant.num_velocities()}), got {estimate.shape}")
    context = plant.CreateDefaultContext()
    matrices = np.empty((q.shape[0], n, n))
    for k, (row, a_hat) in enumerate(zip(q, estimate)):
        plant.SetPositions(context, row)
        matrices[k] = plant.CalcMassMatrix(context) + np.diag(a_hat)  # as the monitor forms M_hat
    return np.linalg.eigvalsh(matrices)[:, 0]
