"""The render pipeline: preset → schedule → per-frame filter → frame stream → writer."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from motionfx import Flow1D, exact_warp, green_filter, render, render_frames
from motionfx.errors import MotionfxError
from motionfx.io import open_video, open_writer, read_image
from motionfx.presets import resolve_preset
from motionfx.rendering import comparison_still, render_comparison, write_frames


def count_frames(path: Path) -> tuple[int, tuple[int, int]]:
    """Decode a written output and return (frames, (W, H))."""
    if path.is_dir():
        files = sorted(path.glob("frame_*.png"))
        img = cv2.imread(str(files[0]), cv2.IMREAD_UNCHANGED)
        return len(files), (img.shape[1], img.shape[0])
    if path.suffix == ".gif":
        ok, anim = cv2.imreadanimation(str(path))
        assert ok
        return len(anim.frames), (anim.frames[0].shape[1], anim.frames[0].shape[0])
    cap = cv2.VideoCapture(str(path))
    n, size = 0, None
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        n, size = n + 1, (frame.shape[1], frame.shape[0])
    cap.release()
    return n, size


def test_every_frame_is_filtered_from_the_input():
    preset = resolve_preset("funny-eye")
    image = read_image(preset.sample)
    schedule = preset.schedule((image.shape[1], image.shape[0]))
    frames = list(render_frames(preset))
    assert len(frames) == len(schedule)
    for frame, flows in zip(frames, schedule):
        assert frame.dtype == image.dtype and frame.shape == image.shape
        np.testing.assert_array_equal(frame, green_filter(image, flows.x, flows.y))
    assert np.array_equal(frames[0], image)  # the schedule starts with the input itself


def test_method_override_and_size_scaling():
    preset = resolve_preset("zoom-in")
    image = read_image(preset.sample)
    big = cv2.resize(image, (256, 192), interpolation=cv2.INTER_CUBIC)
    frames = list(render_frames(preset, method="exact", size=(256, 192)))
    key = preset.schedule((256, 192))[4]  # the first keyframe after the input
    # x_U = y_V = 64 at 128 px: (64 + 1/2)s - 1/2 at s = 2 and 1.5; u1 = v2 = 1/32
    assert key.x.u0 == pytest.approx(-4.015625) and key.x.fixed_point == pytest.approx(128.5)
    assert key.y.u0 == pytest.approx(-3.0078125) and key.y.fixed_point == pytest.approx(96.25)
    np.testing.assert_array_equal(frames[4], exact_warp(big, key.x, key.y))


def test_array_input_and_alpha_is_filtered_premultiplied():
    preset = resolve_preset("zoom-in")
    bgr = np.random.default_rng(0).integers(0, 256, (128, 128, 3), dtype=np.uint8)
    bgra = np.dstack([bgr, np.full((128, 128), 255, np.uint8)])
    bgra[:, :40, 3] = 0  # a transparent band: its colour must not bleed into the rest
    bgra[:, :40, :3] = 255
    out = list(render_frames(preset, bgra))[8]
    flows = preset.schedule()[8]
    assert out.shape == bgra.shape and out.dtype == np.uint8
    # colour where the filtered coverage is complete equals the filter of the opaque colour
    opaque = green_filter(np.where(bgra[..., 3:] > 0, bgr, 0).astype(np.uint8), flows.x, flows.y)
    full = out[..., 3] == 255
    assert full.sum() > 5000
    assert np.max(np.abs(out[..., :3][full].astype(int) - opaque[full].astype(int))) <= 1
    # and the alpha channel is the filtered alpha
    alpha = green_filter(bgra[..., 3], flows.x, flows.y)
    assert np.max(np.abs(out[..., 3].astype(int) - alpha.astype(int))) <= 1


def test_render_writes_every_format_in_one_pass(tmp_path):
    outs = [tmp_path / "a.mp4", tmp_path / "a.webm", tmp_path / "a.gif", tmp_path / "frames"]
    summary = render("translation-a", output=outs)
    assert summary.frames == 14 and summary.size == (192, 128)
    for path in outs:
        assert count_frames(path) == (14, (192, 128)), path
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.gif", "a.mp4", "a.webm", "frames"]


def test_video_input_repeats_the_schedule_and_keeps_its_rate(tmp_path):
    clip = tmp_path / "clip.mp4"
    rng = np.random.default_rng(1)
    with open_writer(clip, 7.0) as writer:
        for _ in range(20):
            writer.write(
                cv2.GaussianBlur(rng.integers(0, 256, (64, 96, 3), dtype=np.uint8), (5, 5), 2)
            )
    out = tmp_path / "out.mp4"
    summary = render("zoom-in", clip, out)  # 16-frame schedule over 20 video frames
    assert summary.frames == 20 and summary.size == (96, 64)
    video = open_video(out)
    assert video.fps == pytest.approx(7.0)
    video.close()
    frames = list(render_frames("zoom-in", clip))
    source = list(open_video(clip))
    schedule = resolve_preset("zoom-in").schedule((96, 64))
    assert len(frames) == 20
    k = 17  # the schedule repeats: frame 17 uses schedule entry 1, on video frame 17
    np.testing.assert_array_equal(frames[k], green_filter(source[k], schedule[1].x, schedule[1].y))


def test_failed_render_leaves_nothing_and_keeps_the_old_target(tmp_path):
    target = tmp_path / "out.mp4"
    target.write_bytes(b"previous complete file")

    def frames():
        yield np.zeros((32, 32, 3), np.uint8)
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        write_frames(frames(), [target, tmp_path / "out.gif"], 10.0)
    assert target.read_bytes() == b"previous complete file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.mp4"]


def test_no_clobber_refuses_before_any_frame(tmp_path):
    target = tmp_path / "out.gif"
    target.write_bytes(b"keep")
    computed = []

    def frames():
        computed.append(1)
        yield np.zeros((8, 8, 3), np.uint8)

    with pytest.raises(MotionfxError):
        write_frames(frames(), [target], 5.0, overwrite=False)
    assert computed == [] and target.read_bytes() == b"keep"


def test_comparison_video_and_still(tmp_path):
    out = tmp_path / "cmp.mp4"
    summary = render_comparison("zoom-out", output=out, methods=["green", "exact"])
    n, size = count_frames(out)
    assert n == summary.frames == 16 and summary.size == size
    # input + 2 methods in one row, separated by 2 px lines (128-px tiles)
    assert size == (3 * 128 + 2 * 2, 128)
    fig8 = resolve_preset("fig8")
    still = comparison_still(fig8, 4)
    assert still.shape == (128 + 2 + 128, 6 * 128 + 5 * 2, 3)
    with pytest.raises(MotionfxError, match="outside the schedule"):
        comparison_still(fig8, 8)


def test_fig8_preset_is_the_papers_case():
    fig8 = resolve_preset("fig8")
    frame = fig8.schedule()[4]
    assert frame.keyframe == 1
    for flow in (frame.x, frame.y):
        assert (flow.u0, flow.u1, flow.fixed_point) == pytest.approx((-4.0, 0.0625, 64.0))
    assert fig8.method_options("acha-peleg") == {"sigma": 5}
    assert fig8.method_options("martinsen") == {"length": 7}
    assert Flow1D(-4.0, 0.0625) == frame.x


def test_public_render_is_the_function_whatever_was_imported_first():
    import motionfx
    import motionfx.rendering  # noqa: F401  (a submodule import must not shadow the API name)

    assert callable(motionfx.render) and motionfx.render is motionfx.rendering.render


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_float_alpha_is_on_the_same_scale_as_8_bit(dtype):
    # floats are on the 0..255 scale of 8-bit images: a float BGRA frame renders as its
    # 8-bit twin does, and float64 stays float64
    bgra = np.random.default_rng(3).integers(0, 256, (128, 128, 4), dtype=np.uint8)
    bgra[:, :30, 3] = 0
    frame = resolve_preset("zoom-in").schedule()[8]
    from motionfx.rendering import render_frame

    eight = render_frame(bgra, frame, "green", 16)
    floats = render_frame(bgra.astype(dtype), frame, "green", 16)
    assert floats.dtype == dtype
    assert np.max(np.abs(floats - eight.astype(dtype))) <= 0.5 + 1e-3  # eight is rounded


def test_an_empty_output_list_is_refused_before_any_frame():
    with pytest.raises(MotionfxError, match="no output"):
        render("zoom-in", output=[])
