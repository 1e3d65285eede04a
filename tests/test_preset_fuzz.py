"""Property tests: ``load_preset`` on hostile YAML returns a valid Preset or raises PresetError.

Issue 6: random documents (random structure and types, unicode, huge numbers, NaN and ±inf,
deep nesting, anchors and aliases including alias bombs, non-safe tags, raw bytes) must give
either a valid :class:`~motionfx.presets.Preset` or a one-line
:class:`~motionfx.errors.PresetError` naming the file — nothing else escapes, nothing takes
more than a second, and no tag is ever executed (a ``!!python/object/apply`` that would create
a marker file is planted in the documents; the marker must never appear).
"""

from __future__ import annotations

import math
import os
import re
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from motionfx.engine.affine import affine_problem
from motionfx.engine.flow import U1_MAX, U1_MIN
from motionfx.errors import PresetError
from motionfx.presets import MAX_FILE_BYTES, Preset, load_preset, region_mask, resolve_preset

SAMPLE = resolve_preset("zoom-in").sample
# Would be created if any tag were executed (checked after every example).
MARKER = Path(tempfile.gettempdir()) / f"motionfx-fuzz-marker-{os.getpid()}"

# 200 examples per strategy keep the file at a few seconds; no deadline from hypothesis (the
# one-second bound is checked by _load itself, robust to a load spike on a shared machine).
FUZZ = settings(
    max_examples=200,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

SECOND = 1.0  # the bound on one load

# Raw YAML put verbatim where a value goes: literals the resolver accepts but Python cannot
# convert, special floats, YAML 1.1 booleans, dates, every kind of tag, anchors/aliases,
# broken quoting, control and bidi characters.
RAW = [
    "0b_",
    "0x_",
    "0o",
    "._",
    ".nan",
    ".NaN",
    "-.inf",
    "+.inf",
    ".Inf",
    "1e400",
    "-1e400",
    "1e-400",
    "1_000",
    "190:20:30",
    "1" + ":0" * 200,
    "9" * 5000,
    "-" + "9" * 400,
    "0x" + "f" * 300,
    "1." + "0" * 300 + "1",
    "~",
    "null",
    "yes",
    "No",
    "on",
    "OFF",
    "2001-12-14",
    "2001-12-14t21:59:43.10-05:00",
    "=",
    "<<",
    "!!binary aGk=",
    f"!!python/object/apply:builtins.open ['{MARKER}', 'w']",
    f"!!python/object/new:builtins.open ['{MARKER}', 'w']",
    "!!python/name:os.system",
    "!!python/tuple [1, 2]",
    "!!set {a}",
    "!!omap [a: 1]",
    "!!float abc",
    "!!int 1.5",
    "!!str 3",
    "!!bool maybe",
    "!!null x",
    "!custom 1",
    "!<tag:yaml.org,2002:python/none> ''",
    "&a 1",
    "*a",
    "*undefined",
    "'unterminated",
    '"\\ud800"',
    '"\\0"',
    '"\\x85"',
    '"\\U0010ffff"',
    "|\n  block",
    ">-\n  folded",
    "? complex",
    "[",
    "{",
    "}",
    "]",
    "- ",
    "@",
    "`",
    "%",
    "\t",
    "\ufeff",
    "\u2028",
    "\x85",
    "\u202e",
    "\U0001f4a5",
    "ä",
    "-0",
    "-0.0",
    "0.0",
    "1e-320",
    "2.0",
    "-0.8284271247461903",
]
_PLACEHOLDER = re.compile(r"zzRAW(\d+)zz")

TOP_KEYS = [
    "name",
    "description",
    "sample",
    "reference_size",
    "fps",
    "loop",
    "method",
    "options",
    "frames",
    "x",
    "y",
    "tween",
    "u0",
    "u1",
    "x_U",
    "v0",
    "v2",
    "y_V",
    "green",
    "acha-peleg",
    "martinsen",
    "freeman",
    "sigma",
    "length",
    "step",
    "amplitude",
    "region",
    "layers",
    "ellipse",
    "rect",
    "polygon",
    "mask",
    "feather",
    "at",
    "ease",
    "rotate",
    "shear",
    "center",
    "u2",
    "v1",
]

keys = st.one_of(st.sampled_from(TOP_KEYS), st.text(max_size=8))
leaves = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.floats(),  # includes NaN, ±inf, subnormals, -0.0
    st.text(max_size=20),
    st.sampled_from(range(len(RAW))).map(lambda i: f"zzRAW{i}zz"),
)
trees = st.recursive(
    leaves,
    lambda kids: st.lists(kids, max_size=4) | st.dictionaries(keys, kids, max_size=4),
    max_leaves=40,
)


def _dump(value, flow: bool, share: bool) -> str:
    """YAML text of ``value`` with the RAW placeholders substituted. ``share`` makes the
    document reference the same subtree twice, which safe_dump writes as an anchor and an
    alias."""
    if share and isinstance(value, dict) and value:
        first = next(iter(value))
        value = {**value, "again": value[first], "and again": value[first]}
    text = yaml.safe_dump(value, default_flow_style=flow, allow_unicode=True, sort_keys=False)
    return _PLACEHOLDER.sub(lambda m: RAW[int(m.group(1))], text)


def _valid_preset() -> dict:
    return {
        "name": "fuzz",
        "description": "a valid preset, then mutated",
        "sample": str(SAMPLE),
        "reference_size": [128, 128],
        "fps": 12,
        "loop": "pingpong",
        "method": "green",
        "options": {"acha-peleg": {"sigma": 5}, "martinsen": {"length": 7}},
        "region": {"ellipse": [64, 64, 20, 10], "feather": 3},
        "frames": [
            {"tween": 2},
            {
                "x": {"u0": -2, "u1": 0.031, "x_U": 64},
                "y": {"v0": -2, "y_V": 64},
                "ease": "in-out",
            },
            {"x": {"u0": 1.5}, "at": "0.34s", "ease": "sine"},  # frame 4 at 12 fps
        ],
    }


def _paths(value, prefix=()):
    """Every (container, key) position in a nested dict/list, for mutations."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield prefix + (i,)
            yield from _paths(v, prefix + (i,))


@st.composite
def mutated_presets(draw) -> str:
    """A valid preset with one to three random mutations: a value replaced by a raw literal
    (most often: that is where a value is converted) or a random tree, a key deleted, or an
    unknown key added."""
    doc = _valid_preset()
    for _ in range(draw(st.integers(1, 3))):
        paths = list(_paths(doc))
        path = draw(st.sampled_from(paths))
        parent = doc
        for step in path[:-1]:
            parent = parent[step]
        op = draw(st.sampled_from(["raw", "raw", "raw", "replace", "delete", "add"]))
        if op == "raw":
            parent[path[-1]] = f"zzRAW{draw(st.sampled_from(range(len(RAW))))}zz"
        elif op == "replace":
            parent[path[-1]] = draw(trees)
        elif op == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(keys)] = draw(trees)
        else:
            parent.append(draw(trees))
        if not isinstance(doc, dict) or not doc:
            break
    return _dump(doc, draw(st.booleans()), draw(st.booleans()))


finite = st.floats(allow_nan=False, allow_infinity=False)
extreme = st.one_of(
    finite,
    st.sampled_from(
        [
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            1e300,
            -1e300,
            5e-324,
            1.7976931348623157e308,
            -1e9,
            1.0000001e9,
            U1_MIN,
            U1_MAX,
            math.nextafter(U1_MIN, 0),
            math.nextafter(U1_MIN, 1),
            math.nextafter(U1_MAX, 0),
            64.0,
            -0.5,
        ]
    ),
)
# Mostly plausible values (so that many documents load and their schedule is checked), with
# extreme ones mixed in.
plausible = {
    "offset": st.floats(-50, 50),
    "slope": st.floats(U1_MIN, U1_MAX),
    "fixed": st.floats(-200, 400),
}
_ROLE = dict(zip(("u0", "u1", "x_U", "v0", "v2", "y_V"), ("offset", "slope", "fixed") * 2))


#: The affine keys with plausible values: rotate and shear in degrees (past their bounds too),
#: u2 and v1 near the range the decomposition takes.
AFFINE = {
    "rotate": st.floats(-100, 100),
    "shear": st.floats(-80, 80),
    "u2": st.floats(-2.2, 2.2),
    "v1": st.floats(-2.2, 2.2),
    "center": None,
}


@st.composite
def flow_presets(draw) -> str:
    """Well-formed presets whose flows take random, often extreme, values and key subsets."""

    def value(key):
        return draw(st.one_of(plausible[_ROLE[key]], plausible[_ROLE[key]], extreme))

    frames = []
    for _ in range(draw(st.integers(1, 4))):
        frame = {}
        for axis, names in (("x", ("u0", "u1", "x_U")), ("y", ("v0", "v2", "y_V"))):
            if draw(st.booleans()):
                chosen = draw(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True))
                frame[axis] = {k: value(k) for k in chosen}
        if draw(st.integers(0, 2)) == 2:  # the general 2D affine flow of eq. (16) (issue 22)
            for key in draw(
                st.lists(st.sampled_from(sorted(AFFINE)), min_size=1, max_size=4, unique=True)
            ):
                if key == "center":
                    frame[key] = [draw(st.one_of(st.floats(-50, 250), extreme)) for _ in "xy"]
                else:
                    frame[key] = draw(st.one_of(AFFINE[key], AFFINE[key], extreme))
        if draw(st.booleans()):
            frame["tween"] = draw(st.one_of(st.integers(0, 4), st.integers(-2, 1002)))
        frames.append(frame)
    size = st.integers(1, 5000) if draw(st.integers(0, 9)) != 9 else st.integers(-1, 0)
    fps = st.floats(0.01, 1000) if draw(st.integers(0, 9)) != 9 else extreme
    doc = {
        "name": "flows",
        "sample": str(SAMPLE),
        "reference_size": [draw(size), draw(size)],
        "fps": draw(fps),
        "loop": draw(st.sampled_from(["none", "loop", "pingpong"])),
        "frames": frames,
    }
    return yaml.safe_dump(doc, sort_keys=False)


EASE_NAMES = ["linear", "in", "out", "in-out", "sine", "In", "bounce", "", "ease-in"]


@st.composite
def regions(draw, size):
    """A region of random shape and values, often inside the image, sometimes not."""
    w, h = size
    coord = st.one_of(st.floats(-5, max(w, h) + 5), extreme)
    shape = draw(
        st.sampled_from(["ellipse", "ellipse", "rect", "rect", "polygon", "mask", "two", "none"])
    )
    if draw(st.integers(0, 2)) != 2:  # mostly plausible: inside the image
        coord = st.floats(0.5, min(w, h) / 4)
    region = {}
    if shape in ("ellipse", "two"):
        region["ellipse"] = [
            draw(st.floats(0, w)),
            draw(st.floats(0, h)),
            draw(st.one_of(st.floats(0.5, w / 2), coord)),
            draw(st.one_of(st.floats(0.5, h / 2), coord)),
        ]
    if shape in ("rect", "two"):
        region["rect"] = [draw(st.floats(0, w / 2)), draw(st.floats(0, h / 2)), draw(coord), 3]
    if shape == "polygon":
        n = draw(st.integers(0, 8))
        region["polygon"] = [
            [draw(st.one_of(st.floats(0, w - 1), coord)), draw(st.floats(0, h - 1))]
            for _ in range(n)
        ]
    if shape == "mask":
        region["mask"] = draw(st.sampled_from(["nowhere.png", str(SAMPLE), "", "."]))
    if draw(st.booleans()):
        region["feather"] = draw(st.one_of(st.floats(0, 10), st.integers(0, 6), extreme))
    return region


@st.composite
def timed_frames(draw, count_max=4):
    """Frames with random at (seconds, strings with s, backwards, negative), tween and ease."""
    frames = []
    for i in range(draw(st.integers(1, count_max))):
        frame = {}
        if i and draw(st.booleans()):
            frame["x"] = {"u0": draw(st.floats(-5, 5))}
        if draw(st.integers(0, 3)) == 3:
            t = draw(st.one_of(st.floats(0, 3), extreme, st.integers(-1, 5)))
            frame["at"] = draw(st.sampled_from([t, f"{t}s", f"{t} s", f"{t}ms"]))
        if draw(st.booleans()):
            frame["tween"] = draw(st.integers(0, 6))
        if i and draw(st.booleans()):
            frame["ease"] = draw(st.sampled_from(EASE_NAMES))
        frames.append(frame)
    return frames


@st.composite
def region_presets(draw) -> str:
    """Well-formed presets with regions, layers, easing and at: times, random values."""
    size = (draw(st.integers(8, 160)), draw(st.integers(8, 160)))
    doc = {
        "name": "regions",
        "sample": str(SAMPLE),
        "reference_size": list(size),
        "fps": draw(st.one_of(st.floats(1, 60), st.sampled_from([12, 0.5]))),
        "loop": draw(st.sampled_from(["none", "loop", "pingpong"])),
    }
    if draw(st.booleans()):
        if draw(st.booleans()):
            doc["region"] = draw(regions(size))
        doc["frames"] = draw(timed_frames())
    else:
        layers = []
        for _ in range(draw(st.integers(1, 3)) if draw(st.integers(0, 9)) != 9 else 0):
            layer = {}
            if draw(st.booleans()):
                layer["name"] = draw(st.sampled_from(["left", "right-eye", "left", "", "\x1b[31m"]))
            if draw(st.booleans()):
                layer["region"] = draw(regions(size))
            if draw(st.integers(0, 5)) != 5:
                layer["frames"] = draw(timed_frames(3))
            layers.append(layer)
        doc["layers"] = layers
        if draw(st.integers(0, 5)) == 5:
            doc["frames"] = [{}]
    return yaml.safe_dump(doc, sort_keys=False)


@st.composite
def alias_bombs(draw) -> str:
    """Billion-laughs documents of random width and depth, sometimes inside a preset."""
    width, depth = draw(st.integers(2, 12)), draw(st.integers(1, 12))
    lines = [f"l0: &l0 [{', '.join(['lol'] * width)}]"]
    for i in range(1, depth + 1):
        lines.append(f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * width)}]")
    if draw(st.booleans()):
        lines = [
            "name: bomb",
            f"sample: {SAMPLE}",
            "reference_size: [128, 128]",
            "fps: 12",
            f"description: *l{depth}" if draw(st.booleans()) else "frames: [{}]",
            "options:",
            *("  " + line for line in lines),
        ]
    return "\n".join(lines) + "\n"


tokens = st.sampled_from(
    RAW
    + [
        "\n",
        "  ",
        ": ",
        ", ",
        "name",
        "frames",
        "x",
        "u0",
        "&b ",
        "*b",
        "!!python/object:os.system ",
        "#",
        "---\n",
        "...\n",
        "%YAML 1.1\n",
        "%TAG ! tag:yaml.org,2002:python/\n",
    ]
)
raw_texts = st.lists(st.one_of(tokens, st.text(max_size=6)), max_size=40).map("".join)
nestings = st.tuples(st.integers(1, 3000), st.sampled_from(["[", "{a: ", "- ", "a:\n "])).map(
    lambda t: t[1] * t[0] + "1"
)


@pytest.fixture(scope="module")
def preset_file(tmp_path_factory):
    yield tmp_path_factory.mktemp("fuzz") / "preset.yaml"
    MARKER.unlink(missing_ok=True)


def _load(path: Path) -> tuple[Preset | None, PresetError | None, float]:
    start = time.perf_counter()
    try:
        return load_preset(path), None, time.perf_counter() - start
    except PresetError as exc:
        return None, exc, time.perf_counter() - start


def _check(path: Path, data: bytes) -> None:
    """The property: a valid Preset or a one-line PresetError naming the file, within a
    second (a slow load is timed again before failing: a load spike on a shared machine is
    not the preset's fault), and no tag executed."""
    path.write_bytes(data)
    preset, error, seconds = _load(path)
    if seconds > SECOND:
        preset, error, seconds = _load(path)
    assert seconds <= SECOND, f"load_preset took {seconds:.2f} s on {data[:200]!r}"
    assert not MARKER.exists(), "a YAML tag was executed"
    if error is not None:
        message = str(error)
        assert "\n" not in message and message.strip() == message
        assert message.startswith((str(path), repr(str(path)))), message
        return
    assert isinstance(preset, Preset)
    assert math.isfinite(preset.fps) and preset.fps > 0
    assert all(isinstance(v, int) and v > 0 for v in preset.reference_size)
    assert preset.keyframes
    frames = sum(1 + k.tween for k in preset.keyframes)
    if frames <= 5000:  # the schedule itself is bounded by MAX_TWEEN, not by this test
        schedules = preset.layer_schedules((64, 48))
        assert len({len(schedule) for schedule in schedules}) == 1  # one length for all
        assert [frame.time for frame in schedules[0]] == [
            i / preset.fps for i in range(len(schedules[0]))
        ]
        for frame in (frame for schedule in schedules for frame in schedule):
            for flow in (frame.x, frame.y):
                if flow is not None:
                    assert math.isfinite(flow.u0) and U1_MIN < flow.u1 < U1_MAX
            affine = frame.affine_flow()
            if affine is not None:  # a rotation or shear: a finite map
                assert np.isfinite(affine[0]).all() and np.isfinite(affine[1]).all()
        for frame in preset.layer_schedules()[0] if frames <= 5000 else ():
            affine = frame.affine_flow()  # at the reference size, what the loader checked
            assert affine is None or affine_problem(affine[0]) is None, frame
    for layer in preset.layers:
        assert layer.keyframes
        if layer.region is not None:
            mask = region_mask(layer.region, (64, 48), preset.reference_size)
            assert mask.shape == (48, 64) and mask.dtype == np.float32
            assert 0.0 <= mask.min() and mask.max() <= 1.0


@FUZZ
@given(value=trees, flow=st.booleans(), share=st.booleans())
def test_random_documents(preset_file, value, flow, share):
    _check(preset_file, _dump(value, flow, share).encode("utf-8", "surrogatepass"))


@FUZZ
@given(text=mutated_presets())
def test_mutated_presets(preset_file, text):
    _check(preset_file, text.encode("utf-8", "surrogatepass"))


@FUZZ
@given(text=flow_presets())
def test_random_flows(preset_file, text):
    _check(preset_file, text.encode())


@FUZZ
@given(text=region_presets())
def test_random_regions_layers_easing_and_times(preset_file, text):
    _check(preset_file, text.encode())


def test_the_region_strategy_reaches_both_outcomes(preset_file):
    # not vacuous: the new fields' strategy gives loadable presets (72 of 150 when written,
    # 23 with a region) and refused ones (78)
    loaded, with_region, refused = 0, 0, 0

    @settings(max_examples=150, deadline=None, database=None, derandomize=True)
    @given(text=region_presets())
    def tally(text):
        nonlocal loaded, with_region, refused
        preset_file.write_text(text)
        preset, error, _ = _load(preset_file)
        loaded += preset is not None
        with_region += preset is not None and any(layer.region for layer in preset.layers)
        refused += error is not None
        if error is not None:
            reasons.append(str(error).split(": ", 2)[-1][:50])

    reasons: list[str] = []
    tally()
    assert loaded > 10 and with_region > 2 and refused > 10, (loaded, with_region, reasons[:20])


@FUZZ
@given(text=st.one_of(alias_bombs(), raw_texts, nestings))
def test_bombs_raw_text_and_nesting(preset_file, text):
    _check(preset_file, text.encode("utf-8", "surrogatepass"))


@FUZZ
@given(
    data=st.one_of(
        st.binary(max_size=200),  # and a pattern repeated past the size bound
        st.binary(min_size=1, max_size=8).map(lambda b: b * (MAX_FILE_BYTES // len(b) + 1)),
    )
)
def test_raw_bytes(preset_file, data):
    _check(preset_file, data)


def test_billion_laughs_is_refused_quickly(preset_file):
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for prev, name in zip("abcdefgh", "bcdefghi"):
        lines.append(f"{name}: &{name} [{','.join([f'*{prev}'] * 9)}]")
    preset_file.write_text("\n".join(lines) + "\n")
    start = time.perf_counter()
    with pytest.raises(PresetError, match="alias bomb"):
        load_preset(preset_file)
    assert time.perf_counter() - start < SECOND


def test_python_tags_are_never_executed(preset_file):
    for tag in ("!!python/object/apply:builtins.open", "!!python/object/new:builtins.open"):
        preset_file.write_text(f"name: {tag} ['{MARKER}', 'w']\n")
        with pytest.raises(
            PresetError, match=r"tag '!!python/object/(apply|new):builtins\.open' refused"
        ):
            load_preset(preset_file)
        assert not MARKER.exists()
