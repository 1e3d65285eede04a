"""`make bench`: end to end against FFmpeg (issue 28): a 60-frame 1080p zoom to `.mp4`,
`motionfx render` against `ffmpeg -vf zoompan` (the same frames without blur) and against
`zoompan,tmix=frames=5` (the blur an FFmpeg user would fake), with the same encoder settings
(libx264, CRF 18, preset veryfast, High profile, yuv420p); the start-up of `motionfx --version`
and `motionfx presets` against a bare `python -c pass`; PNG frames against FFmpeg's PNG output
at the same zlib level.

Every command runs as a child process, timed from its start to its exit (its imports
included). The candidates are interleaved round-robin, ``ROUNDS`` rounds, and each ratio is
taken within its round; the median and the range of the per-round ratios are printed, with the
load average before and after and the CPU. Each round's times and ratios are printed as soon as
it ends, with the load average at that moment.

The run is bounded: ``BENCH_E2E_BUDGET`` seconds in all (default 1800) — no round starts once
it is spent, and the summary covers the rounds that finished — and each command is killed after
``BENCH_E2E_TIMEOUT`` seconds (default 300; the benchmark then stops with that command named).
``BENCH_E2E_ONLY`` (comma-separated names, e.g. ``motionfx,zoompan``) times only those commands.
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
BUDGET = float(os.environ.get("BENCH_E2E_BUDGET", "1800"))
TIMEOUT = float(os.environ.get("BENCH_E2E_TIMEOUT", "300"))
ONLY = [n for n in os.environ.get("BENCH_E2E_ONLY", "").split(",") if n]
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


#: The children's environment: Python's bytecode cache on (as for an installed wheel, whose
#: modules pip compiles at install), whatever PYTHONDONTWRITEBYTECODE says here; the warm-up
#: run writes the source tree's __pycache__ (ignored by git).
CHILD_ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def timed(cmd: list[str], cwd: Path) -> float:
    env = CHILD_ENV
    if cmd[0] == "baseline":
        cmd = cmd[1:]
        env = {**CHILD_ENV, "PYTHONPATH": str(Path(BASELINE or ".").resolve())}
    elif cmd[0] == "no-index":  # `motionfx presets` with no index to read or write
        cmd = cmd[1:]
        env = {**CHILD_ENV, "XDG_CACHE_HOME": str(cwd / "not-a-folder")}
    t0 = time.perf_counter()
    subprocess.run(
        cmd,
        cwd=cwd,
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env=env,
        timeout=TIMEOUT,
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
        render_mp4 = [*mfx, "render", "bench-e2e.yaml", "-o", "m.mp4", "--quiet"]
        commands = {
            "motionfx": render_mp4,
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
            "x264 alone": [
                ffmpeg,
                "-v",
                "error",
                "-y",
                *("-f", "rawvideo", "-pix_fmt", "yuv420p", "-s", f"{W}x{H}", "-r", "30"),
                *("-i", "m.yuv", *X264, "e.mp4"),
            ],
            "version": [*mfx, "--version"],
            "presets": [*mfx, "presets"],
            "presets without index": ["no-index", *mfx, "presets"],
            "python": [py, "-c", "pass"],
        }
        if BASELINE:
            commands["before: mp4 render"] = ["baseline", *commands["motionfx"]]
            commands["before: 16 layers 20"] = ["baseline", *commands["16 layers 20"]]
            commands["before: png"] = ["baseline", *commands["motionfx png"]]
        if ONLY:
            commands = {k: v for k, v in commands.items() if k in ONLY}
        (d / "fpng").mkdir()
        (d / "not-a-folder").write_text("")  # a file: the index can be neither read nor made
        start = time.monotonic()
        for cmd in commands.values():  # warm the caches (kernels, bytecode, the index) once
            if (
                cmd[0] == "baseline"
                or "layers0.yaml" in cmd
                or cmd[-3:-1] == ["-o", "m.mp4"]
                or cmd[-1] in ("--version", "presets")
            ):
                timed(cmd, d)
        # the frames motionfx encodes, decoded once: x264 alone on them is the floor of any
        # render to these settings
        if "x264 alone" in commands:
            if not (d / "m.mp4").exists():
                timed(render_mp4, d)
            decode = [ffmpeg, "-v", "error", "-y", "-i", "m.mp4", "-f", "rawvideo"]
            subprocess.run(
                [*decode, "-pix_fmt", "yuv420p", "m.yuv"], cwd=d, check=True, timeout=TIMEOUT
            )
        load0 = os.getloadavg()
        print(
            f"bench_e2e on {cpu_name()}, {os.cpu_count()} CPUs; load average {load0[0]:.2f}; "
            f"up to {ROUNDS} interleaved rounds within {BUDGET:.0f} s",
            flush=True,
        )
        times: dict[str, list[float]] = {k: [] for k in commands}
        for k in range(ROUNDS):
            if time.monotonic() - start > BUDGET:
                print(f"time budget of {BUDGET:.0f} s spent: {k} rounds", flush=True)
                break
            for name, cmd in commands.items():
                times[name].append(timed(cmd, d))
            line = ", ".join(f"{n} {t[-1]:.2f}" for n, t in times.items())
            print(f"round {k + 1} (load {os.getloadavg()[0]:.2f}): {line}", flush=True)
            for name, (a, b) in RATIOS.items():
                if a in times and b in times:
                    print(f"  {name}: {times[a][-1] / times[b][-1]:.2f}", flush=True)
        load1 = os.getloadavg()
    times = {k: t for k, t in times.items() if t}
    print(f"load average {load0[0]:.2f} before, {load1[0]:.2f} after")
    for name, t in times.items():
        print(f"  {name}: median {statistics.median(t):.3f} s ({min(t):.3f}-{max(t):.3f})")

    def ratio(a: str, b: str) -> list[float]:
        return [x / y for x, y in zip(times[a], times[b])]

    for name, (a, b) in RATIOS.items():
        if a in times and b in times:
            report(name, ratio(a, b), TARGETS[name])
    if "python" in times:  # start-up over the interpreter's own, per round (less noisy)
        for name in ("version", "presets"):
            if name in times:
                over = [a - b for a, b in zip(times[name], times["python"])]
                print(
                    f"motionfx {'--version' if name == 'version' else name} over bare python: "
                    f"median {statistics.median(over):.3f} s ({min(over):.3f}-{max(over):.3f})"
                )
    if "version" in times and "presets" in times and "python" in times:
        v, p = times["version"], times["presets"]
        cold = times.get("presets without index")
        print(
            f"motionfx --version: median {statistics.median(v):.3f} s, presets "
            f"{statistics.median(p):.3f} s (target <= 0.15 s)"
            + (f", presets with no index {statistics.median(cold):.3f} s" if cold else "")
            + f"; bare python {statistics.median(times['python']):.3f} s"
        )


#: The ratios reported, (numerator, denominator) by name, and their targets.
RATIOS = {
    "mp4 render / zoompan": ("motionfx", "zoompan"),
    "mp4 render / zoompan+tmix=5": ("motionfx", "zoompan+tmix"),
    "16 layers of 1 % / whole frame": ("16 layers 20", "whole 20"),
    "1 layer of 1 % / whole frame": ("1 layer 20", "whole 20"),
    "PNG frames / FFmpeg PNG (level 1)": ("motionfx png", "ffmpeg png"),
    "x264 alone on the render's frames / zoompan": ("x264 alone", "zoompan"),
    "x264 alone on the render's frames / zoompan+tmix=5": ("x264 alone", "zoompan+tmix"),
    "mp4 render / x264 alone": ("motionfx", "x264 alone"),
    "mp4 render / before": ("motionfx", "before: mp4 render"),
    "16 layers / before": ("16 layers 20", "before: 16 layers 20"),
    "PNG frames / before": ("motionfx png", "before: png"),
}
TARGETS = {
    "mp4 render / zoompan": "<= 1.6",
    "mp4 render / zoompan+tmix=5": "<= 0.6",
    "16 layers of 1 % / whole frame": "<= 1.5",
    "1 layer of 1 % / whole frame": "<= 1.1",
    "PNG frames / FFmpeg PNG (level 1)": "<= 1.2",
    "x264 alone on the render's frames / zoompan": "(the floor of the first ratio)",
    "x264 alone on the render's frames / zoompan+tmix=5": "(the floor of the second)",
    "mp4 render / x264 alone": "(what motionfx adds to the encode)",
    "mp4 render / before": "< 1",
    "16 layers / before": "< 1",
    "PNG frames / before": "< 1",
}


if __name__ == "__main__":
    main()
