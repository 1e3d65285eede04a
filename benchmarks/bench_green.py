"""`make bench`: the Green filter against cv2.warpAffine on the same 1920×1080 float32 BGR frame.

Everything is measured in one run, interleaved round-robin (so that a burst of load on this
shared machine hits every candidate alike), and reported as medians and ratios:

- green_filter with both axes, the zoom-in preset's first frame (Fig. 14:
  (u0, u1, x_U) = (v0, v2, y_V) = (−2, 0.031, 64) on 128×128) scaled to 1920×1080;
- cv2.warpAffine with the exact warp's own settings (INTER_LINEAR, BORDER_REPLICATE) and the
  same motion: the cost of a plain warp;
- the filter at u0 = 32 against u0 = 1 (fixed point at the centre, and uniform flow): the
  recursion has no kernel length, so its cost should not depend on the motion.
"""

from __future__ import annotations

import os
import statistics
import time

import cv2
import numpy as np

from motionfx import Flow1D, green_filter
from motionfx.warp import warp_matrix

W, H = 1920, 1080
REPEATS = int(os.environ.get("BENCH_REPEATS", "25"))


def zoom(u0: float) -> tuple[Flow1D, Flow1D]:
    sx, sy = W / 128, H / 128
    return Flow1D.from_fixed_point(u0 * sx, 64 * sx), Flow1D.from_fixed_point(u0 * sy, 64 * sy)


def main() -> None:
    frame = (np.random.default_rng(0).random((H, W, 3), dtype=np.float32) * 255).astype(np.float32)
    x, y = zoom(-2.0)
    matrix = warp_matrix(frame.shape, x, y)
    cx, cy = (W - 1) / 2, (H - 1) / 2
    candidates = {
        "warpAffine (exact warp settings)": lambda: cv2.warpAffine(
            frame, matrix, (W, H), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE),
        "green_filter, zoom-in scaled": lambda: green_filter(frame, x, y),
        "green_filter, u0 = 1, x_U centre": lambda: green_filter(
            frame, Flow1D.from_fixed_point(1.0, cx), Flow1D.from_fixed_point(1.0, cy)),
        "green_filter, u0 = 32, x_U centre": lambda: green_filter(
            frame, Flow1D.from_fixed_point(32.0, cx), Flow1D.from_fixed_point(32.0, cy)),
        "green_filter, uniform u0 = 1": lambda: green_filter(frame, Flow1D(1.0), Flow1D(1.0)),
        "green_filter, uniform u0 = 32": lambda: green_filter(frame, Flow1D(32.0), Flow1D(32.0)),
    }
    for fn in candidates.values():  # compile and warm caches
        fn()
    times: dict[str, list[float]] = {name: [] for name in candidates}
    for _ in range(REPEATS):
        for name, fn in candidates.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    med = {name: statistics.median(t) * 1e3 for name, t in times.items()}
    # The same two main candidates timed back to back, each in its own block: a warp that
    # follows itself finds warmer caches and allocator than one that follows the filter.
    blocked = {}
    for name in ("warpAffine (exact warp settings)", "green_filter, zoom-in scaled"):
        block = []
        for _ in range(REPEATS):
            t0 = time.perf_counter()
            candidates[name]()
            block.append(time.perf_counter() - t0)
        blocked[name] = statistics.median(block) * 1e3
    print(f"frame {W}x{H}x3 float32, {REPEATS} interleaved repeats, {os.cpu_count()} CPUs, "
          f"numba threads {__import__('numba').get_num_threads()}")
    for name, ms in med.items():
        print(f"  {name:<36} {ms:8.2f} ms")
    warp = med["warpAffine (exact warp settings)"]
    print(f"ratio green_filter / warpAffine            {med['green_filter, zoom-in scaled'] / warp:6.2f}"
          "   (target <= 4)")
    bw, bg = blocked["warpAffine (exact warp settings)"], blocked["green_filter, zoom-in scaled"]
    print(f"  the same timed back to back: warpAffine {bw:.2f} ms, green_filter {bg:.2f} ms, "
          f"ratio {bg / bw:.2f}")
    print(f"ratio u0 = 32 / u0 = 1, fixed point centre {med['green_filter, u0 = 32, x_U centre'] / med['green_filter, u0 = 1, x_U centre']:6.2f}"
          "   (target <= 1.2)")
    print(f"ratio u0 = 32 / u0 = 1, uniform flow       {med['green_filter, uniform u0 = 32'] / med['green_filter, uniform u0 = 1']:6.2f}"
          "   (target <= 1.2)")


if __name__ == "__main__":
    main()
