"""The task-space experiment's figures and ``REPORT.md`` (``experiments/task_space_planar3.py``: Slotine-Li
with a task-space reference on a circle, against Khatib's and Tee & Yan's laws)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from acpp_drake.adaptation.regressor import InertialRegressor
from acpp_drake.adaptation.task_kinematics import TaskKinematics
from acpp_drake.reports import save_figure

__all__ = ["ADAPTIVE", "figures", "null_speed", "relative_model_error", "report"]

ADAPTIVE = ("slotine_li_natural", "slotine_li_gradient")
"""The full-parameter runs, whose model error fig 3 draws."""


def relative_model_error(regressor: InertialRegressor, bodies, true_pi, estimates, q) -> np.ndarray:
    """``|M_hat(q) - M(q)|_F / |M(q)|_F`` per sample (links only: rotor inertias are not in ``pi``), with the
    adapted ``bodies``' parameters from ``estimates`` and the others' at ``true_pi``.

    Args:
        regressor: the model's regressor (its ``mass_matrix``).
        bodies: the adapted bodies' names.
        true_pi: every body's true parameters.
        estimates: the adapted bodies' estimates per sample, ``(K, 10 len(bodies))``.
        q: the postures per sample, ``(K, n)`` [rad].

    Returns:
        ``(K,)`` relative errors.
    """
    columns = np.concatenate(
        [np.arange(10 * i, 10 * i + 10) for i, name in enumerate(regressor.body_names()) if name in bodies]
    )
    errors = []
    for pi_hat, q_k in zip(estimates, q):
        pi = true_pi.copy()
        pi[columns] = pi_hat
        M = regressor.mass_matrix(q_k, true_pi)
        errors.append(np.linalg.norm(regressor.mass_matrix(q_k, pi) - M) / np.linalg.norm(M))
    return np.array(errors)


def figures(saved, names, m, config, out, true_masses, kinematics: TaskKinematics) -> None:
    """``fig1_task_error.png``, ``fig2_nullspace_motion.png`` and ``fig3_estimates.png`` in ``out``.

    Args:
        saved: the logs kept of each run that completed, by run name (the adaptive ones with ``model_error``).
        names: the runs that completed, in the program's order.
        m: the task size.
        config: the program's config (model, circle).
        out: the output folder.
        true_masses: the adapted bodies' true masses [kg], by name.
        kinematics: the task kinematics of the true links.
    """
    fig, ax = plt.subplots(figsize=(9, 5))
    for name in names:
        run = saved[name]
        ax.semilogy(run["t"], np.maximum(np.linalg.norm(run["task_error"][:, :m], axis=1), 1e-12), label=name, lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|x - x_d| [m]")
    ax.set_title(
        f"Task error on the circle ({Path(config.model).stem}, r = {config.circle_radius:g} m, w = {config.circle_angular_frequency:g} rad/s)"
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    save_figure(fig, out / "fig1_task_error.png", dpi=120)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    natural = saved["slotine_li_natural"]
    for j in range(natural["q"].shape[1]):
        axes[0].plot(natural["t"], natural["q"][:, j], label=f"q{j + 1}", lw=1)
    axes[0].set_xlabel("t [s]")
    axes[0].set_ylabel("q [rad]")
    axes[0].set_title("slotine_li_natural: joint motion (task + null space)")
    axes[0].legend(fontsize=8)
    for name in [name for name in ("slotine_li_natural", "slotine_li_exact", "khatib_exact") if name in names]:
        axes[1].plot(saved[name]["t"], np.maximum(null_speed(kinematics, saved[name]), 1e-12), label=name, lw=1)
    axes[1].set_xlabel("t [s]")
    axes[1].set_ylabel("|(I - J^+ J) qdot| [rad/s]")
    axes[1].set_title("self-motion speed")
    axes[1].set_yscale("log")
    axes[1].legend(fontsize=8)
    save_figure(fig, out / "fig2_nullspace_motion.png", dpi=120)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for name in ADAPTIVE:
        axes[0].semilogy(saved[name]["t"], saved[name]["model_error"], label=name, lw=1)
    axes[0].set_xlabel("t [s]")
    axes[0].set_ylabel("|M_hat(q) - M(q)|_F / |M(q)|_F")
    axes[0].set_title("estimated mass matrix along the run")
    axes[0].legend(fontsize=8)
    masses = natural["inertial_parameter_estimate"][:, ::10]
    for b, ((body, mass), color) in enumerate(
        zip(true_masses.items(), plt.rcParams["axes.prop_cycle"].by_key()["color"] * 2)
    ):
        axes[1].plot(natural["t"], masses[:, b], color=color, label=f"{body} mass", lw=1)
        axes[1].axhline(mass, color=color, ls="--", lw=0.8)
    axes[1].set_xlabel("t [s]")
    axes[1].set_ylabel("m_hat [kg]")
    axes[1].set_title("slotine_li_natural: link masses (dashed: true)")
    axes[1].legend(fontsize=7)
    save_figure(fig, out / "fig3_estimates.png", dpi=120)


def null_speed(kinematics: TaskKinematics, run) -> np.ndarray:
    """``|(I - J^+ J) qdot|`` at each of a run's saved samples (``J^+`` undamped).

    Args:
        kinematics: the task kinematics.
        run: the run's logs (``q``, ``v``).

    Returns:
        The self-motion speed per sample [rad/s].
    """
    plant = kinematics.plant
    context = plant.CreateDefaultContext()
    speeds = []
    for q, v in zip(run["q"], run["v"]):
        plant.SetPositions(context, q)
        J = kinematics.jacobian(context)
        speeds.append(np.linalg.norm(v - np.linalg.pinv(J) @ (J @ v)))
    return np.array(speeds)


def report(config, results, names) -> str:
    """``REPORT.md``: the bars with this run's numbers, and every law side by side.

    Args:
        config: the program's config.
        results: the program's ``results.json`` content.
        names: the runs that completed, in the program's order.

    Returns:
        The Markdown text.
    """
    r = results["runs"]
    natural, frozen = r["slotine_li_natural"], r["slotine_li_frozen"]
    ratio = results["natural_over_frozen_rms"]
    bar = 1e-3 if config.model == "planar3" else 2e-3
    peak_ok = all(
        tau <= limit * (1 + 1e-12) for tau, limit in zip(natural["max_abs_torque_per_joint"], results["effort_limits"])
    )
    saturated = sum(natural["saturated_samples"])

    def verdict(ok):
        return "met" if ok else "MISSED"

    rows = [
        f"| natural rms last 5 s >= 10x below frozen | {natural['rms_task_error_last_5s']:.3g} m vs {frozen['rms_task_error_last_5s']:.3g} m (ratio {ratio:.3g}) | {verdict(ratio <= 0.1)} |",
        f"| natural rms last 5 s below {bar:g} m | {natural['rms_task_error_last_5s']:.3g} m | {verdict(natural['rms_task_error_last_5s'] < bar)} |",
        f"| no physically inconsistent sample | {natural['samples_physically_inconsistent']} (min pseudo-inertia eigenvalue {natural['min_pseudo_inertia_eigenvalue']:.3g}) | {verdict(natural['samples_physically_inconsistent'] == 0)} |",
        f"| peak torque within the effort limits | {', '.join(f'{v:.3g}' for v in natural['max_abs_torque_per_joint'])} N m vs {', '.join(f'{v:g}' for v in results['effort_limits'])}; {saturated} saturated actuator-samples | {verdict(peak_ok and saturated == 0)} |",
    ]
    table = [
        "| run | rms last 5 s [m] | max last 5 s [m] | peak torque [N m] | inconsistent samples | model error start -> end |",
        "|---|---|---|---|---|---|",
    ]
    for name in names:
        e = r[name]
        model = (
            f"{e['relative_model_error_initial']:.3g} -> {e['relative_model_error_final']:.3g}"
            if "relative_model_error_final" in e
            else ""
        )
        inconsistent = "" if e["samples_physically_inconsistent"] is None else str(e["samples_physically_inconsistent"])
        table.append(
            f"| {name} | {e['rms_task_error_last_5s']:.3g} | {e['max_task_error_last_5s']:.3g} | {e['max_abs_torque']:.3g} | {inconsistent} | {model} |"
        )
    tee_yan = (
        f"`tee_yan`: K_z = {config.tee_yan_kz:g}, K_nu = {config.tee_yan_knu:g}, eps = {config.tee_yan_epsilon:g}, chosen so that its peak torque "
        f"({r['tee_yan']['max_abs_torque']:.3g} N m) matches slotine_li_natural's ({natural['max_abs_torque']:.3g} N m); the AOSC paper's gains (2, 4, 1.6) "
        f"command 50 times less; gamma = {config.tee_yan_gamma:g}, Gamma_d = {config.tee_yan_gamma_d:g}, Gamma_n = {config.tee_yan_gamma_n:g} are the paper's."
        if "tee_yan" in r
        else "`tee_yan` is not run: Tee & Yan's law needs one degree of redundancy (n = m + 1)."
    )
    khatib = "Khatib's law has no null-space control: its self-motion is left undamped (fig 2)."
    lines = [
        "# Task-space adaptive control report (generated by experiments/task_space_planar3.py)",
        "",
        f"Arm `{config.model}`, circle centre {tuple(config.circle_center)}, radius {config.circle_radius:g} m, angular frequency "
        f"{config.circle_angular_frequency:g} rad/s, {config.duration:g} s at T = {config.period:g} s; start {config.start_offset:g} m off the circle "
        f"(q0 = {', '.join(f'{v:.4f}' for v in results['q0'])}); every law's model has masses x{config.wrong_mass_scale:g} and inertias "
        f"x{config.wrong_inertia_scale:g} (but `*_exact`); effort limits {'on' if config.effort_limits else 'off'}.",
        "",
        f"Slotine-Li gains: Lambda = {config.task_gain:g}, K = {config.kd:g}, natural gamma = {config.natural_gain:g} per body, gradient Gamma = "
        f"{config.gradient_gain:g} per parameter, trust region {config.max_step:g} nepers per sample, null-space centring gain {config.nullspace_gain:g}. "
        f"Khatib: K_z = {config.khatib_kz:g} (= Lambda, the same first-order task error dynamics), K_nu = {config.khatib_knu:g}. {khatib} {tee_yan}",
        "",
        "## Bars",
        "",
        "| bar | this run | verdict |",
        "|---|---|---|",
        *rows,
        "",
        "## Every law",
        "",
        *table,
        "",
        "Model error: `|M_hat(q) - M(q)|_F / |M(q)|_F` of the links along the run (the identifiable part of the "
        "estimates; individual parameters need not converge).",
        "",
        *(f"Run `{name}` failed: {message}" for name, message in results["failed_runs"].items()),
        "",
    ]
    return "\n".join(lines)
