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
from .formats import GIF_MAX_FPS, GIF_MIN_FPS
from .images import bgr8_frame, png_frame, to_uint8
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
    #: Whether the format keeps an 8-bit BGRA frame's alpha (VP9, WebP, APNG).
    keeps_alpha = False
    #: Set when a BGRA frame was composited over black because the format has no alpha.
    alpha_dropped = False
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
        if self.keeps_depth:
            frame = png_frame(frame)
        elif self.keeps_alpha and frame.ndim == 3 and frame.shape[2] == 4:
            frame = np.ascontiguousarray(to_uint8(png_frame(frame)))
        else:
            self.alpha_dropped |= frame.ndim == 3 and frame.shape[2] == 4
            frame = bgr8_frame(frame)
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
