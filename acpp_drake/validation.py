"""Argument checks shared by the library's constructors.

Every check raises a ``TypeError`` (wrong kind of value) or a ``ValueError`` (wrong value) whose message
starts with the parameter's name, so that a bad gain is reported when the system is built, not as a NaN
many samples later.
"""

from __future__ import annotations

import numbers
import warnings

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

__all__ = [
    "finalized_plant",
    "fully_actuated_plant",
    "gain_matrix",
    "nonnegative_scalar",
    "positive_scalar",
    "positive_vector",
    "renamed_argument",
    "vector",
]


def _as_float_array(value, name: str) -> np.ndarray:
    if isinstance(value, (str, bytes)) or value is None:
        raise TypeError(f"{name}: expected a number or an array of numbers, got {type(value).__name__}")
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name}: expected a number or an array of numbers ({error})") from None
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: every entry must be finite, got {array.tolist()}")
    return array


def positive_scalar(value, name: str) -> float:
    """Returns ``value`` as a float after checking that it is a finite number > 0.

    Args:
        value: the number to check.
        name: the parameter's name, the start of the error message.

    Returns:
        ``value`` as a float.

    Raises:
        TypeError: if ``value`` is not a real number (a bool is not).
        ValueError: if ``value`` is not finite or not > 0.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected a real number, got {type(value).__name__}")
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name}: must be finite and > 0, got {value}")
    return value


def nonnegative_scalar(value, name: str) -> float:
    """Returns ``value`` as a float after checking that it is a finite number >= 0.

    Args:
        value: the number to check.
        name: the parameter's name, the start of the error message.

    Returns:
        ``value`` as a float.

    Raises:
        TypeError: if ``value`` is not a real number (a bool is not).
        ValueError: if ``value`` is not finite or is negative.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected a real number, got {type(value).__name__}")
    value = float(value)
    if not np.isfinite(value) or value < 0.0:
        raise ValueError(f"{name}: must be finite and >= 0, got {value}")
    return value


def vector(value, size: int, name: str) -> np.ndarray:
    """Returns ``value`` as a finite float vector of length ``size`` (a scalar is broadcast).

    Args:
        value: a number or an array-like of numbers.
        size: the expected length.
        name: the parameter's name, the start of the error message.

    Returns:
        a new float array of shape ``(size,)``.

    Raises:
        TypeError: if ``value`` is None, a string or not convertible to floats.
        ValueError: if an entry is not finite, or ``value`` is neither a scalar nor of shape ``(size,)``.
    """
    array = _as_float_array(value, name)
    if array.ndim == 0:
        return np.full(size, float(array))
    if array.shape != (size,):
        raise ValueError(f"{name}: expected a scalar or a vector of length {size}, got shape {array.shape}")
    return array.copy()


def positive_vector(value, size: int, name: str) -> np.ndarray:
    """Like :func:`vector`, and every entry must be > 0.

    Args:
        value: a number or an array-like of numbers.
        size: the expected length.
        name: the parameter's name, the start of the error message.

    Returns:
        a new float array of shape ``(size,)``.

    Raises:
        TypeError: as :func:`vector`.
        ValueError: as :func:`vector`, or if an entry is not > 0.
    """
    array = vector(value, size, name)
    if np.any(array <= 0.0):
        raise ValueError(f"{name}: every entry must be > 0, got {array.tolist()}")
    return array


def gain_matrix(value, size: int, name: str) -> np.ndarray:
    """Returns a symmetric positive-definite ``size`` x ``size`` gain matrix.

    Accepts a positive scalar (times the identity), a vector of positive diagonal entries, or a full
    matrix, which must be symmetric (to 1e-12 relative) and positive definite.

    Args:
        value: a scalar, a vector of length ``size`` or a ``(size, size)`` matrix.
        size: the matrix's dimension.
        name: the parameter's name, the start of the error message.

    Returns:
        a new ``(size, size)`` float array.

    Raises:
        TypeError: if ``value`` is not a number or an array of numbers.
        ValueError: if an entry is not finite or not > 0 (scalar, vector), the shape is wrong, or the
            matrix is not symmetric or not positive definite.
    """
    array = _as_float_array(value, name)
    if array.ndim < 2:
        return np.diag(positive_vector(array, size, name))
    if array.shape != (size, size):
        raise ValueError(f"{name}: expected a {size}x{size} matrix, got shape {array.shape}")
    scale = max(1.0, float(np.abs(array).max()))
    if np.abs(array - array.T).max() > 1e-12 * scale:
        raise ValueError(f"{name}: the gain matrix must be symmetric")
    eigenvalues = np.linalg.eigvalsh(array)
    if eigenvalues[0] <= 0.0:
        raise ValueError(f"{name}: the gain matrix must be positive definite (min eigenvalue {eigenvalues[0]:.3g})")
    return array.copy()


def finalized_plant(plant, name: str = "plant") -> MultibodyPlant:
    """Checks that ``plant`` is a finalized MultibodyPlant with q and v of equal, non-zero size.

    Args:
        plant: the plant to check.
        name: the parameter's name, the start of the error message.

    Returns:
        ``plant`` itself.

    Raises:
        TypeError: if ``plant`` is not a MultibodyPlant.
        ValueError: if it is not finalized, has fewer or more positions than velocities (a quaternion
            floating base), or has no degrees of freedom.
    """
    if not isinstance(plant, MultibodyPlant):
        raise TypeError(f"{name}: expected a pydrake MultibodyPlant, got {type(plant).__name__}")
    if not plant.is_finalized():
        raise ValueError(f"{name}: the MultibodyPlant must be finalized (call Finalize() first)")
    if plant.num_positions() != plant.num_velocities():
        raise ValueError(f"{name}: needs as many positions as velocities (no quaternion floating bases)")
    if plant.num_velocities() == 0:
        raise ValueError(f"{name}: the plant has no degrees of freedom")
    return plant


def fully_actuated_plant(plant, name: str = "plant") -> np.ndarray:
    """Checks that ``plant`` is a finalized (:func:`finalized_plant`), fully actuated MultibodyPlant.

    Returns the transpose of the actuation matrix B (a permutation), which maps generalized forces to
    the plant's actuation vector.

    Args:
        plant: the plant to check.
        name: the parameter's name, the start of the error message.

    Returns:
        ``B^T``, ``(n, n)`` with ``n`` the number of velocities.

    Raises:
        TypeError: as :func:`finalized_plant`.
        ValueError: as :func:`finalized_plant`, or if the actuation matrix is not a permutation (not one
            actuator per velocity).
    """
    n = finalized_plant(plant, name).num_velocities()
    actuation_matrix = plant.MakeActuationMatrix()
    is_permutation = (
        actuation_matrix.shape == (n, n)
        and np.all((actuation_matrix == 0.0) | (actuation_matrix == 1.0))
        and np.all(actuation_matrix.sum(axis=0) == 1.0)
        and np.all(actuation_matrix.sum(axis=1) == 1.0)
    )
    if not is_permutation:
        raise ValueError(
            f"{name}: the plant must be fully actuated, one actuator per velocity "
            f"({plant.num_actuators()} actuators for {n} velocities)"
        )
    return actuation_matrix.T.copy()


def renamed_argument(value, default, former, former_name: str, name: str, stacklevel: int = 3):
    """The value of an argument that was renamed: ``value`` (under ``name``), or, with a FutureWarning,
    ``former`` given under its former name ``former_name``.

    Args:
        value: the argument under its name.
        default: its default (``value`` equal to it counts as not given).
        former: the argument under its former name, or None (not given).
        former_name: the former name.
        name: the name.
        stacklevel: where the warning points (the caller's caller by default).

    Returns:
        the value to use.

    Raises:
        ValueError: when both names are given.
    """
    if former is None:
        return value
    if not (value is default or value == default):
        raise ValueError(f"{former_name}: the former name of {name}; give {name} only")
    warnings.warn(f"{former_name} is deprecated; it is now {name}", FutureWarning, stacklevel=stacklevel)
    return former
