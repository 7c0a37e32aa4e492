"""The engine must run headless: importing every engine module must not pull in Qt or app/."""
import ast
import subprocess
import sys
from pathlib import Path

from import_graph import imports

ENGINE = Path(__file__).resolve().parents[1] / "engine"
FORBIDDEN = ("PySide6", "PyQt5", "PyQt6", "qtpy", "shiboken6", "pyqtgraph", "OpenGL", "app")


def test_engine_sources_never_import_qt_or_app():
    offenders = []
    for path in ENGINE.rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            for n in names:
                if n.split(".")[0] in FORBIDDEN:
                    offenders.append(f"{path.relative_to(ENGINE.parent)}: imports {n}")
    assert not offenders, offenders


def test_importing_the_whole_engine_loads_no_qt():
    code = (
        "import importlib, pkgutil, sys, engine\n"
        "for m in pkgutil.walk_packages(engine.__path__, 'engine.'):\n"
        "    if m.name != 'engine.__main__': importlib.import_module(m.name)\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('PySide6','PyQt5','PyQt6','shiboken6','app')]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ENGINE.parent)


# The engine's own layers (each subpackage's ``__init__`` docstring says the same): a package may import
# the base modules (the engine's top-level modules) and the packages listed for it, following every
# import in its files, those inside functions too.
BASE = "(base)"
ENGINE_MAY_IMPORT = {
    BASE: set(),
    "motion": {BASE},
    "music": {BASE},
    "formats": {BASE, "motion"},
    "library": {BASE, "motion", "formats", "music"},
    "search": {BASE, "library"},
    "dance": {BASE, "motion", "formats", "music", "library", "search"},
    "group": {BASE, "motion", "formats", "music", "library", "search", "dance"},
    "project": {BASE, "motion", "formats", "music", "library", "search", "dance", "group"},
    "demo": {BASE, "motion", "formats", "music", "library", "search", "dance", "project"},
    "experiments": {BASE, "motion", "formats", "music", "library", "search", "dance", "project"},
    "cli": {BASE, "motion", "formats", "music", "library", "search", "dance", "group", "project", "demo",
            "experiments"},
}
# Top-level modules that sit above the domains rather than under them.
ENGINE_TOP = {"engine.project": "project", "engine.__main__": "cli", "engine": "cli"}


def _engine_package(module: str) -> str:
    if module in ENGINE_TOP:
        return ENGINE_TOP[module]
    parts = module.split(".")
    if len(parts) >= 2 and (ENGINE / parts[1]).is_dir():
        return parts[1]
    return BASE


def _engine_imports(path: Path) -> set[str]:
    return {m for m in imports(path) if m == "engine" or m.startswith("engine.")}


def _engine_module(path: Path) -> str:
    parts = list(path.relative_to(ENGINE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_every_engine_package_is_in_the_layer_table():
    packages = {p.name for p in ENGINE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert packages <= set(ENGINE_MAY_IMPORT), sorted(packages - set(ENGINE_MAY_IMPORT))


def test_engine_packages_import_only_the_layers_below():
    known = {_engine_module(p) for p in ENGINE.rglob("*.py")}
    wrong = []
    for path in sorted(ENGINE.rglob("*.py")):
        mod = _engine_module(path)
        src = _engine_package(mod)
        for target in sorted(_engine_imports(path)):
            if target not in known or target == "engine":
                continue
            dst = _engine_package(target)
            if dst != src and dst not in ENGINE_MAY_IMPORT[src]:
                wrong.append(f"{path.relative_to(ENGINE.parent)} ({src}) imports {target} ({dst})")
    assert not wrong, "\n".join(wrong)


def test_no_import_cycles_between_engine_modules():
    files = {_engine_module(p): p for p in ENGINE.rglob("*.py")}
    graph = {m: {t for t in _engine_imports(p) if t in files and t != m and not m.startswith(t + ".")}
             for m, p in files.items()}
    cycles = set()
    for start in sorted(graph):
        seen, todo = {start: [start]}, [start]
        while todo:
            m = todo.pop()
            for n in graph[m]:
                if n == start:
                    cycles.add(" -> ".join(seen[m] + [n]))
                elif n not in seen:
                    seen[n] = seen[m] + [n]
                    todo.append(n)
    assert not cycles, "import cycles in the engine:\n" + "\n".join(sorted(cycles))


def test_engine_packages_say_what_they_own_and_may_import():
    for init in ENGINE.glob("*/__init__.py"):
        doc = ast.get_docstring(ast.parse(init.read_text(encoding="utf-8"))) or ""
        assert "May import" in doc or init.parent.name in ("cli", "experiments"), init
