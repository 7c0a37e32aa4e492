"""The editor's import result lists every take with what was guessed for it, and an uncertain
take's Check tempo… opens the Library's Fix tempo… on it (issue 23, item 6); File ▸ Import
Motion with Its Song… cuts the takes on the song's bars (item 5)."""
from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from test_app_support import close_window, home  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtCore import Qt  # noqa: E402
from PySide6.QtWidgets import QDialogButtonBox  # noqa: E402

from app.document import DocumentController
from app.prompter import Prompter  # noqa: E402
from app.views.import_result import ImportResultDialog, needs_attention  # noqa: E402
from app.views.import_song_dialog import ImportWithSongDialog  # noqa: E402
from engine.library.store import Library  # noqa: E402
from test_library import _write_take  # noqa: E402
from test_take_listing import wandering_take  # noqa: E402


@pytest.fixture
def takes(tmp_path):
    return [_write_take(tmp_path / "steady.bvh", 120.0, seed=4), wandering_take(tmp_path / "wander.bvh")]


@pytest.fixture
def doc(qapp, home):  # noqa: F811
    d = DocumentController(Prompter())
    yield d
    d.jobs.cancel_all()
    d.wait_idle(60)
    d.close()


def _report(tmp_path, paths):
    with Library.open(tmp_path / "lib.sqlite") as lib:
        return lib.import_paths(paths)


def test_the_import_result_lists_every_take_and_check_tempo_asks_for_the_uncertain_one(qtbot, tmp_path, takes):
    report = _report(tmp_path, takes)
    assert needs_attention(report)  # a take is uncertain: the panel opens
    dlg = ImportResultDialog(report, takes, 10)
    qtbot.addWidget(dlg)
    rows = {r[0]: r for r in dlg.takes.rows()}
    assert set(rows) == {"steady.bvh", "wander.bvh"}
    assert rows["steady.bvh"][1].endswith("BPM") and rows["steady.bvh"][3] == ""
    assert rows["wander.bvh"][3] == "no clear periodicity in the movement"
    assert "uncertain" in dlg.summary.text()
    wander = next(e for e in report.takes if e["path"].endswith("wander.bvh"))
    assert list(dlg.takes.buttons) == [wander["id"]]  # only the uncertain take has Check tempo…
    assert dlg.takes.buttons[wander["id"]].text() == "Check tempo…"
    with qtbot.waitSignal(dlg.checkTempo) as sig:
        qtbot.mouseClick(dlg.takes.buttons[wander["id"]], Qt.LeftButton)
    assert sig.args == [wander["id"]]


def test_the_level_and_takes_danced_together_are_shown(qtbot, tmp_path, takes):
    report = _report(tmp_path, takes[:1])
    report.takes[0].update(steps_per_beat=0.75, danced_with=["/x/partner.bvh"])
    dlg = ImportResultDialog(report, takes[:1], 10)
    qtbot.addWidget(dlg)
    ((name, tempo, level, why, danced),) = dlg.takes.rows()
    assert level == "≈0.75 steps per beat" and danced == "partner.bvh" and why == ""
    assert not dlg.takes.buttons


def test_check_tempo_in_the_window_opens_fix_tempo_on_that_take(qtbot, home, tmp_path, takes):  # noqa: F811
    from app.views.main_window import MainWindow

    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    win.show()
    try:
        lib = Library.open(tmp_path / "own.sqlite")
        win.model.set_library(lib, lib.path)
        win.document.import_bvh([str(p) for p in takes])
        assert win.wait_idle(300)
        shown = win.import_result
        assert shown is not None and len(shown.takes.rows()) == 2
        (take_id,) = shown.takes.buttons
        assert not win.library_dock.isVisible()
        qtbot.mouseClick(shown.takes.buttons[take_id], Qt.LeftButton)
        assert win.library_dock.isVisible()
        dlg = win.library_dock.widget().dialog
        assert dlg is not None and dlg.isVisible() and "wander" in dlg.windowTitle()
        dlg.reject()
        # Another library opened since: the button says so instead of opening a take it does not have.
        other = Library.open(tmp_path / "other.sqlite")
        win.model.set_library(other, other.path)
        infos = []
        win.prompter.info = infos.append
        qtbot.mouseClick(shown.takes.buttons[take_id], Qt.LeftButton)
        assert infos == ["That take is not in the library open now"]
        other.close()
    finally:
        close_window(win)
        lib.close()


def test_an_import_with_nothing_uncertain_still_lists_its_takes(qtbot, home, tmp_path, takes):  # noqa: F811
    from app.views import import_result

    report = _report(tmp_path, takes[:1])
    assert not needs_attention(report)
    p = Prompter()
    dlg = import_result.present(report, takes[:1], 5, p, None, None)
    assert dlg is not None and len(dlg.takes.rows()) == 1 and p.errors == []
    dlg.deleteLater()


def test_the_song_dialog_gives_the_files_the_song_and_the_offset(qtbot, tmp_path):
    dlg = ImportWithSongDialog("*.bvh *.vmd")
    qtbot.addWidget(dlg)
    ok = dlg.box.button(QDialogButtonBox.Ok)
    assert not ok.isEnabled()
    dlg.set_motions([str(tmp_path / "a.bvh")])
    assert not ok.isEnabled()  # the song is what this import is for
    dlg.song.setText(str(tmp_path / "song.wav"))
    assert ok.isEnabled() and not dlg.offset.isEnabled()
    assert dlg.choice() == ([str(tmp_path / "a.bvh")], str(tmp_path / "song.wav"), None)  # found from the motion
    dlg.find.setChecked(False)
    dlg.offset.setValue(2.5)
    assert dlg.choice()[2] == 2.5


def test_importing_with_a_song_cuts_on_its_bars(doc, tmp_path):
    from engine.music.song import Song
    from test_song_take import FPS, click_song, take_on_beats
    from engine.formats.bvh import write_bvh

    song_path = click_song(tmp_path / "song.wav")
    song = Song.load(song_path)
    take = tmp_path / "dance.bvh"
    write_bvh(take, take_on_beats(song.beats, 3.217, 6.0, 20.0), scale=100.0)
    reports = []
    doc.imported.connect(lambda report, paths: reports.append(report))
    doc.import_bvh([str(take)], song=str(song_path))
    assert doc.wait_idle(300) and doc.prompter.errors == [], doc.prompter.errors
    (entry,) = reports[0].takes
    assert entry["song"] == os.path.abspath(song_path) and entry["offset"] == pytest.approx(3.217, abs=0.02)
    lib = doc.model.library
    downbeats = {round((d - entry["offset"]) * FPS) for d in song.bar_beats[:, 0]}
    assert all(min(abs(s.start_frame - d) for d in downbeats) <= 1 for s in lib.segments)
    manifest = json.loads(Path(str(lib.path) + ".sources.json").read_text())["sources"]
    assert manifest[0]["song_sha256"] == song.sha256


def test_a_bad_song_is_one_error_naming_it_and_no_library_is_left(doc, tmp_path, home):  # noqa: F811
    take = _write_take(tmp_path / "a.bvh", 120.0)
    bad = tmp_path / "song.wav"
    bad.write_text("not a song\n")
    doc.import_bvh([str(take)], song=str(bad))
    assert doc.wait_idle(300)
    assert len(doc.prompter.errors) == 1 and "song.wav" in doc.prompter.errors[0], doc.prompter.errors
    assert doc.model.library is None or len(doc.model.library) == 0


def test_the_listing_reads_in_japanese(qtbot, tmp_path, takes):
    from PySide6.QtWidgets import QApplication

    from app import i18n

    report = _report(tmp_path, takes)
    assert i18n.install(QApplication.instance(), "ja") == "ja"
    try:
        dlg = ImportResultDialog(report, takes, 10)
        qtbot.addWidget(dlg)
        assert dlg.takes.headerItem().text(1) == "テンポ"
        rows = {r[0]: r for r in dlg.takes.rows()}
        assert rows["wander.bvh"][3] == "動きにはっきりした周期がありません"
        (button,) = dlg.takes.buttons.values()
        assert button.text() == "テンポを確認…"
        assert "不確か" in dlg.summary.text()
    finally:
        i18n.install(QApplication.instance(), "en")
