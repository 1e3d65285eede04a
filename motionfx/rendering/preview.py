"""Previews: a contact sheet of a preset's frames, seen at a glance instead of rendered.

Each tile is one frame of the schedule, rendered from the input (:func:`motionfx.rendering.
render_layers`, the renderer's own per-frame step: every layer composited through its region),
labelled with its index, its time and, for a keyframe, its index in ``frames``, and marked,
layer by layer, with its region's outline and its fixed points: the point (x_U, y_V) when
both axes have one, the fixed line x = x_U or y = y_V when one axis has. With ``flow=True``
each tile also shows a copy of the input with arrows of that frame's flow field (inside each
layer's region only): at a grid of points, the displacement (U(x), V(y)) of eq. (6),
U(x) = u0 + u1·x (so U(x) = u1·(x − x_U)), drawn in the image's rows with the paper's y-up
convention (:func:`motionfx.engine.imaging.row_flow`: V > 0 points up).

The sheet is bounded whatever the preset: frames are rendered at thumbnail size (the input
scaled so that its longer side is at most :data:`MAX_THUMBNAIL` pixels, the schedule scaled
with it as ``--size`` does), at most :data:`MAX_COLUMNS` columns and :data:`MAX_ROWS` rows,
and at most :data:`MAX_TILES` tiles: a longer schedule is sampled evenly, its first and last
frames included, and the sheet's header says so (``frames 48 of 10000, sampled evenly``).
Overlays are drawn by :func:`_overlays`, one function per kind of mark.
"""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from ..engine.imaging import check_image
from ..errors import InputError
from ..io import (
    DEFAULT_MAX_PIXELS,
    check_image_output,
    is_sequence,
    is_video,
    read_image,
    write_file,
    write_image,
)
from ..io.images import bgr8_frame
from ..presets import FrameFlow, Preset, resolve_preset
from .pipeline import layer_masks, render_frame, render_layers

#: Longest side of a thumbnail, pixels (frames are rendered at this size): the default and
#: largest, and the smallest that can be asked for.
MAX_THUMBNAIL = 256
MIN_THUMBNAIL = 16
#: Most columns and rows of a sheet, and most tiles (a longer schedule is sampled evenly).
MAX_COLUMNS = 12
MAX_ROWS = 12
MAX_TILES = 48
#: Columns when none are asked for (fewer for a shorter schedule).
DEFAULT_COLUMNS = 8
#: Arrows per side of a tile's flow grid.
ARROW_GRID = 8
#: Arrows per side over a region's bounding box.
REGION_ARROW_GRID = 4

_BACKGROUND = (40, 40, 40)
_TEXT = (235, 235, 235)
#: Fixed points and lines: magenta, drawn without anti-aliasing (exact pixels).
FIXED_COLOUR = (255, 0, 255)
#: Flow arrows: green, outlined in black to stand out on any picture.
ARROW_COLOUR = (0, 220, 0)
#: A region's outline (where its mask crosses one half): cyan.
REGION_COLOUR = (255, 255, 0)
_FONT = cv2.FONT_HERSHEY_SIMPLEX
_LABEL = 16  # height of a tile's label band, pixels
_HEADER = 20  # height of the sheet's header band
_GAP = 4  # between tiles and around the sheet


@dataclass(frozen=True)
class Sheet:
    """A contact sheet and where its parts are.

    Attributes
    ----------
    image : ndarray
        The sheet, 8-bit BGR.
    frames : tuple of int
        The schedule indices shown, in tile order (row by row).
    total : int
        Frames in the schedule.
    size : (int, int)
        (W, H) of each thumbnail: the size the frames were rendered at.
    columns, rows : int
    gain : float or None
        With flow arrows, their length per pixel of displacement (one gain for the whole
        sheet, so that the longest arrow spans 0.9 of the grid step); None without.
    """

    image: np.ndarray
    frames: tuple[int, ...]
    total: int
    size: tuple[int, int]
    columns: int
    rows: int
    gain: float | None = None

    def _repr_png_(self) -> bytes:
        """The sheet as PNG bytes: what Jupyter shows for a sheet at the end of a cell."""
        ok, data = cv2.imencode(".png", self.image)
        if not ok:  # pragma: no cover - OpenCV encodes every 8-bit BGR image
            raise ValueError("the sheet cannot be encoded as PNG")
        return data.tobytes()

    @property
    def sampled(self) -> bool:
        """True when the schedule had more frames than the sheet shows."""
        return len(self.frames) < self.total

    def tile(self, i: int) -> tuple[int, int]:
        """(x, y) of the top-left pixel of tile ``i``'s rendered frame on the sheet; the flow
        panel, if any, is ``size[1] + 4`` pixels below it, the label band 16 pixels above."""
        w, h = self.size
        panels = 2 if self.gain is not None else 1
        row, col = divmod(i, self.columns)
        x = _GAP + col * (w + _GAP)
        y = _HEADER + _GAP + row * (_LABEL + panels * h + (panels - 1) * _GAP + _GAP) + _LABEL
        return x, y


def sample_frames(total: int, limit: int) -> list[int]:
    """``limit`` schedule indices spread evenly over ``total`` frames, first and last included
    (all of them when ``total <= limit``).

    Examples
    --------
    >>> from motionfx.rendering.preview import sample_frames
    >>> sample_frames(5, 48)
    [0, 1, 2, 3, 4]
    >>> sample_frames(10_000, 5)
    [0, 2500, 5000, 7499, 9999]
    """
    if total <= limit:
        return list(range(total))
    if limit == 1:
        return [0]
    return [round(i * (total - 1) / (limit - 1)) for i in range(limit)]


def thumbnail_size(width: int, height: int, longest: int = MAX_THUMBNAIL) -> tuple[int, int]:
    """(W, H) scaled so that the longer side is at most ``longest`` (never enlarged)."""
    scale = min(1.0, longest / max(width, height))
    return max(1, round(width * scale)), max(1, round(height * scale))


def fixed_point_pixel(frame: FrameFlow, size: tuple[int, int]) -> tuple[float | None, float | None]:
    """Where ``frame``'s fixed points fall in an image of ``size`` (W, H): (column, row), each
    None when that axis has none (no flow, or uniform flow). The row of y_V is H − 1 − y_V
    (the paper's y-up frame, as :func:`motionfx.engine.imaging.row_flow`). The frame's flows must be
    scaled to ``size`` (``preset.schedule(size)``).

    Examples
    --------
    >>> from motionfx import resolve_preset
    >>> from motionfx.rendering.preview import fixed_point_pixel
    >>> frame = resolve_preset("zoom-in").schedule((128, 128))[8]   # x_U = y_V = 64
    >>> fixed_point_pixel(frame, (128, 128))
    (64.0, 63.0)
    """
    _, height = size
    affine = frame.affine_flow()
    if affine is not None:  # a rotation or shear: the point (A·p + b = 0) that does not move
        A, b = affine
        if abs(np.linalg.det(A)) < 1e-12:
            return None, None
        x, y = np.linalg.solve(A, -b)
        return float(x), float(height - 1 - y)
    column = frame.x.fixed_point if frame.x is not None else None
    y_v = frame.y.fixed_point if frame.y is not None else None
    return column, None if y_v is None else height - 1 - y_v


def flow_arrows(
    frame: FrameFlow,
    size: tuple[int, int],
    grid: int = ARROW_GRID,
    box: tuple[int, int, int, int] | None = None,
) -> list[tuple[float, float, float, float]]:
    """The flow field of ``frame`` at a ``grid`` x ``grid`` lattice of cell centres of an
    image of ``size`` (or of its ``box``, (column, row, width, height): a region's bounding
    box): (column, row, d_column, d_row) each, d_column = U(x) with x the column,
    d_row = −V(y) with y = H − 1 − row (y up). Flows scaled to ``size``.

    Examples
    --------
    >>> from motionfx import resolve_preset
    >>> from motionfx.rendering.preview import flow_arrows
    >>> frame = resolve_preset("zoom-in").schedule((128, 128))[8]   # u0 = -4, x_U = 64
    >>> flow_arrows(frame, (128, 128), grid=2)[0]   # top left: U(31.5) < 0, V(95.5) < 0: up-left
    (31.5, 31.5, -2.03125, -1.96875)
    """
    width, height = size
    left, top, box_w, box_h = box or (0, 0, width, height)
    affine = frame.affine_flow()  # a rotation or shear: the whole flow of eq. (16)
    arrows = []
    for j in range(grid):
        row = top + (j + 0.5) * box_h / grid - 0.5
        for i in range(grid):
            column = left + (i + 0.5) * box_w / grid - 0.5
            if affine is not None:
                A, b = affine
                y = height - 1 - row
                d_col = float(b[0] + A[0, 0] * column + A[0, 1] * y)
                d_row = -float(b[1] + A[1, 0] * column + A[1, 1] * y)
            else:
                d_col = frame.x(column) if frame.x is not None else 0.0
                d_row = -frame.y(height - 1 - row) if frame.y is not None else 0.0
            arrows.append((column, row, d_col + 0.0, d_row + 0.0))
    return arrows


def _display(image: np.ndarray) -> np.ndarray:
    """An 8-bit BGR copy to draw on."""
    return bgr8_frame(image).copy()


def _draw_fixed_points(tile: np.ndarray, frame: FrameFlow) -> None:
    """A cross at (x_U, y_V) with both, a line at x = x_U or y = y_V with one; nothing for
    a point outside the tile."""
    h, w = tile.shape[:2]
    column, row = fixed_point_pixel(frame, (w, h))
    inside_c = column is not None and -0.5 <= column < w - 0.5
    inside_r = row is not None and -0.5 <= row < h - 0.5
    if column is not None and row is not None:
        if inside_c and inside_r:
            c, r = round(column), round(row)
            arm = max(3, min(w, h) // 16)
            cv2.line(tile, (c - arm, r), (c + arm, r), FIXED_COLOUR, 1, cv2.LINE_8)
            cv2.line(tile, (c, r - arm), (c, r + arm), FIXED_COLOUR, 1, cv2.LINE_8)
            cv2.circle(tile, (c, r), arm + 2, FIXED_COLOUR, 1, cv2.LINE_8)
    elif column is not None and inside_c:
        tile[:, round(column)] = FIXED_COLOUR
    elif row is not None and inside_r:
        tile[round(row), :] = FIXED_COLOUR


def _draw_flow(
    tile: np.ndarray, frame: FrameFlow, gain: float, mask: np.ndarray | None = None
) -> None:
    h, w = tile.shape[:2]
    arrows, _ = _layer_arrows(frame, mask, (w, h))
    for column, row, d_col, d_row in arrows:
        if math.hypot(d_col, d_row) * gain < 2.0:
            continue  # at (or next to) a fixed point: no direction to show
        start = (round(column), round(row))
        end = (round(column + gain * d_col), round(row + gain * d_row))
        tip = min(0.4, 4.0 / max(1.0, math.dist(start, end)))  # a tip of about 4 px
        cv2.arrowedLine(tile, start, end, (0, 0, 0), 3, cv2.LINE_AA, tipLength=tip)  # outline
        cv2.arrowedLine(tile, start, end, ARROW_COLOUR, 1, cv2.LINE_AA, tipLength=tip)


def _draw_region(tile: np.ndarray, mask: np.ndarray | None) -> None:
    """The outline of a region: where its mask crosses one half (nothing for a layer over
    the whole frame)."""
    if mask is None:
        return
    inside = (mask >= 0.5).astype(np.uint8)
    contours, _ = cv2.findContours(inside, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    cv2.drawContours(tile, contours, -1, REGION_COLOUR, 1, cv2.LINE_8)


def _overlays(
    tile: np.ndarray,
    layers: list[tuple[FrameFlow, np.ndarray | None]],
    gain: float | None = None,
) -> np.ndarray:
    """Every mark of one panel, drawn in place, layer by layer: its region's outline, its
    flow arrows (with ``gain``; only where its region covers), then its fixed points on top.
    One function per kind of mark."""
    for frame, mask in layers:
        _draw_region(tile, mask)
        if gain is not None:
            _draw_flow(tile, frame, gain, mask)
        _draw_fixed_points(tile, frame)
    return tile


def _layer_arrows(
    frame: FrameFlow, mask: np.ndarray | None, size: tuple[int, int]
) -> tuple[list[tuple[float, float, float, float]], float]:
    """The arrows of one layer and their lattice's step (pixels): over the whole frame, or
    over its region's bounding box, keeping the points inside the region (a small region
    would fall between the whole frame's points; outside it nothing moves)."""
    if mask is None:
        return flow_arrows(frame, size), min(size) / ARROW_GRID
    left, top, box_w, box_h = cv2.boundingRect((mask > 0).astype(np.uint8))
    box = (left, top, box_w, box_h)
    arrows = [
        arrow
        for arrow in flow_arrows(frame, size, REGION_ARROW_GRID, box)
        if mask[round(arrow[1]), round(arrow[0])] > 0.0
    ]
    return arrows, max(1.0, min(box_w, box_h) / REGION_ARROW_GRID)


def _arrow_gain(layers: list[tuple[FrameFlow, np.ndarray | None]], size: tuple[int, int]) -> float:
    """One gain for the sheet: no arrow drawn is longer than 0.9 of its lattice's step."""
    gains = []
    for frame, mask in layers:
        arrows, step = _layer_arrows(frame, mask, size)
        gains += [0.9 * step / math.hypot(dc, dr) for *_, dc, dr in arrows if dc or dr]
    return min(gains, default=1.0)


def _label(band: np.ndarray, text: str, scale: float = 0.38) -> None:
    cv2.putText(band, text, (2, band.shape[0] - 4), _FONT, scale, _TEXT, 1, cv2.LINE_AA)


def _check_count(name: str, value, low: int, high: int, why: str) -> None:
    if value is None:
        return
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise InputError(f"{name} {value!r}: allowed {low} to {high} ({why})")


def contact_sheet(
    preset: Preset | str | os.PathLike,
    input: str | os.PathLike | np.ndarray | None = None,
    *,
    flow: bool = False,
    columns: int | None = None,
    frames: int | None = None,
    thumbnail: int = MAX_THUMBNAIL,
    method: str | None = None,
    max_pixels: int = DEFAULT_MAX_PIXELS,
) -> Sheet:
    """A contact sheet of ``preset``'s frames rendered from ``input``.

    Parameters
    ----------
    preset : Preset, str or path-like
        A loaded preset, a preset name or a preset file.
    input : path or ndarray, optional
        A still image (default: the preset's sample).
    flow : bool, optional
        Add under each frame a copy of the input with arrows of its flow field.
    columns : int, optional
        1 to :data:`MAX_COLUMNS` (default: :data:`DEFAULT_COLUMNS`, or fewer frames).
    frames : int, optional
        Show at most this many frames, 1 to :data:`MAX_TILES`, sampled evenly.
    thumbnail : int, optional
        Longest side of a thumbnail, :data:`MIN_THUMBNAIL` to :data:`MAX_THUMBNAIL` pixels
        (default the largest; a smaller input is not enlarged).
    method : str, optional
        Overrides the preset's method.
    max_pixels : int, optional
        Largest input accepted, as for rendering.

    Returns
    -------
    Sheet
        The sheet (8-bit BGR) and its layout. At most :data:`MAX_TILES` tiles and
        ``columns * MAX_ROWS``: a longer schedule is sampled evenly (:func:`sample_frames`).

    Raises
    ------
    InputError
        Columns, frames or thumbnail out of range, or an input that is not a readable still
        image (a video or an image sequence is refused).
    PresetError
        A preset that cannot be loaded.

    Examples
    --------
    >>> from motionfx.rendering.preview import contact_sheet
    >>> sheet = contact_sheet("zoom-in", columns=4)      # 16 frames: 4 rows of 4
    >>> sheet.frames == tuple(range(16)), (sheet.columns, sheet.rows), sheet.size
    (True, (4, 4), (128, 128))
    >>> sheet.image.shape, sheet.image.dtype
    ((616, 532, 3), dtype('uint8'))
    """
    _check_count("columns", columns, 1, MAX_COLUMNS, f"a sheet is at most {MAX_COLUMNS} columns")
    _check_count("frames", frames, 1, MAX_TILES, f"a sheet holds at most {MAX_TILES} tiles")
    _check_count(
        "thumbnail", thumbnail, MIN_THUMBNAIL, MAX_THUMBNAIL, "the longest side of a tile, pixels"
    )
    if not isinstance(preset, Preset):
        name = preset if isinstance(preset, str) else Path(preset)
        preset = resolve_preset(name, check_sample=input is None)
    if isinstance(input, np.ndarray):
        source = check_image(input, "input")
    else:
        path = Path(preset.sample if input is None else input)
        if is_video(path) or is_sequence(path):
            raise InputError(
                f"{path}: is a video or an image sequence; a preview is made from one still "
                "image (take one out first, e.g. ffmpeg -i clip.mp4 -frames:v 1 still.png)"
            )
        source = read_image(path, max_pixels=max_pixels)
    full = source  # a camera move's tiles are views of the full-resolution input
    framed = preset.output_size if preset.uses_viewport else None
    fw, fh = framed or (source.shape[1], source.shape[0])
    size = thumbnail_size(fw, fh, thumbnail)
    if size != (source.shape[1], source.shape[0]):
        source = cv2.resize(source, size, interpolation=cv2.INTER_AREA)
    schedules = preset.layer_schedules(size)
    schedule = schedules[0]
    masks = layer_masks(preset, size)
    wanted = columns or DEFAULT_COLUMNS
    shown = sample_frames(len(schedule), min(MAX_TILES, wanted * MAX_ROWS, frames or MAX_TILES))
    cols = min(wanted, len(shown))
    rows = math.ceil(len(shown) / cols)
    chosen = [schedule[k] for k in shown]
    pairs = [(s[k], mask) for s, mask in zip(schedules, masks) for k in shown]
    gain = _arrow_gain(pairs, size) if flow else None

    w, h = size
    panels = 2 if flow else 1
    cell_h = _LABEL + panels * h + (panels - 1) * _GAP
    sheet_w = max(_GAP + cols * (w + _GAP), 200)
    sheet_h = _HEADER + _GAP + rows * (cell_h + _GAP)
    sheet = np.full((sheet_h, sheet_w, 3), _BACKGROUND, np.uint8)
    header = f"{preset.name}: frames {len(shown)} of {len(schedule)}"
    header += ", sampled evenly" if len(shown) < len(schedule) else ""
    header += f", arrows x{gain:.3g}" if gain is not None else ""
    _label(sheet[:_HEADER], header, 0.42)

    method = method or preset.method
    options = preset.method_options(method)
    layout = Sheet(sheet, tuple(shown), len(schedule), size, cols, rows, gain)
    base = _display(source) if flow else None
    for i, frame in enumerate(chosen):
        x, y = layout.tile(i)
        frames_now = [s[frame.index] for s in schedules]
        layers = list(zip(frames_now, masks))
        if preset.uses_viewport:
            from .camera import camera_frames

            views = camera_frames(
                preset, itertools.repeat((full, None)), method, size, render_frame, frame.index
            )
            rendered = next(views)[0]
        else:
            rendered = render_layers(source, frames_now, masks, method, len(schedule), options)
        sheet[y : y + h, x : x + w] = _overlays(_display(rendered), layers)
        if base is not None:
            below = y + h + _GAP
            sheet[below : below + h, x : x + w] = _overlays(base.copy(), layers, gain)
        key = "" if frame.keyframe is None else f" k{frame.keyframe}"
        _label(
            sheet[y - _LABEL : y, x : x + w],
            f"{frame.index} {frame.index / preset.fps:.2f}s{key}",
        )
    return layout


def write_preview(
    preset: Preset | str | os.PathLike,
    output: str | os.PathLike,
    input: str | os.PathLike | np.ndarray | None = None,
    *,
    overwrite: bool = True,
    **options,
) -> Sheet:
    """Write :func:`contact_sheet`'s sheet to ``output`` (an image file), atomically.

    The destination is checked before anything is rendered (:func:`motionfx.io.
    check_image_output`); ``options`` are :func:`contact_sheet`'s. A ``.png`` is compressed
    at zlib's level 6.

    Raises
    ------
    OutputError
        A destination that cannot be written (nothing is written).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from motionfx import read_image
    >>> from motionfx.rendering.preview import write_preview
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     sheet = write_preview("funny-eye", Path(folder) / "sheet.png", flow=True)
    ...     back = read_image(Path(folder) / "sheet.png")
    >>> bool((back == sheet.image).all()), len(sheet.frames), sheet.gain is not None
    (True, 24, True)
    """
    check_image_output(Path(output), overwrite=overwrite)
    sheet = contact_sheet(preset, input, **options)
    if Path(output).suffix.lower() == ".png":
        # zlib's level 6 with its default strategy: a sheet of photographs is half the size
        # write_image makes (funny-eye with arrows: 1.29 MB instead of 2.74 MB, 0.5 s); level
        # 9 saves 0.4 % more and took 14 s instead of 1.6 s on a 5-megapixel sheet of noise
        ok, data = cv2.imencode(".png", sheet.image, [cv2.IMWRITE_PNG_COMPRESSION, 6])
        if ok:
            write_file(output, data.tobytes(), overwrite=overwrite)
            return sheet
    write_image(output, sheet.image, overwrite=overwrite)
    return sheet
