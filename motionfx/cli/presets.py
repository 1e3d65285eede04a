"""``motionfx presets``, ``show``, ``preview`` and ``new``: listing, inspecting, previewing and
starting presets."""

from __future__ import annotations

import re
from typing import Any

from .plumbing import (
    _detail_preset,
    _log,
)

# A sentence ends at . ! or ? before a capital (or the end), unless the word is one of these
# abbreviations: "Fig. 14" and "e.g. Fig. 8" do not end one.
_SENTENCE_END = re.compile(r"[.!?](?=\s+[\"'(\u201c]?[A-Z]|\s*$)")


_SENTENCE_END = re.compile(r"[.!?](?=\s+[\"'(\u201c]?[A-Z]|\s*$)")
_ABBREVIATIONS = {
    "fig",
    "figs",
    "eq",
    "eqs",
    "sec",
    "sect",
    "tab",
    "no",
    "cf",
    "e.g",
    "i.e",
    "al",
    "vs",
    "approx",
    "ref",
    "refs",
    "resp",
}
_LONGEST = max(map(len, _ABBREVIATIONS))
_WORD_END = re.compile(r"[\w.]*$")


def first_sentence(text: str) -> str:
    """The first whole sentence of ``text``, white space collapsed, with its full stop."""
    text = " ".join(text.split())
    for end in _SENTENCE_END.finditer(text):
        # The word before the full stop, looked for in the few characters an abbreviation
        # can span (searching all that precedes it made a long text quadratic: 60 kB of
        # "Fig. A " took 24-50 s); a word that fills the window is longer than any of them.
        window = text[max(0, end.start() - _LONGEST - 1) : end.start()]
        last = _WORD_END.search(window)  # matches always, at worst empty
        word = last.group().lower() if last else ""
        if end.group() == "." and word in _ABBREVIATIONS:
            continue
        return text[: end.end()]
    return text


def cmd_presets(args) -> int:
    import json

    from ..presets import BUNDLED, PRESETS_DIR, find_presets, preset_search_path
    from ..presets.index import describe

    for folder, origin in preset_search_path():
        state = "" if folder.is_dir() else " (no such folder)"
        _log.debug(f"search path: {folder}{state}" + (" (bundled)" if origin == BUNDLED else ""))
    entries = find_presets()
    rows: list[dict[str, Any]] = []
    for entry, found in zip(entries, describe([entry.path for entry in entries])):
        row: dict[str, Any] = {
            "name": entry.name,
            "origin": entry.origin,
            "path": str(entry.path),
            "shadowed_by": None if entry.shadowed_by is None else str(entry.shadowed_by),
        }
        if "error" in found:  # one broken file does not hide the others
            _log.warning(f"{found['error']} (not listed)")
            row["error"] = found["error"]
        else:
            row.update(
                description=found["description"],
                summary=first_sentence(found["description"]),
                sample=found["sample"],
                frames=found["frames"],
            )
        rows.append(row)
    if args.json:
        print(json.dumps({"bundled": str(PRESETS_DIR), "presets": rows}, indent=2))
        return 0
    # name, where it came from, its first sentence; a name found twice: the later one is
    # marked, 'motionfx render NAME' takes the first
    table = [
        (
            row["name"],
            row["origin"] + (" (shadowed)" if row["shadowed_by"] else ""),
            row["summary"],
            row["path"],
        )
        for row in rows
        if "error" not in row
    ]
    name_width = max((len(line[0]) for line in table), default=0)
    origin_width = max((len(line[1]) for line in table), default=0)
    for name, origin, summary, path in table:
        print(f"{name:<{name_width}}  {origin:<{origin_width}}  {summary}")
        if args.verbose:
            print(f"{'':<{name_width}}  {path}")
    return 0


def cmd_show(args) -> int:
    import json

    from ..rendering.pipeline import as_preset

    preset = as_preset(args.preset)
    w, h = args.size or preset.output_size or preset.reference_size
    if args.json:
        print(json.dumps(_show_json(preset, (w, h))))
        return 0
    print(f"{preset.name}: {preset.description}")
    print(
        f"size {w}x{h} (reference {preset.reference_size[0]}x{preset.reference_size[1]}), "
        f"fps {preset.fps:g}, loop {preset.loop}, method {preset.method}"
        + (f", blur shutter {preset.shutter * 360:g} deg" if preset.blur == "shutter" else "")
    )
    header: tuple[str, ...] = ("frame", "time", "key", "u0", "u1", "x_U", "v0", "v2", "y_V")

    def cells(flow):
        if flow is None or flow.is_identity:
            return ["-", "-", "-"] if flow is None else ["0", "0", "-"]
        fp = flow.fixed_point
        return [f"{flow.u0:.4g}", f"{flow.u1:.4g}", "inf" if fp is None else f"{fp:.4g}"]

    if preset.has_camera:  # the views beside the flows they convert to
        from ..rendering.camera import camera_table

        print(f"views (fit {preset.fit}) and the flows of A_k A_0^-1 they convert to")
        columns = ("frame", "time", "key", "zoom", "cx", "cy", "rotate", *header[3:])
        print("".join(f"{c:>10}" for c in columns))
        for frame, zoom, cx, cy, rotate, x, y in camera_table(preset, args.size):
            key = "" if frame.keyframe is None else str(frame.keyframe)
            view = [f"{zoom:.4g}", f"{cx:.1f}", f"{cy:.1f}", f"{rotate:.4g}"]
            row = [str(frame.index), f"{frame.time:.3f}s", key, *view, *cells(x), *cells(y)]
            print("".join(f"{c:>10}" for c in row))
        return 0
    schedules = preset.layer_schedules((w, h))
    if preset.is_affine:  # rotation, shear, the cross terms and their centre (y up)
        header = (*header, "u2", "v1", "rotate", "shear", "cx", "cy")
    for layer, schedule in zip(preset.layers, schedules):
        if not preset.is_plain:  # one line per layer: its name and region
            region = layer.region.describe() if layer.region is not None else "whole frame"
            print(f"layer {layer.name or '-'}: {region}")
        print("".join(f"{c:>10}" for c in header))
        for frame in schedule:
            key = "" if frame.keyframe is None else str(frame.keyframe)
            row = [str(frame.index), f"{frame.time:.3f}s", key, *cells(frame.x), *cells(frame.y)]
            if preset.is_affine:
                row += _affine_cells(frame.affine)
            print("".join(f"{c:>10}" for c in row))
    return 0


def _affine_cells(affine) -> list[str]:
    """``show``'s u2, v1, rotate, shear, cx, cy columns of a frame ('0' and '-' without)."""
    if affine is None:
        return ["0", "0", "0", "0", "-", "-"]
    center = ["-", "-"] if affine.center is None else [f"{v:.4g}" for v in affine.center]
    values = (affine.u2, affine.v1, affine.rotate, affine.shear)
    return [f"{v + 0.0:.4g}" for v in values] + center


def _flow_json(flow, names: tuple[str, str, str]) -> dict | None:
    if flow is None:
        return None
    fp = flow.fixed_point
    return {names[0]: flow.u0, names[1]: flow.u1, names[2]: fp}


def _camera_json(view, reference_size) -> dict:
    """A camera frame's view as ``show --json`` gives it (centre in reference pixels, y down);
    nothing for a frame of flows."""
    if view is None:
        return {}
    zoom, (cx, cy), rotate = view
    w, h = reference_size
    return {"camera": {"zoom": zoom, "center": [cx * w, cy * h], "rotate": rotate}}


def _affine_json(frame) -> dict | None:
    """A frame's rotation, shear, cross terms and centre, and the whole flow (A, b) of
    eq. (16) they make with x and y; None for a separable frame."""
    flow = frame.affine_flow()
    if flow is None:
        return None
    affine = frame.affine
    return {
        "u2": affine.u2,
        "v1": affine.v1,
        "rotate": affine.rotate,
        "shear": affine.shear,
        "center": None if affine.center is None else list(affine.center),
        "A": flow[0].tolist(),
        "b": flow[1].tolist(),
    }


def _show_json(preset, size: tuple[int, int]) -> dict:
    """What ``show`` prints, as data: the preset's settings and each layer's frames (flows
    scaled to ``size``; a fixed point of null for a pure translation)."""
    layers = []
    for layer, schedule in zip(preset.layers, preset.layer_schedules(size)):
        frames = [
            {
                "frame": frame.index,
                "time": frame.time,
                "keyframe": frame.keyframe,
                "x": _flow_json(frame.x, ("u0", "u1", "x_U")),
                "y": _flow_json(frame.y, ("v0", "v2", "y_V")),
                "affine": _affine_json(frame),
                **_camera_json(frame.camera, preset.reference_size),
            }
            for frame in schedule
        ]
        region = layer.region.describe() if layer.region is not None else None
        layers.append({"name": layer.name or None, "region": region, "frames": frames})
    return {
        "name": preset.name,
        "description": preset.description,
        "size": list(size),
        "reference_size": list(preset.reference_size),
        "fps": preset.fps,
        "loop": preset.loop,
        "method": preset.method,
        "layers": layers,
    }


def cmd_preview(args) -> int:
    from ..io import DEFAULT_MAX_PIXELS
    from ..rendering.pipeline import as_preset
    from ..rendering.preview import write_preview

    preset = as_preset(args.preset)
    _detail_preset(preset, args)
    sheet = write_preview(
        preset,
        args.output,
        args.input,
        overwrite=not args.no_clobber,
        flow=args.flow,
        columns=args.columns,
        frames=args.frames,
        thumbnail=args.thumbnail,
        method=args.method,
        max_pixels=args.max_pixels or DEFAULT_MAX_PIXELS,
    )
    if sheet.sampled and args.frames is None:
        _log.warning(
            f"{len(sheet.frames)} of {sheet.total} frames shown, sampled evenly (a sheet "
            "holds at most 48 tiles)"
        )
    h, w = sheet.image.shape[:2]
    _log.info(f"{len(sheet.frames)} frames, {w}x{h} -> {args.output}")
    return 0


def cmd_new(args) -> int:
    from ..presets.starter import write_starter

    path = write_starter(args.name, args.source, args.output, overwrite=args.force)
    _log.info(f"{args.name}: starter preset from {args.source} -> {path}")
    return 0
