"""How a library and a project arrive: the steps between an Open and the document
controller's one transition (``DocumentController.arrive``, see ``app.document``).

- ``LibraryArrival``: a motion library opened (the user's own, or a project's).
  One that cannot be used as it is (damaged, held by another program, from a
  newer Furitsuke) is explained with an offer: rebuild it from its source
  files, retry, or cancel. BVH files imported into it.
- ``ProjectArrival``: a project file, or a recovered document, arriving: read
  and checked (a damaged file is refused, its autosave offered), its library
  and song found (asked for when they moved), moves the library lost offered
  to be emptied, the song analysed, the document installed, and the dance,
  derived data, rebuilt from its assignments.

Both work for a ``DocumentController`` (its ``model``, ``jobs``, ``prompter``,
``recovery``, ``arrive`` and signals), never for a window: until everything is
found and checked, the document stays as it was.
"""
from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Optional

from engine import project as project_file
from engine.errors import FuritsukeError, LibraryUnusable

from . import engine_text, i18n, settings as app_settings
from .models import engine_jobs


class LibraryArrival:
    """Opening a motion library, and importing BVH files into the project's."""

    def __init__(self, doc):
        self.doc = doc  # the DocumentController

    def open(self, path, then) -> None:
        """Open the library at ``path`` and call ``then(library)``. A library that
        cannot be used as it is (damaged, held by another program, from a newer
        Furitsuke) is explained with an offer: rebuild it from its source files
        (a background job; opening goes on when it is done), retry (when another
        program holds it) or cancel. Cancel, or any other failure, leaves
        everything as it was and does not call ``then``."""
        try:
            library = engine_jobs.open_library(path)
        except LibraryUnusable as err:
            self._unusable(err, path, then)
            return
        except FuritsukeError as err:
            self.doc.prompter.show_error(err)
            return
        then(library)

    def _unusable(self, err: LibraryUnusable, path, then) -> None:
        n = len(err.sources)
        choices = []
        if err.reason != "locked" and n and not getattr(err, "foreign", False):
            choices.append(("rebuild", i18n.tr("Rebuild from %n source files", None, n)))
        if err.reason == "locked":
            choices.append(("retry", i18n.tr("Retry")))
        choices.append(("cancel", i18n.tr("Cancel")))
        text = engine_text.error_text(err).rstrip()
        if text and text[-1] not in ".!?":
            text += "."
        if choices[0][0] == "rebuild":
            text += " " + i18n.tr("Rebuilding imports its %n BVH files again into a new library; the old file is kept beside it.", None, n)
        answer = self.doc.prompter.ask("library", i18n.tr("Motion library cannot be opened"), text, choices, "cancel")
        if answer == "retry":
            self.open(path, then)
        elif answer == "rebuild":
            self._rebuild(path, then)
        else:
            self.doc.prompter.show_error(err, dialog=False)  # already read in the question; kept for the record

    def _rebuild(self, path, then) -> None:
        def done(result):
            library, report = result
            msg = i18n.tr("Rebuilt the library {name} from %n files", None, len(report.imported) + len(report.unchanged), name=Path(path).name)
            if report.moved_aside:
                msg += i18n.tr("; the old file is kept as {name}", name=Path(report.moved_aside).name)
            self.doc.prompter.info(msg)
            if report.refused:
                first = report.refused[0]
                self.doc.prompter.show_error(i18n.tr("The rebuilt library lacks %n files, e.g. {example}", None, len(report.refused), example=f"{first[0]}: {engine_text.text(first[1])}"))
            then(library)

        self.doc.jobs.start(i18n.tr("Rebuilding {name}", name=Path(path).name),
                            engine_jobs.rebuild_library_job(path), done,
                            on_cancel=lambda: self.doc.prompter.info(i18n.tr("Rebuild cancelled; the library was left as it was")))

    def open_default(self, then=None) -> None:
        """Open the user's own library (where BVH imports go) and install it; then
        ``then()`` (not called when it could not be opened)."""
        path = app_settings.default_library_path()

        def opened(library):
            self.doc.model.set_library(library, path)
            if then is not None:
                then()

        self.open(path, opened)

    def import_paths(self, paths, model=None, song=None, offset=None) -> None:
        """Import motion files/folders into the project's library in the background
        (``model``: the PMX/PMD the VMD files were made for, or None: the standard MMD skeleton;
        ``song``/``offset``: the song they were danced to, ``DocumentController.import_bvh``)."""
        if self.doc.model.library is None:  # a library made for this import goes again if it gets nothing
            self.open_default(lambda: self._import_into(paths, model, song, offset, discard_if_empty=True))
        elif self.on_demo_library():
            # The demo's library is rebuilt whenever the demo changes: a user's
            # moves go into their own library, and the timeline starts over, but
            # only once the import brought something: one that refuses every file
            # leaves the demo as it was and no new library behind.
            self.open(app_settings.default_library_path(), lambda library: self._import_beside_demo(library, paths, model,
                                                                                              song, offset))
        else:
            self._import_into(paths, model, song, offset)

    def _import_beside_demo(self, library, paths, model, song=None, offset=None) -> None:
        path = app_settings.default_library_path()

        def done(report):
            if not (report.imported or report.unchanged):
                library.close_discarding_if_unused()  # a library made for this import goes again; one that was there stays
                self.doc.imported.emit(report, paths)
                return
            m = self.doc.model
            m.set_library(library, path)
            if m.song is not None:
                self.doc.arrive(lambda: m.set_song(m.analysed_song, m.grid), demo=False, dirty=bool(m.project_path))
            else:
                m.set_demo(False)
            self.doc.prompter.info(i18n.tr("Your moves go into your own library: {path}", path=path))
            self.doc.imported.emit(report, paths)

        def failed(message):  # the song could not be read, say: nothing was imported
            library.close_discarding_if_unused()
            self.doc.prompter.show_error(message)

        self.doc.jobs.start(i18n.tr("Importing motions"),
                            engine_jobs.import_job(library, paths, model=model, song=song, offset=offset), done, failed)

    def on_demo_library(self) -> bool:
        """Whether the project's library is the built-in demo's (rebuilt whenever the demo changes)."""
        lp = self.doc.model.library_path
        if not lp:
            return False
        demo_dir = (app_settings.data_dir() / "demo").resolve()
        return Path(lp).resolve().parent == demo_dir

    def _import_into(self, paths, model=None, song=None, offset=None, *, discard_if_empty: bool = False) -> None:
        lib = self.doc.model.library
        if lib is None:
            return

        def keep_or_discard() -> None:
            if discard_if_empty and lib.created and len(lib) == 0:
                # every file refused: the library opened for this import is not left behind empty
                self.doc.model.set_library(None)
                lib.close_discarding_if_unused()
            else:
                self.doc.model.set_library(lib, lib.path)

        def done(report):
            keep_or_discard()
            self.doc.imported.emit(report, paths)

        def failed(message):  # the song could not be read, say: nothing was imported
            keep_or_discard()
            self.doc.prompter.show_error(message)

        self.doc.jobs.start(i18n.tr("Importing motions"),
                            engine_jobs.import_job(lib, paths, model=model, song=song, offset=offset), done, failed)


class ProjectArrival:
    """Opening a project file or a recovered document, step by step."""

    def __init__(self, doc):
        self.doc = doc  # the DocumentController

    def open(self, path, *, document: Optional[dict] = None, restored: bool = False) -> None:
        """Open a project file (or a recovered document for it). The song is
        analysed and the dance rebuilt in the background.

        A damaged file is refused without being touched, and its last autosave,
        if there is one, is offered instead. A song or library that moved is asked
        for (``Prompter.locate_file``); the new place makes the project modified,
        so that saving records it. Until everything is found and checked the
        document stays as it was."""
        try:
            d = project_file.parse_document(document, path) if document is not None else project_file.read_project(path)
        except FuritsukeError as err:
            self.refuse(err, path, offer_autosave=document is None)
            return
        project_path = None if path is None else str(Path(path).resolve())
        song_d = d["song"] or {}
        song_path, lib_path = project_file.project_files(d, project_path)
        try:
            # a missing library: opening would create an empty one and orphan every assignment
            lib_path, lib_moved = self._locate("library", lib_path, lambda p: i18n.tr(
                "{path}: the project's motion library was not found", path=p))
            song_path, song_moved = self._locate("song", song_path, lambda p: i18n.tr(
                "{path}: the project's song was not found", path=p))
        except LookupError:
            return
        relocated = lib_moved or song_moved

        def with_library(library):
            self._with_library(d, path, project_path, song_path, song_d, library, lib_path,
                               restored=restored, relocated=relocated, from_file=document is None)

        if lib_path:
            self.doc.libraries.open(lib_path, with_library)
        else:
            with_library(None)

    def _locate(self, kind: str, path: Optional[str], missing) -> tuple[Optional[str], bool]:
        """``(path, relocated)``: the project's song or library (``kind``) where it
        is, else where the user finds it now; ``LookupError`` when they do not
        (told ``missing(path)``)."""
        if not path or os.path.isfile(path):
            return path, False
        start_dir = str(Path(self.doc.model.project_path).parent) if self.doc.model.project_path else ""
        found = self.doc.prompter.locate_file(kind, path, start_dir)
        if found is None:
            self.doc.prompter.show_error(missing(path))
            raise LookupError(path)
        return found, True

    def _known_moves(self, d, path, project_path, library, lib_path, *, from_file) -> Optional[tuple[dict, bool]]:
        """``(document, emptied)``: the document whose moves ``library`` all has, or,
        when some are gone and the user agrees, the document with the bars on them
        emptied; None when the user declines (then the project is refused)."""
        try:
            project_file.check_segment_ids(d, library.ids, project_path or path, lib_path)
        except FuritsukeError as err:
            # Moves gone from the library (a take cut again by Fix tempo…, a
            # rebuilt library): the creator may open the project with the bars
            # that used them emptied, rather than not at all.
            kept, n = project_file.without_unknown_moves(d, library.ids)
            answer = self.doc.prompter.ask(
                "unknown_moves", i18n.tr("Moves missing from the library"),
                i18n.tr("{problem}\n\nOpen the project anyway? The bars on missing moves ({count}) are emptied and a dance using them is dropped; the file is left as it is until you save.", problem=err, count=n),
                [("open", i18n.tr("Open, Emptying Those Bars")), ("cancel", i18n.tr("Cancel"))], "cancel")
            if answer != "open":
                self._close_unused(library)
                self.refuse(err, path, offer_autosave=from_file)
                return None
            return kept, True
        return d, False

    def _with_library(self, d, path, project_path, song_path, song_d, library, lib_path, *,
                      restored, relocated, from_file) -> None:
        """The rest of ``open``, once the library is open: the moves checked, the
        song analysed, the document installed, the dance rebuilt."""
        emptied = False
        if library is not None:
            known = self._known_moves(d, path, project_path, library, lib_path, from_file=from_file)
            if known is None:
                return
            d, emptied = known

        def done(song):
            # a song or library found in a new place is a change the file does not have yet
            self.doc.arrive(lambda: self.doc.model.apply_loaded(d, project_path, song, library, lib_path),
                            demo=bool(d.get("demo", False)), dirty=restored or relocated or emptied)
            if song is not None and song_d.get("sha256") and song.sha256 != song_d.get("sha256"):
                self.doc.prompter.show_error(i18n.tr("The song file {name} has changed since the project was saved; bars may not match the music any more.", name=song_path))
            if project_path and not restored:
                app_settings.add_recent_project(project_path)
            if relocated:
                self.doc.prompter.info(i18n.tr("Found the moved files; save the project to remember where they are."))
            self._rebuild_dance(d)

        def failed(message):
            self._close_unused(library)
            self.doc.prompter.show_error(message)

        if song_path:
            job = engine_jobs.project_song_job(song_path, app_settings.cache_dir(), d)
            self.doc.jobs.start(i18n.tr("Opening {name}", name=Path(project_path or song_path).name), job, done,
                                on_error=failed, on_cancel=lambda: self._close_unused(library))
        else:
            done(None)

    def _close_unused(self, library) -> None:
        if library is not None and library is not self.doc.model.library:
            try:
                library.close()
            except Exception:
                pass

    def refuse(self, err, path, *, offer_autosave: bool) -> None:
        """Say why a project cannot be opened; offer its last autosave if there is
        one (in the same question, so the user reads one dialog, not two)."""
        autosave = self.doc.recovery.autosave_for(path) if offer_autosave and path is not None else None
        self.doc.prompter.show_error(err, dialog=autosave is None)
        if autosave is None:
            return
        try:
            t = autosave.get("time")
            if isinstance(t, bool) or not isinstance(t, (int, float)):
                raise TypeError(t)
            when = time.strftime("%Y-%m-%d %H:%M", time.localtime(t))
        except (TypeError, ValueError, OverflowError, OSError):  # the file's own word; only shown
            when = "?"
        answer = self.doc.prompter.ask("autosave", i18n.tr("Open the last autosave?"),
                                       i18n.tr("{problem}. Open the project's last autosave ({when}) instead? The damaged file is left as it is.", problem=err, when=when),
                                       [("yes", i18n.tr("Open the Autosave")), ("no", i18n.tr("Cancel"))], "no")
        if answer == "yes":
            self.doc.restore_recovery(autosave)

    def _rebuild_dance(self, d: dict) -> None:
        """The dances are derived data: each dancer's rebuilt from the assignments it was made
        of, as every command that takes a project rebuilds it (``engine.project.dance_from_project``
        on the dancer's ``dancer_document``)."""
        m = self.doc.model
        if not m.ready:
            return
        views = [project_file.dancer_document(d, k) for k in range(len(d["dancers"]))]
        todo = [(k, one) for k, one in enumerate(views)
                if (project_file.saved_assignments(one) or []) and len(project_file.saved_assignments(one)) == m.n_bars]
        if not todo or len(views) != m.n_dancers:
            return
        library, song = m.library, m.song

        def job(progress):
            n = len(todo)
            return [(k, project_file.dance_from_project(one, library, song, progress=progress.sub(j / n, (j + 1) / n)))
                    for j, (k, one) in enumerate(todo)]

        def done(dances):
            for k, dance in dances:
                m.set_dance(dance, k)

        self.doc.jobs.start(i18n.tr("Rebuilding the dance"), job, done,
                            valid_while=lambda: m.revision("song", "library", "dance"))
