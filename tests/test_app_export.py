"""File ▸ Export in the editor: one dialog for every format, a background job with the status
bar's progress, a one-line error for a target that cannot be written, the last format and
folder remembered (pytest-qt, on the built-in demo)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from test_app_support import close_window, home  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtWidgets import QDialog  # noqa: E402

from app import settings as app_settings  # noqa: E402
from app.views.export_dialog import ExportDialog  # noqa: E402
from app.views.main_window import MainWindow  # noqa: E402
from engine.formats import table  # noqa: E402
from engine.formats.vmd import read_vmd  # noqa: E402


@pytest.fixture
def window(qtbot, home):  # noqa: F811
    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    win.show()
    qtbot.waitExposed(win)
    win.document.load_demo()
    assert win.wait_idle(300)
    win.document.generate()
    assert win.wait_idle(300)
    assert win.model.dance is not None
    yield win
    close_window(win)


def _accepting(monkeypatch, fmt, path, **fields):
    """Make ExportDialog.exec pick ``fmt``, ``path`` (and option widgets' values) and press Export."""
    def exec_(dialog):
        dialog.format.setCurrentIndex(dialog.format.findData(fmt))
        dialog.path.setText(str(path))
        for name, value in fields.items():
            dialog.option(name).setCurrentIndex(dialog.option(name).findData(value))
        return QDialog.Accepted

    monkeypatch.setattr(ExportDialog, "exec", exec_)


@pytest.mark.parametrize("fmt", [f.name for f in table.writable()])
def test_file_export_writes_each_format_in_the_background(window, monkeypatch, tmp_path, fmt):
    out = tmp_path / f"dance.{fmt}"
    _accepting(monkeypatch, fmt, out)
    window.prompter.interactive = True  # the dialog is the point here; its exec is answered above
    seen = []
    window.jobs.jobProgress.connect(lambda frac, msg: seen.append(msg))
    window.act_export.trigger()
    window.prompter.interactive = False
    assert window.wait_idle(120)
    assert out.is_file() and out.stat().st_size > 1000, window.errors
    assert seen  # the status bar's progress bar was fed
    if fmt == "vmd":
        assert read_vmd(out).n_frames == window.model.dance.motion.n_frames


def test_export_remembers_the_last_format_and_folder(window, monkeypatch, tmp_path):
    folder = tmp_path / "exports"
    folder.mkdir()
    _accepting(monkeypatch, "glb", folder / "mine.glb")
    window.prompter.interactive = True
    window.act_export.trigger()
    window.prompter.interactive = False
    assert window.wait_idle(120)
    again = ExportDialog(app_settings.settings())
    assert again.fmt() == "glb"
    assert Path(again.path.text()).parent == folder.resolve()
    assert again.path.text().endswith(".glb")
    again.format.setCurrentIndex(again.format.findData("vmd"))
    assert again.path.text().endswith(".vmd")  # the extension follows the format


def test_a_target_that_cannot_be_written_is_one_clear_error(window, tmp_path):
    window.document.export_dance(str(tmp_path / "no" / "such" / "dance.vmd"), "vmd", {})
    assert window.wait_idle(120)
    assert window.errors and "cannot write: the folder does not exist" in window.errors[-1]
    assert "\n" not in window.errors[-1]


def test_export_before_generate_says_what_to_do(qtbot, home, tmp_path):  # noqa: F811
    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    try:
        win.document.export_dance(str(tmp_path / "x.vmd"), "vmd", {})
        assert win.errors and "Generate" in win.errors[-1]
        assert not (tmp_path / "x.vmd").exists()
    finally:
        close_window(win)


def test_vmd_options_show_only_for_vmd(qtbot, home):  # noqa: F811
    d = ExportDialog(app_settings.settings())
    qtbot.addWidget(d)
    d.show()
    d.format.setCurrentIndex(d.format.findData("vmd"))
    arm_angle, leg_ik, mesh = d.option("arm_angle", "vmd"), d.option("leg_ik", "vmd"), d.option("mesh", "glb")
    assert arm_angle.isVisible() and leg_ik.isVisible() and not mesh.isVisible()
    leg_ik.setCurrentIndex(leg_ik.findData("baked"))
    arm_angle.setValue(30.0)
    c = d.choice()
    assert c.fmt == "vmd" and c.options == {"arm_angle": 30.0, "leg_ik": "baked", "model": None}
    d.format.setCurrentIndex(d.format.findData("glb"))
    assert not arm_angle.isVisible() and mesh.isVisible()
    assert d.choice().options == {"mesh": True}


def test_the_dialog_lists_every_writable_format_with_its_options_and_hint(qtbot, home):  # noqa: F811
    d = ExportDialog(app_settings.settings())
    qtbot.addWidget(d)
    assert [d.format.itemData(i) for i in range(d.format.count())] == [f.name for f in table.writable()]
    for f in table.writable():
        d.format.setCurrentIndex(d.format.findData(f.name))
        assert d.path.text().endswith(f.suffix) and d.hint.text()
        assert d.choice().options == f.defaults()  # a fresh dialog offers the table's defaults


def test_the_editor_and_the_command_line_write_bvh_in_the_same_unit(window, tmp_path, capsys):
    """File ▸ Export, the smoke test's export and ``furitsuke export`` share one BVH writer: centimetres."""
    from engine.cli import main
    from engine.formats.bvh import read_bvh
    from engine.motion.skeleton import CANONICAL

    dialog_bvh, smoke_bvh, cli_bvh = tmp_path / "dialog.bvh", tmp_path / "smoke.bvh", tmp_path / "cli.bvh"
    window.document.export_dance(str(dialog_bvh), "bvh", {})
    assert window.wait_idle(120)
    assert window.document.export_bvh(smoke_bvh)
    assert main(["export", str(dialog_bvh), "--out", str(cli_bvh)]) == 0, capsys.readouterr().err
    dance = window.model.dance.motion
    editor, smoke, cli = (read_bvh(p).motion for p in (dialog_bvh, smoke_bvh, cli_bvh))
    assert dialog_bvh.read_bytes() == smoke_bvh.read_bytes()
    np.testing.assert_allclose(editor.skeleton.offsets, 100.0 * CANONICAL.offsets, atol=1e-4)
    np.testing.assert_allclose(editor.root_pos, 100.0 * dance.root_pos, atol=1e-4)
    # the command line read the editor's file and wrote it again: the same skeleton, the same unit
    np.testing.assert_allclose(cli.skeleton.offsets, editor.skeleton.offsets, atol=1e-3)
    np.testing.assert_allclose(cli.root_pos, editor.root_pos, atol=0.5)  # half a centimetre, not a factor 100


def test_drops_and_file_import_take_every_suffix_the_library_reads(window, monkeypatch, tmp_path):
    from PySide6.QtCore import QMimeData, QPointF, Qt, QUrl
    from PySide6.QtGui import QDropEvent
    from PySide6.QtWidgets import QFileDialog

    files = [tmp_path / f"take{i}{s.upper() if i % 2 else s}" for i, s in enumerate(table.motion_suffixes())]
    assert {".bvh", ".vmd"} <= set(table.motion_suffixes())
    for f in files:
        f.write_bytes(b"")
    other = tmp_path / "notes.txt"
    other.write_text("x")
    imported, opened = [], []
    monkeypatch.setattr(window.document, "import_bvh", lambda paths: imported.append(list(paths)))
    monkeypatch.setattr(window.document, "open_path", lambda p: opened.append(p))
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(p)) for p in [*files, tmp_path, other]])
    window.dropEvent(QDropEvent(QPointF(200, 200), Qt.CopyAction, mime, Qt.LeftButton, Qt.NoModifier))
    assert imported == [[str(p) for p in [*files, tmp_path]]] and opened == [str(other)]
    # File ▸ Import Motion Files…: the dialog's filter names every readable suffix
    asked = []

    def pick(parent, title, folder, file_filter):
        asked.append(file_filter)
        return [str(files[0])], file_filter

    monkeypatch.setattr(QFileDialog, "getOpenFileNames", pick)
    window.act_import_files.trigger()
    assert all(f"*{s}" in asked[0] for s in table.motion_suffixes())
    assert imported[-1] == [str(files[0])]


def test_a_vmd_opened_is_imported_and_an_unknown_file_names_what_is_read(window, monkeypatch, tmp_path):
    imported = []
    monkeypatch.setattr(window.document, "import_bvh", lambda paths: imported.append(list(paths)))
    (tmp_path / "dance.vmd").write_bytes(b"")
    window.document.open_path(tmp_path / "dance.vmd")
    assert imported == [[str(tmp_path / "dance.vmd")]]
    window.document.open_path(tmp_path / "dance.fbx")
    assert window.errors and all(s[1:] in window.errors[-1] for s in table.motion_suffixes())


def test_the_file_label_sits_level_with_its_field(qtbot, home):  # noqa: F811
    """"File" was top-aligned beside its field (issue 27 item 15): a holder widget's margins."""
    d = ExportDialog(app_settings.settings())
    qtbot.addWidget(d)
    d.show()
    qtbot.waitExposed(d)
    from PySide6.QtWidgets import QLabel

    (file_label,) = [w for w in d.findChildren(QLabel) if w.text().replace("&", "") == "File"]
    label = file_label.mapTo(d, file_label.rect().center()).y()
    field = d.path.mapTo(d, d.path.rect().center()).y()
    assert abs(label - field) <= 2, (label, field)


def test_a_remembered_old_default_follows_the_new_default_but_a_choice_stays(qtbot, home):  # noqa: F811
    """Before VMD's legs were baked by default, the dialog remembered "off" for everyone who
    exported, chosen or not: that value (noted by no default) now opens as today's default.
    A value chosen against the default of its day stays chosen."""
    s = app_settings.settings()
    s.setValue("export/leg_ik", "off")  # what an earlier version left behind
    s.sync()
    d = ExportDialog(s)
    qtbot.addWidget(d)
    assert d.option("leg_ik", "vmd").currentData() == "baked"
    d.format.setCurrentIndex(d.format.findData("vmd"))
    leg_ik = d.option("leg_ik", "vmd")
    leg_ik.setCurrentIndex(leg_ik.findData("off"))  # now chosen, with baked the default
    d.choice()
    again = ExportDialog(s)
    qtbot.addWidget(again)
    assert again.option("leg_ik", "vmd").currentData() == "off"
