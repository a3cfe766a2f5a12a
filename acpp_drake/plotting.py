"""Headless (Agg) figures drawn from saved logs."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLORS = {"idfl": "tab:red", "pd": "tab:blue", "acpp": "tab:green", "adaptive": "tab:orange", "drake_idc": "black"}
LABELS = {
    "idfl": "IDFL (3)-(4)",
    "pd": "PD + C qdot + g (5)",
    "acpp": "ACPP (9), (16)",
    "adaptive": "plain adaptive (9)-(10)",
    "drake_idc": "Drake InverseDynamicsController + ZOH",
}


def _save(figure, path: Path) -> Path:
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def _estimates(axis, logs, title, beta=None):
    for j in range(logs["estimate"].shape[1]):
        axis.plot(logs["t"], logs["estimate"][:, j], label=f"joint {j + 1}")
    axis.axhline(0.0, color="0.4", linewidth=0.8)
    if beta is not None:
        axis.axhline(beta, color="k", linestyle="--", linewidth=0.8, label=f"beta = {beta:g}")
    axis.set_title(title)
    axis.set_xlabel("time [s]")
    axis.set_ylabel("estimate a_hat [kg m^2]")
    axis.grid(alpha=0.3)


def estimates_pair(plain, acpp, beta, path: Path) -> Path:
    """Fig 1: plain adaptive law (a) against ACPP (b).

    Args:
        plain: the plain adaptive law's logs (``t``, ``estimate``).
        acpp: the ACPP run's logs (``t``, ``estimate``).
        beta: the projection's lower bound [kg m^2], drawn in (b).
        path: the image file to write (its suffix picks the format).

    Returns:
        ``path``.
    """
    figure, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    _estimates(axes[0], plain, "(a) plain adaptive law (9)-(10)")
    _estimates(axes[1], acpp, "(b) ACPP (9), (16)-(17)", beta)
    axes[1].legend(fontsize=7, ncol=2)
    return _save(figure, path)


def sampling_sweep(rows: dict[str, dict[float, dict]], betas: dict[str, float], path: Path) -> Path:
    """Fig 2: ACPP estimates for each sampling period (columns), one row per set-up; a run's logs None: it
    diverged (the panel says so).

    Args:
        rows: per set-up, the logs (``t``, ``estimate``) by period [s]; every set-up has the same periods.
        betas: the projection's lower bound [kg m^2] per set-up.
        path: the image file to write (its suffix picks the format).

    Returns:
        ``path``.
    """
    periods = sorted(next(iter(rows.values())), reverse=True)
    figure, axes = plt.subplots(
        len(rows), len(periods), figsize=(3.6 * len(periods), 3.4 * len(rows)), squeeze=False, sharey="row"
    )
    for r, (setup, runs) in enumerate(rows.items()):
        for c, period in enumerate(periods):
            logs = runs[period]
            if logs is None:  # the run diverged
                axes[r, c].text(0.5, 0.5, "diverged", ha="center", va="center", transform=axes[r, c].transAxes)
                axes[r, c].set_title(f"T = {period * 1e3:g} ms", fontsize=9)
                continue
            negative = [int(j) + 1 for j in np.flatnonzero(logs["estimate"].min(axis=0) < 0)]
            _estimates(axes[r, c], logs, f"T = {period * 1e3:g} ms, negative: {negative or 'none'}", betas[setup])
            if c > 0:
                axes[r, c].set_ylabel("")
        axes[r, 0].set_ylabel(f"{setup}\nestimate a_hat [kg m^2]")
    axes[0, -1].legend(fontsize=6)
    return _save(figure, path)


def error_norms(runs: dict[str, dict], q_d, path: Path) -> Path:
    """Fig 3: joint-error norm, log scale.

    Args:
        runs: the logs (``t``, ``q``) by controller name (a key of ``COLORS``).
        q_d: the set-point [rad].
        path: the image file to write (its suffix picks the format).

    Returns:
        ``path``.
    """
    figure, axis = plt.subplots(figsize=(7, 4))
    for name, logs in runs.items():
        style = "--" if name in ("adaptive", "drake_idc") else "-"
        axis.semilogy(logs["t"], np.linalg.norm(logs["q"] - q_d, axis=1), style, color=COLORS[name], label=LABELS[name])
    axis.set_xlabel("time [s]")
    axis.set_ylabel("||q - q_d|| [rad]")
    axis.set_ylim(bottom=1e-16)
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8)
    return _save(figure, path)


def joint_configurations(runs: dict[str, dict], q_d, path: Path) -> Path:
    """Fig 4: every joint against time, the desired value dashed.

    Args:
        runs: the logs (``t``, ``q``) by controller name (a key of ``COLORS``).
        q_d: the set-point [rad].
        path: the image file to write (its suffix picks the format).

    Returns:
        ``path``.
    """
    n = len(q_d)
    figure, axes = plt.subplots(2, (n + 1) // 2, figsize=(14, 6), sharex=True)
    for j, axis in enumerate(axes.flat):
        if j >= n:
            axis.axis("off")
            continue
        for name, logs in runs.items():
            axis.plot(logs["t"], logs["q"][:, j], color=COLORS[name], label=LABELS[name])
        axis.axhline(q_d[j], color="k", linestyle="--", linewidth=0.8, label="q_d")
        axis.set_title(f"joint {j + 1}")
        axis.set_xlabel("time [s]")
        axis.set_ylabel("q [rad]")
        axis.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    return _save(figure, path)


def singular_values(logs: dict, path: Path) -> Path:
    """Fig 5: singular values of the nominal M(q) along a run.

    Args:
        logs: the run's logs (``t``, ``singular_values``).
        path: the image file to write (its suffix picks the format).

    Returns:
        ``path``.
    """
    figure, axis = plt.subplots(figsize=(7, 4))
    for i in range(logs["singular_values"].shape[1]):
        axis.semilogy(logs["t"], logs["singular_values"][:, i], label=f"sigma_{i + 1}")
    axis.set_xlabel("time [s]")
    axis.set_ylabel("singular value of M(q) [kg m^2]")
    axis.set_title("nominal M(q) along the IDFL run")
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=7, ncol=2)
    return _save(figure, path)


def condition_numbers(logs: dict, true_condition: np.ndarray | None, path: Path) -> Path:
    """Fig 6: cond(M) against cond(M + M_m_hat) along the ACPP run (and the true plant's, if given).

    Args:
        logs: the run's logs (``t``, ``condition_number``, ``estimated_condition_number``).
        true_condition: the true plant's condition number at each sample, or None.
        path: the image file to write (its suffix picks the format).

    Returns:
        ``path``.
    """
    figure, axis = plt.subplots(figsize=(7, 4))
    axis.semilogy(logs["t"], logs["condition_number"], label="cond(M(q)), nominal links only")
    axis.semilogy(logs["t"], logs["estimated_condition_number"], label="cond(M(q) + diag(a_hat)), ACPP")
    if true_condition is not None:
        axis.semilogy(logs["t"], true_condition, "--", label="cond(M(q) + M_m), true plant")
    axis.set_xlabel("time [s]")
    axis.set_ylabel("2-norm condition number [-]")
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8)
    return _save(figure, path)


def sensitivity(table: dict[str, dict[str, dict]], path: Path) -> Path:
    """Settling time (1e-3) and final error per controller for each true-inertia variant; an entry with
    ``diverged`` is marked so, with no bar.

    Args:
        table: per variant, per controller name (a key of ``COLORS``), the summary fields
            (``settling_time_1e-3``, ``final_error_norm``, and ``diverged`` for a run that did).
        path: the image file to write (its suffix picks the format).

    Returns:
        ``path``.
    """
    variants = list(table)
    controllers = list(next(iter(table.values())))
    figure, axes = plt.subplots(1, 2, figsize=(12, 4))
    width = 0.8 / len(controllers)
    x = np.arange(len(variants))
    for k, name in enumerate(controllers):
        settle = [table[v][name]["settling_time_1e-3"] for v in variants]
        heights = [np.nan if s is None else s for s in settle]
        axes[0].bar(x + k * width, heights, width, color=COLORS[name], label=LABELS[name])
        for xi, v, s in zip(x, variants, settle):
            if s is None:
                axes[0].text(
                    xi + k * width, 0.02, "diverged" if "diverged" in table[v][name] else "never", rotation=90,
                    ha="center", va="bottom", fontsize=7, transform=axes[0].get_xaxis_transform(),
                )  # fmt: skip
        final = [table[v][name]["final_error_norm"] for v in variants]
        axes[1].bar(x + k * width, [np.nan if e is None else e for e in final], width, color=COLORS[name])
    for axis in axes:
        axis.set_xticks(x + 0.4 - width / 2, variants, fontsize=8)
        axis.set_xlabel("true reflected inertia")
        axis.grid(alpha=0.3, axis="y")
    axes[0].set_ylabel("settling time to ||q - q_d|| < 1e-3 [s]")
    axes[1].set_ylabel("final ||q - q_d|| [rad]")
    axes[1].set_yscale("log")
    axes[0].legend(fontsize=7)
    return _save(figure, path)


AOSC_LABELS = {
    "aosc": "adaptive OSC (Tee & Yan)",
    "osc_exact": "OSC, exact model",
    "osc_wrong": "OSC, masses x1.5, inertias x0.5",
    "aosc_frozen": "adaptive OSC, adaptation frozen",
}


def task_errors(logs: dict, m: int, path: Path) -> Path:
    """AOSC fig 1: the components of z = x - x_d and nu = xdot - alpha.

    Args:
        logs: the run's logs (``t``, ``task_error``).
        m: the task dimension.
        path: the image file to write (its suffix picks the format).

    Returns:
        ``path``.
    """
    figure, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    t, error = logs["t"], logs["task_error"]
    for i in range(m):
        axes[0].plot(t, error[:, i], label=f"z_{i + 1}")
        axes[1].plot(t, error[:, m + i], label=f"nu_{i + 1}")
    axes[0].set_ylabel("z = x - x_d [m]")
    axes[1].set_ylabel("nu = xdot - alpha [m/s]")
    axes[1].set_xlabel("time [s]")
    for axis in axes:
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    return _save(figure, path)


def estimate_norms(logs: dict, slices: dict, path: Path) -> Path:
    """AOSC fig 2: the norms of phi_d_hat and phi_n_hat, and beta_hat.

    Args:
        logs: the run's logs (``t``, ``parameter_estimates``).
        slices: the controller's ``estimate_slices`` (``beta_hat``, ``phi_d_hat``, ``phi_n_hat``).
        path: the image file to write (its suffix picks the format).

    Returns:
        ``path``.
    """
    figure, axis = plt.subplots(figsize=(8, 4))
    estimates = logs["parameter_estimates"]
    axis.plot(logs["t"], np.linalg.norm(estimates[:, slices["phi_d_hat"]], axis=1), label="||phi_d_hat||")
    axis.plot(logs["t"], np.linalg.norm(estimates[:, slices["phi_n_hat"]], axis=1), label="||phi_n_hat||")
    axis.plot(logs["t"], estimates[:, slices["beta_hat"]][:, 0], label="beta_hat")
    axis.set_xlabel("time [s]")
    axis.set_ylabel("estimate (SI units of each parameter)")
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    return _save(figure, path)


def joint_signals(logs: dict, key: str, ylabel: str, path: Path) -> Path:
    """AOSC figs 3-4: joint velocities or torques.

    Args:
        logs: the run's logs (``t`` and ``key``).
        key: the log to draw, one column per joint (e.g. ``v``, ``torque``).
        ylabel: the vertical axis' label.
        path: the image file to write (its suffix picks the format).

    Returns:
        ``path``.
    """
    figure, axis = plt.subplots(figsize=(8, 4))
    for j in range(logs[key].shape[1]):
        axis.plot(logs["t"], logs[key][:, j], label=f"joint {j + 1}")
    axis.set_xlabel("time [s]")
    axis.set_ylabel(ylabel)
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    return _save(figure, path)


def denominator(t, d_hat, d_true, path: Path) -> Path:
    """d_hat = psi_d phi_d_hat against the true d = psi_d pi along the run (ERRATA B2).

    Args:
        t: the sample times [s].
        d_hat: the estimated ``d`` at each sample.
        d_true: the true ``d`` at each sample.
        path: the image file to write (its suffix picks the format).

    Returns:
        ``path``.
    """
    figure, axis = plt.subplots(figsize=(8, 4))
    axis.plot(t, d_true, label="true d = det(J J^T) nv^T M nv")
    axis.plot(t, d_hat, label="d_hat = psi_d phi_d_hat")
    axis.set_xlabel("time [s]")
    axis.set_ylabel("d [SI units]")
    axis.set_yscale("log")
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8)
    return _save(figure, path)


def task_error_comparison(runs: dict[str, dict], m: int, path: Path) -> Path:
    """``|z|`` of every AOSC run, log scale.

    Args:
        runs: the logs (``t``, ``task_error``) by run name.
        m: the task dimension.
        path: the image file to write (its suffix picks the format).

    Returns:
        ``path``.
    """
    figure, axis = plt.subplots(figsize=(8, 4))
    for name, logs in runs.items():
        # Sample 0 is the state before the first update.
        axis.semilogy(logs["t"], np.linalg.norm(logs["task_error"][:, :m], axis=1), label=AOSC_LABELS.get(name, name))
    axis.set_xlabel("time [s]")
    axis.set_ylabel("||z|| = ||x - x_d|| [m]")
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8)
    return _save(figure, path)
