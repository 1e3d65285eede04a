"""How many threads motionfx computes with, and the pool that runs its kernels.

The Green filter's kernels are serial numba functions compiled with ``nogil=True``; a pass is
cut into tasks (blocks of lines) that the calling thread and the pool's helpers pull from a
shared counter until none is left. Compared with numba's own ``parallel=True`` loops:

- idle helpers sleep on a queue instead of spinning (numba's OpenMP workers busy-wait after
  every parallel loop, which on a loaded machine costs ~10 ms a loop);
- a helper that the OS deschedules delays only the task it holds, since the others take the
  rest (a static split waits for the slowest share);
- a small pass runs in the calling thread alone, with no hand-off at all;
- the count can change at any time, and calls from several threads at once are safe.

The count is, in order: :func:`set_threads` (the CLI's ``--threads``), the ``MOTIONFX_THREADS``
environment variable, else one per CPU this process may run on (``os.sched_getaffinity``),
at most :data:`MAX_DEFAULT_THREADS`. That default is also right when several motionfx
processes share a machine: helpers never spin, so extra threads cost nothing when cores are
busy and each process still gets its fair share of the machine (measured in
``benchmarks/bench_green.py``); to pin N processes to a core each, set ``MOTIONFX_THREADS=1``.
0 means that default. The count also sets OpenCV's (``cv2.setNumThreads``), which the exact
warp and the baselines use.
"""

from __future__ import annotations

import itertools
import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, cast

from ..errors import MotionfxError

ENV_VAR = "MOTIONFX_THREADS"
#: Beyond this many threads the memory-bound passes gain nothing; the default stops here.
MAX_DEFAULT_THREADS = 8
#: The most threads that may be asked for (``--threads``, ``MOTIONFX_THREADS``, set_threads):
#: OpenCV takes a C int and starts every thread it is told to; beyond a few hundred a typo
#: would only exhaust the process (100000 printed OpenCV thread errors without end).
MAX_THREADS = 256
#: Each thread's share is cut into this many pieces, so that a descheduled thread holds up
#: little work.
_PIECES_PER_THREAD = 4

_lock = threading.Lock()
_count: int | None = None  # resolved on first use
_pool: ThreadPoolExecutor | None = None
_pool_size = 0


def available_cpus() -> int:
    """CPUs this process may run on (its affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def default_threads() -> int:
    """One thread per available CPU, at most :data:`MAX_DEFAULT_THREADS`."""
    return min(available_cpus(), MAX_DEFAULT_THREADS)


def _check_count(value, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_THREADS:
        raise ValueError(
            f"{what} must be a whole number from 0 to {MAX_THREADS} (0: one per CPU), got {value!r}"
        )
    return value or default_threads()


def threads_from_env() -> int | None:
    """The count ``MOTIONFX_THREADS`` asks for, None when it is unset or empty.

    Raises
    ------
    MotionfxError
        If it is set to anything but a whole number >= 0.
    """
    text = os.environ.get(ENV_VAR, "").strip()
    if not text:
        return None
    try:
        return _check_count(int(text), ENV_VAR)
    except ValueError:
        raise MotionfxError(
            f"environment variable {ENV_VAR}={text[:40]!r}: must be a whole number from 0 to "
            f"{MAX_THREADS} (0: one per CPU)"
        ) from None


def set_threads(n: int | None = None) -> int:
    """Set the number of threads motionfx (and OpenCV) compute with; returns it.

    Parameters
    ----------
    n : int, optional
        A whole number from 1 to :data:`MAX_THREADS`, or 0 for the default (one per
        available CPU). None reads
        ``MOTIONFX_THREADS`` and falls back to the default.

    Raises
    ------
    ValueError
        If ``n`` is not a whole number from 0 to :data:`MAX_THREADS`.
    MotionfxError
        If ``n`` is None and ``MOTIONFX_THREADS`` is malformed.

    Examples
    --------
    >>> from motionfx import get_threads, set_threads
    >>> before = get_threads()
    >>> set_threads(1), get_threads()
    (1, 1)
    >>> set_threads(before) == before
    True
    """
    global _count
    asked = threads_from_env() if n is None else _check_count(n, "the thread count")
    count = asked or default_threads()
    import cv2

    with _lock:
        _count = count
        cv2.setNumThreads(count)
    return count


def get_threads() -> int:
    """The current thread count (resolved from ``MOTIONFX_THREADS`` on first use).

    Examples
    --------
    >>> from motionfx import get_threads
    >>> get_threads() >= 1
    True
    """
    if _count is None:
        set_threads(None)
    return cast(int, _count)  # set_threads has set it


def _helpers(n: int) -> ThreadPoolExecutor:
    global _pool, _pool_size
    with _lock:
        if _pool is None or _pool_size != n:
            if _pool is not None:
                _pool.shutdown(wait=False)  # its threads finish what they hold, then exit
            _pool = ThreadPoolExecutor(n, thread_name_prefix="motionfx")
            _pool_size = n
        return _pool


def parallel_for(fn: Callable[[int, int], object], n_tasks: int, serial: bool = False) -> None:
    """Run ``fn(lo, hi)`` over consecutive ranges covering tasks 0 … n_tasks − 1.

    ``fn`` must release the GIL (a ``nogil`` kernel) for the ranges to run in parallel. With
    one thread, one task or ``serial``, it is one call in the calling thread. Otherwise the
    range is cut into pieces that the caller and up to threads − 1 helpers take in turn; the
    caller does whatever no helper has started, so it never waits for an idle pool.
    Exceptions from any piece propagate.
    """
    threads = 1 if serial else get_threads()
    if threads <= 1 or n_tasks <= 1:
        if n_tasks > 0:
            fn(0, n_tasks)
        return
    pieces = min(n_tasks, threads * _PIECES_PER_THREAD)
    bounds = [n_tasks * k // pieces for k in range(pieces + 1)]
    claim = itertools.count()  # next() is atomic under the GIL
    state: dict[str, Any] = {"done": 0, "error": None}
    finished = threading.Event()
    lock = threading.Lock()

    def work() -> None:
        while (k := next(claim)) < pieces:
            try:
                fn(bounds[k], bounds[k + 1])
            except BaseException as exc:  # noqa: BLE001 - handed to the caller
                state["error"] = state["error"] or exc
            with lock:
                state["done"] += 1
                if state["done"] == pieces:
                    finished.set()

    # The caller waits for the pieces, not for the helpers: a helper that wakes late (on a
    # busy machine it may wait a whole time slice for a core) finds nothing left and the
    # caller has not waited for it.
    pool = _helpers(threads - 1)
    futures = []
    for _ in range(min(threads, pieces) - 1):
        try:
            futures.append(pool.submit(work))
        except RuntimeError:  # set_threads replaced the pool meanwhile: do with fewer helpers
            break
    work()
    finished.wait()
    for future in futures:
        future.cancel()  # one that has not started need not run
    if state["error"] is not None:
        raise state["error"]
