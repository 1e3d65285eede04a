"""The Green's filter on a finer grid: the input read as a quintic spline, not piecewise-linear.

:func:`motionfx.engine.green.green_filter` is exact for f1 linear between samples
(docs/operator.md, section 4). Fine texture is not linear between samples: where the filter's own
blur is under a pixel — within a few pixels of a fixed point, or under a flow below ~1 px — its
output is, like the exact warp's, the piecewise-linear reading of the input moved by a fraction
of a pixel, and a 0.3 cycles/px pattern then comes out 0.06–0.10 RMS off the band-limited answer
(section 5). :func:`green_filter_oversampled` interpolates each line onto ``factor`` samples per
pixel with a quintic B-spline (interpolating: the samples themselves are kept), runs the same
exact O(N) pass there with the flow in fine pixels (u0' = factor·u0, the same u1, the fixed
point at factor·x_U) and reads every ``factor``-th output sample back. Cost: ``factor`` times
the pass, plus the spline.
"""

from __future__ import annotations

import numba
import numpy as np

from . import jit
from .flow import Flow1D
from .green import green_filter, green_filter_1d
from .imaging import check_image, restore_dtype, row_flow

#: Largest oversampling factor accepted: at 8 the quintic spline's own error (about 0.01 RMS on
#: a 0.3 cycles/px pattern) is what is left, and the pass costs 8 times the plain one.
MAX_FACTOR = 8


def _bspline5(t: np.ndarray) -> np.ndarray:
    """The centred quintic B-spline β⁵(t) (support |t| < 3)."""
    t = np.abs(np.asarray(t, np.float64))
    out = np.zeros_like(t)
    for k, sign in ((0, 1.0), (1, -6.0), (2, 15.0)):  # Σ_k (−1)^k C(6,k) (3 − k − |t|)₊⁵ / 120
        out += sign * np.clip(3.0 - k - t, 0.0, None) ** 5
    return out / 120.0


def spline_upsample(a: np.ndarray, factor: int, axis: int = -1) -> np.ndarray:
    """``a`` interpolated along ``axis`` onto ``factor`` samples per pixel by a quintic B-spline.

    Parameters
    ----------
    a : ndarray
        Real samples; sample i along ``axis`` is at x = i.
    factor : int
        Samples per pixel, ≥ 1.
    axis : int, optional
        The axis to interpolate along.

    Returns
    -------
    ndarray
        float64 for float64 input, float32 otherwise, with factor·(N − 1) + 1 samples along
        ``axis``: sample j at x = j/factor, so every ``factor``-th one is an input sample (to
        rounding). The spline's coefficients are mirrored about the end samples.

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx.engine.oversample import spline_upsample
    >>> fine = spline_upsample(np.array([0.0, 1.0, 0.0, 1.0, 0.0]), 2)
    >>> fine.shape, bool(np.allclose(fine[::2], [0, 1, 0, 1, 0]))
    ((9,), True)
    >>> spline_upsample(np.full(4, 7.0), 4).round(12).tolist() == [7.0] * 13   # constants stay
    True
    """
    a = np.asarray(a)
    dt = np.float64 if a.dtype == np.float64 else np.float32
    axis = axis % max(a.ndim, 1)
    fine = _upsample_first(
        np.ascontiguousarray(np.moveaxis(a.astype(dt, copy=False), axis, 0)), factor
    )
    return np.moveaxis(fine, 0, axis)


def _upsample_first(a: np.ndarray, factor: int) -> np.ndarray:
    """:func:`spline_upsample` along axis 0 of a C-contiguous float array (each sample along
    it a contiguous block, so every tap is one pass over memory)."""
    n = a.shape[0]
    if factor == 1 or n < 2:
        return a.copy()
    coef = np.array(a, order="C")
    lanes = int(np.prod(a.shape[1:], dtype=np.int64))
    _prefilter(coef.reshape(n, lanes), _POLES)
    # two coefficients before the first sample, three after the last (np.pad repeats the
    # reflection for lines shorter than the pad)
    coef = np.pad(coef, [(2, 3)] + [(0, 0)] * (a.ndim - 1), mode="reflect")
    fine = np.empty((factor * (n - 1) + 1,) + a.shape[1:], a.dtype)
    # for fine sample k·factor + j: the weights of coefficients k − 2 … k + 3
    weights = np.stack([_bspline5(j / factor - np.arange(-2, 4)) for j in range(factor)])
    _polyphase(coef.reshape(n + 5, lanes), weights.astype(a.dtype), fine.reshape(-1, lanes))
    return fine


#: The poles of the quintic B-spline's interpolation filter (Unser, Aldroubi & Eden 1993).
_POLES = np.array(
    [
        np.sqrt(135 / 2 - np.sqrt(17745 / 4)) + np.sqrt(105 / 4) - 13 / 2,
        np.sqrt(135 / 2 + np.sqrt(17745 / 4)) - np.sqrt(105 / 4) - 13 / 2,
    ]
)

jit.claim_cache_dir()


@numba.njit(cache=True, nogil=True)
def _prefilter(c, poles):  # pragma: no cover - compiled
    """Samples → B-spline coefficients along axis 0 of the (n, lanes) array ``c``, in place:
    a causal and an anticausal first-order recursion per pole, with the mirror-symmetric
    extension about the end samples (c[−k] = c[k]), as ``scipy.ndimage.spline_filter1d``'s
    ``mode="mirror"`` (a test compares them)."""
    n, lanes = c.shape
    gain = 1.0
    for z in poles:
        gain *= (1.0 - z) * (1.0 - 1.0 / z)
    for k in range(n):
        for q in range(lanes):
            c[k, q] *= gain
    first = np.empty(lanes, np.float64)
    for z in poles:
        # c+[0] = Σ_k z^k s_ext[k] / (1 − z^(2n−2)), s_ext the mirror-periodic extension
        # (period 2n − 2); |z| ≤ 0.431, so 64 terms reach below 1e-23
        first[:] = 0.0
        zk = 1.0
        for k in range(min(2 * n - 2, 64)):
            src = k if k < n else 2 * n - 2 - k
            for q in range(lanes):
                first[q] += zk * c[src, q]
            zk *= z
        scale = 1.0 / (1.0 - z ** (2 * n - 2)) if 2 * n - 2 <= 64 else 1.0
        for q in range(lanes):
            c[0, q] = first[q] * scale
        for k in range(1, n):
            for q in range(lanes):
                c[k, q] += z * c[k - 1, q]
        last = z / (z * z - 1.0)
        for q in range(lanes):
            c[n - 1, q] = last * (c[n - 1, q] + z * c[n - 2, q])
        for k in range(n - 2, -1, -1):
            for q in range(lanes):
                c[k, q] = z * (c[k + 1, q] - c[k, q])


@numba.njit(cache=True, nogil=True)
def _polyphase(coef, weights, out):  # pragma: no cover - compiled
    """out[k·K + j] = Σ_i weights[j, i]·coef[k + i] over the lanes (rows of the 2D arrays)."""
    factor = weights.shape[0]
    n = coef.shape[0] - 5
    lanes = coef.shape[1]
    for k in range(n):
        for j in range(factor if k < n - 1 else 1):
            w0, w1, w2 = weights[j, 0], weights[j, 1], weights[j, 2]
            w3, w4, w5 = weights[j, 3], weights[j, 4], weights[j, 5]
            row = k * factor + j
            for q in range(lanes):
                out[row, q] = (
                    w0 * coef[k, q]
                    + w1 * coef[k + 1, q]
                    + w2 * coef[k + 2, q]
                    + w3 * coef[k + 3, q]
                    + w4 * coef[k + 4, q]
                    + w5 * coef[k + 5, q]
                )


jit.release_cache_dir()
jit.announce(_prefilter, _polyphase)


def _pass(a: np.ndarray, flow: Flow1D, axis: int, factor: int) -> np.ndarray:
    """One pass along ``axis`` on the fine grid, the axis moved first so that the lines'
    samples are contiguous blocks (the kernels' fast layout, lanes innermost)."""
    first = np.ascontiguousarray(np.moveaxis(a, axis, 0))
    fine = _upsample_first(first, factor)
    out = green_filter_1d(fine, Flow1D(factor * flow.u0, flow.u1), axis=0)
    return np.moveaxis(out[::factor], 0, axis)


def green_filter_oversampled(
    image: np.ndarray, x: Flow1D | None = None, y: Flow1D | None = None, factor: int = 4
) -> np.ndarray:
    """The separable Green's filter (eq. 22) with each pass run on ``factor`` samples per pixel.

    Each line is interpolated by a quintic B-spline (:func:`spline_upsample`), filtered exactly
    (eqs. 10–13) with its flow in fine pixels, U'(j) = factor·u0 + u1·j, and read back at the
    pixels. The operator is the same; only the reading of the input between samples changes,
    from linear to quintic, which is what fine texture near a fixed point needs
    (docs/operator.md, section 5).

    Parameters
    ----------
    image : ndarray
        H×W or H×W×C, uint8, uint16, float32 or float64.
    x, y : Flow1D, optional
        As for :func:`motionfx.green_filter` (y in the paper's frame, up from the bottom row).
    factor : int, optional
        Samples per pixel, 1 to :data:`MAX_FACTOR`; 1 is :func:`motionfx.green_filter` itself.

    Returns
    -------
    ndarray
        Same shape and dtype; integers rounded and clipped once, at the end.

    Raises
    ------
    ValueError
        If ``factor`` is not an integer from 1 to :data:`MAX_FACTOR`.

    Examples
    --------
    A fine pattern moved by a quarter pixel: the plain filter reads it as piecewise-linear and
    loses contrast; oversampled it keeps most of it (the operator's |H| on the continuous
    pattern is 0.99 here, docs/operator.md section 5).

    >>> import numpy as np
    >>> from motionfx import Flow1D, green_filter
    >>> from motionfx.engine.oversample import green_filter_oversampled
    >>> row = np.cos(2 * np.pi * 0.3 * np.arange(200))[None, :]
    >>> def contrast(out):
    ...     return round(float(np.abs(np.fft.rfft(out[0, 50:150]))[30]) / 50, 2)
    >>> contrast(green_filter(row, x=Flow1D(0.25))), contrast(
    ...     green_filter_oversampled(row, x=Flow1D(0.25)))
    (0.71, 0.97)
    """
    if isinstance(factor, bool) or not isinstance(factor, (int, np.integer)):
        raise ValueError(f"factor must be an integer from 1 to {MAX_FACTOR}, got {factor!r}")
    if not 1 <= factor <= MAX_FACTOR:
        raise ValueError(f"factor must be from 1 to {MAX_FACTOR}, got {factor}")
    image = check_image(image)
    if factor == 1:
        return green_filter(image, x, y)
    moves = [(f, ax) for f, ax in ((x, 1), (y, 0)) if f is not None and not f.is_identity]
    if not moves:
        return image.copy()
    work = image.astype(np.float64 if image.dtype == np.float64 else np.float32)
    for flow, axis in moves:
        work = _pass(work, row_flow(flow, image.shape[0]) if axis == 0 else flow, axis, factor)
    return restore_dtype(np.ascontiguousarray(work), image.dtype, overwrite=True)
