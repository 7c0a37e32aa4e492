"""The ``furitsuke`` command line (headless; the editor is ``furitsuke`` with no arguments).

Each area of the engine owns one module here exposing ``register(subparsers)``,
which adds its sub-command(s) and sets ``func(args) -> int`` (the exit status).
Exit statuses: 0 success, 1 some input refused, 2 bad arguments.
"""
from __future__ import annotations

import argparse
import importlib
import sys

# (top-level command, module under engine.cli). Modules for "experiment"
# add sub-commands to the shared "experiment" parser.
_COMMANDS = ["library", "song", "generate", "evaluate"]
_EXPERIMENTS = ["figure4", "connectivity"]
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
    from ..errors import FuritsukeError

    try:
        return int(func(args) or 0)
    except FuritsukeError as err:
        print(f"furitsuke: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("furitsuke: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
