"""Keeping native libraries quiet, and turning their failures into one-line messages.

FFmpeg (through PyAV), OpenCV, libpng, libjpeg, x265 and SVT-AV1 report conditions that this
package reports itself; none of their console lines may reach the user's terminal. FFmpeg's
own log goes through PyAV's logging hook, which is switched off here; the libraries that print
from C straight to file descriptor 2 are silenced around the calls that print
(:func:`quiet_native_stderr`).
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
from collections.abc import Iterator

# SVT-AV1 prints its configuration block to stderr at open unless told otherwise; its
# environment variable must be set before the encoder starts (1 = errors only).
os.environ.setdefault("SVT_LOG", "1")

import av  # noqa: E402  (after SVT_LOG)
import av.logging  # noqa: E402

# PyAV forwards FFmpeg's log to Python's logging only when asked; None keeps it off, so no
# "[libx264 @ 0x...]" line is printed, whatever the caller's logging configuration.
av.logging.set_level(None)

#: The errors PyAV raises for FFmpeg failures (an OSError subclass among them).
FFmpegError = av.FFmpegError

# Console lines that OpenCV, FFmpeg, libpng, libjpeg, x265 and SVT print for conditions this
# package reports itself.
_NATIVE_NOISE = re.compile(
    rb"^(OpenCV: FFMPEG: |\[ ?(WARN|ERROR|INFO|DEBUG):|\[[^\]]+ @ (0x)?[0-9a-fA-F]+\] "
    rb"|libpng (warning|error)|Corrupt JPEG|Premature end of JPEG|Invalid JPEG|Not a JPEG"
    rb"|Unsupported JPEG|Bogus |Huffman |x265 \[|Svt\[|raw frames|encoded \d+ frames)"
)


@contextlib.contextmanager
def quiet_native_stderr() -> Iterator[None]:
    """Keep native libraries' notices off stderr (file descriptor 2) inside the block.

    They print from C straight to fd 2, out of Python's reach, so fd 2 is pointed at a
    temporary file for the duration; afterwards every captured line that is not known library
    chatter is written back, so nothing else is lost. Keep the block short: Python's own
    writes to stderr (a progress bar) are held back with it.
    """
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):  # no usable fd 2 (closed, embedded)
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


def reason(err: BaseException) -> str:
    """An OSError or FFmpeg error as a short lower-case phrase ("no space left on device")."""
    text = getattr(err, "strerror", None) or str(err) or type(err).__name__
    text = " ".join(str(text).split())
    return text[:1].lower() + text[1:]
