"""The main window: its widgets and docks, its actions, its dialogs and the status bar.

Layout as in the paper's figure 3: the candidate panel top-left, the dance
(main viewport) on the right, the bar timeline along the bottom. The document
(model, undo stack, jobs, recovery) is ``self.document`` (``app.document``):
actions call it, and its questions come back through ``self.prompter``.

Where the rest lives: the actions, menus and toolbar are tables in
``window_actions`` (which also enables them); the job display is
``job_status.JobStatus``; the layout at any size is ``window_layout``; the
demo's Play button and hint are ``play_overlay``; the import's result panel is
``import_result``; the Help dialog is ``help_dialog``. A new dock is one
``add_dock`` line here, and its View-menu toggle comes with it.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QDialog, QDockWidget, QFileDialog, QLabel, QMainWindow, QMenu, QVBoxLayout, QWidget

from .. import settings as app_settings
from ..document import DocumentController
from ..models.formats import import_patterns, is_motion
from .candidate_panel import CandidatePanel
from .export_dialog import ExportDialog
from . import group_figures, import_result, window_actions, window_layout
from .beat_grid_editor import BeatGridEditor
from .dialogs import BeatGridDialog, SettingsDialog
from .job_status import JobStatus
from .play_overlay import Hint, PlayOverlay
from .prompter import WindowPrompter
from .library_panel import library_dock
from .move_map_panel import move_map_dock
from .stage_dock import stage_dock
from .import_song_dialog import ImportWithSongDialog
from .timeline_modes import ModesLayer
from .timeline_view import TimelineView
from .. import i18n, wording
from engine.errors import FuritsukeError


class MainWindow(QMainWindow):
    def __init__(self, parent=None, *, interactive: bool = True):
        super().__init__(parent)
        # interactive=False: no modal dialogs (tests, smoke test); errors are recorded.
        self.prompter = WindowPrompter(self, interactive)
        self.document = DocumentController(self.prompter, self)
        self.model = self.document.model
        self.undo_stack = self.document.undo_stack
        self.jobs = self.document.jobs
        self._loop_bars: Optional[tuple[float, float]] = None  # (start, end) s while looping bars
        self._playback_song = None  # the analysed song the player has loaded
        self.import_result = None  # the panel of the last import that needed attention
        self.last_import = None  # (report, paths) of the last import
        self._shown_take = None  # the take the viewport shows while there is no dance (show_take)
        self.help_dialog = None
        self.docks: list[QDockWidget] = []  # in the View menu's order
        self.setObjectName("MainWindow")
        self.setAcceptDrops(True)
        self.setWindowIcon(window_actions.icon("furitsuke"))
        self.texts = i18n.Texts(self)  # what is set again when the language is switched (View ▸ Language)

        from ..playback import Playback
        from .skeleton_view import SkeletonView

        self.playback = Playback(self)
        self.viewport = SkeletonView(mode="viewport")
        self.viewport.setObjectName("viewport")
        self.viewport.setContextMenuPolicy(Qt.ActionsContextMenu)
        central = QWidget(self)
        lay = QVBoxLayout(central)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(0)
        self.hint = Hint(central)
        lay.addWidget(self.hint)
        lay.addWidget(self.viewport, 1)
        self.setCentralWidget(central)
        self.play_overlay = PlayOverlay(self.viewport, "", keep_clear=self.viewport.figure_region)
        self.texts.add(self.play_overlay.set_texts, lambda: i18n.tr("▶  Play the demo"))
        self.play_overlay.clicked.connect(self.toggle_play)

        self.panel = CandidatePanel(self.model, self)
        self.panel.music_clock = lambda: self.playback.position() if self.playback.is_playing() else None
        self.panel_dock = self.add_dock(self.panel, lambda: i18n.tr("Candidates"), "candidatesDock",
                                        Qt.LeftDockWidgetArea)
        self.timeline = TimelineView(self.model, self)
        self.timeline.modes = ModesLayer(self.timeline)  # the group's mode bands and formation ticks
        self.timeline_dock = self.add_dock(self.timeline, lambda: i18n.tr("Timeline"), "timelineDock",
                                           Qt.BottomDockWidgetArea)
        self.model.dancersChanged.connect(lambda: window_layout.fit_timeline(self))  # after the timeline's rows
        self.library_dock = library_dock(self)  # the takes, their tempo, Fix tempo… (View ▸ Library)
        self.move_map_dock = move_map_dock(self)  # every move on a plane (View ▸ Move Map)
        self.stage_dock = stage_dock(self)  # the dancers on the stage, seen from above (View ▸ Stage)
        self.document.group.clock = self.playback.position  # a formation edit with no bar selected: the play head's
        self.setCorner(Qt.BottomLeftCorner, Qt.BottomDockWidgetArea)
        self.setCorner(Qt.BottomRightCorner, Qt.BottomDockWidgetArea)
        # Beat-by-beat grid edits on the timeline (drag, insert/delete, tempo from a bar,
        # halve/double, tap tempo): their own module, one command per edit.
        self.beat_grid_editor = BeatGridEditor(self.model, self.document.push, self.timeline,
                                               self.playback.position, self)
        self.beat_grid_editor.editFailed.connect(lambda msg: self.statusBar().showMessage(msg, 8000))
        self.beat_grid_editor.tapping.connect(lambda text: self.statusBar().showMessage(text, 8000))
        for a in self.beat_grid_editor.actions:
            self.addAction(a)  # shortcuts work wherever the focus is

        window_actions.build(self)
        self.act_in_place.setChecked(app_settings.previews_in_place())
        self.act_dancer_names.setChecked(app_settings.dancer_names_shown())
        self.panel.set_in_place(self.act_in_place.isChecked())
        self.viewport.addAction(self.act_more_like_here)
        self._build_status_bar()
        self._connect()
        self.texts.add(self._update_title)
        self.texts.add(self._update_actions)
        window_layout.apply_minimums(self)
        self.resize(1400, 900)
        window_layout.default_docks(self)
        s = app_settings.settings()
        window_layout.restore_layout(self, s.value("window/geometry"), s.value("window/state"))

    def add_dock(self, widget: QWidget, title, name: str, area) -> QDockWidget:
        """A dock holding ``widget``, titled ``title()``, toggled from the View menu
        (call before the menus are built, in ``__init__``)."""
        dock = QDockWidget(self)
        self.texts.add(dock.setWindowTitle, title)
        dock.setObjectName(name)
        dock.setWidget(widget)
        self.addDockWidget(area, dock)
        self.docks.append(dock)
        return dock

    # What tests, the smoke test and the crash hooks read of the window.
    @property
    def errors(self) -> list[str]:
        return self.prompter.errors

    def is_modified(self) -> bool:
        return self.document.is_modified()

    def save_project(self, path) -> bool:
        return self.document.save_project(path)

    def wait_idle(self, timeout_s: float = 300.0) -> bool:
        return self.document.wait_idle(timeout_s)

    def show_error(self, message: str, details: str = "", *, dialog: bool = True):
        self.prompter.show_error(message, details, dialog=dialog)

    def save_after_crash(self) -> Optional[bool]:
        return self.document.save_after_crash()

    def set_previews_in_place(self, on: bool):
        """View ▸ Candidates Dance in Place, kept for the next start."""
        self.act_in_place.setChecked(bool(on))
        self.panel.set_in_place(on)
        app_settings.set_previews_in_place(on)

    # ================================================================== construction
    def set_dancer_names(self, on: bool):
        """View ▸ Dancer Names: a group's names over its figures in the viewport (remembered)."""
        app_settings.set_dancer_names_shown(on)
        self.act_dancer_names.setChecked(bool(on))
        self._dance_changed()

    def set_language(self, language: str):
        """Switch the editor's language now (every open window follows) and keep it for the next start."""
        i18n.switch(language)
        for code, a in self.language_actions.items():
            a.setChecked(code == i18n.current_language())

    def _build_status_bar(self):
        sb = self.statusBar()
        self.job_status = JobStatus(self.jobs, sb)
        self.job_progress, self.job_cancel = self.job_status.progress, self.job_status.cancel
        self.audio_label = QLabel(self)
        self.time_label = QLabel(self)
        sb.addPermanentWidget(self.audio_label)
        sb.addPermanentWidget(self.time_label)
        self._audio_reason = None  # why there is no audio output, once said
        # After a switch: the play head's bar and the audio notice said again; a passing
        # message (said in the old language about something already done) is taken away.
        self.texts.add(lambda: self._show_time(self.playback.position()) if self.time_label.text() else None)
        self.texts.add(lambda: self._audio_unavailable(self._audio_reason) if self._audio_reason else None)
        self.texts.add(sb.clearMessage)
        self.texts.add(self._import_result_again)
        self.texts.add(self._say_press_generate)

    def _connect(self):
        m, d = self.model, self.document
        d.modifiedChanged.connect(self._update_title)
        d.arriving.connect(self.playback.pause)
        d.projectLoaded.connect(self._project_loaded)
        d.preparing.connect(self._preparing)
        d.imported.connect(self.show_import_result)
        self.undo_stack.indexChanged.connect(self._update_actions)
        m.songChanged.connect(self._song_changed)
        m.danceChanged.connect(self._dance_changed)
        m.stagedChanged.connect(self._dance_changed)  # the group placed on the stage: every dancer in the viewport
        m.selectionChanged.connect(self._update_actions)
        m.selectionChanged.connect(self._selection_changed)
        m.barsChanged.connect(self._update_actions)
        m.libraryChanged.connect(self._update_actions)
        m.libraryChanged.connect(self._dance_changed)
        m.projectPathChanged.connect(self._update_title)
        m.demoChanged.connect(self._update_title)
        self.panel.markRequested.connect(d.mark)
        self.panel.badRequested.connect(lambda seg, on: d.mark(seg, on, "bad"))
        self.panel.moreLikeRequested.connect(self.more_like)
        self.panel.partRequested.connect(d.mark_part)
        self.panel.focusRequested.connect(d.set_focus)
        self.panel.pageNeeded.connect(d.derive_page)
        self.panel.searchRequested.connect(self.search)
        self.panel.differentRequested.connect(self.something_different)
        self.panel.clearFilterRequested.connect(d.clear_filter)
        self.panel.setRequested.connect(d.set_candidate)
        self.panel.errorOccurred.connect(lambda msg: self.statusBar().showMessage(msg, 8000))
        self.recent_menu.aboutToShow.connect(self._fill_recent)
        self.timeline.seekRequested.connect(self.seek)
        self.timeline.gridRequested.connect(d.set_beat_grid)
        self.timeline.menuRequested.connect(lambda global_pos: self.bar_menu().exec(global_pos))
        self.playback.positionChanged.connect(self._position_changed)
        self.playback.stateChanged.connect(self._play_state_changed)
        self.playback.audioUnavailable.connect(self._audio_unavailable)
        self.jobs.jobFailed.connect(lambda title, msg, tb: self.show_error(msg, tb))

    # ================================================================== state display
    def _update_title(self, *_):
        name = Path(self.model.project_path).name if self.model.project_path else (
            i18n.tr("Demo") if self.model.is_demo else i18n.tr("Untitled"))
        self.setWindowTitle(f"{name}[*] — Furitsuke")
        self.setWindowModified(self.document.is_modified())

    def _update_actions(self, *_):
        window_actions.update_actions(self)

    def _selection_changed(self):
        # looping follows the selection: a newly selected bar loops instead
        if self._loop_bars is not None and self.playback.is_playing():
            bars = self.model.selected_bars()
            if bars:
                self._loop_bars = (self.model.bar_time(bars[0])[0], self.model.bar_time(bars[-1])[1])
                self.seek(self._loop_bars[0])
            else:
                self._loop_bars = None

    def _project_loaded(self):
        demo = self.model.is_demo
        self.hint.setVisible(demo)
        if demo:  # the demo opens with its dance made: one click on the big Play
            self.play_overlay.show_over()
        else:
            self.play_overlay.hide()

    def _preparing(self, text: str):
        """The demo is being made (``text``), or no longer ("")."""
        self.panel.set_waiting(text)
        if text or self.model.song is None:
            self.viewport.set_label(text)

    def _song_changed(self):
        base = self.model.analysed_song
        if base is not self._playback_song:  # a new song (not a new grid on the same one)
            self._playback_song = base
            self.playback.load(self.model.song)
        self._update_actions()

    def _dance_changed(self):
        d = self.model.dance
        take = None if d is not None else self._take_on_show()
        if take is None:
            self._shown_take = None
            self.viewport.set_loop(None)
            group_figures.show(self.viewport, self.model, d, names=self.act_dancer_names.isChecked())
        self._say_press_generate()
        if d is not None:
            self.viewport.set_label("")
        self.viewport.set_time(self.playback.position())
        self._update_actions()

    def _take_on_show(self):
        """The take the viewport shows while there is no dance (the first one an import
        brought), when it is still in the library open now."""
        lib = self.model.library
        if self._shown_take is None or lib is None:
            return None
        return next((t for t in lib.takes if t.id == self._shown_take), None)

    def show_take(self, take_id: int) -> None:
        """Until a dance is generated, the viewport plays a take as it was imported (looped on the
        play head's time), so a creator's own mocap is seen at once, not an empty stage."""
        lib = self.model.library
        if lib is None or self.model.dance is not None:
            return
        try:
            motion = lib.take_motion(int(take_id))
        except (KeyError, FuritsukeError):
            return
        self._shown_take = int(take_id)
        self.viewport.set_motion(motion)
        self.viewport.set_loop(0.0, motion.n_frames / motion.fps)
        self.viewport.set_time(self.playback.position())
        self._say_press_generate()

    def _say_press_generate(self):
        """The viewport's painted hint (again after a language switch), when it is showing: with no
        dance, "Press Generate"; over an imported take, which take it is."""
        if self.model.dance is not None or not self.model.ready:
            return
        take = self._take_on_show()
        if take is None:
            self.viewport.set_label(i18n.tr("Press Generate to see the whole dance"))
        else:
            self.viewport.set_label(i18n.tr("{take}, as imported: press Generate to dance your moves to the song",
                                            take=wording.take_name(self.model.library, take.path)))

    def _position_changed(self, t: float):
        loop = self._loop_bars
        if loop is not None and self.playback.is_playing() and not (loop[0] - 0.05 <= t < loop[1]):
            self.seek(loop[0])
            return
        self.timeline.set_play_position(t)
        self.viewport.set_time(t)
        self._show_time(t)

    def _show_time(self, t: float):
        """The status bar's clock: the play head's time and bar."""
        bar = self.model.bar_at_time(t)
        self.time_label.setText(f"{int(t // 60)}:{t % 60:05.2f}" + (i18n.tr("  bar {bar}", bar=bar + 1) if bar is not None else ""))

    def _play_state_changed(self, playing: bool):
        window_actions.show_play_state(self, playing)
        if playing:
            self.play_overlay.hide()

    def _audio_unavailable(self, reason: str):
        # said once, and kept visible at the right of the status bar
        self._audio_reason = reason
        self.audio_label.setText(i18n.tr("No audio output: playing on a silent clock"))
        self.audio_label.setToolTip(reason)

    # ================================================================== edits
    def search(self):
        self.hint.hide()
        self.document.search()

    def something_different(self):
        self.hint.hide()
        self.document.something_different()

    def more_like(self, seg_id: int, bar=None):
        self.hint.hide()
        self.document.more_like(seg_id, bar)

    def more_like_bar(self):
        """Timeline: more like the move the selected bar has (the one the dancer dances there)."""
        m = self.model
        bar = m.selected_bar
        move = None if bar is None else m.danced_move(bar)
        if move is not None:
            self.more_like(move, bar)

    def more_like_playing(self):
        """Viewport: more like the move at the play head, for its bar."""
        m = self.model
        if m.song is None:
            return
        bar = m.song.bar_at(self.playback.position())
        move = None if bar is None else m.danced_move(bar)
        if move is not None:
            self.more_like(move, bar)

    def lock_toggled(self):
        # the action has already flipped its check mark: it says what the bars are to become
        self.document.lock(self.act_lock.isChecked())
        self._update_actions()

    def toggle_mark(self, i: int):
        """Candidate ``i`` (0-5) of the page marked good, or no longer."""
        seg = self.panel.page_ids()[i] if i < len(self.panel.page_ids()) else None
        if seg is not None and self.model.selected_bar is not None:
            self.document.mark(seg, seg not in self.model.searches.marks(self.model.selected_bar))

    def pick(self, i: int):
        """Candidate ``i`` (0-5) of the page selected."""
        seg = self.panel.page_ids()[i] if i < len(self.panel.page_ids()) else None
        if seg is not None:
            self.model.set_selected_candidate(seg)

    def toggle_play(self):
        if self.model.song is not None:
            self._loop_bars = None
            self.playback.toggle()

    def toggle_play_bars(self):
        """Hear the selected bars over and over (the previews move in time with them)."""
        m = self.model
        bars = m.selected_bars()
        if m.song is None or not bars:
            return
        if self.playback.is_playing() and self._loop_bars is not None:
            self._loop_bars = None
            self.playback.pause()
            return
        self._loop_bars = (m.bar_time(bars[0])[0], m.bar_time(bars[-1])[1])
        self.seek(self._loop_bars[0])
        self.playback.play()

    def seek(self, t: float):
        self.playback.seek(float(t))
        self.viewport.set_time(float(t))

    # ================================================================== dialogs
    def bar_menu(self) -> QMenu:
        """What a right-click on the timeline offers for the selected bars."""
        return window_actions.bar_menu(self)

    def show_help(self, tab: str = "workflow"):
        from .help_dialog import HelpDialog

        self.help_dialog = HelpDialog([self.act_undo, self.act_redo] + self.actions(), self, tab=tab)
        if self.prompter.interactive:
            self.help_dialog.show()
        return self.help_dialog

    def rename_dancer_dialog(self):
        """Edit ▸ Dancers ▸ Rename Dancer…: a new name for the current dancer (asked only when
        the window may show dialogs)."""
        from PySide6.QtWidgets import QInputDialog

        m = self.model
        if not self.prompter.interactive:
            return
        i = m.current_dancer
        name, ok = QInputDialog.getText(self, i18n.tr("Rename Dancer"), i18n.tr("Name of {name}:", name=m.dancer(i).name),
                                        text=m.dancer(i).name)
        if ok:
            self.document.dancers.rename(i, name)

    def beat_grid_dialog(self):
        m = self.model
        if m.song is None:
            return
        dlg = BeatGridDialog(m.grid_origin(), m.grid.get("bpm"), float(m.song.bar_beats[0, 0]),
                             m.grid.get("first_downbeat"), float(m.song.duration), self)
        if dlg.exec():
            bpm, down = dlg.values()
            if (bpm, down) != (m.grid.get("bpm"), m.grid.get("first_downbeat")):
                self.document.set_beat_grid(bpm, down)

    def settings_dialog(self):
        dlg = SettingsDialog(self.model.settings, self)
        if dlg.exec():
            self.document.set_settings(dlg.values())

    def open_project_dialog(self):
        self._open_in_place("project", i18n.tr("Open Project"), i18n.tr("Furitsuke projects (*.furitsuke *.json)"),
                            self.document.open_project)

    def open_song_dialog(self):
        self._open_in_place("song", i18n.tr("Open Song"), i18n.tr("Audio (*.wav *.flac *.ogg *.mp3)"),
                            self.document.open_song)

    def _open_in_place(self, kind: str, title: str, file_filter: str, open_file):
        """Ask for a file to replace this document (after asking to save it); the dialog opens
        where the last file of that ``kind`` was found (``app_settings.start_folder``)."""
        if not self.document.confirm_discard():
            return
        path, _ = QFileDialog.getOpenFileName(self, title, self._start(kind), file_filter)
        if path:
            app_settings.remember_folder(kind, path)
            open_file(path)

    def _start(self, kind: str) -> str:
        return app_settings.start_folder(kind, self.model.project_path)

    def import_dialog(self):
        """A folder: every motion file in it, at any depth (the format table's suffixes)."""
        path = QFileDialog.getExistingDirectory(self, i18n.tr("Import Motion Folder"), self._start("motion"))
        if path:
            app_settings.remember_folder("motion", path)
            self.document.import_bvh([path])

    def import_files_dialog(self):
        """Motion files of any format the library reads (BVH, VMD, ...: the format table)."""
        paths, _ = QFileDialog.getOpenFileNames(self, i18n.tr("Import Motion Files"), self._start("motion"),
                                                i18n.tr("Motion files ({patterns})", patterns=import_patterns()))
        if paths:
            app_settings.remember_folder("motion", paths[0])
            self.document.import_bvh(paths)

    def import_with_song_dialog(self):
        """Motion files with the song they were danced to (and, optionally, the offset): cut on its bars."""
        dialog = ImportWithSongDialog(import_patterns(), self)
        if self.prompter.interactive and dialog.exec() == QDialog.Accepted:
            paths, song, offset = dialog.choice()
            self.document.import_bvh(paths, song=song, offset=offset)

    def export_dialog(self):
        if self.model.dance is None:
            self.show_error(i18n.tr("Nothing to export yet: press Generate first."))
            return
        m = self.model
        current = m.dancer(m.current_dancer).name if m.n_dancers > 1 else None
        dialog = ExportDialog(app_settings.settings(), self.export_suggestion(), self, current_dancer=current)
        if self.prompter.interactive and dialog.exec() == QDialog.Accepted:
            c = dialog.choice()
            self.export_dance(c.path, c.fmt, c.options, c.dancer)

    def export_dance(self, path: str, fmt: str, options: dict, dancer=None):
        """File ▸ Export's work, done by the document (also what tests call)."""
        self.document.export_dance(path, fmt, options, dancer)

    def export_suggestion(self) -> str:
        return self.document.export_suggestion()

    def show_import_result(self, report, paths):
        """The status bar says what came in; when something was refused or nothing
        was found, a panel that stays lists the files and why."""
        n = len(self.model.library) if self.model.library is not None else 0
        self.last_import = (report, [str(p) for p in paths])
        self._show_first_imported(report)
        shown = self.import_result
        self.import_result = import_result.present(report, paths, n, self.prompter, self.import_result, self)
        if self.import_result is not None and self.import_result is not shown:
            self.import_result.checkTempo.connect(self.check_tempo)

    def _show_first_imported(self, report) -> None:
        """The first take the import brought, in the viewport, while there is no dance; and bar 1
        selected when no bar is, so the candidate cards show the new library's moves."""
        lib = self.model.library
        if lib is None or self.model.dance is not None or not report.imported:
            return
        wanted = {str(Path(p).resolve()) for p in report.imported}
        take = next((t for t in lib.takes if str(Path(t.path).resolve()) in wanted), None)
        if take is not None:
            self.show_take(take.id)
        if self.model.ready and self.model.n_bars and self.model.selection() is None:
            self.timeline.select_bar(0)  # the candidates show the new moves at once, as the demo's do

    def check_tempo(self, take_id: int):
        """An import's Check tempo…: the Library (View ▸ Library) shown, Fix tempo… open on the take."""
        lib = self.model.library
        if lib is None or int(take_id) not in {t.id for t in lib.takes}:  # another library was opened since
            self.prompter.info(i18n.tr("That take is not in the library open now"))
            return None
        self.library_dock.show()
        self.library_dock.raise_()
        return self.library_dock.widget().open_fix_tempo(int(take_id))

    def _import_result_again(self):
        """The last import's panel, if one is open, said again (after a language switch)."""
        old = self.import_result
        if old is None or self.last_import is None:
            return
        n = len(self.model.library) if self.model.library is not None else 0
        self.import_result = import_result.ImportResultDialog(*self.last_import, n, self)
        if old.isVisible():
            self.import_result.setGeometry(old.geometry())
            self.import_result.show()
        old.close()
        old.deleteLater()

    def _fill_recent(self):
        window_actions.fill_recent(self.recent_menu, self.document)

    # ================================================================== window events
    def dragEnterEvent(self, ev):
        if ev.mimeData().hasUrls() and any(u.isLocalFile() for u in ev.mimeData().urls()):
            ev.acceptProposedAction()

    def dropEvent(self, ev):
        paths = [u.toLocalFile() for u in ev.mimeData().urls() if u.isLocalFile()]
        motions = [p for p in paths if is_motion(p)]
        others = [p for p in paths if p not in motions]
        if motions:
            self.document.import_bvh(motions)
        for p in others:
            self.document.open_path(p)
        ev.acceptProposedAction()

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        window_layout.relayout(self, ev.oldSize())

    def closeEvent(self, ev):
        if not self.document.confirm_discard():
            ev.ignore()
            return
        s = app_settings.settings()
        window_layout.save_layout(self, s)
        s.sync()
        self.playback.close()
        self.document.close()
        ev.accept()
