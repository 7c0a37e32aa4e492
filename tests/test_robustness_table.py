"""The bad-input tables in docs/robustness/ are true: every row names a test,
and every test it names exists (collected by pytest itself, parameters included)."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TABLES = sorted((REPO / "docs" / "robustness").glob("*.md"))
NODE = re.compile(r"`(tests/[\w/]+\.py::[^`]+)`")


def rows(path: Path):
    """(line number, cells) of each body row of the markdown tables in ``path``."""
    out = []
    lines = path.read_text(encoding="utf-8").splitlines()
    for i, line in enumerate(lines):
        s = line.strip()
        if not s.startswith("|") or re.fullmatch(r"\|[\s:|-]+\|", s):
            continue
        cells = [c.strip() for c in s.strip("|").split("|")]
        if i + 1 < len(lines) and re.fullmatch(r"\|[\s:|-]+\|", lines[i + 1].strip()):
            continue  # a header row
        out.append((i + 1, cells))
    return out


def test_there_are_tables_for_every_area():
    names = {p.stem for p in TABLES}
    assert {"bvh", "audio", "library", "project", "undo"} <= names, names
    index = (REPO / "docs" / "ROBUSTNESS.md").read_text(encoding="utf-8")
    for p in TABLES:
        assert f"robustness/{p.name}" in index, f"docs/ROBUSTNESS.md does not link {p.name}"


@pytest.mark.parametrize("table", TABLES, ids=[p.stem for p in TABLES])
def test_every_row_names_a_test(table):
    body = rows(table)
    assert body, f"{table.name} has no table rows"
    for lineno, cells in body:
        assert len(cells) >= 3 and all(cells[:2]), f"{table.name}:{lineno}: a row needs input, behaviour and test"
        assert NODE.search(cells[-1]), f"{table.name}:{lineno}: no test node id in {cells[-1]!r}"


def test_every_named_test_exists():
    wanted = {}
    for table in TABLES:
        for lineno, cells in rows(table):
            for node in NODE.findall(cells[-1]):
                wanted.setdefault(node, f"{table.name}:{lineno}")
    files = sorted({n.split("::")[0] for n in wanted})
    missing_files = [f for f in files if not (REPO / f).is_file()]
    assert not missing_files, f"tables name test files that do not exist: {missing_files}"
    r = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider", *files],
                       cwd=str(REPO), capture_output=True, text=True, timeout=600)
    collected = {ln.strip() for ln in r.stdout.splitlines() if "::" in ln}
    # a row may name a whole parametrized test (no [id]) or one of its cases
    bases = {c.split("[")[0] for c in collected}
    missing = [f"{where}: {n}" for n, where in sorted(wanted.items()) if n not in collected and n not in bases]
    assert not missing, "tables name tests that pytest does not collect:\n" + "\n".join(missing) + "\n" + r.stdout[-2000:]
