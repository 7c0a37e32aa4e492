"""The ``furitsuke`` command line (headless; the editor is ``furitsuke`` with no arguments).

Each area of the engine owns one module here exposing ``register(subparsers)``,
which adds its sub-command(s) and sets ``func(args) -> int`` (the exit status).
Exit statuses: 0 success, 1 some input refused, 2 bad arguments, 3 an
internal error (a bug: one line on stderr, the traceback appended to
``crash.log`` in the user's data folder), 130 interrupted.

May import: any package of the engine (it is the top of the engine's layers).
"""
from __future__ import annotations

import argparse
import importlib
import sys

# (top-level command, module under engine.cli). Modules for "experiment"
# add sub-commands to the shared "experiment" parser.
_COMMANDS = ["library", "song", "search", "generate", "group", "export", "evaluate"]
_EXPERIMENTS = ["figure4", "taste", "style", "connectivity"]
COMMAND_NAMES = tuple(_COMMANDS) + ("experiment",)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit status 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="furitsuke", description="Furitsuke: choreograph a 3D dance to any song from mocap.")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    for name in _COMMANDS:
        importlib.import_module(f"engine.cli.{name}").register(sub)
    exp = sub.add_parser("experiment", help="reproduce the paper's experiments")
    exp_sub = exp.add_subparsers(dest="experiment", parser_class=_Parser)
    for name in _EXPERIMENTS:
        importlib.import_module(f"engine.cli.{name}").register(exp_sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help(sys.stderr)
        return 2
    from engine.errors import FuritsukeError

    try:
        return int(func(args) or 0)
    except FuritsukeError as err:
        print(f"furitsuke: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("furitsuke: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        raise  # the reader went away (``| head``): the caller ends quietly, see app.launcher
    except MemoryError:
        print("furitsuke: out of memory (the input is too large for this machine)", file=sys.stderr)
        return 1
    except Exception as err:  # a bug: one line for the user, the traceback for us
        where = _log_traceback()
        line = (f"{type(err).__name__}: {err}".splitlines() or [type(err).__name__])[0][:300]
        detail = f" (details in {where})" if where else ""
        print(f"furitsuke: internal error: {line}{detail}", file=sys.stderr)
        return 3


def _log_traceback():
    """Append the current exception's traceback to the crash log; its path, or None."""
    import datetime
    import traceback

    from engine.paths import user_data_dir

    try:
        path = user_data_dir() / "crash.log"
        with open(path, "a", encoding="utf-8") as f:
            f.write(f"--- {datetime.datetime.now().isoformat(timespec='seconds')} furitsuke {' '.join(sys.argv[1:])}\n")
            f.write(traceback.format_exc() + "\n")
        return path
    except OSError:
        return None


if __name__ == "__main__":
    sys.exit(main())
