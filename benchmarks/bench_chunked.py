"""`make bench`, chunked render: one long 1080p video in one process against ``--workers 2``.

The input is made here: 600 frames (20 s at 30 fps) of a panning 1920×1080 texture, H.264
with a key frame every second (as cameras and encoders commonly write), and an AAC tone. Both
renders run as the command a user types (``python -m motionfx render zoom-in -i long.mp4``),
so the chunked time includes starting the local Dask cluster, cutting and the join (with its
read-back of the output); each pair runs back to back, three times, and the ratio is taken
within each pair. Both outputs are checked to have the same frame count and timestamps.

"Cores used" is the CPU time of the command and of every process it started (the Dask
workers included), over its wall-clock time: a one-process render already keeps more than one
core busy (the filter's threads, x264's frame threads), which bounds what two workers can add
on two cores. The fixed cost of a chunked render (starting the workers, importing motionfx
and loading the compiled kernels in each, stopping them) is measured the same way on a
1-second clip: the chunked time less the one-process time.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from fractions import Fraction
from pathlib import Path

import av
import cv2
import numpy as np

W, H, FPS, FRAMES, GOP = 1920, 1080, 30, 600, 30
REPEATS = 3


def make_input(path: Path, frames: int = FRAMES) -> None:
    rng = np.random.default_rng(0)
    base = cv2.GaussianBlur(rng.integers(0, 256, (H, W + 400, 3), np.uint8), (0, 0), 2)
    tb = Fraction(1, 15360)
    with av.open(str(path), "w") as c:
        v = c.add_stream("libx264", rate=FPS)
        v.width, v.height, v.pix_fmt = W, H, "yuv420p"
        v.codec_context.time_base = tb
        v.options = {"preset": "ultrafast", "x264-params": f"keyint={GOP}:min-keyint={GOP}"}
        a = c.add_stream("aac", rate=48000)
        a.layout = "stereo"
        for i in range(frames):
            frame = av.VideoFrame.from_ndarray(
                np.ascontiguousarray(base[:, 4 * (i % 100) : 4 * (i % 100) + W]), format="bgr24"
            )
            frame.pts, frame.time_base = round(Fraction(i, FPS) / tb), tb
            for p in v.encode(frame):
                c.mux(p)
        for p in v.encode(None):
            c.mux(p)
        n = frames * 48000 // FPS
        tone = (0.2 * np.sin(2 * np.pi * 440 * np.arange(n) / 48000)).astype(np.float32)
        for k in range(0, n, 1024):
            chunk = tone[k : k + 1024]
            f = av.AudioFrame.from_ndarray(np.stack([chunk, chunk]), format="fltp", layout="stereo")
            f.sample_rate, f.pts = 48000, k
            for p in a.encode(f):
                c.mux(p)
        for p in a.encode(None):
            c.mux(p)


def render(source: Path, out: Path, *extra: str) -> tuple[float, float]:
    """Wall-clock seconds and CPU seconds (the command and every process it waited for)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "motionfx", "render", "zoom-in", "-i", str(source), "-o", str(out),
         "--quiet", *extra],
        check=True,
    )  # fmt: skip
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    return wall, cpu


def times(path: Path) -> list[int]:
    with av.open(str(path)) as c:
        return sorted(p.pts for p in c.demux(video=0) if p.pts is not None)


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        source, short = Path(tmp) / "long.mp4", Path(tmp) / "short.mp4"
        make_input(source)
        make_input(short, FPS)
        print(f"chunked render: {FRAMES} frames {W}x{H} H.264 (key frame every {GOP}), zoom-in")
        print(f"load average at the start: {os.getloadavg()[0]:.1f}")
        print(
            "| run | one process (cores used) | --workers 2 (cores used) | one / chunked "
            "| fixed cost (1 s clip) |"
        )
        print("|---|---|---|---|---|")
        for run in range(1, REPEATS + 1):
            one, one_cpu = render(source, Path(tmp) / "one.mp4")
            two, two_cpu = render(source, Path(tmp) / "two.mp4", "--workers", "2")
            assert times(Path(tmp) / "one.mp4") == times(Path(tmp) / "two.mp4")
            fixed = render(short, Path(tmp) / "s2.mp4", "--workers", "2")[0]
            fixed -= render(short, Path(tmp) / "s1.mp4")[0]
            print(
                f"| {run} | {one:.1f} s ({one_cpu / one:.2f}) | {two:.1f} s ({two_cpu / two:.2f}) "
                f"| **{one / two:.2f}** | {fixed:.1f} s |",
                flush=True,
            )


if __name__ == "__main__":
    main()
