"""Motion as a data augmentation: the Green's filter with a random zoom or translation.

:func:`green_motion` is the pure function: an image filtered by the separable Green's filter
(:func:`motionfx.engine.green.green_filter`, eq. 22) for the affine flow of a zoom about a fixed
point
plus a translation, U(x) = s·(x − cx) + dx across and the same slope down (in the paper's
y-up frame). ``GreenMotion`` is an albumentations image-only transform that draws the slope,
the translation and, optionally, the fixed point from ranges for each image, through
albumentations' own random generator (so ``A.Compose(..., seed=...)`` makes it repeatable).

albumentations is an optional extra (``pip install 'motionfx[augment]'``, see the README for
its OpenCV package): this module imports without it, and ``GreenMotion`` is then an
ImportError that says so.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from ..engine.flow import U1_MAX, U1_MIN, U1_RANGE_TEXT, Flow1D
from ..engine.green import green_filter

#: What to install when albumentations is missing.
EXTRA_HINT = (
    "motionfx.workflows.augment.GreenMotion needs albumentations: pip install 'motionfx[augment]'"
)


def motion_flows(
    shape: tuple[int, ...],
    slope: float,
    shift: tuple[float, float] = (0.0, 0.0),
    centre: tuple[float, float] | None = None,
) -> tuple[Flow1D, Flow1D]:
    """The horizontal and vertical flows of a zoom of ``slope`` about ``centre`` plus a
    translation ``shift``, for an image of ``shape`` (H, W, ...).

    Parameters
    ----------
    shape : tuple of int
        The image's shape; H and W come first.
    slope : float
        u1 = v2, the zoom's flow gradient (pixels per frame per pixel): > 0 zooms in (content
        moves away from the centre), < 0 out; in (2 − 2√2, 2).
    shift : (dx, dy), optional
        Translation in pixels per frame: dx to the right, dy *down* the image (rows).
    centre : (cx, cy), optional
        The fixed point of the zoom in pixels (column, row); default the image's centre.

    Returns
    -------
    (Flow1D, Flow1D)
        ``x`` along columns, ``y`` in the paper's y-up frame (as
        :func:`~motionfx.engine.green.green_filter` takes them).

    Examples
    --------
    >>> x, y = motion_flows((101, 201), 0.05)              # a zoom about the centre
    >>> x(100.0), y(50.0)                                   # the centre does not move
    (0.0, 0.0)
    >>> x, y = motion_flows((101, 201), 0.0, shift=(3, 2))  # 3 px right, 2 px down
    >>> x, y
    (Flow1D(u0=3.0, u1=0.0), Flow1D(u0=-2.0, u1=0.0))
    """
    h, w = shape[0], shape[1]
    cx, cy = ((w - 1) / 2.0, (h - 1) / 2.0) if centre is None else centre
    dx, dy = shift
    yc = (h - 1) - cy  # the fixed point's row in the paper's y-up frame
    return Flow1D(dx - slope * cx, slope), Flow1D(-dy - slope * yc, slope)


def green_motion(
    image: np.ndarray,
    slope: float,
    shift: tuple[float, float] = (0.0, 0.0),
    centre: tuple[float, float] | None = None,
) -> np.ndarray:
    """``image`` blurred by the Green's filter of the motion of :func:`motion_flows`.

    Same shape and dtype as ``image`` (uint8, uint16, float32 or float64; gray, H×W×1 or any
    channel count).

    Examples
    --------
    >>> import numpy as np
    >>> img = np.zeros((9, 9), np.uint8)
    >>> img[4, 4] = 255
    >>> out = green_motion(img, 0.0, shift=(2.0, 0.0))       # 2 px per frame to the right
    >>> out.dtype, out.shape, int(out[4, :4].sum()) < int(out[4, 5:].sum())
    (dtype('uint8'), (9, 9), True)
    """
    x, y = motion_flows(image.shape, slope, shift, centre)
    if image.ndim == 3 and image.shape[2] == 1:
        return green_filter(image[..., 0], x, y)[..., None]
    return green_filter(image, x, y)


def _range(value: Any, name: str) -> tuple[float, float]:
    """(lo, hi) from a pair or a single number (± it), finite, lo ≤ hi."""
    if isinstance(value, (int, float)):
        value = (-abs(value), abs(value))
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or a (low, high) pair, got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ValueError(
            f"{name} must be a finite (low, high) pair with low <= high, got {value!r}"
        )
    return lo, hi


# albumentations asks PyPI for a newer version of itself when it is imported, and warns on
# stderr when it cannot; a library imported by motionfx does not go on the network unasked.
os.environ.setdefault("NO_ALBUMENTATIONS_UPDATE", "1")

try:
    import albumentations as _albumentations
except ImportError:  # the optional extra is not installed
    _albumentations = None


if _albumentations is not None:

    class GreenMotion(_albumentations.ImageOnlyTransform):
        """Random motion blur through the Green's filter: a zoom and/or a translation.

        For each image, a slope s is drawn uniformly from ``zoom``, a shift (dx, dy) from
        ``translate`` and, if ``centre`` is given, the fixed point (as fractions of the width
        and height) from its ranges; the image is then :func:`green_motion` of them.

        Parameters
        ----------
        zoom : (float, float) or float, optional
            Range of the slope u1 = v2 (> 0 zooms in); a number z means (−z, z). Within
            (2 − 2√2, 2). Default (−0.05, 0.05).
        translate : ((float, float), (float, float)), optional
            Ranges of dx (right) and dy (down), pixels per frame. Default no translation.
        centre : ((float, float), (float, float)), optional
            Ranges of the fixed point's column and row as fractions of W − 1 and H − 1;
            default the image's centre.
        p : float, optional
            Probability of applying the transform.

        Examples
        --------
        >>> import albumentations as A
        >>> import numpy as np
        >>> from motionfx.workflows.augment import GreenMotion
        >>> pipeline = A.Compose([A.HorizontalFlip(p=0.5), GreenMotion(zoom=0.05, p=1.0)],
        ...                      seed=7)
        >>> image = np.random.default_rng(0).integers(0, 256, (32, 48, 3), dtype=np.uint8)
        >>> out = pipeline(image=image)["image"]
        >>> out.shape, out.dtype, bool((out != image).any())
        ((32, 48, 3), dtype('uint8'), True)
        """

        def __init__(
            self,
            zoom: tuple[float, float] | float = (-0.05, 0.05),
            translate: tuple[tuple[float, float], tuple[float, float]] = ((0, 0), (0, 0)),
            centre: tuple[tuple[float, float], tuple[float, float]] | None = None,
            p: float = 0.5,
        ) -> None:
            super().__init__(p=p)
            self.zoom = _range(zoom, "zoom")
            if not (U1_MIN < self.zoom[0] and self.zoom[1] < U1_MAX):
                raise ValueError(f"zoom {self.zoom} must lie within u1's range {U1_RANGE_TEXT}")
            try:
                tx, ty = translate
            except (TypeError, ValueError):
                raise ValueError(
                    f"translate must be ((dx low, dx high), (dy low, dy high)), got {translate!r}"
                ) from None
            self.translate = (_range(tx, "translate dx"), _range(ty, "translate dy"))
            self.centre = None
            if centre is not None:
                try:
                    cx, cy = centre
                except (TypeError, ValueError):
                    raise ValueError(
                        f"centre must be ((x low, x high), (y low, y high)), got {centre!r}"
                    ) from None
                self.centre = (_range(cx, "centre x"), _range(cy, "centre y"))

        def get_params_dependent_on_data(
            self, params: dict[str, Any], data: dict[str, Any]
        ) -> dict[str, Any]:
            """Draw the slope, the shift and the fixed point (pixels) for this image."""
            h, w = params["shape"][:2]
            rand = self.py_random
            slope = rand.uniform(*self.zoom)
            shift = (rand.uniform(*self.translate[0]), rand.uniform(*self.translate[1]))
            centre = None
            if self.centre is not None:
                centre = (
                    rand.uniform(*self.centre[0]) * (w - 1),
                    rand.uniform(*self.centre[1]) * (h - 1),
                )
            return {"slope": slope, "shift": shift, "centre": centre}

        def apply(
            self,
            img: np.ndarray,
            slope: float = 0.0,
            shift: tuple[float, float] = (0.0, 0.0),
            centre: tuple[float, float] | None = None,
            **params: Any,
        ) -> np.ndarray:
            """:func:`green_motion` of ``img`` with the drawn parameters."""
            return green_motion(img, slope, shift, centre)

        def get_transform_init_args_names(self) -> tuple[str, ...]:
            return ("zoom", "translate", "centre")

else:

    def __getattr__(name: str) -> Any:
        if name == "GreenMotion":
            raise ImportError(EXTRA_HINT)
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
