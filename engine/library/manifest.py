"""The sources manifest of a ``Library`` (``<library>.sources.json``): the files its takes came
from, with what each was read with (tempo given, first beat, mirror, the model a VMD was made
for, the song a take was cut on and its offset in it), kept beside the database so a damaged library can be rebuilt from them
(``engine.library.rebuild``).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

from engine.atomic import replacing
from engine.errors import InputError
from engine.library.song_take import SONG_KEYS
from engine.library.repair import (
    MANIFEST_FORMAT,
    manifest_path,
    read_manifest,
    read_manifest_doc,
    remove_stale_temporaries,
)


class LibraryManifest:
    """The manifest methods of :class:`engine.library.store.Library`."""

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
                old = {e["path"]: e for e in (read_manifest(self.manifest_path) or [])}
                sources = []
                for take_id, spath, sha, bpm, user_given, mirrored, first_id, n_seg in rows:
                    entry = {"path": spath, "sha256": sha, "bpm": float(bpm) if user_given else None,
                             "first_beat": None, "mirror": bool(mirrored)}
                    kept = old[spath] if spath in old and old[spath].get("sha256") == sha else None
                    given = self._options.get((spath, sha)) or (
                        {k: kept.get(k) for k in ("bpm", "first_beat", "model") + SONG_KEYS} if kept else None)
                    if given:
                        entry.update({k: given.get(k) for k in ("bpm", "first_beat")})
                        if given.get("model"):  # the rig a VMD was read on (only when one was given)
                            entry["model"] = given["model"]
                        if given.get("song"):  # the song it was cut on, and where in it the take sits
                            entry.update({k: given.get(k) for k in SONG_KEYS})
                    entry.update(take_id=int(take_id), first_segment_id=None if first_id is None else int(first_id),
                                 n_segments=int(n_seg))
                    sources.append(entry)
                doc = {"format": MANIFEST_FORMAT, "version": 1, "library_uuid": meta.get("library_uuid"),
                       "revision": meta.get("revision"), "sources": sources}
                remove_stale_temporaries(self.manifest_path)
                # One source per line, readable; json's C encoder (indent= would use the slow one).
                head = json.dumps({k: v for k, v in doc.items() if k != "sources"})[:-1]
                text = head + ', "sources": [\n' + ",\n".join(json.dumps(e) for e in sources) + "\n]}\n"
                with replacing(self.manifest_path, suffix=".tmp") as tmp:
                    tmp.write_text(text, encoding="utf-8")
            self.manifest_problem = None
        except (OSError, InputError) as err:
            self.manifest_problem = str(err)

    def refresh_manifest(self) -> None:
        """Bring a manifest left behind (a crash between a commit and its
        manifest, or a library older than manifests) up to date, if that can
        be done without waiting."""
        try:
            with self._reading() as db:
                meta = dict(db.execute("SELECT key, value FROM meta WHERE key IN ('library_uuid', 'revision')"))
                has_takes = db.execute("SELECT 1 FROM takes LIMIT 1").fetchone() is not None
        except InputError:
            return
        doc = read_manifest_doc(self.manifest_path)
        current = doc is not None and (doc.get("library_uuid"), doc.get("revision")) == (
            meta.get("library_uuid"), meta.get("revision"))
        if not current and (has_takes or doc is not None):
            self._write_manifest(timeout=0.0)
