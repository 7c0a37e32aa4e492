"""Keeping a motion library usable: file-health checks and the sources manifest (rebuild: engine.library.rebuild).

``engine.library.store`` is the store and the import; this module is what it leans on
when a file is not what it should be, and what makes a library again:

- **Health checks** (``check_file``, ``check_meta``, ``quick_check``) run at
  open, before and right after SQLite sees the file, so a file that is not a
  library, is damaged, or is from a newer Furitsuke is refused with
  ``LibraryUnusable`` and a reason; ``library_error`` turns any SQLite error
  into the user's words naming the library.
- **The manifest** ``<library>.sources.json`` lists the BVH files a library was
  built from (the store writes it after each commit); ``known_sources`` reads
  it, or whatever of a damaged file's takes table still reads.
- **Rebuild** makes the library again from those files beside the old one,
  giving segment ids back, and moves the old file aside, never deleting it.

The public names are importable from ``engine.library.store`` too.
"""
from __future__ import annotations

import contextlib
import json
import logging
import os
import sqlite3
import time
from pathlib import Path
from typing import Optional

import numpy as np

from engine.errors import InputError, LibraryUnusable
from engine.messages import msg

_log = logging.getLogger("furitsuke.engine.library")

FORMAT = "furitsuke-library"
MANIFEST_FORMAT = "furitsuke-library-sources"
MANIFEST_SUFFIX = ".sources.json"
_SQLITE_MAGIC = b"SQLite format 3\x00"


# ------------------------------------------------------------- file checks
def check_place(path: Path) -> None:
    """Refusals that no rebuild can fix: a folder in the way, a missing folder."""
    if path.is_dir():
        raise InputError(path, msg("library.folder", "is a folder, not a library file; choose a file name such "
                                   "as motions.sqlite"))
    if not path.parent.is_dir():
        raise InputError(path, msg("library.no_folder", "the folder for the library does not exist"))


def check_file(path: Path) -> None:
    """Before SQLite sees it: refuse what is plainly not a library (SQLite would
    call a text file "not a database" at best, and an empty one a new library)."""
    check_place(path)
    if path.exists() and not path.is_file():
        raise InputError(path, msg("library.not_regular", "is not a regular file (a device or a pipe?); choose a "
                                   "library file"))
    try:
        with open(path, "rb") as f:
            head = f.read(100)
    except FileNotFoundError:
        return  # a new library
    except OSError as err:
        raise InputError(path, msg("library.cannot_read", "cannot read the library file ({reason})",
                                   reason=err.strerror or err)) from None
    if not head:
        sources = known_sources(path)
        if sources:  # it was a library once: say so rather than quietly starting an empty one
            raise LibraryUnusable(
                path, msg("library.empty", "the library file is empty (0 bytes), although it was built from "
                          "{count} BVH files; rebuild it from them", count=len(sources)), "corrupt", sources)
        return  # an empty file becomes a new library, as SQLite would make it
    if not head.startswith(_SQLITE_MAGIC) or len(head) < 100:
        raise LibraryUnusable(
            path, msg("library.not_sqlite", "is not a Furitsuke library (not an SQLite database); choose the "
                      "library file, or rebuild the library from its BVH files"), "corrupt", known_sources(path))


def check_meta(path: Path, conn: sqlite3.Connection, tables: set, reads_up_to: int) -> None:
    """Refuse another program's database and a library from a newer Furitsuke
    (schema version above ``reads_up_to``, the store's ``SCHEMA_VERSION``)."""
    meta = None
    if "meta" in tables:
        try:
            meta = dict(conn.execute("SELECT key, value FROM meta"))
        except sqlite3.Error as err:
            if _kind(err) in ("locked", "corrupt", "io"):
                raise
            meta = None  # a table named meta with other columns: not ours
    if meta is None or meta.get("format") != FORMAT:
        err = LibraryUnusable(
            path, msg("library.foreign", "is an SQLite database but not a Furitsuke library; choose the library "
                      "file (or a new file name to make one)"), "corrupt", known_sources(path))
        err.foreign = True  # rebuild leaves another program's file alone
        raise err
    try:
        version = int(meta.get("schema_version", "0"))
    except (TypeError, ValueError):
        raise LibraryUnusable(path, msg("library.bad_version", "the library is damaged (schema version {version}); "
                                        "rebuild it from its source BVH files",
                                        version=repr(meta.get("schema_version"))),
                              "corrupt", known_sources(path)) from None
    if version > reads_up_to:
        raise LibraryUnusable(
            path,
            msg("library.newer", "was written by a newer Furitsuke (library schema version {version}; this one "
                "reads up to {ours}); update Furitsuke to open it, or rebuild it from its BVH files with this version",
                version=version, ours=reads_up_to),
            "newer", known_sources(path))


def quick_check(path: Path, conn: sqlite3.Connection) -> None:
    """``PRAGMA quick_check``: every page's structure, so a damaged file is found
    at open and not by some later query. Reading through a memory map for the
    check makes it ~5x cheaper (about 40 ms warm, 250 ms cold for 10,000
    segments, 276 MB); the map is dropped again right after."""
    try:
        size = os.path.getsize(path)
    except OSError:
        size = 0
    conn.execute(f"PRAGMA mmap_size = {min(size + (1 << 20), 1 << 31)}")
    try:
        rows = conn.execute("PRAGMA quick_check(5)").fetchall()
    finally:
        conn.execute("PRAGMA mmap_size = 0")
    if [tuple(r) for r in rows] != [("ok",)]:
        lines = [x.strip() for r in rows for x in str(r[0]).splitlines()]
        lines = [x for x in lines if x and not x.startswith("***")] or ["no answer"]
        # SQLite's own words (page numbers, b-trees) go to the log, not to the user
        _log.warning("%s: quick_check found: %s", path, "; ".join(lines)[:2000])
        if len(lines) == 1:
            problem = msg("library.check_one", "the library file is damaged (its consistency check found one "
                          "problem); rebuild it from its source BVH files")
        else:
            problem = msg("library.check_many", "the library file is damaged (its consistency check found {count} "
                          "problems); rebuild it from its source BVH files",
                          count=f"{len(lines)}{'+' if len(lines) >= 5 else ''}")
        raise LibraryUnusable(path, problem, "corrupt", known_sources(path))


def _kind(err: sqlite3.Error) -> str:
    """What an SQLite error means for the user: locked, corrupt, full, readonly, moved, cantopen, io, other."""
    name = getattr(err, "sqlite_errorname", "") or ""  # Python 3.11+
    low = str(err).lower()
    if name.startswith(("SQLITE_BUSY", "SQLITE_LOCKED")) or "locked" in low or "busy" in low:
        return "locked"
    if name.startswith(("SQLITE_CORRUPT", "SQLITE_NOTADB")) or "malformed" in low or "not a database" in low:
        return "corrupt"
    if name == "SQLITE_READONLY_DBMOVED":
        return "moved"
    if name.startswith("SQLITE_FULL") or "is full" in low:
        return "full"
    if name.startswith("SQLITE_READONLY") or "readonly" in low or "read-only" in low:
        return "readonly"
    if name.startswith(("SQLITE_CANTOPEN", "SQLITE_PERM")) or "unable to open" in low:
        return "cantopen"
    if name.startswith("SQLITE_IOERR") or "i/o error" in low:
        return "io"
    return "other"


def library_error(path, err: sqlite3.Error, *, opening: bool = False, writing: bool = False) -> InputError:
    """The user's message for an SQLite error on the library at ``path``."""
    path = Path(path)
    kind = _kind(err)
    if kind == "locked":
        return LibraryUnusable(path, msg("library.locked", "is in use by another program (another Furitsuke?); "
                                         "close the library there, or wait for it to finish, and try again"),
                               "locked", known_sources(path))
    if kind == "corrupt":
        _log.warning("%s: SQLite: %s", path, err)
        return LibraryUnusable(path, msg("library.corrupt", "the library file is damaged (it cannot be read as a "
                                         "database); rebuild it from its source BVH files"),
                               "corrupt", known_sources(path))
    if kind == "moved" or (not opening and not path.exists()):
        return InputError(path, msg("library.moved", "the library file was moved or deleted while it was open, "
                                    "so nothing more can be saved in it; open the library again"))
    if kind == "full":
        return InputError(path, msg("library.disk_full", "cannot write to the library: the disk is full; free some "
                                    "space and try again (what was imported before is kept)"))
    if kind == "readonly" and opening:
        return InputError(path, msg("library.readonly_open", "cannot open the library: the file or its folder is "
                                    "read-only (Furitsuke writes its working files beside it); make them writable "
                                    "or copy the library to another folder"))
    if kind == "readonly":
        return InputError(path, msg("library.readonly", "cannot write to the library: the file or its folder is "
                                    "read-only; make it writable or use a library in another folder"))
    if kind == "cantopen" and not path.exists():
        return InputError(path, msg("library.cannot_create", "cannot create the library file (is its folder "
                                    "read-only or out of reach?); choose a library in a folder you can write to"))
    if kind == "cantopen":
        return InputError(path, msg("library.cannot_open", "cannot open the library file (is its folder read-only "
                                    "or out of reach?); choose a library in a folder you can write to"))
    if kind == "io" and writing:  # SQLite says "disk I/O error" for a file-size limit or a failing disk too
        return InputError(path, msg("library.write_io", "cannot write to the library ({error}): the disk may be "
                                    "full or failing; free some space and try again (what was imported before is "
                                    "kept)", error=err))
    if kind == "io":
        return InputError(path, msg("library.read_io", "cannot read the library file ({error}); check the disk and "
                                    "try again", error=err))
    return InputError(path, msg("library.other", "the library cannot be used ({error})", error=err))


def file_identity(path) -> Optional[tuple[int, int]]:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_dev, st.st_ino


# ---------------------------------------------------------------- manifest
def retire_old_manifest(path: Path, conn: sqlite3.Connection) -> Optional[Path]:
    """A new library where another one was (deleted, or lost): keep that one's
    manifest under another name rather than overwrite its list of sources.
    Returns where it was moved, or None if nothing was."""
    mpath = manifest_path(path)
    doc = read_manifest_doc(mpath)
    if doc is None or not doc["sources"]:
        return None
    ours = conn.execute("SELECT value FROM meta WHERE key = 'library_uuid'").fetchone()
    if ours and doc.get("library_uuid") == ours[0]:
        return None
    stamp = time.strftime("%Y%m%d-%H%M%S")
    aside = path.with_name(f"{path.name}.previous-{stamp}{MANIFEST_SUFFIX}")
    try:
        os.replace(mpath, aside)
    except OSError:
        return None
    return aside


def manifest_path(path) -> Path:
    """The manifest beside the library at ``path``: ``<library>.sources.json``."""
    path = Path(path)
    return path.with_name(path.name + MANIFEST_SUFFIX)


def read_manifest_doc(mpath) -> Optional[dict]:
    try:
        doc = json.loads(Path(mpath).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or doc.get("format") != MANIFEST_FORMAT or not isinstance(doc.get("sources"), list):
        return None
    return doc


def read_manifest(mpath) -> Optional[list[dict]]:
    """The manifest's source entries (each with at least a ``path``), or None when it is missing or unreadable."""
    doc = read_manifest_doc(mpath)
    if doc is None:
        return None
    def number(v, kind=float):
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) and v > 0
        return kind(v) if ok and (kind is float or float(v).is_integer()) else None

    out = []
    for e in doc["sources"]:
        if isinstance(e, dict) and isinstance(e.get("path"), str) and e["path"]:
            # Hand-edited or damaged entries: a value of the wrong type counts as not given.
            out.append({
                "path": e["path"],
                "sha256": e.get("sha256") if isinstance(e.get("sha256"), str) else None,
                "bpm": number(e.get("bpm")),
                "first_beat": e["first_beat"] if isinstance(e.get("first_beat"), (int, float))
                and not isinstance(e.get("first_beat"), bool) and np.isfinite(e["first_beat"]) else None,
                "mirror": e.get("mirror") if isinstance(e.get("mirror"), bool) else True,
                "model": e["model"] if isinstance(e.get("model"), str) and e["model"] else None,
                **_song_entry(e),
                "take_id": number(e.get("take_id"), int),
                "first_segment_id": number(e.get("first_segment_id"), int),
                "n_segments": number(e.get("n_segments"), int),
            })
    return out


def _song_entry(e: dict) -> dict:
    """The song fields of a manifest entry (``song_take.SONG_KEYS``), those of the wrong type dropped."""
    def real(v):
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) else None

    if not (isinstance(e.get("song"), str) and e["song"]):
        return {}
    return {"song": e["song"], "song_sha256": e.get("song_sha256") if isinstance(e.get("song_sha256"), str) else None,
            "offset": real(e.get("offset")), "offset_given": e.get("offset_given") is True,
            "offset_fit": real(e.get("offset_fit")), "offset_rival": real(e.get("offset_rival"))}


def remove_stale_temporaries(mpath: Path) -> None:
    """Temporaries of a manifest writer killed mid-write (only called with the write lock held,
    so no live writer owns one)."""
    for tmp in mpath.parent.glob(f".{mpath.name}.*.tmp"):
        with contextlib.suppress(OSError):
            tmp.unlink()


def _table_entries(path: Path) -> list[dict]:
    """Source entries read from the takes table of a library that cannot be opened, as far as it reads."""
    out = []
    try:
        with open(path, "rb") as f:
            if not f.read(100).startswith(_SQLITE_MAGIC):
                return out
        # immutable: no locks, no -wal/-shm made beside a file we are only asked about
        conn = sqlite3.connect(f"{Path(path).resolve().as_uri()}?mode=ro&immutable=1", uri=True, timeout=0.2)
    except (sqlite3.Error, OSError, ValueError):
        return out
    try:
        cur = conn.execute("SELECT path, sha256, bpm, tempo_user_given, mirrored FROM takes ORDER BY id")
        while True:
            try:
                row = cur.fetchone()
            except sqlite3.Error:
                break
            if row is None:
                break
            if isinstance(row[0], str):
                out.append({"path": row[0], "sha256": row[1], "bpm": row[2] if row[3] else None,
                            "first_beat": None, "mirror": bool(row[4])})
    except sqlite3.Error:
        pass
    finally:
        conn.close()
    return out


def known_entries(path) -> list[dict]:
    entries = read_manifest(manifest_path(path))
    if entries:
        return entries
    if not Path(path).is_file():
        return []
    return _table_entries(Path(path))


def known_sources(path) -> list[str]:
    """The BVH files the library at ``path`` was built from, as far as they are known
    (from its manifest, else from whatever of its takes table can be read)."""
    return [e["path"] for e in known_entries(path)]
