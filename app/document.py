"""The document: one owner for the project being edited, and one way for it to arrive.

``DocumentController`` owns the ``ProjectModel``, the ``QUndoStack``, the
background jobs and the recovery store. Views turn gestures into calls on it
(``search()``, ``set_candidate()``, ``open_song(path)``, ``save()``…) and read
the model; they never replace the document themselves.

**Every way a document arrives** (new, open project, open song, import BVH
away from the demo, the demo, restore after a crash) goes through
``arrive``, which in one order: tells the views (``arriving``: stop playback),
installs the new state in the model, sets the demo flag, empties the undo
stack, sets the modified mark (``dirty``: changes the file does not have, as
a restored document or a song found in a new place), writes or removes the
recovery file to match, and emits ``projectLoaded`` once. The steps before it,
for a library and a project, are ``app.arrivals``.

**Questions to the user** go through the injected ``Prompter`` (``app.prompter``): the window
gives one that shows dialogs, tests answer through ``answer_hook`` and
``locate_hook``, or the ``FURITSUKE_ANSWER_<KEY>`` / ``FURITSUKE_LOCATE_<KIND>``
environment variables (subprocess tests), in one place.
"""
from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Callable, Optional

from PySide6.QtCore import QEventLoop, QObject, QTimer, Signal
from PySide6.QtGui import QUndoStack

from engine import project as project_file
from engine.errors import FuritsukeError

from . import crash, engine_text, i18n, settings as app_settings
from .arrivals import LibraryArrival, ProjectArrival
from .dancer_edits import DancerEdits
from .group_play import GroupPlay
from .group_edits import GroupEdits
from .group_moves import GroupMoveEdits
from .commands import (
    BeatGridCommand,
    ClearBarCommand,
    GenerateCommand,
    LockCommand,
    FilterCommand,
    SearchCommand,
    SetBarsCommand,
    SetSegmentCommand,
    SettingsCommand,
    fix_tempo_command,
    mark_good_command,
    mark_part_command,
    say_again,
)
from .models import engine_jobs, formats
from .models.project import ProjectModel
from .prompter import Prompter
from .recovery import RecoveryStore
from .wording import generated_message, move_label
from .workers import JobManager

log = logging.getLogger("furitsuke.app")

AUDIO_SUFFIXES = {".wav", ".flac", ".ogg", ".mp3", ".oga", ".aiff", ".aif", ".m4a"}
PROJECT_SUFFIXES = {project_file.SUFFIX, ".json"}
WARM_AFTER_MS = 1000  # a large library left alone this long: its search kernel is warmed (see _connect_prepare)


class DocumentController(QObject):
    projectLoaded = Signal()  # a document finished arriving (once per arrival)
    arriving = Signal()  # a new document is about to replace this one
    modifiedChanged = Signal(bool)  # is_modified() may have changed
    preparing = Signal(str)  # the demo is being made ("Preparing the demo…"), or no longer ("")
    imported = Signal(object, object)  # ImportReport, the paths given: an import finished

    def __init__(self, prompter: Optional[Prompter] = None, parent=None, *, recovery: Optional[RecoveryStore] = None):
        super().__init__(parent)
        self.prompter = prompter or Prompter()
        self.model = ProjectModel(self)
        self.undo_stack = QUndoStack(self)
        self.jobs = JobManager(self)
        self.jobs.crash_handler = lambda title, message, tb: crash.report_job_crash(self, title, message, tb)
        self.recovery = recovery or RecoveryStore()
        self._dirty = False  # changes the file lacks that the undo stack does not know of (restored, relocated)
        self._edit_failed = False  # an edit raised half-way (see save_after_crash)
        self._closed = False
        self._pages_pending: set[int] = set()
        self.libraries = LibraryArrival(self)
        self.projects = ProjectArrival(self)
        self.dancers = DancerEdits(self)  # add, remove, rename, move a dancer
        self.group_play = GroupPlay(self)  # the dancers' dances placed on the stage (model.staged)
        self.group = GroupEdits(self)  # formations, modes, contacts, hold on spot
        self.group_moves = GroupMoveEdits(self)  # a routine on the selected bars, one member per dancer
        self.undo_stack.cleanChanged.connect(self._emit_modified)
        self.undo_stack.indexChanged.connect(self._autosave)
        # connected before any window's texts: the Undo and Redo actions then read the new words
        i18n.notifier().languageChanged.connect(self._say_again)
        self._connect_prepare()

    # ================================================================== state
    def is_modified(self) -> bool:
        return (not self.undo_stack.isClean()) or self._dirty

    def set_clean(self) -> None:
        """Count the document as saved (tests, and after a save)."""
        self.undo_stack.setClean()
        self._dirty = False
        self._emit_modified()

    def _say_again(self, *_):
        if not self._closed:
            say_again(self.undo_stack)

    def _emit_modified(self, *_):
        if not self._closed:
            self.modifiedChanged.emit(self.is_modified())

    def arrive(self, install: Callable[[], None], *, demo: bool, dirty: bool) -> None:
        """The one transition every arriving document goes through (see the module doc)."""
        self.arriving.emit()
        with self.model.batch():
            install()
            self.model.set_demo(demo)
        self.undo_stack.clear()
        self._dirty = dirty
        self._autosave()
        self._emit_modified()
        self.projectLoaded.emit()

    def wait_idle(self, timeout_s: float = 300.0) -> bool:
        """Spin the event loop until every job's callback ran, the next press's
        preparation (scheduled or running) and a group's staging included (tests, smoke test, quit)."""
        deadline = time.monotonic() + timeout_s
        while self.jobs.wait_idle(max(0.0, deadline - time.monotonic())):
            if not self._prepare_timer.isActive() and not self.group_play.pending:
                return True
            if time.monotonic() > deadline:
                break
            loop = QEventLoop()
            QTimer.singleShot(10, loop.quit)
            loop.exec()
        return False

    def close(self, *, discard_changes: bool = True) -> None:
        """The editor is quitting: stop the jobs, remove the recovery file (unless
        ``discard_changes`` is False and there are unsaved changes: an event loop
        ended by something else than the user keeps them for the next start), and
        let nothing the undo stack emits while it is destroyed reach a window that
        is going away (Qt's QUndoStack clears itself, with signals, in its
        destructor). Idempotent."""
        if self._closed:
            return
        self.jobs.cancel_all()
        self.jobs.wait_idle(10.0)
        keep = not discard_changes and self.is_modified()
        self._closed = True
        self.undo_stack.blockSignals(True)
        if not keep:
            self.recovery.clear()

    # ================================================================== edits
    def push(self, cmd) -> None:
        try:
            self.undo_stack.push(cmd)
        except BaseException:
            # the edit failed half-way (a bug): the crash hook must still write
            # the recovery file, whatever the undo stack's clean state says
            self._edit_failed = True
            raise

    def search(self) -> None:
        """Search on a worker (a large library takes a while); the new page is
        pushed as a SearchCommand if the bar's search did not change meanwhile."""
        bar = self.model.selected_bar
        if bar is not None:
            self._search(bar)

    def something_different(self) -> None:
        """"Something different": a press of the selected bar whose page is far
        from every move shown for it so far; the marks stay (undoable like Search)."""
        bar = self.model.selected_bar
        if bar is not None:
            self._search(bar, different=True)

    def more_like(self, seg_id: int, bar: Optional[int] = None) -> None:
        """"More like this": a Search of ``bar`` (default the selected one) with
        ``seg_id`` as the only Good mark. The candidate panel, the timeline's bar
        menu and the viewport all come here, so they give the same page."""
        m = self.model
        if bar is None:
            bar = m.selected_bar
        if bar is None or not m.ready:
            return
        if m.selected_bar != bar:
            m.set_selection(bar)
        self._search(int(bar), more_like=int(seg_id))

    def filter_search(self, takes=None, *, whole_routines: bool = False, bpm_min: Optional[float] = None,
                      bpm_max: Optional[float] = None, mirrored: Optional[bool] = None) -> None:
        """Restrict the selected bar's search (the Library panel's "Search only
        these"): to ``takes`` (ids; none: every take), widened to their whole
        routines, a tempo range and a mirror choice; nothing chosen clears the
        filter. A press on a worker, pushed as one undoable FilterCommand."""
        m = self.model
        bar = m.selected_bar
        if bar is None or not m.ready:
            return
        try:
            f = m.searches.make_filter(takes, whole_routines=whole_routines, bpm_min=bpm_min, bpm_max=bpm_max,
                                       mirrored=mirrored)
        except ValueError:  # the one choice the panel lets through that no filter can hold
            self.prompter.show_error(i18n.tr("The tempo range is empty: {low} BPM is above {high} BPM.",
                                             low=f"{bpm_min:g}", high=f"{bpm_max:g}"))
            return
        self._search(bar, search_filter=f)

    def filter_to_moves(self, seg_ids) -> None:
        """Restrict the selected bar's search to these moves as well (the move map's
        region or lasso; the bar's other filter conditions stay): an undoable press."""
        bar = self.model.selected_bar
        if bar is not None and self.model.ready:
            self._search(bar, search_filter=self.model.searches.filter(bar).with_segments(seg_ids))

    def clear_filter(self) -> None:
        """The selected bar's search over the whole library again (undoable)."""
        bar = self.model.selected_bar
        if bar is not None and self.model.ready and self.model.searches.filter(bar).restricts:
            self._search(bar, search_filter=self.model.searches.make_filter())

    def from_map(self, seg_ids) -> None:
        """A page of the selected bar from a region of the move map (``seg_ids``: the
        moves near a click, or inside a lasso); the marks stay (undoable like Search)."""
        bar = self.model.selected_bar
        ids = [int(i) for i in seg_ids]
        if bar is not None and ids:
            self._search(bar, region=ids)

    def _search(self, bar: int, more_like: Optional[int] = None, different: bool = False,
                search_filter=None, region=None) -> None:
        m = self.model
        if not m.ready:
            return
        dancer = m.current_dancer  # the press lands on this dancer's bar, whichever is current by then
        try:
            before, job = m.searches.search_job(bar, more_like=more_like, different=different, filter=search_filter,
                                                region=region)
            owner, fit = m.previews.fit_page_job(bar)
        except (FuritsukeError, KeyError, ValueError) as err:
            self.prompter.show_error(err)
            return

        def page_and_previews(progress=None):
            after = job(progress)
            return after, fit(after.page)  # the new page's previews, off the GUI thread

        def done(got):
            after, fitted = got
            m.previews.put_fitted(owner, fitted)
            if not after.page and after.filter.restricts:
                self.prompter.info(i18n.tr("No move left that the filter lets through: change or clear the filter."))
            elif not after.page:
                self.prompter.info(i18n.tr("Every candidate of this bar has been shown."))
            if search_filter is not None:
                self.push(FilterCommand(m, bar, before, after, dancer=dancer))
            else:
                self.push(SearchCommand(m, bar, before, after, more_like=more_like, different=different, dancer=dancer,
                                        from_map=region is not None))

        def ended():
            # The press took the page's prepared columns: should it have come to
            # nothing (void, failed), that page is prepared again.
            self._prepared_key = None
            self._page_shown()

        # another edit of this bar (or a new song, grid or library) first: this press is void
        self.jobs.start(i18n.tr("Searching"), page_and_previews, done, on_end=ended,
                        valid_while=lambda: m.revision("song", "library", f"session:{bar}"))

    # ================================================================== the next press, ahead
    def _connect_prepare(self) -> None:
        """Whenever the page on screen may have changed (a first page derived, a
        Search, More like this, an undo or redo of one, another bar selected, a
        document arriving, a press ending), the selected bar's next press is
        prepared on a worker (``ProjectModel.prepare_search_job``): a large
        library's press then waits for a fraction of its work. Coalesced to one
        check per event-loop turn; one preparation at a time, so the other
        worker stays free for the press itself."""
        self._prepared_key = None  # prepare_search_job's key of the page last prepared
        self._preparing = False
        self._prepare_timer = QTimer(self)
        self._prepare_timer.setSingleShot(True)
        self._prepare_timer.setInterval(0)
        self._prepare_timer.timeout.connect(self._prepare_next_press)
        m = self.model
        for sig in (m.selectionChanged, m.libraryChanged, m.songChanged, m.settingsChanged, m.batchEnded,
                    m.sessionChanged, m.pageReady):
            sig.connect(self._page_shown)
        # A large library's searches use a compiled kernel whose import and load
        # (~0.9 s on its own thread, taking the GIL in long stretches) otherwise
        # start with the first bar's first page, stalling that click. Warmed once
        # the editor has been left alone a moment after such a library arrives.
        self._warm_timer = QTimer(self)
        self._warm_timer.setSingleShot(True)
        self._warm_timer.setInterval(WARM_AFTER_MS)
        self._warm_timer.timeout.connect(self._warm_search)
        self._warm_for: Optional[tuple[int, str]] = None  # (segments, measure) of the library that arrived
        m.libraryChanged.connect(self._library_arrived)

    def _library_arrived(self) -> None:
        m = self.model
        # read now: by the time the timer fires the library may be closed or replaced
        self._warm_for = (len(m.library), m.searches.measure_and_focus()[0]) if m.library is not None else None
        self._warm_timer.start()

    def _warm_search(self) -> None:
        if not self._closed and self._warm_for is not None:
            from engine.search import similarity

            similarity.warm(*self._warm_for)  # does nothing for a small library

    def _page_shown(self, *_) -> None:
        if not self._closed:
            self._prepare_timer.start()

    def _prepare_next_press(self) -> None:
        m = self.model
        if self._closed or self._preparing or m.in_batch:
            return
        got = m.searches.prepare_search_job(m.selected_bar)
        if got is None:
            self._prepared_key = None  # it holds a library: let a replaced one go
            return
        key, job = got
        if key == self._prepared_key:  # a mark changes no column: nothing new to prepare
            return
        self._prepared_key = key
        self._preparing = True

        def ended():
            self._preparing = False
            self._page_shown()  # the page may have changed meanwhile

        self.jobs.start_quietly("Preparing the next search", job, on_end=ended)

    def derive_page(self, bar: int) -> None:
        """A bar's first page, computed on a worker (once per bar)."""
        m = self.model
        if not m.ready or bar in self._pages_pending:
            return
        key, job = m.searches.first_entry_job(bar)
        owner, fit = m.previews.fit_page_job(bar)
        self._pages_pending.add(bar)

        def page_and_previews(progress=None):
            # the six previews' fitting and FK too: on the GUI thread they were most of a click
            entry = job(progress)
            return entry, fit(entry.page)

        def done(got):
            entry, fitted = got
            self._pages_pending.discard(bar)
            m.previews.put_fitted(owner, fitted)
            m.searches.put_first_entry(bar, key, entry)

        def failed(message):
            self._pages_pending.discard(bar)
            self.prompter.show_error(message)

        def stale():
            # A new grid (or library, or balance) came while it ran: the panel's ask for the
            # new page found this one pending and waits for it, so the page is derived again.
            self._pages_pending.discard(bar)
            if bar == m.selected_bar and bar < m.n_bars and m.searches.cached_page(bar) is None:
                self.derive_page(bar)

        self.jobs.start(i18n.tr("Finding candidates"), page_and_previews, done, on_error=failed,
                        on_cancel=lambda: self._pages_pending.discard(bar),
                        valid_while=lambda: m.revision("song", "library", "settings:rho"), on_stale=stale)

    def mark(self, seg_id: int, good: bool, kind: str = "good") -> None:
        """Mark a candidate of the selected bar Good (``kind`` "good") or Not like
        this ("bad"), or take the mark away: one undoable command."""
        bar = self.model.selected_bar
        if bar is None or not self.model.ready:
            return
        try:
            cmd = mark_good_command(self.model, bar, int(seg_id), bool(good), kind)
        except (FuritsukeError, KeyError, ValueError) as err:
            self.prompter.show_error(err)
            return
        self.push(cmd)

    def mark_part(self, seg_id: int, part: str) -> None:
        """Put the mark of a candidate of the selected bar on ``part`` (the whole
        body, the arms and upper body, the legs and hips): one undoable command."""
        bar = self.model.selected_bar
        if bar is None or not self.model.ready or self.model.searches.part(bar, seg_id) == part:
            return
        try:
            cmd = mark_part_command(self.model, bar, int(seg_id), part)
        except (FuritsukeError, KeyError, ValueError) as err:
            self.prompter.show_error(err)
            return
        self.push(cmd)

    def set_candidate(self) -> None:
        """Set the selected candidate on the selected bars (one undo step)."""
        m = self.model
        seg = m.selected_candidate
        bars = m.selected_bars()
        if seg is None or not bars:
            return
        label = move_label(m.library, seg)
        if len(bars) == 1:
            self.push(SetSegmentCommand(m, bars[0], seg, label))
            return
        self.push(SetBarsCommand(m, bars, seg, label))

    def lock(self, locked: bool) -> None:
        cmd = LockCommand(self.model, self.model.selected_bars(), locked)
        if cmd.changes_anything:
            self.push(cmd)

    def clear(self) -> None:
        cmd = ClearBarCommand(self.model, self.model.selected_bars())
        if cmd.changes_anything:
            self.push(cmd)

    def set_beat_grid(self, bpm, first_downbeat) -> None:
        if self.model.song is None:
            return
        try:
            cmd = BeatGridCommand(self.model, bpm, first_downbeat)
        except FuritsukeError as err:
            self.prompter.show_error(err)
            self.model.reject_grid(engine_text.error_text(err))
            return
        self.push(cmd)

    def fix_tempo(self, take_id: int, bpm: float, first_beat: float) -> None:
        """Fix tempo…: cut one library take on ``bpm`` from ``first_beat`` (s), undoably."""
        if self.model.library is None:
            return
        try:
            cmd = fix_tempo_command(self.model, int(take_id), float(bpm), float(first_beat))
        except FuritsukeError as err:
            self.prompter.show_error(err)
            return
        self.push(cmd)

    def set_settings(self, settings: dict) -> None:
        settings = {**self.model.settings, **settings}
        if settings != self.model.settings:
            self.push(SettingsCommand(self.model, settings))

    def set_focus(self, name: str) -> None:
        """The candidate panel's Focus: the same setting as Settings ▸ Search: focus."""
        self.set_settings({"focus": str(name)})

    def generate(self) -> None:
        m = self.model
        if not m.ready:
            self.prompter.show_error(i18n.tr("Open a song and a library with moves before generating."))
            return
        _, job = engine_jobs.generate_job(m)

        def done(result):
            group = None if isinstance(result, list) else result  # a group's GroupDance
            dances = result if group is None else [x.dance for x in group.dancers]
            self.push(GenerateCommand(m, result))
            text = generated_message(dances[m.current_dancer])
            if len(dances) > 1:  # a group: each dancer got its bars
                text = i18n.tr("{count} dancers generated; {dancer}: {message}", count=len(dances),
                               dancer=m.dancer(m.current_dancer).name, message=text)
            solver = self.group_play.generated(group) if group is not None else ""  # staged as made
            self.prompter.info(text + (i18n.tr("; ") + solver if solver else ""))

        # the dance would not be what the bars and Settings say if these changed meanwhile
        self.jobs.start(i18n.tr("Generating"), job, done,
                        on_cancel=lambda: self.prompter.info(i18n.tr("Generate cancelled")),
                        valid_while=lambda: m.revision("song", "library", "locks", "group", "settings:music_weight",
                                                       "settings:fps"),
                        on_stale=lambda: self.prompter.info(
                            i18n.tr("The bars or settings changed while generating; press Generate again.")))

    # ================================================================== arrivals
    def confirm_discard(self) -> bool:
        """Whether the unsaved changes may go (saved first if the user says so)."""
        if not self.is_modified():
            return True
        answer = self.prompter.unsaved_changes()
        if answer == "save":
            return self.save()
        return answer == "discard"

    def new_project(self) -> None:
        if self.confirm_discard():
            self.arrive(self.model.reset, demo=False, dirty=False)

    def open_path(self, path) -> None:
        """Open whatever ``path`` is: a project, a song, a motion file (BVH, VMD, ...) or folder."""
        p = Path(path)
        if formats.is_motion(p):
            self.import_bvh([str(p)])
        elif p.suffix.lower() in AUDIO_SUFFIXES:
            self.open_song(str(p))
        elif p.suffix.lower() in PROJECT_SUFFIXES:
            self.open_project(str(p))
        else:
            motions = "/".join(s[1:] for s in formats.import_suffixes())
            self.prompter.show_error(i18n.tr("{path}: not a project, song (wav/flac/ogg/mp3), motion file ({motions}) "
                                             "or folder", path=p, motions=motions))

    def open_song(self, path) -> None:
        """Analyse a song in the background; then the timeline starts over on it."""
        if self.model.library is None:
            self.libraries.open_default()

        def done(song):
            # a saved project now has a new timeline that is not on disk yet
            self.arrive(lambda: self.model.set_song(song), demo=False, dirty=bool(self.model.project_path))
            self.prompter.info(i18n.tr("{song}: %n bars at {bpm} BPM", None, self.model.n_bars, song=Path(path).name, bpm=f"{song.tempo:.1f}"))

        self.jobs.start(i18n.tr("Analysing {name}", name=Path(path).name),
                        engine_jobs.song_job(path, app_settings.cache_dir()), done)

    def import_bvh(self, paths, song=None, offset=None) -> None:
        """Import motion files (every readable format: BVH, VMD, ...) and folders of them into the
        project's library in the background (the user's own library, when the project is on the demo's).

        When a VMD is among them (or in a folder given), the user is asked for the model
        (PMX/PMD) it was made for (``Prompter.motion_model``): every VMD is read on that
        model's rig; skipped, on the standard MMD skeleton. ``song`` (File ▸ Import Motion with
        Its Song…): the song the takes were danced to; they are cut on its bars, each at
        ``offset`` s into it (None: found from the motion), as ``library import --song``."""
        model = None
        if formats.read_on_a_model(paths):
            first = Path(next(iter(paths)))
            model = self.prompter.motion_model(str(first if first.is_dir() else first.parent))
            if model is None:
                self.prompter.info(i18n.tr("No model given: the VMD files are read on the standard MMD skeleton"))
        self.libraries.import_paths(paths, model=model, song=song, offset=offset)

    def load_demo(self) -> None:
        """The built-in demo song and moves (made on first use), opened with its
        dance already generated and bar 1 selected (its six previews move)."""
        from .models import demo_early

        data_dir, cache_dir = app_settings.data_dir(), app_settings.cache_dir()
        job = demo_early.take(data_dir, cache_dir) or engine_jobs.demo_job(data_dir, cache_dir)
        preparing = i18n.tr("Preparing the demo…")
        self.preparing.emit(preparing)

        def done(result):
            paths, lib, song, dance = result
            self.preparing.emit("")

            def install():
                self.model.reset()
                self.model.set_library(lib, paths.library_path)
                self.model.set_song(song)
                GenerateCommand(self.model, dance).redo()  # the demo's starting state, not an edit to undo
                self.model.set_selection(0)

            self.arrive(install, demo=True, dirty=False)

        def failed(message):
            self.preparing.emit("")
            self.prompter.show_error(message)

        self.jobs.start(preparing.rstrip("…"), job, done, on_error=failed, on_cancel=lambda: self.preparing.emit(""))

    def restore_recovery(self, doc: dict) -> None:
        self.open_project(doc.get("project_path"), document=doc["project"], restored=True)

    def open_project(self, path, *, document: Optional[dict] = None, restored: bool = False) -> None:
        """Open a project file (or a recovered document for it); the song is
        analysed and the dance rebuilt in the background (``ProjectArrival.open``).
        Until everything is found and checked the document stays as it was."""
        self.projects.open(path, document=document, restored=restored)

    # ================================================================== saving
    def save(self) -> bool:
        if not self.model.project_path:
            return self.save_as()
        return self.save_project(self.model.project_path)

    def save_as(self) -> bool:
        path = self.prompter.save_path("dance" + project_file.SUFFIX)
        if not path:
            return False
        if not Path(path).suffix:
            path += project_file.SUFFIX
        return self.save_project(path)

    def save_project(self, path) -> bool:
        path = str(Path(path).resolve())
        m = self.model
        was_demo = m.is_demo
        m.set_demo(False)  # saved, it is the user's project
        try:
            doc = m.to_json(path)
            project_file.write_json_atomic(path, doc)
        except (FuritsukeError, OSError) as err:
            m.set_demo(was_demo)
            self.prompter.show_error(err)
            return False
        m.set_project_path(path)
        self.set_clean()
        app_settings.add_recent_project(path)
        self.recovery.clear()
        self.recovery.keep_saved_copy(path, doc)
        self.prompter.info(i18n.tr("Saved {path}", path=path))
        return True

    def export_suggestion(self) -> str:
        """Where Export first proposes to write: beside the project, named after it
        (else after the song; the demo's dance is demo_dance.bvh)."""
        m = self.model
        if m.project_path:
            return str(Path(m.project_path).with_suffix(".bvh"))
        if m.is_demo:
            return "demo_dance.bvh"
        if m.song_path:
            return Path(m.song_path).stem + "_dance.bvh"
        return "dance.bvh"

    def export_bvh(self, path) -> bool:
        """Write the dance as BVH now (the smoke test's export): the same writer as File ▸ Export."""
        from .models import export as export_model

        if self.model.dance is None:
            self.prompter.show_error(i18n.tr("Nothing to export yet: press Generate first."))
            return False
        try:
            export_model.write_dance(self.model.dance.motion, str(path), "bvh")
        except (FuritsukeError, OSError, ValueError) as err:
            self.prompter.show_error(err)
            return False
        self.prompter.info(i18n.tr("Exported {path}", path=path))
        return True

    def export_dance(self, path: str, fmt: str, options: dict, dancer: Optional[str] = None) -> None:
        """Write the dance as ``fmt`` (vmd, vrma, glb, bvh) in the background; progress in the
        status bar, a target that cannot be written as one line. A group (``dancer``
        ``"current"`` or ``"all"``): the current dancer placed on the stage, or every one
        (``app.models.export.group_export_job``: a folder of files, or one GLB scene)."""
        from .models import export as export_model

        if self.model.dance is None:
            self.prompter.show_error(i18n.tr("Nothing to export yet: press Generate first."))
            return
        if self.model.n_dancers > 1 and dancer is not None:
            placed = self.group_play.placed("all" if dancer == "all" else self.model.dancer(self.model.current_dancer).name)
            if placed is None and self.group_play.staging:  # the editor is placing them: export once it has
                self.prompter.info(i18n.tr("Exporting once the dancers are placed on the stage…"))
                self.group_play.when_staged(lambda: self.export_dance(path, fmt, options, dancer))
                return
            if placed is None:
                self.prompter.show_error(i18n.tr("The dancers are not on the stage yet: give every dancer a dance "
                                                 "(Generate) and wait for them to be placed."))
                return
            job = export_model.group_export_job(placed, path, fmt, options, every=dancer == "all")
        else:
            job = export_model.export_job(self.model.dance.motion, path, fmt, options)
        self.jobs.start(i18n.tr("Exporting {name}", name=Path(path).name), job,
                        lambda p: self.prompter.info(i18n.tr("Exported {path}", path=p)),
                        lambda msg, *rest: self.prompter.show_error(msg))

    # ================================================================== recovery
    def _autosave(self, *_) -> None:
        """Write the recovery file after every change (atomic); remove it when
        nothing is unsaved."""
        if self._closed:
            return  # the stack is being torn down with the window
        if not self.is_modified():
            self.recovery.clear()
            return
        self.write_recovery()

    def write_recovery(self) -> bool:
        """Write the recovery file now. Never raises: when the model cannot be
        written (a bug left it half-changed), the previous recovery file is kept."""
        try:
            project = self.model.to_json()
        except Exception as err:
            log.warning("autosave failed: %s: %s", type(err).__name__, err)
            return False
        return self.recovery.write(project, self.model.project_path)

    def save_after_crash(self) -> Optional[bool]:
        """The crash hook's first step: keep the user's work. Writes the recovery
        file when there are unsaved changes or an edit failed half-way; None when
        there was nothing to keep, else whether it was written."""
        force, self._edit_failed = self._edit_failed, False
        if self._closed or not (force or self.is_modified()):
            return None
        return self.write_recovery()

    def pending_recovery(self) -> Optional[dict]:
        return self.recovery.pending()

    def discard_recovery(self) -> None:
        """The user declined to restore the unsaved changes of the last session."""
        self.recovery.clear()
