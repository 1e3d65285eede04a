"""Issue 28 (speed, round three): what the faster paths must keep.

- frames are encoded on a helper thread while the next is filtered: the output is the same,
  byte for byte, as writing them in turn, and an error in a writer still stops the render with
  nothing committed;
- the cheaper read-back of a finished video (every packet demuxed and counted, the last key
  frame decoded) still refuses a file cut short anywhere, as the full decode did;
- ``motionfx --version`` imports neither OpenCV, SciPy, PyAV nor numba.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from motionfx.errors import OutputError
from motionfx.io import open_writer
from motionfx.io.video import check_decodes, check_packets
from motionfx.rendering.pipeline import write_frames


def _frames(n=12, size=(96, 64)):
    rng = np.random.default_rng(28)
    w, h = size
    base = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    return [np.roll(base, 3 * k, axis=1) for k in range(n)]


def test_overlapped_writing_is_byte_identical_to_writing_in_turn(tmp_path):
    frames = _frames()
    with open_writer(tmp_path / "serial.mp4", 12) as writer:
        for frame in frames:
            writer.write(frame)
    n, size = write_frames(iter(frames), [tmp_path / "overlap.mp4", tmp_path / "png"], 12)
    assert (n, size) == (12, (96, 64))
    assert (tmp_path / "overlap.mp4").read_bytes() == (tmp_path / "serial.mp4").read_bytes()
    assert len(list((tmp_path / "png").iterdir())) == 12


def test_an_error_in_the_writer_thread_stops_the_render_and_commits_nothing(tmp_path):
    target = tmp_path / "out.mp4"
    target.write_bytes(b"previous")
    made = []

    def frames():
        for k, frame in enumerate(_frames(40)):
            made.append(k)
            yield frame if k != 3 else frame[:32]  # frame 3 has another size

    with pytest.raises(OutputError, match="frame 3 is 96×32"):
        write_frames(frames(), [target], 12)
    assert target.read_bytes() == b"previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.mp4"]
    assert len(made) <= 3 + 1 + 2 + 1  # stopped within the queue's depth, not at frame 40


def test_an_error_in_the_frames_aborts_with_the_writer_thread_stopped(tmp_path):
    target = tmp_path / "out.mp4"

    def frames():
        yield from _frames(5)
        raise RuntimeError("filter failed")

    with pytest.raises(RuntimeError, match="filter failed"):
        write_frames(frames(), [target], 12)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("ext", ["mp4", "webm"])
def test_the_cheap_read_back_refuses_a_file_cut_short_as_the_full_decode_does(tmp_path, ext):
    path = tmp_path / f"v.{ext}"
    with open_writer(path, 12) as writer:
        for frame in _frames(30, (160, 96)):
            writer.write(frame)
    data = path.read_bytes()
    check_packets(str(path), path, 30, False)  # the whole file passes
    with pytest.raises(OutputError, match="holds 30 of its 31 frames"):
        check_packets(str(path), path, 31, False)
    cut = tmp_path / f"cut.{ext}"
    refused = []
    for keep in (len(data) - 7, len(data) - 500, len(data) * 2 // 3, len(data) // 3):
        cut.write_bytes(data[:keep])
        try:
            check_decodes(str(cut), cut, 30, False)
        except OutputError:
            refused.append(keep)
            # what the full decode refused, the cheap read-back refuses too
            with pytest.raises(OutputError, match=f"cut.{ext}: the written video"):
                check_packets(str(cut), cut, 30, False)
        else:  # (a .webm cut in its trailing index still decodes every frame)
            check_packets(str(cut), cut, 30, False)
    assert len(refused) >= 3, refused


def test_version_imports_neither_numpy_nor_opencv_nor_scipy():
    # nor the preset loader (the parser reads the methods' names from engine.options), PyYAML,
    # dataclasses or importlib.metadata: each was tens of milliseconds of every start
    heavy = (
        "numpy",
        "cv2",
        "scipy",
        "av",
        "numba",
        "yaml",
        "motionfx.presets.build",
        "dataclasses",
        "importlib.metadata",
    )
    code = (
        "import sys\nfrom motionfx.cli.main import main\n"
        "try:\n    main(['--version'])\nexcept SystemExit:\n    pass\n"
        f"print(sorted(m for m in {heavy!r} if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    ).stdout
    assert out.strip().splitlines()[-1] == "[]", out


def test_the_baselines_and_the_warp_import_scipy_only_when_used():
    code = (
        "import sys\nimport motionfx.engine.baselines, motionfx.engine.warp\n"
        "print('scipy.special' in sys.modules or 'scipy.ndimage' in sys.modules)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    ).stdout
    assert out.strip() == "False"


def test_png_frames_from_the_pool_are_the_frames_in_order(tmp_path):
    import cv2

    frames = _frames(20)
    with open_writer(tmp_path / "png", 12) as writer:
        for frame in frames:
            writer.write(frame)
            frame[:] = 0  # the caller may reuse its array once write() returns
    names = sorted(p.name for p in (tmp_path / "png").iterdir())
    assert names == [f"frame_{k:05d}.png" for k in range(20)]
    for k, frame in enumerate(_frames(20)):
        written = cv2.imread(str(tmp_path / "png" / names[k]), cv2.IMREAD_UNCHANGED)
        assert np.array_equal(written, frame), k


def _reference_layers(image, frames, masks, method, n, options):
    """render_layers as it was: every layer composited over the whole frame."""
    from motionfx.rendering.composite import composite
    from motionfx.rendering.pipeline import render_frame

    result = image
    for frame, mask in zip(frames, masks):
        filtered = image if frame.is_identity else render_frame(image, frame, method, n, options)
        result = composite(result, filtered, mask)
    return result


@pytest.mark.parametrize("name", ["both-eyes", "beating-heart", "rocket-rises"])
def test_layers_composited_in_their_boxes_are_bit_identical(name):
    import cv2

    from motionfx.presets import resolve_preset
    from motionfx.rendering.pipeline import layer_masks, render_layers

    preset = resolve_preset(name)
    image = cv2.imread(str(preset.sample), cv2.IMREAD_UNCHANGED)
    size = (image.shape[1], image.shape[0])
    masks = layer_masks(preset, size)
    # and a mask of zeros, and a layer without a region, on top
    masks_more = [*masks, np.zeros_like(next(m for m in masks if m is not None)), None]
    schedules = preset.layer_schedules(size)
    n = len(schedules[0])
    options = preset.method_options(preset.method)
    for k in sorted({1, n // 2, n - 1}):  # three frames: the suite's time is bounded
        frames = [schedule[k] for schedule in schedules]
        got = render_layers(image, frames, masks, preset.method, n, options)
        want = _reference_layers(image, frames, masks, preset.method, n, options)
        assert got.dtype == want.dtype and np.array_equal(got, want), (name, k)
        more = [*frames, frames[0], frames[-1]]
        got = render_layers(image, more, masks_more, preset.method, n, options)
        want = _reference_layers(image, more, masks_more, preset.method, n, options)
        assert np.array_equal(got, want), (name, k)
    assert np.array_equal(image, cv2.imread(str(preset.sample), cv2.IMREAD_UNCHANGED))
