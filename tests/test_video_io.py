"""Tests of motionfx.video_io: image reading, video reading, atomic animation writers.

Every image here is tiny (at most 48×32), so the whole file runs in a couple of seconds.
"""

from __future__ import annotations

import gc
import os
import re
import struct

import cv2
import numpy as np
import pytest

from motionfx.errors import InputError, OutputError
from motionfx.io import (
    GIF_MAX_FPS,
    SUPPORTED_OUTPUTS,
    is_video,
    open_video,
    open_writer,
    output_kind,
    read_image,
    write_image,
)

W, H = 48, 32
# Distinct flat colours per frame: a BGR/RGB swap, a dropped or repeated frame shows up.
COLORS = [(200, 30, 60), (20, 220, 90), (90, 60, 240), (128, 128, 128), (10, 10, 10)]
# H.264 and VP9 store yuv420p: a flat colour comes back off by up to 2 levels through H.264
# (CRF 18), up to 9 through VP9 (CRF 32, realtime deadline) and up to 3 through lossy WebP
# (quality 90), measured; the bounds leave room for encoder versions and stay far below the
# >= 40 levels separating any two of COLORS. GIF (a flat colour is in the palette) and APNG
# (lossless) are exact.
LOSSY_TOL = {"mp4": 4, "webm": 12, "webp": 6}


def flat_frames(colors=COLORS, w=W, h=H):
    return [np.full((h, w, 3), c, np.uint8) for c in colors]


def textured(h=H, w=W, seed=0, dtype=np.uint8, channels=3):
    rng = np.random.default_rng(seed)
    top = np.iinfo(dtype).max
    shape = (h, w, channels) if channels > 1 else (h, w)
    return rng.integers(0, top, size=shape, endpoint=True, dtype=dtype)


def read_back(path, kind):
    """All frames of an output, decoded independently of the writer."""
    if kind in ("gif", "webp", "apng"):  # OpenCV's own GIF, libwebp and APNG readers
        ok, animation = cv2.imreadanimation(str(path))
        assert ok
        return [np.ascontiguousarray(f[:, :, :3]) for f in animation.frames]
    if kind == "png":
        names = sorted(os.listdir(path))
        assert names == [f"frame_{i:05d}.png" for i in range(len(names))]
        return [cv2.imread(str(path / n), cv2.IMREAD_UNCHANGED) for n in names]
    return list(open_video(path))


def one_line(err: Exception, path) -> str:
    text = str(err)
    assert "\n" not in text
    assert str(path) in text
    return text


# ---------------------------------------------------------------------------- round trips


@pytest.mark.parametrize(
    "name, kind",
    [
        ("a.mp4", "mp4"),
        ("a.webm", "webm"),
        ("a.gif", "gif"),
        ("a.webp", "webp"),
        ("a.apng", "apng"),
        ("frames", "png"),
    ],
)
def test_round_trip_count_size_and_colours(tmp_path, name, kind):
    target = tmp_path / name
    with open_writer(target, fps=10) as writer:
        for frame in flat_frames():
            writer.write(frame)
    assert writer.frames_written == len(COLORS)
    assert os.listdir(tmp_path) == [name]  # no temporary left beside it
    frames = read_back(target, kind)
    assert len(frames) == len(COLORS)
    tol = LOSSY_TOL.get(kind, 0)  # GIF: a flat colour is in the palette
    for frame, colour in zip(frames, COLORS):
        assert frame.shape == (H, W, 3)
        assert np.abs(frame.astype(int) - colour).max() <= tol


def test_webm_is_vp9_in_a_webm_container(tmp_path, capfd):
    target = tmp_path / "a.webm"
    with open_writer(target, fps=12) as writer:
        for frame in flat_frames():
            writer.write(frame)
    cap = cv2.VideoCapture(str(target))
    fourcc = int(cap.get(cv2.CAP_PROP_FOURCC)).to_bytes(4, "little")
    fps = cap.get(cv2.CAP_PROP_FPS)
    cap.release()
    assert fourcc == b"VP90"
    assert fps == pytest.approx(12)
    data = target.read_bytes()
    assert data[:4] == b"\x1a\x45\xdf\xa3"  # EBML magic
    assert b"webm" in data[:64]  # DocType: WebM, not generic Matroska
    assert b"V_VP9" in data  # Matroska codec ID of the track
    # OpenCV's "tag 'VP90' is not supported with codec id 166" notice is kept off stderr.
    assert "not supported with codec" not in capfd.readouterr().err


def test_mp4v_is_still_available_as_mpeg4_part2(tmp_path):
    target = tmp_path / "a.mp4"
    with open_writer(target, fps=25, codec="mp4v") as writer:
        for frame in flat_frames():
            writer.write(frame)
    assert b"mp4v" in target.read_bytes()  # the sample entry of the video track
    video = open_video(target)
    assert video.fps == pytest.approx(25)
    assert video.frame_count == len(COLORS)
    assert video.size == (W, H)


def test_gif_loops_forever_with_durations_from_fps(tmp_path):
    target = tmp_path / "a.gif"
    with open_writer(target, fps=30) as writer:
        for frame in flat_frames() * 2:
            writer.write(frame)
    ok, animation = cv2.imreadanimation(str(target))
    durations = [int(d) for d in animation.durations]
    # GIF delays are whole centiseconds: 1000/30 ms becomes 30 or 40 ms, with the total of
    # 10 frames at 30 fps exactly 1/3 s, to the 10 ms grid.
    assert set(durations) <= {30, 40}
    assert sum(durations) == 330
    assert animation.loop_count == 0
    assert b"NETSCAPE2.0\x03\x01\x00\x00" in target.read_bytes()  # loop count 0 = forever


def test_odd_sizes_are_padded_for_yuv420(tmp_path):
    for w, h in ((W - 1, H - 1), (1, 1)):
        target = tmp_path / f"odd_{w}.mp4"
        frame = textured(h, w)
        with open_writer(target, fps=10) as writer:
            writer.write(frame)
            writer.write(frame)
        video = open_video(target)
        assert video.size == (w + 1, h + 1)
        assert len(list(video)) == 2


def test_png_frames_keep_uint16_alpha_and_gray(tmp_path):
    frames = [
        textured(dtype=np.uint16, channels=3, seed=1),
        textured(dtype=np.uint16, channels=4, seed=2),
        textured(dtype=np.uint8, channels=4, seed=3),
        textured(dtype=np.uint16, channels=1, seed=4),
    ]
    target = tmp_path / "frames"
    with open_writer(target, fps=10) as writer:
        for frame in frames:
            writer.write(frame)
    back = read_back(target, "png")
    for frame, got in zip(frames, back):
        assert got.dtype == frame.dtype
        np.testing.assert_array_equal(got, frame)


def test_video_frames_are_converted_to_8bit_bgr(tmp_path):
    # GIF reproduces flat colours exactly (they are palette entries), so it shows the
    # conversion rules without codec noise.
    frames = [
        np.full((8, 8, 3), (65535, 257 * 100, 1000), np.uint16),  # ×255/65535: 255, 100, 3.9→4
        np.full((8, 8, 3), (-5.0, 99.6, 300.0), np.float32),  # 0..255 scale, rounded, clipped
        np.dstack([np.full((8, 8, 3), (200, 100, 40), np.uint8), np.full((8, 8), 128, np.uint8)]),
        np.full((8, 8), 77, np.uint8),  # gray → BGR
    ]
    expected = [
        (255, 100, 4),
        (0, 100, 255),
        (100, 50, 20),
        (77, 77, 77),
    ]  # BGRA over black: ×128/255
    target = tmp_path / "conv.gif"
    with open_writer(target, fps=10) as writer:
        for frame in frames:
            writer.write(frame)
    for got, colour in zip(read_back(target, "gif"), expected):
        np.testing.assert_array_equal(got[0, 0], colour)


def test_float_frames_become_uint8_in_png(tmp_path):
    frame = np.array([[-5.0, 0.4, 0.6, 254.6, 300.0]], np.float64)
    with open_writer(tmp_path / "f", fps=1) as writer:
        writer.write(frame)
    got = cv2.imread(str(tmp_path / "f" / "frame_00000.png"), cv2.IMREAD_UNCHANGED)
    np.testing.assert_array_equal(got, [[0, 0, 1, 255, 255]])


def test_nan_frame_is_refused(tmp_path):
    frame = np.zeros((4, 4, 3), np.float32)
    frame[1, 2, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        with open_writer(tmp_path / "n.mp4", fps=1) as writer:
            writer.write(frame)
    assert os.listdir(tmp_path) == []


# ------------------------------------------------------------------------------ atomicity

ALL_OUTPUTS = ["x.mp4", "x.webm", "x.gif", "x.webp", "x.apng", "x"]


class Boom(Exception):
    pass


@pytest.mark.parametrize("name", ALL_OUTPUTS)
@pytest.mark.parametrize("exc", [Boom, KeyboardInterrupt])
def test_failure_inside_with_leaves_nothing(tmp_path, name, exc):
    with pytest.raises(exc):
        with open_writer(tmp_path / "new" / name, fps=10) as writer:
            writer.write(textured())
            writer.write(textured(seed=1))
            raise exc()
    # Neither the target, nor a temporary, nor the directory created for it at open.
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("name", ALL_OUTPUTS)
def test_existing_target_survives_failed_rewrite(tmp_path, name):
    target = tmp_path / name
    with open_writer(target, fps=10) as writer:
        for frame in flat_frames():
            writer.write(frame)
    before = snapshot(target)
    with pytest.raises(Boom):
        with open_writer(target, fps=10) as writer:
            writer.write(textured())
            raise Boom()
    assert snapshot(target) == before
    assert os.listdir(tmp_path) == [name]


def snapshot(path):
    if path.is_dir():
        return {p.name: p.read_bytes() for p in sorted(path.iterdir())}
    return path.read_bytes()


@pytest.mark.parametrize("name", ALL_OUTPUTS)
def test_explicit_abort_and_zero_frames(tmp_path, name):
    writer = open_writer(tmp_path / name, fps=10)
    writer.write(textured())
    writer.abort()
    assert os.listdir(tmp_path) == []
    writer = open_writer(tmp_path / "sub" / name, fps=10)
    with pytest.raises(OutputError, match="no frames"):
        writer.close()
    assert os.listdir(tmp_path) == []


def test_abandoned_writer_is_cleaned_up(tmp_path):
    writer = open_writer(tmp_path / "x.gif", fps=10)
    writer.write(textured())
    assert len(os.listdir(tmp_path)) == 2  # the temporary GIF and its frame spool, made at open
    del writer
    gc.collect()
    assert os.listdir(tmp_path) == []


def test_rewrite_replaces_a_longer_frame_directory(tmp_path):
    target = tmp_path / "frames"
    for count in (5, 3):
        with open_writer(target, fps=10) as writer:
            for i in range(count):
                writer.write(textured(seed=i))
    assert sorted(os.listdir(target)) == [f"frame_{i:05d}.png" for i in range(3)]
    assert os.listdir(tmp_path) == ["frames"]


def test_frame_directory_with_other_files_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match="notes.txt"):
        open_writer(tmp_path, fps=10)
    assert os.listdir(tmp_path) == ["notes.txt"]


def test_frame_size_is_fixed_by_the_first_frame(tmp_path):
    with pytest.raises(OutputError, match="same size") as info:
        with open_writer(tmp_path / "x.webm", fps=10) as writer:
            writer.write(textured(H, W))
            writer.write(textured(H, W + 2))
    one_line(info.value, tmp_path / "x.webm")
    assert os.listdir(tmp_path) == []


def test_no_clobber(tmp_path):
    target = tmp_path / "x.mp4"
    target.write_bytes(b"precious")
    with pytest.raises(OutputError, match="no-clobber"):
        open_writer(target, fps=10, overwrite=False)
    assert target.read_bytes() == b"precious"
    frames = tmp_path / "frames"
    frames.mkdir()
    with open_writer(frames, fps=10, overwrite=False) as writer:  # empty: nothing to clobber
        writer.write(textured())
    with pytest.raises(OutputError, match="no-clobber"):
        open_writer(frames, fps=10, overwrite=False)
    still = tmp_path / "s.png"
    write_image(still, textured())
    with pytest.raises(OutputError, match="no-clobber"):
        write_image(still, textured(seed=5), overwrite=False)
    np.testing.assert_array_equal(cv2.imread(str(still)), textured())


# ------------------------------------------------------------------------- path handling


def test_output_kind():
    assert SUPPORTED_OUTPUTS == ("mp4", "webm", "mov", "mkv", "gif", "webp", "apng", "png")
    assert output_kind("x.MOV") == "mov" and output_kind("x.mkv") == "mkv"
    assert output_kind("a/b.mp4") == "mp4"
    assert output_kind("B.WEBM") == "webm"
    assert output_kind("x.gif") == "gif"
    assert output_kind("x.webp") == "webp"
    assert output_kind("x.APNG") == "apng"
    assert output_kind("out/frames") == "png"
    assert output_kind("out/run.v2/") == "png"  # a trailing separator means a directory
    for bad in ("x.avi", "x.png", "x.flv"):
        with pytest.raises(OutputError) as info:
            output_kind(bad)
        text = one_line(info.value, bad)
        for allowed in (".mp4", ".webm", ".gif", ".webp", ".apng", "directory"):
            assert allowed in text


def test_existing_directory_with_a_dot_is_a_frame_directory(tmp_path):
    folder = tmp_path / "run.v2"
    folder.mkdir()
    assert output_kind(folder) == "png"


def test_unsupported_extension_and_bad_fps(tmp_path):
    with pytest.raises(OutputError, match=r"\.mp4"):
        open_writer(tmp_path / "x.avi", fps=10)
    for fps in (0, -1, float("nan"), "fast"):
        with pytest.raises(OutputError, match="fps"):
            open_writer(tmp_path / "x.mp4", fps=fps)
    with pytest.raises(OutputError, match="GIF"):
        open_writer(tmp_path / "x.gif", fps=GIF_MAX_FPS + 10)
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("name", ALL_OUTPUTS)
def test_unwritable_destination_fails_at_open(tmp_path, name):
    # Tests run as root, where a chmod 0o500 folder is still writable: a regular file used as
    # a folder and /proc (which refuses new files even to root) cannot be written by anyone.
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a directory")
    for target in (blocker / name, blocker / "deeper" / name, f"/proc/motionfx-test-{name}"):
        with pytest.raises(OutputError) as info:
            open_writer(target, fps=10)  # before any frame
        one_line(info.value, target)
    assert sorted(os.listdir(tmp_path)) == ["file.txt"]


def test_relative_frame_directory_with_trailing_separator(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with open_writer("out/run.v2/", fps=10) as writer:
        writer.write(textured())
    assert os.listdir(tmp_path / "out") == ["run.v2"]
    assert os.listdir(tmp_path / "out" / "run.v2") == ["frame_00000.png"]


def test_missing_parent_directories_are_created(tmp_path):
    target = tmp_path / "a" / "b" / "x.gif"
    with open_writer(target, fps=10) as writer:
        writer.write(textured())
    assert len(read_back(target, "gif")) == 1


def test_committed_output_has_ordinary_permissions(tmp_path):
    mask = os.umask(0o022)
    try:
        for name in ("x.mp4", "frames"):
            with open_writer(tmp_path / name, fps=10) as writer:
                writer.write(textured())
        write_image(tmp_path / "s.png", textured())
    finally:
        os.umask(mask)
    # mkstemp/mkdtemp create private (0600/0700) entries; the commit restores the usual mode.
    assert (tmp_path / "x.mp4").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "frames").stat().st_mode & 0o777 == 0o755
    assert (tmp_path / "s.png").stat().st_mode & 0o777 == 0o644


# ------------------------------------------------------------------------------- stills


def test_write_image_read_image_round_trip(tmp_path):
    for i, image in enumerate(
        [
            textured(dtype=np.uint16, channels=4),
            textured(dtype=np.uint16, channels=1),
            textured(dtype=np.uint8, channels=4),
            textured(dtype=np.uint8, channels=3),
        ]
    ):
        path = tmp_path / f"{i}.png"
        assert write_image(path, image) == path
        got = read_image(path)
        assert got.dtype == image.dtype
        np.testing.assert_array_equal(got, image)
    assert sorted(os.listdir(tmp_path)) == [f"{i}.png" for i in range(4)]


def test_write_image_errors(tmp_path):
    with pytest.raises(OutputError, match="extension"):
        write_image(tmp_path / "noext", textured())
    with pytest.raises(OutputError, match=r"\.xyz"):
        write_image(tmp_path / "x.xyz", textured())
    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    with pytest.raises(OutputError) as info:
        write_image(blocker / "x.png", textured())
    one_line(info.value, blocker / "x.png")
    assert os.listdir(tmp_path) == ["file.txt"]


# ------------------------------------------------------------------------------- reading


@pytest.fixture
def png_bytes():
    ok, buf = cv2.imencode(".png", textured())
    return buf.tobytes()


def test_read_image_errors_are_one_line_and_quiet(tmp_path, png_bytes, capfd):
    cases = {
        "missing.png": (None, "no such file"),
        "empty.png": (b"", "empty"),
        "text.png": (b"hello, this is not an image\n" * 4, "not an image format"),
        "truncated.png": (png_bytes[: len(png_bytes) // 2], "corrupt or truncated"),
        "no_iend.png": (png_bytes[:-12], "corrupt or truncated"),
        "corrupt.png": (png_bytes[:100] + bytes(300) + png_bytes[400:], "corrupt or truncated"),
    }
    for name, (data, phrase) in cases.items():
        path = tmp_path / name
        if data is not None:
            path.write_bytes(data)
        with pytest.raises(InputError) as info:
            read_image(path)
        assert phrase in one_line(info.value, path)
    with pytest.raises(InputError, match="directory"):
        read_image(tmp_path)
    # libpng's and OpenCV's own messages about these files do not reach the terminal.
    assert capfd.readouterr().err == ""


def test_truncated_jpeg_is_refused(tmp_path):
    ok, buf = cv2.imencode(".jpg", textured())
    path = tmp_path / "cut.jpg"
    path.write_bytes(buf.tobytes()[:-200])
    with pytest.raises(InputError, match="JPEG"):
        read_image(path)


def test_jpeg_named_png_loads_by_content(tmp_path):
    ok, buf = cv2.imencode(".jpg", textured())
    (tmp_path / "really.jpg").write_bytes(buf.tobytes())
    (tmp_path / "fake.png").write_bytes(buf.tobytes())
    np.testing.assert_array_equal(
        read_image(tmp_path / "fake.png"), read_image(tmp_path / "really.jpg")
    )


def test_jpeg_exif_orientation_is_applied(tmp_path):
    image = np.zeros((20, 40, 3), np.uint8)
    image[:, :20] = 255  # left half white
    ok, buf = cv2.imencode(".jpg", image)
    jpg = buf.tobytes()
    # A minimal EXIF APP1 segment: one IFD entry, Orientation (0x0112) = 6, "rotate 90° CW".
    tiff = (
        b"II*\x00" + struct.pack("<IH", 8, 1) + struct.pack("<HHII", 0x0112, 3, 1, 6) + b"\x00" * 4
    )
    app1 = b"Exif\x00\x00" + tiff
    path = tmp_path / "rot.jpg"
    path.write_bytes(jpg[:2] + b"\xff\xe1" + struct.pack(">H", len(app1) + 2) + app1 + jpg[2:])
    got = read_image(path)
    assert got.shape == (40, 20, 3)
    assert got[:20].mean() > 200 and got[20:].mean() < 50  # the white half is now on top


def test_max_pixels(tmp_path, png_bytes):
    path = tmp_path / "a.png"
    path.write_bytes(png_bytes)
    assert read_image(path, max_pixels=W * H).shape == (H, W, 3)
    with pytest.raises(InputError, match=str(W * H)) as info:
        read_image(path, max_pixels=W * H - 1)
    one_line(info.value, path)
    # A header claiming 100000×100000 with no pixel data: refused for its size, from the
    # header, before any decoding is attempted (decoding would report "corrupt").
    huge = png_bytes[:16] + struct.pack(">II", 100_000, 100_000) + png_bytes[24:33]
    (tmp_path / "huge.png").write_bytes(huge)
    with pytest.raises(InputError, match="over the limit"):
        read_image(tmp_path / "huge.png")


def _claim_size(data: bytes, ext: str, w: int, h: int) -> bytes:
    """Rewrite the width and height an encoded image's header states."""
    b = bytearray(data)
    if ext == ".gif":
        struct.pack_into("<HH", b, 6, w, h)
    elif ext == ".bmp":
        struct.pack_into("<ii", b, 18, w, h)
    elif ext == ".jpg":
        sof = data.index(b"\xff\xc0")  # OpenCV writes baseline JPEG
        struct.pack_into(">HH", b, sof + 5, h, w)
    return bytes(b)


@pytest.mark.parametrize("ext", [".jpg", ".bmp", ".gif"])
def test_max_pixels_from_other_headers(tmp_path, ext):
    ok, buf = cv2.imencode(ext, textured())
    path = tmp_path / f"a{ext}"
    path.write_bytes(buf.tobytes())
    with pytest.raises(InputError, match="over the limit"):
        read_image(path, max_pixels=W * H - 1)
    # 60000² is also over OpenCV's own 2**30 limit, so without the header check this would
    # be a decoding failure ("corrupt"), never an allocation.
    path.write_bytes(_claim_size(buf.tobytes(), ext, 60_000, 60_000))
    with pytest.raises(InputError, match="60000×60000"):
        read_image(path)


def test_max_pixels_webp(tmp_path):
    ok, buf = cv2.imencode(".webp", textured())
    path = tmp_path / "a.webp"
    path.write_bytes(buf.tobytes())
    with pytest.raises(InputError, match="over the limit"):
        read_image(path, max_pixels=W * H - 1)
    assert read_image(path).shape == (H, W, 3)


# --------------------------------------------------------------------------------- video


def test_is_video():
    for name in ("a.mp4", "b.MOV", "c.webm", "d.gif", "e.mkv", "f.avi", "g.m4v"):
        assert is_video(name)
    for name in ("a.png", "b.jpg", "c", "d.mp4.png"):
        assert not is_video(name)


def test_open_video_reads_frames_and_can_iterate_twice(tmp_path):
    target = tmp_path / "v.webm"
    with open_writer(target, fps=10) as writer:
        for frame in flat_frames():
            writer.write(frame)
    with open_video(target) as video:
        assert video.size == (W, H)
        first = list(video)
        second = list(video)
    assert len(first) == len(second) == len(COLORS)
    for a, b in zip(first, second):
        assert a.dtype == np.uint8 and a.shape == (H, W, 3)
        np.testing.assert_array_equal(a, b)


def test_open_video_errors(tmp_path, capfd):
    (tmp_path / "junk.mp4").write_bytes(b"garbage" * 100)
    (tmp_path / "empty.mp4").write_bytes(b"")
    with open_writer(tmp_path / "ok.mp4", fps=10) as writer:
        for frame in flat_frames():
            writer.write(frame)
    data = (tmp_path / "ok.mp4").read_bytes()
    (tmp_path / "cut.mp4").write_bytes(data[: len(data) // 2])  # index (moov) lost
    for name, phrase in [
        ("missing.mp4", "no such file"),
        ("empty.mp4", "empty"),
        ("junk.mp4", "cannot be opened"),
        ("cut.mp4", "cannot be opened|no frame that can be decoded"),
    ]:
        with pytest.raises(InputError) as info:
            open_video(tmp_path / name)
        assert re.search(phrase, one_line(info.value, tmp_path / name))
    with pytest.raises(InputError, match="over the limit"):
        open_video(tmp_path / "ok.mp4", max_pixels=100)
    assert "moov" not in capfd.readouterr().err  # FFmpeg's own complaint stays quiet
