"""docs/architecture.md matches the tree: the paths it names exist, every module and folder of
motionfx/ has a row in its table, and no module imports more of motionfx than its row allows.

Every ``*.py`` file under motionfx/ counts, ``__init__.py``, ``__main__.py`` and the data
folder's script included, and so does every folder (``__pycache__`` aside); backticked names
holding ``<`` (``tests/test_<method>.py``) are patterns, not paths.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "architecture.md"
PACKAGE = ROOT / "motionfx"


def _table() -> dict[str, set[str]]:
    """path -> the names of its "may import" cell, for every row of the modules' table."""
    text = DOC.read_text()
    start = text.index("| path | owns | may import |")
    rows = {}
    for line in text[start:].splitlines()[2:]:
        if not line.startswith("|"):
            break
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        path = re.fullmatch(r"`([^`]+)`", cells[0]).group(1)
        assert path not in rows, f"{path} has two rows"
        rows[path] = set(re.findall(r"`([^`]+)`", cells[-1]))
    return rows


def _module_files() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def _imports(path: Path) -> set[str]:
    """The motionfx modules a file imports, anywhere in it, as the table names them."""
    rel = path.relative_to(ROOT).with_suffix("").parts
    package = list(rel[:-1])  # the package a relative import starts from
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package[: len(package) - (node.level - 1)]
            if node.module:
                found.add(".".join(base + node.module.split(".")))
            else:  # from . import x: a submodule, or a name of the package itself
                for alias in node.names:
                    sub = ROOT.joinpath(*base, alias.name)
                    is_module = sub.with_suffix(".py").exists() or sub.is_dir()
                    found.add(".".join(base + [alias.name]) if is_module else ".".join(base))
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("motionfx"):
            found.add(node.module)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "motionfx"}
    return {name if name == "motionfx" else name.removeprefix("motionfx.") for name in found}


def test_every_named_path_exists():
    names = re.findall(r"`((?:motionfx|tests|docs)/[^`<]*)`", DOC.read_text())
    assert len(names) > 30
    missing = [name for name in names if not (ROOT / name).exists()]
    assert missing == []


def test_every_module_and_folder_has_a_row():
    rows = _table()
    files = [p.relative_to(ROOT).as_posix() for p in _module_files()]
    folders = [
        p.relative_to(ROOT).as_posix() + "/"
        for p in PACKAGE.rglob("*")
        if p.is_dir() and p.name != "__pycache__"
    ]
    assert len(files) > 20 and "motionfx/io/" in folders
    assert [path for path in files + folders if path not in rows] == []
    assert [path for path in rows if not (ROOT / path).exists()] == []


def test_imports_stay_within_the_table():
    rows = _table()
    extra = {}
    for path in _module_files():
        allowed = rows[path.relative_to(ROOT).as_posix()]
        own = path.relative_to(ROOT).with_suffix("").as_posix().replace("/", ".")
        beyond = _imports(path) - allowed - {own.removeprefix("motionfx.")}
        if beyond:
            extra[path.name] = sorted(beyond)
    assert extra == {}


def test_the_check_sees_imports():
    # the parser is not vacuous: known imports of three kinds are found
    assert {"flow", "imaging", "jit", "threads"} <= _imports(PACKAGE / "green.py")
    assert "motionfx" in _imports(PACKAGE / "cli.py")  # from . import __version__
    assert "io.native" in _imports(PACKAGE / "io" / "atomic.py")
