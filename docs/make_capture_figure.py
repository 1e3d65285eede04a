"""The README's picture of motion capture (issue 25): writes docs/capture.png.

A clip is made here from a known camera path (a slow push-in with a handheld wobble, on the
coffee sample, H.264 at CRF 23), captured with ``motionfx.capture``, its path plotted (raw and
``smooth=0.25``) against the path that made the clip, and the captured preset rendered on
another photo (the portrait sample) with the exact warp and with the paper's filter. Run with
``make capture-figure`` (needs the ``docs`` extra, matplotlib).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import cv2  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from motionfx import apply_method, capture, open_writer  # noqa: E402
from motionfx.presets import PRESETS_DIR  # noqa: E402

DOCS = Path(__file__).resolve().parent
SAMPLES = PRESETS_DIR.parent / "samples"
W, H, FPS, FRAMES = 192, 144, 24, 48
SHOWN = (0, 16, 32, 47)


def path(k: int) -> np.ndarray:
    """Still -> frame k: a push-in to 1.14x about the centre, with a wobble of 2-3 px."""
    s = 1 + 0.003 * k
    tx = (1 - s) * (W - 1) / 2 + 2.5 * np.sin(k / 2.3) + 0.3 * k
    ty = (1 - s) * (H - 1) / 2 + 2.0 * np.sin(k / 1.7 + 1)
    return np.array([[s, 0, tx], [0, s, ty], [0, 0, 1.0]])


def main() -> int:
    scene = cv2.resize(cv2.imread(str(SAMPLES / "coffee.png")), (3 * W, 3 * H))
    rng = np.random.default_rng(0)
    frames = []
    for k in range(FRAMES):
        inv = np.linalg.inv(path(k))[:2].copy()
        inv[:, 2] += (W, H)  # the view is the middle of the scene
        image = cv2.warpAffine(
            scene,
            inv,
            (W, H),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,
        )
        frames.append(np.clip(image + rng.normal(0, 2, image.shape), 0, 255).astype(np.uint8))
    with tempfile.TemporaryDirectory() as folder:
        clip = Path(folder) / "handheld.mp4"
        with open_writer(clip, fps=FPS, quality=23) as writer:
            for image in frames:
                writer.write(image)
        raw = capture(clip, model="zoom")
        smooth = capture(clip, model="zoom", smooth=0.25)
    photo = cv2.imread(str(SAMPLES / "portrait.png"))  # 240x240: the flows scale to it
    size = (photo.shape[1], photo.shape[0])
    sx, sy = size[0] / W, size[1] / H
    moved: dict[str, list[np.ndarray]] = {"exact": [], "green": []}
    for k in SHOWN:
        x, y = raw.flows()[k]
        x = type(x)(x.u0 * sx, x.u1)  # as Preset.schedule(size) scales a preset
        y = type(y)(y.u0 * sy, y.u1)
        for method, images in moved.items():
            images.append(apply_method(method, photo, x, y, k, FRAMES))

    t = np.arange(FRAMES) / FPS
    # the capture is relative to the still, the clip's frame 0: so is the reference
    truth = np.array([path(k) @ np.linalg.inv(path(0)) for k in range(FRAMES)])
    fig = plt.figure(figsize=(9.6, 8.6))
    grid = fig.add_gridspec(4, 4, height_ratios=[1, 1.15, 1.3, 1.3])
    for i, k in enumerate(SHOWN):
        ax = fig.add_subplot(grid[0, i])
        ax.imshow(frames[k][..., ::-1])
        ax.set_title(f"clip, frame {k}", fontsize=9)
        ax.axis("off")
    panels = [
        ("the still's centre, x (px)", lambda m: m[:, 0, 0] * (W - 1) / 2 + m[:, 0, 2]),
        ("the still's centre, row (px)", lambda m: m[:, 1, 1] * (H - 1) / 2 + m[:, 1, 2]),
        ("zoom (1 + u1)", lambda m: m[:, 0, 0]),
    ]
    for i, (title, value) in enumerate(panels):
        ax = fig.add_subplot(grid[1, i])
        ax.plot(t, value(truth), color="0.6", lw=3, label="path that made the clip")
        ax.plot(t, value(raw.matrices), color="C0", lw=1.2, label="captured")
        ax.plot(t, value(smooth.matrices), color="C3", lw=1.2, label="captured, smooth 0.25 s")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("s", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.axes[-1].legend(fontsize=7, loc="upper left")
    ax = fig.add_subplot(grid[1, 3])
    corners = np.array([[0, 0, 1], [W - 1, 0, 1], [0, H - 1, 1], [W - 1, H - 1, 1.0]]).T
    drift = [np.abs((e @ corners - m @ corners)[:2]).max() for e, m in zip(raw.matrices, truth)]
    ax.plot(t, drift, color="C0")
    ax.set_title("error at the corners (px)", fontsize=9)
    ax.set_xlabel("s", fontsize=8)
    ax.tick_params(labelsize=7)
    names = {"exact": "exact warp", "green": "Green's filter"}
    for row, (method, images) in enumerate(moved.items()):
        for i, (k, image) in enumerate(zip(SHOWN, images)):
            ax = fig.add_subplot(grid[2 + row, i])
            ax.imshow(image[..., ::-1])
            ax.set_title(f"photo, frame {k}, {names[method]}", fontsize=9)
            ax.axis("off")
    fig.tight_layout()
    out = DOCS / "capture.png"
    fig.savefig(out, metadata={"Software": None})
    print(f"{out.name}: worst corner error {max(drift):.2f} px over {FRAMES} frames")
    return 0


if __name__ == "__main__":
    sys.exit(main())
