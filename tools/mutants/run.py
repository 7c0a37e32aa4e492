"""``python tools/mutants/run.py [NAME ...] [--baseline] [-v]``: check the mutants of mutants.json
(all of them, or those named), one line each; exit 1 unless every one is caught."""
import sys

from _mutant import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
