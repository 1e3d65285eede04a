"""Pipes: a video streamed to standard output (``-o -``) and an input read from standard input
(``-i -``), so that motionfx sits in a pipeline with FFmpeg.

Out: :class:`PipeWriter` muxes the encoded frames into a container that needs no seeking back
— Matroska (the default), fragmented MP4 (``empty_moov``, a fragment per key frame), NUT, or
``yuv4mpegpipe`` raw frames — and writes it to the stream as it goes, so the reader starts
before the render ends. A stream cannot be taken back: on an error the reader sees it end
early (and motionfx exits non-zero); a reader that leaves raises :class:`BrokenPipeError`.

In: :func:`spool_input` copies a readable stream (bounded by ``max_bytes``) into a private
temporary folder, under a name whose extension follows the bytes' signature (an image, a GIF,
or a video container FFmpeg probes), so that the input can be read like a file (seeked,
reopened for its audio); :class:`Spool` removes it.
"""

from __future__ import annotations

import errno
import os
import shutil
import tempfile
from fractions import Fraction
from pathlib import Path
from typing import BinaryIO

from ..errors import InputError, OutputError
from .formats import CODECS, PIPE_FORMATS, Codec
from .native import FFmpegError, av, reason
from .video import VideoWriter

#: What ``-i -`` reads at most (bytes): a longer stream is refused, nothing rendered.
STDIN_MAX_BYTES = 8 * 1024**3

#: yuv4mpegpipe holds raw frames: FFmpeg's ``rawvideo`` in 4:2:0.
RAW = Codec("rawvideo", "rawvideo", 0, (0, 0), True)

#: The codecs each stream container takes, default first.
PIPE_CODECS = {
    "matroska": ("h264", "hevc", "vp9", "av1"),
    "mp4": ("h264", "hevc", "vp9", "av1"),
    "nut": ("h264", "hevc", "vp9", "av1"),
    "yuv4mpegpipe": ("rawvideo",),
}

_MUXER_OPTIONS = {
    # a fragment per key frame, the moov written first and empty: no seeking back
    "mp4": {"movflags": "frag_keyframe+empty_moov+default_base_moof"},
}


class _Sink:
    """The stream as FFmpeg's output: remembers that the reader left (EPIPE)."""

    def __init__(self, stream: BinaryIO) -> None:
        self.stream = stream
        self.broken = False

    def write(self, data) -> int:
        try:
            return self.stream.write(data)
        except BrokenPipeError:
            self.broken = True
            raise
        except OSError as err:
            if err.errno == errno.EPIPE:
                self.broken = True
            raise

    def flush(self) -> None:
        try:
            self.stream.flush()
        except BrokenPipeError:
            self.broken = True
            raise


def stream_codec(fmt: str, name: str | None) -> Codec:
    """The :class:`Codec` of a stream in container ``fmt`` asked as ``name`` (None: the
    default: H.264, or raw frames for yuv4mpegpipe)."""
    allowed = PIPE_CODECS[fmt]
    if name is None:
        return RAW if fmt == "yuv4mpegpipe" else CODECS[allowed[0]]
    key = {"libx264": "h264", "h265": "hevc", "libx265": "hevc", "libvpx-vp9": "vp9"}.get(
        name.lower(), name.lower()
    )
    if key not in allowed:
        raise OutputError(
            f"-: codec '{name}' cannot go in a {fmt} stream; allowed: {', '.join(allowed)}"
        )
    return RAW if key == "rawvideo" else CODECS[key]


class PipeWriter(VideoWriter):
    """A video streamed to a writable binary file (standard output for ``-o -``).

    Made by :func:`motionfx.io.open_writer` for the output ``"-"`` or a file object. The
    frames are encoded as by :class:`~motionfx.io.video.VideoWriter` (same codecs, options
    and colour tags) and muxed into ``fmt``, one of :data:`~motionfx.io.formats.PIPE_FORMATS`.
    Nothing is staged, read back or renamed: the bytes go to the stream as they are made.
    """

    verify = False

    def __init__(
        self,
        stream: BinaryIO,
        fmt: str,
        fps: float,
        *,
        codec: Codec,
        quality: float | None,
        audio=None,
        time_base: Fraction | None = None,
    ) -> None:
        if fmt not in PIPE_FORMATS:
            raise OutputError(f"-: {fmt!r} is not a stream format ({', '.join(PIPE_FORMATS)})")
        self._sink = _Sink(stream)
        self.format = fmt
        if fmt == "yuv4mpegpipe":
            audio = None  # raw frames only
        super().__init__(
            Path("-"),
            fmt,
            fps,
            True,
            codec=codec,
            quality=quality,
            audio=audio,
            time_base=time_base,
        )

    def _stage(self) -> None:  # nothing to check or stage: the stream is the target
        self._create_temp()

    def _create_temp(self) -> None:
        try:
            self._container = av.open(
                self._sink, "w", format=self.format, options=_MUXER_OPTIONS.get(self.format, {})
            )
        except (FFmpegError, ValueError) as err:
            raise OutputError(f"-: cannot start a {self.format} stream: {reason(err)}") from None
        self._staging.release = self._release

    def _mux(self, packets) -> None:
        try:
            super()._mux(packets)
        except OutputError:
            if self._sink.broken:
                raise BrokenPipeError(errno.EPIPE, "the reader closed the pipe") from None
            raise

    def _finish(self) -> None:
        try:
            super()._finish()
            self._sink.flush()
        except OutputError:
            if self._sink.broken:
                raise BrokenPipeError(errno.EPIPE, "the reader closed the pipe") from None
            raise

    def _commit(self) -> None:  # the bytes are already where they go
        self._staging.created = []


_IMAGE_SIGNATURES = (
    (b"\x89PNG\r\n\x1a\n", ".png"),
    (b"\xff\xd8\xff", ".jpg"),
    (b"BM", ".bmp"),
    (b"II*\x00", ".tif"),
    (b"MM\x00*", ".tif"),
    (b"\x76\x2f\x31\x01", ".exr"),
    (b"\x00\x00\x00\x0cjP  ", ".jp2"),
)


def sniff_suffix(head: bytes) -> str:
    """The extension the first bytes of an input say: an image format OpenCV reads, ``.gif``
    (read as a video), or ``.mkv`` for anything else (FFmpeg probes the container itself)."""
    for signature, suffix in _IMAGE_SIGNATURES:
        if head.startswith(signature):
            return suffix
    if head[:4] == b"RIFF" and head[8:12] == b"WEBP":
        return ".webp"
    if head[:6] in (b"GIF87a", b"GIF89a"):
        return ".gif"
    if len(head) > 2 and head[:1] == b"P" and head[1:2] in b"123456" and head[2:3].isspace():
        return ".pnm"
    return ".mkv"


class Spool:
    """An input stream copied into a private temporary folder; :attr:`path` is the copy.
    :meth:`close` (or leaving the ``with`` block) removes it."""

    def __init__(self, stream: BinaryIO, max_bytes: int = STDIN_MAX_BYTES) -> None:
        self.folder = tempfile.mkdtemp(prefix="motionfx-stdin-")
        try:
            self.path = self._copy(stream, max_bytes)
        except BaseException:
            self.close()
            raise

    def _copy(self, stream: BinaryIO, max_bytes: int) -> Path:
        fd, name = tempfile.mkstemp(dir=self.folder, prefix="stdin")
        size, head = 0, b""
        with os.fdopen(fd, "wb") as out:
            while True:
                try:
                    chunk = stream.read(1 << 20)
                except (OSError, ValueError) as err:
                    raise InputError(f"-: standard input cannot be read: {reason(err)}") from None
                if not chunk:
                    break
                size += len(chunk)
                if size > max_bytes:
                    raise InputError(
                        f"-: standard input is longer than {max_bytes} bytes, the limit of a "
                        "piped input; give the file's path instead"
                    )
                if len(head) < 16:
                    head = (head + chunk)[:16]
                out.write(chunk)
        if size == 0:
            raise InputError("-: standard input is empty; pipe an image or a video into it")
        path = Path(name + sniff_suffix(head))
        os.rename(name, path)
        return path

    def close(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)

    def __enter__(self) -> Spool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
