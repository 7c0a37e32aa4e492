"""The editor's structure, kept by tests rather than by review (STYLE.md):

- **Import layers.** ``app.main → app.views → app.document (and app.arrivals) → app.commands →
  app.models → (app's services) → engine``: a module imports only its own
  layer or lower ones, following every import in the file (those inside
  functions too) transitively, and no two editor modules import each other
  in a circle.
- **No private reach-ins.** In ``app/views/`` and ``app/main.py`` no
  ``_``-prefixed attribute (nor a ``getattr`` of one) is taken of anything but
  ``self`` or ``cls``: what a view needs from another object is public.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest
from import_graph import ROOT, imports, module_name

APP = ROOT / "app"

# Highest first. A module may import its own layer and the layers below it.
LAYERS = [
    ("entry", ["app.main", "app.launcher", "app.__main__"]),
    ("views", ["app.views"]),
    ("document", ["app.document", "app.arrivals", "app.dancer_edits", "app.group_edits", "app.group_moves"]),
    ("commands", ["app.commands"]),
    ("models", ["app.models"]),
    ("services", ["app.workers", "app.playback", "app.recovery", "app.crash", "app.settings",
                  "app"]),
    ("engine", ["engine"]),
]


def _layer(module: str) -> int | None:
    best = None
    for rank, (_, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if module == p or module.startswith(p + "."):
                if best is None or len(p) > best[1]:
                    best = (rank, len(p))
    return None if best is None else best[0]


_module_name, _imports = module_name, imports


def _graph() -> dict[str, set[str]]:
    files = {_module_name(p): p for p in list(APP.rglob("*.py"))}
    known = set(files)
    graph = {}
    for mod, path in files.items():
        graph[mod] = {m for m in _imports(path) if m in known and m != mod}
    return graph


def _reachable(graph, start) -> dict[str, list[str]]:
    """Modules reachable from ``start``, each with one import chain leading to it."""
    chains = {start: [start]}
    todo = [start]
    while todo:
        m = todo.pop()
        for n in graph.get(m, ()):
            if n not in chains:
                chains[n] = chains[m] + [n]
                todo.append(n)
    return chains


def test_every_editor_module_has_a_layer():
    graph = _graph()
    assert not [m for m in graph if _layer(m) is None]


def test_imports_go_down_the_layers_only():
    graph = _graph()
    upward = []
    for mod in sorted(graph):
        rank = _layer(mod)
        for target, chain in _reachable(graph, mod).items():
            if _layer(target) < rank:
                upward.append(" -> ".join(chain))
    assert not upward, "imports going up a layer:\n" + "\n".join(upward)


def test_no_import_cycles_between_editor_modules():
    graph = _graph()
    cycles = []
    for mod in sorted(graph):
        for n in graph[mod]:
            chain = _reachable(graph, n).get(mod)
            if chain and n != mod and not (n.startswith(mod + ".") or mod.startswith(n + ".")):
                cycles.append(" -> ".join([mod] + chain))
    assert not cycles, "import cycles:\n" + "\n".join(sorted(set(cycles)))


def _reach_ins(path: Path) -> list[str]:
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        attr = owner = None
        if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
            attr, owner = node.attr, node.value
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in ("getattr", "setattr", "hasattr")
              and len(node.args) >= 2 and isinstance(node.args[1], ast.Constant)
              and isinstance(node.args[1].value, str) and node.args[1].value.startswith("_")
              and not node.args[1].value.startswith("__")):
            attr, owner = node.args[1].value, node.args[0]
        if attr is None:
            continue
        if isinstance(owner, ast.Name) and owner.id in ("self", "cls"):
            continue
        found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {ast.unparse(owner)}.{attr}")
    return found


def test_views_and_main_take_no_private_names_of_other_objects():
    files = sorted((APP / "views").glob("*.py")) + [APP / "main.py"]
    found = [f for p in files for f in _reach_ins(p)]
    assert not found, "\n".join(found)


@pytest.mark.parametrize("source, expected", [
    ("model._base_song", 1), ("getattr(model, '_x', None)", 1), ("self._x", 0), ("cls._y", 0),
    ("self.timeline._song_changed()", 1), ("obj.__class__", 0),
])
def test_the_reach_in_check_sees_what_it_should(tmp_path, source, expected):
    p = tmp_path / "x.py"
    p.write_text(f"def f(self, model, obj, cls):\n    return {source}\n")
    global ROOT
    old, ROOT = ROOT, tmp_path
    try:
        assert len(_reach_ins(p)) == expected
    finally:
        ROOT = old
