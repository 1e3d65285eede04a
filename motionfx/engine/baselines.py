"""The methods the paper compares the Green's filter with (Section 4, Fig. 8), and one it cites.

- :func:`acha_peleg` — warp, then a space-invariant 1D Gaussian blur (Acha & Peleg, ref. [15]);
- :func:`martinsen_zoom` — the GIMP motion-blur plug-in's zoom mode (Martinsen et al., ref. [16]);
- :func:`freeman_motion` — "motion without movement" (Freeman, Adelson & Heeger, 1991): a
  quadrature pair of oriented filters with a phase that cycles, perceived motion with no
  displacement;
- :func:`apply_method` — one schedule frame (flows x, y) rendered by any method by name, the
  mapping the comparison grid and the presets use.

All are pure functions on OpenCV images (H×W or H×W×C; uint8, uint16, float32, float64) that
return the input's dtype (integers rounded and clipped, floats unclipped), and use the paper's
frame: origin bottom-left, y up, pixel (row r, column c) = (x, y) = (c, H − 1 − r).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import cv2
import numpy as np

from .flow import Flow1D
from .imaging import check_image, restore_dtype, to_float
from .options import (
    MARTINSEN_MAX_LENGTH,
    METHOD_OPTIONS,
    METHODS,  # noqa: F401  (the names apply_method understands, re-exported)
    check_option,
    martinsen_length,
)
from .warp import exact_warp

#: Gaussian kernels are cut at this many standard deviations (and renormalised to unit sum).
GAUSS_TRUNCATE = 4.0
#: The odd (Hilbert) filter of :func:`freeman_motion` decays like 1/u³, not like a Gaussian:
#: it is cut further out, where the pair is still in quadrature to within 7 % over its band.
FREEMAN_TRUNCATE = 6.0


# --------------------------------------------------------------------------------------------
# Acha–Peleg: warp, then blur


def acha_peleg(
    image: np.ndarray,
    x: Flow1D | None = None,
    y: Flow1D | None = None,
    sigma: float = 5.0,
) -> np.ndarray:
    """The two-step motion-blur model of Acha and Peleg: exact warp, then uniform 1D blur.

    Along each axis that has a flow, in turn (x, then y):

        f ← M_U[f] = f((x − u0)/(1 + u1))     (the exact affine warp, eq. 8)
        f ← g_σ * f                            (1D Gaussian of std σ along the same axis)

    The blur is space-invariant: the same kernel everywhere, whatever the displacement — the
    "uniform blur" the paper blames for the poor zoom impression of Fig. 8a. Since the x and y
    steps act on different axes they commute, so the order does not matter.

    Parameters
    ----------
    image : ndarray
        H×W or H×W×C, uint8, uint16, float32 or float64.
    x, y : Flow1D, optional
        Horizontal flow (u0, u1) and vertical flow (v0, v2), paper's frame (y up). An axis
        without a flow is neither warped nor blurred. An identity flow is not warped but still
        blurred (the model's blur does not depend on the motion).
    sigma : float, optional
        Standard deviation of the Gaussian, in pixels (Fig. 8a: 5). 0 gives the exact warp.

    Returns
    -------
    ndarray
        Same shape and dtype as ``image``.

    Notes
    -----
    The warp is :func:`motionfx.engine.warp.exact_warp` (bilinear, replicated border), computed in
    floating point so integer images are rounded once, at the end. The blur is
    ``cv2.sepFilter2D`` with ``cv2.getGaussianKernel`` truncated at ±ceil(4σ) pixels
    (renormalised; the discarded tail mass is 6e-5) and ``BORDER_REPLICATE``.

    Examples
    --------
    A point is moved by the exact warp, then blurred along the motion (rows only, here):

    >>> import numpy as np
    >>> from motionfx import Flow1D, acha_peleg
    >>> img = np.zeros((9, 9), np.float32)
    >>> img[4, 4] = 255.0
    >>> out = acha_peleg(img, x=Flow1D(2.0), sigma=1.0)
    >>> out.dtype, tuple(int(i) for i in np.unravel_index(out.argmax(), out.shape))
    (dtype('float32'), (4, 6))
    >>> bool(np.all(out[[0, 8]] == 0))   # nothing spreads across rows
    True
    """
    image = check_image(image)
    sigma = _non_negative(sigma, "sigma")
    out = to_float(image)
    for axis, flow in ((1, x), (0, y)):
        if flow is None:
            continue
        out = exact_warp(out, **{"x" if axis == 1 else "y": flow})
        out = gaussian_blur_1d(out, sigma, axis)
    if out is image:  # no axis given, and to_float returned the input itself
        return image.copy()
    return restore_dtype(out, image.dtype)


def gaussian_blur_1d(image: np.ndarray, sigma: float, axis: int) -> np.ndarray:
    """Float ``image`` blurred by a 1D Gaussian of std ``sigma`` along ``axis`` (1 = x, 0 = y).

    Truncated at ±ceil(4σ), unit sum, replicated border; σ = 0 returns the input unchanged.
    """
    if sigma == 0.0:
        return image
    radius = max(1, math.ceil(GAUSS_TRUNCATE * sigma))
    kernel = cv2.getGaussianKernel(2 * radius + 1, sigma, cv2.CV_64F)
    one = np.ones((1, 1))
    kx, ky = (kernel, one) if axis == 1 else (one, kernel)
    out = cv2.sepFilter2D(image, -1, kx, ky, borderType=cv2.BORDER_REPLICATE)
    return out.reshape(image.shape)  # OpenCV drops a trailing channel axis of size 1


# --------------------------------------------------------------------------------------------
# Martinsen et al.: the GIMP zoom blur


def martinsen_zoom(
    image: np.ndarray,
    center: tuple[float, float],
    length: int,
    step: float = 0.02,
    inward: bool = False,
) -> np.ndarray:
    """The zoom mode of the GIMP motion-blur plug-in (Martinsen et al., the paper's ref. [16]).

    Each output pixel p is the mean of the bilinear samples of the input at

        q_i = c + (p − c)·(1 + step·i),     i = 0, 1, …, length − 1

    (1 − step·i when ``inward``), stopping at the first q_i outside the image: the samples lie
    on the ray from the centre c through p, beyond p (outward) or between p and c (inward). The
    paper's Fig. 8b uses c = (64, 64), length γ = 7.

    Parameters
    ----------
    image : ndarray
        H×W or H×W×C, uint8, uint16, float32 or float64.
    center : (float, float)
        c = (cx, cy) in the paper's frame (origin bottom-left, y up): column cx, row H − 1 − cy.
        It may lie outside the image.
    length : int
        Number of samples γ ≥ 1; 1 returns the input.
    step : float, optional
        Relative distance between successive samples (the plug-in's 2 %), > 0.
    inward : bool, optional
        Sample towards the centre (1 − step·i) instead of away from it.

    Returns
    -------
    ndarray
        Same shape and dtype as ``image``.

    Notes
    -----
    "Outside" means a sample coordinate outside the closed rectangle [0, W − 1] × [0, H − 1]
    of pixel centres, so that every kept sample is interpolated from pixels that exist. The
    first sample, q_0 = p, is always inside, so every pixel has at least one sample (the
    plug-in's rule "a pixel with no sample keeps its value" never triggers). Sampling is
    ``cv2.remap`` with ``INTER_LINEAR``, one call per i over the pixels still sampling (a
    rectangle, see the code); sums and counts are accumulated. OpenCV 5 interpolates float32
    (the working type of uint8, uint16 and float32 images) exactly; for float64, and in
    OpenCV 4, it rounds sample positions to 1/32 pixel (error ≤ 1/64 pixel).

    Examples
    --------
    Averaging along rays from the centre leaves a flat image flat, in its own dtype:

    >>> import numpy as np
    >>> from motionfx import martinsen_zoom
    >>> out = martinsen_zoom(np.full((9, 9), 50, np.uint8), center=(4.0, 4.0), length=3)
    >>> out.dtype, np.unique(out)
    (dtype('uint8'), array([50], dtype=uint8))
    """
    image = check_image(image)
    length = _positive_int(length, "length")
    step = _positive(step, "step")
    cx, cy = _point(center, "center")
    src = to_float(image)
    height, width = image.shape[:2]
    c_col, c_row = cx, height - 1 - cy
    d_col = np.arange(width, dtype=np.float64) - c_col
    d_row = np.arange(height, dtype=np.float64) - c_row
    total = src.copy()  # sample i = 0 is p itself
    count = np.ones((height, width), dtype=src.dtype)
    # The scaling about c acts on each coordinate separately, and on one axis the positions
    # whose sample is inside form an interval; the intersection over i = 0..k of intervals is
    # an interval. So the pixels still sampling at step i are a rectangle [r0, r1) × [c0, c1).
    alive_col = np.ones(width, dtype=bool)
    alive_row = np.ones(height, dtype=bool)
    sign = -1.0 if inward else 1.0
    for i in range(1, length):
        factor = 1.0 + sign * step * i
        q_col = c_col + d_col * factor
        q_row = c_row + d_row * factor
        alive_col &= (q_col >= 0.0) & (q_col <= width - 1)
        alive_row &= (q_row >= 0.0) & (q_row <= height - 1)
        cols, rows = np.flatnonzero(alive_col), np.flatnonzero(alive_row)
        if cols.size == 0 or rows.size == 0:
            break
        c0, c1, r0, r1 = cols[0], cols[-1] + 1, rows[0], rows[-1] + 1
        map_x = np.broadcast_to(q_col[c0:c1].astype(np.float32), (r1 - r0, c1 - c0))
        map_y = np.broadcast_to(q_row[r0:r1, None].astype(np.float32), (r1 - r0, c1 - c0))
        sample = cv2.remap(
            src,
            np.ascontiguousarray(map_x),
            np.ascontiguousarray(map_y),
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )
        total[r0:r1, c0:c1] += sample.reshape(total[r0:r1, c0:c1].shape)
        count[r0:r1, c0:c1] += 1.0
    out = total / (count if src.ndim == 2 else count[..., None])
    return restore_dtype(out, image.dtype)


# --------------------------------------------------------------------------------------------
# Freeman, Adelson & Heeger: motion without movement


def freeman_kernels(theta: float = 0.0, sigma: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """The quadrature pair of :func:`freeman_motion`, as 2D convolution kernels.

    With u the coordinate along θ and v across it (paper's frame), in units of σ:

        even(u, v) = (1 − u²/σ²)·e^(−u²/2σ²) · n(v)          (G2: −σ²·∂²/∂u² of a Gaussian)
        odd(u, v)  = H_u[even](u, v)                          (H2: its Hilbert transform along u)

    n(v) is the unit-sum Gaussian of std σ. The Hilbert transform is exact, in closed form
    through Dawson's integral F: with z = u/(σ√2), H_u[e^(−u²/2σ²)] = (2/√π)·F(z), hence
    odd = −(1/√π)·((4z² − 2)·F(z) − 2z)·n(v). Both are scaled so that the even filter's peak
    frequency response (at ω = √2/σ) is 1.

    Returns
    -------
    even, odd : ndarray
        (2R + 1)² float64 kernels, R = ceil(6σ), indexed [row, column] with the centre at
        [R, R]; ``even`` has zero sum (its sampled DC is removed with a Gaussian window),
        ``odd`` is exactly antisymmetric.
    """
    sigma = _positive(sigma, "sigma")
    theta = _finite(theta, "theta")
    radius = max(1, math.ceil(FREEMAN_TRUNCATE * sigma))
    offsets = np.arange(-radius, radius + 1, dtype=np.float64)
    dx = offsets[None, :]  # column offset = +x
    dy = -offsets[:, None]  # row offset down = −y
    t = math.radians(theta)
    u = dx * math.cos(t) + dy * math.sin(t)
    v = -dx * math.sin(t) + dy * math.cos(t)
    across = np.exp(-0.5 * (v / sigma) ** 2)
    window = np.exp(-0.5 * ((dx**2 + dy**2) / sigma**2))
    across_sum = np.exp(-0.5 * (offsets / sigma) ** 2).sum()
    across = across / across_sum
    # The profile (1 − u²/σ²)e^(−u²/2σ²) has the transform σ√(2π)·σ²ω²·e^(−σ²ω²/2), whose
    # peak is σ√(2π)·2/e: scale it to 1.
    gain = math.e / (2.0 * sigma * math.sqrt(2.0 * math.pi))
    even = gain * (1.0 - (u / sigma) ** 2) * np.exp(-0.5 * (u / sigma) ** 2) * across
    z = u / (sigma * math.sqrt(2.0))
    from scipy.special import dawsn  # 0.2 s of import, for this baseline alone

    odd = -gain / math.sqrt(math.pi) * ((4.0 * z**2 - 2.0) * dawsn(z) - 2.0 * z) * across
    even -= even.sum() * window / window.sum()  # zero DC: a constant image stays constant
    even = 0.5 * (even + even[::-1, ::-1])
    odd = 0.5 * (odd - odd[::-1, ::-1])
    return even, odd


def freeman_motion(
    image: np.ndarray,
    theta: float = 0.0,
    phase: float = 0.0,
    sigma: float = 2.0,
    amplitude: float = 1.0,
) -> np.ndarray:
    """One frame of "motion without movement" (Freeman, Adelson & Heeger, SIGGRAPH 1991).

        f_φ = f + A·(cos φ·(even * f) + sin φ·(odd * f))

    For a local grating f ∝ cos(ωu) in the filters' band the added term is
    A·Ê(ω)·cos(ωu − φ): as φ steps through a cycle (:func:`freeman_phases`) the band-pass
    detail drifts along +θ by one period, and loops — motion is perceived while nothing is
    displaced.

    Filters (:func:`freeman_kernels`): G2, the second derivative of a Gaussian along θ, and H2,
    its Hilbert transform — the steerable quadrature pair of Freeman & Adelson that the 1991
    paper uses. H2 is computed exactly (Dawson's integral) rather than with Freeman & Adelson's
    cubic fit, because the fit's frequency response departs from G2's by up to a factor 2 over
    the band (measured), which makes the detail pulse in contrast as φ turns; the exact pair,
    cut at 6σ, keeps the two gains within 7 % wherever the response exceeds a tenth of its
    peak, and within 2 % where it exceeds half (measured on gratings, σ = 2 and 4; at σ = 1
    the sampled odd filter falls 30 % short near the Nyquist frequency). A Gabor pair would not
    be zero-mean on its even part without a correction, and G2/H2 have no free frequency
    parameter besides σ.

    Parameters
    ----------
    image : ndarray
        H×W or H×W×C, uint8, uint16, float32 or float64.
    theta : float, optional
        Direction of the perceived motion in degrees, paper's frame (0 = +x, 90 = +y = up).
    phase : float, optional
        φ in radians.
    sigma : float, optional
        Scale of the filters in pixels (> 0; below about 1 the sampled kernels alias). The band
        peaks at wavelength 2πσ/√2 ≈ 4.4σ.
    amplitude : float, optional
        A, the gain of the added band (1 doubles the peak-band contrast at φ = 0).

    Returns
    -------
    ndarray
        Same shape and dtype; integers rounded and clipped to their range.

    Notes
    -----
    ``cv2.filter2D`` (a correlation, hence the flipped kernels) with ``BORDER_REPLICATE``.

    Examples
    --------
    The phase cycles: φ and φ + 2π give the same frame, φ + π another one.

    >>> import numpy as np
    >>> from motionfx import freeman_motion
    >>> img = np.random.default_rng(0).random((16, 16)).astype(np.float32)
    >>> a, b = freeman_motion(img, phase=0.0), freeman_motion(img, phase=2 * np.pi)
    >>> a.dtype, bool(np.allclose(a, b, atol=1e-5))
    (dtype('float32'), True)
    >>> bool(np.allclose(a, freeman_motion(img, phase=np.pi)))
    False
    """
    image = check_image(image)
    phase = _finite(phase, "phase")
    amplitude = _finite(amplitude, "amplitude")
    even, odd = freeman_kernels(theta, sigma)
    src = to_float(image)
    kernel = math.cos(phase) * even + math.sin(phase) * odd
    # filter2D correlates; convolution needs the kernel mirrored through its centre.
    band = cv2.filter2D(src, -1, kernel[::-1, ::-1], borderType=cv2.BORDER_REPLICATE)
    out = src + amplitude * band.reshape(src.shape)
    return restore_dtype(out, image.dtype)


def freeman_phases(n: int) -> np.ndarray:
    """``n`` phases evenly spaced over one cycle, 2πk/n for k = 0 … n − 1 (radians).

    The endpoint 2π is excluded, so a looping animation repeats without a doubled frame.

    Examples
    --------
    >>> from motionfx import freeman_phases
    >>> freeman_phases(4).round(4)
    array([0.    , 1.5708, 3.1416, 4.7124])
    """
    n = _positive_int(n, "n")
    return 2.0 * np.pi * np.arange(n) / n


# --------------------------------------------------------------------------------------------
# Method by name, for a schedule frame

_OPTION_KEYS = {
    "green": ("oversample",),
    "exact": (),
    "acha-peleg": ("sigma",),
    "martinsen": ("length", "step", "center", "inward"),
    "freeman": ("sigma", "amplitude", "theta"),
}


def apply_method(
    name: str,
    image: np.ndarray,
    x: Flow1D | None,
    y: Flow1D | None,
    index: int = 0,
    n_frames: int = 1,
    options: Mapping[str, Any] | None = None,
    *,
    affine: tuple[Any, Any] | None = None,
) -> np.ndarray:
    """Render one schedule frame — flows ``x``, ``y``, frame ``index`` of ``n_frames`` — by method.

    A missing or identity flow on an axis means no motion there; with no motion at all, every
    method returns a copy of the input (so that the comparison's "still" frames agree).

    - ``green``: ``motionfx.engine.green.green_filter(image, x, y)`` (eq. 22); option
      ``oversample`` (1): with k > 1,
      ``motionfx.engine.oversample.green_filter_oversampled(image, x, y, k)``.
    - ``exact``: ``motionfx.engine.warp.exact_warp(image, x, y)`` (eq. 8).
    - ``acha-peleg``: ``acha_peleg(image, x, y, sigma)``; options: ``sigma`` (5).
    - ``martinsen``: ``martinsen_zoom(image, center, length, step, inward)``; options:
      ``length``, ``step`` (0.02), ``center``, ``inward``. By default

      * center = (x_U, y_V), the frame's fixed points, with (W/2, H/2) (the paper's image
        centre) on an axis that has none;
      * with k = the larger of |u1|, |v2|, length = max(1, round(1 + 2k/step)): the samples
        span step·(γ − 1)·d at distance d from the centre, so their mean lies
        step·(γ − 1)/2·d away; equating it with the exact warp's source offset, about k·d
        (eq. 8: d/(1 + k) ≈ d·(1 − k)), gives γ = 1 + 2k/step. For the Fig. 8 parameters
        (u1 = v2 = 0.0625) this is γ = 7, the paper's own pairing;
      * inward = (u1 > 0) for the axis that gives k: in an expansion (zoom in) a pixel's
        content comes from nearer the fixed point, the upstream side of the design note's
        table, and the paper describes Martinsen's average as "pointing towards the center"
        for its zoom-in; in a contraction it comes from farther out.
    - ``freeman``: ``freeman_motion(image, theta, phase, sigma, amplitude)`` with
      phase = 2π·index/n_frames and, by default, θ = atan2(V̄, Ū), the direction of the mean
      flow over the image (for an affine flow, its value at the image centre); options:
      ``theta`` (overrides), ``sigma`` (2), ``amplitude`` (1). A single direction cannot
      render a zoom: about a central fixed point the mean flow is near 0 and θ is arbitrary.

    ``affine``, when given, is the frame's whole flow (A, b) of eq. (16) (paper frame, y up:
    a rotation, a shear, u2 or v1), and ``x``, ``y`` are not used: ``green`` is
    :func:`motionfx.engine.affine.affine_green_filter`, ``exact``
    :func:`motionfx.engine.affine.exact_affine_warp`, ``freeman`` takes θ from that flow at the
    image centre; ``acha-peleg`` and ``martinsen`` blur along one axis or one ray and cannot
    follow a rotation or a shear: they raise ``ValueError``.

    Raises
    ------
    ValueError
        For an unknown method name or option key (the message lists what is allowed), or an
        ``affine`` flow given to a method that renders separable flows only.

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx import Flow1D, apply_method, exact_warp
    >>> img = np.random.default_rng(0).random((16, 16)).astype(np.float32)
    >>> out = apply_method("exact", img, Flow1D(2.0), None)
    >>> bool(np.array_equal(out, exact_warp(img, x=Flow1D(2.0))))
    True
    """
    if name not in _OPTION_KEYS:
        raise ValueError(f"unknown method {name!r}; allowed: {', '.join(METHODS)}")
    options = dict(options or {})
    unknown = sorted(set(options) - set(_OPTION_KEYS[name]))
    if unknown:
        allowed = ", ".join(_OPTION_KEYS[name]) or "none"
        raise ValueError(f"method {name!r} has no option {unknown[0]!r}; allowed: {allowed}")
    _check_options(name, options)
    image = check_image(image)
    if affine is not None:
        return _apply_affine(name, image, affine, index, n_frames, options)
    x = None if x is None or x.is_identity else x
    y = None if y is None or y.is_identity else y
    if x is None and y is None:
        return image.copy()
    if name == "green":
        factor = options.get("oversample", 1)
        if factor > 1:
            from .oversample import green_filter_oversampled  # late, as green_filter below

            return green_filter_oversampled(image, x, y, factor)
        from .green import green_filter  # imported late: it loads the compiled kernel

        return green_filter(image, x, y)
    if name == "exact":
        return exact_warp(image, x, y)
    if name == "acha-peleg":
        return acha_peleg(image, x, y, sigma=options.get("sigma", 5.0))
    if name == "martinsen":
        step = options.get("step", 0.02)
        center, length, inward = martinsen_parameters(image.shape, x, y, step)
        if "length" not in options and length > MARTINSEN_MAX_LENGTH:
            raise ValueError(
                f"martinsen: step {step:g} makes the default length {length} "
                f"samples for this frame, more than {MARTINSEN_MAX_LENGTH}; give "
                "a larger step or a length"
            )
        return martinsen_zoom(
            image,
            options.get("center", center),
            options.get("length", length),
            step=step,
            inward=options.get("inward", inward),
        )
    height, width = image.shape[:2]
    mean_u = x((width - 1) / 2.0) if x is not None else 0.0
    mean_v = y((height - 1) / 2.0) if y is not None else 0.0
    return _freeman(image, (mean_u, mean_v), index, n_frames, options)


def _freeman(image, mean_flow, index, n_frames, options) -> np.ndarray:
    """``freeman`` for a frame whose flow at the image centre is ``mean_flow`` (U, V): θ its
    direction unless ``options`` give one, the phase from the frame's index."""
    theta = options.get("theta", math.degrees(math.atan2(mean_flow[1], mean_flow[0])))
    n_frames = _positive_int(n_frames, "n_frames")
    phase = 2.0 * math.pi * (index % n_frames) / n_frames
    return freeman_motion(
        image,
        theta=theta,
        phase=phase,
        sigma=options.get("sigma", 2.0),
        amplitude=options.get("amplitude", 1.0),
    )


#: The methods that render a general 2D affine flow (rotation, shear); the others follow one
#: axis (acha-peleg) or rays from one centre (martinsen).
AFFINE_METHODS = ("green", "exact", "freeman")


def _apply_affine(name, image, affine, index, n_frames, options) -> np.ndarray:
    """:func:`apply_method` for a frame whose flow (A, b) is not separable."""
    if name not in AFFINE_METHODS:
        raise ValueError(
            f"method {name!r} renders separable flows (x, y) only, not a rotation or a shear "
            f"(rotate, shear, u2, v1); allowed for them: {', '.join(AFFINE_METHODS)}"
        )
    from .affine import affine_green_filter, exact_affine_warp

    A, b = affine
    if name == "green":
        if options.get("oversample", 1) > 1:
            raise ValueError(
                "green option 'oversample' applies to separable flows only, not to a "
                "rotation or a shear (rotate, shear, u2, v1); allowed for them: 1"
            )
        return affine_green_filter(image, A, b)
    if name == "exact":
        return exact_affine_warp(image, A, b)
    height, width = image.shape[:2]
    cx, cy = (width - 1) / 2.0, (height - 1) / 2.0  # the flow at the image centre, paper frame
    mean_u = float(b[0]) + float(A[0][0]) * cx + float(A[0][1]) * cy
    mean_v = float(b[1]) + float(A[1][0]) * cx + float(A[1][1]) * cy
    return _freeman(image, (mean_u, mean_v), index, n_frames, options)


def martinsen_parameters(
    shape: tuple[int, ...],
    x: Flow1D | None,
    y: Flow1D | None,
    step: float = 0.02,
) -> tuple[tuple[float, float], int, bool]:
    """The default (center, length, inward) of ``martinsen`` for a frame (see :func:`apply_method`).

    Returns
    -------
    center : (float, float)
        (x_U, y_V) in the paper's frame, (W/2, H/2) on an axis without a fixed point.
    length : int
        max(1, round(1 + 2k/step)), k = max(|u1|, |v2|) over the given axes.
    inward : bool
        True when the flow that gives k expands (u1 > 0).
    """
    step = _positive(step, "step")
    height, width = shape[:2]
    cx = x.fixed_point if x is not None and x.fixed_point is not None else width / 2.0
    cy = y.fixed_point if y is not None and y.fixed_point is not None else height / 2.0
    gradients = [f.u1 for f in (x, y) if f is not None] or [0.0]
    k = max(gradients, key=abs)
    return (cx, cy), martinsen_length(k, step), k > 0.0


# --------------------------------------------------------------------------------------------
# argument checks


def _check_options(name: str, options: Mapping[str, Any]) -> None:
    """The ranges of :data:`motionfx.engine.options.METHOD_OPTIONS` (what a preset may give), and
    the API-only options: martinsen's ``center`` (a finite pair) and ``inward`` (a bool),
    freeman's ``theta`` (finite degrees). Bounded, so no option asks for unbounded work."""
    for key, value in options.items():
        if key in METHOD_OPTIONS[name]:
            problem = check_option(name, key, value)
            if problem is not None:
                raise ValueError(f"{name} option {key!r}: {problem}")
        elif key == "center":
            _point(value, "center")
        elif key == "inward" and not isinstance(value, (bool, np.bool_)):
            raise ValueError(f"{name} option 'inward' must be True or False, got {value!r}")
        elif key == "theta":
            _finite(value, "theta")


def _finite(value: Any, name: str) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    return value


def _positive(value: Any, name: str) -> float:
    value = _finite(value, name)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value:g}")
    return value


def _non_negative(value: Any, name: str) -> float:
    value = _finite(value, name)
    if value < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value:g}")
    return value


def _positive_int(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


def _point(value: Any, name: str) -> tuple[float, float]:
    try:
        first, second = value
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (x, y), got {value!r}") from None
    return _finite(first, f"{name}[0]"), _finite(second, f"{name}[1]")
