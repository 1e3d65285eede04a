"""The schedule: keyframes expanded into one flow per output frame (tweening, easing, times,
looping, layers, size scaling), as :meth:`motionfx.presets.Preset.schedule` documents.

Time: frame i of a schedule is shown at i/fps seconds. A keyframe is placed either by the
previous keyframe's ``tween`` count (it comes ``tween + 1`` frames after it) or by its own
``at`` (seconds from the first frame, ``1.5s`` or ``1.5``): on frame round(at·fps), halves
rounding up, the previous keyframe's tween then being the frames in between. Both may be
given when they agree; a contradiction, a time that is not after the previous keyframe's
frame, and an ``at`` on ``frames[0]`` other than 0 are refused (:func:`place_keyframes`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from types import MappingProxyType

from yaml.nodes import Node, ScalarNode

from ..engine.camera import interpolate_view
from ..engine.flow import Flow1D
from .fields import _TAG, MAX_FRAMES, _describe, _number, _shown
from .keyframes import Affine, FrameFlow, Keyframe
from .loading import _Doc


def _in_out(t: float) -> float:
    return 2.0 * t * t if t < 0.5 else 1.0 - 2.0 * (1.0 - t) ** 2


#: The easings of a tween, t in [0, 1] -> [0, 1], each monotone with ease(0) = 0 and
#: ease(1) = 1 (so a tween stays between its keyframes): quadratic in, out and in-out, and
#: the half cosine.
EASES: Mapping[str, Callable[[float], float]] = MappingProxyType(
    {
        "linear": lambda t: t,
        "in": lambda t: t * t,
        "out": lambda t: 1.0 - (1.0 - t) ** 2,
        "in-out": _in_out,
        "sine": lambda t: 0.5 - 0.5 * math.cos(math.pi * t),
    }
)
_SECONDS_RE = re.compile(r"\s*([-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?)\s*s\s*$")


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
    """``flow`` written for the reference size, on an image ``scale`` times as large.

    Pixel centres map as x ↦ (x + ½)·s − ½ (the resize convention: the image's edges, not
    its first and last centres, correspond), and displacements scale by s, so
    U'(x') = s·U(x) gives u1' = u1 and u0' = s·u0 − u1·(s − 1)/2: the fixed point
    x_U' = (x_U + ½)·s − ½.
    """
    if flow is None or scale == 1.0:
        return flow
    return Flow1D(flow.u0 * scale - flow.u1 * (scale - 1.0) * 0.5 + 0.0, flow.u1)


def _tween_affine(a: Affine | None, b: Affine | None, t: float) -> Affine | None:
    """The rotation, shear and cross terms a fraction t of the way from a to b: each linear
    (an absent one counts as 0), the centre linear between the ends' centres, an end that
    neither rotates nor shears taking the other end's."""
    if a is None and b is None:
        return None
    a = a or Affine()
    b = b or Affine()
    ca = a.center if a.center is not None else b.center
    cb = b.center if b.center is not None else ca
    center = None
    if ca is not None and cb is not None:
        center = (ca[0] + t * (cb[0] - ca[0]) + 0.0, ca[1] + t * (cb[1] - ca[1]) + 0.0)

    def lerp(p: float, q: float) -> float:
        return p + t * (q - p) + 0.0

    rotate, shear = lerp(a.rotate, b.rotate), lerp(a.shear, b.shear)
    turns = rotate != 0.0 or shear != 0.0
    return Affine(lerp(a.u2, b.u2), lerp(a.v1, b.v1), rotate, shear, center if turns else None)


def _scaled_frame(x, y, affine: Affine | None, scales: tuple[float, float]):
    """(x, y, affine) written for the reference size, on an image ``scales`` = (sx, sy)
    times as large: x and y as :func:`_scaled`; u2 and v1 are coefficients, scaled as the
    coordinates are (u2·sx/sy, v1·sy/sx, their share of u0 and v0 with them); ``rotate`` and
    ``shear`` are angles and keep them, about the centre scaled as a fixed point is."""
    sx, sy = scales
    x, y = _scaled(x, sx), _scaled(y, sy)
    if affine is None or (sx == 1.0 and sy == 1.0):
        return x, y, affine
    # U'(x', y') = sx·U(x, y), x = (x' + 1/2)/sx - 1/2: u2 adds u2·(sx/sy)·(1 - sy)/2 to u0
    du0 = affine.u2 * (sx / sy) * (1.0 - sy) * 0.5
    dv0 = affine.v1 * (sy / sx) * (1.0 - sx) * 0.5
    if du0:
        x = Flow1D((x.u0 if x else 0.0) + du0 + 0.0, x.u1 if x else 0.0)
    if dv0:
        y = Flow1D((y.u0 if y else 0.0) + dv0 + 0.0, y.u1 if y else 0.0)
    center = affine.center
    if center is not None:
        center = ((center[0] + 0.5) * sx - 0.5 + 0.0, (center[1] + 0.5) * sy - 0.5 + 0.0)
    scaled = Affine(
        affine.u2 * sx / sy + 0.0, affine.v1 * sy / sx + 0.0, affine.rotate, affine.shear, center
    )
    return x, y, scaled


def parse_at(doc: _Doc, node: Node, field: str) -> float:
    """An ``at`` time: ``1.5s`` (a string with an ``s`` suffix) or a plain number of seconds,
    finite and >= 0."""
    if isinstance(node, ScalarNode) and node.tag == _TAG + "str":
        match = _SECONDS_RE.fullmatch(node.value)
        if match is None:
            raise doc.error(
                node,
                field,
                f"{_shown(node.value)!r} is not a time (allowed: seconds, as 1.5s or 1.5)",
            )
        value = float(match.group(1))
        if not math.isfinite(value):
            raise doc.error(node, field, f"must be a finite time, got {_shown(node.value)}")
    elif isinstance(node, ScalarNode) and node.tag in (_TAG + "int", _TAG + "float"):
        value = _number(doc, node, field)
    else:
        raise doc.error(
            node, field, f"must be a time in seconds (1.5s or 1.5), got {_describe(node)}"
        )
    if value < 0.0:
        raise doc.error(node, field, f"{value:g} s is before the start (allowed: >= 0)")
    return value + 0.0


def place_keyframes(
    doc: _Doc,
    nodes: list[Node],
    field: str,
    fps: float,
    tweens: list[int | None],
    tween_nodes: list[Node | None],
    ats: list[float | None],
    at_nodes: list[Node | None],
) -> list[int]:
    """The tween of every keyframe, from the given ``tween`` counts and ``at`` times (the
    module docstring gives the rule); a keyframe without either follows the previous one
    directly (tween 0)."""
    resolved = [t or 0 for t in tweens]
    position = 0  # frame of the current keyframe
    for i, at in enumerate(ats):
        if at is None:
            if i:
                position += resolved[i - 1] + 1
            continue
        node = at_nodes[i]
        frames = at * fps
        if not frames <= MAX_FRAMES:
            raise doc.error(
                node,
                f"{field}[{i}].at",
                f"{at:g} s is frame {frames:.6g} at {fps:g} fps, beyond {MAX_FRAMES} frames "
                f"(allowed: at most {MAX_FRAMES / fps:.6g} s)",
            )
        frame = math.floor(frames + 0.5)
        if i == 0:
            if frame != 0:
                raise doc.error(
                    node,
                    f"{field}[0].at",
                    f"{at:g} s is frame {frame}: the first keyframe is frame 0 (allowed: at 0)",
                )
            continue
        if frame <= position:
            raise doc.error(
                node,
                f"{field}[{i}].at",
                f"{at:g} s (frame {frame} at {fps:g} fps) is not after {field}[{i - 1}] at "
                f"frame {position} ({position / fps:.6g} s): times must increase by at least "
                f"one frame, 1/fps = {1 / fps:.6g} s",
            )
        need = frame - position - 1
        given = tweens[i - 1]
        if given is not None and given != need:
            raise doc.error(
                tween_nodes[i - 1],
                f"{field}[{i - 1}].tween",
                f"tween: {given} contradicts {field}[{i}].at: {at:g} s (frame {frame}), which "
                f"needs tween: {need}; give one of them",
            )
        resolved[i - 1] = need
        position = frame
    return resolved


def expand(
    layer_keyframes: Sequence[tuple[Keyframe, ...]],
    loop: str,
    fps: float,
    scales: tuple[float, float] = (1.0, 1.0),
    length: int | None = None,
    repeat: int = 1,
) -> list[list[FrameFlow]]:
    """The per-frame flows of every layer (its keyframes), all of one length (at least
    ``length``: a ``duration``), scaled by ``scales`` (x, y), the whole ``repeat`` times
    (:meth:`Preset.schedule` and :meth:`Preset.layer_schedules` document the rules)."""
    layers = [_frames(keyframes) for keyframes in layer_keyframes]
    length = max([len(frames) for frames in layers] + [length or 0])
    schedules = []
    for frames in layers:
        last = frames[-1]
        held = frames + [(last[0], last[1], None, last[3], last[4])] * (length - len(frames))
        if loop == "pingpong":
            held = held + held[-2:0:-1]
        held = held * repeat
        schedule = []
        for i, (x, y, k, view, affine) in enumerate(held):
            x, y, affine = _scaled_frame(x, y, affine, scales)
            schedule.append(FrameFlow(x, y, i, k, i / fps, view, affine))
        schedules.append(schedule)
    return schedules


def _frames(keyframes: tuple[Keyframe, ...]) -> list[tuple]:
    """One layer's (x, y, keyframe index, camera view, affine) per frame, tweens eased,
    before scaling."""
    frames: list[tuple] = []
    count = len(keyframes)
    for k, key in enumerate(keyframes):
        frames.append((key.x, key.y, k, key.camera, key.affine))
        if key.tween:
            nxt = keyframes[(k + 1) % count]
            ease = EASES[nxt.ease]
            for j in range(1, key.tween + 1):
                t = ease(j / (key.tween + 1))
                view = None
                if key.camera is not None and nxt.camera is not None:
                    view = interpolate_view(key.camera, nxt.camera, t)
                frames.append(
                    (
                        _tween_flow(key.x, nxt.x, t),
                        _tween_flow(key.y, nxt.y, t),
                        None,
                        view,
                        _tween_affine(key.affine, nxt.affine, t),
                    )
                )
    return frames
