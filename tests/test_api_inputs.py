"""The Python API takes what people have (issue 24): frame stacks, iterables, PyAV containers,
presets as dicts and names, timestamps, and ``render(output=None)`` writing nothing."""

from __future__ import annotations

import base64
import io
import os
import re
from fractions import Fraction

import av
import numpy as np
import pytest
import yaml

from motionfx import PresetError, load_preset, open_writer, render, render_frames
from motionfx.presets import PRESETS_DIR
from motionfx.rendering.result import RenderResult


@pytest.fixture(scope="module")
def stack():
    """Five different 64x48 frames."""
    rng = np.random.default_rng(7)
    return rng.integers(0, 256, (5, 48, 64, 3), np.uint8)


def test_a_stack_is_a_video_each_frame_filtered_as_a_still(stack):
    """Frame k of a stack's render is schedule frame k applied to stack[k]: the same as
    frame k of the render of stack[k] alone, as a still."""
    frames = list(render_frames("zoom-in", stack))
    assert len(frames) == 5
    for k, frame in enumerate(frames):
        alone = list(render_frames("zoom-in", stack[k]))[k]
        np.testing.assert_array_equal(frame, alone)
    # any iterable of frames, a generator included, is the same video
    generated = list(render_frames("zoom-in", (f for f in stack)))
    np.testing.assert_array_equal(np.stack(generated), np.stack(frames))


def test_a_pyav_container_is_read_with_its_timestamps(tmp_path, stack):
    path = tmp_path / "clip.mkv"
    times = [Fraction(0), Fraction(1, 10), Fraction(3, 10), Fraction(4, 10), Fraction(7, 10)]
    with open_writer(tmp_path / "clip.mp4", fps=10) as writer:
        for frame, t in zip(stack, times):
            writer.write(frame, t)
    os.rename(tmp_path / "clip.mp4", path)
    with av.open(str(path)) as container:
        from_container = list(render_frames("zoom-in", container, timestamps=True))
    from_path = list(render_frames("zoom-in", path, timestamps=True))
    assert [t for _, t in from_container] == pytest.approx([float(t) for t in times])
    assert [t for _, t in from_path] == pytest.approx([float(t) for t in times])
    for (a, _), (b, _) in zip(from_container, from_path):
        np.testing.assert_array_equal(a, b)


def test_timestamps_of_a_still_follow_the_rate():
    times = [t for _, t in render_frames("zoom-in", timestamps=True)]
    assert times == pytest.approx([k / 12 for k in range(16)])  # zoom-in: 12 fps
    times = [t for _, t in render_frames("zoom-in", fps=25, timestamps=True)]
    assert times == pytest.approx([k / 25 for k in range(16)])


def _zoom_in_dict() -> dict:
    doc = yaml.safe_load((PRESETS_DIR / "zoom-in.yaml").read_text())
    doc["sample"] = str((PRESETS_DIR / doc["sample"]).resolve())
    return doc


def test_a_dict_is_a_preset_validated_like_a_file():
    doc = _zoom_in_dict()
    from_dict = list(render_frames(doc))
    from_file = list(render_frames(PRESETS_DIR / "zoom-in.yaml"))
    np.testing.assert_array_equal(np.stack(from_dict), np.stack(from_file))
    assert load_preset("zoom-in") == load_preset(PRESETS_DIR / "zoom-in.yaml")  # by name
    bad = _zoom_in_dict()
    bad["frames"][1]["x"]["u1"] = 3
    with pytest.raises(PresetError, match=r"^preset \(a dict\): field 'frames\[1\]\.x\.u1': 3 "):
        load_preset(bad)
    with pytest.raises(PresetError, match=r"field 'colour': unknown key \(allowed: name"):
        load_preset({**doc, "colour": 1})
    with pytest.raises(PresetError, match=r"field 'fps': missing"):
        load_preset({k: v for k, v in doc.items() if k != "fps"})
    with pytest.raises(PresetError, match="a value of type object"):
        load_preset({**doc, "description": object()})


def test_no_output_returns_the_frames_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = render("zoom-in")
    assert isinstance(result, RenderResult) and os.listdir(tmp_path) == []
    np.testing.assert_array_equal(np.stack(result.images), np.stack(list(render_frames("zoom-in"))))
    assert result.times == pytest.approx([k / 12 for k in range(16)]) and result.fps == 12
    one = render("zoom-in", frame=3)
    np.testing.assert_array_equal(one[0], result[3])
    assert one._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"
    # Jupyter's inline video: an H.264 .mp4 of the same frames, in the HTML
    html = result._repr_html_()
    data = base64.b64decode(re.search(r'src="data:video/mp4;base64,([^"]+)"', html)[1])
    with av.open(io.BytesIO(data)) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264"
        assert sum(1 for _ in container.decode(stream)) == 16
    assert os.listdir(tmp_path) == []
