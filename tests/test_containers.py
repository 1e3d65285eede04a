"""FFmpeg's habits in the outputs (issue 24): ``.mov`` and ``.mkv`` files, ``--pix-fmt
yuv420p10le``, and an input's colour properties carried through, each judged by FFmpeg and
ffprobe reading what motionfx wrote (not by motionfx's own reader).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest

from motionfx import open_video, open_writer, render, render_frames
from motionfx.errors import OutputError
from motionfx.rendering.pipeline import Encoding

FFMPEG, FFPROBE = shutil.which("ffmpeg"), shutil.which("ffprobe")
if FFMPEG is None and os.environ.get("MOTIONFX_REQUIRE_FFMPEG") == "1":
    raise RuntimeError("MOTIONFX_REQUIRE_FFMPEG=1 but there is no ffmpeg on PATH")
pytestmark = pytest.mark.skipif(FFMPEG is None or FFPROBE is None, reason="no ffmpeg/ffprobe")


def run(*args: str) -> bytes:
    return subprocess.run(args, capture_output=True, timeout=120, check=True).stdout


def probe(path: Path) -> dict:
    out = run(
        FFPROBE, "-v", "error", "-count_frames", "-show_entries",
        "format=format_name:stream=codec_type,codec_name,nb_read_frames,pix_fmt,color_space,"
        "color_primaries,color_transfer,color_range,duration", "-of", "json", str(path),
    )  # fmt: skip
    data = json.loads(out)
    streams = {s["codec_type"]: s for s in data["streams"]}
    return {"format": data["format"]["format_name"], **streams}


def decode(path: Path, pix_fmt: str, dtype=np.uint8, frames: int | None = None) -> np.ndarray:
    limit = [] if frames is None else ["-frames:v", str(frames)]
    raw = run(FFMPEG, "-v", "error", "-i", str(path), *limit, "-f", "rawvideo",
              "-pix_fmt", pix_fmt, "-")  # fmt: skip
    return np.frombuffer(raw, dtype)


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0**2 / mse)


@pytest.fixture(scope="module")
def clip(tmp_path_factory) -> Path:
    """FFmpeg's testsrc2, 64×48 at 25 fps for 0.8 s, H.264 with an AAC sine."""
    path = tmp_path_factory.mktemp("containers") / "clip.mp4"
    run(
        FFMPEG, "-v", "error", "-f", "lavfi", "-i", "testsrc2=size=64x48:rate=25:duration=0.8",
        "-f", "lavfi", "-i", "sine=frequency=440:duration=0.8:sample_rate=48000",
        "-c:v", "libx264", "-pix_fmt", "yuv420p", "-c:a", "aac", "-shortest", str(path),
    )  # fmt: skip
    return path


@pytest.mark.parametrize(
    "suffix, codec, muxer",
    [(".mov", None, "mov"), (".mkv", None, "matroska"), (".mkv", "vp9", "matroska")],
)
def test_mov_and_mkv_are_what_ffprobe_says_and_ffmpeg_decodes(clip, tmp_path, suffix, codec, muxer):
    # One frame stream written to the new container and to the one that is already checked
    # (.mp4 for H.264, .webm for VP9): the same encoder on the same frames.
    out, known = tmp_path / f"out{suffix}", tmp_path / ("known.webm" if codec else "known.mp4")
    render("zoom-in", clip, [out, known], encoding=Encoding(codec=codec))
    info = probe(out)
    assert muxer in info["format"].split(","), info["format"]
    assert info["video"]["codec_name"] == (codec or "h264")
    assert int(info["video"]["nb_read_frames"]) == 20
    assert info["audio"]["codec_name"] == "aac"  # the input's, copied: both containers hold it
    decoded = decode(out, "bgr24")
    assert decoded.size == 20 * 48 * 64 * 3
    assert np.array_equal(decoded, decode(known, "bgr24"))
    # and near motionfx's uncompressed frames (testsrc2's saturated colour edges at 64×48
    # lose their chroma in 4:2:0: measured 24.6 dB for H.264 CRF 18, as the .mp4 on main)
    reference = np.stack(list(render_frames("zoom-in", clip)))
    assert psnr(decoded.reshape(reference.shape), reference) > 20


def test_a_codec_the_container_cannot_hold_is_one_line(tmp_path):
    with pytest.raises(OutputError, match=r"codec 'vp9' cannot go in a \.mov file; allowed: h264"):
        render("zoom-in", None, tmp_path / "x.mov", encoding=Encoding(codec="vp9"))
    assert not any(tmp_path.iterdir())


RAMP = np.linspace(0, 65535, 1024).round()  # a 16-bit ramp: 1024 distinct values


@pytest.fixture(scope="module")
def ramp(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("ramp") / "ramp16.png"
    image = np.repeat(np.repeat(RAMP.astype(np.uint16)[None, :, None], 16, 0), 3, 2)
    assert cv2.imwrite(str(path), image)
    return path


@pytest.mark.parametrize("codec", ["hevc", "av1"])
def test_ten_bit_output_keeps_more_than_eight_bits_of_a_16_bit_ramp(ramp, tmp_path, codec):
    # zoom-in's first frame is the identity: the ramp as it was, kept to 10 bits.
    out = tmp_path / f"ramp-{codec}.mkv"
    render("zoom-in", ramp, out, encoding=Encoding(codec=codec, pix_fmt="yuv420p10le"))
    assert probe(out)["video"]["pix_fmt"] == "yuv420p10le"
    luma = decode(out, "gray16le", np.uint16, frames=1).reshape(16, 1024)[8]
    rgb = decode(out, "rgb48le", np.uint16, frames=1).reshape(16, 1024, 3)[8]
    # 8 bits of limited-range luma hold at most 220 values; measured 826 (hevc), 852 (av1).
    assert len(np.unique(luma)) > 600
    # RMS error against the ramp in 16-bit units: measured 43 (hevc CRF 20), 77 (av1 CRF 30);
    # the same encoders at 8 bits (the control below): 466 and 439.
    error = np.sqrt(np.mean((rgb.astype(float) - RAMP[:, None]) ** 2))
    assert error < 120, error
    # The same ramp in the default 8-bit output: the control, at most 220 values.
    eight = tmp_path / f"ramp-{codec}-8.mkv"
    render("zoom-in", ramp, eight, encoding=Encoding(codec=codec))
    assert (
        len(np.unique(decode(eight, "gray16le", np.uint16, frames=1)[8 * 1024 : 9 * 1024])) <= 220
    )
    rgb8 = decode(eight, "rgb48le", np.uint16, frames=1).reshape(16, 1024, 3)[8]
    error8 = np.sqrt(np.mean((rgb8.astype(float) - RAMP[:, None]) ** 2))
    assert error8 > 3 * error, (error8, error)


def test_sixteen_bit_png_frames_are_kept_and_ten_bit_limits_are_one_line(ramp, tmp_path):
    render("zoom-in", ramp, tmp_path / "frames")
    first = cv2.imread(str(tmp_path / "frames" / "frame_00000.png"), cv2.IMREAD_UNCHANGED)
    assert first.dtype == np.uint16 and np.array_equal(first[8, :, 1], RAMP.astype(np.uint16))
    with pytest.raises(OutputError, match="h264 is not written as yuv420p10le"):
        render("zoom-in", ramp, tmp_path / "x.mp4", encoding=Encoding(pix_fmt="yuv420p10le"))
    with pytest.raises(OutputError, match="no yuv420p10le|pixel format"):
        # PyAV's bundled libvpx is built without high bit depth (its formats say so)
        render("zoom-in", ramp, tmp_path / "x.webm", encoding=Encoding(pix_fmt="yuv420p10le"))
    with pytest.raises(OutputError, match="no pixel format choice"):
        render("zoom-in", ramp, tmp_path / "x.gif", encoding=Encoding(pix_fmt="yuv420p10le"))


@pytest.fixture(scope="module", params=["tv", "pc"])
def chart(tmp_path_factory, request) -> Path:
    """FFmpeg's colour chart (24 flat 32×32 patches, in the RGB gamut) converted by FFmpeg with
    the BT.709 matrix to limited ("tv") or full ("pc") range 4:2:0, tagged BT.709 throughout,
    losslessly coded."""
    path = tmp_path_factory.mktemp("bt709") / f"chart-{request.param}.mkv"
    run(
        FFMPEG, "-v", "error", "-f", "lavfi",
        "-i", "colorchart=patch_size=32x32:preset=reference:duration=0.2:rate=10",
        "-vf", f"scale=out_color_matrix=bt709:out_range={request.param},format=yuv420p",
        "-c:v", "libx264", "-qp", "0", "-colorspace", "bt709", "-color_primaries", "bt709",
        "-color_trc", "bt709", "-color_range", request.param, str(path),
    )  # fmt: skip
    return path


def yuv_gaps(a: np.ndarray, b: np.ndarray, w: int = 192, h: int = 128):
    """Largest |a - b| of Y, U and V inside the patches (4 luma pixels in from each edge),
    and over the whole frame."""
    inside = np.zeros((h, w), bool)
    for r in range(0, h, 32):
        for c in range(0, w, 32):
            inside[r + 4 : r + 28, c + 4 : c + 28] = True
    d = np.abs(a.astype(int) - b.astype(int))
    y, u, v = d[: w * h].reshape(h, w), d[w * h : w * h * 5 // 4], d[w * h * 5 // 4 :]
    u, v = u.reshape(h // 2, w // 2), v.reshape(h // 2, w // 2)
    small = inside[::2, ::2]
    return max(y[inside].max(), u[small].max(), v[small].max()), int(d.max())


def test_a_bt709_pattern_round_trips_within_one_level_with_its_tags(chart, tmp_path):
    out = tmp_path / "out.mkv"
    render("zoom-in", chart, out, encoding=Encoding(quality=0))  # CRF 0: lossless H.264
    video = probe(out)["video"]
    assert (video["color_space"], video["color_primaries"], video["color_transfer"]) == (
        "bt709",
        "bt709",
        "bt709",
    )
    assert video["color_range"] == probe(chart)["video"]["color_range"]
    source = decode(chart, "yuv420p", frames=1)
    inside, whole = yuv_gaps(source, decode(out, "yuv420p", frames=1))
    # Measured (both ranges): 1 inside the patches, 2 at their edges (the chroma of 4:2:0 upsampled to BGR
    # and averaged back blurs across a patch edge).
    assert inside <= 1 and whole <= 2, (inside, whole)
    # The control: the same BGR frames written with BT.601's matrix (what motionfx did before
    # it carried colour) land several levels away inside the patches.
    with open_video(chart) as reader, open_writer(tmp_path / "601.mkv", 10, quality=0) as writer:
        writer.write(next(iter(reader)))
    assert probe(tmp_path / "601.mkv")["video"]["color_space"] == "smpte170m"
    assert yuv_gaps(source, decode(tmp_path / "601.mkv", "yuv420p", frames=1))[0] > 5
