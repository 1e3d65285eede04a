"""Test-wide setup: the tests see the bundled presets only, whatever the caller's shell has."""

import pytest


@pytest.fixture(autouse=True)
def _no_user_presets(monkeypatch):
    # a developer's MOTIONFX_PRESET_PATH would shadow bundled names and add to listings
    monkeypatch.delenv("MOTIONFX_PRESET_PATH", raising=False)
