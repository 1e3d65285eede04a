"""The methods' names and the bounds of their options, which presets and the dispatch share.

A method's options belong to the method: :func:`motionfx.engine.baselines.apply_method`
checks them here, and the preset loader (:mod:`motionfx.presets.fields`) imports them from
here to refuse a bad value with its file and line. The ranges are justified in
``motionfx/data/presets/README.md``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from types import MappingProxyType
from typing import NamedTuple

#: Accepted method names; the dispatch implements each.
METHODS = ("green", "exact", "acha-peleg", "martinsen", "freeman")


class OptionRange(NamedTuple):
    """The values one method option accepts, and why (ranges justified in presets/README.md).

    ``low`` is excluded when ``open_low``; ``high`` is always included. ``integer``: a whole
    number (a YAML integer), else any real number in the range. A named tuple rather than a
    dataclass: the command line reads :data:`METHODS` from this module, and dataclasses
    (with inspect) would add about 15 ms to every start, ``--version`` included.
    """

    integer: bool
    low: float
    high: float
    open_low: bool = False
    why: str = ""

    def __contains__(self, value: object) -> bool:
        """Whether ``value`` is in the range (not whether it is one of the tuple's fields)."""
        if not isinstance(value, numbers.Real):
            return False
        v = float(value)
        return (self.low < v if self.open_low else self.low <= v) and v <= self.high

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
        "green": MappingProxyType(
            {  # 1: the paper's filter, f1 linear between samples (docs/operator.md, section 5)
                "oversample": OptionRange(
                    True,
                    1,
                    8,
                    False,
                    "samples per pixel each pass runs on, the input read as a quintic "
                    "spline; 1 (default) reads it as linear, the paper's filter",
                ),
            }
        ),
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

    The text completes "option '...': " (presets and :func:`motionfx.engine.baselines.apply_method`
    use the same ranges, :data:`METHOD_OPTIONS`).
    """
    bound = METHOD_OPTIONS[method][key]
    kind = numbers.Integral if bound.integer else numbers.Real
    if isinstance(value, bool) or not isinstance(value, kind):
        what = "an integer" if bound.integer else "a number"
        return f"must be {what} in {bound.text} ({bound.why}), got {value!r}"
    value = int(value) if bound.integer else float(value)  # type: ignore[call-overload]
    if not math.isfinite(value):
        return f"must be a finite number in {bound.text} ({bound.why}), got {value}"
    if value not in bound:
        shown = str(value) if bound.integer else f"{value:g}"
        return f"{shown} is out of range (allowed: {bound.text}; {bound.why})"
    return None


def martinsen_length(slope: float, step: float) -> int:
    """Martinsen's default sample count for a frame: max(1, round(1 + 2|k|/step)), k the
    larger of |u1|, |v2| (derivation in :func:`motionfx.engine.baselines.apply_method`)."""
    return max(1, round(1.0 + 2.0 * abs(slope) / step))
