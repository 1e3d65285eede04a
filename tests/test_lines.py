"""Per-line flows of the 1D Green's operator against an independent adaptive quadrature.

Each line i of a 2D array is filtered with its own flow U_i(x) = u0[i] + u1[i]·x. The
reference shares no code with motionfx.engine.green: for every output sample it integrates
the kernel g(Δ) of eq. (12) (eq. (4) for uniform flow) against the linearly interpolated,
border-replicated f1 with ``scipy.integrate.quad``, split at every Δ where ξ(Δ) crosses a
sample (where f1 has a kink), so each piece is smooth and the quadrature converges to
rounding.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.integrate import quad

from motionfx import Flow1D, green_filter_1d


def reference_line(f: np.ndarray, u0: float, u1: float) -> np.ndarray:
    """f2(x) = ∫_0^∞ g(Δ) f1(ξ(Δ)) dΔ, piecewise adaptive quadrature (slow, exact to ~1e-13)."""
    n = len(f)
    xs = np.arange(n, dtype=float)

    def f1(t):
        return float(np.interp(t, xs, f))

    out = np.empty(n)
    if u0 == 0.0 and u1 == 0.0:
        return f.astype(float)
    if u1 == 0.0:
        a = abs(u0)
        sign = math.copysign(1.0, u0)

        def g(delta):
            return (2.0 / a) * math.exp(-delta / a) * math.sin(delta / a)

        top = 80.0 * a  # e^-80 of the mass is left out
        for i in range(n):
            # ξ = i − sign·Δ crosses samples at integer Δ; past the border f1 is constant
            kinks = [k for k in range(1, n + 1) if k < top]
            total = 0.0
            edges = [0.0, *kinks, top]
            for lo, hi in zip(edges[:-1], edges[1:]):
                val, _ = quad(
                    lambda d, i=i: g(d) * f1(i - sign * d), lo, hi, epsabs=1e-14, epsrel=1e-12
                )
                total += val
            out[i] = total
        return out
    x_u = -u0 / u1
    alpha = 0.5 - 1.0 / u1
    beta = math.sqrt(1.0 + u1 - u1 * u1 / 4.0) / abs(u1)
    norm = u1 * u1 / 2.0 * beta

    def g(delta):
        return math.exp(-abs(alpha) * delta) * math.sin(beta * delta) / norm

    top = 80.0 / abs(alpha)
    toward = -1.0 if u1 > 0 else 1.0  # upstream: nearer x_U for an expansion
    for i in range(n):
        d = abs(i - x_u)
        if d == 0.0:
            out[i] = f[i]
            continue
        side = math.copysign(1.0, i - x_u)
        # kinks: ξ = x_U + side·d·e^(toward·Δ) equals sample j ⇔ Δ = toward·ln(|j − x_U|/d)
        kinks = sorted(
            toward * math.log(abs(j - x_u) / d)
            for j in range(n)
            if (j - x_u) * side > 0 and 0.0 < toward * math.log(abs(j - x_u) / d) < top
        )
        edges = [0.0, *kinks, top]
        total = 0.0
        for lo, hi in zip(edges[:-1], edges[1:]):
            val, _ = quad(
                lambda t, side=side, d=d: g(t) * f1(x_u + side * d * math.exp(toward * t)),
                lo,
                hi,
                epsabs=1e-14,
                epsrel=1e-12,
                limit=200,
            )
            total += val
        out[i] = total
    return out


def _reference(a: np.ndarray, u0: np.ndarray, u1: np.ndarray, axis: int) -> np.ndarray:
    lines = a if axis == 1 else a.T
    ref = np.stack([reference_line(lines[i], u0[i], u1[i]) for i in range(lines.shape[0])])
    return ref if axis == 1 else ref.T


# every kind of line at once: still, forwards, backwards, slow, fast, sub-rounding flows
UNIFORM = [(u, 0.0) for u in (0.0, 0.4, -0.4, 1.7, -2.9, 6.0, -11.0, 1e-13)]
# u1 ≠ 0: expansions and contractions, fixed points inside (between and on samples), left,
# right, plus uniform and still lines mixed in
AFFINE = [
    (-2.0, 2.0 / 15.5),  # expansion, x_U = 15.5
    (2.0, -2.0 / 15.5),  # contraction, x_U = 15.5
    (-2.0, 2.0 / 12.0),  # expansion, x_U on sample 12
    (2.0, 1.0 / 3.0),  # expansion, x_U = -6 (left)
    (-3.0, -3.0 / 45.0),  # contraction, x_U = -45 (left, far)
    (1.5, -0.05),  # contraction, x_U = 30 (right)
    (1.0, 0.6),  # strong expansion
    (0.5, -0.7),  # strong contraction
    (2.5, 0.0),  # uniform
    (0.0, 0.0),  # still
]
CASES = {"uniform": UNIFORM, "affine": AFFINE}


@functools.cache
def _case(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Lines (one per flow, 20 samples, range 7), u0, u1 and the quadrature of each line."""
    flows = CASES[name]
    lines = np.random.default_rng(22).random((len(flows), 20)) * 7.0 - 2.0
    u0 = np.array([p[0] for p in flows])
    u1 = np.array([p[1] for p in flows])
    ref = np.stack([reference_line(lines[i], u0[i], u1[i]) for i in range(len(flows))])
    return lines, u0, u1, ref


@pytest.mark.parametrize("axis", [1, 0])
@pytest.mark.parametrize("name", CASES)
def test_per_line_flows_agree_with_quadrature(name, axis):
    """Rows (axis 1, the flow varies by row) and columns (axis 0, by column)."""
    lines, u0, u1, ref = _case(name)
    a = lines if axis == 1 else np.ascontiguousarray(lines.T)
    got = green_filter_1d(a, (u0, u1), axis=axis)
    err = np.abs((got if axis == 1 else got.T) - ref)
    # measured: 8.8e-14 (uniform) and 6.4e-15 (affine) of the range, both axes, where the
    # quadrature's own tolerance is 1e-12 relative; the bound is 1e-10
    assert np.max(err) <= 1e-10 * np.ptp(lines)


def test_the_quadrature_is_sharp_enough_to_tell():
    """The reference is not forgiving: a flow off by 1e-6 px is seen far above 1e-10."""
    f = np.random.default_rng(3).random(24)
    good = green_filter_1d(f, Flow1D(1.7))
    off = green_filter_1d(f, Flow1D(1.7 + 1e-6))
    ref = reference_line(f, 1.7, 0.0)
    assert np.max(np.abs(good - ref)) <= 1e-10 * np.ptp(f)
    assert np.max(np.abs(off - ref)) > 1e-8 * np.ptp(f)


@pytest.mark.parametrize("axis", [1, 0])
def test_constant_per_line_flow_is_the_constant_flow(axis):
    a = np.random.default_rng(1).random((30, 41, 3))
    for u in (2.0, -1.5, 0.3, 250.0):
        n_lines = a.shape[1 - axis]
        per_line = green_filter_1d(a, (np.full(n_lines, u), 0.0), axis=axis)
        assert np.max(np.abs(per_line - green_filter_1d(a, Flow1D(u), axis=axis))) <= 1e-12


def test_per_line_flows_keep_integer_dtypes_and_match_float():
    img = (np.random.default_rng(5).random((20, 33, 3)) * 255).astype(np.uint8)
    u0 = np.linspace(-4.0, 4.0, 20)
    f = green_filter_1d(img.astype(np.float64), (u0, 0.0), axis=1)
    g = green_filter_1d(img, (u0, 0.0), axis=1)
    assert g.dtype == np.float32
    assert np.max(np.abs(f - g)) < 1e-3


@pytest.mark.parametrize(
    "flow, message",
    [
        ((np.array([1.0, np.nan, 0.0]), 0.0), "u0 of line 1 must be finite"),
        ((0.0, np.array([0.0, 0.0, 2.5])), "u1 = 2.5 is outside"),
        ((np.zeros(4), 0.0), "one per line"),
    ],
)
def test_bad_per_line_flows_are_refused(flow, message):
    with pytest.raises(ValueError, match=message):
        green_filter_1d(np.zeros((3, 8)), flow, axis=1)
