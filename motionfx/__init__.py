"""motionfx: motion synthesis from a single still image through the 1D affine Green's filter.

The public API is imported lazily, so that ``import motionfx`` (and the CLI's ``--help``)
stays fast and the compiled kernel is only loaded when it is used.
"""

from __future__ import annotations

import importlib
import importlib.machinery
import sys
import warnings

__version__ = "0.4.0"

# public name -> module that defines it
_EXPORTS = {
    "Flow1D": "engine.flow",
    "MotionfxError": "errors",
    "PresetError": "errors",
    "InputError": "errors",
    "OutputError": "errors",
    "EstimationError": "errors",
    "green_filter_1d": "engine.green",
    "green_filter": "engine.green",
    "directional_green_filter": "engine.directional",
    "exact_warp": "engine.warp",
    "affine_green_filter": "engine.affine",
    "exact_affine_warp": "engine.affine",
    "rotation_flow": "engine.affine",
    "acha_peleg": "engine.baselines",
    "martinsen_zoom": "engine.baselines",
    "freeman_motion": "engine.baselines",
    "freeman_phases": "engine.baselines",
    "apply_method": "engine.baselines",
    "compare_grid": "rendering.compare",
    "still_figure": "rendering.compare",
    "load_preset": "presets",
    "Preset": "presets",
    "FrameFlow": "presets",
    "resolve_preset": "presets",
    "list_presets": "presets",
    "render": "rendering.api",
    "render_frames": "rendering.pipeline",
    "contact_sheet": "rendering.preview",
    "write_preview": "rendering.preview",
    "write_starter": "presets.starter",
    "batch_render": "workflows.batch",
    "BatchSummary": "workflows.batch",
    "make_dataset": "workflows.dataset",
    "read_image": "io",
    "open_video": "io",
    "open_sequence": "io",
    "open_writer": "io",
    "write_image": "io",
    "check_image_output": "io",
    "estimate_affine": "analysis.estimate",
    "AffineParams": "analysis.estimate",
    "capture": "analysis.capture",
    "Capture": "analysis.capture",
    "motion_map": "analysis.motionmap",
    "MotionMap": "analysis.motionmap",
    "warmup": "engine.green",
    "set_threads": "engine.threads",
    "get_threads": "engine.threads",
}

__all__ = sorted(_EXPORTS)


#: Submodules of the facade that live in a layer: ``motionfx.moviepy`` (the MoviePy effect).
ALIASES = {"motionfx.moviepy": "motionfx.workflows.moviepy"}


def __getattr__(name: str):
    if f"{__name__}.{name}" in ALIASES:
        value = importlib.import_module(f"{__name__}.{name}")
        globals()[name] = value
        return value
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'motionfx' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))


# Modules that moved into the layer folders in 0.4.0 (CHANGELOG.md): the old deep import paths
# still import — the same module object, so a name set on one is set on both — with a
# DeprecationWarning naming the new path.
MOVED = {
    **{f"motionfx.{m}": f"motionfx.engine.{m}" for m in ("flow", "imaging", "threads")},
    **{f"motionfx.{m}": f"motionfx.engine.{m}" for m in ("green", "jit", "warp", "baselines")},
    **{f"motionfx.{m}": f"motionfx.rendering.{m}" for m in ("compare", "composite", "preview")},
    **{f"motionfx.{m}": f"motionfx.rendering.{m}" for m in ("chunked", "cluster")},
    **{f"motionfx.{m}": f"motionfx.analysis.{m}" for m in ("estimate", "validation")},
    **{f"motionfx.{m}": f"motionfx.workflows.{m}" for m in ("batch", "dataset", "augment")},
    "motionfx.starter": "motionfx.presets.starter",
}


class _MovedModules:
    """Finds an old module path of :data:`MOVED` and hands back the module at its new one (a
    meta path finder and loader by their protocol: ``importlib.abc`` is 30 ms of imports)."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname not in MOVED and fullname not in ALIASES:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)  # type: ignore[arg-type]

    def create_module(self, spec):
        if spec.name in ALIASES:  # a facade name, no warning
            return importlib.import_module(ALIASES[spec.name])
        new = MOVED[spec.name]
        warnings.warn(
            f"{spec.name} moved to {new} in motionfx 0.4.0; import it from there",
            DeprecationWarning,
            stacklevel=2,
        )
        return importlib.import_module(new)

    def exec_module(self, module):
        pass  # the module was executed under its new name


if not any(isinstance(finder, _MovedModules) for finder in sys.meta_path):
    sys.meta_path.append(_MovedModules())
