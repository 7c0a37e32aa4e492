"""The ``furitsuke`` console script: sub-commands go to the headless CLI, anything else opens the editor.

Before Qt is imported it settles what a terminal user expects of any program:
``--version`` prints the version, ``--help`` lists the editor's own arguments
and the sub-commands, no display (on Linux) is said in one line with exit 2,
and missing system libraries for Qt's xcb platform plugin are named in one
line with the command that installs them (instead of Qt's abort).
"""
from __future__ import annotations

import argparse
import os
import sys

NO_DISPLAY = "furitsuke: no display: set DISPLAY, or use the sub-commands, which need none (furitsuke --help)"
EXIT_USAGE = 2
EXIT_MISSING_LIBRARY = 1


def version() -> str:
    from engine import __version__

    return __version__


def add_editor_arguments(parser: argparse.ArgumentParser) -> None:
    """The editor's own arguments (shared by ``--help`` and the editor's parser)."""
    parser.add_argument("path", nargs="?", help="a project (.furitsuke), a song, or a BVH file/folder to open")
    parser.add_argument("--demo", action="store_true", help="open the built-in demo even if there is a last project")
    parser.add_argument("--smoke-test", action="store_true",
                        help="open the demo, Search, Generate, export, exit 0 if all worked")
    parser.add_argument("--version", action="version", version=f"furitsuke {version()}")


def help_text() -> str:
    from engine.cli import build_parser

    editor = argparse.ArgumentParser(prog="furitsuke", add_help=False,
                                     usage="furitsuke [PATH] [--demo] [--smoke-test] [--version]\n"
                                           "       furitsuke COMMAND ... (headless, no display needed)")
    add_editor_arguments(editor)
    editor.add_argument("-h", "--help", action="store_true", help="show this help and exit")
    text = editor.format_help().rstrip().replace("positional arguments:", "the editor:", 1)
    cli = build_parser().format_help()
    commands = cli[cli.find("positional arguments:"):] if "positional arguments:" in cli else cli
    commands = commands.replace("positional arguments:", "sub-commands (furitsuke COMMAND --help for each):", 1)
    # the sub-commands' own -h line is already in the editor's part
    commands = commands.split("\noptions:")[0].rstrip()
    return f"{text}\n\n{commands}\n\n{where_data_lives()}\n"


def where_data_lives() -> str:
    """The user data folder and what the editor keeps there (``--help``; nothing is created)."""
    from engine.paths import cache_dir, user_data_dir

    data = user_data_dir(create=False)
    return ("where your data lives ($FURITSUKE_HOME moves it):\n"
            f"  {data}\n"
            f"    crash.log                   what went wrong, if the editor ever stopped on an error\n"
            f"    recovery.furitsuke.json     the unsaved work offered back after a crash\n"
            f"    library.sqlite              the default motion library\n"
            f"    demo/                       the built-in demo's song and library\n"
            f"  {cache_dir()}\n"
            f"                                song analyses (safe to delete)")


def _has_display(argv) -> bool:
    if not sys.platform.startswith("linux"):
        return True
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return True
    platform = os.environ.get("QT_QPA_PLATFORM", "")
    if "-platform" in argv:
        i = argv.index("-platform")
        platform = argv[i + 1] if i + 1 < len(argv) else platform
    return platform.split(":")[0] in ("offscreen", "minimal", "vnc", "eglfs", "linuxfb", "vkkhrdisplay")


def apt_package(soname: str) -> str:
    """Debian's package for a shared library: libxcb-cursor.so.0 -> libxcb-cursor0,
    libxkbcommon-x11.so.0 -> libxkbcommon-x11-0, libEGL.so.1 -> libegl1."""
    name, _, major = soname.partition(".so")
    major = major.lstrip(".").split(".")[0]
    name = name.lower()
    return f"{name}{'-' if name[-1:].isdigit() else ''}{major}"


def xcb_plugin_path() -> str | None:
    try:
        import importlib.util

        spec = importlib.util.find_spec("PySide6")
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    for root in spec.submodule_search_locations:
        for sub in (("Qt", "plugins"), ("plugins",)):
            p = os.path.join(root, *sub, "platforms", "libqxcb.so")
            if os.path.isfile(p):
                return p
    return None


def missing_library(plugin: str | None) -> str | None:
    """The first shared library the xcb platform plugin cannot load, or None when it loads."""
    if plugin is None:
        return None
    import ctypes
    import re

    try:
        ctypes.CDLL(plugin, mode=os.RTLD_LAZY | getattr(os, "RTLD_LOCAL", 0))
    except OSError as err:
        m = re.search(r"([\w.+-]+\.so(?:\.\d+)*): cannot open shared object file", str(err))
        if m:
            return m.group(1)
        m = re.search(r"([\w.+-]+\.so(?:\.\d+)*): (?:file too short|invalid ELF header|wrong ELF class)", str(err))
        return m.group(1) if m else None
    return None


def missing_library_hint(soname: str) -> str:
    return (f"furitsuke: the system library {soname} that Qt needs to open a window is missing; "
            f"install it with: sudo apt-get install {apt_package(soname)}  (or run ./setup.sh, which installs them all)")


def _uses_xcb(argv) -> bool:
    if not sys.platform.startswith("linux"):
        return False
    platform = os.environ.get("QT_QPA_PLATFORM", "")
    if "-platform" in argv:
        i = argv.index("-platform")
        platform = argv[i + 1] if i + 1 < len(argv) else platform
    platform = platform.split(":")[0].split(";")[0]
    if platform:
        return platform == "xcb"
    return bool(os.environ.get("DISPLAY")) and not os.environ.get("WAYLAND_DISPLAY")


def _quiet_broken_pipe() -> int:
    """A reader that went away (``furitsuke ... | head``) ends the program quietly, as for any Unix tool."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    return 141  # 128 + SIGPIPE, what a shell reports for a tool the pipe ended


def entry() -> int:
    argv = sys.argv[1:]
    try:
        return _entry(argv)
    except BrokenPipeError:
        return _quiet_broken_pipe()


def _entry(argv) -> int:
    from engine.cli import COMMAND_NAMES

    if argv and argv[0] in COMMAND_NAMES:
        from engine.cli import main

        status = main(argv)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return status
    if any(a in ("-h", "--help") for a in argv):
        sys.stdout.write(help_text())
        sys.stdout.flush()
        return 0
    if "--version" in argv or "-V" in argv:
        print(f"furitsuke {version()}", flush=True)
        return 0
    if not _has_display(argv):
        print(NO_DISPLAY, file=sys.stderr)
        return EXIT_USAGE
    if _uses_xcb(argv):
        lib = missing_library(xcb_plugin_path())
        if lib:
            print(missing_library_hint(lib), file=sys.stderr)
            return EXIT_MISSING_LIBRARY
    from app.main import run  # Qt is imported only on this path

    return run(argv)


if __name__ == "__main__":
    sys.exit(entry())
