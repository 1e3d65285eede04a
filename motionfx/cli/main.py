"""The ``motionfx`` command line: a thin layer over the Python API.

User errors (:class:`motionfx.errors.MotionfxError`) print one line, ``motionfx: error: …``,
and exit with status 2; Ctrl-C exits with 130 and SIGTERM with 143, after the writer has
removed its temporary file, at any moment of the run (a signal that arrives while numba
compiles is held until the compiler returns). A stdout whose reader left exits with 141,
quietly; a stdout that is full, closed or failing exits with 74 (EX_IOERR) and one line. A
closed stdin, stdout or stderr is reopened on /dev/null first, so that no output file can take
its number. Anything else is a bug and keeps its traceback (status 1).

Streams: what a command was asked for (a listing, a table, JSON) goes to stdout; progress and
messages (``motionfx: …``, such as what a render wrote) go to stderr through the ``motionfx``
logger: messages at INFO, warnings at WARNING, ``-v`` details at DEBUG. ``-q`` shows errors
only. Library code may log to ``logging.getLogger("motionfx")`` and follow the same flags.
"""

from __future__ import annotations

import argparse
import errno
import json
import logging
import os
import re
import signal
import sys
import threading
from pathlib import Path
from typing import Any, NoReturn

from ..errors import EstimationError, MotionfxError
from ..presets import METHODS as METHOD_NAMES  # also the comparison's default, in tile order
from ..presets import PRESETS_DIR

_log = logging.getLogger("motionfx")


class _Stderr(logging.StreamHandler):
    """Writes to the current ``sys.stderr`` (not the one at creation: tests swap it)."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):  # StreamHandler.__init__ assigns it
        pass


class _Format(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        kind = "" if record.levelno < logging.WARNING else f"{record.levelname.lower()}: "
        return one_line(f"motionfx: {kind}{record.getMessage()}")


def _configure_output(args) -> None:
    """Messages on stderr: errors only with ``-q``, details too with ``-v``."""
    handler = next((h for h in _log.handlers if isinstance(h, _Stderr)), None)
    if handler is None:
        handler = _Stderr()
        handler.setFormatter(_Format())
        _log.addHandler(handler)
    # the threshold is the handler's, so that nothing outlives this call on the logger itself
    _log.setLevel(logging.DEBUG)
    handler.setLevel(
        logging.ERROR if args.quiet else logging.DEBUG if args.verbose else logging.INFO
    )


def _version() -> str:
    """The installed distribution's version (the one in pyproject.toml)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("motionfx")
    except PackageNotFoundError:  # run from a source tree that was never installed
        from .. import __version__

        return __version__


class _Terminated(BaseException):
    """Raised by the SIGTERM handler so that cleanup runs as for Ctrl-C."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, status 2, like every other user error
        self.exit(2, f"motionfx: error: {one_line(message)} (see '{self.prog} --help')\n")


#: Exit status when stdout cannot be written (full, closed, an I/O error): sysexits' EX_IOERR.
EXIT_IOERR = 74
#: Exit status when stdout's reader has gone (EPIPE), as a shell reports 128 + SIGPIPE.
EXIT_PIPE = 141


def one_line(text: str) -> str:
    """``text`` as one printable line: control and format characters, line and paragraph
    separators and lone surrogates (undecodable file names) are escaped as Python does in
    ``repr`` (a newline in a path becomes the two characters ``\\n``)."""
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() else ascii(ch)[1:-1] for ch in text)


class _StreamError(OSError):
    """Writing stdout failed: raised from :class:`_Stdout` so that main() can tell it from
    an OSError elsewhere (which would be a bug)."""


class _Stdout:
    """``sys.stdout`` during a command: an OSError on write or flush becomes a _StreamError
    (remembered, since argparse's --help swallows it); ``stream`` None means fd 1 was closed
    at start."""

    def __init__(self, stream):
        self._stream = stream
        self.failure: _StreamError | None = None

    def _fail(self, exc: OSError) -> NoReturn:
        self.failure = _StreamError(exc.errno, exc.strerror or str(exc))
        raise self.failure from None

    def write(self, text: str) -> int:
        if self._stream is None:
            self._fail(OSError(errno.EBADF, os.strerror(errno.EBADF)))
        try:
            return self._stream.write(text)
        except OSError as exc:
            self._fail(exc)

    def flush(self) -> None:
        if self._stream is not None:
            try:
                self._stream.flush()
            except OSError as exc:
                self._fail(exc)

    def isatty(self) -> bool:
        return self._stream is not None and self._stream.isatty()

    def __getattr__(self, name):  # encoding, fileno, ...: the real stream's
        return getattr(self._stream, name)


def _reopen_closed_std_fds() -> set[int]:
    """Open /dev/null on each of fds 0, 1, 2 that is closed; return the closed ones.

    Otherwise the next file opened would take the number: an output's temporary file on fd 2
    would receive what is printed to stderr (and be swapped out under the writer by the
    native-stderr capture). Python sets sys.stdin/stdout/stderr to None for a closed fd.
    """
    closed = set()
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            closed.add(fd)
    for fd in sorted(closed):
        null = os.open(os.devnull, os.O_RDWR)
        if null != fd:
            os.dup2(null, fd)
            os.close(null)
    if 2 in closed or sys.stderr is None:  # messages are lost, the work is still done
        sys.stderr = open(os.devnull, "w", encoding="utf-8")
    return closed


def _report(line: str) -> None:
    """Print one line on stderr; a full or failing stderr does not change the exit status."""
    try:
        print(one_line(line), file=sys.stderr, flush=True)
    except (OSError, ValueError, AttributeError):
        _quiet_fd(2)


def _quiet_fd(fd: int) -> None:
    """Point ``fd`` at /dev/null, so that the interpreter's final flush of what is still
    buffered for it succeeds instead of printing "Exception ignored" and exiting with 120."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, fd)
        os.close(null)
    except OSError:
        pass


def _deferring(frame):
    """The outermost frame of the main thread's stack that is numba's or llvmlite's Python
    code (compiling, loading a cached kernel), an import, or a ``__del__``; None if none is.

    An exception raised there is swallowed (llvmlite's finalizers and callbacks print
    "Exception ignored" and carry on, so the render finished and replaced the output; a bare
    ``except:`` in a library's import does the same silently) or leaves LLVM in a state that
    crashed at exit (SIGSEGV after SIGTERM).
    """
    files = (getattr(sys.modules.get(name), "__file__", None) for name in ("numba", "llvmlite"))
    roots = tuple(os.path.dirname(file) + os.sep for file in files if file)
    outermost = None
    while frame is not None:
        code = frame.f_code
        if (
            code.co_name == "__del__"
            or code.co_filename.startswith("<frozen importlib")
            or (roots and code.co_filename.startswith(roots))
        ):
            outermost = frame
        frame = frame.f_back
    return outermost


class _Signals:
    """SIGINT raises KeyboardInterrupt and SIGTERM _Terminated in the main thread, except
    while :func:`_deferring`: then the signal is held, and raised at the first of

    - a SIGALRM every :attr:`TICK` s that finds the main thread out of the compiler;
    - a rename (``os.replace``, ``os.rename``: how every writer commits its output) outside
      the compiler: an audit hook raises it there, before the rename, so a held signal
      never lets an output be replaced (the render can finish computing within a tick of
      the compile's end).

    Held at the Python level: blocking with pthread_sigmask would not hold it back from
    numba's worker threads. (A profile hook on the compiler's return is not reliable on
    Python 3.11: it is not called in the outer C frames.)
    """

    TICK = 0.05
    _NAMES = (signal.SIGINT, signal.SIGTERM, signal.SIGALRM)
    _active: _Signals | None = None
    _audit_installed = False

    def __init__(self):
        self.pending: int | None = None
        self.raised = 0  # signals turned into exceptions
        self._previous: dict = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self._previous = {n: signal.signal(n, self._handle) for n in self._NAMES}
            if not _Signals._audit_installed:  # an audit hook cannot be removed: install once
                sys.addaudithook(_Signals._audit)
                _Signals._audit_installed = True
            _Signals._active = self
        return self

    def __exit__(self, *exc):
        if self._previous:
            _Signals._active = None
            signal.setitimer(signal.ITIMER_REAL, 0)
            for signum, handler in self._previous.items():
                if handler is not None:  # None: installed outside Python, cannot be restored
                    signal.signal(signum, handler)
        return False

    @staticmethod
    def _audit(event: str, args) -> None:
        self = _Signals._active
        if (
            event == "os.rename"
            and self is not None
            and self.pending is not None
            and threading.current_thread() is threading.main_thread()
        ):
            self._deliver(sys._getframe(1))

    def _handle(self, signum, frame):
        if signum != signal.SIGALRM and self.pending is None:
            self.pending = signum
        if self.pending is not None:
            self._deliver(frame)

    def _deliver(self, frame) -> None:
        if _deferring(frame) is not None:
            signal.setitimer(signal.ITIMER_REAL, self.TICK)
            return
        signal.setitimer(signal.ITIMER_REAL, 0)
        signum, self.pending = self.pending, None
        self.raised += 1
        raise KeyboardInterrupt if signum == signal.SIGINT else _Terminated()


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
    from ..rendering.pipeline import parse_size

    try:
        return parse_size(text)
    except MotionfxError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _methods(text: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    bad = [name for name in names if name not in METHOD_NAMES]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"unknown method {bad[0]!r}; allowed: {', '.join(METHOD_NAMES)}"
            if bad
            else f"give at least one of {', '.join(METHOD_NAMES)}"
        )
    return names


def build_parser() -> argparse.ArgumentParser:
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
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def io_options(p, output_help):
        p.add_argument("preset", help="a preset name (see 'motionfx presets') or a YAML file")
        p.add_argument("-i", "--input", help="image or video (default: the preset's sample)")
        p.add_argument("-o", "--output", help=output_help)
        p.add_argument(
            "--fps",
            type=_positive_float,
            help="frame rate (default: the video's, else the preset's)",
        )
        p.add_argument("--size", type=_size, metavar="WxH", help="resize the input first")
        p.add_argument(
            "--no-clobber", action="store_true", help="refuse to replace an existing output"
        )
        p.add_argument(
            "--max-pixels",
            type=_positive_int,
            default=None,
            help="largest input frame accepted (default 50000000)",
        )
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
        "output: .mp4, .webm, .gif, .webp, .apng, or a directory for PNG frames "
        "(default out/<preset>.mp4); with --frame, an image file",
    )
    p.add_argument("--method", choices=METHOD_NAMES, help="override the preset's method")
    p.add_argument(
        "--frame",
        type=_non_negative_int,
        metavar="N",
        help="write only output frame N, as a still image (-o still.png)",
    )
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
    p.add_argument("preset")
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
    p.add_argument("--max-pixels", type=_positive_int, default=None)

    p = sub.add_parser(
        "validate-all", help="write the paper's six validation cases to a Markdown file"
    )
    p.add_argument("--output", default="docs/validation.md")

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
    p.add_argument("--max-pixels", type=_positive_int, default=None)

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
    p.add_argument("--fps", type=_positive_float, help="frame rate (as for render)")
    p.add_argument("--size", type=_size, metavar="WxH", help="resize each input first")
    p.add_argument("--max-pixels", type=_positive_int, default=None)
    p.add_argument("-c", "--codec", help="video codec (as for render)")
    p.add_argument("-q:v", "--quality", type=float, dest="quality", metavar="Q")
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
    p.add_argument("--max-pixels", type=_positive_int, default=None)
    _batch_options(p)

    for p in sub.choices.values():  # every command, after or before its name
        _output_options(p, top=False)
    return parser


def _output_options(p: argparse.ArgumentParser, top: bool) -> None:
    """-q and -v, accepted before and after the command's name; a command's own defaults are
    SUPPRESS so that they do not undo 'motionfx -q CMD'."""
    p.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        default=False if top else argparse.SUPPRESS,
        help="errors only: no progress bar, no messages",
    )
    p.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=0 if top else argparse.SUPPRESS,
        help="more detail: which files were used",
    )


def _batch_options(p: argparse.ArgumentParser) -> None:
    """Where a batch runs, and what it redoes: batch and dataset."""
    p.add_argument(
        "--workers",
        type=_non_negative_int,
        metavar="N",
        help="local Dask worker processes, one thread each (default: one per core; "
        "0: in this process, no Dask)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="a running Dask scheduler, tcp://host:8786 (default: $MOTIONFX_SCHEDULER); its "
        "workers need motionfx and the same paths",
    )
    p.add_argument("--force", action="store_true", help="redo items that are complete")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")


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
                status = 130 if interrupted == signal.SIGINT else 143
            return status
    finally:
        sys.stdout = real_stdout
        if out.failure is not None and _has_fd(real_stdout):
            _quiet_fd(real_stdout.fileno())


def _has_fd(stream) -> bool:
    try:
        stream.fileno()
        return True
    except (OSError, ValueError, AttributeError):
        return False


def _run(argv, out: _Stdout) -> int:
    try:
        try:
            parser = build_parser()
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
    except _Terminated:
        _report("motionfx: terminated")
        return 143


def _set_threads(count: int | None) -> None:
    """--threads, else MOTIONFX_THREADS (a malformed value is a one-line error), else the
    default, which needs no setting."""
    from ..engine import threads

    if count is not None or os.environ.get(threads.ENV_VAR, "").strip():
        threads.set_threads(count)


def cmd_warmup(args) -> int:
    from ..engine.green import warmup

    info = warmup()
    _log.info(
        f"{info['signatures']} kernel specialisations ready ({info['compiled']} "
        f"compiled, the rest loaded) in {info['seconds']:.1f} s; cache {info['cache']}"
    )
    return 0


def _render_kwargs(args) -> dict:
    from ..rendering.pipeline import DEFAULT_MAX_PIXELS, Encoding

    encoding = Encoding(
        codec=args.codec,
        quality=args.quality,
        compression_level=args.compression_level,
        audio=not args.no_audio,
    )
    return dict(
        fps=args.fps,
        size=args.size,
        quiet=args.quiet,
        overwrite=not args.no_clobber,
        max_pixels=args.max_pixels or DEFAULT_MAX_PIXELS,
        encoding=encoding,
    )


def _notes(summary) -> None:
    for note in summary.notes:  # what the user should know about the result (-q hides it)
        _log.warning(note)


def _detail_preset(preset, args) -> None:
    _log.debug(
        f"{preset.name}: preset {preset.path}; input {args.input or preset.sample}; "
        f"method {getattr(args, 'method', None) or preset.method}"
    )


def cmd_render(args) -> int:
    from ..rendering.api import render
    from ..rendering.cluster import scheduler_address
    from ..rendering.pipeline import as_preset

    preset = as_preset(args.preset)
    _detail_preset(preset, args)
    summary = render(
        preset,
        args.input,
        args.output,
        method=args.method,
        frame=args.frame,
        workers=args.workers,
        scheduler=scheduler_address(args.scheduler),
        **_render_kwargs(args),
    )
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


def _batch_client(args):
    """The Dask client of a batch: none with --workers 0 (in this process), else
    :func:`motionfx.cluster.open_client`."""
    import contextlib

    if args.workers == 0 and args.scheduler is None:
        return contextlib.nullcontext(None)
    from ..rendering.cluster import open_client

    return open_client(workers=args.workers, scheduler=args.scheduler)


def _batch_report(item) -> None:
    if item.status == "failed":
        _log.error(item.line())
    else:
        _log.debug(f"{item.input}: {item.status} -> {item.output}")


def _batch_done(summary, args, what: str) -> int:
    if args.json:  # the result asked for: stdout, even with -q
        print(json.dumps(summary.to_json()))
    if summary.failed:
        _log.error(f"{what}: {summary}")
        return 2
    _log.info(f"{what}: {summary}")
    return 0


def cmd_batch(args) -> int:
    from ..rendering.pipeline import DEFAULT_MAX_PIXELS, Encoding, as_preset
    from ..workflows.batch import batch_render

    preset = as_preset(args.preset)
    with _batch_client(args) as client:
        summary = batch_render(
            preset,
            args.inputs,
            args.output,
            args.format,
            client=client,
            force=args.force,
            method=args.method,
            size=args.size,
            fps=args.fps,
            encoding=Encoding(codec=args.codec, quality=args.quality),
            max_pixels=args.max_pixels or DEFAULT_MAX_PIXELS,
            quiet=args.quiet,
            on_item=_batch_report,
        )
    return _batch_done(summary, args, f"batch {preset.name}")


def cmd_dataset(args) -> int:
    from ..rendering.pipeline import DEFAULT_MAX_PIXELS
    from ..workflows.dataset import make_dataset

    with _batch_client(args) as client:
        summary = make_dataset(
            args.presets,
            args.inputs,
            args.output,
            client=client,
            force=args.force,
            method=args.method,
            size=args.size,
            max_pixels=args.max_pixels or DEFAULT_MAX_PIXELS,
            quiet=args.quiet,
            on_item=_batch_report,
        )
    return _batch_done(summary, args, "dataset")


# A sentence ends at . ! or ? before a capital (or the end), unless the word is one of these
# abbreviations: "Fig. 14" and "e.g. Fig. 8" do not end one.
_SENTENCE_END = re.compile(r"[.!?](?=\s+[\"'(\u201c]?[A-Z]|\s*$)")
_ABBREVIATIONS = {
    "fig",
    "figs",
    "eq",
    "eqs",
    "sec",
    "sect",
    "tab",
    "no",
    "cf",
    "e.g",
    "i.e",
    "al",
    "vs",
    "approx",
    "ref",
    "refs",
    "resp",
}


def first_sentence(text: str) -> str:
    """The first whole sentence of ``text``, white space collapsed, with its full stop."""
    text = " ".join(text.split())
    for end in _SENTENCE_END.finditer(text):
        last = re.search(r"[\w.]*$", text[: end.start()])  # matches always, at worst empty
        word = last.group().lower() if last else ""
        if end.group() == "." and word in _ABBREVIATIONS:
            continue
        return text[: end.end()]
    return text


def cmd_presets(args) -> int:
    from ..presets import BUNDLED, PRESETS_DIR, find_presets, load_preset, preset_search_path

    for folder, origin in preset_search_path():
        state = "" if folder.is_dir() else " (no such folder)"
        _log.debug(f"search path: {folder}{state}" + (" (bundled)" if origin == BUNDLED else ""))
    rows: list[dict[str, Any]] = []
    for entry in find_presets():
        row: dict[str, Any] = {
            "name": entry.name,
            "origin": entry.origin,
            "path": str(entry.path),
            "shadowed_by": None if entry.shadowed_by is None else str(entry.shadowed_by),
        }
        try:
            preset = load_preset(entry.path)
        except MotionfxError as exc:  # one broken file does not hide the others
            _log.warning(f"{exc} (not listed)")
            row["error"] = str(exc)
        else:
            row.update(
                description=preset.description,
                summary=first_sentence(preset.description),
                sample=str(preset.sample),
                frames=len(preset.schedule()),
            )
        rows.append(row)
    if args.json:
        print(json.dumps({"bundled": str(PRESETS_DIR), "presets": rows}, indent=2))
        return 0
    # name, where it came from, its first sentence; a name found twice: the later one is
    # marked, 'motionfx render NAME' takes the first
    table = [
        (
            row["name"],
            row["origin"] + (" (shadowed)" if row["shadowed_by"] else ""),
            row["summary"],
            row["path"],
        )
        for row in rows
        if "error" not in row
    ]
    name_width = max((len(line[0]) for line in table), default=0)
    origin_width = max((len(line[1]) for line in table), default=0)
    for name, origin, summary, path in table:
        print(f"{name:<{name_width}}  {origin:<{origin_width}}  {summary}")
        if args.verbose:
            print(f"{'':<{name_width}}  {path}")
    return 0


def cmd_show(args) -> int:
    from ..rendering.pipeline import as_preset

    preset = as_preset(args.preset)
    w, h = args.size or preset.reference_size
    print(f"{preset.name}: {preset.description}")
    print(
        f"size {w}x{h} (reference {preset.reference_size[0]}x{preset.reference_size[1]}), "
        f"fps {preset.fps:g}, loop {preset.loop}, method {preset.method}"
    )
    header = ("frame", "time", "key", "u0", "u1", "x_U", "v0", "v2", "y_V")

    def cells(flow):
        if flow is None or flow.is_identity:
            return ["-", "-", "-"] if flow is None else ["0", "0", "-"]
        fp = flow.fixed_point
        return [f"{flow.u0:.4g}", f"{flow.u1:.4g}", "inf" if fp is None else f"{fp:.4g}"]

    schedules = preset.layer_schedules((w, h))
    for layer, schedule in zip(preset.layers, schedules):
        if not preset.is_plain:  # one line per layer: its name and region
            region = layer.region.describe() if layer.region is not None else "whole frame"
            print(f"layer {layer.name or '-'}: {region}")
        print("".join(f"{c:>10}" for c in header))
        for frame in schedule:
            key = "" if frame.keyframe is None else str(frame.keyframe)
            row = [str(frame.index), f"{frame.time:.3f}s", key, *cells(frame.x), *cells(frame.y)]
            print("".join(f"{c:>10}" for c in row))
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
    summary = render_comparison(preset, args.input, args.output, methods=args.methods, **kwargs)
    _notes(summary)
    _log.info(f"{preset.name}: {summary}")
    return 0


#: The paper's Fig. 8 case: (u0, u1, x_U) = (v0, v2, y_V) = (−4, 0.0625, 64) on the zoom
#: sample, Acha–Peleg with σ = 5, Martinsen with γ = 7 about c = (64, 64).
FIG8_PRESET = PRESETS_DIR / "extra" / "fig8.yaml"  # also found by name: 'motionfx compare fig8'


def cmd_compare_all(args) -> int:
    from .. import io as media
    from ..presets import list_presets, load_preset
    from ..rendering.pipeline import comparison_still, render_comparison

    out = Path(args.out)
    fig8 = load_preset(FIG8_PRESET)
    media.check_image_output(out / "fig8.png")  # a bad --out fails before any computing
    still = comparison_still(fig8, next(f.index for f in fig8.schedule() if f.keyframe == 1))
    media.write_image(out / "fig8.png", still)
    _log.info(f"fig8: still {still.shape[1]}x{still.shape[0]} -> {out / 'fig8.png'}")
    _log.info(f"fig8: {render_comparison(fig8, output=out / 'fig8.mp4', quiet=args.quiet)}")
    for preset in list_presets():
        summary = render_comparison(preset, output=out / f"{preset.name}.mp4", quiet=args.quiet)
        _log.info(f"{preset.name}: {summary}")
    return 0


def cmd_validate(args) -> int:
    from ..analysis.estimate import format_table, to_json
    from ..analysis.validation import validate_frame
    from ..io import read_image
    from ..rendering.pipeline import DEFAULT_MAX_PIXELS, as_preset

    preset = as_preset(args.preset)
    if not preset.is_plain:
        raise MotionfxError(
            f"{preset.path}: validate estimates one affine motion of the whole frame, and "
            f"{preset.name!r} moves parts of it (region or layers); render it and check the "
            "region, or use 'motionfx dataset' for its per-pixel ground truth"
        )
    _detail_preset(preset, args)
    source = args.input or preset.sample
    image = read_image(source, max_pixels=args.max_pixels or DEFAULT_MAX_PIXELS)
    schedule = preset.schedule((image.shape[1], image.shape[0]))
    if args.frame is None:
        # the keyframe that moves most: largest |u1| (|v2|), then largest |u0| (|v0|)
        def motion(f):
            flows = [fl for fl in (f.x, f.y) if fl is not None]
            return (
                not f.is_identity,
                max((abs(fl.u1) for fl in flows), default=0.0),
                max((abs(fl.u0) for fl in flows), default=0.0),
            )

        keys = [f for f in schedule if f.keyframe is not None] or schedule
        frame = max(keys, key=motion)
    elif args.frame < len(schedule):
        frame = schedule[args.frame]
    else:
        raise MotionfxError(
            f"--frame {args.frame} is outside the schedule of {preset.name!r}: "
            f"0 to {len(schedule) - 1}"
        )
    if frame.is_identity:
        raise MotionfxError(
            f"frame {frame.index} of {preset.name!r} is the input itself: nothing to validate"
        )
    method = args.method or preset.method
    try:
        estimate, rows = validate_frame(
            image, frame, method, preset.method_options(method), n_frames=len(schedule)
        )
    except EstimationError as exc:  # say which input and frame could not be estimated
        raise EstimationError(f"{source}: frame {frame.index}: {exc}") from None
    if args.json:
        print(to_json(rows, preset=preset.name, frame=frame.index, method=method))
    else:
        print(
            f"{preset.name}: frame {frame.index}, method {method}, estimated from "
            f"{estimate.pixels} textured pixels"
        )
        print(format_table(rows))
    return 0


def cmd_validate_all(args) -> int:
    from ..analysis.validation import write_report

    write_report(Path(args.output))
    _log.info(f"validation report -> {args.output}")
    return 0


def cmd_preview(args) -> int:
    from ..io import DEFAULT_MAX_PIXELS
    from ..rendering.pipeline import as_preset
    from ..rendering.preview import write_preview

    preset = as_preset(args.preset)
    _detail_preset(preset, args)
    sheet = write_preview(
        preset,
        args.output,
        args.input,
        overwrite=not args.no_clobber,
        flow=args.flow,
        columns=args.columns,
        frames=args.frames,
        thumbnail=args.thumbnail,
        method=args.method,
        max_pixels=args.max_pixels or DEFAULT_MAX_PIXELS,
    )
    if sheet.sampled and args.frames is None:
        _log.warning(
            f"{len(sheet.frames)} of {sheet.total} frames shown, sampled evenly (a sheet "
            "holds at most 48 tiles)"
        )
    h, w = sheet.image.shape[:2]
    _log.info(f"{len(sheet.frames)} frames, {w}x{h} -> {args.output}")
    return 0


def cmd_new(args) -> int:
    from ..presets.starter import write_starter

    path = write_starter(args.name, args.source, args.output, overwrite=args.force)
    _log.info(f"{args.name}: starter preset from {args.source} -> {path}")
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
}


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
