"""What a path asks for: the output format from its extension, the codecs each container
takes, what counts as a video or an image-sequence input, and the pixel limits of inputs."""

from __future__ import annotations

import os
import re
import stat
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError, OutputError
from .atomic import output_stat
from .native import reason

#: Output kinds, as returned by :func:`output_kind`; ``'png'`` is a directory of PNG frames.
SUPPORTED_OUTPUTS = ("mp4", "webm", "mov", "mkv", "gif", "webp", "apng", "png")
_OUTPUT_EXTENSIONS = {
    ".mp4": "mp4",
    ".webm": "webm",
    ".mov": "mov",
    ".mkv": "mkv",
    ".gif": "gif",
    ".webp": "webp",
    ".apng": "apng",
}
_ALLOWED_OUTPUTS_TEXT = (
    ".mp4, .webm, .mov, .mkv, .gif, .webp, .apng, or a directory (a path with no extension) "
    "for PNG frames"
)
#: The kinds that are video containers (with codecs, quality and audio).
VIDEO_KINDS = ("mp4", "webm", "mov", "mkv")
#: FFmpeg's muxer of each video kind, where its name is not the kind's.
MUXERS = {"mkv": "matroska"}
#: The output kind of a stream (``-o -``: standard output, or a writable binary file object):
#: a streamable container, chosen by ``format`` (:data:`PIPE_FORMATS`), never a folder.
PIPE = "pipe"
#: The containers a stream can be written as (FFmpeg's ``-f`` names), default first:
#: Matroska, fragmented MP4, NUT, and raw YUV frames (``yuv4mpegpipe``, no audio).
PIPE_FORMATS = ("matroska", "mp4", "nut", "yuv4mpegpipe")
_PIPE_ALIASES = {"mkv": "matroska", "y4m": "yuv4mpegpipe", "fmp4": "mp4"}
#: The kinds that are image animations (no audio).
ANIMATION_KINDS = ("gif", "webp", "apng")

#: Extensions that :func:`is_video` takes for a video input (a GIF is read as a video).
VIDEO_EXTENSIONS = (
    ".mp4",
    ".m4v",
    ".mov",
    ".avi",
    ".mkv",
    ".webm",
    ".gif",
    ".apng",
    ".nut",
    ".y4m",
    ".ts",
)

#: Extensions of the frames of an image sequence (a folder input).
IMAGE_EXTENSIONS = (
    ".png",
    ".jpg",
    ".jpeg",
    ".tif",
    ".tiff",
    ".bmp",
    ".webp",
    ".exr",
    ".pnm",
    ".ppm",
    ".pgm",
    ".jp2",
)

#: Default pixel limit (width × height) of an input image or video frame: 50 megapixels.
DEFAULT_MAX_PIXELS = 50_000_000

#: Browsers play GIF frame delays under 20 ms as 100 ms, so faster GIFs are refused.
GIF_MAX_FPS = 50.0
#: A GIF frame delay is a 16-bit count of centiseconds: at most 655.35 s per frame.
GIF_MIN_FPS = 100.0 / 65535.0


@dataclass(frozen=True)
class Codec:
    """A video codec as the CLI names it (FFmpeg's names) and how it is encoded."""

    name: str  # FFmpeg's codec name: h264, hevc, vp9, av1, mp4v
    encoder: str  # the encoder: a PyAV/FFmpeg encoder name, or "opencv" for mp4v
    quality: float  # default --quality (CRF, lower is better)
    quality_range: tuple[float, float]
    even: bool  # 4:2:0 encoders that need even frame sizes (padded by one row/column)


CODECS = {
    "h264": Codec("h264", "libx264", 18, (0, 51), True),
    "hevc": Codec("hevc", "libx265", 20, (0, 51), True),
    "vp9": Codec("vp9", "libvpx-vp9", 32, (0, 63), False),
    "av1": Codec("av1", "libsvtav1", 30, (1, 63), False),
    "mp4v": Codec("mp4v", "opencv", 95, (1, 100), True),  # OpenCV's quality: higher is better
}
# FFmpeg's encoder names and common spellings of the same codecs.
_CODEC_ALIASES = {
    "libx264": "h264",
    "avc": "h264",
    "x264": "h264",
    "libx265": "hevc",
    "h265": "hevc",
    "x265": "hevc",
    "libvpx-vp9": "vp9",
    "libsvtav1": "av1",
    "mpeg4": "mp4v",
}
#: The codecs each video container takes, default first.
CONTAINER_CODECS = {
    "mp4": ("h264", "hevc", "vp9", "av1", "mp4v"),
    "webm": ("vp9", "av1"),
    "mov": ("h264", "hevc", "mp4v"),
    "mkv": ("h264", "hevc", "vp9", "av1"),
}
#: The audio codecs each container can take as they are (copied); others are re-encoded to
#: the first.
CONTAINER_AUDIO = {
    "mp4": ("aac", "mp3", "ac3", "eac3", "alac", "opus", "flac"),
    "webm": ("opus", "vorbis"),
    "mov": ("aac", "mp3", "ac3", "eac3", "alac"),
    "mkv": ("aac", "mp3", "ac3", "eac3", "alac", "opus", "vorbis", "flac"),
    "matroska": ("aac", "mp3", "ac3", "eac3", "alac", "opus", "vorbis", "flac"),
    "nut": ("aac", "mp3", "ac3", "opus", "vorbis", "flac"),
}
AUDIO_ENCODERS = {"aac": "aac", "opus": "libopus"}

#: The pixel formats of a video output (``--pix-fmt``, FFmpeg's names) and the codecs that
#: take each; the first is the default.
PIX_FMTS = {
    "yuv420p": ("h264", "hevc", "vp9", "av1", "mp4v"),
    "yuv420p10le": ("hevc", "vp9", "av1"),
    "yuva420p": ("vp9",),  # with alpha: chosen by itself for BGRA frames in VP9
}


def check_pix_fmt(pix_fmt: str | None, codec: Codec, shown: Path) -> str:
    """``pix_fmt`` (None: ``yuv420p``) if ``codec`` can be encoded in it; OutputError naming
    the pixel formats and codecs allowed otherwise."""
    if pix_fmt is None:
        return "yuv420p"
    name = str(pix_fmt).lower()
    if name not in PIX_FMTS:
        raise OutputError(f"{shown}: pixel format '{pix_fmt}' is not one of {', '.join(PIX_FMTS)}")
    if codec.name not in PIX_FMTS[name]:
        raise OutputError(
            f"{shown}: {codec.name} is not written as {name} here; {name} is for "
            f"{', '.join(PIX_FMTS[name])}"
        )
    return name


@dataclass(frozen=True)
class Colour:
    """A video's colour properties, as FFmpeg's enumerations number them (``AVColorSpace``,
    ``AVColorPrimaries``, ``AVColorTransferCharacteristic``, ``AVColorRange``; 2 and 0 mean
    unspecified): the matrix of its RGB <-> YUV conversion, the primaries and transfer of its
    RGB values (carried as tags: the pixels are never linearised), and its range (1: limited,
    "tv"; 2: full, "pc")."""

    matrix: int = 2
    primaries: int = 2
    transfer: int = 2
    range: int = 0


#: --quality of WebP (libwebp's 0..100, higher is better) and its default.
WEBP_QUALITY = 90.0


def codec_for(kind: str, name: str | None, shown: Path) -> Codec | None:
    """The :class:`Codec` for output kind ``kind`` asked as ``name`` (None: the default);
    None for the kinds without a codec choice. OutputError for a codec the container cannot
    hold, naming the allowed ones."""
    allowed = CONTAINER_CODECS.get(kind)
    if allowed is None:
        if name is not None:
            raise OutputError(
                f"{shown}: a .{kind} output has no codec choice (--codec {name}); "
                f"codecs are for {', '.join('.' + k for k in CONTAINER_CODECS)}"
            )
        return None
    if name is None:
        return CODECS[allowed[0]]
    key = _CODEC_ALIASES.get(name.lower(), name.lower())
    if key not in allowed:
        raise OutputError(
            f"{shown}: codec '{name}' cannot go in a .{kind} file; allowed: {', '.join(allowed)}"
        )
    return CODECS[key]


def pipe_format(name: str | None) -> str:
    """The container of a stream output (``-f``/``--format``): one of :data:`PIPE_FORMATS`
    (``mkv`` and ``y4m`` are accepted for ``matroska`` and ``yuv4mpegpipe``); None: the
    default, Matroska. OutputError naming the allowed ones otherwise."""
    if name is None:
        return PIPE_FORMATS[0]
    key = _PIPE_ALIASES.get(str(name).lower(), str(name).lower())
    if key not in PIPE_FORMATS:
        raise OutputError(
            f"-: format '{name}' cannot be streamed to standard output; allowed: "
            f"{', '.join(PIPE_FORMATS)} (or mkv, y4m)"
        )
    return key


def is_stream(path) -> bool:
    """Whether an output is a stream: ``"-"`` (standard output) or a writable file object."""
    if isinstance(path, (str, os.PathLike)):
        return os.fspath(path) == "-"
    return hasattr(path, "write")


def output_kind(path) -> str:
    """The output format a path asks for: one of :data:`SUPPORTED_OUTPUTS`, or :data:`PIPE`
    for ``"-"`` (standard output) and a writable binary file object.

    An existing directory, a path ending with a separator or a path without an extension
    means a directory of PNG frames; otherwise the extension decides (case-insensitively).

    Raises
    ------
    OutputError
        For any other extension, listing the allowed ones.
    """
    if is_stream(path):
        return PIPE
    text = os.fspath(path)
    p = Path(text)
    if text.endswith((os.sep, "/")) or not p.suffix:
        return "png"
    st = output_stat(p, p)
    if st is not None and stat.S_ISDIR(st.st_mode):
        return "png"
    kind = _OUTPUT_EXTENSIONS.get(p.suffix.lower())
    if kind is None:
        raise OutputError(
            f"{p}: unsupported output extension '{p.suffix}'; allowed: {_ALLOWED_OUTPUTS_TEXT}"
        )
    return kind


def is_video(path: str | os.PathLike) -> bool:
    """Whether ``path`` names a video input, by its extension (:data:`VIDEO_EXTENSIONS`)."""
    return Path(path).suffix.lower() in VIDEO_EXTENSIONS


_PATTERN = re.compile(r"%(0?\d*)d")


def is_sequence(path: str | os.PathLike) -> bool:
    """Whether ``path`` names an image sequence: an existing directory (of frames) or an
    FFmpeg-style pattern with one ``%d`` / ``%05d`` field (``shots/img%04d.png``)."""
    text = os.fspath(path)
    if len(_PATTERN.findall(text)) == 1 and "%" not in _PATTERN.sub("", text):
        return True
    try:
        return stat.S_ISDIR(os.stat(path).st_mode)
    except (OSError, ValueError):
        return False


def sequence_pattern(path: str | os.PathLike) -> re.Match[str] | None:
    return _PATTERN.search(os.fspath(path))


def stat_input(path: Path) -> os.stat_result:
    """Stat an input file, turning each failure into a one-line InputError that names the
    real cause (missing, unreadable, a directory, a device or FIFO, empty)."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (OSError, ValueError) as err:
        raise InputError(f"{path}: cannot be read: {reason(err)}") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"{path}: is a directory, not an image or video file")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(
            f"{path}: is not a regular file (a device, FIFO or socket); give an image or video file"
        )
    if st.st_size == 0:
        raise InputError(f"{path}: is an empty file")
    return st


def check_pixels(path: Path, width: int, height: int, max_pixels: int | None, what: str) -> None:
    if max_pixels is not None and width * height > max_pixels:
        raise InputError(
            f"{path}: {what} of {width}×{height} = {width * height} pixels is over the limit "
            f"of {max_pixels} pixels (max_pixels)"
        )
