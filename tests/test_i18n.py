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
    """One package name in four places (the .deb, setup.sh's apt list that CI runs, both READMEs)."""
    for path in ("packaging/build_deb.sh", "setup.sh", "README.md", "README.ja.md"):
        assert "fonts-noto-cjk" in (REPO / path).read_text(encoding="utf-8"), path
    deb = (REPO / "packaging" / "build_deb.sh").read_text(encoding="utf-8")
    depends = next(line for line in deb.splitlines() if line.startswith("Depends:"))
    assert "fonts-noto-cjk" in depends
    assert "README.ja.md" in (REPO / "README.md").read_text(encoding="utf-8")


def _messages(ts: Path):
    import xml.etree.ElementTree as ET

    for m in ET.parse(ts).iter("message"):
        t = m.find("translation")
        forms = [f.text or "" for f in t.findall("numerusform")] if m.get("numerus") == "yes" else [t.text or ""]
        yield m.find("source").text, t.get("type"), forms


@pytest.mark.parametrize("language", sorted(i18n.LANGUAGES))
def test_every_string_in_the_code_is_translated(language, tmp_path):
    """lupdate over app/ on a copy of the .ts: a string new in the code comes
    in "unfinished", one the code no longer has is marked "vanished"; either
    fails until `python -m app.i18n update` and a translation put it right."""
    copy = tmp_path / i18n.ts_path(language).name
    copy.write_bytes(i18n.ts_path(language).read_bytes())
    subprocess.run(i18n.lupdate_command(copy, language), check=True, capture_output=True, timeout=300)
    found = list(_messages(copy))
    assert found, "lupdate found no strings"
    unfinished = [src for src, kind, _ in found if kind == "unfinished"]
    vanished = [src for src, kind, _ in found if kind in ("vanished", "obsolete")]
    assert unfinished == [], f"no {language} translation yet (python -m app.i18n update, then translate)"
    assert vanished == [], "strings no longer in the code (python -m app.i18n update drops them)"


@pytest.mark.parametrize("language", sorted(i18n.LANGUAGES))
def test_translations_keep_their_placeholders(language):
    for src, _, forms in _messages(i18n.ts_path(language)):
        for text in forms:
            assert i18n.placeholders(text) == i18n.placeholders(src), (src, text)
            assert ("%n" in text) == ("%n" in src), (src, text)
            assert text.count("&") - text.count("&&") * 2 == src.count("&") - src.count("&&") * 2, (src, text)


def test_japanese_uses_the_words_mmd_users_use():
    ja = {src: forms[0] for src, _, forms in _messages(i18n.ts_path("ja"))}
    assert ja["&Undo"].startswith("元に戻す") and "小節" in ja["Bar {bar}"]
    assert "書き出" in ja["&Export…"] and "モーション" in ja["Importing motions"]
    assert "拍" in ja["&Beat Grid…"] and "テンポ" in ja["Set tempo by hand"]


def test_every_string_goes_through_the_one_helper():
    """No Qt tr() with its class's context, no QCoreApplication.translate, and no
    .replace("%1", ...) chains outside app/i18n.py."""
    import ast

    bad = []
    for path in sorted((REPO / "app").rglob("*.py")):
        if path.name == "i18n.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.Call):
                continue
            f = node.func
            where = f"{path.relative_to(REPO)}:{node.lineno}"
            if isinstance(f, ast.Attribute) and f.attr == "tr" and getattr(f.value, "id", None) != "i18n":
                bad.append(where + " .tr()")
            if isinstance(f, ast.Attribute) and f.attr == "translate":
                bad.append(where + " translate()")
            if (isinstance(f, ast.Attribute) and f.attr == "replace" and node.args
                    and isinstance(node.args[0], ast.Constant) and str(node.args[0].value).startswith("%")):
                bad.append(where + " .replace('%…')")
    assert bad == []


def _plural_calls():
    """``(where, text, has_n)`` for every ``i18n.tr`` call in app/ whose text is a literal:
    ``has_n`` when it passes a count (the third positional argument)."""
    import ast

    for path in sorted((REPO / "app").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            f = getattr(node, "func", None)
            if not (isinstance(node, ast.Call) and isinstance(f, ast.Attribute) and f.attr == "tr"
                    and getattr(f.value, "id", None) == "i18n" and node.args
                    and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
                continue
            yield f"{path.relative_to(REPO)}:{node.lineno}", node.args[0].value, len(node.args) >= 3


def test_every_plural_message_is_given_its_count():
    """A ``%n`` message called without its count shows "%n" (Qt fills it only from ``n``);
    a count given to a message with no ``%n`` is shown nowhere."""
    calls = list(_plural_calls())
    assert sum(1 for _, text, _ in calls if "%n" in text) >= 8  # the plural messages are seen
    wrong = [f"{where}: {text!r}" for where, text, has_n in calls if ("%n" in text) != has_n]
    assert wrong == [], "a plural message and its count go together (i18n.tr(text, None, n))"


@pytest.mark.parametrize("language", sorted(i18n.LANGUAGES))
def test_every_plural_message_shows_its_count(app, language):
    """Each plural message of the code, through the repository's own translation, says the
    number it was given, in every plural form the language picks (0, 1, 2, 5, 21, 1000)."""
    assert i18n.install(app, language) == language
    plurals = sorted({text for _, text, _ in _plural_calls() if "%n" in text})
    numerus = {src for src, _, forms in _messages(i18n.ts_path(language)) if len(forms) > 1 or "%n" in src}
    assert set(plurals) <= numerus, "plural messages missing from the .ts (python -m app.i18n update)"
    missing = []
    for text in plurals:
        for n in (0, 1, 2, 5, 21, 1000):
            shown = i18n.tr(text, None, n)
            if str(n) not in shown or "%n" in shown:
                missing.append(f"{text!r} n={n}: {shown!r}")
    assert missing == [], f"{language}: plural messages that do not show their count"
