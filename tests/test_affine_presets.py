"""Presets of the general 2D affine flow (issue 22, the preset side): keyframe ``rotate``,
``shear``, ``center``, ``u2`` and ``v1``.

What is checked, against references that do not share the schedule's code: the composed map
against the three maps applied one after the other to points; tweens and scaling against
point maps written out here; zero fields against the separable preset, frame for frame and
byte for byte; the motion of the bundled ``spin`` and ``vortex`` by OpenCV's
``findTransformECC`` (EUCLIDEAN, AFFINE) on the exact-method frame and the Green's frame; a pure
shear's fixed line left exactly as it was; ``show``, ``show --json`` and ``compare`` on them.
Bad input is in ``test_bad_input.py`` (``AFFINE_BAD``). Images are small (24×16 to 184×156).
"""

from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest

from motionfx import render_frames, resolve_preset
from motionfx.cli.main import main
from motionfx.engine.affine import decompose, image_affine
from motionfx.presets import load_preset
from motionfx.presets.keyframes import Affine
from motionfx.rendering.pipeline import render_frame

SAMPLE = resolve_preset("zoom-in").sample


def write(tmp_path, frames: str, size=(24, 16), extra: str = "", name: str = "p.yaml"):
    path = tmp_path / name
    path.write_text(
        f"name: t\nsample: {SAMPLE}\nreference_size: [{size[0]}, {size[1]}]\nfps: 10\n"
        f"loop: none\n{extra}frames:\n{frames}"
    )
    return path


def mapped(frame, points: np.ndarray) -> np.ndarray:
    """Where ``frame`` moves the paper-frame points (N×2): p + b + A·p."""
    A, b = frame.affine_flow()
    return points + b + points @ A.T


def rotate_about(points, degrees, centre):
    t = math.radians(degrees)
    c, s = math.cos(t), math.sin(t)
    d = points - centre
    return centre + np.stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]], axis=1)


POINTS = np.array([[0.0, 0.0], [23.0, 0.0], [0.0, 15.0], [23.0, 15.0], [7.5, 3.25]])


# ------------------------------------------------------------------- the model and schedule


def test_zero_fields_are_the_separable_preset_exactly(tmp_path):
    plain = write(tmp_path, "  - {}\n  - {x: {u0: -2, u1: 0.05}, tween: 2}\n  - {y: {v0: 1}}\n")
    zeros = write(
        tmp_path,
        "  - {rotate: 0, shear: 0}\n  - {x: {u0: -2, u1: 0.05}, tween: 2, u2: 0, v1: 0}\n"
        "  - {y: {v0: 1}, rotate: 0, center: [3, 4]}\n",
        name="zeros.yaml",
    )
    a, b = load_preset(plain), load_preset(zeros)
    assert a.keyframes == b.keyframes and not b.is_affine
    assert all(k.affine is None for k in b.keyframes)
    for size in (None, (48, 40)):
        assert a.schedule(size) == b.schedule(size)
    small = cv2.resize(cv2.imread(str(SAMPLE)), (24, 16), interpolation=cv2.INTER_AREA)
    for method in ("green", "exact"):
        pairs = zip(render_frames(a, small, method=method), render_frames(b, small, method=method))
        assert all(fa.tobytes() == fb.tobytes() for fa, fb in pairs)


def test_the_frame_is_flow_then_shear_then_rotation_about_the_centre(tmp_path):
    path = write(
        tmp_path,
        "  - {x: {u0: 1.5, u1: 0.04}, y: {v0: -0.5, v2: -0.03}, u2: 0.02, v1: -0.01,\n"
        "     shear: 7, rotate: 12, center: [9, 5]}\n",
    )
    frame = load_preset(path).schedule()[0]
    # the three maps one after the other, written out independently
    p = POINTS
    flowed = np.stack(
        [
            p[:, 0] + 1.5 + 0.04 * p[:, 0] + 0.02 * p[:, 1],
            p[:, 1] - 0.5 - 0.01 * p[:, 0] - 0.03 * p[:, 1],
        ],
        axis=1,
    )
    centre = np.array([9.0, 5.0])
    sheared = flowed.copy()
    sheared[:, 0] += math.tan(math.radians(7.0)) * (flowed[:, 1] - centre[1])
    expected = rotate_about(sheared, 12.0, centre)
    assert np.allclose(mapped(frame, p), expected, atol=1e-12)


def test_the_default_centre_is_the_flows_fixed_point_else_the_image_centre(tmp_path):
    path = write(
        tmp_path,
        "  - {x: {u1: 0.05, x_U: 10}, rotate: 4}\n  - {rotate: 4}\n  - {y: {v0: 2}, shear: 3}\n",
    )
    centres = [k.affine.center for k in load_preset(path).keyframes]
    # x_U = 10 and, without a fixed point in y, the image's (H - 1)/2; then the image's centre
    assert centres == [(10.0, 7.5), (11.5, 7.5), (11.5, 7.5)]
    frame = load_preset(path).schedule()[0]  # the fixed point stays where it was put
    assert np.allclose(mapped(frame, np.array([[10.0, 7.5]])), [[10.0, 7.5]], atol=1e-12)


def test_tweens_are_linear_eased_and_keep_the_centre(tmp_path):
    path = write(
        tmp_path,
        "  - {tween: 3}\n  - {rotate: 8, center: [4, 6], tween: 1, ease: in}\n"
        "  - {rotate: -4, shear: 2, u2: 0.1, center: [12, 2], ease: sine}\n",
    )
    frames = load_preset(path).schedule()
    affine = [f.affine for f in frames]
    # from the input: rotate eased in (t^2), the centre the keyframe's own all the way
    assert affine[0] is None
    for j in (1, 2, 3):
        t = (j / 4) ** 2
        assert affine[j] == Affine(0.0, 0.0, 8 * t, 0.0, (4.0, 6.0))
    assert affine[4] == Affine(0.0, 0.0, 8.0, 0.0, (4.0, 6.0))
    t = 0.5 - 0.5 * math.cos(math.pi * 0.5)  # sine at the one in-between
    mid = affine[5]
    assert mid.rotate == pytest.approx(8 - 12 * t) and mid.shear == pytest.approx(2 * t)
    assert mid.u2 == pytest.approx(0.1 * t) and mid.v1 == 0.0
    assert mid.center == pytest.approx((4 + 8 * t, 6 - 4 * t))
    # a frame that neither rotates nor shears has no centre (it would not matter)
    only = write(tmp_path, "  - {u2: 0.1, tween: 1}\n  - {v1: 0.2}\n", name="cross.yaml")
    assert [f.affine.center for f in load_preset(only).schedule()] == [None, None, None]


def test_another_size_moves_the_same_content_the_same_way(tmp_path):
    path = write(
        tmp_path,
        "  - {x: {u0: 1.5, u1: 0.04}, y: {v0: -0.5, v2: -0.03}, u2: 0.02, v1: -0.01,\n"
        "     shear: 7, rotate: 12, center: [9, 5]}\n",
    )
    preset = load_preset(path)
    ref = preset.schedule()[0]
    s = 2.5  # the same aspect: the whole map commutes with p -> (p + 1/2)s - 1/2
    big = preset.schedule((60, 40))[0]
    assert np.allclose(mapped(big, (POINTS + 0.5) * s - 0.5), (mapped(ref, POINTS) + 0.5) * s - 0.5)
    # another aspect: u2, v1 (coefficients) follow the coordinates exactly; rotate and shear
    # are angles and keep them (a rigid rotation about the scaled centre)
    cross = load_preset(
        write(tmp_path, "  - {x: {u0: 1, u1: 0.1}, u2: 0.2, v1: -0.1}\n", name="c.yaml")
    )
    scales = np.array([2.0, 0.5])
    wide = cross.schedule((48, 8))[0]
    before = mapped(cross.schedule()[0], POINTS)
    assert np.allclose(mapped(wide, (POINTS + 0.5) * scales - 0.5), (before + 0.5) * scales - 0.5)
    spin = load_preset(write(tmp_path, "  - {rotate: 30, center: [9, 5]}\n", name="s.yaml"))
    centre = (np.array([9.0, 5.0]) + 0.5) * scales - 0.5
    assert np.allclose(mapped(spin.schedule((48, 8))[0], POINTS), rotate_about(POINTS, 30, centre))


# ---------------------------------------------------------------- rendering and the motion


def _ecc(template: np.ndarray, frame: np.ndarray, mode: int) -> np.ndarray:
    """OpenCV's ECC warp W with frame(W·x) ≈ template(x), image coordinates, coarse to fine
    over a 3-level pyramid."""
    levels = [
        tuple(cv2.cvtColor(i, cv2.COLOR_BGR2GRAY).astype(np.float32) for i in (template, frame))
    ]
    for _ in range(2):
        levels.append(tuple(cv2.pyrDown(i) for i in levels[-1]))
    warp = np.eye(2, 3, dtype=np.float32)
    criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 500, 1e-7)
    for level, (a, b) in enumerate(reversed(levels)):
        _, warp = cv2.findTransformECC(a, b, warp, mode, criteria, None, 5)
        if level < len(levels) - 1:
            warp[:, 2] *= 2
    return warp


#: Measured when written (load 3-10): spin 8° exact -8.0017° (+0.02 %), green -8.3534°
#: (+4.4 %); vortex 10° x 1.06 exact -10.0087° (+0.09 %) x 1.0598, green -10.6093° (+6.1 %)
#: x 1.0638. The exact warps hold the angle to 0.5 %; the Green's frames read a few percent
#: more, the excess the separable frames show too (docs/validation.md, the filter's phase lag
#: on fine texture; docs/operator.md section 6 has the 0.5°-20° table): 10 % is asserted.
ECC_CASES = {"spin": cv2.MOTION_EUCLIDEAN, "vortex": cv2.MOTION_AFFINE}


@pytest.mark.parametrize("name", sorted(ECC_CASES))
def test_a_bundled_rotation_moves_as_it_says_by_ecc(name):
    preset = resolve_preset(name)
    schedule = preset.schedule()
    k = next(f.index for f in schedule if f.keyframe == 1)
    image = cv2.imread(str(preset.sample))
    mi, _ = image_affine(image.shape, *schedule[k].affine_flow())
    angle = math.degrees(math.atan2(mi[1, 0], mi[0, 0]))  # image coordinates: y down
    scale = math.sqrt(np.linalg.det(mi))
    assert abs(angle) == pytest.approx(abs(preset.keyframes[1].affine.rotate))  # 8°, 10°
    for method, tolerance in (("exact", 0.005), ("green", 0.10)):
        frame = render_frame(image, schedule[k], method, len(schedule))
        warp = _ecc(image, frame, ECC_CASES[name])
        got = math.degrees(math.atan2(warp[1, 0], warp[0, 0]))
        assert got == pytest.approx(angle, rel=tolerance), (method, got, angle)
        assert math.sqrt(abs(np.linalg.det(warp[:, :2]))) == pytest.approx(scale, rel=0.01)
        assert not got == pytest.approx(angle * 1.2, rel=tolerance)  # a 20 % error is caught


def _row_shift(before: np.ndarray, after: np.ndarray, reach: int = 20) -> float:
    """The horizontal shift of ``after`` against ``before`` (rows of BGR), by least squares
    over whole-pixel shifts and a parabola through the best three."""
    a, b = before.astype(np.float64).mean(axis=2), after.astype(np.float64).mean(axis=2)
    w = a.shape[1]
    costs = [
        np.mean((b[:, reach + d : w - reach + d] - a[:, reach : w - reach]) ** 2)
        for d in range(-reach + 1, reach)
    ]
    i = int(np.argmin(costs))
    c0, c1, c2 = costs[i - 1], costs[i], costs[i + 1]
    return i - reach + 1 + 0.5 * (c0 - c2) / (c0 - 2 * c1 + c2)


def test_a_pure_shear_is_one_pass_and_its_fixed_line_stays_sharp():
    preset = resolve_preset("tilt")
    frame = preset.schedule()[next(f.index for f in preset.schedule() if f.keyframe == 1)]
    image = cv2.imread(str(preset.sample))
    passes = decompose(image.shape, *frame.affine_flow())
    assert [(p.kind, p.axis) for p in passes] == [("shear", 1)]  # rows slide, nothing else
    assert passes[0].origin == pytest.approx(image.shape[0] - 1)  # about the bottom row
    green = render_frame(image, frame, "green", len(preset.schedule()))
    exact = render_frame(image, frame, "exact", len(preset.schedule()))
    assert np.array_equal(green[-1], image[-1])  # the line that does not move: no blur at all
    # bands of 9 rows slide right by (127 - centre row)·tan 6°, found by a 1D least-squares
    # search independent of the filter. Measured when written (top to bottom): exact 11.83,
    # 8.77, 4.52, 1.28 px for 11.88, 8.72, 4.52, 1.37; green 9.87, 8.03, 4.56, 1.36 (the
    # search reads the blurred frame's long streaks short: -2.0 px at the top)
    for top in (10, 40, 80, 110):
        band = slice(top, top + 9)
        expected = (127 - top - 4) * math.tan(math.radians(6.0))
        assert _row_shift(image[band], exact[band]) == pytest.approx(expected, abs=0.25)
        assert _row_shift(image[band], green[band]) == pytest.approx(expected, abs=2.5)
    # the blur (green against the sharp exact warp) grows with the motion, with the height
    blur = [
        np.abs(green[b].astype(int) - exact[b]).mean() for b in (slice(40, 49), slice(110, 119))
    ]
    assert blur[0] > 2 * blur[1] > 0, blur


def test_show_and_show_json_give_the_fields_and_the_whole_map(capsys):
    assert main(["show", "vortex"]) == 0
    out = capsys.readouterr().out.splitlines()
    header = out[2].split()
    assert header[-6:] == ["u2", "v1", "rotate", "shear", "cx", "cy"]
    last = dict(zip(header, out[9].split()))  # keyframe 1, frame 6
    assert (last["rotate"], last["cx"], last["cy"]) == ("10", "92", "78")
    assert main(["show", "wheel", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    frames = doc["layers"][0]["frames"]
    assert frames[0]["affine"] is None
    key = next(f for f in frames if f["keyframe"] == 1)["affine"]
    assert (key["rotate"], key["center"]) == (-10.0, [89.0, 55.0])
    A, b = np.array(key["A"]), np.array(key["b"])
    centre = np.array(key["center"])
    assert np.allclose(A @ centre + b, 0.0, atol=1e-9)  # the centre does not move
    assert main(["show", "zoom-in", "--json"]) == 0  # a separable preset: null, no columns
    assert all(
        f["affine"] is None for f in json.loads(capsys.readouterr().out)["layers"][0]["frames"]
    )


def test_compare_marks_the_methods_that_cannot_rotate():
    from motionfx.rendering.pipeline import comparison_still

    preset = resolve_preset("spin")
    k = next(f.index for f in preset.schedule() if f.keyframe == 1)
    still = comparison_still(preset, k, methods=("green", "acha-peleg"), size=(64, 64))
    tile = still[:64, 2 * 64 + 2 * 2 :]  # the third tile, after two separators
    assert still.ndim == 3 and tile.size
    assert np.median(tile) == 127  # mid-grey: not rendered, said so in its label


def test_what_does_not_follow_a_rotation_yet_says_so(tmp_path):
    from motionfx import Flow1D, apply_method
    from motionfx.errors import MotionfxError
    from motionfx.workflows.dataset import make_dataset

    img = np.zeros((16, 24), np.float32)
    flow = (np.array([[0.0, -0.1], [0.1, 0.0]]), np.zeros(2))
    with pytest.raises(ValueError, match="oversample. applies to separable flows only"):
        apply_method("green", img, None, None, options={"oversample": 2}, affine=flow)
    for method in ("acha-peleg", "martinsen"):
        with pytest.raises(ValueError, match="separable flows .x, y. only"):
            apply_method(method, img, None, None, affine=flow)
    # freeman takes its direction from the whole flow at the image centre: a rotation about
    # the origin moves the centre (11.5, 7.5) by A·c = (-0.75, 1.15), up and to the left
    noise = np.random.default_rng(0).random((16, 24)).astype(np.float32) * 255
    own = apply_method("freeman", noise, None, None, affine=flow)
    moving = Flow1D(1.0)  # any motion: with theta given, the direction is theta
    assert np.array_equal(
        own, apply_method("freeman", noise, moving, None, options={"theta": 123.11134196037203})
    )
    assert not np.array_equal(  # not vacuous: another direction gives another frame
        own, apply_method("freeman", noise, moving, None, options={"theta": 33.0})
    )
    with pytest.raises(MotionfxError, match="spin: rotates or shears.*ground-truth flow"):
        make_dataset(["spin"], [SAMPLE], tmp_path / "data")
    assert not (tmp_path / "data").exists()
