"""Dask glue: a local cluster's worker settings, a checked scheduler address, and an executor for either."""

from __future__ import annotations

import contextlib

__all__ = ["LOCAL_WORKER_CONFIG", "check_dask_address", "executor_for"]


LOCAL_WORKER_CONFIG = {"distributed.worker.profile.enabled": False}
"""Dask settings of a ``local:N`` cluster (:func:`executor_for`): no statistical profiler (it samples each task's
stack every 10 ms, and on 2 cores that is CPU the runs lose)."""


def check_dask_address(address: str | None) -> str | None:
    """A program's ``--dask`` option, checked before any run starts.

    Args:
        address: None, ``local:N``, or a scheduler's address (``host:port``, ``tcp://...``).

    Returns:
        ``address``, unchanged.

    Raises:
        ValueError: an address that is none of those.
    """
    if address is not None and not ((address.startswith("local:") and address[6:].isdigit()) or ":" in address):
        raise ValueError(f"--dask: expected a scheduler address (host:port, tcp://...) or local:N, got {address!r}")
    return address


@contextlib.contextmanager
def executor_for(address: str | None):
    """The executor of :func:`execute_all` for a program's ``--dask`` option (Dask is imported only here).

    Args:
        address: None (local processes: :func:`execute_all` makes its own pool), ``local:N`` (a Dask
            ``LocalCluster`` of ``N`` single-threaded worker processes, closed on exit), or a running Dask
            scheduler's address (``host:port``, ``tcp://...``).

    Yields:
        None, or a Dask ``Client``'s executor.

    Raises:
        ValueError: an address that is neither, or Dask not installed (``pip install '.[cluster]'``).
    """
    if check_dask_address(address) is None:
        yield None
        return
    try:
        import dask
        import distributed
    except ImportError:
        raise ValueError("--dask: needs Dask: pip install '.[cluster]'") from None
    with contextlib.ExitStack() as stack:
        if address.startswith("local:"):
            stack.enter_context(dask.config.set(LOCAL_WORKER_CONFIG))  # the worker processes inherit it
            cluster = stack.enter_context(
                distributed.LocalCluster(
                    n_workers=int(address[6:]), threads_per_worker=1, processes=True, dashboard_address=None
                )
            )
            client = stack.enter_context(distributed.Client(cluster))
        else:
            client = stack.enter_context(distributed.Client(address))
        yield client.get_executor(pure=False)
