"""Injected bugs and the tests that must catch them (see tools/mutants/README.md).

A ``Mutant`` is a small text substitution in one file of the tree; ``mutants.json`` lists them
(``load()``). ``check`` copies the
working tree (the files git knows, tracked or not ignored) to a temporary folder, applies
the substitution there, runs the mutant's tests in that copy and says ``caught`` (a test
failed), ``MISSED`` (every test passed: the hole is back) or ``broken`` (pytest could not
run them: a collection error or no tests). The repository itself is never touched.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
CATALOGUE = Path(__file__).resolve().parent / "mutants.json"


@dataclass(frozen=True)
class Mutant:
    name: str
    why: str  # the bug, in a line
    file: str  # relative to the repository
    old: str  # must occur exactly once in ``file``
    new: str
    tests: list[str] = field(default_factory=list)  # pytest node ids, relative to the repository
    about: str = ""  # what the bug does to a user, in a sentence


def load(path: Path = CATALOGUE) -> dict[str, Mutant]:
    """Every mutant of the catalogue, by name, in its order."""
    doc = json.loads(path.read_text(encoding="utf-8"))
    return {name: Mutant(name=name, **entry) for name, entry in doc["mutants"].items()}


@dataclass(frozen=True)
class Result:
    mutant: Mutant
    verdict: str  # "caught", "MISSED", "broken", or "clean-fails" for a baseline that already fails
    seconds: float
    tail: str


def _copy_tree(dest: Path) -> None:
    files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=REPO,
                           check=True, capture_output=True).stdout.split(b"\0")
    for rel in filter(None, (f.decode() for f in files)):
        src = REPO / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    modules = REPO / "tests" / "node_modules"  # the npm readers (ignored by git, installed by setup.sh)
    if modules.is_dir():
        (dest / "tests" / "node_modules").symlink_to(modules)


def apply(mutant: Mutant, root: Path) -> None:
    path = root / mutant.file
    text = path.read_text(encoding="utf-8")
    count = text.count(mutant.old)
    if count != 1:
        raise SystemExit(f"{mutant.name}: {mutant.file} holds the text to replace {count} times, not once "
                         f"(the code moved on: update tools/mutants/{mutant.name}.py)")
    path.write_text(text.replace(mutant.old, mutant.new), encoding="utf-8")


def _pytest(root: Path, tests: list[str]) -> tuple[int, str]:
    env = dict(os.environ, PYTHONPATH=str(root), PYTHONDONTWRITEBYTECODE="1")
    env.setdefault("FURITSUKE_DATA", str((REPO.parent / "shared" / "data").resolve()))
    # numba's compiled librosa in a cache of the runner's own: one left half-written in
    # site-packages (two processes compiling at once) segfaults every process that loads it.
    env.setdefault("NUMBA_CACHE_DIR", str(Path(tempfile.gettempdir()) / "furitsuke-mutants-numba"))
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", "-n", "0", *tests]
    proc = subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True)
    return proc.returncode, (proc.stdout + proc.stderr)[-1500:]


def check(mutant: Mutant, *, baseline: bool = False) -> Result:
    """Run ``mutant``'s tests on a mutated copy of the tree (and first on a clean copy, with ``baseline``)."""
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix=f"mutant-{mutant.name}-") as tmp:
        root = Path(tmp)
        _copy_tree(root)
        if baseline:
            code, tail = _pytest(root, mutant.tests)
            if code != 0:
                return Result(mutant, "clean-fails", time.monotonic() - t0, tail)
        apply(mutant, root)
        code, tail = _pytest(root, mutant.tests)
    verdict = {0: "MISSED", 1: "caught"}.get(code, "broken")
    return Result(mutant, verdict, time.monotonic() - t0, tail)


def main(argv: list[str]) -> int:
    """``python tools/mutants/run.py [NAME ...] [--baseline] [-v]``: check the named mutants (all
    without names), one line each; 0 only when every one is caught."""
    mutants = load()
    names = [a for a in argv if not a.startswith("-")] or list(mutants)
    unknown = [n for n in names if n not in mutants]
    if unknown:
        print(f"no mutant {', '.join(unknown)} in {CATALOGUE.name}; there are: {', '.join(mutants)}")
        return 2
    missed = 0
    for name in names:
        result = check(mutants[name], baseline="--baseline" in argv)
        print(f"{result.verdict:11} {name} ({result.seconds:.0f} s): {result.mutant.why}", flush=True)
        if result.verdict != "caught" or "-v" in argv:
            print(result.tail)
        missed += result.verdict != "caught"
    print(f"{len(names) - missed} of {len(names)} caught")
    return 1 if missed else 0
