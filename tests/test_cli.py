"""The command line's working paths: what `make presets`, `make compare` and `make validate` run.

Error paths are in tests/test_bad_input.py.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2
import pytest

from motionfx.cli import main
from motionfx.presets import list_presets

from .test_render import count_frames

REPO = Path(__file__).resolve().parent.parent


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "motionfx", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )


def without_compile_notice(err: str) -> list[str]:
    """The lines of ``err`` but the compile notice, which a cold kernel cache adds once
    (where the first uncached kernel is called: not always first); a second notice fails."""
    from motionfx.engine.jit import COMPILE_NOTICE

    lines = err.splitlines()
    notice = f"motionfx: {COMPILE_NOTICE}"
    if notice in lines:
        lines.remove(notice)
    assert notice not in lines, err
    return lines


def test_without_compile_notice_removes_one_notice_and_nothing_else():
    from motionfx.engine.jit import COMPILE_NOTICE

    notice = f"motionfx: {COMPILE_NOTICE}"
    assert without_compile_notice(f"{notice}\nmotionfx: a: 2 frames\n") == ["motionfx: a: 2 frames"]
    assert without_compile_notice("motionfx: a: 2 frames\n") == ["motionfx: a: 2 frames"]
    with pytest.raises(AssertionError):
        without_compile_notice(f"{notice}\n{notice}\n")
    assert without_compile_notice(f"motionfx: a\n{notice}\nmotionfx: b") == [
        "motionfx: a",
        "motionfx: b",
    ]
    assert without_compile_notice(f"motionfx: {COMPILE_NOTICE[:-1]}") != []  # only the notice


def test_render_all_is_make_presets(tmp_path, capsys):
    # every bundled preset, .mp4 and .gif, decodes with the schedule's frame count and the
    # sample's size (MP4 pads an odd side by one replicated row or column: its encoder needs
    # even sizes)
    assert main(["render-all", "--out", str(tmp_path)]) == 0
    presets = list_presets()
    assert (
        len(presets) == 15
    )  # the paper's 8, 3 with regions or layers (issue 12), 4 rotate or shear (22)
    for preset in presets:
        h, w = cv2.imread(str(preset.sample)).shape[:2]
        n = len(preset.schedule())
        assert count_frames(tmp_path / f"{preset.name}.gif") == (n, (w, h)), preset.name
        assert count_frames(tmp_path / f"{preset.name}.mp4") == (n, (w + w % 2, h + h % 2)), (
            preset.name
        )
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        f"{p.name}{s}" for p in presets for s in (".mp4", ".gif")
    )
    out, err = capsys.readouterr()  # one message per preset, on stderr
    lines = without_compile_notice(err)  # and the compile notice, if the cache was cold
    assert out == "" and len(lines) == 15 and all(" frames, " in line for line in lines)


def test_render_subprocess_summary_and_default_output(tmp_path):
    proc = run("render", "zoom-in", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    # a message, on stderr; stdout stays free for results (--json)
    assert proc.stdout == ""
    assert proc.stderr.strip().startswith("motionfx: zoom-in: 16 frames, 128x128,")
    assert count_frames(tmp_path / "out" / "zoom-in.mp4") == (16, (128, 128))


#: the camera moves (issues 21, 22), bundled in presets/camera/: found by name, not in render-all
CAMERA_PRESETS = ("dolly-in", "dutch-push", "ken-burns", "pan-across")


def test_presets_and_show(capsys):
    assert main(["presets"]) == 0
    listing = capsys.readouterr().out.splitlines()
    # the bundled presets and the Fig. 8 case (bundled extra/, found by name too)
    assert [line.split()[0] for line in listing] == sorted(
        [p.name for p in list_presets()] + ["fig8", *CAMERA_PRESETS]
    )
    assert main(["show", "zoom-in", "--size", "256x256"]) == 0
    out = capsys.readouterr().out.splitlines()
    rows = [line.split() for line in out[3:]]
    assert len(rows) == 16
    # keyframe 1 at frame 4: (-2, x_U 64) scaled by 2 -> x_U (64 + 1/2)2 - 1/2 = 128.5,
    # u0 = -4 - u1/2 = -4.015625, on both axes; frame 4 is shown at 4/12 s
    assert rows[4] == ["4", "0.333s", "1"] + ["-4.016", "0.03125", "128.5"] * 2
    assert rows[0][3:] == ["-"] * 6  # the input itself


def test_compare_still_and_video(tmp_path, capsys):
    still = tmp_path / "fig8.png"
    assert main(["compare", "fig8", "--still", "4", "-o", str(still)]) == 0
    img = cv2.imread(str(still))
    assert img.shape == (258, 778, 3)
    video = tmp_path / "cmp.gif"
    assert (
        main(["compare", "zoom-in", "-o", str(video), "--methods", "green,martinsen", "--quiet"])
        == 0
    )
    assert count_frames(video) == (16, (3 * 128 + 2 * 2, 128))


def test_validate_json_and_report(tmp_path, capsys):
    assert main(["validate", "zoom-in", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    by = {row["parameter"]: row for row in data["parameters"]}
    assert data["frame"] == 8 and data["method"] == "green"
    assert by["u1"]["input"] == pytest.approx(0.0625) and by["u1"]["error"] < 0.08
    assert by["v2"]["error"] < 0.08
    report = tmp_path / "validation.md"
    assert main(["validate-all", "--output", str(report)]) == 0
    text = report.read_text()
    for table in range(1, 7):
        assert f"(Table {table})" in text
    assert text.count("| u1 |") == 6
    # the 2D affine cases (issue 22): 8 rotations, 3 shears, both estimators, both methods
    rotations = text.split("## Rotation and shear")[1]
    assert rotations.count("| angle (°) |") == 8 and rotations.count("max \\|ΔA\\|") == 3


def test_validate_picks_a_moving_frame_even_without_u1(capsys):
    # uniform-flow has u1 = 0 everywhere: the default frame is the largest u0, not the input
    assert main(["validate", "uniform-flow", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    by = {row["parameter"]: row for row in data["parameters"]}
    assert by["u0"]["input"] == 8.0 and by["u1"]["input"] == 0.0


def test_render_all_with_no_format_is_a_user_error(tmp_path, capsys):
    assert main(["render-all", "--out", str(tmp_path), "--formats", ","]) == 2
    assert "names no format" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
