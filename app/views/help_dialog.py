"""The Help menu's one dialog: the five-step workflow, the keyboard shortcuts
(read from the window's own actions, so they cannot drift), and where
Furitsuke keeps the user's data (from :mod:`app.settings`).

Each heading is its own ``i18n.tr`` call outside the f-string: lupdate does
not read a call inside an f-string's braces, so such a heading never reached
the ``.ts``. The dialog stays open across a language switch and says
everything again. Its title is "Help" alone: the platform adds the
application's name (" — Furitsuke") to every window title that does not end
with it."""
from __future__ import annotations

import html

from PySide6.QtGui import QKeySequence
from PySide6.QtWidgets import QDialog, QDialogButtonBox, QTabWidget, QTextBrowser, QVBoxLayout

from .. import settings as app_settings
from .. import i18n

TABS = ("workflow", "shortcuts", "data")


def workflow_html() -> str:
    steps = [
        i18n.tr("<b>Open a song</b> (File ▸ Open Song…, or drop it on the window). Its beats and 4-beat bars "
           "appear on the timeline; Edit ▸ Beat Grid… corrects the tempo or the first downbeat. Drop a "
           "folder of BVH files on the window to add your own moves."),
        i18n.tr("<b>Click a bar</b> on the timeline's bar strip. Six candidate moves loop in the previews, in "
           "time with that bar's music."),
        i18n.tr("<b>Mark the ones you like ☆ Good and press Search</b>: six new candidates follow your taste. "
           "Repeat until one is right, click it and press <b>Set</b>: the bar gets that move and is locked."),
        i18n.tr("<b>Press Generate</b>: every bar you did not lock is filled with moves that join smoothly and "
           "match the music's loudness."),
        i18n.tr("<b>Watch it</b> (Space plays and pauses; click the waveform or the time ruler to jump there), "
           "lock the bars you like, search the others again, Generate again. Everything can be undone. "
           "<b>Save</b> the project, and <b>export</b> the dance with File ▸ Export… for the program it is for: "
           "VMD for MikuMikuDance, VRMA for VRM avatars, GLB for Blender or Unity, or BVH."),
    ]
    items = "".join(f"<li style='margin-bottom:6px'>{s}</li>" for s in steps)
    heading = i18n.tr("Making a dance in five steps")
    return f"<h3>{html.escape(heading)}</h3><ol>{items}</ol>"


def shortcut_text(action) -> str:
    """The action's primary shortcut as it is typed ("Ctrl+Z"), or "": not the platform's
    alternates (X11 gives Undo F14 and the keyboard's Undo key too), nor Qt's
    translated key names (a Japanese "Undo" key name would read like the action)."""
    return action.shortcut().toString(QKeySequence.PortableText)


def shortcuts_html(actions) -> str:
    rows = []
    for a in actions:
        keys = shortcut_text(a)
        if not keys:
            continue
        name = i18n.without_mnemonic(a.text())
        rows.append(f"<tr><td style='padding-right:18px'>{html.escape(name)}</td>"
                    f"<td><b>{html.escape(keys)}</b></td></tr>")
    extra = [(i18n.tr("Select the previous / next bar"), i18n.tr("← / → on the timeline")),
             (i18n.tr("Extend the selection"), i18n.tr("Shift+click or Shift+← / →")),
             (i18n.tr("Zoom the timeline"), i18n.tr("+ / − or the mouse wheel")),
             (i18n.tr("Frame the dancer"), i18n.tr("F or double-click in the view"))]
    rows += [f"<tr><td style='padding-right:18px'>{html.escape(a)}</td><td><b>{html.escape(b)}</b></td></tr>"
             for a, b in extra]
    heading = i18n.tr("Keyboard shortcuts")
    return f"<h3>{html.escape(heading)}</h3><table>{''.join(rows)}</table>"


def data_html() -> str:
    home = app_settings.data_dir()
    items = [
        (home, i18n.tr("your data folder (set FURITSUKE_HOME to move it)")),
        (app_settings.default_library_path(), i18n.tr("your motion library: the moves you imported")),
        (home / "demo", i18n.tr("the built-in demo, made on first start")),
        (app_settings.cache_dir() / "songs", i18n.tr("song analyses, so a song opens at once the second time")),
        (app_settings.recovery_path(), i18n.tr("unsaved changes, offered back after a crash")),
        (home / "autosave", i18n.tr("a copy of each project as last saved")),
        (app_settings.crash_log_path(), i18n.tr("what went wrong, for bug reports")),
    ]
    rows = "".join(f"<tr><td style='padding-right:14px'><code>{html.escape(str(p))}</code></td>"
                   f"<td>{html.escape(t)}</td></tr>" for p, t in items)
    note = i18n.tr("Projects (.furitsuke) and exported dances go wherever you save them. Deleting the data folder "
              "resets Furitsuke; the demo comes back on the next start.")
    heading = i18n.tr("Where your data lives")
    return f"<h3>{html.escape(heading)}</h3><table>{rows}</table><p>{html.escape(note)}</p>"


class HelpDialog(QDialog):
    def __init__(self, actions, parent=None, tab: str = "workflow"):
        super().__init__(parent)
        self.setObjectName("helpDialog")
        self.actions_shown = list(actions)
        self.resize(640, 480)
        lay = QVBoxLayout(self)
        self.tabs = QTabWidget(self)
        self.pages = {}
        for key in TABS:
            page = QTextBrowser(self)
            page.setOpenExternalLinks(False)
            self.pages[key] = page
            self.tabs.addTab(page, "")
        self.tabs.setCurrentIndex(TABS.index(tab) if tab in TABS else 0)
        lay.addWidget(self.tabs)
        box = QDialogButtonBox(QDialogButtonBox.Close, self)
        box.rejected.connect(self.reject)
        box.accepted.connect(self.accept)
        lay.addWidget(box)
        i18n.Texts(self).add(self.say)

    def say(self) -> None:
        """The title, the tabs and the pages in the current language."""
        self.setWindowTitle(i18n.tr("Help"))
        for i, (key, title, text) in enumerate((
                ("workflow", i18n.tr("Workflow"), workflow_html()),
                ("shortcuts", i18n.tr("Shortcuts"), shortcuts_html(self.actions_shown)),
                ("data", i18n.tr("Your data"), data_html()))):
            self.pages[key].setHtml(text)
            self.tabs.setTabText(i, title)
