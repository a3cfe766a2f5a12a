"""ACPP on your own arm: adaptive actuator-inertia control of a URDF robot tracking a moving trajectory.

What it shows:

- loading your own URDF (here ``examples/models/my_arm.urdf``, a spatial 3-joint arm) twice: as the
  *true* plant the simulator integrates (links + the reflected rotor inertia ``rotor_inertia *
  gear_ratio^2`` that the file declares) and as the controller's link-only *control* plant;
- the ACPP law (``AdaptiveActuatorInertiaController``, ``projection="positive"``) estimating the missing
  reflected inertia while tracking a moving ``q_d(t)``, a ``pydrake.trajectories.PiecewisePolynomial``
  (a cubic spline through samples of one sinusoid per joint);
- ``build_joint_space_loop`` + ``simulate`` doing the wiring, logging and integration;
- because the trajectory keeps every joint accelerating, the estimate converges to the file's true
  reflected inertia (under set-point regulation it need not; see ``examples/tutorial.ipynb``).

Run it from the repository root (about 2 s):

    python examples/acpp_own_arm.py [--model FILE] [--out DIR] [--duration SECONDS]

Writes to ``--out`` (default ``out/examples/acpp_own_arm``): ``acpp_own_arm.png`` (joint errors and
estimates) and ``results.json`` (final error, final estimate, true reflected inertia).
To use your own robot, give ``--model`` (a URDF/SDFormat file or a YAML arm spec, see
``acpp_drake.arms.plants.load_arm``): the trajectory is then derived from it (:func:`derived_motion`: the centre
of each joint's range, amplitudes a tenth of the range, one frequency per joint), or adapt ``Q_CENTER``,
``AMPLITUDE``, ``FREQUENCY`` for the shipped file.
"""

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: write PNG files, never open a window
import matplotlib.pyplot as plt
import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from acpp_drake import arms, diagrams
from acpp_drake.arms import setups
from acpp_drake.controllers import AdaptiveActuatorInertiaController

MODEL = Path(__file__).resolve().parent / "models" / "my_arm.urdf"

# q_d(t) = Q_CENTER + AMPLITUDE * sin(FREQUENCY * t), joint by joint [rad, rad, rad/s]. Different
# frequencies keep every joint accelerating, which is what lets the estimate identify M_m.
Q_CENTER = np.array([0.0, 0.4, -0.8])
AMPLITUDE = np.array([0.8, 0.5, 0.6])
FREQUENCY = np.array([0.8, 1.1, 1.5])


def derived_motion(model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(centre, amplitude, frequency)`` for any arm: the joint ranges' centres, a tenth of each range
    (:func:`acpp_drake.arms.setups.joint_ranges`: ``[-pi, pi]`` where unlimited), ``0.8 (1 + 0.35 j)`` rad/s."""
    lower, upper = setups.joint_ranges(model)
    return (lower + upper) / 2, 0.1 * (upper - lower), 0.8 * (1.0 + 0.35 * np.arange(lower.size))


def moving_trajectory(
    duration: float, center=Q_CENTER, amplitude=AMPLITUDE, frequency=FREQUENCY
) -> PiecewisePolynomial:
    """A cubic spline through samples of the sinusoids every 0.1 s, with their exact end velocities.

    Its second derivative is continuous, so the desired acceleration the controller gets (Drake's
    ``TrajectorySource`` differentiates the spline) has no jumps.
    """
    breaks = np.arange(0.0, duration + 0.1 + 1e-9, 0.1)  # one knot past the end of the run
    samples = center[:, None] + amplitude[:, None] * np.sin(np.outer(frequency, breaks))
    velocity = amplitude * frequency * np.cos(frequency * breaks[[0, -1]][:, None])  # 2 x n
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        breaks, samples, velocity[0].reshape(-1, 1), velocity[1].reshape(-1, 1)
    )


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--model",
        type=Path,
        default=MODEL,
        help="your arm: a URDF/SDFormat file or a YAML arm spec (default: my_arm.urdf)",
    )
    parser.add_argument("--out", type=Path, default=Path("out/examples/acpp_own_arm"), help="output folder")
    parser.add_argument("--duration", type=float, default=20.0, help="simulated time [s] (default 20)")
    arguments = parser.parse_args(argv)
    arguments.out.mkdir(parents=True, exist_ok=True)
    model = arguments.model
    center, amplitude, frequency = (Q_CENTER, AMPLITUDE, FREQUENCY) if model == MODEL else derived_motion(model)

    # The controller's model: the same links, reflected rotor inertia set to zero. The controller keeps a
    # reference to this plant, so it lives as long as the controller does.
    control_plant = arms.make_control_plant(model)
    n = control_plant.num_velocities()
    controller = AdaptiveActuatorInertiaController(
        control_plant,
        kp=25.0,  # K_p [N m / rad]
        kv=10.0,  # K_v [N m s / rad]
        alpha=2.0,  # sliding-surface slope [1/s]
        adaptation_gain=10.0,  # L_m
        initial_estimate=np.full(n, 0.05),  # a_hat[0] [kg m^2], deliberately far below the truth
        period=0.01,  # T [s]: the law runs at 100 Hz, its torque is held in between
        projection="positive",  # ACPP: an estimate at or below beta is not pushed further down
        beta=0.01,
    )

    trajectory = moving_trajectory(arguments.duration, center, amplitude, frequency)
    # The true plant comes from the same file, with its <transmission> rotor inertias and gear ratios.
    loop = diagrams.build_joint_space_loop(controller, trajectory, model=model)
    # Start on the trajectory at rest (q_d(0) = Q_CENTER, but qdot_d(0) != 0: a small initial transient).
    logs = diagrams.simulate(loop, center, arguments.duration)

    t = logs["t"]
    q_d = trajectory.vector_values(t).T  # samples x n
    error = logs["q"] - q_d
    error_norm = np.linalg.norm(error, axis=1)
    estimate = logs["estimate"][-1]
    true_inertia = arms.true_reflected_inertia(model)  # rotor_inertia * gear_ratio^2 from the file

    print(f"model: {Path(model).name}, {n} joints, T = {controller.period:g} s, {arguments.duration:g} s simulated")
    print(f"max |q - q_d| after the first 2 s: {error_norm[t >= min(2.0, t[-1] / 2)].max():.3g} rad")
    print(f"final |q - q_d|: {error_norm[-1]:.3g} rad")
    print("joint   true eta r^2 [kg m^2]   final estimate [kg m^2]")
    for joint in range(n):
        print(f"  {joint + 1}     {true_inertia[joint]:10.4f}              {estimate[joint]:10.4f}")

    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    for joint in range(n):
        axes[0].semilogy(
            t[1:], np.abs(error[1:, joint]), linewidth=0.8, alpha=0.8, label=f"|q - q_d|, joint {joint + 1}"
        )
    axes[0].semilogy(t[1:], error_norm[1:], "k", linewidth=1.5, label="||q - q_d||")
    axes[0].set_title("tracking error (zero at t = 0, not drawn)")
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("joint error [rad]")
    axes[0].set_ylim(1e-6, 1e-1)
    axes[0].grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=8)
    for joint in range(n):
        (line,) = axes[1].plot(t, logs["estimate"][:, joint], label=f"a_hat, joint {joint + 1}")
        axes[1].axhline(
            true_inertia[joint],
            color=line.get_color(),
            linestyle="--",
            linewidth=1,
            label=f"true eta r^2, joint {joint + 1}",
        )
    axes[1].axhline(controller.beta, color="k", linestyle=":", linewidth=1, label=f"beta = {controller.beta:g}")
    axes[1].set_title("ACPP estimate of the reflected rotor inertia")
    axes[1].set_xlabel("time [s]")
    axes[1].set_ylabel("reflected inertia [kg m^2]")
    axes[1].grid(alpha=0.3)
    axes[1].legend(fontsize=7, ncol=2)
    figure.tight_layout()
    figure.savefig(arguments.out / "acpp_own_arm.png", dpi=110)
    plt.close(figure)

    results = {
        "final_error_norm": float(error_norm[-1]),
        "max_error_norm": float(error_norm.max()),
        "final_estimate": estimate.tolist(),
        "true_reflected_inertia": true_inertia.tolist(),
        "duration": float(t[-1]),
    }
    (arguments.out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {arguments.out / 'acpp_own_arm.png'} and results.json")


if __name__ == "__main__":
    main()
