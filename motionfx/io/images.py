"""Still images: reading them as OpenCV does (depth and alpha kept), writing them atomically,
and the frame conversions that every writer shares."""

from __future__ import annotations

import os
import struct
from pathlib import Path

import cv2
import numpy as np

from ..engine.imaging import check_image
from ..errors import InputError, OutputError
from .atomic import check_file_output, write_file
from .formats import DEFAULT_MAX_PIXELS, check_pixels, stat_input
from .native import quiet_native_stderr, reason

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
    (b"#?RADIANCE", "HDR"),
    (b"#?RGBE", "HDR"),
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


def _tiff_size(data: bytes) -> tuple[int, int] | None:
    """ImageWidth (256) and ImageLength (257) of a TIFF's first IFD (SHORT or LONG)."""
    order = "<" if data[:2] == b"II" else ">"
    offset = struct.unpack_from(order + "I", data, 4)[0]
    count = struct.unpack_from(order + "H", data, offset)[0]
    found: dict[int, int] = {}
    for k in range(count):
        tag, kind, _, value = struct.unpack_from(order + "HHI4s", data, offset + 2 + 12 * k)
        if tag in (256, 257) and kind in (3, 4):
            found[tag] = struct.unpack_from(order + ("H" if kind == 3 else "I"), value)[0]
    return (found[256], found[257]) if len(found) == 2 else None


def _hdr_size(data: bytes) -> tuple[int, int] | None:
    """The resolution line of a Radiance HDR (``-Y H +X W`` and its variants), after the
    header's blank line."""
    end = data.find(b"\n\n", 0, 1 << 16)
    if end < 0:
        return None
    line = data[end + 2 : data.find(b"\n", end + 2, end + 2 + 64)].split()
    if len(line) != 4 or not (line[1].isdigit() and line[3].isdigit()):
        return None
    first, second = int(line[1]), int(line[3])
    return (second, first) if line[0][1:2] == b"Y" else (first, second)


def _header_size(data: bytes, fmt: str | None) -> tuple[int, int] | None:
    """(width, height) read from the header of a PNG, JPEG, GIF, BMP, WebP, TIFF (its first
    image, the one OpenCV decodes) or Radiance HDR; else None.

    OpenCV has no header-only size query, and the point is to refuse a huge image before
    decoding it, so the few common layouts are read here; other formats are checked after
    decoding (OpenCV itself refuses anything over 2**30 pixels).
    """
    try:
        if fmt == "TIFF":
            return _tiff_size(data)
        if fmt == "HDR":
            return _hdr_size(data)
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

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from motionfx import read_image, write_image
    >>> red = np.zeros((4, 6, 3), np.uint8)
    >>> red[..., 2] = 255                                # BGR
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = write_image(Path(folder) / "red.png", red)
    ...     back = read_image(path)
    >>> path.name, back.dtype, bool(np.array_equal(back, red))
    ('red.png', dtype('uint8'), True)
    """
    path = Path(path)
    st = stat_input(path)
    if max_pixels is not None and st.st_size > 16 * max_pixels + (1 << 20):
        raise InputError(
            f"{path}: the file is {st.st_size} bytes, too large for the limit of {max_pixels} "
            "pixels (max_pixels)"
        )
    try:
        data = path.read_bytes()
    except OSError as err:
        raise InputError(f"{path}: cannot be read: {reason(err)}") from None
    fmt = _sniff_format(data)
    size = _header_size(data, fmt)
    if size is not None:
        check_pixels(path, size[0], size[1], max_pixels, "the image")
    # IMREAD_UNCHANGED ignores EXIF orientation; JPEGs have no alpha, so for them the
    # any-depth/any-colour mode gives the same pixels, rotated as the camera meant.
    flags = cv2.IMREAD_ANYDEPTH | cv2.IMREAD_ANYCOLOR if fmt == "JPEG" else cv2.IMREAD_UNCHANGED
    try:
        with quiet_native_stderr():
            image = cv2.imdecode(np.frombuffer(data, np.uint8), flags)
    except cv2.error:
        image = None
    if image is None:
        if fmt is None:
            try:
                with quiet_native_stderr():
                    known = cv2.haveImageReader(str(path))
            except (cv2.error, UnicodeError, TypeError):  # a name OpenCV cannot take
                known = False
            if not known:
                raise InputError(
                    f"{path}: not an image format OpenCV can read (PNG, JPEG, TIFF, WebP, BMP, "
                    "GIF, PNM, ...)"
                )
        kind = f"{fmt} " if fmt else ""
        raise InputError(
            f"{path}: cannot decode this {kind}image: the file is corrupt or truncated"
        )
    check_pixels(path, image.shape[1], image.shape[0], max_pixels, "the image")
    if image.dtype.kind == "f" and not np.isfinite(image).all():  # float TIFF, EXR, HDR
        raise InputError(
            f"{path}: the image has NaN or infinite pixel values; give finite "
            "pixels (an 8- or 16-bit image, or float with finite values)"
        )
    return image


def _check_image_extension(path: Path) -> None:
    """OutputError unless OpenCV can write an image with ``path``'s extension."""
    if not path.suffix:
        raise OutputError(f"{path}: an image needs an extension such as .png")
    with quiet_native_stderr():
        try:
            known = cv2.haveImageWriter("image" + path.suffix)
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

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from motionfx import check_image_output, write_image
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     target = write_image(Path(folder) / "a.png", np.zeros((2, 2), np.uint8))
    ...     check_image_output(target, overwrite=False)
    Traceback (most recent call last):
        ...
    motionfx.errors.OutputError: .../a.png: already exists and overwrite is off (no-clobber)
    """
    path = Path(path)
    _check_image_extension(path)
    return check_file_output(path, overwrite=overwrite)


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

    Examples
    --------
    16-bit gray stays 16-bit gray in a PNG; an existing file is kept with ``overwrite=False``:

    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from motionfx import OutputError, read_image, write_image
    >>> ramp = np.arange(12, dtype=np.uint16).reshape(3, 4) * 5000
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = write_image(Path(folder) / "ramp.png", ramp)
    ...     back = read_image(path)
    ...     try:
    ...         write_image(path, ramp, overwrite=False)
    ...     except OutputError as err:
    ...         refused = "no-clobber" in str(err)
    >>> back.dtype, back.shape, bool(np.array_equal(back, ramp)), refused
    (dtype('uint16'), (3, 4), True, True)
    """
    path = Path(path)
    image = png_frame(image)
    _check_image_extension(path)
    try:
        with quiet_native_stderr():
            ok, buf = cv2.imencode(path.suffix, image)
    except cv2.error:
        ok = False
    if not ok:
        raise OutputError(
            f"{path}: a {image.dtype} image with {channels(image)} channel(s) cannot be "
            f"written as {path.suffix}"
        )
    return write_file(path, buf.tobytes(), overwrite=overwrite)


def channels(frame: np.ndarray) -> int:
    return 1 if frame.ndim == 2 else frame.shape[2]


def to_uint8(frame: np.ndarray) -> np.ndarray:
    """uint16 → uint8 by 255/65535 rounded; float on 0..255 rounded and clipped."""
    if frame.dtype == np.uint8:
        return frame
    if frame.dtype == np.uint16:
        return cv2.convertScaleAbs(frame, alpha=255.0 / 65535.0)  # saturating, rounded
    if not np.isfinite(frame).all():
        raise ValueError("frame has NaN or infinite values")
    return np.clip(np.rint(frame), 0, 255).astype(np.uint8)


def png_frame(frame: np.ndarray) -> np.ndarray:
    """A frame as PNG holds it: uint8 or uint16, 1, 3 or 4 channels."""
    frame = check_image(frame, "frame")
    if channels(frame) not in (1, 3, 4):
        raise ValueError(
            f"frame has {channels(frame)} channels; allowed: 1 (gray), 3 (BGR), 4 (BGRA)"
        )
    if frame.ndim == 3 and frame.shape[2] == 1:
        frame = frame[:, :, 0]
    if frame.dtype != np.uint16:
        frame = to_uint8(frame)
    return frame


def bgr8_frame(frame: np.ndarray) -> np.ndarray:
    """A frame as the video formats hold it: contiguous 8-bit BGR."""
    frame = png_frame(frame)
    if frame.ndim == 3 and frame.shape[2] == 4:
        # Composite over black: colour × alpha, in float for both depths.
        top = float(np.iinfo(frame.dtype).max)
        alpha = frame[:, :, 3:4].astype(np.float32) / top
        frame = to_uint8(frame[:, :, :3].astype(np.float32) * alpha * (255.0 / top))
    else:
        frame = to_uint8(frame)
    if frame.ndim == 2:
        frame = cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)
    return np.ascontiguousarray(frame)
