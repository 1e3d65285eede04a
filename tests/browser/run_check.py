#!/usr/bin/env python3
"""``make test-browser``: render a preset with the CLI as a user would, then play it in Chromium.

Renders ``motionfx render zoom-in --size 640x640 -o DIR/zoom-in<ext>`` for every extension in
FORMATS, makes the controls below, and runs check_playback.py on all of them:

- positive controls written with PyAV (H.264 yuv420p ``+faststart`` .mp4, VP9 .webm, animated
  .webp and .apng): they show that this browser plays what the outputs should be, so a failure
  of an output is the output's fault and not a browser built without a codec;
- a negative control, MPEG-4 Part 2 (``mp4v``) through ``cv2.VideoWriter``, which Chromium
  refuses (DEMUXER_ERROR_NO_SUPPORTED_STREAMS): it must be reported as not playable, which shows
  the check can fail;
- the README's claim that HEVC does not play in Chromium: the CLI's ``--codec hevc`` in
  ``.mp4`` and ``.mkv`` must be refused (if a Chromium with an HEVC decoder plays them, this
  fails and the README's sentence is to change);
- the README's claim of which ``.mkv`` codecs play: VP9 and AV1 in ``.mkv`` (the default
  ``.mkv`` and ``.mov``, H.264, are among FORMATS).

The expected frame count of every file is what an independent decoder counts in it: FFmpeg's
(PyAV) for video, OpenCV's ``imreadanimation`` for GIF, WebP and APNG.
Usage: ``run_check.py [--keep DIR] [--formats .mp4,.webm,...] [--timeout S] [--browser PATH]``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import av
import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import check_playback  # noqa: E402 - a sibling script, not a package

PRESET = "zoom-in"
SIZE = (640, 640)
# The CLI's outputs under test.
FORMATS = [".mp4", ".webm", ".mov", ".mkv", ".gif", ".webp", ".apng"]
# (name, codec) renders besides FORMATS: those that play, and those the README says do not.
PLAYS = [("zoom-in-vp9.mkv", "vp9"), ("zoom-in-av1.mkv", "av1")]
REFUSED = [("zoom-in-hevc.mp4", "hevc"), ("zoom-in-hevc.mkv", "hevc")]

CONTROL_SIZE = (320, 240)  # not the renders' size, so a size taken from the wrong file shows
CONTROL_FRAMES = 24
CONTROL_FPS = 12


def motionfx_command() -> list[str]:
    """The console script beside this interpreter (.venv/bin/motionfx), as a user runs it."""
    script = Path(sys.executable).with_name("motionfx")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "motionfx"]


def control_frames() -> list[np.ndarray]:
    """Moving BGR gradients: every frame differs, so a player stuck on one frame is not hidden."""
    w, h = CONTROL_SIZE
    y, x = np.mgrid[0:h, 0:w]
    return [
        np.stack(
            [(x + 8 * i) % 256, (y + 4 * i) % 256, np.full_like(x, 10 * i % 256)], axis=-1
        ).astype(np.uint8)
        for i in range(CONTROL_FRAMES)
    ]


def write_pyav(
    path: Path, codec: str, pix_fmt: str, frames, codec_options=None, container_options=None
) -> Path:
    with av.open(str(path), "w", options=container_options or {}) as container:
        stream = container.add_stream(codec, rate=CONTROL_FPS, options=codec_options or {})
        stream.width, stream.height = CONTROL_SIZE
        stream.pix_fmt = pix_fmt
        for frame in frames:
            container.mux(stream.encode(av.VideoFrame.from_ndarray(frame, format="bgr24")))
        container.mux(stream.encode())
    return path


def write_mp4v(path: Path, frames) -> Path:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), CONTROL_FPS, CONTROL_SIZE)
    if not writer.isOpened():
        raise RuntimeError(f"{path}: cv2.VideoWriter cannot write mp4v here")
    for frame in frames:
        writer.write(frame)
    writer.release()
    return path


def count_frames(path: Path) -> int:
    """The frames an independent decoder finds: FFmpeg's (PyAV) for video, OpenCV's for images.

    (FFmpeg's webp decoder refuses animated WebP: OpenCV's imreadanimation reads it through
    libwebp, and GIF and APNG likewise.)
    """
    if path.suffix.lower() in check_playback.IMAGE_TYPES:
        ok, animation = cv2.imreadanimation(str(path))
        if not ok:
            raise RuntimeError(f"{path}: OpenCV cannot read this animation")
        return len(animation.frames)
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        return sum(1 for _ in container.decode(stream))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--keep", type=Path, help="write the files here and keep them")
    parser.add_argument("--timeout", type=float, default=60.0, help="browser time limit, s")
    parser.add_argument("--browser", help="the Chromium binary (default: $CHROMIUM, then PATH)")
    parser.add_argument(
        "--formats",
        default=",".join(FORMATS),
        help=f"the output extensions to render and check (default {','.join(FORMATS)})",
    )
    args = parser.parse_args(argv)
    formats = ["." + ext.strip().lstrip(".") for ext in args.formats.split(",") if ext.strip()]
    if check_playback.find_browser(args.browser) is None:
        print(
            "test-browser: no Chromium found; install one, e.g. "
            "apt-get install chromium-headless-shell (or set $CHROMIUM)",
            file=sys.stderr,
        )
        return 2
    with tempfile.TemporaryDirectory(prefix="motionfx-test-browser-") as tmp:
        out = args.keep or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        expects = []
        for ext in formats:
            target = out / f"{PRESET}{ext}"
            cmd = [
                *motionfx_command(),
                "render",
                PRESET,
                "--size",
                f"{SIZE[0]}x{SIZE[1]}",
                "-o",
                str(target),
            ]
            start = time.monotonic()
            done = subprocess.run(
                cmd, stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=600
            )
            if done.returncode != 0:
                print(
                    f"test-browser: FAIL  {' '.join(cmd)} exited {done.returncode}:\n"
                    f"{done.stderr.strip()}",
                    file=sys.stderr,
                )
                return 1
            print(f"rendered {target.name} in {time.monotonic() - start:.1f} s")
            expects.append(
                check_playback.Expect(
                    target,
                    width=SIZE[0],
                    height=SIZE[1],
                    frames=count_frames(target),
                    label=target.name,
                )
            )

        frames = control_frames()
        w, h = CONTROL_SIZE
        controls = [
            write_pyav(
                out / "control-h264.mp4",
                "libx264",
                "yuv420p",
                frames,
                {"crf": "18"},
                {"movflags": "+faststart"},
            ),
            write_pyav(
                out / "control-vp9.webm",
                "libvpx-vp9",
                "yuv420p",
                frames,
                {"deadline": "realtime", "cpu-used": "8"},
            ),
            write_pyav(out / "control-anim.webp", "libwebp_anim", "yuv420p", frames),
            write_pyav(out / "control-anim.apng", "apng", "rgb24", frames),
        ]
        for path in controls:
            expects.append(
                check_playback.Expect(
                    path, width=w, height=h, frames=count_frames(path), label=path.name
                )
            )
        mp4v = write_mp4v(out / "control-mp4v.mp4", frames)
        expects.append(check_playback.Expect(mp4v, playable=False, label=mp4v.name))
        # The CLI's own --codec mp4v (OpenCV's MPEG-4 Part 2) is refused the same way.
        cli_mp4v = out / f"{PRESET}-mp4v.mp4"
        subprocess.run(
            [*motionfx_command(), "render", PRESET, "--codec", "mp4v", "-o", str(cli_mp4v)],
            stdin=subprocess.DEVNULL,
            capture_output=True,
            check=True,
            timeout=600,
        )
        expects.append(check_playback.Expect(cli_mp4v, playable=False, label=cli_mp4v.name))
        for (name, codec), plays in [(c, True) for c in PLAYS] + [(c, False) for c in REFUSED]:
            target = out / name
            subprocess.run(
                [*motionfx_command(), "render", PRESET, "--codec", codec, "-o", str(target)],
                stdin=subprocess.DEVNULL,
                capture_output=True,
                check=True,
                timeout=600,
            )
            if plays:
                w0, h0 = 128, 128  # zoom-in's own size
                expects.append(
                    check_playback.Expect(
                        target, width=w0, height=h0, frames=count_frames(target), label=name
                    )
                )
            else:
                expects.append(check_playback.Expect(target, playable=False, label=name))
        print(f"files in {out}")
        try:
            failed = check_playback.check(expects, args.browser, args.timeout)
        except RuntimeError as exc:
            print(f"test-browser: FAIL  {exc}", file=sys.stderr)
            return 1
    print(
        "test-browser: "
        + (
            f"FAILED: {', '.join(failed)}"
            if failed
            else "every output plays in Chromium and the mp4v control is refused"
        ),
        file=sys.stderr,
    )
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
