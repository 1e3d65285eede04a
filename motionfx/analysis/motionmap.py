"""Maps of local motion coefficients: where and how a clip moves, in the paper's terms.

The paper's conclusions propose projecting a computed optical flow onto the Green's-function
basis: per region, the 1D affine flows U(x) = u0 + u1·x and V(y) = v0 + v2·y of eq. (6) that
best explain it. :func:`motion_map` computes OpenCV's DIS optical flow between frame pairs and
fits, per square tile and at each tile size (scale):

- the 1D affine model (u0, u1, v0, v2) by least squares, and its residual (RMS, px/frame): a
  tile with one motion of the model has a small residual, a tile across two motions a large one;
- the full 2D affine model U = a0 + a1·x + a2·y, V = b0 + b1·x + b2·y, for the divergence
  a1 + b2 (zoom: > 0 expands) and the curl b1 − a2 (rotation: > 0 counter-clockwise), which the
  1D model cannot hold.

**Coordinate frame** (the arrays of :meth:`MotionMap.arrays` and the ``.npz``): the paper's,
as presets use it — x to the right, y *up*, origin at the centre of the bottom-left pixel, in
pixels of the clip; flows in pixels per frame pair (frame ``i`` to ``j``), so that a tile's
(u0, u1, v0, v2) written as a preset's ``x: {u0, u1}``, ``y: {v0, v2}`` moves that tile as the
clip does. Arrays are (pairs, tile rows, tile columns), row 0 at the *top* of the frame (as
the picture shows it); ``x_<s>`` and ``y_<s>`` give the tile centres.
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from ..errors import InputError, OutputError
from ..io import write_image
from ..io.atomic import write_file
from ..io.formats import DEFAULT_MAX_PIXELS, IMAGE_EXTENSIONS
from .capture import _MIN_TRACKS, TRACK_SIDE, _frames, _texture, _track

#: The default tile counts across the frame's width, one per scale.
DEFAULT_TILES = (12, 6)
#: At most this many frame pairs are analysed (more: a --range is asked for).
MAX_PAIRS = 3000
_FIELDS = ("u0", "u1", "v0", "v2", "residual", "u", "v", "divergence", "curl")


@dataclass
class ScaleMap:
    """The fits of one tile size. Arrays are (pairs, rows, columns), row 0 at the top.

    Attributes
    ----------
    tile : int
        Side of a tile in clip pixels.
    x, y : ndarray
        Tile centres (columns,) and (rows,) in the paper's frame (y up: ``y`` decreases).
    u0, u1, v0, v2 : ndarray
        The 1D affine fit of eq. (6) per tile (module notes), in the global frame: U is
        u0 + u1·x at the global x.
    residual : ndarray
        RMS of the flow minus that fit over the tile (px per pair).
    u, v : ndarray
        The fitted flow at the tile centre.
    divergence, curl : ndarray
        From the tile's full 2D affine fit: a1 + b2 and b1 − a2 (per pair).
    """

    tile: int
    x: np.ndarray
    y: np.ndarray
    u0: np.ndarray
    u1: np.ndarray
    v0: np.ndarray
    v2: np.ndarray
    residual: np.ndarray
    u: np.ndarray
    v: np.ndarray
    divergence: np.ndarray
    curl: np.ndarray


@dataclass
class MotionMap:
    """Local motion coefficients of a clip (made by :func:`motion_map`).

    Attributes
    ----------
    scales : list of ScaleMap
        Coarse to fine or as asked, one per tile size.
    pairs : ndarray
        (pairs, 2) frame indices (of the range) of each pair.
    times : ndarray
        (pairs, 2) their times in seconds from the range's start.
    size : (int, int)
        The clip's (W, H).
    first : ndarray
        The first frame (BGR uint8), the picture's background.

    Examples
    --------
    Made by :func:`motion_map`; :meth:`arrays` names what the ``.npz`` holds:

    >>> import numpy as np
    >>> from motionfx import MotionMap
    >>> from motionfx.analysis.motionmap import _fit_tiles, _stack
    >>> flow = np.zeros((32, 64, 2), np.float32)
    >>> flow[..., 0] = 1.5                               # everything moves 1.5 px right
    >>> scale = _stack([_fit_tiles(flow, (64, 32), 4)], (64, 32), 4)
    >>> m = MotionMap([scale], np.array([[0, 1]]), np.array([[0.0, 0.1]]), (64, 32),
    ...               np.zeros((32, 64, 3), np.uint8))
    >>> round(float(m.arrays()["u0_0"].mean()), 9), round(float(m.arrays()["residual_0"].max()), 9)
    (1.5, 0.0)
    """

    scales: list[ScaleMap]
    pairs: np.ndarray
    times: np.ndarray
    size: tuple[int, int]
    first: np.ndarray

    def arrays(self) -> dict[str, np.ndarray]:
        """Every array, named as in the ``.npz``: ``pairs``, ``times``, ``size``, ``frame``
        (the coordinate frame in words) and per scale s = 0, 1, ...: ``tile_s``, ``x_s``,
        ``y_s``, and ``u0_s``, ``u1_s``, ``v0_s``, ``v2_s``, ``residual_s``, ``u_s``, ``v_s``,
        ``divergence_s``, ``curl_s``."""
        out: dict[str, np.ndarray] = {
            "pairs": self.pairs,
            "times": self.times,
            "size": np.array(self.size),
            "frame": np.array(
                "paper frame: x right, y up, origin at the bottom-left pixel centre, clip "
                "pixels; flows in px per frame pair; arrays (pairs, rows, columns), row 0 at "
                "the top; 1D fit U = u0 + u1*x, V = v0 + v2*y (eq. 6)"
            ),
        }
        for s, m in enumerate(self.scales):
            out[f"tile_{s}"] = np.array(m.tile)
            out[f"x_{s}"], out[f"y_{s}"] = m.x, m.y
            for name in _FIELDS:
                out[f"{name}_{s}"] = getattr(m, name)
        return out

    def picture(self, width: int = 480) -> np.ndarray:
        """The maps drawn: one row per scale, the mean flow of the pairs as arrows on the
        first frame, coloured by divergence (left) and by curl (right), each with its legend
        (a colour bar, per frame pair, one range for both panels of a scale). BGR uint8."""
        rows = [
            np.concatenate([_panel(self, m, key, width) for key in ("divergence", "curl")], axis=1)
            for m in self.scales
        ]
        return np.concatenate(rows, axis=0)

    def write(self, output: str | os.PathLike, *, overwrite: bool = True) -> Path:
        """Write the arrays (``.npz``) or the picture (an image extension), atomically."""
        path = Path(output)
        ext = path.suffix.lower()
        if ext == ".npz":
            if not overwrite and os.path.lexists(path):
                raise OutputError(f"{path}: already exists; not replaced")
            buffer = io.BytesIO()
            np.savez_compressed(buffer, **self.arrays())  # type: ignore[arg-type]
            return write_file(path, buffer.getvalue(), overwrite=overwrite)
        if ext in IMAGE_EXTENSIONS:
            return write_image(path, self.picture(), overwrite=overwrite)
        raise OutputError(
            f"{path}: a motion map is written as .npz (the arrays) or an image such as .png "
            "(the picture)"
        )


def motion_map(
    clip: str | os.PathLike,
    *,
    tiles: tuple[int, ...] = DEFAULT_TILES,
    step: int = 1,
    time_range: tuple[float, float | None] = (0.0, None),
    fps: float | None = None,
    max_pixels: int | None = DEFAULT_MAX_PIXELS,
    on_note=None,
) -> MotionMap:
    """The paper's motion coefficients of a clip: per tile, at each scale, the 1D affine fit
    (eq. 6) of the optical flow between frame pairs (module notes give the coordinate frame).

    Parameters
    ----------
    clip : str or path-like
        A video or an image sequence.
    tiles : tuple of int, optional
        Tiles across the width, one scale each (1 to 4 scales of 2 to 64 tiles; default 12
        and 6). Tiles are square; the rows that fit are centred vertically.
    step : int, optional
        Frames between the two of a pair (default 1: consecutive frames).
    time_range : (float, float or None), optional
        Seconds of the clip to analyse.
    fps : float, optional
        An image sequence's frame rate (default 25), for the times.
    max_pixels : int, optional
        Refuse frames larger than this.
    on_note : callable, optional
        Called with a one-line warning for each cut found (frame k − 1 tracks to neither
        frame k nor k + 1, which track to each other): the pairs across it are mapped with
        the others, and ``time_range`` maps one shot.

    Returns
    -------
    MotionMap
        ``scales``, ``arrays()``, ``picture()``, ``write(path)``.

    Raises
    ------
    InputError
        Not a video or sequence, fewer than ``step + 1`` frames, a first frame without
        texture, bad ``tiles`` or ``step``,
        over :data:`MAX_PAIRS` pairs.

    Examples
    --------
    A clip panning 2 px per frame to the right: every tile says u = 2, v = 0, no zoom.

    >>> import tempfile
    >>> from pathlib import Path
    >>> import cv2
    >>> import numpy as np
    >>> from motionfx import Flow1D, exact_warp, motion_map, open_writer
    >>> rng = np.random.default_rng(1)
    >>> still = cv2.GaussianBlur(rng.integers(0, 255, (96, 128, 3), np.uint8), (0, 0), 1.5)
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     clip = Path(folder) / "pan.mp4"
    ...     with open_writer(clip, fps=10, quality=10) as writer:
    ...         for k in range(4):
    ...             writer.write(exact_warp(still, x=Flow1D(2.0 * k)))
    ...     fine = motion_map(clip, tiles=(8, 4)).scales[0]
    >>> fine.u.shape                          # 3 pairs, 6 rows, 8 columns of 16-px tiles
    (3, 6, 8)
    >>> round(float(np.median(fine.u)), 1), round(abs(float(np.median(fine.v))), 1)
    (2.0, 0.0)
    """
    if not tiles or any(
        isinstance(n, bool) or not isinstance(n, int) or not 2 <= n <= 64 for n in tiles
    ):
        raise InputError(f"--tiles {tiles!r}: give 1 to 4 tile counts across the width, 2-64")
    if len(tiles) > 4:
        raise InputError(f"--tiles {tiles!r}: at most 4 scales")
    if isinstance(step, bool) or not isinstance(step, int) or not 1 <= step <= 100:
        raise InputError(f"--step {step!r}: allowed: 1 to 100 frames")
    clip = Path(clip)
    frames, size, _, _ = _frames(clip, fps, time_range, max_pixels)
    width, height = size
    factor = min(1.0, TRACK_SIDE / max(width, height))
    for n in tiles:
        if width // n < 8 or height < width // n:
            raise InputError(
                f"{clip}: {n} tiles across {width}×{height} are under 8 px or taller than the "
                "frame; use fewer --tiles"
            )
    preset = cv2.DISOPTICAL_FLOW_PRESET_MEDIUM
    dis = cv2.DISOpticalFlow_create(preset)  # type: ignore[attr-defined]
    recent: list[np.ndarray] = []  # the last step + 1 frames, at analysis resolution
    times: list[float] = []
    fits: list[list[dict[str, np.ndarray]]] = [[] for _ in tiles]
    first = None
    last3: list[np.ndarray] = []  # the last three frames, for the cuts
    matched: list[bool] = []  # matched[k]: frame k - 1 tracks to frame k
    for k, (image, t) in enumerate(frames):
        if first is None:
            first = image
        g = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        if factor < 1.0:
            g = cv2.resize(g, None, fx=factor, fy=factor, interpolation=cv2.INTER_AREA)
        if k == 0 and _texture(g) < _MIN_TRACKS:
            raise InputError(
                f"{clip}: frame 0 has no texture (a flat colour?): it has no optical flow to map"
            )
        recent = (recent + [g])[-(step + 1) :]
        last3 = (last3 + [g])[-3:]
        times.append(t)
        if k:
            matched.append(_track(last3[-2], g, "affine").matrix is not None)
            if len(matched) >= 2 and not matched[-2] and matched[-1] and len(last3) == 3:
                if _track(last3[0], g, "affine").matrix is None and on_note is not None:
                    on_note(
                        f"{clip}: a cut at {times[k - 1]:.2f} s (frame {k - 1} of the range): "
                        "the pairs across it are mapped with the others; --range maps one shot"
                    )
        if len(recent) <= step:
            continue
        if k - step >= MAX_PAIRS:
            raise InputError(
                f"{clip}: over {MAX_PAIRS} frame pairs; map a shorter --range (or pairs further "
                "apart, --step)"
            )
        flow = dis.calc(recent[0], g, None)
        if factor < 1.0:
            flow = cv2.resize(flow, size, interpolation=cv2.INTER_LINEAR) / factor
        for s, n in enumerate(tiles):
            fits[s].append(_fit_tiles(flow, size, n))
    if first is None or len(times) <= step:
        raise InputError(
            f"{clip}: has {len(times)} frame{'s' * (len(times) != 1)}; a motion map needs at "
            f"least {step + 1} (pairs {step} frame{'s' * (step != 1)} apart)"
        )
    scales = [_stack(per_pair, size, n) for per_pair, n in zip(fits, tiles)]
    starts = np.arange(len(times) - step)
    pairs = np.stack([starts, starts + step], axis=1)
    return MotionMap(scales, pairs, np.array(times)[pairs], size, first)


def _grid(size: tuple[int, int], n: int):
    width, height = size
    tile = width // n
    cols, rows = n, max(1, height // tile)
    x0 = (width - cols * tile) // 2
    r0 = (height - rows * tile) // 2
    return tile, cols, rows, x0, r0


def _fit_tiles(flow: np.ndarray, size: tuple[int, int], n: int) -> dict[str, np.ndarray]:
    """The per-tile fits of one flow field (module notes), each (rows, columns)."""
    height = size[1]
    tile, cols, rows, x0, r0 = _grid(size, n)
    # the tiles as (rows, cols, tile*tile) stacks, coordinates centred on each tile
    block = flow[r0 : r0 + rows * tile, x0 : x0 + cols * tile].astype(np.float64)
    block = block.reshape(rows, tile, cols, tile, 2).transpose(0, 2, 1, 3, 4)
    uu = block[..., 0].reshape(rows, cols, -1)
    vv = -block[..., 1].reshape(rows, cols, -1)  # y up
    yy, xx = np.mgrid[0:tile, 0:tile].astype(np.float64)
    xc = xx.ravel() - (tile - 1) / 2
    yc = -(yy.ravel() - (tile - 1) / 2)
    one = np.ones_like(xc)
    pinv_x = np.linalg.pinv(np.stack([one, xc], axis=1))  # (2, N)
    pinv_y = np.linalg.pinv(np.stack([one, yc], axis=1))
    pinv_2d = np.linalg.pinv(np.stack([one, xc, yc], axis=1))  # (3, N)
    bu, au = np.moveaxis(uu @ pinv_x.T, -1, 0)
    bv, av = np.moveaxis(vv @ pinv_y.T, -1, 0)
    res_u = uu - (bu[..., None] + au[..., None] * xc)
    res_v = vv - (bv[..., None] + av[..., None] * yc)
    residual = np.sqrt(0.5 * (np.mean(res_u**2, axis=-1) + np.mean(res_v**2, axis=-1)))
    fu = uu @ pinv_2d.T
    fv = vv @ pinv_2d.T
    centre_x = x0 + (np.arange(cols) + 0.5) * tile - 0.5
    centre_y = (height - 1) - (r0 + (np.arange(rows) + 0.5) * tile - 0.5)
    return {
        "u0": bu - au * centre_x[None, :],
        "u1": au,
        "v0": bv - av * centre_y[:, None],
        "v2": av,
        "residual": residual,
        "u": bu,
        "v": bv,
        "divergence": fu[..., 1] + fv[..., 2],
        "curl": fv[..., 1] - fu[..., 2],
    }


def _stack(per_pair: list[dict[str, np.ndarray]], size: tuple[int, int], n: int) -> ScaleMap:
    height = size[1]
    tile, cols, rows, x0, r0 = _grid(size, n)
    centre_x = x0 + (np.arange(cols) + 0.5) * tile - 0.5
    centre_y = (height - 1) - (r0 + (np.arange(rows) + 0.5) * tile - 0.5)
    arrays = {name: np.stack([fit[name] for fit in per_pair]) for name in _FIELDS}
    return ScaleMap(tile, centre_x, centre_y, **arrays)


def _diverging(values: np.ndarray, limit: float) -> np.ndarray:
    """Blue (negative) - light grey (0) - red (positive), BGR uint8, clipped at ±limit."""
    t = np.clip(values / limit, -1.0, 1.0)[..., None]
    grey = np.array([235.0, 235.0, 235.0])
    red = np.array([40.0, 40.0, 220.0])
    blue = np.array([220.0, 90.0, 30.0])
    colour = np.where(t >= 0, grey + t * (red - grey), grey - t * (blue - grey))
    return colour.astype(np.uint8)


def _panel(mmap: MotionMap, m: ScaleMap, key: str, width: int) -> np.ndarray:
    w, h = mmap.size
    zoom = width / w
    height = int(round(h * zoom))
    base = cv2.resize(mmap.first, (width, height), interpolation=cv2.INTER_AREA)
    base = (base.astype(np.float32) * 0.45 + 255 * 0.2).astype(np.uint8)
    u = m.u.mean(axis=0)
    v = m.v.mean(axis=0)
    value = getattr(m, key).mean(axis=0)
    longest = float(np.hypot(u, v).max()) or 1.0
    arrow = 0.9 * m.tile * zoom / longest  # the longest arrow spans 0.9 tile
    # one scale for both panels of a tile size, so that no rotation shows as pale
    limit = (
        max(
            float(np.abs(m.divergence.mean(axis=0)).max()), float(np.abs(m.curl.mean(axis=0)).max())
        )
        or 1e-3
    )
    colours = _diverging(value, limit)
    for i in range(u.shape[0]):
        for j in range(u.shape[1]):
            cx = (m.x[j] + 0.5) * zoom
            cy = ((h - 1 - m.y[i]) + 0.5) * zoom
            dx, dy = u[i, j] * arrow, -v[i, j] * arrow
            start = (int(round(cx - dx / 2)), int(round(cy - dy / 2)))
            end = (int(round(cx + dx / 2)), int(round(cy + dy / 2)))
            colour = tuple(int(c) for c in colours[i, j])
            cv2.arrowedLine(base, start, end, colour, 2, cv2.LINE_AA, tipLength=0.3)
    # the legend: a title, a colour bar from -limit to +limit, the arrow scale
    bar_h = 46
    legend = np.full((bar_h, width, 3), 255, np.uint8)
    ramp = _diverging(np.linspace(-limit, limit, width - 40)[None, :].repeat(10, 0), limit)
    legend[22:32, 20 : width - 20] = ramp
    what = "zoom" if key == "divergence" else "rotation, + counter-clockwise"
    font = cv2.FONT_HERSHEY_SIMPLEX
    cv2.putText(
        legend,
        f"{key} ({what}), {m.tile}-px tiles",
        (6, 15),
        font,
        0.42,
        (0, 0, 0),
        1,
        cv2.LINE_AA,
    )
    cv2.putText(legend, f"{-limit:.3g}", (4, 43), font, 0.36, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(
        legend,
        f"+{limit:.3g} per frame",
        (width - 118, 43),
        font,
        0.36,
        (0, 0, 0),
        1,
        cv2.LINE_AA,
    )
    cv2.putText(
        legend,
        f"arrow: {longest:.2f} px/frame = 0.9 tile",
        (width // 2 - 90, 43),
        font,
        0.36,
        (0, 0, 0),
        1,
        cv2.LINE_AA,
    )
    return np.concatenate([base, legend], axis=0)
