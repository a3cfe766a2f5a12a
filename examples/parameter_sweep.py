"""A sweep of ACPP over the sampling period T on the LBR4+, run on two processes.

What it shows:

- ``acpp_drake.studies.specs.JointSpaceRun``: a frozen, picklable description of one closed-loop run (controller
  kind and gains, set-point, horizon); ``dataclasses.replace`` makes the variants of a sweep;
- ``acpp_drake.studies.executor.execute_all(runs, workers=2)``: each worker process builds its own diagram from the
  spec and simulates it; the logs come back keyed by run name, in input order, with the same numbers as
  a serial run (``workers=1``);
- ``acpp_drake.analysis.metrics``: the final error and the settling times of each run, printed as a table.

Worker processes are started with "spawn" and re-import this file, so everything that starts runs is
under ``if __name__ == "__main__":``.

Run it from the repository root (about 6 s):

    python examples/parameter_sweep.py [--periods 0.05 0.025 0.01 0.005] [--duration SECONDS]
                                       [--workers N] [--out DIR]

Writes to ``--out`` (default ``out/examples/parameter_sweep``): ``parameter_sweep.png`` (error norm and
the estimate that comes closest to beta, for each T) and ``results.json`` (the table).
"""

import argparse
import dataclasses
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: write PNG files, never open a window
import matplotlib.pyplot as plt
import numpy as np

from acpp_drake import studies
from acpp_drake.analysis import metrics
from acpp_drake.arms import setups

# The ACPP paper's section 4 set-up: q0 and q_d [rad], gains, beta and initial estimate [kg m^2].
BASE = studies.JointSpaceRun(
    name="acpp_base",
    controller="acpp",
    q0=(0.0, np.pi / 6, 0.0, -5 * np.pi / 9, 0.0, 0.0, 0.0),
    q_d=(0.0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0.0, 0.0, 0.0),
    duration=20.0,
    period=0.025,
    kp=9.0,
    kv=6.0,
    alpha=1.5,
    adaptation_gain=0.15,
    beta=0.015,
    initial_estimate=(0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02),
)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=float, nargs="+", default=[0.05, 0.025, 0.01, 0.005], help="T [s]")
    parser.add_argument("--duration", type=float, default=BASE.duration, help="simulated time [s] (default 20)")
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2; 1 runs in this process)")
    parser.add_argument(
        "--model",
        default="lbr4p",
        help="the arm: lbr4p (default, the paper's set-up), a URDF/SDFormat file or a YAML arm "
        "spec (its set-point and initial estimates derived by acpp_drake.arms.setups)",
    )
    parser.add_argument("--out", type=Path, default=Path("out/examples/parameter_sweep"), help="output folder")
    arguments = parser.parse_args(argv)
    arguments.out.mkdir(parents=True, exist_ok=True)

    base = BASE
    if arguments.model != "lbr4p":
        q0, q_d = setups.set_point(arguments.model)
        estimate = setups.initial_rotor_estimate(arguments.model, q0, BASE.beta)
        base = dataclasses.replace(
            BASE, model=arguments.model, q0=tuple(q0), q_d=tuple(q_d), initial_estimate=tuple(estimate)
        )
    specs = [
        dataclasses.replace(base, name=f"acpp_T{period:g}", period=period, duration=arguments.duration)
        for period in arguments.periods
    ]
    for spec in specs:
        spec.make_controller()  # checks every gain here, before any worker starts
    logs = studies.execute_all(specs, workers=arguments.workers)  # prints one line per finished run

    q_d = np.array(base.q_d)
    table = {}
    print(
        f"\n{'T [s]':>7} | {'final |q - q_d| [rad]':>21} | {'settles to 1e-3 [s]':>19} | "
        f"{'settles to 1e-6 [s]':>19} | {'max |tau| [N m]':>15} | {'min a_hat [kg m^2]':>18} | {'samples < beta':>14}"
    )
    print("-" * 133)
    for spec in specs:
        run_logs = logs[spec.name]
        summary = metrics.joint_space_summary(run_logs, q_d, beta=spec.beta)
        table[spec.name] = {"period": spec.period, **summary}
        settle = [
            "never" if summary[key] is None else f"{summary[key]:.2f}"
            for key in ("settling_time_1e-3", "settling_time_1e-6")
        ]
        print(
            f"{spec.period:>7g} | {summary['final_error_norm']:>21.3g} | {settle[0]:>19} | {settle[1]:>19} | "
            f"{max(summary['max_abs_torque']):>15.3g} | {min(summary['min_estimate']):>18.3g} | "
            f"{summary['samples_below_beta']:>14}"
        )

    # The right panel shows the joint whose estimate dips lowest in any run. The projection keeps an
    # estimate that is at or below beta from falling further, but one Euler step from above beta can
    # overshoot below it (more so for long T); the table counts those samples.
    joint = int(np.argmin(np.min([logs[spec.name]["estimate"].min(axis=0) for spec in specs], axis=0)))
    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    for spec in specs:
        run_logs = logs[spec.name]
        error = np.linalg.norm(run_logs["q"] - q_d, axis=1)
        axes[0].semilogy(run_logs["t"], error, label=f"T = {spec.period * 1e3:g} ms")
        axes[1].plot(run_logs["t"], run_logs["estimate"][:, joint], label=f"T = {spec.period * 1e3:g} ms")
    for threshold in (1e-3, 1e-6):
        axes[0].axhline(
            threshold,
            color="0.5",
            linestyle=":",
            linewidth=1,
            label="settling thresholds" if threshold == 1e-3 else None,
        )
    axes[0].set_title("ACPP joint error on the LBR4+")
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("||q - q_d|| [rad]")
    axes[0].grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=8)
    axes[1].axhline(BASE.beta, color="k", linestyle="--", linewidth=0.8, label=f"beta = {BASE.beta:g}")
    axes[1].set_xlim(0.0, min(5.0, arguments.duration))  # the estimates are constant after ~4 s
    axes[1].set_title(f"ACPP estimate of joint {joint + 1}'s reflected inertia (first 5 s)")
    axes[1].set_xlabel("time [s]")
    axes[1].set_ylabel(f"a_hat_{joint + 1} [kg m^2]")
    axes[1].grid(alpha=0.3)
    axes[1].legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(arguments.out / "parameter_sweep.png", dpi=110)
    plt.close(figure)
    (arguments.out / "results.json").write_text(json.dumps(table, indent=2) + "\n")
    print(f"wrote {arguments.out / 'parameter_sweep.png'} and results.json")


if __name__ == "__main__":
    main()
