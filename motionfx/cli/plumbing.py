"""The command line's shared plumbing: output streams, signals, one-line errors, argument types.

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
import logging
import os
import signal
import sys
import threading
from typing import NoReturn

from ..errors import MotionfxError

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
    """The running package's version: ``motionfx.__version__``, which the release keeps equal
    to pyproject.toml's and the installed distribution's (test_cli_conventions checks all
    three). Read from the package rather than through importlib.metadata, whose import alone
    costs ``--version`` about 25 ms."""
    from .. import __version__

    return __version__


class _Terminated(BaseException):
    """Raised by the SIGTERM (and SIGHUP) handler so that cleanup runs as for Ctrl-C."""

    def __init__(self, signum: int = signal.SIGTERM):
        super().__init__(signum)
        self.signum = signum

    @property
    def status(self) -> int:
        """128 + the signal's number: 143 for SIGTERM, 129 for SIGHUP."""
        return 128 + self.signum


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, status 2, like every other user error
        self.exit(2, f"motionfx: error: {one_line(message)} (see '{self.prog} --help')\n")


#: Exit status when stdout cannot be written (full, closed, an I/O error): sysexits' EX_IOERR.
EXIT_IOERR = 74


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
    # SIGHUP (a closed terminal, a logout) cleans up as SIGTERM does: it left the staged
    # temporaries and new folders behind.
    _NAMES = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGALRM)
    _active: _Signals | None = None
    _audit_installed = False

    def __init__(self):
        self.pending: int | None = None
        self.raised = 0  # signals turned into exceptions
        self.last: int | None = None  # the last signal turned into an exception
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
            event != "os.rename"
            or self is None
            or threading.current_thread() is not threading.main_thread()
        ):
            return
        if self.pending is not None:
            self._deliver(sys._getframe(1))
        elif self.last is not None and sys.exc_info()[1] is None:
            # The signal's exception was raised, and a library swallowed it (a 900x900 GIF
            # encoding on after Ctrl-C, then committed, then "interrupted"): an interrupted
            # run commits nothing, so the rename that would is where it surfaces again.
            raise KeyboardInterrupt if self.last == signal.SIGINT else _Terminated(self.last)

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
        self.last = signum or signal.SIGTERM
        raise KeyboardInterrupt if signum == signal.SIGINT else _Terminated(signum or 15)


def _has_fd(stream) -> bool:
    try:
        stream.fileno()
        return True
    except (OSError, ValueError, AttributeError):
        return False


#: engine.threads.ENV_VAR, named here so that a command without --threads need not import it
#: (test_cli_conventions checks the two agree).
THREADS_VAR = "MOTIONFX_THREADS"


def _set_threads(count: int | None) -> None:
    """--threads, else MOTIONFX_THREADS (a malformed value is a one-line error), else the
    default, which needs no setting (nor engine.threads, with its thread pool's imports)."""
    if count is None and not os.environ.get(THREADS_VAR, "").strip():
        return
    from ..engine import threads

    if count is not None or os.environ.get(threads.ENV_VAR, "").strip():
        try:
            threads.set_threads(count)
        except ValueError:
            raise MotionfxError(
                f"--threads: {count} is out of range (0 to {threads.MAX_THREADS}; 0: one per CPU)"
            ) from None


def _detail_preset(preset, args) -> None:
    _log.debug(
        f"{preset.name}: preset {preset.path}; input {args.input or preset.sample}; "
        f"method {getattr(args, 'method', None) or preset.method}"
    )
