"""Motion from footage (issue 25): ``motionfx capture`` and ``motionfx motionmap``.

The clips are rendered here from a known camera path: each frame is the exact warp of a larger
still (OpenCV's ``warpAffine`` of the sample, upscaled, through the path's inverse, so that
content enters the view as a real camera's does), Gaussian noise σ = 2 added, then encoded as
H.264 at CRF 23 by motionfx's writer. The path a capture recovers is compared with the path that
made the clip — an independent reference: the test composes no estimates and shares no code with
the capture beyond the writer.
"""

from __future__ import annotations

import json
import os
from fractions import Fraction

import av
import cv2
import numpy as np
import pytest

from motionfx import capture, load_preset, motion_map, open_writer, render_frames
from motionfx.cli import main
from motionfx.errors import InputError, MotionfxError
from motionfx.presets import PRESETS_DIR

W, H = 192, 144
FPS = 24
FRAMES = 64  # the issue asks for >= 60
CORNERS = np.array([[0, 0, 1], [W - 1, 0, 1], [0, H - 1, 1], [W - 1, H - 1, 1.0]]).T


def big_still(side: int = 576) -> np.ndarray:
    image = cv2.imread(str(PRESETS_DIR.parent / "samples" / "astronaut.png"))
    return cv2.resize(image, (side, side), interpolation=cv2.INTER_CUBIC)


def frame_of(source: np.ndarray, matrix: np.ndarray, size=(W, H)) -> np.ndarray:
    """The view of ``source`` (centred) seen through ``matrix``, still -> frame, pixels."""
    inv = np.linalg.inv(matrix)[:2].copy()
    inv[:, 2] += ((source.shape[1] - size[0]) / 2, (source.shape[0] - size[1]) / 2)
    return cv2.warpAffine(
        source,
        inv,
        size,
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_REPLICATE,
    )


def write_clip(path, images, fps=FPS, noise=2.0, seed=0, quality=23):
    rng = np.random.default_rng(seed)
    with open_writer(path, fps=fps, quality=quality) as writer:
        for image in images:
            noisy = image + rng.normal(0.0, noise, image.shape) if noise else image
            writer.write(np.clip(noisy, 0, 255).astype(np.uint8))
    return path


def diag(sx, tx, sy, ty):
    return np.array([[sx, 0.0, tx], [0.0, sy, ty], [0.0, 0.0, 1.0]])


#: Known camera paths, still -> frame k (pixels: column right, row down).
PATHS = {
    # a pan with a wobble, right and up (rows decrease)
    "translation": [
        diag(1, 0.8 * k + 3 * np.sin(k / 7), 1, -0.5 * k - 1.5 * np.sin(k / 5))
        for k in range(FRAMES)
    ],
    # a zoom-in by 0.6 % per frame (to 1.38x) about (90, 60), off centre
    "zoom": [diag(s, (1 - s) * 90, s, (1 - s) * 60) for s in 1 + 0.006 * np.arange(FRAMES)],
    # x expands about x = 100 and drifts right, y contracts about row 50 and drifts up
    "separable": [
        diag(1 + 0.005 * k, -0.5 * k + 0.3 * k, 1 - 0.003 * k, 0.15 * k - 0.2 * k)
        for k in range(FRAMES)
    ],
}


class _Clips(dict):
    """The clips of PATHS, each written on first use."""

    def __init__(self, folder):
        super().__init__()
        self.folder = folder

    def __missing__(self, name):
        images = [frame_of(big_still(), m) for m in PATHS[name]]
        self[name] = write_clip(self.folder / f"{name}.mp4", images)
        return self[name]


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    return _Clips(tmp_path_factory.mktemp("capture"))


#: The long end-to-end checks (each captures or maps a 64-frame clip: 4-10 s on a loaded
#: 2-core machine) run with MOTIONFX_LONG_TESTS=1: ``make test-capture``, which CI runs.
long = pytest.mark.skipif(
    not os.environ.get("MOTIONFX_LONG_TESTS"),
    reason="long end-to-end check: make test-capture (MOTIONFX_LONG_TESTS=1)",
)


def paper_parameters(m: np.ndarray) -> tuple[float, float, float, float]:
    """(u0, u1, v0, v2) of a diagonal map in the paper's y-up frame, by hand: c' = a·c + b
    gives U = b + (a − 1)·x; r' = d·r + e with y = H − 1 − r gives V = v0 + (d − 1)·y,
    v0 = (H − 1)(1 − d) − e."""
    return m[0, 2], m[0, 0] - 1, (H - 1) * (1 - m[1, 1]) - m[1, 2], m[1, 1] - 1


#: The per-frame criterion applies to parameters at least this large: 3 % of less is under the
#: estimate's noise at CRF 23 on these 192x144 clips, whose largest errors over a 64-frame path
#: were measured at 0.08-0.30 px on the offsets and 0.0017-0.0027 on the slopes (0.05 px on the
#: offsets even at CRF 10); 3 % of 15 px is 0.45 px, of 0.12 is 0.0036. Smaller parameters are
#: held to the 1 px corner bound, which every frame meets.
FLOORS = {"u0": 15.0, "u1": 0.12, "v0": 15.0, "v2": 0.12}


@pytest.mark.parametrize(
    "model, frames",
    [
        ("zoom", 25),  # the default suite's quick check: the first second
        pytest.param("translation", FRAMES, marks=long),
        pytest.param("zoom", FRAMES, marks=long),
        pytest.param("separable", FRAMES, marks=long),
    ],
)
def test_a_path_rendered_from_a_known_schedule_is_recovered(clips, model, frames, tmp_path):
    result = capture(clips[model], model=model, time_range=(0.0, (frames - 1) / FPS))
    truth = PATHS[model][:frames]
    assert len(result.matrices) == frames and result.size == (W, H) and result.fps == FPS
    # no drift: the still's corners land within 1 px of where the path puts them, every frame
    drift = max(
        float(np.abs((e @ CORNERS - m @ CORNERS)[:2]).max()) for e, m in zip(result.matrices, truth)
    )
    assert drift <= 1.0, drift
    # within 3 % of each frame's parameters (the flows the preset holds, paper frame)
    checked = 0
    for k, ((x, y), m) in enumerate(zip(result.flows(), truth)):
        got = dict(u0=x.u0, u1=x.u1, v0=y.u0, v2=y.u1)
        for name, want in zip(("u0", "u1", "v0", "v2"), paper_parameters(m)):
            if abs(want) >= FLOORS[name]:
                assert abs(got[name] - want) <= 0.03 * abs(want), (k, name, got[name], want)
                checked += 1
    assert checked >= (frames if frames == FRAMES else 5)  # not a handful over the path
    # every fit is reported, none failed on these clips
    assert [f.index for f in result.fits] == list(range(1, frames))
    assert all(not f.held and f.inlier_fraction > 0.5 for f in result.fits)
    # the written preset's schedule (keyframes + tweens) is the path within 0.06 px at the edges
    preset = result.write(tmp_path / "motion.yaml")
    assert preset.reference_size == (W, H) and preset.fps == FPS
    assert len(preset.keyframes) < frames  # tweens where they follow the path
    for frame, (x, y) in zip(preset.schedule(), result.flows()):
        for written, captured, n in ((frame.x, x, W), (frame.y, y, H)):
            for at in (0, n - 1):  # both edges of the frame
                assert abs(written(at) - captured(at)) < 0.06


@long
def test_the_written_preset_renders_the_clip_on_its_still_and_scales(clips, tmp_path):
    """Rendered with the exact warp on the clip's first frame, the captured preset gives the
    clip's frames back (where the still has content), also on the still at twice the size."""
    result = capture(clips["zoom"], model="zoom")
    path = tmp_path / "zoom.yaml"
    result.write(path, method="exact")
    preset = load_preset(path)
    assert (tmp_path / "zoom.still.png").is_file() and preset.sample.name == "zoom.still.png"
    with av.open(str(clips["zoom"])) as container:
        decoded = [f.to_ndarray(format="bgr24") for f in container.decode(video=0)]
    still = cv2.imread(str(tmp_path / "zoom.still.png"))
    rendered = list(render_frames(preset, still))
    big = cv2.resize(still, (2 * W, 2 * H), interpolation=cv2.INTER_CUBIC)
    doubled = list(render_frames(preset, big))
    for k in (20, 40, 63):
        # a zoom-in keeps every pixel inside the still: the whole frame compares
        assert cv2.PSNR(rendered[k], decoded[k]) > 30
        up = cv2.resize(decoded[k], (2 * W, 2 * H), interpolation=cv2.INTER_CUBIC)
        assert cv2.PSNR(doubled[k], up) > 27


@long
def test_a_moving_object_does_not_drag_the_camera(tmp_path):
    """A textured block covering 11 % of the frame moves against the pan: RANSAC leaves it out."""
    source = big_still()
    block = cv2.resize(source[100:200, 300:400], (64, 48))[:, ::-1]
    path = [diag(1, 1.0 * k, 1, 0.3 * k) for k in range(40)]
    images = []
    for k, m in enumerate(path):
        image = frame_of(source, m)
        x, y = max(0, min(W - 64, 120 - 2 * k)), 60
        image[y : y + 48, x : x + 64] = block
        images.append(image)
    clip = write_clip(tmp_path / "object.mp4", images)
    result = capture(clip, model="translation")
    drift = max(
        float(np.abs((e @ CORNERS - m @ CORNERS)[:2]).max()) for e, m in zip(result.matrices, path)
    )
    assert drift <= 1.0
    assert min(f.inlier_fraction for f in result.fits) < 0.95  # the block's corners were out


@long
def test_smooth_is_zero_phase_and_scale_is_the_matrix_power(clips):
    truth = np.array(PATHS["translation"])
    sigma = 0.25  # s: 6 frames
    smooth = capture(clips["translation"], model="translation", smooth=sigma)
    # the reference: the true path's offsets through scipy's Gaussian, re-anchored at 0
    from scipy.ndimage import gaussian_filter1d

    want = gaussian_filter1d(truth[:, :2, 2], sigma * FPS, axis=0, mode="nearest")
    want -= want[0]
    got = smooth.matrices[:, :2, 2]
    assert np.abs(got - want).max() < 0.5
    # (a causal filter would lag by about σ·speed = 6 frames × 0.8 px: 4.8 px, not < 0.5)
    # --scale 2 on a zoom: every map squared (matrix product, not expm/logm)
    zoom = capture(clips["zoom"], model="zoom")
    doubled = capture(clips["zoom"], model="zoom", scale=2.0)
    for one, two in zip(zoom.matrices, doubled.matrices):
        np.testing.assert_allclose(two, one @ one, atol=1e-6)


def test_variable_frame_rate_is_resampled_to_a_constant_rate(tmp_path):
    """Frames at irregular times of a pan of 30 px/s: the path at k/fps follows 30·t."""
    source = big_still()
    rng = np.random.default_rng(3)
    times = np.cumsum(rng.choice([1 / 30, 1 / 20, 1 / 12], size=36))
    times -= times[0]
    path = tmp_path / "vfr.mp4"
    with av.open(str(path), "w") as container:
        stream = container.add_stream("libx264", rate=30)
        stream.width, stream.height, stream.pix_fmt = W, H, "yuv420p"
        stream.codec_context.time_base = Fraction(1, 1000)
        stream.options = {"crf": "18"}
        for t in times:
            frame = av.VideoFrame.from_ndarray(frame_of(source, diag(1, 30 * t, 1, 0)), "bgr24")
            frame.pts = int(round(t * 1000))
            frame.time_base = Fraction(1, 1000)
            for packet in stream.encode(frame):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    notes = []
    result = capture(path, model="translation", fps=10, on_note=notes.append)
    assert any("variable frame rate" in n and "resampled to 10 fps" in n for n in notes)
    assert len(result.matrices) == int(times[-1] * 10 + 1e-6) + 1
    t = np.arange(len(result.matrices)) / 10
    assert np.abs(result.matrices[:, 0, 2] - 30 * t).max() < 0.5
    assert np.abs(result.matrices[:, 1, 2]).max() < 0.5


def test_a_rotated_phone_clip_is_captured_as_displayed(tmp_path):
    """A clip stored landscape with a 90° display matrix (as phones write them): the path is
    in the displayed frame (144x192, portrait), the pan along the displayed rows."""
    source = big_still()
    shown = [frame_of(source, diag(1, 0, 1, 1.0 * k), size=(H, W)) for k in range(20)]
    path = tmp_path / "phone.mp4"
    with av.open(str(path), "w") as container:
        stream = container.add_stream("libx264", rate=FPS)
        stream.width, stream.height, stream.pix_fmt = W, H, "yuv420p"
        stream.options = {"crf": "18"}
        stream.set_display_rotation(90)
        for image in shown:  # stored turned clockwise; the display matrix turns it back
            stored = cv2.rotate(image, cv2.ROTATE_90_CLOCKWISE)
            for packet in stream.encode(av.VideoFrame.from_ndarray(stored, format="bgr24")):
                container.mux(packet)
        for packet in stream.encode(None):
            container.mux(packet)
    result = capture(path, model="translation")
    assert result.size == (H, W)
    np.testing.assert_allclose(result.matrices[:, 1, 2], np.arange(20), atol=0.3)
    np.testing.assert_allclose(result.matrices[:, 0, 2], 0, atol=0.3)


def one_error(capsys, argv) -> str:
    status = main(argv)
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert status == 2 and len(lines) == 1, captured.err
    assert lines[0].startswith("motionfx: error: ")
    return lines[0]


@pytest.fixture()
def small(tmp_path):
    """Small clips of the bad-input cases (128x96)."""
    source = big_still(384)
    size = (128, 96)
    made = {}
    made["one"] = write_clip(tmp_path / "one.mp4", [frame_of(source, np.eye(3), size)])
    made["flat"] = write_clip(
        tmp_path / "flat.mp4", [np.full((96, 128, 3), 90, np.uint8)] * 6, noise=0
    )
    other = cv2.resize(cv2.imread(str(PRESETS_DIR.parent / "samples" / "launch.png")), (384, 384))
    shots = [frame_of(source, diag(1, k, 1, 0), size) for k in range(10)]
    shots += [frame_of(other, diag(1, 0, 1, k), size) for k in range(10)]
    made["cut"] = write_clip(tmp_path / "cut.mp4", shots)
    audio = tmp_path / "sound.m4a"
    with av.open(str(audio), "w", format="mp4") as container:
        stream = container.add_stream("aac", rate=48000)
        for i in range(20):
            frame = av.AudioFrame.from_ndarray(
                np.zeros((1, 1024), np.float32), format="fltp", layout="mono"
            )
            frame.sample_rate, frame.pts = 48000, i * 1024
            for packet in stream.encode(frame):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    made["audio"] = audio
    return made


@pytest.mark.parametrize(
    "case, words",
    [
        ("one", "has 1 frame"),
        ("flat", "no texture to track"),
        ("cut", "a cut at 0.42 s (frame 10"),
        ("audio", "has no video stream"),
    ],
)
def test_bad_clips_are_one_line_and_nothing_is_written(small, case, words, capsys, tmp_path):
    out = tmp_path / "out" / "motion.yaml"
    line = one_error(capsys, ["capture", str(small[case]), "-o", str(out)])
    assert words in line and str(small[case]) in line
    assert not (tmp_path / "out").exists()
    if case == "cut":  # a map is per pair: the pairs across a cut are mapped, with a warning
        assert main(["motionmap", str(small[case]), "-o", str(tmp_path / "m.npz")]) == 0
        err = capsys.readouterr().err
        assert "warning" in err and "a cut at 0.42 s (frame 10 of the range)" in err
    else:
        line = one_error(capsys, ["motionmap", str(small[case]), "-o", str(tmp_path / "m.npz")])
        assert str(small[case]) in line
        assert not (tmp_path / "m.npz").exists()


def test_the_cut_message_names_the_shots(small, capsys, tmp_path):
    line = one_error(capsys, ["capture", str(small["cut"]), "-o", str(tmp_path / "m.yaml")])
    assert "--range 0-0.38 or 0.42-" in line
    # each shot alone captures; -q: nothing printed
    capsys.readouterr()
    assert (
        main(
            [
                "capture",
                str(small["cut"]),
                "-o",
                str(tmp_path / "a.yaml"),
                "--range",
                "0-0.38",
                "-q",
            ]
        )
        == 0
    )
    assert capsys.readouterr() == ("", "")
    assert load_preset(tmp_path / "a.yaml").schedule()[-1].x.u0 == pytest.approx(9, abs=0.3)
    # --help
    with pytest.raises(SystemExit) as exit:
        main(["motionmap", "--help"])
    assert exit.value.code == 0 and capsys.readouterr().out.startswith("usage: motionfx motionmap")


def test_cli_options_and_refusals(clips, capsys, tmp_path):
    out = tmp_path / "m.yaml"
    assert (
        main(
            [
                "capture",
                str(clips["zoom"]),
                "-o",
                str(out),
                "--json",
                "--model",
                "translation",
                "--range",
                "0-1",
            ]
        )
        == 0
    )
    report = json.loads(capsys.readouterr().out)
    assert report["frames"] == 25 and report["reference_size"] == [W, H]
    assert {"residual_px", "inlier_fraction", "held"} <= set(report["fits"][0])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.still.png", "m.yaml"]
    before = out.read_bytes()
    line = one_error(capsys, ["capture", str(clips["zoom"]), "-o", str(out)])
    assert "already exists" in line and out.read_bytes() == before
    line = one_error(
        capsys, ["capture", str(clips["zoom"]), "-o", str(tmp_path / "a.yaml"), "--model", "affine"]
    )
    assert "rotation" in line and not (tmp_path / "a.yaml").exists()
    line = one_error(capsys, ["capture", str(clips["zoom"]), "-o", str(tmp_path / "a.txt")])
    assert ".yaml" in line
    with pytest.raises(SystemExit) as exit:  # argparse's usage and one error line
        main(["capture", str(clips["zoom"]), "-o", str(tmp_path / "a.yaml"), "--range", "3-1"])
    assert exit.value.code == 2 and "the end must be after the start" in capsys.readouterr().err
    # the Python API captures an affine path, but no flows or preset can hold it yet
    affine = capture(clips["zoom"], model="affine", time_range=(0.0, 0.5))
    assert np.allclose(affine.matrices[-1][:2, :2], affine.matrices[-1][:2, :2].T, atol=0.01)
    with pytest.raises(MotionfxError, match="rotation"):
        affine.flows()
    with pytest.raises(InputError, match="--scale"):
        capture(clips["zoom"], scale=0.0)
    assert issubclass(InputError, MotionfxError)


# --- motion maps -------------------------------------------------------------------------------


@long
def test_motion_map_of_a_zoom_has_one_focus_of_expansion_at_the_right_place(clips, tmp_path):
    notes = []
    m = motion_map(clips["zoom"], tiles=(12, 6), on_note=notes.append)
    assert notes == []
    fine = m.scales[0]
    assert fine.tile == 16 and fine.u.shape == (FRAMES - 1, 9, 12)
    speed = np.hypot(fine.u.mean(0), fine.v.mean(0))
    row, col = np.unravel_index(np.argmin(speed), speed.shape)
    # the focus: (90, 60) in pixels (row 60 from the top); tile centres are in the paper frame
    focus_x, focus_y = 90, H - 1 - 60
    assert abs(fine.x[col] - focus_x) <= 2 * fine.tile and abs(fine.y[row] - focus_y) <= 2 * 16
    # one focus: everything flows away from it, divergence > 0 everywhere, no rotation
    u, v = fine.u.mean(0), fine.v.mean(0)
    away = (fine.x[None, :] - focus_x) * u + (fine.y[:, None] - focus_y) * v
    assert (away[speed > 0.1] > 0).all()
    div = fine.divergence.mean(0)
    assert (div > 0).mean() > 0.9 and abs(np.median(div) - 2 * 0.006 / 1.2) < 0.006
    assert np.abs(np.median(fine.curl.mean(0))) < 0.1 * np.median(div)
    # the arrays and the picture are written; the npz holds the documented frame
    m.write(tmp_path / "map.npz")
    m.write(tmp_path / "map.png")
    with np.load(tmp_path / "map.npz") as data:
        assert "y up" in str(data["frame"])
        np.testing.assert_allclose(data["u1_1"], m.scales[1].u1)
        assert data["pairs"].shape == (FRAMES - 1, 2)
    picture = cv2.imread(str(tmp_path / "map.png"))
    assert picture.shape[1] == 960 and picture.shape[0] > 2 * 360


@long
def test_motion_map_of_a_translation_is_uniform(clips):
    fine = motion_map(clips["translation"], tiles=(12,)).scales[0]
    truth = np.diff(np.array(PATHS["translation"])[:, :2, 2], axis=0)  # px per frame, rows down
    u, v = fine.u, fine.v  # (pairs, rows, cols)
    err_u = u - truth[:, 0, None, None]
    err_v = v + truth[:, 1, None, None]  # y up
    assert np.median(np.abs(err_u)) < 0.1 and np.median(np.abs(err_v)) < 0.1
    assert np.abs(fine.divergence).mean() < 0.01


def test_motion_map_separates_two_regions(tmp_path):
    """The left half pans right 1.5 px/frame, the right half moves up 1 px/frame."""
    source = big_still()
    other = np.ascontiguousarray(source[::-1, ::-1])  # the still turned: other content
    images = []
    for k in range(12):
        left = frame_of(source, diag(1, 1.5 * k, 1, 0))
        right = frame_of(other, diag(1, 0, 1, -1.0 * k))
        images.append(np.concatenate([left[:, : W // 2], right[:, W // 2 :]], axis=1))
    clip = write_clip(tmp_path / "two.mp4", images)
    notes = []
    fine = motion_map(clip, tiles=(12, 6), on_note=notes.append).scales[0]
    assert notes == []  # two motions are no cut
    u, v = fine.u.mean(0), fine.v.mean(0)
    # tiles two tiles or more from the boundary (DIS's patches and smoothing spread it)
    left, right = fine.x < W / 2 - 2 * fine.tile, fine.x > W / 2 + 2 * fine.tile
    motions = ((1.5, 0.0), (0.0, 1.0))
    for side, (region, (want_u, want_v)) in enumerate(zip((left, right), motions)):
        err = np.hypot(u[:, region] - want_u, v[:, region] - want_v)
        assert np.median(err) < 0.1, err
        # every tile is nearer its own region's motion than the other's (1.8 px apart; the
        # worst tile measured 0.5 px off, in the dark visor of the still)
        other = motions[1 - side]
        assert (err < np.hypot(u[:, region] - other[0], v[:, region] - other[1])).all()
    # x = 96 is a tile edge of the 16-px scale, but runs through the middle column of the
    # 5 tiles of 38 px (77-115): there the 1D fit cannot hold both motions
    coarse = motion_map(clip, tiles=(5,)).scales[0]
    residual = coarse.residual.mean(0).mean(0)  # per column
    assert residual[2] > 3 * np.median(np.delete(residual, 2))


def test_a_blank_frame_is_said_and_held_without_drift(tmp_path, caplog):
    """Frame 8 of a pan is a flat grey frame (a dropped frame): one warning, the step held,
    the frames after it back on the path."""
    source = big_still(384)
    size = (128, 96)
    path = [diag(1, 1.0 * k, 1, 0.5 * k) for k in range(16)]
    images = [frame_of(source, m, size) for m in path]
    images[8] = np.full_like(images[8], 120)
    clip = write_clip(tmp_path / "dropped.mp4", images)
    notes = []
    result = capture(clip, model="translation", on_note=notes.append)
    assert len(notes) == 1 and "frame 8 (0.33 s): the fit failed" in notes[0]
    assert [f.index for f in result.fits if f.held] == [8]
    np.testing.assert_allclose(result.matrices[8][:2, 2], [8, 4], atol=0.5)  # the step held
    for k in (9, 12, 15):
        np.testing.assert_allclose(result.matrices[k][:2, 2], [k, 0.5 * k], atol=0.3)


@long
def test_a_large_clip_is_tracked_reduced_and_its_path_is_in_its_own_pixels(tmp_path):
    """1280x720 is tracked at 640x360: the path comes back in the clip's pixels."""
    source = cv2.resize(big_still(), (1920, 1440), interpolation=cv2.INTER_CUBIC)
    path = [diag(1 + 0.004 * k, -2.0 * k, 1 + 0.004 * k, 1.5 * k) for k in range(10)]
    images = [frame_of(source, m, (1280, 720)) for m in path]
    clip = write_clip(tmp_path / "large.mp4", images, noise=0, quality=18)
    result = capture(clip, model="zoom")
    assert result.size == (1280, 720)
    corners = np.array([[0, 0, 1], [1279, 0, 1], [0, 719, 1], [1279, 719, 1.0]]).T
    for e, m in zip(result.matrices, path):
        assert np.abs((e @ corners - m @ corners)[:2]).max() < 1.5  # 1.5 px of 1280


def test_an_image_sequence_is_captured_at_its_given_rate(tmp_path):
    source = big_still(384)
    folder = tmp_path / "frames"
    folder.mkdir()
    for k in range(8):
        cv2.imwrite(str(folder / f"f{k}.png"), frame_of(source, diag(1, 1.5 * k, 1, 0), (128, 96)))
    result = capture(folder, model="translation", fps=12)
    assert result.fps == 12 and len(result.matrices) == 8
    np.testing.assert_allclose(result.matrices[:, 0, 2], 1.5 * np.arange(8), atol=0.1)
    with pytest.raises(InputError, match="is one image"):
        capture(folder / "f0.png")
