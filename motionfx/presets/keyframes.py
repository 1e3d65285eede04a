"""What a schedule is made of: the :class:`Keyframe` entries a preset gives and the
:class:`FrameFlow` of each output frame that :mod:`.schedule` makes of them."""

from __future__ import annotations

from dataclasses import dataclass

from ..engine.flow import Flow1D

#: A camera view: (zoom, (cx, cy), rotate), the zoom over the fitted view, the source point at
#: the centre of the output as fractions of the source's width and height (y down), and how far
#: the picture is turned, degrees counter-clockwise on the screen.
View = tuple[float, tuple[float, float], float]


@dataclass(frozen=True, slots=True)
class Keyframe:
    """One entry of a preset's ``frames`` list, validated.

    ``x`` and ``y`` are None when the frame does not move along that axis (``y`` is in the
    paper's y-up frame: its u0 is v0 and its u1 is v2); ``tween`` is the number of in-between
    frames interpolated from this frame to the next (given, or resolved from the next
    keyframe's ``at``); ``line`` is its 1-based line in the file; ``ease`` the easing of the
    tween that leads *to* this keyframe (:data:`motionfx.presets.schedule.EASES`); ``at`` the
    time in seconds the file gave it, None when placed by the previous keyframe's ``tween``;
    ``camera`` its view (:data:`View`) when the frame is given as ``camera:`` (then ``x`` and
    ``y`` are None).
    """

    x: Flow1D | None
    y: Flow1D | None
    tween: int = 0
    line: int = 0
    ease: str = "linear"
    at: float | None = None
    camera: View | None = None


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
        in-between (or a layer's last frame held).
    time : float
        When the frame is shown, in seconds from the first: ``index / fps``.
    camera : (zoom, (cx, cy), rotate) or None
        The frame's camera view (:data:`View`) in a preset of ``camera:`` keyframes, eased
        between them (zoom geometrically, centre and angle linearly); None otherwise.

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
    time: float = 0.0
    camera: View | None = None

    @property
    def is_identity(self) -> bool:
        """True when neither axis moves: the frame is the input image itself."""
        return self.camera is None and all(
            flow is None or flow.is_identity for flow in (self.x, self.y)
        )
