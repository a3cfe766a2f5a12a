"""Inertial parameters of a rigid body: the ten Slotine-Li parameters, the pseudo-inertia matrix and its
basis, physical consistency, and conversions to and from Drake's SpatialInertia.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import SpatialInertia, UnitInertia

__all__ = [
    "BASIS",
    "BASIS_FLAT",
    "BASIS_INVERSE",
    "BASIS_INVERSE_C",
    "DUAL_FLAT",
    "PARAMETER_NAMES",
    "dual_matrices",
    "dual_matrix",
    "is_physically_consistent",
    "parameters_from_pseudo_inertia",
    "parameters_from_pseudo_inertias",
    "parameters_from_spatial_inertia",
    "pseudo_inertia",
    "pseudo_inertias",
    "rotational_inertia_matrix",
    "spatial_inertia",
]

PARAMETER_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")
"""The 10 inertial parameters of one body, in order."""


# --------------------------------------------------------------------------------------------------------
# One body's parameters: pseudo-inertia and SpatialInertia
# --------------------------------------------------------------------------------------------------------


def _body_vector(pi_i, name: str = "pi_i") -> np.ndarray:
    array = np.asarray(pi_i, dtype=float)
    if array.shape != (10,):
        raise ValueError(f"{name}: expected the 10 parameters {PARAMETER_NAMES}, got shape {array.shape}")
    return array


def rotational_inertia_matrix(pi_i) -> np.ndarray:
    """The 3x3 rotational inertia about ``Bo`` of a body's parameters.

    Args:
        pi_i: the body's 10 parameters (:data:`PARAMETER_NAMES`).

    Returns:
        ``I`` [kg m^2], ``(3, 3)``, symmetric.

    Raises:
        ValueError: if ``pi_i`` is not of shape ``(10,)``.
    """
    _, _, _, _, xx, yy, zz, xy, xz, yz = _body_vector(pi_i)
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def pseudo_inertia(pi_i) -> np.ndarray:
    """``P = [[0.5 tr(I) 1 - I, h], [h^T, m]]`` (4x4, symmetric) of a body's parameters.

    Args:
        pi_i: the body's 10 parameters (:data:`PARAMETER_NAMES`).

    Returns:
        ``P``, ``(4, 4)``.

    Raises:
        ValueError: if ``pi_i`` is not of shape ``(10,)``.
    """
    pi_i = _body_vector(pi_i)
    I = rotational_inertia_matrix(pi_i)
    P = np.empty((4, 4))
    P[:3, :3] = 0.5 * np.trace(I) * np.eye(3) - I
    P[:3, 3] = P[3, :3] = pi_i[1:4]
    P[3, 3] = pi_i[0]
    return P


def parameters_from_pseudo_inertia(P) -> np.ndarray:
    """The inverse of :func:`pseudo_inertia`: ``I = tr(Sigma) 1 - Sigma``, ``h``, ``m``.

    Args:
        P: a 4x4 pseudo-inertia (symmetrized here).

    Returns:
        the body's 10 parameters.

    Raises:
        ValueError: if ``P`` is not of shape ``(4, 4)``.
    """
    P = np.asarray(P, dtype=float)
    if P.shape != (4, 4):
        raise ValueError(f"P: expected a 4x4 pseudo-inertia, got shape {P.shape}")
    P = 0.5 * (P + P.T)
    Sigma = P[:3, :3]
    I = np.trace(Sigma) * np.eye(3) - Sigma
    return np.array([P[3, 3], *P[:3, 3], I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])


def parameters_from_spatial_inertia(M: SpatialInertia) -> np.ndarray:
    """A body's 10 parameters from Drake's ``SpatialInertia`` about ``Bo``, expressed in ``B``.

    Args:
        M: the spatial inertia about ``Bo``, expressed in ``B``.

    Returns:
        the body's 10 parameters (:data:`PARAMETER_NAMES`), SI units.
    """
    m = M.get_mass()
    h = m * np.asarray(M.get_com()).reshape(3)
    I = M.CalcRotationalInertia().CopyToFullMatrix3()
    return np.array([m, *h, I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])


def spatial_inertia(pi_i) -> SpatialInertia:
    """Drake's ``SpatialInertia`` about ``Bo`` (expressed in ``B``) of a body's parameters (mass > 0).

    Args:
        pi_i: the body's 10 parameters (:data:`PARAMETER_NAMES`).

    Returns:
        the spatial inertia.

    Raises:
        ValueError: if ``pi_i`` is not of shape ``(10,)``, its mass is not > 0, or Drake finds it not
            physically valid.
    """
    pi_i = _body_vector(pi_i)
    m = pi_i[0]
    if not m > 0:
        raise ValueError(f"pi_i: the mass must be > 0 for a SpatialInertia, got {m!r}")
    G = rotational_inertia_matrix(pi_i) / m
    unit = UnitInertia(G[0, 0], G[1, 1], G[2, 2], G[0, 1], G[0, 2], G[1, 2])
    try:
        return SpatialInertia(m, pi_i[1:4] / m, unit)
    except RuntimeError as error:  # Drake's own validity check
        raise ValueError(
            f"pi_i: not a physically valid spatial inertia ({' '.join(str(error).split())[:200]})"
        ) from None


def is_physically_consistent(pi_i, tolerance: float = 0.0) -> bool:
    """True when the body's pseudo-inertia is positive definite (its smallest eigenvalue > ``tolerance``).

    Args:
        pi_i: the body's 10 parameters (:data:`PARAMETER_NAMES`).
        tolerance: the eigenvalue the smallest one must exceed.

    Returns:
        whether the body is physically consistent.

    Raises:
        ValueError: if ``pi_i`` is not of shape ``(10,)``.
    """
    return bool(np.linalg.eigvalsh(pseudo_inertia(pi_i))[0] > tolerance)


# The pseudo-inertia is linear in pi: P = sum_k pi_k V_k. A symmetric S with <S, V_k> = y_k for all k is
# S = sum_k (W^-1 y)_k E_k, where E_k runs over the symmetric unit matrices of the 10 upper-triangle entries.
BASIS = np.array([pseudo_inertia(e) for e in np.eye(10)])  # V_k
_UPPER = np.triu_indices(4)
_UNITS = []
for _i, _j in zip(*_UPPER):
    _E = np.zeros((4, 4))
    _E[_i, _j] = _E[_j, _i] = 1.0
    _UNITS.append(_E)
_UNITS = np.array(_UNITS)
_DUAL = np.linalg.inv(np.einsum("kab,lab->kl", BASIS, _UNITS))  # <V_k, E_l>, inverted
BASIS_FLAT = BASIS.reshape(10, 16)
BASIS_INVERSE = np.linalg.pinv(BASIS_FLAT)  # exact on symmetric matrices: P -> pi (and symmetrizes)
DUAL_FLAT = _DUAL.T @ _UNITS.reshape(10, 16)  # y -> S, flattened
BASIS_INVERSE_C = np.ascontiguousarray(BASIS_INVERSE)  # for the compiled step


def dual_matrix(y) -> np.ndarray:
    """The symmetric 4x4 ``S`` with ``<S, V_k> = tr(S V_k) = y_k`` for the 10 unit pseudo-inertias ``V_k``:
    the gradient ``y = Y_i^T s`` of a body, in the space of pseudo-inertias.

    Args:
        y: the body's 10 gradient entries.

    Returns:
        ``S``, ``(4, 4)``.
    """
    return np.einsum("l,lab->ab", _DUAL @ np.asarray(y, dtype=float), _UNITS)


# --------------------------------------------------------------------------------------------------------
# Natural (log-det) adaptation steps
# --------------------------------------------------------------------------------------------------------


def pseudo_inertias(pi) -> np.ndarray:
    """``(B, 4, 4)`` pseudo-inertias of ``B`` bodies' parameters ``pi`` (``10 B``, or ``(B, 10)``).

    Args:
        pi: the parameters, ``(10 B,)`` or ``(B, 10)``.

    Returns:
        the pseudo-inertias, ``(B, 4, 4)``.
    """
    return (np.reshape(pi, (-1, 10)) @ BASIS_FLAT).reshape(-1, 4, 4)


def parameters_from_pseudo_inertias(P) -> np.ndarray:
    """``(B, 10)`` parameters of ``(B, 4, 4)`` pseudo-inertias (the inverse of :func:`pseudo_inertias`).

    Args:
        P: the pseudo-inertias, ``(B, 4, 4)`` (symmetrized here).

    Returns:
        the parameters, ``(B, 10)``.
    """
    P = np.asarray(P, dtype=float)
    return 0.5 * (P + np.swapaxes(P, -1, -2)).reshape(-1, 16) @ BASIS_INVERSE


def dual_matrices(y) -> np.ndarray:
    """``(B, 4, 4)``: :func:`dual_matrix` of each row of ``y`` (``(B, 10)``).

    Args:
        y: the gradients, ``(B, 10)`` (or ``(10 B,)``).

    Returns:
        the matrices ``S``, ``(B, 4, 4)``.
    """
    return (np.reshape(y, (-1, 10)) @ DUAL_FLAT).reshape(-1, 4, 4)
