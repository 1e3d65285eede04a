"""The exact Euclidean distance transform, the same bits on every run and in every window.

A region's feather (:func:`motionfx.presets.region_mask`) ramps over the distance from each
pixel to the nearest pixel inside the shape. OpenCV's ``distanceTransform`` with
``DIST_MASK_PRECISE`` gave distances up to 1.5e-5 px off the exact ones beyond 16 px, and not
the same from one call to the next on the same input (89 of 200 random masks differed between
two calls with one thread): a feathered render could change run to run. This is the
separable algorithm of Felzenszwalb and Huttenlocher ("Distance Transforms of Sampled
Functions", Theory of Computing 8, 2012): the squared distance along each column, then along
each row the lower envelope of the parabolas (x − q)² + f(q). Every squared distance is an
integer held exactly in float64 and every comparison of the envelope is decided exactly (an
intersection is a fraction with a denominator under 2N, never within rounding of a sample),
so the result is the exact distance, rounded once by the square root — and therefore the same
for any window that holds every zero pixel.
"""

from __future__ import annotations

import numba
import numpy as np

from . import jit

jit.claim_cache_dir()


@numba.njit(cache=True, nogil=True)
def _envelope(f, n, d, v, z):  # pragma: no cover - compiled
    """d[q] = min over p of (q − p)² + f[p], for q < n; f[p] = inf where p is no source."""
    k = -1
    for q in range(n):
        if f[q] == np.inf:
            continue
        fq = f[q] + q * q
        while k >= 0:
            p = v[k]
            s = (fq - (f[p] + p * p)) / (2.0 * (q - p))
            if s > z[k]:
                break
            k -= 1
        k += 1
        v[k] = q
        z[k] = (
            -np.inf
            if k == 0
            else (fq - (f[v[k - 1]] + v[k - 1] * v[k - 1])) / (2.0 * (q - v[k - 1]))
        )
    if k < 0:
        for q in range(n):
            d[q] = np.inf
        return
    j = 0
    for q in range(n):
        while j < k and z[j + 1] <= q:
            j += 1
        p = v[j]
        d[q] = (q - p) * (q - p) + f[p]


@numba.njit(cache=True, nogil=True)
def _squared(outside, out):  # pragma: no cover - compiled
    rows, cols = outside.shape
    n = max(rows, cols)
    f = np.empty(n)
    d = np.empty(n)
    v = np.empty(n, np.int64)
    z = np.empty(n)
    for c in range(cols):
        for r in range(rows):
            f[r] = np.inf if outside[r, c] else 0.0
        _envelope(f, rows, d, v, z)
        for r in range(rows):
            out[r, c] = d[r]
    for r in range(rows):
        for c in range(cols):
            f[c] = out[r, c]
        _envelope(f, cols, d, v, z)
        for c in range(cols):
            out[r, c] = d[c]


jit.release_cache_dir()
jit.announce(_squared)


def distance_to_zero(outside: np.ndarray) -> np.ndarray:
    """The Euclidean distance from each pixel to the nearest zero pixel, in pixels, exactly.

    Parameters
    ----------
    outside : ndarray
        2D, uint8: nonzero where the distance is wanted, 0 at the pixels measured from.

    Returns
    -------
    ndarray
        float64 of the same shape: 0 at the zero pixels, sqrt(Δr² + Δc²) to the nearest one
        elsewhere (computed exactly, then rounded once); inf everywhere if there is none.

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx.engine.distance import distance_to_zero
    >>> outside = np.ones((3, 5), np.uint8)
    >>> outside[1, 1] = 0
    >>> distance_to_zero(outside).round(3)
    array([[1.414, 1.   , 1.414, 2.236, 3.162],
           [1.   , 0.   , 1.   , 2.   , 3.   ],
           [1.414, 1.   , 1.414, 2.236, 3.162]])
    """
    if outside.ndim != 2 or outside.dtype != np.uint8:
        raise ValueError("distance_to_zero takes a 2D uint8 array")
    out = np.empty(outside.shape, np.float64)
    if outside.size:
        call = jit.recovering(_squared)
        call(np.ascontiguousarray(outside), out)
    return np.sqrt(out, out=out)
