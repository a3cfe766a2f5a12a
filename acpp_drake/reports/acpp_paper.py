"""The ACPP paper's reproduction (Fonseca, Adorno & Fraisse, ``experiments/acpp_lbr4p.py``): its figures,
numbered as in the paper (Fig 1-6), the sensitivity figure beyond it, the analyses behind the claims (ERRATA
A4-A6), and ``REPORT.md``, the paper's claims checked one by one."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import itertools

import matplotlib.pyplot as plt
import numpy as np

from acpp_drake import arms
from acpp_drake.reports import save_figure

__all__ = [
    "COLORS",
    "LABELS",
    "SENSITIVITY_CONTROLLERS",
    "condition_numbers",
    "error_norms",
    "estimates_pair",
    "idfl_time_constants",
    "joint_configurations",
    "mass_matrix_conditions",
    "ordering_text",
    "report",
    "sampling_sweep",
    "sensitivity",
    "singular_values",
    "smoothness",
]

COLORS = {"idfl": "tab:red", "pd": "tab:blue", "acpp": "tab:green", "adaptive": "tab:orange", "drake_idc": "black"}
LABELS = {
    "idfl": "IDFL (3)-(4)",
    "pd": "PD + C qdot + g (5)",
    "acpp": "ACPP (9), (16)",
    "adaptive": "plain adaptive (9)-(10)",
    "drake_idc": "Drake InverseDynamicsController + ZOH",
}

SENSITIVITY_CONTROLLERS = ["idfl", "pd", "acpp", "adaptive"]
"""The laws of the sensitivity study (simulation 3 with other true reflected inertias)."""


def mass_matrix_conditions(plant, q) -> np.ndarray:
    """The 2-norm condition number of ``plant``'s mass matrix at each posture.

    Args:
        plant: a finalized ``MultibodyPlant`` (the control model, or the true plant with its rotor inertia).
        q: one posture ``(n,)`` or a stack ``(K, n)`` [rad].

    Returns:
        ``(K,)`` condition numbers.
    """
    context = plant.CreateDefaultContext()
    values = []
    for configuration in np.atleast_2d(q):
        plant.SetPositions(context, configuration)
        values.append(np.linalg.cond(plant.CalcMassMatrix(context)))
    return np.array(values)


def idfl_time_constants(model, actuator_set, reflected_inertia_scale: float, kp: float, kv: float, q_d) -> list[float]:
    """ERRATA A6: IDFL's slowest time constant per joint on a true plant with the rotor inertia it does not model.

    With ``(M + M_m) qddot = M a_q`` each joint's loop gains are scaled by ``r = M_jj / (M_jj + M_m,j)``, giving
    the roots of ``s^2 + r K_v s + r K_p``.

    Args:
        model: the arm (a shipped name or a file).
        actuator_set: the true reflected inertia's actuator set (:func:`acpp_drake.arms.plants.true_reflected_inertia`).
        reflected_inertia_scale: its scale.
        kp: IDFL's outer-loop position gain ``K_p`` [1/s^2].
        kv: IDFL's outer-loop velocity gain ``K_v`` [1/s].
        q_d: the posture where ``M`` is taken [rad].

    Returns:
        ``1 / (slowest decay rate)`` per joint [s].
    """
    plant = arms.make_control_plant(model)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q_d)
    diagonal = np.diag(plant.CalcMassMatrix(context))
    r = diagonal / (diagonal + arms.true_reflected_inertia(model, actuator_set, reflected_inertia_scale))
    constants = []
    for ratio in r:
        roots = np.roots([1.0, ratio * kv, ratio * kp])
        constants.append(float(1.0 / -roots.real.max()))
    return constants


def smoothness(logs, q_d) -> float:
    """The total variation of the joint-error norm over its net decrease: 1 for a monotone decay, larger if it
    oscillates.

    Args:
        logs: a run's logs (``q``).
        q_d: the set-point [rad].

    Returns:
        The ratio.
    """
    error = np.linalg.norm(logs["q"] - q_d, axis=1)
    return float(np.abs(np.diff(error)).sum() / max(error[0] - error[-1], 1e-300))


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
    return save_figure(figure, path)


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
    return save_figure(figure, path)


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
    return save_figure(figure, path)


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
    return save_figure(figure, path)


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
    return save_figure(figure, path)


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
    return save_figure(figure, path)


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
                    xi + k * width,
                    0.02,
                    "diverged" if "diverged" in table[v][name] else "never",
                    rotation=90,
                    ha="center",
                    va="bottom",
                    fontsize=7,
                    transform=axes[0].get_xaxis_transform(),
                )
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
    return save_figure(figure, path)


def ordering_text(entry: dict) -> str:
    """Controllers by settling time to 1e-3, ``a < b`` or ``a = b`` for a tie, those that never settle last.

    Args:
        entry: per controller name, its summary (``settling_time_1e-3``); other entries are skipped.

    Returns:
        The ordering, e.g. ``"acpp < pd < idfl"``.
    """
    key = lambda n: (entry[n]["settling_time_1e-3"] is None, entry[n]["settling_time_1e-3"] or 0.0)  # noqa: E731
    order = sorted((n for n in entry if isinstance(entry[n], dict) and "settling_time_1e-3" in entry[n]), key=key)
    text = order[0]
    for previous, name in itertools.pairwise(order):
        text += (" = " if key(previous) == key(name) else " < ") + name
    return text


def _t(value, diverged=False) -> str:
    return "diverged" if diverged else "never" if value is None else f"{value:.2f} s"


def report(config, results) -> str:
    """``REPORT.md``: the paper's claims one by one, with the numbers this run produced.

    Args:
        config: the program's config (its gains, period, duration, beta).
        results: the program's ``results.json`` content.

    Returns:
        The Markdown text.
    """
    m, s1, s2, s3 = results["model"], results["simulation_1"], results["simulation_2"], results["simulation_3"]
    comparison = results["comparisons"]["simulation_3"]
    rows = []

    def claim(text, ours, verdict):
        rows.append(f"| {text} | {ours} | {verdict} |")

    neg_plain = s1["adaptive"]["negative_joints"]
    claim(
        "Fig 1a: two estimates of the plain adaptive law go negative",
        f"negative joints {neg_plain}, min {min(s1['adaptive']['min_estimate']):.4f}",
        "reproduced" if len(neg_plain) == 2 else "not reproduced",
    )
    acpp = s1["acpp"]
    claim(
        "Fig 1b: every ACPP estimate stays positive",
        f"min {min(acpp['min_estimate']):.4f}; {acpp['samples_below_beta']} samples below beta = {config.beta:g} (Remark 3)",
        "reproduced" if not acpp["negative_joints"] else "not reproduced",
    )
    for setup, paper in (("paper_setup", None), ("beta_1e-3", [2, 1, 0, 0])):
        entry = s2[setup]
        counts = [None if n is None else len(n) for n in entry["negative_joints"]]
        ours = ", ".join(
            f"T = {T * 1e3:g} ms: {'diverged' if d else n or 'none'}"
            for T, n, d in zip(entry["T"], entry["negative_joints"], entry["diverged"])
        )
        if paper is None:
            claim(
                "Fig 2 with the fig-1 set-up (beta = 0.015, paper a_hat(0))",
                ours,
                "ERRATA A5: fig 1b and fig 2 cannot share a set-up; reported for completeness",
            )
        else:
            expected = dict(zip([0.05, 0.025, 0.01, 0.005], paper))
            pairs = [(expected[T], c) for T, c in zip(entry["T"], counts) if T in expected]
            if not pairs:
                verdict = "not comparable: none of the paper's periods was run"
            elif all(e == c for e, c in pairs):
                verdict = "reproduced"
            else:
                verdict = f"not reproduced: {[c for _, c in pairs]} negative estimates against the paper's {[e for e, _ in pairs]}"
                if pairs[-1][1] == 0:
                    verdict += "; none at the shortest period, as in the paper"
            claim(
                "Fig 2 (beta = 1e-3, a_hat(0) = 0.05, ERRATA A5): 2, 1, 0, 0 negative estimates for T = 50, 25, 10, 5 ms",
                ours,
                verdict,
            )
    order = [n for n in comparison["ordering_by_settling_1e-3"] if n in ("acpp", "pd", "idfl")]
    settle = ", ".join(f"{n}: {_t(s3[n]['settling_time_1e-3'])}" for n in ("idfl", "pd", "acpp"))
    claim(
        "Fig 3: ACPP reaches the equilibrium before PD; IDFL is slowest",
        f"settling to 1e-3: {settle}",
        "reproduced" if order == ["acpp", "pd", "idfl"] else f"not reproduced (order {order})",
    )
    variation = ", ".join(f"{n}: {s3[n]['error_norm_variation_ratio']:.2f}" for n in ("idfl", "pd", "acpp"))
    claim(
        "Fig 3: ACPP has the smoothest decay; IDFL oscillates",
        f"total variation / net decrease of the error norm (1 = monotone): {variation}",
        "reproduced"
        if s3["acpp"]["error_norm_variation_ratio"]
        <= min(s3["pd"]["error_norm_variation_ratio"], s3["idfl"]["error_norm_variation_ratio"])
        else "not reproduced",
    )
    settle6 = ", ".join(f"{n}: {_t(s3[n]['settling_time_1e-6'])}" for n in ("idfl", "pd", "acpp"))
    claim(
        f"Section 4: within the run ({config.duration:g} s) every controller but IDFL reaches ||q~|| <= 1e-6",
        f"settling to 1e-6: {settle6}",
        "reproduced"
        if s3["idfl"]["settling_time_1e-6"] is None
        and s3["pd"]["settling_time_1e-6"] is not None
        and s3["acpp"]["settling_time_1e-6"] is not None
        else "not reproduced",
    )
    idfl = s3["idfl"]
    joints = ", ".join(f"{e:.1e}" for e in idfl["final_joint_error"])
    tau = ", ".join(f"{t:.3g}" for t in idfl["predicted_time_constant_per_joint"])
    long = idfl["long_run"]
    ratio = long["error_norm_peak_quarter_4_over_quarter_2"]
    if ratio is None:
        verdict = "no error to decay (q0 = q_d)"
        ratio = float("nan")
    elif ratio < 0.9:
        verdict = "ERRATA A6: a slow convergence, not a steady-state error (the error keeps decaying in the long run)"
    else:
        verdict = "a persistent error (the long run does not decay)"
    claim(
        "Fig 4: IDFL leaves a steady-state error on the last joints",
        f"final |q~_j|: {joints}; predicted time constants [s] {tau}; run {long['duration']:g} s long: final ||q~|| "
        f"{long['final_error_norm']:.2g}, error peak of its last quarter / second quarter {ratio:.3g}",
        verdict,
    )
    claim(
        "Fig 6: cond(M) is close to 8e3",
        f"cond M(q0) = {m['cond_M_q0']:.3g}, cond M(q_d) = {m['cond_M_qd']:.3g}",
        "ERRATA A4: the CAD link set gives about 2e4 (link 7's axial inertia)"
        if m["name"] == "lbr4p"
        else "the paper's figure is for the paper's arm; this is this arm's",
    )
    claim(
        "Fig 6: cond(M + M_m_hat) is close to 100",
        f"final {acpp['cond_M_plus_estimate_final']:.3g}; min eigenvalue of M + diag(a_hat) over the run {acpp['min_eig_M_plus_estimate']:.3g}, {acpp['samples_not_positive_definite']} samples not positive definite",
        "reproduced" if 30 <= acpp["cond_M_plus_estimate_final"] <= 300 else "not reproduced",
    )
    claim(
        "(beyond) the true plant's cond(M + M_m) at q_d",
        f"{m['cond_M_plus_true_Mm_qd']:.3g}",
        "the real arm is well conditioned: its rotors dominate",
    )
    difference = comparison["idfl_vs_drake_idc_max_abs_state_difference"]
    claim(
        "(beyond) our IDFL equals Drake's C++ InverseDynamicsController + ZeroOrderHold",
        f"max state difference over the run {difference:.2g}",
        "equal to integration accuracy" if difference < 1e-9 else "they differ",
    )
    lines = [
        "# ACPP reproduction report (generated by experiments/acpp_lbr4p.py)",
        "",
        f"True plant: {'LBR4+ CAD links' if m['name'] == 'lbr4p' else 'the links of ' + m['name']} + reflected rotor inertia `{m['actuator_set'] or 'of the file'}` x{m['true_reflected_inertia_scale']:g} = "
        f"{', '.join(f'{a:.3g}' for a in m['true_reflected_inertia'])} kg m^2 (ERRATA A3). Controllers sampled at T = {config.period:g} s, "
        f"{config.duration:g} s per run, gains Kp = {config.kp:g} I, Kv = {config.kv:g} I, alpha = {config.alpha:g}, L_m = {config.adaptation_gain:g} I, beta = {config.beta:g}.",
        "",
        "| paper's claim | ours | verdict |",
        "|---|---|---|",
        *rows,
        "",
        "## Sensitivity to the true reflected inertia (not in the paper)",
        "",
        "| variant | ordering by settling time to 1e-3 | settling 1e-3 (idfl, pd, acpp, adaptive) | final error (idfl, pd, acpp, adaptive) |",
        "|---|---|---|---|",
    ]
    for label, entry in results["sensitivity"].items():
        names = SENSITIVITY_CONTROLLERS
        lines.append(
            f"| {label} | {ordering_text(entry)} | {', '.join(_t(entry[n]['settling_time_1e-3'], 'diverged' in entry[n]) for n in names)} | "
            f"{', '.join('diverged' if 'diverged' in entry[n] else format(entry[n]['final_error_norm'], '.1e') for n in names)} |"
        )
    lines += [
        "",
        f"Default variant ordering: {ordering_text({n: s3[n] for n in comparison['ordering_by_settling_1e-3']})}.",
        "",
    ]
    return "\n".join(lines)
