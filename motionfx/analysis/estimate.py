"""Affine motion estimation between two frames, to validate a synthesized sequence.

The paper's appendix checks each synthesized frame by estimating, with Black's robust affine
regression, the 2D affine flow of eq. (16) from the input to the frame and comparing it with
the filter's input parameters (Tables 1–6). :func:`estimate_affine` does the same job;
:func:`validation_table`, :func:`format_table` and :func:`to_json` build the comparison.

Method: an iteratively reweighted Gauss–Newton (Lucas–Kanade) on brightness constancy with the
Lorentzian robust norm of Black & Anandan, coarse to fine over a Gaussian pyramid
(``cv2.pyrDown``), resampling with ``cv2.warpAffine`` at every iteration. It is not
``cv2.findTransformECC``: ECC has no robust norm and no way to leave flat pixels out of its
normalisation. Three things the paper's estimator lacked make the dark-background cases (heart,
ball, Tables 4–5 "inconsistent") work:

- only pixels where a frame has a non-negligible gradient enter the fit *and the robust
  scale*: on a black background most residuals are exactly 0, which drives a median-based
  scale to 0 and turns every informative pixel into an "outlier";
- the robust scale has a floor (1 % of the frame's contrast): under a horizontal-only motion
  the horizontal edges match exactly, and would do the same to the vertical ones;
- a border band, and every pixel whose match falls in it, is left out: replicated borders are
  not motion.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from ..engine.imaging import check_image
from ..errors import EstimationError

#: The six parameters of eq. (16), in the paper's order.
PARAMETERS = ("u0", "u1", "u2", "v0", "v1", "v2")

# Smallest image (both sides) a pyramid level may have: below it the fit has too few pixels.
_MIN_LEVEL_SIZE = 24
# Below this the image is taken as flat (intensities scaled to [0, 1], per pixel).
_FLAT_GRADIENT = 1e-6
# Floor of the robust scale, as a fraction of the frame's contrast (see _fit_level).
_SIGMA_FLOOR = 0.01
# Jacobi-scaled eigenvalue below which the normal equations are singular (aperture problem),
# and relative eigenvalue below which a combination of parameters is not updated.
_SINGULAR = 1e-9
_WEAK = 1e-3


@dataclass(frozen=True)
class AffineParams:
    """The 2D affine flow of eq. (16), U = u0 + u1·x + u2·y, V = v0 + v1·x + v2·y.

    In the paper's frame: origin at the bottom-left pixel, x right, y up, so u0 and v0 are the
    flow at the corner (0, 0); v0 > 0 is a motion up the screen.

    Attributes
    ----------
    u0, u1, u2, v0, v1, v2 : float
        The parameters of eq. (16) (u0 and v0 in pixels per frame).
    cx, cy : float
        The centre of eq. (23), in the paper's frame (the paper uses about (W/2, H/2)).
    pixels : int
        How many pixels the fit used at full resolution (diagnostic).
    residual : float
        Robust RMS of the residual f1(X) − f2(X + U) over those pixels, intensities in
        [0, 1] (diagnostic).

    Examples
    --------
    >>> from motionfx import AffineParams
    >>> p = AffineParams(u0=-4, u1=0.0625, u2=0, v0=0, v1=0, v2=0)
    >>> p.u0 + p.u1 * 64                 # U at x = 64: the fixed point of this zoom
    0.0
    """

    u0: float
    u1: float
    u2: float
    v0: float
    v1: float
    v2: float
    cx: float = 0.0
    cy: float = 0.0
    pixels: int = field(default=0, compare=False)
    residual: float = field(default=math.nan, compare=False)

    def as_dict(self) -> dict[str, float]:
        """The six parameters of eq. (16), keyed u0, u1, u2, v0, v1, v2."""
        return {name: getattr(self, name) for name in PARAMETERS}

    def flow(self, x, y):
        """(U, V) at (x, y), eq. (16)."""
        return (self.u0 + self.u1 * x + self.u2 * y, self.v0 + self.v1 * x + self.v2 * y)

    @property
    def u0_tilde(self) -> float:
        """ũ0 of eq. (23): the horizontal flow at the centre, U(cx, cy)."""
        return self.flow(self.cx, self.cy)[0]

    @property
    def v0_tilde(self) -> float:
        """ṽ0 of eq. (23): minus the vertical flow at the centre, −V(cx, cy)."""
        return -self.flow(self.cx, self.cy)[1]

    def tilde(self) -> dict[str, float]:
        """The centre-based parameters of eq. (23) (Black's), inverting eq. (24)."""
        return {
            "u0": self.u0_tilde,
            "u1": self.u1,
            "u2": self.u2,
            "v0": self.v0_tilde,
            "v1": -self.v1,
            "v2": self.v2,
        }


def estimate_affine(
    f1: np.ndarray,
    f2: np.ndarray,
    mask: np.ndarray | None = None,
    *,
    centre: tuple[float, float] | None = None,
    border: int = 8,
    grad_threshold: float = 0.05,
    levels: int | None = None,
    robust: bool = True,
    max_iter: int = 40,
    tol: float = 1e-4,
) -> AffineParams:
    """Estimate the affine flow taking ``f1`` to ``f2``: f2(X + U(X)) = f1(X), eq. (16).

    Robust coarse-to-fine Gauss–Newton (Black & Anandan's robust affine regression, not
    ``cv2.findTransformECC``): at each level of a ``cv2.pyrDown`` pyramid, f1 is resampled
    (``cv2.warpAffine``, bilinear) at W(Y) = Y + w(Y), the inverse of X -> X + U(X), the
    residual f1(W(Y)) − f2(Y) is linearised in w's six parameters, and the normal equations are
    solved with the weights of the Lorentzian ρ(e) = log(1 + e²/(2σ²)), σ from the residuals'
    MAD (floored at 1 % of f1's contrast). U follows by inverting W. f1 is the image resampled
    because a synthesized frame is computed on its own grid from f1: resampling the frame
    instead would stack a second interpolation, whose blur varies with the sub-pixel phase,
    on the first. Parameter combinations the data barely constrain (Jacobi-scaled eigenvalue
    below 1e-3 of the largest, e.g. the rotation of a centred uniform disc) are not updated,
    so they stay at 0.

    Parameters
    ----------
    f1, f2 : ndarray
        Two frames of the same size, H×W gray or H×W×3/4 BGR(A); uint8, uint16, float32 or
        float64 (integers are scaled to [0, 1], floats taken as they are).
    mask : ndarray of bool, optional
        H×W, where f1 may be used (True). Pixels where the gradient of f2 and of the resampled
        f1 is below ``grad_threshold`` times f2's 99th percentile are left out in any case: on
        a flat or black background the data say nothing about the motion.
    centre : (cx, cy), optional
        Centre of eq. (23) in the paper's frame, stored in the result (it does not change
        the six parameters). Default (W/2, H/2), as in the paper's tables.
    border : int, optional
        Width in pixels of the band along the borders left out of the fit, in f2 and, through
        the match, in f1 (replicated borders bias the estimate). Halved per level, at least 2.
    grad_threshold : float, optional
        Relative gradient below which a pixel is taken as flat (see ``mask``).
    levels : int, optional
        Pyramid levels; default: halve until the smaller side would drop below 24 pixels.
    robust : bool, optional
        Lorentzian IRLS weights (default) or plain least squares.
    max_iter : int, optional
        Gauss–Newton iterations per level at most.
    tol : float, optional
        Stop a level when no pixel's match moves by more than ``tol`` pixels of that level.

    Returns
    -------
    AffineParams
        u0, u1, u2, v0, v1, v2 of eq. (16) in the paper's frame (origin at the bottom-left
        pixel, y up), converted from the centre-based fit with eq. (24)'s bookkeeping; the
        centre-based values of eq. (23) are :meth:`AffineParams.tilde`.

    Raises
    ------
    EstimationError
        If a frame has no texture, the mask leaves too few pixels, the texture constrains the
        motion along one direction only, or the iteration diverges.
    ValueError
        If the frames have different sizes or an unsupported dtype or shape.

    Examples
    --------
    The exact warp by a uniform flow of one pixel, recovered:

    >>> import cv2
    >>> import numpy as np
    >>> from motionfx import Flow1D, estimate_affine, exact_warp
    >>> rng = np.random.default_rng(1)
    >>> f1 = cv2.GaussianBlur(rng.random((64, 64)).astype(np.float32) * 255, (0, 0), 2)
    >>> p = estimate_affine(f1, exact_warp(f1, x=Flow1D(1.0)))
    >>> round(p.u0, 2), round(p.v0, 2), round(p.u1, 3)
    (1.0, 0.0, 0.0)
    """
    g1 = _gray(f1, "f1")
    g2 = _gray(f2, "f2")
    if g1.shape != g2.shape:
        raise ValueError(f"f1 and f2 must have the same size, got {g1.shape} and {g2.shape}")
    height, width = g1.shape
    user = None
    if mask is not None:
        user = np.asarray(mask)
        if user.shape != g1.shape:
            raise ValueError(f"mask must be {g1.shape} like f1, got shape {user.shape}")
        user = user.astype(bool)
        if not user.any():
            raise EstimationError(
                "the mask is empty: there are no pixels to estimate the motion from"
            )
    for name, image in (("f1", g1), ("f2", g2)):
        inner = _gradient_magnitude(image)[2:-2, 2:-2]
        if inner.size == 0 or float(inner.max(initial=0.0)) <= _FLAT_GRADIENT:
            raise EstimationError(
                f"{name} has no texture (its intensity is constant): the motion cannot be "
                "estimated from a flat frame"
            )

    if levels is None:
        levels = 1
        while min(height, width) >> levels >= _MIN_LEVEL_SIZE:
            levels += 1
    levels = max(1, int(levels))
    pyr1, pyr2 = [g1], [g2]
    pyrm: list[np.ndarray | None] = [None if user is None else user.astype(np.float32)]
    for _ in range(levels - 1):
        pyr1.append(cv2.pyrDown(pyr1[-1]))
        pyr2.append(cv2.pyrDown(pyr2[-1]))
        pyrm.append(None if pyrm[-1] is None else cv2.pyrDown(pyrm[-1]))

    # f1 is resampled, never f2: a synthesized frame is computed on f2's grid from f1 (exact
    # warp or Green's filter), so the fit solves f1(W(Y)) = f2(Y) for the inverse map
    # W(Y) = Y + w(Y), and U follows by inverting W (affine too). Resampling f2 instead stacks
    # a second interpolation on the first, whose blur varies with the sub-pixel phase and
    # biased the robust fit by 0.06 px (9 % in u1) on a small figure on black.
    #
    # Internal parameters p = (a0, a1, a2, b0, b1, b2) of w, in pixel (column c, row r) units:
    # wc = a0 + a1·(c − c̄) + a2·(r − r̄), wr = b0 + b1·(c − c̄) + b2·(r − r̄), about the image
    # centre (c̄, r̄) = ((W − 1)/2, (H − 1)/2). pyrDown maps pixel i of a level to pixel 2i of
    # the one below, so across levels a0, b0 scale by 2 and the gradients stay.
    lo, hi = np.percentile(g1[2:-2, 2:-2], (0.5, 99.5))
    sigma_floor = max(_SIGMA_FLOOR * float(hi - lo), 1e-6)
    params = np.zeros(6)
    pixels, residual = 0, math.nan
    for level in range(levels - 1, -1, -1):
        scale = 2.0**level
        params[[0, 3]] /= scale
        params, pixels, residual = _fit_level(
            pyr2[level],
            pyr1[level],
            pyrm[level],
            params,
            centre=((width - 1) / 2 / scale, (height - 1) / 2 / scale),
            border=max(2, math.ceil(border / scale)),
            grad_threshold=grad_threshold,
            robust=robust,
            max_iter=max_iter,
            tol=tol,
            finest=level == 0,
            sigma_floor=sigma_floor,
        )
        params[[0, 3]] *= scale

    # U(X) = W⁻¹(X) − X in pixels, about the corner (c, r) = (0, 0).
    matrix = _map_matrix(params, ((width - 1) / 2, (height - 1) / 2))
    inverse = np.linalg.inv(matrix[:, :2])
    lin = inverse - np.eye(2)
    off = -inverse @ matrix[:, 2]
    # Paper frame: x = c, y = H − 1 − r and V = −(row flow) (eq. 16; cf. eq. 24's signs).
    if centre is None:
        centre = (width / 2, height / 2)
    return AffineParams(
        u0=float(off[0] + lin[0, 1] * (height - 1)),
        u1=float(lin[0, 0]),
        u2=float(-lin[0, 1]),
        v0=float(-off[1] - lin[1, 1] * (height - 1)),
        v1=float(-lin[1, 0]),
        v2=float(lin[1, 1]),
        cx=float(centre[0]),
        cy=float(centre[1]),
        pixels=int(pixels),
        residual=float(residual),
    )


def _map_matrix(params: np.ndarray, centre: tuple[float, float]) -> np.ndarray:
    """The 2×3 matrix of Y -> Y + w(Y) in (c, r) pixels (warpAffine's WARP_INVERSE_MAP)."""
    a0, a1, a2, b0, b1, b2 = params
    cbar, rbar = centre
    return np.array(
        [
            [1 + a1, a2, a0 - a1 * cbar - a2 * rbar],
            [b1, 1 + b2, b0 - b1 * cbar - b2 * rbar],
        ]
    )


def _gray(image: np.ndarray, name: str) -> np.ndarray:
    """``image`` as a float32 gray frame, integers scaled to [0, 1]."""
    image = check_image(image, name)
    if image.ndim == 3:
        channels = image.shape[2]
        if channels == 1:
            image = image[..., 0]
        elif channels in (3, 4):
            code = cv2.COLOR_BGR2GRAY if channels == 3 else cv2.COLOR_BGRA2GRAY
            # In float32: an integer result would be rounded to whole levels.
            gray = np.asarray(cv2.cvtColor(image.astype(np.float32), code), np.float32)
        else:
            raise ValueError(f"{name} must have 1, 3 or 4 channels, got {channels}")
    if image.ndim == 2:
        gray = image.astype(np.float32)
    if image.dtype.kind == "u":
        gray /= np.iinfo(image.dtype).max
    if not np.isfinite(gray).all():
        raise ValueError(f"{name} has non-finite values (NaN or infinity)")
    return gray


def _gradients(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # Sobel scaled by 1/8: a central difference, smoothed across, in intensity per pixel.
    gx = cv2.Sobel(image, cv2.CV_32F, 1, 0, ksize=3, scale=0.125, borderType=cv2.BORDER_REPLICATE)
    gy = cv2.Sobel(image, cv2.CV_32F, 0, 1, ksize=3, scale=0.125, borderType=cv2.BORDER_REPLICATE)
    return gx, gy


def _gradient_magnitude(image: np.ndarray) -> np.ndarray:
    gx, gy = _gradients(image)
    return np.hypot(gx, gy)


def _textured(magnitude: np.ndarray, threshold: float) -> np.ndarray:
    """Where the gradient is not negligible, grown by one pixel (its neighbours see the edge)."""
    mask = (magnitude > threshold).astype(np.uint8)
    return cv2.dilate(mask, np.ones((3, 3), np.uint8)).astype(bool)


def _fit_level(
    ref,
    moving,
    mask,
    params,
    *,
    centre,
    border,
    grad_threshold,
    robust,
    max_iter,
    tol,
    finest,
    sigma_floor,
):
    """Robust Gauss–Newton at one pyramid level for moving(Y + w(Y)) = ref(Y).

    ``mask`` (float, optional) is on ``moving``'s grid. Returns (params, pixels used, robust
    RMS residual).
    """
    height, width = ref.shape
    cbar, rbar = centre
    rows, cols = np.mgrid[0:height, 0:width].astype(np.float64)

    inside = np.zeros((height, width), bool)
    inside[border : height - border, border : width - border] = True
    if not inside.any():
        if finest:
            raise EstimationError(
                f"no pixel is left once the {border}-pixel border band is removed: the frames "
                "are too small"
            )
        return params, 0, math.nan
    mag_ref = _gradient_magnitude(ref)
    reference = float(np.percentile(mag_ref[inside], 99))
    threshold = max(grad_threshold * reference, _FLAT_GRADIENT)
    textured_ref = _textured(mag_ref, threshold)
    corners = np.array([[-cbar, -rbar], [cbar, -rbar], [-cbar, rbar], [cbar, rbar]])

    pixels, residual = 0, math.nan
    for _ in range(max_iter):
        matrix = _map_matrix(params, centre)
        jac = matrix[:, :2]
        if not (np.isfinite(matrix).all() and np.linalg.det(jac) > 0.05):
            raise EstimationError(
                "the affine motion estimate diverged (the flow folds the image over itself); "
                "the frames may not be related by an affine motion"
            )
        warped = _resample(moving, matrix)
        gx_w, gy_w = _gradients(warped)
        mc = matrix[0, 0] * cols + matrix[0, 1] * rows + matrix[0, 2]
        mr = matrix[1, 0] * cols + matrix[1, 1] * rows + matrix[1, 2]
        valid = inside & (mc >= border) & (mc <= width - 1 - border)
        valid &= (mr >= border) & (mr <= height - 1 - border)
        valid &= textured_ref | _textured(np.hypot(gx_w, gy_w), threshold)
        if mask is not None:
            valid &= _resample(mask, matrix) > 0.5
        pixels = int(valid.sum())
        if pixels < 12:
            if finest:
                raise EstimationError(
                    f"only {pixels} textured pixels are left inside the border band and the "
                    "mask: too few to estimate an affine motion"
                )
            return params, pixels, residual

        # Forward-additive Jacobian: the gradient of the moving frame at Y + w is
        # (I + ∂w/∂Y)^-T times the gradient of the resampled frame.
        inv_t = np.linalg.inv(jac).T
        g_c = inv_t[0, 0] * gx_w[valid] + inv_t[0, 1] * gy_w[valid]
        g_r = inv_t[1, 0] * gx_w[valid] + inv_t[1, 1] * gy_w[valid]
        # The step is solved about the used pixels' centroid, in units of their spread, so
        # that the conditioning below measures the data, not the figure's place or size.
        c, r = cols[valid], rows[valid]
        mean_c, mean_r = float(c.mean()), float(r.mean())
        spread = max(float(np.sqrt(np.mean((c - mean_c) ** 2 + (r - mean_r) ** 2))), 1.0)
        x, y = (c - mean_c) / spread, (r - mean_r) / spread
        jmat = np.column_stack([g_c, g_c * x, g_c * y, g_r, g_r * x, g_r * y]).astype(np.float64)
        err = (warped[valid] - ref[valid]).astype(np.float64)

        if robust:
            mad = float(np.median(np.abs(err - np.median(err))))
            sigma = max(1.4826 * mad, sigma_floor)
            weights = 1.0 / (1.0 + 0.5 * (err / sigma) ** 2)  # Lorentzian ψ(e)/e, up to 2/σ²
        else:
            weights = np.ones_like(err)
        residual = float(np.sqrt(np.sum(weights * err**2) / np.sum(weights)))
        hessian = jmat.T @ (weights[:, None] * jmat)
        gradient = jmat.T @ (weights * err)
        # Jacobi-scaled normal matrix: its eigenvalues (summing to 6) say how independently
        # the data constrain each combination of parameters.
        diag = np.diag(hessian)
        singular = diag.min() <= _SINGULAR * diag.max()
        if not singular:
            scale = 1.0 / np.sqrt(diag)
            eig, vec = np.linalg.eigh(hessian * np.outer(scale, scale))
            singular = eig[0] <= _SINGULAR
        if singular:
            if finest:
                raise EstimationError(
                    "the texture constrains the motion along one direction only (aperture "
                    "problem): an affine motion cannot be estimated from these frames"
                )
            return params, pixels, residual
        # Minimum-norm step: combinations the data barely constrain (a rotation of a centred
        # uniform disc, say) are left as they are instead of following the noise.
        keep = eig > _WEAK * eig[-1]
        coef = vec[:, keep].T @ (gradient * scale)
        step_k = -(scale * (vec[:, keep] @ (coef / eig[keep])))
        # Back to the parametrisation about (c̄, r̄): k0 + k1·(c − c_m)/s + k2·(r − r_m)/s.
        step = np.empty(6)
        for i in (0, 3):
            k0, k1, k2 = step_k[i : i + 3]
            step[i + 1], step[i + 2] = k1 / spread, k2 / spread
            step[i] = k0 - step[i + 1] * (mean_c - cbar) - step[i + 2] * (mean_r - rbar)
        params = params + step
        # Largest change of any pixel's match: an affine change is largest at a corner.
        moved = np.abs(step[[0, 3]] + corners @ step[[1, 2, 4, 5]].reshape(2, 2).T)
        if float(moved.max()) < tol:
            break
    return params, pixels, residual


def _resample(image: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """image(Y + w(Y)) on the same grid (bilinear, replicated border)."""
    height, width = image.shape
    return cv2.warpAffine(
        image,
        matrix,
        (width, height),
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_REPLICATE,
    )


# --- validation tables ----------------------------------------------------------------------

#: The paper's Tables 1–6 as printed: (u0*, ũ1, ũ2, v0*, ṽ1, ṽ2) estimated by Black's program,
#: the Green filter's input parameters, and the centre (cx, cy). Use :func:`paper_estimate`
#: for the estimates in eq. (16)'s convention (v1 = −ṽ1, eq. 24).
PAPER_TABLES: dict[str, dict[str, Any]] = {
    "zoom-out": {
        "table": 1,
        "figure": 13,
        "frame": 3,
        "centre": (64, 64),
        "printed": (3.291884, -0.046732, -0.000591, 3.178174, -0.004338, -0.047586),
        "input": {"u0": 3, "u1": -0.044, "v0": 3, "v2": -0.044},
    },
    "zoom-in": {
        "table": 2,
        "figure": 14,
        "frame": 2,
        "centre": (64, 64),
        "printed": (-2.264054, 0.032386, -0.000073, -2.110715, -0.000666, 0.032579),
        "input": {"u0": -2, "u1": 0.031, "v0": -2, "v2": 0.031},
    },
    "funny-eye": {
        "table": 3,
        "figure": 16,
        "frame": 2,
        "centre": (92, 78),
        "printed": (-1.628218, 0.016469, -0.000277, 1.63986, 0.000104, -0.020761),
        "input": {"u0": -2, "u1": 0.022, "v0": 2, "v2": -0.026},
    },
    "heart": {
        "table": 4,
        "figure": 12,
        "frame": 3,
        "centre": (137, 127),
        "printed": (16.971032, -0.005220, 0.019643, 14.340458, 0.009142, 0.001964),
        "input": {"u0": 2, "u1": -0.015},
    },
    "ball": {
        "table": 5,
        "figure": 15,
        "frame": 2,
        "centre": (56, 51),
        "printed": (-12.857846, 0.230788, 0.039386, 0.372565, 0.004486, -0.002986),
        "input": {"u0": -16, "u1": 0.286},
    },
    "extra": {
        "table": 6,
        "figure": 17,
        "frame": 2,
        "centre": (64, 64),
        "printed": (2.248355, -0.032228, -0.000398, 0.019306, 0.001106, 0.000575),
        "input": {"u0": 2, "u1": -0.031},
    },
}


def paper_estimate(case: str) -> dict[str, float]:
    """The paper's estimate for ``case`` (a key of :data:`PAPER_TABLES`) in eq. (16)'s terms."""
    u0, u1, u2, v0, v1t, v2 = PAPER_TABLES[case]["printed"]
    return {"u0": u0, "u1": u1, "u2": u2, "v0": v0, "v1": -v1t, "v2": v2}


def _error(value: float, reference: float) -> tuple[float, str]:
    # A relative error means nothing against 0: report the absolute error there.
    if reference == 0:
        return abs(value - reference), "absolute"
    return abs(value - reference) / abs(reference), "relative"


def validation_table(estimated: AffineParams, given: dict, paper: dict | None = None) -> list[dict]:
    """Rows comparing an estimate with the input parameters (and the paper's estimate).

    Parameters
    ----------
    estimated : AffineParams
        The estimate (eq. 16).
    given : dict
        The input parameters by name (u0, u1, u2, v0, v1, v2); a missing one is 0.
    paper : dict, optional
        The paper's estimate by the same names, in eq. (16)'s convention
        (:func:`paper_estimate`).

    Returns
    -------
    list of dict
        One row per parameter: ``parameter``, ``estimated``, ``input``, ``error`` and
        ``error_kind`` ("relative", or "absolute" where the input is 0), ``paper`` and
        ``paper_error`` (None without ``paper``).
    """
    unknown = set(given) - set(PARAMETERS) | set(paper or {}) - set(PARAMETERS)
    if unknown:
        raise ValueError(
            f"unknown parameter(s) {sorted(unknown)}; allowed: {', '.join(PARAMETERS)}"
        )
    rows = []
    for name in PARAMETERS:
        value = float(getattr(estimated, name))
        reference = float(given.get(name, 0.0))
        error, kind = _error(value, reference)
        row = {
            "parameter": name,
            "estimated": value,
            "input": reference,
            "error": error,
            "error_kind": kind,
            "paper": None,
            "paper_error": None,
        }
        if paper is not None and name in paper:
            printed = float(paper[name])
            row["paper"] = printed
            row["paper_error"] = _error(printed, reference)[0]
        rows.append(row)
    return rows


def _format_error(error: float | None, kind: str) -> str:
    if error is None:
        return "-"
    return f"{100 * error:.2f} %" if kind == "relative" else f"{error:.6f} abs"


def format_table(rows: list[dict]) -> str:
    """A plain-text table of :func:`validation_table`'s rows."""
    header = ("parameter", "estimated", "input", "error", "paper", "paper error")
    lines = [header]
    for row in rows:
        paper = "-" if row["paper"] is None else f"{row['paper']:.6f}"
        lines.append(
            (
                row["parameter"],
                f"{row['estimated']:.6f}",
                f"{row['input']:g}",
                _format_error(row["error"], row["error_kind"]),
                paper,
                _format_error(row["paper_error"], row["error_kind"]),
            )
        )
    widths = [max(len(line[k]) for line in lines) for k in range(len(header))]
    text = ["  ".join(cell.rjust(w) for cell, w in zip(line, widths)) for line in lines]
    text.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(text)


def to_json(rows: list[dict], **extra) -> str:
    """The rows as a JSON object ``{"parameters": rows, **extra}`` (extra: e.g. preset, frame)."""
    return json.dumps({**extra, "parameters": rows}, indent=2)
