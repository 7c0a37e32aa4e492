"""Fixing a take's tempo in a ``Library``: cutting it again on the creator's beat grid, with undo.

``take_cut`` says how a take is cut now, ``recut_take`` cuts it again (segments
whose frame range is unchanged keep their ids), ``restore_cut`` puts a cut back.
``TakeRecut`` holds these methods of :class:`engine.library.store.Library`.
"""
from __future__ import annotations

import numpy as np

from engine.library.take_analysis import FEATURE_WIDTH, analyse_take
from engine.library.take_listing import read_notes, tempo_notes, write_notes


class TakeRecut:
    """The recut methods of :class:`engine.library.store.Library`."""

    def take_cut(self, take_id: int) -> dict:
        """How a take is cut now, to put back with :meth:`restore_cut` (undo): its tempo
        fields, its segment rows (ids included), its feature rows and its notes (``take_listing``)."""
        take_id = int(take_id)
        with self._reading() as db:
            t = db.execute("SELECT bpm, tempo_confidence, tempo_uncertain, tempo_user_given, warning, path, sha256"
                           " FROM takes WHERE id = ?", (take_id,)).fetchone()
            if t is None:
                raise KeyError(f"no take with id {take_id} in {self.path}")
            segs = db.execute("SELECT id, idx, mirrored, start_frame, end_frame, beat_frames, intensity"
                              " FROM segments WHERE take_id = ? ORDER BY mirrored, idx", (take_id,)).fetchall()
            f = db.execute("SELECT n_segments, width, data FROM take_features WHERE take_id = ?",
                           (take_id,)).fetchone()
            notes = read_notes(db).get(take_id)
        return {"take_id": take_id, "tempo": tuple(t[:5]), "path": t[5], "sha256": t[6],
                "segments": [tuple(r) for r in segs], "features": tuple(f),
                "option": self._options.get((t[5], t[6])), "notes": notes}

    def restore_cut(self, cut: dict) -> None:
        """Put a take's cut (from :meth:`take_cut` or :meth:`recut_take`) back, ids and all."""
        take_id = int(cut["take_id"])
        with self._transaction() as db:
            db.execute("UPDATE takes SET bpm = ?, tempo_confidence = ?, tempo_uncertain = ?, tempo_user_given = ?,"
                       " warning = ? WHERE id = ?", (*cut["tempo"], take_id))
            db.execute("DELETE FROM segments WHERE take_id = ?", (take_id,))
            db.executemany("INSERT INTO segments (id, take_id, idx, mirrored, start_frame, end_frame, beat_frames,"
                           " intensity) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                           [(r[0], take_id, *r[1:]) for r in cut["segments"]])
            db.execute("DELETE FROM take_features WHERE take_id = ?", (take_id,))
            db.execute("INSERT INTO take_features (take_id, n_segments, width, data) VALUES (?, ?, ?, ?)",
                       (take_id, *cut["features"]))
            write_notes(db, take_id, cut.get("notes"))  # what the listing says of its tempo goes back too
            self._bump_revision()
        key = (cut["path"], cut["sha256"])
        if cut.get("option") is None:
            self._options.pop(key, None)
        else:
            self._options[key] = dict(cut["option"])
        self._write_manifest()

    def recut_take(self, take_id: int, bpm: float, first_beat: float) -> dict:
        """Cut one take again on the creator's beat grid (``bpm``, ``first_beat`` s from
        its first frame), in one transaction; returns the new cut (:meth:`take_cut`).

        A segment whose frame range (and mirroring) is the same as before keeps its id
        (its inner beats follow the new grid); the others get new ids. The tempo is
        stored as given by the user, so a rebuild cuts the take the same way.
        """
        before = self.take_cut(take_id)
        info = self.take(take_id)
        mirrored = any(r[2] for r in before["segments"])
        a = analyse_take(self.take_motion(take_id), bpm=float(bpm), first_beat=float(first_beat),
                         mirror=mirrored, source=info.path)
        old_ids = {(bool(r[2]), int(r[3]), int(r[4])): int(r[0]) for r in before["segments"]}
        with self._reading() as db:
            top = db.execute("SELECT seq FROM sqlite_sequence WHERE name = 'segments'").fetchone()
        fresh = max(int(top[0]) if top else 0, max(old_ids.values(), default=0)) + 1
        rows = []
        for m in range(2 if mirrored else 1):
            for i, (s, e, beats) in enumerate(a.cuts):
                sid = old_ids.get((bool(m), int(s), int(e)))
                if sid is None:
                    sid, fresh = fresh, fresh + 1
                rows.append((sid, i, m, int(s), int(e), np.asarray(beats, dtype=np.float64).tobytes(),
                             float(a.intensity[m * len(a.cuts) + i])))
        t = a.tempo
        after = dict(before, tempo=(float(t.bpm), float(t.confidence), int(t.uncertain), int(t.user_given), t.warning),
                     segments=rows, features=(len(a.features), FEATURE_WIDTH, a.features.astype(np.float32).tobytes()),
                     option={**self._read_with(info.path, before["sha256"]),
                             "bpm": float(bpm), "first_beat": float(first_beat)},
                     notes=tempo_notes(t))
        self.restore_cut(after)
        return after
