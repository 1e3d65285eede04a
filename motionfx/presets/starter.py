"""Starter presets: ``motionfx new NAME --from zoom-in`` writes a commented copy to edit.

The copy is the source preset's own text (its comments and layout kept) with its ``name``
replaced, its ``sample`` made absolute (the copy lives elsewhere; the loader reads a relative
path from the preset's folder), a header comment explaining each field, and, on line 1, the
``yaml-language-server`` modeline pointing to the installed schema (a ``file://`` URI), so that
an editor completes and checks it from the first keystroke. The values are edited in the YAML
text itself (spans found by composing the document), never re-serialised.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import yaml
from yaml.nodes import MappingNode, ScalarNode

from ..errors import InputError, OutputError
from ..io import write_file
from . import NAME_RE, NAME_RULE, PRESETS_DIR, resolve_preset

#: The schema the modeline names (``motionfx/data/presets/schema.json``, in the wheel).
SCHEMA_PATH = PRESETS_DIR / "schema.json"
#: The preset ``motionfx new`` copies when no ``--from`` is given.
DEFAULT_SOURCE = "zoom-in"
_MODELINE = re.compile(r"#\s*yaml-language-server:[^\n]*\n?")

HEADER = """\
# A starter preset, made by 'motionfx new' from {source}. Edit the values below; check with
# 'motionfx show {name}.yaml' and 'motionfx preview {name}.yaml -o sheet.png', render with
# 'motionfx render {name}.yaml'. The whole format: motionfx/data/presets/README.md; editors with
# the YAML language server check it against the schema named on line 1.
#
#   name            the preset's name, and its default output out/NAME.mp4: 1 to 64 letters,
#                   digits, '-', '_' or '.', not starting with '.'
#   description     free text; its first sentence is the summary in 'motionfx presets'
#   sample          the default input image (a path relative to this file's folder, or absolute)
#   reference_size  [W, H] the numbers below were written for; offsets and fixed points are
#                   scaled to the size rendered, slopes are not
#   fps             frames per second (> 0)
#   loop            none | loop (default) | pingpong
#   method          green (default, the paper's filter) | exact | acha-peleg | martinsen | freeman
#   options         per method, e.g. {{acha-peleg: {{sigma: 5}}, martinsen: {{length: 7}}}}
#   blur            shutter (written here): each frame blurred by its own motion while the
#                   shutter is open | from-input: the paper's, each frame filtered from the input
#   shutter         the shutter angle, 0-360 degrees (default 180), or a fraction: 1/2, 50%
#   output_size     [W, H] of the frames, a view of the input framed by fit: cover (default,
#                   crop to the aspect) | contain | stretch
#   duration        exactly duration x fps frames (10s); at: 10s is then the last frame
#   repeat          play the schedule N times
#   frames          the keyframes, each filtered from the input; {{}} is the input itself:
#     x: {{u0, u1, x_U}}  horizontal flow U(x) = u0 + u1*x (eq. 6), pixels per frame: give u0
#                       alone (uniform) or two of u0, u1, x_U (x_U = -u0/u1, the fixed point);
#                       u1 in (2 - 2*sqrt(2), 2) = (-0.8284, 2)
#     y: {{v0, v2, y_V}}  vertical flow, the same in the paper's frame (origin bottom-left, y up)
#     tween: N          N in-between frames interpolated to the next keyframe (at most 1000)
#     at: 1.5s          or place the keyframe in time (seconds; frame round(at * fps))
#     ease: in-out      the tween leading here: linear (default) | in | out | in-out | sine
#     rotate: 5         degrees per frame, counter-clockwise (y up), about center: [x, y]
#                       (y up; default the flows' fixed points x_U, y_V, else the image's
#                       centre); at most 90. shear: 4 leans the verticals right by 4 degrees
#                       about center; u2, v1 the cross terms of eq. (16), U = u0 + u1*x + u2*y,
#                       V = v0 + v1*x + v2*y. The frame: flows, then shear, then rotation
#     camera: {{zoom: 1.25, center: [x, y], rotate: 3}}  instead of x and y: a view of the
#                       input, zoomed over the fitted view, centred on pixel (x, y) of the
#                       reference image (y down, top-left origin) or on fractions [0.5, 0.5],
#                       turned 3 degrees counter-clockwise (at most 90 per frame)
#   region          where the motion applies, the rest is the input exactly:
#                   {{ellipse: [cx, cy, rx, ry]}} | {{rect: [x, y, w, h]}} |
#                   {{polygon: [[x, y], ...]}} | {{mask: file.png}}, plus feather: PX
#                   (reference coordinates, y up)
#   layers          instead of frames and region: a list of {{name, region, frames}}, each
#                   filtered from the input and composited in order
#
"""


def _plain_name(name: str) -> str:
    """``name`` as YAML text that every reader takes for that string: plain when it is
    unambiguous (a letter first, not a YAML 1.1 boolean or null word), else double-quoted."""
    words = {"y", "n", "yes", "no", "on", "off", "true", "false", "null"}
    plain = re.fullmatch(r"[A-Za-z][A-Za-z0-9._-]*", name) and name.lower() not in words
    return name if plain and yaml.safe_load(name) == name else json.dumps(name)


def _top_value(text: str, key: str) -> tuple[int, int]:
    """(start, end) offsets in ``text`` of the top-level scalar value of ``key``."""
    root = yaml.compose(text, Loader=yaml.SafeLoader)
    if isinstance(root, MappingNode):
        for key_node, value_node in root.value:
            if key_node.value == key and isinstance(value_node, ScalarNode):
                return value_node.start_mark.index, value_node.end_mark.index
    raise InputError(f"the source preset has no top-level '{key}:' value to replace")


def _has_top_key(text: str, key: str) -> bool:
    root = yaml.compose(text, Loader=yaml.SafeLoader)
    return isinstance(root, MappingNode) and any(k.value == key for k, _ in root.value)


def _replace(text: str, key: str, value: str) -> str:
    start, end = _top_value(text, key)
    return text[:start] + value + text[end:]


def starter_text(name: str, source: str | os.PathLike = DEFAULT_SOURCE) -> str:
    """The text of a starter preset named ``name``, made from the preset ``source``.

    Parameters
    ----------
    name : str
        The new preset's name (:data:`motionfx.presets.NAME_RE`).
    source : str or path-like, optional
        A preset name or file to start from (default ``zoom-in``).

    Raises
    ------
    InputError
        A name that is not a plain file name.
    PresetError
        A source that cannot be loaded.

    Examples
    --------
    >>> from motionfx.presets.starter import starter_text
    >>> text = starter_text("my-zoom")
    >>> text.splitlines()[0].startswith("# yaml-language-server: $schema=file://")
    True
    >>> [line for line in text.splitlines() if line.startswith("name:")]
    ['name: my-zoom']
    """
    if not isinstance(name, str) or not NAME_RE.fullmatch(name):
        shown = ascii(name) if isinstance(name, str) else repr(name)
        raise InputError(f"preset name {shown} is not {NAME_RULE}")
    preset = resolve_preset(source if isinstance(source, str) else Path(source))
    for layer in preset.layers:
        if layer.region is not None and layer.region.path is not None:
            # a mask is named relative to its preset: the copy, elsewhere, would not find it
            raise InputError(
                f"{preset.path}: uses a mask image ({layer.region.path.name}); a starter is "
                "made from presets without masks: copy the preset and its mask instead"
            )
    # the text read when it was loaded: a FIFO or /dev/stdin cannot be read again
    text = preset.text if preset.text is not None else preset.path.read_text(encoding="utf-8")
    text = _MODELINE.sub("", text, count=1) if _MODELINE.match(text) else text
    text = _replace(text, "sample", json.dumps(str(preset.sample)))
    text = _replace(text, "name", _plain_name(name))
    if preset.blur == "from-input" and not _has_top_key(text, "blur") and not preset.is_affine:
        # a new preset blurs by each frame's own motion (the bundled paper presets keep theirs;
        # a rotation or shear is not followed by the shutter model yet: it keeps from-input)
        end = text.index("\n", _top_value(text, "fps")[1]) + 1
        text = (
            text[:end]
            + "blur: shutter                         # each frame's own motion\n"
            + text[end:]
        )
    modeline = f"# yaml-language-server: $schema={SCHEMA_PATH.resolve().as_uri()}\n"
    return modeline + HEADER.format(source=preset.name, name=name) + text


def write_starter(
    name: str,
    source: str | os.PathLike = DEFAULT_SOURCE,
    output: str | os.PathLike | None = None,
    *,
    overwrite: bool = False,
) -> Path:
    """Write :func:`starter_text` to ``output`` (default ``NAME.yaml`` in the current folder;
    a folder: ``NAME.yaml`` in it), atomically, and return the path written.

    Raises
    ------
    OutputError
        An existing file without ``overwrite`` (nothing written), an output not ending in
        ``.yaml`` or ``.yml``, or a destination that cannot be written.
    InputError, PresetError
        As :func:`starter_text`, before anything is written.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from motionfx import load_preset
    >>> from motionfx.presets.starter import write_starter
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = write_starter("my-zoom", "zoom-in", folder)
    ...     preset = load_preset(path)
    >>> path.name, preset.name, len(preset.schedule())
    ('my-zoom.yaml', 'my-zoom', 16)
    """
    text = starter_text(name, source)
    path = Path(output) if output is not None else Path(f"{name}.yaml")
    if output is not None and path.is_dir():
        path = path / f"{name}.yaml"
    if path.suffix not in (".yaml", ".yml"):
        raise OutputError(f"{path}: a preset file ends in .yaml (or .yml)")
    if not overwrite and os.path.lexists(path):
        raise OutputError(f"{path}: already exists; not replaced (--force replaces it)")
    return write_file(path, text.encode("utf-8"), overwrite=overwrite)
