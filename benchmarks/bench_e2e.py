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
LAYER_FRAMES = 20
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


def layered(frames: int, layers: int) -> str:
    """A ``frames``-frame zoom preset whose motion is in ``layers`` ellipses of about 1 % of
    the frame each (radii 109×61 px at 1080p), on a 4×4 grid; ``layers`` 0: the whole frame."""
    head = PRESET.replace(f"tween: {FRAMES - 2}", f"tween: {frames - 2}")
    head = head.replace("bench-e2e", f"bench-layers{layers}").replace("60-frame", f"{frames}-frame")
    if layers == 0:
        return head
    body = head.split("frames:\n", 1)
    out = [body[0], "layers:\n"]
    for k in range(layers):
        cx, cy = W * (2 * (k % 4) + 1) // 8, H * (2 * (k // 4) + 1) // 8
        out.append(f"  - region: {{ellipse: [{cx}, {cy}, 109, 61], feather: 4}}\n")
        out.append("    frames:\n")
        out.append("".join(f"    {line}\n" for line in body[1].strip("\n").splitlines()))
    return "".join(out)


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


#: Optionally, another source tree of motionfx (e.g. a checkout of the previous release) whose
#: renders are timed in the same rounds: BENCH_BASELINE=path/to/tree.
BASELINE = os.environ.get("BENCH_BASELINE")


def timed(cmd: list[str], cwd: Path) -> float:
    env = None
    if cmd[0] == "baseline":
        cmd = cmd[1:]
        env = {**os.environ, "PYTHONPATH": str(Path(BASELINE or ".").resolve())}
    t0 = time.perf_counter()
    subprocess.run(
        cmd, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env
    )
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
        for layers in (0, 1, 16):
            (d / f"layers{layers}.yaml").write_text(layered(LAYER_FRAMES, layers))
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
            "whole 20": [*mfx, "render", "layers0.yaml", "-o", "l0.mp4", "--quiet"],
            "1 layer 20": [*mfx, "render", "layers1.yaml", "-o", "l1.mp4", "--quiet"],
            "16 layers 20": [*mfx, "render", "layers16.yaml", "-o", "l16.mp4", "--quiet"],
            "version": [*mfx, "--version"],
            "presets": [*mfx, "presets"],
            "python": [py, "-c", "pass"],
        }
        if BASELINE:
            commands["before: mp4 render"] = ["baseline", *commands["motionfx"]]
            commands["before: 16 layers 20"] = ["baseline", *commands["16 layers 20"]]
            commands["before: png"] = ["baseline", *commands["motionfx png"]]
        (d / "fpng").mkdir()
        for cmd in commands.values():  # warm the caches (kernels compiled or loaded) once
            if cmd[0] == "baseline" or "layers0.yaml" in cmd:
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
    report("16 layers of 1 % / whole frame", ratio("16 layers 20", "whole 20"), "<= 1.5")
    report("1 layer of 1 % / whole frame", ratio("1 layer 20", "whole 20"), "<= 1.1")
    report("PNG frames / FFmpeg PNG (level 1)", ratio("motionfx png", "ffmpeg png"), "<= 1.2")
    if BASELINE:
        report("mp4 render / before", ratio("motionfx", "before: mp4 render"), "< 1")
        report("16 layers / before", ratio("16 layers 20", "before: 16 layers 20"), "< 1")
        report("PNG frames / before", ratio("motionfx png", "before: png"), "< 1")
    v = [t for t in times["version"]]
    p = [t for t in times["presets"]]
    print(
        f"motionfx --version: median {statistics.median(v):.3f} s, presets "
        f"{statistics.median(p):.3f} s (target <= 0.15 s); bare python "
        f"{statistics.median(times['python']):.3f} s"
    )


if __name__ == "__main__":
    main()
