"""The editor's languages: one translated-string helper, the translators, the language setting.

Every user-visible string goes through ``tr``::

    from app import i18n
    i18n.tr("&Save")
    i18n.tr("Imported %n files", None, len(report.imported))          # plural (Qt's %n)
    i18n.tr("Set bars {first}–{last} to {move}", first=1, last=4, move=label)

``tr(text, disambiguation=None, n=-1, **args)`` looks ``text`` up with
``QCoreApplication.translate`` in the one context ``"i18n"`` (the name
``pyside6-lupdate`` gives a call written ``i18n.tr(...)``; one context means a
string keeps its translation when its code moves to another class). ``n`` picks
the plural form and fills ``%n``; the named ``{name}`` (or ``{name:spec}``,
Python's format spec) placeholders are then filled in one pass, so a ``{x}`` or
``%1`` inside an argument, such as a file name, is never substituted again.
The disambiguation and ``n`` must be positional: that is how lupdate sees them.

Languages: English (the source) and Japanese. The language is the saved
override (View ▸ Language, QSettings key ``language``) or else the system
locale's. ``install`` loads Furitsuke's ``.qm`` and Qt's own ``qtbase_<lang>.qm``
(standard buttons and dialogs); English loads ``furitsuke_en.qm``, which holds
only the English plural forms.

Where the ``.qm`` comes from: the sources are ``app/resources/i18n/furitsuke_<lang>.ts``
(``python -m app.i18n update`` refreshes them from ``app/`` with lupdate). A
packaged build ships compiled ``.qm`` files and no ``.ts`` (``packaging/build.sh``);
a source checkout (``pip install -e .``, the tests) compiles each ``.ts`` with
PySide6's ``lrelease`` on first use into the cache folder, under a name holding
the ``.ts``'s digest, so an edited ``.ts`` is compiled again and a stale ``.qm``
is never loaded.

Switching at once: ``switch(language)`` installs the new translators and emits
``notifier().languageChanged``. A view keeps the texts it sets once (menus,
actions, dock titles, tooltips) in ``Texts(self)``, as functions, and those are
set again; texts made on the fly (status messages, the candidate panel's
header, painted legends) come out in the new language the next time they are
made, and a view re-runs its refresh through the same holder.
"""
from __future__ import annotations

import hashlib
import logging
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Callable, Optional

from PySide6.QtCore import QObject, Signal

from engine.messages import format_text, placeholders  # noqa: F401 - one formatter for both

log = logging.getLogger("furitsuke.i18n")

CONTEXT = "i18n"
LANGUAGES = {"en": "English", "ja": "日本語"}  # each named in its own language
SOURCE_LANGUAGE = "en"
SETTINGS_KEY = "language"
I18N_DIR = Path(__file__).resolve().parent / "resources" / "i18n"

def tr(text: str, disambiguation: Optional[str] = None, n: int = -1, **args) -> str:
    """``text`` in the current language, with ``%n`` set from ``n`` and ``{name}`` from ``args``."""
    from PySide6.QtCore import QCoreApplication

    return format_text(QCoreApplication.translate(CONTEXT, text, disambiguation, n), **args)


def without_mnemonic(text: str) -> str:
    """A menu text as a button says it: no "(&S)" (Japanese style), no "&", no "…"."""
    text = re.sub(r"\s*\(&\w\)", "", text)
    return text.replace("&&", "\0").replace("&", "").replace("\0", "&").replace("…", "").strip()


# ---------------------------------------------------------------- which language

def system_language() -> str:
    """The system locale's language if Furitsuke has it, else English."""
    from PySide6.QtCore import QLocale

    for name in QLocale.system().uiLanguages():  # e.g. ["ja-JP", "ja"]
        code = name.replace("_", "-").split("-")[0].lower()
        if code in LANGUAGES:
            return code
    return SOURCE_LANGUAGE


def saved_language() -> Optional[str]:
    """The language chosen in View ▸ Language, or None to follow the system."""
    from . import settings as app_settings

    value = str(app_settings.settings().value(SETTINGS_KEY, "") or "")
    return value if value in LANGUAGES else None


def save_language(language: Optional[str]) -> None:
    from . import settings as app_settings

    s = app_settings.settings()
    if language is None:
        s.remove(SETTINGS_KEY)
    else:
        if language not in LANGUAGES:
            raise ValueError(f"unknown language {language!r}")
        s.setValue(SETTINGS_KEY, language)
    s.sync()


def wanted_language() -> str:
    return saved_language() or system_language()


# ---------------------------------------------------------------- the .qm files

def ts_path(language: str) -> Path:
    return I18N_DIR / f"furitsuke_{language}.ts"


def lrelease_program() -> Optional[Path]:
    """PySide6's lrelease (it ships in the wheel), or None."""
    import PySide6

    folder = Path(PySide6.__file__).resolve().parent
    for name in ("lrelease.exe", "lrelease") if sys.platform.startswith("win") else ("lrelease",):
        if (folder / name).is_file():
            return folder / name
    return None


def qm_path(language: str) -> Optional[Path]:
    """The compiled translation for ``language``: shipped beside where the ``.ts``
    would be (a packaged build), else compiled from the ``.ts`` into the cache.
    None when neither works (the editor then stays in English and logs why)."""
    ts = ts_path(language)
    if not ts.is_file():
        shipped = ts.with_suffix(".qm")
        return shipped if shipped.is_file() else None
    digest = hashlib.sha256(ts.read_bytes()).hexdigest()[:16]
    from . import settings as app_settings

    out = app_settings.cache_dir() / "i18n" / f"furitsuke_{language}-{digest}.qm"
    if out.is_file():
        return out
    program = lrelease_program()
    if program is None:
        log.warning("cannot compile %s: PySide6's lrelease was not found", ts)
        return None
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + f".{os.getpid()}.tmp")
    try:
        subprocess.run([str(program), "-silent", str(ts), "-qm", str(tmp)], check=True,
                       capture_output=True, timeout=120)
        os.replace(tmp, out)  # two editors starting at once both end with a whole file
    except (OSError, subprocess.SubprocessError) as err:
        log.warning("cannot compile %s: %s", ts, err)
        tmp.unlink(missing_ok=True)
        return None
    return out


def qt_translations_dir() -> str:
    from PySide6.QtCore import QLibraryInfo

    return QLibraryInfo.path(QLibraryInfo.TranslationsPath)


# ---------------------------------------------------------------- installing and switching

class _State:
    language: str = SOURCE_LANGUAGE
    translators: list = []
    notifier = None


def current_language() -> str:
    return _State.language


def install(app=None, language: Optional[str] = None) -> str:
    """Load the translators for ``language`` (default: the saved choice, else the
    system's) into the application; returns the language in force."""
    from PySide6.QtCore import QCoreApplication, QTranslator

    app = app or QCoreApplication.instance()
    language = language or wanted_language()
    for old in _State.translators:
        app.removeTranslator(old)
    _State.translators = []
    ours = qm_path(language)
    if ours is not None:
        t = QTranslator(app)
        if t.load(str(ours)):
            app.installTranslator(t)
            _State.translators.append(t)
        else:
            log.warning("cannot load %s", ours)
    elif language != SOURCE_LANGUAGE:
        log.warning("no %s translation found; the editor stays in English", language)
        language = SOURCE_LANGUAGE
    if language != SOURCE_LANGUAGE:
        qt = QTranslator(app)
        if qt.load(f"qtbase_{language}", qt_translations_dir()):
            app.installTranslator(qt)
            _State.translators.append(qt)
        else:
            log.warning("Qt's own %s translation (qtbase_%s.qm) was not found", language, language)
    _State.language = language
    return language


def switch(language: str) -> str:
    """Save ``language`` as the choice and apply it at once: the translators,
    then ``languageChanged``, on which every view's ``Texts`` sets its texts again."""
    save_language(language)
    language = install(None, language)
    notifier().languageChanged.emit(language)
    return language


class _Notifier(QObject):
    languageChanged = Signal(str)


def notifier() -> _Notifier:
    """The QObject whose ``languageChanged(str)`` follows ``switch``."""
    if _State.notifier is None:
        _State.notifier = _Notifier()
    return _State.notifier


class Texts(QObject):
    """The texts a view sets once (menus, actions, titles, tooltips), kept as
    functions so that a language switch sets them again. A child of its view,
    it lives and dies with it. ``add(setter, lambda: i18n.tr("&Save"))`` calls
    ``setter`` now and after each switch; ``add(refresh)`` re-runs a view's own
    refresh instead."""

    def __init__(self, parent: QObject):
        super().__init__(parent)
        self._items: list = []
        notifier().languageChanged.connect(self.apply)

    def add(self, setter, text=None):
        self._items.append((setter, text))
        self._run(setter, text)
        return setter

    def apply(self, *_):
        for setter, text in self._items:
            self._run(setter, text)

    @staticmethod
    def _run(setter, text):
        try:
            setter() if text is None else setter(text())
        except RuntimeError:  # the Qt object behind the setter is already deleted
            pass


# ---------------------------------------------------------------- keeping the .ts in step

def lupdate_command(ts_file, language: str, *, drop_vanished: bool = False) -> list[str]:
    """The one lupdate command for Furitsuke's sources (the tests and ``update`` use it).
    No line numbers in the .ts (``-locations none``), so a string keeps its entry
    when code above it moves and parallel edits merge. English needs only its
    plural forms (``-pluralonly``)."""
    import PySide6

    folder = Path(PySide6.__file__).resolve().parent
    program = folder / ("lupdate.exe" if sys.platform.startswith("win") else "lupdate")
    app_dir = Path(__file__).resolve().parent
    cmd = [str(program), "-silent", "-extensions", "py", "-locations", "none",
           "-source-language", "en", "-target-language", language, str(app_dir)]
    if language == SOURCE_LANGUAGE:
        cmd.append("-pluralonly")
    if drop_vanished:
        cmd.append("-no-obsolete")
    return cmd + ["-ts", str(ts_file)]


def update_sources() -> None:
    """Refresh ``app/resources/i18n/*.ts`` from ``app/``: new strings come in
    unfinished (to translate), strings no longer in the code are dropped."""
    I18N_DIR.mkdir(parents=True, exist_ok=True)
    for language in LANGUAGES:
        subprocess.run(lupdate_command(ts_path(language), language, drop_vanished=True), check=True)


if __name__ == "__main__":  # python -m app.i18n update
    if sys.argv[1:] != ["update"]:
        sys.exit("usage: python -m app.i18n update")
    update_sources()
