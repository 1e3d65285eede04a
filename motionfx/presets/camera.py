"""The fields of camera moves: ``blur``, ``shutter``, ``output_size``, ``fit``, ``duration``,
``repeat`` and the ``camera:`` of a keyframe, parsed from composed YAML nodes with one-line
errors naming file, line and field (``motionfx/data/presets/README.md`` documents them).

``camera: {zoom: Z, center: [x, y]}``: ``zoom`` is the magnification over the fitted view
(1: the whole source framed by ``fit``), ``center`` the source point at the centre of the
output, in pixels of the ``reference_size`` image (x right, y down, (0, 0) the top-left corner
of the image, as image editors show it) or, when both values lie within [0, 1], as fractions
of its width and height. Both are stored as fractions, so the same preset frames any input of
the same aspect. ``rotate`` is how far the picture is turned about the output's centre, in
degrees counter-clockwise on the screen (the camera rolls clockwise), tweened linearly on the
eased time like the centre; a frame's step may turn it by at most :data:`MAX_ROLL_STEP` degrees
(:func:`check_roll_speed`).
"""

from __future__ import annotations

import math
import re

from yaml.nodes import Node, ScalarNode, SequenceNode

from .fields import _TAG, MAX_REFERENCE_SIDE, _describe, _integer, _keys, _number, _shown
from .keyframes import View
from .loading import _Doc

BLURS = ("from-input", "shutter")
#: Largest zoom of a camera keyframe (and smallest, 1/MAX_ZOOM): a typo cannot ask for a view
#: a million times the source.
MAX_ZOOM = 1000.0
#: Largest ``repeat``.
MAX_REPEAT = 1000
CAMERA_KEYS = ("zoom", "center", "rotate")
#: Largest ``rotate`` of a camera keyframe, degrees either way (ten turns): bounds a typo.
MAX_ROLL = 3600.0
#: Largest turn of the picture from one frame to the next, degrees: the 2D affine filter's
#: bound (a quarter turn per frame, :data:`motionfx.engine.affine.MAX_ROTATION`, which a test
#: keeps equal; not imported, so that loading presets needs no NumPy); beyond it a turn's
#: direction is no longer what the frames show.
MAX_ROLL_STEP = 90.0
_FRACTION_RE = re.compile(r"\s*(\d+(\.\d*)?)\s*(/\s*(\d+(\.\d*)?)|%)\s*$")
_DEGREES_RE = re.compile(r"\s*(\d+(\.\d*)?)\s*(deg|°)\s*$")
_NUMBER = re.compile(r"\s*[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?\s*")


SHUTTER_ALLOWED = "an angle 0 to 360 (180, 180deg) or a fraction (1/2, 50%)"


def shutter_fraction(text: str) -> float:
    """A shutter written as text, ``180``, ``180deg``, ``1/2`` or ``50%``, as the fraction of
    the frame interval it is open (0 to 1). A bare number is an angle in degrees; one between
    0 and 1 (exclusive) is refused, since ``0.5`` would be half a degree, which is not what
    anyone writing it means.

    Raises
    ------
    ValueError
        With the reason, in words.

    Examples
    --------
    >>> shutter_fraction("180"), shutter_fraction("1/4"), shutter_fraction("50%")
    (0.5, 0.25, 0.5)
    """
    text = str(text)
    degrees = _DEGREES_RE.fullmatch(text)
    fraction = _FRACTION_RE.fullmatch(text)
    if degrees:
        value = float(degrees.group(1)) / 360.0
    elif fraction and fraction.group(3) == "%":
        value = float(fraction.group(1)) / 100.0
    elif fraction:
        den = float(fraction.group(4))
        if den == 0:
            raise ValueError(f"{_shown(text)!r} divides by 0 ({SHUTTER_ALLOWED})")
        value = float(fraction.group(1)) / den
    elif _NUMBER.fullmatch(text):
        angle = float(text)
        if 0.0 < angle < 1.0:
            raise ValueError(
                f"{angle:g} is read as {angle:g} degrees; write a fraction as 1/2 or 50% "
                "(or the angle, 180)"
            )
        value = angle / 360.0
    else:
        raise ValueError(f"{_shown(text)!r} is not {SHUTTER_ALLOWED}")
    if not (math.isfinite(value) and 0.0 <= value <= 1.0):
        raise ValueError(f"{_shown(text)} is outside 0 to 360 degrees (0 to 1): {SHUTTER_ALLOWED}")
    return value + 0.0


def parse_shutter(doc: _Doc, node: Node, field: str = "shutter") -> float:
    """``shutter``: :func:`shutter_fraction` of a number or a string node."""
    if isinstance(node, ScalarNode) and node.tag == _TAG + "str":
        text = node.value
    else:
        text = repr(_number(doc, node, field))  # a number (bool, list... refused there)
    try:
        return shutter_fraction(text)
    except ValueError as exc:
        raise doc.error(node, field, str(exc)) from None


def parse_output_size(doc: _Doc, node: Node, field: str = "output_size") -> tuple[int, int]:
    """``output_size: [W, H]``, two positive integers."""
    if not (isinstance(node, SequenceNode) and len(node.value) == 2):
        raise doc.error(
            node, field, f"must be [W, H], two positive integers, got {_describe(node)}"
        )
    width, height = (
        _integer(doc, n, f"{field}[{i}]", minimum=1, what="a positive integer (pixels)")
        for i, n in enumerate(node.value)
    )
    for i, (n, side) in enumerate(zip(node.value, (width, height))):
        if side > MAX_REFERENCE_SIDE:
            raise doc.error(
                n,
                f"{field}[{i}]",
                f"{side} pixels is too large (allowed: 1 to {MAX_REFERENCE_SIDE})",
            )
    return width, height


def parse_repeat(doc: _Doc, node: Node, field: str = "repeat") -> int:
    """``repeat: N``: the schedule played N times (1 to :data:`MAX_REPEAT`)."""
    value = _integer(doc, node, field, minimum=1, what=f"an integer 1 to {MAX_REPEAT}")
    if value > MAX_REPEAT:
        raise doc.error(
            node, field, f"{value} is more than {MAX_REPEAT} (allowed: 1 to {MAX_REPEAT})"
        )
    return value


def parse_camera(doc: _Doc, node: Node, field: str, reference_size: tuple[int, int]) -> View:
    """A keyframe's ``camera: {zoom, center, rotate}`` as a :data:`View` (centre in
    fractions, rotate in degrees)."""
    keys = _keys(doc, node, field, CAMERA_KEYS, what="a camera: a mapping")
    rotate = 0.0
    if "rotate" in keys:
        rotate = _number(doc, keys["rotate"][1], f"{field}.rotate")
        if not abs(rotate) <= MAX_ROLL:
            raise doc.error(
                keys["rotate"][1],
                f"{field}.rotate",
                f"{rotate:g} degrees is more than ten turns (allowed: -{MAX_ROLL:g} to "
                f"{MAX_ROLL:g}; positive turns the picture counter-clockwise)",
            )
    zoom = 1.0
    if "zoom" in keys:
        zoom = _number(doc, keys["zoom"][1], f"{field}.zoom")
        if not 1.0 / MAX_ZOOM <= zoom <= MAX_ZOOM:
            raise doc.error(
                keys["zoom"][1],
                f"{field}.zoom",
                f"{zoom:g} is not a zoom factor (allowed: {1 / MAX_ZOOM:g} to {MAX_ZOOM:g}; "
                "1 shows the whole fitted source)",
            )
    center = (0.5, 0.5)
    if "center" in keys:
        cnode = keys["center"][1]
        if not (isinstance(cnode, SequenceNode) and len(cnode.value) == 2):
            raise doc.error(
                cnode,
                f"{field}.center",
                f"must be [x, y] in image pixels (y down) or fractions, got {_describe(cnode)}",
            )
        values = [_number(doc, n, f"{field}.center[{i}]") for i, n in enumerate(cnode.value)]
        width, height = reference_size
        if all(0.0 <= v <= 1.0 for v in values):
            center = (values[0], values[1])
        else:
            for i, (v, side) in enumerate(zip(values, (width, height))):
                if not -side <= v <= 2 * side:
                    raise doc.error(
                        cnode.value[i],
                        f"{field}.center[{i}]",
                        f"{v:g} pixels is far outside the {width}x{height} reference image "
                        f"(allowed: -{side} to {2 * side}, or fractions 0 to 1)",
                    )
            center = (values[0] / width, values[1] / height)
    return zoom + 0.0, (center[0] + 0.0, center[1] + 0.0), rotate + 0.0


def check_roll_speed(doc: _Doc, nodes, field: str, keyframes, loop: str) -> None:
    """Refuse a camera that turns by more than :data:`MAX_ROLL_STEP` degrees from one frame to
    the next (after easing), naming the ``rotate`` of the keyframe the too-fast tween leads
    to. ``nodes`` are the ``frames`` list's nodes, ``keyframes`` the keyframes built of them."""
    from .schedule import EASES

    count = len(keyframes)
    for k, key in enumerate(keyframes):
        last = k == count - 1
        if key.camera is None or (last and not (loop == "loop" and key.tween > 0)):
            continue  # the last keyframe leads nowhere (a loop without a tween jumps: a cut)
        j = (k + 1) % count
        nxt = keyframes[j]
        turn = nxt.camera[2] - key.camera[2]
        if turn == 0.0:
            continue
        ease = EASES[nxt.ease]
        n = key.tween + 1
        times = [ease(i / n) for i in range(n + 1)]
        step = abs(turn) * max(abs(b - a) for a, b in zip(times, times[1:]))
        if step > MAX_ROLL_STEP + 1e-9:
            target = _rotate_node(nodes[j]) or nodes[j]
            raise doc.error(
                target,
                f"{field}[{j}].camera.rotate",
                f"the camera turns {step:.6g} degrees in one frame on the way here from "
                f"{field}[{k}] ({turn:g} degrees in {n} step{'s' if n > 1 else ''}, ease "
                f"{nxt.ease}); allowed: "
                f"at most {MAX_ROLL_STEP:g} per frame (add frames: tween or at)",
            )


def _rotate_node(frame_node: Node) -> Node | None:
    """The value node of ``camera: {rotate}`` in a keyframe's node, None without one."""
    for key, value in getattr(frame_node, "value", ()) or ():
        if getattr(key, "value", None) == "camera":
            for k2, v2 in getattr(value, "value", ()) or ():
                if getattr(k2, "value", None) == "rotate":
                    return v2
    return None


def duration_frames(doc: _Doc, node: Node, seconds: float, fps: float, maximum: int) -> int:
    """The frame count of ``duration``: round(duration × fps), at least 1 and at most
    ``maximum``."""
    frames = seconds * fps
    if not 0.5 <= frames <= maximum:
        raise doc.error(
            node,
            "duration",
            f"{seconds:g} s is {frames:.6g} frames at {fps:g} fps (allowed: 1 to {maximum} frames)",
        )
    return int(math.floor(frames + 0.5))
