"""A region's mask is computed on its window of the frame (motionfx.presets.regions), with
the exact distance transform of motionfx.engine.distance: the same bits as the whole frame
computed from the definition, with distances found by brute force."""

from __future__ import annotations

import math
import random

import cv2
import numpy as np
import pytest

from motionfx.engine.distance import distance_to_zero
from motionfx.presets.regions import Region, region_mask


def brute_distance(outside: np.ndarray) -> np.ndarray:
    """sqrt(min (Δr² + Δc²)) over every zero pixel, in float64: the definition."""
    h, w = outside.shape
    zeros = np.argwhere(outside == 0)
    best = np.full((h, w), np.inf)
    rows, cols = np.arange(h)[:, None], np.arange(w)[None, :]
    for r, c in zeros:
        np.minimum(best, (rows - r) ** 2 + (cols - c) ** 2, out=best)
    return np.sqrt(best)


def whole_frame_mask(region: Region, size, reference) -> np.ndarray:
    """The mask by its definition on every pixel of the frame (regions.region_mask's
    docstring), the feather's distances by brute force."""
    width, height = size
    sx, sy = width / reference[0], height / reference[1]
    x = np.arange(width, dtype=np.float64)[None, :]
    y = (height - 1 - np.arange(height, dtype=np.float64))[:, None]
    if region.shape == "ellipse":
        cx, cy, rx, ry = region.values
        cx, cy = (cx + 0.5) * sx - 0.5, (cy + 0.5) * sy - 0.5
        with np.errstate(over="ignore"):
            mask = (((x - cx) / (rx * sx)) ** 2 + ((y - cy) / (ry * sy)) ** 2 <= 1.0).astype(
                np.float32
            )
    elif region.shape == "rect":
        x0, y0, w, h = region.values
        inside_x = (x + 0.5 >= x0 * sx) & (x + 0.5 < (x0 + w) * sx)
        inside_y = (y + 0.5 >= y0 * sy) & (y + 0.5 < (y0 + h) * sy)
        mask = (inside_x & inside_y).astype(np.float32)
    elif region.shape == "polygon":
        corners = np.array(
            [[(px + 0.5) * sx - 0.5, height - 0.5 - (py + 0.5) * sy] for px, py in region.points]
        )
        canvas = np.zeros((height, width), np.uint8)
        cv2.fillPoly(canvas, [np.round(corners * 256).astype(np.int32)], 1, shift=8)
        mask = canvas.astype(np.float32)
    else:
        assert region.mask is not None
        mask = region.mask
        if mask.shape != (height, width):
            shrink = width * height < mask.shape[0] * mask.shape[1]
            interpolation = cv2.INTER_AREA if shrink else cv2.INTER_LINEAR
            mask = cv2.resize(mask, (width, height), interpolation=interpolation)
        mask = np.clip(mask, 0.0, 1.0).astype(np.float32)
    feather = region.feather * math.sqrt(sx * sy)
    if feather > 0.0:
        outside = (mask <= 0.0).astype(np.uint8)
        if outside.all():
            return mask
        distance = brute_distance(outside).astype(np.float32)  # as the docstring says
        s = np.clip(1.0 - distance.astype(np.float64) / feather, 0.0, 1.0)
        ramp = (s * s * (3.0 - 2.0 * s)).astype(np.float32)
        mask = np.maximum(mask, np.where(outside.astype(bool), ramp, 0.0)).astype(np.float32)
    return mask


def random_region(rng: random.Random, rw: int, rh: int) -> Region:
    shape = rng.choice(["ellipse", "rect", "polygon", "mask"])
    feather = rng.choice([0.0, 0.5, 1.0, 2.5, 4.0, 10.0, 40.0, 1e-40, 500.0])
    if shape == "ellipse":
        values = (
            rng.uniform(-0.5, rw - 0.5),
            rng.uniform(-0.5, rh - 0.5),
            rng.choice([0.1, 0.5, 3.0, rng.uniform(0.1, rw)]),
            rng.choice([0.1, 0.6, 2.0, rng.uniform(0.1, rh)]),
        )
        return Region(shape, values, feather)
    if shape == "rect":
        x, y = rng.randint(0, rw - 1), rng.randint(0, rh - 1)
        return Region(shape, (x, y, rng.randint(1, rw - x), rng.randint(1, rh - y)), feather)
    if shape == "polygon":
        m = rng.randint(3, 9)
        cx, cy, r = rng.uniform(0, rw), rng.uniform(0, rh), rng.uniform(0.5, min(rw, rh) / 2)
        points: list[float] = []
        for j in range(m):
            a = 2 * math.pi * j / m
            px = cx + r * math.cos(a) * rng.uniform(0.3, 1)
            py = cy + r * math.sin(a) * rng.uniform(0.3, 1)
            points += [min(rw - 0.5, max(-0.5, px)), min(rh - 0.5, max(-0.5, py))]
        return Region(shape, tuple(points), feather)
    image = np.zeros((rh, rw), np.float32)
    if rng.random() < 0.9:  # else all black: no pixel inside
        r0, c0 = rng.randint(0, rh - 1), rng.randint(0, rw - 1)
        image[r0 : r0 + rng.randint(1, 12), c0 : c0 + rng.randint(1, 12)] = rng.choice([1, 0.3])
    return Region(shape, (), feather, None, image)


def test_the_distance_transform_is_the_definition_and_the_same_every_call():
    rng = np.random.default_rng(5)
    for _ in range(60):
        h, w = rng.integers(1, 70, 2)
        outside = (rng.random((h, w)) > rng.choice([0.002, 0.05, 0.5, 0.99])).astype(np.uint8)
        got = distance_to_zero(outside)
        assert np.array_equal(got, brute_distance(outside)), (h, w)
        assert np.array_equal(got, distance_to_zero(outside.copy()))
    assert np.isinf(distance_to_zero(np.ones((4, 5), np.uint8))).all()
    # (OpenCV's precise transform, measured when this was written, was neither: up to
    # 1.5e-5 px off beyond 16 px, and 89 of 200 random masks differed between two calls)
    with pytest.raises(ValueError, match="2D uint8"):
        distance_to_zero(np.ones((3, 3), np.float32))


@pytest.mark.parametrize("seed", range(4))
def test_a_region_mask_on_its_window_is_the_whole_frames_bit_for_bit(seed):
    rng = random.Random(seed)
    for _ in range(40):
        rw, rh = rng.randint(8, 60), rng.randint(8, 60)
        size = (
            max(1, int(rw * rng.choice([0.3, 0.5, 1, 1, 1.7, 2.2]))),
            max(1, int(rh * rng.choice([0.3, 0.5, 1, 1, 1.7, 2.2]))),
        )
        region = random_region(rng, rw, rh)
        got = region_mask(region, size, (rw, rh))
        want = whole_frame_mask(region, size, (rw, rh))
        assert got.dtype == np.float32 and got.shape == want.shape
        assert np.array_equal(got, want), (region, size, (rw, rh))


def test_a_feathered_1080p_region_touches_only_its_window():
    """The mask is 1 inside, the feather's ramp out to 4 px, 0 beyond (its window is all the
    work; benchmarks/bench_e2e.py times 16 such layers)."""
    region = Region("ellipse", (480.0, 270.0, 109.0, 61.0), 4.0)
    mask = region_mask(region, (1920, 1080), (1920, 1080))
    rows, cols = np.nonzero(mask)
    assert (cols.min(), cols.max()) == (480 - 109 - 4 + 1, 480 + 109 + 4 - 1)
    assert rows.max() - rows.min() == 2 * (61 + 4 - 1)
    assert mask[1080 - 1 - 270, 480] == 1.0 and mask[1080 - 1 - 270, 480 + 113] == 0.0
