"""The command line's conventions and the user's preset path (issue 10).

--version, results on stdout and messages on stderr, -q (errors only), -v, --json, whole first
sentences in `motionfx presets`, and MOTIONFX_PRESET_PATH: found by name, searched before the
bundled presets, listed with where each preset came from.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tomllib
from importlib.metadata import version
from pathlib import Path

import pytest

import motionfx
from motionfx.cli import first_sentence, main
from motionfx.errors import PresetError
from motionfx.presets import (
    BUNDLED,
    PRESET_PATH_VAR,
    PRESETS_DIR,
    find_presets,
    list_presets,
    resolve_preset,
)

from .test_cli import CAMERA_PRESETS, without_compile_notice
from .test_render import count_frames

PYPROJECT = Path(__file__).resolve().parent.parent / "pyproject.toml"


def run(*args: str, cwd: Path, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "motionfx", *args],
        cwd=cwd,
        text=True,
        capture_output=True,
        timeout=300,
        env={**os.environ, **(env or {})},
    )


def user_preset(folder: Path, file: str, name: str, fps: int = 12) -> Path:
    """A small valid preset in ``folder`` (its sample: the bundled zoom sample, absolute)."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / file
    path.write_text(
        f"name: {name}\n"
        f"description: A user's zoom. Made for the test, not by the paper.\n"
        f"sample: {resolve_preset('zoom-in').sample}\n"
        f"reference_size: [128, 128]\nfps: {fps}\nloop: none\n"
        f"frames:\n  - {{}}\n  - x: {{u0: -2, x_U: 64}}\n"
    )
    return path


@pytest.fixture
def library(tmp_path, monkeypatch):
    """Two user folders on MOTIONFX_PRESET_PATH (plus an empty entry and a missing folder):
    a/ holds my-zoom and a zoom-in of its own, b/ another my-zoom and a broken file."""
    a, b = tmp_path / "a", tmp_path / "b"
    files = {
        "a_my": user_preset(a, "my-zoom.yaml", "my-zoom", fps=5),
        "a_zoom": user_preset(a, "zoom-in.yaml", "mine-over-bundled", fps=7),
        "b_my": user_preset(b, "my-zoom.yaml", "my-zoom-b", fps=9),
    }
    (b / "broken.yaml").write_text("name: broken\n")
    entries = [str(a), "", str(b), str(tmp_path / "missing")]
    monkeypatch.setenv(PRESET_PATH_VAR, os.pathsep.join(entries))
    return a, b, files


# ------------------------------------------------------------------------ the preset path


def test_a_user_preset_is_found_by_name_before_the_bundled_ones(library, monkeypatch):
    a, b, files = library
    assert resolve_preset("my-zoom").path == files["a_my"]  # a/ before b/, as in PATH
    assert resolve_preset("my-zoom").fps == 5
    assert resolve_preset("zoom-in").path == files["a_zoom"]  # before the bundled zoom-in
    assert resolve_preset("zoom-out").path == PRESETS_DIR / "zoom-out.yaml"  # still there
    with pytest.raises(
        PresetError,
        match=rf"my-zom: .*in {PRESET_PATH_VAR} .*"
        r"did you mean 'my-zoom'\?",
    ):
        resolve_preset("my-zom")
    monkeypatch.delenv(PRESET_PATH_VAR)
    assert resolve_preset("zoom-in").path == PRESETS_DIR / "zoom-in.yaml"
    with pytest.raises(PresetError, match="no such preset file, and no bundled preset"):
        resolve_preset("my-zoom")


def test_find_presets_gives_every_file_with_its_origin(library):
    a, b, files = library
    found = [(f.name, f.path, f.origin, f.shadowed_by) for f in find_presets()]
    mine = [row for row in found if row[0] in ("my-zoom", "zoom-in")]
    assert mine == [
        ("my-zoom", files["a_my"], str(a), None),
        ("my-zoom", files["b_my"], str(b), files["a_my"]),
        ("zoom-in", files["a_zoom"], str(a), None),
        ("zoom-in", PRESETS_DIR / "zoom-in.yaml", BUNDLED, files["a_zoom"]),
    ]
    bundled = {row[0] for row in found if row[2] == BUNDLED}
    assert bundled == {p.name for p in list_presets()} | {"fig8", *CAMERA_PRESETS}


def test_presets_lists_origins_and_warns_about_a_broken_file(library, capsys):
    a, b, files = library
    assert main(["presets"]) == 0
    out, err = capsys.readouterr()
    rows = [line.split("  ") for line in out.splitlines()]
    rows = [[cell.strip() for cell in row if cell.strip()] for row in rows]
    by = {}
    for name, origin, summary in rows:
        by.setdefault(name, []).append(origin)
    assert by["my-zoom"] == [str(a), f"{b} (shadowed)"]
    assert by["zoom-in"] == [str(a), "bundled (shadowed)"]
    assert by["zoom-out"] == ["bundled"] and by["fig8"] == ["bundled"]
    assert "broken" not in by
    assert err.startswith("motionfx: warning: ") and "broken.yaml:1: field 'sample'" in err
    # -q: the listing (what was asked for) stays, the warning goes
    assert main(["presets", "-q"]) == 0
    quiet_out, quiet_err = capsys.readouterr()
    assert quiet_out == out and quiet_err == ""


def test_presets_json(library, capsys):
    a, b, files = library
    assert main(["presets", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["bundled"] == str(PRESETS_DIR)
    rows = data["presets"]
    broken = [row for row in rows if row["name"] == "broken"]
    assert len(broken) == 1 and "field 'sample'" in broken[0]["error"]
    mine = next(row for row in rows if row["path"] == str(files["b_my"]))
    assert mine["origin"] == str(b) and mine["shadowed_by"] == str(files["a_my"])
    assert mine["summary"] == "A user's zoom." and mine["frames"] == 2
    bundled = {row["name"]: row for row in rows if row["origin"] == BUNDLED}
    assert set(bundled) == {p.name for p in list_presets()} | {"fig8", *CAMERA_PRESETS}
    assert bundled["zoom-in"]["frames"] == 16 and bundled["zoom-in"]["shadowed_by"] == str(
        files["a_zoom"]
    )


# ------------------------------------------------------------------------ whole sentences


def test_first_sentence():
    assert first_sentence("Zoom of the paper's Fig. 8: a blur.  More here.") == (
        "Zoom of the paper's Fig. 8: a blur."
    )
    assert first_sentence("See Figs. 12 and 15, e.g. The heart. Next.") == (
        "See Figs. 12 and 15, e.g. The heart."
    )
    assert (
        first_sentence("u0 = 1, 2, ..., 8 over\n  two lines") == "u0 = 1, 2, ..., 8 over two lines"
    )
    assert first_sentence("Is it? Yes.") == "Is it?"
    assert first_sentence("") == ""


def test_presets_shows_whole_first_sentences(monkeypatch, capsys):
    monkeypatch.delenv(PRESET_PATH_VAR, raising=False)
    assert main(["presets"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == sorted(
        [p.name for p in list_presets()] + ["fig8", *CAMERA_PRESETS]
    )
    for line in lines:
        name, origin, summary = (cell for cell in line.split("  ") if cell)
        description = " ".join(resolve_preset(name.strip()).description.split())
        summary = summary.strip()
        assert origin.strip() == "bundled"
        # a whole sentence: ends with its full stop, starts the description, goes past "Fig."
        # (the old listing cut every one at "Fig"), and is followed by the next sentence
        assert summary.endswith(".") and description.startswith(summary), name
        # the paper's figure, its eq. (16) (the 2D affine presets), or a camera move
        assert "Fig. " in summary or "eq. (16)" in summary or name in CAMERA_PRESETS, name
        rest = description[len(summary) :]
        assert rest == "" or rest[0] == " " and rest[1].isupper(), name


# ------------------------------------------------------------ --version, -q, -v, --json


def test_version_is_the_distributions(capsys):
    expected = tomllib.loads(PYPROJECT.read_text())["project"]["version"]
    assert version("motionfx") == expected == motionfx.__version__
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr() == (f"motionfx {expected}\n", "")
    # CHANGELOG.md's newest released section (after [Unreleased]) is the same version.
    changelog = (PYPROJECT.parent / "CHANGELOG.md").read_text()
    released = re.findall(r"^## \[(\d[^\]]*)\]", changelog, flags=re.MULTILINE)
    assert released and released[0] == expected, released[:2]


def test_quiet_render_prints_nothing_but_errors(tmp_path):
    for args in (["render", "zoom-in", "-q"], ["-q", "render", "zoom-in", "--quiet"]):
        out = tmp_path / "z.gif"
        proc = run(*args, "-o", str(out), cwd=tmp_path)
        assert (proc.returncode, proc.stdout, proc.stderr) == (0, "", ""), args
        assert count_frames(out) == (16, (128, 128))
        out.unlink()
    proc = run("render", "zom-in", "-q", cwd=tmp_path)  # errors are never silenced
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.startswith("motionfx: error: zom-in: no such preset file")
    assert list(tmp_path.iterdir()) == []


def test_render_json_and_verbose(tmp_path):
    out = tmp_path / "z.gif"
    proc = run("render", "zoom-in", "--json", "-v", "-o", "z.gif", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["preset"] == "zoom-in" and summary["frames"] == 16
    assert summary["size"] == [128, 128] and summary["seconds"] > 0
    assert summary["output"] == str(out)  # absolute, whatever the working folder
    assert count_frames(out) == (16, (128, 128))
    # -v: where the preset and its input came from, on stderr
    preset = resolve_preset("zoom-in")
    assert proc.stderr == (
        f"motionfx: zoom-in: preset {preset.path}; input {preset.sample}; method green\n"
    )
    # -q with --json: the JSON asked for, nothing else
    proc = run("render", "zoom-in", "--json", "-q", "-o", "z.gif", cwd=tmp_path)
    assert proc.returncode == 0 and proc.stderr == ""
    assert json.loads(proc.stdout)["output"] == str(out)


def test_validate_json_is_the_only_output(capsys):
    assert main(["validate", "zoom-in", "--json", "-q"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["preset"] == "zoom-in" and err == ""


def test_a_user_preset_renders_from_the_command_line(library, tmp_path):
    a, b, files = library
    proc = run("render", "my-zoom", "-o", "m.gif", cwd=tmp_path, env={})
    assert proc.returncode == 0, proc.stderr
    lines = without_compile_notice(proc.stderr)  # a cold kernel cache adds its notice first
    assert len(lines) == 1 and lines[0].startswith("motionfx: my-zoom: 2 frames, 128x128,")
    assert count_frames(tmp_path / "m.gif") == (2, (128, 128))


# ------------------------------------------- preview and new (issue 12): the same conventions

#: The commands of issue 12, each with arguments that succeed in an empty folder.
ISSUE_12_COMMANDS = {
    "preview": ["preview", "zoom-in", "-o", "sheet.png"],
    "new": ["new", "my-zoom"],
}


@pytest.mark.parametrize("command", sorted(ISSUE_12_COMMANDS))
def test_help_quiet_and_verbose_of_preview_and_new(command, tmp_path):
    proc = run(command, "--help", cwd=tmp_path)
    assert proc.returncode == 0 and proc.stderr == ""
    assert proc.stdout.startswith(f"usage: motionfx {command}")
    assert list(tmp_path.iterdir()) == []
    args = ISSUE_12_COMMANDS[command]
    proc = run(*args, "-q", cwd=tmp_path)  # -q: nothing but errors
    assert (proc.returncode, proc.stdout, proc.stderr) == (0, "", ""), proc.stderr
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == [args[-1] if command == "preview" else "my-zoom.yaml"]
    proc = run(*args, "-q", cwd=tmp_path)  # an existing output: new refuses, preview replaces
    assert proc.stdout == ""
    if command == "new":
        assert proc.returncode == 2 and proc.stderr.startswith("motionfx: error: my-zoom.yaml")
    else:
        assert proc.returncode == 0 and proc.stderr == ""
    proc = run(*args, "-v", "--force" if command == "new" else "--flow", cwd=tmp_path)
    assert proc.returncode == 0 and proc.stdout == ""
    if command == "preview":  # -v: where the preset and its input came from
        preset = resolve_preset("zoom-in")
        assert proc.stderr.splitlines() == [
            f"motionfx: zoom-in: preset {preset.path}; input {preset.sample}; method green",
            "motionfx: 16 frames, 1060x584 -> sheet.png",  # 8 columns by default
        ]


def test_a_command_line_builds_only_the_commands_it_names_and_parses_the_same():
    """main() gives only the commands named in argv their flags (a start-up cost); each
    command's parser and the top-level help are then what the whole parser has."""
    from motionfx.cli import build_parser

    whole = build_parser()
    commands = whole._subparsers._group_actions[0].choices  # the subparsers action's table
    assert len(commands) >= 16
    assert build_parser(["--version"]).format_help() == whole.format_help()
    for name, parser in commands.items():
        named = build_parser(["-q", name, "x"])
        own = named._subparsers._group_actions[0].choices
        assert own[name].format_help() == parser.format_help(), name
        assert [n for n, p in own.items() if p is not None] == [name]
    args = build_parser(["render", "zoom-in", "--fps", "12"]).parse_args(
        ["render", "zoom-in", "--fps", "12"]
    )
    assert (args.command, args.preset, args.fps) == ("render", "zoom-in", 12)


def test_the_console_script_is_main_then_a_frozen_collector(tmp_path):
    """`python -m motionfx` and the console script run main() and then freeze what is left
    out of the garbage collector (the exit's collection of numba's types is what it spares);
    the status and the output are main()'s."""
    code = (
        "import gc, sys\n"
        "from motionfx.cli import console\n"
        "sys.argv = ['motionfx', 'show', 'zoom-in', '--json']\n"
        "status = console()\n"
        "sys.stderr.write(f'{status} {gc.get_freeze_count() > 1000}')\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=tmp_path
    )
    assert proc.stderr == "0 True", proc.stderr
    assert json.loads(proc.stdout)["name"] == "zoom-in"
    scripts = tomllib.loads(PYPROJECT.read_text())["project"]["scripts"]
    assert scripts == {"motionfx": "motionfx.cli:console"}
    assert "console()" in (Path(motionfx.__file__).parent / "__main__.py").read_text()


def test_the_threads_variable_is_named_once_for_the_command_line_and_the_engine():
    from motionfx.cli import plumbing
    from motionfx.engine import threads

    assert plumbing.THREADS_VAR == threads.ENV_VAR
