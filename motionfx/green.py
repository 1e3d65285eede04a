"""The 1D affine Green's operator of the paper's eqs. (9)–(13), computed exactly in O(N).

The matching equation (9),

    (U²/2)·f2'' + U·f2' + f2 = f1,        U(x) = u0 + u1·x,   x_U = −u0/u1,

becomes, in the log-distance s = ln|x − x_U| (the same on both sides of x_U), the
constant-coefficient equation a·f2_ss + b·f2_s + f2 = f1 with a = u1²/2, b = u1(1 − u1/2).
Its bounded Green's function is a damped sinusoid in s,

    g(Δ) = (1/(aβ))·e^(−|α|Δ)·sin(βΔ),   α = 1/2 − 1/u1,   β = √(1 + u1 − u1²/4)/|u1|,

with Δ ≥ 0 measured downstream: away from x_U for an expansion (0 < u1 < 2), towards it for a
contraction (2 − 2√2 < u1 < 0). For x > x_U this is the paper's G+ of eq. (12); on the side
x < x_U it is its mirror image (eqs. (14)–(15) as printed do not solve (11); see the design
note). Uniform flow (u1 = 0) is eq. (4): g(Δ) = (2/|u|)·e^(−Δ/|u|)·sin(Δ/|u|) in x.

Discretisation (design note, section 4): f1 is linear between samples and replicated beyond
the borders, and g = Im(e^(mΔ))/(aβ) with m = −|α| + iβ, so one complex state per line obeys

    Z_k = p_k·Z_(k−1) + c0_k·f1_(k−1) + c1_k·f1_k,     f2_k = Im(Z_k),

with p_k = e^(m·h_k) and c0_k, c1_k the closed-form integrals of e^(m(τ_k − τ)) against the
two linear-interpolation weights over the segment (τ the downstream coordinate, h_k the segment
length in τ, 1/(aβ) folded in). It is exact for piecewise-linear input, costs a few
multiply-adds per sample whatever u0 and u1 are, and needs no kernel truncation. The
coefficients depend on the position only, so they are computed once per pass and shared by
every line; the sweep itself is a compiled (numba) loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from .flow import Flow1D
from .imaging import check_image, restore_dtype, row_flow, to_float, work_dtype

# Beyond this distance of the fixed point (times √N) the flow is uniform to within the
# rounding of the log-distance coefficients, which lose about eps·|x_U| relative precision;
# the uniform-flow operator with U taken at the line's centre is then the more accurate one.
_FAR_FIXED_POINT = 1e8


# Below this displacement (pixels) everywhere on the line the kernel is narrower than the
# rounding of any output: the pass is the identity (and the coefficients would overflow).
_NEGLIGIBLE_FLOW = 1e-12


@dataclass(frozen=True)
class _Plan:
    """The sweeps of one pass over N positions: everything but the data.

    Sweep j covers ``order[start[j]:start[j + 1]]`` in downstream order. Its first state is
    Z = q0_j·A + q1_j·f[order[start[j]]] with A = (1 − w_j)·f[ia_j] + w_j·f[ib_j] (the edge
    value for a border start, f1(x_U) interpolated for a start at the fixed point).
    ``copy`` lists positions that keep their value (a fixed point on a sample).
    """

    order: np.ndarray  # int64 positions in sweep order
    p: np.ndarray  # complex, per entry of order (unused at each sweep's first entry)
    c0: np.ndarray
    c1: np.ndarray
    start: np.ndarray  # int64, len = n_sweeps + 1
    ia: np.ndarray
    ib: np.ndarray
    w: np.ndarray
    q0: np.ndarray
    q1: np.ndarray
    copy: np.ndarray  # int64


def _roots(u1: float) -> tuple[complex, float]:
    """m = −|α| + iβ (the root that decays downstream) and the gain 1/(aβ) of eq. (12).

    aβ = (u1²/2)·√(1 + u1 − u1²/4)/|u1| is formed without u1², which underflows for tiny u1
    (Flow1D guarantees the square root's argument is positive).
    """
    root = math.sqrt(1.0 + u1 - 0.25 * u1 * u1)
    return complex(-abs(0.5 - 1.0 / u1), root / abs(u1)), 2.0 / (abs(u1) * root)


def _phi12(z: complex) -> tuple[complex, complex]:
    """φ1(z) = (e^z − 1)/z and φ2(z) = (e^z − 1 − z)/z², without cancellation or overflow.

    A Taylor series where |z| is small; φ2 = (φ1 − 1)/z elsewhere, which never forms z²."""
    if abs(z) < 1e-2:
        phi1 = phi2 = 0j
        term = 1.0 + 0j
        for k in range(1, 9):  # |z|^8/10! < 1e-22
            phi1 += term / math.factorial(k)
            phi2 += term / math.factorial(k + 1)
            term *= z
        return phi1, phi2
    phi1 = (np.exp(z) - 1.0) / z
    return phi1, (phi1 - 1.0) / z


def _log_segments(d: np.ndarray, m: complex, eps: int) -> tuple[np.ndarray, ...]:
    """p, c0, c1 for consecutive distances d[0..L−1] (downstream order, all > 0).

    With τ = eps·ln d the downstream coordinate, on a segment d = d_(k−1)·e^(eps·u),
    u ∈ [0, h], and f1 = f_(k−1) + (f_k − f_(k−1))·(d − d_(k−1))/(d_k − d_(k−1)):

        E0 = ∫ e^(m(h−u)) du              = (e^(mh) − 1)/m
        E1 = ∫ e^(m(h−u)) (d − d_(k−1)) du = d_(k−1)·[(e^(eps·h) − e^(mh))/(eps − m) − E0]

    so c1 = E1/(d_k − d_(k−1)) and c0 = E0 − c1.
    """
    d_prev, d_next = d[:-1], d[1:]
    h = np.log1p(np.abs(d_next - d_prev) / np.minimum(d_prev, d_next))
    emh = np.exp(m * h)
    e0 = (emh - 1.0) / m
    e1 = d_prev * ((np.exp(eps * h) - emh) / (eps - m) - e0)
    c1 = e1 / (d_next - d_prev)
    return emh, e0 - c1, c1


def _plan(n: int, flow: Flow1D) -> _Plan:
    """Lay out the sweeps of one pass over positions x = 0 … n − 1 for ``flow``."""
    x_u = flow.fixed_point
    if x_u is not None and abs(x_u) > _FAR_FIXED_POINT * math.sqrt(n):
        flow = Flow1D(flow(0.5 * (n - 1)), 0.0)
        x_u = None
    sweeps: list[tuple] = []  # (order, p, c0, c1, ia, ib, w, q0, q1)
    copy: list[int] = []
    positions = np.arange(n, dtype=np.int64)

    if max(abs(flow(0.0)), abs(flow(n - 1.0))) < _NEGLIGIBLE_FLOW:
        copy = list(range(n))  # the kernel is narrower than rounding: f2 = f1
    elif x_u is None:  # uniform flow, eq. (4): τ = ±x, h = 1
        u = abs(flow.u0)
        mu = complex(-1.0, 1.0)  # m·|u|: the root of eq. (4)'s characteristic polynomial
        m = mu / u
        # per unit step: E0 = φ1(m) and the weight of f_k is φ2(m), both times 1/(aβ) = 2/|u|
        phi1, phi2 = _phi12(m)
        order = positions if flow.u0 > 0 else positions[::-1].copy()
        ones = np.ones(n)
        sweeps.append((order, np.exp(m) * ones, 2.0 * (phi1 - phi2) / u * ones,
                       2.0 * phi2 / u * ones, order[0], order[0], 0.0, -2.0 / mu, 0.0))
    else:
        m, gain = _roots(flow.u1)
        expansion = flow.u1 > 0
        eps = 1 if expansion else -1
        inside = 0.0 <= x_u <= n - 1
        on_sample = inside and float(x_u).is_integer()
        if on_sample:
            copy.append(int(x_u))
        for side in (+1, -1):
            sel = positions[(positions - x_u) * side > 0]
            if sel.size == 0:
                continue
            d = np.abs(sel - x_u).astype(np.float64)
            # downstream order: increasing distance for an expansion, decreasing otherwise
            if (side > 0) != expansion:
                sel, d = sel[::-1].copy(), d[::-1].copy()
            p, c0, c1 = _log_segments(d, m, eps)
            p = np.concatenate(([0.0], p))
            c0 = np.concatenate(([0.0], c0)) * gain
            c1 = np.concatenate(([0.0], c1)) * gain
            if expansion and inside:
                # start at the fixed point, d = 0: f1 = A + (f_0 − A)·d/d_0 integrated from
                # τ = −∞ gives Z_0 = −A/m + (f_0 − A)/(1 − m).
                lo = min(int(math.floor(x_u)), n - 1)
                hi = min(lo + 1, n - 1)
                w = x_u - lo
                q0 = (-1.0 / m - 1.0 / (1.0 - m)) * gain
                q1 = gain / (1.0 - m)
                sweeps.append((sel, p, c0, c1, lo, hi, w, q0, q1))
            else:
                # upstream end at a replicated border: steady state of the edge value, −f/m
                sweeps.append((sel, p, c0, c1, sel[0], sel[0], 0.0, -gain / m, 0.0))

    lengths = [len(s[0]) for s in sweeps]
    cat = lambda i, dt: (np.concatenate([s[i] for s in sweeps]).astype(dt) if sweeps
                         else np.zeros(0, dt))
    return _Plan(
        order=cat(0, np.int64),
        p=cat(1, np.complex128),
        c0=cat(2, np.complex128),
        c1=cat(3, np.complex128),
        start=np.concatenate(([0], np.cumsum(lengths))).astype(np.int64),
        ia=np.array([s[4] for s in sweeps], np.int64),
        ib=np.array([s[5] for s in sweeps], np.int64),
        w=np.array([s[6] for s in sweeps], np.float64),
        q0=np.array([s[7] for s in sweeps], np.complex128),
        q1=np.array([s[8] for s in sweeps], np.complex128),
        copy=np.array(copy, np.int64),
    )


_CHUNK = 512  # lanes per task when the inner axis is long: the state stays in L1
_BLOCK = 16  # outer lines gathered per task when the inner axis is short (an x pass)


@numba.njit(cache=True, nogil=True, fastmath={"contract"})
def _sweep_lanes(f, out, o, lo_, hi_, order, pr, pi, c0r, c0i, c1r, c1i, start, ia, ib, w, q0r,
                 q0i, q1r, q1i, copy):  # pragma: no cover - compiled
    """Run every sweep on lanes lo…hi−1 of the (outer, N, inner) arrays ``f`` → ``out``, line o.

    The lane loop is innermost and contiguous, so it vectorises; the recursion runs over N.
    Lane indices are unsigned, which spares numba's negative-index checks (they would stop
    the vectoriser). ``out`` may be ``f`` itself: each row is copied to a private buffer before
    its position is written, and the previous row is kept the same way.
    """
    lo = np.uint64(lo_)
    lanes = np.uint64(hi_) - lo
    n_sweeps = start.shape[0] - 1
    dt = out.dtype  # f may be an integer image: everything is computed in out's float type
    zr = np.empty(lanes, dt)
    zi = np.empty(lanes, dt)
    prev = np.empty(lanes, dt)
    cur = np.empty(lanes, dt)
    anchor = np.empty((n_sweeps, lanes), dt)  # start values, read before any write
    for s in range(n_sweeps):
        fa, fb, an, wt = f[o, ia[s]], f[o, ib[s]], anchor[s], w[s]
        for q in range(lanes):
            an[q] = (1.0 - wt) * fa[lo + q] + wt * fb[lo + q]
    for j in range(copy.shape[0]):
        src, dst = f[o, copy[j]], out[o, copy[j]]
        for q in range(lanes):
            dst[lo + q] = src[lo + q]
    for s in range(n_sweeps):
        k0 = start[s]
        fv, ov, an = f[o, order[k0]], out[o, order[k0]], anchor[s]
        for q in range(lanes):
            prev[q] = fv[lo + q]
        for q in range(lanes):
            zr[q] = q0r[s] * an[q] + q1r[s] * prev[q]
            zi[q] = q0i[s] * an[q] + q1i[s] * prev[q]
            ov[lo + q] = zi[q]
        for k in range(k0 + 1, start[s + 1]):
            ar, ai = pr[k], pi[k]
            br, bi = c0r[k], c0i[k]
            cr, ci = c1r[k], c1i[k]
            fk, ov = f[o, order[k]], out[o, order[k]]
            for q in range(lanes):
                cur[q] = fk[lo + q]
            for q in range(lanes):
                r = zr[q]
                i = zi[q]
                zr[q] = ar * r - ai * i + br * prev[q] + cr * cur[q]
                ni = ar * i + ai * r + bi * prev[q] + ci * cur[q]
                zi[q] = ni
                ov[lo + q] = ni
            prev, cur = cur, prev


@numba.njit(parallel=True, cache=True, nogil=True)
def _sweep_inner(f, out, *coef):  # pragma: no cover - compiled
    """(outer, N, inner) with a long inner axis: tasks are blocks of contiguous lanes."""
    n_outer, _, n_inner = f.shape
    n_chunks = (n_inner + _CHUNK - 1) // _CHUNK
    for task in numba.prange(n_outer * n_chunks):
        o = task // n_chunks
        lo = (task % n_chunks) * _CHUNK
        _sweep_lanes(f, out, o, lo, min(lo + _CHUNK, n_inner), *coef)


@numba.njit(cache=True, nogil=True, inline="always")
def _copy_pixel(dst, d0, src, s0, width):  # pragma: no cover - compiled
    """dst[d0 : d0 + width] = src[s0 : s0 + width]; unrolled for 1, 3 and 4 channels (a
    runtime-length loop of 3 costs as much as the whole recursion)."""
    one = np.uint64(1)
    if width == 3:
        dst[d0] = src[s0]
        dst[d0 + one] = src[s0 + one]
        dst[d0 + one + one] = src[s0 + one + one]
    elif width == 1:
        dst[d0] = src[s0]
    elif width == 4:
        for c in range(4):
            dst[d0 + np.uint64(c)] = src[s0 + np.uint64(c)]
    else:
        for c in range(width):
            dst[d0 + c] = src[s0 + c]


@numba.njit(parallel=True, cache=True, nogil=True)
def _sweep_outer(f, out, *coef):  # pragma: no cover - compiled
    """(outer, N, inner) with a short inner axis: gather a block of lines into contiguous
    lanes (an in-cache transpose), sweep, scatter back. Position-major copy loops keep the
    buffer's writes sequential and read the block's lines as parallel streams."""
    n_outer, n, n_inner = f.shape
    width = np.uint64(n_inner)
    zero = np.uint64(0)
    n_blocks = (n_outer + _BLOCK - 1) // _BLOCK
    for blk in numba.prange(n_blocks):
        lo = blk * _BLOCK
        nb = min(lo + _BLOCK, n_outer) - lo
        buf = np.empty((1, n, nb * n_inner), out.dtype)
        for k in range(n):
            row = buf[0, k]
            for b in range(nb):
                _copy_pixel(row, np.uint64(b) * width, f[lo + b, k], zero, width)
        _sweep_lanes(buf, buf, 0, 0, nb * n_inner, *coef)
        for k in range(n):
            row = buf[0, k]
            for b in range(nb):
                _copy_pixel(out[lo + b, k], zero, row, np.uint64(b) * width, width)


def _run(f3: np.ndarray, plan: _Plan, out: np.ndarray) -> np.ndarray:
    """Apply ``plan`` along axis 1 of the (outer, N, inner) array ``f3`` into the float array
    ``out`` of the same shape (``f3`` itself is allowed, for an in-place pass). The kernels
    compute in ``out``'s dtype and read ``f3`` in its own, so an 8- or 16-bit image needs no
    separate conversion pass."""
    dt = out.dtype
    parts = lambda z: (np.ascontiguousarray(z.real, dt), np.ascontiguousarray(z.imag, dt))
    kernel = _sweep_inner if f3.shape[2] >= 64 else _sweep_outer
    kernel(f3, out, plan.order, *parts(plan.p), *parts(plan.c0), *parts(plan.c1), plan.start,
           plan.ia, plan.ib, plan.w.astype(dt), *parts(plan.q0), *parts(plan.q1), plan.copy)
    return out


def green_filter_1d(a: np.ndarray, flow: Flow1D, axis: int = -1) -> np.ndarray:
    """Apply the 1D affine Green's operator (eq. 10 with the kernel of eq. 12) along ``axis``.

    Parameters
    ----------
    a : array_like
        Real samples; sample i along ``axis`` is at coordinate x = i.
    flow : Flow1D
        U(x) = u0 + u1·x, in pixels along ``axis``.
    axis : int, optional
        The axis to filter along.

    Returns
    -------
    ndarray
        f2 = ∫ G(x, ξ) f1(ξ) dξ with f1 linear between samples and replicated beyond the ends:
        float64 for float64 input, float32 otherwise. The fixed point keeps its value, a
        constant stays constant (unit gain, ∫ g = 1 since α² + β² = 1/a).
    """
    a = np.asarray(a)
    dt = np.float64 if a.dtype == np.float64 else np.float32
    if a.ndim == 0:
        raise ValueError("green_filter_1d needs at least one axis")
    return _filter_axis(a.astype(dt, copy=False), flow, axis % a.ndim)


def _filter_axis(a: np.ndarray, flow: Flow1D, axis: int, in_place: bool = False,
                 dtype: np.dtype | None = None) -> np.ndarray:
    """The operator along ``axis`` of ``a``, into a new array of ``dtype`` (default a's, which
    must then be float), or into ``a`` itself if ``in_place`` (a C-contiguous float array)."""
    n = a.shape[axis]
    dtype = np.dtype(dtype or a.dtype)
    if flow.is_identity or a.size == 0:
        return a if in_place else a.astype(dtype)
    outer = int(np.prod(a.shape[:axis], dtype=np.int64))
    inner = int(np.prod(a.shape[axis + 1:], dtype=np.int64))
    f3 = np.ascontiguousarray(a).reshape(outer, n, inner)
    out = f3 if in_place else np.empty(f3.shape, dtype)
    return _run(f3, _plan(n, flow), out).reshape(a.shape)


def green_filter(image: np.ndarray, x: Flow1D | None = None, y: Flow1D | None = None) -> np.ndarray:
    """The separable 2D Green's filter of eq. (22): G(x, y; ξ, η) = G1(x, ξ)·G2(y, η).

    Parameters
    ----------
    image : ndarray
        H×W or H×W×C (BGR, any channel count), uint8, uint16, float32 or float64.
    x : Flow1D, optional
        Horizontal flow U(x) = u0 + u1·x along columns (x = column index).
    y : Flow1D, optional
        Vertical flow V(y) = v0 + v2·y in the paper's frame: y up from the bottom row
        (y = H − 1 − row), so a positive v0 moves content up the screen.

    Returns
    -------
    ndarray
        Same shape and dtype; uint8 and uint16 rounded and clipped, floats unclipped.

    Notes
    -----
    The two passes commute (each is linear and acts on its own axis), so their order does not
    matter.
    """
    image = check_image(image)
    dtype = work_dtype(image.dtype)
    moves = [(flow, axis) for flow, axis in ((x, 1), (y, 0)) if flow is not None and not flow.is_identity]
    if not moves:
        return image.copy()
    out = image
    for k, (flow, axis) in enumerate(moves):
        if axis == 0:
            flow = row_flow(flow, image.shape[0])
        # the first pass reads the image (any dtype) into a new float array; the second
        # overwrites that array
        out = _filter_axis(out, flow, axis, in_place=k > 0, dtype=dtype)
    return restore_dtype(out, image.dtype, overwrite=True)


def directional_green_filter(image: np.ndarray, u: float, theta: float) -> np.ndarray:
    """Uniform-flow Green's filter along a general direction θ (eqs. 2–4).

    The image is filtered along the lines y − γx = const (the lines of direction θ; γ = tan θ
    when the direction is shallow, |cos θ| ≥ |sin θ|), by shearing them onto rows, applying
    eq. (4) along them, and shearing back. For steep directions (|sin θ| > |cos θ|) the roles
    of x and y are swapped, γ = cot θ and the lines are x − γy = const, so that the shear
    stays at most 1.

    Parameters
    ----------
    image : ndarray
        H×W or H×W×C, uint8, uint16, float32 or float64.
    u : float
        Displacement per frame, as its projection on the axis the filter runs on (x for a
        shallow direction, y for a steep one): the motion vector is
        (u/|cos θ|)·(cos θ, sin θ) for a shallow direction and (u/|sin θ|)·(cos θ, sin θ)
        for a steep one, i.e. u along +θ. In components that is (u, γu) only when
        cos θ > 0 (resp. (γu, u) when sin θ > 0); at θ = 180°, for instance, it is (−u, 0).
    theta : float
        Direction in degrees in the paper's frame (counter-clockwise from +x, y up).

    Returns
    -------
    ndarray
        Same shape and dtype.
    """
    import cv2

    image = check_image(image)
    if not math.isfinite(theta) or not math.isfinite(u):
        raise ValueError("u and theta must be finite")
    flow = Flow1D(u)
    t = math.radians(theta)
    work = to_float(image)
    height, width = image.shape[:2]
    # Work on an image whose rows point along +x of the paper's frame with y up (flip rows);
    # for steep directions transpose so the filter runs along the paper's y instead.
    steep = abs(math.cos(t)) < abs(math.sin(t))
    up = work[::-1]
    if steep:
        up = np.ascontiguousarray(np.swapaxes(up, 0, 1))
        direction = (math.sin(t), math.cos(t))  # (along the new rows, along the new columns)
    else:
        direction = (math.cos(t), math.sin(t))
    gamma = direction[1] / direction[0]
    if direction[0] < 0:  # motion towards −axis: a negative flow along it
        flow = Flow1D(-u)
    rows, cols = up.shape[:2]
    # shear: sample (row, col) of the sheared image = up(row + γ·col, col) so that the line
    # row_up = row0 + γ·col becomes row0
    shear = np.array([[1.0, 0.0, 0.0], [gamma, 1.0, 0.0]])
    pad = int(math.ceil(abs(gamma) * (cols - 1)))
    offset = -pad if gamma > 0 else 0
    shear[1, 2] = offset
    sheared_rows = rows + pad
    flags = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
    sheared = _warp_channels(up, shear, (cols, sheared_rows), flags)
    filtered = green_filter_1d(sheared, flow, axis=1)
    # inverse: up(row, col) = sheared(row − γ·col − offset, col)
    unshear = np.array([[1.0, 0.0, 0.0], [-gamma, 1.0, -offset]])
    back = _warp_channels(filtered, unshear, (cols, rows), flags)
    if steep:
        back = np.swapaxes(back, 0, 1)
    return restore_dtype(np.ascontiguousarray(back[::-1]).reshape(image.shape), image.dtype)


def _warp_channels(src: np.ndarray, matrix: np.ndarray, size: tuple[int, int], flags: int):
    import cv2

    src = np.ascontiguousarray(src)
    if src.ndim == 3 and src.shape[2] > 4:
        return np.stack([_warp_channels(src[..., k], matrix, size, flags)
                         for k in range(src.shape[2])], axis=-1)
    out = cv2.warpAffine(src, matrix, size, flags=flags, borderMode=cv2.BORDER_REPLICATE)
    return out.reshape(out.shape[:2] + src.shape[2:])
