"""Training data with known motion: synthesised frames, their ground-truth flow, a manifest.

:func:`make_dataset` renders, for every input image, every preset and every schedule frame,
the synthesised image and the flow field that made it, on the engine of
:mod:`motionfx.workflows.batch`
(one Dask task per image and preset; the same inputs, names, stamps and reruns). Layout::

    DIR/manifest.jsonl                 one JSON object per frame (below), input order
    DIR/<image>/<preset>/0000.png      the synthesised frame (the input's depth and channels)
    DIR/<image>/<preset>/0000.flo      its ground-truth flow, Middlebury .flo

The flow convention
    The flow is *backward*: from the synthesised frame to the input. For the pixel at column
    c, row r of the synthesised frame (image coordinates: x = c to the right, y = r **down**,
    pixel centres at integers, in pixels of the rendered size), ``flow[r, c] = (dx, dy)`` says
    that its content comes from ``(c + dx, r + dy)`` in the input, so that
    ``cv2.remap(input, c + dx, r + dy, INTER_LINEAR, BORDER_REPLICATE)`` is the exact warp
    M_U of eq. (8) (method ``exact``; the Green's filter of the paper, method ``green``,
    approximates that warp by a smoothed version of it). Read as a pair (synthesised frame,
    input), it is the usual forward optical flow from the first image to the second.

    From the paper's model (eqs. 6-8): U(x) = u0 + u1·x along x, V(y) = v0 + v2·y along the
    paper's y, which points *up* (origin at the bottom-left: y = H − 1 − r). M_U moves the
    input's point x' to x = x' + U(x'), so the output's x comes from x' = (x − u0)/(1 + u1),
    and likewise y' = (y − v0)/(1 + v2). Hence

        dx(c) = (c − u0)/(1 + u1) − c
        dy(r) = (H − 1 − y') − r = y − y'   with y = H − 1 − r, y' = (y − v0)/(1 + v2)

    so dy has the *opposite* sign of the paper's upward displacement: v0 > 0 (motion up)
    means content below, dy > 0. An absent axis has no motion (dx or dy = 0).

The ``.flo`` format (Middlebury): the float32 tag 202021.25 (the bytes ``PIEH``), int32
width, int32 height, then H×W pairs (dx, dy) of float32, row by row, all little-endian; read by
``cv2.readOpticalFlow`` and :func:`read_flo` as an H×W×2 float32 array.

Regions and layers
    A preset with ``region`` or ``layers`` moves parts of the image: each layer's flow holds
    where its mask is 1 and the layers below show where it is 0, composited in order as the
    frames are (zero flow outside every region: the input itself). In a feather
    (0 < mask < 1) the frame is a blend of two images, which no flow describes: those pixels
    carry Middlebury's *unknown* value, :data:`UNKNOWN_FLOW` (> 1e9) in both components, as
    the format's readers and evaluation tools expect.

A manifest line: ``input`` (absolute path), ``preset`` (name), ``preset_file``, ``frame``
(schedule index), ``size`` ([W, H] rendered), ``method``, ``parameters`` (u0, u1, x_U, v0,
v2, y_V scaled to the rendered size, as ``motionfx show --size`` prints them; x_U, y_V null
without a fixed point; the first layer's), ``layers`` (with regions or layers: one
``{"name", "parameters"}`` per layer, in compositing order), ``image`` and ``flow`` (paths
relative to DIR).
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, MotionfxError, OutputError
from ..io import (
    DEFAULT_MAX_PIXELS,
    check_file_output,
    clear_stale,
    is_sequence,
    is_video,
    write_file,
    write_image,
)
from ..io.atomic import (
    make_parents,
    remove_dirs,
    remove_files_and_dir,
    swap_directory,
    temp_prefix,
)
from ..presets import FrameFlow, Preset, region_mask
from ..rendering.pipeline import as_preset, render_frames
from .batch import (
    BatchSummary,
    ItemResult,
    _progress_bar,
    check_derived,
    item_stamp,
    output_digest,
    output_names,
    preset_digest,
    run_items,
    stamp_path,
)
from .batch import expand_inputs as _expand

#: The manifest's file name in the dataset folder.
MANIFEST = "manifest.jsonl"
#: The .flo tag: the float 202021.25, whose little-endian bytes read "PIEH".
FLO_TAG = 202021.25
#: Middlebury's value for a pixel whose flow is unknown (its readers test > 1e9).
UNKNOWN_FLOW = np.float32(1e10)


def flow_field(frame: FrameFlow, size: tuple[int, int]) -> np.ndarray:
    """The backward flow of ``frame`` on an image of ``size`` (W, H): H×W×2 float32 (dx, dy),
    image coordinates, y down (the module's notes give the convention and its derivation).

    Examples
    --------
    >>> from motionfx import Flow1D
    >>> from motionfx.presets import FrameFlow
    >>> flow = flow_field(FrameFlow(Flow1D(2.0), Flow1D(1.0), 0), (4, 3))
    >>> flow[0, :, 0].tolist(), flow[:, 0, 1].tolist()   # from 2 px left, 1 px below
    ([-2.0, -2.0, -2.0, -2.0], [1.0, 1.0, 1.0])
    """
    width, height = size
    c = np.arange(width, dtype=np.float64)
    r = np.arange(height, dtype=np.float64)
    dx = np.zeros(width) if frame.x is None else (c - frame.x.u0) / (1.0 + frame.x.u1) - c
    if frame.y is None:
        dy = np.zeros(height)
    else:
        y = height - 1 - r
        source = (y - frame.y.u0) / (1.0 + frame.y.u1)
        dy = y - source
    flow = np.empty((height, width, 2), np.float32)
    flow[..., 0] = dx[None, :]
    flow[..., 1] = dy[:, None]
    return flow


def layered_flow_field(
    frames: Sequence[FrameFlow], masks: Sequence[np.ndarray | None], size: tuple[int, int]
) -> np.ndarray:
    """The backward flow of a layered frame: each layer's :func:`flow_field` composited in
    order through its mask (None: the whole frame), zero where no layer covers, and
    :data:`UNKNOWN_FLOW` where a mask is strictly between 0 and 1 (a blend, not a motion).

    Examples
    --------
    >>> import numpy as np
    >>> from motionfx import Flow1D
    >>> from motionfx.presets import FrameFlow
    >>> mask = np.array([[0.0, 0.5, 1.0]], np.float32)
    >>> flow = layered_flow_field([FrameFlow(Flow1D(2.0), None, 0)], [mask], (3, 1))
    >>> flow[0, :, 0].tolist()   # still, feather (unknown), moving
    [0.0, 10000000000.0, -2.0]
    """
    width, height = size
    flow = np.zeros((height, width, 2), np.float32)
    for frame, mask in zip(frames, masks):
        own = flow_field(frame, size)
        if mask is None:
            flow = own
            continue
        flow[mask >= 1.0] = own[mask >= 1.0]
        flow[(mask > 0.0) & (mask < 1.0)] = UNKNOWN_FLOW
    return flow


def flo_bytes(flow: np.ndarray) -> bytes:
    """``flow`` (H×W×2) as the bytes of a Middlebury ``.flo`` file.

    Examples
    --------
    >>> data = flo_bytes(np.zeros((2, 3, 2), np.float32))
    >>> data[:4], len(data)
    (b'PIEH', 60)
    """
    flow = np.asarray(flow, dtype="<f4")
    if flow.ndim != 3 or flow.shape[2] != 2:
        raise ValueError(f"a flow field is H×W×2, got shape {flow.shape}")
    height, width = flow.shape[:2]
    header = np.array([FLO_TAG], "<f4").tobytes() + np.array([width, height], "<i4").tobytes()
    return header + np.ascontiguousarray(flow).tobytes()


def read_flo(path: str | os.PathLike) -> np.ndarray:
    """A Middlebury ``.flo`` file as an H×W×2 float32 array.

    Raises
    ------
    InputError
        If the file is not a ``.flo`` file (tag, size).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = (Path(d) / "f.flo").write_bytes(flo_bytes(np.ones((2, 3, 2), np.float32)))
    ...     read_flo(Path(d) / "f.flo").shape
    (2, 3, 2)
    """
    data = Path(path).read_bytes()
    if len(data) < 12 or np.frombuffer(data[:4], "<f4")[0] != FLO_TAG:
        raise InputError(f"{path}: not a Middlebury .flo file (no PIEH tag)")
    width, height = (int(v) for v in np.frombuffer(data[4:12], "<i4"))
    if width <= 0 or height <= 0 or len(data) != 12 + 8 * width * height:
        raise InputError(f"{path}: a .flo file of {width}x{height} must be 12 + 8·W·H bytes")
    return np.frombuffer(data[12:], "<f4").reshape(height, width, 2).astype(np.float32)


def frame_parameters(frame: FrameFlow) -> dict[str, float | None]:
    """u0, u1, x_U, v0, v2, y_V of ``frame`` (already scaled to the rendered size); an absent
    axis is no motion (0, 0, None)."""
    x, y = frame.x, frame.y
    return {
        "u0": x.u0 if x else 0.0,
        "u1": x.u1 if x else 0.0,
        "x_U": x.fixed_point if x else None,
        "v0": y.u0 if y else 0.0,
        "v2": y.u1 if y else 0.0,
        "y_V": y.fixed_point if y else None,
    }


def dataset_item(
    preset_file: Preset | str,
    input: str,
    folder: str,
    relative: str,
    stamp: dict[str, Any],
    method: str | None = None,
    size: tuple[int, int] | None = None,
    max_pixels: int = DEFAULT_MAX_PIXELS,
) -> dict[str, Any]:
    """Write the frames and flows of one image and preset into ``folder`` (``relative`` to the
    dataset's folder), then the stamp holding the manifest's records; returns
    ``{"records", "frames", "seconds"}`` or ``{"error": one line}``."""
    t0 = time.perf_counter()
    try:
        if is_video(input) or is_sequence(input):
            raise InputError(f"{input}: a dataset is made from still images, not videos")
        preset = as_preset(preset_file)
        chosen = method or preset.method
        records = []
        schedules: list[list[FrameFlow]] = []
        masks: list[np.ndarray | None] = []
        out = Path(folder)
        check_file_output(stamp_path(out))  # a stamp that cannot be written: fail first
        frames = render_frames(preset, input, method=chosen, size=size, max_pixels=max_pixels)
        created = make_parents(out.parent, out)
        clear_stale(out)
        stage = Path(tempfile.mkdtemp(prefix=temp_prefix(out), suffix="tmp", dir=out.parent))
        try:
            for k, image in enumerate(frames):
                w, h = image.shape[1], image.shape[0]
                if not schedules:  # the rendered size is known with the first frame
                    schedules = preset.layer_schedules((w, h))
                    masks = [
                        None
                        if layer.region is None
                        else region_mask(layer.region, (w, h), preset.reference_size)
                        for layer in preset.layers
                    ]
                layer_frames = [schedule[k] for schedule in schedules]
                if preset.is_plain:
                    flow = flow_field(layer_frames[0], (w, h))
                else:
                    flow = layered_flow_field(layer_frames, masks, (w, h))
                write_image(stage / f"{k:04d}.png", image)
                write_file(stage / f"{k:04d}.flo", flo_bytes(flow))
                record = {
                    "input": os.path.abspath(input),
                    "preset": preset.name,
                    "preset_file": str(preset.path),
                    "frame": k,
                    "size": [w, h],
                    "method": chosen,
                    "parameters": frame_parameters(layer_frames[0]),
                    "image": f"{relative}/{k:04d}.png",
                    "flow": f"{relative}/{k:04d}.flo",
                }
                if not preset.is_plain:
                    record["layers"] = [
                        {"name": layer.name, "parameters": frame_parameters(frame)}
                        for layer, frame in zip(preset.layers, layer_frames)
                    ]
                records.append(record)
            swap_directory(os.fspath(stage), out, out, check=lambda: _check_item_folder(out))
        except BaseException:
            remove_files_and_dir(os.fspath(stage))  # nothing half-written is left
            remove_dirs(created)
            raise
        made = {**stamp, "records": records, "output": output_digest(out)}
        write_file(stamp_path(out), json.dumps(made, sort_keys=True).encode("utf-8"))
    except MotionfxError as exc:
        return {"error": str(exc), "seconds": time.perf_counter() - t0}
    except (ValueError, OSError) as exc:
        return {"error": f"{type(exc).__name__}: {exc}", "seconds": time.perf_counter() - t0}
    return {"records": records, "frames": len(records), "seconds": time.perf_counter() - t0}


def _check_item_folder(folder: Path) -> None:
    """OutputError unless the existing ``folder`` holds only an item's files (regular
    ``NNNN.png`` and ``NNNN.flo``): replacing it removes them, and nothing else is ours."""
    with os.scandir(folder) as entries:
        for entry in entries:
            stem, suffix = os.path.splitext(entry.name)
            ours = suffix in (".png", ".flo") and len(stem) == 4 and stem.isdigit()
            if not (ours and entry.is_file(follow_symlinks=False)):
                raise OutputError(
                    f"{folder}: holds {entry.name!r}, which is not a frame or flow of a "
                    "dataset item; move it away (the item's folder is replaced whole)"
                )


def _complete_records(folder: Path, stamp: dict[str, Any] | None) -> list | None:
    """The records of a complete item, else None: the stamp matches, and the item's folder
    still holds exactly what was stamped (the size and SHA-256 of its files: a run stopped
    at another ``--size`` must not be skipped as complete)."""
    if stamp is None:
        return None
    try:
        saved = json.loads(stamp_path(folder).read_text(encoding="utf-8"))
        records = saved.pop("records")
        made = saved.pop("output")
    except (OSError, ValueError, KeyError, AttributeError, TypeError):
        return None
    if saved != stamp or not isinstance(records, list) or made != output_digest(folder):
        return None
    root = folder.parent.parent
    for record in records:
        if not all(os.path.exists(root / record[key]) for key in ("image", "flow")):
            return None
    return records


def make_dataset(
    presets: Sequence[Preset | str | Path],
    inputs: Iterable[str | os.PathLike],
    outdir: str | os.PathLike,
    *,
    client=None,
    force: bool = False,
    method: str | None = None,
    size: tuple[int, int] | None = None,
    max_pixels: int = DEFAULT_MAX_PIXELS,
    quiet: bool = True,
    on_item: Callable[[ItemResult], None] | None = None,
) -> BatchSummary:
    """Write a dataset: for every image, preset and schedule frame, the synthesised frame, its
    ground-truth flow (``.flo``) and a line of ``DIR/manifest.jsonl`` (see the module's notes
    for the layout and the flow's convention).

    Parameters
    ----------
    presets : sequence of Preset, str or Path
        Presets (names or files); their names must differ (they name the sub-folders).
    inputs : iterable of str or path
        Image files, folders and glob patterns, as for
        :func:`motionfx.workflows.batch.batch_render`.
    outdir : str or path
        The dataset folder.
    client, force, quiet, on_item
        As for :func:`motionfx.workflows.batch.batch_render`: one item is one image with one preset.
    method, size, max_pixels
        As for :func:`motionfx.rendering.render`.

    Returns
    -------
    BatchSummary
        One result per (image, preset), images in input order, presets in the given order.

    Examples
    --------
    >>> import json, tempfile
    >>> from pathlib import Path
    >>> from motionfx import make_dataset, resolve_preset
    >>> sample = resolve_preset("zoom-in").sample
    >>> with tempfile.TemporaryDirectory() as out:
    ...     summary = make_dataset(["zoom-in"], [sample], out)
    ...     lines = (Path(out) / "manifest.jsonl").read_text().splitlines()
    ...     last = json.loads(lines[-1])
    ...     flow = read_flo(Path(out) / last["flow"])
    >>> summary.count("rendered"), len(lines), last["image"], flow.shape
    (1, 16, 'zoom/zoom-in/0015.png', (128, 128, 2))
    >>> last["parameters"]["u0"], last["parameters"]["x_U"]
    (-0.5, 64.0)
    """
    t0 = time.perf_counter()
    loaded = [as_preset(p) for p in presets]
    if not loaded:
        raise MotionfxError("no presets given: name at least one")
    for preset in loaded:
        if preset.is_affine:  # flow_field and frame_parameters follow x and y only
            raise MotionfxError(
                f"{preset.name}: rotates or shears (rotate, shear, u2, v1); a dataset's "
                "ground-truth flow is written for separable flows (x, y) only, for now"
            )
    names = [p.name for p in loaded]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise MotionfxError(
            f"preset name {twice[0]!r} is given twice (from different files?); the names of "
            "a dataset's presets name its folders and must differ"
        )
    root = Path(outdir)
    if root.exists() and not root.is_dir():
        raise OutputError(f"{root}: is not a folder; give the folder the dataset goes in")
    expanded = _expand(inputs, exclude=root)
    stems = output_names([path for path, _ in expanded], folders=True)
    options: dict[str, Any] = {
        "kind": "dataset",
        "method": method,
        "size": list(size) if size else None,
        "max_pixels": max_pixels,
    }
    hashes = [preset_digest(p) for p in loaded]
    n = len(expanded) * len(loaded)
    results: list[ItemResult | None] = [None] * n
    records: list[list | None] = [None] * n
    progress = _progress_bar(n, quiet, "dataset")

    def done(key: int, result: ItemResult) -> None:
        if result.error is not None and len(loaded) > 1:
            result.error += f" (preset {loaded[key % len(loaded)].name})"
        results[key] = result
        if progress is not None:
            progress.update()
            if result.status == "failed":
                progress.clear()
        if on_item is not None:
            on_item(result)
        if progress is not None and result.status == "failed":
            progress.refresh()

    calls = []
    where: dict[int, tuple[str, str]] = {}
    try:
        for i, ((path, error), stem) in enumerate(zip(expanded, stems)):
            for j, preset in enumerate(loaded):
                key = i * len(loaded) + j
                folder = root / stem / preset.name
                shown = (os.fspath(path), os.fspath(folder))
                where[key] = shown
                error = error or check_derived(root, root / stem, None)
                if error is not None:
                    done(key, ItemResult(*shown, "failed", error=error))
                    continue
                stamp = item_stamp(path, hashes[j], {**options, "preset": preset.name})
                kept = None if force else _complete_records(folder, stamp)
                if kept is not None:
                    records[key] = kept
                    done(key, ItemResult(*shown, "skipped", frames=len(kept)))
                    continue
                args = (preset, os.fspath(path), os.fspath(folder))
                rel = f"{stem}/{preset.name}"
                kwargs = dict(method=method, size=size, max_pixels=max_pixels)
                calls.append((key, (*args, rel, stamp or {}), kwargs))

        def finished(key: int, result: dict[str, Any]) -> None:
            error = result.get("error")
            if error is None:
                records[key] = result["records"]
            done(
                key,
                ItemResult(
                    *where[key],
                    "failed" if error else "rendered",
                    seconds=float(result.get("seconds", 0.0)),
                    frames=int(result.get("frames", 0)),
                    error=error,
                ),
            )

        run_items(dataset_item, calls, client, finished)
    finally:
        if progress is not None:
            progress.close()
    lines = [json.dumps(r, sort_keys=True) for item in records if item for r in item]
    write_file(root / MANIFEST, ("\n".join(lines) + "\n" if lines else "").encode("utf-8"))
    return BatchSummary([r for r in results if r is not None], time.perf_counter() - t0)
