"""Video outputs: H.264, HEVC, VP9 and AV1 through FFmpeg's libraries (PyAV), in .mp4,
.webm, .mov (QuickTime: H.264, HEVC) or .mkv (Matroska: all four), with the input's audio;
and OpenCV's MPEG-4 Part 2 (``mp4v``) encoder, kept for those who relied on it.

Defaults: ``.mp4`` is H.264 (libx264, ``yuv420p``, High profile, CRF 18, preset
``veryfast``) with the ``moov`` atom before the media data (``+faststart``), so that browsers
play it and it streams; ``.webm`` is VP9 (libvpx-vp9, CRF 32, realtime deadline,
``cpu-used`` 8, row multithreading). 4:2:0 H.264 and HEVC need even sizes: an odd width or
height is padded by one replicated column or row; VP9 and AV1 keep odd sizes.
"""

from __future__ import annotations

import os
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np
from av.video.reformatter import Interpolation
from av.video.stream import VideoStream

from ..errors import OutputError
from .audio import AudioPass
from .formats import MUXERS, Codec, Colour, check_pix_fmt
from .native import FFmpegError, av, quiet_native_stderr, reason
from .writer import FrameWriter

if TYPE_CHECKING:
    from av.container import OutputContainer

# Per-encoder options (FFmpeg's names). The speed settings were measured on 1080p frames of
# the presets: see benchmarks/README.md.
_ENCODER_OPTIONS: dict[str, dict[str, str]] = {
    "libx264": {"preset": "veryfast", "profile": "high"},
    "libx265": {"preset": "veryfast", "x265-params": "log-level=error"},
    "libvpx-vp9": {
        "deadline": "realtime",
        "cpu-used": "8",
        "row-mt": "1",
        "b": "0",
        "tile-columns": "2",
        "lag-in-frames": "0",
    },
    "libsvtav1": {"preset": "10"},
}


def check_decodes(path: str, shown: Path, frames: int, audio: bool, what: str = "written") -> None:
    """Decode every video frame of the file at ``path`` (an independent read-back through
    FFmpeg's decoders): OutputError, naming ``shown``, unless all ``frames`` are there (and an
    audio stream, if ``audio``)."""
    try:
        with open(path, "rb") as handle, av.open(handle, "r") as container:
            stream = container.streams.video[0]
            stream.thread_type = "AUTO"
            n = sum(1 for _ in container.decode(stream))
            has_audio = bool(container.streams.audio)
    except (FFmpegError, OSError, IndexError, ValueError) as err:
        raise OutputError(
            f"{shown}: the {what} video does not read back ({reason(err)}); disk full?"
        ) from None
    if n != frames:
        raise OutputError(
            f"{shown}: the {what} video decodes to {n} of its {frames} frames; disk full?"
        )
    if audio and not has_audio:
        raise OutputError(f"{shown}: the {what} video lost its audio stream")


def check_packets(path: str, shown: Path, frames: int, audio: bool, what: str = "written") -> None:
    """The cheap read-back of a finished video: every packet of the video stream demuxed (its
    bytes read from the file, so that a packet cut short or past the end of a truncated file
    fails) and counted against ``frames``, and the last key frame decoded (the decoder takes
    the stream's parameters and its last entry point). OutputError, naming ``shown``, as
    :func:`check_decodes`, which decodes every frame at about 4× the cost
    (benchmarks/README.md)."""
    try:
        with open(path, "rb") as handle, av.open(handle, "r") as container:
            stream = container.streams.video[0]
            has_audio = bool(container.streams.audio)
            n, key = 0, None
            for packet in container.demux(stream):
                if packet.size == 0:  # the demuxer's end-of-stream marker
                    continue
                if packet.is_corrupt:
                    raise ValueError(f"packet {n} is cut short")
                if packet.is_keyframe:
                    key = packet
                n += 1
            if n != frames:
                raise OutputError(
                    f"{shown}: the {what} video holds {n} of its {frames} frames; disk full?"
                )
            if key is None:
                raise ValueError("no key frame")
            decoded = len(stream.codec_context.decode(key)) + len(stream.codec_context.decode(None))
    except (FFmpegError, OSError, IndexError, ValueError) as err:
        raise OutputError(
            f"{shown}: the {what} video does not read back ({reason(err)}); disk full?"
        ) from None
    if decoded != 1:
        raise OutputError(f"{shown}: the {what} video's last key frame does not decode")
    if audio and not has_audio:
        raise OutputError(f"{shown}: the {what} video lost its audio stream")


def _check_complete(writer: FrameWriter, audio: bool = False) -> None:
    """The writer's temporary file read back: every packet, the last group of pictures
    decoded (:func:`check_packets`)."""
    check_packets(writer._temp, writer.path, writer.frames_written, audio)


# Frames above this many pixels (2048×2048: 4K UHD is 8.3 M) are encoded by libx264 without
# lookahead or B-frames, so that a 4K render stays within 600 MB.
_LARGE = 2048 * 2048

# The YUV matrix of every video written: BT.601 (SMPTE 170M), limited ("TV") range — what
# OpenCV's I420 conversion computes, tagged in the stream so that players do not guess.
_SMPTE170M, _TV_RANGE = 6, 1


def _yuv420(image: np.ndarray) -> av.VideoFrame:
    """A BGR frame as an FFmpeg yuv420p frame. OpenCV's conversion (even sizes) is about 4×
    faster than FFmpeg's swscale here and rounds accurately (the BGR → YUV → BGR round trip
    keeps 50 dB against 40 dB with swscale's defaults, measured on the zoom-in frames)."""
    h, w = image.shape[:2]
    if h % 2 == 0 and w % 2 == 0:
        i420 = np.asarray(cv2.cvtColor(image, cv2.COLOR_BGR2YUV_I420), dtype=np.uint8)
        frame = av.VideoFrame.from_ndarray(i420, format="yuv420p")
    else:  # odd sizes (VP9, AV1): swscale, with the same matrix
        frame = av.VideoFrame.from_ndarray(image.astype(np.uint8, copy=False), format="bgr24")
        frame = frame.reformat(
            format="yuv420p", dst_colorspace=_SMPTE170M, dst_color_range=_TV_RANGE
        )
    frame.colorspace = _SMPTE170M
    frame.color_range = _TV_RANGE
    return frame


# chroma averaged over each 2×2 block (the inverse of the reader's bilinear upsampling on flat
# areas), rounded accurately: measured within 1 level of a BT.709 pattern's YUV inside its
# patches, 2 at their edges (tests/test_containers.py)
_ACCURATE = Interpolation.AREA | Interpolation.ACCURATE_RND


def _bgr16(frame: np.ndarray) -> np.ndarray:
    """A frame as a 10-bit output takes it: contiguous 16-bit BGR (8-bit scaled by 257, gray
    replicated, BGRA composited over black as :func:`~motionfx.io.images.bgr8_frame` does)."""
    if frame.dtype == np.uint8:
        frame = frame.astype(np.uint16) * np.uint16(257)
    if frame.ndim == 3 and frame.shape[2] == 4:
        alpha = frame[:, :, 3:4].astype(np.float32) / 65535.0
        frame = np.rint(frame[:, :, :3].astype(np.float32) * alpha).astype(np.uint16)
    if frame.ndim == 2:
        frame = cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)
    return np.ascontiguousarray(frame)


def _converted(image: np.ndarray, pix_fmt: str, colour: Colour | None) -> av.VideoFrame:
    """A BGR frame in ``pix_fmt`` with the matrix and range of ``colour`` (swscale, accurate
    rounding), tagged with all four of its properties; the 8-bit BT.601 limited-range default
    goes through OpenCV (:func:`_yuv420`), as before."""
    matrix = colour.matrix if colour is not None and colour.matrix != 2 else _SMPTE170M
    range_ = colour.range if colour is not None and colour.range else _TV_RANGE
    alpha = image.ndim == 3 and image.shape[2] == 4
    if pix_fmt == "yuv420p" and matrix in (_SMPTE170M, 5) and range_ == _TV_RANGE and not alpha:
        frame = _yuv420(image)  # BT.601's matrix: bt470bg (5) and smpte170m (6) are one
    else:
        source = "bgr48le" if image.dtype == np.uint16 else ("bgra" if alpha else "bgr24")
        frame = av.VideoFrame.from_ndarray(image, format=source).reformat(
            format=pix_fmt,
            dst_colorspace=matrix,
            dst_color_range=range_,
            interpolation=_ACCURATE,
        )
    frame.colorspace = matrix
    frame.color_range = range_
    if colour is not None:
        frame.color_primaries = colour.primaries
        frame.color_trc = colour.transfer
    return frame


class VideoWriter(FrameWriter):
    """``.mp4`` / ``.webm`` / ``.mov`` / ``.mkv`` through PyAV (see the module notes).

    ``pix_fmt`` ``yuv420p10le`` (HEVC, VP9, AV1) keeps 16-bit frames to 10 bits. ``colour``
    (an input video's :class:`~motionfx.io.formats.Colour`) gives the output's tags and the
    matrix and range its frames are converted with; None: BT.601, limited range."""

    #: Decode the finished file back before committing it. Off only for a chunked render's
    #: segments (:mod:`motionfx.rendering.chunked`): the joined output is decoded back, every frame.
    verify = True

    def __init__(
        self,
        path: Path,
        kind: str,
        fps: float,
        overwrite: bool,
        *,
        codec: Codec,
        quality: float | None,
        audio=None,
        time_base: Fraction | None = None,
        pix_fmt: str | None = None,
        colour: Colour | None = None,
    ) -> None:
        self.codec = codec
        self.pix_fmt = check_pix_fmt(pix_fmt, codec, path)
        # VP9 holds alpha (yuva420p, WebM's alpha channel): BGRA frames keep it unless another
        # pixel format was asked for
        self.keeps_alpha = codec.name == "vp9" and pix_fmt in (None, "yuva420p")
        if self.pix_fmt != "yuv420p":
            try:
                formats = [f.name for f in av.codec.Codec(codec.encoder, "w").video_formats or ()]
            except (FFmpegError, ValueError):
                formats = []
            if self.pix_fmt not in formats:
                raise OutputError(
                    f"{path}: this build of FFmpeg's {codec.encoder} has no {self.pix_fmt} "
                    f"(it takes {', '.join(formats) or 'none'})"
                )
        self.colour = colour
        self.keeps_depth = self.pix_fmt == "yuv420p10le"
        self.quality = codec.quality if quality is None else quality
        self.audio_track = audio
        self._time_base = Fraction(time_base) if time_base else None
        self._container: OutputContainer | None = None
        self._fd: int | None = None
        self._stream: VideoStream | None = None
        self._audio: AudioPass | None = None
        self._pending: tuple[np.ndarray, int] | None = None
        self._durations: dict[int, int] = {}
        super().__init__(path, kind, fps, overwrite)

    def _create_temp(self) -> None:
        fd = self._temp_file()
        # FFmpeg opens its output by name, UTF-8 only, and reopens it by name for the
        # faststart pass: on Linux the descriptor's /proc name serves both, whatever bytes the
        # real path holds.
        self._fd = fd
        name = f"/proc/self/fd/{fd}" if os.path.isdir("/proc/self/fd") else self._temp
        options = {"movflags": "+faststart"} if self.kind in ("mp4", "mov") else {}
        try:
            self._container = av.open(
                name, "w", format=MUXERS.get(self.kind, self.kind), options=options
            )
        except (FFmpegError, ValueError, UnicodeError) as err:
            os.close(fd)
            self._fd = None
            raise OutputError(
                f"{self.path}: cannot start a .{self.kind} file: {reason(err)}"
            ) from None
        self._staging.release = self._release

    def _release(self) -> None:
        if self._audio is not None:
            self._audio.close()
            self._audio = None
        if self._container is not None:
            try:
                self._container.close()
            except Exception:
                pass
            self._container = None
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def _open_stream(self, width: int, height: int) -> None:
        rate = Fraction(self.fps).limit_denominator(1_000_000)
        assert self._container is not None, "opened by _create_temp"
        try:
            stream = self._container.add_stream(self.codec.encoder, rate=rate)
        except (FFmpegError, ValueError) as err:
            raise OutputError(
                f"{self.path}: this build of FFmpeg cannot encode {self.codec.name}: {reason(err)}"
            ) from None
        if not isinstance(stream, VideoStream):
            raise OutputError(f"{self.path}: {self.codec.encoder} is not a video encoder")
        stream.width, stream.height = width, height
        stream.pix_fmt = self.pix_fmt
        stream.codec_context.time_base = self._time_base or 1 / rate
        colour = self.colour
        stream.codec_context.colorspace = (
            colour.matrix if colour is not None and colour.matrix != 2 else _SMPTE170M
        )
        stream.codec_context.color_range = (
            colour.range if colour is not None and colour.range else _TV_RANGE
        )
        if colour is not None:
            stream.codec_context.color_primaries = colour.primaries
            stream.codec_context.color_trc = colour.transfer
        options: dict[str, object] = dict(_ENCODER_OPTIONS.get(self.codec.encoder, {}))
        options["crf"] = f"{self.quality:g}"
        if self.codec.encoder == "libx264" and self.quality == 0:
            del options["profile"]  # lossless (-crf 0) is High 4:4:4 Predictive, not High
        if self.codec.encoder == "libx264" and width * height <= _LARGE:
            # frame threads, as FFmpeg's command line uses, rather than PyAV's sliced ones
            # (measured: benchmarks/README.md)
            stream.codec_context.thread_type = "FRAME"
        if self.codec.encoder == "libx264" and width * height > _LARGE:
            # x264's lookahead and B-frames hold about 20 frames: 540 MB at 4K, against 230 MB
            # without them (measured); the file is larger at the same CRF.
            options["x264-params"] = "bframes=0:rc-lookahead=0:sync-lookahead=0"
        stream.options = options
        if self.codec.encoder == "libx265":
            stream.codec_tag = "hvc1"  # the tag Safari and Chromium's MP4 demuxers expect
        self._stream = stream
        if self.audio_track is not None:
            self._audio = AudioPass(self.audio_track, self._container, self.kind, self.path)
        try:
            with quiet_native_stderr():  # x265 and SVT-AV1 print their banner at open
                stream.codec_context.open()
        except (FFmpegError, ValueError) as err:
            raise OutputError(
                f"{self.path}: cannot start the {self.codec.name} encoder at "
                f"{width}×{height}: {reason(err)}"
            ) from None

    def _encode(self, frame: np.ndarray, t: Fraction) -> None:
        h, w = frame.shape[:2]
        if self.keeps_depth:
            self.alpha_dropped |= frame.ndim == 3 and frame.shape[2] == 4  # no 10-bit alpha
            frame = _bgr16(frame)
        if self.codec.even and (h % 2 or w % 2):  # pad by replicating the last row/column
            frame = cv2.copyMakeBorder(frame, 0, h % 2, 0, w % 2, cv2.BORDER_REPLICATE)
        if self._stream is None:
            if self.keeps_alpha and frame.ndim == 3 and frame.shape[2] == 4:
                self.pix_fmt = "yuva420p"
            self._open_stream(frame.shape[1], frame.shape[0])
        pts = round(t / self._time_base_of())
        if self._pending is not None and pts <= self._pending[1]:
            pts = self._pending[1] + 1  # two times within one tick of the time base
        self._flush_pending(pts)
        self._pending = (frame, pts)
        if self._audio is not None:
            self._audio.feed(t)

    def _flush_pending(self, next_pts: int | None) -> None:
        """Encode the held frame, now that its duration (up to ``next_pts``) is known."""
        if self._pending is None:
            return
        image, pts = self._pending
        self._pending = None
        frame = _converted(image, self.pix_fmt, self.colour)
        frame.pts = pts
        frame.time_base = self._time_base_of()
        if next_pts is not None:
            frame.duration = next_pts - pts
            self._durations[pts] = next_pts - pts
        self._mux(self._opened()[1].encode(frame))

    def _opened(self) -> tuple[OutputContainer, VideoStream]:
        """The container and the video stream, once the first frame has opened them."""
        if self._container is None or self._stream is None:
            raise RuntimeError(f"{self.path}: the video stream is not open")
        return self._container, self._stream

    def _time_base_of(self) -> Fraction:
        time_base = self._opened()[1].codec_context.time_base
        assert time_base is not None, "set by _open_stream"
        return time_base

    def _mux(self, packets) -> None:
        container = self._opened()[0]
        try:
            for packet in packets:
                # libx264 does not pass frame durations on; the muxer would guess the last
                # frame's from the one before, and the output's duration would drift.
                duration = self._durations.pop(packet.pts, None)
                if duration is not None:
                    packet.duration = duration
                container.mux(packet)
        except (FFmpegError, OSError) as err:
            raise OutputError(f"{self.path}: cannot write the video: {reason(err)}") from None

    def _finish(self) -> None:
        end = self.duration
        container, stream = self._opened()
        tb, last = self._time_base_of(), self._pending[1] if self._pending else -1
        try:
            self._flush_pending(max(round(end / tb), last + 1))
            self._mux(stream.encode(None))
            if self._audio is not None:
                self._audio.finish(end)
                self._audio = None
            container.close()
            self._container = None
            if self._fd is not None:
                os.fsync(self._fd)
                os.close(self._fd)
                self._fd = None
        except (FFmpegError, OSError) as err:
            raise OutputError(f"{self.path}: cannot write the video: {reason(err)}") from None
        self._staging.release = None
        if self.verify:
            _check_complete(self, audio=self.audio_track is not None)
        self._commit()


class OpenCVVideoWriter(FrameWriter):
    """``--codec mp4v``: MPEG-4 Part 2 through ``cv2.VideoWriter`` (no audio; browsers do
    not play it)."""

    def __init__(
        self, path: Path, kind: str, fps: float, overwrite: bool, *, quality: float | None
    ) -> None:
        self.quality = 95.0 if quality is None else quality
        self._video: cv2.VideoWriter | None = None
        super().__init__(path, kind, fps, overwrite)

    def _create_temp(self) -> None:
        os.close(self._temp_file())
        try:
            self._temp.encode("utf-8")
        except UnicodeError:
            # OpenCV takes UTF-8 names only (other bytes crashed it); PyAV's codecs take any.
            raise OutputError(
                f"{self.path}: OpenCV's mp4v writer cannot take a path that is not "
                "UTF-8; use --codec h264 (the default)"
            ) from None

    def _encode(self, frame: np.ndarray, t: Fraction) -> None:
        h, w = frame.shape[:2]
        if h % 2 or w % 2:
            frame = cv2.copyMakeBorder(frame, 0, h % 2, 0, w % 2, cv2.BORDER_REPLICATE)
        if self._video is None:
            with quiet_native_stderr():
                video = cv2.VideoWriter(
                    self._temp,
                    cv2.CAP_FFMPEG,
                    cv2.VideoWriter.fourcc(*"mp4v"),
                    self.fps,
                    (frame.shape[1], frame.shape[0]),
                )
                video.set(cv2.VIDEOWRITER_PROP_QUALITY, self.quality)
            if not video.isOpened():
                raise OutputError(
                    f"{self.path}: OpenCV cannot encode mp4v video at "
                    f"{frame.shape[1]}×{frame.shape[0]}, {self.fps} fps"
                )
            self._video = video
            self._staging.release = video.release
        self._video.write(frame)

    def _finish(self) -> None:
        video, self._video = self._video, None
        self._staging.release = None
        if video is not None:
            with quiet_native_stderr():
                video.release()
        _check_complete(self)
        self._commit()
