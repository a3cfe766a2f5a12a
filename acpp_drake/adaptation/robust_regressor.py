"""The robust regressors of the operational-space law (Tee & Yan): the blocks psi_A, psi_B and psi_C and the
products the domination term ``beta_hat`` multiplies.
"""

from __future__ import annotations

import functools
import math
import numbers

import numpy as np

__all__ = [
    "num_robust_parameters",
    "psi_A",
    "psi_B",
    "psi_C",
    "quadratic_monomials",
    "robust_products",
    "robust_regressor",
]


def _any_vector(value, name: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"{name}: expected a non-empty vector, got shape {array.shape}")
    return array


# --------------------------------------------------------------------------------------------------------
# d) The robust regressor, eqs (28)-(30)
# --------------------------------------------------------------------------------------------------------


def num_robust_parameters(n: int, m: int) -> int:
    """``L = m^2 n + m n(n+1)/2 + m(m+1)/2`` (ERRATA B6; the paper's ``2 l_M + m n(m+n)`` is wrong).

    Args:
        n: the number of joints.
        m: the task dimension.

    Returns:
        ``L``, the number of columns of the robust regressor.
    """
    return m * m * n + m * n * (n + 1) // 2 + m * (m + 1) // 2


def psi_A(nu: np.ndarray, qdot: np.ndarray) -> np.ndarray:
    """``(m, m^2 n)``: block-diag over the m rows of ``(nu kron qdot)^T`` (eq 29).

    With ``A_ij = qdot^T a_ij`` (eq 27), ``A nu = psi_A theta_A`` where row ``i``'s block of ``theta_A`` is
    ``[a_i1; ...; a_im]`` (the paper's ``-(d Mdot_x + ddot M_x) nu / 2`` absorbs the 1/2 into theta; B5).

    Args:
        nu: the task-space velocity error, ``(m,)``.
        qdot: the joint velocity, ``(n,)``.

    Returns:
        ``psi_A``, ``(m, m^2 n)``.

    Raises:
        ValueError: if ``nu`` or ``qdot`` is not a non-empty vector.
    """
    nu, qdot = _any_vector(nu, "nu"), _any_vector(qdot, "qdot")
    return _block_diagonal_rows(np.outer(nu, qdot).ravel(), nu.size)


def _block_diagonal_rows(row: np.ndarray, m: int) -> np.ndarray:
    """``kron(I_m, row)``: the ``m x m w`` block-diagonal matrix repeating ``row`` (length ``w``)."""
    out = np.zeros((m, m, row.size))
    out[np.arange(m), np.arange(m)] = row
    return out.reshape(m, m * row.size)


@functools.cache
def _monomial_index(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs of ``[qdot_i^2]`` followed by ``[qdot_i qdot_j, i < j]``."""
    i, j = np.triu_indices(n, 1)
    return np.concatenate([np.arange(n), i]), np.concatenate([np.arange(n), j])


def quadratic_monomials(qdot: np.ndarray) -> np.ndarray:
    """``([qdot_i^2], [qdot_i qdot_j, i < j])`` (below eq 30), pairs in the order (1,2), (1,3), ..., (n-1,n).

    Args:
        qdot: the joint velocity, ``(n,)``.

    Returns:
        the ``n(n+1)/2`` monomials, squares first, in one vector.

    Raises:
        ValueError: if ``qdot`` is not a non-empty vector.
    """
    qdot = _any_vector(qdot, "qdot")
    i, j = _monomial_index(qdot.size)
    return qdot[i] * qdot[j]


def psi_B(qdot: np.ndarray, m: int) -> np.ndarray:
    """``(m, m n(n+1)/2)``: block-diag over the m rows of :func:`quadratic_monomials` (eq 29; ERRATA B6).

    ``(B qdot)_i = qdot^T Q_i qdot`` with ``B_ij = qdot^T b_ij``; row ``i``'s block of ``theta_B`` holds
    ``Q_i,jj`` and ``Q_i,jk + Q_i,kj`` (``j < k``): ``n(n+1)/2`` entries, not ``n^2``.

    Args:
        qdot: the joint velocity, ``(n,)``.
        m: the task dimension (an integer >= 1).

    Returns:
        ``psi_B``, ``(m, m n(n+1)/2)``.

    Raises:
        ValueError: if ``m`` is not an integer >= 1 or ``qdot`` is not a non-empty vector.
    """
    if isinstance(m, bool) or not isinstance(m, numbers.Integral) or m < 1:
        raise ValueError(f"m: must be an integer >= 1, got {m!r}")
    return _block_diagonal_rows(quadratic_monomials(qdot), int(m))


@functools.cache
def _symmetric_index(m: int) -> np.ndarray:
    """``(m, m)``: position of entry ``(min(i,j), max(i,j))`` in the row-ordered upper triangle."""
    index = np.zeros((m, m), dtype=int)
    rows, cols = np.triu_indices(m)
    index[rows, cols] = np.arange(rows.size)
    index[cols, rows] = np.arange(rows.size)
    return index


def psi_C(alphadot: np.ndarray) -> np.ndarray:
    """``(m, m(m+1)/2)``: ``psi_C theta_C = Mbar alphadot`` for symmetric ``Mbar`` (eq 30).

    ``theta_C`` are the upper-triangular entries of ``Mbar`` in row order ``(11, 12, ..., 1m, 22, ..., mm)``.

    Args:
        alphadot: the derivative of the task reference velocity ``alpha``, ``(m,)``.

    Returns:
        ``psi_C``, ``(m, m(m+1)/2)``.

    Raises:
        ValueError: if ``alphadot`` is not a non-empty vector.
    """
    alphadot = _any_vector(alphadot, "alphadot")
    m = alphadot.size
    rows, columns, entries = _psi_c_index(m)
    out = np.zeros((m, m * (m + 1) // 2))
    out[rows, columns] = alphadot[entries]
    return out


@functools.cache
def _psi_c_index(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where :func:`psi_C` puts each ``alphadot_j``: row ``i``, the column of ``(i, j)``, and ``j``."""
    return np.repeat(np.arange(m), m), _symmetric_index(m).ravel(), np.tile(np.arange(m), m)


def robust_regressor(nu: np.ndarray, qdot: np.ndarray, alphadot: np.ndarray) -> np.ndarray:
    """``psi = [psi_A(nu, qdot) psi_B(qdot) psi_C(alphadot)]`` (eqs 33-34), ``m x L`` (ERRATA B6).

    Filled in place, block by block (the same layout as :func:`psi_A`, :func:`psi_B`, :func:`psi_C`).

    Args:
        nu: the task-space velocity error, ``(m,)``.
        qdot: the joint velocity, ``(n,)``.
        alphadot: the derivative of the task reference velocity, ``(m,)``.

    Returns:
        ``psi``, ``(m, L)`` (:func:`num_robust_parameters`).

    Raises:
        ValueError: if an argument is not a non-empty vector, or ``alphadot`` and ``nu`` differ in length.
    """
    nu, qdot, alphadot = _any_vector(nu, "nu"), _any_vector(qdot, "qdot"), _any_vector(alphadot, "alphadot")
    m, n = nu.size, qdot.size
    if alphadot.size != m:
        raise ValueError(f"alphadot: expected length {m} (the task dimension of nu), got {alphadot.size}")
    a_width, b_width = m * n, n * (n + 1) // 2
    out = np.zeros((m, num_robust_parameters(n, m)))
    a_row = np.outer(nu, qdot).ravel()
    i, j = _monomial_index(n)
    b_row = qdot[i] * qdot[j]
    c_start = m * a_width + m * b_width
    for row in range(m):
        out[row, row * a_width : (row + 1) * a_width] = a_row
        out[row, m * a_width + row * b_width : m * a_width + (row + 1) * b_width] = b_row
    rows, columns, entries = _psi_c_index(m)
    out[rows, c_start + columns] = alphadot[entries]
    return out


def robust_products(nu: np.ndarray, qdot: np.ndarray, alphadot: np.ndarray) -> tuple[float, np.ndarray]:
    """``(|psi^T nu|, psi psi^T nu)`` for ``psi = robust_regressor(nu, qdot, alphadot)``, in closed form.

    The robust term of eq (37) and the rate (41) need only these two; from the block structure of
    ``psi`` (each row of ``psi_A`` and ``psi_B`` repeats one row, ``psi_C theta_C = Mbar alphadot``)::

        |psi^T nu|^2   = |nu|^2 c + |nu|^2 |alphadot|^2 + (nu . alphadot)^2 - |nu o alphadot|^2
        psi psi^T nu   = nu (c + |alphadot|^2) + alphadot (nu . alphadot) - nu o alphadot o alphadot

    with ``c = |nu|^2 |qdot|^2 + (|qdot|^4 + sum qdot_i^4) / 2`` (``|psi_A row|^2 + |psi_B row|^2``) and
    ``o`` the elementwise product: O(m + n) work, no ``m x L`` matrix. No shape checks (the hot path).

    Args:
        nu: the task-space velocity error, ``(m,)``.
        qdot: the joint velocity, ``(n,)``.
        alphadot: the derivative of the task reference velocity, ``(m,)``.

    Returns:
        ``(|psi^T nu|, psi psi^T nu)``, a float and an ``(m,)`` array.
    """
    nn, qq, aa, na = float(nu @ nu), float(qdot @ qdot), float(alphadot @ alphadot), float(nu @ alphadot)
    qdot_squared, nu_alphadot = qdot * qdot, nu * alphadot
    c = nn * qq + 0.5 * (qq * qq + float(qdot_squared @ qdot_squared))
    w_squared = nn * (c + aa) + na * na - float(nu_alphadot @ nu_alphadot)
    return math.sqrt(max(w_squared, 0.0)), nu * (c + aa) + na * alphadot - nu_alphadot * alphadot
