"""Where the editor keeps its files, and its QSettings.

The user data folder is ``$FURITSUKE_HOME`` when set (tests, portable
installs), else the platform's per-user data folder (``engine.paths``). It holds the
recovery file, the crash log, the song-analysis cache and the default library.
"""
from __future__ import annotations

import os
from pathlib import Path

from PySide6.QtCore import QSettings

ORGANIZATION = "Furitsuke"
APPLICATION = "Furitsuke"


def data_dir() -> Path:
    """The user's data folder, created on first use (the engine's, so the demo,
    the caches and the editor's files live together)."""
    from engine.paths import user_data_dir

    return user_data_dir()


def recovery_path() -> Path:
    return data_dir() / "recovery.furitsuke.json"


def saved_copy_path(project_path) -> Path:
    """Where the editor keeps a copy of what it last saved to ``project_path``
    (offered if that file is later found damaged)."""
    import hashlib
    import os

    key = hashlib.sha256(os.path.realpath(str(project_path)).encode("utf-8", "surrogatepass")).hexdigest()[:20]
    return data_dir() / "autosave" / f"{key}.json"


def crash_log_path() -> Path:
    return data_dir() / "crash.log"


def cache_dir() -> Path:
    """The engine's cache folder (song analyses go in its ``songs/``), created."""
    from engine.paths import cache_dir as engine_cache_dir

    path = engine_cache_dir()
    path.mkdir(parents=True, exist_ok=True)
    return path


def default_library_path() -> Path:
    return data_dir() / "library.sqlite"


def settings() -> QSettings:
    """The editor's QSettings. Under ``$FURITSUKE_HOME`` they live in an ini file
    there, so that tests and portable installs never touch the user's registry."""
    home = os.environ.get("FURITSUKE_HOME")
    if home:
        return QSettings(str(Path(home) / "settings.ini"), QSettings.IniFormat)
    return QSettings(ORGANIZATION, APPLICATION)


MAX_RECENT = 8


def recent_projects() -> list[str]:
    value = settings().value("recentProjects", [])
    if isinstance(value, str):
        value = [value]
    return [str(v) for v in (value or []) if v]


def add_recent_project(path: str) -> list[str]:
    path = str(Path(path).resolve())
    items = [p for p in recent_projects() if p != path]
    items.insert(0, path)
    items = items[:MAX_RECENT]
    s = settings()
    s.setValue("recentProjects", items)
    s.setValue("lastProject", path)
    s.sync()
    return items


def last_project() -> str | None:
    value = settings().value("lastProject", "")
    return str(value) if value else None


def start_folder(kind: str, project_path=None) -> str:
    """Where a file dialog for ``kind`` ("project", "song", "motion", ...) opens: the folder
    last used for that kind, else the project's folder, else the home folder; never the
    folder the program happened to be started from."""
    last = settings().value(f"folders/{kind}", "")
    for candidate in (str(last or ""), str(Path(project_path).parent) if project_path else ""):
        if candidate and Path(candidate).is_dir():
            return candidate
    return str(Path.home())


def previews_in_place() -> bool:
    """View ▸ Candidates Dance in Place: the previews show a travelling move on the
    spot with an arrow (True), or frame its whole travel (False, the default)."""
    return str(settings().value("previews/inPlace", "false")).lower() in ("true", "1")


def set_previews_in_place(on: bool) -> None:
    s = settings()
    s.setValue("previews/inPlace", bool(on))
    s.sync()


def dancer_names_shown() -> bool:
    """View ▸ Dancer Names: a group's dancers carry their names in the viewport (the default)."""
    return str(settings().value("viewport/dancerNames", "true")).lower() in ("true", "1")


def set_dancer_names_shown(on: bool) -> None:
    s = settings()
    s.setValue("viewport/dancerNames", bool(on))
    s.sync()


def remember_folder(kind: str, chosen) -> None:
    """Remember where the user found ``chosen`` (a file: its folder; a folder: the one holding it,
    so that its neighbours are in view next time) for ``kind``'s next dialog."""
    chosen = Path(str(chosen))
    s = settings()
    s.setValue(f"folders/{kind}", str(chosen.parent))
    s.sync()
