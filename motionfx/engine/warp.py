"""The exact affine matching operator M_U of the paper's eq. (8).

    M_U[f](x) = f((x − u0) / (1 + u1))

applied separably along x (columns) and y (rows, in the paper's y-up frame), with linear
interpolation and a replicated border, as the paper's exact warps (Section 3, last remark).
"""

from __future__ import annotations

import cv2
import numpy as np

from .flow import Flow1D
from .imaging import check_image, row_flow

_FAR = 1e9


def warp_matrix(shape: tuple[int, ...], x: Flow1D | None, y: Flow1D | None) -> np.ndarray:
    """The 2×3 matrix taking output pixel (c, r) to its source (c', r') under eq. (8).

    c' = (c − u0)/(1 + u1) along x; along rows the same with the row flow of y
    (:func:`motionfx.engine.imaging.row_flow`). It is what ``cv2.warpAffine`` needs with
    ``WARP_INVERSE_MAP``.
    """
    height = shape[0]
    matrix = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    for axis, flow in ((0, x), (1, row_flow(y, height) if y is not None else None)):
        if flow is not None:
            scale = 1.0 / (1.0 + flow.u1)
            matrix[axis, axis] = scale
            # OpenCV's sampling breaks down for source coordinates beyond ~1e9 (NaN, or the
            # wrong border). Any offset past ±1e9 sends every pixel of an image under 1e8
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
    8-bit, 16-bit and float32 images go through ``cv2.warpAffine`` (``INTER_LINEAR``,
    ``BORDER_REPLICATE``) in their own dtype, which OpenCV 5 interpolates with exact weights
    (OpenCV 4 quantises them to 1/32 pixel). For 8 and 16 bits its fixed-point arithmetic
    rounds to within 0.53 of the exact value instead of 0.5 (measured at most 0.524 on random
    and binary-edge images: the nearest integer except within 0.03 of a tie), for a third of
    the cost of converting to float32 and back. OpenCV quantises float64 too, so float64
    images go through ``scipy.ndimage.affine_transform`` (order 1, ``mode='nearest'``: the
    same bilinear interpolation and replicated border, with exact weights).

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
    src = image
    if src.dtype == np.float64:
        # ndimage works in (row, column[, channel]) order: the 2×3 matrix's rows swapped
        scale = [matrix[1, 1], matrix[0, 0]] + [1.0] * (src.ndim - 2)
        offset = [matrix[1, 2], matrix[0, 2]] + [0.0] * (src.ndim - 2)
        from scipy.ndimage import affine_transform  # imported on first use: 0.1 s

        return affine_transform(src, scale, offset, order=1, mode="nearest")
    height, width = image.shape[:2]
    channels = 1 if image.ndim == 2 else image.shape[2]
    # warpAffine handles at most 4 channels at once; split wider stacks.
    if channels <= 4:
        out = _warp(src, matrix, width, height)
    else:
        out = np.stack(
            [_warp(src[..., k], matrix, width, height) for k in range(channels)], axis=-1
        )
    return out.reshape(image.shape)


def _warp(src: np.ndarray, matrix: np.ndarray, width: int, height: int) -> np.ndarray:
    return cv2.warpAffine(
        src,
        matrix,
        (width, height),
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_REPLICATE,
    )
