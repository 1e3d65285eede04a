"""The frame writer every output format shares: staging, frame checks, timing, verified commit.

:func:`open_writer` picks the format from the output path (:func:`~motionfx.io.output_kind`)
and returns one of the writers of :mod:`.video` (``.mp4``, ``.webm``), :mod:`.animations`
(``.gif``, ``.webp``, ``.apng``) or :mod:`.frames` (a folder of PNG frames). Each one checks
its destination and creates its temporary output at open, so an unusable destination fails
before any frame is computed; writes frames as they come, so memory stays flat; and at
:meth:`FrameWriter.close` finishes the file, decodes it back to check that every frame is
there, and only then renames it onto the target.
"""

from __future__ import annotations

import math
import os
import stat
import tempfile
import weakref
from fractions import Fraction
from pathlib import Path

import numpy as np

from ..errors import OutputError
from .atomic import (
    Staging,
    check_not_special,
    clear_stale,
    commit_file,
    make_parents,
    output_stat,
    resolve_output,
    temp_prefix,
)
from .formats import GIF_MAX_FPS, GIF_MIN_FPS, codec_for, output_kind
from .images import bgr8_frame, png_frame
from .native import reason


class FrameWriter:
    """Writes frames to a temporary output and commits it onto the target atomically.

    Made by :func:`open_writer`; use it as a context manager::

        with open_writer("out/zoom.mp4", fps=25) as writer:
            for frame in frames:
                writer.write(frame)

    Leaving the block normally commits (:meth:`close`); leaving it by an exception (including
    ``KeyboardInterrupt``) aborts (:meth:`abort`): the temporary output is deleted and an
    existing target keeps its old content. A writer dropped without either is aborted when
    garbage-collected or at interpreter exit.

    Attributes
    ----------
    path : Path
        The target as given (a symbolic link is followed: what it points to is replaced).
    kind : str
        One of :data:`~motionfx.io.SUPPORTED_OUTPUTS`.
    fps : float
        The nominal frame rate; frames without an explicit time are 1/fps apart.
    frames_written : int
    size : tuple of int or None
        (width, height) fixed by the first frame (before any even-size padding).
    end_time : Fraction or None
        Set before :meth:`close` to give the last frame's end (the output's duration, s);
        default: the last frame's time plus one frame interval.
    """

    #: Whether the format keeps 16-bit and alpha (PNG frames) or takes 8-bit BGR.
    keeps_depth = False
    #: Whether the target is a directory.
    directory = False

    def __init__(self, path: Path, kind: str, fps: float, overwrite: bool) -> None:
        self.path = path
        self._target = resolve_output(path)
        self.kind = kind
        self.fps = fps
        self.overwrite = overwrite
        self.frames_written = 0
        self.size: tuple[int, int] | None = None
        self.end_time: Fraction | None = None
        self._last_time: Fraction | None = None
        self._step = 1 / Fraction(fps).limit_denominator(1_000_000)
        self._done = False
        self._staging = Staging()
        self._finalizer = weakref.finalize(self, self._staging.discard)
        self._stage()

    # -- open: everything that can fail before a frame is computed

    def _stage(self) -> None:
        target, shown, staging = self._target, self.path, self._staging
        st = output_stat(target, shown)
        is_dir = st is not None and stat.S_ISDIR(st.st_mode)
        if self.directory:
            if st is not None and not is_dir:
                raise OutputError(
                    f"{shown}: exists and is not a directory; PNG frames need a directory"
                )
            if is_dir:
                self._check_existing()
        else:
            if is_dir:
                raise OutputError(
                    f"{shown}: is a directory; give a file name ending in .{self.kind}"
                )
            check_not_special(st, shown)
            if st is not None and not self.overwrite:
                raise OutputError(f"{shown}: already exists and overwrite is off (no-clobber)")
        staging.created = make_parents(target.parent, shown)
        clear_stale(target)
        try:
            self._create_temp()
        except OSError as err:
            staging.discard()
            raise OutputError(f"{shown}: cannot write in {target.parent}: {reason(err)}") from None
        except BaseException:
            staging.discard()
            raise

    def _check_existing(self) -> None:
        """For directory outputs: may the existing target be replaced?"""

    def _create_temp(self) -> None:
        raise NotImplementedError

    def _temp_file(self) -> int:
        """Create the temporary output file beside the target (its name keeps the format's
        extension, which FFmpeg and OpenCV go by); return its descriptor."""
        fd, self._staging.file = tempfile.mkstemp(
            prefix=temp_prefix(self._target), suffix=f"tmp.{self.kind}", dir=self._target.parent
        )
        return fd

    @property
    def _temp(self) -> str:
        """The temporary output's path (set by :meth:`_temp_file`, cleared by the commit)."""
        name = self._staging.file
        if name is None:
            raise RuntimeError(f"{self.path}: the writer has no temporary output (closed)")
        return name

    @property
    def _temp_folder(self) -> str:
        """The temporary folder of a format that stages one (PNG frames, the GIF's spool)."""
        name = self._staging.folder
        if name is None:
            raise RuntimeError(f"{self.path}: the writer has no temporary folder (closed)")
        return name

    # -- frames

    def write(self, frame: np.ndarray, time: float | Fraction | None = None) -> None:
        """Append one frame (BGR, BGRA or gray; uint8, uint16 or float).

        Parameters
        ----------
        frame : ndarray
            See the package notes for the conversions.
        time : float or Fraction, optional
            Its presentation time in seconds from the start (increasing); default: the
            previous frame's time plus 1/fps (0 for the first).

        Raises
        ------
        OutputError
            If the frame's size differs from the first frame's, the encoder cannot be started
            or the frame cannot be written.
        ValueError
            For a frame that is not an image (bad shape, dtype, channel count, NaN), or a time
            that does not increase.
        """
        if self._done:
            raise ValueError(f"{self.path}: the writer is already closed")
        frame = png_frame(frame) if self.keeps_depth else bgr8_frame(frame)
        size = (frame.shape[1], frame.shape[0])
        if self.size is None:
            self.size = size
        elif size != self.size:
            raise OutputError(
                f"{self.path}: frame {self.frames_written} is {size[0]}×{size[1]} but the output "
                f"started at {self.size[0]}×{self.size[1]}; every frame must have the same size"
            )
        if time is None:
            t = Fraction(0) if self._last_time is None else self._last_time + self._step
        else:
            t = Fraction(time)
            if (
                not math.isfinite(t)
                or t < 0
                or (self._last_time is not None and t <= self._last_time)
            ):
                raise ValueError(
                    f"{self.path}: frame times must increase from 0, got {float(t)} "
                    f"after {float(self._last_time or 0)}"
                )
        self._encode(frame, t)
        self._last_time = t
        self.frames_written += 1

    def _encode(self, frame: np.ndarray, t: Fraction) -> None:
        raise NotImplementedError

    @property
    def duration(self) -> Fraction:
        """The output's duration so far (s): :attr:`end_time`, or one interval past the last
        frame."""
        last = self._last_time or Fraction(0)
        if self.end_time is not None and self.end_time > last:
            return Fraction(self.end_time)
        return last + self._step

    # -- commit / abort

    def close(self) -> None:
        """Finish the output, check it decodes completely, and rename it onto the target.

        Raises
        ------
        OutputError
            If no frame was written (nothing is left behind), the encoder or muxer failed
            (disk full, ...), the written file does not decode completely, or the target
            appeared meanwhile with ``overwrite=False``.
        """
        if self._done:
            return
        try:
            if self.frames_written == 0:
                raise OutputError(f"{self.path}: no frames were written; nothing saved")
            self._finish()
        except BaseException:
            self.abort()
            raise
        self._done = True
        self._staging.discard()  # only empty leftovers now; nothing of the target
        self._finalizer.detach()

    def _finish(self) -> None:
        raise NotImplementedError

    def _commit(self) -> None:
        """Rename the finished temporary file onto the target."""
        tmp, self._staging.file = self._temp, None
        try:
            commit_file(tmp, self._target, self.path, self.overwrite)
        except BaseException:
            self._staging.file = tmp
            raise
        self._staging.created = []  # the target lives in them now

    def abort(self) -> None:
        """Delete the temporary output; the target keeps whatever it held before."""
        self._done = True
        self._staging.discard()
        self._finalizer.detach()

    def __enter__(self) -> FrameWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()

    def __repr__(self) -> str:
        state = "closed" if self._done else "open"
        return (
            f"{type(self).__name__}({str(self.path)!r}, kind={self.kind!r}, fps={self.fps}, "
            f"frames_written={self.frames_written}, {state})"
        )


def check_fps(path: Path, kind: str, fps) -> float:
    try:
        fps = float(fps)
    except (TypeError, ValueError):
        raise OutputError(f"{path}: fps must be a number, got {fps!r}") from None
    if not (math.isfinite(fps) and 0 < fps <= 1_000_000):
        raise OutputError(f"{path}: fps must be a positive number up to 1000000, got {fps}")
    if kind == "gif" and fps > GIF_MAX_FPS:
        raise OutputError(
            f"{path}: a GIF plays at most {GIF_MAX_FPS:g} fps (browsers slow shorter frame "
            f"delays down), got {fps:g}; use .mp4 or .webm"
        )
    if kind == "gif" and fps < GIF_MIN_FPS:
        raise OutputError(
            f"{path}: a GIF frame lasts at most 655.35 s (its delay is 16-bit, in 1/100 s), "
            f"so fps must be at least {GIF_MIN_FPS:.4g}, got {fps:g}"
        )
    return fps


def open_writer(
    path: str | os.PathLike,
    fps: float,
    *,
    overwrite: bool = True,
    codec: str | None = None,
    quality: float | None = None,
    loop: bool = True,
    audio=None,
    time_base: Fraction | None = None,
    compression_level: int | None = None,
) -> FrameWriter:
    """Open an output; the format follows the path (:func:`~motionfx.io.output_kind`).

    Parameters
    ----------
    path : str or path-like
        ``*.mp4``, ``*.webm``, ``*.gif``, ``*.webp``, ``*.apng``, or a directory (existing, or
        a path with no extension, created) for numbered PNG frames. Missing parent
        directories are created. An existing frame directory is replaced only if it holds
        nothing but ``frame_NNNNN.png`` files. A symbolic link is followed.
    fps : float
        Frames per second, > 0 (from :data:`GIF_MIN_FPS` to :data:`GIF_MAX_FPS` for a GIF;
        not stored for PNG frames).
    overwrite : bool, optional
        If False, an existing target (a non-empty directory for PNG frames) is refused.
    codec : str, optional
        Video codec, FFmpeg's name: ``h264`` (default for .mp4), ``hevc``, ``vp9`` (default
        for .webm), ``av1``, ``mp4v`` (OpenCV's MPEG-4 Part 2, .mp4 only).
    quality : float, optional
        The codec's CRF (lower is better: h264/hevc 0–51, vp9/av1 0–63), libwebp's quality
        for .webp (0–100, higher is better), OpenCV's quality for mp4v (1–100).
    loop : bool, optional
        Animations (.gif, .webp, .apng) repeat forever if True, play once if False.
    audio : AudioTrack, optional
        An input's audio to carry into a .mp4 or .webm (copied, or re-encoded to AAC / Opus).
    time_base : Fraction, optional
        Time base of the output video stream (the input video's, to keep its timestamps
        exactly); default 1/fps.
    compression_level : int, optional
        zlib level of PNG frames, 0–9 (default 1: fast; 9: smallest).

    Returns
    -------
    FrameWriter
        A context manager; the temporary output already exists beside the target.

    Raises
    ------
    OutputError
        Unsupported extension or codec, bad fps or quality, an existing target with
        ``overwrite=False``, or a destination where the temporary output cannot be created.

    Examples
    --------
    A path without an extension is a folder of numbered PNG frames, which appears only when
    the writer closes:

    >>> import os
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from motionfx import open_writer
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     target = Path(folder) / "frames"
    ...     with open_writer(target, fps=12) as writer:
    ...         for k in range(3):
    ...             writer.write(np.full((8, 8, 3), 40 * k, np.uint8))
    ...         during = target.exists()
    ...     names = sorted(os.listdir(target))
    >>> during, names
    (False, ['frame_00000.png', 'frame_00001.png', 'frame_00002.png'])
    """
    kind = output_kind(path)
    path = Path(path)
    fps = check_fps(path, kind, fps)
    chosen = codec_for(kind, codec, path)
    if quality is not None:
        quality = float(quality)
        bounds = chosen.quality_range if chosen else ((0, 100) if kind == "webp" else None)
        if bounds is None:
            raise OutputError(f"{path}: a .{kind} output has no quality setting (--quality)")
        lo, hi = bounds
        if not (math.isfinite(quality) and lo <= quality <= hi):
            raise OutputError(
                f"{path}: quality {quality:g} is outside {lo:g}..{hi:g} for "
                f"{chosen.name if chosen else kind}"
            )
    if compression_level is not None and kind != "png":
        raise OutputError(f"{path}: the compression level is for PNG frames only")
    if compression_level is not None and not (
        isinstance(compression_level, int) and 0 <= compression_level <= 9
    ):
        raise OutputError(
            f"{path}: the PNG compression level must be 0..9, got {compression_level!r}"
        )
    if chosen is not None:  # .mp4 and .webm, the kinds with a codec choice
        from .video import OpenCVVideoWriter, VideoWriter

        if chosen.encoder == "opencv":
            return OpenCVVideoWriter(path, kind, fps, overwrite, quality=quality)
        return VideoWriter(
            path,
            kind,
            fps,
            overwrite,
            codec=chosen,
            quality=quality,
            audio=audio,
            time_base=time_base,
        )
    if kind in ("gif", "webp", "apng"):
        from .animations import ANIMATION_WRITERS

        return ANIMATION_WRITERS[kind](path, kind, fps, overwrite, loop=loop, quality=quality)
    from .frames import PngFramesWriter

    return PngFramesWriter(path, kind, fps, overwrite, compression_level=compression_level)
