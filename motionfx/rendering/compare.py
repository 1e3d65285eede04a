"""Side-by-side comparison of methods: a labelled grid per frame, and the paper's Fig. 8 still.

The caller passes ``(name, image)`` tiles, the input first by convention (:func:`method_tiles`
builds that list for one schedule frame). Tiles must share size and dtype; gray tiles are
repeated to BGR. Everything drawn — separators, label boxes, empty cells — uses the tiles'
dtype: black is 0, white is the dtype's maximum (255, 65535) or 255.0 for floats (the
project's float scale, :func:`motionfx.engine.imaging.full_scale`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import cv2
import numpy as np

from ..engine.flow import Flow1D
from ..engine.imaging import check_image, full_scale
from ..engine.options import METHODS
from ..errors import MotionfxError

FONT = cv2.FONT_HERSHEY_SIMPLEX
Tile = tuple[str, np.ndarray]


white_value = full_scale  # the dtype's white (255 for floats, the project's float scale)


def grid_shape(n: int, columns: int | None = None) -> tuple[int, int]:
    """(rows, columns) of the grid of ``n`` tiles.

    Default: one row up to 4 tiles; beyond, ceil(√n) columns (as square as possible: 5–9
    tiles in 3 columns, 10–16 in 4). ``columns`` larger than ``n`` is reduced to ``n``.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"the grid needs at least one tile, got {n!r}")
    if columns is None:
        columns = n if n <= 4 else math.ceil(math.sqrt(n))
    elif isinstance(columns, bool) or not isinstance(columns, (int, np.integer)) or columns < 1:
        raise ValueError(f"columns must be an integer >= 1, got {columns!r}")
    columns = min(int(columns), int(n))
    return math.ceil(n / columns), columns


def separator_width(tile_shape: tuple[int, ...]) -> int:
    """Width in pixels of the white lines between tiles: max(2, min(H, W) // 100)."""
    return max(2, min(tile_shape[:2]) // 100)


def _label_layout(tile_shape: tuple[int, ...], text: str) -> tuple[float, int, int, int, int, int]:
    """Font scale, thickness, padding, text width, text height and baseline for ``text``."""
    height, width = tile_shape[:2]
    # Text about 1/12 of the tile (11 px on a 128×128 tile), never below 8 px.
    pixel_height = max(8, round(min(height, width) / 12))
    thickness = max(1, round(pixel_height / 16))
    scale = cv2.getFontScaleFromHeight(FONT, pixel_height, thickness)
    pad = max(2, round(pixel_height * 0.3))
    (text_w, text_h), baseline = cv2.getTextSize(text, FONT, scale, thickness)
    if text_w + 2 * pad > width:  # a long name on a narrow tile: shrink to fit
        scale *= (width - 2 * pad) / text_w
        (text_w, text_h), baseline = cv2.getTextSize(text, FONT, scale, thickness)
    return scale, thickness, pad, text_w, text_h, baseline


def label_box(tile_shape: tuple[int, ...], text: str) -> tuple[int, int, int, int]:
    """The rectangle (x, y, w, h) — column, row, width, height — that :func:`label_tile` fills.

    It sits at the tile's top-left corner, sized to the text plus padding, clipped to the tile.
    """
    return _label(tile_shape[0], tile_shape[1], text)[0]


@functools.lru_cache(maxsize=64)
def _label(height: int, width: int, text: str) -> tuple[tuple[int, int, int, int], np.ndarray]:
    """The label's box and its coverage (0..1, read-only), for a tile size and a text: laid
    out and drawn once, then reused for every frame of a comparison."""
    scale, thickness, pad, text_w, text_h, baseline = _label_layout((height, width), text)
    w, h = min(width, text_w + 2 * pad), min(height, text_h + baseline + 2 * pad)
    mask = np.zeros((h, w), dtype=np.uint8)
    cv2.putText(mask, text, (pad, pad + text_h), FONT, scale, 255, thickness, cv2.LINE_AA)
    alpha = mask.astype(np.float64) / 255.0
    alpha.flags.writeable = False
    return (0, 0, w, h), alpha


def label_tile(tile: np.ndarray, text: str) -> np.ndarray:
    """A copy of ``tile`` with ``text`` in white on a filled black box at its top-left.

    The text is drawn anti-aliased into an 8-bit mask the size of the box (``cv2.putText``
    only draws on 8-bit images), then composited in the tile's dtype, so nothing outside
    :func:`label_box` changes. Hershey fonts are ASCII only.
    """
    tile = check_image(tile, "tile")
    (x, y, w, h), alpha = _label(tile.shape[0], tile.shape[1], text)
    out = tile.copy()
    box = alpha * white_value(tile.dtype)
    if tile.dtype.kind in "ui":
        box = np.rint(box)
    out[y : y + h, x : x + w] = box if tile.ndim == 2 else box[..., None]
    return out


def _as_bgr_tiles(tiles: Sequence[Tile]) -> list[Tile]:
    if not tiles:
        raise ValueError("no tiles to lay out")
    out = []
    for k, item in enumerate(tiles):
        try:
            name, image = item
        except (TypeError, ValueError):
            raise ValueError(f"tile {k} must be a (name, image) pair") from None
        image = check_image(image, f"tile {name!r}")
        if image.ndim == 2:
            image = image[..., None]
        if image.shape[2] == 1:
            image = np.repeat(image, 3, axis=2)
        out.append((str(name), image))
    shape, dtype = out[0][1].shape, out[0][1].dtype
    for name, image in out[1:]:
        if image.shape != shape or image.dtype != dtype:
            raise ValueError(
                f"tile {name!r} is {image.shape} {image.dtype}; every tile must match the "
                f"first, {shape} {dtype}"
            )
    return out


def compare_grid(tiles: Sequence[Tile], columns: int | None = None) -> np.ndarray:
    """One frame: the tiles laid out in a grid, each labelled with its name.

    Parameters
    ----------
    tiles : list of (str, ndarray)
        Names and images, all H×W(×C) of one dtype (gray tiles become BGR). The first is the
        input, by the caller's convention.
    columns : int, optional
        Tiles per row; default from :func:`grid_shape` (one row up to 4 tiles, else ceil(√n)).

    Returns
    -------
    ndarray
        (R·H + (R − 1)·s) × (C·W + (C − 1)·s) × channels, the tiles' dtype, with R, C from
        :func:`grid_shape` and s = :func:`separator_width`. Tile k is at row-major cell
        (k // C, k % C), whose top-left pixel is (row, column) = ((k // C)·(H + s),
        (k % C)·(W + s)); it holds :func:`label_tile` (tile, name). Separators are white,
        unused cells black.

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx import compare_grid
    >>> tile = np.zeros((4, 6, 3), np.uint8)
    >>> grid = compare_grid([("input", tile), ("copy", tile)])   # one row, a separator between
    >>> grid.shape, grid.dtype
    ((4, 14, 3), dtype('uint8'))
    """
    tiles = _as_bgr_tiles(tiles)
    shape, dtype = tiles[0][1].shape, tiles[0][1].dtype
    height, width = shape[:2]
    rows, columns = grid_shape(len(tiles), columns)
    sep = separator_width(shape)
    out = np.full(
        (rows * height + (rows - 1) * sep, columns * width + (columns - 1) * sep, shape[2]),
        white_value(dtype),
        dtype=dtype,
    )
    for k in range(rows * columns):
        r0, c0 = (k // columns) * (height + sep), (k % columns) * (width + sep)
        cell = out[r0 : r0 + height, c0 : c0 + width]
        cell[...] = label_tile(tiles[k][1], tiles[k][0]) if k < len(tiles) else 0
    return out


def still_figure(tiles: Sequence[Tile], crop_fraction: float = 0.35, zoom: int = 2) -> np.ndarray:
    """The layout of the paper's Fig. 8: the tiles side by side, an enlarged crop under each.

    Parameters
    ----------
    tiles : list of (str, ndarray)
        As for :func:`compare_grid`.
    crop_fraction : float, optional
        The crop is the tile's upper-right corner, h × w = round(f·H) × round(f·W) pixels
        (at least 1), f in (0, 1].
    zoom : int, optional
        Integer enlargement of the crop, by nearest-neighbour pixel replication
        (``cv2.INTER_NEAREST_EXACT``): the figure is about blur, so the upscaler must add none.

    Returns
    -------
    ndarray
        Top row: the labelled tiles (:func:`label_tile`), separated by s =
        :func:`separator_width` white pixels; under each, after s more, its crop enlarged to
        (zoom·h) × (zoom·w) and labelled "<name> x<zoom>". Each column is max(W, zoom·w)
        wide, the tile and crop at its left, black elsewhere; the height is H + s + zoom·h.

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx import still_figure
    >>> tile = np.zeros((16, 16, 3), np.uint8)
    >>> figure = still_figure([("input", tile), ("a", tile), ("b", tile)])
    >>> figure.dtype, figure.shape[2]
    (dtype('uint8'), 3)
    """
    tiles = _as_bgr_tiles(tiles)
    if not isinstance(crop_fraction, (int, float)) or not 0.0 < crop_fraction <= 1.0:
        raise ValueError(f"crop_fraction must be in (0, 1], got {crop_fraction!r}")
    if isinstance(zoom, bool) or not isinstance(zoom, (int, np.integer)) or zoom < 1:
        raise ValueError(f"zoom must be an integer >= 1, got {zoom!r}")
    shape, dtype = tiles[0][1].shape, tiles[0][1].dtype
    height, width = shape[:2]
    crop_h = max(1, round(crop_fraction * height))
    crop_w = max(1, round(crop_fraction * width))
    column_w = max(width, zoom * crop_w)
    sep = separator_width(shape)
    n = len(tiles)
    out = np.zeros((height + sep + zoom * crop_h, n * column_w + (n - 1) * sep, shape[2]), dtype)
    white = white_value(dtype)
    out[height : height + sep] = white
    for k, (name, tile) in enumerate(tiles):
        c0 = k * (column_w + sep)
        if k:
            out[:, c0 - sep : c0] = white
        out[:height, c0 : c0 + width] = label_tile(tile, name)
        crop = tile[:crop_h, width - crop_w :]
        big = cv2.resize(
            crop, (zoom * crop_w, zoom * crop_h), interpolation=cv2.INTER_NEAREST_EXACT
        ).reshape(zoom * crop_h, zoom * crop_w, shape[2])
        out[height + sep :, c0 : c0 + zoom * crop_w] = label_tile(big, f"{name} x{zoom}")
    return out


def check_methods(methods: Sequence[str]) -> tuple[str, ...]:
    """The methods of a comparison, each a known method given once (the grid has a tile per
    name: a repeated name grew it without bound, 48 at 2000 pixels made a 14000-pixel grid).

    Raises
    ------
    MotionfxError
        If ``methods`` is empty, names an unknown method or names one twice.

    Examples
    --------
    >>> check_methods(["green", "exact"])
    ('green', 'exact')
    >>> check_methods(["green", "exact", "green"])
    Traceback (most recent call last):
    ...
    motionfx.errors.MotionfxError: methods: 'green' is given twice; each method is one tile
    """
    names = tuple(methods)
    if not names:
        raise MotionfxError(f"methods: give at least one of {', '.join(METHODS)}")
    for i, name in enumerate(names):
        if name not in METHODS:
            raise MotionfxError(f"methods: unknown method {name!r}; allowed: {', '.join(METHODS)}")
        if name in names[:i]:
            raise MotionfxError(f"methods: {name!r} is given twice; each method is one tile")
    return names


def not_available(image: np.ndarray) -> np.ndarray:
    """The tile of a method that cannot render a frame: mid-grey, the image's shape and
    dtype."""
    return np.full_like(image, full_scale(image.dtype) // 2)


def method_tiles(
    image: np.ndarray,
    methods: Sequence[str],
    x: Flow1D | None,
    y: Flow1D | None,
    index: int = 0,
    n_frames: int = 1,
    options: Mapping[str, Mapping[str, Any]] | None = None,
    *,
    affine: tuple[Any, Any] | None = None,
) -> list[Tile]:
    """The tiles of one comparison frame: ``("input", image)``, then each method's rendering.

    ``options`` maps a method name to its options for
    :func:`motionfx.engine.baselines.apply_method` (e.g. ``{"acha-peleg": {"sigma": 5}}``).
    ``affine`` is the frame's whole flow (A, b) when it rotates or shears; a method that
    renders separable flows only then gets a mid-grey tile labelled ``NAME: n/a``.
    """
    from ..engine.baselines import AFFINE_METHODS, apply_method

    options = options or {}
    tiles: list[Tile] = [("input", image)]
    for name in check_methods(methods):
        if affine is not None and name not in AFFINE_METHODS:
            tiles.append((f"{name}: n/a", not_available(image)))
            continue
        tiles.append(
            (
                name,
                apply_method(name, image, x, y, index, n_frames, options.get(name), affine=affine),
            )
        )
    return tiles
