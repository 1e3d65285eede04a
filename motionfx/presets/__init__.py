"""Presets: YAML motion schedules for the paper's experiments (Section 4).

A preset names a sample image, the image size its parameters were written for, and a list of
frames, each with an optional horizontal flow ``x: {u0, u1, x_U}`` (eq. 6) and vertical flow
``y: {v0, v2, y_V}`` (the y pass of eq. 22, in the paper's y-up frame). Every frame is filtered
from the input image, never from the previous frame. The schema is documented with a complete
example in ``motionfx/data/presets/README.md``; this package loads it, validates it and turns
it into a per-frame schedule (:meth:`Preset.schedule`) with tweening, looping and size scaling
resolved.

One module per idea (``docs/architecture.md``): :mod:`.loading` reads a file within bounds
into a YAML node tree and words errors with their line; :mod:`.fields` holds the fields'
names, bounds and parsers; :mod:`.build` turns a document into a :class:`Preset`;
:mod:`.model` is the preset model; :mod:`.keyframes` holds what a schedule is made of
(:class:`Keyframe` in, :class:`FrameFlow` out); :mod:`.schedule` expands keyframes into frames
(tweens, easing, ``at`` times, layers); :mod:`.regions` parses regions and rasterises their
masks; :mod:`.discovery` finds presets by name on the search path; :mod:`.starter` writes the
commented starters of ``motionfx new``. The methods' names and option bounds are the engine's
(:mod:`motionfx.engine.options`), re-exported here.

Loading is safe: the YAML is *composed* with :class:`yaml.SafeLoader` into a node tree, the tree
is bounded (size, depth, alias expansion) before anything is built, and the values are built
from plain scalar nodes only, so no tag can construct an object. Every problem raises
:class:`motionfx.errors.PresetError` with a single line ``FILE:LINE: field 'a.b': what is
wrong (what is allowed)``.
"""

from __future__ import annotations

import importlib

from ..engine.options import (
    MARTINSEN_MAX_LENGTH,
    MARTINSEN_STEP,
    METHOD_OPTIONS,
    METHODS,
    OptionRange,
    check_option,
    martinsen_length,
)

# public name -> the submodule that defines it, imported on first use (PEP 562), so that a
# part (the search path, `motionfx presets`' index) loads without the whole loader.
_EXPORTS = {
    "BUNDLED": ".discovery",
    "DATA_DIR": ".discovery",
    "PRESET_PATH_VAR": ".discovery",
    "PRESETS_DIR": ".discovery",
    "SAMPLES_DIR": ".discovery",
    "FoundPreset": ".discovery",
    "find_presets": ".discovery",
    "list_presets": ".discovery",
    "load_preset": ".discovery",
    "preset_search_path": ".discovery",
    "resolve_preset": ".discovery",
    "CONSISTENCY_TOLERANCE": ".fields",
    "LOOPS": ".fields",
    "MAX_FPS": ".fields",
    "MAX_FRAMES": ".fields",
    "MAX_LAYERS": ".fields",
    "MAX_OFFSET": ".fields",
    "MAX_REFERENCE_SIDE": ".fields",
    "MAX_TWEEN": ".fields",
    "MIN_FPS": ".fields",
    "NAME_RE": ".fields",
    "NAME_RULE": ".fields",
    "triple_agrees": ".fields",
    "FrameFlow": ".keyframes",
    "Keyframe": ".keyframes",
    "MAX_DEPTH": ".loading",
    "MAX_FILE_BYTES": ".loading",
    "MAX_NODES": ".loading",
    "PIPE_SECONDS": ".loading",
    "Layer": ".model",
    "Preset": ".model",
    "MAX_POLYGON_POINTS": ".regions",
    "SHAPES": ".regions",
    "Region": ".regions",
    "region_mask": ".regions",
    "EASES": ".schedule",
}


__all__ = [
    "BUNDLED",
    "CONSISTENCY_TOLERANCE",
    "DATA_DIR",
    "LOOPS",
    "MARTINSEN_MAX_LENGTH",
    "MARTINSEN_STEP",
    "EASES",
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_FPS",
    "MAX_FRAMES",
    "MIN_FPS",
    "MAX_NODES",
    "MAX_LAYERS",
    "MAX_OFFSET",
    "MAX_POLYGON_POINTS",
    "MAX_REFERENCE_SIDE",
    "MAX_TWEEN",
    "METHODS",
    "METHOD_OPTIONS",
    "NAME_RE",
    "NAME_RULE",
    "PIPE_SECONDS",
    "PRESETS_DIR",
    "PRESET_PATH_VAR",
    "SAMPLES_DIR",
    "SHAPES",
    "FoundPreset",
    "FrameFlow",
    "Keyframe",
    "Layer",
    "OptionRange",
    "Preset",
    "Region",
    "check_option",
    "find_presets",
    "list_presets",
    "load_preset",
    "martinsen_length",
    "preset_search_path",
    "region_mask",
    "resolve_preset",
    "triple_agrees",
]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value  # the next lookup is a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
