"""`make bench`, part 2: a 300-frame 1920×1080 render to MP4 — throughput and peak memory.

The render runs as a child process (`python -m motionfx render`), so that its peak resident
set size is its own (``getrusage(RUSAGE_CHILDREN)``), not this script's. The preset is a
300-frame zoom on the bundled 128×128 zoom sample, rendered at ``--size 1920x1080``: every
frame is filtered from the 1080p input and streamed to the writer, so memory should stay
flat however long the animation is.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from motionfx.presets import resolve_preset

SAMPLE = resolve_preset("zoom-in").sample

PRESET = f"""
name: bench-300
description: 300-frame zoom in and out, for the memory benchmark
sample: {SAMPLE}
reference_size: [128, 128]
fps: 30
loop: none
frames:
  - tween: 148
  - x: {{u0: -4, x_U: 64}}
    y: {{v0: -4, y_V: 64}}
    tween: 149
  - x: {{u0: 4, x_U: 64}}
    y: {{v0: 4, y_V: 64}}
"""


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        preset = Path(tmp) / "bench-300.yaml"
        preset.write_text(PRESET)
        out = Path(tmp) / "bench-300.mp4"
        t0 = time.perf_counter()
        subprocess.run(
            [
                sys.executable,
                "-m",
                "motionfx",
                "render",
                str(preset),
                "--size",
                "1920x1080",
                "-o",
                str(out),
                "--quiet",
            ],
            check=True,
        )
        seconds = time.perf_counter() - t0
        peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        size_mb = out.stat().st_size / 1e6
    print(
        f"render 300 frames 1920x1080 -> mp4: {seconds:.1f} s ({300 / seconds:.1f} frames/s), "
        f"peak RSS {peak_mb:.0f} MB (target < 600 MB), file {size_mb:.1f} MB"
    )


if __name__ == "__main__":
    main()
