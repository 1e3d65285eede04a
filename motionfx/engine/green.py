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

import functools
import math
import threading
import time
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from numba.extending import overload

from . import jit, threads
from .flow import Flow1D
from .imaging import check_image, row_flow, work_dtype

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
        sweeps.append(
            (
                order,
                np.exp(m) * ones,
                2.0 * (phi1 - phi2) / u * ones,
                2.0 * phi2 / u * ones,
                order[0],
                order[0],
                0.0,
                -2.0 / mu,
                0.0,
            )
        )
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

    def cat(i, dt):
        return np.concatenate([s[i] for s in sweeps]).astype(dt) if sweeps else np.zeros(0, dt)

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


jit.claim_cache_dir()  # the kernels below are cached in motionfx's user cache folder

# Lanes per task when the inner axis is long. Longer runs per row pay the row's cache and TLB
# miss over more lanes: the 1080p float32 filter took 12.1–13.5 ms with 2048 where it took
# 15.2–15.8 with 512 (three alternating runs); the state (4 rows of lanes) then fills L1.
# Shorter when threads need more tasks to share (_lane_chunk).
_CHUNK = 2048
_MIN_CHUNK = 512
_BLOCK = 16  # outer lines gathered per task when the inner axis is short (an x pass)
# Below this many samples (about 1280×546 BGR pixels) a pass runs in the calling thread. A
# helper must be woken, and on a busy machine it can wait a time slice for a core or be
# preempted holding a piece the caller then waits for: at 640×360 BGR on a busy machine, 2
# threads took 7.9 ms where 1 took 1.9 (benchmarks/README.md). The passes are memory-bound,
# so a second thread pays only on large frames.
_SERIAL_SAMPLES = 1 << 21
# Coefficient tables kept for flows that come back (a looping schedule, a comparison grid).
_PLAN_CACHE = 64

# The kernels take (f, out, task_lo, task_hi, chunk, *_tables(...)); a pass computes in the
# dtype of ``coef``, reads ``f`` in its own dtype and writes ``out`` in its own, rounding
# and clipping when that is an integer type. The set of (f, out) dtypes is fixed (see
# :data:`KERNEL_DTYPES`), so the kernels compile once, for these, and are cached on disk.


def _cast(value, ref):  # pragma: no cover - replaced by its overload in compiled code
    raise NotImplementedError


@overload(_cast, inline="always")
def _cast_overload(value, ref):
    """``value`` as it is to be stored in the array ``ref``: for an integer array rounded half
    to even and clipped to its range, as :func:`motionfx.engine.imaging.restore_dtype` does."""
    if isinstance(ref.dtype, numba.types.Integer):
        info = np.iinfo(np.dtype(str(ref.dtype)))
        # bounds in the value's own type: float64 constants would halve the vector width
        ftype = np.float32 if value == numba.types.float32 else np.float64
        lo, hi = ftype(info.min), ftype(info.max)
        return lambda value, ref: min(max(np.rint(value), lo), hi)
    return lambda value, ref: value


def _round_for(values, lanes, ref):  # pragma: no cover - replaced by its overload
    raise NotImplementedError


@overload(_round_for, inline="always")
def _round_for_overload(values, lanes, ref):
    """Round and clip lanes 0…lanes−1 of the (N, lanes) float array ``values`` in place as
    :func:`_cast` would for the array ``ref``; nothing for a float ``ref``. Done on the
    contiguous block it vectorises, where a strided scatter would not."""
    if isinstance(ref.dtype, numba.types.Integer):

        def impl(values, lanes, ref):
            for k in range(values.shape[0]):
                for q in range(lanes):
                    values[k, q] = _cast(values[k, q], ref)

        return impl
    return lambda values, lanes, ref: None


@numba.njit(cache=True, nogil=True, fastmath={"contract"})
def _sweep_lanes(f, out, o_, lo_, hi_, order, coef, start, ends, sweep, copy):  # pragma: no cover
    """Run every sweep on lanes lo…hi−1 of the (outer, N, inner) arrays ``f`` → ``out``, line o.

    ``coef`` holds (Re p, Im p, Re c0, Im c0, Re c1, Im c1) per entry of ``order``; ``sweep``
    (w, Re q0, Im q0, Re q1, Im q1) and ``ends`` (ia, ib) per sweep. The lane loop is
    innermost and contiguous, so it vectorises; the recursion runs over N. Lane indices are
    unsigned, which spares numba's negative-index checks (they would stop the vectoriser).
    ``out`` may be ``f`` itself: each row is copied to a private buffer before its position
    is written, and the previous row is kept the same way.
    """
    lo = np.uint64(lo_)
    lanes = np.uint64(hi_) - lo
    n_sweeps = start.shape[0] - 1
    dt = coef.dtype
    pr, pi, c0r, c0i, c1r, c1i = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5]
    w, q0r, q0i, q1r, q1i = sweep[0], sweep[1], sweep[2], sweep[3], sweep[4]
    zr = np.empty(lanes, dt)
    zi = np.empty(lanes, dt)
    prev = np.empty(lanes, dt)
    cur = np.empty(lanes, dt)
    anchor = np.empty((n_sweeps, lanes), dt)  # start values, read before any write
    o = np.uint64(o_)
    for s in range(n_sweeps):
        ka, kb, wt = np.uint64(ends[0, s]), np.uint64(ends[1, s]), w[s]
        for q in range(lanes):
            anchor[s, q] = (1.0 - wt) * f[o, ka, lo + q] + wt * f[o, kb, lo + q]
    for j in range(copy.shape[0]):
        kc = np.uint64(copy[j])
        for q in range(lanes):
            out[o, kc, lo + q] = _cast(f[o, kc, lo + q], out)
    for s in range(n_sweeps):
        k0 = start[s]
        ks = np.uint64(order[k0])
        for q in range(lanes):
            prev[q] = f[o, ks, lo + q]
        for q in range(lanes):
            zr[q] = q0r[s] * anchor[s, q] + q1r[s] * prev[q]
            zi[q] = q0i[s] * anchor[s, q] + q1i[s] * prev[q]
            out[o, ks, lo + q] = _cast(zi[q], out)
        for k in range(k0 + 1, start[s + 1]):
            ar, ai = pr[k], pi[k]
            br, bi = c0r[k], c0i[k]
            cr, ci = c1r[k], c1i[k]
            kk = np.uint64(order[k])
            for q in range(lanes):
                cur[q] = f[o, kk, lo + q]
            for q in range(lanes):
                r = zr[q]
                i = zi[q]
                zr[q] = ar * r - ai * i + br * prev[q] + cr * cur[q]
                ni = ar * i + ai * r + bi * prev[q] + ci * cur[q]
                zi[q] = ni
                out[o, kk, lo + q] = _cast(ni, out)
            prev, cur = cur, prev


@numba.njit(cache=True, nogil=True)
def _sweep_inner(f, out, t0, t1, chunk, order, coef, start, ends, sweep, copy):  # pragma: no cover
    """(outer, N, inner) with a long inner axis: tasks t0…t1−1 of (line, ``chunk`` lanes)."""
    n_inner = f.shape[2]
    n_chunks = (n_inner + chunk - 1) // chunk
    for task in range(t0, t1):
        o = task // n_chunks
        lo = (task % n_chunks) * chunk
        _sweep_lanes(f, out, o, lo, min(lo + chunk, n_inner), order, coef, start, ends, sweep, copy)


@numba.njit(cache=True, nogil=True)
def _sweep_outer(f, out, t0, t1, chunk, order, coef, start, ends, sweep, copy):  # pragma: no cover
    """(outer, N, inner) with a short inner axis, tasks t0…t1−1 of blocks of lines: gather a
    block of lines into contiguous lanes (an in-cache transpose), sweep, scatter back.
    Position-major copy loops keep the buffer's writes sequential and read the block's lines
    as parallel streams. The pixel copies index the 3D arrays directly (a view per pixel
    costs two atomic reference-count updates) and are unrolled for 1, 3 and 4 channels (a
    runtime-length loop of 3 costs as much as the whole recursion)."""
    n_outer, n, n_inner = f.shape
    width = np.uint64(n_inner)
    buf = np.empty((1, n, _BLOCK * n_inner), coef.dtype)
    row = buf[0]
    for blk in range(t0, t1):
        lo = np.uint64(blk * _BLOCK)
        nb = np.uint64(min(blk * _BLOCK + _BLOCK, n_outer)) - lo
        for k in range(n):
            uk = np.uint64(k)
            for b in range(nb):
                ub, d = lo + b, b * width
                if width == 3:
                    row[uk, d] = f[ub, uk, 0]
                    row[uk, d + 1] = f[ub, uk, 1]
                    row[uk, d + 2] = f[ub, uk, 2]
                elif width == 1:
                    row[uk, d] = f[ub, uk, 0]
                elif width == 4:
                    row[uk, d] = f[ub, uk, 0]
                    row[uk, d + 1] = f[ub, uk, 1]
                    row[uk, d + 2] = f[ub, uk, 2]
                    row[uk, d + 3] = f[ub, uk, 3]
                else:
                    for c in range(width):
                        row[uk, d + c] = f[ub, uk, c]
        _sweep_lanes(buf, buf, 0, 0, nb * width, order, coef, start, ends, sweep, copy)
        _round_for(row, nb * width, out)  # then the scatter's casts are exact
        for k in range(n):
            uk = np.uint64(k)
            for b in range(nb):
                ub, d = lo + b, b * width
                if width == 3:
                    out[ub, uk, 0] = row[uk, d]
                    out[ub, uk, 1] = row[uk, d + 1]
                    out[ub, uk, 2] = row[uk, d + 2]
                elif width == 1:
                    out[ub, uk, 0] = row[uk, d]
                elif width == 4:
                    out[ub, uk, 0] = row[uk, d]
                    out[ub, uk, 1] = row[uk, d + 1]
                    out[ub, uk, 2] = row[uk, d + 2]
                    out[ub, uk, 3] = row[uk, d + 3]
                else:
                    for c in range(width):
                        out[ub, uk, c] = row[uk, d + c]


@numba.njit(cache=True, nogil=True, fastmath={"contract"})
def _lines_gathered(f, out, run, coef, buf, zr, zi, prev, lc):  # pragma: no cover
    """One run of ``_sweep_lines`` over several short lines (an x pass): gather the block into
    the contiguous lanes of ``buf`` (an in-cache transpose, as in ``_sweep_outer``), sweep it
    in place with each lane's coefficients, round, scatter back."""
    n = f.shape[1]
    per_outer = coef.shape[0] > 1
    per_lane = coef.shape[2] > 1
    o0 = np.uint64(run[0])
    nb = np.uint64(run[1]) - o0
    lo = np.uint64(run[2])
    width = np.uint64(run[3]) - lo
    back = run[4] != 0
    lanes = nb * width
    for c in range(6):
        for b in range(nb):
            co = o0 + b if per_outer else np.uint64(0)
            for q in range(width):
                lc[c, b * width + q] = coef[co, c, lo + q] if per_lane else coef[co, c, 0]
    for k in range(n):  # position-major: sequential writes, the block's lines read as streams
        uk = np.uint64(k)
        for b in range(nb):  # unrolled for 1, 3, 4 lanes a line (see _sweep_outer)
            ub, d = o0 + b, b * width
            if width == 3:
                buf[uk, d] = f[ub, uk, lo]
                buf[uk, d + 1] = f[ub, uk, lo + 1]
                buf[uk, d + 2] = f[ub, uk, lo + 2]
            elif width == 1:
                buf[uk, d] = f[ub, uk, lo]
            elif width == 4:
                buf[uk, d] = f[ub, uk, lo]
                buf[uk, d + 1] = f[ub, uk, lo + 1]
                buf[uk, d + 2] = f[ub, uk, lo + 2]
                buf[uk, d + 3] = f[ub, uk, lo + 3]
            else:
                for q in range(width):
                    buf[uk, d + q] = f[ub, uk, lo + q]
    pr, pi, c0r, c0i, c1r, c1i = lc[0], lc[1], lc[2], lc[3], lc[4], lc[5]
    row = buf[np.uint64(n - 1) if back else np.uint64(0)]
    for q in range(lanes):  # Z_0 = (1 + i)·f_0, f2_0 = f_0: the first row stays as it is
        zr[q] = row[q]
        zi[q] = row[q]
        prev[q] = row[q]
    for j in range(1, n):
        row = buf[np.uint64(n - 1 - j) if back else np.uint64(j)]
        for q in range(lanes):
            cu = row[q]
            r = zr[q]
            i = zi[q]
            zr[q] = pr[q] * r - pi[q] * i + c0r[q] * prev[q] + c1r[q] * cu
            ni = pr[q] * i + pi[q] * r + c0i[q] * prev[q] + c1i[q] * cu
            zi[q] = ni
            prev[q] = cu
            row[q] = ni
    _round_for(buf, lanes, out)  # then the scatter's casts are exact
    for k in range(n):
        uk = np.uint64(k)
        for b in range(nb):
            ub, d = o0 + b, b * width
            if width == 3:
                out[ub, uk, lo] = buf[uk, d]
                out[ub, uk, lo + 1] = buf[uk, d + 1]
                out[ub, uk, lo + 2] = buf[uk, d + 2]
            elif width == 1:
                out[ub, uk, lo] = buf[uk, d]
            elif width == 4:
                out[ub, uk, lo] = buf[uk, d]
                out[ub, uk, lo + 1] = buf[uk, d + 1]
                out[ub, uk, lo + 2] = buf[uk, d + 2]
                out[ub, uk, lo + 3] = buf[uk, d + 3]
            else:
                for q in range(width):
                    out[ub, uk, lo + q] = buf[uk, d + q]


@numba.njit(cache=True, nogil=True, fastmath={"contract"})
def _lines_streamed(f, out, run, coef, zr, zi, prev, cur, lc):  # pragma: no cover
    """One run of ``_sweep_lines`` over lanes of one line (a y pass, or a long inner axis):
    row by row as ``_sweep_lanes`` does, each row copied to ``cur`` before its position is
    written (``out`` may be ``f``), the result stored as it is computed."""
    n = f.shape[1]
    per_outer = coef.shape[0] > 1
    per_lane = coef.shape[2] > 1
    o = np.uint64(run[0])
    lo = np.uint64(run[2])
    lanes = np.uint64(run[3]) - lo
    back = run[4] != 0
    co = o if per_outer else np.uint64(0)
    for c in range(6):
        for q in range(lanes):
            lc[c, q] = coef[co, c, lo + q] if per_lane else coef[co, c, 0]
    pr, pi, c0r, c0i, c1r, c1i = lc[0], lc[1], lc[2], lc[3], lc[4], lc[5]
    k0 = np.uint64(n - 1) if back else np.uint64(0)
    for q in range(lanes):
        v = f[o, k0, lo + q]
        zr[q] = v
        zi[q] = v
        prev[q] = v
    for q in range(lanes):
        out[o, k0, lo + q] = _cast(prev[q], out)
    for j in range(1, n):
        kk = np.uint64(n - 1 - j) if back else np.uint64(j)
        for q in range(lanes):
            cur[q] = f[o, kk, lo + q]
        for q in range(lanes):
            r = zr[q]
            i = zi[q]
            zr[q] = pr[q] * r - pi[q] * i + c0r[q] * prev[q] + c1r[q] * cur[q]
            ni = pr[q] * i + pi[q] * r + c0i[q] * prev[q] + c1i[q] * cur[q]
            zi[q] = ni
            out[o, kk, lo + q] = _cast(ni, out)
        prev, cur = cur, prev


@numba.njit(cache=True, nogil=True)
def _sweep_lines(f, out, t0, t1, runs, coef):  # pragma: no cover
    """Per-line uniform flows (eq. 4, u0 varying from line to line): runs t0…t1−1 of ``runs``.

    ``f`` and ``out`` are (outer, N, inner); run t is ``runs[t] = (o0, o1, lo, hi, back)``:
    lanes lo…hi−1 of lines o0…o1−1, swept over N upstream to downstream (backwards for
    ``back``, a flow towards lower indices). A run of several lines or of fewer than 64
    lanes (a short inner axis) is gathered into one block of (o1 − o0)·(hi − lo) contiguous
    lanes first (``_lines_gathered``); a long run of one line streams row by row
    (``_lines_streamed``).
    ``coef`` is (outer or 1, 6, inner or 1): (Re p, Im p, Re c0, Im c0, Re c1, Im c1) per
    line and lane, broadcast over an axis of length 1. Identity lanes have p = c0 = 0 and
    c1 = i. Every sweep starts from the steady state of the edge value, Z_0 = (1 + i)·f_0,
    which does not depend on u. ``out`` may be ``f``.
    """
    n = f.shape[1]
    dt = coef.dtype
    most, most_gathered = 1, 0
    for t in range(t0, t1):
        lanes = (runs[t, 1] - runs[t, 0]) * (runs[t, 3] - runs[t, 2])
        most = max(most, lanes)
        if runs[t, 1] - runs[t, 0] > 1 or runs[t, 3] - runs[t, 2] < 64:
            most_gathered = max(most_gathered, lanes)
    zr = np.empty(most, dt)
    zi = np.empty(most, dt)
    prev = np.empty(most, dt)
    cur = np.empty(most, dt)
    lc = np.empty((6, most), dt)
    buf = np.empty((n if most_gathered else 0, most_gathered), dt)
    for t in range(t0, t1):
        if runs[t, 1] - runs[t, 0] > 1 or runs[t, 3] - runs[t, 2] < 64:
            _lines_gathered(f, out, runs[t], coef, buf, zr, zi, prev, lc)
        else:
            _lines_streamed(f, out, runs[t], coef, zr, zi, prev, cur, lc)


jit.release_cache_dir()
jit.announce(_sweep_inner, _sweep_outer, _sweep_lines)

#: The (input, output) dtypes the kernels are compiled for, and the dtype they compute in.
#: A first pass reads the image into the working float type, a last pass writes the image's
#: own type; a single pass does both.
KERNEL_DTYPES = tuple(
    (np.dtype(a), np.dtype(b), np.dtype(w))
    for a, b, w in (
        ("float32", "float32", "float32"),
        ("float64", "float64", "float64"),
        ("uint8", "float32", "float32"),
        ("uint16", "float32", "float32"),
        ("float32", "uint8", "float32"),
        ("float32", "uint16", "float32"),
        ("uint8", "uint8", "float32"),
        ("uint16", "uint16", "float32"),
    )
)


@functools.lru_cache(maxsize=_PLAN_CACHE)
def _tables(n: int, flow: Flow1D, dtype: np.dtype) -> tuple[np.ndarray, ...]:
    """The kernels' arguments for a pass of ``n`` positions: ``_plan`` packed in ``dtype``,
    read-only (they are shared by every call with the same flow)."""
    plan = _plan(n, flow)
    coef = np.stack(
        [plan.p.real, plan.p.imag, plan.c0.real, plan.c0.imag, plan.c1.real, plan.c1.imag]
    ).astype(dtype)
    sweep = (
        np.stack([plan.w, plan.q0.real, plan.q0.imag, plan.q1.real, plan.q1.imag])
        .astype(dtype)
        .reshape(5, -1)
    )
    if not (np.isfinite(coef).all() and np.isfinite(sweep).all()):
        # finite coefficients and finite input give finite output: the fused integer store
        # relies on it (it has no NaN to report)
        raise ArithmeticError(f"non-finite Green coefficients for {flow} over {n} samples")
    tables: tuple[np.ndarray, ...] = (
        plan.order,
        coef,
        plan.start,
        np.stack([plan.ia, plan.ib]).reshape(2, -1),
        sweep,
        plan.copy,
    )
    tables = tuple(np.ascontiguousarray(t) for t in tables)
    for t in tables:
        t.setflags(write=False)
    return tables


def _run(f3: np.ndarray, tables: tuple, out: np.ndarray) -> np.ndarray:
    """Apply a pass along axis 1 of the (outer, N, inner) array ``f3`` into ``out`` (same
    shape, any kernel dtype; ``f3`` itself for an in-place pass), threads permitting."""
    n_outer, _, n_inner = f3.shape
    serial = f3.size < _SERIAL_SAMPLES
    if (
        n_inner < 64
        and f3.size >= _BAND_SAMPLES
        and f3.dtype in _BAND_INPUTS
        and f3.flags.c_contiguous
        and out.flags.c_contiguous
    ):
        return _run_bands(f3, tables, out, serial)
    chunk = _lane_chunk(n_outer, n_inner, 1 if serial else threads.get_threads())
    if n_inner >= 64:
        kernel, n_tasks = _sweep_inner, n_outer * -(-n_inner // chunk)
    else:
        kernel, n_tasks = _sweep_outer, -(-n_outer // _BLOCK)
    call = jit.recovering(kernel)  # a corrupt cache: discarded, compiled again
    threads.parallel_for(
        lambda t0, t1: call(f3, out, t0, t1, chunk, *tables), n_tasks, serial=serial
    )
    return out


# An x pass on integer input (a short inner axis: the channels) runs by bands of lines that
# OpenCV transposes in cache, as single-channel matrices of lines × (positions·channels), into
# the vertical pass's layout (positions, channels·lines); ``_sweep_inner`` sweeps that (the
# same per-lane arithmetic as ``_sweep_outer``'s, lanes in another order, so the same bits)
# and OpenCV transposes it back into ``out``. cv2.transpose moves 1- and 2-byte values with
# vector code where ``_sweep_outer``'s gather and scatter move one value at a time (they were
# most of its time). At 1080p BGR uint8, one thread, the pass into float32 took 14 ms
# instead of 21–29 and the uint8 → uint8 pass 11 ms instead of 27 (load 1.8); transposing
# whole 3-channel pixels instead was slower (17 and 13 ms at load 1). Float input is not
# faster by bands (19.8 against 19.2 ms, float32), so it keeps ``_sweep_outer``. 96 lanes
# a band measured best of 48, 96 and 192 (benchmarks/README.md).
_BAND_INPUTS = (np.dtype(np.uint8), np.dtype(np.uint16))
_BAND_LANES = 96  # channels·lines a band: lanes enough for the sweep, a band in L2
# Below this many samples the gathered kernel's one call costs less than the bands' calls
# (one thread, load 1.5: 64×64 BGR 48 µs gathered against 53 by bands, 128×160 208 against
# 152, 256×256 gray 554 against 204).
_BAND_SAMPLES = 1 << 15


def _run_bands(f3: np.ndarray, tables: tuple, out: np.ndarray, serial: bool) -> np.ndarray:
    """``_run`` for a short inner axis by transposed bands of lines (above)."""
    n_outer, n, n_inner = f3.shape
    rows = max(1, _BAND_LANES // n_inner)
    call = jit.recovering(_sweep_inner)

    def bands(t0: int, t1: int) -> None:
        tin = np.empty((n * n_inner, rows), f3.dtype)
        tout = np.empty((n * n_inner, rows), out.dtype)
        for band in range(t0, t1):
            lo = band * rows
            r = min(rows, n_outer - lo)
            if r < rows:
                tin = np.empty((n * n_inner, r), f3.dtype)
                tout = np.empty((n * n_inner, r), out.dtype)
            # lane c·r + i of position k is channel c of line lo + i
            _transpose(f3[lo : lo + r].reshape(r, n * n_inner), tin)
            lanes = r * n_inner
            call(tin.reshape(1, n, lanes), tout.reshape(1, n, lanes), 0, 1, lanes, *tables)
            _transpose(tout, out[lo : lo + r].reshape(r, n * n_inner))

    threads.parallel_for(bands, -(-n_outer // rows), serial=serial)
    return out


def _transpose(src: np.ndarray, dst: np.ndarray) -> None:
    """``dst[j, i] = src[i, j]`` for 2D arrays, by OpenCV."""
    import cv2

    if cv2.transpose(src, dst=dst) is not dst:  # OpenCV allocated its own: never expected
        raise RuntimeError(f"cv2.transpose did not write the {dst.shape} {dst.dtype} buffer")


def _lane_chunk(n_outer: int, n_inner: int, n_threads: int) -> int:
    """Lanes per task of ``_sweep_inner``: ``_CHUNK``, cut (down to ``_MIN_CHUNK``, in
    multiples of 64) until there are 2 tasks per thread to share out."""
    chunk = _CHUNK
    while chunk > _MIN_CHUNK and n_outer * -(-n_inner // chunk) < 2 * n_threads:
        chunk -= 64
    return chunk


def green_filter_1d(
    a: np.ndarray,
    flow: Flow1D | tuple[Any, Any],
    axis: int = -1,
    line_axis: int | None = None,
) -> np.ndarray:
    """Apply the 1D affine Green's operator (eq. 10 with the kernel of eq. 12) along ``axis``.

    Parameters
    ----------
    a : array_like
        Real samples; sample i along ``axis`` is at coordinate x = i.
    flow : Flow1D or (u0, u1)
        U(x) = u0 + u1·x, in pixels along ``axis``: one flow for every line, or per-line
        flows, a pair of numbers or arrays (one value per line along ``line_axis``), so that
        line i is filtered with U_i(x) = u0[i] + u1[i]·x. Uniform per-line flows (u1 = 0)
        cost what a constant flow costs; per-line u1 ≠ 0 costs a coefficient table per
        distinct flow.
    axis : int, optional
        The axis to filter along.
    line_axis : int, optional
        For per-line flows, the axis along which they vary (default: the other of axes 0
        and 1).

    Returns
    -------
    ndarray
        f2 = ∫ G(x, ξ) f1(ξ) dξ with f1 linear between samples and replicated beyond the ends:
        float64 for float64 input, float32 otherwise. The fixed point keeps its value, a
        constant stays constant (unit gain, ∫ g = 1 since α² + β² = 1/a).

    Examples
    --------
    A unit impulse under the uniform flow u0 = 2 becomes the blurred, displaced response of
    eq. (12): its mass stays 1 and its centre of mass moves by about u0.

    >>> import numpy as np
    >>> from motionfx import Flow1D, green_filter_1d
    >>> a = np.zeros(32)
    >>> a[8] = 1.0
    >>> g = green_filter_1d(a, Flow1D(2.0))
    >>> round(float(g.sum()), 3), round(float((np.arange(32) * g).sum() / g.sum()), 1)
    (1.0, 10.0)
    >>> bool(np.all(g[:8] == 0))         # causal: nothing moves against the flow
    True

    Per-line flows: each row of a 2D array moves by its own amount (a shear).

    >>> rows = np.zeros((3, 40))
    >>> rows[:, 20] = 1.0
    >>> g = green_filter_1d(rows, (np.array([0.0, 2.0, -3.0]), 0.0), axis=1)
    >>> [round(float((np.arange(40) * r).sum() / r.sum()), 1) for r in g]
    [20.0, 22.0, 17.0]
    """
    a = np.asarray(a)
    dt = np.float64 if a.dtype == np.float64 else np.float32
    if a.ndim == 0:
        raise ValueError("green_filter_1d needs at least one axis")
    a = a.astype(dt, copy=False)
    axis = axis % a.ndim
    if isinstance(flow, Flow1D):
        return _filter_axis(a, flow, axis, np.empty(a.shape, dt))
    if line_axis is None:
        if a.ndim < 2 or axis > 1:
            raise ValueError("per-line flows need line_axis (the axis the lines vary along)")
        line_axis = 1 - axis
    line_axis = line_axis % a.ndim
    if line_axis == axis:
        raise ValueError("line_axis must differ from the axis filtered along")
    try:
        u0, u1 = flow
    except (TypeError, ValueError):
        raise ValueError("flow must be a Flow1D or a pair (u0, u1) of per-line values") from None
    u0, u1 = line_flows(u0, u1, a.shape[line_axis])
    return _filter_lines(a, u0, u1, axis, line_axis, np.empty(a.shape, dt))


def _uniform_coefficients(u: np.ndarray, dtype: np.dtype) -> tuple[np.ndarray, np.ndarray]:
    """(6, L) coefficients of the uniform-flow recursion of eq. (4) for the flows ``u`` (one
    per line, in pixels), and whether each line sweeps backwards (u < 0).

    The same closed forms as the constant-flow plan (p = e^m, c0 = 2(φ1 − φ2)/|u|,
    c1 = 2φ2/|u|, m = (−1 + i)/|u|), vectorised; a line whose |u| is below
    ``_NEGLIGIBLE_FLOW`` is the identity (p = c0 = 0, c1 = i)."""
    u = np.asarray(u, np.float64)
    moving = np.abs(u) >= _NEGLIGIBLE_FLOW
    au = np.where(moving, np.abs(u), 1.0)
    m = complex(-1.0, 1.0) / au
    small = np.abs(m) < 1e-2
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        ms = np.where(small, 1.0, m)
        phi1 = (np.exp(ms) - 1.0) / ms
        phi2 = (phi1 - 1.0) / ms
    if small.any():  # the Taylor series of _phi12 where |m| is small
        ts1 = np.zeros(m.shape, np.complex128)
        ts2 = np.zeros(m.shape, np.complex128)
        term = np.ones(m.shape, np.complex128)
        for k in range(1, 9):
            ts1 += term / math.factorial(k)
            ts2 += term / math.factorial(k + 1)
            term = term * m
        phi1 = np.where(small, ts1, phi1)
        phi2 = np.where(small, ts2, phi2)
    p = np.where(moving, np.exp(m), 0.0)
    c0 = np.where(moving, 2.0 * (phi1 - phi2) / au, 0.0)
    c1 = np.where(moving, 2.0 * phi2 / au, 1j)
    coef = np.stack([p.real, p.imag, c0.real, c0.imag, c1.real, c1.imag]).astype(dtype)
    if not np.isfinite(coef).all():
        raise ArithmeticError("non-finite Green coefficients for a per-line flow")
    return coef, u < 0


def _line_index(shape: tuple[int, ...], line_axis: int, lo: int, hi: int) -> np.ndarray:
    """For a flattened block of axes ``lo…hi−1`` of ``shape``, the index along ``line_axis``
    (one of them) of each flat position."""
    block = shape[lo:hi]
    stride = int(np.prod(shape[line_axis + 1 : hi], dtype=np.int64))
    flat = np.arange(int(np.prod(block, dtype=np.int64)), dtype=np.int64)
    return (flat // stride) % shape[line_axis]


def _filter_lines_uniform(
    a: np.ndarray, u: np.ndarray, axis: int, line_axis: int, out: np.ndarray
) -> np.ndarray:
    """Per-line uniform flows u[i] (line i along ``line_axis``) along ``axis`` of ``a``."""
    n = a.shape[axis]
    if a.size == 0:
        return out
    outer = int(np.prod(a.shape[:axis], dtype=np.int64))
    inner = int(np.prod(a.shape[axis + 1 :], dtype=np.int64))
    f3 = _kernel_input(a).reshape(outer, n, inner)
    work = np.dtype(np.float64 if np.float64 in (a.dtype, out.dtype) else np.float32)
    coef, back = _uniform_coefficients(u, work)
    runs: list[tuple[int, int, int, int, int]] = []
    if line_axis < axis:  # a line per outer index: its coefficients broadcast over the lanes
        idx = _line_index(a.shape, line_axis, 0, axis)
        table = np.ascontiguousarray(coef[:, idx].T[:, :, None])  # (outer, 6, 1)
        outer_back = back[idx]
        # blocks of lines of one direction, gathered into _BLOCK·inner lanes when short
        block = max(1, min(_BLOCK, _CHUNK // max(inner, 1)))
        for o in range(0, outer, block):
            stop = min(o + block, outer)
            while o < stop:
                end = o + 1
                while end < stop and outer_back[end] == outer_back[o]:
                    end += 1
                for lo in range(0, inner, _CHUNK):
                    runs.append((o, end, lo, min(lo + _CHUNK, inner), int(outer_back[o])))
                o = end
    else:  # lanes belong to lines: a coefficient per lane, runs of one direction
        idx = _line_index(a.shape, line_axis, axis + 1, a.ndim)
        table = np.ascontiguousarray(coef[:, idx][None])  # (1, 6, inner)
        lane_back = back[idx]
        cuts = np.flatnonzero(np.diff(lane_back.astype(np.int8))) + 1
        edges = [0, *cuts.tolist(), inner]
        for o in range(outer):
            for s0, s1 in zip(edges[:-1], edges[1:]):
                for lo in range(s0, s1, _CHUNK):
                    runs.append((o, o + 1, lo, min(lo + _CHUNK, s1), int(lane_back[s0])))
    run_table = np.array(runs, np.int64).reshape(-1, 5)
    serial = f3.size < _SERIAL_SAMPLES
    o3 = out.reshape(f3.shape)
    threads.parallel_for(
        lambda t0, t1: _sweep_lines(f3, o3, t0, t1, run_table, table),
        len(runs),
        serial=serial,
    )
    return out


def _filter_lines(
    a: np.ndarray, u0: np.ndarray, u1: np.ndarray, axis: int, line_axis: int, out: np.ndarray
) -> np.ndarray:
    """Per-line affine flows U_i(x) = u0[i] + u1[i]·x (line i along ``line_axis``) along
    ``axis`` of ``a``, into ``out``.

    Uniform lines (all u1 = 0) run in one compiled sweep at the constant flow's per-sample
    cost. Otherwise each distinct flow gets its own coefficient tables (the log-distance
    plan), and its lines are filtered together: exact, but the plan is computed per distinct
    flow (O(N) transcendental functions per line when every line differs)."""
    if not (u1 == 0.0).all():
        for flow_u0, flow_u1 in dict.fromkeys(zip(u0.tolist(), u1.tolist())):
            sel = np.flatnonzero((u0 == flow_u0) & (u1 == flow_u1))
            index: list[Any] = [slice(None)] * a.ndim
            index[line_axis] = sel
            part = np.ascontiguousarray(a[tuple(index)])
            res = np.empty(part.shape, out.dtype)
            out[tuple(index)] = _filter_axis(part, Flow1D(flow_u0, flow_u1), axis, res)
        return out
    return _filter_lines_uniform(a, u0, axis, line_axis, out)


def line_flows(u0, u1, n_lines: int, n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Per-line flow parameters as two float64 arrays of ``n_lines``, checked.

    ``u0`` and ``u1`` are scalars or arrays of length ``n_lines`` (broadcast); every u1 must be
    in Flow1D's range (2 − 2√2, 2) and everything finite. ``n`` (the line length) is only
    used in the message.

    Raises
    ------
    ValueError
        On a non-finite value, a wrong length or a u1 out of range, naming the first bad line.
    """
    try:
        a0 = np.broadcast_to(np.asarray(u0, np.float64), (n_lines,))
        a1 = np.broadcast_to(np.asarray(u1, np.float64), (n_lines,))
    except (ValueError, TypeError):
        raise ValueError(
            f"per-line flows need u0 and u1 as numbers or arrays of {n_lines} (one per line)"
        ) from None
    for name, arr in (("u0", a0), ("u1", a1)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise ValueError(f"{name} of line {bad[0]} must be finite, got {arr[bad[0]]}")
    for i in np.flatnonzero(a1 != 0.0):
        Flow1D(float(a0[i]), float(a1[i]))  # raises with the range; first bad line wins
    return np.ascontiguousarray(a0), np.ascontiguousarray(a1)


def _kernel_input(a: np.ndarray) -> np.ndarray:
    """``a`` as the kernels take it: C-contiguous and writeable (a read-only array would be
    another compiled specialisation; one copy costs less than compiling one)."""
    return np.require(a, requirements=("C", "W"))


def _filter_axis(a: np.ndarray, flow: Flow1D, axis: int, out: np.ndarray) -> np.ndarray:
    """The operator along ``axis`` of ``a`` into ``out`` (a C-contiguous array of a's shape,
    or ``a`` itself for an in-place pass), computed in the working float type of the pair."""
    n = a.shape[axis]
    if flow.is_identity or a.size == 0:
        if out is not a:
            out[...] = a  # only float outputs reach here with a different dtype
        return out
    outer = int(np.prod(a.shape[:axis], dtype=np.int64))
    inner = int(np.prod(a.shape[axis + 1 :], dtype=np.int64))
    f3 = _kernel_input(a).reshape(outer, n, inner)
    work = np.float64 if np.float64 in (a.dtype, out.dtype) else np.float32
    _run(f3, _tables(n, flow, np.dtype(work)), out.reshape(f3.shape))
    return out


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
    matter. G1·G2 is the Green's function of the product operator (1 + A_x)(1 + A_y),
    A_x = (U²/2)∂xx + U∂x, A_y = (V²/2)∂yy + V∂y, not of eq. (22) as printed (1 + A_x + A_y,
    without the cross term A_x·A_y): on a Gaussian moved by 2–6 px the residual measured
    7.6 % of max|f2 − f1| in eq. (22), 0.16 % in the product operator
    (tests/test_transfer.py). Per axis the uniform-flow transfer function is
    H(ω) = 1/(1 + iuω − (uω)²/2): contrast 1/√(1 + (uω)⁴/4) and a delay up to 11.8 %
    above u while uω < 2.08 (docs/operator.md, section 5). uint8 and uint16 are computed in
    float32: uint16 results are within 0.51 of the float64 value.

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx import Flow1D, green_filter
    >>> img = np.full((8, 10), 100, np.uint8)
    >>> img[3:5, 2:4] = 200
    >>> out = green_filter(img, x=Flow1D(1.5))
    >>> out.dtype, out.shape             # same dtype and shape as the input
    (dtype('uint8'), (8, 10))
    >>> out[3]                           # the bright block smeared to the right
    array([100, 100, 111, 149, 172, 150, 122, 104,  98,  97], dtype=uint8)
    """
    image = check_image(image)
    moves = [
        (flow, axis) for flow, axis in ((x, 1), (y, 0)) if flow is not None and not flow.is_identity
    ]
    if not moves:
        return image.copy()
    moves = [(row_flow(flow, image.shape[0]) if axis == 0 else flow, axis) for flow, axis in moves]
    image = _kernel_input(image)
    out = np.empty(image.shape, image.dtype)
    if len(moves) == 1:  # one pass, reading and writing the image's own dtype
        return _filter_axis(image, *moves[0], out)
    (fx, ax), (fy, ay) = moves
    if image.dtype.kind == "f":  # the first pass writes the result, the second overwrites it
        return _filter_axis(_filter_axis(image, fx, ax, out), fy, ay, out)
    # integers: the first pass reads them into a float scratch frame, the last rounds and
    # clips into the output as it writes it
    scratch = _scratch(image.shape, work_dtype(image.dtype))
    return _filter_axis(_filter_axis(image, fx, ax, scratch), fy, ay, out)


_local = threading.local()


def _scratch(shape: tuple[int, ...], dtype: np.dtype) -> np.ndarray:
    """A float frame reused from call to call by this thread (a fresh 1080p float frame costs
    thousands of page faults)."""
    buf = getattr(_local, "scratch", None)
    if buf is None or buf.shape != shape or buf.dtype != dtype:
        buf = _local.scratch = np.empty(shape, dtype)
    return buf


def warmup(quiet: bool = False) -> dict:
    """Compile, or load from the cache, every kernel specialisation motionfx uses.

    Runs both sweep kernels on tiny arrays for every dtype pair of
    :data:`KERNEL_DTYPES`, the exact warp's kernel for every image dtype, and the distance
    transform of a region's feather.

    Returns
    -------
    dict
        ``seconds`` taken, ``signatures`` (number of kernel specialisations now loaded),
        ``compiled`` (how many of them had to be compiled rather than loaded), ``cache``
        (the cache folder).

    Examples
    --------
    >>> from motionfx import warmup
    >>> report = warmup(quiet=True)                  # loads (or compiles) every kernel
    >>> report["signatures"] > 0, sorted(report)
    (True, ['cache', 'compiled', 'seconds', 'signatures'])
    """
    # Dispatchers' per-signature counters (numba's own, not in its type hints).
    from . import distance, warp

    kernels: tuple[Any, ...] = (
        _sweep_inner,
        _sweep_outer,
        _sweep_lines,
        warp._bilinear,
        distance._squared,
    )
    misses_before = sum(sum(k._cache_misses.values()) for k in kernels)
    t0 = time.perf_counter()
    flow = Flow1D.from_fixed_point(-1.5, 3.5)
    for src, dst, work in KERNEL_DTYPES:
        tables = _tables(9, flow, work)
        # a short inner axis (gathered: the bands of a large one run _sweep_inner), a long one
        for shape in ((2, 9, 1), (1, 9, 64)):
            _run(np.zeros(shape, src), tables, np.zeros(shape, dst))
        # per-line uniform flows: coefficients per line (outer) and per lane (inner)
        for line_axis in (0, 2):
            _filter_lines_uniform(
                np.zeros((2, 9, 2), src),
                np.array([1.0, -1.0]),
                1,
                line_axis,
                np.zeros((2, 9, 2), dst),
            )
    for dtype in ("uint8", "uint16", "float32", "float64"):
        warp.exact_warp(np.zeros((2, 3), dtype), flow)
    distance.distance_to_zero(np.ones((2, 3), np.uint8))
    seconds = time.perf_counter() - t0
    misses = sum(sum(k._cache_misses.values()) for k in kernels) - misses_before
    return dict(
        seconds=seconds,
        signatures=sum(len(k.signatures) for k in kernels),
        compiled=misses,
        cache=str(jit.cache_dir()),
    )
