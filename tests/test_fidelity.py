"""Fidelity checks that do not trust motionfx's own derivation or estimator.

References, none sharing code with motionfx.engine.green or motionfx.analysis.estimate:
- finite differences of the matching ODE (9), (U²/2)·f2'' + U·f2' + f2 = f1, on the output;
- the closed-form overshoot of the damped sinusoid in log-distance, e^(−|α|π/β);
- a direct line integral of eq. (4)'s kernel against an analytic smooth image, evaluated
  off the pixel grid (no interpolation in the reference);
- OpenCV's ECC alignment (cv2.findTransformECC, MOTION_AFFINE) of the Green's frames.
Every tolerance below states what was measured and shows it would catch a small error.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from scipy.integrate import simpson

from motionfx import Flow1D, directional_green_filter, exact_warp, green_filter, green_filter_1d
from motionfx.analysis.validation import ecc_affine, edge_shifts

LOWER, UPPER = 2 - 2 * math.sqrt(2), 2.0  # the bounded range of u1 (eq. 12)


# --------------------------------------------------------------------------------------------
# ODE residual of eq. (9)


def _residual(f1, f2, u):
    """(U²/2)·f2'' + U·f2' + f2 − f1 by central differences (step 1), and the three terms."""
    d1 = (f2[2:] - f2[:-2]) / 2.0
    d2 = f2[2:] - 2.0 * f2[1:-1] + f2[:-2]
    terms = (u * u / 2.0 * d2, u * d1, f2[1:-1] - f1[1:-1])
    return sum(terms), terms


N_ODE = 6000
X_IN = 3000.3  # a fixed point inside the row, between samples
ODE_CASES = {
    # name: (flow, f1(x), pixels kept)
    "contraction, x_U inside": (
        Flow1D.from_fixed_point(0.3 * X_IN, X_IN),
        lambda x: np.sin(3 * np.log(np.abs(x - X_IN) + 1)),
        lambda x: np.abs(x - X_IN) > 200,
    ),
    "contraction, x_U outside": (
        Flow1D.from_fixed_point(-300.0, -1000.0),
        lambda x: np.sin(3 * np.log(x + 1000.0)),
        lambda x: (x > 100) & (x < N_ODE - 100),
    ),
    "expansion, x_U inside": (
        Flow1D.from_fixed_point(-0.3 * X_IN, X_IN),
        lambda x: np.sin(3 * np.log(np.abs(x - X_IN) + 1)),
        lambda x: np.abs(x - X_IN) > 200,
    ),
    "uniform, positive": (
        Flow1D(30.0),
        lambda x: np.sin(2 * np.pi * x / 300),
        lambda x: (x > 600) & (x < N_ODE - 600),
    ),
    "uniform, negative": (
        Flow1D(-30.0),
        lambda x: np.sin(2 * np.pi * x / 300),
        lambda x: (x > 600) & (x < N_ODE - 600),
    ),
    "near the lower bound, u1 = -0.81": (
        Flow1D.from_fixed_point(0.81 * 1000.3, 1000.3),
        lambda x: np.sin(2 * np.log(np.abs(x - 1000.3) + 1)),
        lambda x: np.abs(x - 1000.3) > 200,
    ),
    "near the upper bound, u1 = 1.99": (
        Flow1D.from_fixed_point(-1.99 * 1000.3, 1000.3),
        lambda x: np.sin(2 * np.log(np.abs(x - 1000.3) + 1)),
        lambda x: np.abs(x - 1000.3) > 200,
    ),
}


@pytest.mark.parametrize("name", ODE_CASES)
def test_ode_residual(name):
    flow, f, keep = ODE_CASES[name]
    x = np.arange(N_ODE, dtype=float)
    f1 = f(x)
    f2 = green_filter_1d(f1, flow)
    u = flow(x[1:-1])
    kept = keep(x[1:-1])
    residual, terms = _residual(f1, f2, u)
    # Measured: 1.4e-6 to 7.1e-5. The residual can show two things: f1 taken piecewise linear
    # (h²/8·|f1''|: 2.8e-5 for sin(3 ln d) at d ≥ 200, 5.5e-5 for the 300-px sine) and the
    # central differences (U·h²/6·|f2'''|: 4.6e-5 for the uniform flows, U = 30 px).
    assert np.max(np.abs(residual[kept])) < 1.5e-4
    # ... while the ODE's terms are O(0.1-3): the residual is small because f2 solves (9),
    # not because every term is small
    assert min(np.max(np.abs(t[kept])) for t in terms) > 0.1
    # ... and a displacement 2 % off leaves a residual 30 times the tolerance at least
    wrong, _ = _residual(f1, f2, 1.02 * u)
    assert np.max(np.abs(wrong[kept])) > 30 * 1.5e-4


def test_the_bounds_are_where_the_kernel_stops_decaying():
    # α = 1/2 − 1/u1 vanishes at u1 = 2 (no decay) and β² = (1 + u1 − u1²/4)/u1² at 2 − 2√2
    for u1 in (LOWER, UPPER):
        with pytest.raises(ValueError):
            Flow1D(1.0, u1)
    for u1 in (LOWER + 1e-3, UPPER - 1e-3):
        f = green_filter_1d(np.random.default_rng(0).random(200), Flow1D(-u1 * 100.5, u1))
        assert np.all(np.isfinite(f))


# --------------------------------------------------------------------------------------------
# Ringing: the step response's overshoot against the closed form


def overshoot_theory(u1: float) -> float:
    """e^(−|α|π/β): the first peak of ∫g for g = e^(−|α|s)·sin(βs) (eq. 4's e^(−π) at u1 = 0)."""
    if u1 == 0:
        return math.exp(-math.pi)
    alpha = 0.5 - 1.0 / u1
    beta = math.sqrt(1.0 + u1 - u1 * u1 / 4.0) / abs(u1)
    return math.exp(-abs(alpha) * math.pi / beta)


def step_overshoot(u1: float, distance: float = 200.0, n: int = 60000) -> float:
    """Overshoot of a unit step ``distance`` px from the fixed point, on a long row.

    Expansion: x_U = −0.5, f1 = 1 from x = distance on (downstream is rightwards).
    Contraction: x_U = n − 0.5, f1 = 1 up to distance px before it (upstream is leftwards).
    Uniform flow: u0 = 10, the step in the middle.
    """
    x = np.arange(n, dtype=float)
    if u1 > 0:
        flow, f1 = Flow1D.from_fixed_point(0.5 * u1, -0.5), (x >= distance).astype(float)
    elif u1 < 0:
        flow = Flow1D(-u1 * (n - 0.5), u1)
        f1 = (x <= n - 0.5 - distance).astype(float)
    else:
        flow, f1 = Flow1D(10.0), (x >= n // 2).astype(float)
    f2 = green_filter_1d(f1, flow)
    return max(f2.max() - 1.0, -f2.min())


@pytest.mark.parametrize("u1", [-0.5, -0.05, 0.0, 0.05, 0.286, 1.0, 1.9])
def test_step_overshoot_is_the_damped_sinusoids(u1):
    # Measured: within 8.5e-5 (relative 2.0e-3 at worst, u1 = −0.05; 3e-6 from u1 = 0.286 on).
    # The step is a 1-px ramp (f1 linear between samples), which rounds the peak where the
    # kernel is only ~10 px long (|u1| small: U ≈ 10 px at the step).
    assert step_overshoot(u1) == pytest.approx(overshoot_theory(u1), rel=5e-3, abs=1e-4)


# --------------------------------------------------------------------------------------------
# The directional filter against a direct line integral

H_DIR, W_DIR = 160, 192


def _smooth(x, y):
    """An analytic smooth image in the paper's frame (wavelengths 58 to 106 px)."""
    return np.sin(2 * np.pi * x / 74.0 + 0.3) * np.cos(2 * np.pi * y / 58.0) + 0.5 * np.sin(
        2 * np.pi * (x + 2 * y) / 106.0
    )


def _line_integral(u, theta, xs, ys):
    """f2(p) = ∫_0^∞ g(Δ)·f(p − sign(u)·Δ·d) dΔ, g of eq. (4), Δ along the filter's axis and
    d the direction θ scaled to a unit projection on that axis (|cos θ| ≥ |sin θ|: x)."""
    t = math.radians(theta)
    c, s = math.cos(t), math.sin(t)
    d = np.array([c, s]) / max(abs(c), abs(s))
    delta = np.linspace(0.0, 30.0 * abs(u), 6001)
    g = (2.0 / abs(u)) * np.exp(-delta / abs(u)) * np.sin(delta / abs(u))
    sign = math.copysign(1.0, u)
    px = xs[:, None] - sign * delta * d[0]
    py = ys[:, None] - sign * delta * d[1]
    return simpson(g * _smooth(px, py), x=delta, axis=1), d


@pytest.mark.parametrize("theta", [30, 60, 100, 135, 200, 250, 300])
@pytest.mark.parametrize("u", [3.0, -2.0])
def test_directional_filter_against_a_line_integral(theta, u):
    rows, cols = np.indices((H_DIR, W_DIR)).astype(float)
    image = _smooth(cols, H_DIR - 1 - rows)
    got = directional_green_filter(image, u, theta)
    # pixels whose upstream path (14|u| along the axis, kernel weight e^-14 beyond) stays
    # inside: the filter replicates the border, the reference integrates the analytic image
    rng = np.random.default_rng(int(theta * 10 + u))
    r, c = rng.integers(2, H_DIR - 2, 4000), rng.integers(2, W_DIR - 2, 4000)
    _, d = _line_integral(u, theta, np.zeros(1), np.zeros(1))
    end_x = c - math.copysign(14 * abs(u), u) * d[0]
    end_y = (H_DIR - 1 - r) - math.copysign(14 * abs(u), u) * d[1]
    ok = (end_x > 2) & (end_x < W_DIR - 3) & (end_y > 2) & (end_y < H_DIR - 3)
    r, c = r[ok][:60], c[ok][:60]
    assert len(r) == 60
    xs, ys = c.astype(float), (H_DIR - 1 - r).astype(float)
    want, _ = _line_integral(u, theta, xs, ys)
    err = np.max(np.abs(got[r, c] - want))
    # Measured: 1.7e-3 to 2.4e-3 (1.7e-3 to 5.1e-3 with the former two shears), the bilinear
    # interpolation of the sampled analytic image (h²/8·|f''|). The image moves by
    # 0.2-0.5 here, and a motion 5 % too long or 3° off gives 8.4e-3 at least (measured).
    assert err < 6e-3
    assert np.max(np.abs(image[r, c] - want)) > 0.15
    longer, _ = _line_integral(1.05 * u, theta, xs, ys)
    turned, _ = _line_integral(u, theta + 3, xs, ys)
    assert np.max(np.abs(got[r, c] - longer)) > 6e-3
    assert np.max(np.abs(got[r, c] - turned)) > 6e-3


# --------------------------------------------------------------------------------------------
# The Green's frames' motion, measured by OpenCV's ECC


@pytest.fixture(scope="module")
def smooth_texture():
    # Smooth texture (Gaussian-filtered noise, σ = 10 px): the Green's filter's extra phase
    # lag on fine texture, ≈ (ωU)²/6, is below 0.1 % there, so the frame's motion is U itself.
    noise = np.random.default_rng(11).random((192, 192))
    img = cv2.GaussianBlur(noise, (0, 0), 10)
    return ((img - img.min()) / np.ptp(img)).astype(np.float32)


def _ecc_interior(f1, f2, crop=12, template="frame"):
    """ECC (frame as template) on the interior, away from the replicated borders; the origin
    moved back to the full image's bottom-left corner (x and y both shift by ``crop``)."""
    e = ecc_affine(f1[crop:-crop, crop:-crop], f2[crop:-crop, crop:-crop], template=template)
    e["u0"] -= (e["u1"] + e["u2"]) * crop
    e["v0"] -= (e["v1"] + e["v2"]) * crop
    return e


C = 95.5
ECC_CASES = {
    "zoom-in": (Flow1D.from_fixed_point(-1.0, C), Flow1D.from_fixed_point(-1.0, C)),
    "zoom-out": (Flow1D.from_fixed_point(1.0, C), Flow1D.from_fixed_point(1.0, C)),
    "saddle": (Flow1D.from_fixed_point(-1.0, C), Flow1D.from_fixed_point(1.0, C)),
    "off-centre": (Flow1D.from_fixed_point(-1.0, C / 2), Flow1D.from_fixed_point(1.0, 1.5 * C)),
}
ECC_TOL = 0.012


def _slope_errors(e, x, y):
    return abs(e["u1"] / x.u1 - 1.0), abs(e["v2"] / y.u1 - 1.0)


@pytest.mark.parametrize("name", ECC_CASES)
def test_green_frames_move_as_the_flow_says_by_ecc(smooth_texture, name):
    x, y = ECC_CASES[name]
    f1 = smooth_texture
    # Measured (relative error of u1, v2): Green's frames 0.08 to 0.64 %, exact warps up to
    # 0.70 % (ECC's own precision on 1-px motions), frames of a flow scaled by 1.02: 1.89 to
    # 2.72 %. 1.2 % separates them: a 2 % displacement error fails.
    e = _ecc_interior(f1, green_filter(f1, x, y))
    assert max(_slope_errors(e, x, y)) < ECC_TOL, e
    assert abs(e["u2"]) < 2e-4 and abs(e["v1"]) < 2e-4
    # the vertical sign: v0 and v2 in the paper's frame (y up)
    assert math.copysign(1, e["v2"]) == math.copysign(1, y.u1)
    assert e["v0"] == pytest.approx(y.u0, abs=0.05) and e["u0"] == pytest.approx(x.u0, abs=0.05)
    scaled = lambda f: Flow1D(1.02 * f.u0, 1.02 * f.u1)
    bad = _ecc_interior(f1, green_filter(f1, scaled(x), scaled(y)))
    assert min(_slope_errors(bad, x, y)) > ECC_TOL, bad
    warped = exact_warp(f1, x, y)
    for template in ("frame", "input"):  # the two ECC directions agree on an affine warp
        good = _ecc_interior(f1, warped, template=template)
        assert max(_slope_errors(good, x, y)) < ECC_TOL, (template, good)
        assert good["v0"] == pytest.approx(y.u0, abs=0.05), (template, good)


def test_ecc_affine_rejects_an_unknown_template():
    with pytest.raises(ValueError, match="template"):
        ecc_affine(np.zeros((8, 8)), np.zeros((8, 8)), template="both")


def test_edge_shifts_measure_the_exact_warp():
    # a bright disc on black, moved by the exact warp: the silhouette's edges move by U there
    rows, cols = np.indices((101, 113))
    disc = np.clip(40.0 - np.hypot(cols - 56.0, rows - 50.0), 0.0, 1.0).astype(np.float32)
    x = Flow1D.from_fixed_point(-8.0, 56.0)
    s = edge_shifts(disc, exact_warp(disc, x=x), level=0.5)
    for side in ("left", "right"):
        want = x(s[f"x_{side}"])
        # the disc's edge is curved: on the 17 rows used its x spans about 2 px, so U there
        # spans u1·2 ≈ 0.3 px around U at the mean edge (measured: −0.17 to +0.27 px)
        assert s[f"{side}_min"] == pytest.approx(want, abs=0.4)
        assert s[f"{side}_max"] == pytest.approx(want, abs=0.4)
        assert s[f"{side}_max"] - s[f"{side}_min"] < 0.5
