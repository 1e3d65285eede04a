"""Camera moves (issue 21): the affine maps, the viewport, the shutter model against physics.

The physics reference is the time integral of exact views across the open shutter
(:mod:`tests.camera_physics`, written without motionfx's camera code): 64 bilinear warps by
``cv2.warpAffine`` along the path the keyframes describe. Frames are 160×120 so that the
default suite stays fast; ``docs/make_camera.py`` makes the docs' table the same way at 320×240.
"""

from __future__ import annotations

import itertools
import math
import os
import subprocess
import sys

import cv2
import numpy as np
import pytest

from motionfx.engine.camera import (
    affine,
    fit_scales,
    flows_matrix,
    power,
    shutter_maps,
    step_matrix,
    to_flows,
    view_matrix,
)
from motionfx.engine.flow import Flow1D
from motionfx.engine.sampling import Viewport
from motionfx.errors import PresetError
from motionfx.presets import PRESETS_DIR, load_preset
from motionfx.rendering.camera import camera_frames
from motionfx.rendering.pipeline import render_frame

from . import camera_physics as phys

OUT = (160, 120)


# ------------------------------------------------------------------ the maps


def test_view_puts_the_centre_pixel_at_the_output_centre():
    # 4000x3000 into 1920x1080, cover: 0.48 px per source px, zoom 1.25 on (2600, 1100)
    m = view_matrix(1.25, (2600 / 4000, 1100 / 3000), (4000, 3000), (1920, 1080))
    centre = m @ [2600 - 0.5, 1100 - 0.5, 1]  # the source point (editor coordinates)
    assert np.allclose(centre[:2], [1920 / 2 - 0.5, 1080 / 2 - 0.5])
    assert m[0, 0] == pytest.approx(0.48 * 1.25) and m[1, 1] == pytest.approx(0.48 * 1.25)


def test_fit_is_css_object_fit():
    assert fit_scales((4000, 3000), (1920, 1080), "cover") == (0.48, 0.48)  # crop, same aspect
    assert fit_scales((4000, 3000), (1920, 1080), "contain") == (0.36, 0.36)
    assert fit_scales((4000, 3000), (1920, 1080), "stretch") == (0.48, 0.36)


def test_flows_round_trip_and_match_eq8():
    x, y = Flow1D(-4.0, 0.0625), Flow1D(3.0, -0.1)
    m = flows_matrix(x, y, 100)
    back = to_flows(m, 100)
    assert back[0].u0 == pytest.approx(x.u0) and back[0].u1 == pytest.approx(x.u1)
    assert back[1].u0 == pytest.approx(y.u0) and back[1].u1 == pytest.approx(y.u1)
    # eq. (8) along x: content at column c goes to (1 + u1) c + u0
    assert (m @ [10.0, 0, 1])[0] == pytest.approx(x(10.0) + 10.0)
    # along y, up: a point at row r is at y = H - 1 - r, and moves to y + V(y)
    r = 30.0
    y_up = 99 - r
    assert 99 - (m @ [0, r, 1])[1] == pytest.approx(y_up + y(y_up))


def test_power_is_a_fraction_of_the_move():
    m = view_matrix(1.3, (0.6, 0.4), (400, 300), (400, 300)) @ np.linalg.inv(
        view_matrix(1.1, (0.5, 0.5), (400, 300), (400, 300))
    )
    assert np.allclose(power(m, 0.3) @ power(m, 0.7), m)
    assert np.allclose(power(m, 0.0), np.eye(3))
    # the fixed point stays where it is at any fraction
    p = np.linalg.solve(np.eye(2) - m[:2, :2], m[:2, 2])
    assert np.allclose((power(m, 0.37) @ [*p, 1])[:2], p)


def test_shutter_maps_end_on_the_frame():
    a0 = view_matrix(1.0, (0.4, 0.5), (400, 300), (200, 150))
    a1 = view_matrix(1.02, (0.41, 0.5), (400, 300), (200, 150))
    opened, move = shutter_maps(a0, a1, 0.5)
    assert np.allclose(move @ opened, a1)
    assert np.allclose(move @ move, power(step_matrix(a0, a1), 0.5))  # a quarter step each


def test_rotation_is_refused_by_the_separable_flows():
    c, s = math.cos(0.1), math.sin(0.1)
    with pytest.raises(ValueError, match="rotates or shears"):
        to_flows(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]), 100)


# ------------------------------------------------------------------ the viewport


def test_zoom_out_aliasing_falls_tenfold():
    # unit-amplitude 0.3 cycles/px shrunk to 0.4x lands at 0.75 cycles/px, past Nyquist:
    # the band-limited result is flat, so the residual pattern is the error.
    x = np.arange(1000)
    shrink = affine(0.4, 0.4, 0.0, 0.0)
    inner = np.s_[10:-10, 10:-10]
    for phase in (0.0, 0.125, 0.25):
        pattern = np.repeat(np.sin(2 * np.pi * (0.3 * x + phase))[None], 400, 0).astype(np.float32)
        exact = cv2.warpAffine(
            pattern,
            np.linalg.inv(shrink)[:2],
            (400, 160),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        )
        ours = Viewport(pattern).render(shrink, (400, 160))
        rms_exact = float(np.sqrt(np.mean(exact[inner] ** 2)))
        rms_ours = float(np.sqrt(np.mean(ours[inner] ** 2)))
        assert rms_exact > 0.3  # the plain warp aliases at (nearly) full strength
        assert rms_ours <= rms_exact / 10, (phase, rms_exact, rms_ours)


def test_zooming_in_reads_the_full_resolution_source():
    # fine detail (0.35 cycles/px) in a 4x source: seen at zoom 4 from the full source, lost
    # when the source is resized to the output first (the old pipeline)
    rng = np.random.default_rng(1)
    big = cv2.GaussianBlur(rng.integers(0, 256, (480, 640), np.uint8), (0, 0), 0.6)
    m = view_matrix(4.0, (0.5, 0.5), (640, 480), OUT)
    ours = Viewport(big).render(m, OUT).astype(float)
    small = cv2.resize(big, OUT, interpolation=cv2.INTER_AREA)
    resized = Viewport(small).render(view_matrix(4.0, (0.5, 0.5), OUT, OUT), OUT).astype(float)
    truth = big[180:300, 240:400].astype(float)  # zoom 4 of 640 at 160 out: 1:1 pixels
    assert np.abs(ours - truth).mean() < 1.0
    assert np.abs(resized - truth).mean() > 10 * np.abs(ours - truth).mean()


def test_the_pyramid_is_built_once():
    view = Viewport(np.zeros((800, 1200, 3), np.uint8))
    for zoom in (1.0, 1.1, 1.2):
        view.render(view_matrix(zoom, (0.5, 0.5), (1200, 800), (300, 200)), (300, 200))
    level = view.level(2)
    view.render(view_matrix(1.0, (0.5, 0.5), (1200, 800), (300, 200)), (300, 200))
    assert view.level(2) is level and len(view._levels) == 3


# ------------------------------------------------------------------ the shutter model


@pytest.fixture(scope="module")
def strip(tmp_path_factory):
    folder = tmp_path_factory.mktemp("camera")
    image = phys.source()
    path = folder / "strip.png"
    cv2.imwrite(str(path), image)
    return folder, path, image


def _frame(folder, sample, image, case, blur, k, shutter="180"):
    path = folder / f"{case.replace(' ', '-')}-{blur}-{shutter.replace('/', '_')}.yaml"
    path.write_text(phys.preset_text(case, sample, OUT, blur, shutter))
    preset = load_preset(path)
    frames = itertools.repeat((image, None), phys.FRAMES)
    return next(camera_frames(preset, frames, "green", None, render_frame, only=k))[0]


def test_shutter_zero_is_the_exact_view(strip):
    folder, sample, image = strip
    for k in (0, 150, 299):
        ours = _frame(folder, sample, image, "zoom-pan fast", "shutter", k, shutter="0")
        exact = phys.warp(
            image,
            phys.view_map(*phys.view_at("zoom-pan fast", k / phys.FPS), (1200, 120), OUT),
            OUT,
        )
        assert np.abs(ours.astype(float) - exact).max() <= 1.0, k


@pytest.mark.parametrize("case", list(phys.CASES))
def test_shutter_is_closer_to_the_time_integral_than_from_input(strip, case):
    folder, sample, image = strip
    for k in (150, 299):
        reference = phys.reference(image, case, k, OUT)
        shutter = _frame(folder, sample, image, case, "shutter", k)
        paper = _frame(folder, sample, image, case, "from-input", k)
        ps, pp = phys.psnr(shutter, reference), phys.psnr(paper, reference)
        ss, sp = phys.ssim(shutter, reference), phys.ssim(paper, reference)
        # measured at 160x120: shutter 41.1 to 112 dB, SSIM >= 0.992; from-input 9.9 to 23 dB
        assert ps > pp and ss > sp, (k, ps, pp, ss, sp)
        assert ps >= 38.0 and ss >= 0.98, (k, ps, ss)


def _edges(width=5200):
    src = np.full((120, width, 3), 40, np.uint8)
    for x0 in range(100, width, 200):
        src[:, x0 : x0 + 100] = 220
    return src


def _rise(row, lo=40.0, hi=220.0):
    """Mean 10 %-90 % rise (px) of the edges of a bar profile, walking out from each edge."""
    r = (np.asarray(row, float) - lo) / (hi - lo)
    d = np.abs(np.diff(r))
    widths = []
    for i in range(15, len(d) - 15):
        if d[i] > 0.05 and d[i] == d[i - 12 : i + 13].max():
            w = r[i - 12 : i + 14]
            w = w[::-1] if w[-1] < w[0] else w
            j = 12
            while j > 0 and w[j] > 0.1:
                j -= 1
            low = j + (0.1 - w[j]) / (w[j + 1] - w[j])
            j = 13
            while j < len(w) - 1 and w[j] < 0.9:
                j += 1
            high = j - 1 + (0.9 - w[j - 1]) / (w[j] - w[j - 1])
            widths.append(high - low)
    return float(np.mean(widths))


def test_blur_width_is_constant_and_proportional_to_speed_times_shutter(tmp_path):
    src = _edges()
    sample = tmp_path / "edges.png"
    cv2.imwrite(str(sample), src)

    def widths(speed, shutter):
        path = tmp_path / "pan.yaml"
        path.write_text(
            f"name: pan\nsample: {sample}\nreference_size: [{src.shape[1]}, 120]\nfps: 30\n"
            f"blur: shutter\nshutter: {shutter}\noutput_size: [160, 120]\nframes:\n"
            f"  - camera: {{center: [80, 60]}}\n    tween: 298\n"
            f"  - camera: {{center: [{80 + speed * 299}, 60]}}\n"
        )
        preset = load_preset(path)
        out = []
        for k in (20, 150, 280):
            frame = next(
                camera_frames(
                    preset, itertools.repeat((src, None)), "green", None, render_frame, only=k
                )
            )[0]
            out.append(_rise(frame[60, :, 1]))
        return out

    w8, w16, w16q = widths(8, "1/2"), widths(16, "1/2"), widths(16, "1/4")
    for ws in (w8, w16, w16q):
        assert max(ws) <= 1.1 * min(ws), ws  # constant across the move
    # speed x shutter: 4 px and 8 px of motion during the exposure
    assert np.mean(w16q) == pytest.approx(np.mean(w8), rel=0.1)
    assert np.mean(w16) / np.mean(w8) == pytest.approx(2.0, rel=0.1)


# ------------------------------------------------------------------ a camera that turns


def test_a_turning_view_maps_as_the_independent_one_does():
    src, out = (240, 180), (160, 120)
    for zoom, cx, cy, rotate in (
        (1.8, 0.5, 0.5, 30.0),
        (2.2, 0.3, 0.6, -135.0),
        (1.0, 0.5, 0.5, 0.0),
    ):
        ours = view_matrix(zoom, (cx, cy), src, out, rotate=rotate)
        assert np.allclose(ours[:2], phys.view_map(zoom, cx, cy, src, out, rotate), atol=1e-12)
    # rotate 0 is the separable view bit for bit, and the paper's flows of a turn round-trip
    assert np.array_equal(
        view_matrix(1.3, (0.4, 0.5), src, out), view_matrix(1.3, (0.4, 0.5), src, out, rotate=0.0)
    )
    from motionfx.engine.affine import image_affine
    from motionfx.engine.camera import to_affine

    m = view_matrix(1.2, (0.4, 0.55), src, out, rotate=17.0)
    mi, bi = image_affine((120, 160), *to_affine(m, 120))
    assert np.allclose(mi, m[:2, :2]) and np.allclose(bi, m[:2, 2])


@pytest.fixture(scope="module")
def rolls(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rolls")
    out = {}
    for name, image in (("texture", phys.roll_source()), ("noise", phys.noise_source())):
        path = folder / f"{name}.png"
        cv2.imwrite(str(path), image)
        out[name] = (folder, path, image)
    return out


def _roll_frame(roll, case, blur, k, shutter="180"):
    folder, sample, image = roll
    src = (image.shape[1], image.shape[0])
    path = folder / f"{case.replace(' ', '-')}-{blur}-{shutter}.yaml"
    path.write_text(phys.preset_text(case, sample, OUT, blur, shutter, reference=src))
    frames = itertools.repeat((image, None), phys.FRAMES)
    return next(camera_frames(load_preset(path), frames, "green", None, render_frame, only=k))[0]


def _sharp(image, case, k):
    src = (image.shape[1], image.shape[0])
    return phys.warp(image, phys.view_map_at(case, k / phys.FPS, src, OUT), OUT)


def test_a_rolling_camera_against_the_time_integral(rolls):
    # frame 150, the fastest step: 0.6, 4.8 and 9.6 degrees per frame (the roll-zoom-pan turns
    # as fast as roll fast). Measured at 160x120 (PSNR dB / SSIM): shutter 44.1/0.998,
    # 38.9/0.993, 32.2/0.962, 33.6/0.973; the sharp view 57.8/1.000, 34.9/0.985, 27.3/0.905,
    # 29.1/0.935; from-input 15.6, 32.4, 28.1, 18.4 dB. At 0.6 degrees per frame (0.9 px of
    # exposure motion at the corners) the sharp view is closer than the model: its warp to
    # where the shutter opens and the filter cost more than the blur they add (docs/camera.md).
    roll = rolls["texture"]
    image = roll[2]
    for case in phys.ROLL_CASES:
        reference = phys.reference(image, case, 150, OUT)
        shutter = _roll_frame(roll, case, "shutter", 150)
        sharp = np.round(_sharp(image, case, 150))
        paper = _roll_frame(roll, case, "from-input", 150)
        ps, pp, p0 = (phys.psnr(f, reference) for f in (shutter, paper, sharp))
        ss, s0 = phys.ssim(shutter, reference), phys.ssim(sharp, reference)
        assert ps > pp and ps >= 30.0 and ss >= 0.95, (case, ps, pp, ss)
        if case == "roll slow":
            assert ps >= 42.0 and p0 > ps, (ps, p0)
        else:
            assert ps >= p0 + 2.0 and ss > s0, (case, ps, p0, ss, s0)
    exact = _roll_frame(roll, "roll fast", "shutter", 150, shutter="0")
    assert np.abs(exact.astype(float) - _sharp(image, "roll fast", 150)).max() <= 1.0


def test_a_rolling_blur_runs_around_the_centre_and_grows_with_the_radius(rolls):
    # roll fast at frame 150 (9.6 degrees per frame, 4.8 while the shutter is open) on an
    # isotropic texture: the direction of (frame - sharp view) in 8 sectors of the ring
    # 25-58 px around the centre (tests.camera_physics.structure_orientation), and its size in
    # rings. Measured: the time integral 0.6-11.7 degrees off the tangent (coherence 0.43-0.61)
    # everywhere; ours 1.4-8.8 degrees off (coherence 0.48-0.52) on the axes, but a cross with
    # no direction between them (coherence 0.06-0.25): the column and row passes of the three
    # shears blur along the axes (docs/camera.md, docs/operator.md section 6).
    roll = rolls["noise"]
    image = roll[2]
    grey = lambda a: cv2.cvtColor(np.asarray(a, np.float32), cv2.COLOR_BGR2GRAY).astype(float)  # noqa: E731
    sharp = grey(_sharp(image, "roll fast", 150))
    ours = grey(_roll_frame(roll, "roll fast", "shutter", 150)) - sharp
    ref = grey(phys.reference(image, "roll fast", 150, OUT)) - sharp
    h, w = OUT[1], OUT[0]
    yy, xx = np.mgrid[0:h, 0:w]
    dx, dy = xx - (w - 1) / 2, (h - 1) / 2 - yy
    radius, angle = np.hypot(dx, dy), np.degrees(np.arctan2(dy, dx)) % 360

    def off(theta, tangent):
        return abs((theta - tangent + 90.0) % 180.0 - 90.0)

    for a0 in range(0, 360, 45):
        mask = (radius >= 25) & (radius < 58) & (((angle - a0 + 22.5) % 360) < 45)
        tangent = (a0 + 90) % 180
        tr, cr = phys.structure_orientation(ref, mask)
        to, co = phys.structure_orientation(ours, mask)
        assert off(tr, tangent) <= 15.0 and cr >= 0.3, (a0, tr, cr)  # the measure works
        if a0 % 90 == 0:
            assert off(to, tangent) <= 12.0 and co >= 0.35, (a0, to, co)
        else:
            assert co <= 0.3 and co < cr / 2, (a0, co, cr)
    rings = [(radius >= lo) & (radius < hi) for lo, hi in ((5, 20), (20, 35), (35, 50), (50, 60))]
    rms = [float(np.sqrt((ours[m] ** 2).mean())) for m in rings]
    assert all(a < b for a, b in zip(rms, rms[1:])), rms  # measured 1.53, 2.03, 2.75, 3.53
    outer = rings[-1]
    # where the blur is large, ours is half as far from the integral as the sharp view (measured
    # 2.17 against 4.20 grey levels RMS)
    assert np.sqrt(((ours - ref)[outer] ** 2).mean()) < 0.7 * np.sqrt((ref[outer] ** 2).mean())


@pytest.mark.skipif(
    not os.environ.get("MOTIONFX_LONG_TESTS"),
    reason="300 frames: run by 'make test-camera' (CI), MOTIONFX_LONG_TESTS=1",
)
def test_an_independent_estimator_follows_a_rolling_camera_over_300_frames(rolls):
    # every frame of the roll-zoom-pan (zoom 1.8 to 2.6, 1440 degrees, up to 9.6 per frame)
    # against the exact view the schedule asks for, by findTransformECC: MOTION_AFFINE at the
    # frame corners and MOTION_EUCLIDEAN's angle. Measured: see docs/camera.md.
    folder, sample, image = rolls["texture"]
    case = "roll-zoom-pan fast"
    src = (image.shape[1], image.shape[0])
    path = folder / "ecc-roll.yaml"
    path.write_text(phys.preset_text(case, sample, OUT, "shutter", reference=src))
    frames = camera_frames(
        load_preset(path), itertools.repeat((image, None), phys.FRAMES), "green", None, render_frame
    )
    w, h = OUT
    corners = np.array([[0, 0, 1], [w - 1, 0, 1], [0, h - 1, 1], [w - 1, h - 1, 1.0]]).T
    criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 100, 1e-6)
    worst, worst_angle, count = 0.0, 0.0, 0
    for k, (frame, _) in enumerate(frames):
        exact = cv2.cvtColor(_sharp(image, case, k), cv2.COLOR_BGR2GRAY)
        gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY).astype(np.float32)
        _, warp = cv2.findTransformECC(
            gray, exact, np.eye(2, 3, dtype=np.float32), cv2.MOTION_AFFINE, criteria, None, 5
        )
        moved = np.vstack([warp, [0, 0, 1]]) @ corners
        worst = max(worst, float(np.abs(moved - corners)[:2].max()))
        _, rigid = cv2.findTransformECC(
            gray, exact, np.eye(2, 3, dtype=np.float32), cv2.MOTION_EUCLIDEAN, criteria, None, 5
        )
        worst_angle = max(worst_angle, abs(math.degrees(math.atan2(rigid[1, 0], rigid[0, 0]))))
        count += 1
    print(f"roll-zoom-pan fast: worst corner {worst:.3f} px, worst angle {worst_angle:.4f} deg")
    assert count == phys.FRAMES
    assert worst <= 1.0 and worst_angle <= 0.5, (worst, worst_angle)


# ------------------------------------------------------------------ presets


def _preset(tmp_path, body: str, name="p.yaml"):
    path = tmp_path / name
    sample = tmp_path / "s.png"
    if not sample.exists():
        cv2.imwrite(str(sample), np.zeros((300, 400, 3), np.uint8))
    path.write_text(f"name: p\nsample: s.png\nreference_size: [400, 300]\nfps: 30\n{body}")
    return path


def test_duration_makes_exactly_duration_times_fps_frames(tmp_path):
    preset = load_preset(
        _preset(
            tmp_path,
            "loop: none\nduration: 10s\nframes:\n  - camera: {zoom: 1}\n"
            "  - camera: {zoom: 1.25, center: [260, 110]}\n    at: 10s\n    ease: in-out\n",
        )
    )
    schedule = preset.schedule()
    assert len(schedule) == 300 and schedule[-1].keyframe == 1
    assert schedule[-1].camera == (1.25, (0.65, 110 / 300), 0.0)
    assert preset.blur == "from-input" and preset.shutter == 0.5  # the defaults


def test_repeat_and_a_held_end(tmp_path):
    preset = load_preset(
        _preset(
            tmp_path,
            "loop: loop\nrepeat: 3\nduration: 1s\nframes:\n  - camera: {zoom: 1}\n    tween: 8\n"
            "  - camera: {zoom: 2}\n",
        )
    )
    schedule = preset.schedule()
    assert len(schedule) == 90
    assert schedule[9].camera == schedule[29].camera == (2.0, (0.5, 0.5), 0.0)  # held


@pytest.mark.parametrize(
    "body, needle",
    [
        ("blur: sharp\nframes: [{}]\n", "'sharp' is not one of from-input, shutter"),
        ("shutter: 0.5\nframes: [{}]\n", "write a fraction as 1/2 or 50%"),
        ("shutter: 400\nframes: [{}]\n", "outside 0 to 360 degrees"),
        ("shutter: 1/0\nframes: [{}]\n", "divides by 0"),
        ("fit: fill\nframes: [{}]\n", "not one of cover, contain, stretch"),
        ("output_size: [0, 10]\nframes: [{}]\n", "output_size[0]"),
        ("frames:\n  - camera: {rotate: .nan}\n", "must be a finite number"),
        ("frames:\n  - camera: {rotate: 4000}\n", "more than ten turns"),
        ("frames:\n  - camera: {rotate: [1]}\n", "camera.rotate"),
        (
            "frames:\n  - camera: {rotate: 0}\n    tween: 1\n  - camera: {rotate: 200}\n",
            "frames[1].camera.rotate': the camera turns 100 degrees in one frame",
        ),
        (
            "loop: none\nframes:\n  - camera: {}\n    tween: 9\n  - camera: {rotate: 600}\n"
            "    ease: in-out\n",
            "turns 108 degrees in one frame",  # 1.8 times the mean step of 60, at the middle
        ),
        ("frames:\n  - camera: {zoom: 0}\n", "is not a zoom factor"),
        ("frames:\n  - camera: {zoom: 2}\n    x: {u0: 1}\n", "camera: or flows"),
        ("frames:\n  - camera: {zoom: 2}\n  - x: {u0: 1}\n", "every keyframe needs camera"),
        ("frames:\n  - camera: {center: [9000, 0]}\n", "far outside the 400x300"),
        ("duration: 1s\nframes:\n  - tween: 40\n  - {}\n", "more than duration's 30"),
        ("duration: 1s\nframes:\n  - {}\n  - at: 2s\n", "after the duration"),
        ("repeat: 0\nframes: [{}]\n", "repeat"),
    ],
)
def test_bad_camera_fields_are_one_line_errors(tmp_path, body, needle):
    path = _preset(tmp_path, body)
    with pytest.raises(PresetError) as info:
        load_preset(path)
    message = str(info.value)
    assert "\n" not in message and needle in message and str(path) in message


def test_a_rotating_keyframe_under_blur_shutter_turns():
    # spin's frame 3 is the input turned 4 degrees (part A's keyframe rotate); with blur:
    # shutter (here --blur's override, which no load-time check sees) the viewport renderer
    # follows it as a camera's turn. findTransformECC (MOTION_EUCLIDEAN) against the input,
    # on a multi-scale texture: measured 4.019 (shutter 0) and 4.015 (shutter 180) degrees.
    from motionfx import resolve_preset
    from motionfx.rendering.api import with_overrides

    from .test_affine import texture

    grey = np.round(texture(128, 128)).astype(np.float32)
    image = cv2.merge([grey.astype(np.uint8)] * 3)  # spin's size, textured for ECC
    criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 100, 1e-6)
    for shutter, tol in ((0.0, 0.05), (0.5, 0.2)):
        preset = with_overrides(resolve_preset("spin"), blur="shutter", shutter=shutter)
        frames = itertools.repeat((image, None))
        frame = next(camera_frames(preset, frames, "green", None, render_frame, only=3))[0]
        gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY).astype(np.float32)
        _, warp = cv2.findTransformECC(  # the frame's pixels to the input's
            gray, grey, np.eye(2, 3, dtype=np.float32), cv2.MOTION_EUCLIDEAN, criteria, None, 5
        )
        angle = math.degrees(math.atan2(warp[1, 0], warp[0, 0]))
        assert angle == pytest.approx(4.0, abs=tol), (shutter, angle)


def test_the_roll_bound_is_the_2d_filters():
    from motionfx.engine.affine import MAX_ROTATION
    from motionfx.presets.camera import MAX_ROLL_STEP

    assert MAX_ROLL_STEP == MAX_ROTATION


def test_cli_refuses_a_too_fast_roll_in_one_line(tmp_path):
    from .test_media import one_error_line

    path = _preset(tmp_path, "frames:\n  - camera: {}\n  - camera: {rotate: 120}\n")
    proc = subprocess.run(
        [sys.executable, "-m", "motionfx", "render", str(path), "-o", str(tmp_path / "o.mp4")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    one_error_line(proc, "frames[1].camera.rotate", "at most 90 per frame")
    assert f"{path}:7:" in proc.stderr  # the line of the rotate that asks too much
    assert not (tmp_path / "o.mp4").exists()


def test_methods_that_cannot_turn_and_from_input_past_a_quarter_turn_say_so(tmp_path):
    from motionfx.errors import MotionfxError

    cv2.imwrite(str(tmp_path / "s.png"), phys.noise_source(80, 60))
    body = (
        "loop: none\noutput_size: [40, 30]\nframes:\n  - camera: {zoom: 2}\n    tween: 9\n"
        "  - camera: {zoom: 2, rotate: 120}\n"
    )
    path = tmp_path / "p.yaml"
    path.write_text(f"name: p\nsample: s.png\nreference_size: [80, 60]\nfps: 30\n{body}")
    image = cv2.imread(str(tmp_path / "s.png"))
    preset = load_preset(path)

    def frame(method, k, blur):
        import dataclasses

        p = dataclasses.replace(preset, blur=blur)
        frames = itertools.repeat((image, None))
        return next(camera_frames(p, frames, method, None, render_frame, only=k))[0]

    with pytest.raises(MotionfxError, match="method acha-peleg cannot follow a camera that turns"):
        frame("acha-peleg", 5, "shutter")
    assert frame("exact", 5, "shutter").shape == (30, 40, 3)
    assert frame("green", 7, "from-input").shape == (30, 40, 3)  # 84 degrees from frame 0
    with pytest.raises(MotionfxError, match="turned 96 degrees .* within 90 degrees"):
        frame("green", 8, "from-input")


# ------------------------------------------------------------------ the command and the sheet


def test_show_prints_each_view_beside_its_flows(capsys):
    from motionfx.cli import main

    assert main(["show", "ken-burns"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[1].endswith(", blur shutter 180 deg")
    assert out[2] == "views (fit cover) and the flows of A_k A_0^-1 they convert to"
    assert out[3].split() == "frame time key zoom cx cy rotate u0 u1 x_U v0 v2 y_V".split()
    rows = [line.split() for line in out[4:]]
    assert len(rows) == 300 and rows[0][:7] == ["0", "0.000s", "0", "1.1", "1900.0", "1600.0", "0"]
    last = rows[-1]
    assert last[:7] == ["299", "9.967s", "1", "1.6", "2400.0", "1250.0", "0"]
    # zoom 1.6 over the first frame's 1.1: u1 = v2 = 1.6/1.1 - 1
    assert float(last[8]) == pytest.approx(1.6 / 1.1 - 1, rel=1e-3)
    assert float(last[11]) == pytest.approx(1.6 / 1.1 - 1, rel=1e-3)


def test_show_prints_the_roll_of_dutch_push(capsys):
    import json

    from motionfx.cli import main

    assert main(["show", "dutch-push"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()[4:]]
    assert len(rows) == 120 and rows[0][6:8] == ["0", "0"]  # no turn yet: flows of identity
    assert rows[-1][3:] == ["1.6", "2400.0", "1000.0", "6", *["-"] * 6]  # turned: no flows
    assert main(["show", "dutch-push", "--json"]) == 0
    frames = json.loads(capsys.readouterr().out)["layers"][0]["frames"]
    assert frames[-1]["camera"] == {"zoom": 1.6, "center": [2400.0, 1000.0], "rotate": 6.0}
    assert 2.9 < frames[60]["camera"]["rotate"] < 3.1  # eased in-out: half way at the middle


def test_render_flags_and_their_errors(tmp_path):
    from .test_media import one_error_line

    still = tmp_path / "f.png"
    ok = subprocess.run(
        [sys.executable, "-m", "motionfx", "render", "zoom-in", "--blur", "shutter",
         "--shutter", "1/2", "--repeat", "2", "--frame", "20", "-o", str(still)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert ok.returncode == 0, ok.stderr
    assert cv2.imread(str(still)).shape == (128, 128, 3)  # frame 20 exists only repeated
    bad = subprocess.run(
        [sys.executable, "-m", "motionfx", "render", "zoom-in", "--shutter", "0.5",
         "-o", str(tmp_path / "o.mp4")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    one_error_line(bad, "--shutter", "write a fraction as 1/2")
    assert not (tmp_path / "o.mp4").exists()


def test_a_contact_sheet_of_a_camera_move_shows_its_views():
    from motionfx.rendering.preview import contact_sheet

    sheet = contact_sheet("dolly-in", frames=3, thumbnail=160)
    assert sheet.size == (160, 90)  # the output's 16:9, not the photo's 4:3
    tiles = [sheet.image[y : y + 90, x : x + 160] for x, y in map(sheet.tile, range(3))]
    assert np.abs(tiles[0].astype(int) - tiles[2].astype(int)).mean() > 5  # it moved


def test_motionfx_new_writes_blur_shutter(tmp_path):
    from motionfx.presets.starter import write_starter

    path = write_starter("mine", "zoom-in", tmp_path)
    assert "\nblur: shutter " in path.read_text()
    preset, paper = load_preset(path), load_preset(PRESETS_DIR / "zoom-in.yaml")
    assert preset.blur == "shutter" and paper.blur == "from-input"
    assert preset.keyframes[0].x == paper.keyframes[0].x


@pytest.mark.skipif(
    not os.environ.get("MOTIONFX_LONG_TESTS"),
    reason="300 frames: run by 'make test-camera' (CI), MOTIONFX_LONG_TESTS=1",
)
def test_an_independent_estimator_follows_the_schedule_over_300_frames(strip):
    # every frame of the fast zoom-pan against the exact view the schedule asks for, by
    # OpenCV's findTransformECC (affine): at most 1 px at the frame corners, at every frame,
    # so no drift. Measured: 0.24 px at worst.
    folder, sample, image = strip
    case = "zoom-pan fast"
    path = folder / "ecc.yaml"
    path.write_text(phys.preset_text(case, sample, OUT, "shutter"))
    preset = load_preset(path)
    frames = camera_frames(
        preset, itertools.repeat((image, None), phys.FRAMES), "green", None, render_frame
    )
    w, h = OUT
    corners = np.array([[0, 0, 1], [w - 1, 0, 1], [0, h - 1, 1], [w - 1, h - 1, 1.0]]).T
    criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 100, 1e-6)
    worst = 0.0
    count = 0
    for k, (frame, _) in enumerate(frames):
        view = phys.view_map(*phys.view_at(case, k / phys.FPS), (1200, 120), OUT)
        exact = cv2.cvtColor(phys.warp(image, view, OUT), cv2.COLOR_BGR2GRAY)
        gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY).astype(np.float32)
        _, warp = cv2.findTransformECC(
            gray, exact, np.eye(2, 3, dtype=np.float32), cv2.MOTION_AFFINE, criteria, None, 5
        )
        moved = np.vstack([warp, [0, 0, 1]]) @ corners
        worst = max(worst, float(np.abs(moved - corners)[:2].max()))
        count += 1
    assert count == phys.FRAMES
    assert worst <= 1.0, worst


def test_regions_in_image_coordinates_are_the_same_pixels(tmp_path):
    from motionfx.presets import region_mask

    def mask(region):
        preset = load_preset(_preset(tmp_path, f"region: {region}\nframes: [{{}}]\n", "r.yaml"))
        return region_mask(preset.layers[0].region, (400, 300), (400, 300))

    # the top-left 40x20 pixels: rows 0..19 of the image, y 280..299 up from the bottom row
    image, paper = mask("{rect: [0, 0, 40, 20], coords: image}"), mask("{rect: [0, 280, 40, 20]}")
    assert np.array_equal(image, paper) and image[:20, :40].all() and image.sum() == 800
    ell = mask("{ellipse: [100.5, 50.5, 10, 6], coords: image}")
    assert np.array_equal(ell, mask("{ellipse: [100, 249, 10, 6]}")) and ell[50, 100] == 1
    tri = mask("{polygon: [[10.5, 10.5], [60.5, 10.5], [10.5, 60.5]], coords: image}")
    assert tri[12, 12] == 1 and tri[58, 58] == 0
