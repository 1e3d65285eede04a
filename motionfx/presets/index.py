"""What ``motionfx presets`` lists of each preset file, validated once and then kept.

:func:`describe` loads and validates each file it is given, as ``motionfx render`` would, and
returns its description, sample and frame count, or the one-line error that kept it out. A
valid file's result is kept in a small JSON index in the user's cache folder
(``$XDG_CACHE_HOME/motionfx``, else ``~/.cache/motionfx``), keyed as Python keys its bytecode:
by the size and modification time (ns) of every file the validation read — the preset, its
sample (a file or a folder of frames), its mask images — and by motionfx's version with the
size and time of the loader's own source files. A listing whose files are all unchanged then
needs neither the YAML parser nor the loader: `motionfx presets` took 0.6–0.7 s validating
the 20 bundled presets, most of it imports (``benchmarks/bench_e2e.py`` times it).

A file that fails is validated again every time (what it lacks may appear: its sample, a
mask), so its error is always current. The index is advisory: one that cannot be read, is
larger than :data:`MAX_INDEX_BYTES` or is not what this module writes is ignored and rewritten;
one that cannot be written (a read-only home, no space) costs only the time. It is written to
a temporary file beside it and renamed, so a reader never sees half of it.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import __version__
from ..errors import MotionfxError

if TYPE_CHECKING:
    from .model import Preset

#: The index file is ignored beyond this size (a listing of a thousand presets takes ~0.5 MB).
MAX_INDEX_BYTES = 4 * 1024 * 1024
#: At most this many files are kept (the oldest-listed are dropped first).
MAX_ENTRIES = 2000
#: The layout of the index; another one is ignored.
FORMAT = 1

_HERE = Path(__file__).resolve().parent
# the source files whose change can change what a preset validates to
_CODE = (_HERE, _HERE.parent / "engine", _HERE.parent / "errors.py")


def index_path() -> Path:
    """The index file: ``motionfx/presets-index.json`` in the user's cache folder."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "motionfx" / "presets-index.json"


def _stamp(path: Path) -> list[Any]:
    """[path, size, mtime_ns] of a file or folder; [path] when it cannot be looked at."""
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return [str(path)]
    return [str(path), st.st_size, st.st_mtime_ns]


def _code_stamp() -> list[Any]:
    stamps: list[Any] = [__version__]
    for place in _CODE:
        if place.is_dir():
            stamps += [_stamp(p)[1:] for p in sorted(place.glob("*.py"))]
        else:
            stamps.append(_stamp(place)[1:])
    return stamps


def _read(path: Path, code: list[Any]) -> dict[str, Any]:
    """The index's entries, or none if it is missing, too large, malformed or stale."""
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_INDEX_BYTES + 1)
        if len(data) > MAX_INDEX_BYTES:
            return {}
        index = json.loads(data)
    except (OSError, ValueError, RecursionError):  # RecursionError: nesting beyond the stack
        return {}
    if (
        not isinstance(index, dict)
        or index.get("format") != FORMAT
        or index.get("code") != code
        or not isinstance(index.get("entries"), dict)
    ):
        return {}
    return index["entries"]


def _write(path: Path, code: list[Any], entries: dict[str, Any]) -> None:
    import tempfile

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".presets-index-", dir=path.parent)
        try:
            with os.fdopen(fd, "w") as f:
                json.dump({"format": FORMAT, "code": code, "entries": entries}, f)
            os.replace(tmp, path)
        except BaseException:
            os.unlink(tmp)
            raise
    except OSError:  # an unwritable cache folder: the next listing validates again
        pass


def _depends(preset: Preset, path: Path) -> list[Path]:
    """The files validating ``preset`` read: the file, its sample, its mask images."""
    regions = [layer.region for layer in preset.layers]
    return [path, preset.sample] + [r.path for r in regions if r is not None and r.path]


def _current(entry: Any) -> bool:
    """Whether an index entry is well formed and none of its files changed."""
    if not isinstance(entry, dict):
        return False
    row, files = entry.get("row"), entry.get("files")
    return (
        isinstance(row, dict)
        and set(row) == {"description", "sample", "frames"}
        and isinstance(row["description"], str)
        and isinstance(row["sample"], str)
        and type(row["frames"]) is int
        and isinstance(files, list)
        and len(files) > 0
        and all(
            isinstance(f, list) and f and isinstance(f[0], str) and f == _stamp(Path(f[0]))
            for f in files
        )
    )


def describe(paths: list[Path]) -> list[dict[str, Any]]:
    """For each preset file, ``{"description", "sample", "frames"}`` or ``{"error"}``.

    The files are validated as :func:`motionfx.presets.load_preset` does (sample checked);
    a result is taken from the index instead when none of the files it depends on, and none
    of the loader's sources, changed since it was kept (module docstring).

    Examples
    --------
    >>> from motionfx.presets import PRESETS_DIR
    >>> from motionfx.presets.index import describe
    >>> row = describe([PRESETS_DIR / "zoom-in.yaml"])[0]
    >>> row["frames"], row["description"][:26]
    (16, "Zoom-in of the paper's Fig")
    """
    where = index_path()
    code = _code_stamp()
    old = _read(where, code)
    rows: list[dict[str, Any]] = []
    kept: dict[str, Any] = {}
    for path in paths:
        key = str(path)
        entry = old.get(key)
        if entry is not None and _current(entry):
            rows.append(entry["row"])
            kept[key] = entry
            continue
        from .discovery import load_preset

        try:
            preset = load_preset(path)
        except MotionfxError as exc:
            rows.append({"error": str(exc)})
            continue
        row = {
            "description": preset.description,
            "sample": str(preset.sample),
            "frames": len(preset.schedule()),
        }
        rows.append(row)
        kept[key] = {"files": [_stamp(p) for p in _depends(preset, path)], "row": row}
    if kept != {k: old[k] for k in kept if k in old}:
        for key, entry in old.items():  # the other listings' files, while they exist
            if key not in kept and len(kept) < MAX_ENTRIES and os.path.exists(key):
                kept[key] = entry
        _write(where, code, kept)
    return rows
