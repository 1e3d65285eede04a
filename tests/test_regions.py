"""Regions, layers, easing and ``at:`` times (issue 12).

The bit-identical outside of a region is checked on real renders (8-bit BGR, BGRA with
varying alpha, 16-bit) against a region computed here by plain geometry, not through
``region_mask``; layers against single-layer whole-frame renders; easings against their
closed forms written independently of ``EASES``; ``at`` times against frame arithmetic.
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import cv2
import numpy as np
import pytest

from motionfx import load_preset, render_frames
from motionfx.errors import PresetError
from motionfx.presets import SAMPLES_DIR, region_mask
from motionfx.rendering.composite import composite

SAMPLE = SAMPLES_DIR / "zoom.png"  # 128x128 BGR photograph


def write_preset(folder: Path, body: str, *, size=(128, 128), fps=12, loop="none") -> Path:
    path = folder / "p.yaml"
    path.write_text(
        f"name: p\nsample: {SAMPLE}\nreference_size: [{size[0]}, {size[1]}]\nfps: {fps}\n"
        f"loop: {loop}\n" + textwrap.dedent(body)
    )
    return path


def ellipse_far(size, cx, cy, rx, ry, margin):
    """Pixels (rows down) whose centre is farther than ``margin`` px outside the ellipse's
    bounding box, in the y-up frame: the part that must be the input exactly."""
    w, h = size
    x = np.arange(w)[None, :]
    y = (h - 1 - np.arange(h))[:, None]
    return (np.abs(x - cx) > rx + margin) | (np.abs(y - cy) > ry + margin)


REGION = """\
region: {ellipse: [70, 80, 22, 12], feather: 5}
frames:
  - tween: 2
  - x: {u0: -6, x_U: 70}
    y: {v0: 4, y_V: 80}
"""


def test_outside_a_region_the_render_is_the_input_bit_for_bit(tmp_path):
    preset = load_preset(write_preset(tmp_path, REGION))
    image = cv2.imread(str(SAMPLE))
    frames = list(render_frames(preset))
    far = ellipse_far((128, 128), 70, 80, 22, 12, 5 + 1)
    assert len(frames) == 4 and far.sum() > 10000  # 13 k pixels checked per frame
    for frame in frames:
        assert frame.dtype == np.uint8
        assert np.array_equal(frame[far], image[far])  # max |out - in| = 0 there
    inside = ~ellipse_far((128, 128), 70, 80, 0, 0, 8)  # a 17x17 block at the centre
    assert np.abs(frames[-1][inside].astype(int) - image[inside]).max() > 20  # it moved
    # ... and region_mask agrees: exactly 0 where the geometry says "far"
    mask = region_mask(preset.layers[0].region, (128, 128), (128, 128))
    assert mask[far].max() == 0.0 and mask[inside].min() == 1.0


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
def test_outside_a_region_bgra_and_16_bit_are_kept_exactly(tmp_path, dtype):
    preset = load_preset(write_preset(tmp_path, REGION))
    rng = np.random.default_rng(1)
    scale = np.iinfo(dtype).max
    bgr = (cv2.imread(str(SAMPLE)).astype(np.float64) / 255 * scale).astype(dtype)
    alpha = rng.integers(0, scale + 1, (128, 128), dtype=np.int64).astype(dtype)
    alpha[:, :20] = 0  # transparent columns, some under the feather's rows
    image = np.dstack([bgr, alpha])
    far = ellipse_far((128, 128), 70, 80, 22, 12, 6)
    for frame in render_frames(preset, image):
        assert frame.dtype == dtype and frame.shape == (128, 128, 4)
        assert np.array_equal(frame[far], image[far])


def test_a_region_scales_with_the_input_in_the_y_up_frame(tmp_path):
    # rect [x, y, w, h]: the pixels x..x+w-1, y..y+h-1 with y up from the bottom row
    path = write_preset(
        tmp_path, "region: {rect: [0, 0, 10, 5]}\nframes: [{x: {u0: 3}}]\n", size=(64, 64)
    )
    region = load_preset(path).layers[0].region
    mask = region_mask(region, (64, 64), (64, 64))
    expected = np.zeros((64, 64), np.float32)
    expected[59:, :10] = 1.0  # the bottom 5 rows, the first 10 columns
    assert np.array_equal(mask, expected)
    twice = region_mask(region, (128, 128), (64, 64))  # scaled as x_U is: x by W/W_ref
    assert twice.sum() == 20 * 10 and twice[118:, :20].all()


@pytest.mark.parametrize(
    "shape",
    [
        "ellipse: [20, 30, 6, 6]",
        "rect: [14, 24, 13, 13]",
        "polygon: [[14, 24], [26, 24], [26, 36], [14, 36]]",
    ],
    ids=["ellipse", "rect", "polygon"],
)
@pytest.mark.parametrize("size", [(256, 256), (37, 53)], ids=["4x", "shrunk"])
def test_a_region_stays_on_the_fixed_point_at_any_size(tmp_path, shape, size):
    """Regions scale as the flows' fixed points do, as pixel centres ((p + 1/2)·s - 1/2,
    issue 26): a shape centred on (x_U, y_V) = (20, 30) at 64x64 stays centred on the
    scheduled fixed point at 4x (81.5, 121.5), where scaling by x·s put it 1.5 px off, and when
    shrunk. Each shape is symmetric about (20, 30), so its mask's centroid is its centre. (The
    rect's old rule was already right where its scaled edges are whole numbers, as at 4x.)"""
    path = write_preset(
        tmp_path,
        f"region: {{{shape}}}\nframes: [{{x: {{u0: 2, x_U: 20}}, y: {{v0: 2, y_V: 30}}}}]\n",
        size=(64, 64),
    )
    preset = load_preset(path)
    frame = preset.schedule(size)[0]
    mask = region_mask(preset.layers[0].region, size, (64, 64)).astype(np.float64)
    w, h = size
    x = np.arange(w)[None, :]
    y = (h - 1 - np.arange(h))[:, None]
    centroid = ((mask * x).sum() / mask.sum(), (mask * y).sum() / mask.sum())
    # half a pixel of asymmetry where scaled edges fall between pixel centres, and for
    # cv2.fillPoly, which takes in both pixels of an edge on a tie (measured 82.0 at 4x)
    tol = 0.02 if size == (256, 256) and "polygon" not in shape else 0.5
    assert centroid[0] == pytest.approx(frame.x.fixed_point, abs=tol)
    assert centroid[1] == pytest.approx(frame.y.fixed_point, abs=tol)
    if size == (256, 256):
        assert frame.x.fixed_point == 81.5 and frame.y.fixed_point == 121.5


def test_the_feather_is_a_smoothstep_over_its_width():
    from motionfx.presets import Region

    region = Region("rect", (10.0, 0.0, 5.0, 1.0), feather=4.0)
    row = region_mask(region, (30, 1), (30, 1))[0]
    assert np.array_equal(row[10:15], np.ones(5))
    for d in range(1, 6):  # d px right of the rect's last pixel
        s = max(0.0, 1 - d / 4)
        assert row[14 + d] == pytest.approx(s * s * (3 - 2 * s), abs=1e-6)
    assert row[18:].max() == 0.0 and row[:6].max() == 0.0


def test_polygon_and_mask_regions(tmp_path):
    # a triangle: pixel centres inside it (cv2.fillPoly's rule), checked by barycentric sign
    path = write_preset(
        tmp_path,
        "region: {polygon: [[10, 10], [50, 10], [10, 50]]}\nframes: [{x: {u0: 2}}]\n",
        size=(64, 64),
    )
    mask = region_mask(load_preset(path).layers[0].region, (64, 64), (64, 64))
    x = np.arange(64)[None, :]
    y = 63 - np.arange(64)[:, None]
    strictly = (x > 10.5) & (y > 10.5) & (x + y < 59.5)
    outside = (x < 9.5) | (y < 9.5) | (x + y > 60.5)
    assert mask[strictly].min() == 1.0 and mask[outside].max() == 0.0
    # a mask image: white = effect, grey = partial; its own size only
    picture = np.zeros((64, 64), np.uint8)
    picture[5:20, 30:40] = 255
    picture[40:50, 0:8] = 128
    cv2.imwrite(str(tmp_path / "m.png"), picture)
    path = write_preset(tmp_path, "region: {mask: m.png}\nframes: [{x: {u0: 2}}]\n", size=(64, 64))
    mask = region_mask(load_preset(path).layers[0].region, (64, 64), (64, 64))
    assert np.array_equal(mask, picture / np.float32(255))
    cv2.imwrite(str(tmp_path / "m.png"), picture[:32])
    with pytest.raises(PresetError, match=r"p.yaml:6: field 'region.mask': m.png is 64x32"):
        load_preset(path)


def test_composite_blends_premultiplied_and_copies_elsewhere():
    base = np.zeros((1, 3, 4), np.uint8)
    base[0, :, :3] = (0, 0, 255)  # opaque red
    base[0, :, 3] = 255
    over = np.zeros((1, 3, 4), np.uint8)
    over[0, :, :3] = (255, 0, 0)  # transparent blue: its colour must not show
    mask = np.array([[0.0, 0.5, 1.0]], np.float32)
    out = composite(base, over, mask)
    assert out[0, 0].tolist() == [0, 0, 255, 255]  # copied
    assert out[0, 1].tolist() == [0, 0, 255, 128]  # red at half coverage, no blue
    assert out[0, 2].tolist() == [255, 0, 0, 0]  # copied, colour and all


# --------------------------------------------------------------------------------- layers

LAYERS = """\
layers:
  - name: wide
    region: {rect: [0, 0, 80, 128]}
    frames:
      - x: {u0: 5}
        tween: 4
      - x: {u0: -5}
  - name: late
    region: {rect: [40, 0, 88, 128]}
    frames:
      - y: {v0: 4}
        tween: 1
      - y: {v0: -4}
"""


def test_layers_are_composited_in_order_and_short_ones_hold_their_last_frame(tmp_path):
    preset = load_preset(write_preset(tmp_path, LAYERS))
    schedules = preset.layer_schedules()
    assert [len(s) for s in schedules] == [6, 6]  # the longest layer: 1 + 4 + 1
    late = schedules[1]
    assert [f.keyframe for f in late] == [0, None, 1, None, None, None]
    assert all(f.y == late[2].y for f in late[2:])  # held: v0 = -4 to the end
    frames = list(render_frames(preset))
    # each layer alone, over the whole frame: the reference for its part of the composite
    alone = []
    for i, layer in enumerate(["wide", "late"]):
        body = LAYERS.split("  - name: ")[i + 1].split("\n", 2)[2]  # its frames
        folder = tmp_path / layer
        folder.mkdir()
        single = write_preset(folder, textwrap.dedent(body))
        alone.append(list(render_frames(load_preset(single))))
    assert len(alone[0]) == 6 and len(alone[1]) == 3
    for k, frame in enumerate(frames):
        # columns 0..39: the first layer only; 40..127: the second, over it
        assert np.array_equal(frame[:, :40], alone[0][k][:, :40])
        assert np.array_equal(frame[:, 40:], alone[1][min(k, 2)][:, 40:])


def test_a_preset_without_layers_is_one_layer(tmp_path):
    preset = load_preset(write_preset(tmp_path, "frames:\n  - tween: 1\n  - x: {u0: 2}\n"))
    assert len(preset.layers) == 1 and preset.is_plain
    assert preset.layers[0].keyframes == preset.keyframes


# --------------------------------------------------------------------------- ease and time

# closed forms, written here from their definitions (not read from motionfx)
CLOSED = {
    "linear": lambda t: t,
    "in": lambda t: t**2,
    "out": lambda t: t * (2 - t),
    "in-out": lambda t: 2 * t**2 if t < 0.5 else -1 + (4 - 2 * t) * t,
    "sine": lambda t: math.sin(math.pi * t / 2) ** 2,
}


@pytest.mark.parametrize("ease", sorted(CLOSED))
def test_easing_curves_follow_their_closed_forms(tmp_path, ease):
    # a uniform flow is tweened linearly in u0: u0(t) = 10 * ease(t) from 0 to 10
    body = f"frames:\n  - x: {{u0: 0.5}}\n    tween: 9\n  - x: {{u0: 10.5}}\n    ease: {ease}\n"
    schedule = load_preset(write_preset(tmp_path, body)).schedule()
    got = [f.x.u0 - 0.5 for f in schedule]
    want = [10 * CLOSED[ease](j / 10) for j in range(11)]
    assert got == pytest.approx(want, abs=1e-12)
    if ease != "linear":
        assert max(abs(g - j) for g, j in zip(got, range(11))) > 0.4  # not linear


def test_at_places_keyframes_in_seconds(tmp_path):
    body = """\
    frames:
      - {}
      - {at: 1s, x: {u0: 1}}
      - {at: 1.5, x: {u0: 2}, tween: 2}
      - {x: {u0: 3}}
      - {at: "2.2 s", x: {u0: 4}}
    """
    preset = load_preset(write_preset(tmp_path, body, fps=10))
    schedule = preset.schedule()
    keys = {f.keyframe: f.index for f in schedule if f.keyframe is not None}
    # 1 s -> frame 10; 1.5 -> 15; tween 2 -> 18; 2.2 s -> 22
    assert keys == {0: 0, 1: 10, 2: 15, 3: 18, 4: 22}
    assert [k.tween for k in preset.keyframes] == [9, 4, 2, 3, 0]
    assert [k.at for k in preset.keyframes] == [None, 1.0, 1.5, None, 2.2]
    assert [f.time for f in schedule] == [i / 10 for i in range(23)]
    assert schedule[22].time == pytest.approx(2.2)


def test_at_and_a_matching_tween_agree_and_a_time_rounds_to_its_frame(tmp_path):
    # 0.54 s at 12 fps is frame 6.48 -> 6: a tween of 5 says the same
    body = "frames:\n  - tween: 5\n  - {at: 0.54s, x: {u0: 1}}\n"
    preset = load_preset(write_preset(tmp_path, body))
    assert len(preset.schedule()) == 7


def test_show_prints_every_frames_time(tmp_path, capsys):
    from motionfx.cli import main

    path = write_preset(tmp_path, "frames:\n  - {}\n  - {at: 0.5s, x: {u0: 1}}\n", fps=4)
    assert main(["show", str(path)]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()[3:]]
    assert [row[1] for row in rows] == ["0.000s", "0.250s", "0.500s"]
    assert rows[2][2] == "1"  # keyframe 1 at 0.5 s


@pytest.mark.parametrize("name", ["beating-heart", "both-eyes", "rocket-rises"])
def test_the_bundled_region_presets_keep_the_rest_of_the_photograph(name):
    # measured when written: 0 over 827 k, 668 k and 1.1 M pixels (13, 12, 19 frames)
    from motionfx import read_image, resolve_preset

    preset = resolve_preset(name)
    image = read_image(preset.sample)
    size = (image.shape[1], image.shape[0])
    masks = [region_mask(layer.region, size, preset.reference_size) for layer in preset.layers]
    outside = np.all([mask == 0 for mask in masks], axis=0)
    assert outside.mean() > 0.8  # most of the photograph is outside
    moved = 0
    for frame in render_frames(preset):
        assert np.array_equal(frame[outside], image[outside])
        moved = max(moved, int(np.abs(frame.astype(int) - image)[~outside].max()))
    assert moved > 50  # and the region does move


def test_a_region_around_a_single_pixel_centre_is_accepted(tmp_path):
    # the one pixel (3, 4) of y-up coordinates; 0.2 px off its centre the same ellipse is empty
    body = "region: {ellipse: [3, 4, 0.3, 0.3]}\nframes: [{x: {u0: 1}}]\n"
    region = load_preset(write_preset(tmp_path, body, size=(8, 8))).layers[0].region
    mask = region_mask(region, (8, 8), (8, 8))
    assert mask.sum() == 1 and mask[8 - 1 - 4, 3] == 1
    with pytest.raises(PresetError, match="covers no pixel"):
        load_preset(write_preset(tmp_path, body.replace("[3, 4,", "[3.5, 4,"), size=(8, 8)))


def test_a_starter_is_not_made_from_a_preset_with_a_mask(tmp_path):
    """The mask is named relative to its preset; a starter written elsewhere would lose it."""
    from motionfx.errors import InputError
    from motionfx.presets.starter import starter_text

    picture = np.zeros((64, 64), np.uint8)
    picture[5:20, 30:40] = 255
    cv2.imwrite(str(tmp_path / "m.png"), picture)
    path = write_preset(tmp_path, "region: {mask: m.png}\nframes: [{x: {u0: 2}}]\n", size=(64, 64))
    with pytest.raises(InputError, match=r"p.yaml: uses a mask image \(m.png\)"):
        starter_text("copy", path)


def test_a_vanishing_feather_is_no_feather(recwarn):
    """A feather too small for float32 (found by the fuzzer) divided by zero; now it is the
    shape itself, without a warning."""
    from motionfx.presets.regions import Region

    eye = Region("ellipse", (4.0, 2.0, 2.0, 1.0))
    thin = Region("ellipse", (4.0, 2.0, 2.0, 1.0), feather=1e-50)
    assert np.array_equal(region_mask(thin, (9, 5), (9, 5)), region_mask(eye, (9, 5), (9, 5)))
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


def test_a_vanishing_ellipse_is_empty_without_an_overflow_warning():
    # issue 26: "overflow encountered in divide" from the ellipse test of a tiny radius
    import dataclasses
    import warnings

    from motionfx.presets.regions import Region

    fields = {f.name for f in dataclasses.fields(Region)}
    for centre, inside in ((5.5, 0), (5.0, 1)):  # between pixel centres, then on one
        values = dict(shape="ellipse", values=(centre, centre, 1e-300, 1e-300), feather=0.0)
        region = Region(**{k: v for k, v in values.items() if k in fields})
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            mask = region_mask(region, (12, 10), (12, 10))
        assert mask.shape == (10, 12) and mask.sum() == inside
