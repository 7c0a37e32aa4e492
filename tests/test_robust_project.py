"""Projects that are damaged, old, new, moved or hostile (issue 8, items 4 and 7).

- a saved version-1 file (tests/data/projects/) is migrated and shows its bars;
- every file of the bad-project corpus (tests/data/bad/project/, made by its
  make_corpus.py) is refused with a message naming the file and the problem,
  through ``project_file.read_project`` and through the window, and the file is
  never touched (bytes and mtime); the window keeps what it had;
- a damaged project whose autosave exists offers it (answered yes and no);
- a moved song or library is asked for; the answer is used and saved, Cancel
  changes nothing;
- projects are written through ``engine.atomic.replacing``; nothing in engine/ or app/ unpickles,
  evals or yaml-loads;
- hypothesis fuzzes the loader: only InputError escapes read_project, and the
  window's open path never raises.
"""
from __future__ import annotations

import ast
import contextlib
import copy
import errno
import json
import os
import shutil
import sqlite3
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from test_app_support import close_window, demo_paths, home, make_home  # noqa: F401  (sets QT_QPA_PLATFORM)

from app import recovery, settings as app_settings  # noqa: E402
from engine import project as project_file  # noqa: E402
from app.recovery import RecoveryStore  # noqa: E402
from app.views.main_window import MainWindow  # noqa: E402
from engine.errors import InputError  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
PROJECTS = REPO / "tests" / "data" / "projects"
CORPUS = REPO / "tests" / "data" / "bad" / "project"
sys.path.insert(0, str(CORPUS))
import make_corpus  # noqa: E402

ALL_BAD = {**make_corpus.CASES, **make_corpus.BIG}


# --------------------------------------------------------------------------- helpers
@pytest.fixture
def window(qtbot, home):
    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    yield win
    close_window(win)


@pytest.fixture
def demo_window(window):
    window.document.load_demo()
    assert window.wait_idle(300) and window.model.ready, window.errors
    return window


def state(win) -> dict:
    """What the window shows: the model's state, its file, and whether it is modified."""
    return {"snapshot": win.model.snapshot(), "project": win.model.project_path, "modified": win.is_modified(),
            "demo": win.model.is_demo}


def file_state(path: Path):
    st_ = path.stat()
    return path.read_bytes(), st_.st_mtime_ns, st_.st_size


def copy_library(src: Path, dst: Path) -> Path:
    """A consistent copy of an SQLite library (the WAL included)."""
    a, b = sqlite3.connect(str(src)), sqlite3.connect(str(dst))
    try:
        a.backup(b)
    finally:
        a.close()
        b.close()
    return dst


def demo_copies(folder: Path, song_name="demo_song.wav", lib_name="demo.sqlite"):
    """The built-in demo's song and library (made by engine.demo.bundle), copied into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    song = folder / song_name
    shutil.copy(demo_paths().song_path, song)
    lib = copy_library(demo_paths().library_path, folder / lib_name)
    return song, lib


def demo_project(**fields) -> dict:
    """A valid version-2 project on the shared demo song and library (absolute paths)."""
    d = {"format": "furitsuke-project", "schema_version": 2,
         "song": {"path": str(demo_paths().song_path)}, "library": {"path": str(demo_paths().library_path)},
         "bars": [{"segment": 3, "locked": True, "origin": "user"}, {"segment": None},
                  {"segment": 20, "locked": False, "origin": "generated"}]}
    d.update(fields)
    return d


def edit_some_bars(win, bars=(1, 4, 6), seg=7):
    m = win.model
    for b in bars:
        m.set_selection(b)
        m.set_selected_candidate(seg + b)
        win.document.set_candidate()
    m.set_selection(bars[-1])
    win.document.lock(False)


# --------------------------------------------------------------------------- version 1
V1_BARS = [  # what tests/data/projects/v1_demo.furitsuke holds, as version 2 bars
    {"segment": 3, "locked": True, "origin": "user"},
    {"segment": 3, "locked": False, "origin": "generated"},
    {"segment": None, "locked": False, "origin": None},
    {"segment": 17, "locked": True, "origin": "user"},
    {"segment": 42, "locked": True, "origin": "generated"},
    {"segment": None, "locked": False, "origin": None},
    {"segment": 90, "locked": False, "origin": "user"},
    {"segment": 91, "locked": False, "origin": "user"},
]


def test_version_1_file_is_migrated_by_the_chain():
    raw = json.loads((PROJECTS / "v1_demo.furitsuke").read_text())
    assert raw["schema_version"] == 1 and "bars" not in raw  # really the old layout
    d = project_file.read_project(PROJECTS / "v1_demo.furitsuke")
    assert d["schema_version"] == project_file.SCHEMA_VERSION
    assert d["dancers"][0]["bars"] == V1_BARS
    assert d["settings"] == {"rho": 0.4, "music_weight": 1.5, "fps": 30}
    assert sorted(project_file._MIGRATIONS) == list(range(1, project_file.SCHEMA_VERSION))  # no gap in the chain


def test_version_1_project_opens_and_shows_the_right_bars(window, tmp_path):
    win = window
    folder = tmp_path / "dances"
    demo_copies(folder)
    proj = folder / "v1_demo.furitsuke"
    shutil.copy(PROJECTS / "v1_demo.furitsuke", proj)
    before = file_state(proj)
    win.document.open_project(str(proj))
    assert win.wait_idle(180)
    m = win.model
    assert win.errors == []
    assert m.ready and m.n_bars == 34
    bars = [b.to_json() for b in m.bars()]
    assert bars[: len(V1_BARS)] == V1_BARS
    assert all(b == {"segment": None, "locked": False, "origin": None} for b in bars[len(V1_BARS):])
    assert m.settings == {"rho": 0.4, "music_weight": 1.5, "fps": 30, "similarity": "moves", "focus": "quick"}
    assert Path(m.song_path) == folder / "demo_song.wav" and Path(m.library_path) == (folder / "demo.sqlite").resolve()
    # the timeline draws the locked bars (padlocks) of exactly those bars
    assert len(win.timeline.bars_item._locked) == sum(b["locked"] for b in V1_BARS)
    assert file_state(proj) == before  # opening an old file does not rewrite it
    # saving writes the current version, which reopens to the same bars
    out = folder / "v2.furitsuke"
    assert win.save_project(out)
    assert json.loads(out.read_text())["schema_version"] == project_file.SCHEMA_VERSION
    snap = m.snapshot()
    win.document.open_project(str(out))
    assert win.wait_idle(180)
    assert m.snapshot()["dancers"][0]["bars"] == snap["dancers"][0]["bars"]


# --------------------------------------------------------------------------- the corpus
def test_corpus_files_are_what_make_corpus_makes():
    on_disk = {p.name for p in CORPUS.iterdir() if p.suffix == ".furitsuke"}
    assert on_disk == set(make_corpus.CASES)
    for name, (data, _) in make_corpus.CASES.items():
        assert (CORPUS / name).read_bytes() == data, f"{name}: run tests/data/bad/project/make_corpus.py"


def _bad_file(tmp_path, name) -> Path:
    p = tmp_path / name
    p.write_bytes(ALL_BAD[name][0])
    os.utime(p, ns=(1_500_000_000_000_000_000, 1_500_000_000_000_000_000))  # an mtime a rewrite would change
    return p


@pytest.mark.parametrize("name", sorted(ALL_BAD))
def test_bad_project_is_refused_with_a_clear_message(tmp_path, name):
    p = _bad_file(tmp_path, name)
    before = file_state(p)
    with pytest.raises(InputError) as err:
        project_file.read_project(p)
    msg = str(err.value)
    assert msg.startswith(f"{p}: ") and ALL_BAD[name][1] in msg, msg
    assert "\n" not in msg and len(msg) < len(str(p)) + 200 and "Traceback" not in msg
    assert file_state(p) == before
    assert sorted(x.name for x in tmp_path.iterdir()) == [name]  # nothing written beside it


def test_every_bad_project_through_the_window_changes_nothing(demo_window, tmp_path):
    """Each corpus file, opened in a window showing edited work: one line naming the
    file and the problem; the work, its autosave and the file stay as they were."""
    win = demo_window
    edit_some_bars(win)
    shown = state(win)
    recovery = app_settings.recovery_path().read_bytes()
    for name, (_, fragment) in sorted(make_corpus.CASES.items()):
        p = _bad_file(tmp_path, name)
        before = file_state(p)
        win.errors.clear()
        win.document.open_project(str(p))
        assert win.wait_idle(60)
        assert len(win.errors) == 1 and win.errors[0].startswith(str(p)) and fragment in win.errors[0], (name, win.errors)
        assert state(win) == shown, name
        assert file_state(p) == before, name
        assert app_settings.recovery_path().read_bytes() == recovery, name  # the open work's autosave is kept
        assert str(p.resolve()) not in app_settings.recent_projects()


def test_a_folder_named_like_a_project_is_refused(demo_window, tmp_path):
    win = demo_window
    shown = state(win)
    folder = tmp_path / "looks_like.furitsuke"
    folder.mkdir()
    win.document.open_project(str(folder))
    assert win.errors[-1] == f"{folder}: is a folder, not a project file" and state(win) == shown


def test_newer_project_is_refused_through_the_window(demo_window, tmp_path):
    win = demo_window
    shown = state(win)
    p = tmp_path / "future.furitsuke"
    p.write_text(json.dumps(demo_project(schema_version=project_file.SCHEMA_VERSION + 1)))
    before = file_state(p)
    win.document.open_project(str(p))
    assert win.wait_idle(60)
    assert win.errors[-1].startswith(str(p)) and "newer Furitsuke" in win.errors[-1] and "update" in win.errors[-1]
    assert state(win) == shown and file_state(p) == before


def test_moves_the_library_does_not_have_are_refused(demo_window, tmp_path):
    win = demo_window
    shown, library = state(win), win.model.library
    p = tmp_path / "other_library.furitsuke"
    p.write_text(json.dumps(demo_project(bars=[{"segment": 3}, {"segment": 99999, "locked": True}])))
    before = file_state(p)
    win.document.open_project(str(p))
    assert win.wait_idle(60)
    msg = win.errors[-1]
    assert msg.startswith(str(p)) and "bar 2 uses move 99999" in msg and str(demo_paths().library_path) in msg
    assert state(win) == shown and win.model.library is library and file_state(p) == before
    # the same for an id only a bar's search or the dance refers to
    p.write_text(json.dumps(demo_project(dance={"generated": True, "assignments": [5] * 33 + [77777]})))
    win.document.open_project(str(p))
    assert win.wait_idle(60)
    assert "the dance uses move 77777" in win.errors[-1] and state(win) == shown


def test_moves_the_library_does_not_have_can_be_opened_with_their_bars_emptied(demo_window, tmp_path):
    """A take cut again by Fix tempo… after the project was saved (or a rebuilt
    library): the creator may open the project anyway; the bars on vanished
    moves are emptied, the rest is kept, and the file is untouched until saved."""
    win = demo_window
    asked = []
    win.prompter.answer_hook = lambda key, text, answers: asked.append((key, text)) or "open"
    p = tmp_path / "recut.furitsuke"
    p.write_text(json.dumps(demo_project(bars=[{"segment": 3, "locked": True}, {"segment": 99999, "locked": True}],
                                         dance={"generated": True, "assignments": [5] * 33 + [77777]})))
    before = file_state(p)
    win.document.open_project(str(p))
    assert win.wait_idle(60)
    assert [k for k, _ in asked] == ["unknown_moves"] and "99999" in asked[0][1] and "(1)" in asked[0][1]
    bars = win.model.bars()
    assert (bars[0].segment, bars[0].locked) == (3, True)
    assert (bars[1].segment, bars[1].locked) == (None, False)
    assert win.model.project_path == str(p) and win.is_modified() and file_state(p) == before


def test_a_grid_the_song_cannot_take_is_refused(demo_window, tmp_path):
    win = demo_window
    shown = state(win)
    p = tmp_path / "late_downbeat.furitsuke"
    p.write_text(json.dumps(demo_project(grid={"bpm": None, "first_downbeat": 5000.0})))
    win.document.open_project(str(p))
    assert win.wait_idle(120)
    assert "first downbeat 5000.0 s is outside the song" in win.errors[-1]
    assert state(win) == shown


def test_repairs_are_documented_not_refused():
    """An empty bar marked locked is unlocked (nothing to lock); a byte-order mark is accepted."""
    d = project_file.parse_document(demo_project(bars=[{"segment": None, "locked": True, "origin": "user"}]))
    assert d["dancers"][0]["bars"] == [{"segment": None, "locked": False, "origin": None}]
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "bom.furitsuke"
        p.write_bytes(b"\xef\xbb\xbf" + json.dumps(demo_project()).encode())
        assert project_file.read_project(p)["dancers"][0]["bars"][0]["segment"] == 3


# --------------------------------------------------------------------------- the autosave offer
@pytest.fixture
def damaged_with_autosave(demo_window, tmp_path):
    """A saved project, edited after the save (so an autosave exists), whose file
    then got cut short; the window meanwhile shows the plain demo."""
    win = demo_window
    proj = tmp_path / "work.furitsuke"
    assert win.save_project(proj)
    edit_some_bars(win)
    edited = win.model.snapshot()
    autosave = app_settings.recovery_path().read_bytes()
    assert json.loads(autosave)["project_path"] == str(proj.resolve())
    win.document.load_demo()  # the window moves on (this clears the recovery file; put it back)
    assert win.wait_idle(120)
    app_settings.recovery_path().write_bytes(autosave)
    data = proj.read_bytes()
    proj.write_bytes(data[: len(data) // 3])
    return win, proj, edited, autosave


@pytest.mark.parametrize("answer", ["yes", "no"])
def test_damaged_project_offers_the_last_autosave(damaged_with_autosave, answer):
    win, proj, edited, autosave = damaged_with_autosave
    shown = state(win)
    before = file_state(proj)
    asked = []
    win.prompter.answer_hook = lambda key, text, answers: asked.append((key, text, answers)) or answer
    win.document.open_project(str(proj))
    assert win.wait_idle(180)
    assert win.errors[0].startswith(str(proj)) and "cut short" in win.errors[0]
    assert [(k, a) for k, _, a in asked] == [("autosave", ["yes", "no"])]
    assert proj.name in asked[0][1] and "\n" not in asked[0][1]
    assert file_state(proj) == before  # refused without touching the file, either way
    if answer == "yes":
        assert win.model.snapshot()["dancers"][0]["bars"] == edited["dancers"][0]["bars"]
        assert win.model.project_path == str(proj.resolve()) and win.is_modified()
        assert len(win.errors) == 1
    else:
        assert state(win) == shown
        assert app_settings.recovery_path().read_bytes() == autosave  # still there for later


def test_a_project_damaged_after_a_clean_save_offers_its_last_save(demo_window, tmp_path):
    """No unsaved edits, so no recovery file: the copy kept at save time is offered."""
    win = demo_window
    proj = tmp_path / "saved.furitsuke"
    edit_some_bars(win)
    assert win.save_project(proj)
    saved = win.model.snapshot()
    assert not app_settings.recovery_path().exists()
    assert app_settings.saved_copy_path(proj).is_file()
    win.document.load_demo()
    assert win.wait_idle(120)
    data = proj.read_bytes()
    proj.write_bytes(data[: len(data) // 2])  # a sync tool or a bad disk cut it short
    before = file_state(proj)
    asked = []
    win.prompter.answer_hook = lambda key, text, answers: asked.append(key) or "yes"
    win.document.open_project(str(proj))
    assert win.wait_idle(180)
    assert asked == ["autosave"]
    assert file_state(proj) == before  # still untouched until the user saves
    assert win.model.snapshot()["dancers"][0]["bars"] == saved["dancers"][0]["bars"] and win.is_modified()
    assert win.save_project(proj)  # saving puts the good project back in its place
    assert json.loads(proj.read_text(encoding="utf-8"))["dancers"][0]["bars"] == json.loads(data)["dancers"][0]["bars"]


def test_only_the_newest_saved_copies_are_kept(demo_window, tmp_path, monkeypatch):
    win = demo_window
    monkeypatch.setattr(recovery, "SAVED_COPIES", 3)
    paths = [tmp_path / f"p{i}.furitsuke" for i in range(5)]
    for i, p in enumerate(paths):
        assert win.save_project(p)
        os.utime(app_settings.saved_copy_path(p), (1000 + i, 1000 + i))
    kept = [p for p in paths if app_settings.saved_copy_path(p).exists()]
    assert kept == paths[-3:]


def test_autosave_offer_with_a_nonsense_time(damaged_with_autosave):
    win, proj, edited, autosave = damaged_with_autosave
    doc = json.loads(autosave)
    doc["time"] = 1e300  # localtime() overflows
    app_settings.recovery_path().write_text(json.dumps(doc))
    asked = []
    win.prompter.answer_hook = lambda key, text, answers: asked.append(text) or "yes"
    win.document.open_project(str(proj))
    assert win.wait_idle(180)
    assert len(asked) == 1 and "last autosave (?)" in asked[0]
    assert win.model.snapshot()["dancers"][0]["bars"] == edited["dancers"][0]["bars"]


def test_no_autosave_offer_for_another_projects_autosave(damaged_with_autosave, tmp_path):
    win, proj, edited, autosave = damaged_with_autosave
    other = tmp_path / "other.furitsuke"
    other.write_bytes(b"")
    asked = []
    win.prompter.answer_hook = lambda key, text, answers: asked.append(key) or "yes"
    win.document.open_project(str(other))
    assert asked == [] and "empty" in win.errors[-1]


def test_a_damaged_recovery_file_is_set_aside_not_offered_again(home):
    bad_project = {"format": "furitsuke-recovery", "project_path": None,
                   "project": {"format": "furitsuke-project", "schema_version": 2, "bars": "abc"}}
    for data in (b"", b"[1, 2]", b"{\"format\": \"furitsuke-recovery\", \"project\": {}, \"project_path\": 5}",
                 b"[" * 5000, bytes(range(256)), json.dumps(bad_project).encode()):
        rec = app_settings.recovery_path()
        for old in rec.parent.glob(rec.name + ".unusable-*"):
            old.unlink()
        rec.write_bytes(data)
        assert RecoveryStore().pending() is None
        assert not rec.exists()  # so the next start does not offer it again
        kept = list(rec.parent.glob(rec.name + ".unusable-*"))
        assert len(kept) == 1 and kept[0].read_bytes() == data  # kept whole, for a bug report
        rec.write_bytes(data)
        assert RecoveryStore().autosave_for("/x/y.furitsuke") is None


# --------------------------------------------------------------------------- moved song / library
@pytest.fixture
def moved_project(demo_window, tmp_path):
    """A project saved beside its song and library, then the three moved apart."""
    win = demo_window
    a = tmp_path / "a"
    song, lib = demo_copies(a, "my_song.wav", "my_moves.sqlite")
    from engine.library.store import Library

    library = Library.open(lib)
    win.model.set_library(library, lib)
    win.document.open_song(str(song))
    assert win.wait_idle(120)
    edit_some_bars(win)
    proj = a / "dance.furitsuke"
    assert win.save_project(proj)
    saved_bars = win.model.snapshot()["dancers"][0]["bars"]
    win.document.load_demo()
    assert win.wait_idle(120)
    library.close()
    b = tmp_path / "b"
    b.mkdir()
    new_song, new_lib = b / "my_song.wav", b / "my_moves.sqlite"
    shutil.move(song, new_song)
    shutil.move(lib, new_lib)
    for extra in a.glob("my_moves.sqlite-*"):
        extra.unlink()
    return win, proj, saved_bars, new_song, new_lib


def test_a_moved_song_and_library_are_asked_for_and_saved(moved_project, tmp_path):
    win, proj, saved_bars, new_song, new_lib = moved_project
    before = file_state(proj)
    asked = []

    def locate(kind, missing):
        asked.append((kind, Path(missing).name))
        return str(new_song if kind == "song" else new_lib)

    win.prompter.locate_hook = locate
    win.document.open_project(str(proj))
    assert win.wait_idle(180)
    assert asked == [("library", "my_moves.sqlite"), ("song", "my_song.wav")]
    m = win.model
    assert win.errors == [] and m.snapshot()["dancers"][0]["bars"] == saved_bars
    assert Path(m.song_path) == new_song and Path(m.library_path) == new_lib.resolve()
    assert win.is_modified() and win.isWindowModified()  # the new places are not saved yet
    assert file_state(proj) == before
    assert win.document.save()
    d = json.loads(proj.read_text())
    assert (proj.parent / d["song"]["path"]).resolve() == new_song.resolve()
    assert (proj.parent / d["library"]["path"]).resolve() == new_lib.resolve()
    win.prompter.locate_hook = lambda kind, missing: pytest.fail("asked again after saving the new places")
    win.document.open_project(str(proj))
    assert win.wait_idle(180) and m.snapshot()["dancers"][0]["bars"] == saved_bars and not win.is_modified()


@pytest.mark.parametrize("cancel_at", ["library", "song"])
def test_cancel_when_asked_for_a_moved_file_changes_nothing(moved_project, cancel_at):
    win, proj, saved_bars, new_song, new_lib = moved_project
    shown, before = state(win), file_state(proj)
    win.prompter.locate_hook = lambda kind, missing: None if kind == cancel_at else str(new_lib)
    win.document.open_project(str(proj))
    assert win.wait_idle(60)
    assert win.errors[-1].endswith("was not found") and f"my_{'moves' if cancel_at == 'library' else 'song'}" in win.errors[-1]
    assert state(win) == shown and file_state(proj) == before


def test_the_locate_dialog_names_the_file(moved_project, monkeypatch):
    """Interactively it is a file dialog titled "Locate <name>…"."""
    win, proj, saved_bars, new_song, new_lib = moved_project
    from app.views import prompter as mw

    titles = []

    def fake_dialog(parent, title, folder, filt):
        titles.append(title)
        return (str(new_lib), "") if "sqlite" in title else ("", "")

    monkeypatch.setattr(mw.QFileDialog, "getOpenFileName", staticmethod(fake_dialog))
    monkeypatch.setattr(mw.QMessageBox, "warning", staticmethod(lambda *a, **k: None))
    win.prompter.interactive = True
    try:
        win.document.open_project(str(proj))
    finally:
        win.prompter.interactive = False
    assert titles == ["Locate my_moves.sqlite…", "Locate my_song.wav…"]
    assert "my_song.wav: the project's song was not found" in win.errors[-1]


def test_locate_env_hook(moved_project, monkeypatch):
    win, proj, saved_bars, new_song, new_lib = moved_project
    monkeypatch.setenv("FURITSUKE_LOCATE_LIBRARY", str(new_lib))
    monkeypatch.setenv("FURITSUKE_LOCATE_SONG", str(new_song))
    win.document.open_project(str(proj))
    assert win.wait_idle(180) and win.errors == [] and win.model.snapshot()["dancers"][0]["bars"] == saved_bars


# --------------------------------------------------------------------------- writing
def test_projects_are_written_through_the_engine_s_atomic_replace(demo_window, tmp_path, monkeypatch):
    from engine import atomic

    win = demo_window
    made = []

    @contextlib.contextmanager
    def recording(path, **kw):
        with atomic.replacing(path, **kw) as tmp:
            made.append(str(path))
            yield tmp

    monkeypatch.setattr(project_file, "replacing", recording)
    p = tmp_path / "p.furitsuke"
    assert win.save_project(p)
    assert made == [str(p.resolve()), str(app_settings.saved_copy_path(p))]  # the project, then its spare copy


def test_a_write_that_fails_half_way_keeps_the_old_file(demo_window, tmp_path, monkeypatch):
    win = demo_window
    folder = tmp_path / "projects"
    folder.mkdir()
    p = folder / "p.furitsuke"
    assert win.save_project(p)
    before = file_state(p)
    edit_some_bars(win)

    def disk_full(path, data):
        Path(path).write_bytes(data[: len(data) // 2])
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(project_file, "_write_all", disk_full)
    assert not win.save_project(p)
    assert win.errors[-1].startswith(str(p.resolve())) and "cannot write" in win.errors[-1]
    assert file_state(p) == before and win.is_modified()
    assert sorted(x.name for x in folder.iterdir()) == ["p.furitsuke"]  # no temporary left


# --------------------------------------------------------------------------- no pickle, eval, yaml.load
ALLOWED_EXEC = {("app/main.py", "_run_test_script.go")}  # the FURITSUKE_TEST_SCRIPT hook, for tests only


def _unsafe_calls(path: Path, rel: str) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    found = []

    def visit(node, func):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            func = node.name if func is None else f"{func}.{node.name}"
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names] + ([node.module] if isinstance(node, ast.ImportFrom) and node.module else [])
            for n in names:
                if n.split(".")[0] in ("pickle", "cPickle", "_pickle", "dill", "shelve", "marshal", "joblib", "cloudpickle"):
                    found.append(f"{rel}:{node.lineno} imports {n}")
        if isinstance(node, ast.Call):
            f = node.func
            name = f.id if isinstance(f, ast.Name) else None
            if name in ("eval", "exec", "compile", "__import__") and (rel, func) not in ALLOWED_EXEC:
                found.append(f"{rel}:{node.lineno} calls {name}()")
            if isinstance(f, ast.Attribute):
                owner = f.value.id if isinstance(f.value, ast.Name) else ""
                if owner == "yaml" and f.attr in ("load", "load_all", "unsafe_load", "full_load"):
                    found.append(f"{rel}:{node.lineno} calls yaml.{f.attr}()")
                if owner in ("np", "numpy") and f.attr == "load":
                    safe = any(k.arg == "allow_pickle" and isinstance(k.value, ast.Constant) and k.value.value is False
                               for k in node.keywords)
                    if not safe:
                        found.append(f"{rel}:{node.lineno} calls np.load() without allow_pickle=False")
                if f.attr in ("read_pickle", "loads") and owner in ("pd", "pandas", "pickle", "marshal"):
                    found.append(f"{rel}:{node.lineno} calls {owner}.{f.attr}()")
        for child in ast.iter_child_nodes(node):
            visit(child, func)

    visit(tree, None)
    return found


def test_no_pickle_eval_or_yaml_load_in_engine_or_app():
    files = sorted(p for d in ("engine", "app") for p in (REPO / d).rglob("*.py"))
    assert len(files) > 20
    found = [f for p in files for f in _unsafe_calls(p, p.relative_to(REPO).as_posix())]
    assert found == []
    # the one exec is where it should be, and only runs when the test variable is set
    main = (REPO / "app" / "main.py").read_text()
    assert main.count("exec(compile(") == 1 and 'os.environ.get("FURITSUKE_TEST_SCRIPT")' in main


def test_the_scan_finds_what_it_looks_for(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import pickle\nimport numpy as np\nimport yaml\n"
                   "def f(p):\n    eval(p)\n    exec(p)\n    np.load(p)\n    np.load(p, allow_pickle=True)\n"
                   "    yaml.load(p)\n    np.load(p, allow_pickle=False)\n")
    found = _unsafe_calls(bad, "bad.py")
    assert [f.split(" ", 1)[1] for f in found] == [
        "imports pickle", "calls eval()", "calls exec()", "calls np.load() without allow_pickle=False",
        "calls np.load() without allow_pickle=False", "calls yaml.load()"]


# --------------------------------------------------------------------------- fuzzing
JSON = st.recursive(
    st.none() | st.booleans() | st.integers(min_value=-(2 ** 70), max_value=2 ** 70)
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=12),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=8), children, max_size=4),
    max_leaves=30,
)
KEYS = ["format", "schema_version", "song", "library", "grid", "settings", "bars", "sessions", "dance", "demo",
        "dancers", "group", "name", "colour", "modes", "formations", "contacts", "spots", "first", "last", "mode",
        "leader", "mirrored", "canon_counts", "bar", "travel_counts", "hold_on_spot", "stage_channel",
        "assignments", "locked", "origins", "path", "abs_path", "sha256", "segment", "origin", "bpm",
        "first_downbeat", "rho", "music_weight", "fps", "generated", "session", "page", "marks", "history"]
# documents that look like projects, so the fuzzer gets past the first checks
PROJECTISH = st.fixed_dictionaries(
    {"format": st.just("furitsuke-project"), "schema_version": st.sampled_from([1, 2, 3, 4]) | JSON},
    optional={k: JSON for k in KEYS if k not in ("format", "schema_version")},
)


def _saved_project() -> dict:
    """A project the editor saved (bars, a search session, a dance), as a document."""
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "saved.furitsuke"
        p.write_text(json.dumps(json.loads((PROJECTS / "v1_demo.furitsuke").read_text())))
        d = project_file.read_project(p)
    one = d["dancers"][0]
    one["sessions"] = {"1": {"session": {"format": "furitsuke-search-session", "schema_version": 1,
                                         "bar_intensity_norm": 0.5, "rho": 0.5, "page_size": 6, "k": 1, "tau": 0.95,
                                         "shown": [1, 2, 3, 4, 5, 6, 7], "good": [2], "page": [7], "pages": [[1], [7]],
                                         "exclude": [], "history": [{"good": [2], "unmark": [], "page": [7]}]},
                             "page": [7], "marks": []}}
    one["dance"] = {"generated": True, "fps": 30.0, "assignments": list(range(1, 35)), "total_cost": 12.5}
    d["song"] = {"path": str(demo_paths().song_path), "abs_path": None, "sha256": None}
    d["library"] = {"path": str(demo_paths().library_path), "abs_path": None}
    return d


def _paths(d, prefix=()):
    yield prefix
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from _paths(v, prefix + (i,))


def _similar(value):
    """Values of the same kind as ``value`` (the mutations that get furthest)."""
    if isinstance(value, bool):
        return st.booleans() | st.none() | st.integers(0, 1)
    if isinstance(value, int):
        return (st.integers(-3, 400) | st.integers(min_value=-(2 ** 64), max_value=2 ** 64)
                | st.floats(allow_nan=True, allow_infinity=True))
    if isinstance(value, float):
        return st.floats(allow_nan=True, allow_infinity=True) | st.integers(-10, 1000)
    if isinstance(value, str):
        return (st.text(max_size=12) | st.sampled_from(["", "user", "generated", "furitsuke-search-session", "/",
                                                         "../x.wav", "nul\x00l"]) | st.just(value + "x"))
    return JSON


@st.composite
def mutated_project(draw):
    """A saved project with a few parts changed to values of the same kind or to
    random JSON, deleted, wrapped in a list, or the text cut short."""
    d = copy.deepcopy(_SAVED)
    for _ in range(draw(st.integers(1, 3))):
        # deepest first: hypothesis favours the first choices, and the top-level
        # format and version are the corpus's job
        paths = [p for p in _paths(d) if p and p not in (("format",), ("schema_version",))][::-1]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = d
        for k in path[:-1]:
            parent = parent[k]
        old = parent[path[-1]]
        action = draw(st.sampled_from(["similar"] * 5 + ["json", "delete", "wrap"]))
        if action == "delete":
            del parent[path[-1]]
        elif action == "wrap":
            parent[path[-1]] = [old]
        else:
            parent[path[-1]] = draw(_similar(old) if action == "similar" else JSON)
    text = json.dumps(d)
    if draw(st.integers(0, 9)) == 0:
        text = text[: draw(st.integers(0, len(text)))]
    return text


_SAVED = None


def _write(folder: Path, text_or_bytes) -> Path:
    p = folder / "fuzz.furitsuke"
    p.write_bytes(text_or_bytes if isinstance(text_or_bytes, bytes) else text_or_bytes.encode("utf-8", "surrogatepass"))
    return p


def _read_only_input_error(p: Path):
    before = file_state(p)
    try:
        d = project_file.read_project(p)
    except InputError as err:
        assert str(err).startswith(f"{p}: ") and "\n" not in str(err)
        d = None
    assert file_state(p) == before
    if d is not None:  # what passed is exactly the shape the model reads
        assert project_file.validate(d) == d
        json.dumps(d, allow_nan=False)


@given(st.one_of(JSON, PROJECTISH))
def test_fuzz_read_project_random_json(doc):
    with tempfile.TemporaryDirectory() as tmp:
        _read_only_input_error(_write(Path(tmp), json.dumps(doc)))


@given(st.binary(max_size=200) | st.text(max_size=100))
def test_fuzz_read_project_random_bytes(data):
    with tempfile.TemporaryDirectory() as tmp:
        _read_only_input_error(_write(Path(tmp), data))


@pytest.fixture(scope="module")
def saved_project_doc():
    global _SAVED
    _SAVED = _saved_project()
    return _SAVED


@given(text=mutated_project())
def test_fuzz_read_project_mutated_saved_project(saved_project_doc, text):
    with tempfile.TemporaryDirectory() as tmp:
        _read_only_input_error(_write(Path(tmp), text))


@settings(max_examples=30, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(text=st.integers(0, 9).flatmap(lambda i: mutated_project() if i < 8 else
                                       (JSON.map(json.dumps) if i == 8 else PROJECTISH.map(json.dumps))))
def test_fuzz_the_windows_open_path_never_raises(saved_project_doc, demo_window, text):
    """Whatever the file holds, opening it either works or says why in one line;
    nothing escapes (pytest-qt fails the test on an exception in a Qt callback)."""
    win = demo_window
    with tempfile.TemporaryDirectory() as tmp:
        p = _write(Path(tmp), text)
        before = file_state(p)
        n = len(win.errors)
        win.document.open_project(str(p))
        assert win.wait_idle(120)
        assert all("\n" not in e and "Traceback" not in e for e in win.errors[n:])
        assert file_state(p) == before
        if win.model.song is not None:
            assert win.model.n_bars == len(win.model.bars())
    win.errors.clear()


# --------------------------------------------------------------------------- unusable libraries
@pytest.fixture
def small_library(tmp_path):
    """A library of three demo moves (with its manifest), and the BVH files it was made from."""
    from engine.library.store import Library

    moves = [str(p) for p in sorted(demo_paths().moves_dir.glob("*.bvh"))[:3]]
    folder = tmp_path / "lib"
    folder.mkdir()
    path = folder / "moves.sqlite"
    with Library.open(path) as lib:
        lib.import_paths(moves)
        ids = [int(i) for i in lib.ids]
    return path, moves, ids


def _break_library(path: Path, reason: str):
    if reason == "corrupt":
        data = bytearray(path.read_bytes())
        data[:4096] = bytes(4096)  # the header page gone
        path.write_bytes(bytes(data))
    elif reason == "newer":
        db = sqlite3.connect(str(path))
        db.execute("UPDATE meta SET value = '99' WHERE key = 'schema_version'")
        db.commit()
        db.close()


def _project_on(tmp_path, library: Path, ids) -> Path:
    p = tmp_path / "on_library.furitsuke"
    p.write_text(json.dumps(demo_project(library={"path": str(library)},
                                         bars=[{"segment": ids[0], "locked": True}, {"segment": None},
                                               {"segment": ids[-1], "locked": False, "origin": "generated"}])))
    return p


def _answer(win, *answers):
    """Answer the library question with ``answers`` in turn; returns what was asked."""
    asked = []
    queue = list(answers)

    def hook(key, text, choices):
        asked.append((key, text, choices))
        return queue.pop(0)

    win.prompter.answer_hook = hook
    return asked


@pytest.mark.parametrize("reason", ["corrupt", "newer"])
def test_an_unusable_library_is_rebuilt_from_its_sources_then_the_project_opens(demo_window, small_library,
                                                                                 tmp_path, reason):
    win = demo_window
    lib_path, moves, ids = small_library
    _break_library(lib_path, reason)
    proj = _project_on(tmp_path, lib_path, ids)
    asked = _answer(win, "rebuild")
    win.document.open_project(str(proj))
    assert win.wait_idle(300)
    assert [(k, c) for k, _, c in asked] == [("library", ["rebuild", "cancel"])]
    key, title, text, choices = win.prompter.last_question
    assert text.startswith(str(lib_path)) and ("damaged" in text or "not a Furitsuke library" in text
                                               if reason == "corrupt" else "newer Furitsuke" in text)
    assert dict(choices)["rebuild"] == "Rebuild from 3 source files"
    assert win.errors == [], win.errors
    m = win.model
    assert m.project_path == str(proj.resolve()) and Path(m.library_path) == lib_path.resolve()
    assert [b.segment for b in m.bars()[:3]] == [ids[0], None, ids[-1]]  # the ids survive the rebuild
    assert len(m.library) == len(ids)
    aside = [p.name for p in lib_path.parent.iterdir() if ".broken-" in p.name or ".newer-" in p.name]
    assert aside and aside[0].startswith(f"moves.sqlite.{'broken' if reason == 'corrupt' else 'newer'}-")


@pytest.mark.parametrize("reason", ["corrupt", "newer"])
def test_cancel_on_an_unusable_library_changes_nothing(demo_window, small_library, tmp_path, reason):
    win = demo_window
    lib_path, moves, ids = small_library
    _break_library(lib_path, reason)
    proj = _project_on(tmp_path, lib_path, ids)
    shown, lib_before, proj_before = state(win), lib_path.read_bytes(), file_state(proj)
    listing = sorted(p.name for p in lib_path.parent.iterdir())
    asked = _answer(win, "cancel")
    win.document.open_project(str(proj))
    assert win.wait_idle(60)
    assert len(asked) == 1 and win.errors[-1].startswith(str(lib_path))
    assert state(win) == shown and file_state(proj) == proj_before
    assert lib_path.read_bytes() == lib_before and sorted(p.name for p in lib_path.parent.iterdir()) == listing


_HOLD = """
import sqlite3, sys
db = sqlite3.connect(sys.argv[1], isolation_level=None)
db.execute("PRAGMA locking_mode = EXCLUSIVE")
db.execute("BEGIN EXCLUSIVE")
print("locked", flush=True)
sys.stdin.read()
"""


@pytest.mark.parametrize("answer", ["retry", "cancel"])
def test_a_library_locked_by_another_program_offers_retry(demo_window, small_library, tmp_path, monkeypatch, answer):
    import subprocess

    from engine.library import store as L

    monkeypatch.setattr(L, "OPEN_TIMEOUT", 0.2)
    win = demo_window
    lib_path, moves, ids = small_library
    proj = _project_on(tmp_path, lib_path, ids)
    shown = state(win)
    holder = subprocess.Popen([sys.executable, "-c", _HOLD, str(lib_path)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        asked = []

        def hook(key, text, choices):
            asked.append((key, choices))
            if answer == "retry" and len(asked) == 2:  # the first Retry found it still locked
                holder.stdin.close()  # the other program lets go
                holder.wait(30)
            return answer

        win.prompter.answer_hook = hook
        win.document.open_project(str(proj))
        assert win.wait_idle(120)
    finally:
        if holder.poll() is None:
            holder.stdin.close()
            holder.wait(30)
    assert asked[0] == ("library", ["retry", "cancel"])  # no rebuild of a library that is only busy
    assert "in use by another program" in win.prompter.last_question[2]
    if answer == "retry":
        assert asked == [("library", ["retry", "cancel"])] * 2 and win.errors == []
        assert win.model.project_path == str(proj.resolve()) and len(win.model.library) == len(ids)
    else:
        assert len(asked) == 1 and state(win) == shown and "in use by another program" in win.errors[-1]


def test_importing_into_an_unusable_own_library_rebuilds_it_first(demo_window, small_library, monkeypatch):
    """The user's own library (where BVH imports go) is damaged: rebuild, then the import goes on."""
    win = demo_window
    lib_path, moves, ids = small_library
    own = app_settings.default_library_path()
    copy_library(lib_path, own)
    shutil.copy(str(lib_path) + ".sources.json", str(own) + ".sources.json")
    _break_library(own, "corrupt")
    monkeypatch.setenv("FURITSUKE_ANSWER_LIBRARY", "rebuild")  # the environment hook
    extra = sorted(demo_paths().moves_dir.glob("*.bvh"))[5]
    win.document.import_bvh([str(extra)])
    assert win.wait_idle(300)
    assert win.errors == [], win.errors
    m = win.model
    assert Path(m.library_path) == own.resolve() and not m.is_demo
    assert sorted(Path(t.path).name for t in m.library.takes) == sorted([Path(p).name for p in moves] + [extra.name])
    assert set(ids) <= {int(i) for i in m.library.ids}


def test_cancelling_the_own_library_rebuild_imports_nothing_into_the_demo(demo_window, small_library, monkeypatch):
    win = demo_window
    lib_path, moves, ids = small_library
    own = app_settings.default_library_path()
    own.write_bytes(b"not a library at all" * 100)
    shutil.copy(str(lib_path) + ".sources.json", str(own) + ".sources.json")
    demo_lib, shown = win.model.library, state(win)
    n = len(demo_lib)
    monkeypatch.setenv("FURITSUKE_ANSWER_LIBRARY", "cancel")
    win.document.import_bvh([str(sorted(demo_paths().moves_dir.glob("*.bvh"))[5])])
    assert win.wait_idle(60)
    assert win.model.library is demo_lib and len(demo_lib) == n and state(win) == shown
    assert win.errors[-1].startswith(str(own))
