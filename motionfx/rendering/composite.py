"""Compositing a filtered frame over another through a region's mask, as pure functions.

Where the mask is 0 the base is copied (bit-identical, whatever the dtype), where it is 1 the
filtered frame is copied, and in between (a region's feather) the two are blended in floating
point and rounded back to the dtype. Images with four channels (BGRA) are blended with
premultiplied alpha, so that a transparent pixel's colour does not bleed into the blend.
"""

from __future__ import annotations

import numpy as np

from ..engine.imaging import full_scale, to_float


def composite(base: np.ndarray, over: np.ndarray, mask: np.ndarray | None) -> np.ndarray:
    """``over`` composited on ``base`` through ``mask``: a new array of their dtype.

    Parameters
    ----------
    base, over : ndarray
        H×W or H×W×C images of the same shape and dtype.
    mask : ndarray or None
        H×W weights of ``over`` in [0, 1]; None: ``over`` everywhere (returned as is).

    Returns
    -------
    ndarray
        ``base`` where mask = 0, ``over`` where mask = 1 (both copied exactly), and
        ``base·(1 − m) + over·m`` elsewhere, on premultiplied colour for BGRA (the colour
        divided back by the blended alpha; transparent black below one 8-bit level).

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx.rendering.composite import composite
    >>> base, over = np.zeros((1, 3), np.uint8), np.full((1, 3), 200, np.uint8)
    >>> composite(base, over, np.array([[0.0, 0.5, 1.0]], np.float32))
    array([[  0, 100, 200]], dtype=uint8)
    """
    if mask is None:
        return over
    if base.shape != over.shape or base.dtype != over.dtype:
        raise ValueError(
            f"cannot composite {over.shape} {over.dtype} over {base.shape} {base.dtype}"
        )
    if mask.shape != base.shape[:2]:
        raise ValueError(f"mask of shape {mask.shape} for an image of shape {base.shape}")
    if base.ndim == 2 or base.shape[2] != 4:
        # every pixel blended, then picked: the same operations on the same values as the
        # partial pixels below, without gathering and scattering them (1.5x faster on a box),
        # in one float buffer, the weights given per channel (NumPy's broadcasting of an
        # H×W×1 weight was most of the time: a 1 % box at 1080p now takes 0.55–0.64× as long)
        b = to_float(base)
        m = mask.astype(b.dtype, copy=False)
        if base.ndim == 3:
            m = np.repeat(m[..., None], base.shape[2], axis=2)
        with np.errstate(invalid="ignore", over="ignore"):  # an inf where the mask is 0
            mixed = np.subtract(to_float(over), b)
            np.multiply(mixed, m, out=mixed)
            np.add(mixed, b, out=mixed)  # b + (o − b)·m, as in the partial pixels below
            out = _cast(mixed, base.dtype, overwrite=True)
        np.copyto(out, over, where=m >= 1.0)
        np.copyto(out, base, where=~(m > 0.0))
        return out
    out = base.copy()
    full = mask >= 1.0
    out[full] = over[full]
    part = (mask > 0.0) & ~full
    if not part.any():
        return out
    picked = base[part].shape  # (N,) for gray, (N, C)
    b = to_float(base[part]).reshape(picked[0], -1)
    o = to_float(over[part]).reshape(b.shape)
    w = mask[part].astype(b.dtype)[:, None]
    if b.shape[1] == 4:
        scale = full_scale(base.dtype)
        ab, ao = b[:, 3:4] / scale, o[:, 3:4] / scale
        alpha = ab * (1.0 - w) + ao * w
        colour = b[:, :3] * ab * (1.0 - w) + o[:, :3] * ao * w
        visible = alpha >= 1.0 / 255.0
        colour = np.where(visible, np.clip(colour / np.where(visible, alpha, 1.0), 0.0, scale), 0.0)
        mixed = np.concatenate([colour, alpha * scale], axis=-1)
    else:
        mixed = b + (o - b) * w
    out[part] = _cast(mixed, base.dtype).reshape(picked)
    return out


def _cast(values: np.ndarray, dtype: np.dtype, overwrite: bool = False) -> np.ndarray:
    """Floats back to ``dtype``: integers rounded half to even and clipped to their range, as
    :func:`motionfx.engine.imaging.restore_dtype` does (done here with NumPy: the blended pixels are
    a flat list, of any length, which OpenCV would take for a scalar when it has 4 or fewer).
    ``overwrite``: round in ``values`` itself, a buffer of the caller's."""
    dtype = np.dtype(dtype)
    if dtype.kind in "ui":
        info = np.iinfo(dtype)
        if overwrite:
            np.rint(values, out=values)
            return np.clip(values, info.min, info.max, out=values).astype(dtype)
        return np.clip(np.rint(values), info.min, info.max).astype(dtype)
    return values.astype(dtype)
