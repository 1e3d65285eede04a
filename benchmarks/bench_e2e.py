"""`make bench`: end to end against FFmpeg (issue 28): a 60-frame 1080p zoom to `.mp4`,
`motionfx render` against `ffmpeg -vf zoompan` (the same frames without blur) and against
`zoompan,tmix=frames=5` (the blur an FFmpeg user would fake), with the same encoder settings
(libx264, CRF 18, preset veryfast, High profile, yuv420p); the start-up of `motionfx --version`
and `motionfx presets` against a bare `python -c pass`; PNG frames against FFmpeg's PNG output
at the same zlib level.

Every command runs as a child process, timed from its start to its exit (its imports
included). The candidates are interleaved round-robin, ``ROUNDS`` rounds, and each ratio is
taken within its round; the median and the range of the per-round ratios are printed, with the
load average before and after and the CPU.
"""

from __future__ import annotations

import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

ROUNDS = int(os.environ.get("BENCH_ROUNDS", "5"))
FRAMES = 60
W, H = 1920, 1080
X264 = ["-c:v", "libx264", "-preset", "veryfast", "-profile:v", "high", "-crf", "18"]
X264 += ["-pix_fmt", "yuv420p"]

PRESET = f"""
name: bench-e2e
description: 60-frame zoom in at 1080p, for the end-to-end benchmark
sample: input.png
reference_size: [{W}, {H}]
fps: 30
loop: none
frames:
  - tween: {FRAMES - 2}
  - x: {{u0: -60, x_U: {W // 2}}}
    y: {{v0: -34, y_V: {H // 2}}}
"""

# zoompan's zoom grows to 1 + 59 * 0.001 = 1.059 about the centre: the motion of the preset
# (u0 = -60 at x_U = 960 is a scale of 1 + 60/960 = 1.0625 over the last frame's shutter).
ZOOMPAN = (
    f"zoompan=z='1+0.001*on':x='iw/2-(iw/zoom/2)':y='ih/2-(ih/zoom/2)':d={FRAMES}:s={W}x{H}:fps=30"
)


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def timed(cmd: list[str], cwd: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return time.perf_counter() - t0


def input_image(path: Path) -> None:
    """A textured 1080p photo stand-in: the bundled zoom sample scaled up, plus seeded
    fine noise (so the encoders see detail at every scale)."""
    from motionfx.presets import resolve_preset

    sample = cv2.imread(str(resolve_preset("zoom-in").sample))
    big = cv2.resize(sample, (W, H), interpolation=cv2.INTER_CUBIC).astype(np.int16)
    noise = np.random.default_rng(28).integers(-12, 13, big.shape, dtype=np.int16)
    cv2.imwrite(str(path), np.clip(big + noise, 0, 255).astype(np.uint8))


def report(name: str, ratios: list[float], target: str) -> None:
    print(
        f"{name}: median {statistics.median(ratios):.2f} "
        f"(range {min(ratios):.2f}-{max(ratios):.2f}, {len(ratios)} rounds) target {target}"
    )


def main() -> None:
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        print("bench_e2e: ffmpeg is not on PATH; skipped")
        return
    py = sys.executable
    mfx = [py, "-m", "motionfx"]
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        input_image(d / "input.png")
        (d / "bench-e2e.yaml").write_text(PRESET)
        ff_in = [ffmpeg, "-v", "error", "-y", "-i", "input.png"]
        commands = {
            "motionfx": [*mfx, "render", "bench-e2e.yaml", "-o", "m.mp4", "--quiet"],
            "zoompan": [*ff_in, "-vf", ZOOMPAN, "-frames:v", str(FRAMES), *X264, "z.mp4"],
            "zoompan+tmix": [
                *ff_in,
                "-vf",
                ZOOMPAN + ",tmix=frames=5",
                "-frames:v",
                str(FRAMES),
                *X264,
                "t.mp4",
            ],
            "motionfx png": [*mfx, "render", "bench-e2e.yaml", "-o", "mpng", "--quiet"],
            "ffmpeg png": [
                *ff_in,
                "-vf",
                ZOOMPAN,
                "-frames:v",
                str(FRAMES),
                "-compression_level",
                "1",
                "fpng/frame_%05d.png",
            ],
            "version": [*mfx, "--version"],
            "presets": [*mfx, "presets"],
            "python": [py, "-c", "pass"],
        }
        (d / "fpng").mkdir()
        for cmd in commands.values():  # warm the caches once
            timed(cmd, d)
        load0 = os.getloadavg()
        times: dict[str, list[float]] = {k: [] for k in commands}
        for _ in range(ROUNDS):
            for name, cmd in commands.items():
                times[name].append(timed(cmd, d))
        load1 = os.getloadavg()
    print(
        f"bench_e2e on {cpu_name()}, {os.cpu_count()} CPUs; load average "
        f"{load0[0]:.2f} before, {load1[0]:.2f} after; {ROUNDS} interleaved rounds"
    )
    for name, t in times.items():
        print(f"  {name}: median {statistics.median(t):.3f} s ({min(t):.3f}-{max(t):.3f})")

    def ratio(a: str, b: str) -> list[float]:
        return [x / y for x, y in zip(times[a], times[b])]

    report("mp4 render / zoompan", ratio("motionfx", "zoompan"), "<= 1.6")
    report("mp4 render / zoompan+tmix=5", ratio("motionfx", "zoompan+tmix"), "<= 0.6")
    report("PNG frames / FFmpeg PNG (level 1)", ratio("motionfx png", "ffmpeg png"), "<= 1.2")
    v = [t for t in times["version"]]
    p = [t for t in times["presets"]]
    print(
        f"motionfx --version: median {statistics.median(v):.3f} s, presets "
        f"{statistics.median(p):.3f} s (target <= 0.15 s); bare python "
        f"{statistics.median(times['python']):.3f} s"
    )


if __name__ == "__main__":
    main()
