"""The document controller on its own: no ``MainWindow``, no widget.

The controller owns the model, the undo stack, the jobs and the recovery file
(app/document.py), and every way a document arrives goes through it
(app/arrivals.py): so a script or a test can open a song and a library, edit,
undo, save and open again with nothing but a ``DocumentController``. The
candidates' previews (app/models/previews.py) are checked here too, through
the model's public ``previews``.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from test_app_support import demo_paths, home  # noqa: F401  (sets QT_QPA_PLATFORM)

from app.document import DocumentController
from app.prompter import Prompter  # noqa: E402
from app.models.project import EMPTY, BarState  # noqa: E402
from app.wording import move_label  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _a_few_moves(tmp_path, n=3) -> Path:
    """Some of the demo's own moves, copied (importing all of them takes a while)."""
    folder = tmp_path / "moves"
    folder.mkdir()
    for src in sorted(demo_paths().moves_dir.glob("*.bvh"))[:n]:
        (folder / src.name).write_bytes(src.read_bytes())
    return folder


@pytest.fixture
def doc(qapp, home):  # noqa: F811
    from PySide6.QtWidgets import QApplication

    widgets = set(QApplication.allWidgets())
    d = DocumentController(Prompter())
    yield d
    d.jobs.cancel_all()
    d.wait_idle(60)
    d.close()
    # the controller made no widget (earlier tests' widgets may be deleted meanwhile: only new ones count)
    assert set(QApplication.allWidgets()) - widgets == set()


def test_the_controller_opens_edits_and_undoes_without_a_window(doc, tmp_path):
    m, stack, errors = doc.model, doc.undo_stack, doc.prompter.errors
    loaded = []
    doc.projectLoaded.connect(lambda: loaded.append(True))
    doc.open_song(str(demo_paths().song_path))
    assert doc.wait_idle(300) and errors == [], errors
    doc.import_bvh([str(_a_few_moves(tmp_path))])
    assert doc.wait_idle(300) and errors == [], errors
    assert loaded == [True] and m.ready and m.n_bars > 4
    assert Path(m.song_path) == demo_paths().song_path.resolve()
    assert not doc.is_modified() and stack.count() == 0
    before = m.snapshot()

    seg = int(m.library.ids[1])
    m.set_selection(0, 1)
    m.set_selected_candidate(seg)
    doc.set_candidate()  # one undo step for the two bars (a macro)
    set_on = BarState(segment=seg, locked=True, origin="user")
    assert [m.bar(0), m.bar(1), m.bar(2)] == [set_on, set_on, EMPTY]
    assert stack.count() == 1 and doc.is_modified()
    assert move_label(m.library, seg) in stack.text(0)
    after = m.snapshot()

    doc.generate()
    assert doc.wait_idle(300) and errors == [], errors
    assert m.dance is not None and len(m.dance.assignments) == m.n_bars
    assert [int(m.dance.assignments[b]) for b in (0, 1)] == [seg, seg]  # the locked bars kept
    assert all(m.bar(b).segment is not None for b in range(m.n_bars))
    generated = m.snapshot()

    stack.undo()
    assert m.snapshot() == after and m.dance is None
    stack.undo()
    assert m.snapshot() == before and not doc.is_modified()
    stack.redo()
    stack.redo()
    assert m.snapshot() == generated

    # saved, emptied, and opened again: the same state, the dance rebuilt from its assignments
    path = tmp_path / "alone.furitsuke"
    assert doc.save_project(path) and not doc.is_modified()
    assert json.loads(path.read_text())["dancers"][0]["bars"][0] == set_on.to_json()
    doc.new_project()
    assert m.song is None and m.n_bars == 0
    doc.open_project(str(path))
    assert doc.wait_idle(300) and errors == [], errors
    assert m.snapshot() == generated
    assert stack.count() == 0 and not doc.is_modified() and loaded == [True] * 3


def test_an_import_that_refuses_every_file_leaves_no_library_behind(doc, tmp_path):
    """With no library yet, an import opens the user's own: when it refuses every file, that new,
    empty library is not left behind (the command line's import does the same)."""
    from app import settings as app_settings

    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "a.bvh").write_text("not a BVH")
    (bad / "b.vmd").write_bytes(b"garbage")
    reports = []
    doc.imported.connect(lambda report, paths: reports.append(report))
    assert doc.model.library is None
    doc.import_bvh([str(bad)])
    assert doc.wait_idle(120)
    (report,) = reports
    assert len(report.refused) == 2 and not report.imported
    lib_path = Path(app_settings.default_library_path())
    assert doc.model.library is None
    assert not [p.name for p in lib_path.parent.glob(lib_path.name + "*")], "an empty library was left behind"
    good = tmp_path / "good"
    good.mkdir()
    src = sorted(demo_paths().moves_dir.glob("*.bvh"))[0]
    (good / src.name).write_bytes(src.read_bytes())
    doc.import_bvh([str(good)])  # a good file afterwards: the library is made and kept
    assert doc.wait_idle(300)
    assert doc.model.library is not None and len(doc.model.library) > 0 and lib_path.exists()


def test_an_import_on_the_demo_that_refuses_every_file_keeps_the_demo(doc, tmp_path):
    """On the demo, an import goes into the user's own library and the timeline starts over: it did so
    before the import had brought anything, so an import that refused every file left the user on a new,
    empty library, with the demo's dance gone. Now the demo stays as it was and no library is left behind;
    a good import afterwards switches as before."""
    from app import settings as app_settings

    m = doc.model
    doc.load_demo()
    assert doc.wait_idle(300) and m.is_demo and m.dance is not None
    demo_library, demo_dance = m.library_path, m.dance
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "a.bvh").write_text("not a BVH")
    reports = []
    doc.imported.connect(lambda report, paths: reports.append(report))
    doc.import_bvh([str(bad)])
    assert doc.wait_idle(120)
    assert len(reports) == 1 and reports[0].refused and not reports[0].imported
    assert m.is_demo and m.library_path == demo_library and m.dance is demo_dance
    lib_path = Path(app_settings.default_library_path())
    assert not [p.name for p in lib_path.parent.glob(lib_path.name + "*")], "an empty library was left behind"
    doc.import_bvh([str(_a_few_moves(tmp_path, 1))])
    assert doc.wait_idle(300)
    assert not m.is_demo and Path(m.library_path) == lib_path and len(m.library) > 0


def test_previews_fitted_on_a_worker_are_the_ones_fitted_on_demand(doc, tmp_path):
    m = doc.model
    doc.open_song(str(demo_paths().song_path))
    doc.import_bvh([str(_a_few_moves(tmp_path, 2))])
    assert doc.wait_idle(300) and m.ready, doc.prompter.errors
    segs = [int(s) for s in list(m.library.ids)[:3]]
    owner, fit = m.previews.fit_page_job(2)
    fitted = fit(segs + segs[:1])  # a repeated id is fitted once
    assert len(fitted) == len(segs)
    m.previews.put_fitted(owner, fitted)
    for (seg, bar, *_), (motion, world) in fitted.items():
        assert m.previews.fitted_candidate(seg, bar) is motion  # kept, not fitted again
        assert m.previews.fitted_world(seg, bar) is world
    m.previews.clear()
    for (seg, bar, *_), (motion, (pos, rot)) in fitted.items():
        again = m.previews.fitted_candidate(seg, bar)
        assert again is not motion and np.array_equal(again.root_pos, motion.root_pos)
        assert np.array_equal(again.local_rot, motion.local_rot)
        pos2, rot2 = m.previews.fitted_world(seg, bar)
        assert np.array_equal(pos2, pos) and np.array_equal(rot2, rot)

    # a page fitted from a library since replaced (the same file opened again) is not kept
    from app.models.engine_jobs import open_library

    owner, fit = m.previews.fit_page_job(3)
    stale = fit(segs[:1])
    m.set_library(open_library(m.library_path), m.library_path)
    m.previews.put_fitted(owner, stale)
    (motion, _), = stale.values()
    assert m.previews.fitted_candidate(segs[0], 3) is not motion
    # ... and one fitted for the library in force is (over none fitted on demand),
    # until the frame rate changes
    m.previews.clear()
    owner, fit = m.previews.fit_page_job(3)
    fresh = fit(segs[:1])
    m.previews.put_fitted(owner, fresh)
    (motion, _), = fresh.values()
    assert m.previews.fitted_candidate(segs[0], 3) is motion
    m.set_settings({**m.settings, "fps": 60})
    assert m.previews.fitted_candidate(segs[0], 3).fps == 60


SCRIPT = r"""
import sys
from PySide6.QtGui import QGuiApplication
app = QGuiApplication([])  # no QApplication: a widget could not even be made
from app.document import DocumentController
doc = DocumentController()
doc.load_demo()
assert doc.wait_idle(300) and doc.model.ready and doc.model.dance is not None, doc.prompter.errors
m = doc.model
before = m.snapshot()
m.set_selection(3)
m.set_selected_candidate(int(m.library.ids[0]))
doc.set_candidate()
assert m.bar(3).segment == int(m.library.ids[0]) and m.snapshot() != before
doc.undo_stack.undo()
assert m.snapshot() == before
doc.close()
loaded = sorted(n for n in sys.modules if n.startswith("app.views") or n == "PySide6.QtWidgets")
print("widget modules:", loaded)
assert not loaded
"""


def test_the_controller_needs_no_widget_module(home):  # noqa: F811
    env = dict(os.environ, PYTHONPATH=str(ROOT), QT_QPA_PLATFORM="offscreen")
    r = subprocess.run([sys.executable, "-c", SCRIPT], cwd=ROOT, env=env, capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "widget modules: []" in r.stdout
