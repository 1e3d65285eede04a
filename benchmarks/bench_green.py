"""`make bench`: the Green filter against the memory floor, a plain warp, itself under load.

Everything is measured in one run and reported as medians and ratios. Candidates are
interleaved round-robin, so that a burst of load on this shared machine hits them alike; the
"idle" and "loaded" phases alternate too, block by block: for each loaded block two
CPU-bound processes (``python -c 'while 1: pass'``) are started beside the benchmark, and
killed after it. (Pausing them with SIGSTOP between blocks instead is not fair: a resumed
process gets the scheduler's credit for the time it was stopped, and took our single-thread
640×360 filter from 1.9 to 13.7 ms, where steadily running ones cost 1.24×.)

Frames are random BGR, the flow the zoom-in preset's first frame (Fig. 14:
(u0, u1, x_U) = (v0, v2, y_V) = (−2, 0.031, 64) on 128×128) scaled to the frame. Targets
(issue 11) are printed beside the measured ratios:

(a) loaded / idle, green_filter at 640×360 and at 1920×1080, ≤ 2.5 (a fair share is 2);
(b) time per pixel at 640×360 / at 1920×1080, ≤ 1.5;
(c) uint8 filter / float32 filter at 1080p, ≤ 1.1; float32 filter / two cv2.add (the
    memory floor: each reads and writes the frame once, as each pass does), ≤ 2.

and, from before: the filter / cv2.warpAffine ≤ 4, and the cost flat in the motion.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time

import cv2
import numpy as np

import motionfx
from motionfx import Flow1D, exact_warp, green_filter, threads
from motionfx.engine.warp import warp_matrix

SIZES = {"640x360": (640, 360), "1080p": (1920, 1080)}
REPEATS = int(os.environ.get("BENCH_REPEATS", "25"))  # per candidate and phase
ROUNDS = 5  # idle/loaded alternations; each block runs REPEATS / ROUNDS of every candidate


def zoom(w: int, h: int, u0: float = -2.0) -> tuple[Flow1D, Flow1D]:
    sx, sy = w / 128, h / 128
    return Flow1D.from_fixed_point(u0 * sx, 64 * sx), Flow1D.from_fixed_point(u0 * sy, 64 * sy)


def frames(w: int, h: int) -> tuple[np.ndarray, np.ndarray]:
    f32 = (np.random.default_rng(0).random((h, w, 3), dtype=np.float32) * 255).astype(np.float32)
    return f32, np.rint(f32).astype(np.uint8)


def candidates() -> tuple[dict, dict]:
    """(measured idle and loaded, measured idle only): name -> callable."""
    both, idle = {}, {}
    for label, (w, h) in SIZES.items():
        f32, u8 = frames(w, h)
        x, y = zoom(w, h)
        both[f"green f32 {label}"] = lambda f=f32, x=x, y=y: green_filter(f, x, y)
        both[f"green f32 {label}, 1 thread"] = (
            "serial",
            lambda f=f32, x=x, y=y: green_filter(f, x, y),
        )
    # a plain single-threaded NumPy pass that takes about as long as the small-frame filter:
    # what the scheduler alone does to a call of that length under load
    f32, _ = frames(*SIZES["640x360"])
    both["np.sin 640x360 (reference)"] = lambda f=f32: np.sin(f)
    w, h = SIZES["1080p"]
    f32, u8 = frames(w, h)
    x, y = zoom(w, h)
    matrix = warp_matrix(f32.shape, x, y)
    cx, cy = (w - 1) / 2, (h - 1) / 2
    idle.update(
        {
            "green u8 1080p": lambda: green_filter(u8, x, y),
            "two cv2.add 1080p f32": lambda: (cv2.add(f32, f32), cv2.add(f32, f32)),
            "warpAffine 1080p f32": lambda: cv2.warpAffine(
                f32,
                matrix,
                (w, h),
                flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                borderMode=cv2.BORDER_REPLICATE,
            ),
            "exact_warp 1080p u8": lambda: exact_warp(u8, x, y),
            "exact_warp 1080p f32": lambda: exact_warp(f32, x, y),
            "green u0=1, x_U centre": lambda: green_filter(
                f32, Flow1D.from_fixed_point(1.0, cx), Flow1D.from_fixed_point(1.0, cy)
            ),
            "green u0=32, x_U centre": lambda: green_filter(
                f32, Flow1D.from_fixed_point(32.0, cx), Flow1D.from_fixed_point(32.0, cy)
            ),
            "green uniform u0=1": lambda: green_filter(f32, Flow1D(1.0), Flow1D(1.0)),
            "green uniform u0=32": lambda: green_filter(f32, Flow1D(32.0), Flow1D(32.0)),
        }
    )
    return both, idle


HOG = [sys.executable, "-c", "while 1: pass"]


def stop(hogs: list[subprocess.Popen]) -> None:
    for hog in hogs:
        hog.kill()
        hog.wait()


def timed(fn) -> float:
    serial = isinstance(fn, tuple)
    if serial:
        # motionfx's own count only: set_threads would also resize OpenCV's pool at every
        # switch, whose restarted workers spin for a while beside the next candidates
        fn, count = fn[1], threads._count
        threads._count = 1
    try:
        t0 = time.perf_counter()
        fn()
        return time.perf_counter() - t0
    finally:
        if serial:
            threads._count = count


def main() -> None:
    load_before = os.getloadavg()[0]
    threads.get_threads()  # resolve the default
    both, idle_only = candidates()
    for fn in list(both.values()) + list(idle_only.values()):
        timed(fn)  # compile (or load) and warm caches
    hogs: list[subprocess.Popen] = []
    times = {("idle", n): [] for n in list(both) + list(idle_only)}
    times.update({("loaded", n): [] for n in both})
    per_block = max(1, REPEATS // ROUNDS)
    try:
        for _ in range(ROUNDS):
            for phase in ("idle", "loaded"):
                stop(hogs)
                hogs = [subprocess.Popen(HOG) for _ in range(2)] if phase == "loaded" else []
                time.sleep(0.3)  # let them start
                names = list(both) + (list(idle_only) if phase == "idle" else [])
                for _ in range(per_block):
                    for name in names:
                        fn = both.get(name) or idle_only[name]
                        times[(phase, name)].append(timed(fn))
    finally:
        stop(hogs)
    med = {key: statistics.median(t) * 1e3 for key, t in times.items()}
    idle = {n: v for (p, n), v in med.items() if p == "idle"}
    loaded = {n: v for (p, n), v in med.items() if p == "loaded"}
    n_done = len(times[("idle", "green f32 1080p")])
    print(
        f"{n_done} repeats per candidate and phase in {ROUNDS} alternating idle/loaded blocks; "
        f"{os.cpu_count()} CPUs, motionfx threads {motionfx.get_threads()}, "
        f"OpenCV {cv2.__version__}, load average before {load_before:.2f}"
    )
    print(f"  {'candidate':<32} {'idle':>9} {'loaded':>9}")
    for name in idle:
        extra = f"{loaded[name]:7.2f} ms" if name in loaded else ""
        print(f"  {name:<32} {idle[name]:6.2f} ms {extra:>9}")

    def row(label: str, value: float, target: float | None) -> None:
        met = "met" if target is not None and value <= target else "NOT met"
        verdict = "" if target is None else f"(target <= {target:g}: {met})"
        print(f"  {label:<52} {value:6.2f}  {verdict}")

    px = {label: w * h for label, (w, h) in SIZES.items()}
    print("issue 11 filter targets:")
    for label in SIZES:
        row(
            f"(a) loaded / idle, green f32 {label}",
            loaded[f"green f32 {label}"] / idle[f"green f32 {label}"],
            2.5,
        )
    for label in SIZES:
        row(
            f"    the same with 1 thread: loaded / idle (default threads) {label}",
            loaded[f"green f32 {label}, 1 thread"] / idle[f"green f32 {label}"],
            None,
        )
    row(
        "    np.sin of the same duration, loaded / idle (reference)",
        loaded["np.sin 640x360 (reference)"] / idle["np.sin 640x360 (reference)"],
        None,
    )
    row(
        "(b) per pixel, 640x360 / 1080p",
        (idle["green f32 640x360"] / px["640x360"]) / (idle["green f32 1080p"] / px["1080p"]),
        1.5,
    )
    row("(c) green u8 / green f32, 1080p", idle["green u8 1080p"] / idle["green f32 1080p"], 1.1)
    row(
        "(c) green f32 / two cv2.add, 1080p",
        idle["green f32 1080p"] / idle["two cv2.add 1080p f32"],
        2.0,
    )
    print("earlier targets:")
    row(
        "green f32 / warpAffine f32, 1080p",
        idle["green f32 1080p"] / idle["warpAffine 1080p f32"],
        4,
    )
    row(
        "u0 = 32 / u0 = 1, fixed point at the centre",
        idle["green u0=32, x_U centre"] / idle["green u0=1, x_U centre"],
        1.2,
    )
    row(
        "u0 = 32 / u0 = 1, uniform flow",
        idle["green uniform u0=32"] / idle["green uniform u0=1"],
        1.2,
    )
    print("for reference:")
    row(
        "exact_warp u8 / exact_warp f32, 1080p",
        idle["exact_warp 1080p u8"] / idle["exact_warp 1080p f32"],
        None,
    )
    row(
        "exact_warp u8 / warpAffine f32, 1080p",
        idle["exact_warp 1080p u8"] / idle["warpAffine 1080p f32"],
        None,
    )
    row(
        "1 thread / default threads, idle, green f32 1080p",
        idle["green f32 1080p, 1 thread"] / idle["green f32 1080p"],
        None,
    )


if __name__ == "__main__":
    main()
