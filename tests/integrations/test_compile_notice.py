"""The compile notice appears once per install (issue 24), without compiling every kernel at
once: on a cold kernel cache (a fresh install) the first render compiles what it uses and says
so; a later render of another dtype compiles its own specialisation (new cache files appear)
without a second notice, as a marker in the cache records the first. Slow (cold compiles): in
``make test-integrations``."""

from __future__ import annotations

import os
import subprocess
import sys

import cv2
import numpy as np

NOTICE = "compiling the filter kernels"


def test_the_notice_once_across_renders_of_other_dtypes(tmp_path):
    cache = tmp_path / "cache"
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(sys.path),
        "NUMBA_CACHE_DIR": str(cache),  # cold, as after an install
    }
    deep = (np.random.default_rng(3).random((40, 48, 3)) * 65535).astype(np.uint16)
    cv2.imwrite(str(tmp_path / "deep.png"), deep)
    runs = [
        ["render", "zoom-in", "--size", "16x16", "-o", str(tmp_path / "a.gif")],  # uint8
        ["render", "zoom-in", "-i", str(tmp_path / "deep.png"), "-o", str(tmp_path / "f/")],
    ]
    notices, files = [], []
    for args in runs:
        proc = subprocess.run(
            [sys.executable, "-m", "motionfx", *args],
            env=env,
            capture_output=True,
            text=True,
            timeout=900,
            cwd=tmp_path,
        )
        assert proc.returncode == 0, proc.stderr
        notices.append(proc.stderr.count(NOTICE))
        files.append({p.name for p in cache.rglob("*.nbc")})
    assert notices == [1, 0]
    assert files[1] > files[0]  # the second render compiled kernels of its own, silently
    assert cv2.imread(str(tmp_path / "f" / "frame_00000.png"), cv2.IMREAD_UNCHANGED).dtype == (
        np.uint16
    )
