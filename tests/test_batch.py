"""motionfx batch (issue 13): many inputs rendered by Dask tasks, locally and on a cluster.

A LocalCluster of 2 worker processes on 127.0.0.1, and a scheduler and a worker started as
separate processes (``dask scheduler`` / ``dask worker``), both bounded in time; the outputs
are byte-identical to a serial render of the same items; a worker killed in the middle of a
batch loses no item and duplicates none; a bad item is one line and exit 2, the others are
written; a rerun skips complete outputs, ``--force`` redoes them.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import cv2
import numpy as np
import pytest

from motionfx.cli import main
from motionfx.errors import MotionfxError
from motionfx.rendering import render
from motionfx.rendering.cluster import open_client
from motionfx.workflows import batch
from motionfx.workflows.batch import STAMP_DIR, batch_render, expand_inputs, output_names

VENV_BIN = Path(sys.executable).parent
#: Every wait on a server process is bounded by this.
SERVER_TIMEOUT = 60.0


def textured(path: Path, seed: int, size=(64, 48)) -> Path:
    """A smooth random texture (BGR, 8-bit), written as PNG."""
    rng = np.random.default_rng(seed)
    w, h = size
    noise = rng.random((h // 4 + 2, w // 4 + 2, 3)).astype(np.float32)
    img = cv2.resize(noise, (w, h), interpolation=cv2.INTER_CUBIC)
    img = np.clip(img * 255, 0, 255).astype(np.uint8)
    path.parent.mkdir(parents=True, exist_ok=True)
    assert cv2.imwrite(str(path), img)
    return path


def small_preset(folder: Path, name: str = "tiny-zoom", method: str = "green", frames=None) -> Path:
    """A 3-frame zoom (both axes) for 64x48 inputs."""
    sample = textured(folder / f"{name}-sample.png", 99)
    frames = frames or (
        "  - {}\n"
        "  - {x: {u0: -1, x_U: 32}, y: {v0: -1, y_V: 24}}\n"
        "  - {x: {u0: -2, x_U: 32}, y: {v0: 1.5, y_V: 24}}\n"
    )
    path = folder / f"{name}.yaml"
    path.write_text(
        f"name: {name}\ndescription: A test zoom. Made for the tests.\nsample: {sample}\n"
        f"reference_size: [64, 48]\nfps: 10\nloop: none\nmethod: {method}\nframes:\n{frames}"
    )
    return path


@pytest.fixture(scope="module")
def client():
    """A LocalCluster of 2 worker processes on 127.0.0.1, one thread each."""
    with open_client(workers=2) as c:
        yield c


@pytest.fixture
def items(tmp_path):
    inputs = [textured(tmp_path / "in" / f"img{k}.png", k) for k in range(4)]
    return small_preset(tmp_path), inputs


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (stamps excluded) by relative path, with its bytes."""
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and STAMP_DIR not in p.parts
    }


def serial(preset: Path, inputs: list[Path], out: Path, fmt: str) -> dict[str, bytes]:
    """The same items rendered one by one with motionfx.render in this process."""
    for path, name in zip(inputs, output_names(inputs)):
        render(preset, path, batch.output_path(out, name, fmt), quiet=True)
    return tree(out)


def decoded(path: Path) -> list[np.ndarray]:
    cap = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, frame = cap.read()
        if not ok:
            return frames
        frames.append(frame)


# ------------------------------------------------------------------ identical to serial


def test_local_cluster_png_frames_equal_a_serial_render(client, items, tmp_path):
    preset, inputs = items
    # a video among the images: the schedule runs over its frames
    video = tmp_path / "in" / "clip.mp4"
    render(preset, inputs[0], video, quiet=True)
    inputs = [*inputs[:3], video]
    summary = batch_render(preset, inputs, tmp_path / "dask", "png", client=client)
    assert [i.status for i in summary.items] == ["rendered"] * 4
    assert all(i.frames == 3 for i in summary.items)
    got, want = tree(tmp_path / "dask"), serial(preset, inputs, tmp_path / "serial", "png")
    assert len(want) == 4 * 3 and got == want  # PNG frames byte for byte


def test_local_cluster_mp4_bytes_equal_a_serial_render(client, items, tmp_path):
    # libx264 with the same settings gives the same bytes in a worker (MOTIONFX_THREADS=1)
    # and here (measured: identical .mp4 files); .webm is compared decoded (its muxer's bytes
    # differ from run to run, the frames do not).
    preset, inputs = items
    batch_render(preset, inputs[:2], tmp_path / "dask", "mp4", client=client)
    assert tree(tmp_path / "dask") == serial(preset, inputs[:2], tmp_path / "serial", "mp4")
    batch_render(preset, inputs[:1], tmp_path / "dask", "webm", client=client)
    render(preset, inputs[0], tmp_path / "one.webm", quiet=True)
    a, b = decoded(tmp_path / "dask" / "img0.webm"), decoded(tmp_path / "one.webm")
    assert len(a) == len(b) == 3 and all(np.array_equal(x, y) for x, y in zip(a, b))


# ------------------------------------------------------------------ a killed worker


def test_a_worker_killed_mid_batch_loses_and_duplicates_nothing(items, tmp_path):
    preset, _ = items
    inputs = [textured(tmp_path / "big" / f"p{k}.png", 10 + k, (256, 192)) for k in range(6)]
    killed = []

    with open_client(workers=2) as c:

        def on_item(result):
            if killed:
                return
            busy = [w for w, keys in c.processing().items() if keys]
            assert busy, "no task was running when the first item finished"
            pids = c.run(os.getpid, workers=busy[:1])
            pid = next(iter(pids.values()))
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

        summary = batch_render(preset, inputs, tmp_path / "dask", "png", client=c, on_item=on_item)
    assert killed
    assert [i.input for i in summary.items] == [str(p) for p in inputs]  # each item once
    assert [i.status for i in summary.items] == ["rendered"] * 6
    got = tree(tmp_path / "dask")
    want = serial(preset, inputs, tmp_path / "serial", "png")
    # every output complete and equal to the serial one: a retried item rewrote the same
    # bytes (idempotent), nothing extra. A killed worker's staging may remain, under the
    # temporary names that clear_stale removes on a later write of that target.
    leftovers = {k for k in got if k not in want}
    assert all(re.search(r"\.motionfx-.*(tmp|old)", k) for k in leftovers), leftovers
    assert {k: v for k, v in got.items() if k in want} == want
    stamps = sorted((tmp_path / "dask" / STAMP_DIR).iterdir())
    assert [p.name for p in stamps] == [f"p{k}.json" for k in range(6)]


# ------------------------------------------------------------------ a separate cluster


@contextmanager
def dask_processes(tmp_path: Path):
    """A ``dask scheduler`` and a ``dask worker`` as separate processes on 127.0.0.1, their
    address yielded; both killed at the end, whatever happens."""
    info = tmp_path / "scheduler.json"
    env = {**os.environ, "MOTIONFX_THREADS": "1"}
    logs = [open(tmp_path / f"{n}.log", "w") for n in ("scheduler", "worker")]
    procs = []
    try:
        procs.append(
            subprocess.Popen(
                [VENV_BIN / "dask", "scheduler", "--host", "127.0.0.1", "--port", "0"]
                + ["--no-dashboard", "--scheduler-file", str(info)],
                stdout=logs[0],
                stderr=subprocess.STDOUT,
                env=env,
                start_new_session=True,
            )
        )
        deadline = time.monotonic() + SERVER_TIMEOUT
        while not info.exists() or not info.read_text().strip():
            assert time.monotonic() < deadline, "the scheduler did not start"
            assert procs[0].poll() is None, (tmp_path / "scheduler.log").read_text()
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(
            subprocess.Popen(
                [VENV_BIN / "dask", "worker", address, "--host", "127.0.0.1"]
                + ["--nthreads", "1", "--no-dashboard", "--death-timeout", "60"],
                stdout=logs[1],
                stderr=subprocess.STDOUT,
                env=env,
                start_new_session=True,
            )
        )
        from distributed import Client

        with Client(address, timeout=SERVER_TIMEOUT, set_as_default=False) as c:
            c.wait_for_workers(1, timeout=SERVER_TIMEOUT)
        yield address
    finally:
        for proc in reversed(procs):
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=SERVER_TIMEOUT)
        for log in logs:
            log.close()


def run_cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "motionfx", *args],
        text=True,
        capture_output=True,
        timeout=300,
        env={**os.environ, **(env or {})},
    )


def test_separate_scheduler_and_worker_processes(items, tmp_path):
    preset, inputs = items
    with dask_processes(tmp_path) as address:
        out = tmp_path / "remote"
        args = ("batch", str(preset), str(inputs[0].parent), "-o", str(out), "--format", "png")
        done = run_cli(*args, "--scheduler", address, "--json")
        assert done.returncode == 0, done.stderr
        report = json.loads(done.stdout)
        assert (report["rendered"], report["failed"]) == (4, 0)
        # MOTIONFX_SCHEDULER does the same when --scheduler is not given; complete: skipped
        again = run_cli(*args, "--json", env={"MOTIONFX_SCHEDULER": address})
        assert again.returncode == 0, again.stderr
        assert json.loads(again.stdout)["skipped"] == 4
    assert tree(out) == serial(preset, inputs, tmp_path / "serial", "png")


def test_a_malformed_scheduler_address_is_one_line(items, tmp_path):
    preset, inputs = items
    done = run_cli(
        "batch", str(preset), str(inputs[0]), "-o", str(tmp_path / "o"), "--scheduler", "bad"
    )
    assert done.returncode == 2
    [line] = done.stderr.splitlines()
    assert line.startswith(
        "motionfx: error: --scheduler: 'bad' is not an address like tcp://host:8786 ("
    ), line


# ------------------------------------------------------------------ bad items, reruns


def test_a_bad_item_is_one_line_exit_2_and_the_others_are_written(items, tmp_path, capsys):
    preset, inputs = items
    bad = tmp_path / "in" / "broken.png"
    bad.write_bytes(b"not a png")
    huge = textured(tmp_path / "in" / "huge.png", 7, (200, 200))
    out = tmp_path / "out"
    argv = ["batch", str(preset), *map(str, inputs), str(bad), str(huge), "-o", str(out)]
    argv += ["--format", "gif", "--workers", "0", "--max-pixels", "10000"]
    status = main(argv)
    err = capsys.readouterr().err.splitlines()
    assert status == 2
    assert [line for line in err if "broken.png:" in line] == [
        f"motionfx: error: {bad}: not an image format OpenCV can read "
        "(PNG, JPEG, TIFF, WebP, BMP, GIF, PNM, ...)"
    ]
    assert len([line for line in err if "huge.png:" in line and "max_pixels" in line]) == 1
    assert err[-1].startswith("motionfx: error: batch tiny-zoom: 6 items: 4 rendered")
    assert sorted(p.name for p in out.iterdir() if p.is_file()) == [f"img{k}.gif" for k in range(4)]
    # --json: the same summary, machine-readable, on stdout
    status = main([*argv, "--json", "-q"])
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    assert status == 2 and (report["skipped"], report["failed"], report["rendered"]) == (4, 2, 0)
    assert [i["input"] for i in report["items"] if i["status"] == "failed"] == [str(bad), str(huge)]
    assert captured.err.count("broken.png") == 2  # its line, and the summary naming it


def test_rerun_skips_complete_outputs_and_force_redoes_them(items, tmp_path):
    preset, inputs = items
    out = tmp_path / "out"
    first = batch_render(preset, inputs, out, "gif")
    assert first.count("rendered") == 4
    mtimes = {p.name: p.stat().st_mtime_ns for p in out.glob("*.gif")}
    again = batch_render(preset, inputs, out, "gif")
    assert again.count("skipped") == 4
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("*.gif")} == mtimes
    # what invalidates a stamp: the input touched, another option, the preset edited
    os.utime(inputs[1], ns=(time.time_ns(), time.time_ns() + 10**9))
    assert [i.status for i in batch_render(preset, inputs, out, "gif").items] == [
        "skipped",
        "rendered",
        "skipped",
        "skipped",
    ]
    assert batch_render(preset, inputs, out, "gif", method="exact").count("rendered") == 4
    preset.write_text(preset.read_text().replace("fps: 10", "fps: 11"))
    assert batch_render(preset, inputs, out, "gif", method="exact").count("rendered") == 4
    # an output removed behind the stamp's back is rendered again
    (out / "img2.gif").unlink()
    redo = batch_render(preset, inputs, out, "gif", method="exact")
    assert [i.status for i in redo.items].count("rendered") == 1
    forced = batch_render(preset, inputs, out, "gif", method="exact", force=True)
    assert forced.count("rendered") == 4


def test_cli_rerun_and_force(items, tmp_path, capsys):
    preset, inputs = items
    argv = ["batch", str(preset), str(inputs[0]), "-o", str(tmp_path / "o"), "--workers", "0"]
    assert main([*argv, "--format", "webp"]) == 0
    assert "1 rendered" in capsys.readouterr().err
    assert main([*argv, "--format", "webp"]) == 0
    assert "1 skipped" in capsys.readouterr().err
    assert main([*argv, "--format", "webp", "--force", "-q"]) == 0
    assert capsys.readouterr().err == ""  # -q: errors only


# ------------------------------------------------------------------ inputs and names


def test_inputs_folders_globs_deduplicated_and_bounded(tmp_path, monkeypatch):
    for name in ("b.png", "a.jpg", "c.mp4", "e.tif", ".hidden.png", "notes.txt"):
        (tmp_path / name).write_bytes(b"x")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "d.png").write_bytes(b"x")
    found = expand_inputs([tmp_path, str(tmp_path / "*.png"), str(tmp_path / "**" / "d.png")])
    assert [p.name for p, _ in found] == ["a.jpg", "b.png", "c.mp4", "e.tif", "d.png"]
    assert all(err is None for _, err in found)
    # earlier outputs in an output folder under the inputs are not inputs again
    (tmp_path / "sub" / "old.png").write_bytes(b"x")
    found = expand_inputs([str(tmp_path / "**" / "*.png")], exclude=tmp_path / "sub")
    assert [p.name for p, _ in found] == ["b.png"]
    monkeypatch.setattr(batch, "MAX_ITEMS", 3)
    with pytest.raises(MotionfxError, match="more than 3 inputs in one batch"):
        expand_inputs([tmp_path])
    with pytest.raises(MotionfxError, match="more than 3 inputs in one batch"):
        expand_inputs([str(tmp_path / "**" / "*")])


def test_colliding_names_get_a_stable_hash_suffix(tmp_path):
    a, b, c = Path("x/photo.png"), Path("y/photo.jpg"), Path("y/other.png")
    names = output_names([a, b, c])
    assert names[2] == "other" and names[0] != names[1]
    assert all(re.fullmatch(r"photo-[0-9a-f]{8}", n) for n in names[:2])
    assert output_names([b, a, c]) == [names[1], names[0], "other"]  # order does not matter
    assert output_names([Path("P.png"), Path("p.png")])[0].startswith("P-")  # case-insensitive
    assert output_names([Path(f"{STAMP_DIR}.png")])[0] != STAMP_DIR


def test_an_unknown_format_is_one_line(items, tmp_path, capsys):
    preset, inputs = items
    argv = ["batch", str(preset), str(inputs[0]), "-o", str(tmp_path), "--format", "avi"]
    assert main([*argv, "--workers", "0"]) == 2
    assert capsys.readouterr().err.splitlines() == [
        "motionfx: error: format 'avi' is not one of mp4, webm, gif, webp, png"
    ]
