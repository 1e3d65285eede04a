"""Where the 2D affine Green's frames' angle error comes from, and how long their blur is
(issue 22, part B).

The Green's frames of a rotation read a few percent above the requested angle by ECC and DIS
(docs/operator.md section 6, docs/validation.md), where the exact warp's read within 0.2 %. Two
suspects: the factorisation (three per-line shears about the fixed point) or the 1D operator's
own transfer function H(ω) = 1/(1 + iuω − (uω)²/2) (docs/operator.md, tests/test_transfer.py),
whose delay −arg H/ω exceeds u on fine texture. They are told apart by keeping the
factorisation (:func:`motionfx.engine.affine.decompose`'s passes, as they are) and replacing
what each pass does: an exact sub-pixel shift of every line (FFT phase ramp, so the passes'
product is the rotation itself) must give the exact warp's angle if the factorisation is right;
the linear model H(ω) of the operator, applied per line, must give the Green's angle if the
excess is the operator's. Neither replacement shares code with the recursion.

The blur's length: the 10–90 % width of the radial edges of a star, read along circles around
the centre, against the local displacement r·θ.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.ndimage import map_coordinates

from motionfx.engine.affine import (
    affine_green_filter,
    decompose,
    exact_affine_warp,
    rotation_flow,
)

from .test_affine import angle_and_scale, ecc_affine, texture


def passes_by(image: np.ndarray, A, b, model: str) -> np.ndarray:
    """``image`` through the shear passes of ``decompose`` (a rotation about its fixed point
    has no scale pass), each line of each pass multiplied in frequency by the exact shift
    e^(−iuω) (``model="shift"``) or by the operator's H(ω) (``"H"``), u that line's flow;
    lines padded with their edge values to three times their length."""
    out = np.asarray(image, np.float64)
    for p in decompose(out.shape, A, b):
        assert p.kind == "shear"
        lines = out if p.axis == 1 else out.T  # one line per row of `lines`
        u = p.shear * (np.arange(lines.shape[0]) - p.origin)[:, None]
        n = lines.shape[1]
        padded = np.pad(lines, ((0, 0), (n, n)), mode="edge")
        w = 2.0 * np.pi * np.fft.fftfreq(padded.shape[1])
        gain = (
            np.exp(-1j * u * w) if model == "shift" else 1.0 / (1.0 + 1j * u * w - (u * w) ** 2 / 2)
        )
        moved = np.real(np.fft.ifft(np.fft.fft(padded, axis=1) * gain, axis=1))[:, n : 2 * n]
        out = np.ascontiguousarray(moved if p.axis == 1 else moved.T)
    return out


@pytest.mark.parametrize("angle, centre", [(2.0, (128, 96)), (2.0, (-80, 96))])
def test_the_excess_angle_is_the_operators_transfer_function_not_the_factorisation(angle, centre):
    # measured (ECC, % of the angle), about the centre / outside the frame: the exact warp
    # -0.15 / +0.11 (test_affine's control); the same passes as exact shifts -0.10 / +0.12;
    # as H(w) +5.96 / +6.24; the Green's frames +5.85 / +6.29 (in one run; more cases in
    # docs/operator.md section 6)
    f1 = texture()
    A, b = rotation_flow(angle, centre)

    def error(frame):
        return 100.0 * (angle_and_scale(ecc_affine(f1, frame))[0] - angle) / angle

    shifted = error(passes_by(f1, A, b, "shift"))
    modelled = error(passes_by(f1, A, b, "H"))
    green = error(affine_green_filter(f1, A, b))
    assert abs(shifted) <= 0.5, shifted  # the factorisation is the rotation
    assert green >= 2.0  # the excess is there to explain (the test could not tell otherwise)
    assert abs(green - modelled) <= 0.5, (green, modelled)  # and H(w) explains it


def star(n: int = 321, sectors: int = 8) -> np.ndarray:
    """A star of ``sectors`` alternating sectors (50 and 200) about the centre, its radial edges
    every 360/sectors degrees, antialiased by 4×4 supersampling."""
    k = 4
    yy, xx = (np.mgrid[0 : n * k, 0 : n * k] + 0.5) / k - 0.5
    c = (n - 1) / 2
    angle = np.degrees(np.arctan2(c - yy, xx - c)) % 360
    fine = np.where((angle // (360 / sectors)) % 2 == 0, 200.0, 50.0)
    return fine.reshape(n, k, n, k).mean(axis=(1, 3))


def edge_width(image: np.ndarray, edge: float, radius: float, reach: float) -> float:
    """10–90 % width (px, along the circle of ``radius`` about the centre) of the step that sits
    at ``edge`` degrees (y up), read out to ``reach`` px either side."""
    c = (image.shape[0] - 1) / 2
    step = 0.125
    s = np.arange(-reach, reach, step)
    phi = math.radians(edge) + s / radius
    p = map_coordinates(image, [c - radius * np.sin(phi), c + radius * np.cos(phi)], order=1)
    p = (p - p.min()) / (p.max() - p.min())
    p = p if p[-1] > p[0] else p[::-1]
    i = j = len(p) // 2
    while i > 0 and p[i] > 0.1:
        i -= 1
    while j < len(p) - 1 and p[j] < 0.9:
        j += 1
    lo = i + (0.1 - p[i]) / (p[i + 1] - p[i])
    hi = j - 1 + (0.9 - p[j - 1]) / (p[j] - p[j - 1])
    return (hi - lo) * step


def test_the_blur_length_follows_the_local_displacement():
    # a 4 degree rotation about the centre of a 321 px star. Measured 10-90 % widths / r*theta
    # at r = 80, 120, 150: edge on the x axis 1.14, 1.12, 1.11 (motion along columns, two
    # shears of tan(theta/2)); on the y axis 1.67, 1.66, 1.66 (one shear of sin(theta) along
    # rows); on the diagonals 0.98, 0.96, 0.96 and 0.93, 0.91, 0.90. The exact warp's edges:
    # 1.3-2.2 px at every radius. A box blur of the displacement would give 0.8.
    theta = 4.0
    image = star()
    c = (image.shape[0] - 1) / 2
    A, b = rotation_flow(theta, (c, c))
    green = affine_green_filter(image, A, b)
    exact = exact_affine_warp(image, A, b)
    bounds = {0: (1.0, 1.25), 45: (0.85, 1.05), 90: (1.5, 1.8), 135: (0.8, 1.0)}
    for edge, (lo, hi) in bounds.items():
        for r in (80, 120, 150):
            d = r * math.radians(theta)
            w = edge_width(green, edge + theta, r, 2 * d + 8)
            assert lo <= w / d <= hi, (edge, r, w / d)
            assert edge_width(exact, edge + theta, r, 2 * d + 8) <= 2.5
