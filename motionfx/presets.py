"""Presets: YAML motion schedules for the paper's experiments (Section 4).

A preset names a sample image, the image size its parameters were written for, and a list of
frames, each with an optional horizontal flow ``x: {u0, u1, x_U}`` (eq. 6) and vertical flow
``y: {v0, v2, y_V}`` (the y pass of eq. 22, in the paper's y-up frame). Every frame is filtered
from the input image, never from the previous frame. The schema is documented with a complete
example in ``motionfx/data/presets/README.md``; this module loads it, validates it and turns it
into a per-frame schedule (:meth:`Preset.schedule`) with tweening, looping and size scaling
resolved.

Loading is safe: the YAML is *composed* with :class:`yaml.SafeLoader` into a node tree, the tree
is bounded (size, depth, alias expansion) before anything is built, and the values are built
here from plain scalar nodes only, so no tag can construct an object. Every problem raises
:class:`motionfx.errors.PresetError` with a single line ``FILE:LINE: field 'a.b': what is
wrong (what is allowed)``.
"""

from __future__ import annotations

import difflib
import importlib.resources
import math
import numbers
import os
import re
import select
import stat
import sys
import time
import unicodedata
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import yaml
from yaml.constructor import SafeConstructor
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from .errors import PresetError
from .flow import U1_MAX, U1_MIN, U1_RANGE_TEXT, Flow1D

#: The package's data folder, ``motionfx/data``: the bundled presets and their samples, in the
#: wheel as package data. A real folder (wheels install unpacked): presets name their sample
#: by a path relative to the preset file, and OpenCV reads images from file names.
DATA_DIR = Path(os.fspath(importlib.resources.files(__package__).joinpath("data")))
#: The bundled presets (their ``sample:`` paths point into :data:`SAMPLES_DIR`).
PRESETS_DIR = DATA_DIR / "presets"
#: The bundled sample images.
SAMPLES_DIR = DATA_DIR / "samples"
#: Environment variable naming the user's preset folders, separated by ``os.pathsep`` (':' on
#: POSIX, ';' on Windows) and searched in order before the bundled presets, as ``PATH`` is.
PRESET_PATH_VAR = "MOTIONFX_PRESET_PATH"
#: The origin :func:`find_presets` gives the bundled presets.
BUNDLED = "bundled"

#: Accepted method names; the renderer decides which are implemented.
METHODS = ("green", "exact", "acha-peleg", "martinsen", "freeman")
#: ``none``: play once; ``loop``: repeat; ``pingpong``: forward then back (see schedule()).
LOOPS = ("none", "loop", "pingpong")


@dataclass(frozen=True, slots=True)
class OptionRange:
    """The values one method option accepts, and why (ranges justified in presets/README.md).

    ``low`` is excluded when ``open_low``; ``high`` is always included. ``integer``: a whole
    number (a YAML integer), else any real number in the range.
    """

    integer: bool
    low: float
    high: float
    open_low: bool = False
    why: str = ""

    def __contains__(self, value: float) -> bool:
        return (self.low < value if self.open_low else self.low <= value) and value <= self.high

    @property
    def text(self) -> str:
        return f"{'(' if self.open_low else '['}{self.low:g}, {self.high:g}]"


#: Longest Martinsen average (samples per pixel): the default rule needs at most
#: round(1 + 2·2/0.02) = 201 (|u1| < 2, step 0.02); each sample is one remap of the image.
MARTINSEN_MAX_LENGTH = 256
#: Martinsen's default step (the GIMP plug-in's 2 % per sample).
MARTINSEN_STEP = 0.02
#: Options each method accepts under ``options: {method: {...}}``, with their ranges.
METHOD_OPTIONS: Mapping[str, Mapping[str, OptionRange]] = MappingProxyType(
    {
        "green": MappingProxyType({}),
        "exact": MappingProxyType({}),
        "acha-peleg": MappingProxyType(
            {  # Gaussian std, px (Fig. 8a: 5)
                "sigma": OptionRange(
                    False,
                    0.0,
                    100.0,
                    True,
                    "the Gaussian's std in pixels; its kernel has 2*ceil(4*sigma)+1 "
                    "taps, at most 801",
                ),
            }
        ),
        "martinsen": MappingProxyType(
            {  # Fig. 8b: 7
                "length": OptionRange(
                    True,
                    1,
                    MARTINSEN_MAX_LENGTH,
                    False,
                    "a positive integer: samples averaged per pixel, one image remap each",
                ),
                "step": OptionRange(
                    False,
                    0.001,
                    1.0,
                    False,
                    "relative distance between successive samples; default 0.02",
                ),
            }
        ),
        "freeman": MappingProxyType(
            {
                "sigma": OptionRange(
                    False,
                    0.5,
                    64.0,
                    False,
                    "the filters' scale in pixels: below 0.5 they alias, and their "
                    "2D kernels have (2*ceil(6*sigma)+1)^2 taps, at most 769x769",
                ),
                "amplitude": OptionRange(
                    False, 0.0, 10.0, True, "the gain of the added band; 1 doubles its contrast"
                ),
            }
        ),
    }
)


def check_option(method: str, key: str, value) -> str | None:
    """Why ``value`` is not a valid ``key`` option of ``method``, or None when it is.

    The text completes "option '...': " (presets and :func:`motionfx.baselines.apply_method`
    use the same ranges, :data:`METHOD_OPTIONS`).
    """
    bound = METHOD_OPTIONS[method][key]
    kind = numbers.Integral if bound.integer else numbers.Real
    if isinstance(value, bool) or not isinstance(value, kind):
        what = "an integer" if bound.integer else "a number"
        return f"must be {what} in {bound.text} ({bound.why}), got {value!r}"
    value = int(value) if bound.integer else float(value)
    if not math.isfinite(value):
        return f"must be a finite number in {bound.text} ({bound.why}), got {value}"
    if value not in bound:
        shown = str(value) if bound.integer else f"{value:g}"
        return f"{shown} is out of range (allowed: {bound.text}; {bound.why})"
    return None


def martinsen_length(slope: float, step: float) -> int:
    """Martinsen's default sample count for a frame: max(1, round(1 + 2|k|/step)), k the
    larger of |u1|, |v2| (derivation in :func:`motionfx.baselines.apply_method`)."""
    return max(1, round(1.0 + 2.0 * abs(slope) / step))


#: Relative tolerance between a given u1 and −u0/x_U when all three are given (the paper
#: prints u1 rounded: heart 0.015 for 2/137 = 0.0146).
CONSISTENCY_TOLERANCE = 0.05
#: Largest ``tween`` of one frame, so that a typo cannot ask for a billion frames.
MAX_TWEEN = 1000
#: Largest schedule, after tweens and pingpong: 55 min at 30 fps, a 15 MB table.
MAX_FRAMES = 100_000
#: Largest side of ``reference_size``: the JPEG and GIF limit, beyond any image within the
#: default 50-megapixel limit whose other side exceeds 763 pixels.
MAX_REFERENCE_SIDE = 65535
#: A preset's name becomes a file name (``out/NAME.mp4``): plain characters only, no folder.
NAME_RE = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}")
NAME_RULE = (
    "a plain file name: 1 to 64 letters A-Z a-z, digits, '-', '_' or '.', not starting with '.'"
)
#: A preset read from a pipe (``<(curl ...)``, a FIFO) must reach its end within this time.
PIPE_SECONDS = 5.0
#: Bounds on the document, checked before any value is built (alias bombs, deep nesting).
MAX_FILE_BYTES = 64 * 1024
MAX_NODES = 20_000
MAX_DEPTH = 12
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
)
_REQUIRED = ("name", "sample", "reference_size", "fps", "frames")
_FRAME_KEYS = ("x", "y", "tween")
#: Per axis: (offset, slope, fixed point) key names, as the paper writes them.
_AXIS_KEYS = {"x": ("u0", "u1", "x_U"), "y": ("v0", "v2", "y_V")}

_TAG = "tag:yaml.org,2002:"
_SAFE_TAGS = {_TAG + t for t in ("null", "bool", "int", "float", "str", "seq", "map", "timestamp")}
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


@dataclass(frozen=True, slots=True)
class Keyframe:
    """One entry of a preset's ``frames`` list, validated.

    ``x`` and ``y`` are None when the frame does not move along that axis (``y`` is in the
    paper's y-up frame: its u0 is v0 and its u1 is v2); ``tween`` is the number of in-between
    frames interpolated from this frame to the next; ``line`` is its 1-based line in the file.
    """

    x: Flow1D | None
    y: Flow1D | None
    tween: int = 0
    line: int = 0


@dataclass(frozen=True, slots=True)
class FrameFlow:
    """The flows of one output frame, to be applied to the input image.

    Attributes
    ----------
    x : Flow1D or None
        Horizontal flow U(x) = u0 + u1·x (eq. 6) in pixels of the rendered size; None: no
        horizontal filtering.
    y : Flow1D or None
        Vertical flow V(y) = v0 + v2·y in the paper's frame (origin bottom-left, y up): its
        ``u0`` is v0 and its ``u1`` is v2. None: no vertical filtering.
    index : int
        Position of the frame in the schedule.
    keyframe : int or None
        Index in the preset's ``frames`` list when the frame is a keyframe, None for an
        in-between.

    Examples
    --------
    >>> from motionfx import resolve_preset
    >>> frame = resolve_preset("zoom-in").schedule()[-1]
    >>> frame.index, frame.x == frame.y, frame.x.fixed_point
    (15, True, 64.0)
    """

    x: Flow1D | None
    y: Flow1D | None
    index: int
    keyframe: int | None = None

    @property
    def is_identity(self) -> bool:
        """True when neither axis moves: the frame is the input image itself."""
        return all(flow is None or flow.is_identity for flow in (self.x, self.y))


@dataclass(frozen=True)
class Preset:
    """A validated preset (see ``motionfx/data/presets/README.md`` for the schema).

    Attributes
    ----------
    name, description : str
    path : Path
        The preset file, absolute.
    sample : Path
        Default input image, absolute (given relative to the preset file).
    reference_size : (int, int)
        (W, H) the flow parameters were written for.
    fps : float
    loop : {'none', 'loop', 'pingpong'}
    method : {'green', 'exact', 'acha-peleg', 'martinsen', 'freeman'}
    options : mapping
        Read-only ``{method: {option: value}}``; see :meth:`method_options`.
    keyframes : tuple of Keyframe

    Examples
    --------
    >>> from motionfx import resolve_preset
    >>> preset = resolve_preset("zoom-in")
    >>> frames = preset.schedule()                   # one FrameFlow per output frame
    >>> len(frames), frames[-1].x
    (16, Flow1D(u0=-0.5, u1=0.0078125))
    >>> preset.schedule(size=(256, 256))[-1].x       # the same motion on an image twice as large
    Flow1D(u0=-1.0, u1=0.0078125)
    """

    name: str
    description: str
    path: Path
    sample: Path
    reference_size: tuple[int, int]
    fps: float
    loop: str
    method: str
    options: Mapping[str, Mapping[str, float | int]]
    keyframes: tuple[Keyframe, ...]

    def method_options(self, method: str | None = None) -> dict[str, float | int]:
        """The options given for ``method`` (default: the preset's own), as a new dict."""
        return dict(self.options.get(method or self.method, {}))

    def schedule(self, size: tuple[int, int] | None = None) -> list[FrameFlow]:
        """The per-frame flows, with tweening, looping and scaling resolved.

        Parameters
        ----------
        size : (int, int), optional
            (W, H) of the image to render. The offsets u0, v0 and the fixed points x_U, y_V
            are scaled by W/W_ref and H/H_ref; the slopes u1, v2 are unchanged (so that
            u1 = −u0/x_U is invariant). Default: ``reference_size``, no scaling.

        Returns
        -------
        list of FrameFlow
            Tweening: between a keyframe with ``tween: N`` and the next one, N frames at
            t = k/(N+1), k = 1..N, interpolated per axis (an absent axis counts as
            U ≡ 0): linearly in u0 and x_U when both ends have fixed points on the same side
            of the origin, otherwise (uniform flow, absent axis, fixed points on opposite
            sides) linearly in u0 and u1. Both rules stay inside the valid range of u1
            (u1(t) is monotone between the ends). With ``loop: loop`` a tween on the last
            keyframe interpolates back towards the first one.
            Looping: ``none`` and ``loop`` give the same list (the flag tells the writer or
            player whether to repeat it); ``pingpong`` appends the frames in reverse without
            repeating the two end frames: [0, 1, 2, 3] -> [0, 1, 2, 3, 2, 1].
        """
        scale_x, scale_y = self._scales(size)
        frames: list[tuple[Flow1D | None, Flow1D | None, int | None]] = []
        count = len(self.keyframes)
        for k, key in enumerate(self.keyframes):
            frames.append((key.x, key.y, k))
            if key.tween:
                nxt = self.keyframes[(k + 1) % count]
                for j in range(1, key.tween + 1):
                    t = j / (key.tween + 1)
                    frames.append(
                        (_tween_flow(key.x, nxt.x, t), _tween_flow(key.y, nxt.y, t), None)
                    )
        if self.loop == "pingpong":
            frames = frames + frames[-2:0:-1]
        return [
            FrameFlow(_scaled(x, scale_x), _scaled(y, scale_y), i, k)
            for i, (x, y, k) in enumerate(frames)
        ]

    def _scales(self, size) -> tuple[float, float]:
        if size is None:
            return 1.0, 1.0
        try:
            width, height = size
        except (TypeError, ValueError):
            raise ValueError(f"size must be (W, H), got {size!r}") from None
        for value in (width, height):
            if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
                raise ValueError(f"size must be two positive integers (W, H), got {size!r}")
        ref_w, ref_h = self.reference_size
        return width / ref_w, height / ref_h


def _tween_flow(a: Flow1D | None, b: Flow1D | None, t: float) -> Flow1D | None:
    """The flow a fraction t of the way from a to b (rule in :meth:`Preset.schedule`)."""
    if a is None and b is None:
        return None
    a = a or Flow1D(0.0)
    b = b or Flow1D(0.0)
    offset = a.u0 + t * (b.u0 - a.u0)
    fa, fb = a.fixed_point, b.fixed_point
    # A fixed point beyond the float range (u1 subnormal) falls back to linear u0, u1.
    if fa is not None and fb is not None and fa * fb > 0.0 and math.isfinite(fa * fb):
        fixed = fa + t * (fb - fa)
        slope = -offset / fixed
    else:
        slope = a.u1 + t * (b.u1 - a.u1)
    # u1(t) lies between the end values; keep rounding from pushing it past one of them (an
    # end just inside a bound of u1 would otherwise land on the bound).
    slope = min(max(slope, min(a.u1, b.u1)), max(a.u1, b.u1))
    return Flow1D(offset + 0.0, slope + 0.0)  # + 0.0: no -0.0 in tables


def _scaled(flow: Flow1D | None, scale: float) -> Flow1D | None:
    if flow is None or scale == 1.0:
        return flow
    return Flow1D(flow.u0 * scale, flow.u1)


# --------------------------------------------------------------------------------------------
# Loading


class _Doc:
    """The file being loaded: turns a node and a field into a one-line PresetError."""

    def __init__(self, path: Path):
        self.path = path

    def error(self, node: Node | None, field: str | None, message: str) -> PresetError:
        line = node.start_mark.line + 1 if node is not None else 1
        where = f"field '{field}': " if field else ""
        text = f"{self.path}:{line}: {where}{message}"
        return PresetError(" ".join(text.split()))  # one line, whatever the parts contain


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
    from .io.formats import IMAGE_EXTENSIONS

    try:
        return any(
            e.is_file() and Path(e.name).suffix.lower() in IMAGE_EXTENSIONS
            for e in os.scandir(folder)
        )
    except OSError:
        return False


def load_preset(path: str | Path, *, check_sample: bool = True) -> Preset:
    """Load and validate a preset file.

    Parameters
    ----------
    path : str or Path
        A YAML preset (schema in ``motionfx/data/presets/README.md``).
    check_sample : bool, optional
        Require the ``sample`` image to exist (default). A caller that renders another input
        may pass False.

    Returns
    -------
    Preset

    Raises
    ------
    PresetError
        One line ``FILE:LINE: field '...': problem (what is allowed)`` for an unreadable
        file, a device or a pipe that does not end within :data:`PIPE_SECONDS`, malformed
        YAML, a non-core tag (``!!python/object`` ...), a document too large,
        too deep or expanding too much through aliases, an unknown or duplicate key, a
        missing field, a wrong type (a boolean is not a number), NaN or infinity, a flow
        outside the valid range of u1 (2 − 2√2, 2) of eq. (9), an inconsistent
        (u0, u1, x_U), a non-positive fps, an empty schedule, a bad tween, a schedule of
        more than :data:`MAX_FRAMES` frames, a bad reference_size, a method option outside
        its range (:data:`METHOD_OPTIONS`, and Martinsen's derived length), a name that is
        not a plain file name (:data:`NAME_RE`), a description with control characters, or
        a missing sample.

    Examples
    --------
    >>> from motionfx import load_preset
    >>> from motionfx.presets import PRESETS_DIR         # the bundled presets' folder
    >>> preset = load_preset(PRESETS_DIR / "zoom-in.yaml")
    >>> preset.name, len(preset.schedule())
    ('zoom-in', 16)
    """
    path = Path(path).absolute()
    doc = _Doc(path)
    root = _compose(doc, path)
    _check_tree(doc, root)
    return _build(doc, root, path, check_sample)


def _compose(doc: _Doc, path: Path) -> Node:
    try:
        data = _read_bounded(path)
        if len(data) > MAX_FILE_BYTES:
            raise doc.error(
                None,
                None,
                f"the file is larger than {MAX_FILE_BYTES} bytes; a preset is a small text file",
            )
        text = data.decode("utf-8")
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
            f"{path}:1: the file is empty; a preset is a mapping with keys {', '.join(_TOP_KEYS)}"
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
    value = _core_value(doc, node, field)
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
    except ValueError:
        raise doc.error(
            node,
            field,
            f"{_shown(node.value)} is not a number Python can read "
            "(a digit-less 0b/0x prefix, or more than "
            f"{sys.get_int_max_str_digits()} digits)",
        ) from None


def _build(doc: _Doc, root: Node, path: Path, check_sample: bool) -> Preset:
    top = _keys(doc, root, None, _TOP_KEYS, _REQUIRED, what="a preset: a mapping")
    name_node = top["name"][1]
    name = _string(doc, name_node, "name")
    if not NAME_RE.fullmatch(name):
        raise doc.error(
            name_node,
            "name",
            f"{_shown(ascii(name))} is not {NAME_RULE} (the "
            "name picks the default output, out/NAME.mp4)",
        )
    description = (
        _string(doc, top["description"][1], "description", empty=True)
        if "description" in top
        else ""
    )
    if "description" in top:
        _printable(doc, top["description"][1], "description", description)

    sample_node = top["sample"][1]
    try:
        sample = (path.parent / _string(doc, sample_node, "sample")).resolve()
        problem = _sample_problem(sample) if check_sample else None
    except (OSError, ValueError) as exc:  # a NUL byte, a name the file system refuses
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise doc.error(sample_node, "sample", f"not a usable path ({reason})") from None
    if problem is not None:
        where = (
            f"{problem}: {sample}" if problem == "no such image file" else f"{sample}: {problem}"
        )
        raise doc.error(
            sample_node, "sample", f"{where} (the path is relative to the preset's folder)"
        )

    size_node = top["reference_size"][1]
    if not (isinstance(size_node, SequenceNode) and len(size_node.value) == 2):
        raise doc.error(
            size_node,
            "reference_size",
            f"must be [W, H], two positive integers, got {_describe(size_node)}",
        )
    width, height = (
        _integer(doc, n, f"reference_size[{i}]", minimum=1, what="a positive integer (pixels)")
        for i, n in enumerate(size_node.value)
    )
    for i, (node, side) in enumerate(zip(size_node.value, (width, height))):
        if side > MAX_REFERENCE_SIDE:
            raise doc.error(
                node,
                f"reference_size[{i}]",
                f"{side} pixels is larger than any image (allowed: 1 to {MAX_REFERENCE_SIDE})",
            )

    fps_node = top["fps"][1]
    fps = _number(doc, fps_node, "fps")
    if fps <= 0:
        raise doc.error(fps_node, "fps", f"must be > 0 (frames per second), got {fps:g}")

    loop = _choice(doc, top["loop"][1], "loop", LOOPS) if "loop" in top else "loop"
    method = _choice(doc, top["method"][1], "method", METHODS) if "method" in top else "green"
    options = _options(doc, top["options"][1]) if "options" in top else MappingProxyType({})
    keyframes = _frames(doc, top["frames"][1], loop)
    _check_martinsen_length(doc, top, options, keyframes)
    return Preset(
        name=name,
        description=description,
        path=path,
        sample=sample,
        reference_size=(width, height),
        fps=fps,
        loop=loop,
        method=method,
        options=options,
        keyframes=keyframes,
    )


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


def _frames(doc: _Doc, node: Node, loop: str) -> tuple[Keyframe, ...]:
    if not isinstance(node, SequenceNode):
        raise doc.error(node, "frames", f"must be a list of frames, got {_describe(node)}")
    if not node.value:
        raise doc.error(
            node,
            "frames",
            "the schedule is empty: give at least one frame (an empty frame {} is the input image)",
        )
    keyframes = []
    for i, frame_node in enumerate(node.value):
        field = f"frames[{i}]"
        line = frame_node.start_mark.line + 1
        if _is_null(frame_node):
            keyframes.append(Keyframe(None, None, 0, line))
            continue
        keys = _keys(doc, frame_node, field, _FRAME_KEYS, what="a frame: a mapping")
        flows = {
            axis: _axis(doc, keys[axis][1], f"{field}.{axis}", axis) if axis in keys else None
            for axis in _AXIS_KEYS
        }
        tween = 0
        if "tween" in keys:
            tween_node = keys["tween"][1]
            tween = _integer(
                doc,
                tween_node,
                f"{field}.tween",
                minimum=0,
                what=f"a non-negative integer (in-between frames, at most {MAX_TWEEN})",
            )
            if tween > MAX_TWEEN:
                raise doc.error(
                    tween_node,
                    f"{field}.tween",
                    f"{tween} in-between frames is more than {MAX_TWEEN}",
                )
            if i == len(node.value) - 1 and tween and loop != "loop":
                raise doc.error(
                    tween_node,
                    f"{field}.tween",
                    "the last frame has no next keyframe to tween to (allowed "
                    "only with loop: loop, where it tweens back to frames[0])",
                )
        keyframes.append(Keyframe(flows["x"], flows["y"], tween, line))
    total = sum(1 + k.tween for k in keyframes)
    if loop == "pingpong":
        total += max(0, total - 2)  # the way back, without the two end frames
    if total > MAX_FRAMES:
        how = " with tweens" + (" and pingpong" if loop == "pingpong" else "")
        raise doc.error(
            node,
            "frames",
            f"the schedule has {total} frames{how}, more than "
            f"{MAX_FRAMES} (allowed: at most {MAX_FRAMES} frames)",
        )
    return tuple(keyframes)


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


# --------------------------------------------------------------------------------------------
# Bundled presets and the user's preset path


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
    folder = Path(directory) if directory is not None else PRESETS_DIR
    if not folder.is_dir():
        raise PresetError(f"{folder}: no such preset folder")
    return sorted(
        (load_preset(p) for p in sorted(folder.glob("*.yaml"))), key=lambda preset: preset.name
    )


def preset_search_path() -> list[tuple[Path, str]]:
    """The folders a preset name is looked up in, in order, each with its origin.

    First the folders of ``MOTIONFX_PRESET_PATH`` (:data:`PRESET_PATH_VAR`) in the order
    given, their origin the folder as written; empty entries are skipped (unlike ``PATH``,
    an empty entry does not mean the current folder). Then the bundled presets and the
    bundled ``extra/`` case (Fig. 8's comparison), origin :data:`BUNDLED`. Folders that do not
    exist are kept: they simply hold nothing.
    """
    entries = os.environ.get(PRESET_PATH_VAR, "").split(os.pathsep)
    folders = [(Path(entry).expanduser(), entry) for entry in entries if entry]
    return folders + [(PRESETS_DIR, BUNDLED), (PRESETS_DIR / "extra", BUNDLED)]


@dataclass(frozen=True, slots=True)
class FoundPreset:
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


def resolve_preset(name_or_path: str | Path, *, check_sample: bool = True) -> Preset:
    """Load a preset given a path, or a name (``zoom-in``) looked up on the preset path.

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
        return load_preset(candidate, check_sample=check_sample)
    for folder, _ in preset_search_path():
        path = folder / f"{text}.yaml"
        try:
            found = path.is_file()
        except (OSError, ValueError):  # a name the file system refuses: not found there
            found = False
        if found:
            return load_preset(path, check_sample=check_sample)
    found = find_presets()
    names = sorted({entry.name for entry in found})
    bundled = sorted({entry.name for entry in found if entry.origin == BUNDLED})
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
