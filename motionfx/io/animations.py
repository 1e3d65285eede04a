"""Image animations: GIF with an optimised palette, animated WebP and APNG, through FFmpeg's
encoders (PyAV).

GIF
    FFmpeg's ``palettegen`` / ``paletteuse`` pair: one 256-colour palette computed from every
    frame of the animation (no palette flicker between frames), applied with Sierra-2-4A
    error diffusion. The palette needs all frames before the first can be encoded, so frames
    are spooled to the temporary folder as fast-compressed PNGs and read twice at close;
    memory stays flat whatever the length. Delays are on GIF's 10 ms grid, rounded from each
    frame's cumulative time so that the total length is exact (30 fps → 30, 40, 30 ... ms).
WebP
    libwebp's animation encoder (lossy, quality 90 by default, ``--quality`` 0–100).
APNG
    FFmpeg's APNG encoder (lossless, 8-bit RGB).

``loop=True`` repeats forever, ``loop=False`` plays once (GIF: no NETSCAPE loop block).
"""

from __future__ import annotations

import os
import tempfile
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np
from av.video.stream import VideoStream

from ..errors import OutputError
from .atomic import temp_prefix
from .formats import WEBP_QUALITY
from .images import bgr8_frame
from .native import FFmpegError, av, reason
from .writer import FrameWriter


def _graph_frames(graph_sink):
    while True:
        try:
            yield graph_sink.pull()
        except (av.error.BlockingIOError, av.error.EOFError):
            return


class _Encoder:
    """One animation being encoded into ``file``: frames go in with their start and duration
    on a grid of 1/``unit`` s (the muxers take each frame's delay from its packet)."""

    def __init__(
        self,
        file: str,
        kind: str,
        codec: str,
        pix_fmt: str,
        size,
        fps: float,
        unit: int,
        container_options,
        options,
    ) -> None:
        self.unit = unit
        self.handle = open(file, "w+b")
        try:
            self.out = av.open(self.handle, "w", format=kind, options=container_options)
            stream = self.out.add_stream(codec, rate=Fraction(fps).limit_denominator(10**6))
            if not isinstance(stream, VideoStream):
                raise ValueError(f"{codec} is not a video encoder")
            self.stream = stream
            self.stream.width, self.stream.height = size
            self.stream.pix_fmt = pix_fmt
            self.stream.codec_context.time_base = Fraction(1, unit)
            self.stream.options = options or {}
        except BaseException:
            self.handle.close()
            raise
        self.durations: dict[int, int] = {}

    def add(self, frame, pts: int, duration: int) -> None:
        if isinstance(frame, np.ndarray):
            alpha = frame.ndim == 3 and frame.shape[2] == 4
            frame = av.VideoFrame.from_ndarray(frame, format="bgra" if alpha else "bgr24")
        frame.pts = pts
        frame.time_base = Fraction(1, self.unit)
        frame.duration = duration
        self.durations[pts] = duration
        self._mux(self.stream.encode(frame))

    def _mux(self, packets) -> None:
        for packet in packets:
            if packet.pts in self.durations and not packet.duration:
                packet.duration = self.durations[packet.pts]
            self.out.mux(packet)

    def close(self) -> None:
        self._mux(self.stream.encode(None))
        self.out.close()
        self.handle.flush()
        os.fsync(self.handle.fileno())
        self.handle.close()

    def abandon(self) -> None:
        try:
            self.out.close()
        except Exception:
            pass
        self.handle.close()


class _AnimationWriter(FrameWriter):
    """Common to the three: a temporary file, encoded at close or as frames come."""

    def __init__(
        self,
        path: Path,
        kind: str,
        fps: float,
        overwrite: bool,
        *,
        loop: bool = True,
        quality: float | None = None,
    ) -> None:
        self.loop = loop
        self.quality = quality
        self._times: list[Fraction] = []
        super().__init__(path, kind, fps, overwrite)

    def _create_temp(self) -> None:
        os.close(self._temp_file())

    def _fail(self, err: BaseException, what: str = "encode") -> OutputError:
        return OutputError(f"{self.path}: cannot {what} the {self.kind.upper()}: {reason(err)}")

    def _ticks(self, unit: int) -> list[int]:
        """Frame start times on a grid of 1/``unit`` s (cumulative rounding), and the end."""
        ticks = [round(t * unit) for t in self._times] + [round(self.duration * unit)]
        for i in range(1, len(ticks)):  # at least one tick per frame
            ticks[i] = max(ticks[i], ticks[i - 1] + 1)
        return ticks

    def _open_encoder(
        self, codec: str, pix_fmt: str, unit: int, container_options, options=None
    ) -> _Encoder:
        try:
            return _Encoder(
                self._temp,
                self.kind,
                codec,
                pix_fmt,
                self.size,
                self.fps,
                unit,
                container_options,
                options,
            )
        except (FFmpegError, OSError) as err:
            raise self._fail(err, "start") from None

    def _verify(self, count: int) -> None:
        if count != self.frames_written:
            raise OutputError(
                f"{self.path}: the written {self.kind.upper()} decodes to {count} of "
                f"its {self.frames_written} frames; disk full?"
            )

    def _count_with_ffmpeg(self) -> int:
        try:
            with open(self._temp, "rb") as handle, av.open(handle, "r") as container:
                return sum(1 for _ in container.decode(video=0))
        except (FFmpegError, OSError, IndexError) as err:
            raise OutputError(
                f"{self.path}: the written {self.kind.upper()} does not read back "
                f"({reason(err)}); disk full?"
            ) from None


class GifWriter(_AnimationWriter):
    """GIF through palettegen/paletteuse (see the module notes)."""

    def _create_temp(self) -> None:
        super()._create_temp()
        self._staging.folder = tempfile.mkdtemp(
            prefix=temp_prefix(self._target), suffix="tmp", dir=self._target.parent
        )

    #: BGRA frames become transparent where their alpha is under half (one palette entry is
    #: kept for it); partial coverage is lost, as GIF has no other.
    keeps_alpha = True
    _alpha = False

    def _frame_path(self, i: int) -> Path:
        return Path(self._temp_folder) / f"{i:06d}.png"

    def _encode(self, frame: np.ndarray, t: Fraction) -> None:
        if self.frames_written == 0:
            self._alpha = frame.ndim == 3 and frame.shape[2] == 4
        elif self._alpha != (frame.ndim == 3 and frame.shape[2] == 4):
            # frames as the first one was: an opaque one gains alpha, a BGRA one after an
            # opaque start is composited over black as the formats without alpha do
            frame = bgr8_frame(frame)
            if self._alpha:
                frame = cv2.cvtColor(frame, cv2.COLOR_BGR2BGRA)
        ok, buf = cv2.imencode(".png", frame, [cv2.IMWRITE_PNG_COMPRESSION, 1])
        if not ok:
            raise ValueError(f"cannot encode a {frame.dtype} frame of shape {frame.shape} as PNG")
        try:
            self._frame_path(self.frames_written).write_bytes(buf.tobytes())
        except OSError as err:
            raise OutputError(
                f"{self.path}: cannot spool frame {self.frames_written}: {reason(err)}"
            ) from None
        self._times.append(t)

    def _spooled(self):
        for i in range(self.frames_written):
            data = np.fromfile(self._frame_path(i), np.uint8)
            frame = cv2.imdecode(
                data, cv2.IMREAD_UNCHANGED if self._alpha else cv2.IMREAD_COLOR_BGR
            )
            if frame is None:
                raise OutputError(f"{self.path}: lost the spooled frame {i}")
            yield frame

    def _graph(self, with_palette: bool):
        if self.size is None:
            raise RuntimeError(f"{self.path}: no frame has set the size")
        w, h = self.size
        graph = av.filter.Graph()
        fmt = "bgra" if self._alpha else "bgr24"
        src = graph.add_buffer(width=w, height=h, format=fmt, time_base=Fraction(1, 100))
        sink = graph.add("buffersink")
        if not with_palette:
            node = graph.add(
                "palettegen", f"stats_mode=full:reserve_transparent={int(self._alpha)}"
            )
            src.link_to(node)
            node.link_to(sink)
            graph.configure()
            return graph, src, None, sink
        pal = graph.add_buffer(width=16, height=16, format="bgra", time_base=Fraction(1, 100))
        node = graph.add(
            "paletteuse",
            "dither=none:diff_mode=rectangle" + (":alpha_threshold=128" if self._alpha else ""),
        )
        src.link_to(node, 0, 0)
        pal.link_to(node, 0, 1)
        node.link_to(sink)
        graph.configure()
        return graph, src, pal, sink

    def _palette(self):
        graph, src, _, sink = self._graph(False)
        palettes = []
        for i, image in enumerate(self._spooled()):
            frame = av.VideoFrame.from_ndarray(image, format="bgra" if self._alpha else "bgr24")
            frame.pts = i
            src.push(frame)
            # A pull runs the graph: palettegen takes the frame in (it only answers at the
            # end), instead of the source queueing every frame of the animation in memory.
            palettes += _graph_frames(sink)
        src.push(None)
        palettes += _graph_frames(sink)
        if not palettes:
            raise OutputError(f"{self.path}: FFmpeg's palettegen gave no palette")
        return palettes[-1]

    def _paletted(self, palette):
        graph, src, pal, sink = self._graph(True)
        palette.pts = 0
        pal.push(palette)
        pal.push(None)
        for i, image in enumerate(self._spooled()):
            frame = av.VideoFrame.from_ndarray(image, format="bgra" if self._alpha else "bgr24")
            frame.pts = i
            src.push(frame)
            yield from _graph_frames(sink)
        src.push(None)
        yield from _graph_frames(sink)

    def _finish(self) -> None:
        encoder = None
        try:
            palette = self._palette()
            ticks = self._ticks(100)
            encoder = self._open_encoder("gif", "pal8", 100, {"loop": "0" if self.loop else "-1"})
            for i, frame in enumerate(self._paletted(palette)):
                encoder.add(frame, ticks[i], ticks[i + 1] - ticks[i])
            done: _Encoder = encoder
            encoder = None
            done.close()
        except (FFmpegError, OSError, ValueError) as err:
            raise self._fail(err) from None
        finally:
            if encoder is not None:
                encoder.abandon()
        self._verify(self._count_with_ffmpeg())
        self._commit()


class _StreamingAnimation(_AnimationWriter):
    """WebP and APNG: encoded as frames come, each one held until the next gives its
    duration."""

    codec = ""
    pix_fmt = ""
    alpha_pix_fmt = ""  # the pixel format of BGRA frames: their alpha kept
    keeps_alpha = True

    def _create_temp(self) -> None:
        super()._create_temp()
        self._encoder: _Encoder | None = None
        self._pending: tuple[np.ndarray, int] | None = None
        self._staging.release = self._release

    def _release(self) -> None:
        if self._encoder is not None:
            self._encoder.abandon()
            self._encoder = None

    def _tick(self, t: Fraction) -> int:
        tick = round(t * 1000)
        if self._pending is not None:
            tick = max(tick, self._pending[1] + 1)
        return tick

    def _flush_pending(self, next_tick: int) -> None:
        if self._pending is None:
            return
        image, tick = self._pending
        self._pending = None
        if self._encoder is None:
            raise RuntimeError(f"{self.path}: a frame is pending but no encoder is open")
        try:
            self._encoder.add(image, tick, next_tick - tick)
        except (FFmpegError, OSError) as err:
            raise self._fail(err) from None

    def _encode(self, frame: np.ndarray, t: Fraction) -> None:
        if self._encoder is None:
            self.size = (frame.shape[1], frame.shape[0])
            alpha = frame.ndim == 3 and frame.shape[2] == 4
            self._encoder = self._open_encoder(
                self.codec,
                self.alpha_pix_fmt if alpha else self.pix_fmt,
                1000,
                self._container_options(),
                self._options(),
            )
        tick = self._tick(t)
        self._flush_pending(tick)
        self._pending = (frame, tick)

    def _finish(self) -> None:
        last = self._pending[1] if self._pending is not None else -1
        self._flush_pending(max(round(self.duration * 1000), last + 1))
        encoder, self._encoder = self._encoder, None
        self._staging.release = None
        if encoder is None:
            raise OutputError(f"{self.path}: no frames were encoded")
        try:
            encoder.close()
        except (FFmpegError, OSError) as err:
            encoder.abandon()
            raise self._fail(err) from None
        self._verify(self._count())
        self._commit()

    def _container_options(self) -> dict:
        return {}

    def _options(self) -> dict:
        return {}

    def _count(self) -> int:
        return self._count_with_ffmpeg()


class WebPWriter(_StreamingAnimation):
    codec, pix_fmt, alpha_pix_fmt = "libwebp_anim", "yuv420p", "yuva420p"

    def _container_options(self) -> dict:
        return {"loop": "0" if self.loop else "1"}

    def _options(self) -> dict:
        return {"quality": f"{WEBP_QUALITY if self.quality is None else self.quality:g}"}

    def _count(self) -> int:
        """The frames of the written WebP: its ANMF chunks, counted by walking the RIFF
        structure (a truncated file fails the walk), then decoded up to the last one by
        OpenCV's libwebp reader (FFmpeg does not decode animated WebP). Asking for the last
        frame alone decodes them all in turn but keeps one, so memory stays flat."""
        try:
            data = np.fromfile(self._temp, np.uint8)
            frames = _webp_frames(data.tobytes())
            if frames:
                ok, animation = cv2.imdecodeanimation(data, frames - 1, 1)
                if not ok or len(animation.frames) != 1:
                    return 0
            return frames
        except (cv2.error, OSError) as err:
            raise OutputError(
                f"{self.path}: the written WebP does not read back ({reason(err)}); disk full?"
            ) from None


def _webp_frames(data: bytes) -> int:
    """Number of ANMF (animation frame) chunks of a WebP file; 0 if its RIFF structure is
    broken or cut short."""
    if len(data) < 12 or data[:4] != b"RIFF" or data[8:12] != b"WEBP":
        return 0
    if int.from_bytes(data[4:8], "little") + 8 != len(data):
        return 0
    pos, frames = 12, 0
    while pos + 8 <= len(data):
        size = int.from_bytes(data[pos + 4 : pos + 8], "little")
        frames += data[pos : pos + 4] == b"ANMF"
        pos += 8 + size + (size & 1)  # chunks are padded to an even size
    return frames if pos == len(data) else 0


class ApngWriter(_StreamingAnimation):
    codec, pix_fmt, alpha_pix_fmt = "apng", "rgb24", "rgba"

    def _container_options(self) -> dict:
        return {"plays": "0" if self.loop else "1"}

    def _options(self) -> dict:
        return {"pred": "mixed"}


ANIMATION_WRITERS = {"gif": GifWriter, "webp": WebPWriter, "apng": ApngWriter}
