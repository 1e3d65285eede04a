"""Previews and starter presets (issue 12, item 5): ``motionfx preview`` and ``motionfx new``.

The sheet's tiles are checked against frames rendered independently (``render_frames``, the
renderer's own stream), its marks against the preset's numbers worked out by hand (the fixed
point x_U, y_V in the y-up frame, scaled with reference_size; the flow U(x) = u0 + u1*x), and
its size against its bounds. ``motionfx new`` must write a preset that loads and that the
schema accepts.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from motionfx import load_preset, read_image, render_frames, resolve_preset
from motionfx.cli import main
from motionfx.presets.starter import SCHEMA_PATH, starter_text, write_starter
from motionfx.rendering import layer_masks
from motionfx.rendering.preview import (
    ARROW_COLOUR,
    FIXED_COLOUR,
    MAX_COLUMNS,
    MAX_ROWS,
    MAX_THUMBNAIL,
    MAX_TILES,
    REGION_COLOUR,
    contact_sheet,
    flow_arrows,
    sample_frames,
    write_preview,
)

from .test_schema import BUNDLED, errors

ZOOM = resolve_preset("zoom-in")
SAMPLE = ZOOM.sample
LABEL, HEADER, GAP = 16, 20, 4  # the sheet's layout, as motionfx.rendering.preview draws it


def preset_file(folder: Path, frames: list, *, size=(128, 128), loop="none", name="p") -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": name,
                "sample": str(SAMPLE),
                "reference_size": list(size),
                "fps": 10,
                "loop": loop,
                "frames": frames,
            },
            sort_keys=False,
        )
    )
    return path


def tile(sheet, i: int, panel: int = 0) -> np.ndarray:
    x, y = sheet.tile(i)
    w, h = sheet.size
    y += panel * (h + GAP)
    return sheet.image[y : y + h, x : x + w]


def is_mark(pixels: np.ndarray) -> np.ndarray:
    return (pixels == FIXED_COLOUR).all(axis=-1)


# ------------------------------------------------------------------------------ the sheet


def test_sheet_shape_and_tiles_are_the_rendered_frames():
    sheet = contact_sheet("zoom-in", columns=4)
    assert sheet.frames == tuple(range(16)) and (sheet.columns, sheet.rows) == (4, 4)
    w, h = sheet.size
    assert (w, h) == (128, 128)
    assert sheet.image.shape == (HEADER + GAP + 4 * (LABEL + h + GAP), GAP + 4 * (w + GAP), 3)
    assert sheet.image.dtype == np.uint8
    # each tile is the frame the renderer makes, except where a fixed point is marked
    for i, frame in enumerate(render_frames("zoom-in")):
        got = tile(sheet, i)
        marked = is_mark(got)
        assert np.array_equal(got[~marked], frame[~marked]), i
        assert marked.any() == (i != 0), i  # frame 0 is the input: no motion, no fixed point


def test_layers_are_composited_and_their_regions_outlined():
    """both-eyes (two layers in ellipses): each tile is the composited frame the renderer
    writes, not the first layer's motion over the whole image; every tile outlines both
    regions, and the flow arrows stay inside them."""
    preset = resolve_preset("both-eyes")
    sheet = contact_sheet(preset, flow=True, columns=6)
    frames = list(render_frames(preset))
    assert sheet.size == (frames[0].shape[1], frames[0].shape[0])  # no thumbnail resize
    masks = layer_masks(preset, sheet.size)
    near = np.zeros(masks[0].shape, bool)
    for mask in masks:  # a region and the few pixels its arrows and marks reach past it
        near |= cv2.dilate((mask > 0).astype(np.uint8), np.ones((25, 25), np.uint8)) > 0
    for i, k in enumerate(sheet.frames):
        got = tile(sheet, i)
        outline = (got == REGION_COLOUR).all(axis=-1)
        marked = is_mark(got) | outline
        assert np.array_equal(got[~marked], frames[k][~marked]), k
        assert outline.sum() > 100, k  # two ellipse outlines, 17x10 px each at least
        arrows = (tile(sheet, i, panel=1) == ARROW_COLOUR).all(axis=-1)
        assert not arrows[~near].any(), k
    assert any((tile(sheet, i, panel=1) == ARROW_COLOUR).all(axis=-1).any() for i in range(6))


def test_every_tile_is_numbered():
    sheet = contact_sheet("zoom-in", columns=5)  # 16 tiles: 3 full rows and 1 tile
    bands = []
    for i in range(16):
        x, y = sheet.tile(i)
        band = sheet.image[y - LABEL : y, x : x + sheet.size[0]]
        assert (band.max(axis=-1) > 150).sum() > 20, f"tile {i} has no label"
        bands.append(band)
    # the labels differ (index and time), and an empty slot of the last row has none
    assert len({b.tobytes() for b in bands}) == 16
    x, y = sheet.tile(16)
    assert (sheet.image[y - LABEL : y + sheet.size[1], x : x + sheet.size[0]] == 40).all()


def test_fixed_point_is_drawn_where_the_preset_puts_it():
    # zoom-in's last keyframe: x_U = y_V = 64 on 128x128, y up: column 64, row 127 - 64 = 63
    sheet = contact_sheet("zoom-in")
    i = sheet.frames.index(8)  # the second keyframe, (u0, x_U) = (-4, 64) both axes
    marks = np.argwhere(is_mark(tile(sheet, i)))
    assert is_mark(tile(sheet, i))[63, 64]
    assert np.mean(marks[:, 0]) == pytest.approx(63, abs=0.5)
    assert np.mean(marks[:, 1]) == pytest.approx(64, abs=0.5)


def test_fixed_lines_are_scaled_like_the_schedule(tmp_path):
    # written for 64x64, rendered on the 128x128 sample: x_U = 20 -> (20 + 1/2)2 - 1/2 = 40.5,
    # drawn at column 40; y_V = 15 -> 30.5 (y up), row 127 - 30.5 = 96.5, drawn at 96
    path = preset_file(
        tmp_path, [{}, {"x": {"u0": -1, "x_U": 20}}, {"y": {"v0": 1, "y_V": 15}}], size=(64, 64)
    )
    sheet = contact_sheet(path)
    x_only, y_only = is_mark(tile(sheet, 1)), is_mark(tile(sheet, 2))
    assert np.argwhere(x_only.all(axis=0)).ravel().tolist() == [40]
    assert x_only.sum() == 128
    assert np.argwhere(y_only.all(axis=1)).ravel().tolist() == [96]
    assert y_only.sum() == 128
    assert not is_mark(tile(sheet, 0)).any()


def test_a_fixed_point_off_the_image_is_not_drawn():
    sheet = contact_sheet("translation-a")  # x_U = -1000
    assert not any(is_mark(tile(sheet, i)).any() for i in range(len(sheet.frames)))


def test_flow_arrows_are_the_papers_flow_in_rows():
    last = ZOOM.schedule()[8]  # (u0, x_U) = (-4, 64) for x and y: a focus of expansion
    arrows = flow_arrows(last, (128, 128), grid=2)
    # U(x) = -4 + x/16 at column 31.5; rows: y = 127 - row, V(y) = -4 + y/16, d_row = -V
    assert arrows[0] == (31.5, 31.5, -4 + 31.5 / 16, -(-4 + (127 - 31.5) / 16))
    (c, r, dc, dr), *_, (c2, r2, dc2, dr2) = arrows
    assert dc < 0 and dr < 0 and dc2 > 0 and dr2 > 0  # top-left goes up-left: outwards
    out = flow_arrows(resolve_preset("zoom-out").schedule()[8], (128, 128), grid=2)
    assert out[0][2] > 0 and out[0][3] > 0  # a contraction: top-left goes down-right


def test_arrows_are_drawn_on_a_copy_of_the_input():
    plain = contact_sheet("zoom-in", columns=4)
    arrows = contact_sheet("zoom-in", columns=4, flow=True)
    w, h = arrows.size
    assert arrows.image.shape[0] > plain.image.shape[0]  # a second panel per tile
    assert arrows.gain is not None and plain.gain is None
    source = read_image(SAMPLE)
    # frame 0 does not move: its panel is the input itself; the last keyframe's has arrows
    assert np.array_equal(tile(arrows, 0, panel=1), source)
    moving = tile(arrows, 8, panel=1)
    assert not np.array_equal(moving, source)
    green = (moving[..., 1] > 150) & (moving[..., 0] < 100) & (moving[..., 2] < 100)
    assert green.sum() > 50
    # the frames themselves are the same with or without arrows
    for i in range(16):
        assert np.array_equal(tile(arrows, i), tile(plain, i))
    # an arrow points the way of the flow: the top-left one (up-left) ends up-left of its start
    c, r, dc, dr = flow_arrows(ZOOM.schedule()[8], (w, h))[0]
    tip = (round(r + arrows.gain * dr * 0.6), round(c + arrows.gain * dc * 0.6))
    back = (round(r - arrows.gain * dr * 0.6), round(c - arrows.gain * dc * 0.6))
    for (row, col), drawn in ((tip, True), (back, False)):  # green ahead, none behind
        near = green[row - 1 : row + 2, col - 1 : col + 2]
        assert near.any() == drawn, (row, col, moving[row - 1 : row + 2, col - 1 : col + 2])


def test_long_schedules_are_sampled_and_the_sheet_stays_bounded(tmp_path):
    # 10 keyframes with 999 in-betweens each, looping: 10,000 frames
    frames = [{"x": {"u0": (-1) ** k * 0.5 * (k + 1)}, "tween": 999} for k in range(10)]
    path = preset_file(tmp_path, frames, loop="loop")
    assert len(load_preset(path).schedule()) == 10_000
    sheet = contact_sheet(path)
    assert len(sheet.frames) == MAX_TILES and sheet.sampled and sheet.total == 10_000
    assert sheet.frames[0] == 0 and sheet.frames[-1] == 9999
    assert list(sheet.frames) == sorted(set(sheet.frames))
    one = contact_sheet(path, columns=1)
    assert len(one.frames) == MAX_ROWS and one.rows == MAX_ROWS
    # the largest sheet: 12 x 12 tiles of 256 px at most, with the flow panels
    bound_w = GAP + MAX_COLUMNS * (MAX_THUMBNAIL + GAP)
    bound_h = HEADER + GAP + MAX_ROWS * (LABEL + 2 * MAX_THUMBNAIL + 2 * GAP)
    for each in (sheet, one, contact_sheet(path, columns=MAX_COLUMNS, flow=True)):
        assert each.image.shape[0] <= bound_h and each.image.shape[1] <= bound_w


def test_sample_frames():
    assert sample_frames(3, 48) == [0, 1, 2]
    assert sample_frames(10_000, 48)[:3] == [0, 213, 425]
    assert sample_frames(100, 1) == [0]


def test_a_large_input_is_rendered_at_thumbnail_size():
    image = np.full((600, 1000, 3), 128, np.uint8)
    image[::20] = 255
    sheet = contact_sheet("zoom-in", image, columns=2)
    assert sheet.size == (256, 154)  # the longer side at 256, the ratio kept
    # the fixed point is scaled with the schedule: x_U = 64 of 128 -> 128 of 256; y_V = 64
    # of 128 -> 77 of 154, row 153 - 77 = 76
    marks = np.argwhere(is_mark(tile(sheet, 8)))
    assert np.mean(marks[:, 1]) == pytest.approx(128, abs=0.5)
    assert np.mean(marks[:, 0]) == pytest.approx(76, abs=0.5)


def test_fewer_frames_and_smaller_thumbnails():
    sheet = contact_sheet("zoom-in", frames=5, thumbnail=64)
    assert sheet.frames == (0, 4, 8, 11, 15) and sheet.sampled
    assert sheet.size == (64, 64) and (sheet.columns, sheet.rows) == (5, 1)
    # rendered at 64x64 with the schedule scaled: x_U = 64 of 128 -> 32, y_V -> row 63 - 32
    marks = np.argwhere(is_mark(tile(sheet, 2)))
    assert np.mean(marks[:, 1]) == pytest.approx(32, abs=0.5)
    assert np.mean(marks[:, 0]) == pytest.approx(31, abs=0.5)
    assert np.array_equal(
        tile(sheet, 2)[~is_mark(tile(sheet, 2))], _rendered_at_64(8)[~is_mark(tile(sheet, 2))]
    )


def _rendered_at_64(index: int) -> np.ndarray:
    import cv2

    small = cv2.resize(read_image(SAMPLE), (64, 64), interpolation=cv2.INTER_AREA)
    return list(render_frames("zoom-in", small))[index]


def test_write_preview_writes_the_sheet(tmp_path):
    out = tmp_path / "sheet.png"
    sheet = write_preview("funny-eye", out, flow=True)
    assert np.array_equal(read_image(out), sheet.image)
    assert [p.name for p in tmp_path.iterdir()] == ["sheet.png"]


# ---------------------------------------------------------------------- command line


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "motionfx", *args],
        cwd=cwd,
        text=True,
        capture_output=True,
        timeout=300,
        env={k: v for k, v in os.environ.items() if k != "MOTIONFX_PRESET_PATH"},
    )


def cli(*args: str) -> int:
    """``main``'s status, also for a usage error (argparse exits)."""
    try:
        return main(list(args))
    except SystemExit as exit_:
        return exit_.code


def test_preview_command(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["preview", "zoom-in", "-o", "s.png", "--columns", "4", "--flow"]) == 0
    out, err = capsys.readouterr()
    assert out == "" and err == "motionfx: 16 frames, 532x1144 -> s.png\n"
    assert read_image(tmp_path / "s.png").shape == (1144, 532, 3)
    assert main(["preview", "zoom-in", "-o", "q.png", "-q"]) == 0
    assert capsys.readouterr() == ("", "")


def test_preview_says_when_it_samples(tmp_path, capsys):
    frames = [{"x": {"u0": 1}, "tween": 99}, {"x": {"u0": -1}}]
    path = preset_file(tmp_path, frames)
    assert main(["preview", str(path), "-o", str(tmp_path / "s.png")]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0] == (
        "motionfx: warning: 48 of 101 frames shown, sampled evenly (a sheet holds at most 48 tiles)"
    )


BAD_PREVIEWS = {
    "columns 0": (["zoom-in", "-o", "s.png", "--columns", "0"], "must be a whole number >= 1"),
    "columns 13": (["zoom-in", "-o", "s.png", "--columns", "13"], "columns 13: allowed 1 to 12"),
    "no output": (["zoom-in"], "-o/--output"),
    "frames 49": (["zoom-in", "-o", "s.png", "--frames", "49"], "frames 49: allowed 1 to 48"),
    "thumbnail 8": (["zoom-in", "-o", "s.png", "--thumbnail", "8"], "thumbnail 8: allowed 16"),
    "thumbnail 300": (["zoom-in", "-o", "s.png", "--thumbnail", "300"], "to 256"),
    "not an image output": (["zoom-in", "-o", "s.txt"], "cannot write '.txt' images"),
    "missing input": (["zoom-in", "-i", "nope.png", "-o", "s.png"], "nope.png: no such file"),
    "input not an image": (["zoom-in", "-i", "notes.txt", "-o", "s.png"], "notes.txt"),
    "no such preset": (["zom-in", "-o", "s.png"], "did you mean 'zoom-in'"),
    "video input": (["zoom-in", "-i", "clip.mp4", "-o", "s.png"], "clip.mp4: is a video"),
    "sequence input": (["zoom-in", "-i", "frames", "-o", "s.png"], "a preview is made from one"),
    "no clobber": (["zoom-in", "-o", "old.png", "--no-clobber"], "already exists"),
    "output is a folder": (["zoom-in", "-o", "dir.png"], "is a directory"),
}


@pytest.mark.parametrize("case", sorted(BAD_PREVIEWS))
def test_bad_previews_are_one_line_and_write_nothing(case, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("not an image\n")
    (tmp_path / "old.png").write_bytes(b"kept")
    (tmp_path / "dir.png").mkdir()
    (tmp_path / "clip.mp4").write_bytes(b"not even a video")
    (tmp_path / "frames").mkdir()
    (tmp_path / "frames" / "0001.png").write_bytes((tmp_path / "old.png").read_bytes())
    before = sorted(p.name for p in tmp_path.iterdir())
    args, needle = BAD_PREVIEWS[case]
    status = cli("preview", *args)
    out, err = capsys.readouterr()
    assert status == 2 and out == ""
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("motionfx: error: "), err
    assert needle in lines[0], lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert (tmp_path / "old.png").read_bytes() == b"kept"


def test_a_bad_preview_exits_2_from_the_shell(tmp_path):
    proc = run("preview", "zoom-in", "-o", "s.png", "--columns", "99", cwd=tmp_path)
    assert proc.returncode == 2 and proc.stdout == "" and "Traceback" not in proc.stderr
    assert proc.stderr == (
        "motionfx: error: columns 99: allowed 1 to 12 (a sheet is at most 12 columns)\n"
    )
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------- starter presets


@pytest.mark.parametrize("source", BUNDLED, ids=lambda p: p.stem)
def test_a_starter_from_every_bundled_preset_loads_and_validates(source, tmp_path):
    path = write_starter("mine", source, tmp_path)
    assert path == tmp_path / "mine.yaml"
    preset, original = load_preset(path), load_preset(source)
    assert preset.name == "mine" and preset.sample == original.sample
    shift = preset.keyframes[0].line - original.keyframes[0].line  # the starter's header
    assert preset.keyframes == tuple(
        dataclasses.replace(k, line=k.line + shift) for k in original.keyframes
    )  # every field kept (ease and at included), only the lines moved
    assert (preset.fps, preset.loop, preset.method) == (
        original.fps,
        original.loop,
        original.method,
    )
    text = path.read_text()
    assert errors(yaml.safe_load(text)) == []
    first, second = text.splitlines()[:2]
    assert first == f"# yaml-language-server: $schema={SCHEMA_PATH.resolve().as_uri()}"
    assert SCHEMA_PATH.is_file() and second.startswith("# A starter preset, made by")
    # the source's own comments are kept, its old modeline is not
    assert text.count("yaml-language-server") == 1
    assert source.read_text().splitlines()[1] in text.splitlines()


def test_names_that_yaml_would_read_otherwise_are_quoted(tmp_path):
    for name in ("1e5", "yes", "null", "007", "Off"):
        path = write_starter(name, "zoom-in", tmp_path)
        assert load_preset(path).name == name
        assert yaml.safe_load(path.read_text())["name"] == name
        assert errors(yaml.safe_load(path.read_text())) == []
    assert "name: my-zoom\n" in starter_text("my-zoom")


def test_new_command(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["new", "my-zoom"]) == 0
    assert capsys.readouterr() == (
        "",
        "motionfx: my-zoom: starter preset from zoom-in -> my-zoom.yaml\n",
    )
    assert load_preset(tmp_path / "my-zoom.yaml").name == "my-zoom"
    first = (tmp_path / "my-zoom.yaml").read_bytes()
    # --force replaces it (here from another preset); -o names the file
    assert main(["new", "my-zoom", "--from", "funny-eye", "--force", "-q"]) == 0
    assert capsys.readouterr() == ("", "")
    assert (tmp_path / "my-zoom.yaml").read_bytes() != first
    assert load_preset(tmp_path / "my-zoom.yaml").reference_size == (184, 156)
    assert main(["new", "other", "-o", "sub/o.yml"]) == 0
    assert load_preset(tmp_path / "sub" / "o.yml").name == "other"


BAD_NEW = {
    "existing file": (["my-zoom"], "my-zoom.yaml: already exists; not replaced (--force"),
    "bad name": (["../up"], "preset name '../up' is not a plain file name"),
    "hidden name": ([".hidden"], "is not a plain file name"),
    "no such source": (["x", "--from", "zom-in"], "did you mean 'zoom-in'"),
    "not a yaml output": (["x", "-o", "x.txt"], "x.txt: a preset file ends in .yaml"),
    "output in a file": (["x", "-o", "my-zoom.yaml/x.yaml"], "my-zoom.yaml"),
}


@pytest.mark.parametrize("case", sorted(BAD_NEW))
def test_bad_new_is_one_line_and_writes_nothing(case, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "my-zoom.yaml").write_text("kept\n")
    args, needle = BAD_NEW[case]
    assert cli("new", *args) == 2
    out, err = capsys.readouterr()
    lines = err.splitlines()
    assert out == "" and len(lines) == 1 and lines[0].startswith("motionfx: error: "), err
    assert needle in lines[0], lines[0]
    assert [p.name for p in tmp_path.iterdir()] == ["my-zoom.yaml"]
    assert (tmp_path / "my-zoom.yaml").read_text() == "kept\n"
