"""The main window: menus, toolbar, docks, status bar; the editor's actions.

Layout as in the paper's figure 3: the candidate panel top-left, the dance
(main viewport) on the right, the bar timeline along the bottom. The document
(model, undo stack, jobs, recovery) is ``self.document`` (``app.document``):
actions call it, and its questions come back through ``self.prompter``. The
window keeps the widgets, the actions, the dialogs, playback and the status bar.
"""
from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Optional

from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QAction, QActionGroup, QIcon, QKeySequence
from PySide6.QtWidgets import (
    QDialog,
    QDockWidget,
    QFileDialog,
    QLabel,
    QMainWindow,
    QMenu,
    QProgressBar,
    QPushButton,
    QToolBar,
    QVBoxLayout,
    QWidget,
)

from .. import settings as app_settings
from ..document import DocumentController
from .candidate_panel import CandidatePanel
from .export_dialog import ExportDialog
from . import window_layout
from .beat_grid_editor import BeatGridEditor
from .dialogs import BeatGridDialog, SettingsDialog
from .prompter import WindowPrompter
from .library_panel import library_dock
from .timeline_view import TimelineView
from .. import i18n

log = logging.getLogger("furitsuke.app")


def _icon(name: str) -> QIcon:
    path = Path(__file__).resolve().parents[1] / "resources" / f"{name}.svg"
    return QIcon(str(path)) if path.exists() else QIcon()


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
        self.help_dialog = None
        self.setObjectName("MainWindow")
        self.setAcceptDrops(True)
        self.setWindowIcon(_icon("furitsuke"))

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
        self.texts = i18n.Texts(self)  # what is set again when the language is switched (View ▸ Language)
        self.hint = QLabel(central)
        self.texts.add(self.hint.setText, lambda: i18n.tr(
            "Click a bar, press Search. Drop your own BVH folder and song onto the window to use your own."))
        self.hint.setObjectName("hint")
        self.hint.setWordWrap(True)
        self.hint.setStyleSheet("#hint { background: #2d4b6e; color: white; padding: 8px; font-size: 13px; }")
        self.texts.add(self.hint.setToolTip, lambda: i18n.tr("Click to hide"))
        self.hint.mousePressEvent = lambda ev: self.hint.hide()
        self.hint.hide()
        lay.addWidget(self.hint)
        lay.addWidget(self.viewport, 1)
        self.setCentralWidget(central)
        from .play_overlay import PlayOverlay

        self.play_overlay = PlayOverlay(self.viewport, "", keep_clear=self.viewport.figure_region)
        self.texts.add(self.play_overlay.set_texts, lambda: i18n.tr("▶  Play the demo"))
        self.play_overlay.clicked.connect(self.toggle_play)

        self.panel = CandidatePanel(self.model, self)
        self.panel.music_clock = lambda: self.playback.position() if self.playback.is_playing() else None
        self.panel_dock = QDockWidget(self)
        self.texts.add(self.panel_dock.setWindowTitle, lambda: i18n.tr("Candidates"))
        self.panel_dock.setObjectName("candidatesDock")
        self.panel_dock.setWidget(self.panel)
        self.addDockWidget(Qt.LeftDockWidgetArea, self.panel_dock)
        self.timeline = TimelineView(self.model, self)
        self.timeline_dock = QDockWidget(self)
        self.texts.add(self.timeline_dock.setWindowTitle, lambda: i18n.tr("Timeline"))
        self.timeline_dock.setObjectName("timelineDock")
        self.timeline_dock.setWidget(self.timeline)
        self.addDockWidget(Qt.BottomDockWidgetArea, self.timeline_dock)
        self.library_dock = library_dock(self)  # the takes, their tempo, Fix tempo… (View ▸ Library)
        self.setCorner(Qt.BottomLeftCorner, Qt.BottomDockWidgetArea)
        self.setCorner(Qt.BottomRightCorner, Qt.BottomDockWidgetArea)
        # Beat-by-beat grid edits on the timeline (drag, insert/delete, tempo from a bar,
        # halve/double, tap tempo): their own module, one command per edit.
        self.beat_grid_editor = BeatGridEditor(self.model, self.document.push, self.timeline,
                                               self.playback.position, self)
        self.beat_grid_editor.editFailed.connect(lambda msg: self.statusBar().showMessage(msg, 8000))
        for a in self.beat_grid_editor.actions:
            self.addAction(a)  # shortcuts work wherever the focus is

        self._build_actions()
        self.viewport.addAction(self.act_more_like_here)
        self._build_menus()
        self._build_toolbar()
        self._build_status_bar()
        self._connect()
        self.texts.add(self._update_title)
        self.texts.add(self._update_actions)
        window_layout.apply_minimums(self)
        self.resize(1400, 900)
        window_layout.default_docks(self)
        self._restore_window_state()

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

    # ================================================================== construction
    def _build_actions(self):
        A = self._action
        self.act_new = A(lambda: i18n.tr("&New Project"), self.document.new_project, QKeySequence.New, "new")
        self.act_open = A(lambda: i18n.tr("&Open Project…"), self._open_project_dialog, QKeySequence.Open, "open")
        self.act_save = A(lambda: i18n.tr("&Save"), self.document.save, QKeySequence.Save, "save")
        self.act_save_as = A(lambda: i18n.tr("Save &As…"), self.document.save_as, QKeySequence.SaveAs)
        self.act_open_song = A(lambda: i18n.tr("Open &Song…"), self._open_song_dialog, QKeySequence("Ctrl+Shift+O"), "song")
        self.act_import = A(lambda: i18n.tr("&Import BVH Folder…"), self._import_dialog, QKeySequence("Ctrl+I"), "import")
        self.act_export = A(lambda: i18n.tr("&Export…"), self._export_dialog, QKeySequence("Ctrl+E"), "export")
        self.act_quit = A(lambda: i18n.tr("&Quit"), self.close, QKeySequence.Quit)
        self.act_undo = self.undo_stack.createUndoAction(self)
        self.act_undo.setShortcuts(QKeySequence.Undo)
        self.act_undo.setIcon(_icon("undo"))
        self.act_redo = self.undo_stack.createRedoAction(self)
        self.act_redo.setShortcuts(QKeySequence.Redo)
        self.act_redo.setIcon(_icon("redo"))
        # the toolbar says just Undo/Redo; the menu and the tooltip name the edit
        self.texts.add(self.act_undo.setIconText, lambda: i18n.tr("Undo"))
        self.texts.add(self.act_redo.setIconText, lambda: i18n.tr("Redo"))
        self.undo_stack.undoTextChanged.connect(self._undo_text_changed)
        self.undo_stack.redoTextChanged.connect(self._redo_text_changed)
        self.texts.add(lambda: self._undo_text_changed(self.undo_stack.undoText()))
        self.texts.add(lambda: self._redo_text_changed(self.undo_stack.redoText()))
        self.act_clear = A(lambda: i18n.tr("&Clear Bar"), self.document.clear, QKeySequence.Delete)
        # one toggle: checked while the selected bars are locked; Ctrl+L locks, Ctrl+Shift+L unlocks
        self.act_lock = A(lambda: i18n.tr("&Lock Bar"), self._lock_toggled, QKeySequence("Ctrl+L"), "lock")
        self.act_lock.setCheckable(True)
        self.act_unlock = A(lambda: i18n.tr("U&nlock Bar"), lambda: self.document.lock(False), QKeySequence("Ctrl+Shift+L"), "unlock")
        self.act_grid = A(lambda: i18n.tr("&Beat Grid…"), self._beat_grid_dialog, QKeySequence("Ctrl+B"))
        self.act_settings = A(lambda: i18n.tr("Project &Settings…"), self._settings_dialog)
        self.act_play = A(lambda: i18n.tr("&Play / Pause"), self.toggle_play, QKeySequence(Qt.Key_Space), "play")
        self.act_play.setShortcutContext(Qt.WindowShortcut)
        self.act_play_bar = A(lambda: i18n.tr("Play Selected &Bars in a Loop"), self.toggle_play_bars, QKeySequence("Shift+Space"), "play")
        self.texts.add(self.act_play_bar.setIconText, lambda: i18n.tr("Loop Bar"))
        # keys 1-6 mark candidate 1-6 good (or not); Alt+1-6 select it
        self.act_marks, self.act_picks = [], []
        for i in range(6):
            self.act_marks.append(A(lambda i=i: i18n.tr("Mark Candidate {number} Good", number=i + 1),
                                    lambda i=i: self._toggle_mark(i), QKeySequence(str(i + 1))))
            self.act_picks.append(A(lambda i=i: i18n.tr("Select Candidate {number}", number=i + 1),
                                    lambda i=i: self._pick(i), QKeySequence(f"Alt+{i + 1}")))
        # More like this from the timeline (the selected bar's move) and the viewport
        # (the move at the play head); the candidate panel has its own ≈ buttons.
        self.act_more_like = A(lambda: i18n.tr("&More Like This Bar's Move"), self.more_like_bar, QKeySequence("Ctrl+M"))
        self.act_more_like_here = A(lambda: i18n.tr("More Like the Move &Playing Now"), self.more_like_playing)
        self.act_search = A(lambda: i18n.tr("&Search"), self.search, QKeySequence("Ctrl+F"), "search")
        self.act_set = A(lambda: i18n.tr("S&et"), self.document.set_candidate, QKeySequence("Ctrl+Return"), "set")
        self.act_generate = A(lambda: i18n.tr("&Generate"), self.document.generate, QKeySequence("Ctrl+G"), "generate")
        self.act_cancel = A(lambda: i18n.tr("Cancel Job"), self.jobs.cancel_all, QKeySequence(Qt.Key_Escape))

    def _undo_text_changed(self, text):
        try:
            # the stack's own action says "prefix text"; ours is translated, and set after it
            self.act_undo.setText(i18n.tr("&Undo {action}", action=text) if text else i18n.tr("&Undo"))
            self.act_undo.setToolTip(i18n.tr("Undo {action}", action=text) if text else i18n.tr("Undo"))
        except RuntimeError:  # the stack outlives its actions while the window is destroyed
            pass

    def _redo_text_changed(self, text):
        try:
            self.act_redo.setText(i18n.tr("&Redo {action}", action=text) if text else i18n.tr("&Redo"))
            self.act_redo.setToolTip(i18n.tr("Redo {action}", action=text) if text else i18n.tr("Redo"))
        except RuntimeError:
            pass

    def _action(self, text, slot, shortcut=None, icon=None) -> QAction:
        """A window action; ``text`` is a function giving its (translated) text."""
        a = QAction(self)
        self.texts.add(a.setText, text)
        # a toolbar button shows the words alone: Qt drops "&", not a Japanese-style "(&S)"
        self.texts.add(a.setIconText, lambda: i18n.without_mnemonic(text()))
        if shortcut is not None:
            a.setShortcut(shortcut)
        if icon:
            a.setIcon(_icon(icon))
        a.triggered.connect(lambda checked=False: slot())
        self.addAction(a)
        return a

    def _menu(self, parent, title) -> QMenu:
        """A menu in ``parent`` titled ``title()`` (again after a language switch)."""
        m = parent.addMenu("")
        self.texts.add(m.setTitle, title)
        return m

    def _build_menus(self):
        mb = self.menuBar()
        m = self._menu(mb, lambda: i18n.tr("&File"))
        for a in (self.act_new, self.act_open, self.act_save, self.act_save_as):
            m.addAction(a)
        self.recent_menu = self._menu(m, lambda: i18n.tr("Recent &Projects"))
        self.recent_menu.aboutToShow.connect(self._fill_recent)
        m.addSeparator()
        for a in (self.act_open_song, self.act_import, self.act_export):
            m.addAction(a)
        m.addSeparator()
        m.addAction(self.act_quit)
        m = self._menu(mb, lambda: i18n.tr("&Edit"))
        for a in (self.act_undo, self.act_redo):
            m.addAction(a)
        m.addSeparator()
        for a in (self.act_clear, self.act_lock, self.act_unlock):
            m.addAction(a)
        m.addSeparator()
        m.addAction(self.act_grid)
        grid_menu = self._menu(m, lambda: i18n.tr("Beat Grid &Edits"))
        for a in self.beat_grid_editor.actions:
            grid_menu.addAction(a)
        m.addAction(self.act_settings)
        m = self._menu(mb, lambda: i18n.tr("&Play"))
        for a in (self.act_play, self.act_play_bar, self.act_search, self.act_more_like, self.act_set,
                  self.act_generate):
            m.addAction(a)
        cands = self._menu(m, lambda: i18n.tr("&Candidates"))
        for a in self.act_marks + self.act_picks:
            cands.addAction(a)
        m = self._menu(mb, lambda: i18n.tr("&View"))
        m.addAction(self.panel_dock.toggleViewAction())
        m.addAction(self.timeline_dock.toggleViewAction())
        m.addAction(self.library_dock.toggleViewAction())
        self.view_menu = m
        self._build_language_menu(m)
        m = self._menu(mb, lambda: i18n.tr("&Help"))
        A = self._action
        self.act_help = A(lambda: i18n.tr("&Getting Started"), lambda: self.show_help("workflow"), QKeySequence.HelpContents)
        self.act_help_keys = A(lambda: i18n.tr("&Keyboard Shortcuts"), lambda: self.show_help("shortcuts"))
        self.act_help_data = A(lambda: i18n.tr("&Where Your Data Lives"), lambda: self.show_help("data"))
        for a in (self.act_help, self.act_help_keys, self.act_help_data):
            m.addAction(a)
        self.help_menu = m

    def _build_language_menu(self, view_menu):
        """View ▸ Language: English / 日本語, each named in its own language; applied at once and saved."""
        menu = self._menu(view_menu, lambda: i18n.tr("&Language"))
        group = QActionGroup(self)
        self.language_actions = {}
        for code, name in i18n.LANGUAGES.items():
            a = menu.addAction(name)
            a.setCheckable(True)
            a.setChecked(code == i18n.current_language())
            a.setObjectName(f"language_{code}")
            group.addAction(a)
            a.triggered.connect(lambda checked=False, code=code: self.set_language(code))
            self.language_actions[code] = a

    def set_language(self, language: str):
        """Switch the editor's language now (every open window follows) and keep it for the next start."""
        i18n.switch(language)
        for code, a in self.language_actions.items():
            a.setChecked(code == i18n.current_language())

    def _build_toolbar(self):
        tb = QToolBar(self)
        self.texts.add(tb.setWindowTitle, lambda: i18n.tr("Main"))
        tb.setObjectName("mainToolBar")
        tb.setToolButtonStyle(Qt.ToolButtonTextBesideIcon)
        for a in (self.act_open_song, self.act_import, None, self.act_undo, self.act_redo, None,
                  self.act_play, self.act_play_bar, self.act_search, self.act_set, self.act_lock, self.act_generate, None, self.act_export):
            if a is None:
                tb.addSeparator()
            else:
                tb.addAction(a)
        self.addToolBar(tb)
        self.view_menu.addAction(tb.toggleViewAction())
        # Play's label changes with the state; its button keeps the width of the longest, so nothing shifts
        self.main_toolbar = tb
        self.texts.add(self._steady_play_width)

    def _steady_play_width(self):
        """Play's words in the current language, the button as wide as the longest."""
        self.play_texts = (i18n.tr("&Play"), i18n.tr("&Pause"))
        self.act_play.setIconText("")  # measured from the words the button will show
        window_layout.steady_width(self.main_toolbar, self.act_play,
                                   tuple(i18n.without_mnemonic(t) for t in self.play_texts))
        self._play_state_changed(self.playback.is_playing())

    def _build_status_bar(self):
        sb = self.statusBar()
        self.job_label = QLabel(self)
        self.job_progress = QProgressBar(self)
        self.job_progress.setRange(0, 1000)
        self.job_progress.setMaximumWidth(220)
        self.job_cancel = QPushButton(self)
        self.texts.add(self.job_cancel.setText, lambda: i18n.tr("Cancel"))
        self.job_cancel.setObjectName("cancelJobButton")
        self.job_cancel.clicked.connect(self.jobs.cancel_all)
        self.audio_label = QLabel(self)
        self.time_label = QLabel(self)
        for w in (self.job_label, self.job_progress, self.job_cancel):
            sb.addPermanentWidget(w)
            w.hide()
        sb.addPermanentWidget(self.audio_label)
        sb.addPermanentWidget(self.time_label)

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
        self.panel.focusRequested.connect(d.set_focus)
        self.panel.pageNeeded.connect(d.derive_page)
        self.panel.searchRequested.connect(self.search)
        self.panel.setRequested.connect(d.set_candidate)
        self.panel.errorOccurred.connect(lambda msg: self.statusBar().showMessage(msg, 8000))
        self.timeline.seekRequested.connect(self.seek)
        self.timeline.gridRequested.connect(d.set_beat_grid)
        self.timeline.menuRequested.connect(self._timeline_menu)
        self.playback.positionChanged.connect(self._position_changed)
        self.playback.stateChanged.connect(self._play_state_changed)
        self.playback.audioUnavailable.connect(self._audio_unavailable)
        self.jobs.jobStarted.connect(self._job_started)
        self.jobs.jobProgress.connect(self._job_progress)
        self.jobs.jobEnded.connect(self._job_ended)
        self.jobs.jobFailed.connect(lambda title, msg, tb: self.show_error(msg, tb))

    # ================================================================== state display
    def _update_title(self, *_):
        name = Path(self.model.project_path).name if self.model.project_path else (
            i18n.tr("Demo") if self.model.is_demo else i18n.tr("Untitled"))
        self.setWindowTitle(f"{name}[*] — Furitsuke")
        self.setWindowModified(self.document.is_modified())

    def _update_actions(self):
        m = self.model
        has_sel = m.selection() is not None
        bars = m.selected_bars()
        self.act_search.setEnabled(m.ready and has_sel)
        self.act_more_like.setEnabled(m.ready and m.selected_bar is not None
                                      and m.bar(m.selected_bar).segment is not None)
        self.act_more_like_here.setEnabled(m.ready and m.dance is not None)
        self.act_set.setEnabled(self.panel.can_set())  # the panel's Set says the same
        self.act_generate.setEnabled(m.ready)
        self.act_export.setEnabled(m.dance is not None)
        self.act_play.setEnabled(m.song is not None)
        self.act_play_bar.setEnabled(m.song is not None and has_sel)
        self.act_clear.setEnabled(any(m.bar(b).segment is not None for b in bars))
        with_move = [b for b in bars if m.bar(b).segment is not None]
        locked = bool(with_move) and all(m.bar(b).locked for b in with_move)
        self.act_lock.setEnabled(bool(with_move))
        self.act_lock.setChecked(locked)
        lock_text = i18n.tr("Un&lock Bar") if locked else i18n.tr("&Lock Bar")
        self.act_lock.setText(lock_text)
        self.act_lock.setIconText(i18n.without_mnemonic(lock_text))
        self.act_lock.setIcon(_icon("unlock" if locked else "lock"))
        self.act_unlock.setEnabled(any(m.bar(b).locked for b in bars))
        self.act_grid.setEnabled(m.song is not None)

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
        self.viewport.set_motion(None if d is None else d.motion)
        self.viewport.set_label("" if d is not None or not self.model.ready
                                else i18n.tr("Press Generate to see the whole dance"))
        self.viewport.set_time(self.playback.position())
        self._update_actions()

    def _position_changed(self, t: float):
        loop = self._loop_bars
        if loop is not None and self.playback.is_playing() and not (loop[0] - 0.05 <= t < loop[1]):
            self.seek(loop[0])
            return
        self.timeline.set_play_position(t)
        self.viewport.set_time(t)
        bar = self.model.bar_at_time(t)
        self.time_label.setText(f"{int(t // 60)}:{t % 60:05.2f}" + (i18n.tr("  bar {bar}", bar=bar + 1) if bar is not None else ""))

    def _play_state_changed(self, playing: bool):
        text = i18n.tr("&Pause") if playing else i18n.tr("&Play")
        self.act_play.setText(text)
        self.act_play.setIconText(i18n.without_mnemonic(text))
        self.act_play.setIcon(_icon("pause" if playing else "play"))
        if playing:
            self.play_overlay.hide()

    def _audio_unavailable(self, reason: str):
        # said once, and kept visible at the right of the status bar
        self.audio_label.setText(i18n.tr("No audio output: playing on a silent clock"))
        self.audio_label.setToolTip(reason)

    def _job_started(self, title):
        self.job_label.setText(title)
        self.job_progress.setValue(0)
        # short jobs (a Search) finish before the progress bar would flash
        QTimer.singleShot(250, self, self._show_job_widgets)  # not after the window is gone

    def _show_job_widgets(self):
        if self.jobs.busy:
            for w in (self.job_label, self.job_progress, self.job_cancel):
                w.show()

    def _job_progress(self, frac, msg):
        self.job_progress.setValue(int(frac * 1000))
        if msg:
            self.job_progress.setFormat(f"{msg} %p%")

    def _job_ended(self, title):
        if not self.jobs.busy:
            for w in (self.job_label, self.job_progress, self.job_cancel):
                w.hide()

    # ================================================================== edits
    def search(self):
        self.hint.hide()
        self.document.search()

    def more_like(self, seg_id: int, bar=None):
        self.hint.hide()
        self.document.more_like(seg_id, bar)

    def more_like_bar(self):
        """Timeline: more like the move the selected bar has."""
        m = self.model
        bar = m.selected_bar
        if bar is not None and m.bar(bar).segment is not None:
            self.more_like(m.bar(bar).segment, bar)

    def more_like_playing(self):
        """Viewport: more like the move at the play head, for its bar."""
        m = self.model
        if m.song is None:
            return
        bar = m.song.bar_at(self.playback.position())
        if bar is not None and m.bar(bar).segment is not None:
            self.more_like(m.bar(bar).segment, bar)

    def _lock_toggled(self):
        # the action has already flipped its check mark: it says what the bars are to become
        self.document.lock(self.act_lock.isChecked())
        self._update_actions()

    def _toggle_mark(self, i: int):
        seg = self.panel.page_ids()[i] if i < len(self.panel.page_ids()) else None
        if seg is not None and self.model.selected_bar is not None:
            self.document.mark(seg, seg not in self.model.marks(self.model.selected_bar))

    def _pick(self, i: int):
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
        menu = QMenu(self)
        for a in (self.act_play_bar, self.act_more_like, None, self.act_lock, self.act_unlock, self.act_clear, None,
                  self.act_grid):
            if a is None:
                menu.addSeparator()
            else:
                menu.addAction(a)
        return menu

    def show_help(self, tab: str = "workflow"):
        from .help_dialog import HelpDialog

        self.help_dialog = HelpDialog([self.act_undo, self.act_redo] + self.actions(), self, tab=tab)
        if self.prompter.interactive:
            self.help_dialog.show()
        return self.help_dialog

    def _timeline_menu(self, global_pos):
        self.bar_menu().exec(global_pos)

    def _beat_grid_dialog(self):
        m = self.model
        if m.song is None:
            return
        base = m.analysed_song
        dlg = BeatGridDialog(float(base.tempo), m.grid.get("bpm"), float(m.song.bar_beats[0, 0]),
                             m.grid.get("first_downbeat"), float(m.song.duration), self)
        if dlg.exec():
            bpm, down = dlg.values()
            if (bpm, down) != (m.grid.get("bpm"), m.grid.get("first_downbeat")):
                self.document.set_beat_grid(bpm, down)

    def _settings_dialog(self):
        dlg = SettingsDialog(self.model.settings, self)
        if dlg.exec():
            self.document.set_settings(dlg.values())

    def _open_project_dialog(self):
        if not self.document.confirm_discard():
            return
        path, _ = QFileDialog.getOpenFileName(self, i18n.tr("Open Project"), "", i18n.tr("Furitsuke projects (*.furitsuke *.json)"))
        if path:
            self.document.open_project(path)

    def _open_song_dialog(self):
        if not self.document.confirm_discard():
            return
        path, _ = QFileDialog.getOpenFileName(self, i18n.tr("Open Song"), "", i18n.tr("Audio (*.wav *.flac *.ogg *.mp3)"))
        if path:
            self.document.open_song(path)

    def _import_dialog(self):
        path = QFileDialog.getExistingDirectory(self, i18n.tr("Import BVH Folder"))
        if path:
            self.document.import_bvh([path])

    def _export_dialog(self):
        if self.model.dance is None:
            self.show_error(i18n.tr("Nothing to export yet: press Generate first."))
            return
        dialog = ExportDialog(app_settings.settings(), self.export_suggestion(), self)
        if self.prompter.interactive and dialog.exec() == QDialog.Accepted:
            c = dialog.choice()
            self.export_dance(c.path, c.fmt, c.options)

    def export_dance(self, path: str, fmt: str, options: dict):
        """File ▸ Export's work, done by the document (also what tests call)."""
        self.document.export_dance(path, fmt, options)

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

    def show_import_result(self, report, paths):
        """The status bar says what came in; when something was refused or nothing
        was found, a panel that stays lists the files and why."""
        from .import_result import ImportResultDialog, import_summary, needs_attention

        n = len(self.model.library) if self.model.library is not None else 0
        self.prompter.info(import_summary(report, paths, n))
        self.last_import = (report, [str(p) for p in paths])
        if not needs_attention(report):
            return
        if report.refused:
            self.errors.append(import_summary(report, paths, n))
        if self.import_result is not None:
            self.import_result.close()
        self.import_result = ImportResultDialog(report, paths, n, self)
        if self.prompter.interactive:
            self.import_result.show()

    def _fill_recent(self):
        self.recent_menu.clear()
        items = app_settings.recent_projects()
        if not items:
            a = self.recent_menu.addAction(i18n.tr("(none)"))
            a.setEnabled(False)
        for p in items:
            a = self.recent_menu.addAction(p)
            a.triggered.connect(lambda checked=False, p=p: self.document.confirm_discard() and self.document.open_project(p))

    # ================================================================== window events
    def dragEnterEvent(self, ev):
        if ev.mimeData().hasUrls() and any(u.isLocalFile() for u in ev.mimeData().urls()):
            ev.acceptProposedAction()

    def dropEvent(self, ev):
        paths = [u.toLocalFile() for u in ev.mimeData().urls() if u.isLocalFile()]
        motions = [p for p in paths if os.path.isdir(p) or p.lower().endswith(".bvh")]
        others = [p for p in paths if p not in motions]
        if motions:
            self.document.import_bvh(motions)
        for p in others:
            self.document.open_path(p)
        ev.acceptProposedAction()

    def _restore_window_state(self):
        s = app_settings.settings()
        window_layout.restore_layout(self, s.value("window/geometry"), s.value("window/state"))

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        window_layout.relayout(self)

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
