"""The entry point :func:`render`: a preset to its output, in one process (:mod:`.pipeline`) or,
for a video given workers, in time ranges on Dask workers joined into one file
(:mod:`.chunked`).

It sits above both, so that the one-process pipeline never needs to know that a chunked path
exists and the chunked render can build on the pipeline's per-frame functions.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

from ..errors import MotionfxError
from ..io import DEFAULT_MAX_PIXELS
from ..presets import Preset
from .chunked import render_chunked
from .pipeline import (
    Encoding,
    RenderSummary,
    _frames,
    _is_video_file,
    _open_source,
    _render_still,
    _render_stream,
    as_preset,
)
from .result import RenderResult, keep


def render(
    preset: Preset | dict | str | Path,
    input=None,
    output=None,
    *,
    fps: float | None = None,
    method: str | None = None,
    size: tuple[int, int] | None = None,
    quiet: bool = True,
    overwrite: bool = True,
    max_pixels: int = DEFAULT_MAX_PIXELS,
    encoding: Encoding = Encoding(),
    frame: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    blur: str | None = None,
    shutter: float | None = None,
    duration: float | None = None,
    repeat: int | None = None,
    trim: tuple[float, float | None] | None = None,
) -> RenderSummary | RenderResult:
    """Render ``preset`` to ``output`` (format from its extension) and return a summary.

    ``preset``: a :class:`Preset`, a name, a file or a plain dict (validated as a file is).
    ``input``: anything :func:`render_frames` takes (a path, an image, a stack or iterable of
    frames, an open PyAV container, a readable binary file); default the preset's sample.
    ``output`` may be a list of paths: the frames are computed once and written to each;
    ``"-"`` or a writable binary file is a stream in ``encoding.format``. Without an
    ``output`` nothing is written: the frames come back in a :class:`RenderResult` (within
    :data:`~motionfx.rendering.result.MAX_RESULT_BYTES`), which Jupyter shows inline; the
    command line's default stays ``out/<preset>.mp4``. Writes are atomic (see
    :func:`write_frames`). ``fps``: on
    a still or an image sequence the output's rate (default the preset's); on a video it
    resamples to that rate keeping the duration (default: the video's own timestamps, kept,
    variable frame rate included). A video's audio goes into .mp4 and .webm outputs (see
    ``encoding``). ``frame``: write only output frame ``frame`` as a still image
    (``output`` a .png, .jpg, .tif, ... file). A progress bar is shown on a terminal unless
    ``quiet``. ``workers`` (local Dask worker processes) or ``scheduler`` (a Dask scheduler's
    address): a video input is rendered in time ranges on those workers and joined into the
    .mp4 or .webm output (:func:`motionfx.rendering.chunked.render_chunked`); other inputs
    ignore them. ``blur``, ``shutter`` (a fraction, 0 to 1), ``duration`` (seconds) and
    ``repeat`` override the preset's fields of the same names (:func:`with_overrides`).
    ``trim``: (start, end) in seconds of a video input (``end`` None: to its end), as FFmpeg's
    ``-ss``/``-to`` before ``-i``: frame-accurate, its audio cut with it, times counted from
    its first frame kept (:func:`motionfx.io.open_video`).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from motionfx import render
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     summary = render("zoom-in", output=Path(folder) / "zoom-in.gif")
    >>> summary.frames, summary.size, summary.output.name
    (16, (128, 128), 'zoom-in.gif')
    >>> result = render("zoom-in")                   # no output: the frames, nothing written
    >>> len(result), result[0].shape, result.times[1] == 1 / 12
    (16, (128, 128, 3), True)
    """
    preset = with_overrides(as_preset(preset), blur, shutter, duration, repeat)
    method = method or preset.method
    if output is None:
        return _in_memory(preset, input, method, frame, fps, size, max_pixels, trim)
    if frame is not None:
        return _render_still(
            preset, input, output, frame, method, size, overwrite, max_pixels, trim
        )
    if (workers is not None or scheduler is not None) and _is_video_file(input):
        if trim is not None:
            raise MotionfxError(
                "trimming (-ss, -t, --to) and --workers/--scheduler do not go together yet; "
                "trim first, or render in one process"
            )
        assert isinstance(input, (str, Path))
        return render_chunked(
            preset,
            input,
            output,
            workers=workers,
            scheduler=scheduler,
            method=method,
            size=size,
            overwrite=overwrite,
            max_pixels=max_pixels,
            encoding=encoding,
            fps=fps,
        )
    return _render_stream(
        preset,
        input,
        output,
        fps,
        size,
        quiet,
        overwrite,
        max_pixels,
        lambda source: _frames(preset, source, method),
        encoding,
        viewport=preset.uses_viewport,
        trim=trim,
    )


def with_overrides(
    preset: Preset,
    blur: str | None = None,
    shutter: float | None = None,
    duration: float | None = None,
    repeat: int | None = None,
) -> Preset:
    """``preset`` with its ``blur``, ``shutter`` (fraction 0 to 1), ``duration`` (seconds:
    round(duration × fps) frames, the last keyframe held to the end; fewer frames than the
    keyframes make are refused) and ``repeat`` replaced where given.

    Examples
    --------
    >>> from motionfx import resolve_preset
    >>> from motionfx.rendering.api import with_overrides
    >>> preset = with_overrides(resolve_preset("zoom-in"), blur="shutter", repeat=2)
    >>> preset.blur, len(preset.schedule())      # its 16 frames, twice
    ('shutter', 32)
    """
    changes: dict = {}
    if blur is not None:
        if blur not in ("from-input", "shutter"):
            raise MotionfxError(f"blur {blur!r} is not one of from-input, shutter")
        changes["blur"] = blur
    if shutter is not None:
        if not 0.0 <= shutter <= 1.0:
            raise MotionfxError(f"shutter {shutter:g} is outside 0 to 1 (a fraction of a frame)")
        changes["shutter"] = float(shutter)
    if duration is not None:
        frames = duration * preset.fps
        if not (math.isfinite(frames) and 0.5 <= frames <= 100_000):
            raise MotionfxError(f"duration {duration:g} s is not 1 to 100000 frames")
        length = math.floor(frames + 0.5)
        made = max(sum(1 + k.tween for k in layer.keyframes) for layer in preset.layers)
        if length < made:
            raise MotionfxError(
                f"duration {duration:g} s is {length} frames, fewer than the {made} the "
                f"keyframes of {preset.name!r} make"
            )
        changes["length"] = length
    if repeat is not None:
        if not 1 <= repeat <= 1000:
            raise MotionfxError(f"repeat {repeat} is outside 1 to 1000")
        changes["repeat"] = int(repeat)
    return dataclasses.replace(preset, **changes) if changes else preset


def _in_memory(preset, input, method, frame, fps, size, max_pixels, trim=None) -> RenderResult:
    t0 = time.perf_counter()
    source = _open_source(
        preset.sample if input is None else input,
        size,
        max_pixels,
        fps,
        viewport=preset.uses_viewport,
        trim=trim,
    )
    try:
        rate = fps or source.fps or preset.fps
        if (
            frame is not None
            and source.still
            and not 0 <= frame < len(preset.schedule(source.size))
        ):
            raise MotionfxError(
                f"frame {frame} is outside the schedule of {preset.name!r}: "
                f"0 to {len(preset.schedule(source.size)) - 1}"
            )
        images, times = keep(_frames(preset, source, method, only=frame), rate)
    finally:
        source.close()
    if not images:
        raise MotionfxError(f"frame {frame} is past the end of the input")
    notes = (
        ("the input's audio is not kept in memory; give an output to keep it",)
        if (source.audio is not None)
        else ()
    )
    return RenderResult(images, times, float(rate), time.perf_counter() - t0, notes)
