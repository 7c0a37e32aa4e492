"""Japanese names in data: a song, a BVH folder, a library, a project and an
exported dance, all with Japanese names in folders with Japanese names, go
through the editor and come back whole; the recent-files menu, the window
title and the candidate names show them, drawn with real glyphs (no tofu).

Run under xvfb-run like the other editor tests; the glyph check needs a CJK
font (Debian ``fonts-noto-cjk``, which .ci/run installs) and says so if absent.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from test_app_support import close_window, demo_paths, make_home  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtGui import QFont, QFontDatabase, QTextLayout  # noqa: E402

from app.views.main_window import MainWindow  # noqa: E402
from app.wording import move_label  # noqa: E402

ROOT_NAME = "日本語のフォルダー"
SONG_NAME = "夜明けのうた（テスト）.wav"
PROJECT_NAME = "私のダンス.furitsuke"


def tofu(text: str, font: QFont) -> list[str]:
    """The characters of ``text`` that ``font`` (with Qt's font fallback) has no
    glyph for: they would be drawn as empty boxes."""
    layout = QTextLayout(text, font)
    layout.beginLayout()
    layout.createLine()
    layout.endLayout()
    missing = []
    for run in layout.glyphRuns():
        if 0 in list(run.glyphIndexes()):
            missing.append(run.rawFont().familyName())
    return missing


def has_cjk_font() -> bool:
    return bool(QFontDatabase.families(QFontDatabase.Japanese))


@pytest.fixture
def japanese_home(tmp_path, monkeypatch):
    """The user's data folder itself under a Japanese name (the default library lives there)."""
    base = tmp_path / "ユーザー"
    base.mkdir()
    home = make_home(base)
    monkeypatch.setenv("FURITSUKE_HOME", str(home))
    return home


def test_japanese_song_bvh_folder_library_project_and_export(qtbot, japanese_home, tmp_path):
    root = tmp_path / ROOT_NAME
    song = root / "曲" / SONG_NAME
    song.parent.mkdir(parents=True)
    shutil.copy(demo_paths().song_path, song)
    moves = root / "モーション" / "ダンス①"
    moves.mkdir(parents=True)
    for i, src in enumerate(sorted(demo_paths().moves_dir.glob("*.bvh"))[:10]):
        shutil.copy(src, moves / f"踊り{i + 1:02d}_ステップ.bvh")

    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    win.resize(1400, 900)
    win.show()
    try:
        m = win.model
        win.document.open_song(str(song))
        assert win.wait_idle(300)
        assert m.song is not None and Path(m.song_path) == song.resolve(), win.errors
        win.document.import_bvh([str(moves)])
        assert win.wait_idle(300)
        assert m.library is not None and len(m.library) >= 10, win.errors
        assert Path(m.library_path).parent == japanese_home.resolve()
        sources = {Path(m.library.segment(i).source_path).name for i in m.library.ids}
        assert sources == {p.name for p in moves.iterdir()}
        # the candidates are named after their takes, in Japanese
        m.set_selection(0)
        assert win.wait_idle(120)
        names = [move_label(m.library, i) for i in m.searches.page(0)]
        assert names and all(n.startswith("踊り") for n in names), names
        label = win.panel.cells[0].label
        tip = label.toolTip()
        assert tip.startswith(names[0].split(" #")[0]) and str(moves) in tip, tip
        win.document.generate()
        assert win.wait_idle(300) and m.dance is not None, win.errors

        out = root / "書き出し" / "完成したダンス.bvh"
        out.parent.mkdir()
        assert win.document.export_bvh(out) and out.stat().st_size > 0

        project = root / "プロジェクト" / PROJECT_NAME
        assert win.save_project(project), win.errors
        assert "私のダンス" in win.windowTitle()
        final = m.snapshot()
        win.document.new_project()
        assert m.song is None
        win.document.open_project(str(project))
        assert win.wait_idle(300)
        assert m.snapshot() == final, win.errors
        assert Path(m.song_path) == song.resolve() and "私のダンス" in win.windowTitle()
        win._fill_recent()
        assert win.recent_menu.actions()[0].text() == str(project.resolve())
        assert not win.errors
        if has_cjk_font():
            for text in (str(project.resolve()), names[0], win.windowTitle()):
                assert tofu(text, label.font()) == [], f"no glyph for some of {text!r}"
    finally:
        close_window(win)


def test_a_cjk_font_is_installed():
    """Without one every Japanese name is drawn as boxes (README: fonts-noto-cjk)."""
    from PySide6.QtWidgets import QApplication

    QApplication.instance() or QApplication([])
    if not has_cjk_font():
        pytest.skip("no Japanese font on this machine: apt-get install fonts-noto-cjk")
    font = QFont()
    assert tofu("小節を選んで検索", font) == []
    assert tofu("\U000f0000", font) != []  # a private-use character no font has: the check can fail
