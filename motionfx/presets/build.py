"""A composed preset document built into a :class:`~motionfx.presets.Preset`: the top-level
keys and the frames list, each checked by the parsers of :mod:`motionfx.presets.fields`."""

from __future__ import annotations

from pathlib import Path
from types import MappingProxyType

from yaml.nodes import Node, SequenceNode

from .fields import (
    _AXIS_KEYS,
    _FRAME_KEYS,
    _REQUIRED,
    _TOP_KEYS,
    LOOPS,
    MAX_FRAMES,
    MAX_REFERENCE_SIDE,
    MAX_TWEEN,
    METHODS,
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
from .loading import _check_tree, _compose, _Doc
from .model import Keyframe, Preset


def load_preset(path: str | Path, *, check_sample: bool = True) -> Preset:
    """Load and validate a preset file.

    Parameters
    ----------
    path : str or Path
        A YAML preset (schema in ``motionfx/data/presets/README.md``).
    check_sample : bool, optional
        Require the ``sample`` image to exist (default). A caller that renders another input
        may pass False.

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
    """
    path = Path(path).absolute()
    doc = _Doc(path)
    root = _compose(doc, path, _TOP_KEYS)
    _check_tree(doc, root)
    return _build(doc, root, path, check_sample)


def _build(doc: _Doc, root: Node, path: Path, check_sample: bool) -> Preset:
    top = _keys(doc, root, None, _TOP_KEYS, _REQUIRED, what="a preset: a mapping")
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
    try:
        sample = (path.parent / _string(doc, sample_node, "sample")).resolve()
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
    if fps <= 0:
        raise doc.error(fps_node, "fps", f"must be > 0 (frames per second), got {fps:g}")

    loop = _choice(doc, top["loop"][1], "loop", LOOPS) if "loop" in top else "loop"
    method = _choice(doc, top["method"][1], "method", METHODS) if "method" in top else "green"
    options = _options(doc, top["options"][1]) if "options" in top else MappingProxyType({})
    keyframes = _frames(doc, top["frames"][1], loop)
    _check_martinsen_length(doc, top, options, keyframes)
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
    )


def _frames(doc: _Doc, node: Node, loop: str) -> tuple[Keyframe, ...]:
    if not isinstance(node, SequenceNode):
        raise doc.error(node, "frames", f"must be a list of frames, got {_describe(node)}")
    if not node.value:
        raise doc.error(
            node,
            "frames",
            "the schedule is empty: give at least one frame (an empty frame {} is the input image)",
        )
    keyframes = []
    for i, frame_node in enumerate(node.value):
        field = f"frames[{i}]"
        line = frame_node.start_mark.line + 1
        if _is_null(frame_node):
            keyframes.append(Keyframe(None, None, 0, line))
            continue
        keys = _keys(doc, frame_node, field, _FRAME_KEYS, what="a frame: a mapping")
        flows = {
            axis: _axis(doc, keys[axis][1], f"{field}.{axis}", axis) if axis in keys else None
            for axis in _AXIS_KEYS
        }
        tween = 0
        if "tween" in keys:
            tween_node = keys["tween"][1]
            tween = _integer(
                doc,
                tween_node,
                f"{field}.tween",
                minimum=0,
                what=f"a non-negative integer (in-between frames, at most {MAX_TWEEN})",
            )
            if tween > MAX_TWEEN:
                raise doc.error(
                    tween_node,
                    f"{field}.tween",
                    f"{tween} in-between frames is more than {MAX_TWEEN}",
                )
            if i == len(node.value) - 1 and tween and loop != "loop":
                raise doc.error(
                    tween_node,
                    f"{field}.tween",
                    "the last frame has no next keyframe to tween to (allowed "
                    "only with loop: loop, where it tweens back to frames[0])",
                )
        keyframes.append(Keyframe(flows["x"], flows["y"], tween, line))
    total = sum(1 + k.tween for k in keyframes)
    if loop == "pingpong":
        total += max(0, total - 2)  # the way back, without the two end frames
    if total > MAX_FRAMES:
        how = " with tweens" + (" and pingpong" if loop == "pingpong" else "")
        raise doc.error(
            node,
            "frames",
            f"the schedule has {total} frames{how}, more than "
            f"{MAX_FRAMES} (allowed: at most {MAX_FRAMES} frames)",
        )
    return tuple(keyframes)
