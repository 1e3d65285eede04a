"""MoviePy v2 (issue 24): ``GreenMotion`` as an effect on image and video clips, judged by the
real MoviePy (its own clips, its own ffmpeg reader), frames equal to motionfx's render."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

import motionfx
from motionfx import read_image, render_frames
from motionfx.presets import resolve_preset

moviepy = pytest.importorskip("moviepy")


def test_facade_name_is_the_workflows_module():
    import motionfx.moviepy

    import motionfx.workflows.moviepy

    assert motionfx.moviepy is motionfx.workflows.moviepy
    assert motionfx.moviepy.GreenMotion is motionfx.workflows.moviepy.GreenMotion


def test_on_an_image_clip_every_frame_is_motionfx_render():
    from motionfx.moviepy import GreenMotion

    bgr = read_image(resolve_preset("zoom-in").sample)
    clip = moviepy.ImageClip(bgr[..., ::-1].copy()).with_effects([GreenMotion("zoom-in")])
    assert clip.duration == pytest.approx(16 / 12) and clip.fps == 12
    frames = list(clip.iter_frames())  # MoviePy's own iteration, at the clip's fps
    assert len(frames) == 16
    for got, expected in zip(frames, render_frames("zoom-in")):
        np.testing.assert_array_equal(got[..., ::-1], expected)


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="no ffmpeg on PATH")
def test_on_a_video_clip_every_frame_is_motionfx_render(tmp_path):
    """A lossless RGB (PNG-coded) video read by MoviePy's reader and by motionfx's: the effect
    gives motionfx's frames exactly."""
    from motionfx.moviepy import GreenMotion

    path = tmp_path / "clip.mkv"
    subprocess.run(
        ["ffmpeg", "-v", "error", "-f", "lavfi", "-i", "testsrc=size=96x64:rate=10:duration=1"]
        + ["-c:v", "png", str(path)],
        check=True,
        timeout=60,
    )
    clip = moviepy.VideoFileClip(str(path))
    try:
        moved = clip.with_effects([GreenMotion("zoom-in", method="green")])
        got = [frame[..., ::-1] for frame in moved.iter_frames()]
    finally:
        clip.close()
    expected = list(render_frames("zoom-in", path))
    assert len(got) == len(expected) == 10
    for a, b in zip(got, expected):
        np.testing.assert_array_equal(a, b)


def test_a_bad_preset_is_one_line():
    from motionfx.moviepy import GreenMotion

    with pytest.raises(motionfx.PresetError, match="no such preset file"):
        GreenMotion("zom-in")
