"""The recovery file and the saved copies: the user's work, kept outside the project file.

- **The recovery file** (``recovery.furitsuke.json`` in the data folder) holds
  the whole document after every change that is not saved yet, written
  atomically; it is removed when the document is saved, discarded or closed
  cleanly. One left behind by a session that did not end cleanly, and newer
  than its project's last save, is offered at the next start.
- **Saved copies** (``autosave/<hash of the project path>.json``, the newest
  ``SAVED_COPIES``) hold what was last saved to each project, so a project file
  damaged later (a bad disk, a sync tool) still has its last save to offer.

Both are ``{"format": RECOVERY_FORMAT, "project_path", "time", "project": doc}``
documents. A file that cannot be used is moved aside (kept for a bug report,
never offered again at every start). Nothing here needs a window.
"""
from __future__ import annotations

import json
import logging
import os
import time
from pathlib import Path
from typing import Callable, Optional

from engine import project as project_file
from engine.errors import FuritsukeError

from . import settings as app_settings

log = logging.getLogger("furitsuke.app")

RECOVERY_FORMAT = "furitsuke-recovery"
SAVED_COPIES = 50  # projects whose last save is kept in the data folder


class RecoveryStore:
    """The recovery file and saved copies under the user's data folder (by
    default; tests may give other places)."""

    def __init__(self, recovery_path: Optional[Callable[[], Path]] = None,
                 saved_copy_path: Optional[Callable[[str], Path]] = None):
        self._recovery_path = recovery_path or app_settings.recovery_path
        self._saved_copy_path = saved_copy_path or app_settings.saved_copy_path

    @property
    def path(self) -> Path:
        return self._recovery_path()

    # ------------------------------------------------------------------ writing
    @staticmethod
    def document(project: dict, project_path: Optional[str], *, saved: bool = False) -> dict:
        doc = {"format": RECOVERY_FORMAT, "project_path": project_path, "time": time.time(), "project": project}
        if saved:
            doc["saved"] = True
        return doc

    def write(self, project: dict, project_path: Optional[str]) -> bool:
        """Write the recovery document now, atomically (``engine.project.write_json_atomic``: the
        previous one stays whole until the new one is complete). Never raises; False when it failed."""
        try:
            project_file.write_json_atomic(self.path, self.document(project, project_path))
        except Exception as err:
            log.warning("autosave failed: %s: %s", type(err).__name__, err)
            return False
        return True

    def clear(self) -> None:
        try:
            self.path.unlink()
        except FileNotFoundError:
            pass
        except OSError as err:
            log.warning("cannot remove the recovery file: %s", err)

    def keep_saved_copy(self, path: str, project: dict) -> None:
        """A copy of what was just saved to ``path``, in the data folder: if the
        project file is later damaged, its last save can still be opened. Keeps
        the newest ``SAVED_COPIES``. Never raises."""
        try:
            copy = self._saved_copy_path(path)
            project_file.write_json_atomic(copy, self.document(project, path, saved=True))
            copies = sorted(copy.parent.glob("*.json"), key=lambda p: p.stat().st_mtime, reverse=True)
            for old in copies[SAVED_COPIES:]:
                old.unlink(missing_ok=True)
        except Exception as err:  # the save itself succeeded; this is only a spare
            log.warning("could not keep a copy of the saved project: %s: %s", type(err).__name__, err)

    # ------------------------------------------------------------------ reading
    def read(self, path: Optional[Path] = None) -> Optional[dict]:
        """The recovery document (or a saved copy, ``path``) if there is a usable
        one. An unusable one is moved aside."""
        path = self.path if path is None else path
        try:
            if not path.is_file():
                return None
            if path.stat().st_size > project_file.MAX_PROJECT_BYTES:
                return _set_aside(path, "too large")
            doc = json.loads(path.read_bytes().decode("utf-8"))
        except OSError:
            return None
        except (ValueError, RecursionError, MemoryError):
            return _set_aside(path, "not valid JSON")
        if not isinstance(doc, dict) or doc.get("format") != RECOVERY_FORMAT or not isinstance(doc.get("project"), dict):
            return _set_aside(path, "not a recovery document")
        proj = doc.get("project_path")
        if proj is not None and not (isinstance(proj, str) and proj and "\x00" not in proj):
            return _set_aside(path, "its project path is not a path")
        try:
            project_file.parse_document(doc["project"], proj)
        except FuritsukeError as err:
            return _set_aside(path, str(err))
        return doc

    def pending(self) -> Optional[dict]:
        """The recovery document left by a session that did not end cleanly, if it
        is newer than the project's last save."""
        doc = self.read()
        if doc is None:
            return None
        proj = doc.get("project_path")
        try:
            if proj and os.path.exists(proj) and os.path.getmtime(proj) > os.path.getmtime(self.path):
                return None
        except OSError:
            return None
        return doc

    def autosave_for(self, path) -> Optional[dict]:
        """The last autosave of the project at ``path``, whatever its age (offered
        when the file itself cannot be read): the recovery file's unsaved changes
        when they belong to it, else the copy kept of its last save."""
        def same(doc):
            try:
                return bool(doc and doc.get("project_path")) and \
                    os.path.realpath(doc["project_path"]) == os.path.realpath(str(path))
            except (OSError, ValueError, TypeError):
                return False

        doc = self.read()
        if same(doc):
            return doc
        try:
            copy = self._saved_copy_path(path)
        except (OSError, ValueError):
            return None
        doc = self.read(copy)
        return doc if same(doc) else None


def _set_aside(path: Path, why: str) -> None:
    aside = path.with_name(path.name + time.strftime(".unusable-%Y%m%d-%H%M%S"))
    try:
        os.replace(path, aside)
        log.warning("recovery file %s could not be used (%s); kept as %s", path, why, aside)
    except OSError as err:
        log.warning("recovery file %s could not be used (%s) nor moved aside: %s", path, why, err)
    return None
