"""``python tools/mutants/all.py [--baseline]``: check every mutant here, one line each; exit 1 unless all are caught."""
import importlib
import sys
from pathlib import Path

from _mutant import check

HERE = Path(__file__).resolve().parent

if __name__ == "__main__":
    names = sorted(p.stem for p in HERE.glob("[a-z]*.py") if p.stem != "all")
    missed = 0
    for name in names:
        result = check(importlib.import_module(name).MUTANT, baseline="--baseline" in sys.argv)
        print(f"{result.verdict:11} {name} ({result.seconds:.0f} s): {result.mutant.why}", flush=True)
        if result.verdict != "caught":
            missed += 1
            print(result.tail)
    print(f"{len(names) - missed} of {len(names)} caught")
    sys.exit(1 if missed else 0)
