"""Rendering: preset → parameter schedule → per-frame filter → frame stream → writer.

Every output frame is filtered from the *input* (as in the paper), never from the previous
frame. Frames are produced, filtered and written one at a time, so memory stays bounded by a
few frames whatever the length of the animation.
"""

from __future__ import annotations

import itertools
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from .errors import InputError, MotionfxError
from .imaging import check_image
from .presets import FrameFlow, Preset, resolve_preset

#: Largest input frame accepted, in pixels (``--max-pixels``).
DEFAULT_MAX_PIXELS = 50_000_000


@dataclass(frozen=True)
class RenderSummary:
    """What :func:`render` wrote."""

    frames: int
    size: tuple[int, int]
    seconds: float
    output: Path

    def __str__(self) -> str:
        w, h = self.size
        return f"{self.frames} frames, {w}x{h}, {self.seconds:.2f} s -> {self.output}"


def as_preset(preset: Preset | str | Path) -> Preset:
    """A :class:`Preset` from itself, a bundled preset name or a path."""
    return preset if isinstance(preset, Preset) else resolve_preset(preset)


def parse_size(text: str) -> tuple[int, int]:
    """``"WxH"`` → (W, H), both positive integers."""
    try:
        w, h = (int(part) for part in str(text).lower().split("x"))
    except ValueError:
        raise InputError(f"size {text!r} must be WxH with two positive integers, e.g. 640x480") from None
    if w <= 0 or h <= 0:
        raise InputError(f"size {text!r} must be WxH with two positive integers, e.g. 640x480")
    return w, h


def _premultiplied(op, image: np.ndarray) -> np.ndarray:
    """Apply the linear per-frame ``op`` to a BGRA image with premultiplied alpha.

    Colour and coverage move together (a transparent pixel contributes no colour), then the
    colour is divided back by the filtered alpha.
    """
    info = np.iinfo(image.dtype) if image.dtype.kind == "u" else None
    scale = float(info.max) if info else 1.0
    img = image.astype(np.float32)
    alpha = img[..., 3:4] / scale
    pre = np.concatenate([img[..., :3] * alpha, img[..., 3:4]], axis=-1)
    out = op(pre)
    a = np.clip(out[..., 3:4] / scale, 0.0, 1.0)
    colour = np.where(a > 1e-6, out[..., :3] / np.maximum(a, 1e-6), 0.0)
    res = np.concatenate([colour, a * scale], axis=-1)
    if info:
        return np.clip(np.rint(res), 0, info.max).astype(image.dtype)
    return res.astype(image.dtype)


def render_frame(image: np.ndarray, frame: FrameFlow, method: str, n_frames: int,
                 options: dict | None = None) -> np.ndarray:
    """One output frame: ``method`` applied to ``image`` with the flows of ``frame``.

    A 4-channel image is filtered with premultiplied alpha (:func:`_premultiplied`).
    """
    from .baselines import apply_method

    def op(img: np.ndarray) -> np.ndarray:
        return apply_method(method, img, frame.x, frame.y, frame.index, n_frames, options)

    image = check_image(image)
    if image.ndim == 3 and image.shape[2] == 4 and not frame.is_identity:
        return _premultiplied(op, image)
    return op(image)


def _resize(image: np.ndarray, size: tuple[int, int] | None) -> np.ndarray:
    if size is None or (image.shape[1], image.shape[0]) == tuple(size):
        return image
    shrink = size[0] * size[1] < image.shape[0] * image.shape[1]
    return cv2.resize(image, tuple(size), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_CUBIC)


@dataclass
class _Source:
    """The input: a still image (repeated for each schedule frame) or a video's frames."""

    frames: Iterable[np.ndarray]
    size: tuple[int, int]
    still: bool  # a still image: as many frames as the schedule
    count: int | None  # frames of a video, when it tells
    fps: float | None
    close: Callable[[], None] = lambda: None


def _open_source(input, size, max_pixels) -> _Source:
    from . import video_io

    if isinstance(input, np.ndarray):
        image = _resize(check_image(input, "input"), size)
        return _Source(itertools.repeat(image), (image.shape[1], image.shape[0]), True, None, None)
    path = Path(input)
    if video_io.is_video(path):
        video = video_io.open_video(path, max_pixels=max_pixels)
        w, h = size or video.size
        frames = (_resize(f, size) for f in video)
        return _Source(frames, (w, h), False, video.frame_count, video.fps, video.close)
    image = _resize(video_io.read_image(path, max_pixels=max_pixels), size)
    return _Source(itertools.repeat(image), (image.shape[1], image.shape[0]), True, None, None)


def render_frames(
    preset: Preset | str | Path,
    input: str | Path | np.ndarray | None = None,
    *,
    method: str | None = None,
    size: tuple[int, int] | None = None,
    max_pixels: int = DEFAULT_MAX_PIXELS,
) -> Iterator[np.ndarray]:
    """Generate the rendered frames of ``preset`` one at a time.

    Parameters
    ----------
    preset : Preset, str or Path
        A loaded preset, a bundled preset's name (``zoom-in``) or a preset file.
    input : path or ndarray, optional
        An image (each schedule frame is filtered from it), a video (the schedule is applied to
        its successive frames, repeating), or an array. Default: the preset's sample.
    method : str, optional
        Overrides the preset's ``method`` (green, exact, acha-peleg, martinsen, freeman).
    size : (W, H), optional
        Resize the input to this size first. The schedule is always scaled from the preset's
        ``reference_size`` to the size actually rendered.

    Yields
    ------
    ndarray
        Frames of the input's dtype and channel count.
    """
    preset = as_preset(preset)
    source = _open_source(preset.sample if input is None else input, size, max_pixels)
    try:
        yield from _frames(preset, source, method or preset.method)
    finally:
        source.close()


def _frames(preset: Preset, source: _Source, method: str) -> Iterator[np.ndarray]:
    schedule = preset.schedule(source.size)
    options = preset.method_options(method)
    n = len(schedule)
    frames = itertools.islice(source.frames, n) if source.still else source.frames
    for k, image in enumerate(frames):  # a video repeats the schedule
        yield render_frame(image, schedule[k % n], method, n, options)


def default_output(preset: Preset, suffix: str = ".mp4") -> Path:
    """``out/<preset>.mp4`` in the current directory."""
    return Path("out") / f"{preset.name}{suffix}"


def render(
    preset: Preset | str | Path,
    input: str | Path | np.ndarray | None = None,
    output: str | Path | None = None,
    *,
    fps: float | None = None,
    method: str | None = None,
    size: tuple[int, int] | None = None,
    quiet: bool = True,
    overwrite: bool = True,
    max_pixels: int = DEFAULT_MAX_PIXELS,
) -> RenderSummary:
    """Render ``preset`` to ``output`` (format from its extension) and return a summary.

    The output is written to a temporary file beside the target and renamed when complete; on
    any error or interruption the temporary file is removed and an existing target is kept.
    ``fps`` defaults to the input video's rate, else the preset's. A progress bar is shown
    on a terminal unless ``quiet``.
    """
    from . import video_io

    preset = as_preset(preset)
    out_path = Path(output) if output is not None else default_output(preset)
    if fps is not None and not (fps > 0 and np.isfinite(fps)):
        raise MotionfxError(f"fps must be a positive number, got {fps}")
    t0 = time.perf_counter()
    source = _open_source(preset.sample if input is None else input, size, max_pixels)
    try:
        rate = fps or source.fps or preset.fps
        total = len(preset.schedule()) if source.still else source.count
        progress = None
        if not quiet and sys.stderr.isatty():
            from tqdm import tqdm

            progress = tqdm(total=total, unit="frame", desc=preset.name, leave=False)
        with video_io.open_writer(out_path, rate, overwrite=overwrite, loop=preset.loop) as writer:
            for frame in _frames(preset, source, method or preset.method):
                writer.write(frame)
                if progress is not None:
                    progress.update()
            written = writer.frames_written
        if progress is not None:
            progress.close()
    finally:
        source.close()
    return RenderSummary(written, source.size, time.perf_counter() - t0, out_path)
