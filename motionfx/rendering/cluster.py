"""Where work beyond one process runs: a Dask client, local or on an existing cluster.

Every output frame is filtered from the input independently, so renders split across processes
and machines without coordination. motionfx does not run its own pool for that: it hands the
work to Dask's distributed scheduler (``dask.distributed``), either

- a :class:`~distributed.LocalCluster` of ``workers`` processes started here, listening on
  127.0.0.1 only, with one compute thread per process and ``MOTIONFX_THREADS=1`` in each, so
  that N processes on N cores do not oversubscribe the machine; or
- an existing cluster at ``scheduler`` (``tcp://host:8786``, or the ``MOTIONFX_SCHEDULER``
  environment variable), whose workers have motionfx installed and see the same files.
"""

from __future__ import annotations

import os
import re
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

from ..errors import MotionfxError

if TYPE_CHECKING:
    from distributed import Client

#: The environment variable naming a scheduler when ``--scheduler`` is not given.
SCHEDULER_ENV = "MOTIONFX_SCHEDULER"
#: How long to wait for a scheduler to answer, or for local workers to start.
CONNECT_TIMEOUT = 30.0
#: More worker processes than this on one machine is a typo, not a plan.
MAX_LOCAL_WORKERS = 256

_ADDRESS = re.compile(r"^(?:(tcp|tls|ws|wss|inproc)://)?[A-Za-z0-9_.\-\[\]:]+:\d{1,5}$")


def scheduler_address(scheduler: str | None = None) -> str | None:
    """The scheduler to use: ``scheduler``, else ``MOTIONFX_SCHEDULER``, else None (local).

    Raises
    ------
    MotionfxError
        If the address is not of the form ``[scheme://]host:port``.

    Examples
    --------
    >>> scheduler_address("tcp://127.0.0.1:8786")
    'tcp://127.0.0.1:8786'
    >>> scheduler_address("bad")
    Traceback (most recent call last):
    ...
    motionfx.errors.MotionfxError: --scheduler: 'bad' is not an address like tcp://host:8786
    """
    source = "--scheduler"
    if scheduler is None:
        scheduler, source = os.environ.get(SCHEDULER_ENV) or None, SCHEDULER_ENV
    if scheduler is None:
        return None
    if not _ADDRESS.match(scheduler):
        raise MotionfxError(f"{source}: {scheduler!r} is not an address like tcp://host:8786")
    return scheduler


def local_workers(workers: int | None = None) -> int:
    """The number of local worker processes: ``workers``, or one per core.

    Examples
    --------
    >>> local_workers(2)
    2
    >>> local_workers() >= 1
    True
    """
    if workers is None:
        return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1)
    if not 1 <= workers <= MAX_LOCAL_WORKERS:
        raise MotionfxError(f"--workers: {workers} is out of range (1 to {MAX_LOCAL_WORKERS})")
    return workers


@contextmanager
def open_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[Client]:
    """A Dask client for the duration of the ``with`` block; a local cluster is stopped after.

    Parameters
    ----------
    workers : int, optional
        Local worker processes to start (default: one per core). Ignored with a scheduler.
    scheduler : str, optional
        Address of a running scheduler; default ``MOTIONFX_SCHEDULER``, else a local cluster.

    Raises
    ------
    MotionfxError
        If the scheduler cannot be reached, or local workers do not start, within
        :data:`CONNECT_TIMEOUT` seconds.

    Examples
    --------
    >>> with open_client(workers=1) as client:  # doctest: +SKIP
    ...     client.submit(sum, [1, 2]).result()
    3
    """
    from distributed import Client, LocalCluster

    address = scheduler_address(scheduler)
    if address is not None:
        try:
            client = Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise MotionfxError(
                f"cannot reach the Dask scheduler at {address} within {CONNECT_TIMEOUT:g} s"
                f" ({type(exc).__name__})"
            ) from None
        with client:
            yield client
        return
    n = local_workers(workers)
    try:
        with warnings.catch_warnings():
            # Dask's HTTP endpoint (on 127.0.0.1) moves to a free port when 8787 is taken, and
            # warns on stderr: not the user's concern, and it would break one-line output.
            warnings.filterwarnings(
                "ignore", message="Port .* is already in use", category=UserWarning
            )
            cluster = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
                worker_dashboard_address=None,
                # The scheduler's HTTP routes (health, metrics) listen even without a
                # dashboard, by default on 8787: on 127.0.0.1, any free port.
                scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                silence_logs=50,  # logging.CRITICAL: Dask's own lines stay off the terminal
                env={"MOTIONFX_THREADS": "1"},
                timeout=CONNECT_TIMEOUT,
            )
    except (OSError, TimeoutError) as exc:
        raise MotionfxError(
            f"could not start {n} local Dask workers within {CONNECT_TIMEOUT:g} s"
            f" ({type(exc).__name__}: {exc})"
        ) from None
    with cluster, Client(cluster, set_as_default=False) as client:
        yield client
