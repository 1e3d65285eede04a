"""A path's extension to the writer of its format: :func:`open_writer`.

Above :mod:`.writer` (the :class:`~motionfx.io.writer.FrameWriter` every format shares) and the
writers of each family (:mod:`.video`, :mod:`.animations`, :mod:`.frames`), so that the base
class never imports the classes built on it.
"""

from __future__ import annotations

import math
import os
from fractions import Fraction
from pathlib import Path

from ..errors import OutputError
from .formats import PIPE, Colour, codec_for, output_kind, pipe_format
from .writer import FrameWriter, check_fps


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
    format: str | None = None,
    pix_fmt: str | None = None,
    colour: Colour | None = None,
) -> FrameWriter:
    """Open an output; the format follows the path (:func:`~motionfx.io.output_kind`).

    Parameters
    ----------
    path : str, path-like or binary file
        ``"-"`` (standard output) or a writable binary file object: a stream in ``format``
        (:class:`~motionfx.io.pipe.PipeWriter`); ``*.mp4``, ``*.webm``, ``*.gif``,
        ``*.webp``, ``*.apng``, or a directory (existing, or a path with no extension,
        created) for numbered PNG frames. Missing parent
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
    format : str, optional
        The container of a stream output (FFmpeg's ``-f``): ``matroska`` (default, also
        ``mkv``), ``mp4`` (fragmented), ``nut`` or ``yuv4mpegpipe`` (``y4m``, raw frames);
        refused for a file, whose format follows its extension.
    pix_fmt : str, optional
        A video's pixel format (FFmpeg's ``-pix_fmt``): ``yuv420p`` (default) or
        ``yuv420p10le`` (HEVC, VP9, AV1: 16-bit frames kept to 10 bits).
    colour : Colour, optional
        A video's colour properties (an input's, :attr:`~motionfx.io.VideoReader.colour`): its
        tags, and the matrix and range of its RGB -> YUV conversion; default BT.601, limited.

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
    if kind == PIPE and pix_fmt not in (None, "yuv420p"):
        raise OutputError("-: a stream (-o -) is 8-bit yuv420p here; --pix-fmt is for a file")
    if kind == PIPE:
        return _open_stream(path, fps, format, codec, quality, audio, time_base)
    if format is not None:
        raise OutputError(
            f"{path}: the format of a file follows its extension; --format is for a stream (-o -)"
        )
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
    if pix_fmt is not None and chosen is None:
        raise OutputError(f"{path}: a .{kind} output has no pixel format choice (--pix-fmt)")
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
            if pix_fmt not in (None, "yuv420p"):
                raise OutputError(f"{path}: OpenCV's mp4v writer is 8-bit yuv420p only")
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
            pix_fmt=pix_fmt,
            colour=colour,
        )
    if kind in ("gif", "webp", "apng"):
        from .animations import ANIMATION_WRITERS

        return ANIMATION_WRITERS[kind](path, kind, fps, overwrite, loop=loop, quality=quality)
    from .frames import PngFramesWriter

    return PngFramesWriter(path, kind, fps, overwrite, compression_level=compression_level)


def _open_stream(target, fps, format, codec, quality, audio, time_base) -> FrameWriter:
    from .pipe import PipeWriter, stream_codec

    fmt = pipe_format(format)
    fps = check_fps(Path("-"), fmt, fps)
    chosen = stream_codec(fmt, codec)
    if quality is not None:
        lo, hi = chosen.quality_range
        if chosen.name == "rawvideo" or not (math.isfinite(float(quality)) and lo <= quality <= hi):
            raise OutputError(
                f"-: quality {quality:g} is outside {lo:g}..{hi:g} for {chosen.name}"
                if chosen.name != "rawvideo"
                else "-: a yuv4mpegpipe stream has raw frames, no quality setting (--quality)"
            )
    stream = os.fdopen(1, "wb", closefd=False) if isinstance(target, (str, os.PathLike)) else target
    return PipeWriter(
        stream, fmt, fps, codec=chosen, quality=quality, audio=audio, time_base=time_base
    )
