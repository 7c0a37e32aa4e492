"""The ``furitsuke`` program as a terminal user meets it (issue 17, items 12 and 13):
``--version``, ``--help``, no display, a closed pipe, and missing Qt system libraries."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
LAUNCH = [sys.executable, "-c", "import sys; from app.launcher import entry; sys.exit(entry())"]


def _env(tmp_path, **extra):
    env = dict(os.environ, PYTHONPATH=str(REPO), FURITSUKE_HOME=str(tmp_path / "home"))
    env.update(extra)
    return env


def _run(args, env, **kw):
    return subprocess.run(LAUNCH + list(args), cwd=str(REPO), env=env, capture_output=True, text=True,
                          timeout=120, **kw)


def test_version_prints_the_version_and_needs_no_display(tmp_path):
    env = _env(tmp_path)
    env.pop("DISPLAY", None)
    r = _run(["--version"], env)
    assert r.returncode == 0, r.stderr
    import tomllib

    from engine import __version__

    assert r.stdout.strip() == f"furitsuke {__version__}"
    meta = tomllib.loads((REPO / "pyproject.toml").read_text())
    assert meta["tool"]["setuptools"]["dynamic"]["version"]["attr"] == "engine.__version__"
    assert r.stderr == "" and not (tmp_path / "home" / "crash.log").exists()


def test_help_lists_the_editors_arguments_and_the_sub_commands(tmp_path):
    r = _run(["--help"], _env(tmp_path))
    assert r.returncode == 0, r.stderr
    for word in ("PATH", "--demo", "--smoke-test", "--version", "library", "song", "generate", "evaluate",
                 "experiment"):
        assert word in r.stdout, word
    # where crash.log and the data live (issue 27 item 15), and asking does not make the folder
    home = tmp_path / "home"
    assert f"\n  {home}\n" in r.stdout and "crash.log" in r.stdout and "library.sqlite" in r.stdout, r.stdout
    assert str(home / "cache") in r.stdout and not home.exists()
    # the sub-commands keep their own help
    sub = _run(["library", "--help"], _env(tmp_path))
    assert sub.returncode == 0 and "import" in sub.stdout


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the display check is Linux's")
def test_no_display_says_so_in_one_line_and_exits_2(tmp_path):
    env = _env(tmp_path)
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM"):
        env.pop(var, None)
    r = _run([], env)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "no display" in lines[0] and "DISPLAY" in lines[0], r.stderr
    assert r.stdout == ""
    # the sub-commands still work without a display
    ok = _run(["song", "--help"], env)
    assert ok.returncode == 0


@pytest.mark.parametrize("command", [["library", "info"], ["library", "segments"], ["--help"], ["--version"]])
def test_a_closed_pipe_ends_quietly(tmp_path, command):
    """`furitsuke library info --db L | head -2` with head already gone: the
    reader's end is closed before the program writes a byte, so every write fails."""
    from test_app_support import demo_paths

    args = command + (["--db", str(demo_paths().library_path)] if command[0] == "library" else [])
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        r = subprocess.run(LAUNCH + args, cwd=str(REPO), env=_env(tmp_path), stdout=write_end,
                           stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write_end)
    assert r.stderr == "", r.stderr
    assert r.returncode == 141
    assert not (tmp_path / "home" / "crash.log").exists()


def test_apt_package_names_follow_debian():
    from app.launcher import apt_package

    assert apt_package("libxcb-cursor.so.0") == "libxcb-cursor0"
    assert apt_package("libxkbcommon-x11.so.0") == "libxkbcommon-x11-0"
    assert apt_package("libEGL.so.1") == "libegl1"
    assert apt_package("libdbus-1.so.3") == "libdbus-1-3"
    assert apt_package("libxcb-icccm.so.4.0.0") == "libxcb-icccm4"


def _unshare_prefix():
    if not sys.platform.startswith("linux") or shutil.which("unshare") is None:
        return None
    for prefix in (["unshare", "-m"], ["unshare", "-rm"]):
        try:
            ok = subprocess.run(prefix + ["true"], capture_output=True, timeout=20).returncode == 0
        except (OSError, subprocess.TimeoutExpired):
            ok = False
        if ok:
            return prefix
    return None


def test_missing_xcb_library_is_named_with_its_install_command(tmp_path):
    """The xcb plugin's libxcb-cursor hidden (bind-mounted over by /dev/null in a
    private mount namespace): one line naming it and the apt package, exit 1, no Qt abort."""
    from app.launcher import missing_library, xcb_plugin_path

    plugin = xcb_plugin_path()
    if plugin is None:
        pytest.skip("PySide6's xcb platform plugin is not installed")
    if missing_library(plugin) is not None:
        pytest.skip(f"the xcb plugin does not load here already: {missing_library(plugin)}")
    prefix = _unshare_prefix()
    if prefix is None:
        pytest.skip("cannot make a private mount namespace here (unshare -m / -rm)")
    out = subprocess.run(["ldd", plugin], capture_output=True, text=True).stdout
    m = re.search(r"libxcb-cursor\.so\.0 => (\S+)", out)
    if not m:
        pytest.skip("this Qt's xcb plugin does not link libxcb-cursor")
    target = os.path.realpath(m.group(1))
    env = _env(tmp_path, DISPLAY=os.environ.get("DISPLAY") or ":99")
    env.pop("QT_QPA_PLATFORM", None)
    env.pop("WAYLAND_DISPLAY", None)
    cmd = " ".join(LAUNCH[:2]) + f" '{LAUNCH[2]}'"
    script = f"mount --bind /dev/null {target} && exec {cmd}"
    r = subprocess.run(prefix + ["sh", "-c", script], cwd=str(REPO), env=env, capture_output=True, text=True,
                       timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1, r.stderr[-2000:]
    assert len(lines) == 1, r.stderr
    assert "libxcb-cursor.so.0" in lines[0] and "apt-get install libxcb-cursor0" in lines[0]
