"""`make bench`, part 3: end to end, per output format, at 1920×1080 and 3840×2160.

Each render runs in a child process of its own, so that its peak resident set size is its
own (``getrusage(RUSAGE_SELF)`` read by the child at its end). In each child the kernels
are compiled first on a tiny frame; three things are timed on the same frames, in one run:

- the filter alone: every frame of the schedule computed and dropped;
- the encoder alone: the same frames, computed beforehand, written to the format (the first
  30, cycled, for a longer schedule, so that memory stays bounded);
- the render: ``motionfx.render`` to the format, filter and encoder one after the other, in
  a process of its own (its peak RSS is the render's).

``render / (filter + encoder)`` is the overhead of the pipeline beyond its two real stages
(target ≤ 1.15 for .mp4). The .webm render at 1080p is compared with the .mp4 render of the
same run (target ≤ 2×), and every peak RSS with 600 MB.

Usage: ``python benchmarks/bench_formats.py [--quick]`` (``--quick``: fewer frames).
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

CHILD = r"""
import json, resource, sys, time, tempfile
from pathlib import Path
from motionfx.rendering import render, render_frames
from motionfx.io import open_writer

preset, fmt, mode = sys.argv[1], sys.argv[3], sys.argv[4]
size = tuple(map(int, sys.argv[2].split("x")))
out = Path(tempfile.mkdtemp()) / ("frames" if fmt == "png" else f"out.{fmt}")
list(render_frames(preset, size=(32, 24)))  # compile the kernels for this dtype
result = {}
if mode == "stages":  # the filter alone, then the encoder alone on the same frames
    kept, n = [], 0
    t = time.perf_counter()
    for f in render_frames(preset, size=size):
        n += 1
        if len(kept) < 30:  # memory: the encoder gets these 30, cycled, for a long schedule
            kept.append(f)
    result["filter"] = time.perf_counter() - t
    t = time.perf_counter()
    with open_writer(out, 30) as w:
        for i in range(n):
            w.write(kept[i % len(kept)])
    result["encoder"] = time.perf_counter() - t
else:  # the render, in a process of its own so that its peak RSS is its own
    t = time.perf_counter()
    summary = render(preset, output=out, size=size)
    result["render"] = time.perf_counter() - t
    result["frames"] = summary.frames
    result["bytes"] = (sum(p.stat().st_size for p in out.iterdir()) if out.is_dir()
                       else out.stat().st_size)
    result["rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(result))
"""

FORMATS = ("mp4", "webm", "gif", "webp", "png")


def preset_text(n: int) -> str:
    from motionfx.presets import resolve_preset

    sample = resolve_preset("zoom-in").sample
    half = n // 2 - 1
    return f"""
name: bench-formats
sample: {sample}
reference_size: [128, 128]
fps: 30
loop: none
frames:
  - tween: {half}
  - x: {{u0: -4, x_U: 64}}
    y: {{v0: -4, y_V: 64}}
    tween: {n - half - 3}
  - x: {{u0: 4, x_U: 64}}
    y: {{v0: 4, y_V: 64}}
"""


def measure(preset: Path, size: str, fmt: str) -> dict:
    result = {}
    for mode in ("render", "stages"):
        proc = subprocess.run(
            [sys.executable, "-c", CHILD, str(preset), size, fmt, mode],
            capture_output=True,
            text=True,
            check=True,
        )
        result.update(json.loads(proc.stdout.strip().splitlines()[-1]))
    return result


def main() -> None:
    quick = "--quick" in sys.argv
    # (size, format) -> frames: the .mp4 renders are the 300-frame ones of issue 11's target;
    # the other formats, much slower to encode, render fewer.
    long, short = (30, 30) if quick else (300, 60)
    long4k, short4k = (8, 8) if quick else (300, 20)
    plan = [("1920x1080", f, long if f == "mp4" else short) for f in FORMATS]
    plan += [("3840x2160", f, long4k if f == "mp4" else short4k) for f in FORMATS]
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for size, fmt, n in plan:
            preset = Path(tmp) / f"bench-{n}.yaml"
            preset.write_text(preset_text(n))
            results[size, fmt] = measure(preset, size, fmt)
    print(
        "| size | format | frames | render frames/s | peak RSS | filter ms/frame | "
        "encoder ms/frame | render ms/frame | render / (filter + encoder) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for (size, fmt), r in results.items():
        n = r["frames"]
        f, e, t = (1000 * r[k] / n for k in ("filter", "encoder", "render"))
        print(
            f"| {size} | {fmt} | {n} | {n / r['render']:.1f} | {r['rss_mb']:.0f} MB | "
            f"{f:.1f} | {e:.1f} | {t:.1f} | {t / (f + e):.2f} |"
        )
    mp4, webm = results["1920x1080", "mp4"], results["1920x1080", "webm"]
    per_frame = (webm["render"] / webm["frames"]) / (mp4["render"] / mp4["frames"])
    print(f"\n.webm / .mp4 render time per frame at 1080p: {per_frame:.2f} (target <= 2)")
    worst = max(r["rss_mb"] for r in results.values())
    print(f"largest peak RSS: {worst:.0f} MB (target < 600 MB)")
    for size in ("1920x1080", "3840x2160"):
        r = results[size, "mp4"]
        print(
            f".mp4 at {size}: render / (filter + encoder) = "
            f"{r['render'] / (r['filter'] + r['encoder']):.2f} (target <= 1.15); "
            f"encoder alone {r['frames'] / r['encoder']:.1f} frames/s "
            "(libx264 CRF 18, preset veryfast, yuv420p)"
        )


if __name__ == "__main__":
    main()
