"""`make bench`: the 2D affine filter (issue 22) against the separable filter, in one run.

Candidates are interleaved round-robin (so that a burst of load on this shared machine hits
them alike) and reported as medians with their interquartile range, and as ratios of medians
measured in the same run. Frames are random BGR float32 at 1920×1080. Targets printed beside
the ratios:

(a) the 2D affine filter (a rotation by 5° about the centre: three shear passes; a vortex,
    rotation and zoom: five passes) / the separable filter (a zoom, two passes), ≤ 3;
(b) a pass with per-line flows (every line its own u0, u1 = 0) / the same pass with one
    constant flow, along x (rows) and along y (columns), ≤ 1.2;
(c) the rotation's cost flat in the angle: the slowest of 1°, 5°, 20°, 45°, 89° over the
    fastest, ≤ 1.2;
(d) (issue 28) the horizontal pass / the vertical pass, one constant flow, ≤ 1.3, in float32
    and in uint8 (each pass reading and writing that type); and the separable zoom / twice its
    own vertical pass, in float32 and in uint8, ≤ 1.3. The uint8 horizontal pass runs by
    bands that OpenCV transposes; beside it, the same pass through the gathered kernel that
    float input keeps (``_sweep_outer``, what uint8 took before), bit-identical, as the
    ratio bands / gathered.
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

from motionfx import Flow1D, green_filter, green_filter_1d
from motionfx.engine import green
from motionfx.engine.affine import affine_green_filter, rotation_flow

REPEATS = int(os.environ.get("BENCH_REPEATS", "9"))
W, H = 1920, 1080


def gathered(fn):
    """``fn()`` with integer input sent through the gathered kernel, as before the bands."""
    bands = green._BAND_INPUTS
    green._BAND_INPUTS = ()
    try:
        return fn()
    finally:
        green._BAND_INPUTS = bands


def candidates() -> dict:
    f = (np.random.default_rng(0).random((H, W, 3), dtype=np.float32) * 255).astype(np.float32)
    centre = ((W - 1) / 2, (H - 1) / 2)
    zx = Flow1D.from_fixed_point(-2.0 * W / 128, centre[0])
    zy = Flow1D.from_fixed_point(-2.0 * H / 128, centre[1])
    rows_u0 = np.linspace(-8.0, 8.0, H)
    cols_u0 = np.linspace(-8.0, 8.0, W)
    u8 = np.rint(f).astype(np.uint8)
    out = {
        "separable zoom": lambda: green_filter(f, zx, zy),
        "zoom, y pass alone": lambda: green_filter(f, None, zy),
        "separable zoom u8": lambda: green_filter(u8, zx, zy),
        "zoom u8, y pass alone": lambda: green_filter(u8, None, zy),
        "vortex (5 passes)": lambda: affine_green_filter(f, *rotation_flow(5.0, centre, 1.03)),
        "x pass, constant": lambda: green_filter_1d(f, Flow1D(4.0), axis=1),
        "x pass, per-line": lambda: green_filter_1d(f, (rows_u0, 0.0), axis=1),
        "y pass, constant": lambda: green_filter_1d(f, Flow1D(4.0), axis=0),
        "y pass, per-line": lambda: green_filter_1d(f, (cols_u0, 0.0), axis=0),
        "x pass u8, constant": lambda: green_filter(u8, Flow1D(4.0), None),
        "x pass u8, gathered": lambda: gathered(lambda: green_filter(u8, Flow1D(4.0), None)),
        "y pass u8, constant": lambda: green_filter(u8, None, Flow1D(4.0)),
    }
    for angle in (1.0, 5.0, 20.0, 45.0, 89.0):
        out[f"rotate {angle:g}°"] = lambda a=angle: affine_green_filter(
            f, *rotation_flow(a, centre)
        )
    return out


def main() -> None:
    cands = candidates()
    for fn in cands.values():  # compile and warm the caches
        fn()
    times: dict[str, list[float]] = {k: [] for k in cands}
    load0 = os.getloadavg()
    for _ in range(REPEATS):
        for name, fn in cands.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    load1 = os.getloadavg()
    med = {k: statistics.median(v) for k, v in times.items()}
    print(
        f"1920×1080 BGR float32, {REPEATS} interleaved repeats; load average (1 min) "
        f"{load0[0]:.1f} before, {load1[0]:.1f} after (2 cores shared)"
    )
    for name, v in times.items():
        q = statistics.quantiles(v, n=4) if len(v) > 1 else [v[0]] * 3
        print(
            f"  {name:22s} median {1e3 * med[name]:8.1f} ms"
            f"  (IQR {1e3 * q[0]:.1f}–{1e3 * q[2]:.1f})"
        )
    sep = med["separable zoom"]
    print(f"(a) rotate 5° / separable        {med['rotate 5°'] / sep:5.2f}  (target ≤ 3)")
    print(f"(a) vortex / separable           {med['vortex (5 passes)'] / sep:5.2f}  (target ≤ 3)")
    for axis in ("x", "y"):
        ratio = med[f"{axis} pass, per-line"] / med[f"{axis} pass, constant"]
        print(f"(b) {axis} pass per-line / constant  {ratio:5.2f}  (target ≤ 1.2)")
    angles = [med[k] for k in med if k.startswith("rotate")]
    print(f"(c) rotation slowest / fastest   {max(angles) / min(angles):5.2f}  (target ≤ 1.2)")
    ratio = med["x pass, constant"] / med["y pass, constant"]
    print(f"(d) x pass / y pass, constant    {ratio:5.2f}  (target ≤ 1.3)")
    ratio = med["x pass u8, constant"] / med["y pass u8, constant"]
    print(f"(d) x pass / y pass, uint8       {ratio:5.2f}  (target ≤ 1.3)")
    ratio = med["x pass u8, gathered"] / med["y pass u8, constant"]
    print(f"    x pass gathered / y, uint8   {ratio:5.2f}  (before the bands)")
    ratio = med["x pass u8, constant"] / med["x pass u8, gathered"]
    print(f"    x pass u8 bands / gathered   {ratio:5.2f}")
    for label, suffix in (("float32", ""), ("uint8", " u8")):
        ratio = med[f"separable zoom{suffix}"] / (2 * med[f"zoom{suffix}, y pass alone"])
        print(f"(d) zoom / 2 y passes, {label:7s}  {ratio:5.2f}  (target ≤ 1.3)")


if __name__ == "__main__":
    main()
