"""Pipes (issue 24): ``-o -`` streams a container FFmpeg reads from its stdin, ``-i -`` reads
what FFmpeg writes to its stdout; judged by a real ``ffmpeg`` process, frames compared.

``ffmpeg`` is Debian's (``.ci/run`` installs it); without it these tests skip, unless
``MOTIONFX_REQUIRE_FFMPEG=1`` (CI) makes its absence a failure.
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys

import cv2
import numpy as np
import pytest

from motionfx import render, render_frames
from motionfx.errors import InputError, OutputError
from motionfx.io.pipe import Spool, sniff_suffix
from motionfx.rendering.pipeline import Encoding

FFMPEG = shutil.which("ffmpeg")
if FFMPEG is None and os.environ.get("MOTIONFX_REQUIRE_FFMPEG") == "1":
    raise RuntimeError("MOTIONFX_REQUIRE_FFMPEG=1 but there is no ffmpeg on PATH")
needs_ffmpeg = pytest.mark.skipif(FFMPEG is None, reason="no ffmpeg on PATH")

W = H = 128  # zoom-in's sample


def ffmpeg_decode(data: bytes, pix_fmt: str = "bgr24", size=(W, H)) -> np.ndarray:
    """Every frame FFmpeg decodes from ``data`` on its stdin, as raw ``pix_fmt`` frames."""
    out = subprocess.run(
        [FFMPEG, "-v", "error", "-i", "-", "-f", "rawvideo", "-pix_fmt", pix_fmt, "-"],
        input=data,
        capture_output=True,
        timeout=120,
        check=True,
    ).stdout
    w, h = size
    per = w * h * 3 if pix_fmt == "bgr24" else w * h * 3 // 2
    assert len(out) % per == 0
    return np.frombuffer(out, np.uint8).reshape(len(out) // per, -1)


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0**2 / mse)


@pytest.fixture(scope="module")
def reference():
    """zoom-in's frames as motionfx computes them (uncompressed)."""
    return np.stack(list(render_frames("zoom-in")))


@needs_ffmpeg
@pytest.mark.parametrize("fmt", ["matroska", "mp4", "nut"])
def test_stream_decodes_in_ffmpeg_like_the_file(fmt, tmp_path, reference):
    """The stream written to a pipe-like object holds the same H.264 frames as the .mp4 file
    of the same render: FFmpeg decodes both, from its stdin, to identical pixels."""
    sink = io.BytesIO()
    summary = render("zoom-in", output=sink, encoding=Encoding(format=fmt))
    assert summary.frames == 16 and str(summary.output) == "-"
    streamed = ffmpeg_decode(sink.getvalue())
    filed = ffmpeg_decode((render("zoom-in", output=tmp_path / "z.mp4").output).read_bytes())
    assert streamed.shape == (16, W * H * 3)
    np.testing.assert_array_equal(streamed, filed)
    # and they are the render, through H.264 at CRF 18, 4:2:0 and FFmpeg's own YUV->BGR
    # conversion: 38.1 dB measured on these frames
    assert psnr(streamed.reshape(reference.shape), reference) > 35


@needs_ffmpeg
def test_yuv4mpegpipe_holds_the_frames_converted_exactly(reference):
    """Raw frames: what FFmpeg parses from the y4m stream is OpenCV's I420 of each rendered
    frame, byte for byte (no codec in between)."""
    sink = io.BytesIO()
    render("zoom-in", output=sink, encoding=Encoding(format="y4m"))
    assert sink.getvalue().startswith(b"YUV4MPEG2 W128 H128")
    raw = ffmpeg_decode(sink.getvalue(), "yuv420p")
    expected = np.stack([cv2.cvtColor(f, cv2.COLOR_BGR2YUV_I420).ravel() for f in reference])
    np.testing.assert_array_equal(raw, expected)


@needs_ffmpeg
def test_cli_between_two_ffmpeg_processes(tmp_path):
    """ffmpeg | motionfx render -i - -o - -f y4m | ffmpeg: the raw frames at the far end are
    OpenCV's I420 of motionfx's render of the same video given as a file, byte for byte."""
    source = subprocess.run(
        [FFMPEG, "-v", "error", "-f", "lavfi", "-i", "testsrc=size=96x64:rate=10:duration=1"]
        + ["-c:v", "ffv1", "-f", "nut", "-"],
        capture_output=True,
        timeout=60,
        check=True,
    ).stdout
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    motionfx = subprocess.run(
        [sys.executable, "-m", "motionfx", "-q", "render", "zoom-in", "-i", "-", "-o", "-"]
        + ["-f", "y4m"],
        input=source,
        capture_output=True,
        timeout=300,
        env=env,
        cwd=tmp_path,
    )
    assert motionfx.returncode == 0, motionfx.stderr.decode()
    assert os.listdir(tmp_path) == []  # no folder '-', no out/
    piped = ffmpeg_decode(motionfx.stdout, "yuv420p", size=(96, 64))
    (tmp_path / "in.nut").write_bytes(source)
    frames = render_frames("zoom-in", tmp_path / "in.nut")
    expected = np.stack([cv2.cvtColor(f, cv2.COLOR_BGR2YUV_I420).ravel() for f in frames])
    assert piped.shape == (10, 96 * 64 * 3 // 2)
    np.testing.assert_array_equal(piped, expected)


def test_stdin_image_is_sniffed_and_spool_removed(tmp_path):
    image = np.random.default_rng(1).integers(0, 256, (40, 56, 3), np.uint8)
    ok, png = cv2.imencode(".png", image)
    with Spool(io.BytesIO(png.tobytes())) as spool:
        assert spool.path.suffix == ".png"
        folder = spool.folder
        frames = list(render_frames("zoom-in", io.BytesIO(png.tobytes())))
    assert not os.path.exists(folder)
    np.testing.assert_array_equal(frames, list(render_frames("zoom-in", image)))
    assert sniff_suffix(b"GIF89a....") == ".gif"
    assert sniff_suffix(b"\x1aE\xdf\xa3") == ".mkv"


def test_stdin_empty_or_too_long_is_one_line():
    with pytest.raises(InputError, match="standard input is empty"):
        Spool(io.BytesIO(b""))
    with pytest.raises(InputError, match="longer than 10 bytes"):
        Spool(io.BytesIO(b"x" * 11), max_bytes=10)


def test_stream_formats_and_codecs_refused_in_one_line():
    with pytest.raises(OutputError, match="format 'avi' cannot be streamed.*matroska, mp4"):
        render("zoom-in", output=io.BytesIO(), encoding=Encoding(format="avi"))
    with pytest.raises(OutputError, match="codec 'vp9' cannot go in a yuv4mpegpipe"):
        render("zoom-in", output=io.BytesIO(), encoding=Encoding(format="y4m", codec="vp9"))


def test_a_reader_that_leaves_is_a_broken_pipe():
    class Closed(io.RawIOBase):
        def writable(self):
            return True

        def write(self, data):
            raise BrokenPipeError(32, "Broken pipe")

    with pytest.raises(BrokenPipeError):
        render("zoom-in", output=Closed(), encoding=Encoding(format="nut"))


def test_no_clobber_and_overwrite_flags(tmp_path, capsys):
    """-n: an existing output is refused in one line, exit 2, untouched; -y (the default,
    atomic) replaces it; both at once is a usage error."""
    from motionfx.cli import main

    target = tmp_path / "z.gif"
    target.write_bytes(b"old")
    assert main(["render", "zoom-in", "-o", str(target), "-n"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"motionfx: error: {target}: already exists and overwrite is off (no-clobber)"
    assert target.read_bytes() == b"old"
    assert main(["-q", "render", "zoom-in", "-o", str(target), "-y"]) == 0
    assert target.read_bytes()[:6] == b"GIF89a"
    with pytest.raises(SystemExit) as exit_:
        main(["render", "zoom-in", "-o", str(target), "-y", "-n"])
    assert exit_.value.code == 2


def test_stream_flags_refused_in_one_line(tmp_path, capsys):
    from motionfx.cli import main

    assert main(["render", "zoom-in", "-o", "-", "--json"]) == 2
    assert main(["render", "zoom-in", "-o", str(tmp_path / "z.gif"), "-f", "nut"]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert lines == [
        "motionfx: error: --json and -o - both want standard output; drop one of them",
        "motionfx: error: --format nut is for -o - (standard output); a file's format "
        "follows its extension",
    ]
    assert os.listdir(tmp_path) == []
