"""Hostile inputs, interruptions and limits, through the CLI (issue 6).

Every case runs ``python -m motionfx ...`` as a subprocess in a fresh folder and asserts
the exit status (2 for a user error, 1 for a bug, 130/143 for SIGINT/SIGTERM), the message
(a user error is exactly one non-empty line on stderr, ``motionfx: error: ...``, no traceback,
naming the field or path) and the state of the output path: absent, or the previous complete
file byte-for-byte, and no temporary file left in the folder. Cheap checks that need no
process (the numbers class on the filters themselves, a signal between two renames, "no frame
is computed before an unwritable output is refused") run in-process.

Inputs are tiny (24x16 and a few frames) except the signal cases, which need a render long
enough to be interrupted.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from motionfx.engine.flow import U1_MAX, U1_MIN, Flow1D
from motionfx.presets import resolve_preset

SAMPLE = resolve_preset("zoom-in").sample
W, H = 24, 16  # the tiny preset's reference size and test image


# --------------------------------------------------------------------------------- helpers


def run(*args, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "motionfx", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def user_error(proc: subprocess.CompletedProcess, *needles: str) -> str:
    """Exit status 2 and exactly one line ``motionfx: error: ...`` holding every needle."""
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("motionfx: error: "), lines[0]
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def temporaries(folder: Path) -> list[str]:
    """Hidden staging leftovers of the writers (``.name.XXXX.tmp``, ``.old``, ``.probe``)."""
    return sorted(p.name for p in folder.rglob(".*") if p.name.startswith("."))


def assert_untouched(folder: Path, before: dict[str, bytes]) -> None:
    """The folder holds exactly the files it held, byte for byte, and nothing else."""
    now = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
    assert sorted(p.name for p in folder.iterdir()) == sorted(before)
    assert now == before


def preset_text(
    sample: Path, frames: str, *, size=(W, H), fps="10", loop="none", extra: str = ""
) -> str:
    return (
        f"name: case\nsample: {sample}\nreference_size: [{size[0]}, {size[1]}]\n"
        f"fps: {fps}\nloop: {loop}\n{extra}frames:\n{textwrap.indent(frames, '  ')}\n"
    )


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> SimpleNamespace:
    d = tmp_path_factory.mktemp("inputs")
    f = SimpleNamespace(dir=d)
    base = cv2.resize(cv2.imread(str(SAMPLE)), (W, H), interpolation=cv2.INTER_AREA)

    def image(name, array, *params):
        assert cv2.imwrite(str(d / name), array, list(params))
        return d / name

    f.tiny = image("tiny.png", base)
    f.gray16 = image("gray16.png", cv2.cvtColor(base, cv2.COLOR_BGR2GRAY).astype(np.uint16) * 257)
    alpha = np.tile(np.linspace(0, 255, W).astype(np.uint8), (H, 1))
    alpha[:, :4] = 0  # fully transparent columns: their colour must not leak in
    f.bgra = image("bgra.png", np.dstack([base, alpha]))
    f.gray = image("gray.png", cv2.cvtColor(base, cv2.COLOR_BGR2GRAY))
    f.one = image("one.png", base[:1, :1])
    f.row = image("row.png", base[:1])
    f.col = image("col.png", base[:, :1])
    f.jpeg_as_png = d / "photo.png"
    f.jpeg_as_png.write_bytes(cv2.imencode(".jpg", base)[1].tobytes())
    png = cv2.imencode(".png", base)[1].tobytes()
    f.empty = d / "empty.png"
    f.empty.write_bytes(b"")
    f.truncated = d / "truncated.png"
    f.truncated.write_bytes(png[: len(png) // 2])
    f.corrupt = d / "corrupt.png"
    f.corrupt.write_bytes(png[:33] + bytes(range(256)) * 4)
    f.text_png = d / "notes.png"
    f.text_png.write_text("not an image\n")
    f.unsupported = d / "scan.xyz"
    f.unsupported.write_bytes(b"\x00\x01 unknown format" * 8)
    f.folder = d / "folder.png"
    f.folder.mkdir()
    # A valid PNG header announcing 100000x100000: refused from the header, never decoded.
    f.huge_header = d / "huge.png"
    f.huge_header.write_bytes(png[:16] + struct_size(100_000, 100_000) + png[24:])
    nan = base.astype(np.float32)
    nan[3, 3, 1] = np.nan
    f.nan_tif = image("nan.tif", nan)
    f.video = d / "clip.mp4"
    writer = cv2.VideoWriter(str(f.video), cv2.VideoWriter_fourcc(*"mp4v"), 10, (W, H))
    for k in range(4):
        writer.write(np.roll(base, 2 * k, axis=1))
    writer.release()
    f.corrupt_video = d / "broken.mp4"
    f.corrupt_video.write_bytes(b"\x00\x00\x00\x20ftypisom" + b"\x17" * 4000)

    def preset(name, frames, **kw):
        (d / name).write_text(preset_text(kw.pop("sample", f.tiny), frames, **kw))
        return d / name

    f.preset = preset(
        "tiny.yaml", "- {}\n- x: {u0: -1, x_U: 12}\n  y: {v0: 1, y_V: 8}\n- x: {u0: 1.5}\n"
    )
    # Issue 6, numbers: u1 just inside both bounds, the fixed point on a pixel, half a pixel
    # outside the image on each side, 10^6 pixels away.
    f.numbers = preset(
        "numbers.yaml",
        textwrap.dedent("""\
        - x: {u1: -0.82842712474619, x_U: 12}
        - x: {u1: 1.9999999999, x_U: 12}
          y: {v2: 1.9999999999, y_V: 7}
        - x: {u1: 0.5, x_U: -0.5}
          y: {v2: -0.5, y_V: 15.5}
        - x: {u1: -0.5, x_U: 23.5}
        - x: {u1: 0.5, x_U: 1000000}
          y: {v2: -0.8, y_V: -1000000}
        """),
    )
    # Long renders to interrupt: 1002 frames of zoom at 1080p (numba sweeps most of the
    # time), and 62 identity frames of noise whose GIF encoding at close takes a second.
    f.long = preset(
        "long.yaml",
        "- x: {u0: -2, x_U: 64}\n  y: {v0: -2, y_V: 64}\n  tween: 1000\n- x: {u0: 2, x_U: 64}\n",
        sample=SAMPLE,
        size=(128, 128),
    )
    noise = np.random.default_rng(1).integers(0, 256, (240, 320, 3), dtype=np.uint8)
    f.noise = image("noise.png", noise)
    f.identity = preset("identity.yaml", "- tween: 60\n- {}\n", sample=f.noise, size=(320, 240))
    return f


def struct_size(width: int, height: int) -> bytes:
    return width.to_bytes(4, "big") + height.to_bytes(4, "big")


# ----------------------------------------------------------------------------------- presets

MARKER = "pwned-by-yaml"  # created in the working folder if a tag were ever executed

BAD_PRESETS = {
    # id: (command, preset text with {s} for the sample, needles)
    "malformed": ("render", "name: x\n  bad: [\n", [":2:", "malformed YAML"]),
    "unknown-key": (
        "show",
        "name: x\nsample: {s}\nreference_size: [24, 16]\nfsp: 3\nframes: [{{}}]\n",
        [":4:", "field 'fsp': unknown key", "did you mean 'fps'"],
    ),
    "missing-field": (
        "validate",
        "name: x\nsample: {s}\nfps: 10\nframes: [{{}}]\n",
        ["field 'reference_size': missing"],
    ),
    "wrong-type": (
        "compare",
        "name: x\nsample: {s}\nreference_size: [24, 16]\nfps: ten\nframes: [{{}}]\n",
        ["field 'fps': must be a number", "string 'ten'"],
    ),
    "nan": (
        "render",
        "name: x\nsample: {s}\nreference_size: [24, 16]\nfps: 10\nframes:\n  - x: {{u0: .nan}}\n",
        [":6:", "field 'frames[0].x.u0'", "finite"],
    ),
    "inf": (
        "show",
        "name: x\nsample: {s}\nreference_size: [24, 16]\nfps: 10\n"
        "frames:\n  - {{}}\n  - y: {{v0: -.inf}}\n",
        ["field 'frames[1].y.v0'", "finite"],
    ),
    # YAML 1.1's base-60 floats: PyYAML multiplies an int base by 60 per part, and a float
    # digit times an int beyond the float range raised OverflowError (found by the fuzzer)
    "sexagesimal-overflow": (
        "show",
        "name: x\nsample: {s}\nreference_size: [24, 16]\nfps: 1:"
        + ":".join(["0"] * 200)
        + ".5\nframes: [{{}}]\n",
        ["field 'fps'", "must be a finite number"],
    ),
    "out-of-range": (
        "render",
        "name: x\nsample: {s}\nreference_size: [24, 16]\nfps: 10\n"
        "frames:\n  - x: {{u0: 1, u1: 2.5}}\n",
        ["field 'frames[0].x.u1'", "2.5 is outside", "-0.8284, 2"],
    ),
    "inconsistent": (
        "validate",
        "name: x\nsample: {s}\nreference_size: [24, 16]\nfps: 10\n"
        "frames:\n  - x: {{u0: -2, u1: 0.5, x_U: 64}}\n",
        ["field 'frames[0].x.u1'", "disagrees", "5%"],
    ),
    "fps-zero": (
        "render",
        "name: x\nsample: {s}\nreference_size: [24, 16]\nfps: 0\nframes: [{{}}]\n",
        ["field 'fps': must be from 0.0001 to 1000"],
    ),
    "fps-negative": (
        "compare",
        "name: x\nsample: {s}\nreference_size: [24, 16]\nfps: -3\nframes: [{{}}]\n",
        ["field 'fps': must be from 0.0001 to 1000", "-3"],
    ),
    "empty-schedule": (
        "show",
        "name: x\nsample: {s}\nreference_size: [24, 16]\nfps: 10\nframes: []\n",
        ["field 'frames'", "schedule is empty"],
    ),
    "python-tag": (
        "render",
        f"!!python/object/apply:os.system ['touch {MARKER}']\n",
        [":1:", "tag '!!python/object/apply:os.system' refused"],
    ),
    "python-tag-in-field": (
        "show",
        "name: x\nsample: {s}\nreference_size: [24, 16]\n"
        f"fps: !!python/object/new:builtins.open ['{MARKER}', 'w']\n"
        "frames: [{{}}]\n",
        [":4:", "refused", "never executed"],
    ),
    "alias-bomb": (
        "render",
        'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
        + "".join(
            f"{n}: &{n} [{', '.join([f'*{p}'] * 9)}]\n" for p, n in zip("abcdefgh", "bcdefghi")
        ),
        ["expands to more than 20000 values", "alias bomb"],
    ),
    "deep-nesting": ("show", "frames: " + "[" * 3000 + "\n", ["nested deeper than 12 levels"]),
    "huge-integer": (
        "render",
        "name: x\nsample: {s}\nreference_size: [24, 16]\nfps: 1"
        + "0" * 5000
        + "\nframes: [{{}}]\n",
        ["field 'fps'", "is not a number Python can read"],
    ),
    "flow-beyond-any-image": (
        "render",
        "name: x\nsample: {s}\nreference_size: [24, 16]\nfps: 10\nframes:\n  - x: {{u0: 1e308}}\n",
        ["field 'frames[0].x.u0'", "beyond any image"],
    ),
    "missing-sample": (
        "render",
        "name: x\nsample: nowhere.png\nreference_size: [24, 16]\nfps: 10\nframes: [{{}}]\n",
        ["field 'sample': no such image file", "nowhere.png"],
    ),
    "empty-file": ("show", "", ["the file is empty"]),
}


@pytest.mark.parametrize("case", sorted(BAD_PRESETS))
def test_bad_preset(files, tmp_path, case):
    command, text, needles = BAD_PRESETS[case]
    preset = tmp_path / "bad.yaml"
    preset.write_text(text.format(s=files.tiny))
    args = [command, preset] + (["-o", "out.mp4"] if command in ("render", "compare") else [])
    user_error(run(*args, cwd=tmp_path), str(preset), *needles)
    assert_untouched(tmp_path, {"bad.yaml": preset.read_bytes()})  # no output, no marker


def test_preset_not_utf8_and_unknown_name(tmp_path):
    (tmp_path / "latin1.yaml").write_bytes("name: caf\xe9\n".encode("latin-1"))
    user_error(run("render", "latin1.yaml", cwd=tmp_path), "latin1.yaml", "not a UTF-8")
    user_error(run("show", "zoom_in", cwd=tmp_path), "no bundled preset", "did you mean 'zoom-in'")


# ------------------------------------------------------------------------- images and videos

REFUSED_INPUTS = {
    # id: (attribute of files, extra CLI options, needles)
    "missing": (None, [], ["absent.png", "no such file"]),
    "empty": ("empty", [], ["empty.png", "is an empty file"]),
    "truncated": ("truncated", [], ["truncated.png", "PNG", "corrupt or truncated"]),
    "corrupt": ("corrupt", [], ["corrupt.png", "corrupt or truncated"]),
    "text-named-png": ("text_png", [], ["notes.png", "not an image format OpenCV can read"]),
    "unsupported-format": ("unsupported", [], ["scan.xyz", "not an image format"]),
    "directory": ("folder", [], ["folder.png", "is a directory"]),
    "huge-header": ("huge_header", [], ["huge.png", "100000×100000", "max_pixels"]),
    "over-max-pixels": (
        "tiny",
        ["--max-pixels", "300"],
        ["tiny.png", "24×16 = 384 pixels", "limit of 300"],
    ),
    "size-over-max-pixels": (
        "tiny",
        ["--size", "300x300", "--max-pixels", "20000"],
        ["size 300x300 = 90000 pixels", "limit of 20000"],
    ),
    "nan-pixels": ("nan_tif", [], ["nan.tif", "NaN or infinite"]),
    "corrupt-video": ("corrupt_video", [], ["broken.mp4", "cannot be opened as a video"]),
    "video-over-max-pixels": ("video", ["--max-pixels", "100"], ["clip.mp4", "a frame of 24×16"]),
}


@pytest.mark.parametrize("case", sorted(REFUSED_INPUTS))
def test_refused_input(files, tmp_path, case):
    attr, options, needles = REFUSED_INPUTS[case]
    source = files.dir / "absent.png" if attr is None else getattr(files, attr)
    command = "compare" if case in ("corrupt", "huge-header", "directory") else "render"
    user_error(
        run(command, files.preset, "-i", source, "-o", "out.mp4", *options, cwd=tmp_path), *needles
    )
    assert_untouched(tmp_path, {})


def test_refused_input_for_validate_and_still(files, tmp_path):
    user_error(
        run("validate", files.preset, "-i", files.truncated, cwd=tmp_path),
        "truncated.png",
        "corrupt or truncated",
    )
    user_error(
        run(
            "compare", files.preset, "-i", files.empty, "--still", "1", "-o", "f.png", cwd=tmp_path
        ),
        "empty.png",
    )
    # A flat image: nothing to estimate; the message names the input and the frame.
    flat = tmp_path / "flat.png"
    cv2.imwrite(str(flat), np.full((H, W, 3), 90, np.uint8))
    user_error(
        run("validate", files.preset, "-i", flat, "--frame", "1", cwd=tmp_path),
        "flat.png: frame 1:",
        "no texture",
    )


def frames_of(folder: Path) -> list[np.ndarray]:
    names = sorted(os.listdir(folder))
    assert names == [f"frame_{i:05d}.png" for i in range(len(names))]
    return [cv2.imread(str(folder / n), cv2.IMREAD_UNCHANGED) for n in names]


HANDLED_INPUTS = {
    # id: (attribute, expected frame shape, dtype)
    "jpeg-named-png": ("jpeg_as_png", (H, W, 3), np.uint8),
    "16-bit-gray": ("gray16", (H, W), np.uint16),
    "alpha": ("bgra", (H, W, 4), np.uint8),
    "gray": ("gray", (H, W), np.uint8),
    "1x1": ("one", (1, 1, 3), np.uint8),
    "1xN": ("row", (1, W, 3), np.uint8),
    "Nx1": ("col", (H, 1, 3), np.uint8),
}


@pytest.mark.parametrize("case", sorted(HANDLED_INPUTS))
def test_handled_input(files, tmp_path, case):
    attr, shape, dtype = HANDLED_INPUTS[case]
    proc = run("render", files.preset, "-i", getattr(files, attr), "-o", "frames", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    frames = frames_of(tmp_path / "frames")
    assert len(frames) == 3
    assert all(f.shape == shape and f.dtype == dtype for f in frames)
    assert temporaries(tmp_path) == []
    if case == "alpha":
        source = cv2.imread(str(files.bgra), cv2.IMREAD_UNCHANGED)
        assert np.array_equal(frames[0], source)  # frame 0 is the input, alpha included
        # Premultiplied filtering: the moved alpha stays a coverage in [0, 255] that still
        # varies across the image (not flattened to opaque), and transparent pixels carry no
        # colour.
        moved = frames[1]
        assert moved[..., 3].std() > 30
        assert not moved[moved[..., 3] == 0][:, :3].any()


def test_video_input_renders(files, tmp_path):
    proc = run("render", files.preset, "-i", files.video, "-o", "clip.gif", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    ok, animation = cv2.imreadanimation(str(tmp_path / "clip.gif"))
    assert ok and len(animation.frames) == 4  # one output frame per input frame


# ------------------------------------------------------------------------------------ numbers


def test_extreme_flows_render_finite_frames(files, tmp_path):
    """The issue's numbers through the CLI: every case renders (exit 0) and reads back."""
    proc = run("render", files.numbers, "-o", "frames", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    frames = frames_of(tmp_path / "frames")
    assert len(frames) == 5 and all(f.shape == (H, W, 3) for f in frames)


# Float input, so that no clipping to 0..255 could hide an inf. The filters have unit DC gain;
# overshoot of the Green kernel's negative lobes (and Freeman's modulation) stays under 1.13x
# the input's range on these cases (measured), so 2x flags a blow-up, not a ringing.
_IMG = np.random.default_rng(0).random((H, 32, 3)).astype(np.float32) * 255
_EDGE = {
    "u1 just above its lower bound": Flow1D.from_fixed_point((U1_MIN + 1e-9) * -12.0, 12.0),
    "u1 two ulps above its lower bound": Flow1D(
        1.0, math.nextafter(math.nextafter(U1_MIN, 1.0), 1.0)
    ),
    "u1 just below its upper bound": Flow1D(1.0, math.nextafter(U1_MAX, 0.0)),
    "fixed point on a pixel": Flow1D.from_fixed_point(-3.0, 10.0),
    "fixed point on the first pixel": Flow1D(0.0, 0.5),
    "half a pixel left of the image (expansion)": Flow1D.from_fixed_point(0.25, -0.5),
    "half a pixel left of the image (contraction)": Flow1D.from_fixed_point(-0.25, -0.5),
    "half a pixel right of the image": Flow1D.from_fixed_point(-3.0, 31.5),
    "half a pixel right (contraction)": Flow1D.from_fixed_point(3.0, 31.5),
    "1e6 px right": Flow1D.from_fixed_point(-5e5, 1e6),
    "1e6 px left": Flow1D.from_fixed_point(5e5, -1e6),
    "1e6 px left (contraction)": Flow1D.from_fixed_point(-5e5, -1e6),
    "uniform, 1e6 px per frame": Flow1D(1e6),
    "uniform, 1e-9 px per frame": Flow1D(-1e-9),
}


@pytest.mark.parametrize("method", ["green", "exact", "acha-peleg", "martinsen", "freeman"])
def test_no_nan_or_inf_for_valid_flows(method):
    from motionfx.presets import FrameFlow
    from motionfx.rendering import render_frame

    for name, flow in _EDGE.items():
        out = render_frame(_IMG, FrameFlow(flow, flow, 3), method, 8)
        assert np.isfinite(out).all(), (method, name)
        assert np.abs(out).max() <= 2 * 255, (method, name, np.abs(out).max())
        eight = render_frame(_IMG.astype(np.uint8), FrameFlow(flow, None, 3), method, 8)
        assert eight.dtype == np.uint8 and eight.shape == _IMG.shape


def _smallest_valid_u1() -> float:
    """The first float above 2 − 2√2 that Flow1D accepts (a few ulps inside the bound)."""
    u1 = math.nextafter(U1_MIN, 1.0)
    while True:
        try:
            Flow1D(1.0, u1)
            return u1
        except ValueError:
            u1 = math.nextafter(u1, 1.0)


# Valid flows at the numerical extremes, where the coefficients could overflow or cancel.
_KNOWN_BAD = [
    pytest.param("green", Flow1D(1.0, _smallest_valid_u1()), id="green-u1-first-valid-inside"),
    pytest.param("green", Flow1D(1e-300), id="green-uniform-1e-300"),
    pytest.param("green", Flow1D(-1e-299, 1e-300), id="green-u1-1e-300-near-fixed-point"),
    pytest.param("green", Flow1D(1e300), id="green-uniform-1e300"),
    pytest.param("exact", Flow1D(1e150), id="exact-uniform-1e150"),
]


def test_u1_within_an_ulp_of_its_bound_is_refused():
    # 2 − 2√2 rounded to a float lies a hair inside the true bound, where β² rounds below 0
    with pytest.raises(ValueError, match="outside"):
        Flow1D(1.0, math.nextafter(U1_MIN, 1.0))


@pytest.mark.parametrize("method,flow", _KNOWN_BAD)
def test_operators_on_extreme_valid_flows(method, flow):
    from motionfx.engine.baselines import apply_method

    with np.errstate(all="ignore"):
        out = apply_method(method, _IMG, flow, None, 3, 8, {})
    assert np.isfinite(out).all()


def test_a_nan_from_an_operator_is_a_bug_not_black_pixels(files, tmp_path):
    """A NaN reaching an integer frame raises (a bug: exit 1, traceback), and the writer
    still leaves no partial output. Forced here with an operator returning NaN."""
    code = textwrap.dedent(f"""\
        import numpy as np, sys, motionfx.engine.baselines as b
        from motionfx.engine.imaging import restore_dtype
        def nan_operator(method, image, *args, **kwargs):
            return restore_dtype(np.full(image.shape, np.nan, np.float32), image.dtype)
        b.apply_method = nan_operator
        from motionfx.cli import main
        sys.exit(main(["render", {str(files.preset)!r}, "-o", "out.mp4"]))
        """)
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" in proc.stderr and "NaN values" in proc.stderr
    assert_untouched(tmp_path, {})


def test_an_internal_bug_keeps_its_traceback(files, tmp_path):
    code = textwrap.dedent(f"""\
        import sys, motionfx.rendering.pipeline as r
        def boom(*args, **kwargs):
            raise RuntimeError("deliberate internal bug")
        r.render_frame = boom
        from motionfx.cli import main
        sys.exit(main(["render", {str(files.preset)!r}, "-o", "out.mp4"]))
        """)
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 1
    assert "Traceback" in proc.stderr and "RuntimeError: deliberate internal bug" in proc.stderr
    assert_untouched(tmp_path, {})


# ------------------------------------------------------------------------------------ outputs


def test_missing_output_folders_are_created(files, tmp_path):
    proc = run("render", files.preset, "-o", "new/sub/out.webm", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "new" / "sub" / "out.webm").stat().st_size > 0
    assert temporaries(tmp_path) == []


BAD_OUTPUTS = {
    # id: (command options, needles); "file" is a regular file in the working folder
    "under-a-file": (
        ["render", "-o", "file/out.mp4"],
        ["file/out.mp4", "is a file, not a directory"],
    ),
    "deep-under-a-file": (["render", "-o", "file/a/b"], ["file/a/b", "is a file, not a directory"]),
    "proc": (
        ["render", "-o", "/proc/self/out.gif"],
        ["/proc/self/out.gif", "cannot write in /proc/self"],
    ),
    "proc-file": (["compare", "-o", "/proc/version/cmp.mp4"], ["/proc/version is a file"]),
    "unsupported-extension": (
        ["render", "-o", "out.avi"],
        ["out.avi", "unsupported output extension"],
    ),
    "png-frames-into-a-file": (["render", "-o", "file"], ["file: exists and is not a directory"]),
    "name-too-long": (
        ["render", "-o", "n" * 300 + ".mp4"],
        ["unusable output path", "file name too long"],
    ),
    "still-under-a-file": (
        ["compare", "--still", "1", "-o", "file/fig.png"],
        ["file/fig.png", "is a file"],
    ),
    "still-bad-extension": (
        ["compare", "--still", "1", "-o", "fig.xyz"],
        ["fig.xyz", "cannot write '.xyz'"],
    ),
    "gif-too-slow": (
        ["render", "--fps", "0.001", "-o", "slow.gif"],
        ["slow.gif", "at least 0.001526"],
    ),
    "gif-too-fast": (["render", "--fps", "60", "-o", "fast.gif"], ["fast.gif", "at most 50 fps"]),
}


@pytest.mark.parametrize("case", sorted(BAD_OUTPUTS))
def test_bad_output(files, tmp_path, case):
    options, needles = BAD_OUTPUTS[case]
    (tmp_path / "file").write_bytes(b"a regular file")
    user_error(run(options[0], files.preset, *options[1:], cwd=tmp_path), *needles)
    assert_untouched(tmp_path, {"file": b"a regular file"})


def test_validate_all_into_a_directory_or_under_a_file(tmp_path):
    (tmp_path / "file").write_bytes(b"x")
    user_error(run("validate-all", "--output", tmp_path, cwd=tmp_path), "is a directory")
    user_error(run("validate-all", "--output", "file/v.md", cwd=tmp_path), "is a file")
    assert_untouched(tmp_path, {"file": b"x"})


def test_unwritable_output_fails_before_any_frame_is_computed(files, tmp_path, monkeypatch, capsys):
    import motionfx.rendering.compare
    import motionfx.rendering.pipeline
    from motionfx.cli import main

    def computed(*args, **kwargs):
        raise AssertionError("a frame was computed before the output was checked")

    monkeypatch.setattr(motionfx.rendering.pipeline, "render_frame", computed)
    monkeypatch.setattr(motionfx.rendering.compare, "method_tiles", computed)
    (tmp_path / "file").write_bytes(b"")
    for argv in (
        ["render", str(files.preset), "-o", str(tmp_path / "file/out.mp4")],
        ["compare", str(files.preset), "-o", str(tmp_path / "file/c.mp4")],
        ["compare", str(files.preset), "--still", "1", "-o", str(tmp_path / "file/s.png")],
    ):
        assert main(argv) == 2
        assert "is a file, not a directory" in capsys.readouterr().err


def test_existing_output_replaced_only_by_a_complete_one(files, tmp_path):
    target = tmp_path / "out.mp4"
    target.write_bytes(b"previous complete file")
    # A failure (bad input) leaves the previous file byte for byte ...
    user_error(run("render", files.preset, "-i", files.corrupt, "-o", "out.mp4", cwd=tmp_path))
    assert_untouched(tmp_path, {"out.mp4": b"previous complete file"})
    # ... --no-clobber refuses and keeps it ...
    user_error(
        run("render", files.preset, "-o", "out.mp4", "--no-clobber", cwd=tmp_path),
        "out.mp4",
        "no-clobber",
    )
    assert_untouched(tmp_path, {"out.mp4": b"previous complete file"})
    # ... and a complete render replaces it.
    proc = run("render", files.preset, "-o", "out.mp4", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    cap = cv2.VideoCapture(str(target))
    assert cap.isOpened() and cap.read()[0]
    cap.release()
    assert temporaries(tmp_path) == []


def test_no_clobber_and_foreign_files_protect_a_frame_directory(files, tmp_path):
    frames = tmp_path / "frames"
    frames.mkdir()
    (frames / "frame_00000.png").write_bytes(b"old frame")
    user_error(
        run("render", files.preset, "-o", "frames", "--no-clobber", cwd=tmp_path),
        "frames",
        "no-clobber",
    )
    (frames / "notes.txt").write_text("mine")
    user_error(
        run("render", files.preset, "-o", "frames", cwd=tmp_path), "not PNG frames", "notes.txt"
    )
    assert sorted(os.listdir(frames)) == ["frame_00000.png", "notes.txt"]
    assert (frames / "frame_00000.png").read_bytes() == b"old frame"
    assert temporaries(tmp_path) == []


def test_a_signal_between_the_two_renames_of_a_frame_directory_swap(files, tmp_path, monkeypatch):
    """Replacing a frame directory takes two renames; a SIGTERM right after the first must
    not leave the target missing (it is held until the swap is complete)."""
    from motionfx import io as video_io
    from motionfx.io import atomic

    class Stop(BaseException):
        pass

    def handler(signum, frame):
        raise Stop

    frames = np.zeros((2, H, W, 3), np.uint8)
    target = tmp_path / "frames"
    with video_io.open_writer(target, 10) as writer:
        writer.write(frames[0])
    real_replace = os.replace
    calls = []

    def replace(src, dst):
        real_replace(src, dst)
        calls.append(dst)
        if len(calls) == 1:  # the old frames are aside, the new ones not yet in
            os.kill(os.getpid(), signal.SIGTERM)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        monkeypatch.setattr(atomic.os, "replace", replace)
        with pytest.raises(Stop):
            with video_io.open_writer(target, 10) as writer:
                writer.write(frames[1] + 200)
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert len(calls) == 2  # the swap completed before the handler ran
    assert [f.max() for f in frames_of(target)] == [200]
    assert temporaries(tmp_path) == []


# ------------------------------------------------------------------------------------ signals


def _interrupt(args, cwd: Path, sig: int, ready) -> subprocess.CompletedProcess:
    """Start ``motionfx args``, wait until ``ready()`` says the render is under way, send
    ``sig``; return the finished process."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "motionfx", *map(str, args)],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        while not ready():
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the render never got under way"
            time.sleep(0.005)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def _staged(folder: Path, name: str, min_entries: int = 0):
    """A predicate: the writer's temporary output for ``name`` has begun to fill."""

    def ready() -> bool:
        for p in folder.glob(f".{name}.*"):
            try:
                if p.is_file() and p.stat().st_size > 0:
                    return True
                if p.is_dir() and len(os.listdir(p)) > min_entries:
                    return True
            except OSError:
                pass
        return False

    return ready


@pytest.mark.parametrize(
    "sig,status,word", [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")]
)
def test_signal_mid_render_keeps_the_previous_file(files, tmp_path, sig, status, word):
    target = tmp_path / "out.mp4"
    target.write_bytes(b"previous complete file")
    proc = _interrupt(
        ["render", files.long, "--size", "1920x1080", "-o", "out.mp4"],
        tmp_path,
        sig,
        _staged(tmp_path, "out.mp4"),
    )
    assert proc.returncode == status, proc.stderr
    assert proc.stderr.strip() == f"motionfx: {word}"
    assert_untouched(tmp_path, {"out.mp4": b"previous complete file"})


def test_sigterm_mid_render_into_new_folders_leaves_nothing(files, tmp_path):
    proc = _interrupt(
        ["render", files.long, "--size", "640x480", "-o", "a/b/out"],
        tmp_path,
        signal.SIGTERM,
        _staged(tmp_path / "a" / "b", "out", 2),
    )
    assert proc.returncode == 143, proc.stderr
    assert list(tmp_path.iterdir()) == []  # the folders it created are gone too


def test_sigint_while_the_gif_is_encoded_at_close(files, tmp_path):
    """The GIF is encoded at close, from its spooled frames; an interrupt then discards the
    encoded GIF: the previous file stays."""
    target = tmp_path / "out.gif"
    target.write_bytes(b"previous complete gif")

    def encoding() -> bool:  # the temporary GIF (not the spool folder) has begun to fill
        for staging in tmp_path.glob(".out.gif.*tmp.gif"):
            try:
                if staging.stat().st_size > 0:
                    return True
            except OSError:
                pass
        return False

    proc = _interrupt(
        ["render", files.identity, "-o", "out.gif"], tmp_path, signal.SIGINT, encoding
    )
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.strip() == "motionfx: interrupted"
    assert_untouched(tmp_path, {"out.gif": b"previous complete gif"})


# -------------------------------------------------------------------------------- determinism


def test_same_preset_and_input_give_identical_png_frames(files, tmp_path):
    for name in ("one", "two"):
        proc = run(
            "render", "zoom-in", "-i", files.bgra, "--size", "48x32", "-o", name, cwd=tmp_path
        )
        assert proc.returncode == 0, proc.stderr
    one, two = sorted((tmp_path / "one").iterdir()), sorted((tmp_path / "two").iterdir())
    assert [p.name for p in one] == [p.name for p in two] and len(one) == 16
    assert all(a.read_bytes() == b.read_bytes() for a, b in zip(one, two))


# ------------------------------------------------------------------------ command-line usage


USAGE = {
    "bad-size": (["render", "zoom-in", "--size", "0x5"], ["argument --size", "0x5"]),
    # int() alone took white space, underscores and other scripts' digits
    "size-with-newline": (["render", "zoom-in", "--size", "64\nx64"], ["argument --size"]),
    "size-underscore": (["render", "zoom-in", "--size", "6_4x64"], ["argument --size"]),
    "size-arabic-digits": (["render", "zoom-in", "--size", "\u0663x3"], ["argument --size"]),
    "bad-fps": (["compare", "zoom-in", "--fps", "nan"], ["argument --fps", "positive"]),
    "bad-method": (["render", "zoom-in", "--method", "blur"], ["argument --method", "blur"]),
    "bad-methods": (["compare", "zoom-in", "--methods", "green,blur"], ["unknown method 'blur'"]),
    "unknown-command": (["rendr"], ["invalid choice: 'rendr'"]),
    "validate-regions": (["validate", "both-eyes"], ["both-eyes.yaml", "region or layers"]),
    "no-command": ([], ["required: command"]),
    "frame-outside": (["validate", "zoom-in", "--frame", "99"], ["--frame 99", "0 to 15"]),
    "still-outside": (
        ["compare", "zoom-in", "--still", "99", "-o", "f.png"],
        ["frame 99", "0 to 15"],
    ),
}


@pytest.mark.parametrize("case", sorted(USAGE))
def test_usage_error(tmp_path, case):
    args, needles = USAGE[case]
    user_error(run(*args, cwd=tmp_path), *needles)
    assert_untouched(tmp_path, {})


def test_closed_stdout_ends_quietly(files, tmp_path):
    # 1002 table rows (~80 kB) do not fit in a pipe buffer: show blocks until the reader
    # goes away, like 'motionfx show ... | head -1'.
    proc = subprocess.Popen(
        [sys.executable, "-m", "motionfx", "show", files.long],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 141, err  # 128 + SIGPIPE, as a shell reports it
    assert err == ""


# ------------------------------------------------------------- regions, layers, ease and at

_HEAD = "name: x\nsample: {s}\nreference_size: [24, 16]\nfps: 10\nloop: none\n"
REGION_PRESETS = {
    # id: (preset text after the head, needles); the head is 5 lines, so line 6 is the next
    "region-partly-outside": (
        "region: {{ellipse: [20, 8, 6, 3]}}\nframes: [{{x: {{u0: 1}}}}]\n",
        [":6:", "field 'region.ellipse'", "partly outside the 24x16 reference image"],
    ),
    "region-wholly-outside": (
        "region: {{rect: [30, 0, 4, 4]}}\nframes: [{{x: {{u0: 1}}}}]\n",
        [":6:", "field 'region.rect'", "wholly outside"],
    ),
    "region-covers-no-pixel": (
        "region: {{ellipse: [3.5, 4.5, 0.3, 0.3]}}\nframes: [{{x: {{u0: 1}}}}]\n",
        [":6:", "field 'region.ellipse'", "covers no pixel"],
    ),
    "region-two-shapes": (
        "region: {{ellipse: [8, 8, 2, 2], rect: [0, 0, 4, 4]}}\nframes: [{{}}]\n",
        [":6:", "field 'region'", "exactly one shape"],
    ),
    "polygon-too-few-points": (
        "region: {{polygon: [[1, 1], [5, 5]]}}\nframes: [{{}}]\n",
        [":6:", "field 'region.polygon'", "at least 3 points", "got 2 points"],
    ),
    "polygon-empty": (
        "region: {{polygon: [[1, 1], [2, 2], [3, 3]]}}\nframes: [{{}}]\n",
        [":6:", "field 'region.polygon'", "the polygon is empty"],
    ),
    "polygon-self-intersecting": (
        "region:\n  polygon: [[2, 2], [12, 10], [12, 2], [2, 12]]\nframes: [{{}}]\n",
        [":7:", "field 'region.polygon'", "intersects itself", "edge 0-1 crosses edge 2-3"],
    ),
    "feather-negative": (
        "region: {{rect: [0, 0, 4, 4], feather: -1}}\nframes: [{{}}]\n",
        [":6:", "field 'region.feather'", "-1 is not a width"],
    ),
    "mask-other-size": (
        "region: {{mask: small.png}}\nframes: [{{}}]\n",
        [":6:", "field 'region.mask'", "small.png is 12x8", "reference_size 24x16", "resized"],
    ),
    "mask-not-an-image": (
        "region: {{mask: notes.png}}\nframes: [{{}}]\n",
        [":6:", "field 'region.mask'", "not a usable mask image"],
    ),
    "mask-a-folder": (
        "region: {{mask: folder.png}}\nframes: [{{}}]\n",
        [":6:", "field 'region.mask'", "not a regular file"],
    ),
    "mask-missing": (
        "region: {{mask: nowhere.png}}\nframes: [{{}}]\n",
        [":6:", "field 'region.mask'", "no such image file"],
    ),
    "mask-black": (
        "region: {{mask: black.png}}\nframes: [{{}}]\n",
        [":6:", "field 'region.mask'", "black everywhere"],
    ),
    "ease-unknown": (
        "frames:\n  - {{}}\n  - x: {{u0: 1}}\n    ease: bounce\n",
        [":9:", "field 'frames[1].ease'", "'bounce' is not one of linear, in, out, in-out, sine"],
    ),
    "ease-on-the-first-frame": (
        "frames:\n  - ease: in\n  - x: {{u0: 1}}\n",
        [":7:", "field 'frames[0].ease'", "no tween leads to frames[0]"],
    ),
    "at-backwards": (
        "frames:\n  - {{}}\n  - {{at: 1s, x: {{u0: 1}}}}\n  - {{at: 0.5s, x: {{u0: 2}}}}\n",
        [":9:", "field 'frames[2].at'", "0.5 s (frame 5 at 10 fps) is not after frames[1]"],
    ),
    "at-contradicts-tween": (
        "frames:\n  - tween: 3\n  - {{at: 1s, x: {{u0: 1}}}}\n",
        [":7:", "field 'frames[0].tween'", "tween: 3 contradicts frames[1].at", "tween: 9"],
    ),
    "at-not-a-time": (
        "frames:\n  - {{}}\n  - {{at: soon, x: {{u0: 1}}}}\n",
        [":8:", "field 'frames[1].at'", "'soon' is not a time"],
    ),
    "at-negative": (
        "frames:\n  - {{}}\n  - {{at: -1s, x: {{u0: 1}}}}\n",
        [":8:", "field 'frames[1].at'", "before the start"],
    ),
    "at-first-frame-not-zero": (
        "frames:\n  - {{at: 2s}}\n  - {{at: 3s, x: {{u0: 1}}}}\n",
        [":7:", "field 'frames[0].at'", "the first keyframe is frame 0"],
    ),
    "layers-without-frames": (
        "layers:\n  - name: left\n",
        [":7:", "field 'layers[0].frames': missing"],
    ),
    "layers-with-empty-frames": (
        "layers:\n  - {{name: left, frames: []}}\n",
        [":7:", "field 'layers[0].frames'", "schedule is empty"],
    ),
    "layers-empty": ("layers: []\n", [":6:", "field 'layers'", "an empty list"]),
    "layers-and-top-level-frames": (
        "frames: [{{}}]\nlayers:\n  - {{frames: [{{}}]}}\n",
        [":6:", "field 'frames'", "a preset with layers has no top-level frames"],
    ),
    "layers-and-top-level-region": (
        "region: {{rect: [0, 0, 4, 4]}}\nlayers:\n  - {{frames: [{{}}]}}\n",
        [":6:", "field 'region'", "has no top-level region"],
    ),
    "layer-region-outside": (
        "layers:\n  - frames: [{{x: {{u0: 1}}}}]\n    region: {{ellipse: [4, 4, 8, 2]}}\n",
        [":8:", "field 'layers[0].region.ellipse'", "partly outside"],
    ),
}


@pytest.mark.parametrize("case", sorted(REGION_PRESETS))
def test_bad_region_layer_ease_or_time(files, tmp_path, case):
    # one line naming file, line and field; exit 2; nothing written beside the inputs
    text, needles = REGION_PRESETS[case]
    preset = tmp_path / "bad.yaml"
    preset.write_text((_HEAD + text).format(s=files.tiny))
    assert cv2.imwrite(str(tmp_path / "small.png"), np.full((8, 12), 255, np.uint8))
    assert cv2.imwrite(str(tmp_path / "black.png"), np.zeros((H, W), np.uint8))
    (tmp_path / "notes.png").write_text("not an image\n")
    (tmp_path / "folder.png").mkdir()
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    user_error(run("render", preset, "-o", "out.mp4", cwd=tmp_path), str(preset), *needles)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*before, "folder.png"])
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before
    assert list((tmp_path / "folder.png").iterdir()) == []


# ------------------------------------------- rotation, shear, u2, v1: the 2D affine flow (22)

AFFINE_BAD = {
    # id: (preset text after the head, needles); line 6 is the one after the head
    "singular": (
        "frames:\n  - {{}}\n  - {{u2: 1, v1: 1}}\n",
        [":8:", "field 'frames[1].u2'", "singular or mirrors", "det(I + A) = 0"],
    ),
    "mirroring": (
        "frames:\n  - {{u2: 1.5, v1: 1}}\n",
        [":7:", "field 'frames[0].u2'", "mirrors the image", "det(I + A) = -0.5"],
    ),
    "rotation-past-a-quarter-turn": (
        "frames:\n  - {{}}\n  - rotate: 120\n",
        [":8:", "field 'frames[1].rotate'", "120 is outside -90 to 90", "quarter turn"],
    ),
    "rotation-past-90-with-the-keyframes-shear": (
        "frames:\n  - {{}}\n  - {{rotate: 80, u2: -0.5}}\n",
        [":8:", "field 'frames[1].rotate'", "whole motion", "rotates by 106.565°", "at most ±90°"],
    ),
    "rotation-nan": (
        "frames:\n  - {{}}\n  - rotate: .nan\n",
        [":8:", "field 'frames[1].rotate'", "finite"],
    ),
    "shear-scale-out-of-range": (
        "frames:\n  - {{}}\n  - shear: 80\n",
        [":8:", "field 'frames[1].shear'", "scale along", "outside (2 - 2*sqrt(2), 2)"],
    ),
    "cross-term-out-of-range": (
        "frames:\n  - {{v1: -2.5}}\n",
        [":7:", "field 'frames[0].v1'", "-2.5 is outside -2 to 2"],
    ),
    "center-without-rotate": (
        "frames:\n  - {{center: [4, 4], u2: 0.1}}\n",
        [":7:", "field 'frames[0].center'", "centre of rotate and shear"],
    ),
    "center-not-a-point": (
        "frames:\n  - {{rotate: 3, center: [4]}}\n",
        [":7:", "field 'frames[0].center'", "must be [x, y]"],
    ),
    "tween-through-a-singular-map": (
        "frames:\n  - {{u2: 2, v1: 0.2, tween: 3}}\n  - {{u2: 0.2, v1: 2}}\n",
        [":7:", "field 'frames[0].tween'", "in-between 1 of 3", "singular or mirrors"],
    ),
    "method-that-cannot-rotate": (
        "method: acha-peleg\nframes:\n  - {{}}\n  - rotate: 5\n",
        [":6:", "field 'method'", "separable flows (x, y) only", "line 9 rotates"],
    ),
    "camera-and-rotate": (
        "frames:\n  - {{camera: {{zoom: 1}}, rotate: 5}}\n",
        [":7:", "field 'frames[0].rotate'", "camera: or flows", "not both"],
    ),
}
# through the command line too (exit 2, nothing written); the rest loads in-process
AFFINE_BAD_CLI = {"singular", "rotation-past-a-quarter-turn", "tween-through-a-singular-map"}


@pytest.mark.parametrize("case", sorted(AFFINE_BAD))
def test_bad_rotation_shear_or_cross_term(files, tmp_path, case):
    from motionfx.errors import PresetError
    from motionfx.presets import load_preset

    text, needles = AFFINE_BAD[case]
    preset = tmp_path / "bad.yaml"
    preset.write_text((_HEAD + text).format(s=files.tiny))
    with pytest.raises(PresetError) as caught:
        load_preset(preset)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"{preset}:"), message
    for needle in needles:
        assert needle in message, (needle, message)
    if case in AFFINE_BAD_CLI:
        before = {"bad.yaml": preset.read_bytes()}
        user_error(run("render", preset, "-o", "out.mp4", cwd=tmp_path), str(preset), *needles)
        assert_untouched(tmp_path, before)


def test_a_method_that_cannot_rotate_is_refused_before_any_frame(tmp_path):
    # --method overrides a preset that rotates: one line, exit 2, no output, no frame computed
    proc = run("render", "spin", "--method", "martinsen", "-o", "spin.gif", cwd=tmp_path)
    user_error(proc, "spin: method 'martinsen' renders separable flows (x, y) only", "green")
    assert list(tmp_path.iterdir()) == []
