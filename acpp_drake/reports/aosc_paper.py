"""Tee & Yan's reproduction (adaptive operational-space control of the planar 3-link arm,
``experiments/aosc_planar3.py``): its figures, numbered as in its report, and ``REPORT.md``."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from acpp_drake.reports import save_figure

__all__ = [
    "AOSC_LABELS",
    "denominator",
    "estimate_norms",
    "joint_signals",
    "report",
    "task_error_comparison",
    "task_errors",
]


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
    return save_figure(figure, path)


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
    return save_figure(figure, path)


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
    return save_figure(figure, path)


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
    return save_figure(figure, path)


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
    return save_figure(figure, path)


def report(config, results) -> str:
    """``REPORT.md``: the paper's claims one by one, with the numbers this run produced.

    Args:
        config: the program's config (model, frame, task rows, period, duration, gains).
        results: the program's ``results.json`` content.

    Returns:
        The Markdown text.
    """
    r = results["runs"]
    if "diverged" in r["aosc"]:
        return "\n".join(
            [
                "# AOSC report (generated by experiments/aosc_planar3.py)",
                "",
                f"Model {config.model}, tip {config.frame}, task rows {config.task_rows}, T = {config.period:g} s, {config.duration:g} s.",
                "",
                f"The adaptive law diverged: {r['aosc']['diverged']}",
                "",
                *(
                    f"- {name}: "
                    + (
                        f"diverged: {e['diverged']}"
                        if "diverged" in e
                        else f"max ||z|| last 10 s {e['max_norm_z_last_10s']:.3g} m"
                    )
                    for name, e in r.items()
                    if name != "aosc"
                ),
                "",
            ]
        )
    a = r["aosc"]
    windows = a["max_norm_z_per_10s_window"]
    rows = []

    def claim(text, ours, verdict):
        rows.append(f"| {text} | {ours} | {verdict} |")

    trend = ", ".join(f"{w:.2g}" for w in windows)
    converging = len(windows) > 1 and windows[-1] < 0.5 * windows[len(windows) // 2]
    second_half = windows[len(windows) // 2 :]
    claim(
        "Fig 1 / Theorem 1: z and nu converge (asymptotically) to a small neighbourhood of 0",
        f"max ||z|| per 10 s window [m]: {trend}; last 10 s {a['max_norm_z_last_10s']:.3g} m",
        "still decreasing at the end of the run: converging slowly, not yet in a band"
        if converging
        else f"a band of {min(second_half):.2g} to {max(second_half):.2g} m over the second half, not zero",
    )
    norms = a["estimate_norms_final"]
    claim(
        "Fig 2: the estimates stay bounded and settle",
        f"final ||phi_d_hat|| = {norms['phi_d_hat']:.3g}, ||phi_n_hat|| = {norms['phi_n_hat']:.3g}, beta_hat = {a['beta_hat_final']:.3g}",
        "reported (see fig 2): a finite run cannot show boundedness",
    )
    positive = a["samples_psi_d_phi_d_hat_not_positive"] == 0
    claim(
        "Section IV: the projection keeps psi_d phi_d_hat > 0",
        f"min over every sample {a['min_psi_d_phi_d_hat']:.3g} (the controller stops if it falls below 1e-3, so 'samples <= 0' is 0 by construction); d_hat / d at the end {a['d_hat_over_d_final']:.3g}",
        (
            "reproduced, with the box of ERRATA B3 (the paper's set (49) excludes its own true phi_d)"
            if positive
            else "not reproduced"
        ),
    )
    claim(
        "Fig 3: joint velocities stay bounded",
        f"max |qdot_j| = {', '.join(f'{v:.3g}' for v in a['max_abs_joint_velocity'])} rad/s",
        "reported (see fig 3)",
    )
    claim(
        "Fig 4: joint torques stay bounded and smooth",
        f"max |tau_j| = {', '.join(f'{v:.3g}' for v in a['max_abs_torque'])} N m",
        "reported (see fig 4)",
    )
    for name, text in (
        ("osc_exact", "ideal OSC, exact model"),
        ("osc_wrong", "OSC with masses x1.5 and inertias x0.5"),
        ("aosc_frozen", "adaptive law with adaptation frozen"),
    ):
        claim(
            f"(baseline) {text}",
            f"max ||z|| last 10 s {r[name]['max_norm_z_last_10s']:.3g} m; rms ||z|| after {r[name]['window_start_s']:g} s {r[name]['rms_z_after_20s']:.3g} m",
            "for comparison",
        )
    lines = [
        "# AOSC reproduction report (generated by experiments/aosc_planar3.py)",
        "",
        f"{'Planar 3-link arm (ERRATA B7)' if config.model == 'planar3' else Path(config.model).stem + ', tip ' + config.frame}, circle of radius {config.radius:g} m about {tuple(config.center)}, "
        f"T = {config.period:g} s, {config.duration:g} s, K_z = {config.kz:g} I, K_nu = {config.knu:g} I, gamma = {config.gamma:g}, "
        f"Gamma_d = {config.gamma_d:g} I, Gamma_n = {config.gamma_n:g} I, eps = {config.epsilon:g}. "
        "Denominator and numerator from ERRATA B2 (Property 4 and eq 48 are wrong, B1): the parameters are "
        f"{', '.join(results['model']['parameter_names'])} with true values {results['model']['true_parameters']}.",
        "",
        "| paper's claim | ours | verdict |",
        "|---|---|---|",
        *rows,
        "",
        "The adaptive law's effective task-space gains are `K_nu / d_hat` (eq 37 divides by `psi_d phi_d_hat`); along "
        f"this run (every {config.saved_log_stride}th sample) B2's true `d` stays in [{a['d_true_range_saved_samples'][0]:.3g}, {a['d_true_range_saved_samples'][1]:.3g}] and `d_hat` ends at "
        f"{a['d_hat_over_d_final']:.2g} of it, so with the paper's gains the adaptive loop is much slower than the ideal OSC. "
        "The paper's Property-4 `d` (wrong, B1) has another scale, so its gains need not carry over.",
        "",
    ]
    if config.model == "planar3":
        lines += [
            "The numerical basis is valid but not minimal on this arm: `planar3_link_1.Izz` and `planar3_link_2.mass` have "
            "the same `M_k` (both add to `M_11` only), so only their sum is identifiable, and the two parameters of link 3 "
            "give the same `psi_d` column; the law does not need identifiability, and their estimates move together.",
            "",
        ]
    return "\n".join(lines)
