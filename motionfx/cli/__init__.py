"""The ``motionfx`` command line: a thin layer over the Python API.

:mod:`.main` holds the parser and ``main``; :mod:`.plumbing` the shared plumbing (output
streams, signals, one-line errors, argument types); each family of commands has a module of
its own (:mod:`.render`, :mod:`.presets`, :mod:`.analysis`, :mod:`.workflows`), which calls
the Python API and reports, deciding nothing itself. This is the top layer: nothing in
motionfx imports it but ``python -m motionfx``. A Ctrl-C while it is being imported (a
second or so, before :func:`main` handles signals) exits with status 130 and one line, as one
during a command does.
"""

from __future__ import annotations

from . import limits as _limits  # noqa: F401 - first: before NumPy loads OpenBLAS

try:
    from .main import build_parser, console, main
    from .plumbing import one_line
    from .presets import first_sentence
except KeyboardInterrupt:  # Ctrl-C in the second the imports take, before main holds signals
    import sys

    sys.stderr.write("motionfx: interrupted\n")
    raise SystemExit(130) from None

__all__ = ["build_parser", "console", "first_sentence", "main", "one_line"]
