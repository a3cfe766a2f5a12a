"""Compiled (numba) kernels of the update rules: the natural (log-det) step of a pseudo-inertia, the
projection of parameters onto the physical set, regressor products, positive steps and box checks.
"""

from __future__ import annotations

import numpy as np

try:
    import numba
except ImportError:  # the optional extra is not installed: InertialRegressor falls back to Drake
    numba = None

__all__ = ["natural_steps", "positive_steps", "products", "project_parameters", "within"]


def _cholesky4(P):
    """The lower Cholesky factor of a 4x4 ``P``; raises LinAlgError when ``P`` is not numerically positive definite."""
    L = np.zeros((4, 4))
    for j in range(4):
        d = P[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            raise np.linalg.LinAlgError("Matrix is not positive definite")
        L[j, j] = np.sqrt(d)
        for i in range(j + 1, 4):
            t = P[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / L[j, j]
    return L


def _eigh4(A):
    """``(mu, V)`` of a symmetric 4x4 ``A`` by cyclic Jacobi rotations, to rounding (``A = V diag(mu) V^T``)."""
    A = A.copy()
    V = np.eye(4)
    for _ in range(50):
        off = 0.0
        for p in range(3):
            for q in range(p + 1, 4):
                off += A[p, q] * A[p, q]
        scale = 0.0
        for p in range(4):
            scale += A[p, p] * A[p, p]
        if off <= 1e-36 * scale or off == 0.0:
            break
        for p in range(3):
            for q in range(p + 1, 4):
                if A[p, q] == 0.0:
                    continue
                theta = (A[q, q] - A[p, p]) / (2.0 * A[p, q])
                t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + np.sqrt(theta * theta + 1.0))
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                for k in range(4):  # A <- A G (columns p, q)
                    akp, akq = A[k, p], A[k, q]
                    A[k, p], A[k, q] = c * akp - s * akq, s * akp + c * akq
                for k in range(4):  # A <- G^T A (rows p, q)
                    apk, aqk = A[p, k], A[q, k]
                    A[p, k], A[q, k] = c * apk - s * aqk, s * apk + c * aqk
                for k in range(4):
                    vkp, vkq = V[k, p], V[k, q]
                    V[k, p], V[k, q] = c * vkp - s * vkq, s * vkp + c * vkq
    mu = np.empty(4)
    for k in range(4):
        mu[k] = A[k, k]
    return mu, V


def _congruence_parameters(L, V, scale, inverse, out):
    """Writes into ``out`` (10) the parameters (``inverse``, 16 x 10) of the pseudo-inertia
    ``(L V) diag(scale) (L V)^T``: the natural step's ``L expm(E) L^T`` and the projection's clipped
    ``L_r V diag(mu) V^T L_r^T`` alike."""
    LV, X = np.empty((4, 4)), np.empty(16)
    for i in range(4):
        for j in range(4):
            t = 0.0
            for k in range(4):
                t += L[i, k] * V[k, j]
            LV[i, j] = t
    for i in range(4):
        for j in range(4):
            t = 0.0
            for k in range(4):
                t += LV[i, k] * scale[k] * LV[j, k]
            X[4 * i + j] = t
    for k in range(10):
        t = 0.0
        for e in range(16):
            t += X[e] * inverse[e, k]
        out[k] = t


def natural_steps(pi, y, step, max_step, basis, dual, inverse):
    """:func:`acpp_drake.adaptation.update_rules.natural_parameter_step` per body (``step`` one per body): ``P = L L^T`` (Cholesky), ``E = -step L^T
    S L`` limited to spectral radius ``max_step``, ``P+ = L expm(E) L^T``; ``basis`` (10, 16) maps ``pi`` to
    ``P``, ``dual`` (10, 16) ``y`` to ``S``, ``inverse`` (16, 10) ``P+`` back to parameters.

    Args:
        pi: the bodies' parameters, ``(B, 10)``.
        y: the gradients ``Y_b^T s``, ``(B, 10)``.
        step: the step per body, ``(B,)``.
        max_step: the largest spectral radius of ``E`` [nepers].
        basis: the constant map ``(10, 16)`` from ``pi`` to ``P``.
        dual: the constant map ``(10, 16)`` from ``y`` to ``S``.
        inverse: the constant map ``(16, 10)`` from ``P+`` back to parameters.

    Returns:
        ``(pi_next, limited)``, the new parameters ``(B, 10)`` and per body whether ``max_step`` shortened
        its step.
    """
    count = pi.shape[0]
    out = np.empty((count, 10))
    limited = np.zeros(count, np.bool_)
    P, S, E, LS = np.empty(16), np.empty(16), np.empty((4, 4)), np.empty((4, 4))
    for b in range(count):
        for e in range(16):
            tp, ts = 0.0, 0.0
            for k in range(10):
                tp += pi[b, k] * basis[k, e]
                ts += y[b, k] * dual[k, e]
            P[e], S[e] = tp, ts
        L = _cholesky4(P.reshape(4, 4))
        for i in range(4):  # LS = L^T S
            for j in range(4):
                t = 0.0
                for k in range(4):
                    t += L[k, i] * S[4 * k + j]
                LS[i, j] = t
        for i in range(4):  # E = -step (L^T S) L, symmetrized
            for j in range(4):
                t = 0.0
                for k in range(4):
                    t += LS[i, k] * L[k, j]
                E[i, j] = -step[b] * t
        for i in range(4):
            for j in range(i + 1, 4):
                E[i, j] = E[j, i] = 0.5 * (E[i, j] + E[j, i])
        mu, V = _eigh4(E)
        radius = max(-mu.min(), mu.max())
        if radius > max_step:
            limited[b] = True
            mu = mu * (max_step / radius)
        _congruence_parameters(L, V, np.exp(mu), inverse, out[b])
    return out, limited


def project_parameters(pi, reference_factor, low, high, basis, inverse, out, projected):
    """:func:`acpp_drake.adaptation.update_rules.project_pseudo_inertias` from and to parameters: body ``b``'s
    pseudo-inertia ``P = pi_b basis`` is projected onto ``low P_r <= P <= high P_r`` (``P_r = L_r L_r^T``) by
    clipping the eigenvalues of ``L_r^-1 P L_r^-T`` (Jacobi), and written back as parameters (``inverse``);
    a body inside the set is copied unchanged.

    Args:
        pi: the bodies' parameters, ``(B, 10)``.
        reference_factor: the Cholesky factors ``L_r``, ``(B, 4, 4)``.
        low: the lower factor of the set.
        high: the upper factor of the set.
        basis: ``(10, 16)``, parameters to the flattened pseudo-inertia.
        inverse: ``(16, 10)``, a flattened symmetric pseudo-inertia to parameters.
        out: written with the projected parameters, ``(B, 10)``.
        projected: written with whether each body was outside the set, ``(B,)``.
    """
    P, Y, R = np.empty((4, 4)), np.empty((4, 4)), np.empty((4, 4))
    for b in range(pi.shape[0]):
        L = reference_factor[b]
        for e in range(16):
            t = 0.0
            for k in range(10):
                t += pi[b, k] * basis[k, e]
            P[e // 4, e % 4] = t
        for j in range(4):  # Y = L^-1 P (forward substitution, column by column)
            for i in range(4):
                t = P[i, j]
                for k in range(i):
                    t -= L[i, k] * Y[k, j]
                Y[i, j] = t / L[i, i]
        for j in range(4):  # R = L^-1 Y^T = L^-1 P L^-T (P symmetric)
            for i in range(4):
                t = Y[j, i]
                for k in range(i):
                    t -= L[i, k] * R[k, j]
                R[i, j] = t / L[i, i]
        for i in range(4):
            for j in range(i + 1, 4):
                R[i, j] = R[j, i] = 0.5 * (R[i, j] + R[j, i])
        mu, V = _eigh4(R)
        outside = mu.min() < low or mu.max() > high
        projected[b] = outside
        if not outside:
            for k in range(10):
                out[b, k] = pi[b, k]
            continue
        for k in range(4):
            mu[k] = min(max(mu[k], low), high)
        _congruence_parameters(L, V, mu, inverse, out[b])


def products(J, K, pi, rows, s, qddot_r, a_hat, tau, gradient):
    """Writes ``tau = sum_b J_b^T K_b pi_b + qddot_r a_hat`` (``Y pi + diag(qddot_r) a``) and, for the bodies
    ``rows``, ``gradient[i] = K_b^T (J_b s)`` (``Y_b^T s``): a law's two products of the regressor (float
    arrays; ``pi`` ``(B, 10)``).

    Args:
        J: the body Jacobians, ``(B, 6, n)``.
        K: the wrench maps, ``(B, 6, 10)``.
        pi: the parameters, ``(B, 10)``.
        rows: the bodies of ``gradient`` (indices into ``B``, int64).
        s: the sliding variable, ``(n,)``.
        qddot_r: the reference acceleration, ``(n,)``.
        a_hat: the rotor-inertia estimates, ``(n,)``.
        tau: written with ``Y pi + diag(qddot_r) a_hat``, ``(n,)``.
        gradient: written with ``Y_b^T s`` for the bodies ``rows``, ``(len(rows), 10)``.
    """
    count, n = J.shape[0], J.shape[2]
    F = np.empty(6)
    for j in range(n):
        tau[j] = qddot_r[j] * a_hat[j]
    for b in range(count):
        for i in range(6):
            t = 0.0
            for k in range(10):
                t += K[b, i, k] * pi[b, k]
            F[i] = t
        for j in range(n):
            t = 0.0
            for i in range(6):
                t += J[b, i, j] * F[i]
            tau[j] += t
    for r in range(rows.size):
        b = rows[r]
        for i in range(6):
            t = 0.0
            for j in range(n):
                t += J[b, i, j] * s[j]
            F[i] = t
        for k in range(10):
            t = 0.0
            for i in range(6):
                t += K[b, i, k] * F[i]
            gradient[r, k] = t


def positive_steps(a, gradient, step, max_step, out, limited):
    """:func:`acpp_drake.adaptation.update_rules.natural_positive_step` (``step`` one per entry) into ``out`` and ``limited``.

    Args:
        a: the positive estimates.
        gradient: the gradients, one per entry of ``a``.
        step: the step, one per entry.
        max_step: the largest exponent [nepers].
        out: written with the new estimates.
        limited: written with whether ``max_step`` shortened each step.
    """
    for j in range(a.size):
        exponent = -step[j] * a[j] * gradient[j]
        limited[j] = abs(exponent) > max_step
        out[j] = a[j] * np.exp(min(max(exponent, -max_step), max_step))


def within(values, limits, group):
    """Whether every ``|values[k]| <= limits[k // group]`` (False for a NaN).

    Args:
        values: the values to check.
        limits: one bound per group of ``group`` consecutive values.
        group: the size of a group.

    Returns:
        True when every value is within its bound.
    """
    for k in range(values.size):
        if not abs(values[k]) <= limits[k // group]:
            return False
    return True


if numba is not None:  # compiled on first call, then read from numba's on-disk cache
    _cholesky4 = numba.njit(cache=True)(_cholesky4)
    _eigh4 = numba.njit(cache=True)(_eigh4)
    _congruence_parameters = numba.njit(cache=True)(_congruence_parameters)
    natural_steps = numba.njit(cache=True)(natural_steps)
    project_parameters = numba.njit(cache=True)(project_parameters)
    products = numba.njit(cache=True)(products)
    positive_steps = numba.njit(cache=True)(positive_steps)
    within = numba.njit(cache=True)(within)
