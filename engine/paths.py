"""Where Furitsuke keeps a user's data (demo, library cache, song analysis cache).

``$FURITSUKE_HOME`` wins when set (tests and CI point it at a temporary
folder); otherwise the platform's per-user data folder:

- Linux and other Unix: ``$XDG_DATA_HOME/furitsuke`` (default ``~/.local/share/furitsuke``)
- Windows: ``%APPDATA%\\Furitsuke``
- macOS: ``~/Library/Application Support/Furitsuke``
"""
from __future__ import annotations

import os
import sys
from pathlib import Path


def user_data_dir(create: bool = True) -> Path:
    """The user's Furitsuke data folder (created unless ``create`` is False)."""
    home = os.environ.get("FURITSUKE_HOME")
    if home:
        path = Path(home).expanduser()
    elif sys.platform.startswith("win"):
        base = os.environ.get("APPDATA") or str(Path.home() / "AppData" / "Roaming")
        path = Path(base) / "Furitsuke"
    elif sys.platform == "darwin":
        path = Path.home() / "Library" / "Application Support" / "Furitsuke"
    else:
        base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
        path = Path(base) / "furitsuke"
    if create:
        path.mkdir(parents=True, exist_ok=True)
    return path


def cache_dir() -> Path:
    """Where derived data is cached (song analyses under ``songs/``): ``$FURITSUKE_CACHE``,
    else ``cache/`` in the user's data folder, so the editor and the command line share it."""
    env = os.environ.get("FURITSUKE_CACHE")
    return Path(env).expanduser() if env else user_data_dir(create=False) / "cache"
