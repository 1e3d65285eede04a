"""`motionfx presets`' index (motionfx.presets.index): a listing served from it says what a
fresh validation says, and any change to a file the validation read sends it back to the
loader."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from motionfx.presets import PRESETS_DIR, find_presets
from motionfx.presets import index as idx

ROOT = Path(__file__).resolve().parent.parent

PRESET = """name: {name}
description: {description}
sample: {sample}
reference_size: [32, 32]
fps: 12
frames:
  - {{}}
  - x: {{u0: -2, u1: 0}}
    tween: {tween}
"""


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    home = tmp_path / "cache"
    monkeypatch.setenv("XDG_CACHE_HOME", str(home))
    return home / "motionfx" / "presets-index.json"


def write_preset(folder: Path, name="mine", description="Mine.", tween=3, sample="s.png"):
    path = folder / f"{name}.yaml"
    path.write_text(PRESET.format(name=name, description=description, sample=sample, tween=tween))
    return path


def fresh(paths):
    """What the loader says, with no index at all."""
    from motionfx.presets import load_preset

    rows = []
    for path in paths:
        try:
            preset = load_preset(path)
        except Exception as exc:
            rows.append({"error": str(exc)})
        else:
            rows.append(
                {
                    "description": preset.description,
                    "sample": str(preset.sample),
                    "frames": len(preset.schedule()),
                }
            )
    return rows


def test_the_bundled_listing_from_the_index_is_the_loaders(cache):
    paths = [entry.path for entry in find_presets()]
    first = idx.describe(paths)
    assert cache.is_file()
    kept = json.loads(cache.read_text())["entries"]
    assert sorted(kept) == sorted(map(str, paths))
    assert idx.describe(paths) == first == fresh(paths)
    assert len(paths) >= 20 and all("frames" in row for row in first)


def test_a_listing_from_the_index_loads_no_parser(cache, tmp_path):
    """The second process takes every row from the index: neither PyYAML nor the loader (nor
    NumPy or OpenCV) is imported."""
    code = (
        "import sys\n"
        "from motionfx.cli.main import main\n"
        "status = main(['presets', '--json'])\n"
        "loaded = [m for m in ('yaml', 'motionfx.presets.build', 'numpy', 'cv2') "
        "if m in sys.modules]\n"
        "sys.stderr.write(repr(loaded))\n"
        "raise SystemExit(status)\n"
    )
    env = {**os.environ, "XDG_CACHE_HOME": str(cache.parent.parent), "PYTHONPATH": str(ROOT)}
    env.pop("MOTIONFX_PRESET_PATH", None)
    runs = [
        subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=tmp_path
        )
        for _ in range(2)
    ]
    assert [r.returncode for r in runs] == [0, 0]
    assert "'yaml'" in runs[0].stderr  # the first one validated
    assert runs[1].stderr == "[]"
    assert json.loads(runs[0].stdout) == json.loads(runs[1].stdout)


def test_a_changed_preset_is_validated_again(cache, tmp_path):
    (tmp_path / "s.png").write_bytes(cv2.imencode(".png", np.zeros((32, 32), np.uint8))[1])
    path = write_preset(tmp_path, description="First.", tween=3)
    assert idx.describe([path])[0]["frames"] == 5
    write_preset(tmp_path, description="Second text.", tween=7)  # another size
    assert idx.describe([path]) == fresh([path])
    assert idx.describe([path])[0]["description"] == "Second text."
    # the same size, only the time moved: still seen
    write_preset(tmp_path, description="Third text..", tween=7)
    stamp = os.stat(path)
    os.utime(path, ns=(stamp.st_atime_ns, stamp.st_mtime_ns + 1_000_000))
    assert idx.describe([path])[0]["description"] == "Third text.."


def test_a_sample_that_goes_away_or_a_broken_file_is_an_error_every_time(cache, tmp_path):
    sample = tmp_path / "s.png"
    sample.write_bytes(cv2.imencode(".png", np.zeros((32, 32), np.uint8))[1])
    path = write_preset(tmp_path)
    assert "frames" in idx.describe([path])[0]
    sample.unlink()
    row = idx.describe([path])[0]
    assert row == fresh([path])[0] and "no such image file" in row["error"]
    # the sample comes back: listed again (an error is never kept)
    sample.write_bytes(cv2.imencode(".png", np.zeros((32, 32), np.uint8))[1])
    assert "frames" in idx.describe([path])[0]
    path.write_text("name: [unclosed\n")
    first, second = idx.describe([path]), idx.describe([path])
    assert first == second == fresh([path]) and "malformed YAML" in first[0]["error"]


def test_a_changed_mask_is_validated_again(cache, tmp_path):
    (tmp_path / "s.png").write_bytes(cv2.imencode(".png", np.zeros((32, 32), np.uint8))[1])
    mask = tmp_path / "m.png"
    mask.write_bytes(cv2.imencode(".png", np.full((32, 32), 255, np.uint8))[1])
    path = write_preset(tmp_path)
    path.write_text(path.read_text() + "region: {mask: m.png}\n")
    assert "frames" in idx.describe([path])[0]
    kept = json.loads(cache.read_text())["entries"][str(path)]["files"]
    assert [Path(f[0]).name for f in kept] == ["mine.yaml", "s.png", "m.png"]
    mask.write_bytes(cv2.imencode(".png", np.full((16, 16), 255, np.uint8))[1])  # wrong size
    row = idx.describe([path])[0]
    assert row == fresh([path])[0] and "error" in row


@pytest.mark.parametrize(
    "content",
    [
        b"not json",
        b"[]",
        b'{"format": 1, "code": [], "entries": {}}',  # another code stamp
        b" " * (idx.MAX_INDEX_BYTES + 1),
        b"[" * 200_000,  # nested past the interpreter's stack
        None,  # entries forged with rows of the wrong types
    ],
)
def test_a_bad_or_stale_index_is_ignored_and_rewritten(cache, content):
    paths = [PRESETS_DIR / "zoom-in.yaml", PRESETS_DIR / "spin.yaml"]
    truth = fresh(paths)
    idx.describe(paths)
    if content is None:
        index = json.loads(cache.read_text())
        for entry in index["entries"].values():
            entry["row"]["frames"] = "many"
        content = json.dumps(index).encode()
    cache.write_bytes(content)
    assert idx.describe(paths) == truth
    assert json.loads(cache.read_text())["entries"][str(paths[0])]["row"] == truth[0]


def test_an_unwritable_cache_folder_costs_only_time(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))  # a file: no folder can be made in it
    paths = [PRESETS_DIR / "zoom-in.yaml"]
    assert idx.describe(paths) == idx.describe(paths) == fresh(paths)
    assert blocker.read_text() == ""
