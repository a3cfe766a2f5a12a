"""The rigid-body terms M(q), C(q, v) w and g(q) of a control plant, evaluated in one reused context.

Drake gives ``CalcBiasTerm`` = ``C(q, v) v`` only. The adaptive law needs ``C(q, qdot) qdot_r`` with the
Christoffel-form ``C`` (the one for which ``Mdot - 2C`` is skew, as the Lyapunov proof needs). Because
``C(q, v) v`` is a quadratic form in ``v`` whose Christoffel symbols are symmetric, polarisation recovers
it exactly (ERRATA A2):

    C(q, v) w = [h(v + w) - h(v - w)] / 4,        h(v) = C(q, v) v.

Since ``h`` is quadratic, ``h(u / 2) = h(u) / 4``, and the mass-matrix product is folded into the same two
inverse-dynamics calls (no O(n^2) mass matrix):

    ID(a, (v + w) / 2) - ID(0, (v - w) / 2) = M(q) a + C(q, v) w,      ID(a, v) = M(q) a + C(q, v) v.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces

from acpp_drake import validation

__all__ = ["RigidBodyTerms"]


class RigidBodyTerms:
    """Evaluates the dynamics terms of a finalized, fully actuated ``plant`` at a state set by ``set_state``.

    The plant is kept referenced for this object's lifetime and one context is created here, once.

    Args:
        plant: the finalized, fully actuated MultibodyPlant (with as many positions as velocities).

    Raises:
        TypeError: if ``plant`` is not a MultibodyPlant.
        ValueError: if it is not finalized, not fully actuated or has more positions than velocities (the
            message names ``control_plant``).
    """

    def __init__(self, plant: MultibodyPlant):
        self.actuation_from_generalized = validation.fully_actuated_plant(plant, "control_plant")
        self.plant = plant
        self.num_velocities = plant.num_velocities()
        self._context = plant.CreateDefaultContext()
        self._no_forces = MultibodyForces(plant)
        self._zero = np.zeros(self.num_velocities)

    @property
    def context(self):
        """The model's own context, holding the state of the last ``set_state``."""
        return self._context

    def set_state(self, q: np.ndarray, v: np.ndarray) -> None:
        """Writes ``[q; v]`` into the context (one call).

        Args:
            q: the positions, ``(n,)``.
            v: the velocities, ``(n,)``.
        """
        self.plant.SetPositionsAndVelocities(self._context, np.concatenate([q, v]))

    def mass_matrix(self) -> np.ndarray:
        return self.plant.CalcMassMatrix(self._context)

    def gravity(self) -> np.ndarray:
        """``g(q)`` in the paper's sign convention (``M qddot + C qdot + g = tau``)."""
        return -self.plant.CalcGravityGeneralizedForces(self._context)

    def inverse_dynamics(self, vdot: np.ndarray) -> np.ndarray:
        """``M(q) vdot + C(q, v) v + g(q)`` at the current state.

        Args:
            vdot: the generalized accelerations, ``(n,)``.

        Returns:
            the generalized forces, ``(n,)``.
        """
        return self.plant.CalcInverseDynamics(self._context, vdot, self._no_forces) + self.gravity()

    def set_full_state(self, x: np.ndarray) -> None:
        """Writes ``x = [q; v]`` into the context (one call).

        Args:
            x: the state ``[q; v]``, ``(2 n,)``.
        """
        self.plant.SetPositionsAndVelocities(self._context, x)

    def passivity_terms(self, x: np.ndarray, a: np.ndarray, w: np.ndarray) -> np.ndarray:
        """``M(q) a + C(q, v) w + g(q)`` at the state ``x = [q; v]`` (:meth:`polarised_terms` does the work).

        The context is left at ``(q, (v - w) / 2)``, so call :meth:`set_state` before the other methods.

        Args:
            x: the state ``[q; v]``, ``(2 n,)``.
            a: the acceleration that multiplies ``M(q)``, ``(n,)`` (the adaptive law's ``qddot_r``).
            w: the velocity that ``C(q, v)`` multiplies, ``(n,)`` (the adaptive law's ``qdot_r``).

        Returns:
            the generalized forces, ``(n,)``.
        """
        n = self.num_velocities
        v = x[n:]
        return self.polarised_terms(np.concatenate([x[:n], 0.5 * (v + w)]), a, 0.5 * (v - w))

    def polarised_terms(self, mean_state: np.ndarray, a: np.ndarray, half_difference: np.ndarray) -> np.ndarray:
        """``M(q) a + C(q, v) w + g(q)`` from ``mean_state = [q; (v + w) / 2]`` and ``half_difference =
        (v - w) / 2`` (state, acceleration, velocity: the order of :meth:`passivity_terms`), in five Drake
        calls (module docstring); a law that forms those vectors in one product with its inputs calls this
        directly. The context is left at ``(q, (v - w) / 2)``.

        Args:
            mean_state: ``[q; (v + w) / 2]``, ``(2 n,)``.
            a: the acceleration that multiplies ``M(q)``, ``(n,)``.
            half_difference: ``(v - w) / 2``, ``(n,)``.

        Returns:
            the generalized forces, ``(n,)``.
        """
        plant, context = self.plant, self._context
        plant.SetPositionsAndVelocities(context, mean_state)
        terms = plant.CalcInverseDynamics(context, a, self._no_forces)
        plant.SetVelocities(context, half_difference)
        terms -= plant.CalcInverseDynamics(context, self._zero, self._no_forces)
        terms -= plant.CalcGravityGeneralizedForces(context)
        return terms
