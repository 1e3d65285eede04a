"""The command under an address-space limit (``ulimit -v``): BLAS threads and one-line errors.

Imported first by :mod:`motionfx.cli` (before NumPy and SciPy load OpenBLAS). Under a finite
``RLIMIT_AS``, OpenBLAS reserves buffers per thread when SciPy loads it (numba asks for SciPy's
BLAS while it loads a cached kernel): under ``ulimit -v 1000000`` a render spun at the limit
without end, SIGTERM unanswered. With ``OPENBLAS_NUM_THREADS=1`` (set only under such a limit,
and only if the user set nothing) the same render finishes; motionfx does no heavy BLAS work.
Below what the libraries need to load, an import fails (``libllvmlite.so`` could not be
loaded, ``failed to map segment from shared object``): :func:`memory_error_line` makes that one
line.
"""

from __future__ import annotations

import errno
import os

#: About what a render needs of address space (measured: 1,000,000 kB renders with one BLAS
#: thread, 700,000 kB cannot load llvmlite).
NEEDED_KB = 1_000_000


def address_space_limit() -> int | None:
    """The soft ``RLIMIT_AS`` in bytes, or None if there is none (or no way to tell)."""
    try:
        import resource
    except ImportError:  # not on this platform
        return None
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    return None if soft == resource.RLIM_INFINITY else int(soft)


def limit_blas_threads(environ=os.environ) -> bool:
    """Under an address-space limit, one OpenBLAS thread unless the user chose; whether set."""
    if address_space_limit() is None or "OPENBLAS_NUM_THREADS" in environ:
        return False
    environ["OPENBLAS_NUM_THREADS"] = "1"
    return True


def memory_error_line(exc: BaseException) -> str | None:
    """The one error line for ``exc`` if it says that memory ran out (a MemoryError, or under
    an address-space limit a shared library that could not be loaded); None otherwise.

    Examples
    --------
    >>> memory_error_line(MemoryError())[:38]
    'out of memory (MemoryError); the addre'
    >>> memory_error_line(ValueError("bad")) is None
    True
    """
    limit = address_space_limit()
    where = (
        f"the address-space limit (ulimit -v) is {limit // 1024} kB; a render needs about "
        f"{NEEDED_KB} kB"
        if limit is not None
        else "the address-space limit (ulimit -v) is unlimited"
    )
    if isinstance(exc, MemoryError):
        return f"out of memory (MemoryError); {where}"
    if limit is None or not isinstance(exc, OSError | ImportError):
        return None
    text = str(exc)
    if getattr(exc, "errno", None) == errno.ENOMEM or "shared object" in text:
        name = text.split(":")[0] if "failed to map" in text else text.split("'")[1:2]
        shown = name if isinstance(name, str) else (name[0] if name else "a library")
        return f"not enough memory to load {os.path.basename(shown)}; {where}"
    return None


limit_blas_threads()
