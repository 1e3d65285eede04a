"""Reading images and videos, and writing animations atomically.

Inputs
    :func:`read_image` reads a still with OpenCV, keeping its depth and alpha;
    :func:`open_video` streams the frames of a video file. Both turn every failure — missing,
    empty, corrupt, unsupported, too large — into one-line :class:`~motionfx.errors.InputError`
    messages that name the file; OpenCV's and FFmpeg's own console chatter is kept off stderr.

Outputs
    :func:`open_writer` picks the format from the output path (:func:`output_kind`):

    ``.mp4``
        MPEG-4 Part 2 (fourcc ``mp4v``) through ``cv2.VideoWriter``. The pip builds of OpenCV
        carry no H.264 encoder, so browsers may not play it; ``.webm`` is the web format.
    ``.webm``
        VP9 (fourcc ``VP90``, yuv420p) through ``cv2.VideoWriter``: plays in browsers.
    ``.gif``
        OpenCV's animated GIF encoder (``cv2.imwriteanimation``), looping forever.
    a directory, or a path with no extension
        Numbered PNG frames ``frame_00000.png``, ``frame_00001.png``, ... (16-bit and alpha
        kept).

    Every output is written beside its target under a hidden temporary name (same folder, so
    the final rename is atomic) and renamed onto the target only by a successful
    :meth:`FrameWriter.close`. An exception, ``KeyboardInterrupt`` or :meth:`FrameWriter.abort`
    removes the temporary output and leaves any existing target untouched. Missing parent
    folders are created at open (and removed again if the write is abandoned), and the
    temporary output is created at open too, so an unwritable destination is an
    :class:`~motionfx.errors.OutputError` before any frame is computed.

Frame conventions for the video formats (mp4, webm, gif), which hold 8-bit BGR only:
uint16 is scaled by 255/65535 (rounded), float is taken on the 0..255 scale of
:func:`motionfx.imaging.to_float` applied to uint8 (rounded, clipped), gray is replicated to
BGR, and BGRA is composited over black (the alpha-premultiplied colour). MP4 and WebM need
even dimensions: an odd width or height is padded by one replicated column or row (OpenCV
would otherwise silently drop the last one). PNG frames keep uint8 and uint16, gray, BGR and
BGRA as given; float becomes uint8 as above.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import shutil
import signal
import stat
import struct
import sys
import tempfile
import threading
import weakref
from collections.abc import Callable, Iterator
from pathlib import Path

import cv2
import numpy as np

from .errors import InputError, OutputError
from .imaging import check_image

__all__ = [
    "SUPPORTED_OUTPUTS",
    "VIDEO_EXTENSIONS",
    "DEFAULT_MAX_PIXELS",
    "GIF_MAX_FPS",
    "GIF_MIN_FPS",
    "GIF_MAX_TOTAL_PIXELS",
    "FrameWriter",
    "VideoReader",
    "check_image_output",
    "is_video",
    "open_video",
    "open_writer",
    "output_kind",
    "read_image",
    "write_image",
]

#: Output kinds, as returned by :func:`output_kind`; ``'png'`` is a directory of PNG frames.
SUPPORTED_OUTPUTS = ("mp4", "webm", "gif", "png")
_OUTPUT_EXTENSIONS = {".mp4": "mp4", ".webm": "webm", ".gif": "gif"}
_ALLOWED_OUTPUTS_TEXT = (
    ".mp4, .webm, .gif, or a directory (a path with no extension) for PNG frames"
)

#: Extensions that :func:`is_video` takes for a video input (a GIF is read as a video).
VIDEO_EXTENSIONS = (".mp4", ".m4v", ".mov", ".avi", ".mkv", ".webm", ".gif")

#: Default pixel limit (width × height) of an input image or video frame: 50 megapixels.
DEFAULT_MAX_PIXELS = 50_000_000

#: Browsers play GIF frame delays under 20 ms as 100 ms, so faster GIFs are refused.
GIF_MAX_FPS = 50.0
#: A GIF frame delay is a 16-bit count of centiseconds: at most 655.35 s per frame.
GIF_MIN_FPS = 100.0 / 65535.0
#: cv2.imwriteanimation needs every frame decoded at once: the total pixel count of a GIF is
#: capped (about 300 MB of BGR frames at close).
GIF_MAX_TOTAL_PIXELS = 100_000_000

# OpenCV's GIF defaults map colours onto a fixed 3-3-2 palette with error diffusion (grainy,
# 21 dB PSNR on samples/coffee.png); quality 8 builds one 256-colour octree palette for the
# whole animation (no palette flicker between frames), and dither level 3 is the encoder's
# "none" (37 dB). No transparent index: alpha is composited before encoding.
_GIF_PARAMS = [
    cv2.IMWRITE_GIF_QUALITY, 8,
    cv2.IMWRITE_GIF_DITHER, 3,
    cv2.IMWRITE_GIF_TRANSPARENCY, 0,
]

_FRAME_NAME = "frame_{:05d}.png"
_FRAME_RE = re.compile(r"frame_\d{5,}\.png")
_FOURCC = {"mp4": "mp4v", "webm": "VP90"}

# Console lines that OpenCV, FFmpeg, libpng and libjpeg print for conditions this module
# reports itself (or, for the WebM tag notice, that are harmless: FFmpeg's WebM muxer has no
# fourcc table at all, so OpenCV warns for every tag, including the right one).
_NATIVE_NOISE = re.compile(
    rb"^(OpenCV: FFMPEG: |\[ ?(WARN|ERROR|INFO|DEBUG):|\[[^\]]+ @ (0x)?[0-9a-fA-F]+\] "
    rb"|libpng (warning|error)|Corrupt JPEG|Premature end of JPEG|Invalid JPEG|Not a JPEG"
    rb"|Unsupported JPEG|Bogus |Huffman )"
)


# --------------------------------------------------------------------------- helpers


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back during a few renames that must not be separated.

    Replacing a frame directory takes two renames (old frames aside, new ones in); a Ctrl-C
    between them would leave no target and the old frames stranded under a hidden name.
    Signals that arrive meanwhile are recorded and raised again when the block ends, so their
    own handlers run then. (Deferred at the Python level: blocking them with pthread_sigmask
    would not hold them back from numba's worker threads.)
    """
    if threading.current_thread() is not threading.main_thread():
        yield  # only the main thread can set handlers, and only it runs them
        return
    pending: list[int] = []
    names = (signal.SIGINT, signal.SIGTERM)
    previous = {signum: signal.signal(signum, lambda n, _: pending.append(n)) for signum in names}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            if handler is not None:  # None: installed outside Python, cannot be restored
                signal.signal(signum, handler)
        for signum in pending:
            signal.raise_signal(signum)


@contextlib.contextmanager
def _quiet_native_stderr() -> Iterator[None]:
    """Keep native libraries' notices off stderr (file descriptor 2) inside the block.

    OpenCV and FFmpeg print from C straight to fd 2, out of Python's reach, so fd 2 is
    pointed at a temporary file for the duration; afterwards every captured line that is not
    known library chatter (:data:`_NATIVE_NOISE`) is written back, so nothing else is lost.
    """
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):  # no usable fd 2 (embedded interpreter)
        yield
        return
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            lines = sink.read().splitlines(keepends=True)
            kept = [line for line in lines if not _NATIVE_NOISE.match(line)]
            if kept:
                with contextlib.suppress(OSError, ValueError):
                    os.write(2, b"".join(kept))


def _reason(err: OSError) -> str:
    """An OSError as a short lower-case phrase ("permission denied")."""
    text = err.strerror or str(err)
    return text[:1].lower() + text[1:]


def _umask() -> int:
    """The process umask, for giving committed outputs the usual permissions."""
    with contextlib.suppress(OSError, ValueError):  # Linux exposes it without changing it
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    mask = os.umask(0o022)  # elsewhere it can only be read by setting it; restore at once
    os.umask(mask)
    return mask


def _fsync(path: str | os.PathLike) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _output_stat(path: Path, shown: Path) -> os.stat_result | None:
    """``os.stat(path)``, or None if nothing is there; a path the system refuses to look up
    (name too long, symlink loop, NUL byte, ...) is an OutputError naming ``shown``.

    Path.exists() and is_dir() raise on those instead of answering.
    """
    try:
        return os.stat(path)
    except (FileNotFoundError, NotADirectoryError):  # a file as a parent: mkdir says so
        return None
    except OSError as err:
        raise OutputError(f"{shown}: unusable output path: {_reason(err)}") from None
    except ValueError as err:
        raise OutputError(f"{shown!r}: unusable output path: {err}") from None


def _nearest_folder(folder: Path, what: Path) -> tuple[Path, list[Path]]:
    """The nearest existing ancestor of ``folder`` (itself included), where files get
    created, and the missing folders below it, innermost first. OutputError if that ancestor
    is a file (mkdir would only say "file exists")."""
    missing = []
    probe = folder
    while (st := _output_stat(probe, what)) is None and probe != probe.parent:
        missing.append(probe)
        probe = probe.parent
    if st is not None and not stat.S_ISDIR(st.st_mode):
        raise OutputError(
            f"{what}: cannot create the output directory {folder}: {probe} is a file, "
            "not a directory"
        )
    return probe, missing


def _make_parents(folder: Path, what: Path) -> list[Path]:
    """Create ``folder`` and any missing ancestors; return those created, outermost first."""
    _, missing = _nearest_folder(folder, what)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(
            f"{what}: cannot create the output directory {folder}: {_reason(err)}"
        ) from None
    return missing[::-1]


def _remove_dirs(created: list[Path]) -> None:
    """Remove directories this module created, innermost first, if they are still empty."""
    for folder in reversed(created):
        with contextlib.suppress(OSError):
            folder.rmdir()


def _stat_input(path: Path) -> os.stat_result:
    """Stat an input file, turning each failure into a one-line InputError."""
    try:
        st = path.stat()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except OSError as err:
        raise InputError(f"{path}: cannot be read: {_reason(err)}") from None
    if path.is_dir():
        raise InputError(f"{path}: is a directory, not an image or video file")
    if st.st_size == 0:
        raise InputError(f"{path}: is an empty file")
    return st


def _check_pixels(path: Path, width: int, height: int, max_pixels: int | None, what: str) -> None:
    if max_pixels is not None and width * height > max_pixels:
        raise InputError(
            f"{path}: {what} of {width}×{height} = {width * height} pixels is over the limit "
            f"of {max_pixels} pixels (max_pixels)"
        )


# ------------------------------------------------------------------------------ images

# Magic numbers of the formats whose header _header_size understands, and a few others that
# only serve to tell a corrupt image ("this is a PNG, but broken") from a non-image.
_MAGIC = (
    (b"\x89PNG\r\n\x1a\n", "PNG"),
    (b"\xff\xd8\xff", "JPEG"),
    (b"GIF87a", "GIF"),
    (b"GIF89a", "GIF"),
    (b"BM", "BMP"),
    (b"II*\x00", "TIFF"),
    (b"MM\x00*", "TIFF"),
)
# Start-of-frame markers: every SOFn except DHT (C4), JPG (C8) and DAC (CC).
_JPEG_SOF = frozenset(range(0xC0, 0xD0)) - {0xC4, 0xC8, 0xCC}


def _sniff_format(data: bytes) -> str | None:
    for magic, name in _MAGIC:
        if data.startswith(magic):
            return name
    if data[:4] == b"RIFF" and data[8:12] == b"WEBP":
        return "WebP"
    return None


def _header_size(data: bytes, fmt: str | None) -> tuple[int, int] | None:
    """(width, height) read from the header of a PNG, JPEG, GIF, BMP or WebP; else None.

    OpenCV has no header-only size query, and the point is to refuse a huge image before
    decoding it, so the few common layouts are read here; other formats are checked after
    decoding (OpenCV itself refuses anything over 2**30 pixels).
    """
    try:
        if fmt == "PNG" and data[12:16] == b"IHDR":
            return struct.unpack_from(">II", data, 16)
        if fmt == "GIF":
            return struct.unpack_from("<HH", data, 6)
        if fmt == "BMP":
            if struct.unpack_from("<I", data, 14)[0] == 12:  # OS/2 BITMAPCOREHEADER
                return struct.unpack_from("<HH", data, 18)
            width, height = struct.unpack_from("<ii", data, 18)
            return abs(width), abs(height)  # a negative height means top-down rows
        if fmt == "WebP":
            chunk = data[12:16]
            if chunk == b"VP8 ":
                width, height = struct.unpack_from("<HH", data, 26)
                return width & 0x3FFF, height & 0x3FFF
            if chunk == b"VP8L":
                bits = struct.unpack_from("<I", data, 21)[0]
                return 1 + (bits & 0x3FFF), 1 + ((bits >> 14) & 0x3FFF)
            if chunk == b"VP8X":
                w = int.from_bytes(data[24:27], "little") + 1
                h = int.from_bytes(data[27:30], "little") + 1
                return w, h
        if fmt == "JPEG":
            # Walk the marker segments up to the first start-of-frame (height, then width).
            i = 2
            while i + 4 <= len(data):
                if data[i] != 0xFF:
                    return None
                marker = data[i + 1]
                if marker == 0xFF:  # fill byte
                    i += 1
                    continue
                if marker in (0x01, *range(0xD0, 0xD9)):  # markers without a length
                    i += 2
                    continue
                if marker in _JPEG_SOF:
                    height, width = struct.unpack_from(">HH", data, i + 5)
                    return width, height
                if marker == 0xDA:  # start of scan before any frame header
                    return None
                i += 2 + struct.unpack_from(">H", data, i + 2)[0]
    except struct.error:
        return None
    return None


def read_image(path: str | os.PathLike, max_pixels: int | None = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """Read an image file as OpenCV does, keeping its bit depth and alpha channel.

    Parameters
    ----------
    path : str or path-like
        The image file. The format is recognised from the content, not the extension (a JPEG
        named ``.png`` loads as the JPEG it is). Anything OpenCV decodes is accepted: PNG,
        JPEG, TIFF, WebP, BMP, GIF (first frame), PNM, ...
    max_pixels : int or None, optional
        Refuse images with more than this many pixels (width × height); ``None`` for no limit
        beyond OpenCV's own (2**30). For PNG, JPEG, GIF, BMP and WebP the size is read from
        the header, before anything is decoded; files larger than 16 bytes per allowed pixel
        are refused unread.

    Returns
    -------
    ndarray
        H×W (gray) or H×W×3 (BGR) or H×W×4 (BGRA), uint8 or uint16 (float32 for HDR
        formats), as ``cv2.IMREAD_UNCHANGED`` gives it. JPEGs are decoded with their EXIF
        orientation applied (they have no alpha to keep).

    Raises
    ------
    InputError
        One line naming ``path``: missing file, a directory, an empty, unreadable, corrupt
        or truncated file, a format OpenCV cannot read, more than ``max_pixels`` pixels, or
        a float image with NaN or infinite values.
    """
    path = Path(path)
    st = _stat_input(path)
    if max_pixels is not None and st.st_size > 16 * max_pixels + (1 << 20):
        raise InputError(
            f"{path}: the file is {st.st_size} bytes, too large for the limit of {max_pixels} "
            "pixels (max_pixels)"
        )
    try:
        data = path.read_bytes()
    except OSError as err:
        raise InputError(f"{path}: cannot be read: {_reason(err)}") from None
    fmt = _sniff_format(data)
    size = _header_size(data, fmt)
    if size is not None:
        _check_pixels(path, size[0], size[1], max_pixels, "the image")
    # IMREAD_UNCHANGED ignores EXIF orientation; JPEGs have no alpha, so for them the
    # any-depth/any-colour mode gives the same pixels, rotated as the camera meant.
    flags = cv2.IMREAD_ANYDEPTH | cv2.IMREAD_ANYCOLOR if fmt == "JPEG" else cv2.IMREAD_UNCHANGED
    try:
        with _quiet_native_stderr():
            image = cv2.imdecode(np.frombuffer(data, np.uint8), flags)
    except cv2.error:
        image = None
    if image is None:
        if fmt is None:
            with _quiet_native_stderr():
                known = cv2.haveImageReader(str(path))
            if not known:
                raise InputError(
                    f"{path}: not an image format OpenCV can read (PNG, JPEG, TIFF, WebP, BMP, "
                    "GIF, PNM, ...)"
                )
        kind = f"{fmt} " if fmt else ""
        raise InputError(
            f"{path}: cannot decode this {kind}image: the file is corrupt or truncated"
        )
    _check_pixels(path, image.shape[1], image.shape[0], max_pixels, "the image")
    if image.dtype.kind == "f" and not np.isfinite(image).all():  # float TIFF, EXR, HDR
        raise InputError(f"{path}: the image has NaN or infinite pixel values; give finite "
                         "pixels (an 8- or 16-bit image, or float with finite values)")
    return image


def _check_image_extension(path: Path) -> None:
    """OutputError unless OpenCV can write an image with ``path``'s extension."""
    if not path.suffix:
        raise OutputError(f"{path}: an image needs an extension such as .png")
    with _quiet_native_stderr():
        try:
            known = cv2.haveImageWriter(str(path))
        except cv2.error:
            known = False
    if not known:
        raise OutputError(
            f"{path}: OpenCV cannot write '{path.suffix}' images; "
            "use .png, .jpg, .tif, .webp or .bmp"
        )


def check_image_output(path: str | os.PathLike, *, overwrite: bool = True) -> Path:
    """The checks :func:`write_image` makes on its destination, without writing anything.

    Call it before computing an expensive image, so that a bad destination fails first: an
    extension OpenCV cannot write, an existing target with ``overwrite=False``, a directory,
    a file where a parent folder should be, or a folder where no file can be created (probed
    with a temporary file, removed at once; missing parents are not created).

    Raises
    ------
    OutputError
        For each of these, naming ``path``.
    """
    path = Path(path)
    _check_image_extension(path)
    return check_file_output(path, overwrite=overwrite)


def check_file_output(path: str | os.PathLike, *, overwrite: bool = True) -> Path:
    """The checks :func:`write_file` makes on its destination, without writing anything: not
    a directory, not an existing target with ``overwrite=False``, no file where a parent
    folder should be, and a folder where a file can be created (probed with a temporary file,
    removed at once; missing parents are not created).

    Raises
    ------
    OutputError
        For each of these, naming ``path``.
    """
    path = Path(path)
    st = _output_stat(path, path)
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{path}: is a directory; give a file name")
    if st is not None and not overwrite:
        raise OutputError(f"{path}: already exists and overwrite is off (no-clobber)")
    folder, _ = _nearest_folder(Path(os.path.abspath(path)).parent, path)
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise OutputError(f"{path}: cannot write in {folder}: {_reason(err)}") from None
    return path


def write_image(path: str | os.PathLike, image: np.ndarray, *, overwrite: bool = True) -> Path:
    """Write one still image atomically (a temporary file beside it, then a rename).

    Parameters
    ----------
    path : str or path-like
        Target file; its extension picks the format (``.png`` usually; any format OpenCV
        writes). Missing parent directories are created.
    image : ndarray
        Gray, BGR or BGRA; uint8 or uint16 as the format allows; float is converted to uint8
        on the 0..255 scale (see the module notes).
    overwrite : bool, optional
        If False, an existing ``path`` is refused.

    Returns
    -------
    Path
        The written path.

    Raises
    ------
    OutputError
        Unsupported extension, existing target with ``overwrite=False``, unwritable
        directory, or an image the format cannot hold.
    """
    path = Path(path)
    image = _png_frame(image)
    _check_image_extension(path)
    try:
        with _quiet_native_stderr():
            ok, buf = cv2.imencode(path.suffix, image)
    except cv2.error:
        ok = False
    if not ok:
        raise OutputError(
            f"{path}: a {image.dtype} image with {_channels(image)} channel(s) cannot be "
            f"written as {path.suffix}"
        )
    return write_file(path, buf.tobytes(), overwrite=overwrite)


def write_file(path: str | os.PathLike, data: bytes, *, overwrite: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically: a temporary file beside it (same folder), flushed
    to disk, given the usual permissions, then renamed onto ``path``. Missing parent folders
    are created, and removed again if the write fails.

    Raises
    ------
    OutputError
        If the destination fails :func:`check_file_output` or the write fails.
    """
    path = Path(path)
    check_file_output(path, overwrite=overwrite)
    created = _make_parents(path.parent, path)
    tmp = None
    try:
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.chmod(tmp, 0o666 & ~_umask())
            os.replace(tmp, path)
        except OSError as err:
            raise OutputError(f"{path}: cannot write the file: {_reason(err)}") from None
    except BaseException:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        _remove_dirs(created)
        raise
    return path


# ------------------------------------------------------------------------------ videos


def is_video(path: str | os.PathLike) -> bool:
    """Whether ``path`` names a video input, by its extension (:data:`VIDEO_EXTENSIONS`)."""
    return Path(path).suffix.lower() in VIDEO_EXTENSIONS


class VideoReader:
    """The frames of a video file, as 8-bit BGR arrays (made by :func:`open_video`).

    Attributes
    ----------
    path : Path
    fps : float or None
        Frame rate stored in the file, or None when the container does not give one.
    frame_count : int or None
        Number of frames as the container states it (an estimate for some formats, e.g.
        WebM), or None when unknown. Iteration yields the actual frames.
    size : tuple of int
        (width, height) of the frames.

    Iterating opens the file again if a previous pass has ended, so a reader can be iterated
    several times; each pass releases the capture when it ends or is abandoned.
    """

    def __init__(self, path: Path, max_pixels: int | None) -> None:
        self.path = path
        self._max_pixels = max_pixels
        self._cap, first = self._open()
        self._first: np.ndarray | None = first
        self.size = (first.shape[1], first.shape[0])
        fps = self._cap.get(cv2.CAP_PROP_FPS)
        self.fps = float(fps) if math.isfinite(fps) and 0 < fps <= 1000 else None
        count = self._cap.get(cv2.CAP_PROP_FRAME_COUNT)
        self.frame_count = int(count) if math.isfinite(count) and 0 < count < 2**31 else None

    def _open(self) -> tuple[cv2.VideoCapture, np.ndarray]:
        with _quiet_native_stderr():
            cap = cv2.VideoCapture(str(self.path), cv2.CAP_FFMPEG)
            if not cap.isOpened():
                cap.release()
                raise InputError(
                    f"{self.path}: cannot be opened as a video (unsupported or corrupt file; "
                    f"videos: {', '.join(VIDEO_EXTENSIONS)})"
                )
            ok, first = cap.read()
        if not ok or first is None or first.size == 0:
            cap.release()
            raise InputError(f"{self.path}: the video has no frame that can be decoded")
        try:
            _check_pixels(self.path, first.shape[1], first.shape[0], self._max_pixels, "a frame")
        except InputError:
            cap.release()
            raise
        return cap, first

    def __iter__(self) -> Iterator[np.ndarray]:
        if self._cap is None:
            self._cap, self._first = self._open()
        cap, first = self._cap, self._first
        self._cap = self._first = None
        try:
            yield first
            while True:
                ok, frame = cap.read()
                if not ok:
                    return
                yield frame
        finally:
            cap.release()

    def close(self) -> None:
        """Release the capture (iteration reopens the file)."""
        if self._cap is not None:
            self._cap.release()
            self._cap = self._first = None

    def __enter__(self) -> VideoReader:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return (
            f"VideoReader({str(self.path)!r}, size={self.size}, fps={self.fps}, "
            f"frame_count={self.frame_count})"
        )


def open_video(path: str | os.PathLike, max_pixels: int | None = DEFAULT_MAX_PIXELS) -> VideoReader:
    """Open a video file (through OpenCV's FFmpeg) and read its first frame.

    Parameters
    ----------
    path : str or path-like
        Any container and codec OpenCV's FFmpeg decodes (:data:`VIDEO_EXTENSIONS`, GIF too).
    max_pixels : int or None, optional
        Refuse frames with more than this many pixels.

    Returns
    -------
    VideoReader
        With ``fps``, ``frame_count``, ``size``; iterate it for the BGR uint8 frames.

    Raises
    ------
    InputError
        Missing, empty or directory path, a file that cannot be opened as a video, a video
        without a decodable frame, or frames over ``max_pixels``.
    """
    path = Path(path)
    _stat_input(path)
    return VideoReader(path, max_pixels)


# ----------------------------------------------------------------------------- writers


def output_kind(path: str | os.PathLike) -> str:
    """The output format a path asks for: ``'mp4'``, ``'webm'``, ``'gif'`` or ``'png'``.

    An existing directory, a path ending with a separator or a path without an extension
    means a directory of PNG frames; otherwise the extension decides (case-insensitively).

    Raises
    ------
    OutputError
        For any other extension, listing the allowed ones.
    """
    text = os.fspath(path)
    p = Path(text)
    if text.endswith((os.sep, "/")) or not p.suffix:
        return "png"
    st = _output_stat(p, p)
    if st is not None and stat.S_ISDIR(st.st_mode):
        return "png"
    kind = _OUTPUT_EXTENSIONS.get(p.suffix.lower())
    if kind is None:
        raise OutputError(
            f"{p}: unsupported output extension '{p.suffix}'; allowed: {_ALLOWED_OUTPUTS_TEXT}"
        )
    return kind


def _channels(frame: np.ndarray) -> int:
    return 1 if frame.ndim == 2 else frame.shape[2]


def _to_uint8(frame: np.ndarray) -> np.ndarray:
    """uint16 → uint8 by 255/65535 rounded; float on 0..255 rounded and clipped."""
    if frame.dtype == np.uint8:
        return frame
    if frame.dtype == np.uint16:
        return cv2.convertScaleAbs(frame, alpha=255.0 / 65535.0)  # saturating, rounded
    if not np.isfinite(frame).all():
        raise ValueError("frame has NaN or infinite values")
    return np.clip(np.rint(frame), 0, 255).astype(np.uint8)


def _png_frame(frame: np.ndarray) -> np.ndarray:
    """A frame as PNG holds it: uint8 or uint16, 1, 3 or 4 channels."""
    frame = check_image(frame, "frame")
    if _channels(frame) not in (1, 3, 4):
        raise ValueError(
            f"frame has {_channels(frame)} channels; allowed: 1 (gray), 3 (BGR), 4 (BGRA)"
        )
    if frame.ndim == 3 and frame.shape[2] == 1:
        frame = frame[:, :, 0]
    if frame.dtype != np.uint16:
        frame = _to_uint8(frame)
    return frame


def _bgr8_frame(frame: np.ndarray) -> np.ndarray:
    """A frame as the video formats hold it: contiguous 8-bit BGR."""
    frame = _png_frame(frame)
    if frame.ndim == 3 and frame.shape[2] == 4:
        # Composite over black: colour × alpha, in float for both depths.
        top = float(np.iinfo(frame.dtype).max)
        alpha = frame[:, :, 3:4].astype(np.float32) / top
        frame = _to_uint8(frame[:, :, :3].astype(np.float32) * alpha * (255.0 / top))
    else:
        frame = _to_uint8(frame)
    if frame.ndim == 2:
        frame = cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)
    return np.ascontiguousarray(frame)


class _Staging:
    """The temporary output of one writer and how to discard it; knows nothing of the writer,
    so that a finalizer can clean up after an abandoned writer."""

    def __init__(self) -> None:
        self.file: str | None = None  # a temporary file
        self.folder: str | None = None  # a temporary directory
        self.created: list[Path] = []  # parent directories made at open
        self.release: Callable[[], None] | None = None

    def discard(self) -> None:
        if self.release is not None:
            with contextlib.suppress(Exception):
                self.release()
            self.release = None
        if self.file is not None:
            with contextlib.suppress(OSError):
                os.unlink(self.file)
            self.file = None
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)
            self.folder = None
        _remove_dirs(self.created)
        self.created = []


class FrameWriter:
    """Writes frames to a temporary output and commits it onto the target atomically.

    Made by :func:`open_writer`; use it as a context manager::

        with open_writer("out/zoom.webm", fps=25) as writer:
            for frame in frames:
                writer.write(frame)

    Leaving the block normally commits (:meth:`close`); leaving it by an exception (including
    ``KeyboardInterrupt``) aborts (:meth:`abort`): the temporary output is deleted and an
    existing target keeps its old content. A writer dropped without either is aborted when
    garbage-collected or at interpreter exit.

    Attributes
    ----------
    path : Path
        The target.
    kind : str
        One of :data:`SUPPORTED_OUTPUTS`.
    fps : float
    frames_written : int
    size : tuple of int or None
        (width, height) fixed by the first frame (before any even-size padding).
    """

    def __init__(self, path: Path, kind: str, fps: float, overwrite: bool) -> None:
        self.path = path
        # Staging works on the absolute path: "." or "out/" have no usable name or parent.
        self._target = Path(os.path.abspath(path))
        self.kind = kind
        self.fps = fps
        self.overwrite = overwrite
        self.frames_written = 0
        self.size: tuple[int, int] | None = None
        self._done = False
        self._video: cv2.VideoWriter | None = None
        self._gif_pixels = 0
        self._staging = _Staging()
        self._finalizer = weakref.finalize(self, self._staging.discard)
        self._stage()

    # -- open: everything that can fail before a frame is computed

    def _stage(self) -> None:
        target, shown, staging = self._target, self.path, self._staging
        st = _output_stat(target, shown)
        is_dir = st is not None and stat.S_ISDIR(st.st_mode)
        if self.kind == "png":
            if st is not None and not is_dir:
                raise OutputError(
                    f"{shown}: exists and is not a directory; PNG frames need a directory"
                )
            if is_dir:
                self._check_frame_dir()
        else:
            if is_dir:
                raise OutputError(
                    f"{shown}: is a directory; give a file name ending in .{self.kind}"
                )
            if st is not None and not self.overwrite:
                raise OutputError(f"{shown}: already exists and overwrite is off (no-clobber)")
        staging.created = _make_parents(target.parent, shown)
        try:
            prefix = f".{target.name}."
            if self.kind in ("mp4", "webm"):
                # FFmpeg picks the container from the extension, so the temp name keeps it.
                fd, staging.file = tempfile.mkstemp(
                    prefix=prefix, suffix=f".tmp.{self.kind}", dir=target.parent
                )
                os.close(fd)
            else:
                staging.folder = tempfile.mkdtemp(prefix=prefix, suffix=".tmp", dir=target.parent)
        except OSError as err:
            staging.discard()
            raise OutputError(
                f"{shown}: cannot write in {target.parent}: {_reason(err)}"
            ) from None

    def _check_frame_dir(self) -> None:
        """An existing frame directory may only be replaced if it holds nothing but frames."""
        try:
            names = [entry.name for entry in os.scandir(self._target)]
        except OSError as err:
            raise OutputError(f"{self.path}: cannot list the directory: {_reason(err)}") from None
        if names and not self.overwrite:
            raise OutputError(
                f"{self.path}: already holds files and overwrite is off (no-clobber)"
            )
        others = sorted(n for n in names if not _FRAME_RE.fullmatch(n))
        if others:
            raise OutputError(
                f"{self.path}: holds files that are not PNG frames (e.g. '{others[0]}'); "
                "give an empty or new directory"
            )

    # -- frames

    def write(self, frame: np.ndarray) -> None:
        """Append one frame (BGR, BGRA or gray; uint8, uint16 or float; see module notes).

        Raises
        ------
        OutputError
            If the frame's size differs from the first frame's, the encoder cannot be started,
            a GIF outgrows :data:`GIF_MAX_TOTAL_PIXELS`, or the frame cannot be written.
        ValueError
            For a frame that is not an image (bad shape, dtype, channel count, NaN).
        """
        if self._done:
            raise ValueError(f"{self.path}: the writer is already closed")
        frame = _bgr8_frame(frame) if self.kind != "png" else _png_frame(frame)
        size = (frame.shape[1], frame.shape[0])
        if self.size is None:
            self.size = size
        elif size != self.size:
            raise OutputError(
                f"{self.path}: frame {self.frames_written} is {size[0]}×{size[1]} but the output "
                f"started at {self.size[0]}×{self.size[1]}; every frame must have the same size"
            )
        if self.kind in ("mp4", "webm"):
            self._write_video(frame)
        elif self.kind == "gif":
            self._gif_pixels += size[0] * size[1]
            if self._gif_pixels > GIF_MAX_TOTAL_PIXELS:
                raise OutputError(
                    f"{self.path}: a GIF is limited to {GIF_MAX_TOTAL_PIXELS} pixels in all "
                    f"(here {self.frames_written + 1} frames of {size[0]}×{size[1]}); "
                    "use .mp4 or .webm for long or large animations"
                )
            # cv2.imwriteanimation needs every frame at once: keep them on disk, PNG-compressed,
            # until close, so memory stays flat while frames are computed.
            self._write_png(frame, fast=True)
        else:
            self._write_png(frame)
        self.frames_written += 1

    def _write_video(self, frame: np.ndarray) -> None:
        h, w = frame.shape[:2]
        if h % 2 or w % 2:  # yuv420p needs even sizes; pad by replicating the last row/column
            frame = cv2.copyMakeBorder(frame, 0, h % 2, 0, w % 2, cv2.BORDER_REPLICATE)
        if self._video is None:
            fourcc = cv2.VideoWriter_fourcc(*_FOURCC[self.kind])
            with _quiet_native_stderr():
                video = cv2.VideoWriter(
                    self._staging.file, cv2.CAP_FFMPEG, fourcc, self.fps,
                    (frame.shape[1], frame.shape[0]),
                )
            if not video.isOpened():
                raise OutputError(
                    f"{self.path}: OpenCV's FFmpeg cannot encode {self.kind} video at "
                    f"{frame.shape[1]}×{frame.shape[0]}, {self.fps} fps"
                )
            self._video = video
            self._staging.release = video.release
        self._video.write(frame)

    def _write_png(self, frame: np.ndarray, fast: bool = False) -> None:
        target = Path(self._staging.folder) / _FRAME_NAME.format(self.frames_written)
        params = [cv2.IMWRITE_PNG_COMPRESSION, 1] if fast else []
        ok, buf = cv2.imencode(".png", frame, params)
        if not ok:  # only for arrays _png_frame lets through by mistake
            raise ValueError(f"cannot encode a {frame.dtype} frame of shape {frame.shape} as PNG")
        try:
            target.write_bytes(buf.tobytes())
        except OSError as err:
            raise OutputError(
                f"{self.path}: cannot write frame {self.frames_written}: {_reason(err)}"
            ) from None

    # -- commit / abort

    def close(self) -> None:
        """Finish the output and rename it onto the target (atomically for files).

        Raises
        ------
        OutputError
            If no frame was written (nothing is left behind), the encoder failed, or the
            target appeared meanwhile with ``overwrite=False``.
        """
        if self._done:
            return
        try:
            if self.frames_written == 0:
                raise OutputError(f"{self.path}: no frames were written; nothing saved")
            if self.kind in ("mp4", "webm"):
                self._finish_video()
            elif self.kind == "gif":
                self._finish_gif()
            else:
                self._finish_frames()
        except BaseException:
            self.abort()
            raise
        self._done = True
        self._staging.discard()  # only empty leftovers now; nothing of the target
        self._finalizer.detach()

    def abort(self) -> None:
        """Delete the temporary output; the target keeps whatever it held before."""
        self._done = True
        self._staging.discard()
        self._finalizer.detach()

    def _commit_file(self, tmp: str) -> None:
        if not self.overwrite and self._target.exists():
            raise OutputError(
                f"{self.path}: appeared while writing and overwrite is off (no-clobber)"
            )
        try:
            os.chmod(tmp, 0o666 & ~_umask())  # mkstemp made it private
            _fsync(tmp)
            os.replace(tmp, self._target)
        except OSError as err:
            raise OutputError(f"{self.path}: cannot replace the target: {_reason(err)}") from None
        self._staging.created = []  # the target lives in them now

    def _finish_video(self) -> None:
        video, self._video = self._video, None
        self._staging.release = None
        with _quiet_native_stderr():
            video.release()
            # A cheap check that the container is complete (a full disk truncates it silently).
            cap = cv2.VideoCapture(self._staging.file, cv2.CAP_FFMPEG)
            ok = cap.isOpened() and cap.read()[0]
            cap.release()
        if not ok:
            raise OutputError(f"{self.path}: the encoded video cannot be read back (disk full?)")
        tmp, self._staging.file = self._staging.file, None
        try:
            self._commit_file(tmp)
        except BaseException:
            self._staging.file = tmp
            raise

    def _finish_gif(self) -> None:
        folder = Path(self._staging.folder)
        frames = []
        for i in range(self.frames_written):
            frame = cv2.imread(str(folder / _FRAME_NAME.format(i)), cv2.IMREAD_COLOR_BGR)
            if frame is None:
                raise OutputError(f"{self.path}: lost the staged frame {i} in {folder}")
            frames.append(frame)
        animation = cv2.Animation()
        animation.loop_count = 0  # NETSCAPE loop extension: repeat forever
        animation.frames = frames
        animation.durations = _gif_durations(self.fps, len(frames))
        tmp = folder / f"animation{self.path.suffix}"
        try:
            with _quiet_native_stderr():
                ok = cv2.imwriteanimation(str(tmp), animation, _GIF_PARAMS)
        except cv2.error:
            ok = False
        del frames, animation
        if not ok:
            raise OutputError(f"{self.path}: OpenCV could not encode the GIF (disk full?)")
        self._commit_file(str(tmp))

    def _finish_frames(self) -> None:
        folder, target = self._staging.folder, self._target
        try:
            os.chmod(folder, 0o777 & ~_umask())  # mkdtemp made it private
        except OSError as err:
            raise OutputError(f"{self.path}: cannot set the frame directory's permissions: "
                              f"{_reason(err)}") from None
        with _signals_held():
            self._swap_frames(folder, target)

    def _swap_frames(self, folder: str, target: Path) -> None:
        if not target.exists():
            try:
                os.replace(folder, target)
            except OSError as err:
                raise OutputError(
                    f"{self.path}: cannot create the frame directory: {_reason(err)}"
                ) from None
        else:
            # No atomic swap of two directories in the standard library: move the old frames
            # aside, move the new ones in, then delete the old (restored if the move fails).
            self._check_frame_dir()
            try:
                old = tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=target.parent)
            except OSError as err:
                raise OutputError(
                    f"{self.path}: cannot replace the frame directory: {_reason(err)}"
                ) from None
            try:
                os.replace(target, old)
                try:
                    os.replace(folder, target)
                except OSError:
                    os.replace(old, target)
                    raise
            except OSError as err:
                with contextlib.suppress(OSError):
                    os.rmdir(old)  # the empty placeholder, if the old frames are back in place
                raise OutputError(
                    f"{self.path}: cannot replace the frame directory: {_reason(err)}"
                ) from None
            shutil.rmtree(old, ignore_errors=True)
        self._staging.folder = None
        self._staging.created = []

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
            f"FrameWriter({str(self.path)!r}, kind={self.kind!r}, fps={self.fps}, "
            f"frames_written={self.frames_written}, {state})"
        )


def _gif_durations(fps: float, n: int) -> list[int]:
    """Per-frame delays in ms for ``n`` frames at ``fps``, on GIF's 10 ms grid.

    GIF stores delays in centiseconds (OpenCV truncates the milliseconds it is given), so a
    constant 1000/fps would drift; rounding the cumulative end time of each frame keeps the
    total length exact (30 fps → 30, 40, 30, 30, 40, ... ms).
    """
    ends = [round((i + 1) * 100.0 / fps) for i in range(n)]
    return [10 * (b - a) for a, b in zip([0, *ends], ends)]


def open_writer(path: str | os.PathLike, fps: float, *, overwrite: bool = True) -> FrameWriter:
    """Open an animation output; the format follows the path (:func:`output_kind`).

    Parameters
    ----------
    path : str or path-like
        ``*.mp4``, ``*.webm``, ``*.gif``, or a directory (existing, or a path with no
        extension, created) for numbered PNG frames. Missing parent directories are created.
        An existing frame directory is replaced only if it holds nothing but
        ``frame_NNNNN.png`` files.
    fps : float
        Frames per second, > 0 (from :data:`GIF_MIN_FPS` to :data:`GIF_MAX_FPS` for a GIF;
        not stored for PNG).
    overwrite : bool, optional
        If False, an existing target (a non-empty directory for PNG frames) is refused.

    Returns
    -------
    FrameWriter
        A context manager; the temporary output already exists beside the target.

    Raises
    ------
    OutputError
        Unsupported extension, bad fps, an existing target with ``overwrite=False``, or a
        destination where the temporary output cannot be created.
    """
    kind = output_kind(path)
    path = Path(path)
    try:
        fps = float(fps)
    except (TypeError, ValueError):
        raise OutputError(f"{path}: fps must be a number, got {fps!r}") from None
    if not (math.isfinite(fps) and fps > 0):
        raise OutputError(f"{path}: fps must be a positive number, got {fps}")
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
    return FrameWriter(path, kind, fps, overwrite)
