"""Rendering: preset → parameter schedule → per-frame filter → frame stream → writer.

Every output frame is filtered from the *input* (as in the paper), never from the previous
frame. Frames are produced, filtered and written one at a time, so memory stays bounded by a
few frames whatever the length of the animation.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import queue
import re
import sys
import threading
import time
from collections.abc import Callable, Generator, Iterable, Iterator, Sequence, Sized
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np

from .. import io as media
from ..engine.imaging import check_image, full_scale, restore_dtype, to_float
from ..errors import InputError, MotionfxError, OutputError
from ..io import DEFAULT_MAX_PIXELS
from ..presets import (
    MAX_FPS,
    MAX_FRAMES,
    METHODS,
    MIN_FPS,
    FrameFlow,
    Preset,
    region_mask,
    resolve_preset,
)
from .composite import composite

#: The methods of a comparison, in tile order after the input.
COMPARE_METHODS = METHODS


@dataclass(frozen=True)
class RenderSummary:
    """What :func:`render` wrote: frame count, frame size (W, H), seconds, first output, and
    notes for the user (e.g. that a format could not keep the input's audio)."""

    frames: int
    size: tuple[int, int]
    seconds: float
    output: Path
    notes: tuple[str, ...] = ()

    def __str__(self) -> str:
        w, h = self.size
        frames = "1 frame" if self.frames == 1 else f"{self.frames} frames"
        return f"{frames}, {w}x{h}, {self.seconds:.2f} s -> {self.output}"


def as_preset(preset: Preset | dict | str | Path) -> Preset:
    """A :class:`Preset` from itself, a preset name, a path or a plain dict
    (:func:`~motionfx.presets.resolve_preset`)."""
    return resolve_preset(preset)


def parse_size(text: str) -> tuple[int, int]:
    """``"WxH"`` → (W, H), both positive integers (ASCII digits: ``int()`` alone would also
    take ``" 1\n"``, ``"1_0"`` and other scripts' digits)."""
    match = re.fullmatch(r"([0-9]{1,9})[xX]([0-9]{1,9})", str(text))
    if match is None:
        raise InputError(f"size {text!r} must be WxH with two positive integers, e.g. 640x480")
    w, h = int(match[1]), int(match[2])
    if w <= 0 or h <= 0:
        raise InputError(f"size {text!r} must be WxH with two positive integers, e.g. 640x480")
    return w, h


def _premultiplied(op, image: np.ndarray) -> np.ndarray:
    """Apply the linear per-frame ``op`` to a BGRA image with premultiplied alpha.

    Colour and coverage move together (a transparent pixel contributes no colour), then the
    colour is divided back by the filtered alpha. Full coverage is
    :func:`motionfx.engine.imaging.full_scale` of the dtype (255 for 8-bit and float images). Where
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


def render_frame(
    image: np.ndarray, frame: FrameFlow, method: str, n_frames: int, options: dict | None = None
) -> np.ndarray:
    """One output frame: ``method`` applied to ``image`` with the flows of ``frame``.

    A 4-channel image is filtered with premultiplied alpha (:func:`_premultiplied`). A frame
    that rotates or shears (:meth:`FrameFlow.affine_flow`) is rendered by its whole flow
    (A, b) of eq. (16); a method that cannot render it, or a map the decomposition refuses at
    this size, raises :class:`~motionfx.errors.MotionfxError` (one line).
    """
    from ..engine.baselines import apply_method

    affine = frame.affine_flow()

    def op(img: np.ndarray) -> np.ndarray:
        if affine is None:
            return apply_method(method, img, frame.x, frame.y, frame.index, n_frames, options)
        try:
            return apply_method(
                method, img, None, None, frame.index, n_frames, options, affine=affine
            )
        except ValueError as exc:
            raise MotionfxError(f"frame {frame.index}: {exc}") from None

    image = check_image(image)
    if image.ndim == 3 and image.shape[2] == 4 and not frame.is_identity:
        return _premultiplied(op, image)
    return op(image)


def _resize(image: np.ndarray, size: tuple[int, int] | None) -> np.ndarray:
    if size is None or (image.shape[1], image.shape[0]) == tuple(size):
        return image
    shrink = size[0] * size[1] < image.shape[0] * image.shape[1]
    return cv2.resize(
        image, tuple(size), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_CUBIC
    )


@dataclass
class _Source:
    """The input: a still image (repeated for each schedule frame), a video's or an image
    sequence's frames. ``frames`` yields (image, time): the time (s from the first frame) of a
    video frame, None for stills and sequences (their rate is the output's)."""

    frames: Iterable[tuple[np.ndarray, Fraction | None]]
    size: tuple[int, int]
    still: bool  # a still image: as many frames as the schedule
    count: int | None  # frames of a video, when it tells
    fps: float | None
    close: Callable[[], None] = lambda: None
    paths: tuple[Path, ...] = ()  # the files read (an output must not be one of them)
    audio: media.AudioTrack | None = None
    time_base: Fraction | None = None  # of a video's timestamps (kept in the output)
    duration: Fraction | None = None
    view_size: tuple[int, int] | None = None  # a viewport preset's requested size (--size)
    colour: media.Colour | None = None  # a video's colour properties (kept in the output)


def _open_source(
    input, size, max_pixels, fps: float | None = None, viewport: bool = False, trim=None
) -> _Source:
    """The input as a frame source. ``fps`` resamples a video to that rate, keeping its
    duration (FFmpeg's ``-r``); for stills and sequences it is only the output's rate. With
    ``viewport`` the frames keep their full resolution and ``size`` is the view's. ``trim``
    (start, end) in seconds keeps that window of a video (:func:`motionfx.io.open_video`)."""
    if viewport:
        if size is not None:
            _open_source(np.zeros((1, 1), np.uint8), size, max_pixels)  # the pixel limit
        source = _open_source(input, None, max_pixels, fps, trim=trim)
        source.view_size = size
        return source
    # The pixel limit bounds the frames filtered, so it holds for a requested size too.
    if size is not None and max_pixels is not None and size[0] * size[1] > max_pixels:
        raise InputError(
            f"size {size[0]}x{size[1]} = {size[0] * size[1]} pixels is over the "
            f"limit of {max_pixels} pixels (max_pixels)"
        )
    if hasattr(input, "read"):  # a stream (-i -): copied to a file first, removed at close
        return _spooled(input, size, max_pixels, fps, trim)
    if trim is not None and not _is_video_file(input):
        raise InputError(
            f"{_shown(input)}: trimming (-ss, -t, --to) is for a video input, not an image, "
            "a sequence or frames in memory"
        )
    if _is_container(input):
        return _container_source(input, size, max_pixels)
    if (isinstance(input, np.ndarray) and input.ndim == 4) or (
        not isinstance(input, (np.ndarray, str, bytes, Path)) and isinstance(input, Iterable)
    ):
        return _frames_source(input, size, max_pixels)
    if isinstance(input, np.ndarray):
        image = _resize(check_image(input, "input"), size)
        return _Source(
            itertools.repeat((image, None)), (image.shape[1], image.shape[0]), True, None, None
        )
    path = Path(os.fsdecode(input))
    if media.is_sequence(path):
        seq = media.open_sequence(path, max_pixels=max_pixels)
        w, h = size or seq.size
        frames = ((_resize(f, size), t) for f, t in seq.timed())
        files = tuple(seq.files)
        return _Source(frames, (w, h), False, seq.frame_count, None, frames.close, (path, *files))
    if media.is_video(path):
        video = media.open_video(path, max_pixels=max_pixels, trim=trim)
        w, h = size or video.size
        timed = video.timed()
        count = video.frame_count
        if fps is not None:
            # Resampling trusts the video's timestamps: a few frames whose last one is at
            # 100000 s would ask for millions. The schedule's bound holds here too.
            count = round(video.duration * Fraction(fps)) if video.duration else None
            if count is not None and count > MAX_FRAMES:
                video.close()
                raise InputError(
                    f"{path}: --fps {fps:g} over its {float(video.duration or 0):g} s makes "
                    f"{count} frames, more than {MAX_FRAMES} (the schedule's limit)"
                )
            timed = media.resample(timed, fps, video.duration, limit=MAX_FRAMES, name=str(path))
        frames = ((_resize(f, size), t) for f, t in timed)

        def close() -> None:  # closing the generator closes the file it iterates
            frames.close()
            video.close()

        return _Source(
            frames,
            (w, h),
            False,
            count,
            video.fps,
            close,
            (path,),
            video.audio,
            None if fps is not None else video.time_base,
            video.duration,
            colour=video.colour,
        )
    image = _resize(media.read_image(path, max_pixels=max_pixels), size)
    return _Source(
        itertools.repeat((image, None)),
        (image.shape[1], image.shape[0]),
        True,
        None,
        None,
        paths=(path,),
    )


def _is_container(input) -> bool:
    """Whether ``input`` is an open PyAV input container (``av.open(...)``)."""
    return type(input).__name__ == "InputContainer" and hasattr(input, "demux")


def _checked_frames(frames: Iterable, size, max_pixels) -> Iterator[np.ndarray]:
    for k, frame in enumerate(frames):
        image = check_image(frame, f"input frame {k}")
        media.check_pixels(Path("<frames>"), image.shape[1], image.shape[0], max_pixels, "a frame")
        yield _resize(image, size)


def _frames_source(frames: Iterable, size, max_pixels) -> _Source:
    """An ndarray stack (N, H, W[, C]) or any iterable of frames: a video at the output's rate
    (``fps``, else the preset's); the schedule repeats over its frames."""
    count = len(frames) if isinstance(frames, Sized) else None
    checked = _checked_frames(frames, size, max_pixels)
    first = next(checked, None)
    if first is None:
        raise InputError("the input holds no frames")
    timed = ((image, None) for image in itertools.chain([first], checked))
    return _Source(timed, (first.shape[1], first.shape[0]), False, count, None, timed.close)


def _container_source(container, size, max_pixels) -> _Source:
    """The first video stream of an open PyAV container, with its timestamps (the caller
    keeps it open and closes it)."""
    if not container.streams.video:
        raise InputError("the PyAV container has no video stream")
    stream = container.streams.video[0]
    base = Fraction(stream.time_base) if stream.time_base else Fraction(1, 90000)
    rate = stream.average_rate or stream.guessed_rate

    def decoded() -> Generator[tuple[np.ndarray, Fraction | None], None, None]:
        start, last = None, None
        for packet in container.demux(stream):
            for frame in packet.decode():
                image = _resize(frame.to_ndarray(format="bgr24"), size)
                pts = frame.pts if frame.pts is not None else 0
                start = pts if start is None else start
                t = (pts - start) * base
                if last is not None and t <= last:
                    t = last + base
                last = t
                yield image, t

    timed: Generator[tuple[np.ndarray, Fraction | None], None, None] = decoded()
    first = next(timed, None)
    if first is None:
        raise InputError("the PyAV container has no frame that can be decoded")
    image = first[0]
    media.check_pixels(Path("<container>"), image.shape[1], image.shape[0], max_pixels, "a frame")
    frames = itertools.chain([first], timed)
    return _Source(
        frames,
        (image.shape[1], image.shape[0]),
        False,
        stream.frames or None,
        float(rate) if rate else None,
        timed.close,
        time_base=base,
    )


def _shown(input) -> str:
    return os.fsdecode(input) if isinstance(input, (str, bytes, Path)) else "the input"


def _spooled(stream, size, max_pixels, fps, trim=None) -> _Source:
    from ..io.pipe import Spool

    spool = Spool(stream)
    try:
        source = _open_source(spool.path, size, max_pixels, fps, trim=trim)
    except BaseException:
        spool.close()
        raise
    inner = source.close

    def close() -> None:
        try:
            inner()
        finally:
            spool.close()

    source.close = close
    source.paths = ()
    return source


def render_frames(
    preset: Preset | dict | str | Path,
    input=None,
    *,
    method: str | None = None,
    size: tuple[int, int] | None = None,
    max_pixels: int = DEFAULT_MAX_PIXELS,
    fps: float | None = None,
    timestamps: bool = False,
    trim: tuple[float, float | None] | None = None,
) -> Iterator:
    """Generate the rendered frames of ``preset`` one at a time.

    Parameters
    ----------
    preset : Preset, dict, str or Path
        A loaded preset, a preset's name (``zoom-in``), a preset file, or a plain dict
        (validated as a file is).
    input : path, ndarray, iterable of ndarrays, PyAV container or binary file, optional
        An image (each schedule frame is filtered from it), a video (the schedule is applied to
        its successive frames, repeating), an image as an array (H, W[, C]), a stack of frames
        (N, H, W[, C]) or any iterable of frames (a video at ``fps``), an open PyAV input
        container (its first video stream, with its timestamps), or a readable binary file
        (copied to a temporary file first). Default: the preset's sample.
    method : str, optional
        Overrides the preset's ``method`` (green, exact, acha-peleg, martinsen, freeman).
    size : (W, H), optional
        Resize the input to this size first. The schedule is always scaled from the preset's
        ``reference_size`` to the size actually rendered.
    fps : float, optional
        The rate of frames without times (default the input's, else the preset's).
    timestamps : bool, optional
        Yield (frame, seconds) pairs.
    trim : (float, float or None), optional
        A video input's window [start, end) in seconds (FFmpeg's ``-ss``/``-to``), frame
        accurate; times count from its first frame (:func:`motionfx.io.open_video`).

    Yields
    ------
    ndarray
        Frames of the input's dtype and channel count.

    Examples
    --------
    >>> from motionfx import render_frames
    >>> frames = render_frames("zoom-in")            # a generator: one frame at a time
    >>> first = next(frames)
    >>> first.shape, first.dtype
    ((128, 128, 3), dtype('uint8'))
    >>> 1 + sum(1 for _ in frames)
    16
    >>> [round(t, 3) for _, t in render_frames("zoom-in", timestamps=True)][:3]  # 12 fps
    [0.0, 0.083, 0.167]
    """
    preset = as_preset(preset)
    source = _open_source(
        preset.sample if input is None else input,
        size,
        max_pixels,
        fps,
        viewport=preset.uses_viewport,
        trim=trim,
    )
    step = 1 / Fraction(fps or source.fps or preset.fps).limit_denominator(1_000_000)
    try:
        for k, (image, t) in enumerate(_frames(preset, source, method or preset.method)):
            yield (image, float(k * step if t is None else t)) if timestamps else image
    finally:
        source.close()


def _scheduled(
    preset: Preset,
    source: _Source,
    only: int | None = None,
) -> Iterator[tuple[np.ndarray, FrameFlow, int, Fraction | None]]:
    """(input frame, its schedule frame, schedule length, time): once through the schedule
    for a still image, the schedule repeating over a video's frames. With ``only``, just
    output frame ``only`` (the frames before it are read, not filtered)."""
    schedule = preset.schedule(source.size)
    n = len(schedule)
    frames = itertools.islice(source.frames, n) if source.still else source.frames
    for k, (image, t) in enumerate(frames):
        if only is not None and k != only:
            continue
        yield image, schedule[k % n], n, t
        if only is not None:
            return


def _frames(
    preset: Preset, source: _Source, method: str, only: int | None = None
) -> Iterator[tuple[np.ndarray, Fraction | None]]:
    check_affine_method(preset, method)
    if preset.uses_viewport:  # camera moves: views of the full-resolution input
        from .camera import camera_frames

        n = len(preset.schedule())
        frames = itertools.islice(source.frames, n) if source.still else source.frames
        yield from camera_frames(preset, frames, method, source.view_size, render_frame, only)
        return
    options = preset.method_options(method)
    if preset.is_plain:
        for image, frame, n, t in _scheduled(preset, source, only):
            yield render_frame(image, frame, method, n, options), t
        return
    # Layers and regions: masks made once per frame size.
    schedules = preset.layer_schedules(source.size)
    masks: dict[tuple[int, int], list[np.ndarray | None]] = {}
    for image, frame, n, t in _scheduled(preset, source, only):
        size = (image.shape[1], image.shape[0])
        if size not in masks:
            masks[size] = layer_masks(preset, size)
        layers = [schedule[frame.index] for schedule in schedules]
        yield render_layers(image, layers, masks[size], method, n, options), t


def check_affine_method(preset: Preset, method: str) -> None:
    """Refuse, before any frame, a method that cannot render the preset's rotation or shear
    (``acha-peleg``, ``martinsen``: they blur along one axis or ray)."""
    from ..presets.affine import AFFINE_METHODS

    if preset.is_affine and method not in AFFINE_METHODS:
        raise MotionfxError(
            f"{preset.name}: method {method!r} renders separable flows (x, y) only, and this "
            f"preset rotates or shears (rotate, shear, u2, v1); allowed: "
            f"{', '.join(AFFINE_METHODS)}"
        )


def layer_masks(preset: Preset, size: tuple[int, int]) -> list[np.ndarray | None]:
    """Each layer's region mask on an image of ``size`` (W, H); None for a layer without a
    region (the whole frame). See :func:`motionfx.presets.region_mask`."""
    return [
        None if layer.region is None else region_mask(layer.region, size, preset.reference_size)
        for layer in preset.layers
    ]


def render_layers(
    image: np.ndarray,
    frames: Sequence[FrameFlow],
    masks: Sequence[np.ndarray | None],
    method: str,
    n_frames: int,
    options: dict | None = None,
) -> np.ndarray:
    """One output frame of a preset with layers or regions: every layer's frame filtered from
    ``image`` and composited in order over the result so far through its mask
    (:func:`motionfx.rendering.composite.composite`: the input, exactly, where no region covers).

    ``frames`` holds each layer's schedule entry for this output frame
    (:meth:`Preset.layer_schedules`), ``masks`` each layer's mask (:func:`layer_masks`).
    """
    result, owned = image, False  # owned: result is a copy of our own, written in place
    boxes = [None if mask is None else mask_box(mask) for mask in masks]
    in_box = _filter_in_boxes(image, frames, boxes, method, options)
    whole: dict = {}  # a frame's whole filtered image, shared by the layers with its flows
    for frame, mask, box, boxed in zip(frames, masks, boxes, in_box):
        if box is not None and box[0].stop == 0:
            continue  # a mask of zeros: the result so far, as compositing it would give
        if mask is not None and box is not None and boxed:
            # the Green's filter inside the box only, on what the box depends on (bit for bit)
            from ..engine.window import green_filter_box  # late: it loads the compiled kernels

            inside = green_filter_box(image, frame.x, frame.y, box)
        else:
            # an identity frame is the input itself: composited too (it covers the layers below)
            if frame.is_identity:
                filtered = image
            elif _shared(frame, method) and (frame.x, frame.y) in whole:
                filtered = whole[(frame.x, frame.y)]
            else:
                filtered = render_frame(image, frame, method, n_frames, options)
                if _shared(frame, method):  # the same flows give the same frame
                    whole[(frame.x, frame.y)] = filtered
            if mask is None or box is None:
                result, owned = filtered, False
                continue
            inside = filtered[box]
        if not owned:
            result, owned = result.copy(), True
        # Outside its box the mask is 0 and the composite is the base: only the box is blended.
        result[box] = composite(result[box], inside, mask[box])
    return result


def _filter_in_boxes(
    image: np.ndarray,
    frames: Sequence[FrameFlow],
    boxes: Sequence,
    method: str,
    options: dict | None,
) -> list[bool]:
    """For each layer, whether its frame is filtered on its box's dependency box alone
    (:func:`motionfx.engine.window.green_filter_box`) rather than taken from the whole filtered
    frame. Both give the same bits inside the box; the layers that share their flows share one
    whole frame, so a group whose dependency boxes add up to more than half the frame's two
    passes is filtered whole, once."""
    from ..engine.window import dependency_box

    boxed = [
        box is not None and box[0].stop > 0 and _boxed(image, frame, method, options)
        for frame, box in zip(frames, boxes)
    ]
    cost: dict = {}
    for k, (frame, box) in enumerate(zip(frames, boxes)):
        if boxed[k]:
            rows, cols = dependency_box(image.shape, frame.x, frame.y, box)
            area = (rows.stop - rows.start) * (cols.stop - cols.start + box[1].stop - box[1].start)
            cost[(frame.x, frame.y)] = cost.get((frame.x, frame.y), 0) + area
    # a box's two passes cost about twice a whole frame's per pixel (short lines, the copies;
    # 16 layers of 1 % about the frame's centre: 1.7 frames boxed where the whole took 1)
    frame_cost = image.shape[0] * image.shape[1]
    return [boxed[k] and cost[(frame.x, frame.y)] < frame_cost for k, frame in enumerate(frames)]


def _shared(frame: FrameFlow, method: str) -> bool:
    """Whether a layer's whole filtered frame is determined by its separable flows (x, y) and
    can be shared with the other layers of the same output frame that have them."""
    return method == "green" and frame.affine_flow() is None


def _boxed(image: np.ndarray, frame: FrameFlow, method: str, options: dict | None) -> bool:
    """Whether a layer's frame is filtered in its box only: the Green's filter of a moving
    separable frame without alpha (premultiplied alpha filters the whole frame, as
    render_frame does), at the plain sampling (``oversample`` and a rotation or shear take
    render_frame's whole-frame path)."""
    return (
        method == "green"
        and not frame.is_identity
        and frame.affine_flow() is None
        and (options or {}).get("oversample", 1) == 1
        and not (image.ndim == 3 and image.shape[2] == 4)
    )


_BOXES: dict[int, tuple[np.ndarray, tuple[slice, slice]]] = {}


def mask_box(mask: np.ndarray) -> tuple[slice, slice]:
    """The (rows, columns) slices of the smallest box holding every non-zero weight of
    ``mask``; ``(slice(0, 0), slice(0, 0))`` for a mask of zeros. Cached for the masks of a
    render (the same arrays every frame).

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx.rendering.pipeline import mask_box
    >>> m = np.zeros((4, 6), np.float32); m[1, 2] = 0.5; m[2, 4] = 1.0
    >>> mask_box(m)
    (slice(1, 3, None), slice(2, 5, None))
    """
    hit = _BOXES.get(id(mask))
    if hit is not None and hit[0] is mask:
        return hit[1]
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        box = (slice(0, 0), slice(0, 0))
    else:
        box = (slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1))
    if len(_BOXES) >= 256:
        _BOXES.clear()
    _BOXES[id(mask)] = (mask, box)
    return box


def _opaque(image: np.ndarray) -> np.ndarray:
    """The colour channels of a BGRA frame (comparison tiles are BGR)."""
    return image[..., :3] if image.ndim == 3 and image.shape[2] == 4 else image


def default_output(preset: Preset, suffix: str = ".mp4") -> Path:
    """``out/<preset>.mp4`` in the current directory."""
    return Path("out") / f"{preset.name}{suffix}"


@dataclass(frozen=True)
class Encoding:
    """How outputs are encoded (see :func:`motionfx.io.open_writer`): ``codec`` and
    ``quality`` for .mp4/.webm (quality also for .webp), ``compression_level`` for PNG
    frames, ``audio`` False to drop an input video's audio, ``format`` the container of a
    stream output (``-o -``: matroska, mp4, nut, yuv4mpegpipe), ``pix_fmt`` a video's pixel
    format (yuv420p, yuv420p10le)."""

    codec: str | None = None
    quality: float | None = None
    compression_level: int | None = None
    audio: bool = True
    format: str | None = None
    pix_fmt: str | None = None


def write_frames(
    frames: Iterable[np.ndarray | tuple[np.ndarray, Fraction | None]],
    outputs: Sequence[str | Path],
    fps: float,
    *,
    total: int | None = None,
    desc: str = "",
    quiet: bool = True,
    overwrite: bool = True,
    loop: bool = True,
    encoding: Encoding = Encoding(),
    audio: media.AudioTrack | None = None,
    time_base: Fraction | None = None,
    duration: Fraction | None = None,
    colour: media.Colour | None = None,
    notes: list[str] | None = None,
) -> tuple[int, tuple[int, int] | None]:
    """Write one frame stream to every path of ``outputs`` at once.

    ``frames`` yields arrays, or (array, time in s) pairs to keep an input's timestamps.
    Returns the number of frames written and their (W, H). The frames are encoded on a helper
    thread while the next one is computed (at most two wait), so a yielded array must not be
    modified afterwards.

    Every writer opens (and checks its target) before the first frame is computed, and
    commits atomically only when the whole stream has been written and checked: on an error
    or an interruption each removes its temporary output and leaves an existing target
    untouched.
    """
    progress = None
    if not quiet and _is_terminal(sys.stderr):
        from tqdm import tqdm

        progress = tqdm(total=total, unit="frame", desc=desc, leave=False)
    try:
        with contextlib.ExitStack() as stack:
            writers = []
            for path in outputs:
                kind = media.output_kind(path)
                video = kind in media.VIDEO_KINDS or kind == media.PIPE
                writers.append(
                    stack.enter_context(
                        media.open_writer(
                            path,
                            fps,
                            overwrite=overwrite,
                            loop=loop,
                            codec=encoding.codec if video else None,
                            quality=encoding.quality if video or kind == "webp" else None,
                            compression_level=encoding.compression_level if kind == "png" else None,
                            audio=audio if video and encoding.audio else None,
                            time_base=time_base if video else None,
                            format=encoding.format if kind == media.PIPE else None,
                            pix_fmt=encoding.pix_fmt,
                            **(dict(colour=colour) if kind in media.VIDEO_KINDS else {}),
                        )
                    )
                )
            encoder = _Encoder(writers, progress)
            try:
                for item in frames:
                    frame, t = item if isinstance(item, tuple) else (item, None)
                    encoder.put(frame, t)
            finally:
                encoder.join()  # no writer is closed or aborted while the helper writes
            encoder.check()
            for writer in writers:
                if duration is not None:
                    writer.end_time = duration
                if writer.alpha_dropped and notes is not None:
                    notes.append(
                        f"{writer.path}: its format has no alpha: the frames were composited "
                        "over black (alpha is kept in .webm VP9, .webp, .apng and PNG frames)"
                    )
            return writers[0].frames_written, writers[0].size
    finally:
        if progress is not None:
            progress.close()


class _Encoder:
    """Writes frames to the writers on a helper thread, while the caller computes the next.

    The filter's kernels and the encoders (OpenCV's colour conversion, PyAV's encode) release
    the GIL, so frame k+1 is filtered while frame k is encoded. At most ``depth`` frames wait in
    the queue (memory stays a few frames); frames are written in order, by this one thread. An
    error in a writer stops the writing and is raised in the caller at its next frame or at
    :meth:`check`. The caller must :meth:`join` before it closes or aborts the writers.
    """

    def __init__(self, writers: Sequence[media.FrameWriter], progress, depth: int = 2) -> None:
        self._writers = writers
        self._progress = progress
        self._queue: queue.Queue[tuple[np.ndarray, Fraction | None] | None] = queue.Queue(depth)
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="motionfx-encode", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while (item := self._queue.get()) is not None:
            if self._error is not None:
                continue  # drain what the caller queued before it saw the error
            frame, t = item
            try:
                for writer in self._writers:
                    writer.write(frame, t)
                if self._progress is not None:
                    self._progress.update()
            except BaseException as err:  # raised again in the caller
                self._error = err

    def put(self, frame: np.ndarray, t: Fraction | None) -> None:
        """Queue one frame (blocks while ``depth`` frames wait)."""
        self.check()
        self._queue.put((frame, t))

    def join(self) -> None:
        """Let the helper write what is queued (or drop it after an error) and stop."""
        if self._thread.is_alive():
            self._queue.put(None)
            self._thread.join()

    def check(self) -> None:
        """Raise the writers' error, if one happened."""
        if self._error is not None:
            raise self._error


def _is_terminal(stream) -> bool:
    try:
        return stream is not None and stream.isatty()
    except (ValueError, OSError):  # closed
        return False


def _is_video_file(input) -> bool:
    """Whether ``input`` names a video file (not an array, an image or an image sequence)."""
    return isinstance(input, (str, Path)) and not media.is_sequence(input) and media.is_video(input)


def _render_still(preset, input, output, frame, method, size, overwrite, max_pixels, trim=None):
    if output is None:
        output = Path("out") / f"{preset.name}-frame{frame}.png"
    if not isinstance(output, (str, Path)):
        raise OutputError("a single frame (--frame) goes to one image file")
    media.check_image_output(output, overwrite=overwrite)  # before computing
    t0 = time.perf_counter()
    source = _open_source(
        preset.sample if input is None else input,
        size,
        max_pixels,
        viewport=preset.uses_viewport,
        trim=trim,
    )
    try:
        media.check_not_input(output, list(source.paths))
        if source.still and not 0 <= frame < len(preset.schedule(source.size)):
            raise MotionfxError(
                f"frame {frame} is outside the schedule of {preset.name!r}: "
                f"0 to {len(preset.schedule(source.size)) - 1}"
            )
        image = next((img for img, _ in _frames(preset, source, method, only=frame)), None)
    finally:
        source.close()
    if image is None:
        raise MotionfxError(
            f"frame {frame} is past the end of the input ({source.count or 0} frames)"
        )
    media.write_image(output, image, overwrite=overwrite)
    return RenderSummary(
        1, (image.shape[1], image.shape[0]), time.perf_counter() - t0, Path(output)
    )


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
    encoding: Encoding = Encoding(),
    trim: tuple[float, float | None] | None = None,
) -> RenderSummary:
    """Render a comparison video: every frame a labelled grid of the input and ``methods``
    on the same schedule frame (:func:`motionfx.rendering.compare.compare_grid`). Default output:
    ``out/compare/<preset>.mp4``."""
    from .compare import check_methods

    methods = check_methods(methods)  # before the input is read
    preset = as_preset(preset)
    if output is None:
        output = Path("out") / "compare" / f"{preset.name}.mp4"
    return _render_stream(
        preset,
        input,
        output,
        fps,
        size,
        quiet,
        overwrite,
        max_pixels,
        lambda source: comparison_frames(preset, source, methods),
        encoding,
        trim=trim,
    )


def _render_stream(
    preset,
    input,
    output,
    fps,
    size,
    quiet,
    overwrite,
    max_pixels,
    make_frames,
    encoding=Encoding(),
    viewport=False,
    trim=None,
):
    if fps is not None and not (MIN_FPS <= fps <= MAX_FPS):
        raise MotionfxError(f"fps must be from {MIN_FPS:g} to {MAX_FPS:g}, got {fps}")
    outputs = (
        [default_output(preset)]
        if output is None
        else (
            [output] if isinstance(output, (str, Path)) or media.is_stream(output) else list(output)
        )
    )
    if not outputs:
        raise OutputError("no output given: name at least one file or folder")
    for path in outputs:
        media.output_kind(path)  # an unsupported extension fails before the input is read
    t0 = time.perf_counter()
    source = _open_source(
        preset.sample if input is None else input,
        size,
        max_pixels,
        fps,
        viewport=viewport,
        trim=trim,
    )
    notes = []
    try:
        for path in outputs:
            if not media.is_stream(path):
                media.check_not_input(path, list(source.paths))
        if source.audio is not None and encoding.audio:
            dropped = [
                str(p)
                for p in outputs
                if media.output_kind(p) not in media.VIDEO_KINDS
                and not (media.output_kind(p) == media.PIPE and encoding.format != "yuv4mpegpipe")
            ]
            if dropped:
                notes.append(
                    f"the input's audio was not kept in {', '.join(dropped)} (no audio "
                    "in that format; use .mp4 or .webm)"
                )
            if encoding.codec in ("mp4v", "mpeg4"):
                notes.append("the input's audio was not kept: OpenCV's mp4v writer has no audio")
        total = len(preset.schedule(source.size)) if source.still else source.count
        rate = fps or source.fps or preset.fps
        keep_times = source.time_base is not None
        written, frame_size = write_frames(
            make_frames(source),
            outputs,
            rate,
            total=total,
            desc=preset.name,
            quiet=quiet,
            overwrite=overwrite,
            loop=preset.loop != "none",
            encoding=encoding,
            audio=source.audio if encoding.codec not in ("mp4v", "mpeg4") else None,
            time_base=source.time_base if keep_times else None,
            duration=source.duration,
            colour=source.colour,
            notes=notes,
        )
    finally:
        source.close()
    if frame_size is None:  # the writers refuse to commit an empty output before this
        raise OutputError(f"{outputs[0]}: no frames were written; nothing saved")
    return RenderSummary(
        written,
        frame_size,
        time.perf_counter() - t0,
        Path("-") if media.is_stream(outputs[0]) else Path(outputs[0]),
        tuple(notes),
    )


def comparison_frames(
    preset: Preset, source: _Source, methods: Sequence[str]
) -> Iterator[tuple[np.ndarray, Fraction | None]]:
    """The grids of a comparison, input first, then each method, per schedule frame, each with
    its time or None."""
    from .compare import compare_grid, method_tiles

    if preset.uses_viewport:
        raise MotionfxError(
            f"{preset.name}: comparisons of camera moves (blur: shutter, camera:, output_size) "
            "are not available yet; render each method instead"
        )
    options = {m: preset.method_options(m) for m in methods}
    schedules = preset.layer_schedules(source.size)
    for image, frame, n, t in _scheduled(preset, source):
        if preset.is_plain:
            tiles = method_tiles(
                _opaque(image),
                methods,
                frame.x,
                frame.y,
                frame.index,
                n,
                options,
                affine=frame.affine_flow(),
            )
        else:
            tiles = _layered_tiles(preset, _opaque(image), schedules, frame.index, methods, n)
        yield compare_grid(tiles), t


def _layered_tiles(
    preset: Preset,
    image: np.ndarray,
    schedules: list[list[FrameFlow]],
    index: int,
    methods: Sequence[str],
    n: int,
) -> list[tuple[str, np.ndarray]]:
    """A comparison's tiles for a preset with layers or regions: the input, then each method
    composited through the regions as the renderer does (:func:`render_layers`)."""
    masks = layer_masks(preset, (image.shape[1], image.shape[0]))
    frames = [schedule[index] for schedule in schedules]
    from ..presets.affine import AFFINE_METHODS
    from .compare import not_available

    return [("input", image)] + [
        (f"{m}: n/a", not_available(image))
        if preset.is_affine and m not in AFFINE_METHODS
        else (m, render_layers(image, frames, masks, m, n, preset.method_options(m)))
        for m in methods
    ]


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
    (:func:`motionfx.rendering.compare.still_figure`)."""
    from .compare import check_methods, method_tiles, still_figure

    methods = check_methods(methods)
    preset = as_preset(preset)
    source = _open_source(preset.sample if input is None else input, size, max_pixels)
    try:
        schedule = preset.schedule(source.size)
        if not 0 <= frame < len(schedule):
            raise MotionfxError(
                f"frame {frame} is outside the schedule of {preset.name!r}: "
                f"0 to {len(schedule) - 1}"
            )
        image = next(iter(source.frames))[0]
    finally:
        source.close()
    image = _opaque(image)
    flows = schedule[frame]
    options = {m: preset.method_options(m) for m in methods}
    if preset.is_plain:
        tiles = method_tiles(
            image,
            methods,
            flows.x,
            flows.y,
            flows.index,
            len(schedule),
            options,
            affine=flows.affine_flow(),
        )
    else:
        schedules = preset.layer_schedules(source.size)
        tiles = _layered_tiles(preset, image, schedules, frame, methods, len(schedule))
    return still_figure(tiles, crop_fraction=0.5, zoom=2)  # crops as wide as the tiles
