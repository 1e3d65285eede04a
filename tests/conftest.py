"""Test-wide setup: the tests see the bundled presets only, whatever the caller's shell has."""

import pytest


@pytest.fixture(autouse=True)
def _no_user_presets(monkeypatch):
    # a developer's MOTIONFX_PRESET_PATH would shadow bundled names and add to listings
    monkeypatch.delenv("MOTIONFX_PRESET_PATH", raising=False)


# The long end-to-end files: a Dask cluster per test, signals sent to real renders, cold
# kernel compiles, fake network services waiting out their timeouts. `make test` leaves them
# out to stay under 10 minutes on a 2-core machine; `make test-long` runs them (CI does).
LONG_FILES = {
    "test_hostile2.py",
    "test_hostile3.py",
    "test_chunked.py",
    "test_batch.py",
    "test_dataset.py",
}


def pytest_collection_modifyitems(config, items):
    import os

    if os.environ.get("MOTIONFX_LONG_TESTS"):
        return
    skip = pytest.mark.skip(reason="long end-to-end check: make test-long (CI)")
    for item in items:
        if item.path.name in LONG_FILES:
            item.add_marker(skip)
