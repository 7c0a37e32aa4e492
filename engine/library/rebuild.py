"""Making a library again from its source files: ``rebuild(path, sources=None)``.

The new library is built beside the old one and swapped in only when it is
complete; the old file is moved aside under a name that says what it was,
never deleted. The health checks and the sources manifest it relies on are in
:mod:`engine.library.repair`; the store it builds is :mod:`engine.library.store`.
"""
from __future__ import annotations

import contextlib
import os
import shutil
import time
from pathlib import Path
from typing import Optional

from engine.errors import InputError, LibraryUnusable
from engine.library.repair import MANIFEST_SUFFIX, check_place, known_entries, manifest_path
from engine.library.importing import ImportReport, find_bvh_files
from engine.library.song_take import SONG_KEYS
from engine.library.store import Library
from engine.messages import msg
from engine.progress import NULL, Progress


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
    Each known file is imported with the options it was imported with (a VMD
    on the model it was read on), and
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
                raise InputError(path, msg("library.foreign_rebuild", "is another program's SQLite database, not "
                                           "a damaged library; Furitsuke will not move it. Choose another file for "
                                           "the library")) from None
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
                report.refused.append((str(p), msg("rebuild.missing_source", "no such file (moved or deleted?); "
                                                   "give its folder to rebuild with --from FOLDER, or import it "
                                                   "again later")))
                continue
            items.append((p, {"bpm": e.get("bpm"), "first_beat": e.get("first_beat"),
                              "mirror": bool(e.get("mirror", True)), "model": e.get("model"),
                              **{k: e.get(k) for k in SONG_KEYS if e.get("song")}},
                          {k: e.get(k) for k in ("take_id", "first_segment_id", "n_segments")}))
        # All at once, so the tempi are decided together as at the first import.
        shas = new.import_files(items, report, progress=progress.sub(0.0, 0.98))
        for e in entries:
            sha = shas.get(os.path.abspath(e["path"]))
            if sha and e.get("sha256") and sha != e["sha256"]:
                report.warnings.append(msg("rebuild.source_changed", "{path}: changed since it was imported into "
                                           "the library (its new content is used)", path=e["path"]))
        new.refresh_manifest()
        new.close()
        progress.update(0.99, msg("progress.replacing", "replacing the library"))
        aside = _swap_in(path, tmp, label)
    except BaseException as err:
        new.close()
        _remove_library_files(tmp)
        if isinstance(err, OSError):
            raise InputError(path, msg("library.cannot_rebuild", "cannot rebuild the library here ({reason})",
                                       reason=err.strerror or err)) from None
        raise
    report.moved_aside = str(aside) if aside is not None else None
    lib = Library.open(path)
    progress.update(1.0, msg("progress.done", "done"))
    return lib, report
