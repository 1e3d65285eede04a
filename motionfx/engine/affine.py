"""General 2D affine motion (the paper's eq. 16) by passes of the exact 1D Green's operator.

The paper's flow [U, V] = b + A·[x, y] (eq. 16, A = [[u1, u2], [v1, v2]], y up) moves a point
p to T(p) = M·p + b with M = I + A. The separable filter of eq. (22) covers u2 = v1 = 0. Any
other M with det M > 0 and a rotation part within ±90° is factored, in image coordinates
(column c, row r), as

    M = Sy(a)·Sx(−sin θ)·Sy(a + k/sx)·D,    a = tan(θ/2),

with Sx(h) = [[1, h], [0, 1]] a shear along rows, Sy(h) = [[1, 0], [h, 1]] one along columns,
D = diag(sx, sy), and M = R(θ)·[[sx, 0], [k, sy]] with a positive diagonal (Paeth's three
shears for R(θ), two of them along columns). Applied right to left, D is the separable filter
(constant flows), and each shear moves every line by its own uniform amount, u0 varying
linearly from line to line and u1 = 0: the per-line uniform pass of
:func:`motionfx.engine.green.green_filter_1d`, which costs what a constant flow costs. No
pass resamples: each is the exact 1D operator along its lines. ``docs/operator.md`` (section
"2D affine motion") derives why this factorisation rather than two passes, and where it is
well conditioned: every shear is at most 1 in magnitude up to |θ| = 90°.

The passes are taken about a centre c0, the fixed point of T when it has one near the frame
(so that nothing moves, nor blurs, there), the frame's centre otherwise; the translation that
remains goes into D's passes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .flow import Flow1D
from .imaging import check_image, restore_dtype, work_dtype

#: The largest rotation per frame (degrees) the three-shear factorisation takes: beyond it
#: |tan(θ/2)| > 1 and the shears grow without bound (a quarter turn or more per frame).
MAX_ROTATION = 90.0
# A fixed point farther than this many frame sizes from the frame's centre is not used as the
# passes' centre (the shears would move the frame by huge, cancelling amounts).
_FAR_CENTRE = 100.0


@dataclass(frozen=True)
class AffinePass:
    """One pass of the factorisation, in image coordinates.

    ``axis`` is the array axis moved along (1: along rows, x; 0: along columns, y). For a
    ``"scale"`` pass ``flow`` is the constant flow of every line; for a ``"shear"`` pass line
    i (a row for axis 1, a column for axis 0) moves uniformly by ``shear·(i − origin)``.
    """

    kind: str
    axis: int
    flow: Flow1D | None = None
    shear: float = 0.0
    origin: float = 0.0


def image_affine(shape: tuple[int, ...], A, b) -> tuple[np.ndarray, np.ndarray]:
    """The paper-frame flow (A, b) of eq. (16) as the map (Mi, bi) of image coordinates (c, r):
    [c', r'] = Mi·[c, r] + bi, where the paper's (x, y) = (c, H − 1 − r).

    Raises
    ------
    ValueError
        If A is not 2×2, b not of length 2, or any entry is not finite.
    """
    A = np.asarray(A, np.float64)
    b = np.asarray(b, np.float64)
    if A.shape != (2, 2) or b.shape != (2,):
        raise ValueError(f"A must be 2×2 and b of length 2, got {A.shape} and {b.shape}")
    if not (np.isfinite(A).all() and np.isfinite(b).all()):
        raise ValueError("the affine flow must be finite (A and b hold NaN or infinity)")
    m = np.eye(2) + A
    top = shape[0] - 1.0
    mi = np.array([[m[0, 0], -m[0, 1]], [-m[1, 0], m[1, 1]]])
    bi = np.array([b[0] + m[0, 1] * top, top * (1.0 - m[1, 1]) - b[1]])
    return mi, bi


def decompose(shape: tuple[int, ...], A, b=(0.0, 0.0)) -> list[AffinePass]:
    """The passes of :func:`affine_green_filter` for an image of ``shape``, in order.

    Raises
    ------
    ValueError
        If the map is singular or reverses orientation (det(I + A) ≤ 0), rotates by more than
        ``MAX_ROTATION`` degrees, or scales an axis outside Flow1D's range of u1, with a
        sentence saying which.

    Examples
    --------
    A rotation is three shears; a zoom two scale passes:

    >>> from motionfx.engine.affine import decompose, rotation_flow
    >>> [p.kind for p in decompose((64, 64), *rotation_flow(5.0, (32, 32)))]
    ['shear', 'shear', 'shear']
    >>> [p.kind for p in decompose((64, 64), [[0.1, 0.0], [0.0, 0.1]], [-3.2, -3.2])]
    ['scale', 'scale']
    """
    mi, bi = image_affine(shape, A, b)
    problem = affine_problem(A)
    if problem is not None:
        raise ValueError(problem)
    single = _single_shear(mi, bi)
    if single is not None:
        return [single]
    det = float(np.linalg.det(mi))
    # M = R(θ)·L, L = [[sx, 0], [k, sy]] with a positive diagonal: (R^T M)[0, 1] = 0
    rho = math.hypot(mi[0, 1], mi[1, 1])
    theta = math.atan2(-mi[0, 1], mi[1, 1])
    c, s = math.cos(theta), math.sin(theta)
    sy = rho  # L[1, 1]
    sx = det / rho  # L[0, 0]
    k = -s * mi[0, 0] + c * mi[1, 0]  # L[1, 0]
    # R(θ) = Sy(a)·Sx(−sin θ)·Sy(a), a = tan(θ/2); L = Sy(k/sx)·D
    a = _clean(math.tan(0.5 * theta))
    shear_x = _clean(-s)
    shear_y = _clean(a + k / sx)
    # the centre: T's fixed point when it has one near the frame
    height, width = shape[:2]
    middle = np.array([(width - 1) / 2.0, (height - 1) / 2.0])
    centre = middle
    lhs = np.eye(2) - mi
    if abs(np.linalg.det(lhs)) > 1e-12:
        fixed = np.linalg.solve(lhs, bi)
        if np.all(np.abs(fixed - middle) <= _FAR_CENTRE * max(height, width)):
            centre = fixed
    t = mi @ centre + bi - centre  # T(q) = Mi·q + t for q = p − c0
    shears = (
        np.array([[1.0, 0.0], [a, 1.0]])
        @ np.array([[1.0, shear_x], [0.0, 1.0]])
        @ np.array([[1.0, 0.0], [shear_y, 1.0]])
    )
    t_d = np.linalg.solve(shears, t)
    passes: list[AffinePass] = []
    for axis, scale, cen, off in ((1, sx, centre[0], t_d[0]), (0, sy, centre[1], t_d[1])):
        u1 = _clean(scale - 1.0)
        flow = Flow1D(_clean(cen * (1.0 - scale) + off, ref=max(height, width)), u1)
        if not flow.is_identity:
            passes.append(AffinePass("scale", axis, flow))
    # a shear along columns (axis 0) moves column c by h·(c − c0x); along rows, row r by
    # h·(r − c0y)
    for axis, h, origin in ((0, shear_y, centre[0]), (1, shear_x, centre[1]), (0, a, centre[0])):
        if h != 0.0:
            passes.append(AffinePass("shear", axis, shear=h, origin=float(origin)))
    return passes


def affine_problem(A) -> str | None:
    """Why :func:`decompose` would refuse the flow matrix ``A`` (eq. 16, paper frame), as one
    sentence, or None when it takes it. It does not depend on the image or on b, so a preset
    can be checked when it loads.

    Refused: a non-finite entry, a singular or mirroring map (det(I + A) ≤ 0), a rotation part
    beyond ±``MAX_ROTATION`` degrees, and a scale along x or y (of M = R(θ)·L) outside
    Flow1D's range of u1.

    Examples
    --------
    >>> from motionfx.engine.affine import affine_problem, rotation_flow
    >>> affine_problem(rotation_flow(30.0, (0.0, 0.0))[0]) is None
    True
    >>> affine_problem([[-1.0, 0.0], [0.0, 0.0]])
    'the affine map is singular or mirrors the image (det(I + A) = 0); allowed: det(I + A) > 0'
    """
    try:
        (a00, a01), (a10, a11) = ((float(v) for v in row) for row in A)
    except (TypeError, ValueError):
        return f"A must be 2×2 real numbers, got {A!r}"
    if not all(math.isfinite(v) for v in (a00, a01, a10, a11)):
        return "the affine flow must be finite (A and b hold NaN or infinity)"
    # image coordinates (column, row): the paper's y flipped, Mi = F·(I + A)·F, F = diag(1, −1)
    m00, m01, m10, m11 = 1.0 + a00, -a01, -a10, 1.0 + a11
    det = m00 * m11 - m01 * m10
    if not det > 0.0:
        return (
            f"the affine map is singular or mirrors the image (det(I + A) = {det + 0.0:.6g}); "
            "allowed: det(I + A) > 0"
        )
    rho = math.hypot(m01, m11)
    theta = math.atan2(-m01, m11)
    if abs(math.degrees(theta)) > MAX_ROTATION + 1e-9:
        return (
            f"the affine map rotates by {-math.degrees(theta):.6g}° per frame; "
            f"allowed: at most ±{MAX_ROTATION:g}°"
        )
    for name, scale in (("x", det / rho), ("y", rho)):
        u1 = _clean(scale - 1.0)
        if u1 != 0.0:
            try:
                Flow1D(0.0, u1)
            except ValueError as exc:
                return f"the affine map's scale along {name} is {scale:.6g}: {exc}"
    return None


def _single_shear(mi: np.ndarray, bi: np.ndarray) -> AffinePass | None:
    """A pure shear along rows (c' = c + h·r + t, r' = r) or along columns, with no motion
    across its lines, as the one per-line uniform pass it is, about its fixed line: the exact
    Green's filter of that flow, and no blur where nothing moves. (The three-shear path would
    take it as a rotation by atan h with scales, about the frame's centre: the same motion,
    but every pass blurs and the fixed line with them.) None for any other map."""
    unit = abs(mi[0, 0] - 1.0) < 1e-13 and abs(mi[1, 1] - 1.0) < 1e-13
    if not unit:
        return None
    scale = 1.0 + float(np.abs(bi).max())
    if abs(mi[1, 0]) < 1e-13 and abs(bi[1]) < 1e-13 * scale and mi[0, 1] != 0.0:
        h = float(mi[0, 1])  # row r moves along x by h·r + t = h·(r − origin)
        return AffinePass("shear", 1, shear=h, origin=-float(bi[0]) / h)
    if abs(mi[0, 1]) < 1e-13 and abs(bi[0]) < 1e-13 * scale and mi[1, 0] != 0.0:
        h = float(mi[1, 0])  # column c moves along y by h·c + t
        return AffinePass("shear", 0, shear=h, origin=-float(bi[1]) / h)
    return None


def _clean(value: float, ref: float = 1.0) -> float:
    """0 for a value that is rounding (below 1e-13 of ``ref``), else the value."""
    return 0.0 if abs(value) < 1e-13 * ref else float(value)


def affine_green_filter(image: np.ndarray, A, b=(0.0, 0.0)) -> np.ndarray:
    """The Green's filter of a general 2D affine flow (eq. 16), by exact 1D passes.

    Parameters
    ----------
    image : ndarray
        H×W or H×W×C (BGR), uint8, uint16, float32 or float64.
    A : array_like, 2×2
        [[u1, u2], [v1, v2]] of eq. (16), in the paper's frame (x right, y up from the bottom
        row), per frame.
    b : array_like, length 2
        [u0, v0], the flow at the paper's origin (the bottom-left pixel), in pixels.

    Returns
    -------
    ndarray
        Same shape and dtype: the image moved by T(p) = (I + A)·p + b with the motion blur of
        the 1D Green's operator along each pass (:func:`decompose`). A separable flow
        (u2 = v1 = 0) is :func:`motionfx.engine.green.green_filter` to rounding.

    Raises
    ------
    ValueError
        For a flow the factorisation cannot take (see :func:`decompose`).

    Examples
    --------
    A 10° rotation about the centre moves a bright dot on a circle around it:

    >>> import numpy as np
    >>> from motionfx.engine.affine import affine_green_filter, rotation_flow
    >>> img = np.zeros((65, 65))
    >>> img[32, 52] = 1.0                       # 20 px right of the centre (32, 32)
    >>> out = affine_green_filter(img, *rotation_flow(10.0, (32, 32)))
    >>> r, c = np.indices(out.shape)
    >>> cy, cx = (r * out).sum() / out.sum(), (c * out).sum() / out.sum()
    >>> round(float(np.degrees(np.arctan2(32 - cy, cx - 32))), 1)   # counter-clockwise, y up
    10.0
    >>> round(float(out.sum()), 3)               # the mass stays
    1.0
    """
    image = check_image(image)
    passes = decompose(image.shape, A, b)
    if not passes:
        return image.copy()
    work = np.array(image, dtype=work_dtype(image.dtype), order="C")  # a copy, filtered in place
    for p in passes:
        work = _apply(work, p)
    return restore_dtype(work, image.dtype, overwrite=True)


def _apply(work: np.ndarray, p: AffinePass) -> np.ndarray:
    """One pass, in place in the float frame ``work``."""
    from .green import _filter_axis, _filter_lines_uniform  # loads the compiled kernels

    if p.kind == "scale":
        assert p.flow is not None
        return _filter_axis(work, p.flow, p.axis, work)
    n_lines = work.shape[1 - p.axis]
    u0 = p.shear * (np.arange(n_lines, dtype=np.float64) - p.origin)
    return _filter_lines_uniform(work, u0, p.axis, 1 - p.axis, work)


def exact_affine_warp(image: np.ndarray, A, b=(0.0, 0.0)) -> np.ndarray:
    """The exact affine warp f2(T(p)) = f1(p) of the flow (A, b) of eq. (16): the sharp
    reference of :func:`affine_green_filter` (eq. 8 generalised).

    Parameters
    ----------
    image : ndarray
        H×W or H×W×C, uint8, uint16, float32 or float64.
    A, b : array_like
        As for :func:`affine_green_filter` (paper frame, y up).

    Returns
    -------
    ndarray
        Same shape and dtype: ``cv2.warpAffine`` (``INTER_LINEAR``, ``BORDER_REPLICATE``) for
        8, 16 bits and float32; ``scipy.ndimage.affine_transform`` (order 1, nearest) for
        float64, whose weights are not quantised.

    Raises
    ------
    ValueError
        If the map is singular or not finite.

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx.engine.affine import exact_affine_warp
    >>> img = np.zeros((5, 5), np.uint8)
    >>> img[2, 1] = 200
    >>> exact_affine_warp(img, np.zeros((2, 2)), [2.0, 1.0])[1]   # 2 right and 1 up
    array([  0,   0,   0, 200,   0], dtype=uint8)
    """
    import cv2
    from scipy.ndimage import affine_transform

    image = check_image(image)
    mi, bi = image_affine(image.shape, A, b)
    if not abs(np.linalg.det(mi)) > 1e-12:
        raise ValueError("the affine map is singular (det(I + A) = 0)")
    inv = np.linalg.inv(mi)
    off = -inv @ bi
    if image.dtype == np.float64:
        # ndimage indexes (row, column[, channel]): the map's coordinates swapped
        n = image.ndim
        matrix = np.eye(n)
        matrix[:2, :2] = [[inv[1, 1], inv[1, 0]], [inv[0, 1], inv[0, 0]]]
        offset = np.zeros(n)
        offset[:2] = [off[1], off[0]]
        return affine_transform(image, matrix, offset, order=1, mode="nearest")
    height, width = image.shape[:2]
    matrix = np.hstack([inv, off[:, None]])
    flags = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
    channels = 1 if image.ndim == 2 else image.shape[2]
    planes = [image] if channels <= 4 else [image[..., k] for k in range(channels)]
    outs = [
        cv2.warpAffine(
            np.ascontiguousarray(p),
            matrix,
            (width, height),
            flags=flags,
            borderMode=cv2.BORDER_REPLICATE,
        )
        for p in planes
    ]
    out = outs[0] if channels <= 4 else np.stack(outs, axis=-1)
    return out.reshape(image.shape)


def rotation_flow(
    angle: float, centre: tuple[float, float], scale: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) of eq. (16) for a rotation by ``angle`` degrees (counter-clockwise in the paper's
    y-up frame) and a zoom by ``scale`` about ``centre`` = (x, y), paper coordinates.

    Examples
    --------
    >>> from motionfx.engine.affine import rotation_flow
    >>> A, b = rotation_flow(90.0, (0.0, 0.0))
    >>> A.round(12).tolist(), b.tolist()
    ([[-1.0, -1.0], [1.0, -1.0]], [0.0, 0.0])
    """
    t = math.radians(angle)
    m = scale * np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    c = np.asarray(centre, np.float64)
    return m - np.eye(2), c - m @ c
