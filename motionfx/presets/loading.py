"""Bounded YAML composition: a preset file read safely into a node tree, errors with lines.

The YAML is *composed* with :class:`yaml.SafeLoader` into a node tree and the tree is bounded
(size, depth, alias expansion) before anything is built; values are built elsewhere from plain
scalar nodes only (:mod:`motionfx.presets.fields`), so no tag can construct an object. Every
problem is a :class:`motionfx.errors.PresetError` of one line ``FILE:LINE: field 'a.b': what
is wrong (what is allowed)``, made by :meth:`_Doc.error`.
"""

from __future__ import annotations

import os
import select
import stat
import time
from pathlib import Path

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from ..errors import PresetError

#: A preset read from a pipe (``<(curl ...)``, a FIFO) must reach its end within this time.
PIPE_SECONDS = 5.0


#: Bounds on the document, checked before any value is built (alias bombs, deep nesting).
MAX_FILE_BYTES = 64 * 1024


MAX_NODES = 20_000


MAX_DEPTH = 12


_TAG = "tag:yaml.org,2002:"


_SAFE_TAGS = {_TAG + t for t in ("null", "bool", "int", "float", "str", "seq", "map", "timestamp")}


class _Doc:
    """The file being loaded: turns a node and a field into a one-line PresetError."""

    def __init__(self, path: Path):
        self.path = path
        self.text: str | None = None  # the file's text, once read
        self.mask_pixels = 0  # the masks' pixels read so far (regions bound their sum)

    def error(self, node: Node | None, field: str | None, message: str) -> PresetError:
        line = node.start_mark.line + 1 if node is not None else 1
        where = f"field '{field}': " if field else ""
        text = f"{self.path}:{line}: {where}{message}"
        return PresetError(" ".join(text.split()))  # one line, whatever the parts contain


class _MappingDoc(_Doc):
    """A preset given as a plain dict: errors name the key (no file, no line)."""

    def error(self, node: Node | None, field: str | None, message: str) -> PresetError:
        where = f"field '{field}': " if field else ""
        return PresetError(" ".join(f"preset (a dict): {where}{message}".split()))


def _plain(value, depth: int = 0):
    """A dict's values as the YAML types a file holds (tuples as lists, NumPy scalars as
    numbers); anything else is refused, as a tag in a file is."""
    if depth > MAX_DEPTH:
        raise PresetError(f"preset (a dict): nested deeper than {MAX_DEPTH} levels")
    if isinstance(value, dict):
        for key in value:
            if not isinstance(key, str):
                raise PresetError(f"preset (a dict): key {key!r} is not a string")
        return {key: _plain(item, depth + 1) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(item, depth + 1) for item in value]
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if hasattr(value, "item") and callable(value.item):  # a NumPy scalar
        return _plain(value.item(), depth)
    raise PresetError(
        f"preset (a dict): a value of type {type(value).__name__} ({value!r:.40}) is not "
        "plain data (mappings, lists, strings, numbers, booleans, null)"
    )


def compose_mapping(data: dict) -> tuple[_Doc, Node]:
    """A preset given as a dict, turned into the node tree a file would compose to, within the
    same bounds; its errors name the key."""
    doc = _MappingDoc(Path("<dict>"))
    # libyaml's emitter and composer when PyYAML has them (ten times faster than the Python
    # ones: the studio loads a preset per edit). Safe here as it would not be for a file: the
    # text is PyYAML's own dump of plain data, nested at most MAX_DEPTH deep (_plain), so it
    # composes, and libyaml's recursive composer stays shallow; tags are resolved in Python
    # either way, so the tree is the one the Python composer gives.
    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    loader = getattr(yaml, "CSafeLoader", _BoundedLoader)
    text = yaml.dump(_plain(dict(data)), Dumper=dumper, sort_keys=False, allow_unicode=True)
    if len(text.encode()) > MAX_FILE_BYTES:
        raise PresetError(
            f"preset (a dict): larger than {MAX_FILE_BYTES} bytes as YAML; a preset is small"
        )
    root = yaml.compose(text, Loader=loader)
    _check_tree(doc, root)
    return doc, root


def _compose(doc: _Doc, path: Path, top_keys: tuple[str, ...]) -> Node:
    """The node tree of the preset file at ``path``, read within the bounds; ``top_keys``
    name the keys an empty file is told to hold."""
    try:
        data = _read_bounded(path)
        if len(data) > MAX_FILE_BYTES:
            raise doc.error(
                None,
                None,
                f"the file is larger than {MAX_FILE_BYTES} bytes; a preset is a small text file",
            )
        text = data.decode("utf-8")
        doc.text = text
    except PresetError:
        raise
    except FileNotFoundError:
        raise PresetError(f"{path}: no such preset file") from None
    except IsADirectoryError:
        raise PresetError(f"{path}: is a directory, not a preset file") from None
    except UnicodeDecodeError as exc:
        raise PresetError(
            f"{path}: not a UTF-8 text file ({exc.reason} at byte {exc.start})"
        ) from None
    except OSError as exc:
        raise PresetError(f"{path}: cannot read the preset ({exc.strerror})") from None
    except ValueError as exc:  # a NUL byte in the path (from the API; argv cannot hold one)
        raise PresetError(f"{str(path)!r}: not a usable path ({exc})") from None
    return compose_text(doc, text, top_keys)


def compose_text(doc: _Doc, text: str, top_keys: tuple[str, ...]) -> Node:
    """The node tree of ``text``, a preset's YAML, composed as if read from the file
    ``doc.path`` (errors name it and the line of ``text``), within the same bounds."""
    path = doc.path
    if len(text.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES:
        raise doc.error(
            None,
            None,
            f"the file is larger than {MAX_FILE_BYTES} bytes; a preset is a small text file",
        )
    try:
        root = yaml.compose(text, Loader=_BoundedLoader)
    except _TooDeep as exc:
        raise doc.error(exc.node, None, f"nested deeper than {MAX_DEPTH} levels") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else 1
        column = f" (column {mark.column + 1})" if mark is not None else ""
        problem = " ".join(part for part in (exc.context, exc.problem) if part)
        raise PresetError(
            " ".join(f"{path}:{line}: malformed YAML: {problem}{column}".split())
        ) from None
    except yaml.YAMLError as exc:  # ReaderError: a non-printable character
        line = text.count("\n", 0, getattr(exc, "position", 0)) + 1
        raise PresetError(" ".join(f"{path}:{line}: malformed YAML: {exc}".split())) from None
    if root is None:
        raise PresetError(
            f"{path}:1: the file is empty; a preset is a mapping with keys {', '.join(top_keys)}"
        )
    return root


def _read_bounded(path: Path) -> bytes:
    """At most ``MAX_FILE_BYTES + 1`` bytes of a regular file or a pipe, never blocking.

    The read itself is bounded (``st_size`` is 0 for /dev/zero and /proc files). A pipe
    (a FIFO, ``<(...)``, a piped /dev/stdin) must reach its end within :data:`PIPE_SECONDS`:
    a FIFO with no writer would block an open or a read forever, so it is opened
    non-blocking and polled. Anything else (a terminal, /dev/zero, a device) is refused.
    """
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | os.O_CLOEXEC)
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise IsADirectoryError
        if stat.S_ISREG(mode):
            os.set_blocking(fd, True)
            return _read_upto(fd, MAX_FILE_BYTES + 1)
        if not stat.S_ISFIFO(mode):
            kind = (
                "a character device"
                if stat.S_ISCHR(mode)
                else "a block device"
                if stat.S_ISBLK(mode)
                else "a socket"
                if stat.S_ISSOCK(mode)
                else "not a regular file"
            )
            raise PresetError(
                f"{path}: is {kind}, not a preset file (a preset is a regular "
                "file, or a pipe that ends)"
            )
        chunks, size = [], 0
        deadline = time.monotonic() + PIPE_SECONDS
        while size <= MAX_FILE_BYTES:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                raise PresetError(
                    f"{path}: the pipe did not end within {PIPE_SECONDS:g} s "
                    "(a FIFO with no writer?); a preset is a regular file, or "
                    "a pipe that ends"
                )
            try:
                chunk = os.read(fd, MAX_FILE_BYTES + 1 - size)
            except BlockingIOError:  # woken without data: poll again
                continue
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        return b"".join(chunks)
    finally:
        os.close(fd)


def _read_upto(fd: int, limit: int) -> bytes:
    chunks, size = [], 0
    while size < limit:
        chunk = os.read(fd, limit - size)
        if not chunk:
            break
        chunks.append(chunk)
        size += len(chunk)
    return b"".join(chunks)


class _TooDeep(Exception):
    def __init__(self, node: Node):
        self.node = node


class _BoundedLoader(yaml.SafeLoader):
    """:class:`yaml.SafeLoader` that stops composing beyond :data:`MAX_DEPTH` levels.

    Checked while composing, so that deep nesting fails at once: PyYAML's scanner is
    quadratic in the nesting depth of flow collections ('[[[[...'), and its composer is
    recursive.
    """

    _depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _TooDeep(ScalarNode("", "", self.peek_event().start_mark))
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _check_tree(doc: _Doc, root: Node) -> None:
    """Refuse unsafe tags, recursive aliases, deep nesting and alias bombs, before building.

    Aliases share nodes in the composed tree, so the expanded size is computed with one
    visit per distinct node (memoised), in time proportional to the file, not to the
    expansion.
    """
    done: dict[int, tuple[int, int]] = {}  # id(node) -> (expanded size, height)
    active: set[int] = set()

    def visit(node: Node, depth: int) -> tuple[int, int]:
        key = id(node)
        if key in done:
            size, height = done[key]
        else:
            if key in active:
                raise doc.error(node, None, "recursive alias: a node contains itself")
            if node.tag not in _SAFE_TAGS:
                tag = node.tag.removeprefix(_TAG)
                hint = (
                    "merge keys '<<' are not supported"
                    if tag == "merge"
                    else "only plain YAML is allowed: mappings, lists, strings, numbers, "
                    "booleans and null; tags are never executed"
                )
                raise doc.error(
                    node,
                    None,
                    f"tag '!!{tag}' refused ({hint})"
                    if node.tag.startswith(_TAG)
                    else f"tag '{node.tag}' refused ({hint})",
                )
            if depth > MAX_DEPTH:
                raise doc.error(node, None, f"nested deeper than {MAX_DEPTH} levels")
            active.add(key)
            size, height = 1, 1
            children = (
                [n for pair in node.value for n in pair]
                if isinstance(node, MappingNode)
                else node.value
                if isinstance(node, SequenceNode)
                else ()
            )
            for child in children:
                child_size, child_height = visit(child, depth + 1)
                size += child_size
                height = max(height, child_height + 1)
                if size > MAX_NODES:
                    break
            active.discard(key)
            done[key] = (size, height)
        if size > MAX_NODES:
            raise doc.error(
                node,
                None,
                f"the document expands to more than {MAX_NODES} "
                "values (aliases expanding: an alias bomb?); a preset is "
                "small",
            )
        if depth + height - 1 > MAX_DEPTH:
            raise doc.error(node, None, f"nested deeper than {MAX_DEPTH} levels")
        return size, height

    visit(root, 1)
