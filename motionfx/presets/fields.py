"""The preset's fields: their names, bounds and parsers, from composed YAML nodes to values.

Scalars are built here from plain core-tagged nodes only (a boolean is not a number, NaN and
infinity are refused), mappings are checked against the keys they allow (with a "did you mean"
for a typo), and each value is checked against its bounds with a one-line error naming file,
line and field (:meth:`motionfx.presets.loading._Doc.error`).
"""

from __future__ import annotations

import difflib
import math
import os
import re
import stat
import sys
import unicodedata
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType

from yaml.constructor import SafeConstructor
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from ..engine.flow import U1_MAX, U1_MIN, U1_RANGE_TEXT, Flow1D
from ..engine.options import (  # the methods own their names and option bounds
    MARTINSEN_MAX_LENGTH,
    METHOD_OPTIONS,
    METHODS,
    check_option,
    martinsen_length,
)
from .loading import _TAG, _Doc

#: ``none``: play once; ``loop``: repeat; ``pingpong``: forward then back (see schedule()).
LOOPS = ("none", "loop", "pingpong")


#: Relative tolerance between a given u1 and −u0/x_U when all three are given (the paper
#: prints u1 rounded: heart 0.015 for 2/137 = 0.0146).
CONSISTENCY_TOLERANCE = 0.05


#: Largest ``tween`` of one frame, so that a typo cannot ask for a billion frames.
MAX_TWEEN = 1000


#: Largest schedule, after tweens and pingpong: 55 min at 30 fps, a 15 MB table.
MAX_FRAMES = 100_000

#: Frame rates, of a preset and of ``--fps``: from a frame every 2.8 hours (below it, a frame
#: time is no longer a fraction of microseconds) to 1000 per second.
MIN_FPS = 1e-4
MAX_FPS = 1000.0


#: Largest side of ``reference_size``: the JPEG and GIF limit, beyond any image within the
#: default 50-megapixel limit whose other side exceeds 763 pixels.
MAX_REFERENCE_SIDE = 65535


#: A preset's name becomes a file name (``out/NAME.mp4``): plain characters only, no folder.
NAME_RE = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}")


NAME_RULE = (
    "a plain file name: 1 to 64 letters A-Z a-z, digits, '-', '_' or '.', not starting with '.'"
)


#: Largest |u0| (|v0|), given or implied by u1 and x_U, in pixels per frame: far beyond any
#: image, and small enough that scaling to any size and tweening stay finite.
MAX_OFFSET = 1e9


_TOP_KEYS = (
    "name",
    "description",
    "sample",
    "reference_size",
    "fps",
    "loop",
    "method",
    "options",
    "frames",
    "region",
    "layers",
    # camera moves (presets/camera.py)
    "blur",
    "shutter",
    "output_size",
    "fit",
    "duration",
    "repeat",
)


_REQUIRED = ("name", "sample", "reference_size", "fps", "frames")


_FRAME_KEYS: tuple[str, ...] = ("x", "y", "tween", "at", "ease", "camera")
# the general 2D affine flow of eq. (16) (presets/affine.py)
_FRAME_KEYS += ("rotate", "shear", "center", "u2", "v1")
_LAYER_KEYS = ("name", "region", "frames")
#: Most layers of a preset: each one filters every output frame.
MAX_LAYERS = 16


#: Per axis: (offset, slope, fixed point) key names, as the paper writes them.
_AXIS_KEYS = {"x": ("u0", "u1", "x_U"), "y": ("v0", "v2", "y_V")}


# PyYAML (YAML 1.1) reads ``1e-3`` (no dot) as a string; accept it as the number it looks like.
_NUMBER_RE = re.compile(r"[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?$")


# Scalar conversion of the core tags only; never given a non-core tag (checked before).
_SCALARS = SafeConstructor()


def triple_agrees(offset: float, slope: float, fixed_point: float) -> bool:
    """Whether a printed (u0, u1, x_U) is consistent: |u1 − (−u0/x_U)| ≤ 5 % of |u1|.

    The tolerance is relative to the given u1 (the rounded value the paper prints), boundary
    included; a 1e-12 relative slack absorbs the rounding of −u0/x_U in floating point.
    u0 = 0 or x_U = 0 never agree (no fixed point, or an infinite u1).
    """
    if offset == 0.0 or fixed_point == 0.0:
        return False
    implied = -offset / fixed_point
    return abs(slope - implied) <= CONSISTENCY_TOLERANCE * abs(slope) * (1.0 + 1e-12)


def _describe(node: Node) -> str:
    if isinstance(node, MappingNode):
        return "a mapping"
    if isinstance(node, SequenceNode):
        return "a list"
    kind = node.tag.removeprefix(_TAG)
    if kind == "null":
        return "null"
    if kind == "str":
        return f"string {_shown(node.value)!r}"
    names = {"bool": "boolean", "int": "integer", "float": "number", "timestamp": "date"}
    return f"{names.get(kind, kind)} {_shown(node.value)}"


def _shown(text: str, limit: int = 40) -> str:
    """A scalar as quoted in a message: at most ``limit`` characters, so a 60 000-digit
    number or a pasted paragraph still gives a readable line."""
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


def _keys(
    doc: _Doc,
    node: Node,
    field: str | None,
    allowed: tuple[str, ...],
    required: tuple[str, ...] = (),
    what: str = "a mapping",
    elsewhere: Mapping[str, str] = MappingProxyType({}),
) -> dict[str, tuple[Node, Node]]:
    """The (key node, value node) pairs of a mapping, checked against ``allowed``."""
    if not isinstance(node, MappingNode):
        raise doc.error(
            node, field, f"must be {what} with keys {', '.join(allowed)}, got {_describe(node)}"
        )
    found: dict[str, tuple[Node, Node]] = {}
    for key_node, value_node in node.value:
        if not (isinstance(key_node, ScalarNode) and key_node.tag == _TAG + "str"):
            raise doc.error(key_node, field, f"keys must be names, got {_describe(key_node)}")
        key = key_node.value
        name = f"{field}.{key}" if field else key
        if key in found:
            raise doc.error(key_node, name, "duplicate key (given twice in the same mapping)")
        if key not in allowed:
            allowed_text = ", ".join(allowed) if allowed else "none"
            close = difflib.get_close_matches(key, allowed, n=1, cutoff=0.6) or [
                a for a in allowed if a.lower() == key.lower()
            ]
            hint = (
                f"; {elsewhere[key]}"
                if key in elsewhere
                else f"; did you mean '{close[0]}'?"
                if close
                else ""
            )
            raise doc.error(key_node, name, f"unknown key (allowed: {allowed_text}){hint}")
        found[key] = (key_node, value_node)
    for key in required:
        if key not in found:
            name = f"{field}.{key}" if field else key
            raise doc.error(node, name, f"missing (required: {', '.join(required)})")
    return found


def _is_null(node: Node) -> bool:
    return isinstance(node, ScalarNode) and node.tag == _TAG + "null"


def _string(doc: _Doc, node: Node, field: str, *, empty: bool = False) -> str:
    if not (isinstance(node, ScalarNode) and node.tag == _TAG + "str"):
        raise doc.error(node, field, f"must be a string, got {_describe(node)}")
    if not empty and not node.value.strip():
        raise doc.error(node, field, "must not be empty")
    return node.value


def _choice(doc: _Doc, node: Node, field: str, allowed: tuple[str, ...]) -> str:
    if not (isinstance(node, ScalarNode) and node.tag == _TAG + "str"):
        hint = " (YAML reads no/off/yes/on as booleans)" if node.tag == _TAG + "bool" else ""
        raise doc.error(
            node, field, f"must be one of {', '.join(allowed)}, got {_describe(node)}{hint}"
        )
    if node.value not in allowed:
        close = difflib.get_close_matches(node.value.lower().replace("_", "-"), allowed, n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise doc.error(node, field, f"{node.value!r} is not one of {', '.join(allowed)}{hint}")
    return node.value


def _number(doc: _Doc, node: Node, field: str) -> float:
    """A finite real number: an int or float scalar (a boolean is not a number)."""
    if isinstance(node, ScalarNode) and node.tag == _TAG + "int":
        try:
            value = float(_core_value(doc, node, field))
        except OverflowError:  # an integer beyond the float range: refused as infinite below
            value = math.inf
    elif isinstance(node, ScalarNode) and node.tag == _TAG + "float":
        value = float(_core_value(doc, node, field))
    elif (
        isinstance(node, ScalarNode)
        and node.tag == _TAG + "str"
        and node.style is None
        and _NUMBER_RE.match(node.value)
    ):
        value = float(node.value)
    else:
        raise doc.error(node, field, f"must be a number, got {_describe(node)}")
    if not math.isfinite(value):
        raise doc.error(node, field, f"must be a finite number, got {_shown(node.value)}")
    return value


def _integer(doc: _Doc, node: Node, field: str, *, minimum: int, what: str) -> int:
    if not (isinstance(node, ScalarNode) and node.tag == _TAG + "int"):
        raise doc.error(node, field, f"must be {what}, got {_describe(node)}")
    value = int(_core_value(doc, node, field))  # an int: the node's tag is the core int
    if value < minimum:
        raise doc.error(node, field, f"must be {what}, got {_shown(node.value)}")
    return value


def _core_value(doc: _Doc, node: ScalarNode, field: str) -> int | float:
    """The value of a core int or float scalar (the resolver's tag), as PyYAML builds it.

    The resolver's patterns accept literals that Python cannot convert: no digits after a
    prefix ('0b_', '0x_') or more digits than ``sys.get_int_max_str_digits()``.
    """
    construct = (
        _SCALARS.construct_yaml_int if node.tag == _TAG + "int" else _SCALARS.construct_yaml_float
    )
    try:
        return construct(node)
    except OverflowError:  # a sexagesimal float (1:0:...:0.5) past the float range
        return math.inf
    except ValueError:
        raise doc.error(
            node,
            field,
            f"{_shown(node.value)} is not a number Python can read "
            "(a digit-less 0b/0x prefix, or more than "
            f"{sys.get_int_max_str_digits()} digits)",
        ) from None


_BIDI = {chr(c) for c in (*range(0x202A, 0x202F), *range(0x2066, 0x206A))}


def _printable(doc: _Doc, node: Node, field: str, text: str) -> None:
    """Refuse what would act on a terminal when printed: control characters other than tab
    and newline (ESC sequences from a double-quoted "\\e"), bidirectional overrides and lone
    surrogates (from "\\ud800", which cannot even be encoded)."""
    for ch in text:
        if (ch not in "\t\n" and unicodedata.category(ch) in ("Cc", "Cs")) or ch in _BIDI:
            raise doc.error(
                node,
                field,
                f"holds the control character {ascii(ch)}; allowed: "
                "printable text, tabs and newlines",
            )


def _axis(doc: _Doc, node: Node, field: str, axis: str) -> Flow1D | None:
    """One axis of a frame: u0 alone (uniform flow) or any two of (u0, u1, x_U), or three
    that agree (:func:`triple_agrees`); the y axis uses (v0, v2, y_V)."""
    if _is_null(node):
        return None
    o, s, f = _AXIS_KEYS[axis]
    other = "y" if axis == "x" else "x"
    keys = _keys(
        doc,
        node,
        field,
        (o, s, f),
        what="a flow: a mapping",
        elsewhere={k: f"{k} belongs under {other}:" for k in _AXIS_KEYS[other]},
    )
    values = {
        key: _number(doc, value_node, f"{field}.{key}") for key, (_, value_node) in keys.items()
    }
    given = set(values)
    usage = f"give {o} alone (uniform flow) or any two of {o}, {s}, {f}"
    if o not in given and given != {s, f}:
        raise doc.error(node, field, f"{usage}; got {', '.join(sorted(given)) or 'nothing'}")
    if f in given:
        if given != {s, f} and values[o] == 0.0:
            raise doc.error(
                keys[o][1],
                f"{field}.{o}",
                f"{o} = 0 with a fixed point {f} is no motion; a fixed point needs {o} != 0",
            )
        if values[f] == 0.0 and given != {s, f}:
            raise doc.error(
                keys[f][1], f"{field}.{f}", f"{f} = 0 with {o} != 0 makes {s} = -{o}/{f} infinite"
            )
        if given == {s, f} and values[s] == 0.0:
            raise doc.error(
                keys[s][1],
                f"{field}.{s}",
                f"uniform flow ({s} = 0) has no fixed point; give {o} instead of {f}",
            )
    if given == {o, s, f} and not triple_agrees(values[o], values[s], values[f]):
        implied = -values[o] / values[f]
        off = abs(values[s] - implied) / abs(values[s]) * 100 if values[s] else math.inf
        raise doc.error(
            keys[s][1],
            f"{field}.{s}",
            f"{values[s]:g} disagrees with -{o}/{f} = {implied:.5g} by {off:.1f} % "
            f"(allowed: {CONSISTENCY_TOLERANCE:.0%} of {s}); give only two of "
            f"{o}, {s}, {f}",
        )
    # Section 3: u0 and x_U are the independent parameters; a printed u1 is rounded.
    if f in given and o in given:
        offset, slope, slope_node = values[o], -values[o] / values[f], None
    elif f in given:
        offset, slope, slope_node = -values[s] * values[f], values[s], keys[s][1]
    else:
        offset, slope = values[o], values.get(s, 0.0)
        slope_node = keys[s][1] if s in given else None
    if not U1_MIN < slope < U1_MAX:
        where = f"{slope:g}" if slope_node is not None else f"{s} = -{o}/{f} = {slope:g}"
        raise doc.error(
            node if slope_node is None else slope_node,
            field if slope_node is None else f"{field}.{s}",
            f"{where} is outside {U1_RANGE_TEXT}, the range of {s} where the "
            f"Green's filter of eq. (9) is bounded",
        )
    if not abs(offset) <= MAX_OFFSET:
        where = f"{values[o]:g}" if o in given else f"{o} = -{s}*{f} = {offset:g}"
        raise doc.error(
            keys[o][1] if o in given else node,
            f"{field}.{o}" if o in given else field,
            f"{where} pixels per frame is beyond any image (allowed: |{o}| <= {MAX_OFFSET:g})",
        )
    try:
        return Flow1D(offset + 0.0, slope + 0.0)
    except ValueError as exc:  # cannot happen after the checks above; keep the location
        raise doc.error(node, field, str(exc)) from None


def _options(doc: _Doc, node: Node) -> Mapping[str, Mapping[str, float | int]]:
    if _is_null(node):
        return MappingProxyType({})
    result = {}
    for method, (_, value_node) in _keys(doc, node, "options", METHODS).items():
        allowed = METHOD_OPTIONS[method]
        values: dict[str, float | int] = {}
        if not _is_null(value_node):
            for key, (_, option_node) in _keys(
                doc, value_node, f"options.{method}", tuple(allowed)
            ).items():
                field = f"options.{method}.{key}"
                bound = allowed[key]
                value: float | int
                if bound.integer:
                    value = _integer(
                        doc,
                        option_node,
                        field,
                        minimum=-sys.maxsize,
                        what=f"an integer in {bound.text} ({bound.why})",
                    )
                else:
                    value = _number(doc, option_node, field)
                problem = check_option(method, key, value)
                if problem is not None:
                    raise doc.error(option_node, field, problem)
                values[key] = value
        result[method] = MappingProxyType(values)
    return MappingProxyType(result)


def _check_martinsen_length(doc: _Doc, top, options, keyframes) -> None:
    """Martinsen's default length grows as 1/step: bound it for every frame of the schedule
    (a tween's u1 lies between its keyframes', so the keyframes give the largest)."""
    given = options.get("martinsen", {})
    if "length" in given or "step" not in given:  # the default step gives at most 201
        return
    step = given["step"]
    slopes = [(abs(f.u1), i) for i, k in enumerate(keyframes) for f in (k.x, k.y) if f is not None]
    slope, index = max(slopes, default=(0.0, 0))
    length = martinsen_length(slope, step)
    if length > MARTINSEN_MAX_LENGTH:
        step_node = _keys(doc, top["options"][1], "options", METHODS)["martinsen"][1]
        step_node = _keys(doc, step_node, "options.martinsen", tuple(METHOD_OPTIONS["martinsen"]))[
            "step"
        ][1]
        least = 2.0 * slope / (MARTINSEN_MAX_LENGTH - 0.5)
        raise doc.error(
            step_node,
            "options.martinsen.step",
            f"{step:g} makes Martinsen's default length round(1 + 2*k/step) = "
            f"{length} samples for frames[{index}] (k = {slope:.4g}), more than "
            f"{MARTINSEN_MAX_LENGTH} (allowed: step >= {least:.3g} for this "
            f"schedule, or give length)",
        )


def _sample_problem(sample: Path) -> str | None:
    """Why ``sample`` cannot be the input, in words that name the real cause; None if it can
    (a regular file, or a folder of frames: an image sequence)."""
    try:
        st = os.stat(sample)
    except FileNotFoundError:
        return "no such image file"
    if stat.S_ISDIR(st.st_mode):
        return None if _has_images(sample) else "is a directory with no image frames"
    if not stat.S_ISREG(st.st_mode):
        return "is not a regular file (a device, FIFO or socket); give an image file"
    return None


def _has_images(folder: Path) -> bool:
    from ..io.formats import IMAGE_EXTENSIONS

    try:
        return any(
            e.is_file() and Path(e.name).suffix.lower() in IMAGE_EXTENSIONS
            for e in os.scandir(folder)
        )
    except OSError:
        return False
