"""The unknown-payload experiment's figures and ``REPORT.md`` (``experiments/payload_lbr4p.py``: the
full-parameter laws on the LBR4+ carrying a payload its model does not know)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from acpp_drake import arms
from acpp_drake.reports import save_figure

__all__ = ["LABELS", "figures", "report", "robustness"]

LABELS = {
    "idfl": "IDFL (links-only model)",
    "pd": "PD + C qdot + g (links only)",
    "acpp": "ACPP (rotor inertias only)",
    "gradient_all": "Slotine-Li gradient, all bodies + rotors",
    "natural_all": "Slotine-Li natural, all bodies + rotors",
    "natural_link7": "Slotine-Li natural, the payload body + rotors",
    "gradient_all_high_gain": "gradient, all bodies, high gain",
    "natural_all_high_gain": "natural, all bodies, high gain",
    "natural_all_high_gain_wide_step": "natural, all bodies, high gain, wide step limit",
}
"""Each run's label in the figures and the report."""


def figures(saved, results, config, out: Path, names) -> None:
    """``fig1_tracking_error.png`` to ``fig4_min_eig_M_hat.png`` in ``out``.

    Args:
        saved: the logs kept of each run that completed, by run name.
        results: the program's ``results.json`` content.
        config: the program's config (payload mass, period).
        out: the output folder.
        names: every run's name, in the program's order (the legends').
    """
    figure, axis = plt.subplots(figsize=(9, 4.5))
    for name in (name for name in names if name in saved):
        logs = saved[name]
        n = logs["q"].shape[1]
        axis.semilogy(
            logs["t"], np.linalg.norm(logs["q"] - logs["desired_state"][:, :n], axis=1), label=LABELS[name], linewidth=1
        )
    axis.set(
        xlabel="time [s]",
        ylabel="||q - q_d|| [rad]",
        title=f"Tracking with an unknown {config.payload_mass:g} kg payload (T = {config.period * 1e3:g} ms)",
    )
    axis.set_ylim(bottom=1e-4)  # the run starts on the trajectory: the error is 0 at t = 0
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=7, ncol=2)
    save_figure(figure, out / "fig1_tracking_error.png")

    figure, axis = plt.subplots(figsize=(9, 4.5))
    nominal = results["payload"]["link7_nominal_mass"]
    for name in (name for name in ("natural_link7", "natural_all", "gradient_all") if name in saved):
        logs = saved[name]
        estimates = logs["inertial_parameter_estimate"]
        column = 0 if name == "natural_link7" else 10 * results["payload"]["body_index"]
        axis.plot(logs["t"], estimates[:, column] - nominal, label=LABELS[name])
    axis.axhline(config.payload_mass, color="k", linestyle="--", label=f"true payload {config.payload_mass:g} kg")
    axis.set(
        xlabel="time [s]", ylabel="estimated mass of the payload body - nominal [kg]", title="Payload mass estimate"
    )
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    save_figure(figure, out / "fig2_payload_mass.png")

    figure, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True)
    for axis, name in zip(axes, ("natural_all", "gradient_all")):
        if name not in saved:
            axis.set_title(f"{LABELS[name]}: failed")
            continue
        logs = saved[name]
        smallest = logs["smallest_pseudo_inertia_eigenvalue"]
        for body in range(smallest.shape[1]):
            axis.plot(logs["t"], smallest[:, body], label=f"link {body + 1}", linewidth=1)
        axis.axhline(0.0, color="k", linewidth=0.8)
        axis.set_yscale("symlog", linthresh=1e-5)
        axis.set(
            xlabel="time [s]",
            title=f"{LABELS[name]}\n{results['runs'][name]['samples_physically_inconsistent']} inconsistent samples",
        )
        axis.grid(alpha=0.3)
    axes[0].set_ylabel("smallest eigenvalue of each P_i (symlog)")
    axes[0].legend(fontsize=7)
    save_figure(figure, out / "fig3_pseudo_inertia_eigenvalues.png")

    figure, axis = plt.subplots(figsize=(9, 4.5))
    for name in (name for name in names if name in saved):
        axis.plot(saved[name]["t"], saved[name]["min_eig_M_hat"], label=LABELS[name], linewidth=1)
    axis.axhline(0.0, color="k", linewidth=0.8)
    axis.set_yscale("symlog", linthresh=1e-4)
    axis.set(
        xlabel="time [s]",
        ylabel="lambda_min(M_hat(q) + diag(a_hat)) (symlog)",
        title="Smallest eigenvalue of the estimated mass matrix",
    )
    axis.grid(alpha=0.3)
    axis.legend(fontsize=7, ncol=2)
    save_figure(figure, out / "fig4_min_eig_M_hat.png")


def _g(value) -> str:
    return "–" if value is None else f"{value:.3g}"


def report(config, results) -> str:
    """``REPORT.md``: every run's numbers, the bars checked, and what the identifiability says.

    Args:
        config: the program's config.
        results: the program's ``results.json`` content.

    Returns:
        The Markdown text.
    """
    r = results["runs"]
    rows = [
        f"| {LABELS[name]} | failed: {e['failed']} | | | | | | |"
        if e["failed"]
        else f"| {LABELS[name]} | {_g(e['rms_joint_error_last_20s'])} | {_g(e['max_joint_error_last_20s'])} | {max(e['max_abs_torque']):.3g} | "
        f"{'–' if e['samples_physically_inconsistent'] is None else e['samples_physically_inconsistent']} | {_g(e['min_eig_M_hat'])} | "
        f"{_g(e['payload_mass_estimate_final'])} | {'–' if e['limited_steps'] is None else e['limited_steps']} |"
        for name, e in r.items()
    ]
    ident = results["identifiability"]
    samples = round(config.duration / config.period) + 1
    natural_ratio = r["natural_all"]["rms_joint_error_last_20s"] / r["acpp"]["rms_joint_error_last_20s"]
    mass = r["natural_link7"]["payload_mass_estimate_final"]
    done = {name: e for name, e in r.items() if not e["failed"]}
    natural = [
        n
        for n in ("natural_all", "natural_link7", "natural_all_high_gain", "natural_all_high_gain_wide_step")
        if n in done
    ]
    gradient = [n for n in ("gradient_all", "gradient_all_high_gain") if n in done]
    bars = [
        (
            f"natural runs ({', '.join(natural)}): 0 physically inconsistent samples, min eig M_hat > 0",
            all(r[n]["samples_physically_inconsistent"] == 0 and r[n]["min_eig_M_hat"] > 0 for n in natural),
        ),
        (
            f"gradient runs ({', '.join(gradient)}) show inconsistent samples",
            all(r[n]["samples_physically_inconsistent"] > 0 for n in gradient),
        ),
        (f"natural (all bodies) rms error <= 1/3 of ACPP's (ratio {natural_ratio:.3g})", natural_ratio <= 1 / 3),
        (
            f"{arms.payload_body(arms.make_control_plant(config.model))} alone: payload mass within 25 % ({mass:.3g} kg against {config.payload_mass:g} kg)",
            abs(mass - config.payload_mass) <= 0.25 * config.payload_mass,
        ),
    ]
    failures = [f"- {name} failed (see below): {e['failed']}" for name, e in r.items() if e["failed"]]
    all_bodies, link7 = ident["all_bodies_and_rotors"], ident["link7_and_rotors"]
    arm, body = arms.arm_name(config.model), arms.payload_body(arms.make_control_plant(config.model))
    lines = [
        f"# Unknown payload on the {arm} (generated by experiments/payload_lbr4p.py)",
        "",
        f"True plant: the {arm}'s links + reflected rotor inertia + a {config.payload_mass:g} kg payload welded to {body}, centre "
        f"of mass {tuple(config.payload_center_of_mass)} m in {body}'s frame. Every model: links only. Desired motion: "
        f"{len(config.base_frequencies)} sinusoids per joint about {tuple(round(c, 3) for c in config.center)} (reach "
        f"{', '.join(f'{x:.2f}' for x in results['trajectory']['reach'])} rad, inside the limits), T = {config.period:g} s, "
        f"{config.duration:g} s ({samples} samples). Gains K_p = {config.kp:g}, K_v = {config.kv:g}, alpha = {config.alpha:g} "
        f"(IDFL takes the same numbers as its outer-loop gains, in 1/s^2 and 1/s); rotor estimates start at "
        f"{config.initial_rotor_inertia:g} kg m^2 with L_m = {config.rotor_gain:g}; gradient Gamma = {config.gradient_gain:g}, "
        f"natural gamma = {config.natural_gain:g} per body, high gain x{config.high_gain_factor:g}; natural steps limited to "
        f"{config.max_step:g} nepers per sample ({config.wide_max_step:g} in the wide-step run).",
        "",
        "| run | rms error, last 20 s [rad] | max error, last 20 s [rad] | max abs torque [N m] | inconsistent samples | min eig M_hat | payload mass estimate [kg] | limited natural steps |",
        "|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        "Bars of the issue:",
        "",
        *[f"- {'met' if ok else 'NOT met'}: {text}" for text, ok in bars],
        *(["", "Runs that failed:", "", *failures] if failures else []),
        "",
        "## Robustness of the natural law, and its trust region",
        "",
        robustness(config, r),
        "",
        "## IDFL",
        "",
        "IDFL multiplies its outer loop by the links-only mass matrix, whose diagonal is 10 to 100 times smaller than the "
        "true one with the reflected rotor inertia (ERRATA A4, A6), and it does not know the payload's gravity: its "
        f"effective feedback is far too weak, the arm falls away from the trajectory (rms error {_g(r['idfl']['rms_joint_error_last_20s'])} "
        "rad; the simulated plant has no joint stops, so joints may turn past their limits). Its numbers are reported, not tuned.",
        "",
        "## Identifiability",
        "",
        f"The regressor stacked along the desired motion ({ident['regressor_samples']} samples, every 0.25 s) has rank "
        f"{all_bodies['rank']} of {all_bodies['columns']} columns with every body and the rotors, and {link7['rank']} of "
        f"{link7['columns']} with {body} and the rotors. The distance of {body}'s mass direction from the row space "
        f"is {all_bodies['payload_mass_unidentifiable_residual']:.3g} in the first case and "
        f"{link7['payload_mass_unidentifiable_residual']:.3g} in the second (0: identifiable). Where it is not 0 with every "
        f"body adapted, the mass of {body} is not identifiable: {body} turns about its joint's axis, which is fixed in the body "
        "before it, so mass placed on that axis moves exactly as if it belonged to that body, and only the combination "
        "of the two bodies' parameters enters the dynamics (the usual lumping of a serial chain's parameters); the "
        f"all-body law puts the payload where its gradient leads, not on {body}. With {body} alone its mass is "
        "identifiable, and the exciting motion drives the estimate towards it.",
        "",
        "Mass changes at the end of the all-body natural run: "
        + ", ".join(
            f"{body.removeprefix('lbr4p_')} {change:+.2f} kg"
            for body, change in r["natural_all"]["estimated_mass_change_per_body_final"].items()
        )
        + ".",
        "",
    ]
    return "\n".join(lines)


def robustness(config, r) -> str:
    """A paragraph on the high-gain natural runs: what the trust region did, and what happened without it.

    Args:
        config: the program's config (duration, period, gains, step limits).
        r: ``results["runs"]``.

    Returns:
        The paragraph.
    """
    updates = round(config.duration / config.period)  # the last logged sample precedes the last update
    steps = (
        updates * 2 * len(config.center)
    )  # the trust region acts per body and per rotor at every update (a chain: one body per joint)
    high, wide = r["natural_all_high_gain"], r["natural_all_high_gain_wide_step"]
    text = (
        "The log-det law's effective gain is `gamma P S P`: it grows with the square of the estimate, so a large gain, "
        "or estimates that grow, can make the sampled adaptation loop unstable even though every sample stays physically "
        "consistent (the exponential step guarantees that at any step size). The trust region bounds one sample's "
        f"geodesic step to {config.max_step:g} nepers per eigen-direction (a change of at most {100 * np.expm1(config.max_step):.1f} % "
        f"per sample, {config.max_step / config.period:g} nepers per second at T = {config.period:g} s). "
    )
    if high["failed"]:
        text += f"With {config.high_gain_factor:g}x the gain the run still failed: {high['failed']}. "
    else:
        text += (
            f"With {config.high_gain_factor:g}x the gain it shortened {high['limited_steps']} steps (of {steps} body and "
            f"rotor steps) and the run completed: rms error {_g(high['rms_joint_error_last_20s'])} rad, peak torque "
            f"{max(high['max_abs_torque']):.3g} N m, {high['samples_physically_inconsistent']} inconsistent samples. "
        )
    if wide["failed"]:
        text += f"With the {config.wide_max_step:g}-neper limit the same law diverged: {wide['failed']}."
    else:
        text += (
            f"With the {config.wide_max_step:g}-neper limit it completed too (rms error {_g(wide['rms_joint_error_last_20s'])} rad, "
            f"peak torque {max(wide['max_abs_torque']):.3g} N m, {wide['limited_steps']} shortened steps)."
        )
    return text
