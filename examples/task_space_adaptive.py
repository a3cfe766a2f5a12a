"""The task-space adaptive law that converges: Slotine-Li with a task-space reference on the planar arm.

What it shows:

- ``acpp_drake.controllers.TaskSpaceAdaptiveController`` tracking a circle of your choice with the (x, y)
  position of ``planar3_tip``, from a model whose link masses and inertias are all x0.5;
- three runs of the same law and gains: every link's 10 inertial parameters adapted by the natural rule
  (physically consistent at every sample), the same estimates frozen, and the true model (the floor);
- the null-space objective: joint-limit centring about the start posture (the URDF of the planar arm has
  no position limits, so the range is given: ``joint_limits``);
- what adaptation buys: the natural law's error falls to the exact model's level, the frozen one's stays.

Run it from the repository root (about 40 s):

    python examples/task_space_adaptive.py [--center X Y] [--radius R] [--angular-frequency W]
                                           [--duration SECONDS] [--out DIR]

Writes to ``--out`` (default ``out/examples/task_space_adaptive``): ``task_space_adaptive.png`` and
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
from acpp_drake.adaptation.parameters import pseudo_inertias
from acpp_drake.controllers import TaskSpaceAdaptiveController
from acpp_drake.trajectories import CircleTaskTrajectory

MODEL, FRAME, TASK_ROWS = "planar3", "planar3_tip", (0, 1)
LINKS = ("planar3_link_1", "planar3_link_2", "planar3_link_3")  # the tip body is massless: not adapted
Q0 = np.array([0.4939, 0.9609, 1.1251])  # [rad] the tip 5 cm outside the default circle's start point
REACH = (0.2, 2.8)  # [m] the circle must stay inside this annulus (full reach is 3 m: a singularity)


def parse(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--center", type=float, nargs=2, default=[0.0, 2.0], metavar=("X", "Y"), help="circle centre [m] (default 0 2)"
    )
    parser.add_argument("--radius", type=float, default=0.1, help="circle radius [m] (default 0.1)")
    parser.add_argument("--angular-frequency", type=float, default=0.25, help="[rad/s] (default 0.25)")
    parser.add_argument("--duration", type=float, default=40.0, help="simulated time [s] (default 40)")
    parser.add_argument("--out", type=Path, default=Path("out/examples/task_space_adaptive"), help="output folder")
    arguments = parser.parse_args(argv)
    distance = np.linalg.norm(arguments.center)
    if not arguments.radius > 0 or distance - arguments.radius < REACH[0] or distance + arguments.radius > REACH[1]:
        parser.error(f"the circle must lie between {REACH[0]} m and {REACH[1]} m from the base at (0, 0)")
    if not arguments.angular_frequency > 0 or not arguments.duration > 5:
        parser.error("--angular-frequency must be > 0 and --duration > 5 s")
    return arguments


def run(arguments, exact: bool, adapt: bool) -> dict[str, np.ndarray]:
    """One closed loop of the law; ``exact``: the true links as its model, else masses and inertias x0.5."""
    plant = (
        arms.make_control_plant(MODEL) if exact else arms.make_control_plant(MODEL, mass_scale=0.5, inertia_scale=0.5)
    )
    controller = TaskSpaceAdaptiveController(
        plant,  # kinematics, and the initial estimates of the adapted links
        frame=FRAME,
        task_rows=TASK_ROWS,
        task_gain=10.0,  # Lambda [1/s]: xdot_r = xdot_d - Lambda (x - x_d)
        kd=50.0,  # K [N m s/rad]: tau = Y pi_hat - K s
        period=1e-3,
        bodies=LINKS,
        rule="natural",  # every pseudo-inertia stays positive definite
        parameter_gain=1e7,  # gamma per link: after the transient s is ~1e-5, the rate is gamma P S P
        adapt=adapt,
        adaptation_start=3.0,  # hold the estimates through the start-up transient
        adapt_rotor_inertia=False,  # the planar arm has no rotor inertia (the natural rule cannot start at 0)
        initial_rotor_inertia=0.0,
        joint_limits=([0.0] * 3, [np.pi / 2] * 3),  # the centring range, about the start posture
        nullspace_gain=0.5,
    )
    circle = CircleTaskTrajectory(arguments.center, arguments.radius, arguments.angular_frequency)
    loop = diagrams.build_operational_space_loop(controller, circle, None, model=MODEL)
    return diagrams.simulate(loop, Q0, arguments.duration)


def main(argv=None) -> None:
    arguments = parse(argv)
    arguments.out.mkdir(parents=True, exist_ok=True)
    cases = {
        "natural": dict(exact=False, adapt=True),
        "frozen": dict(exact=False, adapt=False),
        "exact": dict(exact=True, adapt=False),
    }
    results, curves = {}, {}
    for name, case in cases.items():
        logs = run(arguments, **case)
        error = np.linalg.norm(logs["task_error"][:, : len(TASK_ROWS)], axis=1)  # [x - x_d; xdot - xdot_d]
        last = logs["t"] >= arguments.duration - 5.0
        smallest = np.linalg.eigvalsh(pseudo_inertias(logs["inertial_parameter_estimate"].reshape(-1, 10)))[:, 0]
        results[name] = {
            "rms_error_last_5s": float(np.sqrt(np.mean(error[last] ** 2))),
            "max_abs_torque": float(np.abs(logs["torque"]).max()),
            "min_pseudo_inertia_eigenvalue": float(smallest.min()),
            "final_link_masses": [float(m) for m in logs["inertial_parameter_estimate"][-1, ::10]],
        }
        curves[name] = (logs["t"], error)
        print(
            f"{name}: rms |x - x_d| over the last 5 s {results[name]['rms_error_last_5s']:.3g} m, "
            f"max |tau| {results[name]['max_abs_torque']:.3g} N m, smallest pseudo-inertia eigenvalue "
            f"{results[name]['min_pseudo_inertia_eigenvalue']:.3g}"
        )
    ratio = results["frozen"]["rms_error_last_5s"] / results["natural"]["rms_error_last_5s"]
    print(
        f"adaptation lowers the error {ratio:.3g}-fold (true link masses 0.5 kg each, final estimates {results['natural']['final_link_masses']})"
    )

    figure, axis = plt.subplots(figsize=(8, 4.5))
    for name, (t, error) in curves.items():
        axis.semilogy(t, np.maximum(error, 1e-12), label=name, linewidth=1)
    axis.axvline(3.0, color="k", linestyle=":", linewidth=0.8, label="adaptation starts")
    axis.set_title(
        f"Task-space Slotine-Li, natural rule, circle r = {arguments.radius:g} m, w = {arguments.angular_frequency:g} rad/s"
    )
    axis.set_xlabel("time [s]")
    axis.set_ylabel("task error ||x - x_d|| [m]")
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(arguments.out / "task_space_adaptive.png", dpi=110)
    plt.close(figure)
    payload = {
        "center": list(arguments.center),
        "radius": arguments.radius,
        "angular_frequency": arguments.angular_frequency,
        "duration": arguments.duration,
        **results,
    }
    (arguments.out / "results.json").write_text(json.dumps(payload, indent=2) + "\n")
    print(f"wrote {arguments.out / 'task_space_adaptive.png'} and results.json")


if __name__ == "__main__":
    main()
