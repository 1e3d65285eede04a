"""The Green operator against independent references and the properties of docs/operator.md.

References used here, none of which shares code with motionfx.engine.green:
- a dense quadrature of the kernel g(Δ) of eq. (12) (resp. eq. (4)) in the log-distance Δ,
  evaluating the linearly interpolated, border-replicated f1 at ξ = x_U ± d·e^(∓Δ);
- finite differences of the ODE (9) itself;
- the exact matching operator M_U of eq. (8) via np.interp.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import simpson

from motionfx import Flow1D, directional_green_filter, exact_warp, green_filter, green_filter_1d


def dense_reference(f: np.ndarray, flow: Flow1D, npts: int = 200_001) -> np.ndarray:
    """f2(x) = ∫_0^∞ g(Δ) f1(ξ(Δ)) dΔ by Simpson's rule on a fine Δ grid (slow, O(N·npts))."""
    xs = np.arange(len(f), dtype=float)
    f1 = lambda t: np.interp(t, xs, f)  # linear inside, replicate outside
    out = np.empty(len(f))
    if flow.u1 == 0.0:
        u = flow.u0
        delta = np.linspace(0.0, 40.0 * abs(u), npts)
        g = (2.0 / abs(u)) * np.exp(-delta / abs(u)) * np.sin(delta / abs(u))  # eq. (4)
        for i in range(len(f)):
            out[i] = simpson(g * f1(i - math.copysign(1.0, u) * delta), x=delta)
        return out
    u1, x_u = flow.u1, flow.fixed_point
    alpha = 0.5 - 1.0 / u1
    beta = math.sqrt(1.0 + u1 - u1 * u1 / 4.0) / abs(u1)
    delta = np.linspace(0.0, 40.0 / abs(alpha), npts)
    g = np.exp(-abs(alpha) * delta) * np.sin(beta * delta) / (u1 * u1 / 2.0 * beta)
    # upstream lies nearer x_U for an expansion, farther for a contraction
    toward = -1.0 if u1 > 0 else 1.0
    for i in range(len(f)):
        d = abs(i - x_u)
        if d == 0.0:
            out[i] = f[i]
            continue
        side = math.copysign(1.0, i - x_u)
        out[i] = simpson(g * f1(x_u + side * d * np.exp(toward * delta)), x=delta)
    return out


CASES = {
    "expansion, x_U inside between samples": Flow1D.from_fixed_point(-2.0, 15.5),
    "expansion, x_U on a sample": Flow1D.from_fixed_point(-2.0, 12.0),
    "expansion, x_U left of the row": Flow1D.from_fixed_point(2.0, -6.0),
    "expansion, x_U right of the row": Flow1D.from_fixed_point(-3.0, 45.0),
    "contraction, x_U inside between samples": Flow1D.from_fixed_point(2.0, 15.5),
    "contraction, x_U on a sample": Flow1D.from_fixed_point(1.5, 20.0),
    "contraction, x_U left of the row": Flow1D.from_fixed_point(-2.0, -6.0),
    "contraction, x_U right of the row": Flow1D.from_fixed_point(3.0, 45.0),
    "strong expansion": Flow1D(1.0, 0.6),
    "strong contraction": Flow1D(0.5, -0.7),
    "uniform, positive": Flow1D(3.0),
    "uniform, negative": Flow1D(-2.5),
}


@pytest.mark.parametrize("name", CASES)
def test_agrees_with_dense_quadrature(name):
    flow = CASES[name]
    f = np.random.default_rng(abs(hash(name)) % 2**32).random(32) * 7.0 - 2.0
    got = green_filter_1d(f, flow)
    want = dense_reference(f, flow)
    # Measured over three hash seeds: worst 1.6e-7 of the range (strong expansion), 1e-8 to
    # 5e-8 for the others, 2e-12 for uniform flow. That is the quadrature's own error: f1 has
    # kinks at the samples, so Simpson converges like npts^-2 (with half the points it moves
    # by 4-8 times as much). 5e-7 is three times the worst.
    assert np.max(np.abs(got - want)) <= 5e-7 * np.ptp(f)


@pytest.mark.parametrize("name", CASES)
def test_unit_gain_borders_included(name):
    row = np.full(50, 3.25)
    assert np.max(np.abs(green_filter_1d(row, CASES[name]) - 3.25)) < 1e-12


def test_ode_residual():
    # f1 smooth, 4000 samples; residual of (U²/2) f2'' + U f2' + f2 − f1 by central differences.
    n = 4000
    x = np.arange(n, dtype=float)
    f1 = np.sin(2 * np.pi * x / 400.0)
    flow = Flow1D.from_fixed_point(-10.0, 1000.3)  # u1 = 0.01, U up to ±30 px
    f2 = green_filter_1d(f1, flow)
    d1 = (f2[2:] - f2[:-2]) / 2.0
    d2 = f2[2:] - 2 * f2[1:-1] + f2[:-2]
    u = flow(x[1:-1])
    residual = u * u / 2 * d2 + u * d1 + f2[1:-1] - f1[1:-1]
    keep = (np.abs(x[1:-1] - flow.fixed_point) > 20) & (x[1:-1] > 300) & (x[1:-1] < n - 300)
    # f1 is taken piecewise linear: it departs from the sine by up to h²/8·|f1''| = 3.1e-5,
    # which is what the residual can show; central differences add ~|U|²/24·|f2''''|, 1e-6.
    assert np.max(np.abs(residual[keep])) < 1e-4
    # ... and the residual is not trivially small because f2 is f1: the ODE terms are O(1)
    assert np.max(np.abs(f2 - f1)[1:-1][keep]) > 0.3


@pytest.mark.parametrize(
    "flow",
    [
        Flow1D.from_fixed_point(-2.0, 64.0),
        Flow1D.from_fixed_point(3.0, 64.0),
        Flow1D(2.0),
        Flow1D.from_fixed_point(2.0, -300.0),
    ],
)
def test_approximates_the_exact_matching(flow):
    n = 128
    x = np.arange(n, dtype=float)
    f1 = np.cos(2 * np.pi * x / 64.0) + 0.5 * np.sin(2 * np.pi * x / 41.0)
    matched = np.interp((x - flow.u0) / (1 + flow.u1), x, f1)  # M_U of eq. (8)
    f2 = green_filter_1d(f1, flow)
    inner = slice(16, n - 16)  # away from the replicated borders
    err_green = np.max(np.abs(f2 - matched)[inner])
    err_input = np.max(np.abs(f1 - matched)[inner])
    assert err_green < 0.1 * err_input


def test_fixed_point_keeps_its_value():
    f = np.random.default_rng(1).random(40)
    for flow in (Flow1D.from_fixed_point(-2.0, 17.0), Flow1D.from_fixed_point(2.0, 17.0)):
        assert green_filter_1d(f, flow)[17] == f[17]
    # x_U between samples: its neighbours barely move (|U| = |u1|/2 = 2.5e-4 px there), on
    # both sides, whether the sweep starts at x_U (expansion) or ends there (contraction)
    smooth = np.linspace(0.0, 1.0, 2001) ** 2
    for u0 in (-0.5, 0.5):
        f2 = green_filter_1d(smooth, Flow1D.from_fixed_point(u0, 1000.5))
        assert np.max(np.abs(f2[999:1003] - smooth[999:1003])) < 1e-6


@pytest.mark.parametrize("name", CASES)
def test_mirror_symmetry(name):
    flow = CASES[name]
    f = np.random.default_rng(2).random(37)
    mirrored = green_filter_1d(f[::-1], flow.reversed(len(f)))
    np.testing.assert_allclose(mirrored[::-1], green_filter_1d(f, flow), atol=1e-12)


def test_continuity_towards_uniform_flow():
    f = np.random.default_rng(3).random(64)
    uniform = green_filter_1d(f, Flow1D(2.0))
    gaps = [
        np.max(np.abs(green_filter_1d(f, Flow1D(2.0, u1)) - uniform))
        for u1 in (1e-3, 1e-4, 1e-5, 1e-6)
    ]
    # the flow differs from uniform by u1·x ≤ 64·u1 px: the gap shrinks in proportion
    assert gaps[0] > 1e-4
    for coarse, fine in zip(gaps, gaps[1:]):
        assert fine < 0.2 * coarse
    assert gaps[-1] < 1e-5
    # a fixed point a million pixels away is still finite and close to uniform flow
    far = green_filter_1d(f, Flow1D.from_fixed_point(2.0, -1e6))
    assert np.all(np.isfinite(far)) and np.max(np.abs(far - uniform)) < 1e-3


def test_paper_fig5_curves_meet_at_the_fixed_point():
    # f1 = sin(x²)/x, (u0, u1) = (2/3, −1/3), x_U = 2, sampled every 0.001 from 0.50037, so
    # that x_U falls between two samples (63 % of the way): nothing pins f2 there.
    step, x0 = 1e-3, 0.5 + 0.37e-3
    x = x0 + step * np.arange(3500)
    f1 = np.sin(x * x) / x
    u0, u1 = 2.0 / 3.0, -1.0 / 3.0
    flow = Flow1D((u0 + u1 * x0) / step, u1)  # the same flow in sample units
    k = int(math.floor(flow.fixed_point))
    t = flow.fixed_point - k
    assert 0.5 < t < 0.7
    f2 = green_filter_1d(f1, flow)
    s = (x - u0) / (1 + u1)
    matched = np.sin(s * s) / s
    at_fixed = lambda g: (1 - t) * g[k] + t * g[k + 1]  # linear interpolation at x_U
    # the three curves cross at x_U: f2 − f1 changes sign between the neighbours and the
    # interpolated gaps are far below the step's change of f1 (1.1e-3): measured 1.4e-6 and
    # 9.5e-7, the error of interpolating a curve of curvature ~2 over one step
    assert (f2[k] - f1[k]) * (f2[k + 1] - f1[k + 1]) < 0
    assert abs(at_fixed(f2) - at_fixed(f1)) < 5e-6
    assert abs(at_fixed(matched) - at_fixed(f1)) < 5e-6
    # near x_U the filter follows M_U, not f1; measured ratios 0.025 (|x − 2| < 0.1) and
    # 0.10 (< 0.3), the agreement degrading as |U| grows away from x_U
    for half, ratio in ((0.1, 0.05), (0.3, 0.15)):
        near = np.abs(x - 2.0) < half
        assert np.max(np.abs(f2 - matched)[near]) < ratio * np.max(np.abs(f1 - matched)[near])


def _dot(h=81, w=81, r=40, c=40, dtype=np.float64):
    img = np.zeros((h, w), dtype)
    img[r, c] = 1.0
    return img


def _centroid(img):
    rows, cols = np.indices(img.shape)
    return (rows * img).sum() / img.sum(), (cols * img).sum() / img.sum()


def test_frame_convention_positive_u0_right_positive_v0_up():
    dot = _dot()
    r0, c0 = _centroid(dot)
    # uniform flow: the first moment of the kernel of eq. (4) is exactly u (the tail cut by
    # the border 40 px away weighs about 40·e^(−20) ≈ 1e-7)
    r, c = _centroid(green_filter(dot, x=Flow1D(2.0)))
    assert c - c0 == pytest.approx(2.0, abs=1e-6) and r == pytest.approx(r0)
    r, c = _centroid(green_filter(dot, y=Flow1D(2.0)))
    assert r0 - r == pytest.approx(2.0, abs=1e-6) and c == pytest.approx(c0)
    # the exact warp agrees on the direction
    r, c = np.argwhere(exact_warp(dot, x=Flow1D(2.0), y=Flow1D(3.0)) > 0.5)[0]
    assert (r, c) == (37, 42)


def test_order_of_passes_does_not_matter():
    img = np.random.default_rng(4).random((30, 40, 3))
    x, y = Flow1D.from_fixed_point(-2.0, 20.0), Flow1D.from_fixed_point(3.0, 12.0)
    ry = y.reversed(30)
    xy = green_filter_1d(green_filter_1d(img, x, axis=1), ry, axis=0)
    yx = green_filter_1d(green_filter_1d(img, ry, axis=0), x, axis=1)
    np.testing.assert_allclose(xy, yx, atol=1e-12)
    np.testing.assert_allclose(green_filter(img, x, y), xy, atol=1e-12)


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.float32, np.float64])
@pytest.mark.parametrize("shape", [(20, 30), (20, 30, 3), (20, 30, 4)])
def test_dtypes_round_trip_and_constant_stays_constant(dtype, shape):
    top = 200 if dtype == np.uint8 else 50000 if dtype == np.uint16 else 0.7
    const = np.full(shape, top, dtype)
    out = green_filter(const, Flow1D.from_fixed_point(-2, 14.5), Flow1D.from_fixed_point(2, 9.0))
    assert out.dtype == dtype and out.shape == shape
    if np.dtype(dtype).kind == "u":
        assert np.array_equal(out, const)
    else:
        np.testing.assert_allclose(out, const, rtol=1e-5 if dtype == np.float32 else 1e-12)


def test_integer_output_is_rounded_and_clipped_floats_are_not():
    img = np.zeros((9, 60), np.float32)
    img[:, 20:23] = 255.0
    img[:, 40:] = 255.0
    f = green_filter(img, x=Flow1D(4.0))  # the damped sinusoid over- and undershoots
    assert f.max() > 255.0 and f.min() < 0.0
    u8 = green_filter(img.astype(np.uint8), x=Flow1D(4.0))
    np.testing.assert_array_equal(u8, np.clip(np.rint(f), 0, 255).astype(np.uint8))


def test_float32_agrees_with_float64():
    img = np.random.default_rng(5).random((64, 80, 3)) * 255
    x, y = Flow1D.from_fixed_point(-4, 40.0), Flow1D.from_fixed_point(4, 30.0)
    f64 = green_filter(img, x, y)
    f32 = green_filter(img.astype(np.float32), x, y)
    assert f32.dtype == np.float32
    assert np.max(np.abs(f32 - f64)) < 1e-3  # 255 · a few float32 ulps, over 80 steps


@pytest.mark.parametrize(
    "args, match",
    [
        ((1.0, 2.0), r"\(2 - 2\*sqrt\(2\), 2\)"),
        ((1.0, -0.9), r"\(2 - 2\*sqrt\(2\), 2\)"),
        ((math.nan, 0.0), "finite"),
        ((1.0, math.inf), "finite"),
        (("a", 0.0), "real number"),
    ],
)
def test_invalid_flow_raises_with_allowed_range(args, match):
    with pytest.raises(ValueError, match=match):
        Flow1D(*args)


def test_invalid_fixed_points():
    with pytest.raises(ValueError, match="u0 != 0"):
        Flow1D.from_fixed_point(0.0, 10.0)
    with pytest.raises(ValueError, match="cannot be 0"):
        Flow1D.from_fixed_point(2.0, 0.0)
    with pytest.raises(ValueError, match=r"outside"):
        Flow1D.from_fixed_point(-2.0, 0.5)  # u1 = 4


def test_directional_filter_matches_axis_filters_and_moves_diagonally():
    img = np.random.default_rng(6).random((24, 32))
    np.testing.assert_allclose(
        directional_green_filter(img, 2.0, 0.0), green_filter(img, x=Flow1D(2.0)), atol=1e-12
    )
    np.testing.assert_allclose(
        directional_green_filter(img, 2.0, 90.0), green_filter(img, y=Flow1D(2.0)), atol=1e-12
    )
    np.testing.assert_allclose(
        directional_green_filter(img, 2.0, 180.0), green_filter(img, x=Flow1D(-2.0)), atol=1e-12
    )
    dot = np.zeros((61, 61))
    dot[28:33, 28:33] = 1.0  # a small square: smooth enough for the shears' interpolation
    r0, c0 = _centroid(dot)
    r, c = _centroid(directional_green_filter(dot, 3.0, 45.0))
    assert c - c0 == pytest.approx(3.0, abs=0.05) and r0 - r == pytest.approx(3.0, abs=0.05)


@pytest.mark.parametrize("channels", [1, 2, 3, 4, 6])
def test_channels_filter_independently(channels):
    # each channel count takes its own copy path in the x pass's block gather
    img = np.random.default_rng(7).random((23, 37, channels)).astype(np.float32)
    x, y = Flow1D.from_fixed_point(-2, 18.5), Flow1D.from_fixed_point(1.5, 11.0)
    out = green_filter(img, x, y)
    for c in range(channels):
        np.testing.assert_allclose(out[..., c], green_filter(img[..., c], x, y), atol=1e-6)


def test_extreme_flows_stay_finite_and_meaningful():
    f = np.random.default_rng(8).random(40)
    # a displacement far beyond the row: everything comes from the upstream border
    np.testing.assert_allclose(green_filter_1d(f, Flow1D(1e300)), f[0], rtol=1e-12)
    np.testing.assert_allclose(green_filter_1d(f, Flow1D(-1e12)), f[-1], rtol=1e-9)
    # displacements below 1e-12 px everywhere: the identity (the coefficients would overflow)
    for flow in (Flow1D(1e-300), Flow1D(-1e-299, 1e-300), Flow1D(0.0, 1e-15)):
        np.testing.assert_array_equal(green_filter_1d(f, flow), f)
    # a small but resolvable flow still moves: 1e-6 px times a slope of order 1
    assert np.max(np.abs(green_filter_1d(f, Flow1D(1e-6)) - f)) > 1e-8
