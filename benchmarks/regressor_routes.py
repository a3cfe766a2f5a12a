"""The two routes to a fast Slotine-Li regressor, measured on the same inputs: Pinocchio's
``computeJointTorqueRegressor`` (three calls, polarised as in :mod:`acpp_drake.adaptation`) against
acpp_drake's compiled backend (:mod:`acpp_drake.adaptation`) and Drake's path, on the LBR4+.

    pip install pin   # not a dependency of the project: only this comparison needs it
    python benchmarks/regressor_routes.py

It first checks that the routes agree (``Y pi``, Pinocchio's parameters of its joint bodies against the
plant's), then prints the best of 5 batches of each [us per call]. Not a test: it asserts nothing.
"""

import sys
import time

import numpy as np

from acpp_drake import adaptation, arms

try:
    import pinocchio as pin
except ImportError:
    sys.exit("regressor_routes.py: Pinocchio is not installed (pip install pin)")


def main() -> None:
    model = pin.buildModelFromUrdf(str(arms.model_file("lbr4p")))
    data = model.createData()
    samples = 500
    inputs = np.random.default_rng(0).uniform(-1, 1, (samples, 4, 7))  # q, v, qdot_r, qddot_r
    zero = np.zeros(7)

    def pinocchio_regressor(q, v, w, a):
        plus, minus = 0.5 * (v + w), 0.5 * (v - w)
        Y = pin.computeJointTorqueRegressor(model, data, q, plus, a).copy()
        Y -= pin.computeJointTorqueRegressor(model, data, q, minus, zero)
        Y += pin.computeJointTorqueRegressor(model, data, q, zero, zero)
        return Y

    fast = adaptation.InertialRegressor(arms.make_control_plant("lbr4p"), backend="numba")
    drake = adaptation.InertialRegressor(arms.make_control_plant("lbr4p"), backend="drake")
    pin_pi = np.concatenate([model.inertias[j].toDynamicParameters() for j in range(1, model.njoints)])
    q, v, w, a = inputs[0]
    tau = drake.regressor(q, v, w, a) @ drake.parameters()
    print(
        f"Y pi, Pinocchio against Drake's path: {np.abs(pinocchio_regressor(q, v, w, a) @ pin_pi - tau).max() / np.abs(tau).max():.1e} (relative)"
    )
    routes = {
        "Pinocchio, 3 x computeJointTorqueRegressor (Y formed)": lambda i: pinocchio_regressor(*inputs[i]),
        "acpp_drake numba, regressor (Y formed)": lambda i: fast.regressor(*inputs[i]),
        "acpp_drake numba, wrench maps (what the laws use)": lambda i: fast.wrench_maps_at(
            np.concatenate(inputs[i, :2]), inputs[i, 2], inputs[i, 3]
        ),
        "acpp_drake drake, wrench maps": lambda i: drake.wrench_maps_at(
            np.concatenate(inputs[i, :2]), inputs[i, 2], inputs[i, 3]
        ),
    }
    for name, route in routes.items():
        route(0)
        best = []
        for _ in range(5):
            start = time.perf_counter()
            for i in range(samples):
                route(i)
            best.append((time.perf_counter() - start) / samples * 1e6)
        print(f"{name}: {min(best):.1f} us")


if __name__ == "__main__":
    main()
