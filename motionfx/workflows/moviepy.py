"""MoviePy v2: motion from a preset as an effect, ``clip.with_effects([GreenMotion("zoom-in")])``.

An optional integration (``pip install 'motionfx[moviepy]'``), also importable as
``motionfx.moviepy``. The effect computes the frames MoviePy asks for as motionfx's own render
does (:func:`motionfx.render_frames`): on an image clip, schedule frame ``k`` at time
``k / fps`` (the preset's rate; the clip lasts the schedule unless it has a duration); on a
video clip, its frame ``k`` (at the clip's ``fps``) filtered with schedule frame ``k mod n``.
MoviePy's frames are RGB: the filter acts on each channel alike, so the order is kept as is.
A clip's mask is not moved with it (not yet: render an RGBA input with motionfx for that).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import MotionfxError
from ..presets import Preset, resolve_preset
from ..rendering.pipeline import layer_masks, render_frame, render_layers

try:
    from moviepy import Effect, ImageClip, VideoClip
except ImportError:  # pragma: no cover - exercised only without the extra
    Effect = object
    ImageClip = VideoClip = None


class GreenMotion(Effect):
    """A MoviePy v2 effect: the motion of ``preset`` (a name, a path, a dict or a
    :class:`~motionfx.presets.Preset`), rendered with ``method`` (default the preset's).

    Examples
    --------
    >>> import numpy as np
    >>> from moviepy import ImageClip
    >>> from motionfx.moviepy import GreenMotion
    >>> still = ImageClip(np.full((32, 48, 3), 128, np.uint8))
    >>> clip = still.with_effects([GreenMotion("zoom-in")])
    >>> clip.duration, clip.fps, clip.get_frame(0.5).shape    # 16 frames at 12 fps
    (1.3333333333333333, 12.0, (32, 48, 3))
    """

    def __init__(self, preset: Any, method: str | None = None) -> None:
        if VideoClip is None:
            raise MotionfxError(
                "GreenMotion needs MoviePy 2: pip install 'motionfx[moviepy]' (moviepy>=2)"
            )
        self.preset: Preset = resolve_preset(preset, check_sample=False)
        self.method = method or self.preset.method
        self._cache: dict[tuple[int, int], tuple] = {}

    def _plan(self, size: tuple[int, int]) -> tuple:
        if size not in self._cache:
            preset = self.preset
            schedule = preset.schedule(size)
            layers = None if preset.is_plain else preset.layer_schedules(size)
            masks = None if preset.is_plain else layer_masks(preset, size)
            self._cache[size] = (schedule, layers, masks)
        return self._cache[size]

    def frame(self, image: np.ndarray, k: int) -> np.ndarray:
        """Output frame ``k`` of the render of ``image`` (the schedule repeating)."""
        image = np.ascontiguousarray(image)
        schedule, layers, masks = self._plan((image.shape[1], image.shape[0]))
        n = len(schedule)
        options = self.preset.method_options(self.method)
        if layers is None:
            return render_frame(image, schedule[k % n], self.method, n, options)
        frames = [layer[k % n] for layer in layers]
        return render_layers(image, frames, masks, self.method, n, options)

    def apply(self, clip):
        """The clip with the motion: a new clip (MoviePy passes a copy)."""
        if isinstance(clip, ImageClip):
            fps = float(self.preset.fps)
            still = clip.get_frame(0)
            n = len(self._plan((still.shape[1], still.shape[0]))[0])
            duration = clip.duration if clip.duration is not None else n / fps
            return VideoClip(
                lambda t: self.frame(still, _index(t, fps)), duration=duration
            ).with_fps(fps)
        fps = clip.fps
        if not fps:
            raise MotionfxError("GreenMotion: the video clip has no fps; set it (with_fps)")
        return clip.transform(lambda get_frame, t: self.frame(get_frame(t), _index(t, fps)))


def _index(t: float, fps: float) -> int:
    """The frame shown at time ``t`` at ``fps``: the last one starting at or before it."""
    return max(0, math.floor(t * fps + 1e-6))
