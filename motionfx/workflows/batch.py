"""Many inputs, one preset: a batch of renders, one Dask task per input.

:func:`batch_render` expands the inputs (files, folders, glob patterns; bounded by
:data:`MAX_ITEMS`), names one output per input in the output folder, and renders each item with
:func:`motionfx.rendering.render` in a Dask task (:mod:`motionfx.rendering.cluster`), or in this
process when no client is given. Every output is written atomically, as a single render is; a
bad item (unreadable, too large, ...) is reported and the others go on.

Names
    An input ``a/photo.jpg`` gives ``OUTDIR/photo.<ext>`` (``OUTDIR/photo/`` for PNG frames).
    Inputs whose names would collide (the same stem, compared case-insensitively, from
    different folders or with different extensions) are all named
    ``<stem>-<8 hex digits of the SHA-256 of the input's absolute path>``: the name depends
    only on the input, not on the order of the arguments, so a rerun finds it again.

Completion
    After an output is committed, a stamp ``OUTDIR/.motionfx-batch/<output name>.json`` is
    written atomically with what made it: the input's absolute path, size and modification
    time (ns), the SHA-256 of the preset file, the options (format, method, size, fps,
    encoding), and the output's own size and SHA-256 (:func:`output_digest`). Before an item
    renders, the stamp's place is checked to be writable (an item whose stamp cannot be
    written fails without replacing its output). A rerun skips an item whose stamp matches
    exactly and whose output still has the recorded size and hash; any
    change (the input edited or touched, the preset edited, another option) renders it again,
    and ``force`` renders everything again. A stamp, rather than comparing modification times,
    because an output newer than its input says nothing about the preset's content or the
    options it was made with. An item killed between its commit and its stamp is rendered
    again (the same bytes: rendering is deterministic), never half-skipped.
"""

from __future__ import annotations

import fnmatch
import glob
import hashlib
import json
import logging
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import MotionfxError, OutputError
from ..io import DEFAULT_MAX_PIXELS, VIDEO_EXTENSIONS, check_file_output, write_file
from ..io.formats import IMAGE_EXTENSIONS, output_kind
from ..rendering.api import render
from ..rendering.pipeline import Encoding, as_preset

if TYPE_CHECKING:
    from distributed import Client

    from ..presets import Preset

_log = logging.getLogger("motionfx")

#: The output formats of a batch (``png``: a folder of PNG frames per input).
BATCH_FORMATS = ("mp4", "webm", "gif", "webp", "png")
#: At most this many items in one batch: globs and folders stop expanding past it.
MAX_ITEMS = 10_000
#: The folder of completion stamps inside the output folder.
STAMP_DIR = ".motionfx-batch"
#: The input extensions a folder contributes (images and videos; not recursive).
INPUT_EXTENSIONS = tuple(sorted(set(IMAGE_EXTENSIONS) | set(VIDEO_EXTENSIONS)))

_GLOB_CHARS = set("*?[")
#: A ``**`` pattern looks at no more than this many folder entries (a pattern over ``/``).
MAX_WALK = 1_000_000


def _segment_matches(pattern: str, name: str) -> bool:
    # As glob: a wildcard does not match a leading dot (hidden names) unless the pattern has one
    if name.startswith(".") and not pattern.startswith("."):
        return False
    return fnmatch.fnmatchcase(name, pattern)


def _parts_match(pattern: Sequence[str], parts: Sequence[str]) -> bool:
    """Whether the path ``parts`` match the pattern's segments, ``**`` being any number of
    (non-hidden) segments. Dynamic programming: linear in segments times parts."""
    # reach[j]: pattern[:i] matches parts[:j]
    reach = [True] + [False] * len(parts)
    for seg in pattern:
        if seg == "**":
            new = reach[:]
            for j in range(1, len(parts) + 1):
                new[j] = new[j] or (new[j - 1] and not parts[j - 1].startswith("."))
        else:
            new = [False] + [
                reach[j - 1] and _segment_matches(seg, parts[j - 1])
                for j in range(1, len(parts) + 1)
            ]
        reach = new
    return reach[len(parts)]


def _glob_files(text: str) -> list[str]:
    """The files a glob pattern matches, sorted. ``**`` walks the tree without following
    directory links (a link loop hung ``glob``'s recursion; one link rendered a file 41
    times) and looks at no more than :data:`MAX_WALK` entries; other patterns are
    :func:`glob.glob`'s."""
    if "**" not in text:
        matches = []
        for match in glob.iglob(text):
            matches.append(match)
            if len(matches) > MAX_ITEMS:
                raise _too_many()
        return sorted(m for m in matches if os.path.isfile(m))
    parts = text.split(os.sep)
    fixed = 0
    while fixed < len(parts) - 1 and not (_GLOB_CHARS & set(parts[fixed])):
        fixed += 1
    root = os.sep.join(parts[:fixed]) or ("" if not text.startswith(os.sep) else os.sep)
    pattern = [p for p in parts[fixed:] if p not in ("", ".")]
    found: list[str] = []
    seen = 0
    for folder, dirs, files in os.walk(root or ".", followlinks=False):
        seen += len(dirs) + len(files)
        if seen > MAX_WALK:
            raise MotionfxError(
                f"{text}: the pattern looks at more than {MAX_WALK} files and folders; narrow it"
            )
        dirs[:] = sorted(
            d for d in dirs if not d.startswith(".") or any(p.startswith(".") for p in pattern)
        )
        relative = os.path.relpath(folder, root or ".")
        prefix = [] if relative == "." else relative.split(os.sep)
        for name in files:
            if _parts_match(pattern, [*prefix, name]):
                path = os.path.join(folder, name) if root else os.path.join(*prefix, name)
                if os.path.isfile(path):
                    found.append(path)
                    if len(found) > MAX_ITEMS:
                        raise _too_many()
    return sorted(found)


@dataclass(frozen=True)
class BatchItem:
    """One input of a batch and where its output goes; ``error`` is set when the argument
    gave no usable input (a pattern matching nothing, a missing file)."""

    input: Path
    output: Path
    error: str | None = None


@dataclass
class ItemResult:
    """What happened to one item: ``status`` is ``rendered``, ``skipped`` or ``failed``."""

    input: str
    output: str
    status: str
    seconds: float = 0.0
    frames: int = 0
    error: str | None = None

    def line(self) -> str:
        """One line naming the item and, if it failed, why (without naming it twice)."""
        if self.error is None:
            return f"{self.input}: {self.status} -> {self.output}"
        if self.error.startswith(self.input):
            return self.error
        return f"{self.input}: {self.error}"


@dataclass
class BatchSummary:
    """The outcome of a batch: one :class:`ItemResult` per item, in input order.

    Examples
    --------
    >>> summary = BatchSummary([ItemResult("a.png", "out/a.mp4", "rendered", 1.5, 16),
    ...                         ItemResult("b.png", "out/b.mp4", "failed", error="b.png: bad")])
    >>> summary.count("rendered"), [item.input for item in summary.failed]
    (1, ['b.png'])
    >>> summary.to_json()["failed"]
    1
    """

    items: list[ItemResult] = field(default_factory=list)
    seconds: float = 0.0

    def count(self, status: str) -> int:
        return sum(1 for item in self.items if item.status == status)

    @property
    def failed(self) -> list[ItemResult]:
        return [item for item in self.items if item.status == "failed"]

    def to_json(self) -> dict[str, Any]:
        return {
            "rendered": self.count("rendered"),
            "skipped": self.count("skipped"),
            "failed": self.count("failed"),
            "seconds": self.seconds,
            "items": [asdict(item) for item in self.items],
        }

    def __str__(self) -> str:
        text = (
            f"{len(self.items)} items: {self.count('rendered')} rendered, "
            f"{self.count('skipped')} skipped (complete), {self.count('failed')} failed "
            f"in {self.seconds:.2f} s"
        )
        if self.failed:
            text += " (failed: " + ", ".join(item.input for item in self.failed) + ")"
        return text


def _too_many() -> MotionfxError:
    return MotionfxError(
        f"more than {MAX_ITEMS} inputs in one batch; split it into several (MAX_ITEMS)"
    )


def expand_inputs(
    inputs: Iterable[str | os.PathLike], exclude: str | os.PathLike | None = None
) -> list[tuple[Path, str | None]]:
    """The input files named by ``inputs``: files as given, folders as their image and video
    files (:data:`INPUT_EXTENSIONS`, not recursive, hidden files left out, sorted), glob
    patterns (``*``, ``?``, ``[...]``, ``**``) as their matching files, sorted. The same file
    named twice counts once. An argument that names nothing gives ``(path, reason)``. Files
    that a folder or a pattern finds under ``exclude`` (the output folder: earlier outputs)
    are left out.

    Raises
    ------
    MotionfxError
        If there are no inputs, or more than :data:`MAX_ITEMS`.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as d:
    ...     for name in ("b.png", "a.jpg", "notes.txt"):
    ...         _ = (Path(d) / name).write_bytes(b"x")
    ...     [(p.name, err) for p, err in expand_inputs([d, Path(d) / "c*.png"])]
    [('a.jpg', None), ('b.png', None), ('c*.png', 'no file matches this pattern')]
    """
    found: list[tuple[Path, str | None]] = []
    seen: set[str] = set()

    skip = None if exclude is None else os.path.join(os.path.realpath(exclude), "")

    def add(path: Path, error: str | None = None, found_by_pattern: bool = False) -> None:
        key = os.path.realpath(path)  # one file by two names (links) is one item
        if error is None and key in seen:
            return
        if found_by_pattern and skip is not None and os.path.realpath(path).startswith(skip):
            return
        seen.add(key)
        found.append((path, error))
        if len(found) > MAX_ITEMS:
            raise _too_many()

    names = [os.fspath(arg) for arg in inputs]
    if not names:
        raise MotionfxError("no inputs given: name files, folders or glob patterns")
    for text in names:
        path = Path(text)
        if path.is_dir():
            try:
                entries = sorted(os.scandir(path), key=lambda e: e.name)
            except OSError as err:
                add(path, f"cannot list the folder: {err.strerror or err}")
                continue
            for entry in entries:
                if (
                    not entry.name.startswith(".")
                    and Path(entry.name).suffix.lower() in INPUT_EXTENSIONS
                    and entry.is_file()
                ):
                    add(path / entry.name, found_by_pattern=True)
        elif _GLOB_CHARS & set(text) and not path.exists():
            files = _glob_files(text)
            if not files:
                add(path, "no file matches this pattern")
            for match in files:
                add(Path(match), found_by_pattern=True)
        else:
            add(path)  # missing or unreadable: render says why, as one item's failure
    return found


def _digest(path: Path) -> str:
    return hashlib.sha256(os.fsencode(os.path.abspath(path))).hexdigest()[:8]


#: A derived name (before its extension) is cut to this many bytes and given the input's
#: hash: the output's name, its stamp's (``<name>.<ext>.json``) and their temporary names
#: must fit the filesystem's 255 bytes (a 206-character stem failed on its stamp every run).
MAX_NAME_BYTES = 200


def _safe_stem(stem: str, folder: bool) -> tuple[str, bool]:
    """``stem`` as one safe path component, and whether it had to be changed beyond its dots
    (the name then gets the input's hash, so that it stays unique and stable).

    A folder's name (PNG frames, a dataset's image folder) has no dot: ``clip.mp4`` would be
    an MP4 file to the writer and ``photo.v2`` an unknown extension, and ``manifest.jsonl``
    would displace a dataset's manifest. Leading dots (``.``, ``..``, hidden names) are
    dropped, characters that cannot be printed (a newline in a file name) become ``_``."""
    name = stem.replace(".", "_") if folder else stem
    changed = False
    if name.startswith("."):
        name, changed = name.lstrip("."), True
    printable = "".join(c if c.isprintable() and c != "/" else "_" for c in name)
    if printable != name:
        name, changed = printable, True
    raw = os.fsencode(name)
    if len(raw) > MAX_NAME_BYTES:
        name = raw[:MAX_NAME_BYTES].decode("utf-8", "ignore")
        changed = True
    return name or "input", changed or not name


def output_names(inputs: Sequence[Path], folders: bool = False) -> list[str]:
    """One output base name per input: its stem made one safe path component
    (:func:`_safe_stem`; ``folders``: the names are folders, without dots), with
    ``-<hash of its absolute path>`` when the stem had to be changed, or when it collides
    with another's (case-insensitively) or with the stamp folder's name.

    Examples
    --------
    >>> names = output_names([Path("a/x.png"), Path("b/x.jpg"), Path("y.png")])
    >>> [len(n) for n in names[:2]], names[0] != names[1], names[2]
    ([10, 10], True, 'y')
    >>> output_names([Path("clip.mp4.png")], folders=True), output_names([Path("...png")])[0][:3]
    (['clip_mp4'], 'inp')
    """
    safe = [_safe_stem(path.stem or path.name, folders) for path in inputs]
    counts: dict[str, int] = {}
    for stem, _ in safe:
        counts[stem.casefold()] = counts.get(stem.casefold(), 0) + 1
    return [
        f"{stem}-{_digest(path)}"
        if changed or counts[stem.casefold()] > 1 or stem.casefold() == STAMP_DIR
        else stem
        for (stem, changed), path in zip(safe, inputs)
    ]


def output_path(outdir: Path, name: str, fmt: str) -> Path:
    """``outdir/name.fmt``, or the folder ``outdir/name`` for PNG frames."""
    return outdir / name if fmt == "png" else outdir / f"{name}.{fmt}"


def check_derived(outdir: Path, path: Path, fmt: str | None) -> str | None:
    """Why the derived output ``path`` is not one path component inside ``outdir`` with the
    format ``fmt`` (None: a folder), checked after resolution (an existing link there that
    points elsewhere); None if it is."""
    name = path.name
    if path.parent != outdir or name in ("", ".", "..") or os.sep in name:
        return f"the output name {name!r} is not one name inside {outdir}"
    root = os.path.realpath(outdir)
    if os.path.dirname(os.path.realpath(path)) != root:
        return f"{path}: resolves outside the output folder {outdir} (a link?); remove it"
    try:
        kind = output_kind(path) if fmt is not None else None
    except MotionfxError as exc:
        return str(exc)
    if fmt is not None and kind != fmt:
        return f"{path}: would be written as {kind}, not {fmt}"
    return None


def plan_batch(
    inputs: Iterable[str | os.PathLike], outdir: str | os.PathLike, fmt: str = "mp4"
) -> list[BatchItem]:
    """The items of a batch: each input file and its output path (see the module's notes).

    Raises
    ------
    MotionfxError
        For an unknown format, no inputs, or more than :data:`MAX_ITEMS`.

    Examples
    --------
    >>> [(i.input.name, i.output.name) for i in plan_batch(["a.png", "b.jpg"], "out", "gif")]
    [('a.png', 'a.gif'), ('b.jpg', 'b.gif')]
    """
    if fmt not in BATCH_FORMATS:
        raise OutputError(f"format {fmt!r} is not one of {', '.join(BATCH_FORMATS)}")
    expanded = expand_inputs(inputs, exclude=outdir)
    names = output_names([path for path, _ in expanded], folders=fmt == "png")
    folder = Path(outdir)
    items = []
    for (path, error), name in zip(expanded, names):
        output = output_path(folder, name, fmt)
        items.append(BatchItem(path, output, error or check_derived(folder, output, fmt)))
    return items


def preset_digest(preset: Preset) -> str:
    """SHA-256 of the preset file's bytes: a changed preset invalidates the stamps. A preset
    that is not a regular file (a FIFO, ``/dev/stdin``: read once already) is hashed from
    what was read, pickled."""
    import pickle
    import stat

    try:
        regular = stat.S_ISREG(os.stat(preset.path).st_mode)
    except OSError:
        regular = False
    if regular:
        return hashlib.sha256(preset.path.read_bytes()).hexdigest()
    return hashlib.sha256(pickle.dumps(preset, protocol=4)).hexdigest()


def stamp_path(output: Path) -> Path:
    """Where the completion stamp of ``output`` lives."""
    return output.parent / STAMP_DIR / f"{output.name}.json"


def item_stamp(input: Path, preset_hash: str, options: dict[str, Any]) -> dict[str, Any] | None:
    """What an output made from ``input`` now must be stamped with; None if the input cannot
    be stat'ed (it will fail and say why)."""
    try:
        st = os.stat(input)
    except OSError:
        return None
    return {
        "input": os.path.abspath(input),
        "size": st.st_size,
        "mtime_ns": st.st_mtime_ns,
        "preset_sha256": preset_hash,
        "options": options,
    }


def output_digest(path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The size and SHA-256 of an output as it is now: a file's bytes, or for a folder (PNG
    frames, a dataset item) its regular files' names and bytes in name order; None if there
    is nothing (or something unreadable) there. A stamp records it, and a rerun skips an item
    only if its output still has it."""
    import stat

    digest = hashlib.sha256()
    size = 0
    path = os.fspath(path)

    def add(file: str) -> None:
        nonlocal size
        with open(file, "rb") as f:
            while chunk := f.read(1 << 20):
                size += len(chunk)
                digest.update(chunk)

    try:
        st = os.stat(path)
        if stat.S_ISREG(st.st_mode):
            add(path)
        elif stat.S_ISDIR(st.st_mode):
            for entry in sorted(os.scandir(path), key=lambda e: e.name):
                digest.update(os.fsencode(entry.name) + b"\0")
                if entry.is_file(follow_symlinks=False):
                    add(entry.path)
                else:
                    digest.update(b"<not a file>\0")
        else:
            return None
    except OSError:
        return None
    return {"size": size, "sha256": digest.hexdigest()}


def read_stamp(output: Path) -> dict[str, Any] | None:
    """The stamp saved for ``output``, or None (missing, unreadable, not a JSON object)."""
    try:
        saved = json.loads(stamp_path(output).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return saved if isinstance(saved, dict) else None


def is_complete(output: Path, stamp: dict[str, Any] | None) -> bool:
    """Whether ``output`` exists, its stamp records exactly ``stamp``, and the output is
    still the one the stamp was written for (its size and SHA-256: a run whose stamp could
    not be written replaced the output, and must not make the old stamp vouch for it)."""
    if stamp is None or not os.path.exists(output):
        return False
    saved = read_stamp(output)
    if saved is None:
        return False
    made = saved.pop("output", None)
    return saved == stamp and made is not None and made == output_digest(output)


def _render_options(
    fmt: str, method: str | None, size, fps, encoding: Encoding, max_pixels: int
) -> dict[str, Any]:
    return {
        "format": fmt,
        "method": method,
        "size": list(size) if size else None,
        "fps": fps,
        "codec": encoding.codec,
        "quality": encoding.quality,
        "compression_level": encoding.compression_level,
        "audio": encoding.audio,
        "max_pixels": max_pixels,
    }


def render_item(
    preset_file: Preset | str,
    input: str,
    output: str,
    stamp: dict[str, Any] | None,
    method: str | None = None,
    size: tuple[int, int] | None = None,
    fps: float | None = None,
    encoding: Encoding | None = None,
    max_pixels: int = DEFAULT_MAX_PIXELS,
) -> dict[str, Any]:
    """Render one item (in a Dask worker, or here) and stamp it; never raises a user error:
    returns ``{"frames", "seconds"}`` or ``{"error": one line}``.

    ``preset_file`` is the :class:`~motionfx.presets.Preset` itself (it pickles): the preset
    is read once, by the caller, whatever its file was (a FIFO, ``/dev/stdin``); a path or
    name is loaded here.
    """
    t0 = time.perf_counter()
    try:
        if stamp is not None:  # a stamp that cannot be written fails the item before it runs
            check_file_output(stamp_path(Path(output)))
        summary = render(
            preset_file,
            input,
            output,
            method=method,
            size=size,
            fps=fps,
            encoding=encoding or Encoding(),
            max_pixels=max_pixels,
            quiet=True,
            overwrite=True,
        )
        if stamp is not None:
            made = {**stamp, "output": output_digest(output)}
            write_file(stamp_path(Path(output)), json.dumps(made, sort_keys=True).encode("utf-8"))
    except MotionfxError as exc:
        return {"error": str(exc), "seconds": time.perf_counter() - t0}
    except (ValueError, OSError) as exc:  # a decoder's complaint about a broken file
        return {"error": f"{type(exc).__name__}: {exc}", "seconds": time.perf_counter() - t0}
    return {"frames": summary.frames, "seconds": time.perf_counter() - t0}


def _progress_bar(total: int, quiet: bool, desc: str):
    if quiet or not _is_terminal(sys.stderr):
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="item", desc=desc, leave=False)


def _is_terminal(stream) -> bool:
    try:
        return stream is not None and stream.isatty()
    except (ValueError, OSError):
        return False


def run_items(
    func: Callable[..., dict[str, Any]],
    calls: Sequence[tuple[int, tuple, dict]],
    client: Client | None,
    on_done: Callable[[int, dict[str, Any]], None],
) -> None:
    """Run ``func(*args, **kwargs)`` for each ``(key, args, kwargs)`` of ``calls``, on the
    Dask ``client`` (one task each, results as they complete) or here in order, calling
    ``on_done(key, result)`` for each. A task that raised (a bug, or a worker lost more than
    Dask's retries allow) gives ``{"error": ...}``."""
    if client is None:
        for key, args, kwargs in calls:
            on_done(key, func(*args, **kwargs))
        return
    from distributed import as_completed

    futures = {}
    for key, args, kwargs in calls:
        # pure=False: a rerun after a change must not reuse a cached result of the same call
        futures[client.submit(func, *args, pure=False, **kwargs)] = key
    for future in as_completed(futures, loop=client.loop):
        key = futures[future]
        try:
            result = future.result()
        except Exception as exc:  # noqa: BLE001 - reported per item, the others go on
            result = {"error": f"task failed: {type(exc).__name__}: {exc}"}
        on_done(key, result)


def batch_render(
    preset: Preset | str | Path,
    inputs: Iterable[str | os.PathLike],
    outdir: str | os.PathLike,
    fmt: str = "mp4",
    *,
    client: Client | None = None,
    force: bool = False,
    method: str | None = None,
    size: tuple[int, int] | None = None,
    fps: float | None = None,
    encoding: Encoding | None = None,
    max_pixels: int = DEFAULT_MAX_PIXELS,
    quiet: bool = True,
    on_item: Callable[[ItemResult], None] | None = None,
) -> BatchSummary:
    """Render ``preset`` on every input into ``outdir``, one output per input.

    Parameters
    ----------
    preset : Preset, str or Path
        A preset, a bundled preset's name or a preset file.
    inputs : iterable of str or path
        Image or video files, folders (their image and video files) and glob patterns.
    outdir : str or path
        The output folder (created if missing). Outputs are named after the inputs (see the
        module's notes for collisions).
    fmt : {'mp4', 'webm', 'gif', 'webp', 'png'}
        Output format; ``png`` writes a folder of frames per input.
    client : distributed.Client, optional
        Where the items run (:func:`motionfx.rendering.cluster.open_client`); None: here, one
        by one.
    force : bool
        Render every item, complete or not.
    method, size, fps, encoding, max_pixels
        As for :func:`motionfx.rendering.render`.
    quiet : bool
        No progress bar (it is shown only on a terminal anyway).
    on_item : callable, optional
        Called with each :class:`ItemResult` as it completes (failures too), in completion
        order; the CLI reports failures from it.

    Returns
    -------
    BatchSummary
        One result per item in input order: rendered, skipped (complete) or failed.

    Raises
    ------
    MotionfxError
        For an unknown format, no inputs, too many, or an unusable preset or output folder;
        a bad *item* is not raised but recorded as failed.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from motionfx import batch_render, resolve_preset
    >>> sample = resolve_preset("zoom-in").sample
    >>> with tempfile.TemporaryDirectory() as out:
    ...     first = batch_render("zoom-in", [sample, Path(out) / "missing.png"], out, "gif")
    ...     again = batch_render("zoom-in", [sample], out, "gif")
    >>> [item.status for item in first.items], again.items[0].status
    (['rendered', 'failed'], 'skipped')
    >>> first.items[1].error
    '.../missing.png: no such file'
    """
    t0 = time.perf_counter()
    encoding = encoding or Encoding()
    preset = as_preset(preset)
    items = plan_batch(inputs, outdir, fmt)
    folder = Path(outdir)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{folder}: is not a folder; give the folder the outputs go in")
    preset_hash = preset_digest(preset)
    options = _render_options(fmt, method, size, fps, encoding, max_pixels)
    results: list[ItemResult | None] = [None] * len(items)
    progress = _progress_bar(len(items), quiet, preset.name)

    def done(key: int, result: ItemResult) -> None:
        results[key] = result
        if progress is not None:
            progress.update()
        if on_item is not None:
            if progress is not None and result.status == "failed":
                progress.clear()
            on_item(result)
            if progress is not None and result.status == "failed":
                progress.refresh()

    calls = []
    try:
        for k, item in enumerate(items):
            shown_in, shown_out = os.fspath(item.input), os.fspath(item.output)
            if item.error is not None:
                done(k, ItemResult(shown_in, shown_out, "failed", error=item.error))
                continue
            stamp = item_stamp(item.input, preset_hash, options)
            if not force and is_complete(item.output, stamp):
                done(k, ItemResult(shown_in, shown_out, "skipped"))
                continue
            kwargs = dict(
                method=method,
                size=size,
                fps=fps,
                encoding=encoding,
                max_pixels=max_pixels,
            )
            calls.append((k, (preset, shown_in, shown_out, stamp), kwargs))

        def finished(key: int, result: dict[str, Any]) -> None:
            item = items[key]
            shown_in, shown_out = os.fspath(item.input), os.fspath(item.output)
            error = result.get("error")
            done(
                key,
                ItemResult(
                    shown_in,
                    shown_out,
                    "failed" if error else "rendered",
                    seconds=float(result.get("seconds", 0.0)),
                    frames=int(result.get("frames", 0)),
                    error=error,
                ),
            )

        run_items(render_item, calls, client, finished)
    finally:
        if progress is not None:
            progress.close()
    return BatchSummary([r for r in results if r is not None], time.perf_counter() - t0)
