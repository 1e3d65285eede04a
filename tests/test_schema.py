"""The preset schema, ``motionfx/data/presets/schema.json`` (issue 12, item 4).

The loader (:func:`motionfx.load_preset`) is the authority; the schema is what an editor with the
YAML language server checks and completes as a preset is typed. So: the schema is valid JSON
Schema 2020-12, every bundled preset names it and validates against it, its enums and bounds are
the loader's constants, and, the property that matters, whatever the loader accepts the schema
accepts (hypothesis, with the generators of ``test_preset_fuzz.py``). It may accept more (what
it cannot express: the sample exists, u1 = -u0/x_U in range, the schedule's length); a few
cases both refuse are listed.

Documents are read as the loader reads them, with PyYAML's safe loader (YAML 1.1); the
generated documents are written by ``yaml.safe_dump``, whose output YAML 1.1 and 1.2 readers
(editors) read alike.
"""

from __future__ import annotations

import json
import math
import re
import sys

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from jsonschema import Draft202012Validator

from motionfx.engine.flow import U1_MAX, U1_MIN
from motionfx.errors import PresetError
from motionfx.presets import (
    LOOPS,
    MARTINSEN_MAX_LENGTH,
    MAX_OFFSET,
    MAX_REFERENCE_SIDE,
    MAX_TWEEN,
    METHOD_OPTIONS,
    METHODS,
    NAME_RE,
    PRESETS_DIR,
    load_preset,
)

from .test_preset_fuzz import SAMPLE, flow_presets, mutated_presets

SCHEMA_PATH = PRESETS_DIR / "schema.json"
SCHEMA = json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))
VALIDATOR = Draft202012Validator(SCHEMA)
#: Every bundled preset, whatever fields it uses: new presets are covered as they are added.
BUNDLED = (
    sorted(PRESETS_DIR.glob("*.yaml"))
    + sorted((PRESETS_DIR / "extra").glob("*.yaml"))
    + sorted((PRESETS_DIR / "camera").glob("*.yaml"))
)
MODELINE = re.compile(r"# yaml-language-server: \$schema=(\S+)\n")

PROPERTY = settings(
    max_examples=200,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def errors(instance) -> list[str]:
    """The schema's complaints about ``instance``, one line each (empty: valid)."""
    return [
        f"{'/'.join(map(str, e.absolute_path)) or '(top)'}: {e.message}"
        for e in VALIDATOR.iter_errors(instance)
    ]


def read(text: str):
    """The document as the loader reads it (PyYAML's safe loader)."""
    return yaml.safe_load(text)


# ------------------------------------------------------------------ the schema itself


def test_the_schema_is_valid_2020_12():
    Draft202012Validator.check_schema(SCHEMA)
    assert SCHEMA["$schema"] == "https://json-schema.org/draft/2020-12/schema"


def test_the_wheel_ships_the_schema():
    import tomllib

    pyproject = tomllib.loads((PRESETS_DIR.parents[2] / "pyproject.toml").read_text())
    assert "data/presets/schema.json" in pyproject["tool"]["setuptools"]["package-data"]["motionfx"]


def loader_constant(name: str):
    """A constant of the loader, in ``motionfx.presets`` or, once it is a package, in any of
    its modules (issue 12 splits it)."""
    import importlib
    import pkgutil

    import motionfx.presets as package

    if hasattr(package, name):
        return getattr(package, name)
    for info in pkgutil.walk_packages(getattr(package, "__path__", []), package.__name__ + "."):
        module = importlib.import_module(info.name)
        if hasattr(module, name):
            return getattr(module, name)
    pytest.fail(f"the loader has no {name}: update this test to its new name")


#: Fields the schema describes ahead of the loader (issue 12's regions, layers and timing).
NEW_TOP_KEYS = {"region", "layers"}
NEW_FRAME_KEYS = {"ease", "at"}


def test_the_schema_has_the_loaders_keys():
    top_keys = set(loader_constant("_TOP_KEYS"))
    assert top_keys <= set(SCHEMA["properties"])
    assert set(SCHEMA["properties"]) - top_keys <= NEW_TOP_KEYS
    required = set(SCHEMA["required"]) | set(SCHEMA["else"]["required"])  # frames: no layers
    assert required == set(loader_constant("_REQUIRED"))
    keyframe = SCHEMA["$defs"]["keyframe"]["properties"]
    frame_keys = set(loader_constant("_FRAME_KEYS"))
    assert frame_keys <= set(keyframe) and set(keyframe) - frame_keys <= NEW_FRAME_KEYS
    for axis, keys in loader_constant("_AXIS_KEYS").items():
        assert set(keyframe[axis]["properties"]) == set(keys), axis


def test_the_schema_has_the_loaders_constants():
    top = SCHEMA["properties"]
    assert tuple(top["method"]["enum"]) == METHODS
    assert tuple(top["loop"]["enum"]) == LOOPS
    assert top["name"]["pattern"] == f"^{NAME_RE.pattern}$"
    for side in top["reference_size"]["prefixItems"]:
        assert (side["minimum"], side["maximum"]) == (1, MAX_REFERENCE_SIDE)
    keyframe = SCHEMA["$defs"]["keyframe"]["properties"]
    assert keyframe["tween"]["maximum"] == MAX_TWEEN
    for axis, (offset, slope) in {"x": ("u0", "u1"), "y": ("v0", "v2")}.items():
        flow = keyframe[axis]
        assert (flow["properties"][offset]["minimum"], flow["properties"][offset]["maximum"]) == (
            -MAX_OFFSET,
            MAX_OFFSET,
        )
        bounds = flow["allOf"][0]["else"]["properties"][slope]
        assert (bounds["exclusiveMinimum"], bounds["exclusiveMaximum"]) == (U1_MIN, U1_MAX)
        # a printed (rounded) slope beside u0 and x_U may be 5 % off the implied one
        wide = flow["allOf"][0]["then"]["properties"][slope]
        assert (
            wide["exclusiveMinimum"] <= U1_MIN / 0.95 and wide["exclusiveMaximum"] >= U1_MAX / 0.95
        )
    options = SCHEMA["$defs"]["options"]["properties"]
    assert set(options) == set(METHODS)
    for method, allowed in METHOD_OPTIONS.items():
        given_ = options[method].get("properties", {})
        assert set(given_) == set(allowed), method
        for key, bound in allowed.items():
            spec = given_[key]
            assert spec["type"] == ("integer" if bound.integer else "number")
            low = spec.get("exclusiveMinimum" if bound.open_low else "minimum")
            assert (low, spec["maximum"]) == (bound.low, bound.high), (method, key)
    assert options["martinsen"]["properties"]["length"]["maximum"] == MARTINSEN_MAX_LENGTH


# ---------------------------------------------------------------- the bundled presets


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.name)
def test_every_bundled_preset_names_the_schema(path):
    first = path.read_text(encoding="utf-8").split("\n", 1)[0] + "\n"
    match = MODELINE.fullmatch(first)
    assert match, f"{path.name}: line 1 is {first!r}, not the yaml-language-server modeline"
    assert (path.parent / match.group(1)).resolve() == SCHEMA_PATH.resolve()


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.name)
def test_every_bundled_preset_validates(path):
    load_preset(path)  # the loader accepts it (the authority) ...
    assert errors(read(path.read_text(encoding="utf-8"))) == []  # ... and so does the schema


# --------------------------------------------------------- loader accepts => schema accepts


def _accepted(tmp_path, text: str):
    """The document if the loader accepts it, else None."""
    path = tmp_path / "p.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        load_preset(path)
    except PresetError:
        return None
    return read(text)


names = st.from_regex(NAME_RE, fullmatch=True).filter(
    lambda n: isinstance(yaml.safe_load(yaml.safe_dump(n)), str)
)
slopes = st.floats(U1_MIN, U1_MAX, exclude_min=True, exclude_max=True)
offsets = st.floats(-50, 50)
nonzero_offsets = offsets.filter(lambda u0: u0 != 0)
# printable text (the loader refuses control characters other than tab and newline)
descriptions = st.text(
    st.one_of(
        st.characters(codec="utf-8", exclude_categories=("Cc", "Cs")), st.sampled_from("\t\n")
    ),
    max_size=40,
)
# |u0| <= 50 and |x_U| >= 64 keep u1 = -u0/x_U inside (2 - 2*sqrt(2), 2): most documents load
fixed_points = st.one_of(st.floats(-300, -64), st.floats(64, 300))


@st.composite
def axes(draw, keys: tuple[str, str, str]):
    """One axis flow in each form the loader takes, most of them valid: u0 alone, two of
    three, all three agreeing within the 5 % the loader allows (the printed, rounded u1)."""
    o, s, f = keys
    form = draw(
        st.sampled_from(
            ["null", "uniform", "offset-slope", "offset-fixed", "slope-fixed", "triple"]
        )
    )
    if form == "null":
        return None
    u0 = draw(offsets)
    if form == "uniform":
        return {o: u0}
    if form == "offset-slope":
        return {o: u0, s: draw(slopes)}
    if form == "slope-fixed":
        return {s: draw(slopes), f: draw(fixed_points)}
    x_u = draw(fixed_points)
    u0 = draw(nonzero_offsets)
    if form == "offset-fixed":
        return {o: u0, f: x_u}
    slope = -u0 / x_u
    off = draw(st.floats(-0.049, 0.049))  # within the loader's tolerance
    return {o: u0, s: slope / (1 - off) if slope else 0.001, f: x_u}


@st.composite
def options(draw):
    result = {}
    for method, allowed in METHOD_OPTIONS.items():
        if not draw(st.booleans()):
            continue
        values = {}
        for key, bound in allowed.items():
            if draw(st.booleans()):
                if bound.integer:
                    values[key] = draw(st.integers(int(bound.low), int(bound.high)))
                else:
                    values[key] = draw(st.floats(bound.low, bound.high, exclude_min=bound.open_low))
        result[method] = values or draw(st.sampled_from([None, {}]))
    return result


def _loader_knows(keys: set[str], constant: str) -> set[str]:
    return keys & set(loader_constant(constant))


@st.composite
def regions(draw, size: tuple[int, int]):
    """A region well inside an image of ``size`` (reference pixels), in each of the shapes
    but ``mask`` (which needs an image file)."""
    w, h = size
    cx, cy = draw(st.floats(0.4 * w, 0.6 * w)), draw(st.floats(0.4 * h, 0.6 * h))
    rx, ry = draw(st.floats(0.05 * w, 0.3 * w)), draw(st.floats(0.05 * h, 0.3 * h))
    shape = draw(st.sampled_from(["ellipse", "rect", "polygon"]))
    if shape == "ellipse":
        region = {"ellipse": [cx, cy, rx, ry]}
    elif shape == "rect":
        region = {"rect": [cx - rx, cy - ry, 2 * rx, 2 * ry]}
    else:  # a triangle, counter-clockwise: never self-intersecting
        region = {"polygon": [[cx - rx, cy - ry], [cx + rx, cy - ry], [cx, cy + ry]]}
    if draw(st.booleans()):
        region["feather"] = draw(st.floats(0, min(rx, ry) / 2))
    return region


@st.composite
def valid_presets(draw) -> str:
    """Presets with every field varied; most load, and those that do must validate."""
    loop = draw(st.sampled_from(LOOPS))
    frames = []
    count = draw(st.integers(1, 5))
    for i in range(count):
        if draw(st.integers(0, 9)) == 0:
            frames.append(draw(st.sampled_from([None, {}])))
            continue
        frame = {}
        for axis, keys in (("x", ("u0", "u1", "x_U")), ("y", ("v0", "v2", "y_V"))):
            if draw(st.booleans()):
                frame[axis] = draw(axes(keys))
        if draw(st.booleans()) and (i < count - 1 or loop == "loop"):
            frame["tween"] = draw(st.integers(0, 12))
        frames.append(frame)
    doc = {
        "name": draw(names),
        "sample": str(SAMPLE),
        "reference_size": [draw(st.integers(1, MAX_REFERENCE_SIDE)) for _ in range(2)],
        "fps": draw(st.floats(1e-3, 1000)),
        "frames": frames,
    }
    # The new fields, once the loader takes them: the property then covers them too.
    frame_keys = _loader_knows(NEW_FRAME_KEYS, "_FRAME_KEYS")
    if "ease" in frame_keys:
        for frame in frames[1:]:
            if isinstance(frame, dict) and draw(st.booleans()):
                frame["ease"] = draw(st.sampled_from(["linear", "in", "out", "in-out", "sine"]))
    if "at" in frame_keys and draw(st.booleans()):  # times on every keyframe, no tweens
        at = 0.0
        for k, frame in enumerate(frames):
            if not isinstance(frame, dict):
                frames[k] = frame = {}
            frame.pop("tween", None)
            frame["at"] = at if draw(st.booleans()) else f"{at:g}s"
            at += draw(st.sampled_from([0.5, 1, 1.5, 2]))
    top_keys = _loader_knows(NEW_TOP_KEYS, "_TOP_KEYS")
    if top_keys and draw(st.booleans()):
        size = (128, 128)  # the sample's own size: a region must lie inside the image
        doc["reference_size"] = list(size)
        if "layers" in top_keys and draw(st.booleans()):
            layers = [{"region": draw(regions(size)), "frames": doc.pop("frames")}]
            if draw(st.booleans()):
                layers.append({"name": "second", "frames": [{}, {"x": {"u0": 1}}]})
            doc["layers"] = layers
        elif "region" in top_keys and draw(st.booleans()):
            doc["region"] = draw(regions(size))
    if draw(st.booleans()):
        doc["description"] = draw(descriptions)
    if draw(st.booleans()):
        doc["loop"] = loop
    elif loop != "loop":  # the default is loop
        doc["loop"] = loop
    if draw(st.booleans()):
        doc["method"] = draw(st.sampled_from(METHODS))
    if draw(st.booleans()):
        doc["options"] = draw(options())
    items = list(doc.items())
    order = draw(st.permutations(range(len(items))))
    return yaml.safe_dump(
        dict(items[i] for i in order), sort_keys=False, default_flow_style=draw(st.booleans())
    )


def _property(strategy, tmp_path, keep=lambda doc: True) -> tuple[int, int]:
    """Run the property over ``strategy``: every document the loader accepts (and ``keep``
    keeps) validates. Returns (documents tried, documents checked)."""
    counts = [0, 0]

    @PROPERTY
    @given(text=strategy)
    def check(text):
        counts[0] += 1
        doc = _accepted(tmp_path, text)
        if doc is None or not keep(doc):
            return
        counts[1] += 1
        assert errors(doc) == [], text

    check()
    return counts[0], counts[1]


def test_a_printed_slope_beyond_2_beside_its_fixed_point_is_accepted_by_both(tmp_path):
    """u1 = 2.05 printed, -u0/x_U = 1.99 used: the loader accepts (4 % apart), so must the
    schema, whose bound on u1 in a triple is therefore 2/0.95, not 2."""
    doc = _with(frames__1__x={"u0": -199, "u1": 2.05, "x_U": 100})
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(doc))
    assert load_preset(path).keyframes[1].x.u1 == pytest.approx(1.99)
    assert errors(doc) == []


def test_what_the_loader_accepts_the_schema_accepts(tmp_path):
    tried, checked = _property(valid_presets(), tmp_path)
    # the property is only as good as the share of documents that load
    assert checked >= tried // 2, (tried, checked)


def test_random_flows_the_loader_accepts_validate(tmp_path):
    tried, checked = _property(flow_presets(), tmp_path)
    assert checked > 0, (tried, checked)


def test_mutated_presets_the_loader_accepts_validate(tmp_path):
    """The fuzz suite's mutations (raw literals, random trees, deleted and added keys): where
    the loader still accepts the document and it reads back as plain data, the schema does."""
    # Few mutations leave a loadable preset (about 1 in 200 measured: a description
    # replaced, an option dropped), so this one adds cases, not a share.
    _property(mutated_presets(), tmp_path, keep=_plain)


def _plain(value) -> bool:
    """JSON data only, and no string the loader would read as a number (YAML 1.1 ``1e-3``,
    ``!!str 3``): the loader reads those by the field, the schema by the value."""
    if isinstance(value, dict):
        return all(isinstance(k, str) and _plain(v) for k, v in value.items())
    if isinstance(value, list):
        return all(_plain(v) for v in value)
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, str):
        return not re.match(r"[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?$", value)
    return value is None or isinstance(value, (bool, int))


# -------------------------------------------------------- refused by both, as documented

BASE = {
    "name": "both",
    "sample": str(SAMPLE),
    "reference_size": [128, 128],
    "fps": 12,
    "frames": [{}, {"x": {"u0": -2, "x_U": 64}}],
}


def _with(**changes):
    doc = json.loads(json.dumps(BASE))
    for path, value in changes.items():
        target = doc
        *parents, last = path.split("__")
        for step in parents:
            target = target[int(step) if step.isdigit() else step]
        if value is _DELETE:
            del target[int(last) if last.isdigit() else last]
        else:
            target[int(last) if last.isdigit() else last] = value
    return doc


_DELETE = object()
REFUSED = {
    "unknown key": (_with(colour="red"), "field 'colour': unknown key"),
    "bad loop": (_with(loop="forever"), "field 'loop': 'forever' is not one of"),
    "negative tween": (_with(frames__0__tween=-1), "field 'frames[0].tween'"),
    "tween over the bound": (_with(frames__0__tween=MAX_TWEEN + 1), "more than 1000"),
    "bad method": (_with(method="blur"), "field 'method'"),
    "u1 out of range": (_with(frames__1__x={"u0": 1, "u1": 2.5}), "outside (2 - 2*sqrt(2), 2)"),
    "u1 alone": (_with(frames__1__x={"u1": 0.1}), "give u0 alone"),
    "y key under x": (_with(frames__1__x={"v0": 1}), "v0 belongs under y:"),
    "zero fps": (_with(fps=0), "must be from 0.0001 to 1000"),
    "tiny fps": (_with(fps=1e-7), "must be from 0.0001 to 1000"),
    "huge fps": (_with(fps=1001), "must be from 0.0001 to 1000"),
    "bad name": (_with(name=".hidden"), "field 'name'"),
    "empty schedule": (_with(frames=[]), "the schedule is empty"),
    "missing frames": (_with(frames=_DELETE), "field 'frames': missing"),
    "option out of range": (
        _with(options={"martinsen": {"length": 0}}),
        "options.martinsen.length",
    ),
    "unknown option": (_with(options={"green": {"sigma": 1}}), "options.green.sigma"),
    "reference size of 3": (_with(reference_size=[1, 2, 3]), "field 'reference_size'"),
}


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_cases_both_refuse(case, tmp_path):
    doc, needle = REFUSED[case]
    assert errors(doc), f"the schema accepts {case}"
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    with pytest.raises(PresetError) as refused:
        load_preset(path)
    assert needle in str(refused.value)


def test_the_base_case_is_valid_for_both(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(BASE, sort_keys=False))
    load_preset(path)
    assert errors(BASE) == []


# ------------------------------------------- the new fields (regions, layers, ease, at)

REGION = {"ellipse": [92, 78, 30, 20], "feather": 6}
NEW_VALID = {
    "region ellipse": _with(region=REGION),
    "region rect": _with(region={"rect": [10, 10, 50, 40]}),
    "region polygon": _with(region={"polygon": [[0, 0], [10, 0], [5, 8]], "feather": 0}),
    "region mask": _with(region={"mask": "eye-mask.png"}),
    "layers": _with(
        frames=_DELETE,
        layers=[
            {"name": "left", "region": REGION, "frames": [{}, {"x": {"u0": -2, "x_U": 64}}]},
            {"frames": [{"y": {"v0": 1}}]},
        ],
    ),
    "ease and at": _with(
        frames=[{"at": 0}, {"x": {"u0": -2, "x_U": 64}, "ease": "in-out", "at": "1.5s"}]
    ),
    "at as a number": _with(frames__1__at=2.25),
}
NEW_INVALID = {
    "two shapes": _with(region={"ellipse": [1, 1, 1, 1], "rect": [0, 0, 1, 1]}),
    "no shape": _with(region={"feather": 2}),
    "zero radius": _with(region={"ellipse": [1, 1, 0, 1]}),
    "negative width": _with(region={"rect": [0, 0, -1, 1]}),
    "two-point polygon": _with(region={"polygon": [[0, 0], [1, 1]]}),
    "negative feather": _with(region={"ellipse": [1, 1, 1, 1], "feather": -1}),
    "mask not a string": _with(region={"mask": 3}),
    "layers and frames": _with(layers=[{"frames": [{}]}]),
    "layers and region": _with(frames=_DELETE, region=REGION, layers=[{"frames": [{}]}]),
    "empty layers": _with(frames=_DELETE, layers=[]),
    "layer without frames": _with(frames=_DELETE, layers=[{"name": "a"}]),
    "layer with empty frames": _with(frames=_DELETE, layers=[{"frames": []}]),
    "unknown ease": _with(frames__1__ease="bounce"),
    "negative at": _with(frames__1__at=-1),
    "at in minutes": _with(frames__1__at="1m"),
    "at without unit": _with(frames__1__at="1.5"),
}


@pytest.mark.parametrize("case", sorted(NEW_VALID))
def test_the_new_fields_validate(case):
    assert errors(NEW_VALID[case]) == []


@pytest.mark.parametrize("case", sorted(NEW_INVALID))
def test_the_new_fields_refuse(case):
    assert errors(NEW_INVALID[case]), case


def test_the_generator_of_the_new_fields_makes_schema_valid_presets(monkeypatch, tmp_path):
    """Once the loader takes region, layers, ease and at, ``valid_presets`` generates them and
    the property above checks them. Here, ahead of the loader: where the loader accepts a
    generated preset with the new fields taken out, the schema must accept it with them (so
    that a later failure points at the loader or the schema, not at the generator)."""
    monkeypatch.setattr(sys.modules[__name__], "_loader_knows", lambda keys, constant: set(keys))
    seen: set[str] = set()

    @PROPERTY
    @given(text=valid_presets())
    def check(text):
        doc = read(text)
        old = json.loads(json.dumps(doc))
        old.pop("region", None)
        if "layers" in old:
            old["frames"] = old.pop("layers")[0]["frames"]
        for frame in old["frames"]:
            for key in NEW_FRAME_KEYS:
                if isinstance(frame, dict):
                    frame.pop(key, None)
        if _accepted(tmp_path, yaml.safe_dump(old)) is None:
            return
        keyframes = [f for f in doc.get("frames", []) if isinstance(f, dict)]
        keyframes += [f for layer in doc.get("layers", []) for f in layer["frames"] if f]
        seen.update(doc, *keyframes)
        assert errors(doc) == [], text

    check()
    assert {"region", "layers", "ease", "at"} <= seen, seen
