"""What a schedule is made of: the :class:`Keyframe` entries a preset gives and the
:class:`FrameFlow` of each output frame that :mod:`.schedule` makes of them."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..engine.flow import Flow1D

if TYPE_CHECKING:  # NumPy is imported where it is used: `motionfx --version` needs none
    import numpy as np

#: A camera view: (zoom, (cx, cy), rotate), the zoom over the fitted view, the source point at
#: the centre of the output as fractions of the source's width and height (y down), and how far
#: the picture is turned, degrees counter-clockwise on the screen.
View = tuple[float, tuple[float, float], float]


@dataclass(frozen=True, slots=True)
class Affine:
    """The non-separable part of a frame's flow (eq. 16), beside its x and y flows.

    ``u2`` (dU/dy) and ``v1`` (dV/dx) complete A = [[u1, u2], [v1, v2]] of eq. (16), about the
    paper's origin as u1 and v2 are; ``rotate`` (degrees, counter-clockwise with y up) and
    ``shear`` (degrees: the verticals lean right by this angle, x' = x + tan(shear)·(y − cy))
    are applied after that flow, about ``center`` (x, y) in the paper's frame: the frame moves
    by T = R_c(rotate) ∘ S_c(shear) ∘ (p ↦ p + b + A·p). ``center`` is None only when
    ``rotate`` and ``shear`` are 0 (it then does not matter).
    """

    u2: float = 0.0
    v1: float = 0.0
    rotate: float = 0.0
    shear: float = 0.0
    center: tuple[float, float] | None = None

    @property
    def is_zero(self) -> bool:
        """No cross term, no rotation, no shear: the frame's flow is separable."""
        return self.u2 == 0.0 and self.v1 == 0.0 and self.rotate == 0.0 and self.shear == 0.0


def compose_affine(
    x: Flow1D | None, y: Flow1D | None, affine: Affine
) -> tuple[tuple[tuple[float, float], tuple[float, float]], tuple[float, float]]:
    """(A, b) of eq. (16), paper frame, of the flows x, y with ``affine`` (rule in
    :class:`Affine`), as plain floats.

    Examples
    --------
    >>> from motionfx.presets.keyframes import Affine, compose_affine
    >>> A, b = compose_affine(None, None, Affine(rotate=90.0, center=(1.0, 0.0)))
    >>> [[round(v, 12) + 0.0 for v in row] for row in A], [round(v, 12) + 0.0 for v in b]
    ([[-1.0, -1.0], [1.0, -1.0]], [1.0, -1.0])
    """
    u0, u1 = (x.u0, x.u1) if x is not None else (0.0, 0.0)
    v0, v2 = (y.u0, y.u1) if y is not None else (0.0, 0.0)
    # M16 = I + A16, b16: the flow of eq. (16) itself
    m = ((1.0 + u1, affine.u2), (affine.v1, 1.0 + v2))
    b = (u0, v0)
    if affine.rotate != 0.0 or affine.shear != 0.0:
        assert affine.center is not None
        cx, cy = affine.center
        t = math.radians(affine.rotate)
        c, s = math.cos(t), math.sin(t)
        k = math.tan(math.radians(affine.shear))
        g = ((c, c * k - s), (s, s * k + c))  # R·S: rotation after the shear
        m = tuple(  # type: ignore[assignment]
            tuple(g[i][0] * m[0][j] + g[i][1] * m[1][j] for j in range(2)) for i in range(2)
        )
        d = (b[0] - cx, b[1] - cy)
        b = (cx + g[0][0] * d[0] + g[0][1] * d[1], cy + g[1][0] * d[0] + g[1][1] * d[1])
    A = ((m[0][0] - 1.0, m[0][1]), (m[1][0], m[1][1] - 1.0))
    return A, b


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
    ``y`` are None); ``affine`` its rotation, shear and cross terms (:class:`Affine`), None
    when it has none.
    """

    x: Flow1D | None
    y: Flow1D | None
    tween: int = 0
    line: int = 0
    ease: str = "linear"
    at: float | None = None
    camera: View | None = None
    affine: Affine | None = None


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
    affine : Affine or None
        The frame's rotation, shear and cross terms u2, v1 (:class:`Affine`), in pixels of
        the rendered size; None when the flow is separable (:meth:`affine_flow`).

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
    affine: Affine | None = None

    @property
    def is_identity(self) -> bool:
        """True when neither axis moves: the frame is the input image itself."""
        return (
            self.camera is None
            and (self.affine is None or self.affine.is_zero)
            and all(flow is None or flow.is_identity for flow in (self.x, self.y))
        )

    def affine_flow(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(A, b) of eq. (16) (paper frame, pixels of the rendered size) when the frame
        rotates, shears or has u2 or v1 (:func:`compose_affine`); None for a separable flow,
        which its ``x`` and ``y`` describe."""
        if self.affine is None or self.affine.is_zero:
            return None
        A, b = compose_affine(self.x, self.y, self.affine)
        import numpy as np

        return np.array(A, np.float64), np.array(b, np.float64)
