"""Trimming a video input (issue 24): ``-ss`` (start), ``-t`` (duration), ``--to`` (end), as
FFmpeg's before ``-i``, judged by FFmpeg and ffprobe reading the output.

The source is FFmpeg's ``testsrc2`` (every frame differs) at 25 fps, H.264 with a key frame
every 12 frames and B-frames, with a 48 kHz sine as AAC: ``-ss 0.7`` falls between the key
frames at 0.48 s and 0.96 s, so the frames from 0.48 s to 0.68 s must be decoded and dropped.
FFmpeg's own trim of the same source with ``-fps_mode passthrough`` (its frames as they are:
the default constant-rate mode of an .mp4 output would repeat the first one to fill the 20 ms
between -ss and it) gives the frames expected.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np
import pytest

from motionfx import render
from motionfx.cli.render import _trim, add_trim_flags
from motionfx.errors import InputError

FFMPEG, FFPROBE = shutil.which("ffmpeg"), shutil.which("ffprobe")
if FFMPEG is None and os.environ.get("MOTIONFX_REQUIRE_FFMPEG") == "1":
    raise RuntimeError("MOTIONFX_REQUIRE_FFMPEG=1 but there is no ffmpeg on PATH")
pytestmark = pytest.mark.skipif(FFMPEG is None or FFPROBE is None, reason="no ffmpeg/ffprobe")

W, H, FPS = 64, 48, 25
SS, T = "0.7", "0.6"  # frames 18 (0.72 s) to 32 (1.28 s): 15 frames


def run(*args: str, timeout: float = 120) -> bytes:
    return subprocess.run(args, capture_output=True, timeout=timeout, check=True).stdout


def frames_of(data: bytes) -> np.ndarray:
    return np.frombuffer(data, np.uint8).reshape(-1, H, W, 3)


@pytest.fixture(scope="module")
def source(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("trim") / "source.mp4"
    run(
        FFMPEG, "-v", "error", "-f", "lavfi", "-i", f"testsrc2=size={W}x{H}:rate={FPS}:duration=2",
        "-f", "lavfi", "-i", "sine=frequency=440:duration=2:sample_rate=48000",
        "-c:v", "libx264", "-pix_fmt", "yuv420p", "-g", "12", "-bf", "2",
        "-c:a", "aac", "-shortest", str(path),
    )  # fmt: skip
    return path


@pytest.fixture(scope="module")
def expected(source) -> np.ndarray:
    """FFmpeg's frames of the trimmed source, as they are (-fps_mode passthrough)."""
    return frames_of(
        run(
            FFMPEG, "-v", "error", "-ss", SS, "-t", T, "-i", str(source),
            "-fps_mode", "passthrough", "-f", "rawvideo", "-pix_fmt", "bgr24", "-",
        )
    )  # fmt: skip


def probe(path: Path) -> dict:
    out = run(
        FFPROBE, "-v", "error", "-count_frames", "-show_entries",
        "stream=codec_type,nb_read_frames,duration,start_time", "-of", "json", str(path),
    )  # fmt: skip
    return {s["codec_type"]: s for s in json.loads(out)["streams"]}


def test_the_cli_trims_frame_accurately_with_its_audio(source, expected, tmp_path):
    out = tmp_path / "trimmed.mp4"
    proc = subprocess.run(
        [sys.executable, "-m", "motionfx", "-q", "render", "zoom-in", "-i", str(source),
         "-ss", SS, "-t", T, "-o", str(out)],
        capture_output=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr.decode()
    streams = probe(out)
    assert len(expected) == 15
    assert int(streams["video"]["nb_read_frames"]) == len(expected)
    assert float(streams["video"]["duration"]) == pytest.approx(15 / FPS, abs=1e-3)
    # The audio is cut with the video (re-encoded, so to the sample): 0.6 s, plus at most the
    # AAC encoder's 1024 priming samples (21.3 ms), which this .mp4 does not hide behind an
    # edit list as FFmpeg's own command does (measured: 0.621 s against FFmpeg's 0.600 s).
    audio = float(streams["audio"]["duration"])
    assert 15 / FPS - 1e-3 <= audio <= 15 / FPS + 1024 / 48000 + 1e-3, audio
    assert float(streams["audio"]["start_time"]) == pytest.approx(0, abs=1e-3)


def test_the_first_frame_is_the_sources_frame_at_the_start(source, expected, tmp_path):
    # zoom-in's frame 0 is the identity: the output's first frame is the input's frame itself.
    folder = tmp_path / "frames"
    summary = render("zoom-in", source, folder, trim=(0.7, 1.3))  # --to 1.3 = -ss 0.7 -t 0.6
    assert summary.frames == len(expected)
    first = cv2.imread(str(folder / "frame_00000.png"))
    decoded = frames_of(
        run(FFMPEG, "-v", "error", "-i", str(source), "-fps_mode", "passthrough",
            "-f", "rawvideo", "-pix_fmt", "bgr24", "-")
    )  # fmt: skip
    gaps = [np.abs(first.astype(int) - frame.astype(int)).max() for frame in decoded]
    # FFmpeg's and PyAV's YUV -> BGR may differ by rounding (measured: 0, equal); every
    # other frame of the source differs by 49 levels or more somewhere.
    assert int(np.argmin(gaps)) == 18, gaps[15:22]
    assert gaps[18] <= 2 and min(gaps[:18] + gaps[19:]) > 20, gaps[15:22]
    assert np.abs(first.astype(int) - expected[0].astype(int)).max() <= 2


def test_to_and_t_are_the_same_window_and_errors_are_one_line(source, tmp_path):
    parser = argparse.ArgumentParser()
    add_trim_flags(parser)
    assert _trim(parser.parse_args(["-ss", "0.7", "-t", "0.6"])) == (
        Fraction(7, 10),
        Fraction(13, 10),
    )
    assert _trim(parser.parse_args(["-ss", "00:00.7", "--to", "1300ms"])) == (
        Fraction(7, 10),
        Fraction(13, 10),
    )
    assert _trim(parser.parse_args([])) is None
    with pytest.raises(SystemExit):  # -t and --to together: a usage error, as argparse says
        parser.parse_args(["-t", "1", "--to", "2"])
    with pytest.raises(InputError, match="past the end of the video"):
        render("zoom-in", source, tmp_path / "late.mp4", trim=(5, None))
    with pytest.raises(InputError, match="for a video input"):
        render("zoom-in", None, tmp_path / "still.mp4", trim=(0.5, None))
    assert not any(tmp_path.iterdir())
    proc = subprocess.run(
        [sys.executable, "-m", "motionfx", "render", "zoom-in", "-i", str(source),
         "-ss", "2", "--to", "1", "-o", str(tmp_path / "x.mp4")],
        capture_output=True, timeout=120,
    )  # fmt: skip
    err = proc.stderr.decode()
    assert proc.returncode == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert "--to 1 is not after -ss 2" in err
