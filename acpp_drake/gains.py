"""Feedback and adaptation gains chosen by a stated rule from the model, its expected error, the period and the
effort limits, instead of copied from a paper.

The rule (:func:`rule_gains`) keeps the ACPP paper's structure ``K_p = alpha K_v`` (scalar gains, the
sliding variable ``s = qtilde_dot + alpha qtilde``) and picks ``K_v`` from two bounds:

- **accuracy**: an adaptive law removes the model error only as fast as its estimates converge; until then
  the feedback alone must hold the arm near the target. At a set-point the closed loop's static error from a
  gravity error ``dg`` is ``qtilde = K_p^-1 dg``, so ``|qtilde| <= x`` (the accepted error) needs
  ``K_p >= dg_max / x``, that is ``K_v >= dg_max / (alpha x)``;
- **sampling**: the torque is held for a period ``T``; the velocity loop ``H vdot = -K_v v`` held over ``T``
  multiplies ``v`` by ``1 - K_v T / H`` per sample (and a held torque adds one period of delay), so
  ``K_v T / H_min`` must stay well below 1. The rule takes ``K_v <= margin H_min / T`` with ``H_min`` a
  lower bound on the joint-space inertia (the smallest reflected inertia the true arm may have: links add
  a positive semi-definite term) and ``margin`` 0.25.

``K_v = min(accuracy bound, sampling bound)``: where the sampling bound wins (large ``T``), the accuracy
bound is not met and the reason says so. ``dg_max`` is computed from the plant (:func:`gravity_error_bound`):
the worst gravity error at the target over the stated link-mass spread and payload range. The effort limits
check that the target can be held at all (``|g(q_d)| + dg <= limits``); a large set-point step still
saturates at first (``K_p |q0 - q_d|`` is reported against the limits when ``q0`` is given).

Assumptions, stated: the error is dominated by gravity at the target (a set-point task; along a fast
trajectory the inertial error adds ``dM qddot``); link masses scale by one factor within ``1 +- mass_spread``
(so ``g`` scales with it), the payload sits at ``payload_center_of_mass`` of the last body; the inertia lower
bound holds for every joint at every posture.

The adaptation gain of the natural full-parameter law: ``gamma = parameter_rate K_v`` (``parameter_rate``
0.35 rad / (N m s) by default; None passes a given ``gamma`` through). Near the target the adaptation is an integral action on the sliding variable: linearised at rest, a
parameter error ``dpi`` leaves ``K_v s = Y dpi`` and decays as ``dpi' = -gamma Y^T s``, at the rate
``gamma |Y|^2 / K_v``. Holding ``gamma / K_v`` keeps that rate as the sampling bound lowers ``K_v`` with
``T``; a ``gamma`` fixed across periods makes the integral action relatively faster the larger ``T``, until
the loop rings instead of settling. Measured on 9 of the robustness study's model-error draws per period
(the study's default runs all 100 with it): ``gamma`` 10 settled 9, 7, 6, 0 and 0 of 9 at T = 1, 5, 10, 25,
50 ms; ``gamma`` near ``0.35 K_v`` (30, 6, 3, 1, 0.6) settled 9, 9, 9, 9 and 7.

The paper's gains (:data:`PAPER_GAINS`) stay available and are the reproductions' defaults.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from acpp_drake import models, validation

PAPER_GAINS = {"kp": 9.0, "kv": 6.0, "alpha": 1.5, "adaptation_gain": 0.15}
"""The ACPP paper's section 4 gains (``K_p``, ``K_v``, ``alpha``, ``L``)."""


@dataclass(frozen=True)
class Gains:
    """Gains and, for each, why it has its value (``reasons``, keyed by the gain's name).

    Args:
        kp: ``K_p`` [N m / rad].
        kv: ``K_v`` [N m s / rad].
        alpha: the sliding-variable gain [1/s].
        adaptation_gain: the rotor-inertia gain ``L``.
        parameter_gain: the natural full-parameter law's ``gamma``.
        max_rate: the natural rule's trust region [nepers per second], or None (per sample).
        reasons: why each gain has its value, keyed by the gain's name.
    """

    kp: float
    kv: float
    alpha: float
    adaptation_gain: float
    parameter_gain: float
    max_rate: float | None
    reasons: dict[str, str]

    def as_dict(self) -> dict:
        """The gains and their reasons as plain data (``results.json``)."""
        return dataclasses.asdict(self)


def _gravity(plant, q) -> np.ndarray:
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return -plant.CalcGravityGeneralizedForces(context)


def gravity_error_bound(
    model: models.ModelSource,
    q,
    *,
    mass_spread: float = 0.2,
    payload_mass: float = 0.0,
    payload_center_of_mass=(0.0, 0.0, 0.0),
) -> np.ndarray:
    """Per joint, the largest ``|g_true(q) - g_model(q)|`` [N m] when every link mass is off by one factor in
    ``[1 - mass_spread, 1 + mass_spread]`` and a payload of up to ``payload_mass`` kg sits at
    ``payload_center_of_mass`` of the model's last body: ``mass_spread |g(q)| + payload_mass |g_1kg(q)|``
    (``g`` is linear in the masses and first moments, so the worst case is at a corner of the box).

    Args:
        model: a shipped model's name or a URDF/SDFormat path (the control model).
        q: the posture [rad].
        mass_spread: the relative link-mass error (>= 0).
        payload_mass: the largest payload [kg] (>= 0).
        payload_center_of_mass: its centre of mass [m] in the last body's frame.

    Returns:
        the bound per joint [N m].

    Raises:
        ValueError: for a ``q`` of the wrong length, a negative spread or payload mass, or a non-finite value.
        TypeError: for a value that is not numeric.
    """
    plant = models.make_control_plant(model)
    q = validation.vector(q, plant.num_positions(), "q")
    spread = validation.nonnegative_scalar(mass_spread, "mass_spread")
    payload_mass = validation.nonnegative_scalar(payload_mass, "payload_mass")
    links = _gravity(plant, q)
    bound = spread * np.abs(links)
    if payload_mass > 0:
        loaded = models.make_true_plant(model, payload=models.Payload(1.0, tuple(validation.vector(payload_center_of_mass, 3, "payload_center_of_mass"))))
        bound += payload_mass * np.abs(_gravity(loaded, q) - links)
    return bound


def largest_plausible_parameters(
    model: models.ModelSource,
    *,
    mass_spread: float = 0.2,
    payload_mass: float = 0.0,
    payload_center_of_mass=(0.0, 0.0, 0.0),
    margin: float = 1.25,
) -> np.ndarray:
    """The parameters (10 per moving body with a mass, in :class:`~acpp_drake.inertial.InertialRegressor`
    order: the bodies ``bodies="all"`` adapts) of the largest body the stated model error allows, times
    ``margin``: ``margin ((1 + mass_spread) pi_b + pi_payload)`` with the payload on the last body with a mass
    (as :class:`~acpp_drake.models.Payload` places it). Its pseudo-inertias
    bound every draw of that error from above in the Loewner order (scaling a body's mass and its rotational
    inertia about the centre of mass by factors up to ``1 + mass_spread`` scales the two positive
    semi-definite parts of its pseudo-inertia, a payload adds its own): the ``upper_parameters`` of
    :class:`~acpp_drake.controllers.InertialParameterAdaptiveController`.

    Args:
        model: a shipped model's name or a URDF/SDFormat path (the control model).
        mass_spread: the relative link-mass error, in [0, 1).
        payload_mass: the largest payload [kg] (>= 0).
        payload_center_of_mass: its centre of mass [m] in the frame of the last body with a mass.
        margin: the factor on the result (>= 1).

    Returns:
        the parameters, 10 per moving body with a mass, in one vector.

    Raises:
        ValueError: for a spread outside [0, 1), a negative payload or a margin below 1.
    """
    from acpp_drake.inertial import InertialRegressor, parameters_from_spatial_inertia

    spread = validation.nonnegative_scalar(mass_spread, "mass_spread")
    if spread >= 1:
        raise ValueError(f"mass_spread: must be in [0, 1), got {spread}")
    payload_mass = validation.nonnegative_scalar(payload_mass, "payload_mass")
    margin = validation.positive_scalar(margin, "margin")
    if margin < 1:
        raise ValueError(f"margin: must be >= 1, got {margin}")
    regressor = InertialRegressor(models.make_control_plant(model))
    upper = (1 + spread) * regressor.parameters().reshape(-1, 10)
    upper = upper[upper[:, 0] > 0]  # massless bodies (a tool frame) are not adapted
    # The last row left is models.payload_body's: the last body with a mass in the same (Drake's) order.
    if payload_mass > 0:
        payload = models.Payload(payload_mass, tuple(validation.vector(payload_center_of_mass, 3, "payload_center_of_mass")))
        upper[-1] += parameters_from_spatial_inertia(payload.spatial_inertia())
    return margin * upper.reshape(-1)


def rule_gains(
    model: models.ModelSource,
    q_d,
    period: float,
    *,
    inertia_lower_bound: float,
    accepted_error: float = 0.05,
    alpha: float = 1.5,
    mass_spread: float = 0.2,
    payload_mass: float = 0.0,
    payload_center_of_mass=(0.0, 0.0, 0.0),
    margin: float = 0.25,
    q0=None,
    adaptation_gain: float = PAPER_GAINS["adaptation_gain"],
    parameter_gain: float = 1.0,
    max_rate: float | None = 4.0,
    parameter_rate: float | None = 0.35,
) -> Gains:
    """The gains of the module's rule for a set-point ``q_d`` of ``model`` sampled at ``period`` [s].

    Args:
        model: a shipped model's name or a URDF/SDFormat path (the control model: its links and limits).
        q_d: the target posture.
        period: the sampling period ``T`` [s].
        inertia_lower_bound: ``H_min`` [kg m^2], a lower bound of the true joint-space inertia's diagonal
            (e.g. the smallest true reflected inertia a study allows).
        accepted_error: ``x`` [rad], the static error the feedback alone must keep under ``dg_max``.
        alpha: the sliding-variable gain (``K_p = alpha K_v``).
        mass_spread, payload_mass, payload_center_of_mass: the expected model error
            (:func:`gravity_error_bound`).
        margin: the sampling bound's factor (``K_v T / H_min <= margin``), in (0, 1].
        q0: the start posture, to report the first torque against the effort limits (optional).
        adaptation_gain: the rotor-inertia gain ``L`` (passed through: the paper's by default).
        parameter_gain: the natural full-parameter law's ``gamma`` (passed through when ``parameter_rate`` is None).
        parameter_rate: [rad / (N m s)] the rule's adaptation gain ``gamma = parameter_rate K_v`` (module
            docstring); None: ``parameter_gain`` instead.
        max_rate: the natural rule's trust region [nepers per second] (passed through; None: per sample instead).

    Returns:
        :class:`Gains` with a reason for each value.

    Raises:
        ValueError: for a bad argument, or when the effort limits cannot hold the target under the expected
            gravity error.
    """
    plant = models.make_control_plant(model)
    n = plant.num_positions()
    q_d = validation.vector(q_d, n, "q_d")
    T = validation.positive_scalar(period, "period")
    H_min = validation.positive_scalar(inertia_lower_bound, "inertia_lower_bound")
    x = validation.positive_scalar(accepted_error, "accepted_error")
    alpha = validation.positive_scalar(alpha, "alpha")
    margin = validation.positive_scalar(margin, "margin")
    adaptation_gain = validation.positive_scalar(adaptation_gain, "adaptation_gain")
    parameter_gain = validation.positive_scalar(parameter_gain, "parameter_gain")
    if parameter_rate is not None:
        parameter_rate = validation.positive_scalar(parameter_rate, "parameter_rate")
    if max_rate is not None:
        max_rate = validation.positive_scalar(max_rate, "max_rate")
    if margin > 1:
        raise ValueError(f"margin: must be in (0, 1], got {margin}")
    dg = gravity_error_bound(model, q_d, mass_spread=mass_spread, payload_mass=payload_mass, payload_center_of_mass=payload_center_of_mass)
    dg_max = float(dg.max())
    limits = models.effort_limits(model)
    holding = np.abs(_gravity(plant, q_d)) + dg
    if np.any(holding > limits):
        joint = int(np.argmax(holding / limits))
        raise ValueError(
            f"q_d: joint {joint + 1} needs up to {holding[joint]:.3g} N m to hold the target under the expected model error, "
            f"above its effort limit {limits[joint]:.3g} N m"
        )
    accuracy = dg_max / (alpha * x)
    sampling = margin * H_min / T
    kv = min(accuracy, sampling)
    if kv == accuracy:
        why_kv = (
            f"accuracy bound dg_max / (alpha x) = {dg_max:.3g} / ({alpha:g} x {x:g}) = {accuracy:.3g} N m s/rad (static gravity error <= x); "
            f"below the sampling bound margin H_min / T = {margin:g} x {H_min:.3g} / {T:g} = {sampling:.3g}"
        )
    else:
        why_kv = (
            f"sampling bound margin H_min / T = {margin:g} x {H_min:.3g} / {T:g} = {sampling:.3g} N m s/rad, below the accuracy bound "
            f"{accuracy:.3g}: the static error before the estimates converge may reach dg_max / (alpha K_v) = {dg_max / (alpha * sampling):.3g} rad > x"
        )
    kp = alpha * kv
    why_kp = f"alpha K_v = {alpha:g} x {kv:.3g}: the paper's structure (s = qtilde_dot + alpha qtilde)"
    if q0 is not None:
        step = np.abs(validation.vector(q0, n, "q0") - q_d)
        first = kp * step
        over = np.flatnonzero(first > limits)
        if over.size:
            why_kp += f"; the first sample asks K_p |q0 - q_d| up to {first.max():.3g} N m, above the limits on joints {[int(j) + 1 for j in over]} (saturates at first)"
    reasons = {
        "kp": why_kp,
        "kv": why_kv,
        "alpha": f"{alpha:g} 1/s: given (the paper's)",
        "adaptation_gain": f"{adaptation_gain:g}: given (the paper's rotor-inertia gain L by default)",
        "parameter_gain": f"{parameter_gain:g}: given (the natural rule's gamma, per unit of the prior's scale)",
    }  # fmt: skip
    if parameter_rate is not None:
        parameter_gain = parameter_rate * kv
        reasons["parameter_gain"] = (
            f"parameter_rate K_v = {parameter_rate:g} x {kv:.3g} = {parameter_gain:.3g}: the adaptation acts on s as an integral action "
            "of gain ~ gamma; gamma / K_v fixed keeps its time constant as the sampling bound lowers K_v"
        )
    reasons |= {
        "max_rate": "None: the natural rule's trust region is per sample (max_step)" if max_rate is None else
        f"{max_rate:g} nepers/s: given (the natural rule's trust region per second, the same at every period)",
    }
    return Gains(float(kp), float(kv), float(alpha), adaptation_gain, parameter_gain, max_rate, reasons)
