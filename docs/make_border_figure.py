"""Build docs/border.png, the README's picture of the replicated border: ``python
docs/make_border_figure.py`` (``make figures`` runs it).

The bundled launch photograph's bottom-left 240x160 (cropped, so that no OpenCV resampling
makes the bytes CPU-dependent), then, side by side: the Green's filter and
the exact warp under a uniform flow of 10 px to the right, and the Green's filter under a
zoom-out (u1 = v2 = -0.08 about the centre). Both operators read the image beyond its edges as
the edge row or column repeated (f1 replicated, docs/operator.md section 4), so content that
flows in from an edge is that edge, drawn out into streaks along the flow.
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from motionfx import Flow1D, exact_warp, green_filter  # noqa: E402


def labelled(tile: np.ndarray, text: str) -> np.ndarray:
    band = np.full((18, tile.shape[1], 3), 255, np.uint8)
    cv2.putText(band, text, (3, 13), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
    return np.vstack([tile, band])


def main() -> None:
    photo = cv2.imread(str(ROOT / "motionfx" / "data" / "samples" / "launch.png"))
    image = np.ascontiguousarray(photo[-160:, :240])  # cropped, not resampled: same bytes anywhere
    h, w = image.shape[:2]
    right = Flow1D(10.0)
    zx = Flow1D.from_fixed_point(0.08 * (w - 1) / 2, (w - 1) / 2)
    zy = Flow1D.from_fixed_point(0.08 * (h - 1) / 2, (h - 1) / 2)
    tiles = [
        labelled(image, "input"),
        labelled(green_filter(image, x=right), "Green's, u0 = 10 px"),
        labelled(exact_warp(image, x=right), "exact warp, u0 = 10 px"),
        labelled(green_filter(image, x=zx, y=zy), "Green's, zoom-out u1 = v2 = -0.08"),
    ]
    gap = np.full((tiles[0].shape[0], 4, 3), 255, np.uint8)
    sheet = np.hstack([t for pair in zip(tiles, [gap] * len(tiles)) for t in pair][:-1])
    path = ROOT / "docs" / "border.png"
    cv2.imwrite(str(path), sheet, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    print(f"wrote {path.relative_to(ROOT)} ({sheet.shape[1]}x{sheet.shape[0]})")


if __name__ == "__main__":
    main()
