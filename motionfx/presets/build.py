"""A composed preset document built into a :class:`~motionfx.presets.Preset`: the top-level
keys and the frames list, each checked by the parsers of :mod:`motionfx.presets.fields`."""

from __future__ import annotations

from pathlib import Path
from types import MappingProxyType

from yaml.nodes import Node, SequenceNode

from ..engine.camera import FITS
from .affine import check_method, check_tweens, parse_affine
from .camera import (
    BLURS,
    check_roll_speed,
    duration_frames,
    parse_camera,
    parse_output_size,
    parse_repeat,
    parse_shutter,
)
from .fields import (
    _AXIS_KEYS,
    _FRAME_KEYS,
    _LAYER_KEYS,
    _REQUIRED,
    _TOP_KEYS,
    LOOPS,
    MAX_FPS,
    MAX_FRAMES,
    MAX_LAYERS,
    MAX_REFERENCE_SIDE,
    MAX_TWEEN,
    METHODS,
    MIN_FPS,
    NAME_RE,
    NAME_RULE,
    _axis,
    _check_martinsen_length,
    _choice,
    _describe,
    _integer,
    _is_null,
    _keys,
    _number,
    _options,
    _printable,
    _sample_problem,
    _shown,
    _string,
)
from .keyframes import Keyframe
from .loading import _check_tree, _compose, _Doc, compose_mapping, compose_text
from .model import Layer, Preset
from .regions import optional_region
from .schedule import EASES, parse_at, place_keyframes


def load_preset(path: str | Path, *, check_sample: bool = True, text: str | None = None) -> Preset:
    """Load and validate a preset file.

    Parameters
    ----------
    path : str or Path
        A YAML preset (schema in ``motionfx/data/presets/README.md``).
    check_sample : bool, optional
        Require the ``sample`` image to exist (default). A caller that renders another input
        may pass False.
    text : str, optional
        The file's YAML, given instead of read: checked as if ``path`` held it (errors name
        ``path`` and the line of ``text``; a relative ``sample`` or ``mask`` is relative to
        ``path``'s folder). ``path`` itself is not read.

    Returns
    -------
    Preset

    Raises
    ------
    PresetError
        One line ``FILE:LINE: field '...': problem (what is allowed)`` for an unreadable
        file, a device or a pipe that does not end within :data:`PIPE_SECONDS`, malformed
        YAML, a non-core tag (``!!python/object`` ...), a document too large,
        too deep or expanding too much through aliases, an unknown or duplicate key, a
        missing field, a wrong type (a boolean is not a number), NaN or infinity, a flow
        outside the valid range of u1 (2 − 2√2, 2) of eq. (9), an inconsistent
        (u0, u1, x_U), a non-positive fps, an empty schedule, a bad tween, a schedule of
        more than :data:`MAX_FRAMES` frames, a bad reference_size, a method option outside
        its range (:data:`METHOD_OPTIONS`, and Martinsen's derived length), a name that is
        not a plain file name (:data:`NAME_RE`), a description with control characters, or
        a missing sample.

    Examples
    --------
    >>> from motionfx import load_preset
    >>> from motionfx.presets import PRESETS_DIR         # the bundled presets' folder
    >>> preset = load_preset(PRESETS_DIR / "zoom-in.yaml")
    >>> preset.name, len(preset.schedule())
    ('zoom-in', 16)
    >>> from motionfx.presets.build import load_preset as load_file   # this function
    >>> text = (PRESETS_DIR / "zoom-in.yaml").read_text().replace("fps: 12", "fps: -1")
    >>> load_file(PRESETS_DIR / "zoom-in.yaml", text=text)           # the text, not the file
    Traceback (most recent call last):
        ...
    motionfx.errors.PresetError: .../zoom-in.yaml:...: field 'fps': must be from ...
    """
    path = Path(path).absolute()
    doc = _Doc(path)
    root = _compose(doc, path, _TOP_KEYS) if text is None else compose_text(doc, text, _TOP_KEYS)
    _check_tree(doc, root)
    return _build(doc, root, path, check_sample)


def preset_from_dict(
    data: dict, *, check_sample: bool = True, path: str | Path | None = None
) -> Preset:
    """Build a preset from a plain dict, validated exactly as a file (the same keys, bounds and
    messages, naming the key: ``preset (a dict): field 'frames[0].x.u1': ...``). A relative
    ``sample`` or ``mask`` is relative to the folder of ``path`` (the file the dict stands
    for; not read), or to the current folder.

    Examples
    --------
    >>> from motionfx.presets.build import preset_from_dict
    >>> preset = preset_from_dict({"name": "mine", "sample": "no.png", "reference_size": [64, 64],
    ...     "fps": 12, "frames": [{}, {"x": {"u0": -2, "u1": 0.05}}]}, check_sample=False)
    >>> preset.name, len(preset.schedule())
    ('mine', 2)
    """
    doc, root = compose_mapping(data)
    where = Path.cwd() / "<dict>" if path is None else Path(path).absolute()
    return _build(doc, root, where, check_sample)


def _build(doc: _Doc, root: Node, path: Path, check_sample: bool) -> Preset:
    top = _keys(doc, root, None, _TOP_KEYS, what="a preset: a mapping")
    for key in _REQUIRED:  # frames, unless there are layers (each has its own)
        if key not in top and not (key == "frames" and "layers" in top):
            raise doc.error(
                root, key, f"missing (required: {', '.join(_REQUIRED)}; or layers for frames)"
            )
    name_node = top["name"][1]
    name = _string(doc, name_node, "name")
    if not NAME_RE.fullmatch(name):
        raise doc.error(
            name_node,
            "name",
            f"{_shown(ascii(name))} is not {NAME_RULE} (the "
            "name picks the default output, out/NAME.mp4)",
        )
    description = (
        _string(doc, top["description"][1], "description", empty=True)
        if "description" in top
        else ""
    )
    if "description" in top:
        _printable(doc, top["description"][1], "description", description)

    sample_node = top["sample"][1]
    # Outside the try: its own error (a date, a number) is already one whole message
    sample_text = _string(doc, sample_node, "sample")
    try:
        sample = (path.parent / sample_text).resolve()
        problem = _sample_problem(sample) if check_sample else None
    except (OSError, ValueError) as exc:  # a NUL byte, a name the file system refuses
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise doc.error(sample_node, "sample", f"not a usable path ({reason})") from None
    if problem is not None:
        where = (
            f"{problem}: {sample}" if problem == "no such image file" else f"{sample}: {problem}"
        )
        raise doc.error(
            sample_node, "sample", f"{where} (the path is relative to the preset's folder)"
        )

    size_node = top["reference_size"][1]
    if not (isinstance(size_node, SequenceNode) and len(size_node.value) == 2):
        raise doc.error(
            size_node,
            "reference_size",
            f"must be [W, H], two positive integers, got {_describe(size_node)}",
        )
    width, height = (
        _integer(doc, n, f"reference_size[{i}]", minimum=1, what="a positive integer (pixels)")
        for i, n in enumerate(size_node.value)
    )
    for i, (node, side) in enumerate(zip(size_node.value, (width, height))):
        if side > MAX_REFERENCE_SIDE:
            raise doc.error(
                node,
                f"reference_size[{i}]",
                f"{side} pixels is larger than any image (allowed: 1 to {MAX_REFERENCE_SIDE})",
            )

    fps_node = top["fps"][1]
    fps = _number(doc, fps_node, "fps")
    if not MIN_FPS <= fps <= MAX_FPS:
        raise doc.error(
            fps_node,
            "fps",
            f"must be from {MIN_FPS:g} to {MAX_FPS:g} (frames per second), got {fps:g}",
        )

    loop = _choice(doc, top["loop"][1], "loop", LOOPS) if "loop" in top else "loop"
    method = _choice(doc, top["method"][1], "method", METHODS) if "method" in top else "green"
    options = _options(doc, top["options"][1]) if "options" in top else MappingProxyType({})
    camera = _camera_fields(doc, top, fps)
    end = None if camera["length"] is None else camera["length"] - 1
    if "layers" in top:
        for key in ("frames", "region"):
            if key in top:
                raise doc.error(
                    top[key][0],
                    key,
                    f"a preset with layers has no top-level {key} (each layer has its own "
                    f"{key}: move it into a layer)",
                )
        layers = _layers(doc, top["layers"][1], loop, fps, (width, height), path.parent)
    else:
        region = optional_region(
            doc,
            top["region"][1] if "region" in top else None,
            "region",
            (width, height),
            path.parent,
        )
        layers = (
            Layer(
                "",
                region,
                _frames(doc, top["frames"][1], loop, fps, reference_size=(width, height), end=end),
            ),
        )
    keyframes = layers[0].keyframes
    every = tuple(key for layer in layers for key in layer.keyframes)
    _check_martinsen_length(doc, top, options, every)
    check_method(doc, top, method, layers, camera)
    return Preset(
        name=name,
        description=description,
        path=path,
        sample=sample,
        reference_size=(width, height),
        fps=fps,
        loop=loop,
        method=method,
        options=options,
        keyframes=keyframes,
        layers=layers,
        text=doc.text,
        **camera,
    )


def _camera_fields(doc: _Doc, top, fps: float) -> dict:
    """The camera-move fields (:mod:`motionfx.presets.camera`), with their defaults."""
    out: dict = {
        "blur": _choice(doc, top["blur"][1], "blur", BLURS) if "blur" in top else "from-input",
        "shutter": parse_shutter(doc, top["shutter"][1]) if "shutter" in top else 0.5,
        "output_size": parse_output_size(doc, top["output_size"][1])
        if "output_size" in top
        else None,
        "fit": _choice(doc, top["fit"][1], "fit", FITS) if "fit" in top else "cover",
        "repeat": parse_repeat(doc, top["repeat"][1]) if "repeat" in top else 1,
        "length": None,
    }
    if "duration" in top:
        node = top["duration"][1]
        out["length"] = duration_frames(doc, node, parse_at(doc, node, "duration"), fps, MAX_FRAMES)
    return out


def _frames(
    doc: _Doc,
    node: Node,
    loop: str,
    fps: float,
    field: str = "frames",
    reference_size: tuple[int, int] = (1, 1),
    end: int | None = None,
) -> tuple[Keyframe, ...]:
    """A ``frames`` list (the preset's or a layer's, named ``field``): its keyframes with
    their tweens resolved from ``tween`` counts and ``at`` times
    (:func:`motionfx.presets.schedule.place_keyframes`) and their easings."""
    if not isinstance(node, SequenceNode):
        raise doc.error(node, field, f"must be a list of frames, got {_describe(node)}")
    if not node.value:
        raise doc.error(
            node,
            field,
            "the schedule is empty: give at least one frame (an empty frame {} is the input image)",
        )
    last = len(node.value) - 1
    entries: list[tuple] = []
    tweens: list[int | None] = []
    tween_nodes: list[Node | None] = []
    ats: list[float | None] = []
    at_nodes: list[Node | None] = []
    for i, frame_node in enumerate(node.value):
        name = f"{field}[{i}]"
        line = frame_node.start_mark.line + 1
        keys = (
            {}
            if _is_null(frame_node)
            else _keys(doc, frame_node, name, _FRAME_KEYS, what="a frame: a mapping")
        )
        flows: dict = {
            axis: _axis(doc, keys[axis][1], f"{name}.{axis}", axis) if axis in keys else None
            for axis in _AXIS_KEYS
        }
        first = entries[0][0]["camera"] is not None if entries else None
        flows["camera"] = _keyframe_camera(
            doc, keys, name, field, first, reference_size, frame_node
        )
        flows["affine"] = parse_affine(doc, keys, name, flows["x"], flows["y"], reference_size)
        tween: int | None = None
        if "tween" in keys:
            tween_node = keys["tween"][1]
            tween = _integer(
                doc,
                tween_node,
                f"{name}.tween",
                minimum=0,
                what=f"a non-negative integer (in-between frames, at most {MAX_TWEEN})",
            )
            if tween > MAX_TWEEN:
                raise doc.error(
                    tween_node,
                    f"{name}.tween",
                    f"{tween} in-between frames is more than {MAX_TWEEN}",
                )
            if i == last and tween and loop != "loop":
                raise doc.error(
                    tween_node,
                    f"{name}.tween",
                    f"the last frame has no next keyframe to tween to (allowed "
                    f"only with loop: loop, where it tweens back to {field}[0])",
                )
        ease = (
            _choice(doc, keys["ease"][1], f"{name}.ease", tuple(EASES)) if "ease" in keys else None
        )
        tweens.append(tween)
        tween_nodes.append(keys["tween"][1] if "tween" in keys else None)
        ats.append(parse_at(doc, keys["at"][1], f"{name}.at") if "at" in keys else None)
        at_nodes.append(keys["at"][1] if "at" in keys else None)
        entries.append((flows, line, ease, keys.get("ease")))
    if end is not None:
        _place_end(doc, node, field, fps, end, tweens, ats, at_nodes)
    resolved = place_keyframes(doc, node.value, field, fps, tweens, tween_nodes, ats, at_nodes)
    first_ease = entries[0][3]
    if first_ease is not None and not (loop == "loop" and resolved[last] > 0):
        raise doc.error(
            first_ease[1],
            f"{field}[0].ease",
            f"no tween leads to {field}[0] (ease applies to the tween that leads to a "
            f"keyframe; {field}[0] has one only with loop: loop and a tween on the last frame)",
        )
    keyframes = tuple(
        Keyframe(
            flows["x"],
            flows["y"],
            tween,
            line,
            ease or "linear",
            at,
            flows["camera"],
            flows["affine"],
        )
        for (flows, line, ease, _), tween, at in zip(entries, resolved, ats)
    )
    check_tweens(doc, node, field, keyframes, tween_nodes)
    if keyframes[0].camera is not None:
        check_roll_speed(doc, node.value, field, keyframes, loop)
    total = sum(1 + k.tween for k in keyframes)
    if end is not None and total > end + 1:
        raise doc.error(
            node,
            field,
            f"the keyframes make {total} frames, more than duration's {end + 1} (allowed: "
            f"at most duration x fps frames)",
        )
    if loop == "pingpong":
        total += max(0, total - 2)  # the way back, without the two end frames
    if total > MAX_FRAMES:
        how = " with tweens" + (" and pingpong" if loop == "pingpong" else "")
        raise doc.error(
            node,
            field,
            f"the schedule has {total} frames{how}, more than "
            f"{MAX_FRAMES} (allowed: at most {MAX_FRAMES} frames)",
        )
    return keyframes


def _layers(
    doc: _Doc, node: Node, loop: str, fps: float, reference_size: tuple[int, int], folder: Path
) -> tuple[Layer, ...]:
    """The ``layers`` list: each a mapping with an optional ``name`` and ``region`` and a
    non-empty ``frames``."""
    if not isinstance(node, SequenceNode) or not node.value:
        got = "an empty list" if isinstance(node, SequenceNode) else _describe(node)
        raise doc.error(
            node, "layers", f"must be a list of layers (each with frames, at least one), got {got}"
        )
    if len(node.value) > MAX_LAYERS:
        raise doc.error(
            node,
            "layers",
            f"{len(node.value)} layers is more than {MAX_LAYERS} (each filters every frame)",
        )
    layers = []
    for i, layer_node in enumerate(node.value):
        field = f"layers[{i}]"
        keys = _keys(doc, layer_node, field, _LAYER_KEYS, ("frames",), what="a layer: a mapping")
        name = field
        if "name" in keys:
            name = _string(doc, keys["name"][1], f"{field}.name")
            _printable(doc, keys["name"][1], f"{field}.name", name)
        region = optional_region(
            doc,
            keys["region"][1] if "region" in keys else None,
            f"{field}.region",
            reference_size,
            folder,
        )
        frames = _frames(doc, keys["frames"][1], loop, fps, f"{field}.frames", reference_size)
        layers.append(Layer(name, region, frames))
    longest = max(sum(1 + k.tween for k in layer.keyframes) for layer in layers)
    total = longest + (max(0, longest - 2) if loop == "pingpong" else 0)
    if total > MAX_FRAMES:
        raise doc.error(
            node,
            "layers",
            f"the longest layer has {total} frames, more than {MAX_FRAMES} (allowed: at most "
            f"{MAX_FRAMES} frames)",
        )
    return tuple(layers)


def _keyframe_camera(doc: _Doc, keys, name, field, first, reference_size, frame_node):
    """A keyframe's ``camera:`` view, None without one; refused beside ``x``/``y``, in a
    layer, or on some keyframes only (``first``: whether frames[0] has one, None for
    frames[0] itself)."""
    if "camera" not in keys:
        if first:
            raise doc.error(
                frame_node, name, f"every keyframe needs camera: once {field}[0] has one"
            )
        return None
    key_node, value_node = keys["camera"]
    if field != "frames":
        raise doc.error(key_node, f"{name}.camera", "camera moves are for presets without layers")
    for axis in ("x", "y"):
        if axis in keys:
            raise doc.error(
                keys[axis][0],
                f"{name}.{axis}",
                "a keyframe gives camera: or flows (x, y), not both",
            )
    if first is False:
        raise doc.error(key_node, f"{name}.camera", f"{field}[0] has no camera: (give all or none)")
    return parse_camera(doc, value_node, f"{name}.camera", reference_size)


def _place_end(doc, node, field, fps, end, tweens, ats, at_nodes) -> None:
    """With ``duration``: an ``at`` equal to the duration means the last frame (frame
    duration × fps − 1, shown until the duration ends); a later one is refused; a last
    keyframe placed neither by ``at`` nor by a ``tween`` goes to the last frame."""
    duration = (end + 1) / fps
    for i, at in enumerate(ats):
        if at is None:
            continue
        if abs(at - duration) <= 0.5 / fps:
            ats[i] = end / fps
        elif at > duration:
            raise doc.error(
                at_nodes[i],
                f"{field}[{i}].at",
                f"{at:g} s is after the duration, {duration:g} s (allowed: 0 to {duration:g} s)",
            )
    last = len(ats) - 1
    if last and ats[last] is None and tweens[last - 1] is None:
        ats[last] = end / fps
