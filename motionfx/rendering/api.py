"""The entry point :func:`render`: a preset to its output, in one process (:mod:`.pipeline`) or,
for a video given workers, in time ranges on Dask workers joined into one file
(:mod:`.chunked`).

It sits above both, so that the one-process pipeline never needs to know that a chunked path
exists and the chunked render can build on the pipeline's per-frame functions.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..io import DEFAULT_MAX_PIXELS
from ..presets import Preset
from .chunked import render_chunked
from .pipeline import (
    Encoding,
    RenderSummary,
    _frames,
    _is_video_file,
    _render_still,
    _render_stream,
    as_preset,
    default_output,
)


def render(
    preset: Preset | str | Path,
    input: str | Path | np.ndarray | None = None,
    output: str | Path | Sequence[str | Path] | None = None,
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
) -> RenderSummary:
    """Render ``preset`` to ``output`` (format from its extension) and return a summary.

    ``output`` may be a list of paths: the frames are computed once and written to each.
    Default: ``out/<preset>.mp4``. Writes are atomic (see :func:`write_frames`). ``fps``: on
    a still or an image sequence the output's rate (default the preset's); on a video it
    resamples to that rate keeping the duration (default: the video's own timestamps, kept,
    variable frame rate included). A video's audio goes into .mp4 and .webm outputs (see
    ``encoding``). ``frame``: write only output frame ``frame`` as a still image
    (``output`` a .png, .jpg, .tif, ... file). A progress bar is shown on a terminal unless
    ``quiet``. ``workers`` (local Dask worker processes) or ``scheduler`` (a Dask scheduler's
    address): a video input is rendered in time ranges on those workers and joined into the
    .mp4 or .webm output (:func:`motionfx.rendering.chunked.render_chunked`); other inputs
    ignore them.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from motionfx import render
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     summary = render("zoom-in", output=Path(folder) / "zoom-in.gif")
    >>> summary.frames, summary.size, summary.output.name
    (16, (128, 128), 'zoom-in.gif')
    """
    preset = as_preset(preset)
    method = method or preset.method
    if frame is not None:
        return _render_still(preset, input, output, frame, method, size, overwrite, max_pixels)
    if (workers is not None or scheduler is not None) and _is_video_file(input):
        assert isinstance(input, (str, Path))
        return render_chunked(
            preset,
            input,
            default_output(preset) if output is None else output,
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
    )
