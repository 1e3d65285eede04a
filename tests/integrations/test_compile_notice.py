"""The compile notice appears once per install (issue 24): on a cold kernel cache (a fresh
install) the first render compiles every specialisation, so that a later render of another
dtype loads instead of compiling again. Slow (a cold compile): in ``make test-integrations``."""

from __future__ import annotations

import os
import subprocess
import sys

import cv2
import numpy as np

NOTICE = "compiling the filter kernels"


def test_the_notice_once_across_renders_of_other_dtypes(tmp_path):
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(sys.path),
        "NUMBA_CACHE_DIR": str(tmp_path / "cache"),  # cold, as after an install
    }
    deep = (np.random.default_rng(3).random((40, 48, 3)) * 65535).astype(np.uint16)
    cv2.imwrite(str(tmp_path / "deep.png"), deep)
    runs = [
        ["render", "zoom-in", "-o", str(tmp_path / "a.gif")],  # uint8
        ["render", "zoom-in", "-i", str(tmp_path / "deep.png"), "-o", str(tmp_path / "f/")],
    ]
    notices = []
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
    assert notices == [1, 0]
    assert cv2.imread(str(tmp_path / "f" / "frame_00000.png"), cv2.IMREAD_UNCHANGED).dtype == (
        np.uint16
    )
