"""What a robustness study writes (``experiments/robustness_lbr4p.py``, ``robustness_arms.py``): per-law tables, the gain rule's table, paired differences,
the per-run CSV, and the success, settling and eigenvalue plots.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from acpp_drake.reports import save_figure
from acpp_drake.studies.robustness import RECORD_KEYS, DesignOutcomes

__all__ = [
    "law_tables",
    "paired_table",
    "plot_min_eigenvalue_cdf",
    "plot_paired_differences",
    "plot_settling_times",
    "plot_success_rates",
    "rule_gains_table",
    "write_runs_csv",
]


def _g(value) -> str:
    return "–" if value is None else f"{value:.3g}"


def _ci(interval, form: str = ".2f") -> str:
    return "–" if interval is None else f"[{interval[0]:{form}}, {interval[1]:{form}}]"


def law_tables(summary: dict, periods: Sequence[float]) -> list[str]:
    """Markdown tables of a design's summary: one row per law, then the success rate per period.

    Args:
        summary: :func:`summarize_laws` of the design.
        periods: the study's periods [s].

    Returns:
        The tables' lines.
    """
    lines = [
        "| law | success [95 % CI] | settling median [s] | p90 [s] | final error median [rad] | failed | saturated runs | min eig of estimate [kg m^2] | min pseudo-inertia eig |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for law, e in summary["per_controller"].items():
        lines.append(
            f"| {law} | {e['success_rate']:.2f} {_ci(e['success_rate_ci95'])} | {_g(e['settling_time_median'])} | {_g(e['settling_time_p90'])} | "
            f"{_g(e['final_error_median'])} | {e['failed_runs']} | {e['runs_saturated']} | {_g(e['min_eig_estimate_min'])} | {_g(e['min_pseudo_inertia_eig_min'])} |"
        )
    per_period = summary["per_period"]
    lines += [
        "",
        "| success rate [95 % CI] | "
        + " | ".join(f"T = {T:g} ({n} draws)" for T, n in zip(periods, per_period["draws"]))
        + " |",
        "|---|" + "---|" * len(periods),
    ]
    for law, e in summary["per_controller"].items():
        lines.append(
            f"| {law} | "
            + " | ".join(f"{_g(r)} {_ci(c)}" for r, c in zip(per_period[law], e["success_rate_per_period_ci95"]))
            + " |"
        )
    return lines


def rule_gains_table(rule_gains: dict) -> list[str]:
    """Markdown tables of the gain rule's choices per period: the gains per joint, then the reasons and every
    joint whose accuracy bound is unmet.

    Args:
        rule_gains: ``{f"{T:g}": Gains.as_dict()}`` (:func:`acpp_drake.analysis.gain_rule.rule_gains`).

    Returns:
        The tables' lines.
    """
    joints = next(iter(rule_gains.values()))["joints"]
    lines = ["| T [s] | gain | " + " | ".join(joints) + " |", "|---|---|" + "---|" * len(joints)]
    for T, g in rule_gains.items():
        for key, label in (
            ("kv", "K_v [N m s/rad]"),
            ("kp", "K_p [N m/rad]"),
            ("static_error", "static error dg / K_p [rad]"),
        ):
            if g.get(key):
                lines.append(f"| {T} | {label} | " + " | ".join(f"{value:.3g}" for value in g[key]) + " |")
    lines += ["", "| T [s] | why K_v | accuracy bound unmet on | natural gamma | why gamma |", "|---|---|---|---|---|"]
    lines += [
        f"| {T} | {g['reasons']['kv']} | {', '.join(g['unmet']) or 'none'} | {g['parameter_gain']:.3g} | {g['reasons']['parameter_gain']} |"
        for T, g in rule_gains.items()
    ]
    return lines


def paired_table(per_period: dict, first: str) -> list[str]:
    """A Markdown table of one comparison of :func:`paired_settling_differences`, one row per period.

    Args:
        per_period: ``{f"{T:g}": paired difference}``.
        first: the first law's name, as the header names it.

    Returns:
        The table's lines.
    """
    lines = [
        f"| T [s] | both settle | only {first} | only the other | mean | 95 % CI | median |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {T} | {d['draws_both_settle']} | {d['only_first_settles']} | {d['only_second_settles']} | {_g(d['mean'])} | "
        f"{_ci(d['ci95'], '.3g')} | {_g(d['median'])} |"
        for T, d in per_period.items()
    ]
    return lines


def write_runs_csv(designs: Sequence[DesignOutcomes], path: Path) -> None:
    """One row per run: the design, the draw's plant, the law and its record.

    Args:
        designs: the study's designs.
        path: the CSV file to write.
    """
    joints = len(designs[0].draws[0]["reflected_inertia_scale"])
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(
            [
                "design",
                "draw",
                "period",
                "law",
                "mass_scale",
                "inertia_scale",
                "payload_mass",
                "noise_level",
                *(f"reflected_inertia_scale_{j + 1}" for j in range(joints)),
                "success",
                *RECORD_KEYS,
                "failed",
            ]
        )
        for design in designs:
            for i, draw in enumerate(design.draws):
                for law in design.laws:
                    e = design.records[law][i]
                    writer.writerow(
                        [
                            design.name,
                            draw["draw"],
                            draw["period"],
                            law,
                            draw["mass_scale"],
                            draw["inertia_scale"],
                            draw["payload_mass"],
                            draw["noise_level"],
                            *draw["reflected_inertia_scale"],
                            int(e["success"]),
                            *("" if e[key] is None else e[key] for key in RECORD_KEYS),
                            e["failed"] or "",
                        ]
                    )


def _panels(count: int):
    return plt.subplots(1, count, figsize=(6.5 * count, 4.5), squeeze=False)


def plot_success_rates(
    designs: Sequence[DesignOutcomes],
    summaries: Sequence[dict],
    periods: Sequence[float],
    titles: Sequence[str],
    path: Path,
) -> None:
    """Success rate per period with its 95 % interval, one panel per design, one line per law.

    Args:
        designs: the designs.
        summaries: their :func:`summarize_laws`.
        periods: the study's periods [s].
        titles: one panel title per design.
        path: the PNG to write.
    """
    figure, axes = _panels(len(designs))
    for axis, design, summary, title in zip(axes[0], designs, summaries, titles):
        for law in design.laws:
            rates, intervals = (
                summary["per_period"][law],
                summary["per_controller"][law]["success_rate_per_period_ci95"],
            )
            T = [t for t, r in zip(periods, rates) if r is not None]
            r = np.array([r for r in rates if r is not None])
            ci = np.array([c for c in intervals if c is not None])
            axis.errorbar(T, r, yerr=[r - ci[:, 0], ci[:, 1] - r], marker="o", capsize=3, label=law)
        axis.set(
            xscale="log",
            xlabel="sampling period T [s]",
            ylabel="success rate (settles to 1e-3 rad), 95 % CI",
            ylim=(-0.05, 1.05),
            title=title,
        )
        axis.grid(alpha=0.3, which="both")
        axis.legend(fontsize=7)
    save_figure(figure, path)


def plot_settling_times(designs: Sequence[DesignOutcomes], path: Path) -> None:
    """The settling-time distribution of the runs that settle, one violin per law, one panel per design.

    Args:
        designs: the designs.
        path: the PNG to write.
    """
    figure, axes = _panels(len(designs))
    for axis, design in zip(axes[0], designs):
        data = [[e["settling_time"] for e in design.records[law] if e["success"]] for law in design.laws]
        positions = [i for i, values in enumerate(data) if len(values) > 1]
        if positions:
            axis.violinplot([data[i] for i in positions], positions=positions, showmedians=True)
        axis.set_xticks(range(len(design.laws)), design.laws, rotation=30, ha="right")
        axis.set(ylabel="settling time to 1e-3 rad [s] (runs that settle)", title=f"{design.name}: settling times")
        axis.grid(alpha=0.3)
    save_figure(figure, path)


def plot_paired_differences(paired: dict, periods: Sequence[float], title: str, path: Path) -> None:
    """The paired settling-time differences' means with their 95 % intervals, per period.

    Args:
        paired: :func:`paired_settling_differences` (at most two comparisons, drawn side by side).
        periods: the study's periods [s].
        title: the figure's title.
        path: the PNG to write.
    """
    figure, axis = plt.subplots(figsize=(8, 4.5))
    for offset, (key, per_T) in zip((-0.04, 0.04), paired.items()):
        T = np.array(periods)
        means = [per_T[f"{t:g}"]["mean"] for t in periods]
        cis = [per_T[f"{t:g}"]["ci95"] for t in periods]
        keep = [i for i, (m, c) in enumerate(zip(means, cis)) if m is not None and c is not None]
        if keep:
            m = np.array([means[i] for i in keep])
            c = np.array([cis[i] for i in keep])
            axis.errorbar(
                T[keep] * (1 + offset),
                m,
                yerr=[m - c[:, 0], c[:, 1] - m],
                marker="o",
                capsize=3,
                label=key.replace("_", " "),
            )
    axis.axhline(0.0, color="k", linewidth=0.8)
    axis.set(
        xscale="log",
        xlabel="sampling period T [s]",
        ylabel="paired settling-time difference [s], mean and 95 % CI",
        title=title,
    )
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8)
    save_figure(figure, path)


def plot_min_eigenvalue_cdf(designs: Sequence[DesignOutcomes], path: Path) -> None:
    """The distribution over draws of each law's smallest eigenvalue of ``M(pi_hat) + diag(a_hat)`` over its run.

    Args:
        designs: the designs (laws without estimates draw nothing).
        path: the PNG to write.
    """
    figure, axes = _panels(len(designs))
    for axis, design in zip(axes[0], designs):
        outside = 0
        for law in design.laws:
            values = sorted(
                e["min_eig_M_plus_estimate"] for e in design.records[law] if e["min_eig_M_plus_estimate"] is not None
            )
            outside += sum(v < -1.0 for v in values)
            if values:
                axis.step(values, np.arange(1, len(values) + 1) / len(values), where="post", label=law)
        axis.axvline(0.0, color="k", linewidth=0.8)
        axis.set_xscale("symlog", linthresh=1e-3)
        axis.set_xlim(-1.0, 100.0)
        axis.set(
            xlabel="min over the run of lambda_min(M(pi_hat) + diag(a_hat)) [kg m^2]",
            ylabel="fraction of draws",
            title=f"{design.name}: definiteness of the estimate ({outside} run(s) below -1)",
        )
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7)
    save_figure(figure, path)
