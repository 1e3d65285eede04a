"""The Examples sections of motionfx's docstrings run, so the documentation cannot drift from the
code (as scikit-image runs its own).

Every module of the package is run through :mod:`doctest` (ELLIPSIS and NORMALIZE_WHITESPACE on,
as numpydoc examples are written), from a temporary working folder so that nothing an example
does lands in the tree; and every public name (``motionfx.__all__``) has an Examples section.
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import motionfx

MODULES = sorted(
    name
    for _, name, _ in pkgutil.walk_packages(motionfx.__path__, "motionfx.")
    if name != "motionfx.__main__"
)
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


@pytest.mark.parametrize("name", ["motionfx", *MODULES])
def test_examples_run(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("MOTIONFX_PRESET_PATH", raising=False)  # the bundled presets only
    result = doctest.testmod(importlib.import_module(name), optionflags=FLAGS, report=True)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
    assert list(tmp_path.iterdir()) == []  # examples write into temporary folders of their own


def test_every_public_name_has_examples():
    missing = [
        name
        for name in motionfx.__all__
        if "\nExamples\n" not in (getattr(motionfx, name).__doc__ or "").replace(" ", "")
    ]
    assert missing == []
