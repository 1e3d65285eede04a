"""Camera moves rendered as views of the full-resolution input, blurred by the shutter.

A preset with ``blur: shutter``, ``camera:`` keyframes or an ``output_size`` is rendered here
(:attr:`motionfx.presets.Preset.uses_viewport`): every frame k has a map A_k from input pixels
to output pixels (:func:`frame_maps`: the camera view of the frame, or the paper's flows of the
frame composed after the fitted view), the input is sampled through it by
:class:`motionfx.engine.sampling.Viewport` (pyramid and prefilter when it shrinks), and

- ``blur: shutter``: the shutter is open for the fraction s of the frame interval, centred on
  the frame's time; frame k is the view where it opens, D_k^(−s/2)·A_k, filtered by the method
  with the flow of D_k^(s/2), which carries it to A_k blurred along the path of the exposure
  (D_k = A_k·A_(k−1)⁻¹ the step; :func:`motionfx.engine.camera.shutter_maps`); the view is
  sampled with a margin as wide as that motion, so the blur at the edges reads the content
  that enters the frame;
- ``blur: from-input``: frame k is the first frame's view filtered by the flow of
  A_k·A_0⁻¹, the paper's model (every frame filtered from the input) over the view.

A camera that turns (``rotate``) makes these maps general 2D affine ones: a move that rotates
or shears is filtered by :func:`motionfx.engine.affine.affine_green_filter` (method ``green``)
or warped by :func:`motionfx.engine.affine.exact_affine_warp` (``exact``), with the paper's
general flow (eq. 16) of the map (:func:`motionfx.engine.camera.to_affine`); a move without
rotation goes through the separable flows as before, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from fractions import Fraction

import numpy as np

from ..engine.camera import (
    flows_matrix,
    is_separable,
    rotation_of,
    shutter_maps,
    to_affine,
    to_flows,
    view_matrix,
)
from ..engine.flow import Flow1D
from ..engine.imaging import full_scale, restore_dtype, to_float
from ..engine.sampling import Viewport
from ..errors import MotionfxError
from ..presets import FrameFlow, Preset

#: The per-frame filter (``rendering.pipeline.render_frame``: a method applied to an image with
#: a frame's flows, alpha premultiplied), handed in by the pipeline that calls this module.
Filter = Callable[..., np.ndarray]


def frame_maps(
    preset: Preset,
    schedule: Sequence[FrameFlow],
    source_size: tuple[int, int],
    output_size: tuple[int, int],
) -> list[np.ndarray]:
    """A_k, input pixels to output pixels (3×3, y down), for every frame of ``schedule``
    (the preset's schedule at ``output_size``): the camera view, or the frame's flow (its
    general flow of eq. 16 when it rotates or shears) after the fitted view."""
    base = view_matrix(1.0, (0.5, 0.5), source_size, output_size, preset.fit)
    maps = []
    for frame in schedule:
        if frame.camera is not None:
            zoom, centre, rotate = frame.camera
            maps.append(view_matrix(zoom, centre, source_size, output_size, preset.fit, rotate))
        elif (flow := frame.affine_flow()) is not None:  # rotate, shear, u2, v1 (eq. 16)
            from ..engine.affine import image_affine

            mi, bi = image_affine((output_size[1], output_size[0]), *flow)
            moved = np.eye(3)
            moved[:2, :2], moved[:2, 2] = mi, bi
            maps.append(moved @ base)
        else:
            maps.append(flows_matrix(frame.x, frame.y, output_size[1]) @ base)
    return maps


def previous_map(preset: Preset, maps: Sequence[np.ndarray], k: int) -> np.ndarray:
    """The map of the frame before frame k: frame k − 1; for frame 0, the last frame of a
    loop that tweens back to the start, frame 1 of a pingpong (the way back), otherwise the
    first step continued backwards (the camera was already moving)."""
    if k > 0:
        return maps[k - 1]
    n = len(maps)
    if n == 1:
        return maps[0]
    if preset.loop == "loop" and preset.keyframes[-1].tween > 0:
        return maps[-1]
    if preset.loop == "pingpong":
        return maps[1]
    return maps[0] @ np.linalg.inv(maps[1]) @ maps[0]


def output_size_of(preset: Preset, source_size: tuple[int, int], size) -> tuple[int, int]:
    """The frames' (W, H): ``size`` (``--size``), else the preset's ``output_size``, else the
    input's."""
    return tuple(size or preset.output_size or source_size)


def _margin(move: np.ndarray, size: tuple[int, int]) -> int:
    """How far (pixels) the content at the frame's edges travels while the shutter is open."""
    w, h = size
    corners = np.array([[0, 0, 1], [w - 1, 0, 1], [0, h - 1, 1], [w - 1, h - 1, 1.0]]).T
    travel = np.abs((move @ corners) - corners)[:2].max()
    return min(int(math.ceil(travel)) + 2, max(w, h))


def shutter_frame(
    view: Viewport,
    previous: np.ndarray,
    current: np.ndarray,
    shutter: float,
    size: tuple[int, int],
    method: str,
    index: int,
    n_frames: int,
    options: dict | None,
    render_frame: Filter,
) -> np.ndarray:
    """One frame of the shutter model: the view where the shutter opens, filtered by
    ``method`` (through ``render_frame``) along the motion while it is open (module
    docstring)."""
    opened, move = shutter_maps(previous, current, shutter)
    w, h = size
    m = _margin(move, size) if shutter > 0 else 0
    shift = np.array([[1.0, 0, m], [0, 1.0, m], [0, 0, 1.0]])
    image = view.render(shift @ opened, (w + 2 * m, h + 2 * m))
    if shutter > 0:
        moved = shift @ move @ np.linalg.inv(shift)
        if is_separable(moved):
            x, y = to_flows(moved, h + 2 * m)
            image = render_frame(image, FrameFlow(x, y, index), method, n_frames, options)
        else:
            image = affine_frame(image, moved, method, index)
    return image[m : m + h, m : m + w]


#: The methods that follow a map that rotates or shears (a rotating camera).
AFFINE_METHODS = ("green", "exact")


def affine_frame(image: np.ndarray, move: np.ndarray, method: str, index: int) -> np.ndarray:
    """``image`` moved by the map ``move`` (3×3, image coordinates) that rotates or shears:
    the 2D affine Green's filter of its flow (eq. 16) for ``green``, the exact warp for
    ``exact``; a BGRA image with premultiplied alpha, as ``render_frame`` filters it.

    Raises
    ------
    MotionfxError
        For another method, or a map the 2D filter cannot take (naming the frame).
    """
    from ..engine.affine import affine_green_filter, exact_affine_warp

    if method not in AFFINE_METHODS:
        raise MotionfxError(
            f"frame {index}: method {method} cannot follow a camera that turns (rotate); "
            f"allowed: {', '.join(AFFINE_METHODS)}"
        )
    A, b = to_affine(move, image.shape[0])
    op = affine_green_filter if method == "green" else exact_affine_warp

    def run(img: np.ndarray) -> np.ndarray:
        try:
            return op(img, A, b)
        except ValueError as exc:
            raise MotionfxError(f"frame {index}: {exc}") from None

    if image.ndim == 3 and image.shape[2] == 4:  # premultiplied, as render_frame does
        scale = full_scale(image.dtype)
        img = to_float(image)
        alpha = img[..., 3:4] / scale
        out = run(np.concatenate([img[..., :3] * alpha, img[..., 3:4]], axis=-1))
        a = np.clip(out[..., 3:4] / scale, 0.0, 1.0)
        seen = a >= 1.0 / 255.0
        colour = np.where(seen, np.clip(out[..., :3] / np.where(seen, a, 1.0), 0.0, scale), 0.0)
        return restore_dtype(np.concatenate([colour, a * scale], axis=-1), image.dtype)
    return run(image)


def from_input_frame(
    base: np.ndarray,
    base_map: np.ndarray,
    current: np.ndarray,
    method: str,
    index: int,
    n_frames: int,
    options: dict | None,
    render_frame: Filter,
) -> np.ndarray:
    """One frame of the paper's model over a view: ``base`` (the first frame's view, sampled
    through ``base_map``) filtered by the whole flow of A_k·A_base⁻¹."""
    composed = current @ np.linalg.inv(base_map)
    if not is_separable(composed):
        turn = rotation_of(composed)
        if abs(turn) > 90.0:
            raise MotionfxError(
                f"frame {index}: the view has turned {turn:.6g} degrees from the first frame's; "
                "with blur: from-input it must stay within 90 degrees (use blur: shutter)"
            )
        return affine_frame(base, composed, method, index)
    try:
        x, y = to_flows(composed, base.shape[0])
    except ValueError as exc:
        raise MotionfxError(
            f"frame {index}: {exc}; with blur: from-input a zoom must stay within 0.17 to 3 "
            "times the first frame's (use blur: shutter)"
        ) from None
    return render_frame(base, FrameFlow(x, y, index), method, n_frames, options)


def camera_frames(
    preset: Preset,
    frames,
    method: str,
    size: tuple[int, int] | None,
    render_frame: Filter,
    only: int | None = None,
) -> Iterator[tuple[np.ndarray, Fraction | None]]:
    """The frames of a viewport preset from ``frames``, (input image, time) pairs at full
    resolution (a still repeated, or a video's frames): one per schedule entry, the schedule
    repeating over a video, each filtered by ``render_frame``. With ``only``, just output
    frame ``only``."""
    if not preset.is_plain:
        raise MotionfxError(
            f"{preset.name}: blur: shutter, camera: and output_size need a preset without "
            "layers or regions"
        )
    options = preset.method_options(method)
    cache: dict = {}
    for k, (image, t) in enumerate(frames):
        if only is not None and k < only:
            continue
        key = id(image)
        if key not in cache:  # a still comes back as the same array: one pyramid
            source_size = (image.shape[1], image.shape[0])
            out = output_size_of(preset, source_size, size)
            schedule = preset.schedule(out)
            maps = frame_maps(preset, schedule, source_size, out)
            view = Viewport(image)
            cache.clear()
            cache[key] = (view, out, schedule, maps)
        view, out, schedule, maps = cache[key]
        n = len(schedule)
        i = k % n
        if preset.blur == "shutter":
            frame = shutter_frame(
                view,
                previous_map(preset, maps, i),
                maps[i],
                preset.shutter,
                out,
                method,
                i,
                n,
                options,
                render_frame,
            )
        else:
            base_map = maps[0]
            if "base" not in cache:
                cache["base"] = view.render(base_map, out)
            frame = from_input_frame(
                cache["base"], base_map, maps[i], method, i, n, options, render_frame
            )
        yield frame, t
        if only is not None:
            return


def camera_table(preset: Preset, size: tuple[int, int] | None = None) -> list[tuple]:
    """Each frame of a ``camera:`` preset beside the paper's flows it converts to: (frame,
    zoom, centre x and y in pixels of the reference image (y down), rotate in degrees, the x
    flow and the y flow (y up) of A_k·A_0⁻¹ in pixels of the output, or None where a zoom is
    beyond the range of eq. 9 or the map turns), the output being ``size``, else
    ``output_size``, else ``reference_size``.

    Examples
    --------
    >>> from motionfx import resolve_preset
    >>> rows = camera_table(resolve_preset("dolly-in"), (640, 360))
    >>> frame, zoom, cx, cy, rotate, x, y = rows[-1]
    >>> round(zoom, 3), round(cx), round(cy), rotate, round(x.u1, 3), round(y.u1, 3)
    (2.0, 2400, 1000, 0.0, 1.0, 1.0)
    """
    out = output_size_of(preset, preset.reference_size, size)
    schedule = preset.schedule(out)
    maps = frame_maps(preset, schedule, preset.reference_size, out)
    first = np.linalg.inv(maps[0])
    w, h = preset.reference_size
    rows: list[tuple] = []
    for frame, current in zip(schedule, maps):
        zoom, (cx, cy), rotate = frame.camera or (1.0, (0.5, 0.5), 0.0)
        composed = current @ first
        composed[np.abs(composed) < 1e-9] = 0.0  # the rounding of an identity
        try:
            flows: tuple[Flow1D, Flow1D] | tuple[None, None] = to_flows(composed, out[1])
        except ValueError:
            flows = (None, None)
        rows.append((frame, zoom, cx * w, cy * h, rotate, *flows))
    return rows
