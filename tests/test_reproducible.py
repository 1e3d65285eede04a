"""The exact warp gives the same bytes whatever the CPU, and the float64 value rounded once.

Issue 26: ``make figures`` and ``make validate`` changed on another x86-64 machine with the
same library versions, in the exact-warp tiles only. ``cv2.warpAffine``'s 8-bit fixed-point
code is the cause: its vectorised and scalar paths round differently (1 grey level on
122–456 pixels of the validation cases' frames). The warp is now a compiled float64 loop
with no fused multiply-add; here it is compiled again for the baseline x86-64 (SSE2 only, no
FMA) in a subprocess and must give the bytes this machine's build gives.
"""

from __future__ import annotations

import hashlib
import os
import platform
import subprocess
import sys

import cv2
import numpy as np
import pytest

from motionfx import Flow1D, exact_warp

from .test_warp import reference

X, Y = Flow1D.from_fixed_point(2.5, 40.3), Flow1D.from_fixed_point(-1.5, 20.7)

_IMAGES = """
import numpy as np
rng = np.random.default_rng(1)
IMAGES = {
    "uint8 BGR": (rng.random((67, 91, 3)) * 255).astype(np.uint8),
    "uint8 gray": (rng.random((67, 91)) > 0.5).astype(np.uint8) * 255,
    "uint16": (rng.random((67, 91)) * 65535).astype(np.uint16),
    "float32 BGRA": (rng.random((67, 91, 4)) * 255).astype(np.float32),
    "float64": rng.random((67, 91, 2)),
}
"""
_HASHES = (
    _IMAGES
    + """
import hashlib
from motionfx import Flow1D, exact_warp
X, Y = Flow1D.from_fixed_point(2.5, 40.3), Flow1D.from_fixed_point(-1.5, 20.7)
for name, image in IMAGES.items():
    print(name, hashlib.sha256(exact_warp(image, X, Y).tobytes()).hexdigest())
"""
)


def _images() -> dict[str, np.ndarray]:
    scope: dict = {}
    exec(_IMAGES, scope)  # the same images as the subprocess makes
    return scope["IMAGES"]


def test_integers_are_the_float64_value_rounded_once():
    # the reference interpolates with np.interp, one axis at a time (test_warp.reference)
    for name, image in _images().items():
        if image.dtype.kind == "f":
            continue
        ref = reference(image.astype(np.float64), X, Y)
        out = exact_warp(image, X, Y).astype(np.float64)
        assert np.abs(out - ref).max() <= 0.5 + 1e-9, name
        clear = np.abs(np.abs(ref - np.floor(ref)) - 0.5) > 1e-9  # not within 1e-9 of a tie
        assert np.array_equal(out[clear], np.rint(ref[clear])), name


def test_float32_is_rounded_once_from_float64():
    image = _images()["float32 BGRA"]
    ref = reference(image.astype(np.float64), X, Y)
    out = exact_warp(image, X, Y)
    assert out.dtype == np.float32
    # the reference blends the axes in another order: the float64 values differ by ~1e-14,
    # so the float32 result is within one float32 spacing of it
    assert np.all(np.abs(out - ref) <= np.spacing(out))


def test_opencv_dispatch_does_not_change_the_warp():
    # what changed the figures: OpenCV's scalar and vectorised warpAffine differ on uint8
    image = _images()["uint8 BGR"]
    before = exact_warp(image, X, Y)
    optimized = cv2.useOptimized()
    try:
        cv2.setUseOptimized(False)
        assert np.array_equal(exact_warp(image, X, Y), before)
    finally:
        cv2.setUseOptimized(optimized)


#: The checks that compile kernels again or run the estimators twice (a minute or more on a
#: loaded machine) run in `make test-cpu`, which .ci/run calls, not in `make test`.
CPU_CHECK = pytest.mark.skipif(
    not os.environ.get("MOTIONFX_CPU_CHECK"), reason="slow: make test-cpu (MOTIONFX_CPU_CHECK=1)"
)
X86 = pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="x86-64 only")


@CPU_CHECK
@X86
def test_same_bytes_when_compiled_for_baseline_x86_64(tmp_path):
    env = dict(os.environ, NUMBA_CPU_NAME="x86-64", NUMBA_CACHE_DIR=str(tmp_path))
    env.pop("NUMBA_CPU_FEATURES", None)
    done = subprocess.run(
        [sys.executable, "-c", _HASHES],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    assert any(tmp_path.rglob("*.nbc")), "the subprocess did not compile its own kernel"
    theirs = dict(line.rsplit(" ", 1) for line in done.stdout.splitlines())
    ours = {
        name: hashlib.sha256(exact_warp(image, X, Y).tobytes()).hexdigest()
        for name, image in _images().items()
    }
    assert theirs == ours


@CPU_CHECK
def test_estimates_move_within_the_stated_bound_with_opencvs_code_path():
    # docs/validation.md: the estimators (OpenCV's, and motionfx's on OpenCV primitives) give
    # other last digits on OpenCV's scalar path; the report states this bound.
    from motionfx.analysis.validation import (
        _DISPATCH_ABSOLUTE,
        _DISPATCH_RELATIVE,
        CASES,
        case_estimates,
    )

    case = next(c for c in CASES if c.key == "funny-eye")
    optimized = cv2.useOptimized()
    try:
        cv2.setUseOptimized(True)
        fast = case_estimates(case)
        cv2.setUseOptimized(False)
        slow = case_estimates(case)
    finally:
        cv2.setUseOptimized(optimized)
    moved = False
    for method in fast:
        for name in fast[method]:
            for key, a in fast[method][name].items():
                b = slow[method][name][key]
                assert abs(a - b) <= _DISPATCH_RELATIVE * abs(a) + _DISPATCH_ABSOLUTE, (
                    method,
                    name,
                    key,
                    a,
                    b,
                )
                moved |= a != b
    assert moved  # else the report's caveat (and this bound) would be void


_GREEN_HASHES = (
    _IMAGES
    + """
import hashlib
from motionfx import Flow1D, green_filter
from motionfx.analysis.validation import CASES
from motionfx.io import read_image
from motionfx.presets import DATA_DIR
X, Y = Flow1D.from_fixed_point(2.5, 40.3), Flow1D.from_fixed_point(-1.5, 20.7)
for name, image in IMAGES.items():
    print(name, hashlib.sha256(green_filter(image, X, Y).tobytes()).hexdigest())
for case in CASES:
    out = green_filter(read_image(DATA_DIR / case.sample), case.x, case.y)
    print(case.key, hashlib.sha256(out.tobytes()).hexdigest())
"""
)


@CPU_CHECK
@X86
def test_green_filter_same_bytes_when_compiled_for_baseline_x86_64(tmp_path):
    env = dict(os.environ, NUMBA_CPU_NAME="x86-64", NUMBA_CACHE_DIR=str(tmp_path))
    env.pop("NUMBA_CPU_FEATURES", None)
    done = subprocess.run(
        [sys.executable, "-c", _GREEN_HASHES],
        env=env,
        capture_output=True,
        text=True,
        timeout=1200,
        check=True,
    )
    assert any(tmp_path.rglob("*.nbc")), "the subprocess did not compile its own kernels"
    here = subprocess.run(
        [sys.executable, "-c", _GREEN_HASHES], capture_output=True, text=True, timeout=1200
    )
    assert here.returncode == 0, here.stderr
    assert done.stdout == here.stdout and len(done.stdout.splitlines()) == 11
