"""How ill-conditioned is the LBR4+'s link-only mass matrix, and how much does ACPP's estimate help?

What it shows:

- ``InertiaConditioningMonitor`` (``acpp_drake.analysis.monitors``) inside a closed loop: ``build_joint_space_loop``
  adds one on the plant given as ``monitor_plant`` (here, explicitly, the link-only control plant) and
  logs its outputs: ``condition_number`` = cond(M(q)) and, fed with the controller's
  ``actuator_inertia_estimate``, ``estimated_condition_number`` = cond(M(q) + diag(a_hat)) and
  ``estimated_min_eigenvalue``;
- the same monitor used on its own, outside any simulation: fix its ``estimated_state`` input in a
  context and evaluate an output port, here on the *true* plant (links + reflected rotor inertia), for
  the reference cond(M(q) + M_m) along the logged motion;
- the ACPP paper's set-point run on the LBR4+ (its q0, q_d, gains, T = 25 ms).

Run it from the repository root (about 3 s):

    python examples/conditioning_monitor.py [--model FILE] [--out DIR] [--duration SECONDS]

With ``--model`` (your URDF/SDFormat file or YAML arm spec) the set-point and the initial estimates are
derived from it (:mod:`acpp_drake.arms.setups`: a step about the joint ranges' centres, a tenth of the links'
inertia plus beta).

Writes to ``--out`` (default ``out/examples/conditioning_monitor``): ``condition_numbers.png`` and
``results.json``.
"""

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: write PNG files, never open a window
import matplotlib.pyplot as plt
import numpy as np

from acpp_drake import arms, diagrams
from acpp_drake.analysis.monitors import InertiaConditioningMonitor
from acpp_drake.arms import setups
from acpp_drake.controllers import AdaptiveActuatorInertiaController

# The ACPP paper's section 4 set-up [rad].
Q0 = np.array([0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0])
Q_D = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])


def condition_along(monitor: InertiaConditioningMonitor, states: np.ndarray) -> np.ndarray:
    """Evaluates ``monitor``'s ``condition_number`` output at each row ``[q; v]`` of ``states``."""
    context = monitor.CreateDefaultContext()
    state_port = monitor.GetInputPort("estimated_state")
    condition_port = monitor.GetOutputPort("condition_number")
    values = []
    for state in states:
        state_port.FixValue(context, state)
        values.append(condition_port.Eval(context)[0])
    return np.array(values)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--model", default="lbr4p", help="the arm: lbr4p (default), a URDF/SDFormat file or a YAML arm spec"
    )
    parser.add_argument("--out", type=Path, default=Path("out/examples/conditioning_monitor"), help="output folder")
    parser.add_argument("--duration", type=float, default=20.0, help="simulated time [s] (default 20)")
    arguments = parser.parse_args(argv)
    arguments.out.mkdir(parents=True, exist_ok=True)

    model = arguments.model
    control_plant = arms.make_control_plant(model)  # links only: the paper's nominal model
    q0, q_d, estimate = Q0, Q_D, [0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02]
    if model != "lbr4p":
        q0, q_d = setups.set_point(control_plant)
        estimate = setups.initial_rotor_estimate(control_plant, q0, beta=0.015)
    controller = AdaptiveActuatorInertiaController(
        control_plant,
        kp=9.0,
        kv=6.0,
        alpha=1.5,
        adaptation_gain=0.15,
        initial_estimate=estimate,
        period=0.025,
        projection="positive",
        beta=0.015,
    )
    # The monitor reports M(q) of monitor_plant. The default is this same link-only model; it is given
    # explicitly here to show where it comes from (the monitor keeps a reference to it).
    monitor_plant = arms.make_control_plant(model)
    loop = diagrams.build_joint_space_loop(controller, q_d, model=model, monitor_plant=monitor_plant)
    logs = diagrams.simulate(loop, q0, arguments.duration)

    t = logs["t"]
    cond_links = logs["condition_number"]  # cond(M(q)), link-only model
    cond_estimate = logs["estimated_condition_number"]  # cond(M(q) + diag(a_hat))
    sigma_min = logs["singular_values"][:, -1]  # smallest singular value of M(q) (sorted decreasing)
    min_eig_estimate = logs["estimated_min_eigenvalue"]

    # A second monitor, on the true plant (links + reflected rotor inertia), used outside the diagram.
    true_monitor = InertiaConditioningMonitor(arms.make_true_plant(model), with_estimate=False)
    cond_true = condition_along(true_monitor, np.hstack([logs["q"], logs["v"]]))
    # The link-only model at the set-point itself.
    cond_links_at_qd = condition_along(
        InertiaConditioningMonitor(monitor_plant, with_estimate=False), [np.concatenate([q_d, np.zeros(len(q_d))])]
    )[0]

    final_error = float(np.linalg.norm(logs["q"][-1] - q_d))
    results = {
        "duration": float(t[-1]),
        "final_error_norm": final_error,
        "cond_M_q0": float(cond_links[0]),
        "cond_M_qd": float(cond_links_at_qd),
        "cond_M_final": float(cond_links[-1]),
        "cond_M_plus_estimate_final": float(cond_estimate[-1]),
        "cond_true_final": float(cond_true[-1]),
        "max_cond_M": float(cond_links.max()),
        "max_cond_M_plus_estimate": float(cond_estimate.max()),
        "min_eig_M_plus_estimate": float(min_eig_estimate.min()),
        "final_estimate": logs["estimate"][-1].tolist(),
    }
    print(f"ACPP on the {arms.arm_name(model)}, {t[-1]:g} s: final |q - q_d| = {final_error:.3g} rad")
    print(f"cond(M(q))                 link-only model: {cond_links[0]:.3g} at q0, {cond_links_at_qd:.3g} at q_d")
    print(f"cond(M(q) + diag(a_hat))   final: {cond_estimate[-1]:.3g} (max along the run {cond_estimate.max():.3g})")
    print(f"cond(M(q) + M_m)           true plant, final: {cond_true[-1]:.3g}")
    print(
        f"min eigenvalue of M + diag(a_hat) over the run: {min_eig_estimate.min():.3g} kg m^2 (> 0: positive definite)"
    )

    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    axes[0].semilogy(t, cond_links, label="cond(M(q)), link-only model")
    axes[0].semilogy(t, cond_estimate, label="cond(M(q) + diag(a_hat)), ACPP estimate")
    axes[0].semilogy(t, cond_true, "--", label="cond(M(q) + M_m), true plant")
    axes[0].set_title("2-norm condition number along the ACPP run")
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("condition number [-]")
    axes[0].grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=8)
    # Why cond(M + diag(a_hat)) stays far above the true plant's: under set-point regulation the estimate
    # only has to make the loop converge, not to identify M_m, and it ends far below the truth.
    joints = np.arange(1, len(q0) + 1)
    axes[1].bar(joints - 0.2, logs["estimate"][-1], width=0.4, label="final estimate a_hat")
    axes[1].bar(
        joints + 0.2,
        arms.true_reflected_inertia(model),
        width=0.4,
        label="true eta r^2" + (" (Ott 2008 set)" if model == "lbr4p" else ""),
    )
    axes[1].axhline(sigma_min[-1], color="k", linestyle=":", linewidth=1, label="sigma_min(M(q)), link-only, final")
    axes[1].set_yscale("log")
    axes[1].set_axisbelow(True)
    axes[1].set_ylim(3e-5, 300.0)  # room for the legend above the bars
    axes[1].set_title("reflected inertia per joint")
    axes[1].set_xlabel("joint")
    axes[1].set_ylabel("[kg m^2]")
    axes[1].set_xticks(joints)
    axes[1].grid(alpha=0.3, which="both", axis="y")
    axes[1].legend(fontsize=8, loc="upper left", ncol=2)
    figure.tight_layout()
    figure.savefig(arguments.out / "condition_numbers.png", dpi=110)
    plt.close(figure)
    (arguments.out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {arguments.out / 'condition_numbers.png'} and results.json")


if __name__ == "__main__":
    main()
