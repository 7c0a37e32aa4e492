"""Keeping a motion library usable: file-health checks, the sources manifest, rebuild.

``engine.library`` is the store and the import; this module is what it leans on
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

The public names are importable from ``engine.library`` too.
"""
from __future__ import annotations

import contextlib
import json
import logging
import os
import shutil
import sqlite3
import time
from pathlib import Path
from typing import Optional

import numpy as np

from .errors import InputError, LibraryUnusable
from .progress import NULL, Progress

_log = logging.getLogger("furitsuke.engine.library")

FORMAT = "furitsuke-library"
MANIFEST_FORMAT = "furitsuke-library-sources"
MANIFEST_SUFFIX = ".sources.json"
_SQLITE_MAGIC = b"SQLite format 3\x00"


# ------------------------------------------------------------- file checks
def check_place(path: Path) -> None:
    """Refusals that no rebuild can fix: a folder in the way, a missing folder."""
    if path.is_dir():
        raise InputError(path, "is a folder, not a library file; choose a file name such as motions.sqlite")
    if not path.parent.is_dir():
        raise InputError(path, "the folder for the library does not exist")


def check_file(path: Path) -> None:
    """Before SQLite sees it: refuse what is plainly not a library (SQLite would
    call a text file "not a database" at best, and an empty one a new library)."""
    check_place(path)
    if path.exists() and not path.is_file():
        raise InputError(path, "is not a regular file (a device or a pipe?); choose a library file")
    try:
        with open(path, "rb") as f:
            head = f.read(100)
    except FileNotFoundError:
        return  # a new library
    except OSError as err:
        raise InputError(path, f"cannot read the library file ({err.strerror or err})") from None
    if not head:
        sources = known_sources(path)
        if sources:  # it was a library once: say so rather than quietly starting an empty one
            raise LibraryUnusable(
                path, f"the library file is empty (0 bytes), although it was built from {len(sources)} "
                "BVH files; rebuild it from them", "corrupt", sources)
        return  # an empty file becomes a new library, as SQLite would make it
    if not head.startswith(_SQLITE_MAGIC) or len(head) < 100:
        raise LibraryUnusable(
            path, "is not a Furitsuke library (not an SQLite database); choose the library file, "
            "or rebuild the library from its BVH files", "corrupt", known_sources(path))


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
            path, "is an SQLite database but not a Furitsuke library; choose the library file "
            "(or a new file name to make one)", "corrupt", known_sources(path))
        err.foreign = True  # rebuild leaves another program's file alone
        raise err
    try:
        version = int(meta.get("schema_version", "0"))
    except (TypeError, ValueError):
        raise LibraryUnusable(path, f"the library is damaged (schema version {meta.get('schema_version')!r}); "
                              "rebuild it from its source BVH files", "corrupt", known_sources(path)) from None
    if version > reads_up_to:
        raise LibraryUnusable(
            path,
            f"was written by a newer Furitsuke (library schema version {version}; this one reads up to "
            f"{reads_up_to}); update Furitsuke to open it, or rebuild it from its BVH files with this version",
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
        found = "one problem" if len(lines) == 1 else f"{len(lines)}{'+' if len(lines) >= 5 else ''} problems"
        raise LibraryUnusable(path, f"the library file is damaged (its consistency check found {found}); "
                              "rebuild it from its source BVH files", "corrupt", known_sources(path))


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
        return LibraryUnusable(path, "is in use by another program (another Furitsuke?); close the library "
                               "there, or wait for it to finish, and try again", "locked", known_sources(path))
    if kind == "corrupt":
        _log.warning("%s: SQLite: %s", path, err)
        return LibraryUnusable(path, "the library file is damaged (it cannot be read as a database); rebuild it "
                               "from its source BVH files", "corrupt", known_sources(path))
    if kind == "moved" or (not opening and not path.exists()):
        return InputError(path, "the library file was moved or deleted while it was open, so nothing more can be "
                          "saved in it; open the library again")
    if kind == "full":
        return InputError(path, "cannot write to the library: the disk is full; free some space and try again "
                          "(what was imported before is kept)")
    if kind == "readonly" and opening:
        return InputError(path, "cannot open the library: the file or its folder is read-only (Furitsuke writes "
                          "its working files beside it); make them writable or copy the library to another folder")
    if kind == "readonly":
        return InputError(path, "cannot write to the library: the file or its folder is read-only; make it "
                          "writable or use a library in another folder")
    if kind == "cantopen":
        what = "create" if not path.exists() else "open"
        return InputError(path, f"cannot {what} the library file (is its folder read-only or out of reach?); "
                          "choose a library in a folder you can write to")
    if kind == "io" and writing:  # SQLite says "disk I/O error" for a file-size limit or a failing disk too
        return InputError(path, f"cannot write to the library ({err}): the disk may be full or failing; free some "
                          "space and try again (what was imported before is kept)")
    if kind == "io":
        return InputError(path, f"cannot read the library file ({err}); check the disk and try again")
    return InputError(path, f"the library cannot be used ({err})")


def file_identity(path) -> Optional[tuple[int, int]]:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_dev, st.st_ino


# ---------------------------------------------------------------- manifest
def retire_old_manifest(path: Path, conn: sqlite3.Connection) -> None:
    """A new library where another one was (deleted, or lost): keep that one's
    manifest under another name rather than overwrite its list of sources."""
    mpath = manifest_path(path)
    doc = read_manifest_doc(mpath)
    if doc is None or not doc["sources"]:
        return
    ours = conn.execute("SELECT value FROM meta WHERE key = 'library_uuid'").fetchone()
    if ours and doc.get("library_uuid") == ours[0]:
        return
    stamp = time.strftime("%Y%m%d-%H%M%S")
    with contextlib.suppress(OSError):
        os.replace(mpath, path.with_name(f"{path.name}.previous-{stamp}{MANIFEST_SUFFIX}"))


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
                "take_id": number(e.get("take_id"), int),
                "first_segment_id": number(e.get("first_segment_id"), int),
                "n_segments": number(e.get("n_segments"), int),
            })
    return out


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


# ----------------------------------------------------------------- rebuild
def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True  # exists, not ours
    return True


def _aside_name(path: Path, label: str) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    base = path.with_name(f"{path.name}.{label}-{stamp}")
    cand, k = base, 2
    while any(Path(str(cand) + s).exists() for s in ("", "-wal", "-shm", MANIFEST_SUFFIX)):
        cand, k = base.with_name(f"{base.name}-{k}"), k + 1
    return cand


def _swap_in(path: Path, tmp: Path, label: Optional[str]) -> Optional[Path]:
    """Put the closed library ``tmp`` at ``path``, keeping what was there under a
    name that says what it is; returns that name (None when nothing was there)."""
    aside = None
    if label is not None or any(Path(str(path) + s).exists() for s in ("-wal", "-shm")):
        aside = _aside_name(path, label or "broken")
        mp = manifest_path(path)
        if mp.exists():
            shutil.copy2(mp, manifest_path(aside))
        if path.exists():
            try:
                os.link(path, aside)  # the old file keeps a name, and ``path`` is never missing
            except OSError:
                os.replace(path, aside)  # no hard links here (FAT, some network shares)
        for s in ("-wal", "-shm"):  # an old -wal must not meet the new file
            if Path(str(path) + s).exists():
                os.replace(str(path) + s, str(aside) + s)
    try:
        for s in ("-wal", "-shm"):
            if Path(str(tmp) + s).exists():
                os.replace(str(tmp) + s, str(path) + s)
        os.replace(tmp, path)
    except OSError:
        if aside is not None:  # put the old one back as it was, rather than leave nothing or a stray copy
            with contextlib.suppress(OSError):
                if not path.exists():
                    os.replace(aside, path)
                elif os.path.samefile(path, aside):
                    os.unlink(aside)
                for s in ("-wal", "-shm"):
                    if Path(str(aside) + s).exists() and not Path(str(path) + s).exists():
                        os.replace(str(aside) + s, str(path) + s)
                manifest_path(aside).unlink(missing_ok=True)
        raise
    if manifest_path(tmp).exists():
        os.replace(manifest_path(tmp), manifest_path(path))
    return aside


def _remove_library_files(path: Path) -> None:
    for s in ("", "-wal", "-shm", "-journal", MANIFEST_SUFFIX):
        with contextlib.suppress(OSError):
            os.unlink(str(path) + s)


def rebuild(path, sources=None, *, progress: Optional[Progress] = None) -> tuple["Library", "ImportReport"]:
    """Make the library at ``path`` again from its BVH files.

    ``sources``: files or folders to import (default: the files the library
    was built from, from its manifest or what its takes table still gives).
    Each known file is imported with the options it was imported with, and
    keeps its take and segment ids when its analysis gives the same segments
    (so a project's segment ids still point at the same moves). The new
    library is built beside it under a temporary name; only when that is done
    is the old file (and its ``-wal``/``-shm``) moved aside to
    ``<name>.broken-YYYYMMDD-HHMMSS`` (``.newer-…`` for a newer version,
    ``.old-…`` for a healthy one) — never deleted — and the new one put in its
    place. Files that are missing or refused are in the report's ``refused``.
    A locked library raises ``LibraryUnusable`` again; another program's
    SQLite database raises ``InputError`` and is left alone.
    Returns ``(library, report)``; the library is open.
    """
    # The one step here that needs the store above: it builds a new one.
    from .library import ImportReport, Library, find_bvh_files

    progress = progress or NULL
    path = Path(path)
    check_place(path)
    label = None
    if path.exists():
        try:
            Library.open(path).close()
            label = "old"
        except LibraryUnusable as err:
            if err.reason == "locked":
                raise
            if getattr(err, "foreign", False):
                raise InputError(path, "is another program's SQLite database, not a damaged library; Furitsuke "
                                 "will not move it. Choose another file for the library") from None
            label = "broken" if err.reason == "corrupt" else "newer"
    known = known_entries(path)
    by_path = {os.path.abspath(e["path"]): e for e in known}
    report = ImportReport()
    if sources is None:
        entries = [dict(e, path=os.path.abspath(e["path"])) for e in known]
    else:
        files, missing = find_bvh_files(sources if isinstance(sources, (list, tuple)) else [sources])
        report.refused.extend(missing)
        entries = []
        for f in files:
            a = os.path.abspath(f)
            entries.append(dict(by_path.get(a, {}), path=a))
    # Ids not given back (a changed file) must not take ids another file will get back.
    top_take = max((int(e["take_id"]) for e in entries if isinstance(e.get("take_id"), int)), default=0)
    top_seg = max((int(e["first_segment_id"]) + int(e.get("n_segments") or 0)
                   for e in entries if isinstance(e.get("first_segment_id"), int)), default=0)

    tmp = path.with_name(f".{path.name}.rebuild-{os.getpid()}")
    for stale in path.parent.glob(f".{path.name}.rebuild-*"):  # left by a rebuild that was killed
        pid = stale.name[len(f".{path.name}.rebuild-"):].split("-")[0].split(".")[0]
        if pid.isdigit() and int(pid) != os.getpid() and _alive(int(pid)):
            continue  # another rebuild is running now
        with contextlib.suppress(OSError):
            stale.unlink()
    new = Library.open(tmp)
    try:
        if top_take or top_seg:
            new.continue_ids_after(top_take, top_seg)
        items = []
        for e in entries:
            p = Path(e["path"])
            if not p.is_file():
                report.refused.append((str(p), "no such file (moved or deleted?); give its folder to rebuild with "
                                               "--from FOLDER, or import it again later"))
                continue
            items.append((p, {"bpm": e.get("bpm"), "first_beat": e.get("first_beat"),
                              "mirror": bool(e.get("mirror", True))},
                          {k: e.get(k) for k in ("take_id", "first_segment_id", "n_segments")}))
        # All at once, so the tempi are decided together as at the first import.
        shas = new.import_files(items, report, progress=progress.sub(0.0, 0.98))
        for e in entries:
            sha = shas.get(os.path.abspath(e["path"]))
            if sha and e.get("sha256") and sha != e["sha256"]:
                report.warnings.append(f"{e['path']}: changed since it was imported into the library (its new content is used)")
        new.refresh_manifest()
        new.close()
        progress.update(0.99, "replacing the library")
        aside = _swap_in(path, tmp, label)
    except BaseException as err:
        new.close()
        _remove_library_files(tmp)
        if isinstance(err, OSError):
            raise InputError(path, f"cannot rebuild the library here ({err.strerror or err})") from None
        raise
    report.moved_aside = str(aside) if aside is not None else None
    lib = Library.open(path)
    progress.update(1.0, "done")
    return lib, report
