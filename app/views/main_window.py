"""The main window: menus, toolbar, docks, status bar; the editor's actions.

Layout as in the paper's figure 3: the candidate panel top-left, the dance
(main viewport) on the right, the bar timeline along the bottom. Every edit
goes through ``self.undo_stack``; long work goes through ``self.jobs`` and its
result is pushed as a command on the GUI thread.
"""
from __future__ import annotations

import json
import logging
import os
import time
from pathlib import Path
from typing import Optional

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtGui import QAction, QActionGroup, QIcon, QKeySequence, QUndoStack
from PySide6.QtWidgets import (
    QDockWidget,
    QFileDialog,
    QLabel,
    QMainWindow,
    QMenu,
    QMessageBox,
    QProgressBar,
    QPushButton,
    QToolBar,
    QVBoxLayout,
    QWidget,
)

from engine.errors import FuritsukeError, LibraryUnusable

from .. import project_io, settings as app_settings
from ..commands import (
    BeatGridCommand,
    ClearBarCommand,
    GenerateCommand,
    LockCommand,
    SearchCommand,
    SettingsCommand,
    SetSegmentCommand,
    mark_good_command,
)
from ..models import project as project_model
from ..models.project import ProjectModel
from ..workers import JobManager
from .candidate_panel import CandidatePanel
from .dialogs import BeatGridDialog, SettingsDialog
from ..wording import generated_message
from . import window_layout
from .timeline_view import TimelineView
from .. import i18n
from .. import engine_text

log = logging.getLogger("furitsuke.app")

AUDIO_SUFFIXES = {".wav", ".flac", ".ogg", ".mp3", ".oga", ".aiff", ".aif", ".m4a"}
PROJECT_SUFFIXES = {project_io.SUFFIX, ".json"}
RECOVERY_FORMAT = "furitsuke-recovery"


def _icon(name: str) -> QIcon:
    path = Path(__file__).resolve().parents[1] / "resources" / f"{name}.svg"
    return QIcon(str(path)) if path.exists() else QIcon()


class MainWindow(QMainWindow):
    projectLoaded = Signal()  # a project, song or demo finished opening

    def __init__(self, parent=None, *, interactive: bool = True):
        super().__init__(parent)
        # interactive=False: no modal dialogs (tests, smoke test); errors are recorded.
        self.interactive = interactive
        self.errors: list[str] = []
        self._loop_bars: Optional[tuple[float, float]] = None  # (start, end) s while looping bars
        self._pages_pending: set[int] = set()
        self._restored_dirty = False
        self._edit_failed = False  # an edit raised half-way (see save_after_crash)
        # Test hooks, like FURITSUKE_RESTORE for the start-up question (see ask(),
        # locate_file()): answer_hook(key, text, answers) -> answer,
        # locate_hook(kind, missing_path) -> new path or None (Cancel).
        self.answer_hook = None
        self.locate_hook = None
        self.last_question = None  # (key, title, text, choices) of the last ask()
        self.setObjectName("MainWindow")
        self.setAcceptDrops(True)
        self.setWindowIcon(_icon("furitsuke"))
        self.model = ProjectModel(self)
        self.undo_stack = QUndoStack(self)
        self.jobs = JobManager(self)
        self.jobs.crash_handler = self._job_crashed

        from ..playback import Playback
        from .skeleton_view import SkeletonView

        self.playback = Playback(self)
        self.viewport = SkeletonView(mode="viewport")
        self.viewport.setObjectName("viewport")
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

        self.play_overlay = PlayOverlay(self.viewport, "")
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
        self.setCorner(Qt.BottomLeftCorner, Qt.BottomDockWidgetArea)
        self.setCorner(Qt.BottomRightCorner, Qt.BottomDockWidgetArea)

        self._build_actions()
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

    # ================================================================== construction
    def _build_actions(self):
        A = self._action
        self.act_new = A(lambda: i18n.tr("&New Project"), self.new_project, QKeySequence.New, "new")
        self.act_open = A(lambda: i18n.tr("&Open Project…"), self._open_project_dialog, QKeySequence.Open, "open")
        self.act_save = A(lambda: i18n.tr("&Save"), self.save, QKeySequence.Save, "save")
        self.act_save_as = A(lambda: i18n.tr("Save &As…"), self.save_as, QKeySequence.SaveAs)
        self.act_open_song = A(lambda: i18n.tr("Open &Song…"), self._open_song_dialog, QKeySequence("Ctrl+Shift+O"), "song")
        self.act_import = A(lambda: i18n.tr("&Import BVH Folder…"), self._import_dialog, QKeySequence("Ctrl+I"), "import")
        self.act_export = A(lambda: i18n.tr("&Export BVH…"), self._export_dialog, QKeySequence("Ctrl+E"), "export")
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
        self.act_clear = A(lambda: i18n.tr("&Clear Bar"), self.do_clear, QKeySequence.Delete)
        # one toggle: checked while the selected bars are locked; Ctrl+L locks, Ctrl+Shift+L unlocks
        self.act_lock = A(lambda: i18n.tr("&Lock Bar"), self._lock_toggled, QKeySequence("Ctrl+L"), "lock")
        self.act_lock.setCheckable(True)
        self.act_unlock = A(lambda: i18n.tr("U&nlock Bar"), lambda: self.do_lock(False), QKeySequence("Ctrl+Shift+L"), "unlock")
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
        self.act_search = A(lambda: i18n.tr("&Search"), self.do_search, QKeySequence("Ctrl+F"), "search")
        self.act_set = A(lambda: i18n.tr("S&et"), self.do_set, QKeySequence("Ctrl+Return"), "set")
        self.act_generate = A(lambda: i18n.tr("&Generate"), self.do_generate, QKeySequence("Ctrl+G"), "generate")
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
        m.addAction(self.act_settings)
        m = self._menu(mb, lambda: i18n.tr("&Play"))
        for a in (self.act_play, self.act_play_bar, self.act_search, self.act_set, self.act_generate):
            m.addAction(a)
        cands = self._menu(m, lambda: i18n.tr("&Candidates"))
        for a in self.act_marks + self.act_picks:
            cands.addAction(a)
        m = self._menu(mb, lambda: i18n.tr("&View"))
        m.addAction(self.panel_dock.toggleViewAction())
        m.addAction(self.timeline_dock.toggleViewAction())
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
        m = self.model
        self.undo_stack.cleanChanged.connect(lambda clean: self._update_title())
        self.undo_stack.indexChanged.connect(lambda i: self._autosave())
        self.undo_stack.indexChanged.connect(lambda i: self._update_actions())
        m.songChanged.connect(self._song_changed)
        m.danceChanged.connect(self._dance_changed)
        m.selectionChanged.connect(self._update_actions)
        m.selectionChanged.connect(self._selection_changed)
        m.barsChanged.connect(self._update_actions)
        m.libraryChanged.connect(self._update_actions)
        m.libraryChanged.connect(self._dance_changed)
        m.projectPathChanged.connect(self._update_title)
        self.panel.markRequested.connect(self.do_mark)
        self.panel.pageNeeded.connect(self._derive_page)
        self.panel.searchRequested.connect(self.do_search)
        self.panel.setRequested.connect(self.do_set)
        self.panel.errorOccurred.connect(lambda msg: self.statusBar().showMessage(msg, 8000))
        self.timeline.seekRequested.connect(self.seek)
        self.timeline.gridRequested.connect(self.do_beat_grid)
        self.timeline.menuRequested.connect(self._timeline_menu)
        self.playback.positionChanged.connect(self._position_changed)
        self.playback.stateChanged.connect(self._play_state_changed)
        self.playback.audioUnavailable.connect(self._audio_unavailable)
        self.jobs.jobStarted.connect(self._job_started)
        self.jobs.jobProgress.connect(self._job_progress)
        self.jobs.jobEnded.connect(self._job_ended)
        self.jobs.jobFailed.connect(lambda title, msg, tb: self.show_error(msg, tb))

    # ================================================================== state display
    def _update_title(self):
        name = Path(self.model.project_path).name if self.model.project_path else (
            i18n.tr("Demo") if self.model.is_demo else i18n.tr("Untitled"))
        self.setWindowTitle(f"{name}[*] — Furitsuke")
        self.setWindowModified(self.is_modified())

    def is_modified(self) -> bool:
        return (not self.undo_stack.isClean()) or self._restored_dirty

    def _update_actions(self):
        m = self.model
        has_sel = m.selection() is not None
        bars = m.selected_bars()
        self.act_search.setEnabled(m.ready and has_sel)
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

    def _song_changed(self):
        song = self.model.song
        if song is not None and getattr(self, "_playback_song", None) is not self.model._base_song:
            self._playback_song = self.model._base_song
            self.playback.load(song)
        self._update_actions()

    def _dance_changed(self):
        d = self.model.dance
        self.viewport.set_motion(None if d is None else d.motion)
        if hasattr(self.viewport, "set_label"):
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
        QTimer.singleShot(250, self._show_job_widgets)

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

    def show_error(self, message, details: str = "", *, dialog: bool = True):
        """One line to the user (never a traceback); the details go to the log.
        ``message`` may be an engine error: it is said in the editor's language.
        ``dialog=False``: the status bar only (a crash that repeats)."""
        if isinstance(message, BaseException):
            message = engine_text.error_text(message)
        message = str(message).strip().splitlines()[0] if str(message).strip() else i18n.tr("Unknown error")
        self.errors.append(message)
        if details:
            log.error("%s\n%s", message, details)
        self.statusBar().showMessage(message, 10000)
        if self.interactive and dialog:
            QMessageBox.warning(self, i18n.tr("Furitsuke"), message)

    def info(self, message: str):
        self.statusBar().showMessage(message, 8000)

    def ask(self, key: str, title: str, text: str, choices: list[tuple[str, str]], default: str) -> str:
        """A question with a few answers; returns the chosen answer's id.

        ``choices`` are ``(answer, button label)`` pairs. Tests answer without a
        dialog through ``self.answer_hook(key, text, answers)`` or the
        environment variable ``FURITSUKE_ANSWER_<KEY>``; a non-interactive
        window otherwise takes ``default`` (always the answer that changes nothing)."""
        answers = [a for a, _ in choices]
        self.last_question = (key, title, text, list(choices))
        if self.answer_hook is not None:
            a = self.answer_hook(key, text, answers)
            return a if a in answers else default
        a = os.environ.get(f"FURITSUKE_ANSWER_{key.upper()}", "").lower()
        if a in answers:
            return a
        if not self.interactive:
            return default
        box = QMessageBox(QMessageBox.Question, title, text, QMessageBox.NoButton, self)
        buttons = {}
        for a, label in choices:
            role = QMessageBox.RejectRole if a == default else QMessageBox.AcceptRole
            buttons[box.addButton(label, role)] = a
        box.exec()
        return buttons.get(box.clickedButton(), default)

    def locate_file(self, kind: str, missing: str) -> Optional[str]:
        """Ask where a project's song or library (``kind``) that is not at
        ``missing`` is now. Returns the new path, or None (Cancel).

        Test hooks: ``self.locate_hook(kind, missing)``, or the environment
        variable ``FURITSUKE_LOCATE_SONG`` / ``FURITSUKE_LOCATE_LIBRARY`` (a path,
        or empty for Cancel)."""
        env = f"FURITSUKE_LOCATE_{kind.upper()}"
        if self.locate_hook is not None:
            answer = self.locate_hook(kind, missing)
        elif env in os.environ:
            answer = os.environ[env]
        elif not self.interactive:
            answer = None
        else:
            name = Path(missing).name
            start = str(Path(self.model.project_path).parent) if self.model.project_path else ""
            filt = (i18n.tr("Audio (*.wav *.flac *.ogg *.mp3 *.oga *.aiff *.aif *.m4a);;All files (*)") if kind == "song"
                    else i18n.tr("Motion libraries (*.sqlite *.db);;All files (*)"))
            answer, _ = QFileDialog.getOpenFileName(self, i18n.tr("Locate {name}…", name=name), start, filt)
        if not answer:
            return None
        answer = str(answer)
        if not os.path.isfile(answer):
            self.show_error(i18n.tr("{path}: not found (or not a file)", path=answer))
            return None
        return os.path.abspath(answer)

    # ================================================================== edits
    def _push(self, cmd):
        try:
            self.undo_stack.push(cmd)
        except BaseException:
            # the edit failed half-way (a bug): the crash hook must still write
            # the recovery file, whatever the undo stack's clean state says
            self._edit_failed = True
            raise

    def do_search(self):
        """Search on a worker (a large library takes a while); the new page is
        pushed as a SearchCommand if the bar's search did not change meanwhile."""
        m = self.model
        bar = m.selected_bar
        if bar is None or not m.ready:
            return
        try:
            before, job = m.search_job(bar)
        except (FuritsukeError, KeyError, ValueError) as err:
            self.show_error(err)
            return
        library, song = m.library, m.song

        def done(after):
            if m.library is not library or m.song is not song or m.session_entry(bar) != before:
                return  # another edit of this bar came first; this press is void
            if not after["page"]:
                self.info(i18n.tr("Every candidate of this bar has been shown."))
            self._push(SearchCommand(m, bar, before, after))
            self.hint.hide()

        self.jobs.start(i18n.tr("Searching"), job, done)

    def _toggle_mark(self, i: int):
        seg = self.panel.page_ids()[i] if i < len(self.panel.page_ids()) else None
        if seg is not None and self.model.selected_bar is not None:
            self.do_mark(seg, seg not in self.model.marks(self.model.selected_bar))

    def _pick(self, i: int):
        seg = self.panel.page_ids()[i] if i < len(self.panel.page_ids()) else None
        if seg is not None:
            self.model.set_selected_candidate(seg)

    def _derive_page(self, bar: int):
        """A bar's first page, computed on a worker (once per bar)."""
        m = self.model
        if not m.ready or bar in self._pages_pending:
            return
        key, job = m.first_entry_job(bar)
        self._pages_pending.add(bar)

        def done(entry):
            self._pages_pending.discard(bar)
            m.put_first_entry(bar, key, entry)

        def failed(message):
            self._pages_pending.discard(bar)
            self.show_error(message)

        self.jobs.start(i18n.tr("Finding candidates"), job, done, on_error=failed,
                        on_cancel=lambda: self._pages_pending.discard(bar))

    def do_mark(self, seg_id: int, good: bool):
        bar = self.model.selected_bar
        if bar is None or not self.model.ready:
            return
        try:
            cmd = mark_good_command(self.model, bar, int(seg_id), bool(good))
        except (FuritsukeError, KeyError, ValueError) as err:
            self.show_error(err)
            return
        self._push(cmd)

    def do_set(self):
        m = self.model
        seg = m.selected_candidate
        bars = m.selected_bars()
        if seg is None or not bars:
            return
        label = m.describe_segment(seg)
        if len(bars) == 1:
            self._push(SetSegmentCommand(m, bars[0], seg, label))
            return
        self.undo_stack.beginMacro(i18n.tr("Set bars {first}–{last} to {move}", first=bars[0] + 1, last=bars[-1] + 1, move=label))
        try:
            for b in bars:
                self._push(SetSegmentCommand(m, b, seg, label))
        finally:
            # never leave the stack inside an open macro: later edits would vanish
            # into it and the autosave (on indexChanged) would stop
            self.undo_stack.endMacro()

    def do_lock(self, locked: bool):
        cmd = LockCommand(self.model, self.model.selected_bars(), locked)
        if cmd.changes_anything:
            self._push(cmd)

    def _lock_toggled(self):
        # the action has already flipped its check mark: it says what the bars are to become
        self.do_lock(self.act_lock.isChecked())
        self._update_actions()

    def do_clear(self):
        cmd = ClearBarCommand(self.model, self.model.selected_bars())
        if cmd.changes_anything:
            self._push(cmd)

    def do_beat_grid(self, bpm, first_downbeat):
        if self.model.song is None:
            return
        try:
            cmd = BeatGridCommand(self.model, bpm, first_downbeat)
        except FuritsukeError as err:
            self.show_error(err)
            self.timeline._song_changed()
            return
        self._push(cmd)

    def do_generate(self):
        m = self.model
        if not m.ready:
            self.show_error(i18n.tr("Open a song and a library with moves before generating."))
            return
        (library, song, locked), job = project_model.generate_job(m)
        made_with = {k: m.settings[k] for k in ("music_weight", "fps")}

        def done(dance):
            changed = {k: m.settings[k] for k in made_with} != made_with  # the dance would not be what Settings say
            if m.song is not song or m.library is not library or m.locked_assignments() != locked or changed:
                self.info(i18n.tr("The bars or settings changed while generating; press Generate again."))
                return
            self._push(GenerateCommand(m, dance))
            self.info(generated_message(dance))

        self.jobs.start(i18n.tr("Generating"), job, done, on_cancel=lambda: self.info(i18n.tr("Generate cancelled")))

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
        for a in (self.act_play_bar, None, self.act_lock, self.act_unlock, self.act_clear, None, self.act_grid):
            if a is None:
                menu.addSeparator()
            else:
                menu.addAction(a)
        return menu

    def show_help(self, tab: str = "workflow"):
        from .help_dialog import HelpDialog

        self.help_dialog = HelpDialog([self.act_undo, self.act_redo] + self.actions(), self, tab=tab)
        if self.interactive:
            self.help_dialog.show()
        return self.help_dialog

    def _timeline_menu(self, global_pos):
        self.bar_menu().exec(global_pos)

    def _beat_grid_dialog(self):
        m = self.model
        if m.song is None:
            return
        base = m._base_song
        dlg = BeatGridDialog(float(base.tempo), m.grid.get("bpm"), float(m.song.bar_beats[0, 0]),
                             m.grid.get("first_downbeat"), float(m.song.duration), self)
        if dlg.exec():
            bpm, down = dlg.values()
            if (bpm, down) != (m.grid.get("bpm"), m.grid.get("first_downbeat")):
                self.do_beat_grid(bpm, down)

    def _settings_dialog(self):
        dlg = SettingsDialog(self.model.settings, self)
        if dlg.exec():
            new = dlg.values()
            if new != self.model.settings:
                self._push(SettingsCommand(self.model, new))

    def _open_project_dialog(self):
        if not self._confirm_discard():
            return
        path, _ = QFileDialog.getOpenFileName(self, i18n.tr("Open Project"), "", i18n.tr("Furitsuke projects (*.furitsuke *.json)"))
        if path:
            self.open_project(path)

    def _open_song_dialog(self):
        if not self._confirm_discard():
            return
        path, _ = QFileDialog.getOpenFileName(self, i18n.tr("Open Song"), "", i18n.tr("Audio (*.wav *.flac *.ogg *.mp3)"))
        if path:
            self.open_song(path)

    def _import_dialog(self):
        path = QFileDialog.getExistingDirectory(self, i18n.tr("Import BVH Folder"))
        if path:
            self.import_bvh([path])

    def _export_dialog(self):
        if self.model.dance is None:
            self.show_error(i18n.tr("Nothing to export yet: press Generate first."))
            return
        path, _ = QFileDialog.getSaveFileName(self, i18n.tr("Export BVH"), self.export_suggestion(),
                                              i18n.tr("BVH motion (*.bvh)"))
        if path:
            self.export_bvh(path)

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

    def _fill_recent(self):
        self.recent_menu.clear()
        items = app_settings.recent_projects()
        if not items:
            a = self.recent_menu.addAction(i18n.tr("(none)"))
            a.setEnabled(False)
        for p in items:
            a = self.recent_menu.addAction(p)
            a.triggered.connect(lambda checked=False, p=p: self._confirm_discard() and self.open_project(p))

    def _confirm_discard(self) -> bool:
        if not self.is_modified() or not self.interactive:
            return True
        r = QMessageBox.question(self, i18n.tr("Furitsuke"), i18n.tr("Save changes to this project first?"),
                                 QMessageBox.Save | QMessageBox.Discard | QMessageBox.Cancel, QMessageBox.Save)
        if r == QMessageBox.Save:
            return self.save()
        return r == QMessageBox.Discard

    # ================================================================== files
    def new_project(self):
        if not self._confirm_discard():
            return
        self.playback.pause()
        self.model.reset()
        self._playback_song = None
        self.undo_stack.clear()
        self._restored_dirty = False
        self.viewport.set_motion(None)
        self._update_title()
        self._clear_recovery()

    def open_path(self, path):
        """Open whatever ``path`` is: a project, a song, a BVH file or folder."""
        p = Path(path)
        if p.is_dir() or p.suffix.lower() == ".bvh":
            self.import_bvh([str(p)])
        elif p.suffix.lower() in AUDIO_SUFFIXES:
            self.open_song(str(p))
        elif p.suffix.lower() in PROJECT_SUFFIXES:
            self.open_project(str(p))
        else:
            self.show_error(i18n.tr("{path}: not a project, song (wav/flac/ogg/mp3) or BVH file/folder", path=p))

    def _analyse(self, path):
        """A job analysing the song at ``path`` (cached by content in the user's data folder)."""
        return project_model.song_job(path, app_settings.cache_dir())

    def open_song(self, path):
        """Analyse a song in the background; then the timeline starts over on it."""
        if self.model.library is None:
            self._open_default_library()

        def done(song):
            self.playback.pause()
            self.model.set_song(song)
            self.model.is_demo = False
            self.undo_stack.clear()
            # A saved project now has a new timeline that is not on disk yet.
            self._restored_dirty = bool(self.model.project_path)
            self._update_title()
            self._autosave()
            self.info(i18n.tr("{song}: %n bars at {bpm} BPM", None, self.model.n_bars, song=Path(path).name, bpm=f"{song.tempo:.1f}"))
            self.projectLoaded.emit()

        self.jobs.start(i18n.tr("Analysing {name}", name=Path(path).name), self._analyse(path), done)

    def _open_default_library(self, then=None):
        """Open the user's own library (where BVH imports go) and install it; then
        ``then()`` (not called when it could not be opened)."""
        path = app_settings.default_library_path()

        def opened(library):
            self.model.set_library(library, path)
            if then is not None:
                then()

        self._open_library(path, opened)

    def import_bvh(self, paths):
        """Import BVH files/folders into the project's library in the background."""
        if self.model.library is None:
            self._open_default_library(lambda: self._import_into(paths))
        elif self._on_demo_library():
            # The demo's library is rebuilt whenever the demo changes: a user's
            # moves go into their own library, and the timeline starts over.
            def switched():
                if self.model.song is not None:
                    self.model.set_song(self.model._base_song, self.model.grid)
                self.model.is_demo = False
                self.undo_stack.clear()
                self.hint.hide()
                self._update_title()
                self.info(i18n.tr("Your moves go into your own library: {path}", path=app_settings.default_library_path()))
                self._import_into(paths)

            self._open_default_library(switched)
        else:
            self._import_into(paths)

    def _import_into(self, paths):
        lib = self.model.library
        if lib is None:
            return

        job = project_model.import_job(lib, paths)

        def done(report):
            self.model.set_library(lib, lib.path)
            self.show_import_result(report, paths)

        self.jobs.start(i18n.tr("Importing motions"), job, done)

    def show_import_result(self, report, paths):
        """The status bar says what came in; when something was refused or nothing
        was found, a panel that stays lists the files and why."""
        from .import_result import ImportResultDialog, import_summary, needs_attention

        n = len(self.model.library) if self.model.library is not None else 0
        self.info(import_summary(report, paths, n))
        self.last_import = (report, [str(p) for p in paths])
        if not needs_attention(report):
            return
        if report.refused:
            self.errors.append(import_summary(report, paths, n))
        old = getattr(self, "import_result", None)
        if old is not None:
            old.close()
        self.import_result = ImportResultDialog(report, paths, n, self)
        if self.interactive:
            self.import_result.show()

    def _on_demo_library(self) -> bool:
        lp = self.model.library_path
        if not lp:
            return False
        demo_dir = (app_settings.data_dir() / "demo").resolve()
        return Path(lp).resolve().parent == demo_dir

    def export_bvh(self, path, units: str = "cm"):
        if self.model.dance is None:
            self.show_error(i18n.tr("Nothing to export yet: press Generate first."))
            return False
        try:
            self.model.dance.write_bvh(str(path), units=units)
        except (FuritsukeError, OSError, ValueError) as err:
            self.show_error(err)
            return False
        self.info(i18n.tr("Exported {path}", path=path))
        return True

    def save(self) -> bool:
        if not self.model.project_path:
            return self.save_as()
        return self.save_project(self.model.project_path)

    def save_as(self) -> bool:
        path, _ = QFileDialog.getSaveFileName(self, i18n.tr("Save Project"), "dance" + project_io.SUFFIX,
                                              i18n.tr("Furitsuke projects (*.furitsuke)"))
        if not path:
            return False
        if not Path(path).suffix:
            path += project_io.SUFFIX
        return self.save_project(path)

    def save_project(self, path) -> bool:
        path = str(Path(path).resolve())
        try:
            doc = self.model.to_json(path)
            doc["dance"] = self._dance_doc()
            project_io.write_json_atomic(path, doc)
        except (FuritsukeError, OSError) as err:
            self.show_error(err)
            return False
        self.model.set_project_path(path)
        self.model.is_demo = False
        self.undo_stack.setClean()
        self._restored_dirty = False
        self._update_title()
        app_settings.add_recent_project(path)
        self._clear_recovery()
        self._keep_saved_copy(path, doc)
        self.info(i18n.tr("Saved {path}", path=path))
        return True

    SAVED_COPIES = 50  # projects whose last save is kept in the data folder

    def _keep_saved_copy(self, path: str, doc: dict) -> None:
        """A copy of what was just saved, in the data folder: if the project file is
        later damaged (a bad disk, a sync tool, a crash of another program writing
        it), its last save can still be opened. Never raises."""
        try:
            copy = app_settings.saved_copy_path(path)
            project_io.write_json_atomic(copy, {"format": RECOVERY_FORMAT, "project_path": path,
                                                "time": time.time(), "saved": True, "project": doc})
            copies = sorted(copy.parent.glob("*.json"), key=lambda p: p.stat().st_mtime, reverse=True)
            for old in copies[self.SAVED_COPIES:]:
                old.unlink(missing_ok=True)
        except Exception as err:  # the save itself succeeded; this is only a spare
            log.warning("could not keep a copy of the saved project: %s: %s", type(err).__name__, err)

    def _dance_doc(self) -> dict:
        d = self.model.dance
        if d is None:
            return {"generated": False}
        return {"generated": True, "fps": float(d.fps), "assignments": [int(s) for s in d.assignments],
                "total_cost": float(d.total_cost)}

    def open_project(self, path, *, document: Optional[dict] = None, restored: bool = False):
        """Open a project file (or a recovered document for it). The song is
        analysed and the dance rebuilt in the background.

        A damaged file is refused without being touched, and its last autosave,
        if there is one, is offered instead. A song or library that moved is asked
        for (``locate_file``); the new place makes the project modified, so that
        saving records it. Until everything is found and checked the window keeps
        what it had."""
        try:
            d = project_io.parse_document(document, path) if document is not None else project_io.read_project(path)
        except FuritsukeError as err:
            self._refuse_project(err, path, offer_autosave=document is None)
            return
        project_path = None if path is None else str(Path(path).resolve())
        song_d, lib_d = d["song"] or {}, d["library"] or {}
        song_path = project_io.resolve_from_project(song_d.get("path"), project_path, song_d.get("abs_path"))
        lib_path = project_io.resolve_from_project(lib_d.get("path"), project_path, lib_d.get("abs_path"))
        relocated = False
        if lib_path and not os.path.isfile(lib_path):
            # opening would create an empty library and orphan every assignment
            found = self.locate_file("library", lib_path)
            if found is None:
                self.show_error(i18n.tr("{path}: the project's motion library was not found", path=lib_path))
                return
            lib_path, relocated = found, True
        if song_path and not os.path.isfile(song_path):
            found = self.locate_file("song", song_path)
            if found is None:
                self.show_error(i18n.tr("{path}: the project's song was not found", path=song_path))
                return
            song_path, relocated = found, True

        def with_library(library):
            self._open_project_with(d, path, project_path, song_path, song_d, library, lib_path,
                                    restored=restored, relocated=relocated, from_file=document is None)

        if lib_path:
            self._open_library(lib_path, with_library)
        else:
            with_library(None)

    def _open_project_with(self, d, path, project_path, song_path, song_d, library, lib_path, *,
                           restored, relocated, from_file):
        """The rest of open_project, once the library is open."""
        if library is not None:
            try:
                project_io.check_segment_ids(d, library.ids, project_path or path, lib_path)
            except FuritsukeError as err:
                self._close_unused(library)
                self._refuse_project(err, path, offer_autosave=from_file)
                return

        def done(song):
            self.playback.pause()
            self.model.apply_loaded(d, project_path, song, library, lib_path)
            self.model.is_demo = bool(d.get("demo", False))
            if song is not None and song_d.get("sha256") and song.sha256 != song_d.get("sha256"):
                self.show_error(i18n.tr("The song file {name} has changed since the project was saved; bars may not match the music any more.", name=song_path))
            self.undo_stack.clear()
            # a song or library found in a new place is a change the file does not have yet
            self._restored_dirty = restored or relocated
            self._update_title()
            self._autosave()
            if project_path and not restored:
                app_settings.add_recent_project(project_path)
            if relocated:
                self.info(i18n.tr("Found the moved files; save the project to remember where they are."))
            self._rebuild_dance(d.get("dance") or {})
            self.projectLoaded.emit()

        def failed(message):
            self._close_unused(library)
            self.show_error(message)

        if song_path:
            base = self._analyse(song_path)
            grid = d["grid"]

            def job(progress):
                song = base(progress)
                if grid["bpm"] is not None or grid["first_downbeat"] is not None:
                    song.with_grid(bpm=grid["bpm"], first_downbeat=grid["first_downbeat"])  # InputError if it does not fit
                return song

            self.jobs.start(i18n.tr("Opening {name}", name=Path(project_path or song_path).name), job, done,
                            on_error=failed, on_cancel=lambda: self._close_unused(library))
        else:
            done(None)

    def _close_unused(self, library):
        if library is not None and library is not self.model.library:
            try:
                library.close()
            except Exception:
                pass

    def _refuse_project(self, err, path, *, offer_autosave: bool):
        """Say why a project cannot be opened; offer its last autosave if there is
        one (in the same question, so the user reads one dialog, not two)."""
        doc = self.autosave_for(path) if offer_autosave and path is not None else None
        self.show_error(err, dialog=doc is None)
        if doc is None:
            return
        try:
            t = doc.get("time")
            if isinstance(t, bool) or not isinstance(t, (int, float)):
                raise TypeError(t)
            when = time.strftime("%Y-%m-%d %H:%M", time.localtime(t))
        except (TypeError, ValueError, OverflowError, OSError):  # the file's own word; only shown
            when = "?"
        answer = self.ask("autosave", i18n.tr("Open the last autosave?"),
                          i18n.tr("{problem}. Open the project's last autosave ({when}) instead? The damaged file is left as it is.", problem=err, when=when),
                          [("yes", i18n.tr("Open the Autosave")), ("no", i18n.tr("Cancel"))], "no")
        if answer == "yes":
            self.restore_recovery(doc)

    def _open_library(self, path, then):
        """Open the library at ``path`` and call ``then(library)``. A library that
        cannot be used as it is (damaged, held by another program, from a newer
        Furitsuke) is explained with an offer: rebuild it from its source files
        (a background job; opening goes on when it is done), retry (when another
        program holds it) or cancel. Cancel, or any other failure, leaves
        everything as it was and does not call ``then``."""
        try:
            library = project_model.open_library(path)
        except LibraryUnusable as err:
            self._library_unusable(err, path, then)
            return
        except FuritsukeError as err:
            self.show_error(err)
            return
        then(library)

    def _library_unusable(self, err: LibraryUnusable, path, then):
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
        answer = self.ask("library", i18n.tr("Motion library cannot be opened"), text, choices, "cancel")
        if answer == "retry":
            self._open_library(path, then)
        elif answer == "rebuild":
            self._rebuild_library(path, then)
        else:
            self.show_error(err, dialog=False)  # already read in the question; kept for the record

    def _rebuild_library(self, path, then):
        def done(result):
            library, report = result
            msg = i18n.tr("Rebuilt the library {name} from %n files", None, len(report.imported) + len(report.unchanged), name=Path(path).name)
            if report.moved_aside:
                msg += i18n.tr("; the old file is kept as {name}", name=Path(report.moved_aside).name)
            self.info(msg)
            if report.refused:
                first = report.refused[0]
                self.show_error(i18n.tr("The rebuilt library lacks %n files, e.g. {example}", None, len(report.refused), example=f"{first[0]}: {engine_text.text(first[1])}"))
            then(library)

        self.jobs.start(i18n.tr("Rebuilding {name}", name=Path(path).name),
                        project_model.rebuild_library_job(path), done,
                        on_cancel=lambda: self.info(i18n.tr("Rebuild cancelled; the library was left as it was")))

    def _rebuild_dance(self, dance_doc: dict):
        """The dance is derived data: rebuild it from the assignments it was made of."""
        m = self.model
        assignments = dance_doc.get("assignments") if dance_doc.get("generated") else None
        if not assignments or not m.ready or len(assignments) != m.n_bars:
            return
        fixed = {i: int(s) for i, s in enumerate(assignments)}
        (library, song, _), job = project_model.generate_job(m, fixed, int(dance_doc.get("fps", m.settings["fps"])))

        def done(dance):
            if m.song is song and m.library is library:
                m.set_dance(dance)

        self.jobs.start(i18n.tr("Rebuilding the dance"), job, done)

    def load_demo(self):
        """The built-in demo song and moves (made on first use), opened with its
        dance already generated, bar 1 selected (its six previews move) and a big
        Play button over the dance."""
        job = project_model.demo_job(app_settings.data_dir(), app_settings.cache_dir())

        preparing = i18n.tr("Preparing the demo…")
        self.panel.set_waiting(preparing)
        self.viewport.set_label(preparing)

        def done(result):
            paths, lib, song, dance = result
            self.panel.set_waiting("")
            self.playback.pause()
            self.model.reset()
            self.model.set_library(lib, paths.library_path)
            self.model.set_song(song)
            self.model.is_demo = True
            GenerateCommand(self.model, dance).redo()  # the demo's starting state, not an edit to undo
            self.undo_stack.clear()
            self._restored_dirty = False
            self._update_title()
            self.hint.show()
            self.model.set_selection(0)
            self.play_overlay.show_over()
            self.projectLoaded.emit()

        def ended():
            self.panel.set_waiting("")
            if self.model.song is None:
                self.viewport.set_label("")

        def failed(message):
            ended()
            self.show_error(message)

        self.jobs.start(preparing.rstrip("…"), job, done, on_error=failed, on_cancel=ended)

    # ================================================================== recovery
    def _autosave(self):
        """Write the recovery file after every change (atomic)."""
        if getattr(self, "_closing", False):
            return  # the stack is being torn down with the window
        if not self.is_modified():
            self._clear_recovery()
            return
        self.write_recovery()

    def _recovery_doc(self) -> dict:
        return {
            "format": RECOVERY_FORMAT,
            "project_path": self.model.project_path,
            "time": time.time(),
            "project": {**self.model.to_json(), "dance": self._dance_doc(), "demo": self.model.is_demo},
        }

    def write_recovery(self) -> bool:
        """Write the autosave document now, through QSaveFile (the previous one stays
        whole until the new one is complete). Never raises: when the model cannot be
        written (a bug left it half-changed), the previous recovery file is kept."""
        try:
            doc = self._recovery_doc()
            project_io.write_json_atomic(app_settings.recovery_path(), doc)
        except Exception as err:
            log.warning("autosave failed: %s: %s", type(err).__name__, err)
            return False
        return True

    def save_after_crash(self) -> Optional[bool]:
        """The crash hook's first step: keep the user's work. Writes the recovery
        file when there are unsaved changes or an edit failed half-way; None when
        there was nothing to keep, else whether it was written."""
        force, self._edit_failed = self._edit_failed, False
        if getattr(self, "_closing", False) or not (force or self.is_modified()):
            return None
        return self.write_recovery()

    def _job_crashed(self, title: str, message: str, tb: str) -> str:
        """A background job failed with a bug: as for any uncaught exception, the
        recovery file first, then the traceback to the crash log; returns the line
        for the user."""
        from ..main import crash_message, log_crash

        saved = self.save_after_crash()
        log_crash(f"in the background job {title!r}:\n{tb}"
                  + ("\n(the recovery file could not be updated)" if saved is False else ""))
        return crash_message(self, message.splitlines()[0] if message else title)

    def _clear_recovery(self):
        try:
            app_settings.recovery_path().unlink()
        except FileNotFoundError:
            pass
        except OSError as err:
            log.warning("cannot remove the recovery file: %s", err)

    @staticmethod
    def _read_recovery(path: Optional[Path] = None) -> Optional[dict]:
        """The recovery document (or a saved copy, ``path``) if there is a usable
        one. An unusable one is moved aside (kept for a bug report, never offered
        again at every start)."""
        path = app_settings.recovery_path() if path is None else path
        try:
            if not path.is_file():
                return None
            if path.stat().st_size > project_io.MAX_PROJECT_BYTES:
                return MainWindow._set_aside_recovery(path, "too large")
            doc = json.loads(path.read_bytes().decode("utf-8"))
        except OSError:
            return None
        except (ValueError, RecursionError, MemoryError):
            return MainWindow._set_aside_recovery(path, "not valid JSON")
        if not isinstance(doc, dict) or doc.get("format") != RECOVERY_FORMAT or not isinstance(doc.get("project"), dict):
            return MainWindow._set_aside_recovery(path, "not a recovery document")
        proj = doc.get("project_path")
        if proj is not None and not (isinstance(proj, str) and proj and "\x00" not in proj):
            return MainWindow._set_aside_recovery(path, "its project path is not a path")
        try:
            project_io.parse_document(doc["project"], proj)
        except FuritsukeError as err:
            return MainWindow._set_aside_recovery(path, str(err))
        return doc

    @staticmethod
    def _set_aside_recovery(path: Path, why: str) -> None:
        aside = path.with_name(path.name + time.strftime(".unusable-%Y%m%d-%H%M%S"))
        try:
            os.replace(path, aside)
            log.warning("recovery file %s could not be used (%s); kept as %s", path, why, aside)
        except OSError as err:
            log.warning("recovery file %s could not be used (%s) nor moved aside: %s", path, why, err)
        return None

    @staticmethod
    def pending_recovery() -> Optional[dict]:
        """The recovery document left by a session that did not end cleanly, if it
        is newer than the project's last save."""
        doc = MainWindow._read_recovery()
        if doc is None:
            return None
        proj = doc.get("project_path")
        try:
            if proj and os.path.exists(proj) and os.path.getmtime(proj) > os.path.getmtime(app_settings.recovery_path()):
                return None
        except OSError:
            return None
        return doc

    @staticmethod
    def autosave_for(path) -> Optional[dict]:
        """The last autosave of the project at ``path``, whatever its age (offered
        when the file itself cannot be read): the recovery file's unsaved changes
        when they belong to it, else the copy kept of its last save."""
        def same(doc):
            try:
                return bool(doc and doc.get("project_path")) and \
                    os.path.realpath(doc["project_path"]) == os.path.realpath(str(path))
            except (OSError, ValueError, TypeError):
                return False

        doc = MainWindow._read_recovery()
        if same(doc):
            return doc
        try:
            copy = app_settings.saved_copy_path(path)
        except (OSError, ValueError):
            return None
        doc = MainWindow._read_recovery(copy)
        return doc if same(doc) else None

    def restore_recovery(self, doc: dict):
        self.open_project(doc.get("project_path"), document=doc["project"], restored=True)

    # ================================================================== window events
    def dragEnterEvent(self, ev):
        if ev.mimeData().hasUrls() and any(u.isLocalFile() for u in ev.mimeData().urls()):
            ev.acceptProposedAction()

    def dropEvent(self, ev):
        paths = [u.toLocalFile() for u in ev.mimeData().urls() if u.isLocalFile()]
        motions = [p for p in paths if os.path.isdir(p) or p.lower().endswith(".bvh")]
        others = [p for p in paths if p not in motions]
        if motions:
            self.import_bvh(motions)
        for p in others:
            self.open_path(p)
        ev.acceptProposedAction()

    def _restore_window_state(self):
        s = app_settings.settings()
        window_layout.restore_layout(self, s.value("window/geometry"), s.value("window/state"))

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        window_layout.relayout(self)

    def closeEvent(self, ev):
        if not self._confirm_discard():
            ev.ignore()
            return
        s = app_settings.settings()
        window_layout.save_layout(self, s)
        s.sync()
        self.jobs.cancel_all()
        self.jobs.wait_idle(10.0)
        self.playback.pause()
        self._closing = True
        self._clear_recovery()
        ev.accept()

    def wait_idle(self, timeout_s: float = 300.0) -> bool:
        return self.jobs.wait_idle(timeout_s)
