"""The Examples sections of motionfx's docstrings run, so the documentation cannot drift from the
code (as scikit-image runs its own).

Every module of the package is run through :mod:`doctest` (ELLIPSIS and NORMALIZE_WHITESPACE on,
as numpydoc examples are written), from a temporary working folder so that nothing an example
does lands in the tree. ``test_public_names_with_examples`` lists the public names that have an
Examples section; one added to the list must keep it.
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import motionfx

MODULES = sorted(
    name for _, name, _ in pkgutil.walk_packages(motionfx.__path__, "motionfx.")
    if name != "motionfx.__main__"
)
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE

#: The public names (motionfx.__all__) whose docstrings have an Examples section.
WITH_EXAMPLES = {
    "Flow1D", "green_filter_1d", "green_filter", "directional_green_filter", "exact_warp",
    "acha_peleg", "martinsen_zoom", "freeman_motion", "freeman_phases", "apply_method",
    "MotionfxError", "PresetError", "InputError", "OutputError", "EstimationError",
    "AffineParams", "estimate_affine", "FrameFlow", "Preset", "load_preset", "list_presets",
    "resolve_preset", "set_threads", "get_threads",
}


@pytest.mark.parametrize("name", ["motionfx", *MODULES])
def test_examples_run(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("MOTIONFX_PRESET_PATH", raising=False)  # the bundled presets only
    result = doctest.testmod(importlib.import_module(name), optionflags=FLAGS, report=True)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
    assert list(tmp_path.iterdir()) == []  # examples write into temporary folders of their own


def test_public_names_with_examples():
    assert WITH_EXAMPLES <= set(motionfx.__all__)
    have = {name for name in motionfx.__all__
            if "\nExamples\n" in (getattr(motionfx, name).__doc__ or "").replace(" ", "")}
    assert have >= WITH_EXAMPLES, sorted(WITH_EXAMPLES - have)
