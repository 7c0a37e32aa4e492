"""The ``furitsuke`` console script: sub-commands go to the headless CLI, anything else opens the editor."""
from __future__ import annotations

import sys


def entry() -> int:
    argv = sys.argv[1:]
    from engine.cli import COMMAND_NAMES

    if argv and (argv[0] in COMMAND_NAMES or argv[0] in ("-h", "--help")):
        from engine.cli import main

        return main(argv)
    from app.main import run  # Qt is imported only on this path

    return run(argv)


if __name__ == "__main__":
    sys.exit(entry())
