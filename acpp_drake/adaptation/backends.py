"""The compute backends of the regressors and kinematics: Drake's own calls or the compiled numba kernels."""

from __future__ import annotations

import warnings

from acpp_drake.adaptation import kernels

__all__ = ["BACKENDS", "BackendNotice", "check_backend", "compiled_backend"]


BACKENDS = ("auto", "drake", "numba")


class BackendNotice(UserWarning):
    """``backend="auto"`` fell back to Drake's path (the message says why)."""


def check_backend(backend) -> str:
    """``backend`` if it is one of :data:`BACKENDS`.

    Args:
        backend: the option's value.

    Returns:
        ``backend``.

    Raises:
        ValueError: naming ``backend`` otherwise.
    """
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise ValueError(f"backend: expected one of {BACKENDS}, got {backend!r}")
    return backend


def compiled_backend(backend: str, owner: str, build):
    """The compiled evaluator ``build()`` for a checked ``backend`` (:func:`check_backend`), or None for
    Drake's path: ``"drake"`` never builds it; ``"auto"`` falls back with a one-line :class:`BackendNotice`
    from ``owner`` where :class:`~acpp_drake.adaptation.kernels.UnsupportedTree` says it does not apply, ``"numba"``
    raises there.

    Args:
        backend: ``"auto"``, ``"drake"`` or ``"numba"``.
        owner: the class name the notice starts with.
        build: a function of no arguments returning the compiled evaluator.

    Returns:
        the evaluator, or None.

    Raises:
        ValueError: for ``"numba"`` where the compiled backend does not apply.
    """
    if backend == "drake":
        return None
    try:
        return build()
    except kernels.UnsupportedTree as reason:
        if backend == "numba":
            raise ValueError(f"backend: 'numba' cannot evaluate this plant: {reason}") from None
        warnings.warn(
            f"{owner}: the compiled backend does not apply ({reason}); using Drake's", BackendNotice, stacklevel=3
        )
        return None
