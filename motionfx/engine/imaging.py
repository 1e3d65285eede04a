"""Image conventions shared by every operator: dtypes in and out, and the paper's frame.

Images follow OpenCV: H×W (gray) or H×W×C (BGR, BGRA, ...) ndarrays of uint8, uint16,
float32 or float64. Operators compute in floating point and give back the input's dtype:
integers rounded and clipped to their range, floats unclipped.

The paper's frame (Section 4): origin at the bottom-left, x to the right, y up, pixel centres
at integer coordinates, so pixel (row r, column c) of an H-row image is (x, y) = (c, H − 1 − r).
A vertical flow V(y) = v0 + v2·y is therefore, on the row index, the flow
R(r) = −V(H − 1 − r) (:meth:`motionfx.engine.flow.Flow1D.reversed`).
"""

from __future__ import annotations

import math

import numpy as np

from .flow import Flow1D

SUPPORTED_DTYPES = (np.uint8, np.uint16, np.float32, np.float64)
_CV_DEPTH = {np.dtype(np.uint8): 0, np.dtype(np.uint16): 2}  # cv2.CV_8U, cv2.CV_16U


def check_image(image: np.ndarray, name: str = "image") -> np.ndarray:
    """Return ``image`` as an ndarray after checking its shape and dtype.

    Raises
    ------
    ValueError
        If it is not 2D or 3D, is empty, or has a dtype other than uint8, uint16, float32
        or float64.
    """
    image = np.asarray(image)
    if image.ndim not in (2, 3):
        raise ValueError(f"{name} must be H×W or H×W×C, got shape {image.shape}")
    if image.size == 0:
        raise ValueError(f"{name} is empty (shape {image.shape})")
    if image.dtype.type not in SUPPORTED_DTYPES:
        raise ValueError(
            f"{name} has dtype {image.dtype}; allowed: uint8, uint16, float32, float64"
        )
    return image


def work_dtype(dtype: np.dtype) -> np.dtype:
    """The floating type an operator computes in: float64 stays, everything else float32."""
    return np.dtype(np.float64) if np.dtype(dtype) == np.float64 else np.dtype(np.float32)


def to_float(image: np.ndarray) -> np.ndarray:
    """``image`` in its working float dtype (a copy only when the dtype changes)."""
    return np.asarray(image, dtype=work_dtype(image.dtype))


def restore_dtype(result: np.ndarray, dtype: np.dtype, *, overwrite: bool = False) -> np.ndarray:
    """Cast a float result back to ``dtype``: integers are rounded and clipped.

    With ``overwrite`` the rounding happens in ``result`` itself (a scratch array of the
    caller's), which saves two full-size temporaries.

    Raises
    ------
    ValueError
        If an integer dtype is asked for and ``result`` holds NaN: NaN has no integer value
        (the plain cast silently writes 0), and an operator that produced one has a bug that
        must show rather than become black pixels.
    """
    dtype = np.dtype(dtype)
    if dtype.kind in "ui":
        if dtype in _CV_DEPTH and result.size:
            return _saturate(result, dtype)
        info = np.iinfo(dtype)
        work = np.rint(result, out=result if overwrite else None)
        try:
            with np.errstate(invalid="raise"):  # NumPy flags a NaN cast: no extra pass
                return np.clip(work, info.min, info.max, out=work).astype(dtype)
        except FloatingPointError:
            raise _nan_error(dtype) from None
    return result.astype(dtype, copy=False)


def _nan_error(dtype: np.dtype) -> ValueError:
    return ValueError(f"the result has NaN values; cannot cast it to {dtype}")


def _saturate(result: np.ndarray, dtype: np.dtype) -> np.ndarray:
    """round-half-even and clip in one multithreaded OpenCV pass (``saturate_cast``, which
    rounds like ``np.rint``), instead of NumPy's three. OpenCV turns NaN into 0, so a sum
    (a read-only pass, and the cheapest one OpenCV has) looks for one first."""
    import cv2

    flat = np.ascontiguousarray(result).reshape(result.shape[0] if result.ndim > 1 else 1, -1)
    if not math.isfinite(sum(cv2.sumElems(flat))) and np.isnan(flat).any():  # ±inf just clip
        raise _nan_error(dtype)
    return cv2.add(flat, 0.0, dtype=_CV_DEPTH[dtype]).reshape(result.shape)


def full_scale(dtype: np.dtype) -> float:
    """White, or full alpha coverage, in ``dtype``: the integer maximum (255, 65535), and 255.0
    for floats, which are on the 0..255 scale that :func:`to_float` gives 8-bit images (the
    video writers read floats the same way)."""
    dtype = np.dtype(dtype)
    return float(np.iinfo(dtype).max) if dtype.kind in "ui" else 255.0


def row_flow(y: Flow1D, height: int) -> Flow1D:
    """The paper's vertical flow V(y) (y up) expressed on row indices r = H − 1 − y."""
    return y.reversed(height)
