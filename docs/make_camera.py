"""Build docs/camera.md's table and picture: ``python docs/make_camera.py`` (``make camera-docs``).

The table: for the nine moves of ``tests/camera_physics.py`` (pans, zooms and zoom-pans at slow,
typical and fast speeds, 300 frames at 30 fps, eased in and out), PSNR and SSIM of
``blur: shutter`` and of ``blur: from-input`` against the time integral (the mean of 64 exact
views across the open shutter, written without motionfx's camera code) at frames 10, 150 and
299, at 320×240. The picture: frame 150 of a Ken Burns move over the bundled valley (1.1× to
1.6× and across, as the ``ken-burns`` preset) at 480×270, as from-input, as shutter and as the
time integral, side by side with a 2× crop below each; the photo is reduced to 520×390 first,
so that the views only enlarge and the reference (plain bilinear warps) needs no anti-aliasing.

The rolls (issue 22): the four ``ROLL_CASES`` over the 2D texture at twice the tests' size
(480×360, so the views at 320×240 enlarge), PSNR and SSIM of shutter, of the sharp exact view
and of from-input against the time integral at frames 10, 150 and 299; and the direction and
size of the blur of ``roll fast`` at frame 150 on an isotropic texture, in 8 sectors and 4 rings
around the centre (``tests/camera_physics.structure_orientation``).
"""

from __future__ import annotations

import itertools
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from motionfx.presets import load_preset  # noqa: E402
from motionfx.rendering.camera import camera_frames  # noqa: E402
from motionfx.rendering.pipeline import render_frame  # noqa: E402
from tests import camera_physics as phys  # noqa: E402

OUT = (320, 240)
BEGIN, END = "<!-- table: docs/make_camera.py -->", "<!-- end of table -->"
ROLLS = "<!-- rolls: docs/make_camera.py -->", "<!-- end of rolls -->"
BLUR = "<!-- roll blur: docs/make_camera.py -->", "<!-- end of roll blur -->"
PICTURE = (480, 270)
KEN_BURNS = (1.1, 1.6, 1900 / 4000, 2400 / 4000, 1600 / 3000, 1250 / 3000)
FRAMES = (10, 150, 299)


def frame(folder, sample, image, case, blur, k, out=OUT):
    path = folder / "p.yaml"
    size = (image.shape[1], image.shape[0])
    path.write_text(phys.preset_text(case, sample, out, blur, reference=size))
    preset = load_preset(path)
    views = camera_frames(
        preset, itertools.repeat((image, None), phys.FRAMES), "green", None, render_frame, k
    )
    return next(views)[0]


def _replace(text: str, marks: tuple[str, str], body: str) -> str:
    start, end = text.index(marks[0]) + len(marks[0]), text.index(marks[1])
    return text[:start] + "\n" + body + text[end:]


def roll_tables(folder: Path) -> tuple[str, str]:
    """The rolls' table and the blur-direction table (module docstring)."""
    image = phys.roll_source(480, 360)
    sample = folder / "roll.png"
    cv2.imwrite(str(sample), image)
    size = (image.shape[1], image.shape[0])
    rows = []
    for case in phys.ROLL_CASES:
        cells = [case]
        for k in FRAMES:
            ref = phys.reference(image, case, k, OUT)
            sh = frame(folder, sample, image, case, "shutter", k)
            sharp = np.round(phys.warp(image, phys.view_map_at(case, k / phys.FPS, size, OUT), OUT))
            try:
                fi = frame(folder, sample, image, case, "from-input", k)
                paper = f"{phys.psnr(fi, ref):.1f}"
            except Exception:  # turned more than a quarter turn from frame 0
                paper = "—"
            cells.append(
                f"{phys.psnr(sh, ref):.1f} / {phys.psnr(sharp, ref):.1f} / {paper} dB, "
                f"{phys.ssim(sh, ref):.3f} / {phys.ssim(sharp, ref):.3f}"
            )
        rows.append("| " + " | ".join(cells) + " |")
        print(rows[-1], flush=True)
    header = (
        "| roll | frame 10: PSNR shutter / sharp view / from-input, SSIM shutter / sharp view "
        "| frame 150 | frame 299 |\n|---|---|---|---|\n"
    )
    rolls = header + "\n".join(rows) + "\n"

    noise = phys.noise_source(480, 360)
    sample = folder / "noise.png"
    cv2.imwrite(str(sample), noise)
    case, k = "roll fast", 150
    grey = lambda a: cv2.cvtColor(np.asarray(a, np.float32), cv2.COLOR_BGR2GRAY).astype(float)  # noqa: E731
    sharp = grey(phys.warp(noise, phys.view_map_at(case, k / phys.FPS, (480, 360), OUT), OUT))
    ours = grey(frame(folder, sample, noise, case, "shutter", k)) - sharp
    ref = grey(phys.reference(noise, case, k, OUT)) - sharp
    w, h = OUT
    yy, xx = np.mgrid[0:h, 0:w]
    dx, dy = xx - (w - 1) / 2, (h - 1) / 2 - yy
    radius, angle = np.hypot(dx, dy), np.degrees(np.arctan2(dy, dx)) % 360

    def off(theta, tangent):
        return abs((theta - tangent + 90.0) % 180.0 - 90.0)

    lines = [
        "| sector (degrees, y up) | time integral: off the tangent, coherence "
        "| shutter: off the tangent, coherence |",
        "|---|---|---|",
    ]
    for a0 in range(0, 360, 45):
        mask = (radius >= 50) & (radius < 116) & (((angle - a0 + 22.5) % 360) < 45)
        tangent = (a0 + 90) % 180
        tr, cr = phys.structure_orientation(ref, mask)
        to, co = phys.structure_orientation(ours, mask)
        lines.append(
            f"| {a0} | {off(tr, tangent):.1f}°, {cr:.2f} | {off(to, tangent):.1f}°, {co:.2f} |"
        )
    rings = ((10, 40), (40, 70), (70, 100), (100, 120))
    cells = []
    for lo, hi in rings:
        m = (radius >= lo) & (radius < hi)
        rms = lambda a, m=m: float(np.sqrt((a[m] ** 2).mean()))  # noqa: E731
        cells.append(f"{lo}–{hi} px: {rms(ref):.2f} / {rms(ours):.2f} / {rms(ours - ref):.2f}")
    lines.append("")
    lines.append(
        "RMS (grey levels) of integral − sharp / shutter − sharp / shutter − integral by radius: "
        + "; ".join(cells)
        + "."
    )
    print("\n".join(lines), flush=True)
    return rolls, "\n".join(lines) + "\n"


def main() -> None:
    image = phys.source(2400, 240)  # the strip at twice the tests' size, for 320x240 frames
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        sample = folder / "strip.png"
        cv2.imwrite(str(sample), image)
        for case in phys.CASES:
            cells = [case]
            for k in FRAMES:
                ref = phys.reference(image, case, k, OUT)
                sh = frame(folder, sample, image, case, "shutter", k)
                fi = frame(folder, sample, image, case, "from-input", k)
                cells.append(
                    f"{phys.psnr(sh, ref):.1f} / {phys.psnr(fi, ref):.1f} dB, "
                    f"{phys.ssim(sh, ref):.3f} / {phys.ssim(fi, ref):.3f}"
                )
            rows.append("| " + " | ".join(cells) + " |")
            print(rows[-1], flush=True)
        phys.CASES["ken-burns"] = KEN_BURNS
        photo = cv2.imread(str(ROOT / "motionfx" / "data" / "samples" / "valley.jpg"))
        photo = cv2.resize(
            photo, (520, 390), interpolation=cv2.INTER_AREA
        )  # scale >= 1: no prefilter
        sample = folder / "valley.png"
        cv2.imwrite(str(sample), photo)
        rolls, blur = roll_tables(folder)
        case, k = "ken-burns", 150
        tiles = [
            frame(folder, sample, photo, case, "from-input", k, PICTURE),
            frame(folder, sample, photo, case, "shutter", k, PICTURE),
            np.clip(np.rint(phys.reference(photo, case, k, PICTURE)), 0, 255).astype(np.uint8),
        ]
        scores = [(phys.psnr(t, tiles[2]), phys.ssim(t, tiles[2])) for t in tiles[:2]]
        print(f"picture: from-input {scores[0]}, shutter {scores[1]}")
    labels = ["from-input (the paper's)", "shutter 180 deg", "time integral (64 views)"]
    w, h = PICTURE
    sheet = np.full((2 * h + 40, 3 * w + 40, 3), 24, np.uint8)
    for i, (tile, label) in enumerate(zip(tiles, labels)):
        x = 10 + i * (w + 10)
        sheet[30 : 30 + h, x : x + w] = tile
        crop = cv2.resize(tile[h // 4 : h // 4 + h // 2, w // 4 : w // 4 + w // 2], (w, h),
                          interpolation=cv2.INTER_NEAREST)  # fmt: skip
        sheet[30 + h + 5 : 30 + 2 * h + 5, x : x + w] = crop[: h - 0]
        cv2.putText(sheet, label, (x, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (235, 235, 235), 1,
                    cv2.LINE_AA)  # fmt: skip
    cv2.imwrite(str(ROOT / "docs" / "camera.png"), sheet, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    header = (
        "| move | frame 10: PSNR shutter / from-input, SSIM shutter / from-input "
        "| frame 150 | frame 299 |\n|---|---|---|---|\n"
    )
    page = ROOT / "docs" / "camera.md"
    text = page.read_text()
    text = _replace(text, (BEGIN, END), header + "\n".join(rows) + "\n")
    text = _replace(text, ROLLS, rolls)
    page.write_text(_replace(text, BLUR, blur))
    print(f"wrote the table into {page}, and docs/camera.png")


if __name__ == "__main__":
    main()
