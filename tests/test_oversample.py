"""The oversampled Green's filter (issue 26, item 5): fine texture near a fixed point.

References that do not share the filter's reading of the input between samples:

- the analytic warp of a sinusoid, cos(2πf·(x_U + (x − x_U)/(1 + u1)) + φ): the band-limited
  answer (f/(1 + u1) stays under 0.5 cycles/px for every case here, so it needs no low-pass);
- the operator applied to the *continuous* sinusoid: the same exact pass on 32 analytic samples
  per pixel, read at the pixels (the filter's own blur and delay, without the piecewise-linear
  reading of 1-px samples; at 32 samples per pixel that reading costs < 2e-4 RMS at 0.3 c/px).
"""

from __future__ import annotations

import numpy as np
import pytest

from motionfx import Flow1D, exact_warp, green_filter, green_filter_1d
from motionfx.engine.baselines import apply_method
from motionfx.engine.oversample import MAX_FACTOR, green_filter_oversampled, spline_upsample

N = 256
FINE = 32
PHASES = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
X = np.arange(N, dtype=np.float64)


def _sine(x, f, phase):
    return np.cos(2 * np.pi * f * x + phase)


def _continuous(flow: Flow1D, f: float, phase: float) -> np.ndarray:
    fine = np.arange(FINE * (N - 1) + 1) / FINE
    return green_filter_1d(_sine(fine, f, phase), Flow1D(FINE * flow.u0, flow.u1))[::FINE]


def _rms_near(flow: Flow1D, f: float, factor: int, radius: float = 3.0) -> tuple[float, float]:
    """RMS over 8 phases within ``radius`` px of x_U: (against the analytic warp, against the
    operator on the continuous sinusoid)."""
    xu = flow.fixed_point
    near = np.abs(X - xu) <= radius
    warp, cont = [], []
    for phase in PHASES:
        row = _sine(X, f, phase)[None, :]
        out = green_filter_oversampled(row, x=flow, factor=factor)[0]
        exact = _sine(xu + (X - xu) / (1.0 + flow.u1), f, phase)
        warp.append(np.mean((out - exact)[near] ** 2))
        cont.append(np.mean((out - _continuous(flow, f, phase))[near] ** 2))
    return float(np.sqrt(np.mean(warp))), float(np.sqrt(np.mean(cont)))


# the zoom-out preset's slopes (-2/64 tweened to -3/64) about x_U = 128, on and off a sample
ZOOM_OUTS = [
    Flow1D(0.03 * 128, -0.03),
    Flow1D(3 / 64 * 128, -3 / 64),
    Flow1D(3 / 64 * 128.37, -3 / 64),
]


@pytest.mark.parametrize("flow", ZOOM_OUTS, ids=["-0.03", "-3/64 on a sample", "-3/64 off"])
def test_fine_texture_near_a_zoom_outs_fixed_point(flow):
    """0.3 cycles/px within 3 px of x_U: measured 0.065-0.099 RMS plain (the review's
    0.05-0.13), 0.013-0.014 oversampled 4x, against the analytic warp. Nearly all of the plain
    error is the piecewise-linear reading: the operator on the continuous sinusoid is within
    0.002 of the analytic warp there."""
    plain_warp, plain_cont = _rms_near(flow, 0.3, 1)
    over_warp, over_cont = _rms_near(flow, 0.3, 4)
    assert 0.05 < plain_warp < 0.13
    assert abs(plain_warp - plain_cont) < 0.003  # not the transfer function: the reading
    assert over_warp < plain_warp / 4.5  # measured 5.2-6.9 times smaller
    assert over_cont < 0.016
    # the exact warp (linear interpolation) has the same error to 4 digits: the reading's
    xu = flow.fixed_point
    near = np.abs(X - xu) <= 3
    warp = [
        np.mean(
            (
                exact_warp(_sine(X, 0.3, p)[None, :], x=flow)[0]
                - _sine(xu + (X - xu) / (1.0 + flow.u1), 0.3, p)
            )[near]
            ** 2
        )
        for p in PHASES
    ]
    assert abs(np.sqrt(np.mean(warp)) - plain_warp) < 0.001


def test_more_samples_per_pixel_do_better():
    """u1 = -3/64 off a sample, 0.3 c/px within 3 px: measured 0.086 (plain), 0.041 (2),
    0.0137 (4), 0.0044 (8); and a zoom-in and a sub-pixel uniform flow show the same error."""
    flow = ZOOM_OUTS[2]
    errors = [_rms_near(flow, 0.3, k)[0] for k in (1, 2, 4, 8)]
    assert errors[1] < errors[0] / 1.8 and errors[2] < errors[1] / 2.5
    assert errors[3] < errors[2] / 2.5
    zoom_in = Flow1D(-0.0625 * 128.37, 0.0625)
    plain, over = _rms_near(zoom_in, 0.3, 1)[1], _rms_near(zoom_in, 0.3, 4)[1]
    assert plain > 0.09 and over < plain / 5  # measured 0.101 and 0.0142
    inner = (X > 20) & (X < N - 20)
    row = _sine(X, 0.3, 0.4)[None, :]
    cont = _continuous(Flow1D(0.4), 0.3, 0.4)
    plain_u = np.sqrt(np.mean((green_filter(row, x=Flow1D(0.4))[0] - cont)[inner] ** 2))
    over_u = green_filter_oversampled(row, x=Flow1D(0.4), factor=4)[0]
    over_u = np.sqrt(np.mean((over_u - cont)[inner] ** 2))
    assert plain_u > 0.2 and over_u < plain_u / 8  # measured 0.229 and 0.019 (8 phases)


@pytest.mark.parametrize(
    "flow",
    [ZOOM_OUTS[2], Flow1D(-0.0625 * 128.37, 0.0625), Flow1D(0.4), Flow1D(3.0)],
    ids=["zoom-out", "zoom-in", "u=0.4", "u=3"],
)
def test_band_limited_input_is_unchanged(flow):
    """Periods of 20 px and more (f <= 0.05): oversampling moves the result by at most 0.009
    (of an amplitude of 1; measured 0.0070-0.0090) and by at most 0.0015 at 50 px (measured
    0.0012-0.0014), away from the borders, and what it moves is the plain filter's own reading
    error: the oversampled result is within 5e-4 RMS of the operator on the continuous input
    (measured 3e-4-4e-4), the plain one 2e-3-7e-3."""
    inner = (X > 20) & (X < N - 20)
    for f, bound in ((0.05, 0.009), (0.02, 0.0015)):
        for phase in PHASES[::2]:
            row = _sine(X, f, phase)[None, :]
            plain = green_filter(row, x=flow)[0]
            over = green_filter_oversampled(row, x=flow, factor=4)[0]
            assert np.abs(over - plain)[inner].max() <= bound
            if f == 0.05:
                cont = _continuous(flow, f, phase)
                assert np.sqrt(np.mean((over - cont)[inner] ** 2)) < 5e-4


def test_the_spline_is_scipys():
    """The compiled prefilter gives scipy.ndimage's quintic coefficients (mode="mirror"), the
    lines short and long, and the fine samples are scipy's spline evaluated at j/4."""
    from scipy import ndimage

    from motionfx.engine import oversample

    rng = np.random.default_rng(7)
    for n in (2, 3, 5, 40, 300):
        a = rng.random((n, 5))
        coef = a.copy()
        oversample._prefilter(coef, oversample._POLES)
        ref = ndimage.spline_filter1d(a, order=5, axis=0, mode="mirror")
        assert np.abs(coef - ref).max() < 1e-12
    line = rng.random(50)
    fine = spline_upsample(line, 4)
    ref = ndimage.map_coordinates(line, [np.arange(197) / 4], order=5, mode="mirror")
    assert np.abs(fine - ref).max() < 1e-12


def test_what_the_operator_keeps():
    """Samples, constants, the fixed point and dtypes: the spline interpolates, so these hold
    as they do for the plain filter."""
    rng = np.random.default_rng(3)
    a = rng.random((24, 40))
    fine = spline_upsample(a, 4, axis=1)
    assert fine.shape == (24, 157)
    assert np.abs(fine[:, ::4] - a).max() < 1e-12
    flow = Flow1D.from_fixed_point(1.5, 20.0)
    const = np.full((24, 40), 0.75)
    assert np.abs(green_filter_oversampled(const, x=flow, y=flow) - 0.75).max() < 1e-12
    out = green_filter_oversampled(a, x=flow, factor=4)
    assert abs(out[5, 20] - a[5, 20]) < 1e-12  # x_U = 20 on a sample keeps its value
    assert np.array_equal(green_filter_oversampled(a, factor=4), a)
    assert np.array_equal(green_filter_oversampled(a, x=flow, factor=1), green_filter(a, x=flow))
    for dtype in (np.uint8, np.uint16, np.float32):
        img = (rng.random((20, 30, 3)) * 200).astype(dtype)
        res = green_filter_oversampled(img, x=Flow1D(1.0), y=Flow1D(-0.5, 0.02), factor=2)
        assert res.dtype == dtype and res.shape == img.shape
    for bad in (0, MAX_FACTOR + 1, 2.0, True):
        with pytest.raises(ValueError, match="factor"):
            green_filter_oversampled(a, x=flow, factor=bad)


def test_the_method_option():
    """``options: {green: {oversample: k}}``: 1 is the plain filter, bit for bit; k > 1 the
    oversampled one; out of range refused with the allowed range."""
    img = np.random.default_rng(4).integers(0, 256, (32, 48, 3), np.uint8)
    fx, fy = Flow1D(-2.0, 0.0625), Flow1D(2.0, -0.03)
    plain = green_filter(img, fx, fy)
    assert np.array_equal(apply_method("green", img, fx, fy, options={"oversample": 1}), plain)
    assert np.array_equal(apply_method("green", img, fx, fy), plain)
    over = apply_method("green", img, fx, fy, options={"oversample": 4})
    assert np.array_equal(over, green_filter_oversampled(img, fx, fy, 4))
    assert not np.array_equal(over, plain)
    with pytest.raises(ValueError, match=r"\[1, 8\]"):
        apply_method("green", img, fx, fy, options={"oversample": 9})


def test_a_preset_asks_for_it(tmp_path):
    """The bundled zoom-out with ``options: {green: {oversample: 4}}``: its frames are the
    oversampled filter's of the schedule's flows; without the option they are the bundled
    preset's own (the default is the plain filter)."""
    from motionfx import load_preset, render_frames
    from motionfx.io import read_image
    from motionfx.presets import PRESETS_DIR

    text = (PRESETS_DIR / "zoom-out.yaml").read_text()
    sample = (PRESETS_DIR / "../samples/zoom.png").resolve()
    text = text.replace("sample: ../samples/zoom.png", f"sample: {sample}")
    path = tmp_path / "zoom-out-fine.yaml"
    path.write_text(text.replace("loop: pingpong", "loop: none\noptions: {green: {oversample: 4}}"))
    preset = load_preset(path)
    image = read_image(sample)
    frame = preset.schedule((image.shape[1], image.shape[0]))[-1]
    last = list(render_frames(preset))[-1]
    assert np.array_equal(last, green_filter_oversampled(image, frame.x, frame.y, 4))
    plain = list(render_frames(load_preset(PRESETS_DIR / "zoom-out.yaml")))[
        len(preset.schedule()) - 1
    ]
    assert np.array_equal(plain, green_filter(image, frame.x, frame.y))
    assert not np.array_equal(last, plain)


def test_oversample_is_refused_for_a_rotation_rather_than_dropped():
    from motionfx.engine.affine import rotation_flow

    img = np.random.default_rng(0).random((24, 32)).astype(np.float32)
    A, b = rotation_flow(3.0, (16.0, 12.0))
    with pytest.raises(ValueError, match="'oversample' applies to separable flows only"):
        apply_method("green", img, None, None, options={"oversample": 2}, affine=(A, b))
    plain = apply_method("green", img, None, None, options={"oversample": 1}, affine=(A, b))
    assert plain.shape == img.shape
