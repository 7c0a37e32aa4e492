"""Importing motion files into a ``Library``: finding them, reading them, deciding their tempi together.

``import_paths`` expands files and folders (``find_bvh_files``), ``import_files``
reads every file first, decides the tempi of those without a given one together
(:func:`engine.library.tempo_groups.estimate_tempi`), then stores each in its own
transaction (``Library.add_take``). What happened to each file is an ``ImportReport``.
``LibraryImport`` holds these methods of :class:`engine.library.store.Library`.
"""
from __future__ import annotations

import os
import sqlite3
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Optional

import numpy as np

from engine.errors import Cancelled, InputError
from engine.formats.table import motion_suffixes
from engine.formats.takes import load_take_with_info, options_for
from engine.hashing import file_sha256
from engine.library.danced_together import LibraryPartner, files_match
from engine.library.motion_curves import kinematic_minima
from engine.library.repair import read_manifest
from engine.library.song_take import SONG_KEYS, SongOffset, find_offset, load_song_grid, same_song, song_tempo
from engine.library.tempo_groups import estimate_tempi
from engine.messages import msg
from engine.progress import NULL, Progress


@dataclass
class ImportReport:
    imported: list[str] = field(default_factory=list)
    unchanged: list[str] = field(default_factory=list)
    refused: list[tuple[str, str]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    moved_aside: Optional[str] = None  # rebuild: where the old library file was moved
    # Every take of the import (imported or already there), what was guessed for it:
    # ``take_listing.take_entry`` dicts (tempo, level, uncertain, danced with, song offset).
    takes: list[dict] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.refused


def check_model(model) -> None:
    """Raise ``InputError`` naming ``model`` when it is not a PMX/PMD humanoid the VMD reader can use."""
    from engine.formats.mmd import rig_from_model

    rig_from_model(model)


def find_bvh_files(paths: Iterable) -> tuple[list[Path], list[tuple[str, str]]]:
    """Expand files and folders (recursive, every readable format's suffix in any case) into a sorted file list.

    Returns ``(files, missing)``; ``missing`` holds ``(path, reason)`` for paths that do not exist.
    """
    files, missing, seen = [], [], set()
    suffixes = motion_suffixes()
    for p in paths:
        p = Path(p)
        if p.is_dir():
            found = sorted(q for q in p.rglob("*") if q.is_file() and q.suffix.lower() in suffixes)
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


class LibraryImport:
    """The import methods of :class:`engine.library.store.Library` (which stores each take, ``add_take``)."""

    def import_paths(
        self,
        paths,
        *,
        bpm: Optional[float] = None,
        first_beat: Optional[float] = None,
        mirror: bool = True,
        routine: Optional[bool] = None,
        model=None,
        song=None,
        offset: Optional[float] = None,
        progress: Optional[Progress] = None,
    ) -> ImportReport:
        """Import motion files and folders (recursive, every readable format's suffix, any case).

        Each file is one transaction. A file whose content hash is already in
        the library is ``unchanged``; a known path with new content replaces
        its old take. A file that cannot be read or retargeted is ``refused``
        with the reason and never stops the others. ``bpm``/``first_beat``
        (seconds) override the motion tempo of every file given. A problem of
        the library itself (disk full, locked, damaged) raises ``InputError``
        naming the library; the files committed before it stay in.
        The files' tempi are decided together (see ``import_files``); ``routine``
        True imports them as the dancers of one routine (one shared tempo),
        False never shares, None (default) shares when the takes are equally
        long and their tempi close.
        ``model``: the PMX/PMD the VMD files were made for; every VMD is played on
        its rig (BVH files ignore it) and its absolute path is recorded with the
        take, so that a rebuild reads the file the same way. A model that cannot
        be read raises ``InputError`` naming it, before any file is imported.
        ``song``: the song the takes were danced to (``engine.library.song_take``): the
        takes are cut on its bars, each at its ``offset`` (s, the song time at the take's
        first frame; None: found from the motion). The song's path, hash and the offset
        are recorded with each take, so a rebuild cuts it the same way. A song that
        cannot be read raises ``InputError`` naming it, before any file is imported.
        """
        progress = progress or NULL
        report = ImportReport()
        files, missing = find_bvh_files(paths if isinstance(paths, (list, tuple)) else [paths])
        report.refused.extend(missing)
        if model is not None:
            model = os.path.abspath(model)
            if any(options_for(p, {"model": model}) for p in files):
                check_model(model)
        opts = {"bpm": bpm, "first_beat": first_beat, "mirror": mirror, "model": model}
        grids = {}
        if song is not None:
            song = os.path.abspath(song)
            grids[song] = load_song_grid(song)  # a bad song stops the import here, naming it
            opts.update(song=song, offset=None if offset is None else float(offset), offset_given=offset is not None)
        self.import_files([(p, opts, None) for p in files], report, routine=routine, progress=progress, songs=grids)
        self.refresh_manifest()
        progress.update(1.0, msg("progress.done", "done"))
        return report

    def import_files(self, items, report: ImportReport, *, routine=None, progress=NULL, songs=None) -> dict:
        """Import ``items`` = ``[(path, {"bpm", "first_beat", "mirror", "model"}, ids | None)]`` into ``report``.

        ``model`` (optional): the read option of the VMD reader (see ``import_paths``).
        A file already in the library is ``unchanged`` when no model is given for it or
        it was read on the same one: imported again with another, it replaces its old take.

        Two passes: every file is read first, then the tempi of the files without a
        given tempo are decided (``tempo_groups.estimate_tempi``: each take's level
        from its own body, whatever else is imported or in the library; takes of one
        routine share a tempo, ``routine`` as there), then each file is stored in its
        own transaction. Returns
        ``{absolute path: sha256}`` of the files that could be read.
        ``song``/``offset`` (optional, see ``import_paths``): the take is cut on that song's
        bars; ``songs``: the songs already analysed, ``{absolute path: SongGrid}``.
        """

        loaded, shas = [], {}
        manifest = None  # its entries by path, read on first need
        n = len(items)
        for i, (path, opts, ids) in enumerate(items):
            progress.update(0.6 * i / max(n, 1), msg("progress.reading", "reading {name}", name=Path(path).name))
            spath = os.path.abspath(path)  # takes are known by absolute path
            try:
                sha = file_sha256(path)
            except OSError as err:
                report.refused.append((spath, msg("file.cannot_read", "cannot read: {reason}",
                                              reason=err.strerror or err)))
                continue
            shas[spath] = sha
            reads = options_for(path, {"model": opts.get("model")})
            # Given no model, a file already in is left as it was read (a folder imported again
            # for its new files must not re-read its VMDs off their models); given one, it is
            # unchanged only when it was read on that model.
            present = self._has_content(sha)
            if present and reads and manifest is None:
                manifest = self._manifest_entries()  # once per import, not once per file
            if present and opts.get("song") and manifest is None:
                manifest = self._manifest_entries()
            if present and (not reads or self._read_with(spath, sha, manifest) == reads) and (
                    not opts.get("song") or same_song(self._read_with(spath, sha, manifest, SONG_KEYS), opts)):
                report.unchanged.append(spath)
                continue
            try:
                motion, rinfo = load_take_with_info(path, **reads)
            except (Cancelled, KeyboardInterrupt):
                raise
            except InputError as err:
                if err.path is not None and os.path.abspath(err.path) != spath:  # its model, not the file
                    report.refused.append((spath, msg("import.model_unusable", "cannot be read on the model {model}: "
                                                      "{problem}", model=err.path, problem=err.problem)))
                else:
                    report.refused.append((spath, err.problem))
                continue
            except Exception as err:  # a file the reader did not foresee must not stop the others
                report.refused.append((spath, msg("import.failed", "cannot import ({error})",
                                                  error=f"{type(err).__name__}: {err}")))
                continue
            loaded.append((spath, sha, motion, rinfo, dict(opts, model=reads.get("model")), ids))

        listed = []  # take ids for the report's listing
        tempi = self._batch_tempi(loaded, routine)
        tempi.update(self._song_tempi(loaded, report, {} if songs is None else songs))
        for i, (spath, sha, motion, rinfo, opts, ids) in enumerate(loaded):
            if i in tempi and tempi[i] is None:
                continue  # refused: its song could not cut it
            progress.update(0.6 + 0.4 * i / max(len(loaded), 1),
                            msg("progress.importing", "importing {name}", name=Path(spath).name))
            try:
                info = self.add_take(motion, spath, sha256=sha, bpm=opts.get("bpm"), first_beat=opts.get("first_beat"),
                                     mirror=bool(opts.get("mirror", True)), _ids=ids, _tempo=tempi.get(i),
                                     _read_with={k: opts[k] for k in ("model",) + SONG_KEYS
                                                 if opts.get(k) is not None})
            except (Cancelled, KeyboardInterrupt):
                raise
            except InputError as err:
                if err.path == self.path:
                    raise  # the library itself failed (disk full, locked): not this file's fault
                report.refused.append((spath, err.problem))
                continue
            except sqlite3.Error as err:
                raise self._error(err) from None
            except Exception as err:
                report.refused.append((spath, msg("import.failed", "cannot import ({error})",
                                                  error=f"{type(err).__name__}: {err}")))
                continue
            report.imported.append(spath)
            listed.append(info.id)
            report.warnings.extend(rinfo.warnings)  # what reading repaired, e.g. more frames than the header said
            if info.warning:
                report.warnings.append(info.warning)
        if listed or report.unchanged:
            ids = set(listed) | {t.id for t in self.takes if t.path in set(report.unchanged)}
            report.takes.extend(self.listing(ids))
        return shas

    def import_file(self, path, report: ImportReport, *, bpm=None, first_beat=None, mirror=True,
                    ids: Optional[dict] = None) -> Optional[str]:
        """Import one BVH file into ``report`` (``ids``: see ``add_take``); the file's SHA-256 if it was read."""
        shas = self.import_files([(path, {"bpm": bpm, "first_beat": first_beat, "mirror": mirror}, ids)], report)
        return shas.get(os.path.abspath(path))

    def _batch_tempi(self, loaded, routine) -> dict:
        """Index in ``loaded`` -> ``MotionTempo`` decided together, for the takes without a given tempo."""
        idx = [i for i, l in enumerate(loaded) if l[4].get("bpm") is None and l[4].get("first_beat") is None
               and l[4].get("song") is None]  # a take with its song is cut on the song's bars
        if not idx:
            return {}
        # Every take's level is its own (docs/decisions/014): neither its folder nor the
        # library's takes decide it, and one take alone goes the same way as in a batch
        # (its bars started on its calm phase too), so its cut never depends on the others.
        # The takes it was danced with are the exception (docs/decisions/015): in the batch,
        # or in the library (``partners``: a new take joins their beats; they are not re-cut).
        batch = {loaded[i][0] for i in idx}
        partners = self._library_partners([loaded[i][2] for i in idx], batch) if routine is not False else []
        tempi = estimate_tempi([loaded[i][2] for i in idx], sources=[loaded[i][0] for i in idx], routine=routine,
                               partners=partners)
        return dict(zip(idx, tempi))

    def _song_tempi(self, loaded, report: ImportReport, grids: dict) -> dict:
        """Index in ``loaded`` -> ``MotionTempo`` on the song's bars, for the takes given a song
        (``song_take``); the offset found from the motion is written into their options. A take
        whose song cannot be read (a rebuild's song moved) or has no bar within it is refused."""
        out = {}
        for i, (spath, sha, motion, rinfo, opts, ids) in enumerate(loaded):
            if opts.get("song") is None or opts.get("bpm") is not None:
                continue
            try:
                grid = grids.get(opts["song"])
                if grid is None:
                    grid = grids[opts["song"]] = load_song_grid(opts["song"])
                if opts.get("song_sha256") and opts["song_sha256"] != grid.sha256:
                    report.warnings.append(msg("song_take.changed", "{path}: its song {song} changed since it was "
                                               "imported (the new song's beats are used)", path=spath,
                                               song=opts["song"]))
                if opts.get("offset") is not None:
                    given = bool(opts.get("offset_given", True))  # a rebuild's: the offset found at import
                    rival = None if given else opts.get("offset_rival")
                    where = SongOffset(float(opts["offset"]), 1.0 if given else float(opts.get("offset_fit") or 0.0),
                                       ambiguous=rival is not None, rival=rival, given=given)
                else:
                    where = find_offset(kinematic_minima(motion), motion.duration, grid)
                out[i] = song_tempo(grid, where, motion.fps, motion.n_frames, source=spath)
            except InputError as err:
                report.refused.append((spath, err.problem if err.path in (None, spath) else msg(
                    "song_take.song_unusable", "its song {song} cannot be used: {problem}", song=err.path,
                    problem=err.problem)))
                out[i] = None
                continue
            opts.update(song_sha256=grid.sha256, offset=where.offset, offset_given=where.given,
                        offset_fit=where.fit, offset_rival=where.rival if where.ambiguous else None)
        return out

    def _library_partners(self, motions, batch) -> list:
        """The library's takes (not re-imported now) that one of ``motions`` may have been
        danced with, by their files (``danced_together.files_match``: frame rate, length), as
        ``LibraryPartner``; the motion decides in ``estimate_tempi``."""
        out = []
        for t in self.takes:
            if t.path in batch or not any(files_match(t.fps, t.n_frames, m.fps, m.n_frames) for m in motions):
                continue
            segs = sorted((s for s in self.segments if s.take_id == t.id and not s.mirrored), key=lambda s: s.index)
            if not segs:
                continue
            beats = np.concatenate([s.beat_frames[:-1] for s in segs] + [segs[-1].beat_frames[-1:]])
            out.append(LibraryPartner(self.take_motion(t.id), t.path, t.bpm, beats))
        return out

    def _read_with(self, spath: str, sha: str, manifest: Optional[dict] = None, keys=("model",)) -> dict:
        """The read options (``{"model": ...}`` or ``{}``) the take of ``spath`` with
        these bytes was read with, as far as this object or the manifest knows;
        ``{}`` for a file stored under another path. ``manifest``: the manifest's
        entries by path (``_manifest_entries``), when the caller has read them."""
        given = self._options.get((spath, sha))
        if given is None:
            if manifest is None:
                manifest = self._manifest_entries()
            old = manifest.get(spath)
            given = old if old is not None and old.get("sha256") == sha else {}
        return {k: given[k] for k in keys if given.get(k) is not None}

    def _manifest_entries(self) -> dict:
        """The manifest's source entries by path (``{}`` without a manifest)."""
        return {e["path"]: e for e in (read_manifest(self.manifest_path) or [])}

    def _has_content(self, sha: str) -> bool:
        """Whether a take with these file bytes is stored (under any path)."""
        with self._reading() as db:
            row = db.execute("SELECT 1 FROM takes WHERE sha256 = ? LIMIT 1", (sha,)).fetchone()
        return row is not None
