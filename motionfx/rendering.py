"""Rendering: preset → parameter schedule → per-frame filter → frame stream → writer.

Every output frame is filtered from the *input* (as in the paper), never from the previous
frame. Frames are produced, filtered and written one at a time, so memory stays bounded by a
few frames whatever the length of the animation.
"""

from __future__ import annotations

import contextlib
import itertools
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from . import video_io
from .errors import InputError, MotionfxError, OutputError
from .imaging import check_image, full_scale, restore_dtype, to_float
from .presets import METHODS, FrameFlow, Preset, resolve_preset
from .video_io import DEFAULT_MAX_PIXELS  # noqa: F401  (re-exported: the CLI's default)

#: The methods of a comparison, in tile order after the input.
COMPARE_METHODS = METHODS


@dataclass(frozen=True)
class RenderSummary:
    """What :func:`render` wrote: frame count, frame size (W, H), seconds, first output."""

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
    colour is divided back by the filtered alpha. Full coverage is
    :func:`motionfx.imaging.full_scale` of the dtype (255 for 8-bit and float images). Where
    the filtered coverage is below one 8-bit level the pixel is transparent black; colour and
    alpha are clipped to [0, full scale], for floats too (a filter's ringing divided by a
    small coverage would otherwise blow up).
    """
    scale = full_scale(image.dtype)
    img = to_float(image)
    alpha = img[..., 3:4] / scale
    pre = np.concatenate([img[..., :3] * alpha, img[..., 3:4]], axis=-1)
    out = op(pre)
    a = np.clip(out[..., 3:4] / scale, 0.0, 1.0)
    visible = a >= 1.0 / 255.0
    colour = np.where(visible, np.clip(out[..., :3] / np.where(visible, a, 1.0), 0.0, scale), 0.0)
    return restore_dtype(np.concatenate([colour, a * scale], axis=-1), image.dtype)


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
    # The pixel limit bounds the frames filtered, so it holds for a requested size too.
    if size is not None and max_pixels is not None and size[0] * size[1] > max_pixels:
        raise InputError(f"size {size[0]}x{size[1]} = {size[0] * size[1]} pixels is over the "
                         f"limit of {max_pixels} pixels (max_pixels)")
    if isinstance(input, np.ndarray):
        image = _resize(check_image(input, "input"), size)
        return _Source(itertools.repeat(image), (image.shape[1], image.shape[0]), True, None, None)
    path = Path(input)
    if video_io.is_video(path):
        video = video_io.open_video(path, max_pixels=max_pixels)
        w, h = size or video.size
        frames = (_resize(f, size) for f in video)

        def close() -> None:  # closing the generator releases the capture it iterates
            frames.close()
            video.close()

        return _Source(frames, (w, h), False, video.frame_count, video.fps, close)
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


def _scheduled(preset: Preset, source: _Source) -> Iterator[tuple[np.ndarray, FrameFlow, int]]:
    """(input frame, its schedule frame, schedule length): once through the schedule for a
    still image, the schedule repeating over a video's frames."""
    schedule = preset.schedule(source.size)
    n = len(schedule)
    frames = itertools.islice(source.frames, n) if source.still else source.frames
    for k, image in enumerate(frames):
        yield image, schedule[k % n], n


def _frames(preset: Preset, source: _Source, method: str) -> Iterator[np.ndarray]:
    options = preset.method_options(method)
    for image, frame, n in _scheduled(preset, source):
        yield render_frame(image, frame, method, n, options)


def _opaque(image: np.ndarray) -> np.ndarray:
    """The colour channels of a BGRA frame (comparison tiles are BGR)."""
    return image[..., :3] if image.ndim == 3 and image.shape[2] == 4 else image


def default_output(preset: Preset, suffix: str = ".mp4") -> Path:
    """``out/<preset>.mp4`` in the current directory."""
    return Path("out") / f"{preset.name}{suffix}"


def write_frames(
    frames: Iterable[np.ndarray],
    outputs: Sequence[str | Path],
    fps: float,
    *,
    total: int | None = None,
    desc: str = "",
    quiet: bool = True,
    overwrite: bool = True,
) -> tuple[int, tuple[int, int] | None]:
    """Write one frame stream to every path of ``outputs`` at once.

    Returns the number of frames written and their (W, H).

    Every writer opens (and checks its target) before the first frame is computed, and
    commits atomically only when the whole stream has been written: on an error or an
    interruption each removes its temporary file and leaves an existing target untouched.
    """
    progress = None
    if not quiet and sys.stderr.isatty():
        from tqdm import tqdm

        progress = tqdm(total=total, unit="frame", desc=desc, leave=False)
    try:
        with contextlib.ExitStack() as stack:
            writers = [stack.enter_context(video_io.open_writer(path, fps, overwrite=overwrite))
                       for path in outputs]
            for frame in frames:
                for writer in writers:
                    writer.write(frame)
                if progress is not None:
                    progress.update()
            return writers[0].frames_written, writers[0].size
    finally:
        if progress is not None:
            progress.close()


def render(
    preset: Preset | str | Path,
    input: str | Path | np.ndarray | None = None,
    output: str | Path | Sequence[str | Path] | None = None,
    *,
    fps: float | None = None,
    method: str | None = None,
    size: tuple[int, int] | None = None,
    quiet: bool = True,
    overwrite: bool = True,
    max_pixels: int = DEFAULT_MAX_PIXELS,
) -> RenderSummary:
    """Render ``preset`` to ``output`` (format from its extension) and return a summary.

    ``output`` may be a list of paths: the frames are computed once and written to each.
    Default: ``out/<preset>.mp4``. Writes are atomic (see :func:`write_frames`). ``fps``
    defaults to the input video's rate, else the preset's. A progress bar is shown on a
    terminal unless ``quiet``.
    """
    preset = as_preset(preset)
    return _render_stream(preset, input, output, fps, size, quiet, overwrite, max_pixels,
                          lambda source: _frames(preset, source, method or preset.method))


def render_comparison(
    preset: Preset | str | Path,
    input: str | Path | np.ndarray | None = None,
    output: str | Path | Sequence[str | Path] | None = None,
    *,
    methods: Sequence[str] = COMPARE_METHODS,
    fps: float | None = None,
    size: tuple[int, int] | None = None,
    quiet: bool = True,
    overwrite: bool = True,
    max_pixels: int = DEFAULT_MAX_PIXELS,
) -> RenderSummary:
    """Render a comparison video: every frame a labelled grid of the input and ``methods``
    on the same schedule frame (:func:`motionfx.compare.compare_grid`). Default output:
    ``out/compare/<preset>.mp4``."""
    preset = as_preset(preset)
    if output is None:
        output = Path("out") / "compare" / f"{preset.name}.mp4"
    return _render_stream(preset, input, output, fps, size, quiet, overwrite, max_pixels,
                          lambda source: comparison_frames(preset, source, methods))


def _render_stream(preset, input, output, fps, size, quiet, overwrite, max_pixels, make_frames):
    if fps is not None and not (fps > 0 and np.isfinite(fps)):
        raise MotionfxError(f"fps must be a positive number, got {fps}")
    outputs = [default_output(preset)] if output is None else (
        [output] if isinstance(output, (str, Path)) else list(output))
    if not outputs:
        raise OutputError("no output given: name at least one file or folder")
    t0 = time.perf_counter()
    source = _open_source(preset.sample if input is None else input, size, max_pixels)
    try:
        total = len(preset.schedule()) if source.still else source.count
        written, frame_size = write_frames(make_frames(source), outputs,
                                           fps or source.fps or preset.fps, total=total,
                                           desc=preset.name, quiet=quiet, overwrite=overwrite)
    finally:
        source.close()
    return RenderSummary(written, frame_size, time.perf_counter() - t0, Path(outputs[0]))


def comparison_frames(preset: Preset, source: "_Source", methods: Sequence[str]) -> Iterator[np.ndarray]:
    """The grids of a comparison: input first, then each method, per schedule frame."""
    from .compare import compare_grid, method_tiles

    options = {m: preset.method_options(m) for m in methods}
    for image, frame, n in _scheduled(preset, source):
        yield compare_grid(method_tiles(_opaque(image), methods, frame.x, frame.y, frame.index,
                                        n, options))


def comparison_still(
    preset: Preset | str | Path,
    frame: int,
    input: str | Path | np.ndarray | None = None,
    *,
    methods: Sequence[str] = COMPARE_METHODS,
    size: tuple[int, int] | None = None,
    max_pixels: int = DEFAULT_MAX_PIXELS,
) -> np.ndarray:
    """The paper's Fig. 8 layout for schedule frame ``frame``: the tiles side by side, an
    enlarged crop of each tile's upper-right corner under it
    (:func:`motionfx.compare.still_figure`)."""
    from .compare import method_tiles, still_figure

    preset = as_preset(preset)
    source = _open_source(preset.sample if input is None else input, size, max_pixels)
    try:
        schedule = preset.schedule(source.size)
        if not 0 <= frame < len(schedule):
            raise MotionfxError(f"frame {frame} is outside the schedule of {preset.name!r}: "
                                f"0 to {len(schedule) - 1}")
        image = next(iter(source.frames))
    finally:
        source.close()
    image = _opaque(image)
    flows = schedule[frame]
    options = {m: preset.method_options(m) for m in methods}
    tiles = method_tiles(image, methods, flows.x, flows.y, flows.index, len(schedule), options)
    return still_figure(tiles, crop_fraction=0.5, zoom=2)  # crops as wide as the tiles
