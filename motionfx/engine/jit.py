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
on stderr says so, once per process.
"""

from __future__ import annotations

import logging
import os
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


_notice_shown = False
_ours: set = set()  # the dispatchers whose compiling is announced


class _CompileNotice(event.Listener):
    def on_start(self, ev):
        global _notice_shown
        if _notice_shown or ev.data.get("dispatcher") not in _ours:
            return
        _notice_shown = True
        # Through the package's logger: the CLI shows it on stderr (not with -q), as
        # "motionfx: compiling ...".
        logging.getLogger("motionfx").info(
            "compiling the filter kernels for this machine (once; 'motionfx warmup' does it ahead)"
        )

    def on_end(self, ev):
        pass


def announce(*dispatchers) -> None:
    """Print the one-line notice when any of ``dispatchers`` starts compiling."""
    if not _ours:
        event.register("numba:compile", _CompileNotice())
    _ours.update(dispatchers)
