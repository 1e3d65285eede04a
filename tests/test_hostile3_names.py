"""Hostile inputs, round three (issue 23), the fast cases of the classes round three's
first pass left: derived output names (class 4), name lengths (class 19), batch stamps tied
to their output (class 3) and dataset items staged whole (class 2).

They run the batch and the dataset in this process (no cluster) on 24x16 images and a
two-frame preset, so that the whole file takes seconds; the end-to-end signal and cluster
cases are in tests/test_hostile3.py (make test-long).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import cv2
import numpy as np
import pytest

from motionfx import batch_render, make_dataset
from motionfx.io import atomic
from motionfx.workflows.batch import MAX_NAME_BYTES, STAMP_DIR, output_names, plan_batch

from .test_hostile2 import preset_text

W, H = 24, 16


def _image(path: Path, seed: int = 0) -> Path:
    rng = np.random.default_rng(seed)
    assert cv2.imwrite(str(path), rng.integers(0, 255, (H, W, 3), np.uint8))
    return path


@pytest.fixture()
def preset(tmp_path) -> Path:
    sample = _image(tmp_path / "sample.png")
    path = tmp_path / "two.yaml"
    path.write_text(preset_text("two", sample=sample, frames="- x: {u0: 0}\n- x: {u0: 1.5}\n"))
    return path


def _tree(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


# ------------------------------------------------- class 4: derived names, one safe component

# input file name -> the batch output name under --format png (a folder of frames)
PNG_NAMES = {
    "photo.v2.png": "photo_v2",  # was: "unsupported output extension '.v2'"
    "clip.mp4.png": "clip_mp4",  # was: an MP4 file named clip.mp4
    "manifest.jsonl.png": "manifest_jsonl",
}


@pytest.mark.parametrize("name", sorted(PNG_NAMES))
def test_class4_a_dotted_stem_is_a_png_folder_with_no_extension(tmp_path, preset, name):
    src = _image(tmp_path / name)
    out = tmp_path / "out"
    summary = batch_render(preset, [src], out, "png")
    assert [i.status for i in summary.items] == ["rendered"], summary.items
    folder = out / PNG_NAMES[name]
    assert sorted(os.listdir(folder)) == ["frame_00000.png", "frame_00001.png"]
    assert sorted(os.listdir(out)) == sorted([STAMP_DIR, PNG_NAMES[name]])


@pytest.mark.parametrize("name", ["...png", "..png", ".hidden.png", "a\nb.png"])
@pytest.mark.parametrize("fmt", ["png", "gif"])
def test_class4_a_stem_never_leaves_or_hides_in_the_output_folder(tmp_path, preset, name, fmt):
    src = _image(tmp_path / name)
    out = tmp_path / "out"
    before = set(_tree(tmp_path)) - {"out"}
    summary = batch_render(preset, [src], out, fmt)
    assert [i.status for i in summary.items] == ["rendered"], summary.items
    written = Path(summary.items[0].output)
    assert written.parent == out and not written.name.startswith(".")
    assert written.name.isprintable()
    # nothing appeared outside the output folder
    assert {p for p in _tree(tmp_path) if not p.startswith("out")} == before


def test_class4_the_neighbours_keep_their_names(tmp_path, preset):
    # a plain stem, and a dotted stem under a file format (the extension decides there)
    inputs = [_image(tmp_path / "plain.png"), _image(tmp_path / "clip.mp4.png", 1)]
    items = plan_batch(inputs, tmp_path / "out", "gif")
    assert [i.output.name for i in items] == ["plain.gif", "clip.mp4.gif"]
    assert [i.error for i in items] == [None, None]
    assert output_names([Path("a.b.png")]) == ["a.b"]


def test_class4_a_link_in_the_output_folder_pointing_out_is_refused(tmp_path, preset):
    src = _image(tmp_path / "x.png")
    out = tmp_path / "out"
    out.mkdir()
    elsewhere = tmp_path / "elsewhere.gif"
    elsewhere.write_bytes(b"keep")
    (out / "x.gif").symlink_to(elsewhere)
    summary = batch_render(preset, [src], out, "gif")
    assert [i.status for i in summary.items] == ["failed"]
    assert "outside the output folder" in summary.items[0].error
    assert elsewhere.read_bytes() == b"keep"


def test_class4_a_folder_where_a_file_output_goes_is_one_items_error(tmp_path, preset):
    src = _image(tmp_path / "x.png")
    (tmp_path / "out" / "x.gif").mkdir(parents=True)
    summary = batch_render(preset, [src], tmp_path / "out", "gif")
    assert summary.items[0].status == "failed" and "not gif" in summary.items[0].error


@pytest.mark.parametrize("name", ["manifest.jsonl.png", "...png", "photo.v2.png"])
def test_class4_dataset_folders_stay_inside_and_keep_the_manifest(tmp_path, preset, name):
    src = _image(tmp_path / name)
    out = tmp_path / "ds"
    summary = make_dataset([preset], [src], out)
    assert [i.status for i in summary.items] == ["rendered"], summary.items
    lines = (out / "manifest.jsonl").read_text().splitlines()
    assert len(lines) == 2
    for line in lines:
        record = json.loads(line)
        image = (out / record["image"]).resolve()
        assert image.is_file() and out.resolve() in image.parents
    assert {p for p in _tree(tmp_path) if not p.startswith("ds")} == {
        "sample.png",
        "two.yaml",
        name,
    }


# ----------------------------------------------------------------- class 19: name lengths


def test_class19_an_output_name_of_244_bytes_is_written(tmp_path, preset):
    from motionfx import render

    target = tmp_path / ("a" * 240 + ".gif")
    render(preset, _image(tmp_path / "in.png"), target, quiet=True)
    assert target.stat().st_size > 0
    assert sorted(os.listdir(tmp_path)) == sorted(["in.png", "sample.png", "two.yaml", target.name])


def test_class19_long_temporary_names_are_still_recognised_as_stale(tmp_path):
    target = tmp_path / ("é" * 120 + ".gif")  # 244 bytes in UTF-8
    prefix = atomic.temp_prefix(target)
    assert len(os.fsencode(prefix)) < 180
    # a leftover of a dead process of this host, old enough
    dead = os.fsencode(prefix).replace(os.fsencode(f"-{os.getpid()}-"), b"-999999999-")
    leftover = tmp_path / (os.fsdecode(dead) + "abcd1234tmp.gif")
    leftover.write_bytes(b"x")
    os.utime(leftover, (0, 0))
    assert atomic.clear_stale(target) == [leftover.name]
    # the same prefix for another long name is not matched
    other = tmp_path / ("é" * 120 + "x.gif")
    leftover.write_bytes(b"x")
    os.utime(leftover, (0, 0))
    assert atomic.clear_stale(other) == []


@pytest.mark.parametrize("length", [206, 251])
def test_class19_a_long_batch_stem_renders_then_skips(tmp_path, preset, length):
    src = _image(tmp_path / ("b" * length + ".png"))
    out = tmp_path / "out"
    first = batch_render(preset, [src], out, "gif")
    assert [i.status for i in first.items] == ["rendered"], first.items
    name = Path(first.items[0].output).name
    assert len(os.fsencode(name)) <= MAX_NAME_BYTES + 9 + len(".gif")
    second = batch_render(preset, [src], out, "gif")
    assert [i.status for i in second.items] == ["skipped"], second.items


# ------------------------------------------- class 3: a stamp vouches only for its own output


def test_class3_a_stamp_that_was_not_rewritten_does_not_vouch_for_a_new_output(
    tmp_path, preset, monkeypatch
):
    import motionfx.workflows.batch as batch
    from motionfx.errors import OutputError

    src = _image(tmp_path / "a.png")
    out = tmp_path / "out"
    assert batch_render(preset, [src], out, "gif").items[0].status == "rendered"
    first = (out / "a.gif").read_bytes()
    # run 2: another method replaces a.gif, and its stamp cannot be written
    real = batch.write_file

    def no_stamps(path, data, **kw):
        if STAMP_DIR in Path(path).parts:
            raise OutputError(f"{path}: cannot write the file: Read-only file system")
        return real(path, data, **kw)

    monkeypatch.setattr(batch, "write_file", no_stamps)
    second = batch_render(preset, [src], out, "gif", method="exact")
    assert second.items[0].status == "failed" and "Read-only" in second.items[0].error
    assert (out / "a.gif").read_bytes() != first
    monkeypatch.setattr(batch, "write_file", real)
    # run 3: the old stamp matches run 1's options, but the file is run 2's: rendered again
    third = batch_render(preset, [src], out, "gif")
    assert third.items[0].status == "rendered"
    assert (out / "a.gif").read_bytes() == first
    assert batch_render(preset, [src], out, "gif").items[0].status == "skipped"  # neighbour


def test_class3_an_unwritable_stamp_fails_the_item_before_the_output_is_replaced(tmp_path, preset):
    src = _image(tmp_path / "a.png")
    out = tmp_path / "out"
    batch_render(preset, [src], out, "gif")
    before = (out / "a.gif").read_bytes()
    stamp = out / STAMP_DIR / "a.gif.json"
    stamp.unlink()
    stamp.mkdir()  # the stamp's place cannot take a file
    summary = batch_render(preset, [src], out, "gif", method="exact")
    assert summary.items[0].status == "failed" and "a.gif.json" in summary.items[0].error
    assert (out / "a.gif").read_bytes() == before


@pytest.mark.parametrize("change", ["edited", "truncated", "frame-removed", "frame-edited"])
def test_class3_an_output_changed_behind_its_stamp_is_rendered_again(tmp_path, preset, change):
    src = _image(tmp_path / "a.png")
    out = tmp_path / "out"
    fmt = "gif" if change in ("edited", "truncated") else "png"
    batch_render(preset, [src], out, fmt)
    assert batch_render(preset, [src], out, fmt).items[0].status == "skipped"
    if change == "edited":
        data = bytearray((out / "a.gif").read_bytes())
        data[-2] ^= 0xFF
        (out / "a.gif").write_bytes(bytes(data))
    elif change == "truncated":
        with open(out / "a.gif", "r+b") as f:
            f.truncate(10)
    elif change == "frame-removed":
        (out / "a" / "frame_00001.png").unlink()
    else:
        _image(out / "a" / "frame_00001.png", seed=7)
    assert batch_render(preset, [src], out, fmt).items[0].status == "rendered"
    assert batch_render(preset, [src], out, fmt).items[0].status == "skipped"


# ------------------------------------------------ class 2: a dataset item is committed whole


def _dataset_files(root: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file() and STAMP_DIR not in p.parts and p.name != "manifest.jsonl"
    }


def _fail_on_write(monkeypatch, after: int, exc: BaseException) -> None:
    import motionfx.workflows.dataset as dataset

    real, count = dataset.write_file, [0]

    def write_file(path, data, **kw):
        count[0] += Path(path).suffix == ".flo"
        if Path(path).suffix == ".flo" and count[0] > after:
            raise exc
        return real(path, data, **kw)

    monkeypatch.setattr(dataset, "write_file", write_file)


@pytest.mark.parametrize(
    "exc", [KeyboardInterrupt(), OSError(28, "No space left on device")], ids=["signal", "full"]
)
def test_class2_an_item_stopped_at_another_size_leaves_the_complete_one(
    tmp_path, preset, monkeypatch, exc
):
    src = _image(tmp_path / "img.png")
    out = tmp_path / "ds"
    assert make_dataset([preset], [src], out, size=(W, H)).items[0].status == "rendered"
    before = _dataset_files(out)
    _fail_on_write(monkeypatch, 1, exc)  # the first frame is written, then it stops
    if isinstance(exc, KeyboardInterrupt):
        with pytest.raises(KeyboardInterrupt):
            make_dataset([preset], [src], out, size=(4 * W, 4 * H))
    else:
        item = make_dataset([preset], [src], out, size=(4 * W, 4 * H)).items[0]
        assert item.status == "failed" and "No space left" in item.error
    monkeypatch.undo()
    assert _dataset_files(out) == before  # nothing of the stopped item, no staged folder
    assert sorted(p.name for p in (out / "img").iterdir()) == sorted(["two", STAMP_DIR])
    again = make_dataset([preset], [src], out, size=(W, H))
    assert again.items[0].status == "skipped"
    for line in (out / "manifest.jsonl").read_text().splitlines():
        record = json.loads(line)
        assert cv2.imread(str(out / record["image"])).shape[:2] == (H, W)


def test_class2_a_first_item_that_fails_leaves_no_files(tmp_path, preset, monkeypatch):
    src = _image(tmp_path / "img.png")
    out = tmp_path / "ds"
    _fail_on_write(monkeypatch, 1, OSError(28, "No space left on device"))
    item = make_dataset([preset], [src], out).items[0]
    assert item.status == "failed"
    assert _dataset_files(out) == {}
    assert not (out / "img").exists()


@pytest.mark.parametrize("change", ["resized", "flow-edited", "removed", "none"])
def test_class2_a_resumed_run_verifies_what_it_skips(tmp_path, preset, change):
    src = _image(tmp_path / "img.png")
    out = tmp_path / "ds"
    make_dataset([preset], [src], out)
    item = out / "img" / "two"
    if change == "resized":
        assert cv2.imwrite(str(item / "0001.png"), np.zeros((4 * H, 4 * W, 3), np.uint8))
    elif change == "flow-edited":
        data = bytearray((item / "0000.flo").read_bytes())
        data[20] ^= 1
        (item / "0000.flo").write_bytes(bytes(data))
    elif change == "removed":
        (item / "0001.flo").unlink()
    status = make_dataset([preset], [src], out).items[0].status
    assert status == ("skipped" if change == "none" else "rendered")
    assert make_dataset([preset], [src], out).items[0].status == "skipped"


def test_class2_a_users_file_in_an_item_folder_is_kept(tmp_path, preset):
    src = _image(tmp_path / "img.png")
    out = tmp_path / "ds"
    make_dataset([preset], [src], out)
    notes = out / "img" / "two" / "notes.txt"
    notes.write_text("mine")
    item = make_dataset([preset], [src], out, method="exact").items[0]
    assert item.status == "failed" and "notes.txt" in item.error
    assert notes.read_text() == "mine"
    assert sorted(p.name for p in (out / "img").iterdir()) == sorted(["two", STAMP_DIR])


# ------------------------- class 5, the rest: the cleanup of leftovers removes files by type


def _stale(target: Path, suffix: str) -> Path:
    prefix = os.fsencode(atomic.temp_prefix(target))
    dead = prefix.replace(os.fsencode(f"-{os.getpid()}-"), b"-999999999-")
    path = target.parent / (os.fsdecode(dead) + "abcd1234" + suffix)
    path.mkdir()
    return path


def test_class5_a_stale_moved_aside_folder_keeps_a_users_sub_folder(tmp_path):
    target = tmp_path / "frames"
    old = _stale(target, "old")
    (old / "frame_00000.png").write_bytes(b"x")
    (old / "frame_00099.png").mkdir()
    (old / "frame_00099.png" / "notes.txt").write_text("mine")
    for path in (old / "frame_00000.png", old):
        os.utime(path, (0, 0))
    assert atomic.clear_stale(target) == []  # not removed: it holds something not ours
    assert (old / "frame_00099.png" / "notes.txt").read_text() == "mine"
    assert not (old / "frame_00000.png").exists()
    # the neighbour: a stale staged folder of frames only is removed whole
    staged = _stale(target, "tmp")
    (staged / "frame_00000.png").write_bytes(b"x")
    os.utime(staged, (0, 0))
    assert atomic.clear_stale(target) == [staged.name]
    assert not staged.exists()


def test_class5_discarding_a_staged_folder_removes_only_its_files(tmp_path):
    staging = atomic.Staging()
    folder = tmp_path / "stage"
    folder.mkdir()
    (folder / "000000.png").write_bytes(b"x")
    (folder / "sub").mkdir()
    (folder / "sub" / "keep.txt").write_text("k")
    staging.folder = os.fspath(folder)
    staging.discard()
    assert (folder / "sub" / "keep.txt").read_text() == "k"
    assert not (folder / "000000.png").exists()
    plain = tmp_path / "plain"
    plain.mkdir()
    (plain / "000000.png").write_bytes(b"x")
    staging.folder = os.fspath(plain)
    staging.discard()
    assert not plain.exists()


# ------------------------------------------ class 13, the rest: 'new' reads its source once


def test_class13_new_from_a_pipe_or_a_fifo_reads_the_preset_once(tmp_path, preset):
    import subprocess
    import sys
    import threading

    def new(name, source, **kw):
        return subprocess.run(
            [sys.executable, "-m", "motionfx", "new", name, "--from", source, "-q"],
            cwd=tmp_path,
            capture_output=True,
            timeout=60,
            **kw,
        )

    text = preset.read_bytes()
    regular = new("a", str(preset))
    piped = new("b", "/dev/stdin", input=text)  # a pipe: a second read finds it empty
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    writer = threading.Thread(target=lambda: fifo.write_bytes(text), daemon=True)
    writer.start()
    from_fifo = new("c", "./fifo")  # a second open would wait for a writer forever
    writer.join(5)
    for proc in (regular, piped, from_fifo):
        assert (proc.returncode, proc.stderr) == (0, b""), proc.stderr
    written = [(tmp_path / f"{n}.yaml").read_text().splitlines() for n in "abc"]
    # the same starter whatever the source's kind, but for the name
    assert [
        [line for line in w if "name:" not in line and ".yaml" not in line] for w in written[1:]
    ] == [[line for line in written[0] if "name:" not in line and ".yaml" not in line]] * 2
    assert "name: b" in written[1] and "name: c" in written[2]


def test_class13_the_preset_keeps_its_text_and_a_dict_has_none(preset):
    import pickle

    from motionfx import load_preset
    from motionfx.presets.build import preset_from_dict

    loaded = load_preset(preset)
    assert loaded.text == preset.read_text()
    assert pickle.loads(pickle.dumps(loaded)).text == loaded.text
    assert "text" not in repr(loaded)
    made = preset_from_dict(
        {"name": "d", "sample": "x.png", "reference_size": [8, 8], "fps": 5, "frames": [{}]},
        check_sample=False,
    )
    assert made.text is None


# ------------------------------ class 8: pixel limits from the header, then on every frame


def _bomb_gif(path: Path, side: int = 16000) -> Path:
    import struct

    data = b"GIF89a" + struct.pack("<HH", side, side) + bytes([0x80, 0, 0, 0, 0, 0, 255, 255, 255])
    data += b"\x2c" + struct.pack("<HHHH", 0, 0, side, side) + b"\x00"
    data += b"\x02\x02\x4c\x01\x00\x3b"  # two LZW bytes for a whole 16000x16000 frame
    path.write_bytes(data)
    return path


def test_class8_a_tiny_gif_declaring_16000_squared_is_refused_before_decoding(tmp_path):
    import subprocess
    import sys

    bomb = _bomb_gif(tmp_path / "bomb.gif")
    assert bomb.stat().st_size < 100
    code = (
        "import sys\n"
        "from motionfx.errors import InputError\n"
        "from motionfx.io import open_video\n"
        "try:\n"
        "    list(open_video(sys.argv[1]).timed())\n"
        "except InputError as exc:\n"
        "    print(exc)\n"
        # VmHWM, the peak of this process's own memory since its exec (ru_maxrss would keep
        # the forking parent's: a whole test session's 579 MB, measured)
        "print(next(l.split()[1] for l in open('/proc/self/status') if l.startswith('VmHWM')))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, str(bomb)], capture_output=True, text=True, timeout=120
    )
    message, maxrss_kb = proc.stdout.splitlines()
    assert "16000×16000" in message and "max_pixels" in message, proc.stdout
    # decoded first, the frame took 1.8 GB here; refused from the header, the process
    # stays at its imports (about 80 MB measured)
    assert int(maxrss_kb) < 500_000, maxrss_kb


def _growing_mkv(path: Path) -> Path:
    """An MJPEG MKV whose third frame is 400x400 after two 40x30 frames (each JPEG packet
    carries its own size)."""
    from fractions import Fraction

    import av

    with av.open(str(path), "w") as out:
        stream = out.add_stream("mjpeg", rate=10)
        stream.width, stream.height, stream.pix_fmt = 40, 30, "yuvj420p"
        for k in range(2):
            frame = av.VideoFrame.from_ndarray(np.full((30, 40, 3), 60 * k, np.uint8), "rgb24")
            frame.pts, frame.time_base = k, Fraction(1, 10)
            for packet in stream.encode(frame):
                out.mux(packet)
        for packet in stream.encode(None):
            out.mux(packet)
        ok, jpeg = cv2.imencode(".jpg", np.full((400, 400, 3), 200, np.uint8))
        packet = av.Packet(jpeg.tobytes())
        packet.stream, packet.pts, packet.dts = stream, 2, 2
        packet.time_base = Fraction(1, 10)
        out.mux(packet)
    return path


def test_class8_max_pixels_holds_for_every_frame_of_a_video(tmp_path):
    from motionfx.errors import InputError
    from motionfx.io import open_video

    video = _growing_mkv(tmp_path / "grow.mkv")
    sizes = [frame.shape[:2] for frame, _ in open_video(video, max_pixels=None).timed()]
    assert sizes == [(30, 40), (30, 40), (400, 400)]  # the neighbour: no limit, all three
    assert len(list(open_video(video, max_pixels=160_000).timed())) == 3  # at the limit
    with pytest.raises(InputError, match="400×400 = 160000 pixels is over the limit of 5000"):
        list(open_video(video, max_pixels=5000).timed())


def _declaring(data: bytes, fmt: str, side: int) -> bytes:
    """``data`` (a 40x30 image) with its header's size changed to side x side."""
    import struct

    if fmt == "hdr":
        return data.replace(b"-Y 30 +X 40", f"-Y {side} +X {side}".encode())
    order = "<" if data[:2] == b"II" else ">"
    offset = struct.unpack_from(order + "I", data, 4)[0]
    out = bytearray(data)
    for k in range(struct.unpack_from(order + "H", data, offset)[0]):
        at = offset + 2 + 12 * k
        tag, kind = struct.unpack_from(order + "HH", data, at)
        if tag in (256, 257):
            struct.pack_into(order + "HHI", out, at, tag, 4, 1)
            struct.pack_into(order + "I", out, at + 8, side)
    return bytes(out)


@pytest.mark.parametrize("fmt", ["tif", "hdr"])
def test_class8_tiff_and_hdr_sizes_are_read_from_the_header(tmp_path, fmt):
    from motionfx.errors import InputError
    from motionfx.io import read_image

    image = np.ones((30, 40, 3), np.float32 if fmt == "hdr" else np.uint8)
    ok, buf = cv2.imencode(f".{fmt}", image)
    small = tmp_path / f"small.{fmt}"
    small.write_bytes(buf.tobytes())
    assert read_image(small).shape[:2] == (30, 40)  # the neighbour
    bomb = tmp_path / f"bomb.{fmt}"
    bomb.write_bytes(_declaring(buf.tobytes(), fmt, 20000))
    # refused by its declared size, before OpenCV decodes (was 838 MB for a TIFF; an HDR was
    # "corrupt or truncated")
    with pytest.raises(InputError, match="20000×20000 = 400000000 pixels is over the limit"):
        read_image(bomb)
    with pytest.raises(InputError, match="40×30 = 1200 pixels is over the limit of 1000"):
        read_image(small, max_pixels=1000)


def test_class4_a_manifest_link_pointing_out_of_the_dataset_is_refused(tmp_path, preset):
    from motionfx.errors import OutputError

    src = _image(tmp_path / "img.png")
    out = tmp_path / "ds"
    out.mkdir()
    elsewhere = tmp_path / "notes.txt"
    elsewhere.write_text("mine")
    (out / "manifest.jsonl").symlink_to(elsewhere)
    with pytest.raises(OutputError, match="resolves outside the output folder"):
        make_dataset([preset], [src], out)
    assert elsewhere.read_text() == "mine" and sorted(os.listdir(out)) == ["manifest.jsonl"]
    inside = out / "real.jsonl"  # the neighbour: a link that stays inside is followed
    (out / "manifest.jsonl").unlink()
    (out / "manifest.jsonl").symlink_to(inside)
    make_dataset([preset], [src], out)
    assert len(inside.read_text().splitlines()) == 2


# ------------------------- class 20: packets flagged discard are counted as a decoder does


def _discarding_mp4(tmp_path: Path) -> Path:
    """80 frames of H.264, cut with FFmpeg's ``-ss`` and stream copy: an edit list whose
    leading packets the demuxer flags discard (decoded as references, no frame out)."""
    import shutil
    import subprocess

    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        pytest.skip("needs the ffmpeg command")
    source, cut = tmp_path / "in.mp4", tmp_path / "cut.mp4"
    quiet = [ffmpeg, "-loglevel", "error", "-y"]
    subprocess.run(
        [*quiet, "-f", "lavfi", "-i", "testsrc=size=64x48:rate=20", "-frames:v", "80"]
        + ["-c:v", "libx264", "-g", "40", "-pix_fmt", "yuv420p", str(source)],
        check=True,
        timeout=60,
    )
    subprocess.run([*quiet, "-ss", "0.33", "-i", str(source), "-c", "copy", str(cut)], check=True)
    return cut


def test_class20_key_frames_count_the_frames_a_decoder_gives(tmp_path):
    import av

    from motionfx.io.segments import plan_ranges, scan_key_frames

    cut = _discarding_mp4(tmp_path)
    with av.open(str(cut)) as container:
        flagged = sum(p.is_discard for p in container.demux(video=0) if p.size)
    with av.open(str(cut)) as container:
        decoded = sum(1 for _ in container.decode(video=0))
    assert flagged > 0 and decoded == 80 - flagged  # the case: 7 flagged, 73 frames here
    keys = scan_key_frames(cut)
    assert len(keys.pts) == decoded  # was 80: "frames 0 to 39 decode to 33 frames, not 40"
    ranges = plan_ranges(keys, 2)
    assert sum(r.count for r in ranges) == decoded
    assert all(keys.pts[r.index] == r.start for r in ranges)  # each starts at a kept frame


def test_class20_the_ranges_of_a_discarding_video_render_the_one_process_frames(tmp_path):
    from motionfx.io.segments import plan_ranges, scan_key_frames
    from motionfx.presets import resolve_preset
    from motionfx.rendering import Encoding, render
    from motionfx.rendering.chunked import render_range

    cut = _discarding_mp4(tmp_path)
    preset = resolve_preset("zoom-in")
    render(preset, cut, tmp_path / "single", quiet=True)
    single = [cv2.imread(str(p)) for p in sorted((tmp_path / "single").iterdir())]
    chunked = []
    for i, part in enumerate(plan_ranges(scan_key_frames(cut), 2)):
        n, _ = render_range(
            preset,
            cut,
            part,
            tmp_path / f"range{i}",
            tmp_path / "out",
            method=preset.method,
            size=None,
            frame_size=(64, 48),
            max_pixels=None,
            encoding=Encoding(),
            rate=20,
            end=None,
        )
        assert n == part.count
        chunked += [cv2.imread(str(p)) for p in sorted((tmp_path / f"range{i}").iterdir())]
    assert len(chunked) == len(single) == 73
    assert all(np.array_equal(a, b) for a, b in zip(chunked, single))
