"""Start the editor: ``run(argv) -> exit status``.

``furitsuke [PATH]`` opens PATH (a project, a song, a BVH file or folder);
with no argument the last project, else the built-in demo. After a crash
(a recovery file newer than the last save) it offers to restore the unsaved
changes. ``--smoke-test`` is the packaged build's self-check: demo, Search,
Generate, export a BVH, exit 0; any traceback or Qt plugin warning exits 1.

The crash hooks (``app.crash``) are installed before the window exists: an
uncaught exception first writes the recovery file, then appends the traceback
to ``crash.log`` in the user's data folder, then shows one line saying where
that log is; a native crash leaves its trace in the same log.

Test hooks (environment): ``FURITSUKE_RESTORE=yes|no`` answers the restore
offer; ``FURITSUKE_TEST_SCRIPT=file.py`` runs that file (with ``window`` and
``app`` in its globals) once start-up has finished loading (the one ``exec``
in the program, for tests only); the window's own questions are answered by
``FURITSUKE_ANSWER_<KEY>`` and ``FURITSUKE_LOCATE_SONG|LIBRARY|MODEL`` (see
``app.prompter.Prompter``).
"""
from __future__ import annotations

import argparse
import logging
import os
import sys
import tempfile
import traceback
from pathlib import Path

from . import crash, i18n, settings as app_settings
from . import i18n

log = logging.getLogger("furitsuke.app")


# Qt's own command-line options that take a value (kept away from argparse).
_QT_VALUE_OPTIONS = {"-platform", "-platformpluginpath", "-platformtheme", "-plugin", "-style", "-stylesheet",
                     "-display", "-geometry", "-qwindowgeometry", "-qwindowicon", "-qwindowtitle", "-session"}


def _parse(argv):
    argv, qt_args = list(argv), []
    i = 0
    while i < len(argv):
        if argv[i] in _QT_VALUE_OPTIONS and i + 1 < len(argv):
            qt_args += argv[i:i + 2]
            del argv[i:i + 2]
        else:
            i += 1
    p = argparse.ArgumentParser(prog="furitsuke", description="Furitsuke: choreograph a 3D dance to any song.")
    p.add_argument("path", nargs="?", help="a project (.furitsuke), a song, or a BVH file/folder to open")
    p.add_argument("--smoke-test", action="store_true", help="open the demo, Search, Generate, export, exit 0 if all worked")
    p.add_argument("--demo", action="store_true", help="open the built-in demo even if there is a last project")
    args, unknown = p.parse_known_args(argv)
    args.qt_args = qt_args + unknown  # e.g. -platform offscreen, -reverse: for Qt
    return args


def _setup_logging():
    path = app_settings.data_dir() / "furitsuke.log"
    handler = logging.FileHandler(path, encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger("furitsuke")
    if not any(isinstance(h, logging.FileHandler) for h in root.handlers):
        root.addHandler(handler)
    root.setLevel(logging.INFO)


def _ask_restore(win) -> bool:
    answer = os.environ.get("FURITSUKE_RESTORE", "").lower()
    if answer in ("yes", "no", "1", "0", "true", "false"):
        return answer in ("yes", "1", "true")
    from PySide6.QtWidgets import QMessageBox

    r = QMessageBox.question(
        win,
        i18n.tr("Restore unsaved changes?"),
        i18n.tr("Furitsuke did not close properly last time. Restore the unsaved changes?"),
        QMessageBox.Yes | QMessageBox.No,
        QMessageBox.Yes,
    )
    return r == QMessageBox.Yes


def _opens_demo(args) -> bool:
    """Whether :func:`startup` will open the demo (a start with a recovery file
    may not: it asks first)."""
    if args.path or app_settings.recovery_path().exists():
        return False
    last = app_settings.last_project()
    return args.smoke_test or args.demo or not (last and os.path.exists(last))


def startup(win, path=None, demo=False):
    """What opens first: a recovery offer, the given path, the last project, or the demo."""
    document = win.document
    doc = document.pending_recovery()
    if doc is not None:
        if _ask_restore(win):
            document.restore_recovery(doc)
            return
        document.discard_recovery()
    if path:
        document.open_path(path)
        return
    last = app_settings.last_project()
    if last and not demo and os.path.exists(last):
        document.open_project(last)
    else:
        document.load_demo()


def _run_test_script(win, app):
    script = os.environ.get("FURITSUKE_TEST_SCRIPT")
    if not script:
        return
    done = {"ran": False}

    def go():
        if done["ran"]:
            return
        done["ran"] = True
        code = Path(script).read_text(encoding="utf-8")
        exec(compile(code, script, "exec"), {"window": win, "app": app, "__name__": "__furitsuke_test__"})

    from PySide6.QtCore import QTimer

    # after the loading job's own bookkeeping has finished
    win.document.projectLoaded.connect(lambda: QTimer.singleShot(0, go))


def smoke_test(app, win, failures: crash.Failures) -> int:
    """Demo → Search → Generate → export a BVH; 0 when everything worked."""
    document = win.document
    try:
        document.load_demo()
        if not win.wait_idle(600):
            raise RuntimeError("the demo did not load in time")
        m = win.model
        if not m.ready:
            raise RuntimeError(f"demo not ready: {win.errors or 'no song or library'}")
        m.set_selection(0)
        app.processEvents()
        first = m.searches.page(0)
        win.search()
        win.wait_idle(120)
        if m.searches.page(0) == first or not m.searches.page(0):
            raise RuntimeError("Search did not show a new page")
        m.set_selected_candidate(m.searches.page(0)[0])
        document.set_candidate()
        document.generate()
        if not win.wait_idle(600):
            raise RuntimeError("Generate did not finish in time")
        if m.dance is None:
            raise RuntimeError(f"Generate made no dance: {win.errors}")
        out = Path(tempfile.mkdtemp(prefix="furitsuke-smoke-")) / "dance.bvh"
        if not document.export_bvh(out) or out.stat().st_size == 0:
            raise RuntimeError("export failed")
        for _ in range(20):
            app.processEvents()
        print(f"smoke test: {m.n_bars} bars, {len(m.library)} moves, exported {out} ({out.stat().st_size} bytes)")
    except Exception:
        traceback.print_exc()
        if win.errors:
            print("smoke test: errors shown: " + "; ".join(win.errors), file=sys.stderr)
        return 1
    finally:
        document.set_clean()
        win.close()
    if win.errors:
        print("smoke test: errors shown: " + "; ".join(win.errors), file=sys.stderr)
        return 1
    if failures.items:
        print("smoke test: failures:\n" + "\n".join(failures.items), file=sys.stderr)
        return 1
    print("smoke test: OK")
    return 0


def _preload_gl() -> None:
    """Import PyOpenGL (0.4 s) on a thread while Qt starts and the window is
    built, which spend much of their time in Qt's C++ with the GIL released;
    the first GL view then finds it imported."""
    import threading

    def go():
        try:
            import OpenGL.GL  # noqa: F401
        except Exception:  # the view says what is missing when it needs it
            pass

    threading.Thread(target=go, name="preload-gl", daemon=True).start()


def run(argv=None) -> int:
    from .startup_marks import mark

    mark("run")
    _preload_gl()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = _parse(argv)
    from PySide6.QtCore import QCoreApplication, Qt, QTimer
    from PySide6.QtGui import QSurfaceFormat
    from PySide6.QtWidgets import QApplication

    from .views.gl_format import surface_format

    _setup_logging()
    crash.enable_native_crash_log()
    failures = crash.Failures()
    app = QApplication.instance()
    if app is None:
        QSurfaceFormat.setDefaultFormat(surface_format())
        QCoreApplication.setAttribute(Qt.AA_ShareOpenGLContexts)
        app = QApplication([sys.argv[0]] + list(args.qt_args))
    app.setOrganizationName(app_settings.ORGANIZATION)
    app.setApplicationName(app_settings.APPLICATION)
    app.setApplicationDisplayName("Furitsuke")
    mark("QApplication")
    if os.environ.get("FURITSUKE_TEST_SCRIPT"):
        from .startup_marks import mark_first_paint

        mark_first_paint(app)
    i18n.install(app)  # the saved choice (View ▸ Language), else the system locale's language

    splash = None
    if not args.smoke_test and not os.environ.get("FURITSUKE_NO_SPLASH"):
        from .views.splash import show_splash

        splash = show_splash(app, i18n.tr("Starting…"))  # before the slow imports
        mark("splash")
    if _opens_demo(args):
        from .models import demo_early

        demo_early.start(app_settings.data_dir(), app_settings.cache_dir())  # while the window is built
    from .views.main_window import MainWindow

    mark("imports")

    holder = {}
    holder["bridge"] = crash.install_hooks(lambda: holder.get("win"), failures, args.smoke_test)
    win = MainWindow(interactive=not args.smoke_test)
    holder["win"] = win
    mark("window built")
    win.show()
    mark("window shown")
    if splash is not None:
        splash.close()
    if args.smoke_test:
        return smoke_test(app, win, failures)
    _run_test_script(win, app)
    QTimer.singleShot(0, lambda: startup(win, args.path, args.demo))
    status = app.exec()
    from .models import demo_early

    demo_early.cancel()  # a run nobody took
    # app.quit() may end the loop with the window still open: close the document
    # now, while everything is alive, not while the window is being destroyed
    win.document.close(discard_changes=False)
    return status


if __name__ == "__main__":
    sys.exit(run())
