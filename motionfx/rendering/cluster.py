"""Where work beyond one process runs: a Dask client, local or on an existing cluster.

Every output frame is filtered from the input independently, so renders split across processes
and machines without coordination. motionfx does not run its own pool for that: it hands the
work to Dask's distributed scheduler (``dask.distributed``), either

- a :class:`~distributed.LocalCluster` of ``workers`` processes started here, listening on
  127.0.0.1 only over TLS with certificates made for the run (no other process, of this user or
  another, can connect without them; loopback alone is reachable by every local user), without
  a dashboard, with one compute thread per process and ``MOTIONFX_THREADS=1`` in each, so
  that N processes on N cores do not oversubscribe the machine; or
- an existing cluster at ``scheduler`` (``tcp://host:8786``, or the ``MOTIONFX_SCHEDULER``
  environment variable), whose workers have motionfx installed and see the same files,
  reached with the TLS settings of Dask's own configuration (``distributed.comm.tls.*``).
"""

from __future__ import annotations

import contextlib
import os
import re
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

from ..errors import MotionfxError

if TYPE_CHECKING:
    from distributed import Client, Security

#: The environment variable naming a scheduler when ``--scheduler`` is not given.
SCHEDULER_ENV = "MOTIONFX_SCHEDULER"
#: How long to wait for a scheduler to answer, or for local workers to start.
CONNECT_TIMEOUT = 30.0
#: More worker processes than this on one machine is a typo, not a plan.
MAX_LOCAL_WORKERS = 256

_ADDRESS = re.compile(
    r"^(?:(?P<scheme>tcp|tls)://)?(?P<host>[A-Za-z0-9_.\-]+|\[[0-9A-Fa-f:.]+\]):(?P<port>\d{1,5})$"
)
#: The first message a Dask server sends (its handshake) is a few hundred bytes; a length
#: beyond this in the first 8 bytes is another protocol (an HTTP reply read as a length asked
#: Dask for a 3 EiB buffer).
MAX_HANDSHAKE = 1 << 20
#: How long a server may take to send its handshake once connected.
HANDSHAKE_TIMEOUT = 10.0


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
    motionfx.errors.MotionfxError: --scheduler: 'bad' is not an address like tcp://host:8786 ...
    >>> scheduler_address("tcp://a:b:1")
    Traceback (most recent call last):
    ...
    motionfx.errors.MotionfxError: --scheduler: 'tcp://a:b:1' is not an address like ...
    """
    source = "--scheduler"
    if scheduler is None:
        scheduler, source = os.environ.get(SCHEDULER_ENV) or None, SCHEDULER_ENV
    if scheduler is None:
        return None
    match = _ADDRESS.match(scheduler)
    if not match or not 1 <= int(match["port"]) <= 65535:
        raise MotionfxError(
            f"{source}: {scheduler!r} is not an address like tcp://host:8786 (tcp:// or tls://,"
            " a host name or address, a port from 1 to 65535)"
        )
    return scheduler


def _probe(address: str, security: Security) -> None:
    """Check, before Dask reads anything, that ``address`` is a Dask server.

    A Dask server speaks first: an 8-byte frame length, then its handshake. Dask's own client
    trusts that length, so any other service on the port can make it allocate without bound or
    wait for ever. Here the connection, the TLS handshake and those 8 bytes must come within
    :data:`CONNECT_TIMEOUT` and :data:`HANDSHAKE_TIMEOUT`, and the length must be at most
    :data:`MAX_HANDSHAKE`.
    """
    import socket
    import struct

    match = _ADDRESS.match(address)
    assert match is not None
    host, port = match["host"].strip("[]"), int(match["port"])
    try:
        sock = socket.create_connection((host, port), timeout=CONNECT_TIMEOUT)
    except OSError as exc:
        raise MotionfxError(f"cannot reach the Dask scheduler at {address} ({_why(exc)})") from None
    try:
        sock.settimeout(HANDSHAKE_TIMEOUT)
        if match["scheme"] == "tls":
            context = security.get_connection_args("client")["ssl_context"]
            sock = context.wrap_socket(sock, server_hostname=None)
        head = b""
        while len(head) < 8:
            chunk = sock.recv(8 - len(head))
            if not chunk:
                break
            head += chunk
    except OSError as exc:  # timeouts and TLS refusals are OSErrors
        raise MotionfxError(
            f"{address} does not speak Dask's protocol: no handshake within"
            f" {HANDSHAKE_TIMEOUT:g} s ({_why(exc)})"
        ) from None
    finally:
        sock.close()
    if len(head) < 8 or not 0 < struct.unpack("<Q", head)[0] <= MAX_HANDSHAKE:
        raise MotionfxError(
            f"{address} does not speak Dask's protocol (its first bytes are {head[:8]!r})"
        )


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


def _security() -> Security:
    """Per-run TLS credentials for a local cluster (:meth:`distributed.Security.temporary`).

    A self-signed certificate authority and key made in memory for this run only: the
    scheduler and the workers require a certificate signed by it, so only this process's
    client and the workers it starts can connect, whatever other user runs on the machine
    (loopback is reachable by every local user; it is not access control).
    """
    from distributed import Security

    try:
        return Security.temporary()
    except ImportError:  # cryptography, a dependency of motionfx, missing from the environment
        raise MotionfxError(
            "a local Dask cluster needs the 'cryptography' package for its per-run TLS "
            "certificates: pip install cryptography"
        ) from None


def _user_security() -> Security:
    """The security of a user's own scheduler: Dask's configuration, unchanged.

    ``distributed.comm.tls.*`` in a Dask configuration file or in ``DASK_DISTRIBUTED__COMM__TLS__*``
    environment variables (CA file, client certificate and key), as Dask documents them; with
    none, the connection is plain TCP, and whoever can reach that scheduler can run code on
    its workers.
    """
    from distributed import Security

    return Security()


def _why(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    if len(text) > 160:
        text = text[:157] + "..."
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _root_cause(exc: BaseException) -> BaseException:
    """The innermost cause of a chain (Dask's 'Nanny failed to start' hides 'Too many open
    files' under a ulimit -n)."""
    seen = {id(exc)}
    while True:
        inner = exc.__cause__ or exc.__context__
        if inner is None or id(inner) in seen:
            return exc
        seen.add(id(inner))
        exc = inner


@contextmanager
def _quiet_dask() -> Iterator[None]:
    """Dask's own warnings off the terminal (they would break one-line output)."""
    with warnings.catch_warnings():
        # Dask's HTTP endpoint (on 127.0.0.1) moves to a free port when 8787 is taken.
        warnings.filterwarnings("ignore", message="Port .* is already in use", category=UserWarning)
        warnings.filterwarnings("ignore", module="distributed")
        yield


def _abandon(clusters) -> None:
    """Close clusters whose start was cut short, quietly, and take them off Dask's list of
    clusters to close at exit; their tasks' errors are not reported either."""
    import logging

    from distributed.deploy.spec import SpecCluster

    # "Task exception was never retrieved" for the start's own tasks, logged when collected
    logging.getLogger("asyncio").setLevel(logging.CRITICAL)
    for cluster in clusters:
        SpecCluster._instances.discard(cluster)
        with contextlib.suppress(BaseException):
            cluster.close(timeout=5)


@contextmanager
def open_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[Client]:
    """A Dask client for the duration of the ``with`` block; a local cluster is stopped after.

    A local cluster listens on 127.0.0.1 over TLS with certificates made for this run alone
    (:meth:`distributed.Security.temporary`): a process of another user (or any process
    without the run's key) is refused at the handshake and runs nothing. It has no dashboard.
    A user's own ``scheduler`` is reached with the security Dask's configuration gives
    (``distributed.comm.tls.*``; see the README, "Batches on a cluster"); a ``tcp://``
    scheduler without it runs the code of whoever can reach it.

    Parameters
    ----------
    workers : int, optional
        Local worker processes to start (default: one per core). Ignored with a scheduler.
    scheduler : str, optional
        Address of a running scheduler; default ``MOTIONFX_SCHEDULER``, else a local cluster.

    Raises
    ------
    MotionfxError
        If the scheduler cannot be reached, does not speak Dask's protocol, or local workers
        do not start, within :data:`CONNECT_TIMEOUT` seconds; always one line.

    Examples
    --------
    >>> with open_client(workers=1) as client:  # doctest: +SKIP
    ...     client.submit(sum, [1, 2]).result()
    3
    """
    from distributed import Client, LocalCluster

    address = scheduler_address(scheduler)
    if address is not None:
        security = _user_security()
        if (
            address.startswith("tls://")
            and security.get_connection_args("client")["ssl_context"] is None
        ):
            raise MotionfxError(
                f"--scheduler: {address} is a TLS address but Dask's configuration has no "
                "client certificate (distributed.comm.tls.ca-file, .client.cert, .client.key)"
            )
        _probe(address, security)
        try:
            with _quiet_dask():
                client = Client(
                    address,
                    timeout=CONNECT_TIMEOUT,
                    set_as_default=False,
                    security=security,
                )
        except MotionfxError:
            raise
        except Exception as exc:  # Dask raises anything here, MemoryError included
            raise MotionfxError(
                f"cannot use the Dask scheduler at {address} within {CONNECT_TIMEOUT:g} s"
                f" ({_why(exc)})"
            ) from None
        with client:
            yield client
        return
    n = local_workers(workers)
    security = _security()
    import dask
    from distributed.deploy.spec import SpecCluster

    before = set(SpecCluster._instances)
    try:
        # No HTTP routes at all on the scheduler and the workers: their HTTP servers (which
        # Dask starts whatever the dashboard) are plain HTTP without access control, so they
        # answer 404 to everything, health and metrics included.
        with (
            _quiet_dask(),
            dask.config.set(
                {"distributed.scheduler.http.routes": [], "distributed.worker.http.routes": []}
            ),
        ):
            cluster = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                protocol="tls://",
                security=security,
                dashboard_address=None,
                worker_dashboard_address=None,
                # The scheduler's HTTP server listens even without a dashboard, by default
                # on 8787: on 127.0.0.1, any free port, and with no dashboard.
                scheduler_kwargs={"dashboard_address": "127.0.0.1:0", "dashboard": False},
                silence_logs=50,  # logging.CRITICAL: Dask's own lines stay off the terminal
                env={"MOTIONFX_THREADS": "1"},
                timeout=CONNECT_TIMEOUT,
            )
    except BaseException as exc:
        # Ctrl-C or SIGTERM while the workers start (or a failure): the half-started cluster
        # is closed here and forgotten, or Dask's atexit hook closes it again and prints 29
        # lines ("Exception ignored in atexit callback ... AssertionError: Status.init")
        _abandon(set(SpecCluster._instances) - before)
        if isinstance(exc, MotionfxError) or not isinstance(exc, Exception):
            raise
        root = _root_cause(exc)
        raise MotionfxError(
            f"could not start {n} local Dask workers within {CONNECT_TIMEOUT:g} s ({_why(exc)}"
            + (f"; {_why(root)}" if root is not exc else "")
            + ")"
        ) from None
    with cluster, Client(cluster, set_as_default=False, security=security) as client:
        yield client
