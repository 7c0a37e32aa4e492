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

The analysis of a take (tempo, 4-count cuts, features, mirrored twins) is
the pure ``analyse_take`` (``engine.library.take_analysis``); ``add_take`` stores
what it returns. Importing files (``import_paths``, ``ImportReport``) lives in
``engine.library.importing``, fixing a take's tempo (``recut_take``) in
``engine.library.recut``; ``Library`` takes those methods from there.

Beside the database, ``<library>.sources.json`` (the *manifest*, written
atomically after each committed import or removal) lists the motion files the
library was built from, with their options (tempo, mirroring, the PMX/PMD model a
VMD was read on) and ids, so a damaged library can
still say what it was made of and ``rebuild`` can make it again, keeping the
segment ids a project refers to. ``Library.open`` refuses a file it cannot use
with ``LibraryUnusable`` (reason ``corrupt``, ``locked`` or ``newer``), never
with a raw SQLite error and never later from some random query. Those checks,
the manifest's reading live in ``engine.library.repair``, ``rebuild`` in
``engine.library.rebuild``.
"""
from __future__ import annotations

import contextlib
import logging
import os
import sqlite3
import threading
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from engine.library import features as feat
from engine.errors import InputError, LibraryUnusable
from engine.hashing import array_digest
from engine.library.repair import (
    FORMAT,
    check_file,
    check_meta,
    file_identity,
    known_sources,
    library_error,
    quick_check,
    read_manifest_doc,
    retire_old_manifest,
)
from engine.library.importing import LibraryImport
from engine.library.manifest import LibraryManifest
from engine.library.motion_tempo import MotionTempo
from engine.library.recut import TakeRecut
from engine.library.take_listing import NOTES_TABLE, read_notes, take_entry, tempo_notes, write_notes
from engine.library.take_analysis import FEATURE_COLUMNS, FEATURE_WIDTH, analyse_take, pack_features
from engine.motion.skeleton import CANONICAL, Motion, mirror as mirror_motion
from engine.messages import msg

# 2: the "moves" signature (features.FEATURE_SHAPES["traj"]) joined the feature
# columns; a version-1 library is migrated at open (``_migrate_features``).
SCHEMA_VERSION = 2
_log = logging.getLogger("furitsuke.engine.library")

# How long SQLite waits for another connection's lock. At open it is short: a
# library held by another program must give a clear message, not a frozen
# editor. A write waits longer, for another Furitsuke's import transaction (a
# file's transaction lasts milliseconds, so this only matters for a stuck one).
OPEN_TIMEOUT = 2.0
WRITE_TIMEOUT = 30.0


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
""" + NOTES_TABLE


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




class Library(LibraryImport, TakeRecut, LibraryManifest):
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
        self._identity = file_identity(self.path)  # to notice the file being deleted or replaced while open
        self.created = False  # whether ``open`` made this library's file (see ``close_discarding_if_unused``)
        self._retired_manifest: Optional[Path] = None  # where ``open`` moved a deleted library's manifest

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
        check_file(path)
        existed = os.path.lexists(path)
        conn = None
        retired = None
        try:
            conn = sqlite3.connect(str(path), isolation_level=None, check_same_thread=False, timeout=OPEN_TIMEOUT)
            conn.execute("PRAGMA foreign_keys = ON")
            tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
            if tables:
                check_meta(path, conn, tables, SCHEMA_VERSION)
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
                retired = retire_old_manifest(path, conn)
            else:
                quick_check(path, conn)
            lib = cls(path, conn)
            lib.created, lib._retired_manifest = not existed and not tables, retired
            if tables:
                lib._migrate_features()
            lib._reload()
        except BaseException as err:
            if conn is not None:
                with contextlib.suppress(Exception):
                    conn.close()
            if isinstance(err, sqlite3.Error):
                raise library_error(path, err, opening=True) from None
            raise
        lib.refresh_manifest()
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

    def close_discarding_if_unused(self) -> bool:
        """Close; and when ``open`` created the file and it still holds no take (an
        import that refused every file), remove it, its ``-wal``/``-shm``/``-journal``
        and its manifest, and put back the manifest of a deleted library that
        ``open`` had moved aside: the folder is left as it was. Kept when another
        connection has it open (it may be about to store a take). True if removed."""
        with self._lock:
            if self._conn is None or not self.created:
                self.close()
                return False
            db = self._conn
            try:
                empty = db.execute("SELECT 1 FROM takes LIMIT 1").fetchone() is None
                # Leaving WAL needs every other connection gone: SQLite refuses it otherwise.
                empty = empty and db.execute("PRAGMA journal_mode = DELETE").fetchone()[0].lower() == "delete"
            except sqlite3.Error:
                empty = False
            self.close()
            if not empty:
                return False
            for s in ("", "-wal", "-shm", "-journal"):
                with contextlib.suppress(OSError):
                    os.unlink(self.path + s)
            mine = read_manifest_doc(self.manifest_path)
            if mine is not None and not mine.get("sources"):
                with contextlib.suppress(OSError):
                    os.unlink(self.manifest_path)
            if self._retired_manifest is not None and not self.manifest_path.exists():
                with contextlib.suppress(OSError):
                    os.replace(self._retired_manifest, self.manifest_path)
            return True

    def __enter__(self) -> "Library":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _db(self) -> sqlite3.Connection:
        if self._conn is None:
            raise ValueError("library is closed")
        return self._conn

    def _error(self, err: sqlite3.Error, *, writing: bool = False) -> InputError:
        return library_error(self.path, err, writing=writing)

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
                if file_identity(self.path) != self._identity:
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

    def _migrate_features(self) -> None:
        """Bring an older library's feature columns up to ``SCHEMA_VERSION``: every
        take's features are computed again from its stored canonical motion and
        segment cuts, in one transaction (segment ids do not change, so projects
        still point at the same moves). Nothing happens for a current library."""
        with self._reading() as db:
            version = int(dict(db.execute("SELECT key, value FROM meta"))["schema_version"])
        if version >= SCHEMA_VERSION:
            return
        _log.info("migrating %s from library schema %d to %d", self.path, version, SCHEMA_VERSION)
        with self._transaction() as db:
            takes = [int(r[0]) for r in db.execute("SELECT id FROM takes ORDER BY id")]
            for take_id in takes:
                segs = db.execute("SELECT idx, mirrored, start_frame, end_frame, beat_frames FROM segments"
                                  " WHERE take_id = ? ORDER BY id", (take_id,)).fetchall()
                if not segs:
                    continue
                self._motion_cache.pop(take_id, None)
                motion = self.take_motion(take_id)
                originals = sorted({(int(i), int(a), int(b), bytes(bf)) for i, m, a, b, bf in segs if not m})
                spans = [(a, b) for _, a, b, _ in originals]
                beats = [np.frombuffer(bf, dtype=np.float64) for *_, bf in originals]
                f = feat.take_features(motion, spans, beats=beats)
                fm = feat.mirror_features(f) if any(m for _, m, *_ in segs) else None
                where = {(i, False): n for n, (i, *_) in enumerate(originals)}
                where.update({(i, True): n for n, (i, *_) in enumerate(originals)})
                packed = {False: pack_features(f), True: None if fm is None else pack_features(fm)}
                matrix = np.stack([packed[bool(m)][where[(int(i), bool(m))]] for i, m, *_ in segs])
                db.execute("UPDATE take_features SET n_segments = ?, width = ?, data = ? WHERE take_id = ?",
                           (len(matrix), FEATURE_WIDTH, matrix.astype(np.float32).tobytes(), take_id))
            db.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION),))
            self._bump_revision()

    # ---------------------------------------------------------------- revision
    @property
    def revision(self) -> str:
        """Changes whenever the segment set changes (also across processes)."""
        with self._reading() as db:
            meta = dict(db.execute("SELECT key, value FROM meta WHERE key IN ('library_uuid', 'revision')"))
        return f"{meta['library_uuid']}:{meta['revision']}"

    def _bump_revision(self) -> None:
        self._db().execute("UPDATE meta SET value = CAST(CAST(value AS INTEGER) + 1 AS TEXT) WHERE key = 'revision'")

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
        _tempo: Optional[MotionTempo] = None,
        _read_with: Optional[dict] = None,
    ) -> TakeInfo:
        """Analyse and store one canonical take in one transaction.

        A take already stored under ``source_path`` is replaced (its segments
        get new ids). ``sha256`` defaults to a hash of the motion's data.
        Raises ``InputError`` when the take is too short for one 4-beat segment.
        ``_ids`` (``rebuild``): ``{"take_id", "first_segment_id", "n_segments"}``
        the take had before; they are reused when the analysis gives the same
        number of segments and the ids are free. ``_read_with`` (import): the read
        options the file was read with (``{"model": path}``), kept in the manifest.
        """
        if motion.skeleton is not CANONICAL and motion.skeleton.names != CANONICAL.names:
            raise ValueError("add_take needs a canonical motion (engine.formats.takes.load_canonical)")
        source_path = str(source_path)
        if sha256 is None:
            sha256 = array_digest(motion.root_pos, motion.local_rot, motion.fps)

        t0 = time.perf_counter()
        analysis = analyse_take(motion, bpm=bpm, first_beat=first_beat, mirror=mirror, source=source_path,
                                tempo=_tempo)
        tempo, cuts, matrix, intensities = analysis.tempo, analysis.cuts, analysis.features, analysis.intensity
        n_seg = len(matrix)
        t2 = time.perf_counter()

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
            for m, mirrored in enumerate([False, True][: n_seg // len(cuts)]):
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
            write_notes(db, take_id, tempo_notes(tempo, _read_with))  # what was guessed, for the listing
            self._bump_revision()
        self._motion_cache.clear()
        self._options[(source_path, sha256)] = {"bpm": bpm, "first_beat": first_beat, **(_read_with or {})}
        self._write_manifest()
        t3 = time.perf_counter()
        self.timings["tempo"] += analysis.tempo_seconds
        self.timings["features"] += t2 - t0 - analysis.tempo_seconds
        self.timings["db"] += t3 - t2
        return TakeInfo(take_id, source_path, sha256, float(motion.fps), int(motion.n_frames), float(tempo.bpm),
                        float(tempo.confidence), bool(tempo.uncertain), n_seg, tempo.warning)


    def continue_ids_after(self, take_id: int, segment_id: int) -> None:
        """New takes and segments get ids above these (``rebuild``: an id not given
        back must not take one another file is about to get back)."""
        with self._transaction() as db:
            db.execute("INSERT INTO sqlite_sequence (name, seq) VALUES ('takes', ?), ('segments', ?)",
                       (int(take_id), int(segment_id)))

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
            a, b, shape = FEATURE_COLUMNS[name]
            return M[:, a:b].reshape((N,) + shape)

        self._features = feat.SegmentFeatures(
            intensity=intensity,
            intensity_norm=intensity_norm,
            eig_vecs=np.ascontiguousarray(col("eig_vecs")),
            eig_vals=np.ascontiguousarray(col("eig_vals")),
            traj=np.ascontiguousarray(col("traj")),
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

    def rows(self, seg_ids) -> list[int]:
        """:meth:`row` of each of ``seg_ids``, the library's revision read once (a plan looks up
        hundreds: each :meth:`row` asks the file whether it changed)."""
        self._refresh()
        try:
            return [self._row[int(i)] for i in seg_ids]
        except KeyError as err:
            raise KeyError(f"no segment with id {err.args[0]} in {self.path}") from None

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
        self.store_arrays(key, {name: array})

    def store_arrays(self, key: str, arrays: dict) -> None:
        """Keep derived arrays ``{name: array}`` under one ``key``, all or none (one transaction)."""
        rows = [np.ascontiguousarray(a) for a in arrays.values()]
        if any(a.dtype == object for a in rows):
            raise ValueError("store_array takes numeric arrays only")
        with self._transaction() as db:
            db.executemany(
                "INSERT OR REPLACE INTO arrays (name, key, dtype, shape, data) VALUES (?, ?, ?, ?, ?)",
                [(str(n), str(key), a.dtype.str, ",".join(map(str, a.shape)), a.tobytes()) for n, a in zip(arrays, rows)],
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
    def take_notes(self) -> dict[int, dict]:
        """What was guessed for each take at its import, ``{take id: notes}`` (``take_listing``)."""
        with self._reading() as db:
            return read_notes(db)

    def listing(self, take_ids=None) -> list[dict]:
        """Every take (or those of ``take_ids``) with what was guessed for it (``take_listing.take_entry``)."""
        notes = self.take_notes()
        return [take_entry(t, notes.get(t.id)) for t in self.takes if take_ids is None or t.id in take_ids]

    def info(self) -> dict:
        """The ``library info --json`` object; ``takes_listed``: each take with what was guessed for it."""
        takes = self.takes
        notes = self.take_notes()
        return {
            "path": self.path,
            "takes": len(takes),
            "segments": len(self),
            "seconds": float(sum(t.duration for t in takes)),
            "files": [
                {
                    "id": t.id,  # what ``furitsuke export --db LIB --take ID`` takes
                    "path": t.path,
                    "bpm": round(t.bpm, 2),
                    "tempo_confidence": round(t.tempo_confidence, 3),
                    "tempo_uncertain": t.tempo_uncertain,
                    "segments": t.n_segments,
                    "fps": t.fps,
                    "frames": t.n_frames,
                    "guessed": take_entry(t, notes.get(t.id)),
                }
                for t in takes
            ],
        }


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
