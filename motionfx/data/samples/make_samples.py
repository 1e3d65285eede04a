"""Rebuild the bundled sample images, ``motionfx/data/samples/`` (see the README.md beside this
script for sources and licences).

    python motionfx/data/samples/make_samples.py --skimage-data /path/to/site-packages/skimage/data

The photographs are crops of scikit-image's bundled data (public domain / CC0), resized with
OpenCV's area interpolation to the paper's image sizes; the heart and the ball are drawn here
(seeded, so the output is reproducible). Not imported by the package; scikit-image is not a
dependency: only its data folder is read.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

HERE = Path(__file__).resolve().parent
PNG = [cv2.IMWRITE_PNG_COMPRESSION, 9]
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--skimage-data",
        type=Path,
        required=True,
        help="scikit-image's data folder (site-packages/skimage/data)",
    )
    args = parser.parse_args()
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
