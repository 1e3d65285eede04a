"""Alpha end to end (issue 24): an RGBA input keeps its coverage in .webm (VP9 yuva420p),
.webp, .apng, .gif (transparent where alpha < 128) and PNG frames, and a VP9 .webm with alpha
reads with it; judged by FFmpeg (libvpx for VP9's alpha) and OpenCV decoding the outputs.

The input is a soft-edged disk (86 % transparent) on a gradient; zoom-out shrinks and grows
it, so an animation whose frames piled up over the previous ones would show.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest

from motionfx import render, render_frames

FFMPEG = shutil.which("ffmpeg")
if FFMPEG is None and os.environ.get("MOTIONFX_REQUIRE_FFMPEG") == "1":
    raise RuntimeError("MOTIONFX_REQUIRE_FFMPEG=1 but there is no ffmpeg on PATH")
pytestmark = pytest.mark.skipif(FFMPEG is None, reason="no ffmpeg on PATH")

W, H = 64, 48


def disk() -> np.ndarray:
    y, x = np.mgrid[0:H, 0:W]
    image = np.zeros((H, W, 4), np.uint8)
    image[..., 0], image[..., 1], image[..., 2] = (x * 4) % 256, (y * 4) % 256, 128
    image[..., 3] = np.clip((15 - np.hypot(x - 32, y - 24)) * 40, 0, 255).astype(np.uint8)
    return image


def ffmpeg_bgra(path: Path, vp9: bool = False) -> np.ndarray:
    decoder = ["-c:v", "libvpx-vp9"] if vp9 else []  # FFmpeg's own VP9 decoder drops alpha
    raw = subprocess.run(
        [FFMPEG, "-v", "error", *decoder, "-i", str(path), "-f", "rawvideo", "-pix_fmt", "bgra",
         "-"],
        capture_output=True, timeout=120, check=True,
    ).stdout  # fmt: skip
    return np.frombuffer(raw, np.uint8).reshape(-1, H, W, 4)


def opencv_bgra(path: Path) -> np.ndarray:
    ok, animation = cv2.imreadanimation(str(path))
    assert ok
    return np.stack(animation.frames)


def mismatch(alpha: np.ndarray, reference: np.ndarray) -> float:
    """The largest share of a frame's pixels on the other side of half coverage."""
    return float(((alpha < 128) != (reference < 128)).mean(axis=(1, 2)).max())


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    folder = tmp_path_factory.mktemp("alpha")
    still = folder / "disk.png"
    assert cv2.imwrite(str(still), disk())
    reference = np.stack(list(render_frames("zoom-out", still)))[..., 3]  # straight alpha
    outputs = [folder / name for name in ("a.webm", "a.webp", "a.apng", "a.gif", "frames")]
    summary = render("zoom-out", still, [*outputs, folder / "a.mp4"])
    return folder, reference, summary


def test_each_format_that_holds_alpha_keeps_the_coverage(rendered):
    folder, reference, summary = rendered
    assert reference.shape == (16, H, W) and 0.8 < (reference < 128).mean() < 0.9
    # Measured against the filter's alpha: VP9 (lossy, CRF 32) mean 0.24 levels, 0.15 % of a
    # frame across half coverage; WebP (lossy, quality 90) within 1 level; APNG and PNG exact;
    # GIF's one transparent entry exactly where alpha < 128.
    webm = ffmpeg_bgra(folder / "a.webm", vp9=True)[..., 3]
    assert len(webm) == 16 and mismatch(webm, reference) < 0.005
    assert np.abs(webm.astype(int) - reference).mean() < 1.0
    webp = opencv_bgra(folder / "a.webp")[..., 3]
    assert np.abs(webp.astype(int) - reference).max() <= 2
    assert np.array_equal(opencv_bgra(folder / "a.apng")[..., 3], reference)
    assert np.array_equal(ffmpeg_bgra(folder / "a.apng")[..., 3], reference)
    gif = ffmpeg_bgra(folder / "a.gif")[..., 3]
    assert set(np.unique(gif)) <= {0, 255} and mismatch(gif, reference) == 0
    assert mismatch(opencv_bgra(folder / "a.gif")[..., 3], reference) == 0
    png = cv2.imread(str(folder / "frames" / "frame_00015.png"), cv2.IMREAD_UNCHANGED)
    assert np.array_equal(png[..., 3], reference[15])


def test_a_format_without_alpha_says_so_in_one_line(rendered):
    folder, _, summary = rendered
    notes = [note for note in summary.notes if "alpha" in note]
    assert len(notes) == 1 and "a.mp4" in notes[0] and "\n" not in notes[0], summary.notes
    assert "composited over black" in notes[0]
    assert (ffmpeg_bgra(folder / "a.mp4")[..., 3] == 255).all()


def test_a_vp9_webm_with_alpha_reads_and_writes_with_it(rendered, tmp_path):
    folder, _, _ = rendered
    source = folder / "a.webm"
    frames = ffmpeg_bgra(source, vp9=True)  # FFmpeg's (libvpx's) decode of the input
    out = tmp_path / "again.webm"
    render("zoom-in", source, out)
    # the reference: motionfx's filter on FFmpeg's decoded frames, the schedule repeating
    expected = np.stack(list(render_frames("zoom-in", frames)))[..., 3]
    written = ffmpeg_bgra(out, vp9=True)[..., 3]
    assert len(written) == len(expected) == 16
    assert mismatch(written, expected) < 0.005 and (written < 128).mean() > 0.5
