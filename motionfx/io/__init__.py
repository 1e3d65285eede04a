"""Reading and writing images, videos and animations, atomically and quietly.

Inputs
    :func:`read_image` reads a still with OpenCV, keeping its depth and alpha;
    :func:`open_video` streams the frames of a video through FFmpeg's libraries (PyAV), with
    their timestamps, rotation applied, and its audio track; :func:`open_sequence` reads a
    folder of frames or a ``%05d`` pattern. Every failure — missing, empty, special, corrupt,
    unsupported, too large — is a one-line :class:`~motionfx.errors.InputError` naming the
    file; no library prints to the terminal. A path may hold any bytes.

Outputs
    :func:`open_writer` picks the format from the output path (:func:`output_kind`):

    ``.mp4``
        H.264 (``yuv420p``, CRF 18, ``+faststart``) by default; ``codec=`` ``hevc``, ``vp9``,
        ``av1``, or ``mp4v`` (OpenCV's MPEG-4 Part 2). Audio copied or re-encoded to AAC.
    ``.webm``
        VP9 (CRF 32, realtime deadline, row multithreading), or AV1. Audio as Opus.
    ``.gif``
        An optimised 256-colour palette (FFmpeg's palettegen/paletteuse).
    ``.webp``, ``.apng``
        Animated WebP (lossy, quality 90) and APNG (lossless).
    a directory, or a path with no extension
        Numbered PNG frames ``frame_00000.png``, ... (16-bit and alpha kept).

    Every output is written beside its target under a hidden temporary name, decoded back to
    check that every frame is there, and only then renamed onto the target
    (:mod:`motionfx.io.atomic`); any failure leaves an existing target untouched and nothing
    partial behind.

Frame conventions for the video and animation formats, which hold 8-bit BGR only: uint16 is
scaled by 255/65535 (rounded), float is taken on the 0..255 scale of
:func:`motionfx.engine.imaging.to_float` applied to uint8 (rounded, clipped), gray is replicated to
BGR, and BGRA is composited over black (the alpha-premultiplied colour). PNG frames keep uint8
and uint16, gray, BGR and BGRA as given; float becomes uint8 as above.
"""

from .atomic import check_file_output, check_not_input, clear_stale, write_file
from .formats import (
    ANIMATION_KINDS,
    CODECS,
    CONTAINER_CODECS,
    DEFAULT_MAX_PIXELS,
    GIF_MAX_FPS,
    GIF_MIN_FPS,
    PIPE,
    PIPE_FORMATS,
    SUPPORTED_OUTPUTS,
    VIDEO_EXTENSIONS,
    VIDEO_KINDS,
    Colour,
    check_pixels,
    is_sequence,
    is_stream,
    is_video,
    output_kind,
)
from .images import check_image_output, read_image, write_image
from .output import open_writer
from .reader import AudioTrack, ImageSequence, VideoReader, open_sequence, open_video, resample
from .writer import FrameWriter

__all__ = [
    "ANIMATION_KINDS",
    "CODECS",
    "CONTAINER_CODECS",
    "DEFAULT_MAX_PIXELS",
    "GIF_MAX_FPS",
    "GIF_MIN_FPS",
    "PIPE",
    "PIPE_FORMATS",
    "SUPPORTED_OUTPUTS",
    "VIDEO_EXTENSIONS",
    "VIDEO_KINDS",
    "AudioTrack",
    "Colour",
    "FrameWriter",
    "ImageSequence",
    "VideoReader",
    "check_file_output",
    "check_image_output",
    "check_pixels",
    "check_not_input",
    "clear_stale",
    "is_sequence",
    "is_stream",
    "is_video",
    "open_sequence",
    "open_video",
    "open_writer",
    "output_kind",
    "read_image",
    "resample",
    "write_file",
    "write_image",
]
