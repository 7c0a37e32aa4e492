"""The motion library: one SQLite file holding takes, 4-count segments and their features.

Layout (``SCHEMA_VERSION`` in the ``meta`` table; a newer file is refused):

- ``takes``: source path, SHA-256 of the file's bytes, fps, frame count,
  motion tempo, and the canonical motion itself (float32 BLOBs).
- ``segments``: one row per segment (mirrored twins included), with its
  take, position in the take, frame range and beat frames.
- ``take_features``: **one** float32 BLOB per take holding every feature of
  every segment of that take as a ``(n, FEATURE_WIDTH)`` matrix, in segment
  id order. Loading the library is then one query, ``np.frombuffer`` per take
  and one ``np.concatenate``: well under a second for 10,000 segments.
- ``arrays``: named derived arrays (``store_array``/``load_array``).

Each file's import is one transaction (``BEGIN IMMEDIATE … COMMIT``), so a
crash mid-import leaves every file fully in or fully out. Segment ids are
SQLite ``AUTOINCREMENT`` keys: stable across reopen, never reused.

Beside the database, ``<library>.sources.json`` (the *manifest*, written
atomically after each committed import or removal) lists the BVH files the
library was built from, with their options and ids, so a damaged library can
still say what it was made of and ``rebuild`` can make it again, keeping the
segment ids a project refers to. ``Library.open`` refuses a file it cannot use
with ``LibraryUnusable`` (reason ``corrupt``, ``locked`` or ``newer``), never
with a raw SQLite error and never later from some random query.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
import shutil
import sqlite3
import threading
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Optional

import numpy as np

from . import features as feat
from .atomic import replacing
from .messages import msg
from .errors import Cancelled, InputError, LibraryUnusable
from .motion_beats import cut_segments, estimate_tempo
from .progress import NULL, Progress
from .skeleton import CANONICAL, Motion, mirror as mirror_motion

SCHEMA_VERSION = 1
_log = logging.getLogger("furitsuke.engine.library")

FORMAT = "furitsuke-library"
MANIFEST_FORMAT = "furitsuke-library-sources"
MANIFEST_SUFFIX = ".sources.json"
_SQLITE_MAGIC = b"SQLite format 3\x00"

# How long SQLite waits for another connection's lock. At open it is short: a
# library held by another program must give a clear message, not a frozen
# editor. A write waits longer, for another Furitsuke's import transaction (a
# file's transaction lasts milliseconds, so this only matters for a stuck one).
OPEN_TIMEOUT = 2.0
WRITE_TIMEOUT = 30.0

# Column layout of a take's feature matrix (float32), derived from features.FEATURE_SHAPES.
_COLUMNS: dict[str, tuple[int, int, tuple[int, ...]]] = {}
_w = 0
for _name, _shape in feat.FEATURE_SHAPES.items():
    _size = int(np.prod(_shape)) if _shape else 1
    _COLUMNS[_name] = (_w, _w + _size, _shape)
    _w += _size
FEATURE_WIDTH = _w

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS takes (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    path TEXT NOT NULL UNIQUE,
    sha256 TEXT NOT NULL,
    fps REAL NOT NULL,
    n_frames INTEGER NOT NULL,
    bpm REAL NOT NULL,
    tempo_confidence REAL NOT NULL,
    tempo_uncertain INTEGER NOT NULL,
    tempo_user_given INTEGER NOT NULL,
    mirrored INTEGER NOT NULL,
    warning TEXT,
    root_pos BLOB NOT NULL,
    local_rot BLOB NOT NULL,
    imported_at REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS takes_sha ON takes (sha256);
CREATE TABLE IF NOT EXISTS segments (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    take_id INTEGER NOT NULL REFERENCES takes (id) ON DELETE CASCADE,
    idx INTEGER NOT NULL,
    mirrored INTEGER NOT NULL,
    start_frame INTEGER NOT NULL,
    end_frame INTEGER NOT NULL,
    beat_frames BLOB NOT NULL,
    intensity REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS segments_take ON segments (take_id);
CREATE TABLE IF NOT EXISTS take_features (
    take_id INTEGER PRIMARY KEY REFERENCES takes (id) ON DELETE CASCADE,
    n_segments INTEGER NOT NULL,
    width INTEGER NOT NULL,
    data BLOB NOT NULL
);
CREATE TABLE IF NOT EXISTS arrays (
    name TEXT NOT NULL,
    key TEXT NOT NULL,
    dtype TEXT NOT NULL,
    shape TEXT NOT NULL,
    data BLOB NOT NULL,
    PRIMARY KEY (name, key)
);
"""


@dataclass(frozen=True)
class TakeInfo:
    id: int
    path: str
    sha256: str
    fps: float
    n_frames: int
    bpm: float
    tempo_confidence: float
    tempo_uncertain: bool
    n_segments: int  # mirrored twins included
    warning: Optional[str] = None

    @property
    def duration(self) -> float:
        return self.n_frames / self.fps


@dataclass(frozen=True)
class Segment:
    """One 4-count piece of a take. Frames ``[start_frame, end_frame)`` of the take;
    ``beat_frames (5,)`` take frame positions (first == start_frame, last == end_frame)."""

    id: int
    take_id: int
    source_path: str
    index: int
    start_frame: int
    end_frame: int
    beat_frames: np.ndarray
    mirrored: bool
    mirror_of: Optional[int]  # id of the twin (original for a mirrored one, mirrored for an original)
    next_id: Optional[int]
    intensity: float
    intensity_norm: float
    fps: float

    @property
    def n_frames(self) -> int:
        return self.end_frame - self.start_frame

    @property
    def duration(self) -> float:
        return self.n_frames / self.fps


@dataclass
class ImportReport:
    imported: list[str] = field(default_factory=list)
    unchanged: list[str] = field(default_factory=list)
    refused: list[tuple[str, str]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    moved_aside: Optional[str] = None  # rebuild: where the old library file was moved

    @property
    def ok(self) -> bool:
        return not self.refused


def file_sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def find_bvh_files(paths: Iterable) -> tuple[list[Path], list[tuple[str, str]]]:
    """Expand files and folders (recursive, ``*.bvh`` in any case) into a sorted file list.

    Returns ``(files, missing)``; ``missing`` holds ``(path, reason)`` for paths that do not exist.
    """
    files, missing, seen = [], [], set()
    for p in paths:
        p = Path(p)
        if p.is_dir():
            found = sorted(q for q in p.rglob("*") if q.is_file() and q.suffix.lower() == ".bvh")
        elif p.is_file():
            found = [p]
        elif p.exists():  # a pipe, a device, a socket: nothing to import, and reading may never end
            missing.append((str(p), msg("import.not_regular", "not a regular file (a pipe or a device?)")))
            continue
        else:
            missing.append((str(p), msg("import.not_found", "no such file or folder")))
            continue
        for q in found:
            key = str(q.resolve())
            if key not in seen:
                seen.add(key)
                files.append(q)
    return files, missing


class Library:
    """A motion library stored in one SQLite file. Use ``Library.open(path)``."""

    def __init__(self, path, conn: sqlite3.Connection):
        self.path = str(path)
        self._conn = conn
        self._lock = threading.RLock()
        self._cache_rev: Optional[str] = None
        self._segments: list[Segment] = []
        self._ids = np.zeros(0, dtype=np.int64)
        self._row: dict[int, int] = {}
        self._features: Optional[feat.SegmentFeatures] = None
        self._takes: list[TakeInfo] = []
        self._motion_cache: dict[int, Motion] = {}
        # Seconds spent per import stage (tempo, features, db), for bench/bench_import.py.
        self.timings: dict[str, float] = {"tempo": 0.0, "features": 0.0, "db": 0.0}
        # Options given for takes imported through this object, by (path, sha256), for the manifest.
        self._options: dict[tuple[str, str], dict] = {}
        self.manifest_problem: Optional[str] = None  # why the manifest could not be written, if it could not
        self._identity = _file_identity(self.path)  # to notice the file being deleted or replaced while open

    # ----------------------------------------------------------------- opening
    @classmethod
    def open(cls, path) -> "Library":
        """Open (or create) the library at ``path`` and load it.

        Raises ``LibraryUnusable`` (an ``InputError``) when the file is not a
        Furitsuke library or is damaged (``reason == "corrupt"``), is held by
        another program (``"locked"``, after ``OPEN_TIMEOUT`` seconds), or was
        written by a newer Furitsuke (``"newer"``); its ``sources`` lists the
        BVH files it was built from, as far as they are known. Raises
        ``InputError`` when the file cannot be opened at all (its folder is
        missing or read-only, it is a folder).
        """
        path = Path(path)
        _check_file(path)
        conn = None
        try:
            conn = sqlite3.connect(str(path), isolation_level=None, check_same_thread=False, timeout=OPEN_TIMEOUT)
            conn.execute("PRAGMA foreign_keys = ON")
            tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
            if tables:
                _check_meta(path, conn, tables)
            # Only now, so that another program's database is never switched to WAL.
            conn.execute("PRAGMA journal_mode = WAL")
            conn.execute("PRAGMA synchronous = NORMAL")
            if not tables:
                # DDL is transactional in SQLite: the whole layout appears at once or not at all.
                conn.executescript(
                    "BEGIN IMMEDIATE;\n" + _SCHEMA
                    + f"INSERT OR IGNORE INTO meta (key, value) VALUES ('format', '{FORMAT}'),"
                    f" ('schema_version', '{SCHEMA_VERSION}'), ('library_uuid', '{uuid.uuid4().hex}'), ('revision', '0');\n"
                    "COMMIT;"
                )
                _retire_old_manifest(path, conn)
            else:
                _quick_check(path, conn)
            lib = cls(path, conn)
            lib._reload()
        except BaseException as err:
            if conn is not None:
                with contextlib.suppress(Exception):
                    conn.close()
            if isinstance(err, sqlite3.Error):
                raise _library_error(path, err, opening=True) from None
            raise
        lib._refresh_manifest()
        return lib

    def close(self) -> None:
        with self._lock:
            if self._conn is not None:
                self._conn.close()
                self._conn = None
                if self._identity is not None and not os.path.exists(self.path):
                    # Deleted while open: SQLite leaves its -wal/-shm behind, of no use without the file.
                    for s in ("-wal", "-shm"):
                        with contextlib.suppress(OSError):
                            os.unlink(self.path + s)

    def __enter__(self) -> "Library":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _db(self) -> sqlite3.Connection:
        if self._conn is None:
            raise ValueError("library is closed")
        return self._conn

    def _error(self, err: sqlite3.Error, *, writing: bool = False) -> InputError:
        return _library_error(self.path, err, writing=writing)

    @contextlib.contextmanager
    def _reading(self):
        """Hold the lock; an SQLite error while reading becomes the library's InputError."""
        with self._lock:
            try:
                yield self._db()
            except sqlite3.Error as err:
                raise self._error(err) from None

    @contextlib.contextmanager
    def _transaction(self, timeout: Optional[float] = None):
        """``BEGIN IMMEDIATE … COMMIT`` (rolled back if the block raises), waiting up
        to ``timeout`` s (default ``WRITE_TIMEOUT``) for another writer; SQLite
        errors become the library's ``InputError`` naming the library file."""
        timeout = WRITE_TIMEOUT if timeout is None else timeout
        with self._lock:
            db = self._db()
            try:
                db.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")
                try:
                    db.execute("BEGIN IMMEDIATE")
                finally:
                    db.execute(f"PRAGMA busy_timeout = {int(OPEN_TIMEOUT * 1000)}")
            except sqlite3.Error as err:
                raise self._error(err, writing=True) from None
            try:
                if _file_identity(self.path) != self._identity:
                    # SQLite would go on writing into the -wal of a file that is gone.
                    raise InputError(self.path, msg("library.replaced", "the library file was moved, replaced or "
                                                    "deleted while it was open, so nothing more can be saved in it; "
                                                    "open the library again"))
                yield db
                db.execute("COMMIT")
            except BaseException as err:
                if db.in_transaction:  # SQLite may already have rolled back (disk full)
                    with contextlib.suppress(sqlite3.Error):
                        db.execute("ROLLBACK")
                if isinstance(err, sqlite3.Error):
                    raise self._error(err, writing=True) from None
                raise

    # ---------------------------------------------------------------- revision
    @property
    def revision(self) -> str:
        """Changes whenever the segment set changes (also across processes)."""
        with self._reading() as db:
            meta = dict(db.execute("SELECT key, value FROM meta WHERE key IN ('library_uuid', 'revision')"))
        return f"{meta['library_uuid']}:{meta['revision']}"

    def _bump_revision(self) -> None:
        self._db().execute("UPDATE meta SET value = CAST(CAST(value AS INTEGER) + 1 AS TEXT) WHERE key = 'revision'")

    # ---------------------------------------------------------------- manifest
    @property
    def manifest_path(self) -> Path:
        """``<library>.sources.json``: the source files, kept beside the database."""
        return manifest_path(self.path)

    def _write_manifest(self, *, timeout: Optional[float] = None) -> None:
        """Rewrite the manifest from the takes table (best effort: the commit it
        follows already happened, so a failure here only leaves it behind)."""
        try:
            # The write lock orders manifest writers across processes, so an
            # older view never overwrites a newer one. Nothing is changed.
            with self._transaction(timeout) as db:
                rows = db.execute(
                    "SELECT t.id, t.path, t.sha256, t.bpm, t.tempo_user_given, t.mirrored,"
                    " MIN(s.id), COUNT(s.id) FROM takes t LEFT JOIN segments s ON s.take_id = t.id"
                    " GROUP BY t.id ORDER BY t.id"
                ).fetchall()
                meta = dict(db.execute("SELECT key, value FROM meta WHERE key IN ('library_uuid', 'revision')"))
                old = {e["path"]: e for e in (_read_manifest(self.manifest_path) or [])}
                sources = []
                for take_id, spath, sha, bpm, user_given, mirrored, first_id, n_seg in rows:
                    entry = {"path": spath, "sha256": sha, "bpm": float(bpm) if user_given else None,
                             "first_beat": None, "mirror": bool(mirrored)}
                    given = self._options.get((spath, sha)) or (
                        {k: old[spath].get(k) for k in ("bpm", "first_beat")}
                        if spath in old and old[spath].get("sha256") == sha else None)
                    if given:
                        entry.update({k: given.get(k) for k in ("bpm", "first_beat")})
                    entry.update(take_id=int(take_id), first_segment_id=None if first_id is None else int(first_id),
                                 n_segments=int(n_seg))
                    sources.append(entry)
                doc = {"format": MANIFEST_FORMAT, "version": 1, "library_uuid": meta.get("library_uuid"),
                       "revision": meta.get("revision"), "sources": sources}
                _remove_stale_temporaries(self.manifest_path)
                # One source per line, readable; json's C encoder (indent= would use the slow one).
                head = json.dumps({k: v for k, v in doc.items() if k != "sources"})[:-1]
                text = head + ', "sources": [\n' + ",\n".join(json.dumps(e) for e in sources) + "\n]}\n"
                with replacing(self.manifest_path, suffix=".tmp") as tmp:
                    tmp.write_text(text, encoding="utf-8")
            self.manifest_problem = None
        except (OSError, InputError) as err:
            self.manifest_problem = str(err)

    def _refresh_manifest(self) -> None:
        """Bring a manifest left behind (a crash between a commit and its
        manifest, or a library older than manifests) up to date, if that can
        be done without waiting."""
        try:
            with self._reading() as db:
                meta = dict(db.execute("SELECT key, value FROM meta WHERE key IN ('library_uuid', 'revision')"))
                has_takes = db.execute("SELECT 1 FROM takes LIMIT 1").fetchone() is not None
        except InputError:
            return
        doc = _read_manifest_doc(self.manifest_path)
        current = doc is not None and (doc.get("library_uuid"), doc.get("revision")) == (
            meta.get("library_uuid"), meta.get("revision"))
        if not current and (has_takes or doc is not None):
            self._write_manifest(timeout=0.0)

    # ------------------------------------------------------------------ import
    def import_paths(
        self,
        paths,
        *,
        bpm: Optional[float] = None,
        first_beat: Optional[float] = None,
        mirror: bool = True,
        progress: Optional[Progress] = None,
    ) -> ImportReport:
        """Import BVH files and folders (recursive ``*.bvh``, any case).

        Each file is one transaction. A file whose content hash is already in
        the library is ``unchanged``; a known path with new content replaces
        its old take. A file that cannot be read or retargeted is ``refused``
        with the reason and never stops the others. ``bpm``/``first_beat``
        (seconds) override the motion tempo of every file given. A problem of
        the library itself (disk full, locked, damaged) raises ``InputError``
        naming the library; the files committed before it stay in.
        """
        progress = progress or NULL
        report = ImportReport()
        files, missing = find_bvh_files(paths if isinstance(paths, (list, tuple)) else [paths])
        report.refused.extend(missing)
        n = len(files)
        for i, path in enumerate(files):
            progress.update(i / max(n, 1), f"importing {path.name}")
            self._import_file(path, report, bpm=bpm, first_beat=first_beat, mirror=mirror)
        self._refresh_manifest()
        progress.update(1.0, "done")
        return report

    def _import_file(self, path, report: ImportReport, *, bpm=None, first_beat=None, mirror=True,
                     ids: Optional[dict] = None) -> Optional[str]:
        """Import one BVH file into ``report`` (``ids``: see ``add_take``); the file's SHA-256 if it was read."""
        from .retarget import load_canonical_with_info

        spath = os.path.abspath(path)  # takes are known by absolute path
        try:
            sha = file_sha256(path)
        except OSError as err:
            report.refused.append((spath, msg("file.cannot_read", "cannot read: {reason}",
                                              reason=err.strerror or err)))
            return None
        if self._has_content(sha):
            report.unchanged.append(spath)
            return sha
        try:
            motion, rinfo = load_canonical_with_info(path)
            info = self.add_take(motion, spath, sha256=sha, bpm=bpm, first_beat=first_beat, mirror=mirror,
                                 _ids=ids)
        except (Cancelled, KeyboardInterrupt):
            raise
        except InputError as err:
            if err.path == self.path:
                raise  # the library itself failed (disk full, locked): not this file's fault
            report.refused.append((spath, err.problem))
            return sha
        except sqlite3.Error as err:
            raise self._error(err) from None
        except Exception as err:  # a file the reader did not foresee must not stop the others
            report.refused.append((spath, msg("import.failed", "cannot import ({error})",
                                              error=f"{type(err).__name__}: {err}")))
            return sha
        report.imported.append(spath)
        report.warnings.extend(rinfo.warnings)  # what reading repaired, e.g. more frames than the header said
        if info.warning:
            report.warnings.append(info.warning)
        return sha

    def _has_content(self, sha: str) -> bool:
        """Whether a take with these file bytes is stored (under any path)."""
        with self._reading() as db:
            row = db.execute("SELECT 1 FROM takes WHERE sha256 = ? LIMIT 1", (sha,)).fetchone()
        return row is not None

    def add_take(
        self,
        motion: Motion,
        source_path,
        *,
        sha256: Optional[str] = None,
        bpm: Optional[float] = None,
        first_beat: Optional[float] = None,
        mirror: bool = True,
        _ids: Optional[dict] = None,
    ) -> TakeInfo:
        """Analyse and store one canonical take in one transaction.

        A take already stored under ``source_path`` is replaced (its segments
        get new ids). ``sha256`` defaults to a hash of the motion's data.
        Raises ``InputError`` when the take is too short for one 4-beat segment.
        ``_ids`` (``rebuild``): ``{"take_id", "first_segment_id", "n_segments"}``
        the take had before; they are reused when the analysis gives the same
        number of segments and the ids are free.
        """
        if motion.skeleton is not CANONICAL and motion.skeleton.names != CANONICAL.names:
            raise ValueError("add_take needs a canonical motion (engine.retarget.load_canonical)")
        source_path = str(source_path)
        if sha256 is None:
            h = hashlib.sha256()
            h.update(np.ascontiguousarray(motion.root_pos).tobytes())
            h.update(np.ascontiguousarray(motion.local_rot).tobytes())
            h.update(repr(float(motion.fps)).encode())
            sha256 = h.hexdigest()

        t0 = time.perf_counter()
        pos = motion.world_positions()
        tempo = estimate_tempo(motion, bpm=bpm, first_beat=first_beat, source=source_path, positions=pos)
        cuts = cut_segments(tempo)
        t1 = time.perf_counter()
        if not cuts:
            raise InputError(
                source_path,
                msg("library.take_too_short", "too short for one 4-beat segment at {bpm:.0f} BPM "
                    "({frames} frames at {fps:g} fps)", bpm=tempo.bpm, frames=motion.n_frames, fps=motion.fps),
            )
        spans = [(a, b) for a, b, _ in cuts]
        parts = [feat.take_features(motion, spans, positions=pos)]
        if mirror:
            parts.append(feat.mirror_features(parts[0]))
        t2 = time.perf_counter()
        matrix = np.concatenate([_pack(p) for p in parts], axis=0)
        intensities = np.concatenate([p["intensity"] for p in parts])
        n_seg = len(matrix)

        root32 = np.ascontiguousarray(motion.root_pos, dtype=np.float32)
        rot32 = np.ascontiguousarray(motion.local_rot, dtype=np.float32)
        with self._transaction() as db:
            db.execute("DELETE FROM takes WHERE path = ?", (source_path,))
            take_key, seg_key = _reusable_ids(db, _ids, n_seg)
            cur = db.execute(
                "INSERT INTO takes (id, path, sha256, fps, n_frames, bpm, tempo_confidence, tempo_uncertain,"
                " tempo_user_given, mirrored, warning, root_pos, local_rot, imported_at)"
                " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (take_key, source_path, sha256, float(motion.fps), int(motion.n_frames), float(tempo.bpm),
                 float(tempo.confidence), int(tempo.uncertain), int(tempo.user_given), int(bool(mirror)),
                 tempo.warning, root32.tobytes(), rot32.tobytes(), time.time()),
            )
            take_id = int(cur.lastrowid)
            rows = []
            for m, mirrored in enumerate([False, True][: len(parts)]):
                for i, (a, b, beats) in enumerate(cuts):
                    rows.append((None if seg_key is None else seg_key + len(rows), take_id, i, int(mirrored), a, b,
                                 np.asarray(beats, dtype=np.float64).tobytes(),
                                 float(intensities[m * len(cuts) + i])))
            db.executemany(
                "INSERT INTO segments (id, take_id, idx, mirrored, start_frame, end_frame, beat_frames, intensity)"
                " VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                rows,
            )
            db.execute(
                "INSERT INTO take_features (take_id, n_segments, width, data) VALUES (?, ?, ?, ?)",
                (take_id, n_seg, FEATURE_WIDTH, matrix.astype(np.float32).tobytes()),
            )
            self._bump_revision()
        self._motion_cache.clear()
        self._options[(source_path, sha256)] = {"bpm": bpm, "first_beat": first_beat}
        self._write_manifest()
        t3 = time.perf_counter()
        self.timings["tempo"] += t1 - t0
        self.timings["features"] += t2 - t1
        self.timings["db"] += t3 - t2
        return TakeInfo(take_id, source_path, sha256, float(motion.fps), int(motion.n_frames), float(tempo.bpm),
                        float(tempo.confidence), bool(tempo.uncertain), n_seg, tempo.warning)

    def remove_take(self, take_id: int) -> None:
        with self._transaction() as db:
            db.execute("DELETE FROM takes WHERE id = ?", (int(take_id),))
            self._bump_revision()
        self._motion_cache.pop(int(take_id), None)
        self._write_manifest()

    # ------------------------------------------------------------------- reads
    def _refresh(self) -> None:
        """Reload segments and features if the revision changed (thread-safe)."""
        with self._lock:
            if self.revision != self._cache_rev:
                self._reload()

    def _reload(self) -> None:
        """Load every segment and feature. A damaged file raises ``LibraryUnusable``
        (``corrupt``) here, at open or at the first read after another
        process changed it, never later from some other query."""
        try:
            self._load()
        except (ValueError, KeyError, IndexError) as err:  # blobs of the wrong size, rows without their take
            raise LibraryUnusable(
                self.path, msg("library.disagree", "the library is damaged (its segments and features disagree: "
                               "{error}); rebuild it from its source BVH files", error=err),
                "corrupt", known_sources(self.path)) from None

    def _load(self) -> None:
        with self._reading() as db:
            db.execute("BEGIN")  # one consistent snapshot for all reads below
            try:
                takes = db.execute(
                    "SELECT t.id, t.path, t.sha256, t.fps, t.n_frames, t.bpm, t.tempo_confidence, t.tempo_uncertain,"
                    " t.warning, (SELECT COUNT(*) FROM segments s WHERE s.take_id = t.id) FROM takes t ORDER BY t.id"
                ).fetchall()
                segs = db.execute(
                    "SELECT id, take_id, idx, mirrored, start_frame, end_frame, beat_frames, intensity"
                    " FROM segments ORDER BY id"
                ).fetchall()
                blobs = db.execute("SELECT take_id, n_segments, width, data FROM take_features").fetchall()
                rev = dict(db.execute("SELECT key, value FROM meta WHERE key IN ('library_uuid', 'revision')"))
            finally:
                if db.in_transaction:
                    db.execute("COMMIT")
            rev = f"{rev['library_uuid']}:{rev['revision']}"
        self._takes = [
            TakeInfo(int(r[0]), r[1], r[2], float(r[3]), int(r[4]), float(r[5]), float(r[6]), bool(r[7]), int(r[9]), r[8])
            for r in takes
        ]
        take_by_id = {t.id: t for t in self._takes}
        N = len(segs)
        ids = np.fromiter((s[0] for s in segs), dtype=np.int64, count=N)
        take = np.fromiter((s[1] for s in segs), dtype=np.int64, count=N)
        index = np.fromiter((s[2] for s in segs), dtype=np.int64, count=N)
        mirrored = np.fromiter((s[3] for s in segs), dtype=bool, count=N)
        intensity = np.fromiter((s[7] for s in segs), dtype=np.float64, count=N)

        # Features: per-take matrices, stored in segment-id order of that take.
        mats = {int(t): np.frombuffer(d, dtype=np.float32).reshape(n, w) for t, n, w, d in blobs}
        if N:
            # Segment ids of one take are contiguous in insertion order, so
            # stacking take matrices by each take's first segment gives row order.
            first_row = {}
            for r, t in enumerate(take):
                first_row.setdefault(int(t), r)
            order = sorted(mats, key=lambda t: first_row.get(t, 1 << 62))
            M = np.concatenate([mats[t] for t in order if t in first_row], axis=0)
            if len(M) != N:
                raise ValueError(f"{len(M)} feature rows for {N} segments")
        else:
            M = np.zeros((0, FEATURE_WIDTH), dtype=np.float32)

        # Relations as rows: twin (same take and index, other mirroring) and successor.
        key_to_row = {(int(t), int(i), bool(m)): r for r, (t, i, m) in enumerate(zip(take, index, mirrored))}
        mirror_row = np.array([key_to_row.get((int(t), int(i), not m), -1) for t, i, m in zip(take, index, mirrored)],
                              dtype=np.int64)
        next_row = np.array([key_to_row.get((int(t), int(i) + 1, bool(m)), -1) for t, i, m in zip(take, index, mirrored)],
                            dtype=np.int64)
        intensity_norm = feat.rank_normalise(intensity)

        def col(name):
            a, b, shape = _COLUMNS[name]
            return M[:, a:b].reshape((N,) + shape)

        self._features = feat.SegmentFeatures(
            intensity=intensity,
            intensity_norm=intensity_norm,
            eig_vecs=np.ascontiguousarray(col("eig_vecs")),
            eig_vals=np.ascontiguousarray(col("eig_vals")),
            first_dir=np.ascontiguousarray(col("first_dir")),
            last_dir=np.ascontiguousarray(col("last_dir")),
            first_vel=np.ascontiguousarray(col("first_vel")),
            last_vel=np.ascontiguousarray(col("last_vel")),
            take=take,
            index=index,
            mirrored=mirrored,
            mirror_row=mirror_row,
            next_row=next_row,
        )
        self._segments = [
            Segment(
                id=int(s[0]), take_id=int(s[1]), source_path=take_by_id[int(s[1])].path, index=int(s[2]),
                start_frame=int(s[4]), end_frame=int(s[5]), beat_frames=np.frombuffer(s[6], dtype=np.float64),
                mirrored=bool(s[3]), mirror_of=int(ids[mirror_row[r]]) if mirror_row[r] >= 0 else None,
                next_id=int(ids[next_row[r]]) if next_row[r] >= 0 else None,
                intensity=float(s[7]), intensity_norm=float(intensity_norm[r]), fps=take_by_id[int(s[1])].fps,
            )
            for r, s in enumerate(segs)
        ]
        self._ids = ids
        self._row = {int(i): r for r, i in enumerate(ids)}
        self._cache_rev = rev

    @property
    def takes(self) -> list[TakeInfo]:
        self._refresh()
        return list(self._takes)

    @property
    def segments(self) -> list[Segment]:
        self._refresh()
        return self._segments

    @property
    def ids(self) -> np.ndarray:
        """Segment id of each row, ``(N,) int64``."""
        self._refresh()
        return self._ids

    @property
    def features(self) -> feat.SegmentFeatures:
        self._refresh()
        return self._features

    def __len__(self) -> int:
        return len(self.ids)

    def row(self, seg_id: int) -> int:
        self._refresh()
        try:
            return self._row[int(seg_id)]
        except KeyError:
            raise KeyError(f"no segment with id {seg_id} in {self.path}") from None

    def segment(self, seg_id: int) -> Segment:
        return self.segments[self.row(seg_id)]

    def take(self, take_id: int) -> TakeInfo:
        for t in self.takes:
            if t.id == int(take_id):
                return t
        raise KeyError(f"no take with id {take_id} in {self.path}")

    def take_motion(self, take_id: int) -> Motion:
        """The stored canonical motion of a take (float32 precision)."""
        take_id = int(take_id)
        m = self._motion_cache.get(take_id)
        if m is not None:
            return m
        with self._reading() as db:
            row = db.execute(
                "SELECT fps, n_frames, root_pos, local_rot FROM takes WHERE id = ?", (take_id,)
            ).fetchone()
        if row is None:
            raise KeyError(f"no take with id {take_id} in {self.path}")
        fps, F, root, rot = row
        J = CANONICAL.n_joints
        try:
            m = Motion(
                skeleton=CANONICAL,
                root_pos=np.frombuffer(root, dtype=np.float32).reshape(F, 3).astype(np.float64),
                local_rot=np.frombuffer(rot, dtype=np.float32).reshape(F, J, 4).astype(np.float64),
                fps=float(fps),
            )
        except (TypeError, ValueError) as err:
            raise LibraryUnusable(self.path, msg("library.take_unreadable", "the library is damaged (the motion of "
                                                 "take {take} is unreadable: {error}); rebuild it from its source "
                                                 "BVH files", take=take_id, error=err), "corrupt",
                                  known_sources(self.path)) from None
        if len(self._motion_cache) > 16:
            self._motion_cache.pop(next(iter(self._motion_cache)))
        self._motion_cache[take_id] = m
        return m

    def segment_motion(self, seg_id: int) -> tuple[Motion, np.ndarray]:
        """Canonical motion of one segment (mirrored if it is) and its beat times (5,),
        seconds from its first frame (``[0] == 0``, ``[4] == duration``)."""
        seg = self.segment(seg_id)
        m = self.take_motion(seg.take_id).slice(seg.start_frame, seg.end_frame)
        if seg.mirrored:
            m = mirror_motion(m)
        beats = (np.asarray(seg.beat_frames, dtype=np.float64) - seg.start_frame) / seg.fps
        beats[0], beats[-1] = 0.0, m.duration
        return m, beats

    # ------------------------------------------------------------ derived data
    def store_array(self, name: str, key: str, array) -> None:
        """Keep a derived array (e.g. a successor table for ``revision``) in the library file."""
        a = np.ascontiguousarray(array)
        if a.dtype == object:
            raise ValueError("store_array takes numeric arrays only")
        with self._transaction() as db:
            db.execute(
                "INSERT OR REPLACE INTO arrays (name, key, dtype, shape, data) VALUES (?, ?, ?, ?, ?)",
                (str(name), str(key), a.dtype.str, ",".join(map(str, a.shape)), a.tobytes()),
            )

    def load_array(self, name: str, key: str) -> Optional[np.ndarray]:
        with self._reading() as db:
            row = db.execute(
                "SELECT dtype, shape, data FROM arrays WHERE name = ? AND key = ?", (str(name), str(key))
            ).fetchone()
        if row is None:
            return None
        dtype, shape, data = row
        shape = tuple(int(s) for s in shape.split(",")) if shape else ()
        return np.frombuffer(data, dtype=np.dtype(dtype)).reshape(shape).copy()

    # --------------------------------------------------------------- summaries
    def info(self) -> dict:
        """The ``library info --json`` object."""
        takes = self.takes
        return {
            "path": self.path,
            "takes": len(takes),
            "segments": len(self),
            "seconds": float(sum(t.duration for t in takes)),
            "files": [
                {
                    "path": t.path,
                    "bpm": round(t.bpm, 2),
                    "tempo_confidence": round(t.tempo_confidence, 3),
                    "tempo_uncertain": t.tempo_uncertain,
                    "segments": t.n_segments,
                    "fps": t.fps,
                    "frames": t.n_frames,
                }
                for t in takes
            ],
        }


# ------------------------------------------------------------- file checks
def _check_place(path: Path) -> None:
    """Refusals that no rebuild can fix: a folder in the way, a missing folder."""
    if path.is_dir():
        raise InputError(path, msg("library.folder", "is a folder, not a library file; choose a file name such "
                                   "as motions.sqlite"))
    if not path.parent.is_dir():
        raise InputError(path, msg("library.no_folder", "the folder for the library does not exist"))


def _check_file(path: Path) -> None:
    """Before SQLite sees it: refuse what is plainly not a library (SQLite would
    call a text file "not a database" at best, and an empty one a new library)."""
    _check_place(path)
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


def _check_meta(path: Path, conn: sqlite3.Connection, tables: set) -> None:
    """Refuse another program's database and a library from a newer Furitsuke."""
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
    if version > SCHEMA_VERSION:
        raise LibraryUnusable(
            path,
            msg("library.newer", "was written by a newer Furitsuke (library schema version {version}; this one "
                "reads up to {ours}); update Furitsuke to open it, or rebuild it from its BVH files with this version",
                version=version, ours=SCHEMA_VERSION),
            "newer", known_sources(path))


def _quick_check(path: Path, conn: sqlite3.Connection) -> None:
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


def _library_error(path, err: sqlite3.Error, *, opening: bool = False, writing: bool = False) -> InputError:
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


def _file_identity(path) -> Optional[tuple[int, int]]:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_dev, st.st_ino


# ---------------------------------------------------------------- manifest
def _retire_old_manifest(path: Path, conn: sqlite3.Connection) -> None:
    """A new library where another one was (deleted, or lost): keep that one's
    manifest under another name rather than overwrite its list of sources."""
    mpath = manifest_path(path)
    doc = _read_manifest_doc(mpath)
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


def _read_manifest_doc(mpath) -> Optional[dict]:
    try:
        doc = json.loads(Path(mpath).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or doc.get("format") != MANIFEST_FORMAT or not isinstance(doc.get("sources"), list):
        return None
    return doc


def _read_manifest(mpath) -> Optional[list[dict]]:
    """The manifest's source entries (each with at least a ``path``), or None when it is missing or unreadable."""
    doc = _read_manifest_doc(mpath)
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


def _remove_stale_temporaries(mpath: Path) -> None:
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


def _known_entries(path) -> list[dict]:
    entries = _read_manifest(manifest_path(path))
    if entries:
        return entries
    if not Path(path).is_file():
        return []
    return _table_entries(Path(path))


def known_sources(path) -> list[str]:
    """The BVH files the library at ``path`` was built from, as far as they are known
    (from its manifest, else from whatever of its takes table can be read)."""
    return [e["path"] for e in _known_entries(path)]


def _reusable_ids(db: sqlite3.Connection, ids: Optional[dict], n_seg: int) -> tuple[Optional[int], Optional[int]]:
    """(take id, first segment id) to insert with, when a rebuild can give a take back its old ids."""
    if not ids:
        return None, None
    try:
        take_id, first, n = int(ids["take_id"]), int(ids["first_segment_id"]), int(ids["n_segments"])
    except (KeyError, TypeError, ValueError):
        return None, None
    if n != n_seg or take_id <= 0 or first <= 0:
        return None, None
    if db.execute("SELECT 1 FROM takes WHERE id = ?", (take_id,)).fetchone():
        return None, None
    if db.execute("SELECT 1 FROM segments WHERE id BETWEEN ? AND ?", (first, first + n - 1)).fetchone():
        return None, None
    return take_id, first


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


def rebuild(path, sources=None, *, progress: Optional[Progress] = None) -> tuple["Library", ImportReport]:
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
    progress = progress or NULL
    path = Path(path)
    _check_place(path)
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
    known = _known_entries(path)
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
            with new._transaction() as db:
                db.execute("INSERT INTO sqlite_sequence (name, seq) VALUES ('takes', ?), ('segments', ?)",
                           (top_take, top_seg))
        n = len(entries)
        for i, e in enumerate(entries):
            p = Path(e["path"])
            progress.update(0.98 * i / max(n, 1), f"importing {p.name}")
            if not p.is_file():
                report.refused.append((str(p), msg("rebuild.missing_source", "no such file (moved or deleted?); "
                                                   "give its folder to rebuild with --from FOLDER, or import it "
                                                   "again later")))
                continue
            sha = new._import_file(p, report, bpm=e.get("bpm"), first_beat=e.get("first_beat"),
                                   mirror=bool(e.get("mirror", True)),
                                   ids={k: e.get(k) for k in ("take_id", "first_segment_id", "n_segments")})
            if sha and e.get("sha256") and sha != e["sha256"]:
                report.warnings.append(msg("rebuild.source_changed", "{path}: changed since it was imported into "
                                           "the library (its new content is used)", path=p))
        new._refresh_manifest()
        new.close()
        progress.update(0.99, "replacing the library")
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
    progress.update(1.0, "done")
    return lib, report


def _pack(parts: dict[str, np.ndarray]) -> np.ndarray:
    """Features of n segments as one ``(n, FEATURE_WIDTH)`` float32 matrix."""
    n = len(parts["intensity"])
    out = np.empty((n, FEATURE_WIDTH), dtype=np.float32)
    for name, (a, b, _) in _COLUMNS.items():
        out[:, a:b] = np.asarray(parts[name], dtype=np.float32).reshape(n, b - a)
    return out
