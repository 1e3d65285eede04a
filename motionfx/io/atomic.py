"""Atomic outputs: stage beside the target, check, then rename; clean up after any failure.

Every output is written under a hidden temporary name in the target's own folder (so the final
rename is atomic) and renamed onto the target only when it is complete and checked. An
exception, ``KeyboardInterrupt`` or an abort removes the temporary output and leaves an
existing target untouched.

Temporary names are ``.<target name>.motionfx-<host>-<pid>-<random>.tmp[.ext]`` (a target
name of more than :data:`NAME_BYTES` bytes is cut and given a hash of itself, so that the
temporary name fits the filesystem's 255 bytes wherever the target's does): a later run
that writes the same target recognises a leftover of a run that was killed (SIGKILL, power
loss) by the marker, and removes it when it is old (:data:`STALE_SECONDS`) and its process is
gone from this host (:func:`clear_stale`); nothing else is ever touched.

Paths: an output path that is a symbolic link is followed (the link stays, the file or folder
it points to is replaced), as FFmpeg and most tools do; an output that exists and is neither a
regular file nor a directory (a device, a FIFO, a socket) is refused, as is an output that is
the input itself.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import signal
import socket
import stat
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from ..errors import OutputError
from .native import reason

#: A leftover temporary output is removed by a later run once it is this old and its process
#: has gone (a live render rewrites its temporary output continually).
STALE_SECONDS = 60.0

_HOST = re.sub(r"[^A-Za-z0-9]", "", socket.gethostname())[:24] or "host"
_MARK = "motionfx"


#: A target name longer than this (bytes) is cut in temporary names: the rest of a temporary
#: name (marker, host, pid, random parts, suffix) takes at most 80 bytes of the usual 255.
NAME_BYTES = 120


def _name_part(name: str) -> str:
    """``name``, or for a long one its first bytes (whole characters) and 12 hex digits of
    its SHA-256: unique per target, and short enough for a temporary name."""
    raw = os.fsencode(name)
    if len(raw) <= NAME_BYTES:
        return name
    import hashlib

    head = raw[: NAME_BYTES - 16].decode("utf-8", "ignore") if _utf8(raw) else name[:40]
    return f"{head}~{hashlib.sha256(raw).hexdigest()[:12]}"


def _utf8(raw: bytes) -> bool:
    try:
        raw.decode("utf-8")
    except UnicodeDecodeError:
        return False
    return True


def _stale_pattern(name: str) -> re.Pattern[str]:
    # temp_prefix, then mkstemp's random part, then the suffix (tmp[.ext], probe or old)
    return re.compile(
        re.escape(f".{_name_part(name)}.{_MARK}-") + r"(?P<host>[A-Za-z0-9]*)-(?P<pid>\d+)-"
        r"[0-9a-f]+\.[A-Za-z0-9_]*(tmp|probe|old)(\.[A-Za-z0-9]+)?"
    )


def temp_prefix(target: Path) -> str:
    """The start of a temporary name for ``target``: recognisable by :func:`clear_stale`."""
    return f".{_name_part(target.name)}.{_MARK}-{_HOST}-{os.getpid()}-{secrets.token_hex(4)}."


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP back during a few renames that must not be separated.

    Signals that arrive meanwhile are recorded and raised again when the block ends, so their
    own handlers run then. (Deferred at the Python level: blocking them with pthread_sigmask
    would not hold them back from worker threads.)
    """
    if threading.current_thread() is not threading.main_thread():
        yield  # only the main thread can set handlers, and only it runs them
        return
    pending: list[int] = []
    names = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
    previous = {signum: signal.signal(signum, lambda n, _: pending.append(n)) for signum in names}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            if handler is not None:  # None: installed outside Python, cannot be restored
                signal.signal(signum, handler)
        for held in pending:
            signal.raise_signal(held)


def umask() -> int:
    """The process umask, for giving committed outputs the usual permissions."""
    with contextlib.suppress(OSError, ValueError):  # Linux exposes it without changing it
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    mask = os.umask(0o022)  # elsewhere it can only be read by setting it; restore at once
    os.umask(mask)
    return mask


def fsync(path: str | os.PathLike) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def output_stat(path: Path, shown: Path | None = None) -> os.stat_result | None:
    """``os.stat(path)`` (links followed), or None if nothing is there; a path the system
    refuses to look up (name too long, symlink loop, NUL byte, ...) is an OutputError."""
    shown = path if shown is None else shown
    try:
        return os.stat(path)
    except (FileNotFoundError, NotADirectoryError):  # a file as a parent: mkdir says so
        return None
    except OSError as err:
        raise OutputError(f"{shown}: unusable output path: {reason(err)}") from None
    except ValueError as err:
        raise OutputError(f"{shown!r}: unusable output path: {err}") from None


def resolve_output(path: str | os.PathLike) -> Path:
    """The absolute path an output is really written at: a symbolic link is followed (a
    dangling link to its target), so that the link stays and what it points to is replaced."""
    target = Path(os.path.abspath(path))
    with contextlib.suppress(OSError, ValueError):
        if os.path.islink(target):
            return Path(os.path.realpath(target))
    return target


def check_not_special(st: os.stat_result | None, shown: Path) -> None:
    """Refuse an existing output that is neither a regular file nor a directory: replacing a
    device, a FIFO or a socket by a rename would destroy it, and writing into it is no file."""
    if st is not None and not (stat.S_ISREG(st.st_mode) or stat.S_ISDIR(st.st_mode)):
        raise OutputError(
            f"{shown}: is not a regular file (a device, FIFO or socket); "
            "give the path of a file to create or replace"
        )


def check_not_input(output: str | os.PathLike, inputs: list[str | os.PathLike]) -> None:
    """OutputError if ``output`` is one of ``inputs`` (also through links or another name):
    the result would overwrite the file it is computed from."""
    try:
        out = os.stat(output)
    except (OSError, ValueError):
        return
    for source in inputs:
        try:
            st = os.stat(source)
        except (OSError, ValueError):
            continue
        if (st.st_dev, st.st_ino) == (out.st_dev, out.st_ino):
            raise OutputError(f"{output}: is also the input ({source}); give another output path")


def nearest_folder(folder: Path, what: Path) -> tuple[Path, list[Path]]:
    """The nearest existing ancestor of ``folder`` (itself included), where files get
    created, and the missing folders below it, innermost first. OutputError if that ancestor
    is a file (mkdir would only say "file exists")."""
    missing = []
    probe = folder
    while (st := output_stat(probe, what)) is None and probe != probe.parent:
        missing.append(probe)
        probe = probe.parent
    if st is not None and not stat.S_ISDIR(st.st_mode):
        raise OutputError(
            f"{what}: cannot create the output directory {folder}: {probe} is a file, "
            "not a directory"
        )
    return probe, missing


def make_parents(folder: Path, what: Path) -> list[Path]:
    """Create ``folder`` and any missing ancestors; return those created, outermost first."""
    _, missing = nearest_folder(folder, what)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(
            f"{what}: cannot create the output directory {folder}: {reason(err)}"
        ) from None
    return missing[::-1]


def remove_dirs(created: list[Path]) -> None:
    """Remove directories this package created, innermost first, if they are still empty."""
    for folder in reversed(created):
        with contextlib.suppress(OSError):
            folder.rmdir()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True  # someone else's process, or cannot tell: leave it alone
    return True


def clear_stale(target: Path, *, now: float | None = None) -> list[str]:
    """Remove leftovers of killed runs that wrote ``target``: temporary outputs named by
    :func:`temp_prefix` for this target, from this host, whose process is gone and which have
    not changed for :data:`STALE_SECONDS`. Returns the names removed."""
    pattern = _stale_pattern(target.name)
    now = time.time() if now is None else now
    removed: list[str] = []
    try:
        entries = list(os.scandir(target.parent))
    except OSError:
        return removed
    for entry in entries:
        m = pattern.fullmatch(entry.name)
        if m is None or m["host"] != _HOST or int(m["pid"]) == os.getpid() or _alive(int(m["pid"])):
            continue
        try:
            st = entry.stat(follow_symlinks=False)
            if now - st.st_mtime < STALE_SECONDS:
                continue
            if stat.S_ISDIR(st.st_mode):
                # its regular files only: a replaced frame folder moved aside (``...old``)
                # keeps a sub-folder a user had put there, and it is not ours to delete
                remove_files_and_dir(entry.path)
                if os.path.lexists(entry.path):
                    continue
            else:
                os.unlink(entry.path)
        except OSError:
            continue
        removed.append(entry.name)
    return removed


def check_file_output(path: str | os.PathLike, *, overwrite: bool = True) -> Path:
    """The checks :func:`write_file` makes on its destination, without writing anything: not
    a directory or a special file, not an existing target with ``overwrite=False``, no file
    where a parent folder should be, and a folder where a file can be created (probed with a
    temporary file, removed at once; missing parents are not created).

    Raises
    ------
    OutputError
        For each of these, naming ``path``.
    """
    path = Path(path)
    st = output_stat(path, path)
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{path}: is a directory; give a file name")
    check_not_special(st, path)
    if st is not None and not overwrite:
        raise OutputError(f"{path}: already exists and overwrite is off (no-clobber)")
    folder, _ = nearest_folder(resolve_output(path).parent, path)
    try:
        fd, probe = tempfile.mkstemp(prefix=temp_prefix(path), suffix="probe", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise OutputError(f"{path}: cannot write in {folder}: {reason(err)}") from None
    return path


def write_file(path: str | os.PathLike, data: bytes, *, overwrite: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically: a temporary file beside it (same folder), flushed
    to disk, given the usual permissions, then renamed onto ``path``. Missing parent folders
    are created, and removed again if the write fails.

    Raises
    ------
    OutputError
        If the destination fails :func:`check_file_output` or the write fails.
    """
    path = Path(path)
    check_file_output(path, overwrite=overwrite)
    target = resolve_output(path)
    created = make_parents(target.parent, path)
    clear_stale(target)
    tmp = None
    try:
        try:
            fd, tmp = tempfile.mkstemp(prefix=temp_prefix(target), suffix="tmp", dir=target.parent)
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.chmod(tmp, 0o666 & ~umask())
            os.replace(tmp, target)
        except OSError as err:
            raise OutputError(f"{path}: cannot write the file: {reason(err)}") from None
    except BaseException:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        remove_dirs(created)
        raise
    return path


class Staging:
    """The temporary output of one writer and how to discard it; knows nothing of the writer,
    so that a finalizer can clean up after an abandoned writer."""

    def __init__(self) -> None:
        self.file: str | None = None  # a temporary file
        self.folder: str | None = None  # a temporary directory
        self.created: list[Path] = []  # parent directories made at open
        self.release: Callable[[], None] | None = None

    def discard(self) -> None:
        if self.release is not None:
            with contextlib.suppress(Exception):
                self.release()
            self.release = None
        if self.file is not None:
            with contextlib.suppress(OSError):
                os.unlink(self.file)
            self.file = None
        if self.folder is not None:
            remove_files_and_dir(self.folder)  # what a writer staged: regular files
            self.folder = None
        remove_dirs(self.created)
        self.created = []


def commit_file(tmp: str, target: Path, shown: Path, overwrite: bool) -> None:
    """Give the finished temporary file the usual permissions, flush it and rename it onto
    ``target``."""
    if not overwrite and target.exists():
        raise OutputError(f"{shown}: appeared while writing and overwrite is off (no-clobber)")
    try:
        os.chmod(tmp, 0o666 & ~umask())  # mkstemp made it private
        fsync(tmp)
        os.replace(tmp, target)
    except OSError as err:
        raise OutputError(f"{shown}: cannot replace the target: {reason(err)}") from None


def swap_directory(
    folder: str, target: Path, shown: Path, check: Callable[[], None] | None = None
) -> None:
    """Put the finished directory ``folder`` in place of ``target`` (signals held between the
    renames). There is no atomic swap of two directories in the standard library: the old one
    is moved aside, the new one in, then the old deleted (restored if the move fails)."""
    try:
        os.chmod(folder, 0o777 & ~umask())  # mkdtemp made it private
    except OSError as err:
        raise OutputError(
            f"{shown}: cannot set the frame directory's permissions: {reason(err)}"
        ) from None
    with signals_held():
        if not target.exists():
            try:
                os.replace(folder, target)
            except OSError as err:
                raise OutputError(
                    f"{shown}: cannot create the frame directory: {reason(err)}"
                ) from None
            return
        if check is not None:
            check()
        try:
            old = tempfile.mkdtemp(prefix=temp_prefix(target), suffix="old", dir=target.parent)
        except OSError as err:
            raise OutputError(
                f"{shown}: cannot replace the frame directory: {reason(err)}"
            ) from None
        try:
            os.replace(target, old)
            try:
                os.replace(folder, target)
            except BaseException:
                os.replace(old, target)
                raise
        except BaseException as err:  # an OSError, or a signal surfacing at a rename
            with contextlib.suppress(OSError):
                os.rmdir(old)  # the empty placeholder, if the old frames are back in place
            if not isinstance(err, OSError):
                raise
            raise OutputError(
                f"{shown}: cannot replace the frame directory: {reason(err)}"
            ) from None
        remove_files_and_dir(old)


def remove_files_and_dir(folder: str) -> None:
    """Delete the regular files directly in ``folder`` (what a frame writer wrote: checked by
    type, not by name), then the folder if it is then empty. A sub-folder, link or device that
    appeared there is not ours: it and the folder are left (a whole-tree delete of a replaced
    frame folder took a user's ``frame_00099.png/notes.txt`` with it)."""
    with contextlib.suppress(OSError):
        for entry in os.scandir(os.fspath(folder)):
            if entry.is_file(follow_symlinks=False):
                with contextlib.suppress(OSError):
                    os.unlink(entry.path)
    with contextlib.suppress(OSError):
        os.rmdir(folder)
