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
"""
from __future__ import annotations

import hashlib
import os
import sqlite3
import threading
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Optional

import numpy as np

from . import features as feat
from .errors import Cancelled, InputError
from .motion_beats import cut_segments, estimate_tempo
from .progress import NULL, Progress
from .skeleton import CANONICAL, Motion, mirror as mirror_motion

SCHEMA_VERSION = 1
FORMAT = "furitsuke-library"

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
        else:
            missing.append((str(p), "no such file or folder"))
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

    # ----------------------------------------------------------------- opening
    @classmethod
    def open(cls, path) -> "Library":
        """Open (or create) the library at ``path``. Raises ``InputError`` if the file
        is not a Furitsuke library or was written by a newer Furitsuke."""
        path = Path(path)
        if path.parent and not path.parent.exists():
            raise InputError(path, "the folder for the library does not exist")
        try:
            conn = sqlite3.connect(str(path), isolation_level=None, check_same_thread=False, timeout=30.0)
            conn.execute("PRAGMA foreign_keys = ON")
            conn.execute("PRAGMA journal_mode = WAL")
            conn.execute("PRAGMA synchronous = NORMAL")
            tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        except sqlite3.DatabaseError as err:
            raise InputError(path, f"not a Furitsuke library (SQLite: {err})") from None
        if tables and "meta" not in tables:
            conn.close()
            raise InputError(path, "is an SQLite file but not a Furitsuke library")
        if "meta" in tables:
            meta = dict(conn.execute("SELECT key, value FROM meta"))
            if meta.get("format") != FORMAT:
                conn.close()
                raise InputError(path, "is an SQLite file but not a Furitsuke library")
            version = int(meta.get("schema_version", "0"))
            if version > SCHEMA_VERSION:
                conn.close()
                raise InputError(
                    path,
                    f"library schema version {version} is newer than this Furitsuke reads "
                    f"(up to {SCHEMA_VERSION}); update Furitsuke to open it",
                )
        else:
            # DDL is transactional in SQLite: the whole layout appears at once or not at all.
            conn.executescript(
                "BEGIN IMMEDIATE;\n" + _SCHEMA
                + f"INSERT OR IGNORE INTO meta (key, value) VALUES ('format', '{FORMAT}'),"
                f" ('schema_version', '{SCHEMA_VERSION}'), ('library_uuid', '{uuid.uuid4().hex}'), ('revision', '0');\n"
                "COMMIT;"
            )
        return cls(path, conn)

    def close(self) -> None:
        with self._lock:
            if self._conn is not None:
                self._conn.close()
                self._conn = None

    def __enter__(self) -> "Library":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _db(self) -> sqlite3.Connection:
        if self._conn is None:
            raise ValueError("library is closed")
        return self._conn

    # ---------------------------------------------------------------- revision
    @property
    def revision(self) -> str:
        """Changes whenever the segment set changes (also across processes)."""
        with self._lock:
            meta = dict(self._db().execute("SELECT key, value FROM meta WHERE key IN ('library_uuid', 'revision')"))
        return f"{meta['library_uuid']}:{meta['revision']}"

    def _bump_revision(self) -> None:
        self._db().execute("UPDATE meta SET value = CAST(CAST(value AS INTEGER) + 1 AS TEXT) WHERE key = 'revision'")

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
        (seconds) override the motion tempo of every file given.
        """
        from .retarget import load_canonical

        progress = progress or NULL
        report = ImportReport()
        files, missing = find_bvh_files(paths if isinstance(paths, (list, tuple)) else [paths])
        report.refused.extend(missing)
        n = len(files)
        for i, path in enumerate(files):
            progress.update(i / max(n, 1), f"importing {path.name}")
            spath = os.path.abspath(path)  # takes are known by absolute path
            try:
                sha = file_sha256(path)
            except OSError as err:
                report.refused.append((spath, f"cannot read: {err.strerror or err}"))
                continue
            if self._has_content(sha):
                report.unchanged.append(spath)
                continue
            try:
                motion = load_canonical(path)
                info = self.add_take(motion, spath, sha256=sha, bpm=bpm, first_beat=first_beat, mirror=mirror)
            except (Cancelled, KeyboardInterrupt):
                raise
            except InputError as err:
                report.refused.append((spath, err.problem))
                continue
            except sqlite3.Error:
                raise  # the library itself failed: not this file's fault
            except Exception as err:  # a file the reader did not foresee must not stop the others
                report.refused.append((spath, f"cannot import ({type(err).__name__}: {err})"))
                continue
            report.imported.append(spath)
            if info.warning:
                report.warnings.append(info.warning)
        progress.update(1.0, "done")
        return report

    def _has_content(self, sha: str) -> bool:
        """Whether a take with these file bytes is stored (under any path)."""
        with self._lock:
            row = self._db().execute(
                "SELECT 1 FROM takes WHERE sha256 = ? LIMIT 1", (sha,)
            ).fetchone()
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
    ) -> TakeInfo:
        """Analyse and store one canonical take in one transaction.

        A take already stored under ``source_path`` is replaced (its segments
        get new ids). ``sha256`` defaults to a hash of the motion's data.
        Raises ``InputError`` when the take is too short for one 4-beat segment.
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
                f"too short for one 4-beat segment at {tempo.bpm:.0f} BPM "
                f"({motion.n_frames} frames at {motion.fps:g} fps)",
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
        with self._lock:
            db = self._db()
            db.execute("BEGIN IMMEDIATE")
            try:
                db.execute("DELETE FROM takes WHERE path = ?", (source_path,))
                cur = db.execute(
                    "INSERT INTO takes (path, sha256, fps, n_frames, bpm, tempo_confidence, tempo_uncertain,"
                    " tempo_user_given, mirrored, warning, root_pos, local_rot, imported_at)"
                    " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (source_path, sha256, float(motion.fps), int(motion.n_frames), float(tempo.bpm),
                     float(tempo.confidence), int(tempo.uncertain), int(tempo.user_given), int(bool(mirror)),
                     tempo.warning, root32.tobytes(), rot32.tobytes(), time.time()),
                )
                take_id = int(cur.lastrowid)
                rows = []
                for m, mirrored in enumerate([False, True][: len(parts)]):
                    for i, (a, b, beats) in enumerate(cuts):
                        rows.append((take_id, i, int(mirrored), a, b,
                                     np.asarray(beats, dtype=np.float64).tobytes(),
                                     float(intensities[m * len(cuts) + i])))
                db.executemany(
                    "INSERT INTO segments (take_id, idx, mirrored, start_frame, end_frame, beat_frames, intensity)"
                    " VALUES (?, ?, ?, ?, ?, ?, ?)",
                    rows,
                )
                db.execute(
                    "INSERT INTO take_features (take_id, n_segments, width, data) VALUES (?, ?, ?, ?)",
                    (take_id, n_seg, FEATURE_WIDTH, matrix.astype(np.float32).tobytes()),
                )
                self._bump_revision()
                db.execute("COMMIT")
            except BaseException:
                db.execute("ROLLBACK")
                raise
            self._motion_cache.clear()
        t3 = time.perf_counter()
        self.timings["tempo"] += t1 - t0
        self.timings["features"] += t2 - t1
        self.timings["db"] += t3 - t2
        return TakeInfo(take_id, source_path, sha256, float(motion.fps), int(motion.n_frames), float(tempo.bpm),
                        float(tempo.confidence), bool(tempo.uncertain), n_seg, tempo.warning)

    def remove_take(self, take_id: int) -> None:
        with self._lock:
            db = self._db()
            db.execute("BEGIN IMMEDIATE")
            try:
                db.execute("DELETE FROM takes WHERE id = ?", (int(take_id),))
                self._bump_revision()
                db.execute("COMMIT")
            except BaseException:
                db.execute("ROLLBACK")
                raise
            self._motion_cache.pop(int(take_id), None)

    # ------------------------------------------------------------------- reads
    def _refresh(self) -> None:
        """Reload segments and features if the revision changed (thread-safe)."""
        with self._lock:
            if self.revision != self._cache_rev:
                self._reload()

    def _reload(self) -> None:
        with self._lock:
            db = self._db()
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
                raise InputError(self.path, "library is damaged: features do not match segments")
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
        with self._lock:
            row = self._db().execute(
                "SELECT fps, n_frames, root_pos, local_rot FROM takes WHERE id = ?", (take_id,)
            ).fetchone()
        if row is None:
            raise KeyError(f"no take with id {take_id} in {self.path}")
        fps, F, root, rot = row
        J = CANONICAL.n_joints
        m = Motion(
            skeleton=CANONICAL,
            root_pos=np.frombuffer(root, dtype=np.float32).reshape(F, 3).astype(np.float64),
            local_rot=np.frombuffer(rot, dtype=np.float32).reshape(F, J, 4).astype(np.float64),
            fps=float(fps),
        )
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
        with self._lock:
            db = self._db()
            db.execute("BEGIN IMMEDIATE")
            try:
                db.execute(
                    "INSERT OR REPLACE INTO arrays (name, key, dtype, shape, data) VALUES (?, ?, ?, ?, ?)",
                    (str(name), str(key), a.dtype.str, ",".join(map(str, a.shape)), a.tobytes()),
                )
                db.execute("COMMIT")
            except BaseException:
                db.execute("ROLLBACK")
                raise

    def load_array(self, name: str, key: str) -> Optional[np.ndarray]:
        with self._lock:
            row = self._db().execute(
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


def _pack(parts: dict[str, np.ndarray]) -> np.ndarray:
    """Features of n segments as one ``(n, FEATURE_WIDTH)`` float32 matrix."""
    n = len(parts["intensity"])
    out = np.empty((n, FEATURE_WIDTH), dtype=np.float32)
    for name, (a, b, _) in _COLUMNS.items():
        out[:, a:b] = np.asarray(parts[name], dtype=np.float32).reshape(n, b - a)
    return out
