"""The preset model: :class:`Preset` (validated, immutable) and its :class:`Layer` list; their
:class:`Keyframe` entries and the :class:`FrameFlow` of each output frame are defined in
:mod:`.keyframes`, below the schedule that turns the one into the other."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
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
    blur : {'from-input', 'shutter'}
        ``from-input``: frame k is the filter of its whole flow applied to the input (the
        paper's); ``shutter``: the exact warp to where the shutter opens, then the filter of
        the motion while it is open (``docs/camera.md``).
    shutter : float
        The fraction of a frame interval the shutter is open (180° is 0.5).
    output_size : (int, int) or None
        (W, H) of the frames, framing the source by ``fit``; None: the input's size.
    fit : {'cover', 'contain', 'stretch'}
    length : int or None
        Frames of the schedule (``duration`` × fps), before ``repeat``; None: as the keyframes.
    repeat : int
        How many times the schedule plays.
    text : str or None
        The file's text as it was read (None for a dict): what ``motionfx new`` copies, so
        that a preset on a FIFO or ``/dev/stdin`` is read once.

    Examples
    --------
    >>> from motionfx import resolve_preset
    >>> preset = resolve_preset("zoom-in")
    >>> frames = preset.schedule()                   # one FrameFlow per output frame
    >>> len(frames), frames[-1].x
    (16, Flow1D(u0=-0.5, u1=0.0078125))
    >>> flow = preset.schedule(size=(256, 256))[-1].x  # the same motion on an image twice as large
    >>> flow, flow.fixed_point                       # x_U 64 -> (64 + 1/2)·2 − 1/2, a pixel centre
    (Flow1D(u0=-1.00390625, u1=0.0078125), 128.5)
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
    blur: str = "from-input"
    shutter: float = 0.5
    output_size: tuple[int, int] | None = None
    fit: str = "cover"
    length: int | None = None
    repeat: int = 1
    text: str | None = field(default=None, repr=False, compare=False)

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
    def has_camera(self) -> bool:
        """Its keyframes are ``camera:`` views (zoom, centre) rather than flows."""
        return any(key.camera is not None for key in self.keyframes)

    @property
    def uses_viewport(self) -> bool:
        """Rendered as views of the full-resolution input (``motionfx.rendering.camera``):
        with ``blur: shutter``, ``camera:`` keyframes or an ``output_size``. Otherwise the
        input is resized to the output first and filtered as the paper does."""
        return self.blur == "shutter" or self.has_camera or self.output_size is not None

    @property
    def is_affine(self) -> bool:
        """Some keyframe rotates, shears or has u2 or v1: frames of the general 2D affine flow
        of eq. (16), which only ``green``, ``exact`` and ``freeman`` render."""
        return any(key.affine is not None for layer in self.layers for key in layer.keyframes)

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
            (W, H) of the image to render. With s = W/W_ref (H/H_ref for y), a pixel centre
            x of the reference image is at (x + ½)·s − ½ in the image and displacements are
            s times as large: the fixed points become x_U' = (x_U + ½)·s − ½ (y_V the same
            way), the offsets u0' = s·u0 − u1·(s − 1)/2, the slopes u1, v2 are unchanged.
            Default: ``reference_size``, no scaling.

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
        return expand(layers, self.loop, self.fps, self._scales(size), self.length, self.repeat)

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
