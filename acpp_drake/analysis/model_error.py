"""The model error a law starts from and how fast adaptation removes it: the worst gravity error over a
parameter box, the largest plausible parameters, the parameters a law adapts, the integral-action
settling time, and the natural law's per-body adaptation gains.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import block_diag

from acpp_drake import arms, validation

__all__ = [
    "adapted_parameters",
    "gravity_error_bound",
    "gravity_terms",
    "gravity_torque",
    "integral_settling_time",
    "largest_plausible_parameters",
    "natural_body_gains",
]


def gravity_torque(plant, q) -> np.ndarray:
    """The gravity term ``g(q)`` of the equations of motion (``-tau_g``, Drake's sign turned).

    Args:
        plant: a finalized plant.
        q: its positions.

    Returns:
        ``g(q)`` [N m], one per velocity.
    """
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return -plant.CalcGravityGeneralizedForces(context)


def gravity_error_bound(
    model: arms.ModelSource,
    q,
    *,
    mass_spread: float = 0.2,
    payload_mass: float = 0.0,
    payload_center_of_mass=(0.0, 0.0, 0.0),
) -> np.ndarray:
    """Per joint, the largest ``|g_true(q) - g_model(q)|`` [N m] when every link mass is off by one factor in
    ``[1 - mass_spread, 1 + mass_spread]`` and a payload of up to ``payload_mass`` kg sits at
    ``payload_center_of_mass`` of the payload body: ``mass_spread |g(q)| + payload_mass |g_1kg(q)|``
    (``g`` is linear in the masses and first moments, so the worst case is at a corner of the box).

    Args:
        model: a shipped model's name or a URDF/SDFormat path (the control model).
        q: the posture [rad].
        mass_spread: the relative link-mass error (>= 0).
        payload_mass: the largest payload [kg] (>= 0).
        payload_center_of_mass: its centre of mass [m] in the payload body's frame (:func:`~acpp_drake.arms.plants.payload_body`).

    Returns:
        the bound per joint [N m].

    Raises:
        ValueError: for a ``q`` of the wrong length, a negative spread or payload mass, or a non-finite value.
        TypeError: for a value that is not numeric.
    """
    plant = arms.make_control_plant(model)
    q = validation.vector(q, plant.num_positions(), "q")
    return gravity_terms(model, plant, q[None, :], mass_spread, payload_mass, payload_center_of_mass)[1][0]


def gravity_terms(
    model, plant, postures, mass_spread, payload_mass, payload_center_of_mass
) -> tuple[np.ndarray, np.ndarray]:
    """``(|g(q)|, the bound of gravity_error_bound at q)`` for each row of ``postures``, with the control plant
    ``plant`` and one loaded plant for all of them.

    Args:
        model: the model source the loaded plant is built from.
        plant: the finalized control plant of ``model``.
        postures: the postures, one per row.
        mass_spread: the relative error of every link mass (>= 0).
        payload_mass: the largest payload [kg] (>= 0).
        payload_center_of_mass: the payload's centre of mass in the payload body [m].

    Returns:
        ``(|g|, bound)``, each one row per posture.
    """
    spread = validation.nonnegative_scalar(mass_spread, "mass_spread")
    payload_mass = validation.nonnegative_scalar(payload_mass, "payload_mass")
    links = np.array([gravity_torque(plant, q) for q in postures])
    bound = spread * np.abs(links)
    if payload_mass > 0:
        loaded = arms.make_true_plant(
            model,
            payload=arms.Payload(1.0, tuple(validation.vector(payload_center_of_mass, 3, "payload_center_of_mass"))),
        )
        bound += payload_mass * np.abs(np.array([gravity_torque(loaded, q) for q in postures]) - links)
    return np.abs(links), bound


def largest_plausible_parameters(
    model: arms.ModelSource,
    *,
    mass_spread: float = 0.2,
    payload_mass: float = 0.0,
    payload_center_of_mass=(0.0, 0.0, 0.0),
    margin: float = 1.25,
) -> np.ndarray:
    """The parameters (10 per moving body with a mass, in :class:`~acpp_drake.adaptation.regressor.InertialRegressor`
    order: the bodies ``bodies="all"`` adapts) of the largest body the stated model error allows, times
    ``margin``: ``margin ((1 + mass_spread) pi_b + pi_payload)`` with the payload on
    :func:`~acpp_drake.arms.plants.payload_body` (as :class:`~acpp_drake.arms.plants.Payload` places it). Its pseudo-inertias
    bound every draw of that error from above in the Loewner order (scaling a body's mass and its rotational
    inertia about the centre of mass by factors up to ``1 + mass_spread`` scales the two positive
    semi-definite parts of its pseudo-inertia, a payload adds its own): the ``upper_parameters`` of
    :class:`~acpp_drake.controllers.InertialParameterAdaptiveController`.

    Args:
        model: a shipped model's name or a URDF/SDFormat path (the control model).
        mass_spread: the relative link-mass error, in [0, 1).
        payload_mass: the largest payload [kg] (>= 0).
        payload_center_of_mass: its centre of mass [m] in the frame of :func:`~acpp_drake.arms.plants.payload_body`.
        margin: the factor on the result (>= 1).

    Returns:
        the parameters, 10 per moving body with a mass, in one vector.

    Raises:
        ValueError: for a spread outside [0, 1), a negative payload or a margin below 1.
    """
    spread = validation.nonnegative_scalar(mass_spread, "mass_spread")
    if spread >= 1:
        raise ValueError(f"mass_spread: must be in [0, 1), got {spread}")
    payload_mass = validation.nonnegative_scalar(payload_mass, "payload_mass")
    margin = validation.positive_scalar(margin, "margin")
    if margin < 1:
        raise ValueError(f"margin: must be >= 1, got {margin}")
    return margin * adapted_parameters(model, 1 + spread, payload_mass, payload_center_of_mass)


def adapted_parameters(
    model: arms.ModelSource, scale: float, payload_mass: float = 0.0, payload_center_of_mass=(0.0, 0.0, 0.0)
) -> np.ndarray:
    """``scale pi_b`` of every body the full-parameter laws adapt (``bodies="all"``: the bodies with a mass, in
    :class:`~acpp_drake.adaptation.regressor.InertialRegressor` order), with a payload's parameters added to
    :func:`~acpp_drake.arms.plants.payload_body`'s: the bound :func:`largest_plausible_parameters` scales, or a
    study's largest parameter error (``scale`` the link spread).

    Args:
        model: the arm (its control model's parameters).
        scale: the factor on every body's parameters.
        payload_mass: the payload [kg] (>= 0; 0: none).
        payload_center_of_mass: its centre of mass [m] in the payload body's frame.

    Returns:
        the parameters, 10 per adapted body, in one vector.
    """
    from acpp_drake.adaptation.parameters import parameters_from_spatial_inertia
    from acpp_drake.adaptation.regressor import InertialRegressor

    plant = arms.make_control_plant(model)
    regressor = InertialRegressor(plant)
    parameters = scale * regressor.parameters().reshape(-1, 10)
    massive = parameters[:, 0] > 0  # massless bodies (a tool frame) are not adapted
    if validation.nonnegative_scalar(payload_mass, "payload_mass") > 0:
        payload = arms.Payload(
            payload_mass, tuple(validation.vector(payload_center_of_mass, 3, "payload_center_of_mass"))
        )
        parameters[list(regressor.body_names()).index(arms.payload_body(plant))] += parameters_from_spatial_inertia(
            payload.spatial_inertia()
        )
    return parameters[massive].reshape(-1)


def natural_body_gains(
    model: arms.ModelSource, kv, postures, rate: float, reference=None, fallback: float | None = None
) -> tuple[float, ...]:
    """The natural full-parameter law's ``gamma_b`` per adapted body, each body's integral action at its prior
    normalised to one rate (with ``reference``: the gradient law's with ``metric="upper"``, whose ``Gamma_b =
    gamma_b G(P_up,b)^-1`` is the natural metric frozen at the bound ``P_up``).

    Near rest the adaptation is an integral action on the sliding variable (module docstring): a parameter
    error of body ``b`` decays at about ``rho_b gamma_b`` with ``rho_b = max_q max_j (Y_g,jb G(P_0,b)^-1
    Y_g,jb^T / K_v,j)``, ``Y_g,jb`` joint ``j``'s row of body ``b``'s gravity regressor at posture ``q``, and
    ``G(P_0,b)^-1`` the natural rule's metric at the body's prior (its step ``dP = -gamma P S P`` is the
    gradient step of gain ``gamma G(P)^-1``). One ``gamma`` for all gives a light body a rate ``(m_b / m)^2``
    times a heavy one's: on a 6-joint arm a 0.19 kg last body that carries the payload adapted at 0.028 /s
    while the others did at 0.6-2.3 /s (its first moment reached 0.004 of the needed 0.054 in 60 s).
    ``gamma_b = rate / rho_b`` gives every body the same rate at its prior; a body that no gravity row reaches
    on the task's postures (``rho_b = 0``: it is identified only in motion) takes the median of the others.

    Args:
        model: the arm (its control model supplies the priors: ``bodies="all"``, every body with a mass).
        kv: ``K_v`` per joint [N m s / rad] (:func:`rule_gains`).
        postures: ``(k, n)`` postures of the task [rad] (:func:`task_postures`).
        rate: the rate [1/s] (> 0).
        reference: the parameters whose metric is used, 10 per adapted body (the gradient law's
            ``upper_parameters``), or None: the prior.
        fallback: the ``gamma`` of every body on an arm that no gravity row reaches at all (a horizontal
            arm), or None: an error there.

    Returns:
        ``gamma_b``, one per adapted body.

    Raises:
        ValueError: for a non-positive ``rate`` or gain, or an arm no gravity row reaches without ``fallback``.
    """
    from acpp_drake.adaptation.parameters import pseudo_inertias
    from acpp_drake.adaptation.regressor import InertialRegressor
    from acpp_drake.adaptation.update_rules import log_det_metrics

    rate = validation.positive_scalar(rate, "rate")
    plant = arms.make_control_plant(model)
    n = plant.num_velocities()
    kv = validation.positive_vector(kv, n, "kv")
    regressor = InertialRegressor(plant)
    prior = regressor.parameters().reshape(-1, 10)
    adapted = np.flatnonzero(prior[:, 0] > 0)
    at = (
        prior[adapted]
        if reference is None
        else validation.vector(reference, 10 * adapted.size, "reference").reshape(-1, 10)
    )
    metrics = np.linalg.inv(log_det_metrics(pseudo_inertias(at)))
    rho = np.zeros(adapted.size)
    for q in np.atleast_2d(postures):
        Y = regressor.regressor_at(np.concatenate([q, np.zeros(n)]), np.zeros(n), np.zeros(n)).reshape(n, -1, 10)[
            :, adapted
        ]
        per_joint = np.einsum("jbk,bkl,jbl->jb", Y, metrics, Y) / kv[:, None]
        rho = np.maximum(rho, per_joint.max(axis=0))
    reached = rho > 1e-12 * max(rho.max(), 1e-300)
    if not reached.any() and fallback is not None:
        return tuple(float(validation.positive_scalar(fallback, "fallback")) for _ in adapted)
    if not reached.any():
        raise ValueError(
            "model: no body's gravity regressor reaches a joint on the task's postures (a horizontal arm): give parameter_gain"
        )
    gamma = np.where(reached, rate / np.where(reached, rho, 1.0), 0.0)
    gamma[~reached] = np.median(gamma[reached])
    return tuple(float(g) for g in gamma)


def integral_settling_time(
    model: arms.ModelSource,
    q_d,
    kp,
    alpha: float,
    upper_parameters,
    gain: float,
    initial_error,
    tolerance: float = 1e-3,
    horizon: float = 1e4,
) -> float:
    """How long the adaptation's integral action takes to remove a gravity error at the set-point ``q_d``: the
    time after which the linearised static error falls below ``tolerance``.

    At rest near ``q_d`` the loop holds ``K_p qtilde = Y_g theta_tilde`` (``Y_g`` the gravity regressor at
    ``q_d``) and the gradient law with ``metric="upper"`` moves ``theta_tilde' = -Gamma Y_g^T s`` with ``s = alpha
    qtilde`` and ``Gamma = gain G(P_up)^-1`` (the natural metric at the bound), so ``theta_tilde(t) = exp(-A t)
    theta_tilde(0)`` with ``A = alpha Gamma Y_g^T K_p^-1 Y_g`` and the error ``qtilde(t) = K_p^-1 Y_g theta_tilde(t)``.
    The slowest modes of ``A`` alone say little (a light wrist's hardly excited directions take 10^3-10^5 s);
    the error that the expected model error puts on them is what decides. Measured against the study's runs
    (gradient law, 8 draws, T = 5 and 10 ms): the estimate is 1-6 s on the LBR4+ and the UR5 (medians 6-8 s),
    54-93 s on the xArm7 (with 250 s runs every draw settled, median 128 s; with 60 and 120 s runs 3 of 8) and
    80-100 s on the Z1 (median 32 s): a scale, within a factor of 3 either way.

    Args:
        model: the arm (the control model).
        q_d: the set-point [rad].
        kp: ``K_p`` per joint [N m / rad].
        alpha: the sliding-variable gain [1/s].
        upper_parameters: ``P_up``'s parameters, 10 per adapted body (:func:`largest_plausible_parameters`).
        gain: the gradient law's ``gamma`` (one for every body).
        initial_error: ``theta_tilde(0)``, 10 per adapted body (e.g. the link error and the largest payload).
        tolerance: the error [rad] (the study's settling tolerance).
        horizon: the longest time [s] looked at.

    Returns:
        the time [s] (``horizon`` when the error is still above ``tolerance`` then; 0 when it starts below).
    """
    from acpp_drake.adaptation.parameters import pseudo_inertias
    from acpp_drake.adaptation.regressor import InertialRegressor
    from acpp_drake.adaptation.update_rules import log_det_metrics

    plant = arms.make_control_plant(model)
    n = plant.num_velocities()
    kp = validation.positive_vector(kp, n, "kp")
    alpha, gain = validation.positive_scalar(alpha, "alpha"), validation.positive_scalar(gain, "gain")
    regressor = InertialRegressor(plant)
    adapted = np.flatnonzero(regressor.parameters().reshape(-1, 10)[:, 0] > 0)
    upper = validation.vector(upper_parameters, 10 * adapted.size, "upper_parameters").reshape(-1, 10)
    theta0 = validation.vector(initial_error, 10 * adapted.size, "initial_error")
    Y = regressor.regressor_at(
        np.concatenate([validation.vector(q_d, n, "q_d"), np.zeros(n)]), np.zeros(n), np.zeros(n)
    )
    Y = Y.reshape(n, -1, 10)[:, adapted].reshape(n, -1)
    Gamma = block_diag(*(gain * np.linalg.inv(log_det_metrics(pseudo_inertias(upper)))))
    # A = alpha Gamma Y^T K_p^-1 Y is similar to the symmetric S = alpha Gamma^1/2 Y^T K_p^-1 Y Gamma^1/2.
    root = np.linalg.cholesky(Gamma)
    S = alpha * root.T @ Y.T @ (Y / kp[:, None]) @ root
    rates, modes = np.linalg.eigh(S)
    coefficients = modes.T @ np.linalg.solve(root, theta0)
    to_error = (Y / kp[:, None]) @ root @ modes

    def error(t):
        return float(np.linalg.norm(to_error @ (np.exp(-np.maximum(rates, 0.0) * t) * coefficients)))

    times = np.concatenate([[0.0], np.geomspace(1e-2, horizon, 2000)])  # 0.5 % apart: the last crossing, not the first
    above = np.flatnonzero([error(t) >= tolerance for t in times])
    if above.size == 0:
        return 0.0
    return float(times[min(above[-1] + 1, times.size - 1)])
