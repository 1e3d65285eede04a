"""The schedule: keyframes expanded into one flow per output frame (tweening, looping, size
scaling), as :meth:`motionfx.presets.Preset.schedule` documents."""

from __future__ import annotations

import math

from ..flow import Flow1D
from .model import FrameFlow, Preset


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


def expand(preset: Preset, size: tuple[int, int] | None = None) -> list[FrameFlow]:
    """The per-frame flows of ``preset`` at ``size`` (:meth:`Preset.schedule` documents the
    rules)."""
    scale_x, scale_y = preset._scales(size)
    frames: list[tuple[Flow1D | None, Flow1D | None, int | None]] = []
    count = len(preset.keyframes)
    for k, key in enumerate(preset.keyframes):
        frames.append((key.x, key.y, k))
        if key.tween:
            nxt = preset.keyframes[(k + 1) % count]
            for j in range(1, key.tween + 1):
                t = j / (key.tween + 1)
                frames.append((_tween_flow(key.x, nxt.x, t), _tween_flow(key.y, nxt.y, t), None))
    if preset.loop == "pingpong":
        frames = frames + frames[-2:0:-1]
    return [
        FrameFlow(_scaled(x, scale_x), _scaled(y, scale_y), i, k)
        for i, (x, y, k) in enumerate(frames)
    ]
