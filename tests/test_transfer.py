"""The Green's filter's error model (issue 26): its transfer function on sinusoids, and which
2D equation the separable filter solves.

Uniform flow u: (u²/2)f2'' + u·f2' + f2 = f1 (eq. 2) gives, for f1 = cos(ωx),
H(ω) = 1/(1 + iuω − (uω)²/2): contrast |H| = 1/√(1 + (uω)⁴/4) and a delay −arg H/ω =
atan2(uω, 1 − (uω)²/2)/ω ≈ u(1 + (uω)²/6), where the exact warp has gain 1 and delay u.
The filter is exact for f1 linear between samples, whose fundamental is cos(ωx) scaled by
sinc²(1/P) (P = 2π/ω the period in pixels): that is the factor the measurement is compared
with. No code of the filter is used for the references: the amplitude and phase are fitted by
least squares, and the 2D residuals are fourth-order finite differences.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from motionfx import Flow1D, green_filter, green_filter_1d


def transfer(u: float, omega: float) -> complex:
    z = u * omega
    return 1.0 / complex(1.0 - z * z / 2.0, z)


def fitted(signal: np.ndarray, x: np.ndarray, omega: float) -> tuple[float, float]:
    """Amplitude and delay (pixels) of the cos(ωx) component: signal ≈ A·cos(ω(x − d)) + c."""
    basis = np.stack([np.cos(omega * x), np.sin(omega * x), np.ones_like(x)], axis=1)
    a, b, _ = np.linalg.lstsq(basis, signal, rcond=None)[0]
    return math.hypot(a, b), math.atan2(b, a) / omega


@pytest.mark.parametrize(
    "u, period", [(10.0, 63.0), (20.0, 63.0), (5.0, 20.0), (3.0, 10.13), (3.0, 20.0), (-7.0, 40.0)]
)
def test_contrast_and_delay_on_sinusoids(u, period):
    omega = 2 * math.pi / period
    x = np.arange(4000, dtype=np.float64)
    out = green_filter_1d(np.cos(omega * x), Flow1D(u))
    inner = slice(600, 3400)  # the replicated ends' transients have decayed (e^(-x/|u|))
    amplitude, delay = fitted(out[inner], x[inner], omega)
    h = transfer(u, omega)
    linear = np.sinc(1.0 / period) ** 2  # the piecewise-linear input's fundamental
    assert abs(h) == pytest.approx(1 / math.sqrt(1 + (u * omega) ** 4 / 4), rel=1e-12)
    # measured within 0.009 % of |H|·sinc² (the linear interpolant's aliases fit out)
    assert amplitude == pytest.approx(abs(h) * linear, rel=2e-3)
    # the delay: measured within 4e-4 px of −arg H/ω, which exceeds the warp's u
    assert delay == pytest.approx(-np.angle(h) / omega, abs=2e-3)
    assert abs(delay) > abs(u)


def test_half_contrast_at_u3_is_a_period_of_ten_pixels():
    # docs/operator.md: at u = 3 detail under ~10 px loses half its contrast
    z = math.sqrt(2) * 3**0.25  # |H| = 1/2  <=>  (uω)⁴/4 = 3
    assert abs(transfer(3.0, z / 3.0)) == pytest.approx(0.5)
    assert 2 * math.pi * 3.0 / z == pytest.approx(10.13, abs=0.01)


def test_small_u_omega_delay_excess_is_u_times_z2_over_6():
    for z in (0.05, 0.1, 0.2):
        delay = math.atan2(z, 1 - z * z / 2) / z  # per unit u
        assert delay - 1 == pytest.approx(z * z / 6, rel=0.05)


def _d1(a, axis):
    p1, m1, p2, m2 = (np.roll(a, s, axis) for s in (-1, 1, -2, 2))
    return (-p2 + 8 * p1 - 8 * m1 + m2) / 12


def _d2(a, axis):
    p1, m1, p2, m2 = (np.roll(a, s, axis) for s in (-1, 1, -2, 2))
    return (-p2 + 16 * p1 - 30 * a + 16 * m1 - m2) / 12


@pytest.mark.parametrize(
    "sigma, x, y",
    [
        (16.0, Flow1D.from_fixed_point(6, 40), Flow1D.from_fixed_point(-4, 150)),
        (20.0, Flow1D.from_fixed_point(4, 30), Flow1D.from_fixed_point(4, 160)),
    ],
)
def test_separable_filter_solves_the_product_operator_not_eq_22(sigma, x, y):
    # G1·G2 inverts (1 + A_x)(1 + A_y), A_x = (U²/2)∂xx + U∂x; eq. (22) lacks A_x·A_y.
    n = 192
    yy, xx = np.mgrid[0:n, 0:n].astype(np.float64)  # the paper's frame: axis 0 is y, up
    f1 = np.exp(-((xx - 96) ** 2 + (yy - 90) ** 2) / (2 * sigma**2))
    f2 = green_filter(f1[::-1].copy(), x, y)[::-1]  # rows are y = H − 1 − row
    u = x(np.arange(n, dtype=np.float64))[None, :]
    v = y(np.arange(n, dtype=np.float64))[:, None]

    def ax(a):
        return u**2 / 2 * _d2(a, 1) + u * _d1(a, 1)

    def ay(a):
        return v**2 / 2 * _d2(a, 0) + v * _d1(a, 0)

    eq22 = ax(f2) + ay(f2) + f2 - f1
    product = eq22 + ax(ay(f2))
    inner = (slice(12, n - 12), slice(12, n - 12))
    scale = np.abs(f2 - f1)[inner].max()
    # measured: eq. (22) 7.6 % and 7.0 % of max|f2 − f1|, the product 0.16 % and 0.12 %
    # (the finite differences' and the piecewise-linear input's floor)
    assert np.abs(eq22[inner]).max() > 0.05 * scale
    assert np.abs(product[inner]).max() < 0.003 * scale


def test_delay_exceeds_u_up_to_11_8_percent_below_u_omega_2_08():
    # docs/operator.md: delay/u peaks at 1.118 (uω = 1.23) and falls back to 1 at uω = 2.08
    z = np.linspace(0.01, 3.0, 30000)
    ratio = np.arctan2(z, 1 - z * z / 2) / z
    assert ratio.max() == pytest.approx(1.118, abs=1e-3)
    assert z[ratio.argmax()] == pytest.approx(1.23, abs=0.01)
    assert np.all(ratio[z < 2.08] > 1.0) and np.all(ratio[z > 2.09] < 1.0)
    for u, period in ((3.0, 9.0), (3.0, 20.0)):  # through the filter, either side
        omega = 2 * math.pi / period
        x = np.arange(4000, dtype=np.float64)
        out = green_filter_1d(np.cos(omega * x), Flow1D(u))
        _, delay = fitted(out[600:3400], x[600:3400], omega)
        assert (delay > u) == (u * omega < 2.08)


@pytest.mark.parametrize(
    "dtype, worst, share", [(np.uint8, 0.5 + 1e-4, 1e-4), (np.uint16, 0.52, 4e-3)]
)
def test_integer_outputs_against_the_float64_filter(dtype, worst, share):
    # docs/operator.md: computed in float32; uint16 within 0.51 of float64, 0.15-0.25 % of
    # the pixels not the nearest integer (uint8: the nearest except within ~3e-5 of a tie)
    top = np.iinfo(dtype).max
    rng = np.random.default_rng(0)
    image = (rng.random((128, 128, 3)) * top).astype(dtype)
    x, y = Flow1D.from_fixed_point(3, 64), Flow1D.from_fixed_point(3, 64)
    out = green_filter(image, x, y).astype(np.float64)
    ref = np.clip(green_filter(image.astype(np.float64), x, y), 0, top)
    assert np.abs(out - ref).max() <= worst
    assert np.mean(out != np.rint(ref)) <= share
