"""Inertia-conditioning monitor: how ill-conditioned M(q) is, and how much an estimate of M_m helps."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from acpp_drake.dynamics import RigidBodyTerms


class InertiaConditioningMonitor(LeafSystem):
    """Reports the singular values and the 2-norm condition number of ``M(q)`` of ``plant``, and, with
    ``with_estimate``, the condition number and smallest eigenvalue of ``M(q) + diag(a_m_hat)``.

    ``plant`` is the model whose ``M`` is reported (for the ACPP paper's figs 5-6: the nominal, link-only
    model). Outputs are computed when evaluated (e.g. by a logger), with direct feedthrough.

    .. pydrake_system::

        name: InertiaConditioningMonitor
        input_ports:
        - estimated_state
        - actuator_inertia_estimate (with_estimate only)
        output_ports:
        - singular_values
        - condition_number
        - estimated_condition_number (with_estimate only)
        - estimated_min_eigenvalue (with_estimate only)

    ``singular_values`` are sorted in decreasing order. ``M + diag(a_m_hat)`` may be indefinite when an
    estimate is negative; its condition number is then still ``sigma_max / sigma_min`` and
    ``estimated_min_eigenvalue`` is negative.
    """

    def __init__(self, plant: MultibodyPlant, with_estimate: bool = True):
        super().__init__()
        self.set_name("inertia_conditioning_monitor")
        self._terms = RigidBodyTerms(plant)
        n = self._terms.num_velocities
        self._state = self.DeclareVectorInputPort("estimated_state", 2 * n)
        self.DeclareVectorOutputPort("singular_values", n, self._calc_singular_values)
        self.DeclareVectorOutputPort("condition_number", 1, self._calc_condition_number)
        if with_estimate:
            self._estimate = self.DeclareVectorInputPort("actuator_inertia_estimate", n)
            self.DeclareVectorOutputPort("estimated_condition_number", 1, self._calc_estimated_condition_number)
            self.DeclareVectorOutputPort("estimated_min_eigenvalue", 1, self._calc_estimated_min_eigenvalue)

    def _mass_matrix(self, context: Context) -> np.ndarray:
        self._terms.set_full_state(self._state.Eval(context))
        return self._terms.mass_matrix()

    def _estimated_mass_matrix(self, context: Context) -> np.ndarray:
        return self._mass_matrix(context) + np.diag(self._estimate.Eval(context))

    def _calc_singular_values(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(np.linalg.svd(self._mass_matrix(context), compute_uv=False))

    def _calc_condition_number(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector([np.linalg.cond(self._mass_matrix(context))])

    def _calc_estimated_condition_number(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector([np.linalg.cond(self._estimated_mass_matrix(context))])

    def _calc_estimated_min_eigenvalue(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector([np.linalg.eigvalsh(self._estimated_mass_matrix(context))[0]])
