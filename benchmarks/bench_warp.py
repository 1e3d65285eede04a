"""`make bench`: the exact warp (a compiled float64 loop, issue 26) against cv2.warpAffine.

The exact warp was ``cv2.warpAffine``; it became a compiled float64 loop so that its output is
the same on every x86-64 CPU (OpenCV's 8-bit fixed-point code rounds differently on its
vectorised and scalar paths). This measures what that costs: both warps on the same frames
and flow, interleaved round-robin in one run, one thread each (``cv2.setNumThreads(1)``,
``motionfx.threads.set_threads(1)``) and then the default thread count, medians and the
ratio. The machine is shared: the load average is printed beside the figures.
"""

from __future__ import annotations

import os
import statistics
import time

import cv2
import numpy as np

from motionfx import Flow1D, exact_warp
from motionfx.engine import threads
from motionfx.engine.warp import warp_matrix

REPEATS = int(os.environ.get("BENCH_REPEATS", "15"))


def opencv_warp(image: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    height, width = image.shape[:2]
    flags = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
    return cv2.warpAffine(
        image, matrix, (width, height), flags=flags, borderMode=cv2.BORDER_REPLICATE
    )


def main() -> None:
    rng = np.random.default_rng(0)
    width, height = 1920, 1080
    x = Flow1D.from_fixed_point(-2 * width / 128, 64 * width / 128)
    y = Flow1D.from_fixed_point(-2 * height / 128, 64 * height / 128)
    print(f"exact warp, 1920x1080 BGR, load average {os.getloadavg()[0]:.1f} at the start")
    for dtype in (np.uint8, np.float32):
        top = 255 if dtype == np.uint8 else 1.0
        image = (rng.random((height, width, 3)) * top).astype(dtype)
        matrix = warp_matrix(image.shape, x, y)
        for count in (1, 0):
            threads.set_threads(count)  # also OpenCV's
            exact_warp(image, x, y)  # load the kernel
            ours, theirs = [], []
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                exact_warp(image, x, y)
                t1 = time.perf_counter()
                opencv_warp(image, matrix)
                t2 = time.perf_counter()
                ours.append(t1 - t0)
                theirs.append(t2 - t1)
            a, b = statistics.median(ours), statistics.median(theirs)
            label = "1 thread " if count == 1 else f"{threads.get_threads()} threads"
            print(
                f"  {np.dtype(dtype).name:8s} {label}: exact_warp {1e3 * a:6.1f} ms "
                f"(range {1e3 * min(ours):.1f}-{1e3 * max(ours):.1f}), cv2.warpAffine "
                f"{1e3 * b:6.1f} ms (range {1e3 * min(theirs):.1f}-{1e3 * max(theirs):.1f}), "
                f"ratio {a / b:.1f}"
            )
    threads.set_threads(0)
    print(f"load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
