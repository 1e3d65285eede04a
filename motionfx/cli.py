"""The ``motionfx`` command line: a thin layer over the Python API.

User errors (:class:`motionfx.errors.MotionfxError`) print one line, ``motionfx: error: …``,
and exit with status 2; Ctrl-C exits with 130 and SIGTERM with 143, after the writer has
removed its temporary file. Anything else is a bug and keeps its traceback (status 1).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path

from .errors import EstimationError, MotionfxError
from .presets import METHODS as METHOD_NAMES  # also the comparison's default, in tile order
from .presets import PRESETS_DIR


class _Terminated(BaseException):
    """Raised by the SIGTERM handler so that cleanup runs as for Ctrl-C."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, status 2, like every other user error
        self.exit(2, f"motionfx: error: {message} (see '{self.prog} --help')\n")


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number")
    return value


def _whole_number(minimum: int):
    """An argparse type: a whole number of at least ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} must be a whole number >= {minimum}")
        return value

    return parse


_positive_int, _non_negative_int = _whole_number(1), _whole_number(0)


def _size(text: str) -> tuple[int, int]:
    from .rendering import parse_size

    try:
        return parse_size(text)
    except MotionfxError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _methods(text: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    bad = [name for name in names if name not in METHOD_NAMES]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"unknown method {bad[0]!r}; allowed: {', '.join(METHOD_NAMES)}" if bad
            else f"give at least one of {', '.join(METHOD_NAMES)}")
    return names


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="motionfx", description="Motion from a single still image through "
                     "the 1D affine Green's filter.")
    parser.add_argument("--threads", type=_non_negative_int, metavar="N",
                        help="threads to compute with (default: $MOTIONFX_THREADS, else one per "
                             "CPU; 0: one per CPU)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def io_options(p, output_help):
        p.add_argument("preset", help="a bundled preset name (see 'motionfx presets') or a YAML file")
        p.add_argument("-i", "--input", help="image or video (default: the preset's sample)")
        p.add_argument("-o", "--output", help=output_help)
        p.add_argument("--fps", type=_positive_float, help="frame rate (default: the video's, else the preset's)")
        p.add_argument("--size", type=_size, metavar="WxH", help="resize the input first")
        p.add_argument("--quiet", action="store_true", help="no progress bar")
        p.add_argument("--no-clobber", action="store_true", help="refuse to replace an existing output")
        p.add_argument("--max-pixels", type=_positive_int, default=None,
                       help="largest input frame accepted (default 50000000)")

    p = sub.add_parser("render", help="render a preset to .mp4, .webm, .gif or PNG frames")
    io_options(p, "output: .mp4, .webm, .gif, or a directory for PNG frames (default out/<preset>.mp4)")
    p.add_argument("--method", choices=METHOD_NAMES, help="override the preset's method")

    sub.add_parser("presets", help="list the bundled presets")

    p = sub.add_parser("show", help="print a preset's resolved per-frame table")
    p.add_argument("preset")
    p.add_argument("--size", type=_size, metavar="WxH", help="scale the schedule to this size")

    p = sub.add_parser("compare", help="a side-by-side comparison video (or --still figure) of the methods")
    io_options(p, "output video (default out/compare/<preset>.mp4), or the PNG with --still "
                  "(default out/compare/<preset>-frame<N>.png)")
    p.add_argument("--methods", type=_methods, default=list(METHOD_NAMES),
                   help=f"comma-separated, in tile order after the input (default {','.join(METHOD_NAMES)})")
    p.add_argument("--still", type=_non_negative_int, metavar="N",
                   help="write a PNG figure of schedule frame N (the paper's Fig. 8 layout)")

    p = sub.add_parser("compare-all", help="the Fig. 8 still and video, and a comparison video per preset")
    p.add_argument("--out", default="out/compare", help="output directory (default out/compare)")
    p.add_argument("--quiet", action="store_true")

    p = sub.add_parser("validate", help="estimate the affine motion of a rendered frame and compare")
    p.add_argument("preset", help="a bundled preset name or a YAML file")
    p.add_argument("-i", "--input", help="image (default: the preset's sample)")
    p.add_argument("--frame", type=_non_negative_int, default=None,
                   help="schedule frame to check (see 'motionfx show'; default: the keyframe with the largest motion)")
    p.add_argument("--method", choices=METHOD_NAMES, help="override the preset's method")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--max-pixels", type=_positive_int, default=None)

    p = sub.add_parser("validate-all", help="write the paper's six validation cases to a Markdown file")
    p.add_argument("--output", default="docs/validation.md")

    sub.add_parser("warmup", help="compile the filter kernels now (once per machine; cached)")

    p = sub.add_parser("render-all", help="render every bundled preset as .mp4 and .gif")
    p.add_argument("--out", default="out", help="output directory (default out)")
    p.add_argument("--formats", default="mp4,gif", help="comma-separated extensions (default mp4,gif)")
    p.add_argument("--quiet", action="store_true")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    previous = signal.getsignal(signal.SIGTERM)

    def on_term(signum, frame):
        raise _Terminated()

    signal.signal(signal.SIGTERM, on_term)
    try:
        _set_threads(args.threads)
        return _COMMANDS[args.command](args) or 0
    except MotionfxError as exc:
        print(f"motionfx: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("motionfx: interrupted", file=sys.stderr)
        return 130
    except _Terminated:
        print("motionfx: terminated", file=sys.stderr)
        return 143
    except BrokenPipeError:  # stdout's reader left ('motionfx show ... | head'): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no error at exit
        return 141  # 128 + SIGPIPE, as a shell reports a pipeline writer stopped by it
    finally:
        signal.signal(signal.SIGTERM, previous)


def _set_threads(count: int | None) -> None:
    """--threads, else MOTIONFX_THREADS (a malformed value is a one-line error), else the
    default, which needs no setting."""
    from . import threads

    if count is not None or os.environ.get(threads.ENV_VAR, "").strip():
        threads.set_threads(count)


def cmd_warmup(args) -> int:
    from .jit import warmup

    info = warmup()
    print(f"motionfx: {info['signatures']} kernel specialisations ready ({info['compiled']} "
          f"compiled, the rest loaded) in {info['seconds']:.1f} s; cache {info['cache']}")
    return 0


def _render_kwargs(args) -> dict:
    from .rendering import DEFAULT_MAX_PIXELS

    return dict(fps=args.fps, size=args.size, quiet=args.quiet, overwrite=not args.no_clobber,
                max_pixels=args.max_pixels or DEFAULT_MAX_PIXELS)


def cmd_render(args) -> int:
    from .rendering import as_preset, render

    preset = as_preset(args.preset)
    summary = render(preset, args.input, args.output, method=args.method, **_render_kwargs(args))
    print(f"motionfx: {preset.name}: {summary}")
    return 0


def cmd_presets(args) -> int:
    from .presets import list_presets

    presets = list_presets()
    width = max(len(p.name) for p in presets)
    for p in presets:
        summary = p.description.split(". ")[0].rstrip(".")  # its first sentence
        print(f"{p.name:<{width}}  {summary}")
    return 0


def cmd_show(args) -> int:
    from .rendering import as_preset

    preset = as_preset(args.preset)
    w, h = args.size or preset.reference_size
    print(f"{preset.name}: {preset.description}")
    print(f"size {w}x{h} (reference {preset.reference_size[0]}x{preset.reference_size[1]}), "
          f"fps {preset.fps:g}, loop {preset.loop}, method {preset.method}")
    header = ("frame", "key", "u0", "u1", "x_U", "v0", "v2", "y_V")
    print("".join(f"{c:>10}" for c in header))

    def cells(flow):
        if flow is None or flow.is_identity:
            return ["-", "-", "-"] if flow is None else ["0", "0", "-"]
        fp = flow.fixed_point
        return [f"{flow.u0:.4g}", f"{flow.u1:.4g}", "inf" if fp is None else f"{fp:.4g}"]

    for frame in preset.schedule((w, h)):
        key = "" if frame.keyframe is None else str(frame.keyframe)
        row = [str(frame.index), key, *cells(frame.x), *cells(frame.y)]
        print("".join(f"{c:>10}" for c in row))
    return 0


def cmd_render_all(args) -> int:
    from .presets import list_presets
    from .rendering import render

    out = Path(args.out)
    suffixes = [f".{ext.strip().lstrip('.')}" for ext in args.formats.split(",") if ext.strip()]
    if not suffixes:
        raise MotionfxError(f"--formats {args.formats!r} names no format; give e.g. mp4,gif")
    for preset in list_presets():
        outputs = [out / f"{preset.name}{suffix}" for suffix in suffixes]
        summary = render(preset, output=outputs, quiet=args.quiet)
        also = "".join(f", {p.name}" for p in outputs[1:])
        print(f"motionfx: {preset.name}: {summary}{also}")
    return 0


def cmd_compare(args) -> int:
    from . import video_io
    from .rendering import as_preset, comparison_still, render_comparison

    preset = as_preset(args.preset)
    kwargs = _render_kwargs(args)
    if args.still is not None:
        output = Path(args.output or Path("out") / "compare" / f"{preset.name}-frame{args.still}.png")
        video_io.check_image_output(output, overwrite=kwargs["overwrite"])  # before computing
        figure = comparison_still(preset, args.still, args.input, methods=args.methods,
                                  size=kwargs["size"], max_pixels=kwargs["max_pixels"])
        video_io.write_image(output, figure, overwrite=kwargs["overwrite"])
        print(f"motionfx: {preset.name}: frame {args.still}, {figure.shape[1]}x{figure.shape[0]} -> {output}")
        return 0
    summary = render_comparison(preset, args.input, args.output, methods=args.methods, **kwargs)
    print(f"motionfx: {preset.name}: {summary}")
    return 0


#: The paper's Fig. 8 case: (u0, u1, x_U) = (v0, v2, y_V) = (−4, 0.0625, 64) on the zoom
#: sample, Acha–Peleg with σ = 5, Martinsen with γ = 7 about c = (64, 64).
FIG8_PRESET = PRESETS_DIR / "extra" / "fig8.yaml"


def cmd_compare_all(args) -> int:
    from . import video_io
    from .presets import list_presets, load_preset
    from .rendering import comparison_still, render_comparison

    out = Path(args.out)
    fig8 = load_preset(FIG8_PRESET)
    video_io.check_image_output(out / "fig8.png")  # a bad --out fails before any computing
    still = comparison_still(fig8, next(f.index for f in fig8.schedule() if f.keyframe == 1))
    video_io.write_image(out / "fig8.png", still)
    print(f"motionfx: fig8: still {still.shape[1]}x{still.shape[0]} -> {out / 'fig8.png'}")
    print(f"motionfx: fig8: {render_comparison(fig8, output=out / 'fig8.mp4', quiet=args.quiet)}")
    for preset in list_presets():
        summary = render_comparison(preset, output=out / f"{preset.name}.mp4", quiet=args.quiet)
        print(f"motionfx: {preset.name}: {summary}")
    return 0


def cmd_validate(args) -> int:
    from .estimate import format_table, to_json
    from .rendering import DEFAULT_MAX_PIXELS, as_preset
    from .validation import validate_frame
    from .video_io import read_image

    preset = as_preset(args.preset)
    source = args.input or preset.sample
    image = read_image(source, max_pixels=args.max_pixels or DEFAULT_MAX_PIXELS)
    schedule = preset.schedule((image.shape[1], image.shape[0]))
    if args.frame is None:
        # the keyframe that moves most: largest |u1| (|v2|), then largest |u0| (|v0|)
        def motion(f):
            flows = [fl for fl in (f.x, f.y) if fl is not None]
            return (not f.is_identity, max((abs(fl.u1) for fl in flows), default=0.0),
                    max((abs(fl.u0) for fl in flows), default=0.0))
        keys = [f for f in schedule if f.keyframe is not None] or schedule
        frame = max(keys, key=motion)
    elif args.frame < len(schedule):
        frame = schedule[args.frame]
    else:
        raise MotionfxError(f"--frame {args.frame} is outside the schedule of {preset.name!r}: "
                            f"0 to {len(schedule) - 1}")
    if frame.is_identity:
        raise MotionfxError(f"frame {frame.index} of {preset.name!r} is the input itself: nothing to validate")
    method = args.method or preset.method
    try:
        estimate, rows = validate_frame(image, frame, method, preset.method_options(method),
                                    n_frames=len(schedule))
    except EstimationError as exc:  # say which input and frame could not be estimated
        raise EstimationError(f"{source}: frame {frame.index}: {exc}") from None
    if args.json:
        print(to_json(rows, preset=preset.name, frame=frame.index, method=method))
    else:
        print(f"{preset.name}: frame {frame.index}, method {method}, estimated from "
              f"{estimate.pixels} textured pixels")
        print(format_table(rows))
    return 0


def cmd_validate_all(args) -> int:
    from .validation import write_report

    write_report(Path(args.output))
    print(f"motionfx: validation report -> {args.output}")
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
}


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
