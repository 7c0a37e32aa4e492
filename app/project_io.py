"""Project files: versioned JSON, migrated in order, written atomically.

A project file is a JSON object with ``format: "furitsuke-project"`` and an
integer ``schema_version``. Older versions are brought up to date by the
ordered chain in ``_MIGRATIONS`` (one function per step, ``n -> n + 1``); a
newer version than this program knows is refused with a message saying so.
Nothing here is pickled: a user's file is only ever parsed as JSON.
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from PySide6.QtCore import QSaveFile, QIODevice

from engine.errors import InputError

FORMAT = "furitsuke-project"
SCHEMA_VERSION = 2
SUFFIX = ".furitsuke"


def _v1_to_v2(d: dict) -> dict:
    """Version 1 kept per-bar state in parallel lists (``assignments``,
    ``locked``, ``origins``); version 2 keeps one object per bar."""
    assignments = d.pop("assignments", []) or []
    locked = d.pop("locked", []) or []
    origins = d.pop("origins", []) or []
    bars = []
    for i, seg in enumerate(assignments):
        bars.append(
            {
                "segment": seg,
                "locked": bool(locked[i]) if i < len(locked) else False,
                "origin": origins[i] if i < len(origins) else ("user" if seg is not None else None),
            }
        )
    d["bars"] = bars
    return d


# schema_version n -> the function that turns an n document into an n + 1 one.
_MIGRATIONS = {1: _v1_to_v2}


def migrate(d: dict, path=None) -> dict:
    """Bring a parsed project document up to ``SCHEMA_VERSION`` (raises InputError)."""
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise InputError(path, "not a Furitsuke project (missing format \"furitsuke-project\")")
    version = d.get("schema_version")
    if not isinstance(version, int) or version < 1:
        raise InputError(path, f"project has an invalid schema_version {version!r}")
    if version > SCHEMA_VERSION:
        raise InputError(
            path,
            f"project was written by a newer Furitsuke (schema version {version}; "
            f"this version reads up to {SCHEMA_VERSION}). Please update Furitsuke.",
        )
    d = dict(d)
    while version < SCHEMA_VERSION:
        d = _MIGRATIONS[version](d)
        version += 1
        d["schema_version"] = version
    return d


def read_project(path) -> dict:
    """Parse and migrate a project file. Raises InputError naming the file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(path, "file not found") from None
    except OSError as err:
        raise InputError(path, f"cannot read ({err.strerror})") from None
    except UnicodeDecodeError:
        raise InputError(path, "not a text file") from None
    try:
        d = json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(path, f"not valid JSON (line {err.lineno}: {err.msg})") from None
    return migrate(d, path)


def write_json_atomic(path, d: dict) -> None:
    """Write ``d`` as JSON through QSaveFile: the old file stays whole until the
    new one is complete."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = (json.dumps(d, indent=1, sort_keys=False) + "\n").encode("utf-8")
    f = QSaveFile(str(path))
    if not f.open(QIODevice.WriteOnly):
        raise InputError(path, f"cannot write ({f.errorString()})")
    if f.write(data) != len(data):
        f.cancelWriting()
        raise InputError(path, f"cannot write ({f.errorString()})")
    if not f.commit():
        raise InputError(path, f"cannot write ({f.errorString()})")


def file_sha256(path) -> str | None:
    try:
        h = hashlib.sha256()
        with open(path, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
        return h.hexdigest()
    except OSError:
        return None


def relative_to_project(target, project_path) -> str:
    """``target`` relative to the project file's folder (absolute when that is impossible)."""
    target = os.path.abspath(target)
    if project_path is None:
        return target
    base = os.path.dirname(os.path.abspath(project_path))
    try:
        return os.path.relpath(target, base)
    except ValueError:  # another drive on Windows
        return target


def resolve_from_project(stored, project_path, fallback=None) -> str | None:
    """Find a file the project refers to: relative to the project first, then the
    absolute path recorded beside it."""
    if not stored:
        return fallback
    candidates = []
    if os.path.isabs(stored):
        candidates.append(stored)
    elif project_path is not None:
        candidates.append(os.path.join(os.path.dirname(os.path.abspath(project_path)), stored))
    if fallback:
        candidates.append(fallback)
    for c in candidates:
        if os.path.exists(c):
            return os.path.normpath(c)
    return os.path.normpath(candidates[0]) if candidates else None
