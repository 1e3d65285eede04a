"""Hostile inputs, round two (issue 14): what still broke after tests/test_bad_input.py.

Each class runs ``python -m motionfx ...`` as a subprocess and asserts the exit status, the
message (exactly one printable line on stderr, no traceback) and the state of every path
involved. The classes: unbounded work asked for by a preset (1), preset files that are not
regular files (2), signals while numba compiles (3), full or closed standard streams (4),
preset names that would pick an output path outside ``out/`` (5), and control characters
in paths, which must not split an error over several lines (7, the part outside the media
layer).
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from motionfx import presets as P
from motionfx.presets import resolve_preset

W, H = 24, 16


# --------------------------------------------------------------------------------- helpers


def motionfx(*args, cwd: Path, timeout: float = 120, env=None, **kw):
    return subprocess.run(
        [sys.executable, "-m", "motionfx", *args],
        cwd=cwd,
        capture_output="stdout" not in kw and "stderr" not in kw,
        timeout=timeout,
        env=env,
        **kw,
    )


def one_error_line(proc, *needles: str, status: int = 2) -> str:
    """``status``, and stderr is one printable line ``motionfx: error: ...`` with every
    needle, no traceback."""
    err = proc.stderr.decode() if isinstance(proc.stderr, bytes) else proc.stderr
    assert proc.returncode == status, err
    assert "Traceback" not in err and "Exception ignored" not in err, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("motionfx: error: ") and line.isprintable(), repr(line)
    for needle in needles:
        assert needle in line, (needle, line)
    return line


def listing(folder: Path) -> dict[str, bytes | None]:
    """Every path under ``folder`` (hidden ones too), with the bytes of regular files."""
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() and not p.is_symlink() else None
        for p in sorted(folder.rglob("*"))
    }


def preset_text(
    name="case", *, sample, frames="- x: {u0: 1.5}\n", extra="", loop="none", size=(W, H)
) -> str:
    return (
        f"name: {name}\nsample: {sample}\nreference_size: [{size[0]}, {size[1]}]\n"
        f"fps: 10\nloop: {loop}\n{extra}frames:\n{textwrap.indent(frames, '  ')}"
    )


def frame_count(path: Path) -> int:
    capture = cv2.VideoCapture(str(path))
    try:
        count = 0
        while capture.read()[0]:
            count += 1
        return count
    finally:
        capture.release()


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> SimpleNamespace:
    d = tmp_path_factory.mktemp("hostile2")
    image = cv2.imread(str(resolve_preset("zoom-in").sample))
    tiny = d / "tiny.png"
    assert cv2.imwrite(str(tiny), cv2.resize(image, (W, H), interpolation=cv2.INTER_AREA))
    good = d / "good.yaml"
    good.write_text(preset_text(sample=tiny))
    return SimpleNamespace(dir=d, tiny=tiny, good=good)


# ------------------------------------------------------ 1. unbounded work asked by a preset

OPTIONS = {  # id: (options text, the frames, needles)
    "acha-peleg-sigma-overflow": (
        "acha-peleg: {sigma: 1e300}",
        None,
        ["options.acha-peleg.sigma", "1e+300", "(0, 100]"],
    ),
    "acha-peleg-sigma-6-gb": (
        "acha-peleg: {sigma: 1e8}",
        None,
        ["options.acha-peleg.sigma", "(0, 100]", "801"],
    ),
    "freeman-sigma-huge-kernel": (
        "freeman: {sigma: 1e3}",
        None,
        ["options.freeman.sigma", "1000", "[0.5, 64]"],
    ),
    "freeman-sigma-nan-kernel": (
        "freeman: {sigma: 1e-300}",
        None,
        ["options.freeman.sigma", "[0.5, 64]", "alias"],
    ),
    "freeman-amplitude": (
        "freeman: {amplitude: 1e300}",
        None,
        ["options.freeman.amplitude", "(0, 10]"],
    ),
    "martinsen-step-tiny": (
        "martinsen: {step: 1e-6}",
        None,
        ["options.martinsen.step", "[0.001, 1]"],
    ),
    "martinsen-length-billion": (
        "martinsen: {length: 1000000000}",
        None,
        ["options.martinsen.length", "1000000000", "[1, 256]"],
    ),
    "martinsen-length-not-integer": (
        "martinsen: {length: 7.5}",
        None,
        ["options.martinsen.length", "must be an integer"],
    ),
    # a step inside its range whose *derived* length (1 + 2k/step) is not
    "martinsen-derived-length": (
        "martinsen: {step: 0.005}",
        "- {}\n- x: {u0: -12, x_U: 12}\n",
        ["options.martinsen.step", "401 samples", "frames[1]", "more than 256"],
    ),
}


@pytest.mark.parametrize("case", sorted(OPTIONS))
def test_an_option_out_of_range_is_refused_at_load(files, tmp_path, case):
    options, frames, needles = OPTIONS[case]
    method = options.split(":")[0]
    text = preset_text(
        sample=files.tiny,
        extra=f"options:\n  {options}\n",
        **({"frames": frames} if frames else {}),
    )
    (tmp_path / "p.yaml").write_text(text)
    before = listing(tmp_path)
    proc = motionfx(
        "render", "p.yaml", "--method", method, "-o", "out.mp4", cwd=tmp_path, timeout=60
    )
    one_error_line(proc, "p.yaml:7:", *needles)
    assert listing(tmp_path) == before  # no output, no temporary


def test_options_at_their_bounds_are_accepted(files, tmp_path):
    text = preset_text(
        sample=files.tiny,
        frames="- {}\n- x: {u0: -12, x_U: 12}\n",
        extra="options:\n  acha-peleg: {sigma: 100}\n"
        "  martinsen: {length: 256, step: 0.001}\n"
        "  freeman: {sigma: 64, amplitude: 10}\n",
    )
    (tmp_path / "p.yaml").write_text(text)
    for method in ("acha-peleg", "martinsen", "freeman"):
        proc = motionfx(
            "render", "p.yaml", "--method", method, "-o", f"{method}.mp4", "--quiet", cwd=tmp_path
        )
        assert proc.returncode == 0, proc.stderr
        assert frame_count(tmp_path / f"{method}.mp4") == 2


def _tweened(keyframes: int, tween: int) -> str:
    return f"- x: {{u0: 1}}\n  tween: {tween}\n" * keyframes


FRAME_COUNTS = {  # id: (loop, frames, total or None when accepted)
    "tweens": ("none", _tweened(100, 1000) + "- {}\n", 100_101),
    "pingpong": ("pingpong", _tweened(51, 999) + "- {}\n", 51_001 + 50_999),
    "loop-at-the-bound": ("loop", _tweened(100, 999), None),
}


@pytest.mark.parametrize("case", sorted(FRAME_COUNTS))
def test_the_total_frame_count_is_bounded(files, tmp_path, case):
    loop, frames, total = FRAME_COUNTS[case]
    (tmp_path / "p.yaml").write_text(preset_text(sample=files.tiny, frames=frames, loop=loop))
    proc = motionfx("show", "p.yaml", cwd=tmp_path, timeout=60)
    if total is None:  # exactly MAX_FRAMES: the whole table
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.decode().count("\n") == 3 + P.MAX_FRAMES
    else:
        one_error_line(
            proc, "p.yaml:7:", "field 'frames'", f"{total} frames", f"more than {P.MAX_FRAMES}"
        )
    assert sorted(os.listdir(tmp_path)) == ["p.yaml"]


def test_reference_size_is_bounded(files, tmp_path):
    (tmp_path / "p.yaml").write_text(preset_text(sample=files.tiny, size=(W, 70000)))
    one_error_line(
        motionfx("show", "p.yaml", cwd=tmp_path),
        "p.yaml:3:",
        "field 'reference_size[1]'",
        "1 to 65535",
    )


def test_apply_method_checks_the_same_ranges():
    from motionfx.engine.baselines import apply_method
    from motionfx.engine.flow import Flow1D

    image = np.zeros((H, W, 3), np.uint8)
    zoom = Flow1D.from_fixed_point(-2.0, 12.0)
    for method, options, needle in [
        ("acha-peleg", {"sigma": 1e8}, r"\(0, 100\]"),
        ("freeman", {"sigma": 1e3}, r"\[0\.5, 64\]"),
        ("martinsen", {"length": 10**9}, r"\[1, 256\]"),
        ("martinsen", {"step": 0.001}, "default length"),
        ("martinsen", {"inward": "yes"}, "True or False"),
        ("freeman", {"theta": float("nan")}, "finite"),
    ]:
        with pytest.raises(ValueError, match=needle):
            apply_method(method, image, zoom, None, options=options)


# ------------------------------------------------------ 2. a preset that is not a regular file


def test_a_fifo_without_writer_is_refused_in_time(tmp_path):
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    start = time.monotonic()
    proc = motionfx("show", "fifo.yaml", cwd=tmp_path, timeout=60)
    seconds = time.monotonic() - start
    one_error_line(proc, "fifo.yaml", f"did not end within {P.PIPE_SECONDS:g} s")
    assert P.PIPE_SECONDS <= seconds < P.PIPE_SECONDS + 30  # it waited, then gave up
    assert sorted(os.listdir(tmp_path)) == ["fifo.yaml"]


def test_a_fifo_whose_writer_ends_is_read(files, tmp_path):
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    proc = subprocess.Popen(
        [sys.executable, "-m", "motionfx", "show", "fifo.yaml"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    deadline = time.monotonic() + 30
    while True:  # a FIFO's write end opens once motionfx holds the read end
        try:
            fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
            break
        except OSError as exc:
            assert exc.errno == errno.ENXIO and time.monotonic() < deadline, exc
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.01)
    os.set_blocking(fd, True)
    with open(fd, "wb") as writer:
        writer.write(files.good.read_bytes())
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert out.decode().startswith("case: ")


@pytest.mark.parametrize("how", ["device", "link-to-device"])
def test_dev_zero_is_refused_without_reading_it(tmp_path, how):
    target = "/dev/zero"
    if how == "link-to-device":
        (tmp_path / "zero.yaml").symlink_to("/dev/zero")
        target = "zero.yaml"
    proc = motionfx("show", target, cwd=tmp_path, timeout=30)
    one_error_line(proc, target, "is a character device, not a preset file")
    assert sorted(os.listdir(tmp_path)) == ([] if how == "device" else ["zero.yaml"])


def test_an_endless_pipe_is_cut_at_the_size_bound(tmp_path):
    yes = subprocess.Popen(["yes", "x: 1"], stdout=subprocess.PIPE)
    try:
        proc = motionfx(
            "show",
            "/dev/stdin",
            cwd=tmp_path,
            stdin=yes.stdout,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            timeout=30,
        )
    finally:
        yes.kill()
        yes.wait()
    one_error_line(proc, "/dev/stdin", f"larger than {P.MAX_FILE_BYTES} bytes")


def test_a_piped_preset_on_stdin_is_read(files, tmp_path):
    proc = motionfx(
        "show",
        "/dev/stdin",
        cwd=tmp_path,
        input=files.good.read_bytes(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.decode().startswith("case: ")


def test_a_directory_named_like_a_preset_is_refused(tmp_path):
    (tmp_path / "dir.yaml").mkdir()
    one_error_line(motionfx("show", "dir.yaml", cwd=tmp_path), "dir.yaml", "is a directory")
    assert sorted(os.listdir(tmp_path)) == ["dir.yaml"]


# ------------------------------------------------------------ 3. signals while numba compiles


def _kernel_cached(cache: Path) -> bool:
    """Whether numba has finished compiling (and cached) one of the Green's filter sweeps."""
    return any(cache.rglob("*_sweep_inner*.nbi")) or any(cache.rglob("*_sweep_outer*.nbi"))


@pytest.mark.parametrize(
    "sig,status,word,delay",
    [
        (signal.SIGINT, 130, "interrupted", 0.2),
        (signal.SIGINT, 130, "interrupted", 1.0),
        (signal.SIGTERM, 143, "terminated", 0.2),
        (signal.SIGTERM, 143, "terminated", 1.0),
    ],
)
def test_a_signal_during_the_first_compile_keeps_the_previous_output(
    tmp_path, sig, status, word, delay
):
    """A cold cache: the kernels compile (several seconds) once the writer has opened its
    temporary file; the signal arrives then. Before the fix SIGINT printed six "Exception
    ignored" and the render replaced the output with exit 0; SIGTERM crashed with SIGSEGV."""
    cache = Path(tempfile.mkdtemp(dir=tmp_path.parent))  # outside the checked folder
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    work = tmp_path / "work"
    work.mkdir()
    (work / "out.mp4").write_bytes(b"previous complete file")
    proc = subprocess.Popen(
        [sys.executable, "-m", "motionfx", "render", "zoom-in", "-o", "out.mp4", "--quiet"],
        cwd=work,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 60
        while not list(work.glob(".out.mp4.*")):  # the writer is open: frames come next
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the render never started"
            time.sleep(0.005)
        time.sleep(delay)
        assert proc.poll() is None and not _kernel_cached(cache), "compiled already"
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    err = err.decode()
    assert proc.returncode == status, err
    assert err == f"motionfx: {word}\n"
    assert out == b""
    assert listing(work) == {"out.mp4": b"previous complete file"}


def test_a_held_signal_stops_the_next_rename_outside_the_compiler(tmp_path):
    """The race that remains after the compiler returns (the last frames and the commit can
    take less than a tick): a held signal is raised by the first rename, before it renames;
    a rename inside the deferred code (numba's cache files, a __del__) is let through."""
    from motionfx.cli.plumbing import _Signals

    src, dst = tmp_path / "new", tmp_path / "target"
    src.write_bytes(b"new")
    dst.write_bytes(b"previous")

    class Finalizing:
        def __del__(self):
            os.replace(src, tmp_path / "moved")  # deferred code: no raise here
            os.replace(tmp_path / "moved", src)

    with _Signals() as signals:
        signals.pending = signal.SIGINT  # as the handler leaves it inside the compiler
        obj = Finalizing()
        del obj  # runs __del__ at once (CPython)
        assert signals.pending == signal.SIGINT
        with pytest.raises(KeyboardInterrupt):
            os.replace(src, dst)
        assert signals.pending is None and signals.raised == 1
    assert dst.read_bytes() == b"previous" and src.read_bytes() == b"new"
    os.replace(src, dst)  # and the hook is inert once the command is over
    assert dst.read_bytes() == b"new"


# ------------------------------------------------------------------------ 4. the streams

FULL_STDOUT = {
    "show": ["show", "zoom-in"],
    "presets": ["presets"],
    "validate-json": ["validate", "zoom-in", "--json"],
    "help": ["--help"],
}


@pytest.mark.parametrize("case", sorted(FULL_STDOUT))
def test_a_full_stdout_is_one_line_and_status_74(tmp_path, case):
    with open("/dev/full", "w") as full:
        proc = motionfx(*FULL_STDOUT[case], cwd=tmp_path, stdout=full, stderr=subprocess.PIPE)
    one_error_line(proc, "standard output: cannot write (no space left on device)", status=74)
    assert os.listdir(tmp_path) == []


def test_render_into_a_full_stdout_keeps_its_complete_output(tmp_path):
    """The video is complete and in place; only the summary (asked on stdout with --json)
    could not be printed."""
    with open("/dev/full", "w") as full:
        proc = motionfx(
            "render",
            "zoom-in",
            "-o",
            "out.mp4",
            "--quiet",
            "--json",
            cwd=tmp_path,
            stdout=full,
            stderr=subprocess.PIPE,
        )
    one_error_line(proc, "standard output", "no space left on device", status=74)
    assert sorted(os.listdir(tmp_path)) == ["out.mp4"]
    assert frame_count(tmp_path / "out.mp4") == len(resolve_preset("zoom-in").schedule())


def _closing(*fds):
    return lambda: [os.close(fd) for fd in fds]


def test_a_closed_stdout_is_one_line_and_status_74(tmp_path):
    proc = motionfx("show", "zoom-in", cwd=tmp_path, stderr=subprocess.PIPE, preexec_fn=_closing(1))
    one_error_line(proc, "standard output: cannot write (bad file descriptor)", status=74)
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("closed", [(2,), (0, 2)])
def test_render_with_closed_stderr_still_works(tmp_path, closed):
    """No file may take the closed numbers: the video must hold only frames (a message
    printed to fd 2 would otherwise land in it)."""
    proc = motionfx(
        "render",
        "zoom-in",
        "-o",
        "out.mp4",
        "--json",
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        preexec_fn=_closing(*closed),
    )
    assert proc.returncode == 0
    assert json.loads(proc.stdout)["frames"] == 16
    assert sorted(os.listdir(tmp_path)) == ["out.mp4"]
    assert frame_count(tmp_path / "out.mp4") == 16


def test_an_error_with_closed_or_full_stderr_keeps_its_status(tmp_path):
    proc = motionfx(
        "render",
        "absent.yaml",
        "-o",
        "out.mp4",
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        preexec_fn=_closing(2),
    )
    assert proc.returncode == 2
    with open("/dev/full", "w") as full:
        proc = motionfx(
            "render",
            "absent.yaml",
            "-o",
            "out.mp4",
            cwd=tmp_path,
            stdout=subprocess.PIPE,
            stderr=full,
        )
    assert proc.returncode == 2
    assert os.listdir(tmp_path) == []


# ------------------------------------------------------- 5. names that pick an output path

BAD_NAMES = {
    "parent-folders": "../../escaped",
    "absolute": "/tmp/motionfx-abs",
    "subfolder": "sub/dir",
    "hidden": ".hidden",
    "dot-dot": "..",
    "space": "'two words'",
    "newline": '"a\\nb"',
    "escape-sequence": '"a\\e[31m"',
    "non-ascii": "café",
    "too-long": "n" * 65,
    "backslash": "'a\\b'",
}


@pytest.mark.parametrize("case", sorted(BAD_NAMES))
def test_a_name_must_be_a_plain_file_name(files, tmp_path, case):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    (work / "p.yaml").write_text(preset_text(BAD_NAMES[case], sample=files.tiny))
    for command in ("render", "compare"):  # their default outputs come from the name
        one_error_line(
            motionfx(command, "p.yaml", cwd=work), "p.yaml:1:", "field 'name'", "plain file name"
        )
    assert listing(tmp_path) == {
        "a": None,
        "a/b": None,
        "a/b/p.yaml": (work / "p.yaml").read_bytes(),
    }
    assert not Path("/tmp/motionfx-abs.mp4").exists()


def test_a_plain_name_gives_out_name_mp4(files, tmp_path):
    (tmp_path / "p.yaml").write_text(preset_text("Zoom_2.v1-final", sample=files.tiny))
    proc = motionfx("render", "p.yaml", "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert sorted(listing(tmp_path)) == ["out", "out/Zoom_2.v1-final.mp4", "p.yaml"]


@pytest.mark.parametrize("text", ['"red \\e[31m"', '"x\\ud800"', '"\\u202eevil"'])
def test_a_description_cannot_hold_terminal_controls(files, tmp_path, text):
    (tmp_path / "p.yaml").write_text(preset_text(sample=files.tiny, extra=f"description: {text}\n"))
    one_error_line(
        motionfx("show", "p.yaml", cwd=tmp_path),
        "p.yaml:6:",
        "field 'description'",
        "control character",
    )


# -------------------------------------------------- 7. every message on one printable line

PATHS = {  # id: (arguments, needles); {good} is a valid preset
    "newline-in-input": (
        ["render", "{good}", "-i", "a\nb.png", "-o", "out.mp4"],
        ["a\\nb.png", "no such file"],
    ),
    "escape-in-input": (
        ["render", "{good}", "-i", "a\x1b[2Jb.png", "-o", "out.mp4"],
        ["a\\x1b[2Jb.png"],
    ),
    "newline-in-output": (
        ["render", "{good}", "-o", "x\ny.xyz"],
        ["x\\ny.xyz", "unsupported output extension"],
    ),
    "newline-in-preset-path": (["show", "bad\nname.yaml"], ["no such preset file"]),
    "carriage-return-in-preset-name": (["show", "zoom\rin"], ["no bundled preset"]),
    "newline-in-an-option": (["render", "{good}", "--fps", "1\n2"], ["argument --fps", "'1\\n2'"]),
    "undecodable-bytes": (
        [b"render", b"{good}", b"-i", b"x\xff.png", b"-o", b"out.mp4"],
        ["x\\udcff.png"],
    ),
}


@pytest.mark.parametrize("case", sorted(PATHS))
def test_control_characters_in_a_path_give_one_line(files, tmp_path, case):
    args, needles = PATHS[case]
    good = str(files.good).encode() if isinstance(args[0], bytes) else str(files.good)
    args = [a.replace(b"{good}" if isinstance(a, bytes) else "{good}", good) for a in args]
    one_error_line(motionfx(*args, cwd=tmp_path), *needles)
    assert os.listdir(tmp_path) == []


def test_one_line_escapes_what_is_not_printable():
    from motionfx.cli import one_line

    assert one_line("plain / é ü 日本") == "plain / é ü 日本"
    assert one_line("a\nb\tc\rd\x1be\x7ff\u2028g\u202eh\udcffi") == (
        "a\\nb\\tc\\rd\\x1be\\x7ff\\u2028g\\u202eh\\udcffi"
    )


# ------------------------------------------- 7. an input or sample that is not an image file


@pytest.mark.parametrize(
    "kind, needle",
    [
        ("dev-zero", "is not a regular file"),
        ("fifo", "is not a regular file"),
        ("empty-dir", "is a directory with no image frames"),
        ("missing", "no such"),
    ],
)
def test_a_sample_that_is_not_an_image_file_names_the_real_cause(tmp_path, kind, needle):
    """A ``sample:`` (or ``-i``) that is /dev/zero, a FIFO with no writer, an empty folder or
    a missing file: one line with the real cause, before anything is read or written (no hang
    on the FIFO, no read of /dev/zero)."""
    sample = {
        "dev-zero": Path("/dev/zero"),
        "fifo": tmp_path / "pipe.png",
        "empty-dir": tmp_path / "frames",
        "missing": tmp_path / "absent.png",
    }[kind]
    if kind == "fifo":
        os.mkfifo(sample)
    if kind == "empty-dir":
        sample.mkdir()
    (tmp_path / "p.yaml").write_text(preset_text(sample=sample))
    before = listing(tmp_path)
    for args in (["p.yaml"], ["zoom-in", "-i", str(sample)]):
        proc = motionfx("render", *args, "-o", "out.mp4", cwd=tmp_path, timeout=30)
        one_error_line(proc, needle)
        assert listing(tmp_path) == before
