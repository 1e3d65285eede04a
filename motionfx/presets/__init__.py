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

from ..engine.options import (
    MARTINSEN_MAX_LENGTH,
    MARTINSEN_STEP,
    METHOD_OPTIONS,
    METHODS,
    OptionRange,
    check_option,
    martinsen_length,
)
from .discovery import (
    BUNDLED,
    DATA_DIR,
    PRESET_PATH_VAR,
    PRESETS_DIR,
    SAMPLES_DIR,
    FoundPreset,
    find_presets,
    list_presets,
    load_preset,
    preset_search_path,
    resolve_preset,
)
from .fields import (
    CONSISTENCY_TOLERANCE,
    LOOPS,
    MAX_FPS,
    MAX_FRAMES,
    MAX_LAYERS,
    MAX_OFFSET,
    MAX_REFERENCE_SIDE,
    MAX_TWEEN,
    MIN_FPS,
    NAME_RE,
    NAME_RULE,
    triple_agrees,
)
from .keyframes import FrameFlow, Keyframe
from .loading import MAX_DEPTH, MAX_FILE_BYTES, MAX_NODES, PIPE_SECONDS
from .model import Layer, Preset
from .regions import MAX_POLYGON_POINTS, SHAPES, Region, region_mask
from .schedule import EASES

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
