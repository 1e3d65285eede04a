"""The ``motionfx`` command: its parser, ``main`` (streams reopened, signals held by
:mod:`.plumbing`, one command of :data:`_COMMANDS` run, its handler in the module of its
family: :mod:`.render`, :mod:`.presets`, :mod:`.analysis`, :mod:`.workflows`), ``console``."""

from __future__ import annotations

import argparse
import errno
import gc
import signal
import sys

from ..engine.options import METHODS as METHOD_NAMES  # the comparison's default, in tile order
from ..errors import MotionfxError
from . import capture as _capture
from .analysis import cmd_validate, cmd_validate_all
from .arguments import (
    _batch_options,
    _camera_options,
    _Commands,
    _fps,
    _methods,
    _non_negative_int,
    _output_options,
    _positive_int,
    _size,
    _whole_number,
    add_max_pixels,
)
from .limits import memory_error_line
from .plumbing import (
    EXIT_IOERR,
    EXIT_PIPE,
    _configure_output,
    _has_fd,
    _log,
    _Parser,
    _quiet_fd,
    _reopen_closed_std_fds,
    _report,
    _set_threads,
    _Signals,
    _Stdout,
    _StreamError,
    _Terminated,
    _version,
)
from .presets import cmd_new, cmd_presets, cmd_preview, cmd_show
from .render import (
    add_output_flags,
    add_pix_fmt,
    add_trim_flags,
    cmd_compare,
    cmd_compare_all,
    cmd_render,
    cmd_render_all,
)
from .studio import add_studio_parser, cmd_studio
from .workflows import cmd_batch, cmd_dataset


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser of every command; given ``argv``, only the commands whose names it holds get
    their flags (any word of it that names a command: a superset of the one it runs)."""
    parser = _Parser(
        prog="motionfx",
        description="Motion from a single still image through the 1D affine Green's filter.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    _output_options(parser, top=True)
    parser.add_argument(
        "--threads",
        type=_non_negative_int,
        metavar="N",
        help="threads to compute with (default: $MOTIONFX_THREADS, else one per "
        "CPU; 0: one per CPU)",
    )
    wanted = None if argv is None else set(argv)
    sub = _Commands(
        parser.add_subparsers(dest="command", required=True, parser_class=_Parser), wanted
    )

    def io_options(p, output_help):
        p.add_argument("preset", help="a preset name (see 'motionfx presets') or a YAML file")
        p.add_argument(
            "-i",
            "--input",
            help="image or video, '-' for standard input (default: the preset's sample)",
        )
        p.add_argument("-o", "--output", help=output_help)
        p.add_argument(
            "--fps",
            type=_fps,
            help="frame rate (default: the video's, else the preset's)",
        )
        p.add_argument("--size", type=_size, metavar="WxH", help="resize the input first")
        add_output_flags(p)  # -y, -n, -f
        add_trim_flags(p)  # -ss, -t, --to
        add_pix_fmt(p)
        add_max_pixels(p)
        p.add_argument(
            "-c",
            "--codec",
            help="video codec, FFmpeg's names: h264 (.mp4 default), "
            "hevc, vp9 (.webm default), av1, mp4v (OpenCV's MPEG-4 Part 2)",
        )
        p.add_argument(
            "-q:v",
            "--quality",
            type=float,
            dest="quality",
            metavar="Q",
            help="the codec's CRF, lower is better (h264 18, hevc 20, vp9 32, av1 "
            "30 by default); .webp: 0-100, higher is better (90)",
        )
        p.add_argument("--no-audio", action="store_true", help="drop a video input's audio (-an)")
        p.add_argument(
            "--compression-level",
            type=_whole_number(0),
            metavar="0-9",
            help="zlib level of PNG frames (default 1, fast; 9 smallest)",
        )

    p = sub.add_parser(
        "render", help="render a preset to .mp4, .webm, .gif, .webp, .apng or PNG frames"
    )
    io_options(
        p,
        "output: .mp4, .webm, .gif, .webp, .apng, a directory for PNG frames, or - for "
        "standard output (see -f) (default out/<preset>.mp4); with --frame, an image file",
    )
    p.add_argument("--method", choices=METHOD_NAMES, help="override the preset's method")
    p.add_argument(
        "--frame",
        type=_non_negative_int,
        metavar="N",
        help="write only output frame N, as a still image (-o still.png)",
    )
    _camera_options(p)
    p.add_argument(
        "--workers",
        type=_positive_int,
        metavar="N",
        help="a video input: render it in time ranges on N local Dask worker processes, "
        "joined into the .mp4/.webm output",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="a video input: render its time ranges on the Dask cluster at ADDR "
        "(tcp://host:8786; default $MOTIONFX_SCHEDULER)",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print the summary (frames, size, seconds, output) as JSON on stdout",
    )

    p = sub.add_parser(
        "presets", help="list the presets found (MOTIONFX_PRESET_PATH, then bundled)"
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")

    p = sub.add_parser("show", help="print a preset's resolved per-frame table")
    p.add_argument("preset", help="a preset name or a YAML file")
    p.add_argument("--json", action="store_true", help="print the schedule as JSON")
    p.add_argument("--size", type=_size, metavar="WxH", help="scale the schedule to this size")

    p = sub.add_parser(
        "compare", help="a side-by-side comparison video (or --still figure) of the methods"
    )
    io_options(
        p,
        "output video (default out/compare/<preset>.mp4), or the PNG with --still "
        "(default out/compare/<preset>-frame<N>.png)",
    )
    p.add_argument(
        "--methods",
        type=_methods,
        default=list(METHOD_NAMES),
        help=f"comma-separated, in tile order after the input (default {','.join(METHOD_NAMES)})",
    )
    p.add_argument(
        "--still",
        type=_non_negative_int,
        metavar="N",
        help="write a PNG figure of schedule frame N (the paper's Fig. 8 layout)",
    )

    p = sub.add_parser(
        "compare-all", help="the Fig. 8 still and video, and a comparison video per preset"
    )
    p.add_argument("--out", default="out/compare", help="output directory (default out/compare)")

    p = sub.add_parser(
        "validate", help="estimate the affine motion of a rendered frame and compare"
    )
    p.add_argument("preset", help="a preset name or a YAML file")
    p.add_argument("-i", "--input", help="image (default: the preset's sample)")
    p.add_argument(
        "--frame",
        type=_non_negative_int,
        default=None,
        help="schedule frame to check (see 'motionfx show'; "
        "default: the keyframe with the largest motion)",
    )
    p.add_argument("--method", choices=METHOD_NAMES, help="override the preset's method")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    add_max_pixels(p)

    p = sub.add_parser(
        "validate-all", help="write the paper's six validation cases to a Markdown file"
    )
    p.add_argument("--output", default="docs/validation.md", help="the Markdown file")

    sub.add_parser("warmup", help="compile the filter kernels now (once per machine; cached)")

    p = sub.add_parser("render-all", help="render every bundled preset as .mp4 and .gif")
    p.add_argument("--out", default="out", help="output directory (default out)")
    p.add_argument(
        "--formats", default="mp4,gif", help="comma-separated extensions (default mp4,gif)"
    )
    p = sub.add_parser(
        "preview", help="a contact sheet of a preset's frames, numbered, with fixed points"
    )
    p.add_argument("preset", help="a preset name or a YAML file")
    p.add_argument("-i", "--input", help="image (default: the preset's sample)")
    p.add_argument("-o", "--output", required=True, help="the sheet: an image file (.png)")
    p.add_argument(
        "--flow", action="store_true", help="add the input with arrows of each frame's flow"
    )
    p.add_argument(
        "--columns", type=_positive_int, metavar="N", help="tiles per row, 1-12 (default 8)"
    )
    p.add_argument(
        "--frames",
        type=_positive_int,
        metavar="N",
        help="show at most N frames, 1-48, sampled evenly (default: all, up to 48)",
    )
    p.add_argument(
        "--thumbnail",
        type=_positive_int,
        metavar="PX",
        default=256,
        help="longest side of a tile, 16-256 pixels (default 256; never enlarged)",
    )
    p.add_argument("--method", choices=METHOD_NAMES, help="override the preset's method")
    p.add_argument("--no-clobber", action="store_true", help="refuse to replace an existing output")
    add_max_pixels(p)

    p = sub.add_parser("new", help="write a commented starter preset NAME.yaml to edit")
    p.add_argument("name", help="the new preset's name (also its file name, NAME.yaml)")
    p.add_argument(
        "--from",
        dest="source",
        default="zoom-in",
        metavar="PRESET",
        help="the preset to start from, a name or a file (default zoom-in)",
    )
    p.add_argument("-o", "--output", help="file or folder to write (default ./NAME.yaml)")
    p.add_argument("--force", action="store_true", help="replace an existing file")
    p = sub.add_parser(
        "batch",
        help="render a preset on many inputs (files, folders, globs), on local or Dask workers",
    )
    p.add_argument("preset", help="a preset name (see 'motionfx presets') or a YAML file")
    p.add_argument(
        "inputs", nargs="+", metavar="INPUT", help="image or video files, folders, glob patterns"
    )
    p.add_argument("-o", "--output", required=True, metavar="OUTDIR", help="the output folder")
    p.add_argument(
        "--format",
        default="mp4",
        metavar="FMT",
        help="mp4 (default), webm, gif, webp, or png (a folder of frames per input)",
    )
    p.add_argument("--method", choices=METHOD_NAMES, help="override the preset's method")
    p.add_argument("--fps", type=_fps, help="frame rate (as for render)")
    p.add_argument("--size", type=_size, metavar="WxH", help="resize each input first")
    add_max_pixels(p)
    p.add_argument("-c", "--codec", help="video codec (as for render)")
    p.add_argument("-q:v", "--quality", type=float, dest="quality", help="as for render")
    _batch_options(p)

    p = sub.add_parser(
        "dataset",
        help="synthesised frames, their ground-truth flow (.flo) and a manifest, for training",
    )
    p.add_argument("presets", nargs="+", metavar="PRESET", help="preset names or YAML files")
    p.add_argument(
        "-i",
        "--input",
        nargs="+",
        required=True,
        dest="inputs",
        metavar="IMAGE",
        help="image files, folders, glob patterns",
    )
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="the dataset folder")
    p.add_argument("--method", choices=METHOD_NAMES, help="override the presets' method")
    p.add_argument("--size", type=_size, metavar="WxH", help="resize each input first")
    add_max_pixels(p)
    _batch_options(p)
    add_studio_parser(sub)

    _capture.add_parsers(sub, METHOD_NAMES)  # capture, motionmap
    for name, p in sub.choices.items():  # every command, after or before its name
        if wanted is None or name in wanted:
            _output_options(p, top=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    _reopen_closed_std_fds()
    real_stdout = sys.stdout
    out = sys.stdout = _Stdout(real_stdout)
    try:
        with _Signals() as signals:
            status = _run(argv, out)
            if signals.pending is not None or (status == 0 and signals.raised):
                # a signal held to the very end, or one whose exception a library swallowed
                interrupted = signals.pending or signal.SIGINT
                _report(
                    "motionfx: interrupted"
                    if interrupted == signal.SIGINT
                    else "motionfx: terminated"
                )
                status = 128 + int(interrupted)
            return status
    finally:
        sys.stdout = real_stdout
        if out.failure is not None and _has_fd(real_stdout):
            _quiet_fd(real_stdout.fileno())


def console() -> int:
    """The console script: :func:`main`, then all left frozen out of the collector (the exit's
    collection of numba's types took 0.38–0.41 s, 0.06 s frozen; atexit handlers still run)."""
    status = main()  # (argparse's exits for --help and --version need no speed)
    gc.freeze()
    return status


def _run(argv, out: _Stdout) -> int:
    try:
        try:
            argv = sys.argv[1:] if argv is None else list(argv)
            parser = build_parser(argv)
            args = parser.parse_args(argv)
            _configure_output(args)
            _set_threads(args.threads)
            status = _COMMANDS[args.command](args) or 0
            out.flush()
            return status
        except SystemExit:  # --help into a full stdout: argparse swallows the error
            if out.failure is None:
                out.flush()
            if out.failure is not None:
                raise out.failure from None
            raise
    except _StreamError as exc:
        if exc.errno == errno.EPIPE:  # the reader left ('motionfx show ... | head'): quietly
            return EXIT_PIPE  # 128 + SIGPIPE, as a shell reports a pipeline writer stopped by it
        _report(
            f"motionfx: error: standard output: cannot write "
            f"({(exc.strerror or 'I/O error').lower()})"
        )
        return EXIT_IOERR
    except MotionfxError as exc:
        _report(f"motionfx: error: {exc}")
        return 2
    except KeyboardInterrupt:
        _report("motionfx: interrupted")
        return 130
    except (MemoryError, ImportError, OSError) as exc:
        line = memory_error_line(exc)  # a library that cannot load under ulimit -v
        if line is None:
            raise
        _report(f"motionfx: error: {line}")
        return 2
    except _Terminated as exc:
        _report("motionfx: terminated")
        return exc.status


def cmd_warmup(args) -> int:
    from ..engine.green import warmup

    info = warmup()
    _log.info(
        f"{info['signatures']} kernel specialisations ready ({info['compiled']} "
        f"compiled, the rest loaded) in {info['seconds']:.1f} s; cache {info['cache']}"
    )
    return 0


_COMMANDS = {
    "render": cmd_render,
    "presets": cmd_presets,
    "show": cmd_show,
    "render-all": cmd_render_all,
    "compare": cmd_compare,
    "compare-all": cmd_compare_all,
    "validate": cmd_validate,
    "validate-all": cmd_validate_all,
    "warmup": cmd_warmup,
    "preview": cmd_preview,
    "new": cmd_new,
    "batch": cmd_batch,
    "dataset": cmd_dataset,
    **_capture.COMMANDS,
    "studio": cmd_studio,
}


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
