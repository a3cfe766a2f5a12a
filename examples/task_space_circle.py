"""Khatib's operational-space law on the planar 3-link arm, tracking a circle of your choice.

What it shows:

- a task-space controller (``acpp_drake.controllers.OperationalSpaceController``, Khatib's law) whose
  task is the (x, y) position of the frame ``planar3_tip`` (task rows 0 and 1 of its world position);
- a desired circle from ``acpp_drake.trajectories.CircleTaskTrajectory`` (x_d, xdot_d, xddot_d from
  Drake ``Sine`` systems), wired by ``acpp_drake.diagrams.build_operational_space_loop``;
- model error: the same law with the exact model and with a deliberately wrong one
  (``make_control_plant("planar3", mass_scale=..., inertia_scale=...)``); the exact model closes the
  task error dynamics exactly (the error only has the sampling floor of T = 1 ms left), the wrong one
  leaves a persistent error;
- the tip path, from the logged joint angles through Drake's forward kinematics.

The redundant third degree of freedom gets no null-space torque here (``nullspace_torque=None``), so the
self-motion is left to itself; ``experiments/aosc_planar3.py`` drives it with the AOSC paper's
sinusoidal torque (``acpp_drake.trajectories.SinusoidalTorque``). Nothing damps the self-motion, so a
circle far from where the tip starts makes a large transient that leaves the joints spinning in the null
space (the printed max |qdot| tells), and at T = 1 ms even the exact model then loses the circle (try
``--center 1.5 -1.5 --radius 0.5``). Circles near the start, like the default, stay clean.

Run it from the repository root (about 6 s):

    python examples/task_space_circle.py [--center X Y] [--radius R] [--angular-frequency W]
                                         [--duration SECONDS] [--out DIR]

The arm's links are 1 m each, its base at the origin, and it starts at q0 = (pi/4, pi/4, pi/4) with the
tip at (0, 2.41) m; the circle must lie between 0.2 m and 2.8 m from the base. Writes to ``--out``
(default ``out/examples/task_space_circle``): ``task_space_circle.png`` and ``results.json``.
"""

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: write PNG files, never open a window
import matplotlib.pyplot as plt
import numpy as np

from acpp_drake import arms, diagrams
from acpp_drake.controllers import OperationalSpaceController
from acpp_drake.trajectories import CircleTaskTrajectory

MODEL = "planar3"
FRAME = "planar3_tip"  # the task point, a frame of the URDF
TASK_ROWS = (0, 1)  # x = (world x, world y) of that frame's origin
Q0 = np.full(3, np.pi / 4)  # the AOSC paper's initial configuration [rad]
REACH = (0.2, 2.8)  # [m] the circle must stay inside this annulus (full reach is 3 m: a singularity)


def parse(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--center",
        type=float,
        nargs=2,
        default=[0.3, 2.0],
        metavar=("X", "Y"),
        help="circle centre [m] (default 0.3 2.0)",
    )
    parser.add_argument("--radius", type=float, default=0.3, help="circle radius [m] (default 0.3)")
    parser.add_argument("--angular-frequency", type=float, default=0.5, help="[rad/s] (default 0.5)")
    parser.add_argument("--duration", type=float, default=20.0, help="simulated time [s] (default 20)")
    parser.add_argument("--mass-scale", type=float, default=1.5, help="wrong model: link masses x this")
    parser.add_argument("--inertia-scale", type=float, default=0.5, help="wrong model: link inertias x this")
    parser.add_argument("--out", type=Path, default=Path("out/examples/task_space_circle"), help="output folder")
    arguments = parser.parse_args(argv)
    distance = np.linalg.norm(arguments.center)
    if not arguments.radius > 0 or distance - arguments.radius < REACH[0] or distance + arguments.radius > REACH[1]:
        parser.error(f"the circle must lie between {REACH[0]} m and {REACH[1]} m from the base at (0, 0)")
    if not arguments.angular_frequency > 0:
        parser.error("--angular-frequency must be > 0")
    return arguments


def run(control_plant, arguments) -> dict[str, np.ndarray]:
    """One closed loop of Khatib's law with ``control_plant`` as its model; returns the logs."""
    controller = OperationalSpaceController(
        control_plant,  # the controller keeps a reference: the plant lives as long as it does
        frame=FRAME,
        task_rows=TASK_ROWS,
        kz=2.0,  # K_z [1/s]: z' = nu - K_z z
        knu=4.0,  # K_nu [1/s]: nu' = -K_nu nu - z   (the AOSC paper's gains)
        period=1e-3,  # T [s]
    )
    circle = CircleTaskTrajectory(arguments.center, arguments.radius, arguments.angular_frequency)
    loop = diagrams.build_operational_space_loop(controller, circle, None, model=MODEL)
    return diagrams.simulate(loop, Q0, arguments.duration)


def tip_positions(q: np.ndarray) -> np.ndarray:
    """World (x, y) of the task frame for each row of joint angles ``q``, by Drake's kinematics."""
    plant = arms.make_true_plant(MODEL)
    context = plant.CreateDefaultContext()
    frame = plant.GetFrameByName(FRAME)
    points = []
    for angles in q:
        plant.SetPositions(context, angles)
        points.append(plant.CalcPointsPositions(context, frame, np.zeros(3), plant.world_frame())[list(TASK_ROWS), 0])
    return np.array(points)


def summary(logs, settle_from: float) -> dict:
    # task_error = [z; nu] as computed at the last update (sample 0: at the initial state).
    t, z = logs["t"], logs["task_error"][:, : len(TASK_ROWS)]
    z_norm = np.linalg.norm(z, axis=1)
    late = t >= settle_from
    return {
        "t": t,
        "z_norm": z_norm,
        "numbers": {
            "initial_error_norm": float(z_norm[0]),
            "final_error_norm": float(z_norm[-1]),
            "max_error_norm_after_settling": float(z_norm[late].max()),
            "rms_error_after_settling": float(np.sqrt(np.mean(z_norm[late] ** 2))),
            "max_abs_torque": float(np.abs(logs["torque"]).max()),
            "max_abs_joint_speed": float(np.abs(logs["v"]).max()),
        },
    }


def main(argv=None) -> None:
    arguments = parse(argv)
    arguments.out.mkdir(parents=True, exist_ok=True)
    wrong_label = f"wrong model (masses x{arguments.mass_scale:g}, inertias x{arguments.inertia_scale:g})"
    labels = {"exact": "exact model", "wrong": wrong_label}
    plants = {
        "exact": arms.make_control_plant(MODEL),
        "wrong": arms.make_control_plant(MODEL, mass_scale=arguments.mass_scale, inertia_scale=arguments.inertia_scale),
    }
    settle_from = arguments.duration / 2  # the metrics use the second half of the run
    results, curves, paths = {}, {}, {}
    for key, plant in plants.items():
        logs = run(plant, arguments)
        curves[key] = summary(logs, settle_from)
        results[key] = curves[key]["numbers"]
        paths[key] = tip_positions(logs["q"])
        print(
            f"{labels[key]}: |z| {results[key]['initial_error_norm']:.3g} m at the start, max "
            f"{results[key]['max_error_norm_after_settling']:.3g} m after {settle_from:g} s, "
            f"final {results[key]['final_error_norm']:.3g} m; max |qdot| {results[key]['max_abs_joint_speed']:.3g} rad/s"
        )
    desired = logs["desired_task_trajectory"][:, : len(TASK_ROWS)]  # the same circle in both runs
    ratio = results["wrong"]["max_error_norm_after_settling"] / results["exact"]["max_error_norm_after_settling"]
    print(f"the wrong model's error is {ratio:.3g} x the exact model's (max |z| after {settle_from:g} s)")

    figure, axes = plt.subplots(1, 2, figsize=(11, 4.5), gridspec_kw={"width_ratios": [1, 1.4]})
    axes[0].plot(desired[:, 0], desired[:, 1], "k", linewidth=3, alpha=0.3, label="desired circle x_d(t)")
    for key, path in paths.items():
        axes[0].plot(path[:, 0], path[:, 1], linewidth=1, label=f"tip, {key} model")
    axes[0].plot(*paths["exact"][0], "ko", markersize=4, label="tip at t = 0")
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].set_title("task-space path")
    axes[0].set_xlabel("x [m]")
    axes[0].set_ylabel("y [m]")
    axes[0].grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    for key, curve in curves.items():
        axes[1].semilogy(curve["t"], curve["z_norm"], label=labels[key])
    axes[1].set_title(
        f"Khatib's law, T = 1 ms, circle r = {arguments.radius:g} m, w = {arguments.angular_frequency:g} rad/s"
    )
    axes[1].set_xlabel("time [s]")
    axes[1].set_ylabel("task error ||x - x_d|| [m]")
    axes[1].grid(alpha=0.3, which="both")
    axes[1].legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(arguments.out / "task_space_circle.png", dpi=110)
    plt.close(figure)

    payload = {
        "center": list(arguments.center),
        "radius": arguments.radius,
        "angular_frequency": arguments.angular_frequency,
        "duration": arguments.duration,
        "mass_scale": arguments.mass_scale,
        "inertia_scale": arguments.inertia_scale,
        **results,
    }
    (arguments.out / "results.json").write_text(json.dumps(payload, indent=2) + "\n")
    print(f"wrote {arguments.out / 'task_space_circle.png'} and results.json")


if __name__ == "__main__":
    main()
