"""The exact affine matching operator M_U of the paper's eq. (8).

    M_U[f](x) = f((x − u0) / (1 + u1))

applied separably along x (columns) and y (rows, in the paper's y-up frame), with linear
interpolation and a replicated border, as the paper's exact warps (Section 3, last remark).
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from . import jit, threads
from .flow import Flow1D
from .imaging import check_image, row_flow

_FAR = 1e9


def warp_matrix(shape: tuple[int, ...], x: Flow1D | None, y: Flow1D | None) -> np.ndarray:
    """The 2×3 matrix taking output pixel (c, r) to its source (c', r') under eq. (8).

    c' = (c − u0)/(1 + u1) along x; along rows the same with the row flow of y
    (:func:`motionfx.engine.imaging.row_flow`). It is what ``cv2.warpAffine`` needs with
    ``WARP_INVERSE_MAP``; :func:`exact_warp` applies its two scales and offsets itself.
    """
    height = shape[0]
    matrix = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    for axis, flow in ((0, x), (1, row_flow(y, height) if y is not None else None)):
        if flow is not None:
            scale = 1.0 / (1.0 + flow.u1)
            matrix[axis, axis] = scale
            # Sampling breaks down for source coordinates beyond ~1e9 (NaN, or the wrong
            # border). Any offset past ±1e9 sends every pixel of an image under 1e8
            # pixels wide (scale < 6) beyond the same border, so clipping it changes nothing.
            matrix[axis, 2] = float(np.clip(-flow.u0 * scale, -_FAR, _FAR))
    return matrix


def exact_warp(image: np.ndarray, x: Flow1D | None = None, y: Flow1D | None = None) -> np.ndarray:
    """Warp ``image`` exactly by the separable affine flow (eq. 8 along each axis).

    Parameters
    ----------
    image : ndarray
        H×W or H×W×C, uint8, uint16, float32 or float64 (BGR order is irrelevant here).
    x, y : Flow1D, optional
        Horizontal flow (u0, u1) and vertical flow (v0, v2) in the paper's frame (origin
        bottom-left, y up). A missing axis is not warped.

    Returns
    -------
    ndarray
        Same shape and dtype: f2(x, y) = f1((x − u0)/(1 + u1), (y − v0)/(1 + v2)).

    Notes
    -----
    Every dtype is interpolated in float64 by a compiled loop (numba, no fast-math): at each
    output pixel the source coordinates (c', r') are clipped to the image (the replicated
    border) and the value is the bilinear blend of the four neighbours with weights
    w = c' − ⌊c'⌋ and the same along rows. Integers are then rounded half to even and clipped,
    float32 is rounded once: within 0.5 of the exact bilinear value (up to float64 rounding).
    Each step is a correctly rounded IEEE operation with no fused multiply-add, so the result
    is the same bytes on every x86-64 CPU (tests/test_reproducible.py compiles it for the
    baseline x86-64 and compares). ``cv2.warpAffine`` was used before: its 8- and 16-bit
    fixed-point code gives different results on its vectorised and scalar paths (1 grey level
    on 122–456 pixels of the validation cases' frames, ``cv2.setUseOptimized(False)``), and
    the figures that show the exact warp changed from one CPU to another.

    Examples
    --------
    A uniform flow of 2 pixels moves content exactly 2 columns to the right:

    >>> import numpy as np
    >>> from motionfx import Flow1D, exact_warp
    >>> img = np.full((8, 10), 100, np.uint8)
    >>> img[3:5, 2:4] = 200
    >>> exact_warp(img, x=Flow1D(2.0))[3]
    array([100, 100, 100, 100, 200, 200, 100, 100, 100, 100], dtype=uint8)
    """
    image = check_image(image)
    if (x is None or x.is_identity) and (y is None or y.is_identity):
        return image.copy()
    matrix = warp_matrix(image.shape, x, y)
    height, width = image.shape[:2]
    channels = 1 if image.ndim == 2 else image.shape[2]
    src = np.ascontiguousarray(image).reshape(height, width * channels)
    out = np.empty(src.shape, src.dtype)
    # the column taps per element of a row: element c·C + k reads elements c'·C + k
    columns = tuple(
        np.repeat(t * np.uint64(channels), channels)
        + np.tile(np.arange(channels, dtype=np.uint64), width)
        if i < 2
        else np.repeat(t, channels)
        for i, t in enumerate(_taps(width, matrix[0, 0], matrix[0, 2]))
    )
    rows = _taps(height, matrix[1, 1], matrix[1, 2])
    if src.dtype.kind == "f":
        lo = hi = 0.0
    else:
        info = np.iinfo(src.dtype)
        lo, hi = float(info.min), float(info.max)
    serial = src.size < _SERIAL_SAMPLES
    kernel: Any = _bilinear  # a numba dispatcher, untyped
    threads.parallel_for(
        lambda r0, r1: kernel(src, out, r0, r1, *columns, *rows, lo, hi),
        height,
        serial=serial,
    )
    return out.reshape(image.shape)


def _taps(n: int, scale: float, offset: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For output positions i = 0 … n − 1 the source coordinate scale·i + offset, clipped to
    [0, n − 1] (a replicated border), as its two neighbours and the weight of the upper one."""
    source = np.clip(scale * np.arange(n, dtype=np.float64) + offset, 0.0, n - 1.0)
    lower = np.minimum(np.floor(source), n - 1.0)
    return lower.astype(np.uint64), np.minimum(lower + 1, n - 1).astype(np.uint64), source - lower


_ROUND = 6755399441055744.0  # 1.5·2^52

# Below this many samples the warp runs in the calling thread (as the Green filter's passes).
_SERIAL_SAMPLES = 1 << 20

jit.claim_cache_dir()


@numba.njit(cache=True, nogil=True)
def _bilinear(src, out, r0, r1, c_lo, c_hi, c_w, r_lo, r_hi, r_w, lo, hi):  # pragma: no cover
    """Rows r0…r1−1 of ``out`` (H, W·C): the bilinear blend of ``src`` (H, W·C) at the taps
    (along rows first, into a float64 row, then along columns), in float64; rounded half to
    even and clipped to [lo, hi] when ``out`` is an integer array (lo < hi). The column taps
    are per element of a row (index c·C + k), unsigned (no negative-index checks)."""
    integer = lo < hi
    n = src.shape[1]
    row = np.empty(n, np.float64)
    for r in range(r0, r1):
        ra, rb, wy = r_lo[r], r_hi[r], r_w[r]
        for j in range(n):
            row[j] = (1.0 - wy) * np.float64(src[ra, j]) + wy * np.float64(src[rb, j])
        if integer:
            for j in range(n):
                wx = c_w[j]
                v = (1.0 - wx) * row[c_lo[j]] + wx * row[c_hi[j]]
                # round half to even: adding and removing 1.5·2^52 leaves the nearest integer
                # (IEEE round-to-nearest-even; exact for |v| < 2^51, no fast-math to fold it)
                v = (v + _ROUND) - _ROUND
                out[r, j] = min(max(v, lo), hi)
        else:
            for j in range(n):
                wx = c_w[j]
                out[r, j] = (1.0 - wx) * row[c_lo[j]] + wx * row[c_hi[j]]


jit.release_cache_dir()
jit.announce(_bilinear)
