"""motionfx: motion synthesis from a single still image through the 1D affine Green's filter.

The public API is imported lazily, so that ``import motionfx`` (and the CLI's ``--help``)
stays fast and the compiled kernel is only loaded when it is used.
"""

from __future__ import annotations

import importlib

__version__ = "0.3.0"

# public name -> module that defines it
_EXPORTS = {
    "Flow1D": "flow",
    "MotionfxError": "errors",
    "PresetError": "errors",
    "InputError": "errors",
    "OutputError": "errors",
    "EstimationError": "errors",
    "green_filter_1d": "green",
    "green_filter": "green",
    "directional_green_filter": "green",
    "exact_warp": "warp",
    "acha_peleg": "baselines",
    "martinsen_zoom": "baselines",
    "freeman_motion": "baselines",
    "freeman_phases": "baselines",
    "apply_method": "baselines",
    "compare_grid": "compare",
    "still_figure": "compare",
    "load_preset": "presets",
    "Preset": "presets",
    "FrameFlow": "presets",
    "resolve_preset": "presets",
    "list_presets": "presets",
    "render": "rendering",
    "render_frames": "rendering",
    "contact_sheet": "preview",
    "write_preview": "preview",
    "write_starter": "starter",
    "batch_render": "batch",
    "BatchSummary": "batch",
    "make_dataset": "dataset",
    "read_image": "io",
    "open_video": "io",
    "open_sequence": "io",
    "open_writer": "io",
    "write_image": "io",
    "check_image_output": "io",
    "estimate_affine": "estimate",
    "AffineParams": "estimate",
    "warmup": "jit",
    "set_threads": "threads",
    "get_threads": "threads",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'motionfx' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
