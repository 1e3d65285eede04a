"""Baselines against direct, slow implementations of their definitions, and their properties."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from scipy.signal import hilbert

from motionfx.engine.baselines import (
    METHODS,
    acha_peleg,
    apply_method,
    freeman_kernels,
    freeman_motion,
    freeman_phases,
    martinsen_parameters,
    martinsen_zoom,
)
from motionfx.engine.flow import Flow1D
from motionfx.engine.green import green_filter
from motionfx.engine.warp import exact_warp

H, W = 24, 32


@pytest.fixture
def image() -> np.ndarray:
    return np.random.default_rng(7).random((H, W, 3)).astype(np.float32)


def smooth_texture(shape, sigma=2.5, seed=3) -> np.ndarray:
    """Band-limited noise in [0, 1]: texture whose blur is measurable and whose warp is exact."""
    noise = np.random.default_rng(seed).random(shape).astype(np.float32)
    noise = cv2.GaussianBlur(noise, (0, 0), sigma)
    return (noise - noise.min()) / (noise.max() - noise.min())


# --------------------------------------------------------------------------------------------
# Acha–Peleg


def dense_gaussian_blur(a: np.ndarray, sigma: float, axis: int) -> np.ndarray:
    """Gaussian blur as a dense matrix product: untruncated weights (to ±12σ, past which they
    are below 1e-31), border replicated by clamping the index."""
    n = a.shape[axis]
    reach = int(math.ceil(12 * sigma))
    offsets = np.arange(-reach, reach + 1)
    weights = np.exp(-0.5 * (offsets / sigma) ** 2)
    weights /= weights.sum()
    matrix = np.zeros((n, n))
    for i in range(n):
        np.add.at(matrix[i], np.clip(i + offsets, 0, n - 1), weights)
    return np.moveaxis(np.tensordot(matrix, np.moveaxis(a, axis, 0), axes=1), 0, axis)


@pytest.mark.parametrize("sigma", [1.5, 5.0])
@pytest.mark.parametrize(
    "x, y",
    [
        (Flow1D(-2.0, 0.1), Flow1D(1.5, -0.05)),
        (Flow1D.from_fixed_point(-4.0, 16.0), None),
        (None, Flow1D(0.7, 0.0)),
    ],
)
def test_acha_peleg_is_warp_then_dense_gaussian(image, x, y, sigma):
    ref = image
    for axis, flow in ((1, x), (0, y)):
        if flow is not None:
            # The warp in float32, as the implementation does (OpenCV 5 interpolates float32
            # exactly but rounds float64 positions to 1/32 pixel).
            ref = exact_warp(ref.astype(np.float32), **{"x" if axis == 1 else "y": flow})
            ref = dense_gaussian_blur(ref.astype(np.float64), sigma, axis)
    out = acha_peleg(image, x, y, sigma=sigma)
    assert out.dtype == image.dtype and out.shape == image.shape
    # The implementation cuts the kernel at 4σ: the dropped tail holds 6.3e-5 of the mass,
    # renormalised away, so on values in [0, 1] the two differ by at most ~1.3e-4.
    np.testing.assert_allclose(out, ref, atol=2e-4)


def test_acha_peleg_integer_input_is_rounded_once(image):
    u8 = np.rint(image * 255).astype(np.uint8)
    x = Flow1D(-2.0, 0.1)
    expected = np.clip(np.rint(acha_peleg(u8.astype(np.float32), x, x, 2.0)), 0, 255)
    out = acha_peleg(u8, x, x, 2.0)
    assert out.dtype == np.uint8
    np.testing.assert_array_equal(out, expected)


def test_acha_peleg_translation_is_a_gaussian_of_the_shifted_image(image):
    # u1 = 0, integer u0: the warp is an exact shift, so the result is a pure Gaussian of the
    # shifted image — the blur does not depend on position.
    shifted = np.concatenate([np.repeat(image[:, :1], 3, axis=1), image[:, :-3]], axis=1)
    ref = dense_gaussian_blur(shifted.astype(np.float64), 2.0, axis=1)
    np.testing.assert_allclose(acha_peleg(image, Flow1D(3.0, 0.0), None, 2.0), ref, atol=2e-4)


def blob_spreads(row: np.ndarray, centres, reach=12) -> np.ndarray:
    """Standard deviation of the mass of ``row`` around each centre (within ±reach)."""
    spreads = []
    for c in centres:
        idx = np.arange(c - reach, c + reach + 1)
        w = row[idx]
        mean = (w * idx).sum() / w.sum()
        spreads.append(math.sqrt((w * (idx - mean) ** 2).sum() / w.sum()))
    return np.array(spreads)


def test_acha_peleg_blur_is_the_same_everywhere_martinsen_grows():
    # Points at distances 6…86 from the fixed point x_U = 4 of a zoom: the Acha–Peleg spread
    # is σ everywhere, plus the warp's linear interpolation: a tent of half-width 1 + u1
    # sampled on the pixel grid, variance ≤ 1/4 (two equal taps; computed), so
    # σ ≤ spread ≤ √(σ² + 1/4). The Martinsen spread grows with the distance.
    width, sigma = 112, 2.0
    impulses = np.zeros((3, width), np.float64)
    sources = np.array([10, 30, 50, 70, 90])
    impulses[:, sources] = 1.0
    flow = Flow1D.from_fixed_point(-0.25, 4.0)  # u1 = 0.0625, as in Fig. 8
    out = acha_peleg(impulses, flow, None, sigma)[1]
    landed = np.rint(4.0 + (sources - 4.0) * (1 + flow.u1)).astype(int)
    spreads = blob_spreads(out, landed)
    assert np.all(spreads >= sigma - 0.02) and np.all(spreads <= math.sqrt(sigma**2 + 0.25) + 1e-3)
    assert np.ptp(spreads) < 0.05

    zoom = martinsen_zoom(impulses, (4.0, 1.0), 7, inward=True)[1]
    grows = blob_spreads(zoom, sources)
    assert np.all(np.diff(grows) > 0.1)


# --------------------------------------------------------------------------------------------
# Martinsen


def bilinear(img: np.ndarray, col: float, row: float) -> np.ndarray:
    c0, r0 = int(math.floor(col)), int(math.floor(row))
    fc, fr = col - c0, row - r0
    c1, r1 = min(c0 + 1, img.shape[1] - 1), min(r0 + 1, img.shape[0] - 1)
    return (1 - fr) * ((1 - fc) * img[r0, c0] + fc * img[r0, c1]) + fr * (
        (1 - fc) * img[r1, c0] + fc * img[r1, c1]
    )


def martinsen_reference(img, center, length, step, inward, quantise):
    """The definition, pixel by pixel and sample by sample. ``quantise`` rounds the sample
    positions to 1/32 pixel, as OpenCV's remap does, to compare tightly."""
    img = img.astype(np.float64)
    height, width = img.shape[:2]
    c_col, c_row = center[0], height - 1 - center[1]
    out = img.copy()
    for r in range(height):
        for c in range(width):
            total, count = np.zeros(img.shape[2:]), 0
            for i in range(length):
                f = 1 - step * i if inward else 1 + step * i
                q_col, q_row = c_col + (c - c_col) * f, c_row + (r - c_row) * f
                if not (0 <= q_col <= width - 1 and 0 <= q_row <= height - 1):
                    break
                if quantise:
                    q_col = round(float(np.float32(q_col)) * 32) / 32
                    q_row = round(float(np.float32(q_row)) * 32) / 32
                total += bilinear(img, q_col, q_row)
                count += 1
            if count:
                out[r, c] = total / count
    return out


@pytest.mark.parametrize(
    "center, length, step, inward",
    [
        ((13.3, 9.7), 7, 0.02, False),  # inside, the plug-in's step
        ((13.3, 9.7), 9, 0.05, True),  # inward, 9 samples up to 40 % of the way to c
        ((-6.5, 30.2), 6, 0.07, False),  # outside the image: many rays leave early
        ((20.0, 4.0), 30, 0.05, True),  # inward past c (1 − step·i < 0): rays cross over
    ],
)
def test_martinsen_matches_the_definition(image, center, length, step, inward):
    out = martinsen_zoom(image, center, length, step=step, inward=inward)
    assert out.dtype == image.dtype and out.shape == image.shape
    exact = martinsen_reference(image, center, length, step, inward, quantise=False)
    quantised = martinsen_reference(image, center, length, step, inward, quantise=True)
    # OpenCV 5 interpolates float32 exactly; OpenCV 4 (and float64) rounds positions to 1/32
    # pixel. Whichever it does, with the same positions the only differences are float32
    # roundings of sums of a few values in [0, 1]: 1e-5 is a hundred times their size.
    assert min(np.abs(out - exact).max(), np.abs(out - quantised).max()) < 1e-5
    # And against exact positions in any case: a position error ≤ 1/64 pixel per axis moves a
    # bilinear value by at most 2/64 of the largest neighbour difference (≤ 1 here).
    np.testing.assert_allclose(out, exact, atol=1 / 32)


def test_martinsen_uint8_and_gray(image):
    u8 = np.rint(image * 255).astype(np.uint8)
    out = martinsen_zoom(u8[..., 1], (10, 10), 7)
    assert out.dtype == np.uint8 and out.shape == (H, W)
    refs = [
        martinsen_reference(u8[..., 1:2], (10, 10), 7, 0.02, False, quantise=q)[..., 0]
        for q in (False, True)
    ]
    # One rounding of the mean: off by at most 1 where the float mean is near a half.
    assert min(np.abs(out.astype(int) - np.rint(ref)).max() for ref in refs) <= 1


def test_martinsen_length_one_is_identity(image):
    np.testing.assert_array_equal(martinsen_zoom(image, (5, 5), 1), image)


def test_martinsen_blur_is_zero_at_the_centre_and_grows_with_distance():
    img = smooth_texture((64, 80, 3), sigma=1.0)
    cx, cy = 30, 25  # paper's frame: column 30, row 64 − 1 − 25 = 38
    out = martinsen_zoom(img, (cx, cy), 7)
    row, col = 63 - cy, cx
    np.testing.assert_allclose(out[row, col], img[row, col], atol=1e-6)
    rr, cc = np.mgrid[:64, :80]
    dist = np.hypot(rr - row, cc - col)
    change = np.abs(out - img).mean(axis=2)
    rings = [change[(dist >= d - 2) & (dist < d + 2)].mean() for d in (4, 10, 16, 22)]
    assert np.all(np.diff(rings) > 0), rings
    assert change[row, col] < 0.05 * rings[-1]


def test_martinsen_centre_is_in_the_papers_frame():
    img = smooth_texture((40, 40, 3), sigma=1.0)
    out = martinsen_zoom(img, (10.0, 30.0), 9)
    # (x, y) = (10, 30) is row 40 − 1 − 30 = 9: unchanged there, blurred at the y-down row 30.
    np.testing.assert_allclose(out[9, 10], img[9, 10], atol=1e-6)
    assert np.abs(out[30, 10] - img[30, 10]).max() > 1e-3


# --------------------------------------------------------------------------------------------
# Freeman, Adelson & Heeger


def test_freeman_odd_kernel_is_the_hilbert_transform_of_the_even_one():
    sigma = 2.0
    even, odd = freeman_kernels(0.0, sigma)
    r = even.shape[0] // 2
    # Along u on a fine, long grid, the FFT Hilbert transform of the continuous even profile.
    u = np.arange(-20000, 20001) * 0.01
    profile = (1 - (u / sigma) ** 2) * np.exp(-0.5 * (u / sigma) ** 2)
    h = np.imag(hilbert(profile))
    at = np.searchsorted(u, np.arange(-r, r + 1) - 1e-9)
    big = np.abs(profile[at]) > 0.1
    scale = np.median(even[r][big] / profile[at][big])
    # The even row is the profile times a constant, up to the removed DC (≤ 1e-3 relative);
    # the odd row is the same constant times the Hilbert transform, exactly.
    np.testing.assert_allclose(even[r], scale * profile[at], atol=2e-3 * abs(scale))
    np.testing.assert_allclose(odd[r], scale * h[at], atol=1e-5 * abs(scale))
    assert abs(even.sum()) < 1e-12 and abs(odd.sum()) < 1e-12


def grating_fit(response: np.ndarray, s: np.ndarray, omega: float) -> tuple[float, float]:
    """Amplitude and phase ψ of response ≈ A·cos(ω s − ψ), by least squares."""
    basis = np.stack([np.cos(omega * s), np.sin(omega * s)], axis=1)
    a, b = np.linalg.lstsq(basis, response, rcond=None)[0]
    return math.hypot(a, b), math.atan2(b, a)


@pytest.mark.parametrize("omega_rel", [0.6, 1.0, 1.4])
def test_freeman_pair_is_in_quadrature_with_unit_peak_gain(omega_rel):
    sigma = 2.0
    omega = omega_rel * math.sqrt(2) / sigma
    cols = np.arange(160.0)
    img = np.tile(np.cos(omega * cols), (6, 1))
    interior = slice(30, 130)  # away from the replicated ends (kernel radius 12)
    amp, psi = [], []
    for phase in (0.0, math.pi / 2):
        band = (freeman_motion(img, 0.0, phase, sigma) - img)[3, interior]
        a, p = grating_fit(band, cols[interior], omega)
        amp.append(a)
        psi.append(p)
    # Theory: gain (σω)²·e^(1 − σ²ω²/2)/2 (1 at the peak); measured within 1 %.
    gain = (sigma * omega) ** 2 * math.exp(1 - (sigma * omega) ** 2 / 2) / 2
    assert amp[0] == pytest.approx(gain, rel=0.01)
    assert amp[1] == pytest.approx(amp[0], rel=0.03)
    assert abs(psi[0]) < 1e-3 and psi[1] == pytest.approx(math.pi / 2, abs=1e-3)


@pytest.mark.parametrize("theta", [0.0, 90.0, 180.0, 45.0])
def test_freeman_phase_moves_the_band_along_theta(theta):
    # A grating along θ; at phase φ its band is cos(ω s − φ): it has moved by φ/ω along +θ.
    sigma, phase = 2.0, 1.0
    omega = math.sqrt(2) / sigma
    rows, cols = np.mgrid[:64, :64].astype(np.float64)
    x, y = cols, 63 - rows  # the paper's frame
    t = math.radians(theta)
    s = x * math.cos(t) + y * math.sin(t)
    img = np.cos(omega * s)
    band = freeman_motion(img, theta, phase, sigma) - img
    inner = (slice(16, 48), slice(16, 48))
    _, psi = grating_fit(band[inner].ravel(), s[inner].ravel(), omega)
    assert psi == pytest.approx(phase, abs=0.02)


def test_freeman_cycle_averages_to_the_input(image):
    # No displacement: over a whole cycle of phases the frames average to the input.
    frames = [freeman_motion(image, 30.0, p, 1.5) for p in freeman_phases(8)]
    np.testing.assert_allclose(np.mean(frames, axis=0), image, atol=1e-5)
    assert np.abs(frames[0] - frames[2]).max() > 0.1  # and the frames do differ


def test_freeman_integer_output_is_clipped(image):
    u8 = np.rint(image * 255).astype(np.uint8)
    out = freeman_motion(u8, 0.0, 0.3, 1.5, amplitude=4.0)
    ref = freeman_motion(u8.astype(np.float32), 0.0, 0.3, 1.5, amplitude=4.0)
    assert out.dtype == np.uint8 and ref.min() < 0 and ref.max() > 255
    np.testing.assert_array_equal(out, np.clip(np.rint(ref), 0, 255))


def test_freeman_phases():
    p = freeman_phases(6)
    np.testing.assert_allclose(p, np.arange(6) * math.pi / 3)
    with pytest.raises(ValueError):
        freeman_phases(0)


# --------------------------------------------------------------------------------------------
# Every method, and the mapping by name

ZOOM = Flow1D.from_fixed_point(-2.0, 16.0)
ZOOM_Y = Flow1D.from_fixed_point(-1.5, 10.0)  # u1 = 0.15 > 0.125 of ZOOM


@pytest.mark.parametrize("name", METHODS)
@pytest.mark.parametrize("dtype", [np.uint8, np.float32])
def test_constant_image_stays_constant(name, dtype):
    value = 77 if dtype == np.uint8 else 0.3
    img = np.full((H, W, 3), value, dtype)
    out = apply_method(name, img, ZOOM, ZOOM_Y, index=1, n_frames=4)
    assert out.dtype == img.dtype
    if dtype == np.uint8:
        np.testing.assert_array_equal(out, img)
    else:
        # Unit-sum (or zero-sum) kernels in float32: a few ulps of 0.3, far below 1e-5.
        np.testing.assert_allclose(out, img, atol=1e-5)


def test_apply_method_maps_to_the_functions(image):
    np.testing.assert_array_equal(
        apply_method("exact", image, ZOOM, ZOOM_Y), exact_warp(image, ZOOM, ZOOM_Y)
    )
    np.testing.assert_array_equal(
        apply_method("acha-peleg", image, ZOOM, None, options={"sigma": 2.0}),
        acha_peleg(image, ZOOM, None, 2.0),
    )
    np.testing.assert_array_equal(
        apply_method("martinsen", image, ZOOM, ZOOM_Y),
        martinsen_zoom(image, (16.0, 10.0), 16, inward=True),  # 1 + 2·0.15/0.02,
    )
    # Freeman: θ from the mean flow (here uniform), phase 2π·index/n_frames.
    for x, y, theta in [
        (Flow1D(3.0), None, 0.0),
        (None, Flow1D(2.0), 90.0),
        (Flow1D(-1.0), Flow1D(1.0), 135.0),
    ]:
        np.testing.assert_allclose(  # θ from atan2 may be off by an ulp
            apply_method("freeman", image, x, y, index=3, n_frames=8),
            freeman_motion(image, theta, 3 * math.pi / 4),
            atol=1e-6,
        )


def test_apply_method_green(image):
    np.testing.assert_array_equal(
        apply_method("green", image, ZOOM, ZOOM_Y), green_filter(image, ZOOM, ZOOM_Y)
    )


@pytest.mark.parametrize("name", METHODS)
def test_no_motion_is_the_input(image, name):
    out = apply_method(name, image, Flow1D(0.0), None, index=2, n_frames=5)
    np.testing.assert_array_equal(out, image)


def test_martinsen_parameters_rule():
    fig8 = Flow1D.from_fixed_point(-4.0, 64.0)  # u1 = 0.0625
    assert martinsen_parameters((128, 128, 3), fig8, fig8) == ((64.0, 64.0), 7, True)
    zoom_out = Flow1D.from_fixed_point(2.0, 64.0)  # Fig. 13: u1 = −0.03125
    assert martinsen_parameters((128, 128), zoom_out, None) == ((64.0, 64.0), 4, False)
    assert martinsen_parameters((100, 60), None, Flow1D(1.0)) == ((30.0, 50.0), 1, False)


@pytest.mark.parametrize("u0", [-2.0, 2.0])
def test_martinsen_default_direction_follows_the_warp(u0):
    # Zoom in (u0 < 0 at x_U = 32: u1 > 0) or out: the default direction puts the samples on
    # the side the content comes from, so it is closer to the exact warp than the other one.
    img = smooth_texture((64, 64, 3))
    flow = Flow1D.from_fixed_point(u0, 32.0)
    warped = exact_warp(img, flow, flow)
    center, length, inward = martinsen_parameters(img.shape, flow, flow)
    assert inward == (flow.u1 > 0)
    chosen = np.abs(martinsen_zoom(img, center, length, inward=inward) - warped).mean()
    other = np.abs(martinsen_zoom(img, center, length, inward=not inward) - warped).mean()
    assert chosen < 0.3 * other  # measured: 0.10 (zoom in), 0.16 (zoom out)


def test_apply_method_rejects_unknown_names_and_options(image):
    with pytest.raises(ValueError, match="allowed: green, exact, acha-peleg"):
        apply_method("blur", image, ZOOM, None)
    with pytest.raises(ValueError, match="no option 'length'; allowed: sigma"):
        apply_method("acha-peleg", image, ZOOM, None, options={"length": 3})


@pytest.mark.parametrize(
    "call",
    [
        lambda im: acha_peleg(im, ZOOM, None, sigma=-1),
        lambda im: martinsen_zoom(im, (1, 2), 0),
        lambda im: martinsen_zoom(im, (1, 2), 3, step=0),
        lambda im: martinsen_zoom(im, (1,), 3),
        lambda im: freeman_motion(im, sigma=0),
        lambda im: freeman_motion(im, phase=float("nan")),
    ],
)
def test_bad_arguments(image, call):
    with pytest.raises(ValueError):
        call(image)
