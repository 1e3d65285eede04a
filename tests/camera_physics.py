"""The physics the camera-move tests check against, written without motionfx's camera code.

A camera move is a path of views (zoom z(t), centre c(t)) over a source; the image a camera
records for frame k is the time integral of the exact views while its shutter is open, here
the average of ``n`` bilinear warps (``cv2.warpAffine``) at the midpoints of n equal parts of
the interval t_k ± shutter/(2·fps) (the exposure centred on the frame's time, as motionfx's
model has it). The path is the one a preset's two camera keyframes describe: zoom
geometric and centre linear in the eased time. ``docs/make_camera.py`` builds the table of
``docs/camera.md`` from the same functions at more frames.
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

FPS = 30.0
FRAMES = 300
#: (name, zoom at the start, zoom at the end, centre x at the start, at the end) in fractions
#: of the source strip; three speeds each.
CASES = {
    "pan slow": (1.0, 1.0, 0.40, 0.50),
    "pan typical": (1.0, 1.0, 0.30, 0.70),
    "pan fast": (1.0, 1.0, 0.0667, 0.9333),
    "zoom slow": (1.0, 1.25, 0.5, 0.5),
    "zoom typical": (1.0, 1.6, 0.5, 0.5),
    "zoom fast": (1.0, 2.5, 0.5, 0.5),
    "zoom-pan slow": (1.0, 1.25, 0.45, 0.55),
    "zoom-pan typical": (1.0, 1.6, 0.35, 0.65),
    "zoom-pan fast": (1.0, 2.5, 0.15, 0.85),
}


def in_out(t: float) -> float:
    return 2 * t * t if t < 0.5 else 1 - 2 * (1 - t) ** 2


def source(width: int = 1200, height: int = 120, seed: int = 3) -> np.ndarray:
    """A detailed strip: smoothed noise with sharp-edged bars, 8-bit BGR."""
    rng = np.random.default_rng(seed)
    img = cv2.GaussianBlur(rng.integers(0, 256, (height, width, 3), np.uint8), (0, 0), 1.2)
    for x in range(0, width, 37):
        img[:, x : x + 6] = (30, 200, 90) if (x // 37) % 2 else (220, 40, 40)
    return img


def _path(case):
    """(z0, z1, cx0, cx1, cy0, cy1) of a case (cy 0.5 when a case gives only x)."""
    values = tuple(CASES[case])
    return values if len(values) == 6 else values + (0.5, 0.5)


def preset_text(
    case: str, sample: Path, out: tuple[int, int], blur: str, shutter="180", reference=(1200, 120)
) -> str:
    z0, z1, c0, c1, y0, y1 = _path(case)
    return f"""
name: physics
sample: {sample}
reference_size: [{reference[0]}, {reference[1]}]
fps: {FPS:g}
loop: none
blur: {blur}
shutter: {shutter}
duration: {FRAMES / FPS:g}s
output_size: [{out[0]}, {out[1]}]
frames:
  - camera: {{zoom: {z0}, center: [{c0}, {y0}]}}
  - camera: {{zoom: {z1}, center: [{c1}, {y1}]}}
    at: {FRAMES / FPS:g}s
    ease: in-out
"""


def view_at(case: str, t: float) -> tuple[float, float, float]:
    """(zoom, cx, cy) at time t in seconds (the last keyframe on frame FRAMES − 1)."""
    z0, z1, c0, c1, y0, y1 = _path(case)
    u = in_out(min(max(t / ((FRAMES - 1) / FPS), 0.0), 1.0))
    return z0 * (z1 / z0) ** u, c0 + u * (c1 - c0), y0 + u * (y1 - y0)


def view_map(zoom, cx, cy, src_size, out_size) -> np.ndarray:
    """2×3: source pixel centre to output pixel centre, fit cover."""
    (ws, hs), (w, h) = src_size, out_size
    s = max(w / ws, h / hs) * zoom
    return np.array(
        [[s, 0, w / 2 - 0.5 + s * (0.5 - cx * ws)], [0, s, h / 2 - 0.5 + s * (0.5 - cy * hs)]]
    )


def warp(src: np.ndarray, matrix: np.ndarray, out_size) -> np.ndarray:
    return cv2.warpAffine(
        src.astype(np.float32),
        matrix,
        out_size,
        flags=cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_REPLICATE,
    )


def reference(src, case, k, out_size, shutter=0.5, n=64) -> np.ndarray:
    """The time integral of frame k: the mean of n exact views across its open shutter."""
    size = (src.shape[1], src.shape[0])
    acc = np.zeros((out_size[1], out_size[0], 3), np.float64)
    for j in range(n):
        t = (k + shutter * ((j + 0.5) / n - 0.5)) / FPS
        acc += warp(src, view_map(*view_at(case, t), size, out_size), out_size)
    return acc / n


def psnr(a, b) -> float:
    mse = float(np.mean((np.asarray(a, float) - np.asarray(b, float)) ** 2))
    return math.inf if mse == 0 else 10 * math.log10(255.0**2 / mse)


def ssim(a, b) -> float:
    """Mean SSIM (Wang et al. 2004: Gaussian window σ = 1.5, K1 = 0.01, K2 = 0.03, L = 255),
    over the channels."""
    c1, c2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)

    def blur(x):
        return cv2.GaussianBlur(x, (11, 11), 1.5)

    mu_a, mu_b = blur(a), blur(b)
    var_a = blur(a * a) - mu_a**2
    var_b = blur(b * b) - mu_b**2
    cov = blur(a * b) - mu_a * mu_b
    num = (2 * mu_a * mu_b + c1) * (2 * cov + c2)
    den = (mu_a**2 + mu_b**2 + c1) * (var_a + var_b + c2)
    return float(np.mean(num / den))
