"""The adaptive laws' update rules, one sample each, as pure numpy functions (each tested on its own): the
Euler projections (ACPP eqs 16-17, and the box of Tee & Yan's ``phi_d``), and the natural (log-det) steps that
keep pseudo-inertias and positive scalars positive definite (the full-parameter and ACPP natural laws)."""

from __future__ import annotations

import numpy as np

from acpp_drake.adaptation import step_kernels
from acpp_drake.adaptation.parameters import BASIS, BASIS_FLAT, BASIS_INVERSE, BASIS_INVERSE_C, DUAL_FLAT

__all__ = [
    "acpp_euler_step",
    "box_euler_step",
    "log_det_metrics",
    "natural_parameter_step",
    "natural_positive_step",
    "natural_pseudo_inertia_step",
    "project_pseudo_inertias",
]


def acpp_euler_step(a_hat: np.ndarray, nu: np.ndarray, beta: float, period: float) -> np.ndarray:
    """One Euler step ``a_hat[k+1] = a_hat[k] + T adot[k]`` of the ACPP projected law, eqs (15)-(17).

    With ``f_i = beta - a_hat_i`` (15) and ``grad f_i = -1``, eq (16) takes the nominal rate ``nu_i`` unless
    ``f_i >= 0`` (the estimate is at or below ``beta``) and ``nu_i grad f_i >= 0`` (``nu_i`` points further
    down). Then the rate is ``gamma_i lambda`` with ``lambda = (beta - a_hat_i[k]) / (gamma_i T)`` from (17),
    and the step lands exactly on ``beta`` (ERRATA A7): ``gamma_i`` cancels. In every other case the step is
    the nominal one, so an estimate that starts above ``beta`` may end a step below it (Remark 3); the next
    step restores it to ``beta`` if its rate still points down, and otherwise lets it rise by its nominal
    rate, possibly over several samples. ``beta`` and ``period`` are assumed validated.

    Args:
        a_hat: the estimates ``a_hat[k]`` [kg m^2], ``(n,)``.
        nu: the nominal rates ``nu_i`` [kg m^2 / s], ``(n,)``.
        beta: the lower bound [kg m^2] (> 0).
        period: the sampling period ``T`` [s].

    Returns:
        ``a_hat[k+1]``, a new ``(n,)`` array.
    """
    restore = (a_hat <= beta) & (nu <= 0.0)
    return np.where(restore, beta, a_hat + period * nu)


def box_euler_step(phi: np.ndarray, rate: np.ndarray, lower: np.ndarray, period: float) -> np.ndarray:
    """One Euler step of ``phi' = rate`` projected onto the box ``phi >= lower`` (AOSC eq 42, ERRATA B3, B5).

    The paper's set (49) excludes its own true ``phi_d`` and its eq (42) lacks the "otherwise" branch.
    Every ``psi_d`` entry of an estimated parameter is >= 0 (B3), so the box ``phi_d >= lower > 0`` keeps
    ``psi_d phi_d > 0`` wherever ``psi_d != 0``, as long as the model's fixed ``"known"`` term (products of
    inertia, rotor inertia; its ``psi_d`` entry may have either sign) does not outweigh it; the adaptive
    OSC law guards that case with its ``denominator_tolerance``. The step is the Euclidean projection of the Euler step onto the box, which for
    a diagonal adaptation gain is the discrete form of the projection (42): components at the bound whose
    rate points out stay on the bound, every other component takes the nominal step. The box contains the
    true parameters when ``lower`` is below them, so the projection cannot increase the distance to them.
    An entry with ``lower = -inf`` takes the plain Euler step (the adaptive OSC steps all its estimates at once).

    Args:
        phi: the estimates at this sample.
        rate: the nominal rates, the shape of ``phi``.
        lower: the box's lower bounds (``-inf``: none), the shape of ``phi``.
        period: the sampling period ``T`` [s].

    Returns:
        the estimates at the next sample, a new array.
    """
    return np.maximum(phi + period * rate, lower)


def natural_pseudo_inertia_step(P: np.ndarray, S: np.ndarray, step, max_step: float):
    """One sample of ``dP/dt = -gamma P S P`` on the cone of positive-definite pseudo-inertias.

    ``step = gamma T``. The step is the Riemannian exponential map of the log-det (affine-invariant)
    geometry along the natural gradient,

        P+ = P^1/2 expm(E) P^1/2,    E = -gamma T P^1/2 S P^1/2,

    computed with the Cholesky factor ``L`` of ``P`` in place of ``P^1/2`` (``L = P^1/2 Q``, ``Q``
    orthogonal, gives the same ``P+``: ``P+ = L expm(-gamma T L^T S L) L^T``),

    which agrees with the continuous law to first order in ``T`` (``dP+/dT = -gamma P S P`` at ``T = 0``)
    and is positive definite for every ``P`` positive definite and every ``S``, ``gamma``, ``T``: a
    congruence of the positive-definite ``expm(E)``. Its eigenvalues are those of ``P`` scaled by at most
    ``exp(+-|E|_2)``. Step-size control: when the spectral radius of ``E`` (the geodesic step, in nepers
    per eigen-direction) exceeds ``max_step``, ``E`` is scaled down to it, so no sample changes the
    estimate by more than a factor ``exp(max_step)`` in any direction (no overflow, no collapse to 0).
    ``P`` and ``S`` may be stacks ``(B, 4, 4)`` with ``step`` a scalar or one per body. Returns
    ``(P+, limited)`` (``limited`` a bool, or one per body).

    Args:
        P: the pseudo-inertia ``(4, 4)``, or a stack ``(B, 4, 4)``, positive definite.
        S: the symmetric gradient matrix, the shape of ``P``.
        step: ``gamma T``, a scalar or one per body.
        max_step: the largest spectral radius of ``E`` [nepers].

    Returns:
        ``(P+, limited)``: the next pseudo-inertia (the shape of ``P``) and whether ``E`` was scaled down to
        ``max_step`` (a bool, or one per body).

    Raises:
        numpy.linalg.LinAlgError: if ``P`` is not numerically positive definite.
    """
    P_next, limited = _exponential_step(P, S, step, max_step)
    return 0.5 * (P_next + np.swapaxes(P_next, -1, -2)), limited


def _exponential_step(P, S, step, max_step):
    """``(L expm(E) L^T, limited)`` with ``P = L L^T`` and ``E = -step L^T S L`` scaled to spectral radius
    ``max_step`` where it exceeds it (:func:`natural_pseudo_inertia_step`); ``P`` ``(..., 4, 4)``."""
    L = np.linalg.cholesky(P)  # any factor P = L L^T gives the same step: L = P^1/2 Q with Q orthogonal
    Lt = np.swapaxes(L, -1, -2)
    mu, V = np.linalg.eigh((Lt @ S @ L) * -np.asarray(step, dtype=float)[..., None, None])
    radius = np.maximum(-mu[..., 0], mu[..., -1])  # eigh sorts ascending
    limited = radius > max_step
    if np.any(limited):
        mu = mu * np.where(limited, max_step / np.maximum(radius, max_step), 1.0)[..., None]
    LV = L @ V
    return (LV * np.exp(mu)[..., None, :]) @ np.swapaxes(LV, -1, -2), limited


def _per_entry(step, size: int) -> np.ndarray:
    """``step`` (a scalar or one per entry) as the contiguous float array of ``size`` entries a kernel reads;
    a law's own array of that shape is passed as it is (no copy per sample)."""
    if isinstance(step, np.ndarray) and step.shape == (size,) and step.dtype == np.float64 and step.flags.c_contiguous:
        return step
    return np.ascontiguousarray(np.broadcast_to(np.asarray(step, dtype=float), (size,)))


def natural_parameter_step(
    pi: np.ndarray, y: np.ndarray, step: np.ndarray, max_step: float, compiled: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`natural_pseudo_inertia_step` from and to parameters: ``(B, 10)`` ``pi`` and gradients ``y``
    (``<S_b, V_k> = y_bk``), ``step`` ``(B,)`` = ``gamma_b T``. Returns ``(pi+, limited)``. ``compiled``: the
    same step per body in numba (:func:`acpp_drake.adaptation.step_kernels.natural_steps`: 4x4 Cholesky, Jacobi eigen and
    exponential), equal to rounding; both raise ``numpy.linalg.LinAlgError`` for a ``P`` that is not
    numerically positive definite.

    Args:
        pi: the bodies' parameters, ``(B, 10)``.
        y: the gradients ``y_b``, ``(B, 10)``.
        step: ``gamma_b T``, ``(B,)`` (or a scalar).
        max_step: the largest geodesic step [nepers].
        compiled: use the numba kernel (needs numba).

    Returns:
        ``(pi+, limited)``, the new parameters ``(B, 10)`` and per body whether ``max_step`` shortened its
        step.

    Raises:
        numpy.linalg.LinAlgError: if a pseudo-inertia is not numerically positive definite.
    """
    count = pi.shape[0]
    if compiled:
        return step_kernels.natural_steps(
            np.ascontiguousarray(pi, dtype=float),
            np.ascontiguousarray(y, dtype=float),
            _per_entry(step, count),
            float(max_step),
            BASIS_FLAT,
            DUAL_FLAT,
            BASIS_INVERSE_C,
        )
    P = (pi @ BASIS_FLAT).reshape(count, 4, 4)
    S = (y @ DUAL_FLAT).reshape(count, 4, 4)
    P_next, limited = _exponential_step(P, S, step, max_step)
    return P_next.reshape(count, 16) @ BASIS_INVERSE, limited  # the basis inverse also symmetrizes


def natural_positive_step(
    a: np.ndarray, gradient: np.ndarray, step, max_step: float, compiled: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """One sample of ``da/dt = -gamma a^2 gradient`` for positive scalars (the log-det geometry of one
    number): ``a+ = a exp(-gamma T a gradient)``, positive for every ``a > 0``; each exponent is limited to
    ``+-max_step`` (the step-size control of :func:`natural_pseudo_inertia_step`). ``step = gamma T``
    (scalar or per entry). Returns ``(a+, limited)`` with ``limited`` per entry. ``compiled``: the same in
    numba (:func:`acpp_drake.adaptation.step_kernels.positive_steps`).

    Args:
        a: the positive estimates, a 1-D array.
        gradient: the gradients, the shape of ``a``.
        step: ``gamma T``, a scalar or per entry.
        max_step: the largest exponent [nepers].
        compiled: use the numba kernel (needs numba).

    Returns:
        ``(a+, limited)``, two arrays the shape of ``a``.
    """
    if compiled:
        out, limited = np.empty(a.size), np.empty(a.size, dtype=bool)
        step_kernels.positive_steps(
            np.ascontiguousarray(a, dtype=float),
            np.ascontiguousarray(gradient, dtype=float),
            _per_entry(step, a.size),
            float(max_step),
            out,
            limited,
        )
        return out, limited
    exponent = -step * a * gradient
    limited = np.abs(exponent) > max_step
    return a * np.exp(np.clip(exponent, -max_step, max_step)), limited


def log_det_metrics(P: np.ndarray) -> np.ndarray:
    """``(B, 10, 10)``: the Hessian of ``-log det P(pi)`` (the log-det metric) at pseudo-inertias ``P``
    ``(B, 4, 4)``, ``G_kl = tr(P^-1 V_k P^-1 V_l)`` for the unit pseudo-inertias ``V_k``. It is also the
    ``P``-weighted Frobenius inner product ``<L^-1 V_k L^-T, L^-1 V_l L^-T>`` (``P = L L^T``), the metric in
    which :func:`project_pseudo_inertias` about the reference ``P`` is the Euclidean projection.

    Args:
        P: the pseudo-inertias, ``(B, 4, 4)``, invertible.

    Returns:
        the metrics ``G``, ``(B, 10, 10)``.
    """
    W = np.linalg.solve(np.asarray(P, dtype=float)[:, None], BASIS[None])  # P^-1 V_k, (B, 10, 4, 4)
    return np.einsum("bkij,blji->bkl", W, W)


def project_pseudo_inertias(
    P: np.ndarray, reference_factor: np.ndarray, low: float, high: float
) -> tuple[np.ndarray, np.ndarray]:
    """The projection of pseudo-inertias ``P`` ``(B, 4, 4)`` onto the sets ``low P_r <= P <= high P_r``
    (Loewner order, ``0 < low <= high``), ``P_r = L_r L_r^T`` with ``reference_factor`` the Cholesky factors
    ``L_r`` ``(B, 4, 4)`` of the references.

    With ``R = L_r^-1 P L_r^-T = V diag(mu) V^T``, the projection is ``L_r V diag(clip(mu, low, high)) V^T
    L_r^T``. It is the log-det (Bregman) projection: it minimizes ``D(X || P) = tr(P^-1 X) - log det(P^-1 X)
    - 4`` over the set (congruence invariance reduces it to ``P_r = 1``; von Neumann's trace inequality
    aligns the eigenvectors; each eigenvalue then minimizes ``x / mu - log x`` on the interval); the set is
    convex, so for every ``P_true`` in it ``D(P_true || proj) <= D(P_true || P)`` (the generalized
    Pythagorean inequality): the natural law's Lyapunov function does not grow by the projection, as with
    ACPP's box (eqs 16-17) for the gradient law. It is also the Euclidean projection in the
    ``P_r``-weighted Frobenius metric (``|L_r^-1 (X - P) L_r^-T|_F``), and works on an indefinite ``P``.
    Returns ``(projected P, projected)`` with ``projected`` one bool per body.

    Args:
        P: the pseudo-inertias, ``(B, 4, 4)``, symmetric.
        reference_factor: the Cholesky factors ``L_r``, ``(B, 4, 4)``.
        low: the lower factor of the set.
        high: the upper factor of the set.

    Returns:
        ``(projected P, projected)``: the pseudo-inertias in the set, ``(B, 4, 4)`` (``P`` itself when no body
        is outside), and one bool per body, whether it was projected.
    """
    R = np.linalg.solve(
        reference_factor, np.linalg.solve(reference_factor, P).swapaxes(-1, -2)
    )  # L_r^-1 P L_r^-T (P symmetric)
    mu, V = np.linalg.eigh(0.5 * (R + R.swapaxes(-1, -2)))
    projected = (mu[:, 0] < low) | (mu[:, -1] > high)
    if not projected.any():
        return P, projected
    LV = reference_factor @ V
    X = (LV * np.clip(mu, low, high)[:, None, :]) @ LV.swapaxes(-1, -2)
    X = 0.5 * (X + X.swapaxes(-1, -2))
    return np.where(projected[:, None, None], X, P), projected
