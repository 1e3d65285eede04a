"""A chunked render of one long video on Dask workers: cut at key frames, render, join.

Every output frame of a video input is filtered from its own input frame, with the schedule
frame of its position (output frame k takes schedule entry k mod n, as in
:func:`motionfx.rendering.render`). So the video can be cut into time ranges, each rendered by
a worker to a segment file, and the segments joined, the way distributed encoders do it:

1. the input's key frames are read from its packets (:func:`motionfx.io.segments.scan_key_frames`,
   no decoding) and cut into ranges of balanced length, :data:`RANGES_PER_WORKER` per worker;
2. each worker seeks to its range's key frame, decodes the range, filters every frame with the
   schedule entry of its position in the whole video, and encodes it with the codec, quality
   and time base the one-process render uses, to a segment in a temporary folder beside the
   output (video only; the timestamps are the output's own);
3. the segments are joined in order by stream copy into the output, with the input's audio
   muxed once (:func:`motionfx.io.segments.join_segments`), decoded back and renamed onto the
   target; the temporary folder is removed afterwards, also on failure.

Frame count and every timestamp are those of the one-process render; the pixels are the same
up to the encoder (a segment starts with a key frame where the one-process render may not), and
identical with a lossless setting (``--quality 0`` for H.264).
"""

from __future__ import annotations

import logging
import os
import tempfile
import time
from collections.abc import Sequence
from fractions import Fraction
from pathlib import Path

from .. import io as media
from ..errors import InputError, MotionfxError, OutputError
from ..io.atomic import Staging, make_parents, remove_dirs, resolve_output, temp_prefix
from ..io.native import reason
from ..io.segments import Range, join_segments, plan_ranges, scan_key_frames
from ..io.video import VideoWriter
from ..presets import Preset
from .cluster import open_client
from .pipeline import Encoding, RenderSummary, _resize, layer_masks, render_frame, render_layers

#: Ranges per worker: more than one, so that a worker that finishes early takes another.
RANGES_PER_WORKER = 2


def check_chunked(output: object, encoding: Encoding, fps: float | None) -> tuple[Path, str]:
    """The output path and kind of a chunked render, or a MotionfxError saying why it cannot
    be one."""
    if not isinstance(output, (str, os.PathLike)):
        raise OutputError("a chunked render (--workers, --scheduler) writes one output file")
    output = Path(output)
    kind = media.output_kind(output)
    if kind not in ("mp4", "webm"):  # what io.segments joins
        raise OutputError(
            f"{output}: a chunked render (--workers, --scheduler) writes .mp4 or .webm, "
            f"not .{kind}; render it without them"
        )
    if encoding.codec in ("mp4v", "mpeg4"):
        raise OutputError(
            f"{output}: a chunked render joins segments by stream copy, which OpenCV's mp4v "
            "writer cannot make; use --codec h264 (the default)"
        )
    if fps is not None:
        raise MotionfxError(
            "--fps resamples the whole video and cannot be cut into ranges; a chunked render "
            "(--workers, --scheduler) keeps the input's timestamps"
        )
    return output, kind


def render_range(
    preset: Preset,
    path: Path,
    part: Range,
    segment: Path,
    shown: Path,
    *,
    method: str,
    size: tuple[int, int] | None,
    frame_size: tuple[int, int],
    max_pixels: int | None,
    encoding: Encoding,
    rate: float,
    end: Fraction | None,
) -> tuple[int, Fraction]:
    """Render the frames of ``part`` to the video file ``segment`` (runs on a worker).

    Output frame k of the range (k counted from the start of the whole video) is filtered with
    schedule entry k mod n, and written at its input time in the input's time base; ``end`` is
    the segment's end (the next range's start, or the video's duration). Returns the frames
    written and the segment's end (s).

    Raises
    ------
    InputError
        If the range does not decode to the frames its packets promised.
    OutputError
        If a frame's size is not ``frame_size`` (as a one-process render refuses it).
    """
    if not segment.parent.is_dir():
        # The render it belongs to has failed and removed its folder (a task already running
        # on a remote worker is not stopped by a cancel): do not create the folder again.
        raise OutputError(f"{shown}: the render was abandoned (its segment folder is gone)")
    video = media.open_video(path, max_pixels=max_pixels)
    try:
        schedules = preset.layer_schedules(frame_size)
        n = len(schedules[0])
        masks = None if preset.is_plain else layer_masks(preset, frame_size)
        options = preset.method_options(method)
        k = part.index
        with media.open_writer(
            segment,
            rate,
            codec=encoding.codec,
            quality=encoding.quality,
            time_base=video.time_base,
        ) as writer:
            if isinstance(writer, VideoWriter):
                # Decoded back once, in the joined output, before that is committed.
                writer.verify = False
            for image, t in video.timed_range(part.start, part.stop):
                image = _resize(image, size)
                if (image.shape[1], image.shape[0]) != frame_size:
                    raise OutputError(
                        f"{shown}: frame {k} is {image.shape[1]}×{image.shape[0]} but the output "
                        f"started at {frame_size[0]}×{frame_size[1]}; every frame must have "
                        "the same size"
                    )
                if masks is None:
                    frame = render_frame(image, schedules[0][k % n], method, n, options)
                else:  # layers and regions, composited as the one-process render does
                    layers = [schedule[k % n] for schedule in schedules]
                    frame = render_layers(image, layers, masks, method, n, options)
                writer.write(frame, t)
                k += 1
            if k - part.index != part.count:
                raise InputError(
                    f"{path}: frames {part.index} to {part.index + part.count - 1} decode to "
                    f"{k - part.index} frames, not {part.count}; the video is damaged there"
                )
            if end is not None:
                writer.end_time = end
            return k - part.index, writer.duration
    finally:
        video.close()


def render_chunked(
    preset: Preset,
    input: str | os.PathLike,
    output: str | os.PathLike | Sequence[str | Path],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    method: str | None = None,
    size: tuple[int, int] | None = None,
    overwrite: bool = True,
    max_pixels: int | None = media.DEFAULT_MAX_PIXELS,
    encoding: Encoding | None = None,
    fps: float | None = None,
) -> RenderSummary:
    """Render the video ``input`` to ``output`` (.mp4 or .webm) in time ranges on Dask
    workers (see the module notes): a local cluster of ``workers`` processes, or the
    scheduler at ``scheduler`` (default ``MOTIONFX_SCHEDULER``). Called by
    :func:`motionfx.rendering.render` when it is given ``workers`` or ``scheduler``.

    Raises
    ------
    MotionfxError
        Bad input or output (before any work starts), a worker's failure (the first one), or
        a failed join; the output is then left as it was and the segments are removed.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from motionfx import render
    >>> with tempfile.TemporaryDirectory() as folder:            # doctest: +SKIP
    ...     clip = render("zoom-in", output=Path(folder) / "clip.mp4")
    ...     summary = render("pan-right", Path(folder) / "clip.mp4", Path(folder) / "out.mp4",
    ...                      workers=2)
    >>> summary.frames                                           # doctest: +SKIP
    16
    """
    t0 = time.perf_counter()
    encoding = encoding or Encoding()
    method = method or preset.method
    shown, kind = check_chunked(output, encoding, fps)
    media.check_file_output(shown, overwrite=overwrite)
    path = Path(input)
    if size is not None and max_pixels is not None and size[0] * size[1] > max_pixels:
        raise InputError(
            f"size {size[0]}x{size[1]} = {size[0] * size[1]} pixels is over the "
            f"limit of {max_pixels} pixels (max_pixels)"
        )
    video = media.open_video(path, max_pixels=max_pixels)
    video.close()
    media.check_not_input(shown, [path])
    keys = scan_key_frames(path)
    frame_size = size or video.size
    rate = video.fps or preset.fps
    notes = []
    target = resolve_output(shown)
    staging = Staging()
    try:
        staging.created = make_parents(target.parent, shown)
        try:
            staging.folder = tempfile.mkdtemp(
                prefix=temp_prefix(target), suffix="segtmp", dir=target.parent
            )
        except OSError as err:
            raise OutputError(f"{shown}: cannot write in {target.parent}: {reason(err)}") from None
        with open_client(workers=workers, scheduler=scheduler) as client:
            count = max(1, sum(client.nthreads().values()))
            ranges = plan_ranges(keys, RANGES_PER_WORKER * count)
            if len(ranges) == 1 and len(keys.pts) > 1:
                notes.append(
                    f"{path} has no key frame to cut at after its first: rendered as one range"
                )
            logging.getLogger("motionfx").debug(
                f"{path}: {len(keys.pts)} frames cut into {len(ranges)} ranges at frames "
                f"{', '.join(str(r.index) for r in ranges)} for {count} worker threads"
            )
            segments = [Path(staging.folder) / f"segment{i:05d}.{kind}" for i in range(len(ranges))]
            futures = [
                client.submit(
                    render_range,
                    preset,
                    path.absolute(),
                    part,
                    segment,
                    shown,
                    method=method,
                    size=size,
                    frame_size=frame_size,
                    max_pixels=max_pixels,
                    encoding=encoding,
                    rate=rate,
                    end=(
                        video.duration
                        if part.stop is None
                        else Fraction(part.stop) * keys.time_base - video.start
                    ),
                    key=f"motionfx-range-{os.getpid()}-{i}-{time.monotonic_ns()}",
                    pure=False,
                )
                for i, (part, segment) in enumerate(zip(ranges, segments))
            ]
            try:
                results = client.gather(futures)
            finally:
                client.cancel(futures)
        frames = sum(n for n, _ in results)
        join_segments(
            segments,
            shown,
            frames=frames,
            end=results[-1][1],
            audio=video.audio if encoding.audio else None,
            overwrite=overwrite,
        )
    finally:
        created, staging.created = staging.created, []
        staging.discard()  # the segments
        if not Path(shown).exists():
            remove_dirs(created)
    seconds = time.perf_counter() - t0
    return RenderSummary(frames, frame_size, seconds, shown, tuple(notes))
