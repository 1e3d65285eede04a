"""Rebuild the bundled sample images, ``motionfx/data/samples/`` (see the README.md beside this
script for sources and licences).

    python motionfx/data/samples/make_samples.py --skimage-data /path/to/site-packages/skimage/data

The photographs are crops of scikit-image's bundled data (public domain / CC0), resized with
OpenCV's area interpolation to the paper's image sizes; the heart and the ball are drawn here
(seeded, so the output is reproducible), and so is the 4000×3000 valley of the camera-move
presets (``--landscape-only`` rebuilds it alone). Not imported by the package; scikit-image is not a
dependency: only its data folder is read.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

HERE = Path(__file__).resolve().parent
PNG = [cv2.IMWRITE_PNG_COMPRESSION, 9]
JPEG = [cv2.IMWRITE_JPEG_QUALITY, 85]
SUPERSAMPLE = 4  # drawn figures are rendered 4x larger and area-averaged: smooth edges

# file: (skimage file, crop box x0, y0, x1, y1 in the source, output (W, H))
PHOTOS = {
    "zoom.png": ("astronaut.png", (120, 5, 330, 215), (128, 128)),  # face and hair, Figs 13-14
    "eye.png": ("chelsea.png", (57, 20, 287, 215), (184, 156)),  # the cat's left eye, Fig. 16
    "coffee.png": ("coffee.png", (0, 0, 600, 400), (192, 128)),  # cup on a table, Fig. 9
    "rocket.png": ("rocket.jpg", (120, 100, 520, 367), (192, 128)),  # launch pad, Figs 10-11
    # whole photographs (or a portrait) for the region and layer presets of issue 12
    "astronaut.png": ("astronaut.png", (0, 0, 512, 512), (256, 256)),  # beating-heart
    "portrait.png": ("astronaut.png", (150, 40, 300, 190), (240, 240)),  # both-eyes, 1.6x
    "launch.png": ("rocket.jpg", (0, 0, 640, 427), (320, 213)),  # rocket-rises
}


def photo(data: Path, source: str, box, size) -> np.ndarray:
    image = cv2.imread(str(data / source), cv2.IMREAD_COLOR)  # BGR, whatever the file's order
    if image is None:
        raise SystemExit(f"cannot read {data / source}")
    x0, y0, x1, y1 = box
    return cv2.resize(image[y0:y1, x0:x1], size, interpolation=cv2.INTER_AREA)


def smooth_noise(rng, shape, scales=(2, 6, 16)) -> np.ndarray:
    """Band-limited noise in [-1, 1]: a sum of blurred white noise at a few scales."""
    total = np.zeros(shape, np.float32)
    for sigma in scales:
        layer = cv2.GaussianBlur(rng.standard_normal(shape).astype(np.float32), (0, 0), sigma)
        total += layer / (layer.std() + 1e-6)
    return np.clip(total / (2.0 * len(scales) ** 0.5), -1.0, 1.0)


def shade(height: np.ndarray, light=(-0.5, -0.6, 0.62)) -> tuple[np.ndarray, np.ndarray]:
    """Lambert and specular terms of a height field (rows down, light from the upper left)."""
    gy, gx = np.gradient(height)
    normal = np.dstack([-gx, -gy, np.ones_like(height)])
    normal /= np.linalg.norm(normal, axis=2, keepdims=True)
    light = np.asarray(light, np.float32) / np.linalg.norm(light)
    lambert = np.clip(normal @ light, 0.0, 1.0)
    half = light + np.array([0.0, 0.0, 1.0], np.float32)
    half /= np.linalg.norm(half)
    specular = np.clip(normal @ half, 0.0, 1.0) ** 40
    return lambert, specular


def heart(size=(273, 254), seed=3) -> np.ndarray:
    """A shaded, veined red heart on a black background (stand-in for the paper's Fig. 12)."""
    w, h = size[0] * SUPERSAMPLE, size[1] * SUPERSAMPLE
    rng = np.random.default_rng(seed)
    # heart curve (X² + Y² − 1)³ − X²Y³ ≤ 0 (Y up, −1 ≤ Y ≤ 1.2): ~85 % of the height
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    scale = 0.38 * h
    X = (xs - w / 2) / scale
    Y = -(ys - h / 2) / scale + 0.1
    inside = ((X**2 + Y**2 - 1) ** 3 - X**2 * Y**3 <= 0).astype(np.float32)
    # a pillow-like dome: the blurred silhouette (a distance map would crease on its ridge)
    height = cv2.GaussianBlur(inside, (0, 0), 0.09 * h) * 0.25 * h
    lambert, specular = shade(height)
    noise = smooth_noise(rng, (h, w), scales=(SUPERSAMPLE, 3 * SUPERSAMPLE, 8 * SUPERSAMPLE))
    veins = smooth_noise(rng, (h, w), scales=(6 * SUPERSAMPLE,))
    vein = np.exp(-((veins / 0.06) ** 2))  # thin dark lines along the zero set of the noise
    base = np.array([40, 35, 190], np.float32)  # BGR red
    albedo = base * (0.8 + 0.25 * noise[..., None]) * (1.0 - 0.5 * vein[..., None])
    color = albedo * (0.25 + 0.85 * lambert[..., None]) + 90.0 * specular[..., None]
    color *= inside[..., None]
    image = cv2.resize(color, size, interpolation=cv2.INTER_AREA)
    return np.clip(image + 6.0, 0, 255).astype(np.uint8)  # background near black (6)


def ball(size=(113, 101), seed=5) -> np.ndarray:
    """A shaded ball with a beach-ball pattern and grain on a black background (Fig. 15)."""
    w, h = size[0] * SUPERSAMPLE, size[1] * SUPERSAMPLE
    rng = np.random.default_rng(seed)
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    radius = 0.42 * h
    px, py = (xs - w / 2) / radius, (ys - h / 2) / radius
    r2 = px**2 + py**2
    inside = r2 <= 1.0
    pz = np.sqrt(np.clip(1.0 - r2, 0.0, 1.0))
    # tilt the sphere so that its pattern is not aligned with the image axes
    tilt = np.deg2rad(35.0)
    qy = py * np.cos(tilt) - pz * np.sin(tilt)
    qz = py * np.sin(tilt) + pz * np.cos(tilt)
    longitude = np.arctan2(px, qz)
    latitude = np.arcsin(np.clip(qy, -1.0, 1.0))
    segment = np.floor((longitude + np.pi) / (np.pi / 3)).astype(int) % 6
    palette = np.array(
        [
            [40, 40, 220],
            [240, 240, 240],
            [40, 200, 240],
            [220, 120, 30],
            [60, 190, 60],
            [240, 240, 240],
        ],
        np.float32,
    )
    albedo = palette[segment]
    albedo[np.abs(latitude) > np.deg2rad(70)] = (235, 235, 235)  # white caps
    grain = smooth_noise(rng, (h, w), scales=(SUPERSAMPLE, 3 * SUPERSAMPLE))
    albedo = albedo * (0.85 + 0.2 * grain[..., None])
    light = np.array([-0.5, -0.6, 0.62], np.float32)
    normal = np.dstack([px, py, pz])
    lambert = np.clip(normal @ (light / np.linalg.norm(light)), 0.0, 1.0)
    half = light / np.linalg.norm(light) + np.array([0, 0, 1], np.float32)
    specular = np.clip(normal @ (half / np.linalg.norm(half)), 0.0, 1.0) ** 60
    color = albedo * (0.2 + 0.85 * lambert[..., None]) + 180.0 * specular[..., None]
    color *= inside[..., None]
    image = cv2.resize(color, size, interpolation=cv2.INTER_AREA)
    return np.clip(image + 6.0, 0, 255).astype(np.uint8)


def landscape(size=(4000, 3000), seed=21) -> np.ndarray:
    """A detailed, photo-like valley drawn procedurally (for the camera-move presets): layered
    fractal ridges under a graded sky with a sun and clouds, a lake reflecting them, grass and
    rock texture down to single pixels, so that a zoom into the full 4000×3000 image shows
    detail that a 1080p downscale does not have."""
    w, h = size
    rng = np.random.default_rng(seed)
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    v = ys / h
    sky = np.dstack([255 - 90 * v, 200 - 80 * v, 130 + 60 * v]).astype(np.float32)  # BGR
    sun = np.exp(-(((xs - 0.72 * w) ** 2 + (ys - 0.22 * h) ** 2) / (0.03 * w) ** 2))
    sky += np.array([120, 200, 255], np.float32) * sun[..., None]
    clouds = smooth_noise(rng, (h // 4, w // 4), scales=(8, 24, 60))
    clouds = cv2.resize(clouds, (w, h), interpolation=cv2.INTER_CUBIC)
    cloud = np.clip((clouds - 0.15) * 3.0, 0, 1) * np.clip(1.4 - 2.5 * v, 0, 1)
    image = sky * (1 - 0.7 * cloud[..., None]) + 245 * 0.7 * cloud[..., None]

    def ridge(base, amp, rough, colour, texture_scale):
        # a 1D fractal profile (sum of octaves), the land below it textured
        profile = np.zeros(w, np.float32)
        for octave in range(9):
            n = 2 ** (octave + 2)
            knots = rng.standard_normal(n + 1).astype(np.float32)
            profile += np.interp(np.linspace(0, n, w), np.arange(n + 1), knots) * rough**octave
        top = (base - amp * profile / 2.0) * h
        land = ys >= top[None, :]
        tex = smooth_noise(rng, (h, w), scales=texture_scale)
        grain = rng.standard_normal((h, w)).astype(np.float32)
        depth = np.clip((ys - top[None, :]) / (0.25 * h), 0, 1)
        shade = (0.75 + 0.25 * tex + 0.06 * grain)[..., None] * (1 - 0.35 * depth[..., None])
        colour = np.asarray(colour, np.float32) * shade
        return land, colour

    for base, amp, rough, colour, scales in (
        (0.42, 0.12, 0.62, (150, 135, 125), (3, 12, 40)),  # far, bluish range
        (0.52, 0.10, 0.60, (80, 110, 95), (2, 8, 30)),  # wooded hills
        (0.62, 0.08, 0.58, (50, 120, 70), (1, 4, 16)),  # grass slopes
    ):
        land, colour = ridge(base, amp, rough, colour, scales)
        image = np.where(land[..., None], colour, image)
    # a lake in the foreground reflecting what is above it, with ripples
    shore = int(0.74 * h)
    mirror = image[2 * shore - h : shore][::-1].copy()
    ripples = smooth_noise(rng, (h - shore, w), scales=(1, 3))
    shift = (ripples * 6).astype(np.int32)
    cols = np.clip(np.arange(w)[None, :] + shift, 0, w - 1)
    rows = np.arange(h - shore)[:, None]
    image[shore:] = mirror[rows, cols] * np.array([0.85, 0.8, 0.7], np.float32) + 15
    # trees along the shore: dark cones with needle texture
    for _ in range(160):
        x0 = rng.uniform(0, w)
        tall = rng.uniform(0.04, 0.11) * h
        half = tall * rng.uniform(0.18, 0.26)
        y1 = shore + rng.uniform(-0.01, 0.005) * h
        y0 = int(max(0, y1 - tall))
        for y in range(y0, int(y1)):
            span = half * (y - y0) / tall
            a, b = int(max(0, x0 - span)), int(min(w, x0 + span + 1))
            if b > a:
                needles = rng.uniform(0.6, 1.0, b - a)[:, None]
                image[y, a:b] = np.array([40, 70, 35], np.float32) * needles
    return np.clip(image, 0, 255).astype(np.uint8)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--skimage-data",
        type=Path,
        help="scikit-image's data folder (site-packages/skimage/data)",
    )
    parser.add_argument(
        "--landscape-only", action="store_true", help="rebuild valley.jpg alone (no scikit-image)"
    )
    args = parser.parse_args()
    cv2.imwrite(str(HERE / "valley.jpg"), landscape(), JPEG)
    print(f"valley.jpg: 4000x3000, {(HERE / 'valley.jpg').stat().st_size} bytes")
    if args.landscape_only:
        return
    if args.skimage_data is None:
        parser.error("--skimage-data is required (or --landscape-only)")
    for name, (source, box, size) in PHOTOS.items():
        cv2.imwrite(str(HERE / name), photo(args.skimage_data, source, box, size), PNG)
    cv2.imwrite(str(HERE / "heart.png"), heart(), PNG)
    cv2.imwrite(str(HERE / "ball.png"), ball(), PNG)
    for path in sorted(HERE.glob("*.png")):
        image = cv2.imread(str(path))
        if image is None:
            raise SystemExit(f"{path}: cannot be read back")
        print(f"{path.name}: {image.shape[1]}x{image.shape[0]}, {path.stat().st_size} bytes")


if __name__ == "__main__":
    main()
