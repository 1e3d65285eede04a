"""The comparison grid and the Fig. 8 still: layout, labels, crops."""

from __future__ import annotations

import numpy as np
import pytest

from motionfx.engine.flow import Flow1D
from motionfx.rendering.compare import (
    compare_grid,
    grid_shape,
    label_box,
    label_tile,
    method_tiles,
    separator_width,
    still_figure,
    white_value,
)

NAMES = ["input", "green", "exact", "acha-peleg", "martinsen", "freeman"]


def random_tiles(n, shape=(128, 128, 3), dtype=np.uint8, seed=0):
    rng = np.random.default_rng(seed)
    top = white_value(dtype)
    tiles = []
    for k in range(n):
        # Mid-range values, so a white text pixel or the black box always differs.
        a = rng.uniform(0.2 * top, 0.8 * top, shape)
        tiles.append(
            (
                NAMES[k % len(NAMES)] + ("" if k < len(NAMES) else str(k)),
                a.astype(dtype) if dtype != np.uint8 else np.rint(a).astype(dtype),
            )
        )
    return tiles


@pytest.mark.parametrize(
    "n, columns, expected",
    [
        (1, None, (1, 1)),
        (4, None, (1, 4)),
        (5, None, (2, 3)),
        (6, None, (2, 3)),
        (9, None, (3, 3)),
        (10, None, (3, 4)),
        (5, 2, (3, 2)),
        (3, 7, (1, 3)),
    ],
)
def test_grid_shape(n, columns, expected):
    assert grid_shape(n, columns) == expected


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.float32])
def test_label_changes_the_box_and_nothing_else(dtype):
    ((name, tile),) = random_tiles(1, dtype=dtype)
    name = "acha-peleg"
    x, y, w, h = label_box(tile.shape, name)
    labelled = label_tile(tile, name)
    assert labelled.dtype == tile.dtype and labelled.shape == tile.shape
    changed = np.any(labelled != tile, axis=2)
    inside = np.zeros_like(changed)
    inside[y : y + h, x : x + w] = True
    assert not changed[~inside].any()
    assert changed[inside].mean() > 0.95  # the box is filled, not just the glyphs
    box = labelled[y : y + h, x : x + w]
    # Black background and white glyphs, in the tile's dtype.
    assert (box == 0).all(axis=2).mean() > 0.4
    # The glyphs of a 10-letter name: over 100 pixels above half white (158 measured).
    assert (box > 0.5 * white_value(dtype)).all(axis=2).sum() > 100
    # Legible at 128×128: text about 11 px high, the box inside the tile's top-left quarter
    # in height and fitting its width.
    assert (x, y) == (0, 0) and 12 <= h <= 32 and w <= 128


def test_long_label_shrinks_to_fit_a_narrow_tile():
    x, y, w, h = label_box((128, 40, 3), "acha-peleg")
    assert w <= 40 and h >= 6


@pytest.mark.parametrize("n", [3, 5, 6])
def test_grid_layout(n):
    tiles = random_tiles(n)
    grid = compare_grid(tiles)
    rows, cols = grid_shape(n)
    s = separator_width((128, 128))
    assert s == 2
    assert grid.shape == (rows * 128 + (rows - 1) * s, cols * 128 + (cols - 1) * s, 3)
    assert grid.dtype == np.uint8
    separators = np.ones(grid.shape[:2], bool)
    for k in range(rows * cols):
        r0, c0 = (k // cols) * (128 + s), (k % cols) * (128 + s)
        cell = grid[r0 : r0 + 128, c0 : c0 + 128]
        separators[r0 : r0 + 128, c0 : c0 + 128] = False
        if k < n:
            name, tile = tiles[k]
            np.testing.assert_array_equal(cell, label_tile(tile, name))
        else:
            assert (cell == 0).all()  # empty cell
    assert (grid[separators] == 255).all()


def test_grid_columns_and_gray_tiles():
    tiles = random_tiles(4)
    gray = tiles[1][1][..., 0]
    tiles[1] = ("gray", gray)
    grid = compare_grid(tiles, columns=2)
    assert grid.shape == (258, 258, 3)
    cell = grid[:128, 130:258]
    expected = label_tile(np.repeat(gray[..., None], 3, axis=2), "gray")
    np.testing.assert_array_equal(cell, expected)


def test_grid_rejects_mismatched_tiles():
    tiles = random_tiles(2)
    with pytest.raises(ValueError, match="every tile must match"):
        compare_grid([tiles[0], ("small", tiles[1][1][:64])])
    with pytest.raises(ValueError, match="every tile must match"):
        compare_grid([tiles[0], ("float", tiles[1][1].astype(np.float32))])
    with pytest.raises(ValueError):
        compare_grid([])


@pytest.mark.parametrize("dtype", [np.uint8, np.float32])
def test_still_figure_layout(dtype):
    tiles = random_tiles(4, shape=(120, 100, 3), dtype=dtype)
    fig = still_figure(tiles, crop_fraction=0.35, zoom=2)
    s = separator_width((120, 100))
    ch, cw = 42, 35  # round(0.35·120), round(0.35·100)
    column = max(100, 2 * cw)
    assert fig.shape == (120 + s + 2 * ch, 4 * column + 3 * s, 3) and fig.dtype == dtype
    for k, (name, tile) in enumerate(tiles):
        c0 = k * (column + s)
        np.testing.assert_array_equal(fig[:120, c0 : c0 + 100], label_tile(tile, name))
        big = fig[120 + s :, c0 : c0 + 2 * cw]
        # Nearest-neighbour enlargement of the upper-right corner: pixel replication.
        corner = tile[:ch, 100 - cw :]
        replicated = corner.repeat(2, axis=0).repeat(2, axis=1)
        np.testing.assert_array_equal(big, label_tile(replicated, f"{name} x2"))
        x, y, w, h = label_box(replicated.shape, f"{name} x2")
        assert w < 2 * cw and h < 2 * ch  # the label leaves most of the crop visible


def test_still_figure_wide_crop_widens_the_column():
    tiles = random_tiles(2, shape=(40, 40, 3))
    fig = still_figure(tiles, crop_fraction=1.0, zoom=3)
    assert fig.shape == (40 + 2 + 120, 2 * 120 + 2, 3)
    with pytest.raises(ValueError):
        still_figure(tiles, crop_fraction=0.0)
    with pytest.raises(ValueError):
        still_figure(tiles, zoom=0)


def test_method_tiles_puts_the_input_first():
    img = np.random.default_rng(1).random((24, 32, 3)).astype(np.float32)
    flow = Flow1D.from_fixed_point(-2.0, 16.0)
    tiles = method_tiles(
        img, ["exact", "acha-peleg"], flow, flow, 0, 4, {"acha-peleg": {"sigma": 1.0}}
    )
    assert [name for name, _ in tiles] == ["input", "exact", "acha-peleg"]
    assert tiles[0][1] is img
    assert all(t.shape == img.shape and t.dtype == img.dtype for _, t in tiles)
    grid = compare_grid(tiles)
    assert grid.shape == (24, 3 * 32 + 2 * 2, 3)


def test_a_layered_preset_is_compared_through_its_regions():
    """both-eyes: every method's tile is composited through the eye regions as the renderer
    does: the face below the eyes is the input in every column, the eyes are not."""
    from motionfx.rendering import COMPARE_METHODS, comparison_still

    figure = comparison_still("both-eyes", 6)
    w, sep = 240, 2  # the 240x240 sample: columns of max(240, 2 x 120), 2 px separators
    assert figure.shape[1] == (1 + len(COMPARE_METHODS)) * (w + sep) - sep
    face, eye = (slice(160, 240), slice(0, w)), (slice(88, 110), slice(66, 102))
    for k in range(1, 1 + len(COMPARE_METHODS)):
        column = slice(k * (w + sep), k * (w + sep) + w)
        tile = figure[:240, column]
        assert np.array_equal(tile[face], figure[:240, :w][face]), COMPARE_METHODS[k - 1]
        assert not np.array_equal(tile[eye], figure[:240, :w][eye]), COMPARE_METHODS[k - 1]
