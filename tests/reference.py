"""Independent reference math for the tests: the Christoffel-form C from finite differences of M."""

import numpy as np

ROOT_ARM3 = __import__("pathlib").Path(__file__).resolve().parent / "data" / "arm3_spatial.urdf"


def mass_matrix(plant, context, q):
    plant.SetPositions(context, q)
    return plant.CalcMassMatrix(context)


def mass_matrix_partials(plant, q, step=1e-6):
    """dM/dq_k for every k by central differences: array [k, i, j]."""
    context = plant.CreateDefaultContext()
    n = len(q)
    partials = np.empty((n, n, n))
    for k in range(n):
        dq = np.zeros(n)
        dq[k] = step
        partials[k] = (mass_matrix(plant, context, q + dq) - mass_matrix(plant, context, q - dq)) / (2 * step)
    return partials


def christoffel_matrix(plant, q, v):
    """C(q, v) with c_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2, C_ij = sum_k c_ijk v_k."""
    d = mass_matrix_partials(plant, q)  # d[k, i, j] = dM_ij / dq_k
    c = 0.5 * (np.einsum("kij->ijk", d) + np.einsum("jik->ijk", d) - np.einsum("ijk->ijk", d))
    return np.einsum("ijk,k->ij", c, v)


def gravity(plant, q):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return -plant.CalcGravityGeneralizedForces(context)
