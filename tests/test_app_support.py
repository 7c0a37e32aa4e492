"""Shared set-up for the editor's tests (imported by tests/test_app_*.py).

The built-in demo (song + procedural moves, made by the engine's own code) is
built once per test session into a temporary folder, with its song analysis
cached, so every editor test can open a real song and library in a second.
Each test then gets its own ``$FURITSUKE_HOME`` whose ``demo`` and ``cache``
entries point at that shared copy.
"""
from __future__ import annotations

import functools
import os
import tempfile
from pathlib import Path

import pytest

if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
    # Widget tests run without a display; GL pixel checks need xvfb-run (they skip otherwise).
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

HAS_DISPLAY = os.environ.get("QT_QPA_PLATFORM", "") != "offscreen" and bool(
    os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
)


@functools.lru_cache(maxsize=1)
def shared_demo_home() -> Path:
    """A folder holding ``demo/`` (song, moves, library) and ``cache/songs`` (its analysis)."""
    from engine.demo.bundle import ensure_demo
    from engine.music.song import Song

    home = Path(tempfile.mkdtemp(prefix="furitsuke-test-demo-"))
    paths = ensure_demo(data_dir=home)
    (home / "cache" / "songs").mkdir(parents=True, exist_ok=True)
    Song.load(paths.song_path, cache_dir=home / "cache")
    return home


def demo_paths():
    from engine.demo.bundle import ensure_demo

    return ensure_demo(data_dir=shared_demo_home())


@functools.lru_cache(maxsize=1)
def demo_song():
    from engine.music.song import Song

    home = shared_demo_home()
    return Song.load(demo_paths().song_path, cache_dir=home / "cache")


def make_home(tmp_path: Path) -> Path:
    """A fresh user data folder sharing the demo and the song-analysis cache."""
    home = tmp_path / "home"
    home.mkdir()
    shared = shared_demo_home()
    (home / "demo").symlink_to(shared / "demo", target_is_directory=True)
    (home / "cache").symlink_to(shared / "cache", target_is_directory=True)
    return home


@pytest.fixture
def home(tmp_path, monkeypatch):
    """This test's ``$FURITSUKE_HOME`` (see :func:`make_home`)."""
    h = make_home(tmp_path)
    monkeypatch.setenv("FURITSUKE_HOME", str(h))
    return h


def shown_window(qtbot, size=(1400, 900)):
    """A main window of the given size, shown and exposed, that pytest-qt closes after the test."""
    from app.views.main_window import MainWindow

    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    win.resize(*size)
    win.show()
    qtbot.waitExposed(win)
    return win


def close_window(win) -> None:
    """End a test's main window without a question: no modal dialog left open,
    jobs stopped, nothing counted as unsaved."""
    win.prompter.interactive = False  # a failed test must not leave a modal question at close
    win.jobs.cancel_all()
    win.wait_idle(60)
    win.undo_stack.setClean()
    win.document.set_clean()
    win.close()


def test_support_demo_home_has_song_and_library():
    p = demo_paths()
    assert p.song_path.exists() and p.library_path.exists()
    assert any((shared_demo_home() / "cache" / "songs").iterdir())
