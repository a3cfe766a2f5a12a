"""Feedback and adaptation gains chosen by a stated rule from the model, its expected error, the period and the
effort limits, instead of copied from a paper.

The rule (:func:`rule_gains`) keeps the ACPP paper's structure ``K_p = alpha K_v`` (the sliding variable
``s = qtilde_dot + alpha qtilde``) with diagonal gains, one entry per joint, from two bounds per joint:

- **accuracy**: an adaptive law removes the model error only as fast as its estimates converge; until then
  the feedback alone must hold the arm near the target. At a set-point the closed loop's static error from a
  gravity error ``dg_j`` on joint ``j`` is ``dg_j / K_p,j``, so ``|qtilde_j| <= x`` (the accepted error)
  needs ``K_v,j >= dg_j / (alpha x)``;
- **sampling**: the torque is held for a period ``T``; joint ``j``'s velocity loop ``H_j vdot = -K_v,j v``
  held over ``T`` multiplies ``v`` by ``1 - K_v,j T / H_j`` per sample, stable for ``K_v,j T / H_j < 2``
  (checked: the one-period map of PD on the LBR4+ with ``K_v T / H_lo = 1`` per joint is stable up to 3 T and
  unstable at 4 T), so the rule keeps ``K_v,j <= margin H_lo,j / T`` with ``H_lo,j`` a lower bound of joint
  ``j``'s inertia and ``margin`` 0.25, a factor 8 below the limit for what a diagonal bound misses.

``H_lo,j = (1 - mass_spread) min_q M_links(q)_jj + s_lo r_j`` (:func:`joint_inertia_bounds`): the links'
mass matrix of the control model at the postures the task visits (from ``q0`` to ``q_d``; a link mass and
rotational inertia scaled by factors ``>= 1 - mass_spread`` scale both positive semi-definite parts of
``M``), plus the smallest reflected inertia a draw allows (``s_lo`` times the arm's ``r_j``).

Every joint gets the same closed-loop bandwidth ``lambda = K_v,j / H_lo,j``: the smallest that meets every
joint's accuracy bound, ``max_j dg_j / (alpha x H_lo,j)``, capped by the sampling bound ``margin / T``. So a
shoulder that carries ten times a wrist's inertia gets ten times its gain, and no joint is starved by the
lightest one (a single scalar from the smallest inertia of any joint left shoulders 1.8-6.2 rad of static
error on a 6- and a 7-joint arm). Where the cap wins, a joint's accuracy bound may be unmet: the rule warns
(:class:`GainRuleWarning`) naming the joint, its bound and its expected static error ``dg_j / K_p,j``.

The rule then checks its own result on the coupled arm: ``rho = max_q lambda_max(T K_v^1/2 H_lo(q)^-1
K_v^1/2)`` with ``H_lo(q) = (1 - mass_spread) M_links(q) + s_lo diag(r)`` (the lightest arm the draws allow:
``H^-1`` is largest there in the Loewner order) must stay below ``coupled_margin`` (1: half the limit 2 of
the sampled velocity loop); where the joints' coupling pushes it above (1.03 on a 6-joint arm whose
per-joint bounds ignore the shoulder-elbow coupling), every gain is scaled down by ``coupled_margin / rho``. Finally (``check_stability``) the sampled loop of the lightest true plant under
PD with ``C qdot + g`` and these gains must be stable at ``period_margin T`` (the one-period map of
:mod:`acpp_drake.analysis.stability`, with every joint damping the true plant has); the gains are lowered by 0.7
until it is.

``dg_j`` is computed from the plant (:func:`gravity_error_bound`): the worst gravity error at the target
over the stated link-mass spread and payload range. The effort limits check that the target and every
posture on the way can be held at all (``|g(q)| + dg(q) <= limits``); a large set-point step still
saturates at first (``K_p |q0 - q_d|`` is reported against the limits when ``q0`` is given).

Assumptions, stated: the error is dominated by gravity at the target (a set-point task; along a fast
trajectory the inertial error adds ``dM qddot``); link masses scale by one factor within ``1 +- mass_spread``
(so ``g`` scales with it), the payload sits at ``payload_center_of_mass`` of the payload body (:func:`~acpp_drake.arms.plants.payload_body`); the inertia
bounds hold at the postures between ``q0`` and ``q_d`` (the straight line in joint space).

The adaptation gain of the natural full-parameter law: ``gamma = parameter_rate K_v`` (``parameter_rate``
0.35 rad / (N m s) by default; None passes a given ``gamma`` through), with ``K_v`` the smallest joint's
(the LBR4+'s scalar rule at the same periods). Near the target the adaptation is an integral action on the
sliding variable: linearised at rest, a parameter error ``dpi`` leaves ``K_v s = Y dpi`` and decays as
``dpi' = -gamma Y^T s``, at the rate ``gamma |Y|^2 / K_v``. Holding ``gamma / K_v`` keeps that rate as the
sampling bound lowers ``K_v`` with ``T``; a ``gamma`` fixed across periods makes the integral action
relatively faster the larger ``T``, until the loop rings instead of settling. Measured on 9 of the
robustness study's model-error draws per period on the LBR4+: ``gamma`` 10 settled 9, 7, 6, 0 and 0 of 9 at
T = 1, 5, 10, 25, 50 ms; ``gamma`` near ``0.35 K_v`` (30, 6, 3, 1, 0.6) settled 9, 9, 9, 9 and 7. Per body,
:func:`natural_body_gains` gives every body the same rate of that integral action at its prior instead.

The paper's gains (:data:`PAPER_GAINS`) stay available and are the reproductions' defaults.
"""

from __future__ import annotations

import dataclasses
import json
import warnings
from dataclasses import dataclass

import numpy as np

from acpp_drake import arms, validation
from acpp_drake.analysis.model_error import gravity_terms

__all__ = [
    "PAPER_GAINS",
    "GainRuleWarning",
    "Gains",
    "coupled_ratio",
    "joint_inertia_bounds",
    "rule_gains",
    "task_postures",
]

PAPER_GAINS = {"kp": 9.0, "kv": 6.0, "alpha": 1.5, "adaptation_gain": 0.15}
"""The ACPP paper's section 4 gains (``K_p``, ``K_v``, ``alpha``, ``L``)."""


class GainRuleWarning(UserWarning):
    """The gain rule could not meet a joint's accuracy bound (the message names the joint, the bound and the
    expected static error)."""


@dataclass(frozen=True)
class Gains:
    """Gains and, for each, why it has its value (``reasons``, keyed by the gain's name).

    Args:
        kp: ``K_p`` [N m / rad], one per joint.
        kv: ``K_v`` [N m s / rad], one per joint.
        alpha: the sliding-variable gain [1/s].
        adaptation_gain: the rotor-inertia gain ``L``.
        parameter_gain: the natural full-parameter law's ``gamma`` (before :func:`natural_body_gains`).
        max_rate: the natural rule's trust region [nepers per second], or None (per sample).
        reasons: why each gain has its value, keyed by the gain's name.
        joints: the joints' names, in the order of ``kp`` and ``kv``.
        inertia_low: the lower bound ``H_lo`` of each joint's inertia the rule used [kg m^2]
            (:func:`joint_inertia_bounds`).
        inertia_high: the upper bound ``H_hi`` of each joint's inertia the rule used [kg m^2], or None where only a
            lower bound was given.
        static_error: each joint's expected static error before the estimates converge, ``dg_j / K_p,j`` [rad].
        unmet: the joints whose accuracy bound is not met (static error above the accepted one).
        coupled_ratio: ``rho`` of the coupled check (module docstring), after any lowering; None without it.
        time_constant: the slowest closed-loop time constant ``max(1 / alpha, max_j H_hi,j / K_v,j)`` [s] (None
            without ``inertia_high``).
    """

    kp: tuple[float, ...]
    kv: tuple[float, ...]
    alpha: float
    adaptation_gain: float
    parameter_gain: float
    max_rate: float | None
    reasons: dict[str, str]
    joints: tuple[str, ...] = ()
    inertia_low: tuple[float, ...] = ()
    inertia_high: tuple[float, ...] | None = None
    static_error: tuple[float, ...] = ()
    unmet: tuple[str, ...] = ()
    coupled_ratio: float | None = None
    time_constant: float | None = None

    def as_dict(self) -> dict:
        """The gains and their reasons as plain data (``results.json``: tuples become lists)."""
        return json.loads(json.dumps(dataclasses.asdict(self)))


def task_postures(q_d, q0=None, count: int = 11) -> np.ndarray:
    """The postures a set-point task visits: ``count`` points on the straight line from ``q0`` to ``q_d`` in
    joint space (only ``q_d`` without ``q0``).

    Args:
        q_d: the target [rad].
        q0: the start [rad], or None.
        count: the number of points (>= 2) with ``q0``.

    Returns:
        ``(count, n)`` postures (``(1, n)`` without ``q0``).
    """
    q_d = np.asarray(q_d, dtype=float)
    if q0 is None:
        return q_d[None, :]
    return np.asarray(q0, dtype=float) + np.linspace(0.0, 1.0, count)[:, None] * (q_d - np.asarray(q0, dtype=float))


def _link_mass_matrices(plant, postures) -> np.ndarray:
    context = plant.CreateDefaultContext()
    matrices = []
    for q in postures:
        plant.SetPositions(context, q)
        matrices.append(plant.CalcMassMatrix(context))
    return np.array(matrices)


def joint_inertia_bounds(
    model: arms.ModelSource,
    postures,
    *,
    reflected_inertia_scale=(1.0, 1.0),
    mass_spread: float = 0.0,
    payload_mass: float = 0.0,
    payload_center_of_mass=(0.0, 0.0, 0.0),
) -> tuple[np.ndarray, np.ndarray]:
    """Per joint, bounds of the true joint-space inertia's diagonal ``H_jj`` over ``postures`` and the draws of
    a model error: ``low_j = (1 - mass_spread) min_q M_links(q)_jj + s_lo r_j`` and ``high_j = (1 + mass_spread)
    max_q M_links(q)_jj + s_hi r_j + payload_mass max_q M_1kg(q)_jj``, with ``M_links`` the control model's
    mass matrix (links only), ``r`` the arm's reflected inertia, ``[s_lo, s_hi]`` its scale range and
    ``M_1kg`` what a 1 kg payload at ``payload_center_of_mass`` of the payload body adds.

    Args:
        model: the arm (any model source).
        postures: ``(k, n)`` postures [rad] (e.g. :func:`task_postures`).
        reflected_inertia_scale: ``(s_lo, s_hi)``, the range of the true reflected inertia's scale.
        mass_spread: the relative link-mass and link-inertia error, in [0, 1).
        payload_mass: the largest payload [kg] (>= 0).
        payload_center_of_mass: its centre of mass [m] in the payload body's frame (:func:`~acpp_drake.arms.plants.payload_body`).

    Returns:
        ``(low, high)`` [kg m^2], one entry per joint each.

    Raises:
        ValueError: for a bad scale range, spread or payload, or postures of the wrong width.
    """
    plant = arms.make_control_plant(model)
    n = plant.num_velocities()
    postures = np.atleast_2d(np.asarray(postures, dtype=float))
    if postures.shape[1] != n or not np.all(np.isfinite(postures)):
        raise ValueError(f"postures: expected finite rows of {n} joint positions, got shape {postures.shape}")
    s_lo, s_hi = validation.vector(reflected_inertia_scale, 2, "reflected_inertia_scale")
    if not 0 <= s_lo <= s_hi:
        raise ValueError(
            f"reflected_inertia_scale: expected (low, high) with 0 <= low <= high, got {list(reflected_inertia_scale)}"
        )
    spread = validation.nonnegative_scalar(mass_spread, "mass_spread")
    if spread >= 1:
        raise ValueError(f"mass_spread: must be in [0, 1), got {spread}")
    payload_mass = validation.nonnegative_scalar(payload_mass, "payload_mass")
    links = np.diagonal(_link_mass_matrices(plant, postures), axis1=1, axis2=2)
    reflected = arms.true_reflected_inertia(model)
    low = (1 - spread) * links.min(axis=0) + s_lo * reflected
    high = (1 + spread) * links.max(axis=0) + s_hi * reflected
    if payload_mass > 0:
        payload = arms.Payload(1.0, tuple(validation.vector(payload_center_of_mass, 3, "payload_center_of_mass")))
        loaded = arms.make_true_plant(model, payload=payload, reflected_inertia_scale=0.0)
        added = np.diagonal(_link_mass_matrices(loaded, postures), axis1=1, axis2=2) - links
        high = high + payload_mass * added.max(axis=0)
    return low, high


def coupled_ratio(
    model: arms.ModelSource,
    kv,
    period: float,
    postures,
    *,
    reflected_inertia_scale_low: float = 1.0,
    mass_spread: float = 0.0,
) -> float:
    """``rho = max_q lambda_max(T K_v^1/2 H_lo(q)^-1 K_v^1/2)``, ``H_lo(q) = (1 - mass_spread) M_links(q) + s_lo
    diag(r)``: the velocity loop's largest per-sample gain on the lightest coupled arm (module docstring).

    Args:
        model: the arm.
        kv: ``K_v`` [N m s / rad], one per joint.
        period: ``T`` [s].
        postures: ``(k, n)`` postures [rad].
        reflected_inertia_scale_low: ``s_lo``.
        mass_spread: the relative link error.

    Returns:
        ``rho``.

    Raises:
        ValueError: for an arm whose lightest inertia is singular (no rotor inertia and a massless joint).
    """
    plant = arms.make_control_plant(model)
    root = np.sqrt(validation.positive_vector(kv, plant.num_velocities(), "kv"))
    rotors = reflected_inertia_scale_low * arms.true_reflected_inertia(model)
    matrices = (1 - mass_spread) * _link_mass_matrices(plant, np.atleast_2d(postures)) + np.diag(rotors)
    if np.any(np.linalg.eigvalsh(matrices)[:, 0] <= 0):
        raise ValueError(
            "model: the lightest joint-space inertia the draws allow is singular (a joint with neither link nor rotor inertia)"
        )
    scaled = root[None, :, None] * np.linalg.inv(matrices) * root[None, None, :]
    return float(period * np.linalg.eigvalsh(scaled)[:, -1].max())


def _stable_at(model, kp, kv, period: float, q_d, true_plant: dict) -> float:
    """The spectral radius of PD with ``C qdot + g`` at ``period`` on the true plant ``true_plant`` describes."""
    from acpp_drake.analysis.stability import one_period_map
    from acpp_drake.controllers import PDController

    law = PDController(arms.make_control_plant(model), kp=np.asarray(kp), kv=np.asarray(kv), period=period)
    return one_period_map(
        law, q_d, model=model, true_plant=true_plant, steps_per_period=50, accuracy=1e-8
    ).spectral_radius


def rule_gains(
    model: arms.ModelSource,
    q_d,
    period: float,
    *,
    inertia_lower_bound=None,
    reflected_inertia_scale=(1.0, 1.0),
    accepted_error: float = 0.05,
    alpha: float = 1.5,
    mass_spread: float = 0.2,
    payload_mass: float = 0.0,
    payload_center_of_mass=(0.0, 0.0, 0.0),
    margin: float = 0.25,
    coupled_margin: float = 1.0,
    q0=None,
    adaptation_gain: float = PAPER_GAINS["adaptation_gain"],
    parameter_gain: float = 1.0,
    max_rate: float | None = 4.0,
    parameter_rate: float | None = 0.35,
    check_stability: bool = False,
    period_margin: float = 1.5,
) -> Gains:
    """The gains of the module's rule for a set-point ``q_d`` of ``model`` sampled at ``period`` [s].

    Args:
        model: any model source (the control model: its links and limits; its reflected inertia for the bounds).
        q_d: the target posture.
        period: the sampling period ``T`` [s].
        inertia_lower_bound: ``H_lo`` [kg m^2], a number for every joint or one per joint; None (default):
            :func:`joint_inertia_bounds` over the postures from ``q0`` to ``q_d`` (and then the coupled check).
        reflected_inertia_scale: ``(s_lo, s_hi)``, the range of the true reflected inertia's scale.
        accepted_error: ``x`` [rad], the static error the feedback alone must keep under ``dg``.
        alpha: the sliding-variable gain (``K_p = alpha K_v``).
        mass_spread: the expected relative link-mass error (>= 0; :func:`gravity_error_bound`).
        payload_mass: the largest expected payload [kg] (>= 0; :func:`gravity_error_bound`).
        payload_center_of_mass: its centre of mass [m] in the payload body's frame (:func:`gravity_error_bound`).
        margin: the sampling bound's factor (``K_v,j T / H_lo,j <= margin``), in (0, 1].
        coupled_margin: the coupled check's bound on ``rho``, in (0, 1].
        q0: the start posture: the bounds and the effort check over the postures to ``q_d``, and the first
            torque reported against the effort limits (optional).
        adaptation_gain: the rotor-inertia gain ``L`` (passed through: the paper's by default).
        parameter_gain: the natural full-parameter law's ``gamma`` (passed through when ``parameter_rate`` is None).
        max_rate: the natural rule's trust region [nepers per second] (passed through; None: per sample instead).
        parameter_rate: [rad / (N m s)] the rule's adaptation gain ``gamma = parameter_rate min_j K_v,j`` (module
            docstring); None: ``parameter_gain`` instead.
        check_stability: check the sampled loop of the lightest true plant at ``period_margin T`` and lower
            the gains until it is stable (module docstring; ~0.1 s per check on a 7-joint arm); after 10 tries a
            :class:`GainRuleWarning` says that no gain makes it stable, and the reason says so.
        period_margin: that check's factor on ``T`` (>= 1).

    Returns:
        :class:`Gains` with a reason for each value. A :class:`GainRuleWarning` names every joint whose
        accuracy bound is not met.

    Raises:
        ValueError: for a bad argument, or when the effort limits cannot hold a posture of the task under the
            expected gravity error.

    Example:
        Per-joint gains for the LBR4+ at T = 5 ms, from the set-point task's start to its target:

        >>> import numpy as np
        >>> from acpp_drake import analysis
        >>> q0 = np.array([0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0])
        >>> q_d = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])
        >>> gains = analysis.rule_gains("lbr4p", q_d, 0.005, q0=q0)
        >>> [round(k) for k in gains.kv]
        [37, 75, 51, 31, 20, 20, 20]
        >>> bool(np.allclose(gains.kp, 1.5 * np.array(gains.kv)))  # K_p = alpha K_v, alpha 1.5
        True
    """
    plant = arms.make_control_plant(model)
    n = plant.num_positions()
    joints = arms.joint_names(plant)
    q_d = validation.vector(q_d, n, "q_d")
    T = validation.positive_scalar(period, "period")
    x = validation.positive_scalar(accepted_error, "accepted_error")
    alpha = validation.positive_scalar(alpha, "alpha")
    margin = validation.positive_scalar(margin, "margin")
    coupled_margin = validation.positive_scalar(coupled_margin, "coupled_margin")
    adaptation_gain = validation.positive_scalar(adaptation_gain, "adaptation_gain")
    parameter_gain = validation.positive_scalar(parameter_gain, "parameter_gain")
    period_margin = validation.positive_scalar(period_margin, "period_margin")
    if parameter_rate is not None:
        parameter_rate = validation.positive_scalar(parameter_rate, "parameter_rate")
    if max_rate is not None:
        max_rate = validation.positive_scalar(max_rate, "max_rate")
    for value, name in ((margin, "margin"), (coupled_margin, "coupled_margin")):
        if value > 1:
            raise ValueError(f"{name}: must be in (0, 1], got {value}")
    if period_margin < 1:
        raise ValueError(f"period_margin: must be >= 1, got {period_margin}")
    if not isinstance(check_stability, bool):
        raise TypeError(f"check_stability: expected a bool, got {type(check_stability).__name__}")
    q0 = None if q0 is None else validation.vector(q0, n, "q0")
    postures = task_postures(q_d, q0)
    s_lo, s_hi = validation.vector(reflected_inertia_scale, 2, "reflected_inertia_scale")
    if not 0 <= s_lo <= s_hi:
        raise ValueError(
            f"reflected_inertia_scale: expected (low, high) with 0 <= low <= high, got {list(reflected_inertia_scale)}"
        )
    error = dict(mass_spread=mass_spread, payload_mass=payload_mass, payload_center_of_mass=payload_center_of_mass)
    limits = arms.rated_effort_limits(model)
    gravity, bounds = gravity_terms(model, plant, postures, **error)
    for q, holding in zip(postures, gravity + bounds):
        if np.any(holding > limits):
            joint = int(np.argmax(holding / limits))
            where = (
                "the target" if np.array_equal(q, q_d) else f"the posture {np.round(q, 3).tolist()} on the way to it"
            )
            raise ValueError(
                f"q_d: joint {joint + 1} ({joints[joint]}) needs up to {holding[joint]:.3g} N m to hold {where} under the expected "
                f"model error, above its effort limit {limits[joint]:.3g} N m (lower payload_mass or mass_spread)"
            )
    dg = bounds[-1]  # task_postures ends at q_d
    high = None
    if inertia_lower_bound is None:
        low, high = joint_inertia_bounds(model, postures, reflected_inertia_scale=(s_lo, s_hi), **error)
    else:
        low = validation.positive_vector(inertia_lower_bound, n, "inertia_lower_bound")
    if np.any(low <= 0):
        raise ValueError(f"inertia_lower_bound: every joint needs a positive inertia lower bound, got {low.tolist()}")
    needed = float((dg / (alpha * x * low)).max())
    sampling = margin / T
    bandwidth = min(needed, sampling)
    if bandwidth <= 0:  # no gravity error at all: the sampling bound
        bandwidth = sampling
    kv = bandwidth * low
    worst = int(np.argmax(dg / low))
    if bandwidth == sampling:
        why_kv = (
            f"sampling bound K_v,j = margin H_lo,j / T = {margin:g} H_lo,j / {T:g} (bandwidth {sampling:.3g} 1/s), below the "
            f"accuracy bound's bandwidth max_j dg_j / (alpha x H_lo,j) = {needed:.3g} 1/s (joint {joints[worst]})"
        )
    else:
        why_kv = (
            f"accuracy bound: bandwidth max_j dg_j / (alpha x H_lo,j) = {needed:.3g} 1/s (joint {joints[worst]}, dg {dg[worst]:.3g} N m, "
            f"x {x:g} rad), K_v,j = bandwidth H_lo,j; below the sampling bound's {sampling:.3g} 1/s"
        )
    ratio = None
    if inertia_lower_bound is None:
        ratio = coupled_ratio(model, kv, T, postures, reflected_inertia_scale_low=s_lo, mass_spread=mass_spread)
        if ratio > coupled_margin:
            kv = kv * coupled_margin / ratio
            why_kv += f"; the coupled check lowered every gain x {coupled_margin / ratio:.3g} (rho {ratio:.3g} > {coupled_margin:g})"
            ratio = coupled_margin
        else:
            why_kv += f"; coupled check rho = {ratio:.3g} <= {coupled_margin:g}"
    if check_stability:
        true_plant = dict(
            reflected_inertia_scale=float(s_lo), mass_scale=1 - mass_spread, inertia_scale=1 - mass_spread
        )
        for _ in range(10):
            radius = _stable_at(model, alpha * kv, kv, period_margin * T, q_d, true_plant)
            if radius < 1.0:
                break
            kv = 0.7 * kv
            why_kv += f"; x 0.7 (spectral radius {radius:.4g} at {period_margin:g} T)"
        else:
            kv = kv / 0.7  # the last gains tried
            warnings.warn(
                GainRuleWarning(
                    f"rule_gains: the sampled loop of PD with C qdot + g is not stable at {period_margin:g} x {T:g} s on the lightest true plant "
                    f"even with the gains lowered 10 times (spectral radius {radius:.4g}): its model terms alone are unstable there; "
                    "a shorter period is needed"
                ),
                stacklevel=2,
            )
        why_kv += (
            f"; sampled loop {'stable' if radius < 1.0 else 'NOT stable'} at {period_margin:g} T (spectral radius {radius:.4g}, "
            "lightest true plant, PD)"
        )
    kp = alpha * kv
    static = dg / kp
    over = np.flatnonzero(static > x * (1 + 1e-9))  # the accuracy bound met exactly is met
    unmet = tuple(joints[j] for j in over)
    for j in over:
        warnings.warn(
            GainRuleWarning(
                f"rule_gains: joint {joints[j]} at T = {T:g} s: K_v = {kv[j]:.3g} is below its accuracy bound dg / (alpha x) = "
                f"{dg[j] / (alpha * x):.3g} N m s/rad; its expected static error before the estimates converge is "
                f"{static[j]:.3g} rad (accepted {x:g}): the sampling bound caps it (a shorter period raises it)"
            ),
            stacklevel=2,
        )
    why_kp = f"alpha K_v = {alpha:g} K_v: the paper's structure (s = qtilde_dot + alpha qtilde)"
    if q0 is not None:
        first = kp * np.abs(q0 - q_d)
        over = np.flatnonzero(first > limits)
        if over.size:
            why_kp += f"; the first sample asks K_p |q0 - q_d| up to {first.max():.3g} N m, above the limits on joints {[joints[j] for j in over]} (saturates at first)"
    if unmet:
        why_kp += f"; accuracy bound unmet on {list(unmet)} (static error up to {static.max():.3g} rad > x = {x:g})"
    reasons = {
        "kp": why_kp,
        "kv": why_kv,
        "alpha": f"{alpha:g} 1/s: given (the paper's)",
        "adaptation_gain": f"{adaptation_gain:g}: given (the paper's rotor-inertia gain L by default)",
        "parameter_gain": f"{parameter_gain:g}: given (the natural rule's gamma, per unit of the prior's scale)",
    }
    if parameter_rate is not None:
        parameter_gain = parameter_rate * float(kv.min())
        reasons["parameter_gain"] = (
            f"parameter_rate min_j K_v,j = {parameter_rate:g} x {kv.min():.3g} = {parameter_gain:.3g}: the adaptation acts on s as an integral action "
            "of gain ~ gamma; gamma / K_v fixed keeps its time constant as the sampling bound lowers K_v"
        )
    reasons |= {
        "max_rate": "None: the natural rule's trust region is per sample (max_step)"
        if max_rate is None
        else f"{max_rate:g} nepers/s: given (the natural rule's trust region per second, the same at every period)",
    }
    time_constant = None if high is None else float(max(1.0 / alpha, (high / kv).max()))
    return Gains(
        tuple(float(v) for v in kp),
        tuple(float(v) for v in kv),
        float(alpha),
        adaptation_gain,
        parameter_gain,
        max_rate,
        reasons,
        joints=joints,
        inertia_low=tuple(float(v) for v in low),
        inertia_high=None if high is None else tuple(float(v) for v in high),
        static_error=tuple(float(v) for v in static),
        unmet=unmet,
        coupled_ratio=ratio,
        time_constant=time_constant,
    )
