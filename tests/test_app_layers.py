"""The editor's layering (STYLE.md): views call no engine code (models do), and
no user file is ever unpickled."""
from __future__ import annotations

import ast
from pathlib import Path

APP = Path(__file__).resolve().parents[1] / "app"
# The GL widget draws engine Motions (F2's files); every other view goes through the model.
MY_VIEWS = ["main_window.py", "timeline_view.py", "candidate_panel.py", "dialogs.py"]
ALLOWED_ENGINE = {"engine.errors"}  # exception types only


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
    return names


def test_views_do_not_import_the_engine():
    for name in MY_VIEWS:
        engine = {m for m in _imports(APP / "views" / name) if m == "engine" or m.startswith("engine.")}
        assert engine <= ALLOWED_ENGINE, f"app/views/{name} imports {sorted(engine - ALLOWED_ENGINE)}"


def test_commands_do_not_import_the_engine():
    for path in (APP / "commands").glob("*.py"):
        assert not any(m.startswith("engine") for m in _imports(path)), path


def test_no_pickle_in_the_editor():
    for path in APP.rglob("*.py"):
        assert not {"pickle", "shelve", "dill"} & _imports(path), path
