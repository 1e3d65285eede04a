"""The preset model: :class:`Preset` (validated, immutable) and its :class:`Layer` list; their
:class:`Keyframe` entries and the :class:`FrameFlow` of each output frame are defined in
:mod:`.keyframes`, below the schedule that turns the one into the other."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from types import MappingProxyType

from .keyframes import FrameFlow, Keyframe
from .regions import Region
from .schedule import expand


@dataclass(frozen=True)
class Layer:
    """One entry of a preset's ``layers`` (or the preset itself, when it has none).

    Attributes
    ----------
    name : str
        As given, or ``layers[i]``; empty for a preset without ``layers``.
    region : Region or None
        Where the layer's effect applies; None: the whole frame.
    keyframes : tuple of Keyframe
        The layer's schedule.
    """

    name: str
    region: Region | None
    keyframes: tuple[Keyframe, ...]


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
        The first layer's keyframes (the preset's ``frames`` when it has no ``layers``).
    layers : tuple of Layer
        Every layer, composited in order; a preset without ``layers`` is one layer holding its
        ``frames`` and ``region``.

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
    layers: tuple[Layer, ...] = ()

    def __post_init__(self) -> None:
        if not self.layers:  # built from keyframes alone: one layer over the whole frame
            object.__setattr__(self, "layers", (Layer("", None, self.keyframes),))

    def __reduce__(self):
        """Pickled with its read-only option mappings as dicts (a mappingproxy does not
        pickle), so that a Dask task receives the preset read once, not its path to read
        again (a FIFO or ``/dev/stdin`` preset cannot be read twice)."""
        state = {f.name: getattr(self, f.name) for f in fields(self)}
        state["options"] = {m: dict(o) for m, o in self.options.items()}
        return (_rebuild_preset, (state,))

    @property
    def is_plain(self) -> bool:
        """One layer over the whole frame: each output frame is the filtered input itself."""
        return len(self.layers) == 1 and self.layers[0].region is None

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
            Easing: the tween leading to a keyframe with ``ease`` runs at t' = ease(t)
            instead of t (:data:`motionfx.presets.schedule.EASES`). Times: frame i is shown
            at i/fps s; a keyframe's ``at`` places it on frame round(at·fps).
            Layers: this is the first layer's schedule; every layer's is
            :meth:`layer_schedules`, all of the same length.
        """
        return self.layer_schedules(size)[0]

    def layer_schedules(self, size: tuple[int, int] | None = None) -> list[list[FrameFlow]]:
        """One schedule per layer (as :meth:`schedule`), all as long as the longest: a
        shorter layer holds its last frame (``keyframe`` None on the held frames). With
        ``pingpong`` the way back is added after the layers are brought to one length, so
        that they all return together."""
        layers = [layer.keyframes for layer in self.layers]
        return expand(layers, self.loop, self.fps, self._scales(size))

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


def _rebuild_preset(state: dict) -> Preset:
    options = MappingProxyType({m: MappingProxyType(o) for m, o in state["options"].items()})
    return Preset(**{**state, "options": options})
