"""The chunked render of one long video (``render --workers`` / ``--scheduler``) against the
one-process render of the same input, both decoded by FFmpeg's own decoders (PyAV).

The input is made here: 3 s of a panning texture at 30 fps, a key frame every 0.5 s (15
frames), with an AAC tone. Exactly equal between the two renders: frame count, every frame's
timestamp, the time base, the duration, the audio's codec; the frames themselves are equal
exactly before encoding (every range rendered to PNG frames against the one-process PNG
frames), and after H.264 at the same CRF to the tolerance measured (a segment starts with a
key frame where the one-process encode has a predicted frame, and x264's lookahead sees
another future near a segment's end): 34.8 dB PSNR at the worst frame, 38.0 dB the median, 5
of the 90 frames identical, on this clip.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from fractions import Fraction
from pathlib import Path

import av
import cv2
import numpy as np
import pytest

from motionfx.io.segments import KeyFrames, Range, plan_ranges, scan_key_frames
from motionfx.presets import resolve_preset
from motionfx.rendering import Encoding, render
from motionfx.rendering.chunked import render_range

from .test_media import one_error_line

FPS, GOP, SECONDS, W, H = 30, 15, 3.0, 96, 64
TB = Fraction(1, 15360)  # the time base of FFmpeg's own MP4 encodes at 30 fps


def run(*args, env=None, timeout=240):
    args = [os.fspath(a) if isinstance(a, os.PathLike) else str(a) for a in args]
    return subprocess.run(
        [sys.executable, "-m", "motionfx", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )


def textured(seed, w, h):
    rng = np.random.default_rng(seed)
    return cv2.GaussianBlur(rng.integers(0, 256, (h, w, 3), dtype=np.uint8), (0, 0), 1.5)


def make_clip(path):
    """A panning texture, H.264 with a closed group every GOP frames, and a 440 Hz AAC tone."""
    base = textured(0, W + 40, H)
    with av.open(str(path), "w") as c:
        v = c.add_stream("libx264", rate=FPS)
        v.width, v.height, v.pix_fmt = W, H, "yuv420p"
        v.codec_context.time_base = TB
        v.options = {"x264-params": f"keyint={GOP}:min-keyint={GOP}:scenecut=0"}
        a = c.add_stream("aac", rate=48000)
        a.layout = "stereo"
        for i in range(round(SECONDS * FPS)):
            f = av.VideoFrame.from_ndarray(
                np.ascontiguousarray(base[:, i % 40 : i % 40 + W]), format="bgr24"
            )
            f.pts, f.time_base = round(i / FPS / TB), TB
            for p in v.encode(f):
                c.mux(p)
        for p in v.encode(None):
            c.mux(p)
        n = round(SECONDS * 48000)
        tone = (0.2 * np.sin(2 * np.pi * 440 * np.arange(n) / 48000)).astype(np.float32)
        for k in range(0, n, 960):
            chunk = tone[k : k + 960]
            frame = av.AudioFrame.from_ndarray(
                np.stack([chunk, chunk]), format="fltp", layout="stereo"
            )
            frame.sample_rate, frame.pts = 48000, k
            for p in a.encode(frame):
                c.mux(p)
        for p in a.encode(None):
            c.mux(p)
    return path


def make_resized(path, fps=10, n=20, sizes=((64, 48), (80, 48))):
    """A VP9 .webm whose frames are 64×48 for 1 s, then 80×48 from a key frame on: one range
    of it cannot be rendered (every frame of an output has one size)."""
    with av.open(str(path), "w", format="webm") as c:
        out = c.add_stream("libvpx-vp9", rate=fps)
        out.width, out.height, out.pix_fmt = sizes[0][0], sizes[0][1], "yuv420p"
        k = 0
        for w, h in sizes:
            enc = av.CodecContext.create("libvpx-vp9", "w")
            enc.width, enc.height, enc.pix_fmt = w, h, "yuv420p"
            enc.time_base = Fraction(1, fps)
            enc.options = {"deadline": "realtime", "cpu-used": "8", "lag-in-frames": "0"}
            enc.open()
            for _ in range(n // len(sizes)):
                f = av.VideoFrame.from_ndarray(textured(k, w, h), format="bgr24")
                f = f.reformat(format="yuv420p")
                f.pts, f.time_base = k, Fraction(1, fps)
                k += 1
                for p in enc.encode(f):
                    p.stream = out
                    c.mux(p)
            for p in enc.encode(None):
                p.stream = out
                c.mux(p)
    return path


def decoded(path):
    """What FFmpeg sees: video time base, frames (pts, BGR), key-frame pts, video duration,
    and the audio's codec, seconds decoded and start."""
    with av.open(os.fspath(path)) as c:
        v = c.streams.video[0]
        frames = [(f.pts, f.to_ndarray(format="bgr24")) for f in c.decode(v)]
        info = dict(
            time_base=v.time_base,
            frames=frames,
            duration=v.duration * v.time_base if v.duration else None,
        )
    with av.open(os.fspath(path)) as c:
        packets = [p for p in c.demux(video=0) if p.pts is not None]
        info["keys"] = [p.pts for p in packets if p.is_keyframe]
        info["packets"] = sorted((p.pts, p.duration) for p in packets)  # display order
    with av.open(os.fspath(path)) as c:
        a = c.streams.audio[0]
        samples = sum(f.samples for f in c.decode(a))
        info["audio"] = dict(
            codec=a.codec_context.name,
            seconds=samples / a.codec_context.sample_rate,
            start=float(a.start_time * a.time_base) if a.start_time is not None else 0.0,
        )
    return info


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    return make_clip(tmp_path_factory.mktemp("chunked") / "long.mp4")


# ------------------------------------------------------------------- cuts, ranges, frames


def test_key_frames_are_read_from_packets_and_ranges_balance(clip):
    keys = scan_key_frames(clip)
    n = round(SECONDS * FPS)
    assert keys.time_base == TB
    assert keys.pts == tuple(round(i / FPS / TB) for i in range(n))
    assert keys.cuts == tuple(range(0, n, GOP))  # every closed group, B-frames or not
    ranges = plan_ranges(keys, 4)
    assert [r.index for r in ranges] == [0, 15, 45, 60]  # 6 groups in 4 ranges: 15 or 30
    assert sum(r.count for r in ranges) == n
    assert all(r.index in keys.cuts for r in ranges)
    assert [r.stop for r in ranges[:-1]] == [r.start for r in ranges[1:]]
    assert ranges[-1].stop is None
    assert len(plan_ranges(keys, 1)) == 1
    assert plan_ranges(KeyFrames(TB, (0, 1, 2, 3), (0,)), 4) == [Range(0, 4, 0, None)]


@pytest.mark.parametrize(
    "name, size", [("zoom-in", None), ("zoom-in", (48, 32)), ("both-eyes", None)]
)
def test_every_range_renders_exactly_the_frames_of_the_one_process_render(
    clip, tmp_path, name, size
):
    """Before encoding, the chunked render is the one-process render: each range rendered to
    PNG frames (no codec) gives, concatenated, exactly the one-process PNG frames, each with
    its schedule entry (the preset's schedule is shorter than the video, so it repeats);
    both-eyes: two layers in regions, composited in the ranges too."""
    preset = resolve_preset(name)
    assert len(preset.schedule((W, H))) < round(SECONDS * FPS)
    render(preset, clip, tmp_path / "single", size=size)
    single = [cv2.imread(str(p)) for p in sorted((tmp_path / "single").iterdir())]
    keys = scan_key_frames(clip)
    chunked = []
    for i, part in enumerate(plan_ranges(keys, 4)):
        n, _ = render_range(
            preset,
            clip,
            part,
            tmp_path / f"range{i}",
            tmp_path / "out",
            method=preset.method,
            size=size,
            frame_size=size or (W, H),
            max_pixels=None,
            encoding=Encoding(),
            rate=FPS,
            end=None,
        )
        assert n == part.count
        chunked += [cv2.imread(str(p)) for p in sorted((tmp_path / f"range{i}").iterdir())]
    assert len(chunked) == len(single) == round(SECONDS * FPS)
    assert all(np.array_equal(a, b) for a, b in zip(chunked, single))
    assert not np.array_equal(single[1], single[1 + GOP])  # the frames do differ


def test_chunked_mp4_equals_the_one_process_render(clip, tmp_path):
    single, chunked = tmp_path / "single.mp4", tmp_path / "chunked.mp4"
    render("zoom-in", clip, single)
    proc = run("render", "zoom-in", "-i", clip, "-o", chunked, "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.count("\n") <= 1 and "Traceback" not in proc.stderr
    a, b = decoded(single), decoded(chunked)
    assert b["time_base"] == a["time_base"]
    assert len(b["frames"]) == len(a["frames"]) == round(SECONDS * FPS)
    assert [t for t, _ in b["frames"]] == [t for t, _ in a["frames"]]  # every timestamp
    assert b["duration"] == a["duration"] == Fraction(3)
    # Continuous across the joins: each frame lasts up to the next, the last to the end.
    assert b["packets"] == a["packets"]
    ends = [pts + d for pts, d in b["packets"]]
    assert ends[:-1] == [pts for pts, _ in b["packets"][1:]]
    assert ends[-1] * a["time_base"] == 3
    # It was cut: a segment starts with a key frame at each range's first frame (4 ranges
    # for 2 workers, at frames 15, 45 and 60); the one-process encode has its own.
    cuts = [round(Fraction(k, FPS) / a["time_base"]) for k in (15, 45, 60)]
    assert set(cuts) <= set(b["keys"]) and not set(cuts) <= set(a["keys"])
    psnr = [cv2.PSNR(x, y) for (_, x), (_, y) in zip(a["frames"], b["frames"])]
    assert min(psnr) > 30.0 and np.median(psnr) > 36.0  # measured 34.8 and 38.0 dB
    # The audio: the same stream (AAC, copied), trimmed to the video within one packet.
    assert b["audio"]["codec"] == a["audio"]["codec"] == "aac"
    assert abs(b["audio"]["seconds"] - a["audio"]["seconds"]) <= 1024 / 48000 + 1e-9
    assert abs(b["audio"]["seconds"] - SECONDS) <= 1024 / 48000 + 1e-9
    assert b["audio"]["start"] == pytest.approx(a["audio"]["start"], abs=1e-9)
    data = chunked.read_bytes()
    assert 0 < data.index(b"moov") < data.index(b"mdat")  # faststart, as the single render
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chunked.mp4", "single.mp4"]


def test_chunked_webm_reencodes_the_audio_once(clip, tmp_path):
    single, chunked = tmp_path / "single.webm", tmp_path / "chunked.webm"
    render("zoom-in", clip, single)
    proc = run("render", "zoom-in", "-i", clip, "-o", chunked, "--workers", "2", "-q")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    a, b = decoded(single), decoded(chunked)
    assert [t for t, _ in b["frames"]] == [t for t, _ in a["frames"]]
    assert b["packets"] == a["packets"]  # the durations of the WebM track's default, too
    psnr = [cv2.PSNR(x, y) for (_, x), (_, y) in zip(a["frames"], b["frames"])]
    assert min(psnr) > 28.0 and np.median(psnr) > 33.0  # VP9: measured 31.7 and 35.3 dB
    assert b["audio"]["codec"] == a["audio"]["codec"] == "opus"  # AAC cannot go in WebM
    assert b["audio"]["seconds"] == pytest.approx(a["audio"]["seconds"], abs=0.02)


# --------------------------------------------------------------- a cluster of its own


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_against_a_scheduler_started_as_its_own_process(clip, tmp_path):
    """``dask scheduler`` and ``dask worker`` as separate processes on 127.0.0.1, the address
    given through MOTIONFX_SCHEDULER; both are stopped by this test whatever happens."""
    dask = Path(sys.executable).with_name("dask")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = tmp_path / "logs"
    logs.mkdir()
    procs = []
    scheduler_log, worker_log = open(logs / "scheduler.log", "w"), open(logs / "worker.log", "w")
    try:
        procs.append(
            subprocess.Popen(
                [
                    dask,
                    "scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    str(port),
                    "--no-dashboard",
                    "--dashboard-address",
                    "127.0.0.1:0",
                ],
                stdout=subprocess.DEVNULL,
                stderr=scheduler_log,
            )
        )
        procs.append(
            subprocess.Popen(
                [
                    dask,
                    "worker",
                    address,
                    "--host",
                    "127.0.0.1",
                    "--nthreads",
                    "1",
                    "--nworkers",
                    "1",
                    "--no-dashboard",
                    "--death-timeout",
                    "60",
                ],
                stdout=subprocess.DEVNULL,
                stderr=worker_log,
                env={**os.environ, "MOTIONFX_THREADS": "1"},
            )
        )
        from distributed import Client

        deadline = time.monotonic() + 60
        with Client(address, timeout=60, set_as_default=False) as client:
            while not client.nthreads() and time.monotonic() < deadline:
                time.sleep(0.2)
            assert client.nthreads(), "the worker did not join within 60 s"
        out = tmp_path / "out" / "remote.mp4"
        proc = run("render", "zoom-in", "-i", clip, "-o", out, env={"MOTIONFX_SCHEDULER": address})
        assert proc.returncode == 0, proc.stderr
        single = tmp_path / "single.mp4"
        render("zoom-in", clip, single)
        a, b = decoded(single), decoded(out)
        assert [t for t, _ in b["frames"]] == [t for t, _ in a["frames"]]
        assert len(b["keys"]) > len(a["keys"])  # cut (2 ranges for one worker thread)
        assert b["audio"]["codec"] == "aac"
        assert os.listdir(tmp_path / "out") == ["remote.mp4"]
    finally:
        for p in procs:
            p.kill()
        for p in procs:
            p.wait(timeout=30)
        scheduler_log.close()
        worker_log.close()


# ------------------------------------------------------------------------------ failures


def test_a_failing_worker_is_one_line_and_leaves_the_previous_output(tmp_path):
    """The second half of this video has another frame size: the worker that renders it
    fails as the one-process render does, and nothing of the chunked render remains."""
    source = make_resized(tmp_path / "resized.webm")
    previous = tmp_path / "out.mp4"
    previous.write_bytes(b"previous output")
    alone = run("render", "zoom-in", "-i", source, "-o", previous)
    expected = one_error_line(alone, "frame 10 is 80×48", "started at 64×48")
    proc = run("render", "zoom-in", "-i", source, "-o", previous, "--workers", "2")
    assert one_error_line(proc) == expected
    assert previous.read_bytes() == b"previous output"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.mp4", "resized.webm"]


@pytest.mark.parametrize(
    "extra, needles",
    [
        (["-o", "{d}/x.gif"], ["x.gif", "writes .mp4 or .webm, not .gif"]),
        (["-o", "{d}/x.mp4", "--fps", "10"], ["--fps resamples"]),
        (["-o", "{d}/x.mp4", "--codec", "mp4v"], ["stream copy", "mp4v"]),
        (["-o", "{d}/x.mp4", "--scheduler", "nowhere"], ["--scheduler", "'nowhere'"]),
    ],
)
def test_what_a_chunked_render_refuses(clip, tmp_path, extra, needles):
    extra = [e.format(d=tmp_path) for e in extra]
    workers = [] if "--scheduler" in extra else ["--workers", "2"]
    proc = run("render", "zoom-in", "-i", clip, *extra, *workers, timeout=60)
    one_error_line(proc, *needles)
    assert list(tmp_path.iterdir()) == []


def test_bad_input_and_no_clobber_fail_before_any_work(clip, tmp_path):
    proc = run("render", "zoom-in", "-i", tmp_path / "missing.mp4", "-o", tmp_path / "x.mp4",
               "--workers", "2", timeout=60)  # fmt: skip
    one_error_line(proc, "missing.mp4", "no such file")
    existing = tmp_path / "x.mp4"
    existing.write_bytes(b"kept")
    proc = run("render", "zoom-in", "-i", clip, "-o", existing, "--workers", "2", "--no-clobber",
               timeout=60)  # fmt: skip
    one_error_line(proc, "x.mp4", "no-clobber")
    assert existing.read_bytes() == b"kept" and os.listdir(tmp_path) == ["x.mp4"]


def test_a_still_input_ignores_the_flags(tmp_path):
    """A still image has no time ranges: --workers renders it as without (no cluster)."""
    assert run("render", "zoom-in", "-o", tmp_path / "a.gif").returncode == 0
    proc = run("render", "zoom-in", "-o", tmp_path / "b.gif", "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "a.gif").read_bytes() == (tmp_path / "b.gif").read_bytes()
