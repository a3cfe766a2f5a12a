"""Numbers a reader would quote from a joint-space run's logs."""

from __future__ import annotations

import numpy as np

__all__ = ["joint_space_summary", "settling_time"]


def settling_time(t: np.ndarray, error_norm: np.ndarray, threshold: float) -> float | None:
    """The first sample time after which ``error_norm`` stays below ``threshold``; None if it never does.

    Args:
        t: the sample times [s].
        error_norm: the error's norm at each sample.
        threshold: the bound to stay below (same unit as ``error_norm``).

    Returns:
        the settling time [s] (``t[0]`` if the error is below from the start), or None when the last sample is
        not below.
    """
    above = np.flatnonzero(error_norm >= threshold)
    if above.size == 0:
        return float(t[0])
    if above[-1] == len(t) - 1:
        return None
    return float(t[above[-1] + 1])


def _floats(values) -> list[float]:
    return [float(value) for value in np.atleast_1d(values)]


def joint_space_summary(logs: dict[str, np.ndarray], q_d: np.ndarray, beta: float | None = None) -> dict:
    """The per-run fields of results.json (see experiments/acpp_lbr4p.py) from :func:`diagrams.simulate` logs.

    ``cond_M_final`` (and ``cond_M_plus_estimate_final``, ``min_eig_M_plus_estimate``,
    ``samples_not_positive_definite``) come from the monitor's logs and are left out when the loop had no
    monitor (``build_joint_space_loop(..., monitor_plant=False)``).

    With an ``estimate`` log: ``negative_joints`` (1-based joints whose estimate was below 0 at any
    sample), ``min_estimate`` per joint, ``samples_below_beta`` (samples where some estimate < ``beta``),
    and the invariant of the ACPP claim, ``min_eig_M_plus_estimate`` (over all samples, of the nominal
    ``M + diag(a_hat)``) with ``samples_not_positive_definite``.

    Args:
        logs: the run's logs (``t``, ``q``, ``torque``, and where present the monitor's and ``estimate``).
        q_d: the set-point [rad], ``(n,)``.
        beta: the projection's lower bound [kg m^2] for ``samples_below_beta``, or None (left out).

    Returns:
        the summary fields, as plain floats, ints and lists.
    """
    error = np.linalg.norm(logs["q"] - q_d, axis=1)
    summary = {
        "final_error_norm": float(error[-1]),
        "settling_time_1e-3": settling_time(logs["t"], error, 1e-3),
        "settling_time_1e-6": settling_time(logs["t"], error, 1e-6),
        "max_abs_torque": _floats(np.abs(logs["torque"]).max(axis=0)),
    }
    if "condition_number" in logs:
        summary["cond_M_final"] = float(logs["condition_number"][-1])
    if "estimate" in logs:
        estimate = logs["estimate"]
        if "estimated_condition_number" in logs:
            summary["cond_M_plus_estimate_final"] = float(logs["estimated_condition_number"][-1])
        summary["negative_joints"] = [int(j) + 1 for j in np.flatnonzero(estimate.min(axis=0) < 0.0)]
        summary["min_estimate"] = _floats(estimate.min(axis=0))
        summary["final_estimate"] = _floats(estimate[-1])
        if beta is not None:
            summary["samples_below_beta"] = int(np.count_nonzero(estimate.min(axis=1) < beta))
        if "estimated_min_eigenvalue" in logs:
            minimum = logs["estimated_min_eigenvalue"]
            summary["min_eig_M_plus_estimate"] = float(minimum.min())
            summary["samples_not_positive_definite"] = int(np.count_nonzero(minimum <= 0.0))
    return summary
