"""The exact matching operator M_U of eq. (8) against np.interp, separably, in the paper's frame."""

from __future__ import annotations

import numpy as np
import pytest

from motionfx import Flow1D, exact_warp


def reference(img: np.ndarray, x: Flow1D, y: Flow1D) -> np.ndarray:
    """f2(x, y) = f1((x − u0)/(1 + u1), (y − v0)/(1 + v2)) by 1D linear interpolation per axis."""
    h, w = img.shape[:2]
    cols, ys = np.arange(w, dtype=float), np.arange(h, dtype=float)
    out = np.apply_along_axis(lambda r: np.interp((cols - x.u0) / (1 + x.u1), cols, r), 1, img)
    up = out[::-1]  # rows bottom-up: index = y
    up = np.apply_along_axis(lambda c: np.interp((ys - y.u0) / (1 + y.u1), ys, c), 0, up)
    return up[::-1]


X, Y = Flow1D.from_fixed_point(-3.3, 20.5), Flow1D.from_fixed_point(2.2, 14.0)


def test_float64_is_exact():
    img = np.random.default_rng(0).random((30, 41, 3))
    np.testing.assert_allclose(exact_warp(img, X, Y), reference(img, X, Y), atol=1e-12)


@pytest.mark.parametrize("channels", [None, 1, 4, 6])
def test_float32_and_channel_counts(channels):
    shape = (30, 41) if channels is None else (30, 41, channels)
    img = np.random.default_rng(1).random(shape).astype(np.float32)
    out = exact_warp(img, X, Y)
    assert out.dtype == np.float32 and out.shape == shape
    np.testing.assert_allclose(out, reference(img.astype(float), X, Y), atol=2e-6)


def test_integers_are_rounded_and_a_missing_axis_is_not_warped():
    img = np.random.default_rng(2).integers(0, 65536, (30, 41), dtype=np.uint16)
    out = exact_warp(img, x=X)
    ref = reference(img.astype(float), X, Flow1D(0.0))
    assert out.dtype == np.uint16
    assert np.max(np.abs(out.astype(float) - np.rint(ref))) <= 1  # rounding of float32 ties
    assert np.array_equal(exact_warp(img), img)
