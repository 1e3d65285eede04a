"""The uniform-flow Green's filter along a general direction (eqs. 2–4), exact for bilinear input.

Along a direction θ the filter is the line integral

    f2(p) = ∫_0^∞ g(t)·f1(p − t·e) dt,    g(t) = (2/|u|)·e^(−t/|u|)·sin(t/|u|)   (eq. 4),

with f1 the bilinear interpolation of the samples and e the motion per unit of its projection
on the dominant axis. Since f1 is a sum of bilinear tents B(p − q) over the pixels q, f2 is the
image correlated with one kernel, K(o) = ∫ g(t)·B(o + t·e) dt, the same at every pixel (the
tents' geometry relative to the line repeats from pixel to pixel). The kernel is computed once
by a dense quadrature along the line (the kernel's mass splatted bilinearly, 256 steps per
pixel), truncated where the kernel's weight is below e^(−20) ≈ 2e-9, and applied with
``cv2.filter2D`` (a DFT for large kernels): the image is resampled nowhere, and float64 stays
float64. Beyond the image, f1 is the nearest edge pixel (``BORDER_REPLICATE``, per axis).
"""

from __future__ import annotations

import math

import numpy as np

from .flow import Flow1D
from .green import green_filter
from .imaging import check_image, restore_dtype, work_dtype

# Steps of the quadrature per unit of t (the dominant-axis coordinate): the tents have kinks at
# every pixel boundary, so the trapezoidal rule converges like steps^-2 (measured: the kernel
# moves by 3e-7 of its peak from 128 to 256 steps).
_STEPS = 256
# The kernel is cut at t = _SPAN·|u|: the weight of g beyond is below e^-_SPAN.
_SPAN = 20.0


def _direction(u: float, theta: float) -> tuple[float, float]:
    """The motion per unit of |u| along the filter's dominant axis, (e_x, e_y) in the paper's
    frame: (1, γ)·sign for a shallow direction, (γ, 1)·sign for a steep one."""
    t = math.radians(theta)
    c, s = math.cos(t), math.sin(t)
    dominant = max(abs(c), abs(s))
    sign = 1.0 if u > 0 else -1.0
    return sign * c / dominant, sign * s / dominant


def directional_kernel(u: float, theta: float) -> tuple[np.ndarray, tuple[int, int]]:
    """The correlation kernel K (float64, rows down) and its anchor (column, row) of
    :func:`directional_green_filter`: f2(p) = Σ_o K(o)·f1(p + o)."""
    ex, ey = _direction(u, theta)
    er = -ey  # rows point down
    n = int(math.ceil(_SPAN * abs(u) * _STEPS))
    t = (np.arange(n + 1) + 0.0) / _STEPS
    a = abs(u)
    weight = (2.0 / a) * np.exp(-t / a) * np.sin(t / a) / _STEPS
    weight[0] *= 0.5
    weight[-1] *= 0.5
    # upstream points, relative to the output pixel: −t·e
    pc, pr = -t * ex, -t * er
    c0, r0 = np.floor(pc), np.floor(pr)
    fc, fr = pc - c0, pr - r0
    cmin, rmin = int(c0.min()), int(r0.min())
    cols = int(c0.max()) - cmin + 2
    rows = int(r0.max()) - rmin + 2
    kernel = np.zeros((rows, cols))
    ic, ir = (c0 - cmin).astype(np.int64), (r0 - rmin).astype(np.int64)
    for dr, dc, w in (
        (0, 0, (1 - fr) * (1 - fc)),
        (0, 1, (1 - fr) * fc),
        (1, 0, fr * (1 - fc)),
        (1, 1, fr * fc),
    ):
        np.add.at(kernel, (ir + dr, ic + dc), weight * w)
    kernel /= kernel.sum()  # the truncated tail and the rule's rounding: unit gain exactly
    return kernel, (-cmin, -rmin)


def directional_green_filter(image: np.ndarray, u: float, theta: float) -> np.ndarray:
    """Uniform-flow Green's filter along a general direction θ (eqs. 2–4).

    The line integral of eq. (4)'s kernel along the direction, of the bilinearly interpolated
    image, computed as one correlation with a precomputed kernel (module docstring): no
    resampling of the image, float64 computed in float64.

    Parameters
    ----------
    image : ndarray
        H×W or H×W×C, uint8, uint16, float32 or float64.
    u : float
        Displacement per frame, as its projection on the axis the filter runs on (x for a
        shallow direction, |cos θ| ≥ |sin θ|; y for a steep one): the motion vector is
        (u/|cos θ|)·(cos θ, sin θ) for a shallow direction and (u/|sin θ|)·(cos θ, sin θ)
        for a steep one, i.e. u along +θ. At θ = 180°, for instance, it is (−u, 0).
    theta : float
        Direction in degrees in the paper's frame (counter-clockwise from +x, y up).

    Along an axis (θ a multiple of 90° to 1e-12) it is the separable filter's 1D pass
    itself, exactly.

    Returns
    -------
    ndarray
        Same shape and dtype. Beyond the borders the image is its nearest edge pixel (each
        coordinate clamped), so a constant image stays constant.

    Raises
    ------
    ValueError
        If u or θ is not finite, or the kernel would exceed 4096 pixels along its axis
        (|u| > 200).

    Examples
    --------
    Along θ = 0 it is the horizontal uniform-flow filter:

    >>> import numpy as np
    >>> from motionfx import Flow1D, directional_green_filter, green_filter
    >>> img = np.random.default_rng(0).random((16, 16)).astype(np.float32)
    >>> out = directional_green_filter(img, 1.5, 0.0)
    >>> out.dtype, bool(np.allclose(out, green_filter(img, x=Flow1D(1.5)), atol=1e-4))
    (dtype('float32'), True)
    """
    import cv2

    image = check_image(image)
    if not math.isfinite(theta) or not math.isfinite(u):
        raise ValueError("u and theta must be finite")
    if abs(u) > 200.0:
        raise ValueError(f"u = {u:g} is too long for the directional kernel (allowed: |u| ≤ 200)")
    if u == 0.0:
        return image.copy()
    ex, ey = _direction(u, theta)
    if abs(ex) < 1e-12 or abs(ey) < 1e-12:  # along an axis: the 1D recursion itself, exactly
        if abs(ey) < 1e-12:
            return green_filter(image, x=Flow1D(math.copysign(abs(u), ex)))
        return green_filter(image, y=Flow1D(math.copysign(abs(u), ey)))
    kernel, anchor = directional_kernel(u, theta)
    work = np.ascontiguousarray(image, dtype=work_dtype(image.dtype))
    kernel = kernel.astype(work.dtype)
    channels = 1 if image.ndim == 2 else image.shape[2]
    planes = [work] if channels <= 4 else [work[..., k] for k in range(channels)]
    outs = [
        cv2.filter2D(
            np.ascontiguousarray(p), -1, kernel, anchor=anchor, borderType=cv2.BORDER_REPLICATE
        )
        for p in planes
    ]
    out = outs[0] if channels <= 4 else np.stack(outs, axis=-1)
    return restore_dtype(out.reshape(image.shape), image.dtype, overwrite=True)
