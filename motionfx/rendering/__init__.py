"""Rendering: a preset's schedule turned into frames and the frames into an output.

It owns the pipeline from schedule to writer — the per-frame filter by method, layers
composited through their regions, the frame stream and its writers (:mod:`.pipeline`), the
entry point :func:`render` that runs it in one process or hands a video to the chunked render
(:mod:`.api`), compositing through a mask (:mod:`.composite`), labelled comparison grids and
the Fig. 8 still (:mod:`.compare`), contact sheets (:mod:`.preview`), the chunked render of one
video on Dask workers (:mod:`.chunked`) and the connection to those workers
(:mod:`.cluster`). It may import the engine, ``io`` and ``presets``; analysis, workflows and
the command line build on it.

``motionfx.rendering`` was one module before 0.4.0; the names it had (``render``,
``render_frames``, ``Encoding``, ``RenderSummary``, ...) are still found here, imported on
first use.
"""

from __future__ import annotations

import importlib

# Names of the former module motionfx.rendering -> the submodule that defines them now.
_EXPORTS = {"render": "api"}
_SUBMODULES = {"api", "chunked", "cluster", "compare", "composite", "pipeline", "preview"}


def __getattr__(name: str):
    if name.startswith("__") or name in _SUBMODULES:  # a submodule is found by import, not here
        raise AttributeError(f"module 'motionfx.rendering' has no attribute {name!r}")
    module = importlib.import_module(f".{_EXPORTS.get(name, 'pipeline')}", __name__)
    try:
        value = getattr(module, name)
    except AttributeError:
        raise AttributeError(f"module 'motionfx.rendering' has no attribute {name!r}") from None
    globals()[name] = value
    return value
