"""Hostile inputs, round three (issue 23): what a third held-out round found after
tests/test_hostile2.py.

Each test names the class of the issue it covers. Most run ``python -m motionfx ...`` as a
subprocess and assert the exit status, one printable error line and the state of every path;
the cluster tests attack a running cluster from a process of another user (uid 65534).
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from motionfx.errors import MotionfxError

from .test_hostile2 import motionfx, one_error_line  # the round-two helpers, shared

W, H = 24, 16


# --------------------------------------------------------------------------------- helpers


# ----------------------------------------------- class 1: other users let into the cluster

# A client of uid 65534 that connects to ADDRESS, plain or with TLS certificates of its own,
# and asks for a task that writes TARGET. Everything it needs is imported before it drops
# root (the interpreter itself is not readable by uid 65534 on every machine).
ATTACK = r"""
import json, os, sys
import distributed, distributed.comm.tcp, distributed.comm.core, distributed.protocol
import distributed.client, distributed.utils, distributed.comm.utils, concurrent.futures
from distributed import Client, Security
own = Security.temporary()
os.setgid(65534)
os.setuid(65534)
assert os.getuid() == 65534 and os.geteuid() == 65534
def write(path):
    with open(path, "w") as f:
        f.write("ran")
out = {}
for address in sys.argv[2:]:
    try:
        sec = own if address.startswith("tls://") else None
        client = Client(address, timeout=5, set_as_default=False, security=sec)
    except BaseException as exc:
        out[address] = "refused: " + type(exc).__name__
        continue
    try:
        client.submit(write, sys.argv[1], pure=False).result(timeout=20)
        out[address] = "RAN"
    except BaseException as exc:
        out[address] = "failed: " + type(exc).__name__
print(json.dumps(out))
"""

needs_root = pytest.mark.skipif(
    not hasattr(os, "geteuid") or os.geteuid() != 0, reason="needs root to become uid 65534"
)


def _attack(target: Path, *addresses: str) -> dict[str, str]:
    import json

    proc = subprocess.run(
        [sys.executable, "-c", ATTACK, str(target), *addresses],
        capture_output=True,
        text=True,
        timeout=150,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _http_status(port: int, route: str) -> int:
    import urllib.error
    import urllib.request

    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}{route}", timeout=10) as reply:
            return reply.status
    except urllib.error.HTTPError as err:
        return err.code


@needs_root
def test_class1_another_user_is_refused_by_the_local_cluster(tmp_path):
    from distributed import LocalCluster

    from motionfx.rendering.cluster import open_client

    drop = tmp_path / "drop"
    drop.mkdir()
    drop.chmod(0o777)
    # The control: the same attacker against an unsecured scheduler on 127.0.0.1 runs its
    # task (this is what motionfx's cluster did before), so a refusal below is not the
    # attacker's own failure.
    with LocalCluster(
        n_workers=1, processes=False, protocol="tcp://", host="127.0.0.1", dashboard_address=None
    ) as unsecured:
        control = _attack(drop / "control", unsecured.scheduler_address)
    assert control == {unsecured.scheduler_address: "RAN"}, control
    assert (drop / "control").read_text() == "ran"

    with open_client(workers=1) as client:
        info = client.scheduler_info()
        assert client.scheduler.address.startswith("tls://127.0.0.1:")
        servers = [client.scheduler.address]
        for worker, spec in info["workers"].items():
            servers += [worker, spec["nanny"]]
        assert all(s.startswith("tls://127.0.0.1:") for s in servers), servers
        # No dashboard, and the HTTP server Dask starts anyway (plain HTTP, no access
        # control) serves nothing: not the dashboard, not the workers' list, not even health
        http_port = info["services"]["dashboard"]
        for route in ("/status", "/health", "/info/main/workers.html", "/json/identity.json"):
            assert _http_status(http_port, route) == 404, route
        hostport = [s.split("://", 1)[1] for s in servers]
        targets = [f"tls://{h}" for h in hostport] + [f"tcp://{hostport[0]}"]
        result = _attack(drop / "pwned", *targets)
        # This process's own client still works
        assert client.submit(sum, [1, 2]).result() == 3
    assert set(result) == set(targets)
    assert all(v.startswith("refused") for v in result.values()), result
    assert not (drop / "pwned").exists()


# ------------------------------------------------------ class 15: Dask errors in one line


class _Server:
    """A TCP service on 127.0.0.1 that is not Dask: ``reply`` to what it is sent (an HTTP
    400 like the README's example address gave), or silence."""

    def __init__(self, reply: bytes | None):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen()
        self.port = self.sock.getsockname()[1]
        self.reply = reply
        self.conns: list[socket.socket] = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.conns.append(conn)
            if self.reply is not None:
                try:
                    conn.settimeout(5)
                    conn.recv(65536)
                    conn.sendall(self.reply)
                except OSError:
                    pass

    def close(self):
        self.sock.close()
        for c in self.conns:
            c.close()


@pytest.mark.parametrize(
    "reply",
    [
        b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n",
        b"\xff" * 8 + b"x" * 100,  # a length of 2**64 - 1
        b"\x00" * 8,  # a zero length
        None,  # says nothing
    ],
    ids=["http-400", "huge-length", "zero-length", "silent"],
)
def test_class15_a_service_that_is_not_dask_is_one_error_in_time(reply):
    from motionfx.rendering import cluster

    server = _Server(reply)
    try:
        t0 = time.monotonic()
        with pytest.raises(MotionfxError, match="Dask") as err:
            with cluster.open_client(scheduler=f"tcp://127.0.0.1:{server.port}"):
                pass
        seconds = time.monotonic() - t0
    finally:
        server.close()
    assert "\n" not in str(err.value)
    assert seconds < cluster.CONNECT_TIMEOUT + cluster.HANDSHAKE_TIMEOUT + 5, seconds


@pytest.mark.parametrize(
    "address, needle",
    [
        ("tcp://a:b:1", "not an address"),
        ("tcp://127.0.0.1:99999", "not an address"),
        ("inproc://x:1", "not an address"),
        ("tls://127.0.0.1:1", "no client certificate"),
        ("tcp://127.0.0.1:1", "cannot reach"),
    ],
)
def test_class15_bad_scheduler_addresses_are_one_line(address, needle):
    from motionfx.rendering import cluster

    t0 = time.monotonic()
    with pytest.raises(MotionfxError, match=needle) as err:
        with cluster.open_client(scheduler=address):
            pass
    assert "\n" not in str(err.value)
    assert time.monotonic() - t0 < cluster.CONNECT_TIMEOUT + 5


def test_class15_the_cli_says_one_line_for_an_http_service(tmp_path):
    server = _Server(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")
    try:
        from motionfx.presets import resolve_preset

        sample = resolve_preset("zoom-in").sample
        proc = motionfx(
            "batch",
            "zoom-in",
            str(sample),
            "-o",
            str(tmp_path / "out"),
            "--format",
            "gif",
            "--scheduler",
            f"tcp://127.0.0.1:{server.port}",
            cwd=tmp_path,
            timeout=90,
        )
    finally:
        server.close()
    one_error_line(proc, "does not speak Dask's protocol")
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def _children(pid: int) -> list[int]:
    """The child processes of ``pid``, forked by any of its threads (Dask's event loop
    thread starts the workers)."""
    found = []
    for children in Path(f"/proc/{pid}/task").glob("*/children"):
        try:
            found += [int(p) for p in children.read_text().split()]
        except OSError:
            continue
    return found


def _interrupted_batch(tmp_path: Path, when) -> subprocess.CompletedProcess:
    """``batch --workers 2`` sent SIGINT once ``when(proc)`` is true (polled every 20 ms)."""
    import signal

    from motionfx.presets import resolve_preset

    sample = resolve_preset("zoom-in").sample
    args = [sys.executable, "-m", "motionfx", "batch", "zoom-in", str(sample)]
    args += ["-o", str(tmp_path / "out"), "--format", "gif", "--workers", "2"]
    proc = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while proc.poll() is None and not when(proc) and time.monotonic() < deadline:
            time.sleep(0.02)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return subprocess.CompletedProcess(args, proc.returncode, out, err)


def _one_line_either_way(proc, tmp_path: Path) -> None:
    err = proc.stderr.decode()
    assert "Traceback" not in err and "Exception ignored" not in err, err
    assert "never retrieved" not in err, err
    assert len(err.splitlines()) == 1, err
    if proc.returncode == 0:  # it finished before the signal came
        assert " 1 rendered" in err and (tmp_path / "out" / "zoom.gif").exists()
    else:
        assert (proc.returncode, err) == (130, "motionfx: interrupted\n")
        assert not list(tmp_path.rglob("*.gif"))


def test_class15_ctrl_c_while_local_workers_start_is_one_line(tmp_path):
    # the signal as soon as the first worker process exists: the cluster is half started
    started = time.monotonic()
    proc = _interrupted_batch(tmp_path, lambda p: bool(_children(p.pid)))
    assert time.monotonic() - started < 60
    _one_line_either_way(proc, tmp_path)
    assert proc.returncode == 130


@pytest.mark.parametrize("delay", [0.6, 1.2, 1.8])
def test_class15_ctrl_c_in_the_first_seconds_is_one_line(tmp_path, delay):
    # while the command's modules import (before main holds signals), or just after
    started = time.monotonic()
    proc = _interrupted_batch(tmp_path, lambda p: time.monotonic() - started > delay)
    _one_line_either_way(proc, tmp_path)


# ------------------------------- class 6: a signal a library swallows still stops the commit

# The render of FORMAT, in which the encoder's last step receives SIGINT and swallows the
# KeyboardInterrupt, as a library did during a 900x900 GIF: the run went on, replaced the
# GIF, printed its summary, then "interrupted", exit 130.
SWALLOW = r"""
import os, signal, sys
from motionfx.io import animations, frames, video
cls = {"gif": animations.GifWriter, "png": frames.PngFramesWriter, "mp4": video.VideoWriter}[
    sys.argv[1]
]
real = cls.close

def close(self):
    try:
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10000):
            pass  # the handler runs between two bytecodes
    except KeyboardInterrupt:
        pass  # what the library did with it
    real(self)

cls.close = close
from motionfx.cli import main
sys.exit(main(sys.argv[2:]))
"""


@pytest.mark.parametrize("fmt", ["gif", "png", "mp4"])
def test_class6_an_interrupt_a_library_swallowed_replaces_nothing(tmp_path, fmt):
    from motionfx.presets import resolve_preset

    from .test_hostile2 import listing

    sample = resolve_preset("zoom-in").sample
    target = tmp_path / ("frames" if fmt == "png" else f"a.{fmt}")
    render = ["render", "zoom-in", "-i", str(sample), "-o", str(target), "--size", "24x16"]
    first = subprocess.run(
        [sys.executable, "-m", "motionfx", *render, "--method", "exact", "-q"],
        cwd=tmp_path,
        capture_output=True,
        timeout=120,
    )
    assert first.returncode == 0, first.stderr
    before = listing(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-c", SWALLOW, fmt, *render],
        cwd=tmp_path,
        capture_output=True,
        timeout=120,
    )
    assert (proc.returncode, proc.stderr.decode()) == (130, "motionfx: interrupted\n")
    assert listing(tmp_path) == before  # the old output, and no temporary left


# ------------------------------------------------- classes 11 and 16: frame rates and time


def _far_apart_mkv(path: Path, last_seconds: int = 100_000) -> Path:
    """Three frames, the last at ``last_seconds``: a few kB that ask for millions of frames."""
    import av
    import numpy as np

    with av.open(str(path), "w") as out:
        stream = out.add_stream("ffv1", rate=10)
        stream.width, stream.height = W, H
        stream.pix_fmt = "bgr0"
        stream.time_base = __import__("fractions").Fraction(1, 1000)
        for i, pts in enumerate((0, 100, last_seconds * 1000)):
            frame = av.VideoFrame.from_ndarray(
                np.full((H, W, 3), 40 * i, np.uint8), format="bgr24"
            ).reformat(format="bgr0")
            frame.pts = pts
            frame.time_base = stream.time_base
            for packet in stream.encode(frame):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)
    return path


def test_class11_resampling_far_apart_timestamps_is_bounded(tmp_path):
    clip = _far_apart_mkv(tmp_path / "far.mkv")
    assert clip.stat().st_size < 20_000
    t0 = time.monotonic()
    proc = motionfx(
        "render", "zoom-in", "-i", str(clip), "--fps", "25", "-o", "out.mp4", cwd=tmp_path
    )
    one_error_line(proc, "far.mkv", "more than 100000")
    assert time.monotonic() - t0 < 60
    assert not (tmp_path / "out.mp4").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["far.mkv"]


def test_class11_the_resampler_itself_stops_at_its_limit():
    from fractions import Fraction

    import numpy as np

    from motionfx.errors import InputError
    from motionfx.io import resample

    frames = [(np.zeros((2, 2, 3), np.uint8), Fraction(t)) for t in (0, 1, 100_000)]
    # Unknown duration: the bound is the only thing between this and 2.5 M frames
    with pytest.raises(InputError, match="more than 1000 frames"):
        list(resample(iter(frames), 25, None, limit=1000))
    # The neighbour that fits: 1 s at 25 fps is 25 frames (+ the last frame's interval)
    short = [(np.zeros((2, 2, 3), np.uint8), Fraction(t, 25)) for t in range(3)]
    assert len(list(resample(iter(short), 25, Fraction(3, 25), limit=3))) == 3


@pytest.mark.parametrize("value", ["1e-7", "1e-300", "5e-5", "1001"])
def test_class16_a_tiny_or_huge_fps_is_refused_at_the_option(tmp_path, value):
    proc = motionfx("render", "zoom-in", "--fps", value, "-o", "out.gif", cwd=tmp_path)
    err = proc.stderr.decode()
    assert proc.returncode == 2 and "Traceback" not in err, err
    assert "--fps" in err and "out of range" in err and "0.0001 to 1000" in err, err
    assert not (tmp_path / "out.gif").exists()


@pytest.mark.parametrize("value", ["1e-7", "0.00005", "1e9"])
def test_class16_a_tiny_or_huge_fps_in_a_preset_is_refused_at_load(tmp_path, value):
    from motionfx.presets import resolve_preset

    sample = resolve_preset("zoom-in").sample
    preset = tmp_path / "p.yaml"
    preset.write_text(
        f"name: p\nsample: {sample}\nreference_size: [{W}, {H}]\nfps: {value}\n"
        "frames:\n  - x: {u0: 1.5}\n"
    )
    proc = motionfx("render", str(preset), "-o", "out.gif", cwd=tmp_path)
    one_error_line(proc, "p.yaml", "fps", "0.0001 to 1000")


def test_class16_the_python_api_refuses_a_tiny_fps(tmp_path):
    from motionfx import render

    with pytest.raises(MotionfxError, match="fps must be from"):
        render("zoom-in", output=tmp_path / "x.gif", fps=1e-7)
    assert not (tmp_path / "x.gif").exists()


# ------------------------------------------------------- class 10: the thread count's cap


@pytest.mark.parametrize("value", ["2147483648", "100000", "257", "99999999999999999999"])
def test_class10_motionfx_threads_is_capped(tmp_path, value):
    env = {**os.environ, "MOTIONFX_THREADS": value}
    t0 = time.monotonic()
    proc = motionfx("render", "zoom-in", "-o", "out.gif", cwd=tmp_path, env=env, timeout=60)
    one_error_line(proc, "MOTIONFX_THREADS", "from 0 to 256")
    assert time.monotonic() - t0 < 60
    assert not (tmp_path / "out.gif").exists()


def test_class10_threads_option_is_capped_and_the_cap_is_accepted(tmp_path):
    from motionfx.engine import threads

    proc = motionfx("--threads", "100000", "render", "zoom-in", "-o", "o.gif", cwd=tmp_path)
    one_error_line(proc, "--threads", "0 to 256")
    before = threads.get_threads()
    try:
        assert threads.set_threads(threads.MAX_THREADS) == 256  # the cap itself is allowed
        with pytest.raises(ValueError, match="from 0 to 256"):
            threads.set_threads(257)
    finally:
        threads.set_threads(before)


# ------------------------------------- class 12: a comparison's methods, a long description


@pytest.mark.parametrize(
    "methods", ["green,green", "green,exact,green", ",".join(["green", "exact"] * 24)]
)
def test_class12_compare_refuses_a_method_given_twice(tmp_path, methods):
    proc = motionfx("compare", "zoom-in", "--methods", methods, "-o", "c.mp4", cwd=tmp_path)
    err = proc.stderr.decode()
    assert proc.returncode == 2 and "Traceback" not in err, err
    assert "given twice" in err and len(err.splitlines()) <= 3, err
    assert not (tmp_path / "c.mp4").exists()


def test_class12_the_python_api_refuses_duplicates_before_reading_the_input(tmp_path):
    from motionfx.rendering.compare import check_methods
    from motionfx.rendering.pipeline import comparison_still, render_comparison

    missing = tmp_path / "missing.png"  # a read would fail with "no such file" first
    with pytest.raises(MotionfxError, match="given twice"):
        render_comparison("zoom-in", missing, tmp_path / "c.mp4", methods=["exact", "exact"])
    with pytest.raises(MotionfxError, match="given twice"):
        comparison_still("zoom-in", 0, missing, methods=["green"] * 48)
    with pytest.raises(MotionfxError, match="unknown method"):
        check_methods(["green", "nope"])
    assert check_methods(["freeman", "green"]) == ("freeman", "green")  # any order, once each


def _first_sentence_reference(text: str) -> str:
    """The definition before the fix (quadratic, kept here as the reference)."""
    import re

    from motionfx.cli.presets import _ABBREVIATIONS, _SENTENCE_END

    text = " ".join(text.split())
    for end in _SENTENCE_END.finditer(text):
        last = re.search(r"[\w.]*$", text[: end.start()])
        word = last.group().lower() if last else ""
        if end.group() == "." and word in _ABBREVIATIONS:
            continue
        return text[: end.end()]
    return text


def test_class12_first_sentence_is_linear_and_unchanged():
    import random

    from motionfx.cli.presets import first_sentence

    rng = random.Random(23)
    words = ["Fig.", "e.g.", "I.e.", "A", "x.y.", "eq.", "Zoom", "in.", "out!", "why?", "al."]
    for _ in range(400):
        text = " ".join(rng.choice(words) for _ in range(rng.randint(0, 30)))
        assert first_sentence(text) == _first_sentence_reference(text), text
    hostile = "Fig. A " * 10_000 + "x" * 1000  # 71 kB, every full stop an abbreviation
    t0 = time.monotonic()
    assert first_sentence(hostile) == " ".join(hostile.split())
    # linear: 71 kB in well under a second (the quadratic form took 24-50 s on 60 kB)
    assert time.monotonic() - t0 < 5.0


# ---------------------------------------------- class 21: a sample that YAML reads as a date


@pytest.mark.parametrize(
    "value, kind", [("2001-12-14", "date"), ("12", "int"), ("[a]", "list"), ("1.5", "float")]
)
def test_class21_a_sample_that_is_not_a_string_says_so_once(tmp_path, value, kind):
    from motionfx.presets import load_preset

    path = tmp_path / "d.yaml"
    path.write_text(
        f"name: d\nsample: {value}\nreference_size: [24, 16]\nfps: 10\nframes:\n  - x: {{u0: 1.5}}\n"
    )
    with pytest.raises(MotionfxError) as err:
        load_preset(path)
    message = str(err.value)
    assert message.count("field 'sample'") == 1 and message.count(str(path)) == 1, message
    assert "must be a string" in message and "not a usable path" not in message, message


# ------------------------------------------------------------ class 7: SIGHUP as SIGTERM


@pytest.mark.parametrize("output", ["out.mp4", "frames/"])
def test_class7_sighup_cleans_up_like_sigterm(tmp_path, output):
    """A hang-up mid-render: status 129, one line, nothing staged or created left behind."""
    import signal

    proc = subprocess.Popen(
        [sys.executable, "-m", "motionfx", "render", "zoom-in", "--size", "640x480"]
        + ["-o", str(tmp_path / "out" / output)],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            staged = [p for p in tmp_path.rglob("*") if p.name.startswith(".")]
            if staged:
                break
            time.sleep(0.05)
        assert staged, "no staged output appeared"
        time.sleep(0.3)
        proc.send_signal(signal.SIGHUP)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 129, err
    assert err.decode().splitlines() == ["motionfx: terminated"], err
    assert sorted(tmp_path.rglob("*")) == [], sorted(tmp_path.rglob("*"))


# ---------------------------------------------- class 5: replacing a folder of PNG frames


@pytest.mark.parametrize("kind", ["folder", "symlink", "fifo"])
def test_class5_a_frame_named_thing_that_is_not_a_file_is_not_deleted(tmp_path, kind):
    frames = tmp_path / "frames"
    frames.mkdir()
    (frames / "frame_00000.png").write_bytes(b"old frame")
    odd = frames / "frame_00099.png"
    if kind == "folder":
        odd.mkdir()
        (odd / "notes.txt").write_text("mine")
    elif kind == "symlink":
        (tmp_path / "precious.txt").write_text("mine")
        odd.symlink_to(tmp_path / "precious.txt")
    else:
        os.mkfifo(odd)
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    proc = motionfx("render", "zoom-in", "-o", "frames/", cwd=tmp_path)
    one_error_line(proc, "frames", "not PNG frames", "frame_00099.png")
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before
    assert (frames / "frame_00000.png").read_bytes() == b"old frame"


def test_class5_the_swap_removes_only_regular_files(tmp_path):
    """Something that appears in the old folder between the check and the delete stays."""
    from motionfx.io.atomic import remove_files_and_dir

    old = tmp_path / "old"
    old.mkdir()
    (old / "frame_00000.png").write_bytes(b"x")
    (old / "sub").mkdir()
    (old / "sub" / "notes.txt").write_text("mine")
    remove_files_and_dir(old)
    assert sorted(p.name for p in old.rglob("*")) == ["notes.txt", "sub"]
    (old / "sub" / "notes.txt").unlink()
    (old / "sub").rmdir()
    (old / "a.png").write_bytes(b"x")
    remove_files_and_dir(old)
    assert not old.exists()


def test_class5_a_folder_of_frames_is_still_replaced(tmp_path):
    frames = tmp_path / "frames"
    frames.mkdir()
    for i in range(200):
        (frames / f"frame_{i:05d}.png").write_bytes(b"old")
    proc = motionfx("render", "zoom-in", "-o", "frames/", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    names = sorted(p.name for p in frames.iterdir())
    assert names and all(p.read_bytes()[:4] == b"\x89PNG" for p in frames.iterdir())
    assert len(names) < 200 and sorted(p.name for p in tmp_path.iterdir()) == ["frames"]


# --------------------------------------------- class 14: ** globs and directory links


def _tree(root: Path) -> None:
    for rel in ("a.png", "s/b.png", "s/t/c.png", "s/t/u/d.jpg", ".h/e.png", "s/.f.png", "x.txt"):
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_bytes(b"x")


@pytest.mark.parametrize(
    "pattern", ["**/*.png", "**", "s/**/*.png", "**/t/*", "s/**", "*/*.png", "**/u/**/*.jpg"]
)
def test_class14_the_walk_matches_what_glob_matches_without_links(tmp_path, pattern):
    """The reference: Python's own glob on a tree without links, relative and absolute."""
    import glob

    from motionfx.workflows.batch import _glob_files

    _tree(tmp_path)
    cwd = os.getcwd()
    try:
        os.chdir(tmp_path)
        want = sorted(m for m in glob.glob(pattern, recursive=True) if os.path.isfile(m))
        assert _glob_files(pattern) == want
    finally:
        os.chdir(cwd)
    absolute = str(tmp_path / pattern)
    want = sorted(m for m in glob.glob(absolute, recursive=True) if os.path.isfile(m))
    assert _glob_files(absolute) == want and want


def test_class14_a_link_loop_ends_and_a_linked_file_counts_once(tmp_path):
    from motionfx.workflows.batch import expand_inputs

    _tree(tmp_path)
    (tmp_path / "s" / "t" / "loop").symlink_to(tmp_path, target_is_directory=True)
    (tmp_path / "again").symlink_to(tmp_path / "s", target_is_directory=True)
    (tmp_path / "same.png").symlink_to(tmp_path / "a.png")  # a file link: the same file
    t0 = time.monotonic()
    found = expand_inputs([str(tmp_path / "**" / "*.png")])
    assert time.monotonic() - t0 < 10
    names = sorted(str(p.relative_to(tmp_path)) for p, _ in found)
    assert names == ["a.png", "s/b.png", "s/t/c.png"], names
    # a pattern with no match over a loop ends too, with one "no file matches"
    [(path, error)] = expand_inputs([str(tmp_path / "**" / "*.webm")])
    assert error == "no file matches this pattern"


# ------------------------------------------------------ class 17: a corrupt kernel cache

KERNEL = """
import logging, sys
import numba
from motionfx.engine import jit

logging.basicConfig(format="%(levelname)s %(message)s")

@numba.njit(cache=True)
def inner(x):
    return x + 1

@numba.njit(cache=True)
def outer(x):
    return inner(x) * 2

print(jit.recovering(outer)(int(sys.argv[1])), jit.recovering(outer)(2.5))
"""


@pytest.mark.parametrize("which", [".nbi", ".nbc"])
def test_class17_a_corrupt_kernel_cache_is_discarded_and_rebuilt(tmp_path, which):
    (tmp_path / "kern.py").write_text(KERNEL)
    cache = tmp_path / "cache"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "XDG_CACHE_HOME": str(tmp_path / "x")}
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env.get("PYTHONPATH", "")])

    def run():
        return subprocess.run(
            [sys.executable, "-m", "kern", "3"],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )

    first = run()
    assert first.returncode == 0 and first.stdout.split() == ["8", "7.0"], first.stderr
    assert first.stderr == ""
    files = sorted(p for p in cache.rglob("*") if p.suffix in (".nbi", ".nbc"))
    assert {p.suffix for p in files} == {".nbi", ".nbc"}, files
    for p in files:
        if which == "both" or p.suffix == which:
            p.write_bytes(p.read_bytes()[:20])  # truncated, as a full disk leaves it
        elif which == "empty":
            p.write_bytes(b"")
    second = run()
    assert second.returncode == 0 and second.stdout.split() == ["8", "7.0"], second.stderr
    warnings = second.stderr.splitlines()
    assert len(warnings) == 1 and "could not be read" in warnings[0], second.stderr
    assert "compiling again" in warnings[0] and "Traceback" not in second.stderr
    third = run()  # rebuilt: no warning, same answer
    assert third.returncode == 0 and third.stdout.split() == ["8", "7.0"] and third.stderr == ""


# ------------------------------------- class 13: the preset is read once and passed on


def test_class13_a_preset_pickles_whole():
    import pickle

    from motionfx.presets import find_presets, load_preset

    checked = 0
    for entry in find_presets():
        preset = load_preset(entry.path)
        again = pickle.loads(pickle.dumps(preset))
        # Flow1D compares by identity, so the trip is checked on every field's repr
        assert repr(again) == repr(preset) and type(again.options) is type(preset.options)
        assert again.schedule() and repr(again.schedule()) == repr(preset.schedule())
        assert all(type(o) is type(preset.options[m]) for m, o in again.options.items())
        with pytest.raises(TypeError):  # still read-only after the trip
            again.options["green"] = {}  # type: ignore[index]
        checked += 1
    assert checked >= 10


@pytest.mark.parametrize("command", ["batch", "dataset"])
def test_class13_a_preset_on_stdin_serves_every_item(tmp_path, command):
    import shutil

    from motionfx.presets import resolve_preset

    zoom = resolve_preset("zoom-in")
    text = zoom.path.read_text().replace("sample: ", f"sample: {zoom.sample.parent}/", 1)
    inputs = tmp_path / "in"
    inputs.mkdir()
    for name in ("a.png", "b.png"):
        shutil.copy(zoom.sample, inputs / name)
    out = ["-o", str(tmp_path / "out"), "--workers", "0"]
    if command == "batch":
        args = [command, "/dev/stdin", str(inputs), *out, "--format", "gif"]
    else:
        args = [command, "/dev/stdin", "-i", str(inputs), *out]
    proc = motionfx(*args, "--json", cwd=tmp_path, input=text.encode(), timeout=300)
    assert proc.returncode == 0, proc.stderr
    import json

    report = json.loads(proc.stdout)
    assert report["failed"] == 0 and report["rendered"] == 2, report


# --------------------------------------------------------- class 18: resource limits


def test_class18_too_few_file_descriptors_for_workers_is_one_line(tmp_path):
    import resource

    from motionfx.presets import resolve_preset

    def limit():
        resource.setrlimit(resource.RLIMIT_NOFILE, (32, 32))

    sample = resolve_preset("zoom-in").sample
    proc = subprocess.run(
        [sys.executable, "-m", "motionfx", "batch", "zoom-in", str(sample)]
        + ["-o", str(tmp_path / "out"), "--format", "gif", "--workers", "2"],
        cwd=tmp_path,
        capture_output=True,
        timeout=180,
        preexec_fn=limit,
    )
    one_error_line(proc, "could not start 2 local Dask workers", "Too many open files")
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").rglob("*.gif"))


def _render_under_address_limit(tmp_path: Path, kilobytes: int, env=None):
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (kilobytes * 1024, kilobytes * 1024))

    return subprocess.run(
        [sys.executable, "-m", "motionfx", "render", "zoom-in", "-o", "x.gif"],
        cwd=tmp_path,
        capture_output=True,
        timeout=150,
        preexec_fn=limit,
        env=env,
    )


@pytest.mark.parametrize("kilobytes", [300_000, 700_000])
def test_class18_too_little_address_space_is_one_line(tmp_path, kilobytes):
    # 700000 kB: llvmlite's library cannot be mapped; 300000 kB: OpenCV's (measured here)
    proc = _render_under_address_limit(tmp_path, kilobytes)
    one_error_line(proc, "not enough memory to load", f"is {kilobytes} kB", "ulimit -v")
    assert not (tmp_path / "x.gif").exists()


def test_class18_a_million_kilobytes_renders_or_says_one_line(tmp_path):
    # the limit: OpenBLAS's thread buffers spun at it without end (SIGTERM unanswered)
    # until the command asked for one BLAS thread; here it renders, elsewhere it may be short
    proc = _render_under_address_limit(tmp_path, 1_000_000)
    if proc.returncode == 0:
        assert (tmp_path / "x.gif").stat().st_size > 0
    else:
        one_error_line(proc, "ulimit -v")


def test_class18_blas_threads_are_limited_only_under_a_limit_and_if_unset(monkeypatch):
    from motionfx.cli import limits

    env: dict[str, str] = {}
    monkeypatch.setattr(limits, "address_space_limit", lambda: None)
    assert not limits.limit_blas_threads(env) and env == {}
    monkeypatch.setattr(limits, "address_space_limit", lambda: 10**9)
    assert limits.limit_blas_threads(env) and env == {"OPENBLAS_NUM_THREADS": "1"}
    mine = {"OPENBLAS_NUM_THREADS": "2"}
    assert not limits.limit_blas_threads(mine) and mine == {"OPENBLAS_NUM_THREADS": "2"}
    assert "libllvmlite.so" in limits.memory_error_line(
        OSError("Could not find/load shared object file 'libllvmlite.so' from resource")
    )
    assert limits.memory_error_line(OSError(2, "No such file or directory")) is None


# ------------------------------------------------ class 9: mask pixels per layer and in sum


def _mask_preset(tmp_path: Path, size: tuple[int, int], layers: int) -> Path:
    import cv2
    import numpy as np

    from motionfx.presets import resolve_preset

    w, h = size
    cv2.imwrite(str(tmp_path / "m.png"), np.full((h, w), 255, np.uint8))
    body = "".join(
        f"  - name: l{i}\n    region: {{mask: m.png}}\n    frames:\n      - x: {{u0: 1.5}}\n"
        for i in range(layers)
    )
    path = tmp_path / "p.yaml"
    sample = resolve_preset("zoom-in").sample
    path.write_text(
        f"name: p\nsample: {sample}\nreference_size: [{w}, {h}]\nfps: 10\nlayers:\n{body}"
    )
    return path


def test_class9_a_huge_mask_is_refused_before_it_is_decoded(tmp_path, monkeypatch):
    import motionfx.io.images as images
    from motionfx.presets import load_preset

    path = _mask_preset(tmp_path, (5000, 4000), 1)
    assert (tmp_path / "m.png").stat().st_size < 200_000  # a small file, 20 M pixels
    monkeypatch.setattr(images, "read_image", lambda *a, **k: pytest.fail("decoded"))
    with pytest.raises(MotionfxError, match="more than 16777216") as err:
        load_preset(path)
    assert "p.yaml:" in str(err.value) and "region" in str(err.value)


def test_class9_the_masks_are_bounded_in_sum(tmp_path, monkeypatch):
    from motionfx.presets import load_preset, regions

    path = _mask_preset(tmp_path, (24, 16), 4)
    assert len(load_preset(path).layers) == 4  # under the bound: loads
    monkeypatch.setattr(regions, "MAX_MASK_PIXELS_TOTAL", 3 * 24 * 16)
    with pytest.raises(MotionfxError, match="masks are 1536 pixels in sum, more than 1152"):
        load_preset(path)
