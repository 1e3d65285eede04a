"""`make bench`, camera moves (issue 21): the ``ken-burns`` preset (1080p, 30 fps, over the
bundled 4000×3000 photo) per frame, as ratios measured in the same run.

1. End to end (view, Green's filter, H.264 encoding) against the sum of its parts timed alone:
   the view of the opening shutter (``Viewport.render``), the Green's filter of the frame's
   motion, and encoding already-made frames with the same writer. Goal: within 1.3×.
2. The same frames rendered from the 12-megapixel photo and from a 1920×1440 copy (a "1080p
   source" of the same 4:3 aspect). Goal: within 1.3× (the pyramid is built once).
3. Beside FFmpeg's ``zoompan`` making the same move (no blur) at 1080p with the same encoder
   settings (libx264, CRF 18, preset veryfast, yuv420p). Goal: within 2×.

    python benchmarks/bench_camera.py [--frames N] [--repeats R]

``--frames`` (default 60) renders the first N frames of the 300; each figure is the best and
the worst of ``--repeats`` runs (default 2). The machine's load average is printed beside them:
on a shared machine the ranges are what to read.
"""

from __future__ import annotations

import argparse
import itertools
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from motionfx import green_filter, resolve_preset
from motionfx.engine.camera import shutter_maps, to_flows
from motionfx.engine.sampling import Viewport
from motionfx.io import read_image
from motionfx.rendering.camera import frame_maps, previous_map
from motionfx.rendering.pipeline import render_frames, write_frames


def timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    n = args.frames
    preset = resolve_preset("ken-burns")
    photo = read_image(preset.sample)
    small = cv2.resize(photo, (1920, 1440), interpolation=cv2.INTER_AREA)
    out = preset.output_size
    assert out is not None
    schedule = preset.schedule(out)
    maps = frame_maps(preset, schedule, (photo.shape[1], photo.shape[0]), out)
    next(render_frames(preset))  # compile the kernels first
    results: dict[str, list[float]] = {k: [] for k in ("e2e", "parts", "small", "ffmpeg")}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for _ in range(args.repeats):

            def end_to_end(source):
                frames = itertools.islice(render_frames(preset, source), n)
                write_frames(frames, [folder / "e2e.mp4"], preset.fps)

            results["e2e"].append(timed(lambda: end_to_end(preset.sample)) / n)
            results["small"].append(timed(lambda: end_to_end(small)) / n)
            # the parts alone: view (pyramid built once, as the renderer does), filter, encode
            view = Viewport(photo)
            made = []
            t_view = t_filter = 0.0
            for k in range(n):
                opened, move = shutter_maps(previous_map(preset, maps, k), maps[k], preset.shutter)
                t0 = time.perf_counter()
                image = view.render(opened, out)
                t_view += time.perf_counter() - t0
                x, y = to_flows(move, out[1])
                t0 = time.perf_counter()
                made.append(green_filter(image, x, y))
                t_filter += time.perf_counter() - t0
            t_encode = timed(
                lambda made=made: write_frames(iter(made), [folder / "enc.mp4"], preset.fps)
            )
            results["parts"].append((t_view + t_filter + t_encode) / n)
            if shutil.which("ffmpeg"):
                # the same views: zoompan crops iw/z x ih/z of its input, so the photo is
                # cropped to 16:9 first (4000x2250, as fit: cover); z is then our zoom and
                # (x, y) the top-left corner of the view in the cropped photo
                zooms, xs, ys = [], [], []
                for m in maps[:n]:
                    zooms.append(m[0, 0] / (out[0] / 4000))
                    xs.append((-0.5 - m[0, 2]) / m[0, 0] + 0.5)
                    ys.append((-0.5 - m[1, 2]) / m[1, 1] + 0.5 - 375)
                expr = {"z": zooms, "x": xs, "y": ys}
                vf = (
                    "crop=4000:2250:0:375,zoompan="
                    + ":".join(f"{key}='{_piecewise(values)}'" for key, values in expr.items())
                    + f":d={n}:s={out[0]}x{out[1]}:fps={preset.fps:g}"
                )
                cmd = ["ffmpeg", "-v", "error", "-y", "-i", str(preset.sample), "-vf", vf,
                       "-frames:v", str(n), "-c:v", "libx264", "-crf", "18", "-preset",
                       "veryfast", "-profile:v", "high", "-pix_fmt", "yuv420p",
                       str(folder / "zoompan.mp4")]  # fmt: skip
                results["ffmpeg"].append(timed(lambda cmd=cmd: subprocess.run(cmd, check=True)) / n)
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    print(
        f"ken-burns, first {n} of 300 frames at {out[0]}x{out[1]}, {args.repeats} runs; "
        f"load average {load} on {os.cpu_count()} CPUs"
    )
    for key, label in (
        ("e2e", "end to end (12 Mpx photo)"),
        ("parts", "view + filter + encode, timed alone"),
        ("small", "end to end from a 1920x1440 copy"),
        ("ffmpeg", "ffmpeg zoompan (no blur), same encoder"),
    ):
        if results[key]:
            low, high = min(results[key]) * 1e3, max(results[key]) * 1e3
            print(f"  {label:<40} {low:7.1f} - {high:7.1f} ms/frame")
    e2e = np.array(results["e2e"])
    for key, label, goal in (
        ("parts", "end to end / parts", 1.3),
        ("small", "12 Mpx / 1920x1440 source", 1.3),
        ("ffmpeg", "motionfx / ffmpeg zoompan", 2.0),
    ):
        if results[key]:
            ratio = e2e / np.array(results[key])
            print(f"  {label:<28} {ratio.min():.2f} - {ratio.max():.2f} (goal <= {goal:g})")


def _piecewise(values) -> str:
    """An FFmpeg expression of the output frame number ``on`` giving values[on] (a sum of
    steps: exact at the integers)."""
    terms = [f"{values[0]:.6f}"]
    for i in range(1, len(values)):
        terms.append(f"gte(on,{i})*{values[i] - values[i - 1]:.6f}")
    return "+".join(terms)


if __name__ == "__main__":
    main()
