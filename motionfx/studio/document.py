"""The preset being edited: its YAML round-tripped by ruamel.yaml, edits merged into it.

The page holds the document as plain JSON data and sends all of it with every edit; the
studio merges it into the ruamel.yaml tree it read, key by key, so that what did not change
keeps its comments, its key order, its flow or block style and the spelling of its numbers
(``0.031`` stays ``0.031``). A document whose data equals the file's is the file's bytes,
exactly (ruamel.yaml re-wraps a long flow sequence: the bytes are kept rather than a dump
that means the same). It is checked by the loader itself, :func:`motionfx.load_preset`, so
the page shows the loader's one-line errors and a preview is what ``motionfx render`` makes.
No temporary file: the loader takes the text, or the data, as if it were the file.
"""

from __future__ import annotations

import io
import math
import re
import threading
from pathlib import Path
from typing import Any

from ..errors import PresetError
from ..presets import MAX_FILE_BYTES, Preset
from ..presets.build import load_preset, preset_from_dict

#: Nesting of the JSON a page may send (a preset is at most 12 deep: ``presets.MAX_DEPTH``).
MAX_JSON_DEPTH = 16


def _yaml():
    from ruamel.yaml import YAML

    yaml = YAML()  # round-trip
    yaml.preserve_quotes = True
    yaml.indent(mapping=2, sequence=4, offset=2)  # the bundled presets' layout
    yaml.width = 100
    return yaml


def plain(node: Any, depth: int = 0) -> Any:
    """The JSON data of a ruamel.yaml tree: mappings as dicts, sequences as lists, numbers as
    int or float, strings as str (a folded or literal block as its value).

    Examples
    --------
    >>> from motionfx.studio.document import StudioDocument
    >>> doc = StudioDocument.from_text("a: {u0: -2, u1: 0.031}  # kept\\nb: [1, 2]\\n")
    >>> doc.plain()
    {'a': {'u0': -2, 'u1': 0.031}, 'b': [1, 2]}
    """
    if depth > MAX_JSON_DEPTH:
        raise PresetError(f"the document is nested deeper than {MAX_JSON_DEPTH} levels")
    if isinstance(node, dict):
        return {str(k): plain(v, depth + 1) for k, v in node.items()}
    if isinstance(node, list):
        return [plain(v, depth + 1) for v in node]
    if isinstance(node, bool) or node is None:
        return node
    if isinstance(node, int):
        return int(node)
    if isinstance(node, float):
        return float(node)
    return str(node)


def _same(old: Any, new: Any) -> bool:
    """``new`` (JSON) is the value ``old`` (ruamel) already holds: equal numbers (64 and 64.0:
    JavaScript has one number type), equal strings, both null; a bool only equals a bool."""
    if isinstance(new, bool) or isinstance(old, bool):
        return isinstance(new, bool) and isinstance(old, bool) and bool(old) == new
    if isinstance(new, int | float) and isinstance(old, int | float):
        return float(old) == float(new)
    if isinstance(new, str) and isinstance(old, str):
        return str(old) == new
    return old is None and new is None


def _fresh(value: Any, depth: int = 0) -> Any:
    """A JSON value checked (finite numbers, bounded depth) for insertion into the tree."""
    if depth > MAX_JSON_DEPTH:
        raise PresetError(f"the document is nested deeper than {MAX_JSON_DEPTH} levels")
    if isinstance(value, dict):
        return {str(k): _fresh(v, depth + 1) for k, v in value.items()}
    if isinstance(value, list):
        return [_fresh(v, depth + 1) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        raise PresetError(f"{value} is not a finite number")
    if value is None or isinstance(value, bool | int | float | str):
        return value
    raise PresetError(f"a value of type {type(value).__name__} is not YAML data")


def merge(old: Any, new: Any, depth: int = 0) -> Any:
    """``new`` (JSON data) merged into ``old`` (a ruamel.yaml node): the node itself, changed
    in place where it is a mapping or a sequence of the same kind, so its comments and style
    stay; a new value where the kind differs."""
    if depth > MAX_JSON_DEPTH:
        raise PresetError(f"the document is nested deeper than {MAX_JSON_DEPTH} levels")
    if isinstance(old, dict) and isinstance(new, dict):
        for key in [k for k in old if str(k) not in new]:
            del old[key]
        for key, value in new.items():
            if key in old:
                merged = merge(old[key], value, depth + 1)
                if merged is not old[key]:
                    old[key] = merged
            else:
                old[key] = _fresh(value, depth + 1)
        return old
    if isinstance(old, list) and isinstance(new, list):
        del old[len(new) :]
        for i, value in enumerate(new):
            if i < len(old):
                merged = merge(old[i], value, depth + 1)
                if merged is not old[i]:
                    old[i] = merged
            else:
                old.append(_fresh(value, depth + 1))
        return old
    if _same(old, new):
        return old
    return _fresh(new, depth)


class StudioDocument:
    """A preset's text, its ruamel.yaml tree, and the edits merged into it.

    Parameters
    ----------
    text : str
        The file's text, as read.
    path : Path, optional
        Where it was read from (its folder is the one ``sample`` and ``mask`` are relative to);
        None for a document not yet saved.

    Examples
    --------
    >>> from motionfx.studio.document import StudioDocument
    >>> text = "# my preset\\nname: a   # the name\\nfps: 12\\n"
    >>> doc = StudioDocument.from_text(text)
    >>> doc.text() == text                       # unedited: the same bytes
    True
    >>> data = doc.plain(); data["fps"] = 24
    >>> doc.update(data)
    >>> print(doc.text(), end="")
    # my preset
    name: a   # the name
    fps: 24
    """

    def __init__(self, text: str, path: Path | None = None):
        self._yaml = _yaml()
        self.original = text
        self.path = path
        try:
            self.tree = self._yaml.load(text)
        except Exception as exc:  # ruamel's parser and scanner errors: one line
            where = path if path is not None else "the document"
            raise PresetError(f"{where}: not YAML the studio can edit ({_first(exc)})") from None
        if not isinstance(self.tree, dict):
            raise PresetError(f"{path}: a preset is a mapping of fields")
        self._original_data = plain(self.tree)
        self._lock = threading.Lock()

    @classmethod
    def from_text(cls, text: str, path: Path | None = None) -> StudioDocument:
        """A document from its text (``path`` only names it)."""
        return cls(text, path)

    @classmethod
    def read(cls, path: Path) -> StudioDocument:
        """The preset file at ``path``, read within the loader's size bound."""
        data = path.read_bytes()
        if len(data) > MAX_FILE_BYTES:
            raise PresetError(f"{path}: larger than {MAX_FILE_BYTES} bytes")
        try:
            return cls(data.decode("utf-8"), path)
        except UnicodeDecodeError:
            raise PresetError(f"{path}: not a UTF-8 text file") from None

    def plain(self) -> Any:
        """The document as JSON data."""
        with self._lock:
            return plain(self.tree)

    def update(self, data: Any) -> None:
        """Merge the page's JSON ``data`` (the whole document) into the tree."""
        if not isinstance(data, dict):
            raise PresetError("the document must be a mapping of fields")
        with self._lock:
            merge(self.tree, data)

    def text(self, data: Any = None) -> str:
        """The YAML text of the document (of ``data`` merged in, if given, without keeping
        it): the original bytes when the data is the file's."""
        with self._lock:
            if data is not None:
                tree = self._yaml.load(self.original)
                merge(tree, data)
            else:
                tree = self.tree
            if plain(tree) == self._original_data:
                return self.original
            out = io.StringIO()
            self._yaml.dump(tree, out)
            return out.getvalue()

    def line_of(self, field: str) -> int | None:
        """The line (1-based) of ``field`` (``layers[1].region.mask``) in :meth:`text`."""
        tree = _yaml().load(self.text())
        parts = [int(p) if p.isdigit() else p for p in re.findall(r"[^.[\]]+", field)]
        node = tree
        for part in parts[:-1]:
            try:
                node = node[part]
            except (KeyError, IndexError, TypeError):
                return None
        try:
            if isinstance(parts[-1], int):
                return node.lc.item(parts[-1])[0] + 1
            return node.lc.value(parts[-1])[0] + 1
        except (AttributeError, KeyError, IndexError, TypeError):
            return None

    def where(self, folder: Path | None = None) -> Path:
        """The file the document is checked as: its own path, or ``untitled.yaml`` in
        ``folder`` (relative ``sample`` and ``mask`` paths are relative to its folder)."""
        if self.path is not None:
            return self.path
        return (folder if folder is not None else Path.cwd()) / "untitled.yaml"

    def load(self, text: str | None = None, where: Path | None = None) -> Preset:
        """The document (or ``text``) loaded by the loader as if it were the file ``where``
        (default :meth:`where`), which is not read: errors name it, with the lines of the
        text. The sample is not opened (the studio renders the image it was started with);
        a mask is."""
        text = self.text() if text is None else text
        return load_preset(where or self.where(), text=text, check_sample=False)

    def load_data(self, data: Any = None, where: Path | None = None) -> Preset:
        """The document's data (:meth:`plain`, or ``data``) loaded by the loader
        (:func:`~motionfx.presets.build.preset_from_dict`, as if it were the file ``where``):
        the same preset as :meth:`load` without a YAML dump of the comments and layout, in a
        fraction of the time (the preview's path). Its errors name fields, not lines: the
        caller words them again from :meth:`load`."""
        data = self.plain() if data is None else data
        return preset_from_dict(data, path=where or self.where(), check_sample=False)


def mask_fields(data: Any) -> list[tuple[str, str]]:
    """The ``mask:`` paths of a document's regions (the preset's, each layer's), with their
    fields.

    Examples
    --------
    >>> from motionfx.studio.document import mask_fields
    >>> mask_fields({"layers": [{"region": {"ellipse": [1, 2, 3, 4]}},
    ...                         {"region": {"mask": "eye.png", "feather": 2}}]})
    [('layers[1].region.mask', 'eye.png')]
    """
    found: list[tuple[str, str]] = []
    if not isinstance(data, dict):
        return found
    places = [("region", data.get("region"))]
    if isinstance(data.get("layers"), list):
        places += [
            (f"layers[{i}].region", layer.get("region"))
            for i, layer in enumerate(data["layers"])
            if isinstance(layer, dict)
        ]
    for field, region in places:
        if isinstance(region, dict) and isinstance(region.get("mask"), str):
            found.append((f"{field}.mask", region["mask"]))
    return found


def _first(exc: BaseException) -> str:
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    return "; ".join(lines[:2]) if lines else type(exc).__name__
