"""Where presets are found: the bundled folder (:data:`PRESETS_DIR`), the user's
``MOTIONFX_PRESET_PATH``, and a name or path resolved to a loaded preset."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

from ..errors import PresetError

if TYPE_CHECKING:  # the loader is imported where a preset is loaded: listing needs none of it
    from .model import Preset

#: The package's data folder, ``motionfx/data``: the bundled presets and their samples, in the
#: wheel as package data. A real folder (wheels install unpacked): presets name their sample
#: by a path relative to the preset file, and OpenCV reads images from file names. Found
#: beside this package's files (importlib.resources would cost every start 20 ms).
DATA_DIR = Path(__file__).resolve().parent.parent / "data"


#: The bundled presets (their ``sample:`` paths point into :data:`SAMPLES_DIR`).
PRESETS_DIR = DATA_DIR / "presets"


#: The bundled sample images.
SAMPLES_DIR = DATA_DIR / "samples"


#: Environment variable naming the user's preset folders, separated by ``os.pathsep`` (':' on
#: POSIX, ';' on Windows) and searched in order before the bundled presets, as ``PATH`` is.
PRESET_PATH_VAR = "MOTIONFX_PRESET_PATH"


#: The origin :func:`find_presets` gives the bundled presets.
BUNDLED = "bundled"


def list_presets(directory: str | Path | None = None) -> list[Preset]:
    """Load every ``*.yaml`` preset of ``directory`` (default: the bundled ones,
    :data:`PRESETS_DIR`), sorted by name.

    Raises
    ------
    PresetError
        If the directory does not exist or a preset in it is invalid.

    Examples
    --------
    >>> from motionfx import list_presets
    >>> names = [preset.name for preset in list_presets()]   # the bundled presets, sorted
    >>> "zoom-in" in names, names == sorted(names)
    (True, True)
    """
    from .build import load_preset as load_preset_file

    folder = Path(directory) if directory is not None else PRESETS_DIR
    if not folder.is_dir():
        raise PresetError(f"{folder}: no such preset folder")
    return sorted(
        (load_preset_file(p) for p in sorted(folder.glob("*.yaml"))), key=lambda preset: preset.name
    )


def preset_search_path() -> list[tuple[Path, str]]:
    """The folders a preset name is looked up in, in order, each with its origin.

    First the folders of ``MOTIONFX_PRESET_PATH`` (:data:`PRESET_PATH_VAR`) in the order
    given, their origin the folder as written; empty entries are skipped (unlike ``PATH``,
    an empty entry does not mean the current folder). Then the bundled presets, the bundled
    ``extra/`` case (Fig. 8's comparison) and the ``camera/`` moves (ken-burns, dolly-in,
    pan-across), origin :data:`BUNDLED`. Folders that do not exist are kept: they simply hold
    nothing.
    """
    entries = os.environ.get(PRESET_PATH_VAR, "").split(os.pathsep)
    folders = [(Path(entry).expanduser(), entry) for entry in entries if entry]
    return folders + [
        (PRESETS_DIR, BUNDLED),
        (PRESETS_DIR / "extra", BUNDLED),
        (PRESETS_DIR / "camera", BUNDLED),
    ]


class FoundPreset(NamedTuple):
    """A preset file on the search path (:func:`find_presets`), not yet loaded.

    Attributes
    ----------
    name : str
        What :func:`resolve_preset` takes: the file name without ``.yaml``.
    path : Path
        The file.
    origin : str
        :data:`BUNDLED`, or the ``MOTIONFX_PRESET_PATH`` entry it was found in.
    shadowed_by : Path or None
        The file of the same name, earlier on the path, that the name resolves to instead.
    """

    name: str
    path: Path
    origin: str
    shadowed_by: Path | None = None


def _files(folder: Path) -> list[Path]:
    """The ``*.yaml`` files of ``folder``, sorted; none for a missing or unreadable folder
    (a stale ``MOTIONFX_PRESET_PATH`` entry is not an error, as with ``PATH``)."""
    try:
        return sorted(p for p in folder.glob("*.yaml") if p.is_file())
    except OSError:
        return []


def find_presets() -> list[FoundPreset]:
    """Every preset file a name can reach, sorted by name, then in search order.

    A name found in several folders is listed once per folder; all but the first carry
    ``shadowed_by``, the file :func:`resolve_preset` picks for that name.
    """
    found: list[FoundPreset] = []
    first: dict[str, Path] = {}
    for folder, origin in preset_search_path():
        for path in _files(folder):
            found.append(FoundPreset(path.stem, path, origin, first.get(path.stem)))
            first.setdefault(path.stem, path)
    # sorted() is stable: the same name keeps its search order
    return sorted(found, key=lambda entry: entry.name)


def load_preset(preset: Preset | Mapping | str | Path, *, check_sample: bool = True) -> Preset:
    """Load and validate a preset: a file, a name found on the preset path (``zoom-in``), a
    plain dict (validated as a file is, errors naming the key), or a :class:`Preset` (as is).

    The same as :func:`resolve_preset`; see it for how a name is told from a path, and
    :func:`motionfx.presets.build.load_preset` for what is checked.

    Examples
    --------
    >>> from motionfx import load_preset
    >>> load_preset("zoom-in").name                  # a bundled preset, by name
    'zoom-in'
    >>> doc = {"name": "pan", "sample": "none.png", "reference_size": [64, 64], "fps": 12,
    ...        "frames": [{}, {"x": {"u0": -3, "u1": 0}, "tween": 4}]}
    >>> len(load_preset(doc, check_sample=False).schedule())
    6
    >>> load_preset({**doc, "fps": -1}, check_sample=False)
    Traceback (most recent call last):
        ...
    motionfx.errors.PresetError: preset (a dict): field 'fps': ...
    """
    return resolve_preset(preset, check_sample=check_sample)


def resolve_preset(
    name_or_path: Preset | Mapping | str | Path, *, check_sample: bool = True
) -> Preset:
    """Load a preset given a path, or a name (``zoom-in``) looked up on the preset path; a
    dict is built as a file would be (:func:`~motionfx.presets.build.preset_from_dict`), a
    :class:`Preset` returned as it is.

    A :class:`~pathlib.Path`, an existing file, or a string that looks like a path (with a
    folder separator or a ``.yaml``/``.yml`` suffix) is loaded as a file; anything else is
    the name of ``NAME.yaml`` in the first folder of :func:`preset_search_path` that has one:
    the ``MOTIONFX_PRESET_PATH`` folders, then the bundled presets.

    Raises
    ------
    PresetError
        If there is no such file or preset of that name (the message lists the bundled names
        and suggests the closest name found anywhere), or the preset is invalid.

    Examples
    --------
    >>> from motionfx import resolve_preset
    >>> preset = resolve_preset("zoom-in")           # a bundled name, or a path to a .yaml file
    >>> preset.name, preset.reference_size, preset.fps, preset.sample.name
    ('zoom-in', (128, 128), 12.0, 'zoom.png')
    >>> resolve_preset("zom-in")
    Traceback (most recent call last):
        ...
    motionfx.errors.PresetError: zom-in: no such preset file...
    """
    from .build import load_preset as load_preset_file
    from .build import preset_from_dict
    from .model import Preset

    if isinstance(name_or_path, Preset):
        return name_or_path
    if isinstance(name_or_path, Mapping):
        return preset_from_dict(dict(name_or_path), check_sample=check_sample)
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise PresetError(
            f"a preset is a name, a path, a dict or a Preset, not {type(name_or_path).__name__}"
        )
    text = str(name_or_path)
    candidate = Path(text)
    try:
        is_file = candidate.is_file()
    except (OSError, ValueError):  # a name the file system refuses: load_preset says why
        is_file = True
    if (
        isinstance(name_or_path, Path)
        or is_file
        or "/" in text
        or "\\" in text
        or candidate.suffix in (".yaml", ".yml")
    ):
        return load_preset_file(candidate, check_sample=check_sample)
    for folder, _ in preset_search_path():
        path = folder / f"{text}.yaml"
        try:
            found = path.is_file()
        except (OSError, ValueError):  # a name the file system refuses: not found there
            found = False
        if found:
            return load_preset_file(path, check_sample=check_sample)
    entries = find_presets()
    names = sorted({entry.name for entry in entries})
    bundled = sorted({entry.name for entry in entries if entry.origin == BUNDLED})
    import difflib

    close = difflib.get_close_matches(text, names, n=1)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    user = [origin for _, origin in preset_search_path() if origin != BUNDLED]
    where = (
        f"no preset of that name in {PRESET_PATH_VAR} ({os.pathsep.join(user)}) and no bundled one"
        if user
        else "no bundled preset of that name"
    )
    raise PresetError(
        f"{text}: no such preset file, and {where} (bundled: {', '.join(bundled) or 'none'}){hint}"
    )
