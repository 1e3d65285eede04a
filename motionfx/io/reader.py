"""Reading videos (through FFmpeg's libraries, PyAV) and image sequences, with timestamps.

A :class:`VideoReader` yields 8-bit BGR frames with the rotation of the file's display matrix
applied, and knows each frame's presentation time: output timestamps follow the input's
(variable frame rate included), or :func:`resample` turns them into a constant rate that
keeps the duration, as FFmpeg's ``-r`` / ``fps`` filter does. An :class:`ImageSequence` reads
a folder of frames or an FFmpeg-style ``%05d`` pattern.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np

from ..errors import InputError
from .formats import (
    DEFAULT_MAX_PIXELS,
    IMAGE_EXTENSIONS,
    VIDEO_EXTENSIONS,
    Colour,
    check_pixels,
    sequence_pattern,
    stat_input,
)
from .images import read_image
from .native import FFmpegError, av, quiet_native_stderr, reason

_ROTATE = {
    90: cv2.ROTATE_90_COUNTERCLOCKWISE,
    -90: cv2.ROTATE_90_CLOCKWISE,
    270: cv2.ROTATE_90_CLOCKWISE,
    180: cv2.ROTATE_180,
    -180: cv2.ROTATE_180,
}


@dataclass(frozen=True)
class AudioTrack:
    """The audio stream of an input video: where it is and what it holds."""

    path: Path
    index: int  # stream index in the file
    codec: str  # FFmpeg's codec name (aac, opus, ...)
    start: Fraction  # the input's time (s) that the output's t = 0 corresponds to
    duration: Fraction | None = None  # the output's duration (s), to trim the audio to
    trimmed: bool = False  # cut by -ss/-t/--to: re-encoded, so that the cut is to the sample


def open_container(path: Path):
    """An input container opened from a Python file object, so that a path may hold any bytes
    (FFmpeg's own open takes UTF-8 names only)."""
    try:
        handle = open(path, "rb")
    except OSError as err:
        raise InputError(f"{path}: cannot be read: {reason(err)}") from None
    try:
        with quiet_native_stderr():
            container = av.open(handle, "r")
    except (FFmpegError, ValueError, UnicodeError, OSError):
        handle.close()
        raise InputError(
            f"{path}: cannot be opened as a video (unsupported or corrupt file; videos: "
            f"{', '.join(VIDEO_EXTENSIONS)})"
        ) from None
    return container, handle


def _seconds(value: int | None, time_base) -> Fraction | None:
    return None if value is None or time_base is None else Fraction(value) * Fraction(time_base)


class VideoReader:
    """The frames of a video file, as 8-bit BGR arrays (made by :func:`open_video`).

    Attributes
    ----------
    path : Path
    fps : float or None
        Average frame rate stored in the file, or None when the container does not give one.
    frame_count : int or None
        Number of frames as the container states it, or None when unknown. Iteration yields
        the actual frames.
    size : tuple of int
        (width, height) of the frames, after rotation.
    start : Fraction
        Presentation time (s) of the first frame; :meth:`timed` gives times relative to it.
    duration : Fraction or None
        From the first frame's start to the end of the video stream, when the file tells.
    time_base : Fraction
        The video stream's time base (timestamps are multiples of it).
    audio : AudioTrack or None
        The first audio stream, if any.
    colour : Colour
        The video's matrix, primaries, transfer and range as its decoder reports them (its
        frames are converted to BGR with that matrix and range).

    Iterating opens the file again if a previous pass has ended, so a reader can be iterated
    several times; each pass closes the file when it ends or is abandoned.
    """

    def __init__(
        self, path: Path, max_pixels: int | None, trim: tuple[float, float | None] | None = None
    ) -> None:
        self.path = path
        self._max_pixels = max_pixels
        self._trim = check_trim(trim)
        self._origin: Fraction | None = None  # the file's first frame time, before a trim
        self._open_pass: tuple | None = self._open()
        container, _, stream, first, _ = self._open_pass
        self.size = (first.shape[1], first.shape[0])
        ctx = stream.codec_context
        self.colour = Colour(
            int(ctx.colorspace or 2),
            int(ctx.color_primaries or 2),
            int(ctx.color_trc or 2),
            int(ctx.color_range or 0),
        )
        rate = stream.average_rate or stream.guessed_rate
        fps = float(rate) if rate else math.nan
        self.fps = fps if math.isfinite(fps) and 0 < fps <= 1000 else None
        self.frame_count = stream.frames if 0 < stream.frames < 2**31 else None
        self.time_base = Fraction(stream.time_base) if stream.time_base else Fraction(1, 90000)
        self.start = self._first_time
        end = None
        if stream.duration and stream.time_base:
            end = _seconds((stream.start_time or 0) + stream.duration, stream.time_base)
        elif container.duration:
            end = Fraction(container.duration, 1_000_000) + Fraction(
                container.start_time or 0, 1_000_000
            )
        if self._trim is not None:
            assert self._origin is not None, "set by _open"
            self.frame_count = None
            cut = self._trim[1]
            if cut is not None and (end is None or self._origin + cut < end):
                # Cut inside the video: it ends where its first frame left out starts, which
                # is known only once decoded; on the frame grid of the average rate (exact
                # for a constant rate), else at the cut itself.
                end = self._origin + cut
                if rate:
                    step = 1 / Fraction(rate)
                    end = self.start + math.ceil((end - self.start) / step) * step
        self.duration = end - self.start if end is not None and end > self.start else None
        self.audio = None
        for a in container.streams.audio:
            self.audio = AudioTrack(
                path,
                a.index,
                a.codec_context.name,
                self.start,
                self.duration,
                trimmed=self._trim is not None,
            )
            break

    def _open(self):
        container, handle = open_container(self.path)
        try:
            if not container.streams.video:
                raise InputError(f"{self.path}: has no video stream")
            stream = container.streams.video[0]
            stream.thread_type = "AUTO"
            declared = stream.codec_context
            if declared.width and declared.height:  # the header's size, before any decoding
                check_pixels(
                    self.path, declared.width, declared.height, self._max_pixels, "a frame"
                )
            frames = self._decode(container, stream)
            first = next(frames, None)
            if first is None:
                raise InputError(f"{self.path}: the video has no frame that can be decoded")
            check_pixels(
                self.path, first[0].shape[1], first[0].shape[0], self._max_pixels, "a frame"
            )
            if self._origin is None:
                self._origin = first[1]
            if self._trim is not None:
                first, frames = self._cut(container, stream, first, frames)
        except BaseException:
            container.close()
            handle.close()
            raise
        self._first_time = first[1]
        return container, handle, stream, first[0], frames

    def _cut(self, container, stream, first, frames):
        """The first frame and the frames after it of the trimmed window
        [origin + start, origin + end): sought to the key frame at or before the start, the
        frames before it decoded and dropped (frame-accurate, as FFmpeg's ``-ss`` before
        ``-i``)."""
        assert self._trim is not None and self._origin is not None
        start, end = self._trim
        begin = self._origin + Fraction(start)
        stop = None if end is None else self._origin + Fraction(end)
        if begin > first[1]:
            base = Fraction(stream.time_base) if stream.time_base else None
            try:
                if base is not None:
                    container.seek(math.floor(begin / base), stream=stream, backward=True)
                    frames.close()
                    frames = self._decode(container, stream)
            except (FFmpegError, ValueError, OSError):
                pass  # a container that cannot seek: decoded on from its first frame
            first = next(((f, t) for f, t in frames if t >= begin), None)
            if first is None:
                length = Fraction(container.duration or 0, 1_000_000)
                raise InputError(
                    f"{self.path}: -ss {float(start):g} s is at or past the end of the video"
                    + (f" ({float(length):g} s)" if length else "")
                )
        if stop is not None and first[1] >= stop:
            raise InputError(
                f"{self.path}: the trim from {float(start):g} s to {float(stop - self._origin):g}"
                " s holds no frame"
            )
        return first, _until(frames, stop)

    def _decode(self, container, stream) -> Iterator[tuple[np.ndarray, Fraction]]:
        """(BGR frame, presentation time in s) in display order; a decoding error ends the
        stream, as a truncated file ends (the frames before it are kept)."""
        index = 0
        rate = stream.average_rate or stream.guessed_rate or 25
        decode, fmt = _decoder(stream)
        # FFmpeg's decoders log through PyAV's (switched off) hook: no stderr guard is needed,
        # and none may be held here, as the consumer runs between two frames.
        try:
            for packet in container.demux(stream):
                for frame in decode(packet):
                    # every frame, before it is converted: a stream's size can change
                    check_pixels(self.path, frame.width, frame.height, self._max_pixels, "a frame")
                    t = _seconds(frame.pts, frame.time_base)
                    if t is None:
                        t = Fraction(index) / Fraction(rate)
                    # swscale takes the frame's matrix; its range only when told (full-range
                    # "pc" video would otherwise be read as limited)
                    image = frame.reformat(
                        format=fmt, src_color_range=frame.color_range or None
                    ).to_ndarray()
                    turn = _ROTATE.get(int(round(frame.rotation or 0)))
                    if turn is not None:
                        image = cv2.rotate(image, turn)
                    index += 1
                    yield image, t
        except FFmpegError:
            return

    def timed(self) -> Iterator[tuple[np.ndarray, Fraction]]:
        """(frame, time in s since the first frame) for every frame."""
        if self._open_pass is None:
            self._open_pass = self._open()
        container, handle, _, first, frames = self._open_pass
        self._open_pass = None
        start = self.start
        try:
            yield first, Fraction(0)
            last = Fraction(0)
            for image, t in frames:
                t = t - start
                if t <= last:  # a repeated or backwards timestamp: keep the order, nudge on
                    t = last + self.time_base
                last = t
                yield image, t
        finally:
            frames.close()
            container.close()
            handle.close()

    def timed_range(self, start: int, stop: int | None) -> Iterator[tuple[np.ndarray, Fraction]]:
        """(frame, time in s since the first frame) for the frames whose timestamp, in
        :attr:`time_base` units, is in [``start``, ``stop``) (``stop`` None: to the end).

        The file is opened on its own and sought to the key frame at or before ``start``
        (frames before ``start`` are decoded and dropped), so that workers can each render one
        time range of a video (:mod:`motionfx.rendering.chunked`); times are those
        :meth:`timed` gives.
        """
        container, handle = open_container(self.path)
        try:
            stream = container.streams.video[0]
            stream.thread_type = "AUTO"
            first = Fraction(start) * self.time_base
            last = None if stop is None else Fraction(stop) * self.time_base
            if first > self.start:
                container.seek(start, stream=stream, backward=True, any_frame=False)
            for image, t in self._decode(container, stream):
                if t < first:
                    continue
                if last is not None and t >= last:
                    break
                yield image, t - self.start
        finally:
            container.close()
            handle.close()

    def __iter__(self) -> Iterator[np.ndarray]:
        for image, _ in self.timed():
            yield image

    def close(self) -> None:
        """Close the file (iteration reopens it)."""
        if self._open_pass is not None:
            container, handle, _, _, frames = self._open_pass
            frames.close()
            container.close()
            handle.close()
            self._open_pass = None

    def __enter__(self) -> VideoReader:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return (
            f"VideoReader({str(self.path)!r}, size={self.size}, fps={self.fps}, "
            f"frame_count={self.frame_count})"
        )


def _decoder(stream):
    """How to decode ``stream``'s packets, and into what: a VP9 stream with an alpha channel
    (WebM's ``alpha_mode`` 1) through libvpx, which decodes the alpha that FFmpeg's own VP9
    decoder drops, into BGRA; any other into BGR."""
    if stream.codec_context.name == "vp9" and str(stream.metadata.get("alpha_mode")) == "1":
        try:
            ctx = av.CodecContext.create("libvpx-vp9", "r")
        except (FFmpegError, ValueError):
            pass
        else:
            return ctx.decode, "bgra"
    return (lambda packet: packet.decode()), "bgr24"


def _until(frames, stop: Fraction | None) -> Iterator[tuple[np.ndarray, Fraction]]:
    """The frames of ``frames`` before time ``stop`` (None: all)."""
    try:
        for image, t in frames:
            if stop is not None and t >= stop:
                return
            yield image, t
    finally:
        frames.close()


def check_trim(trim) -> tuple[Fraction, Fraction | None] | None:
    """``(start, end)`` in seconds of the input (``end`` None: to its end) as Fractions;
    InputError for a negative or non-finite start or an end not after the start."""
    if trim is None:
        return None
    try:
        start, end = trim
        start = Fraction(0) if start is None else Fraction(start)
        end = None if end is None else Fraction(end)
    except (TypeError, ValueError, OverflowError):
        raise InputError(
            f"trim {trim!r} must be (start, end) in seconds, end None for the video's end"
        ) from None
    if start < 0:
        raise InputError(f"trim start {float(start):g} s is negative; it must be 0 or more")
    if end is not None and end <= start:
        raise InputError(f"trim end {float(end):g} s is not after its start {float(start):g} s")
    return (start, end) if start or end is not None else None


def open_video(
    path: str | os.PathLike,
    max_pixels: int | None = DEFAULT_MAX_PIXELS,
    trim: tuple[float, float | None] | None = None,
) -> VideoReader:
    """Open a video file (through FFmpeg's libraries) and decode its first frame.

    Parameters
    ----------
    path : str or path-like
        Any container and codec FFmpeg decodes (:data:`VIDEO_EXTENSIONS`, GIF too); the path
        may hold any bytes.
    max_pixels : int or None, optional
        Refuse frames with more than this many pixels.
    trim : (float, float or None), optional
        Only the frames whose time, in seconds from the file's first frame, is in
        [start, end) (``end`` None: to the end), as FFmpeg's ``-ss``/``-to`` before ``-i``:
        sought to the key frame before ``start`` and decoded from there, so the first frame is
        the first one at or after ``start`` whatever the key frames. Times, ``start`` and the
        audio then count from that frame.

    Returns
    -------
    VideoReader
        With ``fps``, ``frame_count``, ``size``, ``start``, ``duration``, ``audio``; iterate
        it for the BGR uint8 frames, or :meth:`VideoReader.timed` for (frame, time) pairs.

    Raises
    ------
    InputError
        Missing, empty, special or directory path, a file that cannot be opened as a video, a
        video without a decodable frame, or frames over ``max_pixels``.

    Examples
    --------
    The format follows the extension; the file appears, complete, when the writer closes:

    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from motionfx import open_video, open_writer
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     with open_writer(Path(folder) / "clip.mp4", fps=12) as writer:
    ...         for k in range(6):
    ...             writer.write(np.full((32, 48, 3), 40 * k, np.uint8))
    ...     with open_video(Path(folder) / "clip.mp4") as reader:
    ...         frames = list(reader)
    >>> len(frames), frames[0].shape
    (6, (32, 48, 3))
    """
    path = Path(path)
    stat_input(path)
    return VideoReader(path, max_pixels, trim)


def resample(
    timed: Iterator[tuple[np.ndarray, Fraction]],
    fps: float,
    duration: Fraction | None,
    *,
    limit: int | None = None,
    name: str = "the video",
) -> Iterator[tuple[np.ndarray, Fraction]]:
    """Frames at a constant ``fps`` that keep the input's duration, as FFmpeg's ``fps``
    filter (``-r``): output frame k, at t = k/fps, shows the input frame on screen at that
    time (the last one starting at or before it, to the nearest output tick); frames are
    dropped or repeated. Without a known ``duration`` the input ends after its last frame's
    time plus one input frame interval (the mean so far). More than ``limit`` output frames
    (timestamps far apart) raise :class:`~motionfx.errors.InputError` before they are made."""
    step = Fraction(fps).limit_denominator(1_000_000)
    if step <= 0:
        raise InputError(f"fps {fps:g} is too small to resample to")

    def check(k: int) -> None:
        if limit is not None and k >= limit:
            raise InputError(
                f"{name}: resampling to {fps:g} fps makes more than {limit} frames "
                "(its timestamps are that far apart)"
            )

    k = 0
    previous: tuple[np.ndarray, Fraction] | None = None
    count = 0
    for image, t in timed:
        if previous is not None:
            # Output ticks up to the midpoint-rounded start of this frame show the previous one.
            while k / step + 1 / (2 * step) <= t:
                check(k)
                yield previous[0], k / step
                k += 1
        previous = (image, t)
        count += 1
    if previous is None:
        return
    end = duration
    if end is None or end <= previous[1]:
        end = previous[1] + (previous[1] / (count - 1) if count > 1 else 1 / step)
    while k / step + 1 / (2 * step) <= end:
        check(k)
        yield previous[0], k / step
        k += 1
    if k == 0:
        yield previous[0], Fraction(0)


def _natural(name: str) -> list:
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name)]


class ImageSequence:
    """The frames of an image sequence, each read by :func:`~motionfx.io.read_image` (depth and
    alpha kept): a folder's image files in natural order (``frame2`` before ``frame10``), or an
    FFmpeg-style pattern ``name%05d.png`` numbered from its first existing number (0 to 4, as
    FFmpeg looks) up to the first gap. Every frame must have the first one's size and type."""

    def __init__(self, path: Path, max_pixels: int | None) -> None:
        self.path = path
        self._max_pixels = max_pixels
        self.files = self._files()
        if not self.files:
            what = (
                "is a directory with no image frames"
                if os.path.isdir(path)
                else "matches no image frames"
            )
            raise InputError(
                f"{path}: {what} (an image sequence is a folder of .png/.jpg/... "
                "files, or a pattern such as frames/img%05d.png)"
            )
        first = read_image(self.files[0], max_pixels)
        self._first = first
        self.size = (first.shape[1], first.shape[0])
        self.fps = None
        self.frame_count = len(self.files)
        self.start = Fraction(0)
        self.duration = None
        self.audio = None

    def _files(self) -> list[Path]:
        m = sequence_pattern(self.path)
        text = os.fspath(self.path)
        if m is not None and not os.path.isdir(self.path):
            width = m.group(1)
            files = []
            for start in range(5):
                name = text[: m.start()] + (f"%{width}d" % start) + text[m.end() :]
                if os.path.isfile(name):
                    break
            else:
                return []
            i = start
            while os.path.isfile(name := text[: m.start()] + (f"%{width}d" % i) + text[m.end() :]):
                files.append(Path(name))
                i += 1
                if len(files) > 10_000_000:
                    break
            return files
        try:
            entries = [
                e
                for e in os.scandir(self.path)
                if e.is_file()
                and Path(e.name).suffix.lower() in IMAGE_EXTENSIONS
                and not e.name.startswith(".")
            ]
        except OSError as err:
            raise InputError(f"{self.path}: cannot list the folder: {reason(err)}") from None
        return [Path(e.path) for e in sorted(entries, key=lambda e: _natural(e.name))]

    def timed(self) -> Iterator[tuple[np.ndarray, Fraction | None]]:
        for i, name in enumerate(self.files):
            image = self._first if i == 0 else read_image(name, self._max_pixels)
            if image.shape != self._first.shape or image.dtype != self._first.dtype:
                raise InputError(
                    f"{name}: is {image.shape[1]}×{image.shape[0]} {image.dtype} but the sequence "
                    f"started at {self.size[0]}×{self.size[1]} {self._first.dtype}; every frame "
                    "must match"
                )
            yield image, None

    def __iter__(self) -> Iterator[np.ndarray]:
        for image, _ in self.timed():
            yield image

    def close(self) -> None:
        pass


def open_sequence(
    path: str | os.PathLike, max_pixels: int | None = DEFAULT_MAX_PIXELS
) -> ImageSequence:
    """Open an image sequence (a folder of frames or a ``%05d`` pattern); see
    :class:`ImageSequence`.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from motionfx import open_sequence, open_writer
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     with open_writer(Path(folder) / "frames", fps=12) as writer:   # a folder of PNGs
    ...         for k in range(3):
    ...             writer.write(np.full((8, 8, 3), k, np.uint8))
    ...     frames = list(open_sequence(Path(folder) / "frames" / "frame_%05d.png"))
    >>> [int(f[0, 0, 0]) for f in frames]
    [0, 1, 2]
    """
    return ImageSequence(Path(path), max_pixels)
