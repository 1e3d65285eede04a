"""The ``motionfx`` command line: a thin layer over the Python API.

:mod:`.main` holds the parser and ``main``; :mod:`.plumbing` the shared plumbing (output
streams, signals, one-line errors, argument types); each family of commands has a module of
its own (:mod:`.render`, :mod:`.presets`, :mod:`.analysis`, :mod:`.workflows`), which calls
the Python API and reports, deciding nothing itself. This is the top layer: nothing in
motionfx imports it but ``python -m motionfx``.
"""

from __future__ import annotations

from . import limits as _limits  # noqa: F401 - first: before NumPy loads OpenBLAS
from .main import build_parser, main
from .plumbing import one_line
from .presets import first_sentence

__all__ = ["build_parser", "first_sentence", "main", "one_line"]
