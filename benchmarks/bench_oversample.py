"""`make bench`: the cost of the green method's ``oversample`` option (issue 26, item 5).

The plain Green's filter and ``green_filter_oversampled`` with 2 and 4 samples per pixel on the
same 640×480 BGR frames under the zoom-out preset's flows (scaled to the frame), interleaved
round-robin in one run, medians and ratios to the plain filter. The machine is shared: the
load average is printed beside the figures.
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

from motionfx import Flow1D, green_filter
from motionfx.engine.oversample import green_filter_oversampled

REPEATS = int(os.environ.get("BENCH_REPEATS", "9"))


def main() -> None:
    rng = np.random.default_rng(0)
    width, height = 640, 480
    x = Flow1D.from_fixed_point(3 * width / 128, (64 + 0.5) * width / 128 - 0.5)
    y = Flow1D.from_fixed_point(3 * height / 128, (64 + 0.5) * height / 128 - 0.5)
    print(f"green oversample, {width}x{height} BGR, load average {os.getloadavg()[0]:.1f}")
    for dtype in (np.uint8, np.float32):
        top = 255 if dtype == np.uint8 else 1.0
        image = (rng.random((height, width, 3)) * top).astype(dtype)
        runs = {
            "plain": lambda im=image: green_filter(im, x, y),
            "oversample 2": lambda im=image: green_filter_oversampled(im, x, y, 2),
            "oversample 4": lambda im=image: green_filter_oversampled(im, x, y, 4),
        }
        for run in runs.values():
            run()  # load the kernels
        times: dict[str, list[float]] = {name: [] for name in runs}
        for _ in range(REPEATS):
            for name, run in runs.items():
                t0 = time.perf_counter()
                run()
                times[name].append(time.perf_counter() - t0)
        base = statistics.median(times["plain"])
        for name, values in times.items():
            med = statistics.median(values)
            print(
                f"  {np.dtype(dtype).name:8} {name:13} median {1e3 * med:7.1f} ms "
                f"(range {1e3 * min(values):.1f}-{1e3 * max(values):.1f}), {med / base:5.2f}x plain"
            )
    print(f"load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
