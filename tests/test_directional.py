"""The directional filter (eq. 4 along θ) against a line integral of the bilinear image.

The reference shares no code with motionfx.engine.directional: for each checked pixel it
integrates g(t)·f1(p − t·e) with Simpson's rule on 200 001 points, f1 sampled along the line
by ``scipy.ndimage.map_coordinates`` (order 1, nearest: bilinear, edge pixels beyond).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import simpson
from scipy.ndimage import map_coordinates

from motionfx import Flow1D, directional_green_filter, green_filter

NOISE = np.random.default_rng(1).random((48, 64))  # pixel-scale noise, range ~1


def line_integral(f: np.ndarray, u: float, theta: float, r: int, c: int) -> float:
    t = math.radians(theta)
    cs, sn = math.cos(t), math.sin(t)
    dominant = max(abs(cs), abs(sn))
    sign = 1.0 if u > 0 else -1.0
    ex, ey = sign * cs / dominant, sign * sn / dominant  # per unit of |u| (the docstring)
    a = abs(u)
    tt = np.linspace(0.0, 30.0 * a, 200_001)
    g = (2.0 / a) * np.exp(-tt / a) * np.sin(tt / a)
    values = map_coordinates(f, [r + tt * ey, c - tt * ex], order=1, mode="nearest")
    return float(simpson(g * values, x=tt))


@pytest.mark.parametrize("theta", [30, 100, 135, 250])
@pytest.mark.parametrize("u", [3.0, -2.0])
def test_agrees_with_the_line_integral_on_pixel_scale_noise(theta, u):
    got = directional_green_filter(NOISE, u, theta)
    rng = np.random.default_rng(int(theta) * 7 + int(u * 10))
    points = [(int(rng.integers(0, 48)), int(rng.integers(0, 64))) for _ in range(12)]
    points += [(0, 0), (47, 63), (0, 63), (47, 0)]  # corners: the replicated border
    err = max(abs(got[r, c] - line_integral(NOISE, u, theta, r, c)) for r, c in points)
    # Measured: 2.5e-7 to 2.1e-6 of the range (the shear-filter-shear filter it replaces:
    # 3.8 % to 13.8 % on the same noise). 1 % is the bound; 1e-4 is 50 times the worst.
    assert err <= 1e-4 * np.ptp(NOISE)


def test_a_wrong_motion_is_seen():
    got = directional_green_filter(NOISE, 3.0, 30.0)
    err = max(abs(got[r, 30] - line_integral(NOISE, 3.0, 33.0, r, 30)) for r in range(10, 40, 3))
    assert err > 1e-2  # 3° off is 100 times the bound above


def test_axis_directions_are_the_separable_filter():
    for theta, x, y in (
        (0.0, Flow1D(1.5), None),
        (90.0, None, Flow1D(1.5)),
        (180.0, Flow1D(-1.5), None),
    ):
        got = directional_green_filter(NOISE, 1.5, theta)
        # along an axis the 1D recursion itself (the kernel's quadrature would be 1.4e-6 off)
        assert np.max(np.abs(got - green_filter(NOISE, x, y))) < 1e-12
    near = directional_green_filter(NOISE, 1.5, 1e-3)  # just off the axis: the kernel
    assert np.max(np.abs(near - green_filter(NOISE, Flow1D(1.5)))) < 1e-3


def test_float64_is_not_quantised_and_dtypes_are_kept():
    got = directional_green_filter(NOISE, 2.0, 40.0)
    assert got.dtype == np.float64
    # a 1/32-pixel grid would put errors of ~1e-3 on noise; float32 agrees to its rounding
    f32 = directional_green_filter(NOISE.astype(np.float32), 2.0, 40.0)
    assert f32.dtype == np.float32 and np.max(np.abs(f32 - got)) < 1e-5
    u8 = (NOISE * 255).astype(np.uint8)
    assert directional_green_filter(np.dstack([u8] * 5), 2.0, 40.0).dtype == np.uint8


def test_borders_replicate_and_constants_stay():
    flat = np.full((20, 30, 3), 77.0)
    assert np.max(np.abs(directional_green_filter(flat, 5.0, 20.0) - 77.0)) < 1e-9
    assert directional_green_filter(NOISE, 0.0, 20.0).tolist() == NOISE.tolist()


@pytest.mark.parametrize("u, theta", [(math.nan, 0.0), (1.0, math.inf), (500.0, 0.0)])
def test_bad_arguments(u, theta):
    with pytest.raises(ValueError):
        directional_green_filter(NOISE, u, theta)
