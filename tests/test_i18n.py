"""The editor's languages (app/i18n.py): the one translated-string helper, the
.qm files made from the .ts, Qt's own Japanese, the system locale and the
saved choice.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from test_app_support import home  # noqa: F401  (sets QT_QPA_PLATFORM; a fresh $FURITSUKE_HOME)

from PySide6.QtCore import QCoreApplication  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app import i18n  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def app(home):
    a = QApplication.instance() or QApplication([])
    yield a
    i18n.install(a, "en")


def write_ts(folder: Path, language: str, messages: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"furitsuke_{language}.ts"
    path.write_text('<?xml version="1.0" encoding="utf-8"?>\n<!DOCTYPE TS>\n'
                    f'<TS version="2.1" language="{language}" sourcelanguage="en">\n'
                    f'<context>\n<name>i18n</name>\n{messages}\n</context>\n</TS>\n', encoding="utf-8")
    return path


JA = """
    <message><source>&amp;Save</source><translation>保存(&amp;S)</translation></message>
    <message numerus="yes"><source>Imported %n files</source>
        <translation><numerusform>%n 個のファイルを取り込みました</numerusform></translation></message>
    <message><source>Saved {path}</source><translation>{path} を保存しました</translation></message>
"""
EN = """
    <message numerus="yes"><source>Imported %n files</source>
        <translation><numerusform>Imported %n file</numerusform><numerusform>Imported %n files</numerusform></translation></message>
"""


def test_the_qm_is_compiled_from_the_ts_once_and_again_when_the_ts_changes(app, tmp_path, monkeypatch):
    monkeypatch.setattr(i18n, "I18N_DIR", tmp_path / "i18n")
    ts = write_ts(tmp_path / "i18n", "ja", JA)
    first = i18n.qm_path("ja")
    assert first is not None and first.is_file() and first.parent.parent.name == "cache"
    stamp = first.stat().st_mtime_ns
    assert i18n.qm_path("ja") == first and first.stat().st_mtime_ns == stamp  # not compiled twice
    ts.write_text(ts.read_text(encoding="utf-8").replace("保存(&amp;S)", "上書き保存(&amp;S)"), encoding="utf-8")
    second = i18n.qm_path("ja")
    assert second != first and second.is_file()
    assert i18n.install(app, "ja") == "ja"
    assert i18n.tr("&Save") == "上書き保存(&S)"  # the stale .qm was not loaded


def test_a_packaged_qm_is_used_when_there_is_no_ts(app, tmp_path, monkeypatch):
    monkeypatch.setattr(i18n, "I18N_DIR", tmp_path / "src")
    ts = write_ts(tmp_path / "src", "ja", JA)
    qm = i18n.qm_path("ja")
    shipped = tmp_path / "bundle"
    shipped.mkdir()
    (shipped / "furitsuke_ja.qm").write_bytes(qm.read_bytes())
    monkeypatch.setattr(i18n, "I18N_DIR", shipped)
    assert i18n.qm_path("ja") == shipped / "furitsuke_ja.qm"
    ts.unlink()
    assert i18n.install(app, "ja") == "ja" and i18n.tr("&Save") == "保存(&S)"


def test_plurals_and_named_arguments(app, tmp_path, monkeypatch):
    monkeypatch.setattr(i18n, "I18N_DIR", tmp_path / "i18n")
    write_ts(tmp_path / "i18n", "ja", JA)
    write_ts(tmp_path / "i18n", "en", EN)
    i18n.install(app, "en")
    assert i18n.tr("Imported %n files", None, 1) == "Imported 1 file"
    assert i18n.tr("Imported %n files", None, 3) == "Imported 3 files"
    tricky = "{path} %1 %n {{x}}.furitsuke"
    assert i18n.tr("Saved {path}", path=tricky) == "Saved " + tricky  # an argument is never filled again
    i18n.install(app, "ja")
    assert i18n.tr("Imported %n files", None, 3) == "3 個のファイルを取り込みました"
    assert i18n.tr("Saved {path}", path=tricky) == tricky + " を保存しました"
    assert i18n.tr("Not translated {x}", x=5) == "Not translated 5"  # English is the fallback


def test_qt_s_own_dialog_words_come_in_japanese(app):
    assert i18n.install(app, "ja") == "ja"
    assert QCoreApplication.translate("QPlatformTheme", "Cancel") == "キャンセル"
    i18n.install(app, "en")
    assert QCoreApplication.translate("QPlatformTheme", "Cancel") == "Cancel"


def test_the_saved_choice_wins_over_the_system(app):
    system = i18n.system_language()
    i18n.save_language("ja")
    assert i18n.saved_language() == "ja" and i18n.wanted_language() == "ja"
    i18n.save_language("en")
    assert i18n.wanted_language() == "en"
    i18n.save_language(None)
    assert i18n.saved_language() is None and i18n.wanted_language() == system
    with pytest.raises(ValueError):
        i18n.save_language("xx")


@pytest.mark.parametrize("lang, expected", [("ja_JP.UTF-8", "ja"), ("C.UTF-8", "en"), ("de_DE.UTF-8", "en")])
def test_the_language_follows_the_system_locale(lang, expected, home):
    env = {k: v for k, v in os.environ.items() if not k.startswith("LC_") and k != "LANGUAGE"}
    env.update(LANG=lang, PYTHONPATH=str(REPO), QT_QPA_PLATFORM="offscreen")
    code = "from PySide6.QtCore import QCoreApplication as A; a = A([]); from app import i18n; print(i18n.system_language())"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == expected, out.stderr


def test_the_repository_translations_compile(app):
    for language in i18n.LANGUAGES:
        ts = i18n.ts_path(language)
        assert ts.is_file(), f"{ts} is missing: python -m app.i18n update"
        assert i18n.qm_path(language) is not None


def test_the_cjk_font_package_is_named_by_the_deb_ci_and_readmes():
    """One package name in four places (the .deb, CI's apt list, both READMEs)."""
    for path in ("packaging/build_deb.sh", ".ci/run", "README.md", "README.ja.md"):
        assert "fonts-noto-cjk" in (REPO / path).read_text(encoding="utf-8"), path
    deb = (REPO / "packaging" / "build_deb.sh").read_text(encoding="utf-8")
    depends = next(line for line in deb.splitlines() if line.startswith("Depends:"))
    assert "fonts-noto-cjk" in depends
    assert "README.ja.md" in (REPO / "README.md").read_text(encoding="utf-8")
