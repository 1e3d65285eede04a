"""A view of a full-resolution source, sampled without aliasing when it shrinks.

:class:`Viewport` holds the source and its Gaussian pyramid (``cv2.pyrDown``, built once, lazily
per level) and renders any affine map of it (:mod:`motionfx.engine.camera`: source pixels to
output pixels, y down) at the output size: per frame it picks the pyramid level whose scale is
just above the output's (the map shrinks it by r in (1/2, 1]), blurs the part of that level the
frame reads with a Gaussian of σ = 0.8·√(1/r² − 1) level pixels (the blur that takes the
level's resolution to the output's, :data:`PREFILTER`), and samples it bilinearly. A map that
enlarges reads the source itself with no blur, so zooming into a large photo shows its own detail.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from .imaging import check_image

#: Gaussian prefilter of a shrinking warp: σ = PREFILTER · √(1/r² − 1) pixels of the level read,
#: r in (1/2, 1] the level-to-output scale. 0.8 takes a 0.75 cycles/px pattern (0.3 cycles/px
#: shrunk to 0.4×) down to 1/10 or less of what the plain warp aliases it to (tests/test_camera.py);
#: the price is softness: a 0.25 cycles/px (half Nyquist) output pattern keeps 0.56 of its
#: amplitude through pyramid, blur and bilinear sampling at 0.4× (0.89 at 0.125 cycles/px).
PREFILTER = 0.8


def _scales(matrix: np.ndarray) -> tuple[float, float]:
    """The scale of a map along x and y of the output (singular values, largest first for a
    rotation; per axis for a separable map)."""
    lin = np.asarray(matrix, float)[:2, :2]
    if lin[0, 1] == 0.0 and lin[1, 0] == 0.0:
        return abs(lin[0, 0]), abs(lin[1, 1])
    values = np.linalg.svd(lin, compute_uv=False)
    return float(values[1]), float(values[1])


class Viewport:
    """A source image and its pyramid, sampled by affine maps (:meth:`render`).

    Parameters
    ----------
    source : ndarray
        H×W or H×W×C, uint8, uint16, float32 or float64 (OpenCV's conventions).

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx.engine.camera import view_matrix
    >>> from motionfx.engine.sampling import Viewport
    >>> photo = np.random.default_rng(0).integers(0, 256, (300, 400, 3), np.uint8)
    >>> view = Viewport(photo)
    >>> frame = view.render(view_matrix(1.0, (0.5, 0.5), (400, 300), (160, 90)), (160, 90))
    >>> frame.shape, frame.dtype
    ((90, 160, 3), dtype('uint8'))
    """

    def __init__(self, source: np.ndarray) -> None:
        self.source = check_image(source, "source")
        self._levels: list[np.ndarray] = [self.source]

    @property
    def size(self) -> tuple[int, int]:
        """(W, H) of the source."""
        return self.source.shape[1], self.source.shape[0]

    def level(self, index: int) -> np.ndarray:
        """Pyramid level ``index`` (0 is the source; each next one half as large), built on
        first use and kept."""
        while len(self._levels) <= index:
            last = self._levels[-1]
            self._levels.append(cv2.pyrDown(last))
        return self._levels[index]

    def _pick(self, matrix: np.ndarray) -> int:
        shrink = min(_scales(matrix))
        if shrink >= 1.0 or shrink <= 0.0:
            return 0
        index = max(0, math.floor(math.log2(1.0 / shrink)))
        # stop at a level of at least 8 pixels a side
        while index and min(self.source.shape[:2]) / 2**index < 8:
            index -= 1
        return index

    def render(
        self,
        matrix: np.ndarray,
        size: tuple[int, int],
        *,
        border: str = "replicate",
    ) -> np.ndarray:
        """The source through ``matrix`` (3×3, source pixels to output pixels) at ``size`` (W, H).

        ``border`` is what shows where the view leaves the source: ``replicate`` (the edge
        pixels, as the exact warp of eq. 8) or ``constant`` (black, transparent with alpha).
        Same dtype and channels as the source.
        """
        matrix = np.asarray(matrix, float)
        index = self._pick(matrix)
        image = self.level(index)
        f = float(2**index)
        # level-index pixel centres to source pixel centres: x0 = f·(xL + 1/2) − 1/2
        to_source = np.array([[f, 0.0, 0.5 * f - 0.5], [0.0, f, 0.5 * f - 0.5], [0, 0, 1.0]])
        full = matrix @ to_source  # level -> output
        rx, ry = _scales(full)
        sigmas = [PREFILTER * math.sqrt(1.0 / r**2 - 1.0) if r < 1.0 else 0.0 for r in (rx, ry)]
        inverse = np.linalg.inv(full)  # output -> level
        width, height = size
        if max(sigmas) > 0.05:
            image, offset = self._blurred_crop(image, inverse, size, sigmas)
            inverse = np.array([[1, 0, -offset[0]], [0, 1, -offset[1]], [0, 0, 1.0]]) @ inverse
        mode = cv2.BORDER_REPLICATE if border == "replicate" else cv2.BORDER_CONSTANT
        return _warp(image, inverse[:2], width, height, mode)

    @staticmethod
    def _blurred_crop(image, inverse, size, sigmas):
        """The part of ``image`` the output reads (plus the blur's reach), blurred."""
        width, height = size
        corners = np.array([[-1, -1, 1], [width, -1, 1], [-1, height, 1], [width, height, 1.0]])
        pts = (inverse @ corners.T)[:2]
        pad = 3 * max(sigmas) + 2
        h, w = image.shape[:2]
        x0 = int(np.clip(math.floor(pts[0].min() - pad), 0, w - 1))
        x1 = int(np.clip(math.ceil(pts[0].max() + pad), x0 + 1, w))
        y0 = int(np.clip(math.floor(pts[1].min() - pad), 0, h - 1))
        y1 = int(np.clip(math.ceil(pts[1].max() + pad), y0 + 1, h))
        crop = image[y0:y1, x0:x1]
        sx, sy = (max(s, 1e-3) for s in sigmas)
        blurred = cv2.GaussianBlur(
            crop, (0, 0), sigmaX=sx, sigmaY=sy, borderType=cv2.BORDER_REPLICATE
        )
        return blurred.reshape(crop.shape), (x0, y0)


def _warp(src: np.ndarray, inverse: np.ndarray, width: int, height: int, mode: int):
    channels = 1 if src.ndim == 2 else src.shape[2]

    def one(img):
        return cv2.warpAffine(
            img,
            inverse,
            (width, height),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=mode,
            borderValue=0,
        )

    if src.dtype == np.float64 or channels > 4:
        work = src.astype(np.float32) if src.dtype == np.float64 else src
        if channels > 4:
            out = np.stack([one(work[..., k]) for k in range(channels)], axis=-1)
        else:
            out = one(work)
        out = out.astype(src.dtype, copy=False)
    else:
        out = one(src)
    shape = (height, width) + src.shape[2:]
    return out.reshape(shape)
