"""Parameter projections as pure numpy functions, so that each can be tested on its own."""

from __future__ import annotations

import numpy as np


def acpp_euler_step(a_hat: np.ndarray, nu: np.ndarray, beta: float, period: float) -> np.ndarray:
    """One Euler step ``a_hat[k+1] = a_hat[k] + T adot[k]`` of the ACPP projected law, eqs (15)-(17).

    With ``f_i = beta - a_hat_i`` (15) and ``grad f_i = -1``, eq (16) takes the nominal rate ``nu_i`` unless
    ``f_i >= 0`` (the estimate is at or below ``beta``) and ``nu_i grad f_i >= 0`` (``nu_i`` points further
    down). Then the rate is ``gamma_i lambda`` with ``lambda = (beta - a_hat_i[k]) / (gamma_i T)`` from (17),
    and the step lands exactly on ``beta`` (ERRATA A7): ``gamma_i`` cancels. In every other case the step is
    the nominal one, so an estimate that starts above ``beta`` may end a step below it (Remark 3); the next
    step restores it to ``beta`` if its rate still points down, and otherwise lets it rise by its nominal
    rate, possibly over several samples. ``beta`` and ``period`` are assumed validated.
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
    """
    return np.maximum(phi + period * rate, lower)
