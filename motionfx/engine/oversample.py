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

import numpy as np
from scipy import ndimage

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
    a = np.moveaxis(a.astype(dt, copy=False), axis, 0)
    n = a.shape[0]
    if factor == 1 or n < 2:
        return np.moveaxis(a.copy(), 0, axis)
    coef = ndimage.spline_filter1d(a, order=5, axis=0, mode="mirror", output=np.float64)
    # two coefficients before the first sample, three after the last (np.pad repeats the
    # reflection for lines shorter than the pad)
    coef = np.pad(coef, [(2, 3)] + [(0, 0)] * (a.ndim - 1), mode="reflect")
    fine = np.empty((factor * (n - 1) + 1,) + a.shape[1:], dt)
    for j in range(factor):
        t = j / factor
        count = n if j == 0 else n - 1
        weights = _bspline5(t - np.arange(-2, 4))  # for coefficients k − 2 … k + 3
        acc = np.zeros((count,) + a.shape[1:], np.float64)
        for i, w in enumerate(weights):
            if w != 0.0:
                acc += w * coef[i : i + count]
        fine[j::factor] = acc
    return np.moveaxis(fine, 0, axis)


def _pass(a: np.ndarray, flow: Flow1D, axis: int, factor: int) -> np.ndarray:
    fine = spline_upsample(a, factor, axis)
    out = green_filter_1d(fine, Flow1D(factor * flow.u0, flow.u1), axis=axis)
    index = [slice(None)] * a.ndim
    index[axis] = slice(None, None, factor)
    return np.ascontiguousarray(out[tuple(index)])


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
    return restore_dtype(work, image.dtype, overwrite=True)
