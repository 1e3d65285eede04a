"""Camera moves as affine maps: views of a source, their composition, a frame's step, the
shutter interval and the paper's flow parameters of a map.

Every map here is a 3×3 homogeneous matrix ``M`` taking a point of one image to a point of
another, in *image* coordinates: x to the right, y **down**, pixel centres on integers (pixel
(row r, column c) is the point (c, r)). Maps compose by matrix product (``B @ A`` is A then B),
so a view that rotates (``rotate``) is a general 2D affine map: nothing below assumes a
diagonal linear part except :func:`to_flows` and :func:`fixed_point`, which say so;
:func:`to_affine` gives the paper's general flow (eq. 16) of any map.

The camera of a frame is a *view* (:func:`view_matrix`): a zoom factor and the source point
at the centre of the output, given in editor coordinates (top-left corner of the image at
(0, 0), the image covering [0, W] × [0, H]; the pixel centre of column c is c + 0.5), framed by
``fit`` as CSS ``object-fit`` does. The *step* of frame k is D_k = A_k · A_(k−1)⁻¹, the map from
where the content stood at frame k − 1 to where it stands at frame k; during the exposure of
frame k the content moves by the fraction ``shutter`` of that step, centred on the frame's
own position (:func:`shutter_maps`; docs/operator.md, section 7).

Examples
--------
>>> import numpy as np
>>> from motionfx.engine.camera import view_matrix, to_flows
>>> A = view_matrix(1.25, (0.5, 0.5), (400, 300), (400, 300))   # 1.25x on the centre
>>> x, y = to_flows(A, height=300)       # the paper's flows of that map (y up)
>>> round(x.u1, 6), round(x.fixed_point, 6), round(y.fixed_point, 6)
(0.25, 199.5, 149.5)
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from .flow import Flow1D

if TYPE_CHECKING:  # NumPy is imported where it is used: `motionfx --version` needs none of it
    import numpy as np

FITS = ("cover", "contain", "stretch")


def affine(sx: float, sy: float, tx: float, ty: float) -> np.ndarray:
    """The 3×3 map (x, y) -> (sx·x + tx, sy·y + ty)."""
    import numpy as np

    return np.array([[sx, 0.0, tx], [0.0, sy, ty], [0.0, 0.0, 1.0]])


def fit_scales(
    source_size: tuple[int, int], output_size: tuple[int, int], fit: str = "cover"
) -> tuple[float, float]:
    """Output pixels per source pixel (x, y) of the view at zoom 1, as CSS ``object-fit``.

    ``cover`` fills the output and crops the source to its aspect, ``contain`` shows the whole
    source (bars where it does not reach), ``stretch`` (CSS ``fill``) scales each axis on its
    own.

    Examples
    --------
    >>> fit_scales((4000, 3000), (1920, 1080))              # a 4:3 photo in 16:9: crop
    (0.48, 0.48)
    >>> fit_scales((4000, 3000), (1920, 1080), "contain")
    (0.36, 0.36)
    """
    (ws, hs), (w, h) = source_size, output_size
    if fit == "stretch":
        return w / ws, h / hs
    if fit == "cover":
        s = max(w / ws, h / hs)
    elif fit == "contain":
        s = min(w / ws, h / hs)
    else:
        raise ValueError(f"fit {fit!r} is not one of {', '.join(FITS)}")
    return s, s


def view_matrix(
    zoom: float,
    center: tuple[float, float],
    source_size: tuple[int, int],
    output_size: tuple[int, int],
    fit: str = "cover",
    rotate: float = 0.0,
) -> np.ndarray:
    """The map from source pixels to output pixels of a camera view.

    Parameters
    ----------
    zoom : float
        Magnification over the fitted view (1: the source framed by ``fit``), > 0.
    center : (float, float)
        The source point shown at the centre of the output, as fractions of the source's
        width and height (editor coordinates: (0, 0) the top-left corner, (1, 1) the
        bottom-right one, y down).
    source_size, output_size : (int, int)
        (W, H) of the source and of the output.
    fit : {'cover', 'contain', 'stretch'}
    rotate : float
        How far the picture is turned about the output's centre, in degrees, counter-clockwise
        on the screen (the paper's positive angle, y up; the camera rolls the other way).

    Returns
    -------
    ndarray
        3×3: output pixel centre X = W/2 − 1/2 + s·(x + 1/2 − cx·Ws), s = fit scale × zoom,
        and the same along y; with ``rotate`` = φ, [X, Y] = c + R(φ)·S·([x, y] + 1/2 − C)
        with R(φ) = [[cos φ, sin φ], [−sin φ, cos φ]] (y down), S the two scales, c the
        output's centre and C the source point.

    Examples
    --------
    >>> view_matrix(2.0, (0.25, 0.5), (100, 100), (100, 100)) @ [24.5, 49.5, 1]
    array([49.5, 49.5,  1. ])
    >>> m = view_matrix(1.0, (0.5, 0.5), (100, 100), (100, 100), rotate=90.0)
    >>> (m @ [59.5, 49.5, 1]).round(9)       # 10 px right of the centre goes 10 px up
    array([49.5, 39.5,  1. ])
    """
    if not (zoom > 0 and math.isfinite(zoom)):
        raise ValueError(f"zoom must be a positive number, got {zoom}")
    if not math.isfinite(rotate):
        raise ValueError(f"rotate must be a finite angle in degrees, got {rotate}")
    bx, by = fit_scales(source_size, output_size, fit)
    (ws, hs), (w, h) = source_size, output_size
    sx, sy = bx * zoom, by * zoom
    cx, cy = center[0] * ws, center[1] * hs
    if rotate == 0.0:  # exactly the separable view (bit for bit what it was before rotation)
        return affine(sx, sy, w / 2 - 0.5 + sx * (0.5 - cx), h / 2 - 0.5 + sy * (0.5 - cy))
    import numpy as np

    t = math.radians(rotate)
    c, s = math.cos(t), math.sin(t)
    lin = np.array([[c, s], [-s, c]]) @ np.diag([sx, sy])
    out = np.eye(3)
    out[:2, :2] = lin
    out[:2, 2] = np.array([w / 2 - 0.5, h / 2 - 0.5]) - lin @ np.array([cx - 0.5, cy - 0.5])
    return out


def flows_matrix(x: Flow1D | None, y: Flow1D | None, height: int) -> np.ndarray:
    """The map of the paper's flows (eq. 8) in image coordinates: column c -> (1 + u1)·c + u0,
    and the y-up flow (v0, v2) on rows r = H − 1 − y."""
    x = x or Flow1D(0.0)
    rows = (y or Flow1D(0.0)).reversed(height)
    return affine(1.0 + x.u1, 1.0 + rows.u1, x.u0, rows.u0)


def is_separable(matrix: np.ndarray, tol: float = 1e-12) -> bool:
    """Whether the map has no rotation or shear (a diagonal linear part)."""
    import numpy as np

    m = np.asarray(matrix, float)
    scale = max(abs(m[0, 0]), abs(m[1, 1]), 1.0)
    return abs(m[0, 1]) <= tol * scale and abs(m[1, 0]) <= tol * scale


def to_flows(matrix: np.ndarray, height: int) -> tuple[Flow1D, Flow1D]:
    """The paper's flows (U along x, V along y up) of a separable map of an H-row image.

    Inverse of :func:`flows_matrix`: u1 = sx − 1, u0 = tx; v2 = sy − 1 and v0 from the row
    offset on the reversed axis.

    Raises
    ------
    ValueError
        If the map rotates or shears (the separable filter of eq. 22 cannot express it), or a
        slope is outside the range of eq. (9).
    """
    import numpy as np

    m = np.asarray(matrix, float)
    if not is_separable(m):
        raise ValueError("the map rotates or shears: the separable flows cannot express it")
    x = Flow1D(m[0, 2] + 0.0, m[0, 0] - 1.0 + 0.0)
    rows = Flow1D(m[1, 2] + 0.0, m[1, 1] - 1.0 + 0.0)
    return x, rows.reversed(height)


def to_affine(matrix: np.ndarray, height: int) -> tuple[np.ndarray, np.ndarray]:
    """The paper's general flow (A, b) of eq. (16) (x right, y up from the bottom row of an
    H-row image) of a map in image coordinates: the inverse of
    :func:`motionfx.engine.affine.image_affine`, what
    :func:`motionfx.engine.affine.affine_green_filter` takes.

    Examples
    --------
    >>> import numpy as np
    >>> A, b = to_affine(view_matrix(1.0, (0.5, 0.5), (101, 101), (101, 101), rotate=10.0), 101)
    >>> bool(np.allclose(A + np.eye(2), [[np.cos(np.radians(10)), -np.sin(np.radians(10))],
    ...                                  [np.sin(np.radians(10)), np.cos(np.radians(10))]]))
    True
    """
    import numpy as np

    m = np.asarray(matrix, float)
    top = height - 1.0
    lin = np.array([[m[0, 0], -m[0, 1]], [-m[1, 0], m[1, 1]]])  # the y-up linear part
    b = np.array([m[0, 2] - lin[0, 1] * top, top * (1.0 - lin[1, 1]) - m[1, 2]])
    return lin - np.eye(2), b


def rotation_of(matrix: np.ndarray) -> float:
    """The angle (degrees, counter-clockwise on the screen) a map turns the picture by: that of
    the rotation in its polar decomposition (exact for a rotation times a scale)."""
    import numpy as np

    lin = np.asarray(matrix, float)[:2, :2]
    return math.degrees(math.atan2(lin[0, 1] - lin[1, 0], lin[0, 0] + lin[1, 1]))


def fixed_point(matrix: np.ndarray) -> tuple[float | None, float | None]:
    """The point each axis of a separable map leaves in place (None along an axis that only
    translates or does not move): the fixed point x_U = −u0/u1 of the paper, per axis."""
    import numpy as np

    m = np.asarray(matrix, float)
    out: list[float | None] = []
    for axis in (0, 1):
        slope = m[axis, axis] - 1.0
        out.append(None if slope == 0.0 else -m[axis, 2] / slope)
    return out[0], out[1]


def power(matrix: np.ndarray, s: float) -> np.ndarray:
    """The map applied a fraction ``s`` of the way: M^s, with M^0 the identity and M^1 = M.

    For a separable map it is exact per axis: a scale a about its fixed point p becomes
    a^s about the same point, a translation b becomes s·b. Other maps (rotation) go through
    the matrix logarithm, M^s = exp(s·log M).

    Examples
    --------
    >>> import numpy as np
    >>> M = affine(1.21, 1.0, -12.1, 3.0)
    >>> np.allclose(power(power(M, 0.5), 2.0), M)
    True
    """
    import numpy as np

    m = np.asarray(matrix, float)
    if is_separable(m):
        out = np.eye(3)
        for axis in (0, 1):
            a, b = m[axis, axis], m[axis, 2]
            if a <= 0:
                raise ValueError(f"a scale of {a:g} flips the image: no fraction of it is a move")
            if abs(a - 1.0) < 1e-12:
                out[axis, 2] = s * b
            else:
                p = b / (1.0 - a)  # the fixed point
                out[axis, axis] = a**s
                out[axis, 2] = p * (1.0 - a**s)
        return out
    from scipy.linalg import expm, logm

    return np.real(expm(s * logm(m)))


def step_matrix(previous: np.ndarray, current: np.ndarray) -> np.ndarray:
    """D_k = A_k · A_(k−1)⁻¹: from where content stood at the previous frame to where it
    stands now, in output coordinates."""
    import numpy as np

    return np.asarray(current, float) @ np.linalg.inv(np.asarray(previous, float))


def shutter_maps(
    previous: np.ndarray, current: np.ndarray, shutter: float
) -> tuple[np.ndarray, np.ndarray]:
    """Where the content stands when the shutter of frame k opens, and the map the Green's
    filter is given to carry it to the frame's own position.

    The shutter is open for the fraction ``shutter`` of a frame interval, centred on the
    frame's time (the frame shows where the schedule puts it): it opens half of that earlier,
    at open = D_k^(−shutter/2)·A_k, with D_k the step from the previous frame. The Green's
    operator of eq. (9) moves content by its whole flow (it matches M_U to second order) and
    spreads it along the way, over about twice that distance; given the flow of
    move = D_k^(shutter/2) it carries the opening view to A_k = move·open, blurred over the
    path of the whole exposure (docs/camera.md measures this against the time integral).

    Returns
    -------
    (open, move) : ndarray, ndarray
        ``open`` maps source to output at the opening; ``move`` maps the opened frame's
        coordinates to the frame's own, the flow the filter is given.

    Examples
    --------
    >>> A0, A1 = affine(1.0, 1.0, 0, 0), affine(1.0, 1.0, 10, 0)   # a 10 px pan
    >>> opened, move = shutter_maps(A0, A1, 0.5)
    >>> float(opened[0, 2]), float(move[0, 2])   # opened 2.5 px back, carried 2.5 px
    (7.5, 2.5)
    """
    import numpy as np

    move = power(step_matrix(previous, current), shutter / 2.0)
    return np.linalg.inv(move) @ np.asarray(current, float), move


def interpolate_view(
    a: tuple[float, tuple[float, float], float],
    b: tuple[float, tuple[float, float], float],
    t: float,
) -> tuple[float, tuple[float, float], float]:
    """The view (zoom, centre, rotate) a fraction ``t`` (already eased) of the way from a to
    b: the zoom geometrically (equal ratios in equal times, a steady dolly), the centre and
    the angle linearly.

    Examples
    --------
    >>> interpolate_view((1.0, (0.5, 0.5), 0.0), (4.0, (0.75, 0.5), 6.0), 0.5)
    (2.0, (0.625, 0.5), 3.0)
    """
    za, ca, ra = a
    zb, cb, rb = b
    zoom = za * (zb / za) ** t
    return zoom, (ca[0] + t * (cb[0] - ca[0]), ca[1] + t * (cb[1] - ca[1])), ra + t * (rb - ra)
