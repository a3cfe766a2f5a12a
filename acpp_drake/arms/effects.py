"""Imperfections of a real arm, as options of the loop builders (all off by default, so the papers' results
stay): actuator effort limits, joint viscous damping in the true plant, and an imperfect measurement of the
state (encoder quantisation of q, white noise on q and v, a one-sample computation delay)."""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from acpp_drake import validation

__all__ = ["MeasuredState", "PlantEffects", "applied_effort_limits", "apply_damping", "saturated_samples"]

_NOISE_BLOCK = 1024  # MeasuredState draws its noise stream this many samples at a time, at least


@dataclass(frozen=True)
class PlantEffects:
    """What the true plant and its sensors do that the papers' ideal plant does not.

    - ``effort_limits``: True saturates each actuator at its model file's ``effort`` (Drake's
      ``Saturation`` between controller and plant), or give one limit per actuator [N m]; False applies no
      limit (the true plant itself never clamps: :func:`acpp_drake.arms.plants.add_true_plant`). Every loop logs
      the commanded ``torque`` and the ``applied_torque``, and counts in ``saturated_samples`` the samples
      at which the command exceeded the limits (the file's when none are applied).
    - ``damping``: one viscous coefficient per joint [N m s/rad], set in the true plant only (None keeps
      the model file's ``<dynamics damping>``; the shipped models have none). Drake fixes a joint's default
      damping at ``Finalize``, so it is a parameter of the plant's context that
      :func:`~acpp_drake.diagrams.simulate` sets; a loop's diagram simulated otherwise needs
      :func:`apply_damping` on its context.
    - ``position_noise``, ``velocity_noise``: standard deviations [rad, rad/s] of white Gaussian noise on the
      measured q and v, drawn per control sample ``k``: row ``k`` of the stream
      ``numpy.random.default_rng(seed).standard_normal((K, n_q + n_v))`` (drawn once, in blocks, whatever the
      order the samples are asked in), times the deviations: the same seed gives the same noise bit for bit,
      whatever else the diagram holds; 0 adds exactly nothing.
    - ``encoder_counts``: q is measured as ``round(q / d) d`` with ``d = 2 pi / encoder_counts``.
    - ``delay``: the controller receives the measurement of the previous sample (one period of computation
      delay); without it, the measurement of the current sample.

    Args:
        effort_limits: True (saturate each actuator at its model file's ``effort``), one limit per actuator
            [N m], or False (no limit; the default).
        damping: one viscous coefficient per joint [N m s/rad], set in the true plant only, or None (the model
            file's ``<dynamics damping>``).
        position_noise: the standard deviation of the noise on q [rad] (>= 0).
        velocity_noise: the standard deviation of the noise on v [rad/s] (>= 0).
        encoder_counts: counts per revolution of the quantisation of q, or None (none).
        delay: True: the controller receives the measurement of the previous sample (one period of
            computation delay); False (default): that of the current sample.
        seed: the noise's seed (an integer >= 0).

    The values are checked where a loop is built (:meth:`check`), not here.
    """

    effort_limits: bool | tuple[float, ...] = False
    damping: tuple[float, ...] | None = None
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    encoder_counts: int | None = None
    delay: bool = False
    seed: int = 0

    @property
    def measures(self) -> bool:
        """True when the controller does not see the plant's exact state."""
        return self.position_noise > 0 or self.velocity_noise > 0 or self.encoder_counts is not None or self.delay

    def check(self, plant_size: int, num_actuators: int) -> None:
        """Raises ``ValueError``/``TypeError`` naming the option for a bad value (``plant_size``: the number
        of generalized velocities).

        Args:
            plant_size: the number of generalized velocities (the size of ``damping``).
            num_actuators: the number of actuators (the size of the ``effort_limits`` values).

        Raises:
            ValueError: for limits that are not > 0 or of the wrong size, a negative or missized damping, a
                noise that is negative or not finite, ``encoder_counts`` not an integer >= 1, or a ``seed``
                not an integer >= 0.
            TypeError: for limits or damping that are not numeric, or a ``delay`` that is not a bool.
        """
        if not isinstance(self.effort_limits, bool):
            validation.positive_vector(self.effort_limits, num_actuators, "effort_limits")
        if self.damping is not None and np.any(validation.vector(self.damping, plant_size, "damping") < 0):
            raise ValueError(f"damping: every entry must be >= 0, got {list(self.damping)}")
        for name in ("position_noise", "velocity_noise"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real) or not np.isfinite(value) or value < 0:
                raise ValueError(f"{name}: must be a finite number >= 0, got {value!r}")
        if self.encoder_counts is not None and (
            isinstance(self.encoder_counts, bool)
            or not isinstance(self.encoder_counts, numbers.Integral)
            or self.encoder_counts < 1
        ):
            raise ValueError(f"encoder_counts: must be an integer >= 1 or None, got {self.encoder_counts!r}")
        if not isinstance(self.delay, bool):
            raise TypeError(f"delay: expected a bool, got {type(self.delay).__name__}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, numbers.Integral) or self.seed < 0:
            raise ValueError(f"seed: must be an integer >= 0, got {self.seed!r}")


def applied_effort_limits(rated: np.ndarray, effects: PlantEffects) -> np.ndarray:
    """The per-actuator limits of ``effects`` (actuator order): ``rated`` (the model file's, e.g.
    :func:`acpp_drake.arms.parsing.rated_effort_limits`) when True, else the given values.

    Args:
        rated: the model file's limits [N m], one per actuator.
        effects: the options, whose ``effort_limits`` is True or the values (not False).

    Returns:
        the limits [N m], one per actuator.

    Raises:
        ValueError: when True but ``rated`` is not finite and > 0 everywhere, or for given values that are not
            > 0 or of the wrong size.
        TypeError: for given values that are not numeric.
    """
    if effects.effort_limits is True:
        limits = np.asarray(rated, dtype=float)
        if not np.all(np.isfinite(limits)) or np.any(limits <= 0):
            raise ValueError(
                f"effort_limits: the model file gives no finite positive effort for every actuator, got {limits.tolist()}"
            )
        return limits
    return validation.positive_vector(effects.effort_limits, len(rated), "effort_limits")


def saturated_samples(torque: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """Per actuator, the number of samples (rows of ``torque``, what the law commanded) at which the torque
    exceeds its effort limit: where limits are applied, the samples the saturation clipped; where they are
    not, those a real arm would have clipped (the model file's limits; ``inf`` counts nothing).

    Args:
        torque: the commanded torques [N m], ``(samples, actuators)``.
        limits: the effort limits [N m], one per actuator.

    Returns:
        the count per actuator, an integer array.
    """
    return np.count_nonzero(np.abs(torque) > limits, axis=0)


def apply_damping(plant: MultibodyPlant, plant_context, damping) -> None:
    """Sets each one-velocity joint's viscous damping (a parameter of the plant's context; Drake fixes the
    default at ``Finalize``) from ``damping``, one value per generalized velocity.

    Args:
        plant: the finalized plant.
        plant_context: its context (changed in place).
        damping: the viscous coefficients [N m s/rad], one per generalized velocity.

    Raises:
        ValueError: for a ``damping`` of the wrong length or with a non-finite entry.
        TypeError: for a ``damping`` that is not numeric.
    """
    values = validation.vector(damping, plant.num_velocities(), "damping")
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_velocities() == 1:
            joint.SetDamping(plant_context, float(values[joint.velocity_start()]))


class MeasuredState(LeafSystem):
    """The state a controller measures: ``estimated_state`` = ``[quantise(q) + n_q; v + n_v]`` (options of
    :class:`PlantEffects`), the noise drawn for the control sample ``k = round(t / T)``.

    .. pydrake_system::

        name: MeasuredState
        input_ports:
        - state
        output_ports:
        - estimated_state

    Without ``delay`` the output is computed from the current state (direct feedthrough), so the controller
    sampling it at ``t_k`` sees the measurement of ``t_k``. With ``delay`` the measurement is stored by a
    periodic update at ``t_k`` and the output is the stored one: at ``t_k`` the controller sees that of
    ``t_k-1`` (the exact state before ``t_0``).

    Args:
        num_positions: the size of ``q``.
        num_velocities: the size of ``v``.
        period: the control period ``T`` [s] (the noise's sample index and the delay's update).
        effects: the measurement options (noise, quantisation, delay, seed).

    Raises:
        TypeError: if ``period`` is not a real number.
        ValueError: if ``period`` is not > 0.
    """

    def __init__(self, num_positions: int, num_velocities: int, period: float, effects: PlantEffects):
        super().__init__()
        self.set_name("measured_state")
        self._n, self._period, self._effects = num_positions, validation.positive_scalar(period, "period"), effects
        size = num_positions + num_velocities
        self._sigma = np.concatenate(
            [np.full(num_positions, effects.position_noise), np.full(num_velocities, effects.velocity_noise)]
        )
        self._resolution = None if effects.encoder_counts is None else 2 * np.pi / effects.encoder_counts
        self._noisy = bool(np.any(self._sigma > 0))
        self._generator = np.random.default_rng(effects.seed)
        self._drawn = np.empty((0, size))  # the noise of samples 0, 1, ... drawn so far, unscaled
        self._state = self.DeclareVectorInputPort("state", size)
        if effects.delay:
            self._stored = self.DeclareDiscreteState(size)
            self.DeclareStateOutputPort("estimated_state", self._stored)
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._store)
            self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        else:
            self.DeclareVectorOutputPort("estimated_state", size, self._output)

    def measure(self, x: np.ndarray, time: float) -> np.ndarray:
        """The measurement of the exact state ``x`` at ``time``.

        Args:
            x: the exact state ``[q; v]``.
            time: the time [s], >= 0 (its control sample ``round(time / T)`` selects the noise's row).

        Returns:
            the measured state, a new array.

        Raises:
            ValueError: with noise, for a ``time`` before the first sample.
        """
        measured = np.array(x, dtype=float)
        if self._resolution is not None:
            measured[: self._n] = np.round(measured[: self._n] / self._resolution) * self._resolution
        if self._noisy:
            sample = int(round(time / self._period))
            if sample < 0:
                raise ValueError(f"time: the noise is drawn for samples from t = 0 on, got {time}")
            measured += self._sigma * self._noise(sample)
        return measured

    def _noise(self, sample: int) -> np.ndarray:
        """Row ``sample`` of the seeded stream (class docstring), drawing the stream up to it (doubling)."""
        drawn = len(self._drawn)
        if sample >= drawn:
            more = self._generator.standard_normal(
                (max(sample + 1, 2 * drawn, _NOISE_BLOCK) - drawn, self._drawn.shape[1])
            )
            self._drawn = np.concatenate([self._drawn, more])
        return self._drawn[sample]

    def _output(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.measure(self._state.Eval(context), context.get_time()))

    def _store(self, context: Context, discrete_state) -> None:
        discrete_state.set_value(self._stored, self.measure(self._state.Eval(context), context.get_time()))

    def _initialize(self, context: Context, discrete_state) -> None:
        discrete_state.set_value(self._stored, self._state.Eval(context))
