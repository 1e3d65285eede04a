"""The Green's filter inside a box (engine.window): bit for bit the whole frame's, inside the box."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from motionfx import Flow1D, green_filter
from motionfx.engine.window import dependency_box, green_filter_box

FLOWS = {
    "none": None,
    "drift right": Flow1D(3.0),
    "drift left": Flow1D(-2.5),
    "zoom in, centre inside": Flow1D.from_fixed_point(-4.0, 30.0),
    "zoom in, between samples": Flow1D.from_fixed_point(-3.0, 21.5),
    "zoom out, centre inside": Flow1D.from_fixed_point(3.0, 30.5),
    "zoom in, centre far right": Flow1D.from_fixed_point(-4.0, 200.0),
    "zoom out, centre left": Flow1D.from_fixed_point(2.0, -40.0),
    "below rounding": Flow1D(1e-14),
}


@pytest.mark.parametrize("dtype", ["uint8", "uint16", "float32", "float64"])
def test_the_box_is_the_whole_frames_filter_bit_for_bit(dtype):
    rng = np.random.default_rng(28)
    shape = (67, 90, 3) if dtype in ("uint8", "float32") else (50, 61)
    img = (rng.random(shape) * 250).astype(dtype)
    ys = [
        FLOWS[k]
        for k in ("none", "drift left", "zoom in, between samples", "zoom out, centre left")
    ]
    for fx, fy in itertools.product(FLOWS.values(), ys):
        whole = green_filter(img, fx, fy)
        for _ in range(2):
            r0 = int(rng.integers(0, shape[0] - 1))
            c0 = int(rng.integers(0, shape[1] - 1))
            r1 = int(rng.integers(r0 + 1, shape[0] + 1))
            c1 = int(rng.integers(c0 + 1, shape[1] + 1))
            box = (slice(r0, r1), slice(c0, c1))
            got = green_filter_box(img, fx, fy, box)
            assert got.dtype == whole.dtype and np.array_equal(got, whole[box]), (fx, fy, box)


def test_a_bgra_frame_and_the_whole_frame_as_box():
    img = np.random.default_rng(1).integers(0, 65536, (33, 47, 4), dtype=np.uint16)
    x, y = Flow1D.from_fixed_point(-2.0, 10.0), Flow1D(-1.5)
    whole = green_filter(img, x, y)
    assert np.array_equal(green_filter_box(img, x, y), whole)
    box = (slice(5, 9), slice(30, 47))
    assert np.array_equal(green_filter_box(img, x, y, box), whole[box])


def test_the_dependency_box_reaches_back_to_each_sweeps_start():
    shape = (80, 100, 3)
    box = (slice(10, 20), slice(70, 80))
    zoom_in = Flow1D.from_fixed_point(-5.0, 50.0)  # sweeps start at the centre, go outwards
    assert dependency_box(shape, zoom_in, None, box) == (slice(10, 20), slice(50, 80))
    # a box around the centre depends on the two samples the start interpolates, no more
    centre = Flow1D.from_fixed_point(-5.0, 50.5)
    assert dependency_box(shape, centre, None, (slice(0, 1), slice(50, 51))) == (
        slice(0, 1),
        slice(50, 52),
    )
    # a drift to the right sweeps from the left border; to the left, from the right one
    assert dependency_box(shape, Flow1D(2.0), None, box)[1] == slice(0, 80)
    assert dependency_box(shape, Flow1D(-2.0), None, box)[1] == slice(70, 100)
    # zoom out: sweeps start at the borders and run inwards
    zoom_out = Flow1D.from_fixed_point(5.0, 50.0)
    assert dependency_box(shape, zoom_out, None, box)[1] == slice(70, 100)
    # the y flow is in the paper's y-up frame: v0 > 0 moves content up, so a row depends on
    # the rows below it, down to the bottom border
    assert dependency_box(shape, None, Flow1D(2.0), box) == (slice(10, 80), slice(70, 80))


def test_a_margin_short_of_the_dependency_box_is_not_exact():
    """Why the window must reach the sweep's start: the box filtered on itself plus a
    generous margin (a frame of its own) differs from the whole frame's filter."""
    img = np.random.default_rng(2).random((40, 200)).astype(np.float32)
    x = Flow1D(4.0)  # drift right: columns depend on everything to their left
    box = (slice(0, 40), slice(150, 170))
    whole = green_filter(img, x, None)[box]
    margin = 60  # 15 times the displacement
    local = green_filter(img[:, 150 - margin : 170], x, None)[:, margin:]
    assert not np.array_equal(local, whole)
    assert np.array_equal(green_filter_box(img, x, None, box), whole)


@pytest.mark.parametrize("kind", ["rotate", "oversample"])
def test_a_layer_that_rotates_or_oversamples_is_not_boxed(kind):
    """The box path filters a separable flow at the plain sampling only: a layer that
    rotates (or a green ``oversample``) gets render_frame's whole filter, composited in its
    mask, as it would without boxes (the box path would drop the rotation)."""
    from motionfx.presets.keyframes import Affine, FrameFlow
    from motionfx.rendering.composite import composite
    from motionfx.rendering.pipeline import render_frame, render_layers

    img = np.random.default_rng(3).random((48, 64, 3)).astype(np.float32)
    x = Flow1D.from_fixed_point(-0.05 * 32, 32.0)
    affine = Affine(rotate=4.0, center=(32.0, 24.0)) if kind == "rotate" else None
    frame = FrameFlow(x, x, index=1, affine=affine)
    options = {"oversample": 2} if kind == "oversample" else None
    mask = np.zeros(img.shape[:2], np.float32)
    mask[10:30, 20:40] = 1.0
    got = render_layers(img, [frame], [mask], "green", 2, options)
    whole = render_frame(img, frame, "green", 2, options)
    assert np.array_equal(got, composite(img, whole, mask))
    # and it differs from the separable, plain-sampled box filter (what was dropped)
    plain = render_layers(img, [FrameFlow(x, x, index=1)], [mask], "green", 2, None)
    assert np.abs(got - plain)[10:30, 20:40].max() > 1e-3


def test_the_box_path_runs_the_kernels_warmup_compiled():
    """green_filter_box's tables are read-only like green's own, so a render with regions
    compiles nothing after ``motionfx warmup`` (writeable tables were 3 more specialisations)."""
    import motionfx
    from motionfx.engine import green, warp

    motionfx.warmup(quiet=True)
    kernels = (green._sweep_inner, green._sweep_outer, green._sweep_lines, warp._bilinear)
    before = [len(k.signatures) for k in kernels]
    img = np.random.default_rng(2).random((40, 60, 3)).astype(np.float32)
    fx, fy = Flow1D.from_fixed_point(-2.0, 30.0), Flow1D.from_fixed_point(-2.0, 20.0)
    for image in (img, (img * 255).astype(np.uint8)):
        green_filter_box(image, fx, fy, (slice(5, 15), slice(40, 50)))
    assert [len(k.signatures) for k in kernels] == before
