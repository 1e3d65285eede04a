"""Compiling the kernels once per machine: where numba caches them, and the notice it prints.

The Green filter's kernels are numba functions with ``cache=True``, compiled for the fixed
set of dtype pairs of :data:`motionfx.engine.green.KERNEL_DTYPES` (every input is brought to
one of them, so nothing else is ever compiled). Their cache lives in a user cache folder,
``$XDG_CACHE_HOME/motionfx/numba`` (default ``~/.cache/motionfx/numba``), so that it works
when the package folder is read-only (an installed wheel) and survives reinstalls of the
same version; a ``NUMBA_CACHE_DIR`` of the user's own takes precedence.
:func:`motionfx.engine.green.warmup` compiles (or loads) all of them; ``make venv`` runs it.
This module knows nothing of the kernels themselves: :mod:`.green` asks it for the cache
before defining them. When a kernel must be compiled during a call (a cold cache), one line
on stderr says so, once per install (a marker file in the cache; later processes compiling
other specialisations are silent). A cache that cannot be read (a truncated file) is
discarded and compiled again, with one warning (:func:`recovering`).
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import threading
from pathlib import Path
from typing import Any

import numba
from numba.core import event

# numba.config is a module of settings made at import (CACHE_DIR among them), untyped.
_config: Any = numba.config


def cache_dir() -> Path:
    """The folder numba caches motionfx's kernels in."""
    own = os.environ.get("NUMBA_CACHE_DIR")
    if own:
        return Path(own)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "motionfx" / "numba"


_previous_cache_dir: str | None = None


def claim_cache_dir() -> None:
    """Point numba's cache at :func:`cache_dir` for the functions decorated from now on.

    numba reads ``config.CACHE_DIR`` when a ``cache=True`` function is decorated, so
    motionfx.engine.green calls this before defining its kernels and :func:`release_cache_dir`
    after: other numba code in the same process keeps its own cache. Setting the config
    rather than the environment also works when numba was imported first, and leaves child
    processes alone.
    """
    global _previous_cache_dir
    _previous_cache_dir = _config.CACHE_DIR
    if not os.environ.get("NUMBA_CACHE_DIR"):
        _config.CACHE_DIR = str(cache_dir())


def release_cache_dir() -> None:
    """Give ``numba.config.CACHE_DIR`` back its value before :func:`claim_cache_dir`."""
    _config.CACHE_DIR = _previous_cache_dir


#: What the first process of an install says when it starts compiling the kernels (cold cache).
COMPILE_NOTICE = (
    "compiling the filter kernels for this machine (once; 'motionfx warmup' does it ahead)"
)

_notice_shown = False
_ours: set = set()  # the dispatchers whose compiling is announced


def notice_marker() -> Path:
    """The file that says the compile notice was shown for this install: in the kernel cache,
    named after the kernels' source file and its modification time, which numba's own cache
    index is keyed on too (a reinstall compiles again, and says so again)."""
    source = Path(__file__).with_name("green.py")
    try:
        stamp = f"{source.resolve()}:{source.stat().st_mtime_ns}"
    except OSError:
        stamp = str(source)
    digest = hashlib.sha256(stamp.encode("utf-8", "surrogateescape")).hexdigest()[:16]
    return cache_dir() / f"compile-notice-{digest}"


def _first_notice() -> bool:
    """Whether this is the install's first compile notice; marks it shown. A cache folder that
    cannot be written says the notice every time, as before."""
    marker = notice_marker()
    try:
        marker.parent.mkdir(parents=True, exist_ok=True)
        with open(marker, "x"):
            pass
    except FileExistsError:
        return False
    except OSError:
        return True
    return True


class _CompileNotice(event.Listener):
    def on_start(self, ev):
        global _notice_shown
        if _notice_shown or ev.data.get("dispatcher") not in _ours:
            return
        _notice_shown = True
        # Once per install (a marker in the cache, :func:`notice_marker`): a later process
        # that compiles another kernel specialisation (another dtype) does so without a word,
        # rather than compiling them all at once (which made every cold render pay the whole
        # warm-up). Through the package's logger: the CLI shows it on stderr (not with -q),
        # as "motionfx: compiling ...".
        if _first_notice():
            logging.getLogger("motionfx").info(COMPILE_NOTICE)

    def on_end(self, ev):
        pass


def announce(*dispatchers) -> None:
    """Print the one-line notice when any of ``dispatchers`` starts compiling."""
    if not _ours:
        event.register("numba:compile", _CompileNotice())
    _ours.update(dispatchers)


_discard_lock = threading.Lock()
_discarded: set[str] = set()  # cache folders discarded in this process


def _from_the_cache(exc: BaseException) -> bool:
    """Whether ``exc`` was raised while numba read a cache file (its traceback passes through
    numba's caching module): a truncated or garbled ``.nbi``/``.nbc`` fails there as
    UnpicklingError, EOFError or anything else unpickling raises."""
    tb = exc.__traceback__
    while tb is not None:
        if tb.tb_frame.f_code.co_filename.replace(os.sep, "/").endswith("numba/core/caching.py"):
            return True
        tb = tb.tb_next
    return False


def _discard(dispatcher: Any, exc: BaseException) -> None:
    folder = str(getattr(dispatcher._cache, "_cache_path", ""))
    with _discard_lock:
        if folder in _discarded:
            return  # another thread did it
        _discarded.add(folder)
        removed = 0
        if folder:
            with contextlib.suppress(OSError):
                for entry in os.scandir(folder):
                    if entry.name.endswith((".nbi", ".nbc")) and entry.is_file(
                        follow_symlinks=False
                    ):
                        with contextlib.suppress(OSError):
                            os.unlink(entry.path)
                            removed += 1
        logging.getLogger("motionfx").warning(
            f"the kernel cache in {folder} could not be read ({type(exc).__name__}): "
            f"discarded {removed} files, compiling again"
        )


def recovering(dispatcher: Any) -> Any:
    """``dispatcher`` called so that a corrupt cache of motionfx's kernels is discarded and
    the kernels compiled again, with one warning per process, instead of failing every
    later run until the files are deleted by hand.

    Only a failure raised from numba's cache reading is recovered; the call that raised
    ran nothing, so calling it again is safe. A second failure is raised.

    Examples
    --------
    >>> recovering(sum)([1, 2])  # any callable; a numba dispatcher in practice
    3
    """

    def call(*args):
        try:
            return dispatcher(*args)
        except Exception as exc:
            if not _from_the_cache(exc) or not hasattr(dispatcher, "_cache"):
                raise
            _discard(dispatcher, exc)
        return dispatcher(*args)

    return call
