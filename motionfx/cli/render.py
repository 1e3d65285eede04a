"""``motionfx render``, ``render-all``, ``compare`` and ``compare-all``: calls of
:func:`motionfx.render` and the comparison renderers, reported on stderr."""

from __future__ import annotations

import errno
import os
import sys
from pathlib import Path

from ..errors import MotionfxError
from .plumbing import (
    _detail_preset,
    _log,
    _StreamError,
)


def add_output_flags(p) -> None:
    """FFmpeg's habits on a render's output: ``-y`` / ``-n`` and ``-f`` (the container of
    ``-o -``)."""
    clobber = p.add_mutually_exclusive_group()
    clobber.add_argument(
        "-y",
        "--overwrite",
        action="store_true",
        help="replace an existing output (the default; the write is atomic)",
    )
    clobber.add_argument(
        "-n",
        "--no-clobber",
        action="store_true",
        help="never replace an existing output: exit 2 if it exists",
    )
    p.add_argument(
        "-f",
        "--format",
        metavar="FMT",
        help="the container of -o - (standard output): matroska (default; mkv), mp4 "
        "(fragmented), nut, yuv4mpegpipe (y4m, raw frames)",
    )


def add_pix_fmt(p) -> None:
    """``--pix-fmt`` (FFmpeg's ``-pix_fmt``) of a video output."""
    p.add_argument(
        "--pix-fmt",
        "-pix_fmt",
        metavar="FMT",
        help="a video's pixel format: yuv420p (default), yuv420p10le (hevc, vp9, av1: a "
        "16-bit input kept to 10 bits)",
    )


def add_trim_flags(p) -> None:
    """FFmpeg's trimming of a video input: ``-ss`` (start), ``-t`` (duration) or ``--to``
    (end), on the input's timeline wherever they stand on the line."""
    from .arguments import _time

    p.add_argument(
        "-ss",
        type=_time,
        metavar="TIME",
        help="a video input: start at its first frame at or after TIME (s or [HH:]MM:SS[.m]); "
        "frame-accurate, audio cut with it",
    )
    end = p.add_mutually_exclusive_group()
    end.add_argument(
        "-t", type=_time, metavar="DURATION", help="a video input: keep DURATION from -ss on"
    )
    end.add_argument(
        "--to",
        "-to",
        type=_time,
        metavar="TIME",
        help="a video input: stop before its frame at TIME (the input's time, as -ss)",
    )


def _trim(args):
    """(start, end) of the input's window from -ss, -t, --to; None if none is given."""
    start = getattr(args, "ss", None)
    duration, to = getattr(args, "t", None), getattr(args, "to", None)
    if start is None and duration is None and to is None:
        return None
    start = start or 0
    if duration is not None and duration <= 0:
        raise MotionfxError(f"-t {float(duration):g}: the duration must be above 0")
    end = start + duration if duration is not None else to
    if end is not None and end <= start:
        raise MotionfxError(
            f"--to {float(end):g} is not after -ss {float(start):g}; --to is a time of the "
            "input, -t a duration"
        )
    return (start, end)


def _render_kwargs(args) -> dict:
    from ..rendering.pipeline import DEFAULT_MAX_PIXELS, Encoding

    encoding = Encoding(
        codec=args.codec,
        quality=args.quality,
        compression_level=args.compression_level,
        audio=not args.no_audio,
        format=args.format,
        pix_fmt=args.pix_fmt,
    )
    return dict(
        fps=args.fps,
        size=args.size,
        quiet=args.quiet,
        overwrite=not args.no_clobber,
        max_pixels=args.max_pixels or DEFAULT_MAX_PIXELS,
        encoding=encoding,
        trim=_trim(args),
    )


def _input(name):
    """``-i -``: standard input (copied to a temporary file by the renderer)."""
    return sys.stdin.buffer if name == "-" else name


def _check_stream(args) -> None:
    if args.output == "-" and getattr(args, "json", False):
        raise MotionfxError("--json and -o - both want standard output; drop one of them")
    if args.format is not None and args.output != "-":
        raise MotionfxError(
            f"--format {args.format} is for -o - (standard output); a file's format follows "
            "its extension"
        )


def _notes(summary) -> None:
    for note in summary.notes:  # what the user should know about the result (-q hides it)
        _log.warning(note)


def cmd_render(args) -> int:
    import json

    from ..rendering.api import render
    from ..rendering.cluster import scheduler_address
    from ..rendering.pipeline import RenderSummary, as_preset, default_output

    preset = as_preset(args.preset)
    _detail_preset(preset, args)
    _check_stream(args)
    output = args.output  # the command writes out/ by default; the Python API returns frames
    if output is None:
        output = (
            default_output(preset)
            if args.frame is None
            else Path("out") / f"{preset.name}-frame{args.frame}.png"
        )
    try:
        summary = render(
            preset,
            _input(args.input),
            output,
            method=args.method,
            frame=args.frame,
            workers=args.workers,
            scheduler=scheduler_address(args.scheduler),
            blur=args.blur,
            shutter=args.shutter,
            duration=args.duration,
            repeat=args.repeat,
            **_render_kwargs(args),
        )
    except BrokenPipeError:  # the reader of -o - left: quietly, as 'show ... | head' does
        raise _StreamError(errno.EPIPE, "broken pipe") from None
    assert isinstance(summary, RenderSummary), "an output was given"
    _notes(summary)
    if args.json:  # the result asked for: stdout, even with -q
        w, h = summary.size
        print(
            json.dumps(
                {
                    "preset": preset.name,
                    "frames": summary.frames,
                    "size": [w, h],
                    "seconds": summary.seconds,
                    "output": os.path.abspath(summary.output),
                }
            )
        )
    else:
        _log.info(f"{preset.name}: {summary}")
    return 0


def cmd_render_all(args) -> int:
    from ..presets import list_presets
    from ..rendering.api import render

    out = Path(args.out)
    suffixes = [f".{ext.strip().lstrip('.')}" for ext in args.formats.split(",") if ext.strip()]
    if not suffixes:
        raise MotionfxError(f"--formats {args.formats!r} names no format; give e.g. mp4,gif")
    for preset in list_presets():
        outputs = [out / f"{preset.name}{suffix}" for suffix in suffixes]
        summary = render(preset, output=outputs, quiet=args.quiet)
        also = "".join(f", {p.name}" for p in outputs[1:])
        _log.info(f"{preset.name}: {summary}{also}")
    return 0


def cmd_compare(args) -> int:
    from .. import io as media
    from ..rendering.pipeline import as_preset, comparison_still, render_comparison

    preset = as_preset(args.preset)
    kwargs = _render_kwargs(args)
    if args.still is not None:
        output = Path(
            args.output or Path("out") / "compare" / f"{preset.name}-frame{args.still}.png"
        )
        del kwargs["encoding"]
        if kwargs.pop("trim") is not None:
            raise MotionfxError(
                "a still (--still) is one frame of an image; -ss/-t/--to trim a video"
            )
        media.check_image_output(output, overwrite=kwargs["overwrite"])  # before computing
        figure = comparison_still(
            preset,
            args.still,
            args.input,
            methods=args.methods,
            size=kwargs["size"],
            max_pixels=kwargs["max_pixels"],
        )
        media.write_image(output, figure, overwrite=kwargs["overwrite"])
        _log.info(
            f"{preset.name}: frame {args.still}, {figure.shape[1]}x{figure.shape[0]} -> {output}"
        )
        return 0
    _check_stream(args)
    try:
        summary = render_comparison(
            preset, _input(args.input), args.output, methods=args.methods, **kwargs
        )
    except BrokenPipeError:
        raise _StreamError(errno.EPIPE, "broken pipe") from None
    _notes(summary)
    _log.info(f"{preset.name}: {summary}")
    return 0


def cmd_compare_all(args) -> int:
    from .. import io as media
    from ..presets import PRESETS_DIR, list_presets, load_preset
    from ..rendering.pipeline import comparison_still, render_comparison

    out = Path(args.out)
    fig8 = load_preset(PRESETS_DIR / "extra" / "fig8.yaml")  # also 'motionfx compare fig8'
    media.check_image_output(out / "fig8.png")  # a bad --out fails before any computing
    still = comparison_still(fig8, next(f.index for f in fig8.schedule() if f.keyframe == 1))
    media.write_image(out / "fig8.png", still)
    _log.info(f"fig8: still {still.shape[1]}x{still.shape[0]} -> {out / 'fig8.png'}")
    _log.info(f"fig8: {render_comparison(fig8, output=out / 'fig8.mp4', quiet=args.quiet)}")
    for preset in list_presets():
        summary = render_comparison(preset, output=out / f"{preset.name}.mp4", quiet=args.quiet)
        _log.info(f"{preset.name}: {summary}")
    return 0
