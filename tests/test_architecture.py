"""The house in layers: docs/architecture.md matches the tree, and the imports keep the order.

The layers, bottom to top, are named by the folders of ``motionfx/`` (``errors`` is the one
module every layer shares); a module may import only its own layer and the layers below, and
no chain of imports may come back to where it started — at module level or inside a function,
through ``from . import x`` or a package's ``__init__``. The modules' table in
docs/architecture.md lists every module and folder with what it imports of motionfx, exactly:
``python tests/test_architecture.py`` prints the rows as the code has them now.

Every ``*.py`` file under motionfx/ counts, ``__init__.py``, ``__main__.py`` and the data
folder's script included, and so does every folder (``__pycache__`` aside); backticked names
holding ``<`` (``tests/test_<method>.py``) are patterns, not paths.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "architecture.md"
PACKAGE = ROOT / "motionfx"

#: Bottom to top. A module's layer is its folder under motionfx/ (or, at the top of the
#: package, its own name); ``motionfx`` is the package's ``__init__`` (the public API,
#: imported lazily), which sits with ``__main__`` above everything. Its ``__version__`` is a
#: constant that any layer may read (``from .. import __version__`` is not counted).
LAYERS = (
    "errors",
    "engine",
    "io",
    "presets",
    "rendering",
    "analysis",
    "workflows",
    "studio",
    "cli",
)
TOP = ("motionfx", "__main__")


def _module_files() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def _name(path: Path) -> str:
    """A file's module name as the table writes it: ``io.reader``, ``io``, ``motionfx``."""
    parts = list(path.relative_to(PACKAGE).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts) or "motionfx"


def _imports(path: Path) -> dict[str, int]:
    """The motionfx modules a file imports, anywhere in it, as the table names them, each with
    the line of its first import."""
    rel = path.relative_to(ROOT).with_suffix("").parts
    package = list(rel[:-1])  # the package a relative import starts from
    found: dict[str, int] = {}

    def add(name: str, line: int) -> None:
        name = name if name == "motionfx" else name.removeprefix("motionfx.")
        found.setdefault(name, line)

    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package[: len(package) - (node.level - 1)]
            if node.module:
                add(".".join(base + node.module.split(".")), node.lineno)
            else:  # from . import x: a submodule, or a name of the package itself
                for alias in node.names:
                    if alias.name == "__version__":
                        continue  # a constant of the package's __init__, which imports nothing
                    sub = ROOT.joinpath(*base, alias.name)
                    is_module = sub.with_suffix(".py").exists() or sub.is_dir()
                    add(".".join(base + [alias.name]) if is_module else ".".join(base), node.lineno)
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "motionfx":
            add(node.module, node.lineno)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "motionfx":
                    add(alias.name, node.lineno)
        elif (  # a package's lazy table, {name: ".submodule"}, imported on first use
            isinstance(node, ast.Assign)
            and [getattr(t, "id", None) for t in node.targets] == ["_EXPORTS"]
            and isinstance(node.value, ast.Dict)
        ):
            for value in node.value.values:
                if isinstance(value, ast.Constant) and str(value.value).startswith("."):
                    add(".".join(package + [str(value.value)[1:]]), value.lineno)
    return found


def _layer(name: str) -> int:
    """A module's rank: its index in LAYERS, or above them all for the package's top."""
    if name in TOP:
        return len(LAYERS)
    head = name.split(".")[0]
    if head not in LAYERS:
        raise AssertionError(f"motionfx/{name.replace('.', '/')}: in no layer of {LAYERS}")
    return LAYERS.index(head)


def _graph() -> dict[str, dict[str, int]]:
    """module -> {imported module: line}, for every module file but the data folder's script."""
    graph = {}
    for path in _module_files():
        if "data" in path.relative_to(PACKAGE).parts:
            continue
        own = _name(path)
        graph[own] = {k: v for k, v in _imports(path).items() if k != own}
    return graph


def _cycles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """The strongly connected components of more than one module, or with a self-loop
    (Tarjan's algorithm), each as a sorted list."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in graph.get(node, {}):
            if nxt not in graph:
                continue  # not a module of motionfx: reported by the layer test
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1 or node in graph[node]:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def _cycle_text(graph: dict[str, dict[str, int]], component: list[str]) -> str:
    """The imports that tie a cycle, one per member, with file and line."""
    members = set(component)
    ties = []
    for a in component:
        for b, line in sorted(graph[a].items()):
            if b in members:
                ties.append(f"motionfx/{a.replace('.', '/')} (line {line}) imports {b}")
    return "; ".join(ties)


def _table() -> dict[str, tuple[str, set[str]]]:
    """path -> (what it owns, the names of its "imports" cell), for every row of the table."""
    text = DOC.read_text()
    start = text.index("| path | owns | imports |")
    rows = {}
    for line in text[start:].splitlines()[2:]:
        if not line.startswith("|"):
            break
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        match = re.fullmatch(r"`([^`]+)`", cells[0])
        assert match, f"a row without a backticked path: {line}"
        path = match.group(1)
        assert path not in rows, f"{path} has two rows"
        rows[path] = (cells[1], set(re.findall(r"`([^`]+)`", cells[-1])))
    return rows


def _row_path(path: Path) -> str:
    rel = path.relative_to(ROOT).as_posix()
    return rel


# ------------------------------------------------------------------------------------------
# The layers


def test_no_module_imports_a_layer_above_its_own():
    upward = []
    for module, imported in sorted(_graph().items()):
        for name, line in sorted(imported.items()):
            if _layer(name) > _layer(module):
                upward.append(
                    f"motionfx/{module.replace('.', '/')} (line {line}, layer "
                    f"{LAYERS[_layer(module)] if _layer(module) < len(LAYERS) else 'top'}) "
                    f"imports {name} (layer {LAYERS[_layer(name)] if _layer(name) < len(LAYERS) else 'top'})"
                )
    assert upward == [], "imports that run upward:\n" + "\n".join(upward)


def test_no_import_loops():
    graph = _graph()
    loops = [_cycle_text(graph, component) for component in _cycles(graph)]
    assert loops == [], "import loops:\n" + "\n".join(loops)


def test_every_layer_is_a_package_with_a_docstring():
    for layer in LAYERS:
        if layer == "errors":
            path = PACKAGE / "errors.py"
        else:
            path = PACKAGE / layer / "__init__.py"
        assert path.is_file(), f"{path.relative_to(ROOT)} is missing"
        doc = ast.get_docstring(ast.parse(path.read_text()))
        assert doc and len(doc.split()) >= 25, f"{path.relative_to(ROOT)}: no paragraph"


def test_every_module_of_the_package_is_in_a_layer():
    top_files = sorted(p.name for p in PACKAGE.glob("*.py"))
    # beside the layer folders, only the public API, the entry point and the shared errors
    assert top_files == ["__init__.py", "__main__.py", "errors.py"]
    for module in _graph():
        _layer(module)  # raises, naming the file, for a module in no layer


def test_no_command_line_module_is_over_about_400_lines():
    long = {
        p.name: n
        for p in (PACKAGE / "cli").glob("*.py")
        if (n := len(p.read_text().splitlines())) > 420
    }
    assert long == {}


# ------------------------------------------------------------------------------------------
# The checks are not vacuous


def test_the_loop_check_finds_a_loop():
    graph = {"a": {"b": 3}, "b": {"c": 5}, "c": {"a": 7}, "d": {"a": 1}}
    assert _cycles(graph) == [["a", "b", "c"]]
    assert "motionfx/c (line 7) imports a" in _cycle_text(graph, ["a", "b", "c"])
    assert _cycles({"a": {"b": 1}, "b": {}}) == []


def test_the_layer_check_ranks_as_the_folders_say():
    assert _layer("errors") < _layer("engine.green") < _layer("io.reader")
    assert _layer("io") < _layer("presets.model") < _layer("rendering.api")
    assert _layer("rendering") < _layer("analysis.estimate") < _layer("workflows.batch")
    assert _layer("workflows") < _layer("cli.main") < _layer("motionfx")


def test_the_check_sees_imports():
    # the parser is not vacuous: known imports of three kinds are found
    assert {"engine.flow", "engine.imaging", "engine.jit", "engine.threads"} <= set(
        _imports(PACKAGE / "engine" / "green.py")
    )
    assert "engine.options" in _imports(PACKAGE / "cli" / "main.py")  # from ..engine.options
    # a lazy package's table of submodules ({name: ".discovery"}) counts as its imports
    assert "presets.discovery" in _imports(PACKAGE / "presets" / "__init__.py")
    assert "io.native" in _imports(PACKAGE / "io" / "atomic.py")
    assert "rendering.chunked" in _imports(PACKAGE / "rendering" / "api.py")


# ------------------------------------------------------------------------------------------
# docs/architecture.md


def test_every_named_path_exists():
    names = re.findall(r"`((?:motionfx|tests|docs)/[^`<]*)`", DOC.read_text())
    assert len(names) > 30
    missing = [name for name in names if not (ROOT / name).exists()]
    assert missing == []


def test_every_module_and_folder_has_a_row():
    rows = _table()
    files = [_row_path(p) for p in _module_files()]
    folders = [
        p.relative_to(ROOT).as_posix() + "/"
        for p in PACKAGE.rglob("*")
        if p.is_dir() and p.name != "__pycache__"
    ]
    assert len(files) > 20 and "motionfx/io/" in folders and "motionfx/engine/" in folders
    assert [path for path in files + folders if path not in rows] == []
    assert [path for path in rows if not (ROOT / path).exists()] == []
    assert [path for path, (owns, _) in rows.items() if not owns] == []


def test_the_tables_imports_are_the_codes():
    rows = _table()
    wrong = {}
    for path in _module_files():
        own = _name(path)
        actual = set(_imports(path)) - {own}
        listed = rows[_row_path(path)][1]
        if actual != listed:
            wrong[_row_path(path)] = {
                "not listed": sorted(actual - listed),
                "not imported": sorted(listed - actual),
            }
    assert wrong == {}, "run 'python tests/test_architecture.py' for the rows as they are"


def _rows_now() -> str:
    """The table's rows with their imports as the code has them (owns left from the doc)."""
    rows = _table()
    lines = []
    for path in _module_files():
        own = _name(path)
        row = _row_path(path)
        owns = rows.get(row, ("?", set()))[0]
        imported = ", ".join(f"`{name}`" for name in sorted(set(_imports(path)) - {own})) or "—"
        lines.append(f"| `{row}` | {owns} | {imported} |")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    sys.stdout.write(_rows_now() + "\n")


# ------------------------------------------------------------------------------------------
# Nothing breaks for users


def test_old_deep_paths_import_the_moved_module_with_a_warning():
    code = (
        "import warnings, importlib, motionfx\n"
        "warnings.simplefilter('error')\n"
        "for old, new in motionfx.MOVED.items():\n"
        "    try:\n"
        "        importlib.import_module(old)\n"
        "    except DeprecationWarning as w:\n"
        "        assert new in str(w), (old, str(w))\n"
        "    else:\n"
        "        raise AssertionError(old + ' imported without a warning')\n"
        "warnings.simplefilter('ignore')\n"
        "for old, new in motionfx.MOVED.items():\n"
        "    assert importlib.import_module(old) is importlib.import_module(new), old\n"
        "from motionfx.green import green_filter\n"
        "from motionfx.baselines import apply_method\n"
        "from motionfx.rendering import render, render_frames, Encoding, RenderSummary\n"
        "from motionfx.cli import main, first_sentence, one_line\n"
        "assert motionfx.green_filter is green_filter and motionfx.render is render\n"
        "print(len(motionfx.MOVED))\n"
    )
    import subprocess

    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT
    )
    assert proc.returncode == 0, proc.stderr
    assert int(proc.stdout) == 18  # every top-level module that moved but the CLI and rendering


def test_every_public_name_resolves():
    import motionfx

    assert sorted(motionfx.__all__) == motionfx.__all__ and len(motionfx.__all__) > 40
    for name in motionfx.__all__:
        assert getattr(motionfx, name) is not None, name
