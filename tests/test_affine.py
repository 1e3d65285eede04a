"""The 2D affine Green's filter (motionfx.engine.affine) against references that share no code
with it: the separable filter for separable flows, OpenCV's ``findTransformECC``
(``MOTION_AFFINE``) and a least-squares affine fit of OpenCV's DIS optical flow for the
motion, the exact warp and a structure tensor for the blur's orientation."""

from __future__ import annotations

import functools
import math

import cv2
import numpy as np
import pytest

from motionfx import Flow1D, exact_warp, green_filter
from motionfx.engine.affine import (
    affine_green_filter,
    decompose,
    exact_affine_warp,
    rotation_flow,
)


@functools.cache
def texture(h: int = 192, w: int = 256) -> np.ndarray:
    """A multi-scale texture (octaves of cubic-interpolated noise, 2 to 32 px), 0..255 float64:
    structure at every scale for the estimators' pyramids."""
    rng = np.random.default_rng(0)
    t = sum(
        cv2.resize(
            rng.random((h // k + 2, w // k + 2)),
            (w + 2 * k, h + 2 * k),
            interpolation=cv2.INTER_CUBIC,
        )[k : k + h, k : k + w]
        for k in (2, 4, 8, 16, 32)
    )
    return 255.0 * (t - t.min()) / np.ptp(t)


def ecc_affine(f1: np.ndarray, f2: np.ndarray) -> np.ndarray:
    """The 2×3 image-coordinate map W with f2(W·p) ≈ f1(p), by ECC on a 4-level pyramid."""
    warp = np.eye(2, 3, dtype=np.float32)
    a, b = f1.astype(np.float32), f2.astype(np.float32)
    criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 200, 1e-8)
    for k in (8, 4, 2, 1):
        ak = cv2.resize(a, None, fx=1 / k, fy=1 / k, interpolation=cv2.INTER_AREA)
        bk = cv2.resize(b, None, fx=1 / k, fy=1 / k, interpolation=cv2.INTER_AREA)
        mask = np.zeros(ak.shape, np.uint8)
        m = max(2, ak.shape[0] // 8)
        mask[m:-m, m:-m] = 1
        w = warp.copy()
        w[:, 2] /= k
        _, w = cv2.findTransformECC(ak, bk, w, cv2.MOTION_AFFINE, criteria, mask, 3)
        w[:, 2] *= k
        warp = w
    return warp.astype(np.float64)


def dis_affine(f1: np.ndarray, f2: np.ndarray) -> np.ndarray:
    """The same map from DIS optical flow (p → p + flow(p)), least squares over the interior."""
    lo, hi = min(f1.min(), f2.min()), max(f1.max(), f2.max())
    q = lambda f: np.clip((f - lo) / (hi - lo) * 255.0, 0, 255).astype(np.uint8)
    flow = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM).calc(q(f1), q(f2), None)
    h, w = f1.shape
    r, c = np.indices((h, w))
    m = h // 6
    inner = (slice(m, h - m), slice(m, w - m))
    x = np.stack([c[inner].ravel(), r[inner].ravel(), np.ones(c[inner].size)], 1)
    to_c = (c + flow[..., 0])[inner].ravel()
    to_r = (r + flow[..., 1])[inner].ravel()
    return np.array([np.linalg.lstsq(x, t, rcond=None)[0] for t in (to_c, to_r)])


def angle_and_scale(w: np.ndarray) -> tuple[float, float]:
    """Rotation (degrees, counter-clockwise in the paper's y-up frame) and scale of a 2×3 map
    in image coordinates (rows down: the image's angle is the paper's negated)."""
    angle = -math.degrees(math.atan2(w[1, 0] - w[0, 1], w[0, 0] + w[1, 1]))
    return angle, math.sqrt(np.linalg.det(w[:, :2]))


def test_a_separable_flow_is_the_separable_filter():
    img = texture(48, 64)
    x, y = Flow1D(-3.0, 0.05), Flow1D(2.0, -0.03)
    A, b = [[x.u1, 0.0], [0.0, y.u1]], [x.u0, y.u0]
    assert [p.kind for p in decompose(img.shape, A, b)] == ["scale", "scale"]
    # measured 3.3e-15 of the range (the flows differ by the rounding of the centre's algebra)
    assert np.max(
        np.abs(affine_green_filter(img, A, b) - green_filter(img, x, y))
    ) <= 1e-12 * np.ptp(img)
    assert np.max(np.abs(exact_affine_warp(img, A, b) - exact_warp(img, x, y))) <= 1e-9
    move = affine_green_filter(img, np.zeros((2, 2)), [1.5, -2.0])
    assert np.max(np.abs(move - green_filter(img, Flow1D(1.5), Flow1D(-2.0)))) <= 1e-12 * np.ptp(
        img
    )


# (angle per frame, centre in the paper's frame, scale): a centre in the frame, one off
# centre, one outside the frame (left of it); scale 1.03 is the vortex's spiral
MOTIONS = [
    (10.0, (128.0, 96.0), 1.03),
    (5.0, (60.0, 140.0), 1.0),
    (2.0, (-80.0, 96.0), 1.0),
]


@pytest.mark.parametrize("angle, centre, scale", MOTIONS)
def test_both_estimators_recover_the_rotation(angle, centre, scale):
    f1 = texture()
    A, b = rotation_flow(angle, centre, scale)
    green = affine_green_filter(f1, A, b)
    for estimate in (ecc_affine, dis_affine):
        got_angle, got_scale = angle_and_scale(estimate(f1, green))
        # Measured over 0.5-10° at the three centres, scale 1 and 1.03 (docs/operator.md,
        # section 6): the Green's frames' angle +0.0 to +6.7 % (ECC) and -5.5 to +7.4 % (DIS),
        # worst +12.2 % (0.061°) at 0.5° about the outside centre; the exact warps' angle
        # within 0.2 % for ECC (2.1 % at 0.5°). The excess is the one the separable frames
        # show in docs/validation.md (+2.5 to +5.9 % on u1, v2): the filter's phase lag on
        # fine texture, not the factorisation.
        assert got_angle == pytest.approx(angle, rel=0.10, abs=0.05), estimate.__name__
        assert got_scale == pytest.approx(scale, rel=0.03), estimate.__name__
        sharp_angle, sharp_scale = angle_and_scale(estimate(f1, exact_affine_warp(f1, A, b)))
        if centre[0] > 0:  # the exact warp, the estimators' own precision
            assert sharp_angle == pytest.approx(angle, rel=0.01, abs=0.02), estimate.__name__


def _paper_matrix(w: np.ndarray) -> np.ndarray:
    """A of eq. (16) from a 2×3 image-coordinate map (rows down: the off-diagonal terms flip)."""
    return np.array([[w[0, 0], -w[0, 1]], [-w[1, 0], w[1, 1]]]) - np.eye(2)


@pytest.mark.parametrize("A", [[[0.0, 0.06], [0.0, 0.0]], [[0.02, 0.04], [-0.03, 0.01]]])
def test_both_estimators_recover_a_shear_and_a_general_flow(A):
    f1 = texture()
    A = np.array(A)
    b = -A @ np.array([128.0, 96.0])  # about the frame's centre
    green = affine_green_filter(f1, A, b)
    for estimate in (ecc_affine, dis_affine):
        got = _paper_matrix(estimate(f1, green))
        # measured: every coefficient within 0.0025 (u2 = 0.06 found as 0.0624-0.0625; the
        # exact warp's within 0.0002), the same few-percent excess as the rotations
        assert np.max(np.abs(got - A)) < 0.004, (estimate.__name__, got)


def test_the_estimators_tell_a_wrong_angle():
    f1 = texture()
    A, b = rotation_flow(5.0, (128.0, 96.0))
    green = affine_green_filter(f1, A, b)
    got, _ = angle_and_scale(ecc_affine(f1, green))
    assert abs(got - 5.0) < 0.5 and abs(got - 6.0) > 0.5  # 20 % off would show


def blur_orientation(angle: float, radius: float, n: int = 8) -> list[tuple[float, float]]:
    """(angle error in degrees, coherence) of the blur at ``n`` positions on a circle about
    the centre, position k at 360°·k/n counter-clockwise from +x.

    The blur is the difference between the filtered frame and the exact warp of a fine
    isotropic texture (noise blurred by σ = 1.2 px): a blur along e takes out the texture's
    gradients along e, so the difference's gradients point along e. Its direction is the
    principal eigenvector of the difference's structure tensor in a 25×25 window, compared
    with the rotation's tangent there; the coherence (λ1 − λ2)/(λ1 + λ2) says how line-like
    the blur is (0: isotropic)."""
    rng = np.random.default_rng(1)
    f1 = cv2.GaussianBlur(rng.random((192, 256)), (0, 0), 1.2) * 255.0
    h, w = f1.shape
    cr, cc = (h - 1) / 2, (w - 1) / 2
    A, b = rotation_flow(angle, (cc, h - 1 - cr))
    d = affine_green_filter(f1, A, b) - exact_affine_warp(f1, A, b)
    gy, gx = np.gradient(d)
    found = []
    for k in range(n):
        phi = 2 * math.pi * k / n
        r, c = int(round(cr - radius * math.sin(phi))), int(round(cc + radius * math.cos(phi)))
        tangent = math.degrees(math.atan2(-math.cos(phi), -math.sin(phi))) % 180.0  # image axes
        win = (slice(r - 12, r + 13), slice(c - 12, c + 13))
        jxx, jyy, jxy = (gx[win] ** 2).sum(), (gy[win] ** 2).sum(), (gx[win] * gy[win]).sum()
        got = math.degrees(0.5 * math.atan2(2 * jxy, jxx - jyy)) % 180.0
        coherence = math.hypot(jxx - jyy, 2 * jxy) / (jxx + jyy)
        found.append((abs((got - tangent + 90.0) % 180.0 - 90.0), coherence))
    return found


def test_the_blur_follows_the_rotation_tangent_on_the_axes():
    found = blur_orientation(6.0, 40.0)
    on_axes, diagonal = found[0::2], found[1::2]
    # Measured at 6°/frame, radius 40 px: on the axes 6.7-22.1° from the tangent with
    # coherence 0.28-0.47 (3°-10°, radius 40 and 70: 0.5-25.5°, one of 54° at 10°, 70 px
    # where the coherence is 0.04). Between the axes the blur is a blur along columns and
    # one along rows in succession, not a diagonal line: coherence 0.06-0.22 and no
    # reliable direction (18-37° here). docs/operator.md, section 6, has the table.
    assert max(e for e, _ in on_axes) < 25.0, found
    assert min(c for _, c in on_axes) > 0.25, found
    assert max(c for _, c in diagonal) < min(c for _, c in on_axes), found


def test_no_blur_at_the_fixed_point():
    f1 = texture()
    A, b = rotation_flow(8.0, (128.0, 96.0))
    d = np.abs(affine_green_filter(f1, A, b) - exact_affine_warp(f1, A, b))
    r, c = 191 - 96, 128
    at_centre = d[r - 2 : r + 3, c - 2 : c + 3].mean()
    away = d[r - 2 : r + 3, c + 48 : c + 53].mean()
    assert at_centre < 0.05 * away, (at_centre, away)


def test_dtypes_and_channels():
    img = np.clip(texture(40, 50), 0, 255).astype(np.uint8)
    bgr = np.dstack([img, 255 - img, img // 2])
    A, b = rotation_flow(7.0, (25.0, 20.0))
    out = affine_green_filter(bgr, A, b)
    assert out.dtype == np.uint8 and out.shape == bgr.shape
    ref = affine_green_filter(bgr.astype(np.float64), A, b)
    assert np.max(np.abs(out - np.clip(np.rint(ref), 0, 255))) <= 1
    assert exact_affine_warp(bgr, A, b).dtype == np.uint8


@pytest.mark.parametrize(
    "A, b, message",
    [
        ([[-1.0, 0.0], [0.0, 0.0]], [0, 0], "singular or mirrors"),
        ([[-2.0, 0.0], [0.0, 0.0]], [0, 0], "singular or mirrors"),
        (rotation_flow(120.0, (0, 0))[0], [0, 0], "rotates by 120°"),
        ([[np.nan, 0.0], [0.0, 0.0]], [0, 0], "finite"),
        ([[0.0, 0.0], [0.0, 0.0]], [np.inf, 0], "finite"),
        ([[2.5, 0.1], [0.0, 0.0]], [0, 0], "scale along x"),
        ([[0.0], [0.0]], [0, 0], "2×2"),
    ],
)
def test_bad_flows_are_refused_in_one_sentence(A, b, message):
    with pytest.raises(ValueError, match=message):
        affine_green_filter(np.zeros((8, 8)), A, b)
