"""The editor in Japanese: started under a Japanese locale its menus are
Japanese (read from the widgets), View ▸ Language switches them at once and
is remembered, and an engine error reads in the editor's language while the
command line keeps its English.

Run under xvfb-run like the other editor tests.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from test_app_support import close_window, home  # noqa: F401  (sets QT_QPA_PLATFORM; a fresh $FURITSUKE_HOME)

from PySide6.QtWidgets import QApplication  # noqa: E402

from app import i18n  # noqa: E402
from app.views.main_window import MainWindow  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
JA_MENUS = ["ファイル(&F)", "編集(&E)", "再生(&P)", "表示(&V)"]
EN_MENUS = ["&File", "&Edit", "&Play", "&View"]


def menu_titles(win) -> list[str]:
    return [a.text() for a in win.menuBar().actions() if a.text()]


@pytest.fixture
def window(qtbot, home):
    i18n.install(QApplication.instance(), "en")
    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    win.show()
    yield win
    close_window(win)
    i18n.install(QApplication.instance(), "en")


_DUMP = """
import json, os
from PySide6.QtWidgets import QMenu
menus = [a.text() for a in window.menuBar().actions() if a.text()]
file_menu = window.menuBar().actions()[0].menu()
items = [a.text() for a in file_menu.actions() if a.text()]
docks = [window.panel_dock.windowTitle(), window.timeline_dock.windowTitle()]
with open(os.environ["DUMP_TO"], "w", encoding="utf-8") as f:
    json.dump({"menus": menus, "file": items, "docks": docks, "title": window.windowTitle()}, f, ensure_ascii=False)
window.undo_stack.setClean()
app.exit(0)
"""


def _start_editor(tmp_path, lang: str) -> dict:
    script = tmp_path / "dump.py"
    script.write_text(_DUMP, encoding="utf-8")
    out = tmp_path / f"dump-{lang}.json"
    env = {k: v for k, v in os.environ.items() if not k.startswith("LC_") and k != "LANGUAGE"}
    env.update(LANG=lang, FURITSUKE_TEST_SCRIPT=str(script), DUMP_TO=str(out), PYTHONPATH=str(REPO),
               FURITSUKE_HOME=str(tmp_path / f"home-{lang}"), FURITSUKE_RESTORE="no")
    env.setdefault("QT_QPA_PLATFORM", os.environ.get("QT_QPA_PLATFORM", "offscreen"))
    (tmp_path / f"home-{lang}").mkdir()
    run = subprocess.run([sys.executable, "-m", "app.main", "--demo"], env=env, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0 and out.exists(), run.stderr[-3000:]
    return json.loads(out.read_text(encoding="utf-8"))


def test_started_under_a_japanese_locale_the_menus_are_japanese(tmp_path):
    ja = _start_editor(tmp_path, "ja_JP.UTF-8")
    assert ja["menus"][:4] == JA_MENUS
    assert "新規プロジェクト(&N)" in ja["file"] and "書き出し(&E)…" in ja["file"]
    assert ja["docks"] == ["候補", "タイムライン"]
    assert ja["title"].startswith("デモ")
    en = _start_editor(tmp_path, "C.UTF-8")
    assert en["menus"][:4] == EN_MENUS and en["docks"] == ["Candidates", "Timeline"]


def test_view_language_switches_at_once_and_is_remembered(qtbot, window):
    win = window
    assert menu_titles(win)[:4] == EN_MENUS
    win.language_actions["ja"].trigger()
    assert i18n.current_language() == "ja" and i18n.saved_language() == "ja"
    assert menu_titles(win)[:4] == JA_MENUS
    assert win.act_save.text() == "保存(&S)" and win.act_undo.iconText() == "元に戻す"
    assert win.panel_dock.windowTitle() == "候補" and win.language_actions["ja"].isChecked()
    assert win.panel.search_button.text() == "検索"
    # a window opened now (as at the next start) is Japanese too
    again = MainWindow(interactive=False)
    qtbot.addWidget(again)
    assert menu_titles(again)[:4] == JA_MENUS
    close_window(again)
    win.language_actions["en"].trigger()
    assert menu_titles(win)[:4] == EN_MENUS and win.act_save.text() == "&Save"
    assert win.panel.search_button.text() == "Search" and i18n.saved_language() == "en"


def test_an_engine_error_reads_in_the_editors_language(qtbot, window, tmp_path):
    bad = tmp_path / "壊れた曲.wav"
    bad.write_bytes(b"this is text, not audio\n" * 20)
    win = window
    i18n.switch("ja")
    win.document.open_song(str(bad))
    assert win.wait_idle(120)
    assert win.errors[-1] == f"{bad}: デコードできません: 音声ではなくテキストが入っています"
    i18n.switch("en")
    win.document.open_song(str(bad))
    assert win.wait_idle(120)
    assert win.errors[-1] == f"{bad}: cannot be decoded: it contains text, not audio"


def test_the_command_line_stays_english_under_a_japanese_locale(tmp_path):
    bad = tmp_path / "壊れた曲.wav"
    bad.write_bytes(b"this is text, not audio\n" * 20)
    env = dict(os.environ, LANG="ja_JP.UTF-8", PYTHONPATH=str(REPO), FURITSUKE_HOME=str(tmp_path / "home"))
    run = subprocess.run([sys.executable, "-m", "engine", "song", "analyze", str(bad)], env=env,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 1
    assert run.stderr.strip().endswith(f"{bad}: cannot be decoded: it contains text, not audio"), run.stderr
