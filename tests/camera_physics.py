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


#: Camera rolls (issue 22): (zoom at the start, at the end, centre x at the start, at the end,
#: centre y at the start, at the end, rotate at the start, at the end in degrees,
#: counter-clockwise on the screen) over the 2D texture :func:`roll_source`; the zoom keeps the
#: turning frame inside the source and enlarges it (no pyramid, no prefilter to model).
#: Eased in-out over 299 frames, the fastest step (frame 150) is 2 × (r1 − r0) / 299: 0.6, 4.8
#: and 9.6 degrees per frame, a 180-degree shutter seeing half of it.
ROLL_CASES = {
    "roll slow": (1.8, 1.8, 0.5, 0.5, 0.5, 0.5, 0.0, 90.0),
    "roll typical": (1.8, 1.8, 0.5, 0.5, 0.5, 0.5, 0.0, 720.0),
    "roll fast": (1.8, 1.8, 0.5, 0.5, 0.5, 0.5, 0.0, 1440.0),
    "roll-zoom-pan fast": (1.8, 2.6, 0.45, 0.55, 0.5, 0.45, 0.0, -1440.0),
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


def noise_source(width: int = 240, height: int = 180, seed: int = 1) -> np.ndarray:
    """Isotropic texture (noise smoothed by σ = 1 px), 8-bit BGR: no direction of its own, so
    the direction a blur gives the difference to the sharp view is the blur's."""
    rng = np.random.default_rng(seed)
    return cv2.GaussianBlur(rng.integers(0, 256, (height, width, 3), np.uint8), (0, 0), 1.0)


def structure_orientation(image: np.ndarray, mask: np.ndarray) -> tuple[float, float]:
    """(orientation in degrees, y up, modulo 180; coherence 0 to 1) of the gradients of a grey
    ``image`` over ``mask``: the structure tensor's principal direction. A difference to the
    sharp view made by a blur along t varies fastest along t (its spectrum is the image's times
    (ω·t)²), so this is the blur's direction; coherence 0 is no direction (a cross or a disc)."""
    gx = cv2.Sobel(image, cv2.CV_64F, 1, 0, ksize=3)
    gy = -cv2.Sobel(image, cv2.CV_64F, 0, 1, ksize=3)  # y up
    a, b, c = (gx * gx)[mask].sum(), (gx * gy)[mask].sum(), (gy * gy)[mask].sum()
    spread = math.hypot((a - c) / 2, b)
    return 0.5 * math.degrees(math.atan2(2 * b, a - c)) % 180.0, spread / ((a + c) / 2)


def roll_source(width: int = 240, height: int = 180, seed: int = 5) -> np.ndarray:
    """A 2D texture for the rolls: smoothed noise with sharp lines at many orientations and a
    few filled discs, 8-bit BGR."""
    rng = np.random.default_rng(seed)
    img = cv2.GaussianBlur(rng.integers(0, 256, (height, width, 3), np.uint8), (0, 0), 1.2)
    for _ in range(40):
        p = rng.uniform((0, 0), (width, height)).astype(int)
        q = rng.uniform((0, 0), (width, height)).astype(int)
        colour = tuple(int(c) for c in rng.integers(0, 256, 3))
        cv2.line(img, tuple(map(int, p)), tuple(map(int, q)), colour, 2, cv2.LINE_AA)
    for _ in range(12):
        c = rng.uniform((0, 0), (width, height)).astype(int)
        colour = tuple(int(v) for v in rng.integers(0, 256, 3))
        cv2.circle(img, tuple(map(int, c)), int(rng.integers(4, 14)), colour, -1, cv2.LINE_AA)
    return img


def _path(case):
    """(z0, z1, cx0, cx1, cy0, cy1, r0, r1) of a case (cy 0.5 when a case gives only x, no
    rotation when it gives none)."""
    values = tuple(CASES[case] if case in CASES else ROLL_CASES[case])
    if len(values) == 4:
        values = values + (0.5, 0.5)
    return values if len(values) == 8 else values + (0.0, 0.0)


def preset_text(
    case: str, sample: Path, out: tuple[int, int], blur: str, shutter="180", reference=(1200, 120)
) -> str:
    z0, z1, c0, c1, y0, y1, r0, r1 = _path(case)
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
  - camera: {{zoom: {z0}, center: [{c0}, {y0}], rotate: {r0}}}
  - camera: {{zoom: {z1}, center: [{c1}, {y1}], rotate: {r1}}}
    at: {FRAMES / FPS:g}s
    ease: in-out
"""


def view_at(case: str, t: float) -> tuple[float, float, float]:
    """(zoom, cx, cy) at time t in seconds (the last keyframe on frame FRAMES − 1)."""
    z0, z1, c0, c1, y0, y1, _, _ = _path(case)
    u = in_out(min(max(t / ((FRAMES - 1) / FPS), 0.0), 1.0))
    return z0 * (z1 / z0) ** u, c0 + u * (c1 - c0), y0 + u * (y1 - y0)


def roll_at(case: str, t: float) -> float:
    """The angle (degrees, counter-clockwise on the screen) at time t."""
    *_, r0, r1 = _path(case)
    return r0 + in_out(min(max(t / ((FRAMES - 1) / FPS), 0.0), 1.0)) * (r1 - r0)


def view_map(zoom, cx, cy, src_size, out_size, rotate: float = 0.0) -> np.ndarray:
    """2×3: source pixel centre to output pixel centre, fit cover; the picture turned by
    ``rotate`` degrees counter-clockwise on the screen about the output's centre: a source
    point at offset d from the view's centre lands at the output's centre plus
    s·(d_x cos φ + d_y sin φ, −d_x sin φ + d_y cos φ) (y down)."""
    (ws, hs), (w, h) = src_size, out_size
    s = max(w / ws, h / hs) * zoom
    if rotate == 0.0:
        return np.array(
            [[s, 0, w / 2 - 0.5 + s * (0.5 - cx * ws)], [0, s, h / 2 - 0.5 + s * (0.5 - cy * hs)]]
        )
    phi = math.radians(rotate)
    c, n = s * math.cos(phi), s * math.sin(phi)
    dx, dy = 0.5 - cx * ws, 0.5 - cy * hs  # from the view's centre, at the source's origin
    return np.array([[c, n, w / 2 - 0.5 + c * dx + n * dy], [-n, c, h / 2 - 0.5 - n * dx + c * dy]])


def view_map_at(case: str, t: float, src_size, out_size) -> np.ndarray:
    """:func:`view_map` of a case at time t (its roll included)."""
    return view_map(*view_at(case, t), src_size, out_size, roll_at(case, t))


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
        acc += warp(src, view_map_at(case, t, size, out_size), out_size)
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
