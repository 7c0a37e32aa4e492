"""The editor's layering (STYLE.md): views call no engine code (models do), and
no user file is ever unpickled.

Every module in ``app/views/`` is read (a glob, so a new view is covered the day
it is written). A view may import from the engine only what ``VIEW_ENGINE``
lists, each entry with its reason: exception types, plain constants and data
types it draws or annotates with. A name listed as ``"data"`` may not be called
(nor constructed); an engine *function* may be imported only as ``"call"``, and
only where the reason says why it is drawing, not work. Long work — reading the
library, analysing a take — goes through a model's job on a worker
(``app/workers.py``), never through a view.

What is read: each view's syntax tree — every ``import engine…`` / ``from engine…
import …`` (at the top or inside a function) and every call of a name so bound
(``f(...)``, ``module.f(...)``, ``engine.a.b.f(...)``). What is not: engine work a
view reaches through an ``app`` module (a model's method); that is the model's,
and its own tests say where it runs.
"""
from __future__ import annotations

import ast
import importlib
import importlib.util
import inspect
from pathlib import Path

import pytest

APP = Path(__file__).resolve().parents[1] / "app"
VIEWS = sorted((APP / "views").rglob("*.py"))  # every view, in sub-folders too


def _name(path: Path) -> str:
    """A view's key in ``VIEW_ENGINE``: its path under app/views/ (``library_panel.py``)."""
    return path.relative_to(APP / "views").as_posix()
ANY = "*"  # every name of the module (exception types)

# (view file or ANY, engine module, name or ANY) -> (kind, reason); kind "data": imported, never
# called; "call": may be called.
VIEW_ENGINE = {
    (ANY, "engine.errors", ANY): (
        "call", "exception types: a view catches, shows or raises them (raising builds one)"),
    ("beat_grid_editor.py", "engine.music.beat_grid", "MIN_TAPS"): (
        "data", "an int: the taps the grid needs, said in the hint and checked before the command"),
    ("library_panel.py", "engine.library.motion_tempo", "MIN_BPM"): (
        "data", "a float: the tempo box's lowest value is the engine's lowest candidate tempo"),
    ("library_panel.py", "engine.library.motion_tempo", "MAX_BPM"): (
        "data", "a float: the tempo box's highest value is the engine's highest candidate tempo"),
    ("figure_mesh.py", "engine.motion.skeleton", "Skeleton"): (
        "data", "the type of the skeleton the mesh is laid out for (names, parents, offsets read)"),
    ("figure_mesh.py", "engine.motion.quat", "apply"): (
        "call", "drawing: rotates a joint's offset into the pose drawn (one numpy product a frame)"),
    ("skeleton_view.py", "engine.motion.skeleton", "CANONICAL"): (
        "data", "the canonical skeleton, compared by identity to pick its standing height"),
    ("skeleton_view.py", "engine.motion.skeleton", "Motion"): (
        "data", "the type of the motion the view is handed to draw"),
    ("skeleton_view.py", "engine.motion.skeleton", "forward_kinematics"): (
        "call", "drawing: the joint positions of the motion it is handed, when no worker gave them "
                "(`world`); vectorised, ~28 ms once per new 3-minute dance"),
    ("skeleton_view.py", "engine.motion.skeleton", "rest_motion"): (
        "call", "drawing: one rest frame, to frame the camera on a standing figure"),
}


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
    return names


def _is_engine(module: str) -> bool:
    return module == "engine" or module.startswith("engine.")


def _allowance(view: str, module: str, name: str):
    for key in ((view, module, name), (ANY, module, name), (view, module, ANY), (ANY, module, ANY)):
        if key in VIEW_ENGINE:
            return VIEW_ENGINE[key][0]
    return None


def _root(node):
    while isinstance(node, ast.Attribute):
        node = node.value
    return node.id if isinstance(node, ast.Name) else None


def engine_use(source: str, view: str) -> list[str]:
    """What a view's ``source`` takes from the engine that ``VIEW_ENGINE`` does not allow:
    imports (anywhere in the file) of unlisted names or of functions listed as data, and
    calls of an engine name (``f(...)``, ``module.f(...)``) not listed as ``"call"``."""
    tree = ast.parse(source)
    bound: dict[str, tuple[str, str]] = {}  # local name -> (engine module, name in it or ANY)
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module and _is_engine(node.module):
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                try:
                    is_module = importlib.util.find_spec(sub) is not None
                except ModuleNotFoundError:
                    is_module = False
                # ``from engine.motion import quat``: a module bound, its attributes are the names
                where = (sub, ANY) if is_module else (node.module, a.name)
                bound[a.asname or a.name] = where
                kind = _allowance(view, *where) if not is_module else (
                    "module" if any(k[1] == sub and k[0] in (view, ANY) for k in VIEW_ENGINE) else None)
                if kind is None:
                    bad.append(f"line {node.lineno}: imports {node.module}.{a.name}")
                elif kind == "data" and _is_function(*where):
                    bad.append(f"line {node.lineno}: imports the function {node.module}.{a.name} as data")
        elif isinstance(node, ast.Import):
            for a in node.names:
                if _is_engine(a.name):
                    if a.asname:
                        bound[a.asname] = (a.name, ANY)
                    else:
                        bound["engine"] = ("engine", ANY)
                    if not any(k[1] == a.name and k[0] in (view, ANY) for k in VIEW_ENGINE):
                        bad.append(f"line {node.lineno}: imports {a.name}")
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call) or _root(node.func) not in bound:
            continue
        module, name = bound[_root(node.func)]
        if name == ANY:  # module.f(...) or module.sub.f(...)
            chain = ast.unparse(node.func).split(".")[1:]
            module, name = ".".join([module] + chain[:-1]), chain[-1] if chain else ANY
        if _allowance(view, module, name) != "call":
            bad.append(f"line {node.lineno}: calls {module}.{name}")
    return bad


def _is_function(module: str, name: str) -> bool:
    if name == ANY:
        return False
    obj = getattr(importlib.import_module(module), name, None)
    return inspect.isroutine(obj)


def test_every_view_takes_from_the_engine_only_what_the_table_allows():
    assert len(VIEWS) >= 20  # the glob found the folder
    found = [f"app/views/{_name(p)} {b}" for p in VIEWS for b in engine_use(p.read_text(encoding="utf-8"), _name(p))]
    assert not found, "engine use in views not in VIEW_ENGINE:\n" + "\n".join(found)


def test_every_allowance_is_used_and_has_a_reason():
    """A stale entry would let the next view in unseen: each one names what some view imports."""
    texts = {_name(p): p.read_text(encoding="utf-8") for p in VIEWS}
    for (view, module, name), (kind, reason) in VIEW_ENGINE.items():
        assert kind in ("data", "call") and len(reason) > 20, (view, module, name)
        if view != ANY:
            assert view in texts and name in texts[view] and module.rsplit(".", 1)[-1] in texts[view], (
                view, module, name)
            if kind == "data":
                assert not _is_function(module, name), f"{module}.{name} is a function: list it as call"


@pytest.mark.parametrize("source, view, problems", [
    ("from engine.library.motion_curves import beat_curve\ndef f(m):\n    return beat_curve(m)\n",
     "library_panel.py", 2),  # an unlisted function: its import and its call
    ("from engine.library.motion_tempo import MIN_BPM, MAX_BPM\nx = (MIN_BPM, MAX_BPM)\n", "library_panel.py", 0),
    ("from engine.library.motion_tempo import MIN_BPM\nx = MIN_BPM\n", "timeline_view.py", 1),  # another view
    ("def f():\n    from engine.library.store import Library\n    return Library.open('x')\n", "dialogs.py", 2),
    ("from engine.motion import quat\ny = quat.apply(1, 2)\n", "figure_mesh.py", 0),
    ("from engine.motion import quat\ny = quat.mul(1, 2)\n", "figure_mesh.py", 1),  # quat listed for apply only
    ("from engine.motion import quat\ny = quat.apply(1, 2)\n", "timeline_view.py", 2),
    ("import engine.motion.skeleton as sk\ny = sk.forward_kinematics(1, 2, 3)\n", "dialogs.py", 2),
    ("import engine.motion.skeleton\ny = engine.motion.skeleton.rest_motion(1)\n", "dialogs.py", 2),
    ("from engine.motion.skeleton import Motion\nm = Motion(1, 2, 3, 4)\n", "skeleton_view.py", 1),  # data, built
    ("from engine.errors import InputError\nraise InputError('x')\n", "export_dialog.py", 0),
])
def test_the_engine_use_check_sees_what_it_should(source, view, problems):
    assert len(engine_use(source, view)) == problems, engine_use(source, view)


def test_commands_do_not_import_the_engine():
    for path in (APP / "commands").glob("*.py"):
        assert not any(m.startswith("engine") for m in _imports(path)), path


def test_no_pickle_in_the_editor():
    for path in APP.rglob("*.py"):
        assert not {"pickle", "shelve", "dill"} & _imports(path), path
