"""Presets: the bundled presets against the paper's printed numbers, the schema's errors,
tweening, looping, scaling, the 5 % rule and safe loading."""

from __future__ import annotations

import dataclasses
import math
import re
import textwrap
from pathlib import Path

import cv2
import numpy as np
import pytest

import motionfx
from motionfx.engine.flow import Flow1D
from motionfx.engine.warp import exact_warp
from motionfx.errors import PresetError
from motionfx.presets import (
    CONSISTENCY_TOLERANCE,
    MAX_NODES,
    PRESETS_DIR,
    SAMPLES_DIR,
    FrameFlow,
    Preset,
    list_presets,
    load_preset,
    resolve_preset,
    triple_agrees,
)

PACKAGE = Path(motionfx.__file__).resolve().parent

# The paper's printed parameters (Section 4), per keyframe after the input frame:
# (x triple, y triple), a triple being (u0, u1, fixed point or None when not printed).
PAPER = {
    "zoom-in": (
        (128, 128),
        [((-2, 0.031, 64), (-2, 0.031, 64)), ((-4, 0.063, 64), (-4, 0.063, 64))],
    ),
    "zoom-out": (
        (128, 128),
        [((2, -0.03, 64), (2, -0.03, 64)), ((3, -0.044, 64), (3, -0.044, 64))],
    ),
    "pulsating-heart": ((273, 254), [((-2, 0.015, 137), None), ((2, -0.015, 137), None)]),
    "deforming-ball": (
        (113, 101),
        [
            ((u0, u1, 56), None)
            for u0, u1 in [
                (-16, 0.286),
                (-12, 0.215),
                (-8, 0.214),
                (-4, 0.071),
                (4, -0.071),
                (8, -0.214),
                (12, -0.215),
                (16, -0.286),
            ]
        ],
    ),
    "funny-eye": (
        (184, 156),
        [
            ((-2, 0.022, 92), (2, -0.026, 78)),
            ((-4, 0.043, 92), (4, -0.051, 78)),
            ((-6, 0.065, 92), (6, -0.077, 78)),
        ],
    ),
    "translation-a": ((192, 128), [((u0, u0 / 1000, -1000), None) for u0 in range(1, 8)]),
    "translation-b": (
        (192, 128),
        [
            ((-2, 0.008, None), (-1, 0.004, None)),
            ((-4, 0.016, None), (-2, 0.008, None)),
            ((-8, 0.031, None), (-4, 0.016, None)),
        ],
    ),
    "uniform-flow": ((192, 128), [((u0, 0.0, None), None) for u0 in range(1, 9)]),
}
# Printed triples that fail the 5 % rule: the preset keeps u0 and the fixed point.
MISPRINTS = {(3, -0.044, 64), (-8, 0.214, 56), (8, -0.214, 56)}


def write(tmp_path: Path, text: str, name: str = "p.yaml") -> Path:
    (tmp_path / "in.png").write_bytes(b"not checked beyond existence")
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip("\n"))
    return path


BASE = """
name: test
sample: in.png
reference_size: [100, 80]
fps: 10
loop: none
frames:
  - {}
  - x: {u0: -2, u1: 0.04, x_U: 50}
    y: {v0: 1, v2: -0.025, y_V: 40}
"""


def expect_error(path: Path, line: int, field: str | None, *fragments: str) -> str:
    with pytest.raises(PresetError) as info:
        load_preset(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}:{line}:"), message
    if field is not None:
        assert f"field '{field}'" in message, message
    for fragment in fragments:
        assert fragment in message, message
    return message


# --------------------------------------------------------------------------------------------
# Bundled presets


# Bundled presets that confine a paper's motion to regions of a whole photograph (issue 12)
REGION_PRESETS = {"beating-heart": (256, 256), "both-eyes": (240, 240), "rocket-rises": (320, 213)}


# Bundled presets of the general 2D affine flow of eq. (16) (issue 22): rotation and shear
AFFINE_PRESETS = {"spin": "rotate", "vortex": "rotate", "wheel": "rotate", "tilt": "shear"}


def test_bundled_presets_are_the_eight_of_the_paper_and_the_region_ones():
    names = [preset.name for preset in list_presets()]
    assert names == sorted([*PAPER, *REGION_PRESETS, *AFFINE_PRESETS])
    # package data, so that a wheel installed anywhere carries them
    assert PRESETS_DIR == PACKAGE / "data" / "presets"
    assert SAMPLES_DIR == PACKAGE / "data" / "samples"
    for preset in list_presets():
        assert preset.path.stem == preset.name
        assert preset.method == "green"
        assert preset.fps > 0
        cites = r"eq\. \(16\)" if preset.name in AFFINE_PRESETS else r"Fig\. \d+"
        assert re.search(cites, preset.description), preset.name
        assert preset.is_affine == (preset.name in AFFINE_PRESETS), preset.name


@pytest.mark.parametrize("name", sorted(AFFINE_PRESETS))
def test_bundled_affine_presets_are_small_and_say_what_they_move(name):
    preset = resolve_preset(name)
    image = cv2.imread(str(preset.sample), cv2.IMREAD_UNCHANGED)
    assert (image.shape[1], image.shape[0]) == preset.reference_size
    assert max(preset.reference_size) <= 192 and len(preset.schedule()) <= 16  # make presets
    moving = [k.affine for layer in preset.layers for k in layer.keyframes if k.affine]
    field = AFFINE_PRESETS[name]
    assert moving and all(getattr(a, field) != 0.0 for a in moving)


@pytest.mark.parametrize("name", sorted(REGION_PRESETS))
def test_bundled_region_presets_use_regions_on_small_whole_photographs(name):
    preset = resolve_preset(name)
    image = cv2.imread(str(preset.sample), cv2.IMREAD_UNCHANGED)
    assert (image.shape[1], image.shape[0]) == preset.reference_size == REGION_PRESETS[name]
    assert preset.sample.stat().st_size < 120_000  # a few hundred px: make presets stays fast
    assert not preset.is_plain and all(layer.region is not None for layer in preset.layers)


@pytest.mark.parametrize("name", sorted(PAPER))
def test_bundled_preset_matches_the_paper(name):
    size, printed = PAPER[name]
    preset = resolve_preset(name)
    assert preset.reference_size == size
    # the sample exists, at the paper's size, small
    image = cv2.imread(str(preset.sample), cv2.IMREAD_UNCHANGED)
    assert image is not None and image.dtype.name == "uint8" and image.shape[2] == 3
    assert (image.shape[1], image.shape[0]) == size
    assert preset.sample.stat().st_size < 80_000
    # the input first, then one keyframe per printed setting
    first, *keys = preset.keyframes
    assert first.x is None and first.y is None
    assert len(keys) == len(printed)
    for key, triples in zip(keys, printed):
        for flow, triple in zip((key.x, key.y), triples if triples else (None, None)):
            if name in ("pulsating-heart", "deforming-ball", "translation-a", "uniform-flow"):
                assert key.y is None  # horizontal motion only
            if triple is None:
                assert flow is None
                continue
            u0, u1, fixed = triple
            assert flow.u0 == u0
            if fixed is None:  # only (u0, u1) printed: used as is
                assert flow.u1 == u1
                continue
            assert flow.fixed_point == pytest.approx(fixed, rel=1e-12)
            assert flow.u1 == pytest.approx(-u0 / fixed, rel=1e-12)
            # every printed triple agrees within the 5 % rule, except the known misprints
            assert triple_agrees(u0, u1, fixed) == (triple not in MISPRINTS), triple


def test_misprints_are_real_and_documented(tmp_path):
    # Each printed triple the presets decline fails the 5 % rule, and a preset that gives it
    # as printed is refused by the loader (not just by this test's arithmetic); the closest
    # printed triple that passes is accepted.
    printed = {t for _, keys in PAPER.values() for key in keys for t in (key or ()) if t}
    fixed = {t for t in printed if t[2] is not None}
    assert {t for t in fixed if not triple_agrees(*t)} == MISPRINTS
    for u0, u1, x_u in sorted(MISPRINTS):
        path = write(
            tmp_path,
            f"""
            name: t
            sample: in.png
            reference_size: [128, 128]
            fps: 10
            frames:
              - x: {{u0: {u0}, u1: {u1}, x_U: {x_u}}}
            """,
        )
        with pytest.raises(PresetError, match="5 %|5%|agree"):
            load_preset(path)
    # the worst printed triple still accepted is within the rule
    margin = max((abs(t[1] + t[0] / t[2]) / abs(t[1]), t) for t in fixed - MISPRINTS)
    assert margin[0] <= CONSISTENCY_TOLERANCE
    # the bundled presets keep u0 and the fixed point for those frames: u1 = -u0/x_U exactly
    keyed = [(k.x.u0, k.x.fixed_point) for p in list_presets() for k in p.keyframes if k.x]
    for u0, _, x_u in MISPRINTS:
        assert any(a == u0 and b is not None and abs(b - x_u) < 1e-9 for a, b in keyed)
    # ... and say so where a user reads: the preset's own file and the presets' README
    readme = (PRESETS_DIR / "README.md").read_text()
    for name, value in (("zoom-out", "-0.044"), ("deforming-ball", "0.214")):
        assert value in resolve_preset(name).path.read_text()
        assert value.replace("-", "−") in readme or value in readme
    heart = resolve_preset("pulsating-heart")
    assert "254 × 273" in readme and "254 x 273" in heart.description
    assert heart.reference_size == (273, 254)  # x_U = 137 at the centre: 273 wide


def test_bundled_schedules():
    heart = resolve_preset("pulsating-heart").schedule()
    # input, 2 in-betweens, expansion, -1, 0, 1, contraction, 2 back: looping
    u0s = [0.0 if f.x is None else f.x.u0 for f in heart]
    assert u0s == pytest.approx([0, -2 / 3, -4 / 3, -2, -1, 0, 1, 2, 4 / 3, 2 / 3])
    assert heart[5].is_identity and heart[0].is_identity and not heart[3].is_identity
    for frame in heart[1:5] + heart[6:]:
        assert frame.x.fixed_point == pytest.approx(137)  # the pulsation keeps its centre
    ball = resolve_preset("deforming-ball").schedule()
    assert len(ball) == 24  # 13 forward (input, 3, 8 settings, 1), 11 back
    assert [f.keyframe for f in ball[:13]] == [0, None, None, None, 1, 2, 3, 4, None, 5, 6, 7, 8]
    zoom = resolve_preset("zoom-in").schedule()
    assert len(zoom) == 16 and [f.index for f in zoom] == list(range(16))
    assert [f.x.u0 for f in zoom[1:9]] == pytest.approx([-0.5, -1, -1.5, -2, -2.5, -3, -3.5, -4])
    assert all(f.x.fixed_point == pytest.approx(64) == f.y.fixed_point for f in zoom[1:])
    uniform = resolve_preset("uniform-flow").schedule()
    assert [f.x.u0 for f in uniform[1:9]] == list(range(1, 9))
    assert all(f.x.u1 == 0 and f.x.fixed_point is None for f in uniform[1:])


def test_resolve_and_list(tmp_path):
    by_name = resolve_preset("zoom-in")
    by_path = resolve_preset(str(PRESETS_DIR / "zoom-in.yaml"))
    assert by_name == by_path
    assert by_name.sample == (SAMPLES_DIR / "zoom.png").resolve()
    with pytest.raises(PresetError, match=r"zom-in: .*bundled: .*zoom-in.*did you mean 'zoom-in'"):
        resolve_preset("zom-in")
    with pytest.raises(PresetError, match="no such preset file"):
        resolve_preset(tmp_path / "absent.yaml")
    write(tmp_path, BASE, "a.yaml")
    assert [p.name for p in list_presets(tmp_path)] == ["test"]
    with pytest.raises(PresetError, match="no such preset folder"):
        list_presets(tmp_path / "nowhere")


def test_readme_example_loads(tmp_path):
    readme = (PRESETS_DIR / "README.md").read_text()
    example = re.search(r"```yaml\n(.*?)```", readme, re.S).group(1)
    (tmp_path / "presets").mkdir()
    path = tmp_path / "presets" / "example.yaml"
    path.write_text(example)
    preset = load_preset(path, check_sample=False)
    assert preset.sample == (tmp_path / "samples" / "zoom.png").resolve()
    assert preset.method_options("acha-peleg") == {"sigma": 5.0}
    assert preset.method_options("martinsen") == {"length": 7}
    assert preset.method_options() == {}  # green takes none
    bundled = resolve_preset("zoom-in")
    assert [(k.x, k.y, k.tween) for k in preset.keyframes] == [
        (k.x, k.y, k.tween) for k in bundled.keyframes
    ]
    assert (preset.reference_size, preset.fps, preset.loop) == (
        bundled.reference_size,
        bundled.fps,
        bundled.loop,
    )


def test_preset_is_immutable():
    preset = resolve_preset("zoom-out")
    with pytest.raises(dataclasses.FrozenInstanceError):
        preset.fps = 3
    with pytest.raises(TypeError):
        preset.options["green"] = {}
    assert isinstance(preset, Preset) and isinstance(preset.schedule()[0], FrameFlow)


# --------------------------------------------------------------------------------------------
# The 5 % rule


def test_five_percent_rule_boundary():
    # exact in binary: u1 = 5/8, 5 % of it = 1/32, implied u1 = 21/32 or 19/32
    assert triple_agrees(-0.65625, 0.625, 1.0)
    assert triple_agrees(-0.59375, 0.625, 1.0)
    assert not triple_agrees(-0.65625 - 1e-9, 0.625, 1.0)
    # heart: u0 = -2, x_U = 137 gives 0.0146; printed 0.015 is 2.7 % off
    assert triple_agrees(-2, 0.015, 137)
    # just inside and just outside, relative to the given u1
    for u1 in (0.031, -0.3, 1.5):
        for sign in (1, -1):
            inside = u1 * (1 + sign * CONSISTENCY_TOLERANCE * (1 - 1e-9))
            outside = u1 * (1 + sign * CONSISTENCY_TOLERANCE * (1 + 1e-6))
            x_u = 100.0
            assert triple_agrees(-inside * x_u, u1, x_u)
            assert not triple_agrees(-outside * x_u, u1, x_u)
    assert not triple_agrees(0, 0.1, 10) and not triple_agrees(1, 0.1, 0)


@pytest.mark.parametrize(
    "u0, accepted", [(-0.65625, True), (-0.59375, True), (-0.657, False), (-0.593, False)]
)
def test_five_percent_rule_in_a_file(tmp_path, u0, accepted):
    path = write(
        tmp_path, BASE.replace("{u0: -2, u1: 0.04, x_U: 50}", f"{{u0: {u0}, u1: 0.625, x_U: 1}}")
    )
    if accepted:
        flow = load_preset(path).keyframes[1].x
        assert flow.u0 == u0 and flow.u1 == -u0  # the flow uses u0 and x_U
    else:
        expect_error(path, 8, "frames[1].x.u1", "disagrees with -u0/x_U", "allowed: 5% of u1")


# --------------------------------------------------------------------------------------------
# Errors: one line, the file, the line, the field, what is allowed


ERRORS = [
    # (description, text, line, field, fragments)
    ("malformed", "name: [test\nfps: 1\n", 2, None, ("malformed YAML",)),
    ("not a mapping", "- a\n- b\n", 1, None, ("must be a preset: a mapping", "got a list")),
    ("empty file", "", 1, None, ("empty",)),
    ("two documents", BASE + "---\nname: x\n", 10, None, ("malformed YAML", "single document")),
    (
        "unknown top key",
        BASE.replace("fps: 10", "fsp: 10"),
        4,
        "fsp",
        ("unknown key", "allowed: name, description", "did you mean 'fps'?"),
    ),
    (
        "unknown flow key",
        BASE.replace("x_U: 50", "x_u: 50"),
        8,
        "frames[1].x.x_u",
        ("allowed: u0, u1, x_U", "did you mean 'x_U'?"),
    ),
    (
        "y keys on x",
        BASE.replace("u0: -2", "v0: -2"),
        8,
        "frames[1].x.v0",
        ("allowed: u0, u1, x_U", "v0 belongs under y:"),
    ),
    (
        "unknown frame key",
        BASE.replace("  - {}", "  - {twen: 2}"),
        7,
        "frames[0].twen",
        ("allowed: x, y, tween", "did you mean 'tween'?"),
    ),
    ("duplicate key", BASE + "fps: 12\n", 10, "fps", ("duplicate key",)),
    (
        "missing fps",
        BASE.replace("fps: 10\n", ""),
        1,
        "fps",
        ("missing", "required: name, sample, reference_size, fps, frames"),
    ),
    ("missing frames", BASE.split("frames:")[0], 1, "frames", ("missing",)),
    (
        "bool is not a number",
        BASE.replace("fps: 10", "fps: yes"),
        4,
        "fps",
        ("must be a number, got boolean yes",),
    ),
    (
        "bool flow",
        BASE.replace("u0: -2", "u0: true"),
        8,
        "frames[1].x.u0",
        ("must be a number", "boolean"),
    ),
    (
        "quoted number",
        BASE.replace("v0: 1", "v0: '1'"),
        9,
        "frames[1].y.v0",
        ("must be a number, got string '1'",),
    ),
    ("nan", BASE.replace("u1: 0.04", "u1: .nan"), 8, "frames[1].x.u1", ("finite",)),
    ("inf", BASE.replace("fps: 10", "fps: .inf"), 4, "fps", ("finite",)),
    (
        "u1 out of range",
        BASE.replace("{u0: -2, u1: 0.04, x_U: 50}", "{u0: -2, u1: 2.5}"),
        8,
        "frames[1].x.u1",
        ("2.5 is outside (2 - 2*sqrt(2), 2) = (-0.8284, 2)", "eq. (9)"),
    ),
    (
        "v2 out of range",
        BASE.replace("{v0: 1, v2: -0.025, y_V: 40}", "{v0: 1, v2: -0.9}"),
        9,
        "frames[1].y.v2",
        ("-0.9 is outside (2 - 2*sqrt(2), 2)", "range of v2"),
    ),
    (
        "derived u1 out of range",
        BASE.replace("{u0: -2, u1: 0.04, x_U: 50}", "{u0: -4, x_U: 1}"),
        8,
        "frames[1].x",
        ("u1 = -u0/x_U = 4 is outside",),
    ),
    (
        "inconsistent triple",
        BASE.replace("u1: 0.04", "u1: 0.05"),
        8,
        "frames[1].x.u1",
        ("0.05 disagrees with -u0/x_U = 0.04 by 20.0 %", "give only two of u0, u1, x_U"),
    ),
    (
        "fixed point with u0 = 0",
        BASE.replace("{u0: -2, u1: 0.04, x_U: 50}", "{u0: 0, x_U: 50}"),
        8,
        "frames[1].x.u0",
        ("a fixed point needs u0 != 0",),
    ),
    (
        "fixed point at 0",
        BASE.replace("{u0: -2, u1: 0.04, x_U: 50}", "{u0: 2, x_U: 0}"),
        8,
        "frames[1].x.x_U",
        ("infinite",),
    ),
    (
        "uniform flow with a fixed point",
        BASE.replace("{u0: -2, u1: 0.04, x_U: 50}", "{u1: 0, x_U: 50}"),
        8,
        "frames[1].x.u1",
        ("has no fixed point",),
    ),
    (
        "slope alone",
        BASE.replace("{u0: -2, u1: 0.04, x_U: 50}", "{u1: 0.04}"),
        8,
        "frames[1].x",
        ("give u0 alone (uniform flow) or any two of u0, u1, x_U",),
    ),
    (
        "empty flow",
        BASE.replace("{u0: -2, u1: 0.04, x_U: 50}", "{}"),
        8,
        "frames[1].x",
        ("got nothing",),
    ),
    (
        "flow not a mapping",
        BASE.replace("{u0: -2, u1: 0.04, x_U: 50}", "[-2, 0.04]"),
        8,
        "frames[1].x",
        ("must be a flow: a mapping with keys u0, u1, x_U",),
    ),
    ("fps zero", BASE.replace("fps: 10", "fps: 0"), 4, "fps", ("must be from 0.0001 to 1000",)),
    (
        "fps negative",
        BASE.replace("fps: 10", "fps: -24"),
        4,
        "fps",
        ("must be from 0.0001 to 1000",),
    ),
    (
        "empty schedule",
        BASE.split("frames:")[0] + "frames: []\n",
        6,
        "frames",
        ("the schedule is empty",),
    ),
    (
        "frames not a list",
        BASE.split("frames:")[0] + "frames: {x: {u0: 1}}\n",
        6,
        "frames",
        ("must be a list of frames",),
    ),
    (
        "negative tween",
        BASE.replace("  - {}", "  - {tween: -1}"),
        7,
        "frames[0].tween",
        ("non-negative integer",),
    ),
    (
        "fractional tween",
        BASE.replace("  - {}", "  - {tween: 2.5}"),
        7,
        "frames[0].tween",
        ("non-negative integer", "got number 2.5"),
    ),
    (
        "bool tween",
        BASE.replace("  - {}", "  - {tween: true}"),
        7,
        "frames[0].tween",
        ("non-negative integer", "boolean"),
    ),
    (
        "huge tween",
        BASE.replace("  - {}", "  - {tween: 1000000}"),
        7,
        "frames[0].tween",
        ("more than 1000",),
    ),
    (
        "tween on the last frame",
        BASE + "    tween: 2\n",
        10,
        "frames[1].tween",
        ("no next keyframe", "loop: loop"),
    ),
    (
        "reference_size one value",
        BASE.replace("[100, 80]", "[100]"),
        3,
        "reference_size",
        ("must be [W, H], two positive integers",),
    ),
    (
        "reference_size zero",
        BASE.replace("[100, 80]", "[100, 0]"),
        3,
        "reference_size[1]",
        ("positive integer",),
    ),
    (
        "reference_size float",
        BASE.replace("[100, 80]", "[100.0, 80]"),
        3,
        "reference_size[0]",
        ("positive integer", "got number 100.0"),
    ),
    (
        "reference_size string",
        BASE.replace("[100, 80]", "100x80"),
        3,
        "reference_size",
        ("two positive integers", "string '100x80'"),
    ),
    (
        "reference_size bool",
        BASE.replace("[100, 80]", "[true, 80]"),
        3,
        "reference_size[0]",
        ("boolean",),
    ),
    (
        "loop no",
        BASE.replace("loop: none", "loop: no"),
        5,
        "loop",
        ("one of none, loop, pingpong", "booleans"),
    ),
    (
        "loop typo",
        BASE.replace("loop: none", "loop: pingpon"),
        5,
        "loop",
        ("did you mean 'pingpong'?",),
    ),
    (
        "method typo",
        BASE + "method: acha_peleg\n",
        10,
        "method",
        ("one of green, exact, acha-peleg, martinsen, freeman", "did you mean 'acha-peleg'?"),
    ),
    (
        "option typo",
        BASE + "options:\n  acha-peleg: {sigmaa: 5}\n",
        11,
        "options.acha-peleg.sigmaa",
        ("allowed: sigma", "did you mean 'sigma'?"),
    ),
    (
        "option negative",
        BASE + "options:\n  martinsen: {length: 0}\n",
        11,
        "options.martinsen.length",
        ("positive integer",),
    ),
    (
        "option for green",
        BASE + "options:\n  green: {sigma: 1}\n",
        11,
        "options.green.sigma",
        ("allowed: oversample",),
    ),
    (
        "name not a string",
        BASE.replace("name: test", "name: [a]"),
        1,
        "name",
        ("must be a string, got a list",),
    ),
    ("non-string key", BASE + "1: 2\n", 10, None, ("keys must be names",)),
    (
        "merge key",
        BASE.replace("  - {}", "  - {<<: {tween: 1}}"),
        7,
        None,
        ("merge keys '<<' are not supported",),
    ),
]


@pytest.mark.parametrize("case", ERRORS, ids=[case[0] for case in ERRORS])
def test_error_names_file_line_and_field(tmp_path, case):
    _, text, line, field, fragments = case
    expect_error(write(tmp_path, text), line, field, *fragments)


def test_error_sample_missing_names_the_resolved_path(tmp_path):
    path = write(tmp_path, BASE.replace("sample: in.png", "sample: ../pictures/absent.png"))
    expected = (tmp_path.parent / "pictures" / "absent.png").resolve()
    expect_error(path, 2, "sample", f"no such image file: {expected}", "relative to the preset")
    assert load_preset(path, check_sample=False).sample == expected


def test_unreadable_files(tmp_path):
    with pytest.raises(PresetError, match=r"absent\.yaml: no such preset file$"):
        load_preset(tmp_path / "absent.yaml")
    with pytest.raises(PresetError, match="is a directory"):
        load_preset(tmp_path)
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes(b"name: caf\xe9\n")
    with pytest.raises(PresetError, match="not a UTF-8 text file"):
        load_preset(bad)
    big = write(tmp_path, BASE + "#" * 70_000 + "\n")
    with pytest.raises(PresetError, match="larger than 65536 bytes"):
        load_preset(big)


@pytest.mark.parametrize(
    "tag",
    [
        "!!python/object/apply:os.system ['touch {marker}']",
        "!!python/object/new:os.system ['touch {marker}']",
        "!!python/name:os.system",
        "!!binary aGVsbG8=",
        "!custom 3",
    ],
)
def test_unsafe_tags_are_refused_never_executed(tmp_path, tag):
    marker = tmp_path / "executed"
    path = write(tmp_path, BASE.replace("fps: 10", "fps: " + tag.format(marker=marker)))
    message = expect_error(path, 4, None, "refused", "tags are never executed")
    assert "tag '!" in message
    assert not marker.exists()


def test_alias_bomb_is_refused_before_expansion(tmp_path):
    # 9 ** 9 ≈ 4e8 strings if expanded: finishing at all shows it is not. No timing asserted.
    lines = ['lol0: &l0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"lol{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]" for i in range(1, 10)]
    path = write(tmp_path, "\n".join(lines) + "\n" + BASE)
    expect_error(path, 5, None, f"expands to more than {MAX_NODES} values", "alias bomb")


def test_recursive_alias_and_deep_nesting(tmp_path):
    expect_error(write(tmp_path, "name: &a [*a]\n"), 1, None, "recursive alias")
    expect_error(write(tmp_path, "[" * 60_000), 1, None, "nested deeper than 12 levels")
    nested = "a:\n" + "".join(" " * i + f"a{i}:\n" for i in range(1, 40))
    expect_error(write(tmp_path, nested), 12, None, "nested deeper than 12 levels")


def test_harmless_aliases_and_yaml_numbers(tmp_path):
    text = BASE.replace("  - {}", "  - &still {}\n  - *still").replace("fps: 10", "fps: 2.5e1")
    preset = load_preset(write(tmp_path, text.replace("u1: 0.04", "u1: 4e-2")))
    assert preset.fps == 25.0 and len(preset.keyframes) == 3
    assert preset.keyframes[2].x.u1 == pytest.approx(0.04)
    assert preset.loop == "none" and preset.method == "green"
    assert [k.line for k in preset.keyframes] == [7, 7, 9]  # an alias: where its anchor is
    defaults = load_preset(write(tmp_path, BASE.replace("loop: none\n", "")))
    assert defaults.loop == "loop" and defaults.description == ""


# --------------------------------------------------------------------------------------------
# Tweening, looping, scaling


def schedule_of(tmp_path, frames: str, loop: str = "none", size=None) -> list[FrameFlow]:
    text = BASE.split("frames:")[0].replace("loop: none", f"loop: {loop}")
    return load_preset(write(tmp_path, text + "frames:\n" + textwrap.dedent(frames))).schedule(size)


def test_tween_in_u0_and_fixed_point(tmp_path):
    frames = schedule_of(
        tmp_path,
        """
        - x: {u0: -2, x_U: 40}
          tween: 3
        - x: {u0: -6, x_U: 80}
        """,
    )
    assert len(frames) == 5 and [f.keyframe for f in frames] == [0, None, None, None, 1]
    for k, frame in enumerate(frames):
        t = k / 4
        assert frame.x.u0 == pytest.approx(-2 - 4 * t)
        assert frame.x.fixed_point == pytest.approx(40 + 40 * t)  # linear in x_U, not u1
        assert frame.y is None


def test_tween_through_zero_flow_about_a_fixed_point(tmp_path):
    frames = schedule_of(
        tmp_path,
        """
        - x: {u0: -2, x_U: 50}
          tween: 1
        - x: {u0: 2, x_U: 50}
        """,
    )
    assert frames[1].x == Flow1D(0.0, 0.0) and frames[1].is_identity
    assert math.copysign(1, frames[1].x.u1) == 1  # no -0.0


def test_tween_mixed_cases_interpolate_u1(tmp_path):
    # input (absent axis) -> fixed point: (u0, u1) linear, so the fixed point stays put
    frames = schedule_of(
        tmp_path,
        """
        - tween: 3
        - x: {u0: -4, x_U: 64}
        - x: {u0: 3}
          tween: 1
        - x: {u0: 1, u1: 0.01}
        - x: {u0: -1, x_U: 100}
          tween: 1
        - x: {u0: -1, x_U: -100}
        """,
    )
    assert [f.x is None for f in frames[:2]] == [True, False]
    assert [f.x.u0 for f in frames[1:4]] == pytest.approx([-1, -2, -3])
    assert all(f.x.fixed_point == pytest.approx(64) for f in frames[1:5])
    # uniform -> affine: u0 and u1 linear
    assert frames[6].x.u0 == pytest.approx(2) and frames[6].x.u1 == pytest.approx(0.005)
    # fixed points on opposite sides (100 and -100): u1 linear, never through x_U = 0
    assert frames[9].x.u0 == pytest.approx(-1) and frames[9].x.u1 == pytest.approx(0.0)


def test_tween_keeps_u1_valid_near_the_limits(tmp_path):
    frames = schedule_of(
        tmp_path,
        """
        - x: {u0: -19.9, x_U: 10}
          tween: 7
        - x: {u0: 8.2, x_U: 10}
          y: {v0: 1}
        """,
    )
    slopes = [f.x.u1 for f in frames]
    assert slopes[0] == pytest.approx(1.99) and slopes[-1] == pytest.approx(-0.82)
    assert all(b < a for a, b in zip(slopes, slopes[1:]))  # monotone between the ends
    assert frames[0].y is None  # a keyframe keeps its absent axis; in-betweens start from 0
    assert [f.y.u0 for f in frames[1:]] == pytest.approx([k / 8 for k in range(1, 9)])


def test_loop_modes(tmp_path):
    frames = """
        - {}
        - x: {u0: 1}
        - x: {u0: 2}
        - x: {u0: 3}
        """
    forward = [0, 1, 2, 3]
    for loop, keys in (("none", forward), ("loop", forward), ("pingpong", [0, 1, 2, 3, 2, 1])):
        schedule = schedule_of(tmp_path, frames, loop)
        assert [f.keyframe for f in schedule] == keys
        assert [f.index for f in schedule] == list(range(len(keys)))
    single = schedule_of(tmp_path, "- x: {u0: 1}\n", "pingpong")
    assert len(single) == 1
    wrap = schedule_of(tmp_path, frames + "  tween: 2\n", "loop")
    assert [f.x.u0 if f.x else 0 for f in wrap] == pytest.approx([0, 1, 2, 3, 2, 1])
    assert [f.keyframe for f in wrap] == [0, 1, 2, 3, None, None]


def test_scaling_to_another_size():
    preset = resolve_preset("funny-eye")
    native = preset.schedule()
    assert preset.schedule((184, 156)) == native
    scaled = preset.schedule(size=(368, 78))  # x twice, y half
    assert len(scaled) == len(native)
    for a, b in zip(native[1:], scaled[1:]):
        # pixel centres map as x -> (x + 1/2)s - 1/2 and displacements scale by s
        assert b.x.u0 == pytest.approx(2 * a.x.u0 - a.x.u1 / 2) and b.x.u1 == a.x.u1
        assert b.x.fixed_point == pytest.approx(2 * a.x.fixed_point + 0.5)
        assert b.y.u0 == pytest.approx(a.y.u0 / 2 + a.y.u1 / 4) and b.y.u1 == a.y.u1
        assert b.y.fixed_point == pytest.approx(a.y.fixed_point / 2 - 0.25)
        for x in (0.0, 17.0, 183.0):  # a point and where it moves map like pixel centres
            assert b.x(2 * x + 0.5) == pytest.approx(2 * (x + a.x(x)) + 0.5 - (2 * x + 0.5))
    assert scaled[4].x.fixed_point == pytest.approx(184.5)
    assert scaled[4].y.fixed_point == pytest.approx(38.75)
    uniform = resolve_preset("uniform-flow").schedule((96, 64))
    assert uniform[8].x == Flow1D(4.0, 0.0)


def test_scaled_flow_commutes_with_resizing():
    # Issue 26: a flow written for 32 px and rendered at 4x must move the resized image as the
    # flow moves the small one. The reference is OpenCV's resize of the small frame (its own
    # half-pixel convention). On a ramp, linear interpolation (resize and warp) is exact, so
    # the only error left is the flow's; scaling x_U by s alone put x_U' 1.5 px off at 4x.
    from motionfx.presets.schedule import _scaled

    small = np.tile(np.arange(32.0)[None, :], (4, 1))
    big = cv2.resize(small, (128, 4), interpolation=cv2.INTER_LINEAR)
    flow = Flow1D.from_fixed_point(-2.0, 10.0)  # x_U = 10, u1 = 0.2
    expected = cv2.resize(exact_warp(small, x=flow), (128, 4), interpolation=cv2.INTER_LINEAR)
    inner = slice(12, 100)  # where every source is inside both images
    scaled = _scaled(flow, 4.0)
    assert scaled.fixed_point == pytest.approx(41.5)
    assert np.abs(exact_warp(big, x=scaled) - expected)[:, inner].max() < 1e-9
    # the old rule: u0' 0.2 x 1.5 = 0.3 px off, so every source 0.3/(1 + u1) = 0.25 px
    # (0.0625 reference px, the ramp's value) off
    old = np.abs(exact_warp(big, x=Flow1D(4 * flow.u0, flow.u1)) - expected)[:, inner].max()
    assert old == pytest.approx(0.0625, rel=1e-6)


def test_every_bundled_preset_is_in_the_gallery():
    # make gallery writes docs/gallery/NAME.gif for each; the README shows each in a row
    readme = (PACKAGE.parent / "README.md").read_text()
    for preset in list_presets():
        gif = PACKAGE.parent / "docs" / "gallery" / f"{preset.name}.gif"
        assert gif.is_file(), preset.name
        assert f"![](docs/gallery/{preset.name}.gif)" in readme, preset.name


def test_text_given_to_the_loader_is_checked_as_the_file(tmp_path):
    """``load_preset(path, text=...)`` (the studio's path: no temporary file) gives the same
    preset, and the same one-line errors with the same lines, as the file holding the text;
    a dict with ``path`` finds its relative sample where that file would."""
    from motionfx.presets.build import load_preset as load_file
    from motionfx.presets.build import preset_from_dict

    good = (PRESETS_DIR / "both-eyes.yaml").read_text()
    broken = [
        good.replace("fps: ", "fps: -", 1),  # a field, on its own line
        good + "\nframes: [\n",  # malformed YAML
        "",  # empty
        "a: " + "[" * 40 + "]" * 40 + "\n",  # too deep
        "name: x\n" + "# padding\n" * 7000,  # larger than the bound
        good.replace("u1: ", "u1: !!python/object/apply:os.system ", 1),  # a tag
    ]
    path = tmp_path / "mine" / "p.yaml"
    path.parent.mkdir()
    for text in [good, *broken]:
        path.write_text(text)
        try:
            expected = load_file(path, check_sample=False)
        except PresetError as exc:
            expected = str(exc)
        try:
            got = load_file(path, check_sample=False, text=text)
        except PresetError as exc:
            got = str(exc)
        if isinstance(expected, str):
            assert got == expected and f"{path}:" in got
        else:
            assert repr(got.layers) == repr(expected.layers) and got.sample == expected.sample
    path.unlink()  # the path itself is never read
    with pytest.raises(PresetError, match=r"p\.yaml:\d+: field 'fps'"):
        load_file(path, text=broken[0], check_sample=False)
    data = {"name": "d", "sample": "../img.png", "reference_size": [8, 8], "fps": 12}
    preset = preset_from_dict({**data, "frames": [{}]}, path=path, check_sample=False)
    assert preset.sample == (tmp_path / "img.png").resolve()
