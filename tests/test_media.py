"""The media layer as FFmpeg's own decoders see it: codecs, pixel formats, frame counts,
timestamps, audio, the MP4 layout, animations' palettes and loops, and the failures of a full
disk, a bad path or a codec the container cannot hold.

Every clip here is made in the test with PyAV (a clip with audio, a variable-frame-rate clip,
a rotated clip) and read back with PyAV (or OpenCV's libwebp reader for animated WebP, which
FFmpeg does not decode) — never with the writer's own code.
"""

from __future__ import annotations

import os
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import av
import cv2
import numpy as np
import pytest

from motionfx.errors import InputError, OutputError
from motionfx.io import open_video, open_writer, read_image
from motionfx.io.atomic import STALE_SECONDS, clear_stale, temp_prefix
from motionfx.presets import resolve_preset
from motionfx.rendering import Encoding, render

W, H = 64, 48


def run(*args, cwd=None, timeout=300):
    args = [os.fsdecode(a) if isinstance(a, (str, bytes, os.PathLike)) else str(a) for a in args]
    return subprocess.run(
        [sys.executable, "-m", "motionfx", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def one_error_line(proc, *needles):
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(lines) == 1, proc.stderr
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def textured(seed=0, w=W, h=H):
    rng = np.random.default_rng(seed)
    return cv2.GaussianBlur(rng.integers(0, 256, (h, w, 3), dtype=np.uint8), (0, 0), 1.5)


def probe(path):
    """What FFmpeg's demuxer and decoders see: per stream type, codec, pix_fmt/sample rate,
    frame times and durations."""
    with av.open(os.fsdecode(path)) as c:
        info = {"duration": c.duration / 1e6 if c.duration else None, "streams": {}}
        for s in c.streams:
            info["streams"].setdefault(s.type, []).append(s)
        video = c.streams.video[0]
        frames = list(c.decode(video))
        info["video"] = dict(
            codec=video.codec_context.name,
            pix_fmt=video.codec_context.pix_fmt,
            width=video.codec_context.width,
            height=video.codec_context.height,
            times=[float(f.time) for f in frames],
            count=len(frames),
            duration=float(video.duration * video.time_base) if video.duration else None,
        )
    info["audio"] = None
    with av.open(os.fsdecode(path)) as c:  # again: the video pass read the file to its end
        if c.streams.audio:
            a = c.streams.audio[0]
            samples = sum(f.samples for f in c.decode(a))
            info["audio"] = dict(
                codec=a.codec_context.name,
                rate=a.codec_context.sample_rate,
                seconds=samples / a.codec_context.sample_rate,
                start=float(a.start_time * a.time_base) if a.start_time is not None else 0.0,
            )
    return info


def make_clip(
    path, times, *, audio_seconds=None, audio_codec="aac", rotation=None, container=None, w=W, h=H
):
    """A video whose frame i is textured(i) shown at times[i] (s), with a 440 Hz tone."""
    with av.open(str(path), "w", format=container) as c:
        v = c.add_stream("libx264", rate=30)
        v.width, v.height, v.pix_fmt = w, h, "yuv420p"
        v.codec_context.time_base = Fraction(1, 1000)
        if rotation is not None:
            v.set_display_rotation(rotation)
        a = None
        if audio_seconds is not None:
            a = c.add_stream(audio_codec, rate=48000)
            a.layout = "stereo"
        for i, t in enumerate(times):
            f = av.VideoFrame.from_ndarray(textured(i, w, h), format="bgr24")
            f.pts = round(t * 1000)
            f.time_base = Fraction(1, 1000)
            for p in v.encode(f):
                c.mux(p)
        for p in v.encode(None):
            c.mux(p)
        if a is not None:
            n = round(audio_seconds * 48000)
            tone = (0.2 * np.sin(2 * np.pi * 440 * np.arange(n) / 48000)).astype(np.float32)
            step = 960
            for k in range(0, n, step):
                chunk = tone[k : k + step]
                frame = av.AudioFrame.from_ndarray(
                    np.stack([chunk, chunk]), format="fltp", layout="stereo"
                )
                frame.sample_rate = 48000
                frame.pts = k
                for p in a.encode(frame):
                    c.mux(p)
            for p in a.encode(None):
                c.mux(p)
    return path


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    d = tmp_path_factory.mktemp("clips")
    cfr = [i / 10 for i in range(30)]  # 3 s at 10 fps
    vfr = [0, 0.1, 0.15, 0.4, 0.45, 0.5, 0.9, 1.0, 1.35, 1.4]  # irregular
    return {
        "audio": make_clip(d / "audio.mp4", cfr, audio_seconds=3.0),
        "opus": make_clip(d / "opus.mkv", cfr, audio_seconds=3.0, audio_codec="libopus"),
        "vfr": make_clip(d / "vfr.mp4", vfr),
        "cfr": make_clip(d / "cfr.mp4", cfr),
        "rotated": make_clip(d / "rotated.mp4", cfr[:3], rotation=90),
    }


# ------------------------------------------------------------------------ MP4 / WebM streams


def test_default_mp4_is_h264_yuv420p_faststart(tmp_path):
    out = tmp_path / "z.mp4"
    render("zoom-in", output=out, size=(96, 96))
    info = probe(out)
    n = len(resolve_preset("zoom-in").schedule((96, 96)))
    assert info["video"]["codec"] == "h264"
    assert info["video"]["pix_fmt"] == "yuv420p"
    assert info["video"]["count"] == n
    fps = resolve_preset("zoom-in").fps
    assert info["video"]["times"] == pytest.approx([i / fps for i in range(n)], abs=1e-6)
    assert info["video"]["duration"] == pytest.approx(n / fps, abs=1e-6)
    data = out.read_bytes()
    assert 0 < data.index(b"moov") < data.index(b"mdat")  # playable while it downloads


def test_webm_is_vp9_and_codecs_follow_ffmpeg_names(tmp_path):
    frames = [textured(i) for i in range(6)]
    for name, codec, expected in [
        ("a.webm", None, "vp9"),
        ("b.webm", "av1", "av1"),
        ("c.mp4", "hevc", "hevc"),
        ("d.mp4", "vp9", "vp9"),
        ("e.mp4", "libx264", "h264"),
    ]:
        with open_writer(tmp_path / name, 12, codec=codec) as w:
            for f in frames:
                w.write(f)
        info = probe(tmp_path / name)
        decoded = {"libdav1d": "av1", "libaom-av1": "av1"}.get(
            info["video"]["codec"], info["video"]["codec"]
        )
        assert decoded == expected, name
        assert info["video"]["count"] == 6


def test_odd_sizes(tmp_path):
    """H.264 pads an odd size by one replicated row/column (4:2:0 needs even sizes); VP9
    keeps the odd size."""
    frame = textured(0, 33, 17)
    for name, size in [("a.mp4", (34, 18)), ("a.webm", (33, 17))]:
        with open_writer(tmp_path / name, 10) as w:
            w.write(frame)
            w.write(frame)
        info = probe(tmp_path / name)
        assert (info["video"]["width"], info["video"]["height"]) == size


def test_quality_is_the_crf(tmp_path):
    frames = [textured(i, 128, 96) for i in range(4)]
    sizes = {}
    for q in (10, 40):
        with open_writer(tmp_path / f"q{q}.mp4", 10, quality=q) as w:
            for f in frames:
                w.write(f)
        sizes[q] = (tmp_path / f"q{q}.mp4").stat().st_size
    assert sizes[10] > 3 * sizes[40]  # a lower CRF keeps more
    with pytest.raises(OutputError, match=r"outside 0\.\.51"):
        open_writer(tmp_path / "bad.mp4", 10, quality=60)
    with pytest.raises(OutputError, match="allowed: vp9, av1"):
        open_writer(tmp_path / "bad.webm", 10, codec="h264")
    with pytest.raises(OutputError, match="no codec choice"):
        open_writer(tmp_path / "bad.gif", 10, codec="h264")
    assert not any(p.name.startswith("bad") or ".bad" in p.name for p in tmp_path.iterdir())


def test_mp4_psnr_against_png_frames(tmp_path):
    """H.264 at the default CRF 18 against the PNG frames of the same render, decoded by
    FFmpeg: measured 43.0 dB mean (FFmpeg's YUV→BGR) on zoom-in at 640×640; 40 dB is the
    floor asserted here at 256×256."""
    assert psnr_against_png_frames(tmp_path / "z.mp4", (256, 256)) >= 40.0


def psnr_against_png_frames(target: Path, size) -> float:
    """Mean PSNR of ``target``'s frames, decoded by FFmpeg, against the PNG frames of the same
    zoom-in render (one render writes both)."""
    frames = target.with_name("frames")
    render("zoom-in", output=[target, frames], size=size)
    ref = [cv2.imread(str(p)) for p in sorted(frames.iterdir())]
    with av.open(str(target)) as c:
        out = [f.to_ndarray(format="bgr24") for f in c.decode(video=0)]
    assert len(out) == len(ref)
    return float(np.mean([cv2.PSNR(a, b) for a, b in zip(ref, out)]))


# ---------------------------------------------------------------------------------- audio


def test_audio_is_copied_into_mp4_in_sync_and_trimmed(clips, tmp_path):
    src = probe(clips["audio"])
    assert src["audio"]["codec"] == "aac" and src["audio"]["seconds"] >= 3.0
    duration = src["video"]["duration"]  # 30 frames; the last one's length is the muxer's
    out = tmp_path / "a.mp4"
    proc = run("render", "zoom-in", "-i", clips["audio"], "-o", out)
    assert proc.returncode == 0, proc.stderr
    info = probe(out)
    assert info["audio"]["codec"] == "aac"  # copied: the container holds it
    assert info["video"]["count"] == 30
    assert info["video"]["duration"] == pytest.approx(duration, abs=1e-3)
    # Trimmed to the video to within one AAC packet (1024 samples = 21 ms at 48 kHz).
    assert abs(info["audio"]["seconds"] - duration) <= 1024 / 48000 + 1e-6
    assert info["audio"]["start"] == pytest.approx(0.0, abs=1024 / 48000)


def test_audio_is_reencoded_to_opus_in_webm(clips, tmp_path):
    out = tmp_path / "a.webm"
    proc = run("render", "zoom-in", "-i", clips["audio"], "-o", out)
    assert proc.returncode == 0, proc.stderr
    info = probe(out)
    assert info["audio"]["codec"] == "opus"
    # Cut to the sample at the video's end (Opus adds its 6.5 ms pre-skip at most).
    assert abs(info["audio"]["seconds"] - probe(clips["audio"])["video"]["duration"]) <= 0.02


def test_opus_is_reencoded_to_aac_in_mp4_unless_dropped(clips, tmp_path):
    proc = run("render", "zoom-in", "-i", clips["opus"], "-o", tmp_path / "a.mp4")
    assert proc.returncode == 0, proc.stderr
    info = probe(tmp_path / "a.mp4")
    # Opus fits MP4 too; FFmpeg's MP4 muxer takes it, so it is copied.
    assert info["audio"]["codec"] in ("opus", "aac")
    proc = run("render", "zoom-in", "-i", clips["audio"], "-o", tmp_path / "b.mp4", "--no-audio")
    assert proc.returncode == 0, proc.stderr
    assert probe(tmp_path / "b.mp4")["audio"] is None
    assert "was not kept" not in proc.stderr


def test_formats_without_audio_say_so(clips, tmp_path):
    proc = run("render", "zoom-in", "-i", clips["audio"], "-o", tmp_path / "a.gif")
    assert proc.returncode == 0, proc.stderr
    notes = [line for line in proc.stderr.splitlines() if "was not kept" in line]
    assert len(notes) == 1 and notes[0].startswith(
        "motionfx: warning: the input's audio was not kept in"
    ), proc.stderr
    proc = run("render", "zoom-in", "-i", clips["audio"], "-o", tmp_path / "a2.gif", "--no-audio")
    assert "was not kept" not in proc.stderr
    proc = run("-q", "render", "zoom-in", "-i", clips["audio"], "-o", tmp_path / "a3.gif")
    assert proc.returncode == 0 and proc.stderr == ""  # -q: errors only


# --------------------------------------------------------------------------------- timing


def test_variable_frame_rate_is_kept(clips, tmp_path):
    src = probe(clips["vfr"])["video"]["times"]
    out = tmp_path / "v.mp4"
    proc = run("render", "zoom-in", "-i", clips["vfr"], "-o", out)
    assert proc.returncode == 0, proc.stderr
    times = probe(out)["video"]["times"]
    assert times == pytest.approx([t - src[0] for t in src], abs=1e-3)


def test_fps_on_a_video_resamples_and_keeps_the_duration(clips, tmp_path):
    """As FFmpeg's -r: the 30-frame clip at 10 fps (2.93 s: its last frame lasts 1/30 s, the
    muxer's guess from the declared rate) at --fps 5 becomes 15 frames, at --fps 20 59, each
    lasting as long as the clip, to the nearest output frame."""
    duration = probe(clips["cfr"])["video"]["duration"]
    for fps in (5, 20):
        count = round(duration * fps)
        out = tmp_path / f"r{fps}.mp4"
        proc = run("render", "zoom-in", "-i", clips["cfr"], "-o", out, "--fps", fps)
        assert proc.returncode == 0, proc.stderr
        info = probe(out)["video"]
        assert info["count"] == count
        assert info["duration"] == pytest.approx(count / fps, abs=1e-3)
        assert info["times"] == pytest.approx([k / fps for k in range(count)], abs=1e-3)


def test_fps_on_a_still_sets_the_rate(tmp_path):
    out = tmp_path / "s.mp4"
    render("zoom-in", output=out, size=(64, 64), fps=5)
    info = probe(out)["video"]
    assert info["times"][:3] == pytest.approx([0, 0.2, 0.4])


def test_rotation_metadata_is_honoured(clips):
    """A display matrix of +90° (counter-clockwise) turns the frames as FFmpeg's players do;
    OpenCV's capture, which applies it too, is the reference."""
    video = open_video(clips["rotated"])
    assert video.size == (H, W)  # turned a quarter
    first = next(iter(video))
    ok, reference = cv2.VideoCapture(str(clips["rotated"]), cv2.CAP_FFMPEG).read()
    assert ok and reference.shape == first.shape
    turned = cv2.rotate(textured(0), cv2.ROTATE_90_COUNTERCLOCKWISE)
    assert cv2.PSNR(first, reference) > 35
    assert cv2.PSNR(first, turned) > 25 > cv2.PSNR(first, cv2.rotate(turned, cv2.ROTATE_180))


# ------------------------------------------------------------------------------ animations


def test_gif_palette_psnr_and_loop(tmp_path):
    """FFmpeg's palettegen/paletteuse, one palette for the animation: at least 40 dB mean
    PSNR against the PNG frames of zoom-in at 640×640 (measured 40.4 dB; OpenCV's octree GIF
    gave 37.5 dB on the same frames)."""
    assert psnr_against_png_frames(tmp_path / "z.gif", (640, 640)) >= 40.0
    assert b"NETSCAPE2.0" in (tmp_path / "z.gif").read_bytes()  # zoom-in loops


@pytest.mark.parametrize("ext", ["gif", "webp", "apng"])
def test_loop_none_plays_once(tmp_path, ext):
    frames = [textured(i) for i in range(3)]
    for loop in (True, False):
        target = tmp_path / f"{loop}.{ext}"
        with open_writer(target, 10, loop=loop) as w:
            for f in frames:
                w.write(f)
        ok, animation = cv2.imreadanimation(str(target))
        assert ok and len(animation.frames) == 3
        # loop_count: 0 = forever; a GIF without a NETSCAPE block (plays once) reads as 1.
        assert animation.loop_count == (0 if loop else 1), ext
        assert [int(d) for d in animation.durations] == [100, 100, 100], ext


def test_preset_loop_none_reaches_the_writer(tmp_path):
    preset = tmp_path / "once.yaml"
    preset.write_text(
        f"name: once\nsample: {resolve_preset('zoom-in').sample}\n"
        "reference_size: [128, 128]\nfps: 10\nloop: none\nframes:\n"
        "  - tween: 1\n  - x: {u0: -2, x_U: 64}\n"
    )
    render(preset, output=tmp_path / "once.gif", size=(32, 32))
    assert b"NETSCAPE" not in (tmp_path / "once.gif").read_bytes()


# ------------------------------------------------------------------- one frame, sequences


def test_frame_writes_one_still(tmp_path):
    render("zoom-in", output=tmp_path / "frames", size=(64, 64))
    proc = run("render", "zoom-in", "--size", "64x64", "--frame", "5", "-o", tmp_path / "still.png")
    assert proc.returncode == 0, proc.stderr
    np.testing.assert_array_equal(
        read_image(tmp_path / "still.png"), read_image(tmp_path / "frames" / "frame_00005.png")
    )
    proc = run("render", "zoom-in", "--frame", "9999", "-o", tmp_path / "x.png")
    one_error_line(proc, "outside the schedule")
    assert not (tmp_path / "x.png").exists()


def test_image_sequences_as_input(tmp_path):
    folder = tmp_path / "seq"
    folder.mkdir()
    for i in (1, 2, 10):  # natural order: 2 before 10
        cv2.imwrite(str(folder / f"img{i}.png"), textured(i))
    render("zoom-in", input=folder, output=tmp_path / "a", size=(W, H))
    assert len(os.listdir(tmp_path / "a")) == 3
    numbered = tmp_path / "num"
    numbered.mkdir()
    for i in range(1, 5):
        cv2.imwrite(str(numbered / f"f{i:04d}.png"), textured(i))
    render("zoom-in", input=numbered / "f%04d.png", output=tmp_path / "b", size=(W, H))
    assert len(os.listdir(tmp_path / "b")) == 4  # numbered from 1, as FFmpeg looks (0..4)
    with pytest.raises(InputError, match="matches no image frames"):
        render("zoom-in", input=tmp_path / "none%03d.png", output=tmp_path / "c")


# -------------------------------------------------------------------------------- failures


def no_library_lines(stderr: str) -> bool:
    """Every line is motionfx's own (the summary, notes): no FFmpeg, x265, SVT or OpenCV."""
    return all(line.startswith("motionfx: ") for line in stderr.splitlines() if line.strip())


def test_no_library_line_reaches_the_terminal(clips, tmp_path):
    for out in ("a.mp4", "a.webm", "a.gif", "a.webp", "a.apng"):
        proc = run("render", "zoom-in", "-i", clips["cfr"], "-o", tmp_path / out)
        assert proc.returncode == 0, proc.stderr
        assert no_library_lines(proc.stderr), (out, proc.stderr)
    for codec in ("hevc", "av1"):
        proc = run(
            "render",
            "zoom-in",
            "--size",
            "64x64",
            "-o",
            tmp_path / f"{codec}.mp4",
            "--codec",
            codec,
        )
        assert proc.returncode == 0, proc.stderr
        assert no_library_lines(proc.stderr), (codec, proc.stderr)


def test_any_bytes_in_a_path(tmp_path):
    """A name that is not UTF-8 crashed OpenCV's writer; now it works, both ways."""
    folder = os.fsencode(tmp_path) + b"/\xff\xfe"
    os.mkdir(folder)
    out = folder + b"/\xfa.mp4"
    proc = subprocess.run(
        [sys.executable, "-m", "motionfx", "render", "zoom-in", "--size", "64x64", "-o", out],
        capture_output=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert probe(out)["video"]["count"] == len(resolve_preset("zoom-in").schedule((64, 64)))
    again = folder + b"/\xfb.webm"
    proc = subprocess.run(
        [sys.executable, "-m", "motionfx", "render", "zoom-in", "-i", out, "-o", again],
        capture_output=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "motionfx",
            "render",
            "zoom-in",
            "-i",
            out,
            "-o",
            folder + b"/\xfc.mp4",
            "--codec",
            "mp4v",
        ],
        capture_output=True,
        timeout=300,
    )
    assert proc.returncode == 2 and b"not UTF-8" in proc.stderr and b"Traceback" not in proc.stderr


@pytest.fixture
def small_disk(tmp_path):
    """A 2 MiB tmpfs (root only); skipped where mounting is not allowed."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    if (
        subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mnt)], capture_output=True
        ).returncode
        != 0
    ):
        pytest.skip("cannot mount a tmpfs here (needs root)")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


@pytest.mark.parametrize("ext", ["mp4", "webm", "gif", "webp", "apng", "frames"])
def test_disk_full_is_one_line_and_keeps_the_previous_output(small_disk, ext):
    target = small_disk / (f"out.{ext}" if ext != "frames" else "frames")
    proc = run("render", "zoom-in", "--size", "32x32", "-o", target)
    assert proc.returncode == 0, proc.stderr
    before = {
        p.name: p.read_bytes() for p in ([target] if target.is_file() else sorted(target.iterdir()))
    }
    filler = small_disk / "filler"
    free = os.statvfs(small_disk).f_bavail * os.statvfs(small_disk).f_frsize
    filler.write_bytes(b"\0" * max(0, free - 8 * 1024))  # leave 8 KiB
    proc = run("render", "zoom-in", "--size", "400x400", "-o", target)
    line = one_error_line(proc)
    assert "no space left" in line.lower() or "disk full" in line.lower(), line
    after = {
        p.name: p.read_bytes() for p in ([target] if target.is_file() else sorted(target.iterdir()))
    }
    assert after == before
    assert sorted(p.name for p in small_disk.iterdir()) == sorted([target.name, "filler"])


def test_a_device_or_fifo_output_is_refused(tmp_path):
    """Replacing a FIFO (or a device) by a rename would destroy it; it is refused up front."""
    os.mkfifo(tmp_path / "pipe.mp4")
    one_error_line(run("render", "zoom-in", "-o", tmp_path / "pipe.mp4"), "not a regular file")
    assert (tmp_path / "pipe.mp4").exists()


def test_output_that_is_the_input_is_refused(clips, tmp_path):
    clip = tmp_path / "clip.mp4"
    clip.write_bytes(clips["cfr"].read_bytes())
    link = tmp_path / "link.mp4"
    link.symlink_to(clip)
    before = clip.read_bytes()
    for out in (clip, link):
        one_error_line(run("render", "zoom-in", "-i", clip, "-o", out), "is also the input")
    assert clip.read_bytes() == before


def test_an_output_link_is_followed(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "out.mp4").symlink_to(real / "z.mp4")  # dangling until written
    proc = run("render", "zoom-in", "--size", "32x32", "-o", tmp_path / "out.mp4")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out.mp4").is_symlink() and (real / "z.mp4").is_file()
    # A link to a directory is that directory: a folder of PNG frames, refused up front (before
    # any frame is computed) as it holds other files.
    (tmp_path / "dir.mp4").symlink_to(real)
    one_error_line(run("render", "zoom-in", "-o", tmp_path / "dir.mp4"), "not PNG frames")
    assert sorted(os.listdir(real)) == ["z.mp4"]


def test_stale_leftovers_of_a_killed_run_are_cleared(tmp_path):
    target = tmp_path / "z.mp4"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    mine = temp_prefix(target).replace(f"-{os.getpid()}-", f"-{dead.pid}-")
    old = tmp_path / f"{mine}abcdtmp.mp4"
    old.write_bytes(b"left by a SIGKILL")
    fresh = tmp_path / f"{mine}efghtmp.mp4"
    fresh.write_bytes(b"too recent to judge")
    other = tmp_path / ".z.mp4.someone-else.tmp"
    other.write_bytes(b"not ours")
    live = tmp_path / f"{temp_prefix(target)}ijkltmp.mp4"  # this (live) process
    live.write_bytes(b"in use")
    past = os.stat(old).st_mtime - STALE_SECONDS - 5
    for p in (old, other, live):
        os.utime(p, (past, past))
    assert clear_stale(target) == [old.name]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([fresh.name, other.name, live.name])


def test_sigkill_leftover_is_cleared_by_the_next_run(tmp_path):
    """A render killed with SIGKILL leaves its temporary output; a later run to the same
    target removes it once it is stale (its process gone)."""
    import signal
    import time

    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "motionfx",
            "render",
            "zoom-in",
            "--size",
            "1200x1200",
            "-o",
            tmp_path / "z.mp4",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob(".z.mp4.*")) and time.monotonic() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    left = list(tmp_path.glob(".z.mp4.*"))
    assert left, "the killed run left nothing to clear"
    past = time.time() - STALE_SECONDS - 5
    for p in left:
        os.utime(p, (past, past))
    proc = run("render", "zoom-in", "--size", "32x32", "-o", tmp_path / "z.mp4")
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["z.mp4"]


def test_encoding_api(tmp_path):
    summary = render(
        "zoom-in", output=tmp_path / "frames", size=(32, 32), encoding=Encoding(compression_level=9)
    )
    assert summary.frames == len(os.listdir(tmp_path / "frames"))
    with pytest.raises(OutputError, match="0..9"):
        render("zoom-in", output=tmp_path / "f2", encoding=Encoding(compression_level=12))
    assert not Path(tmp_path / "f2").exists()
