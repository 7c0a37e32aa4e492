"""Every mutant of tools/mutants/mutants.json still applies to the code as it is (its text found
exactly once in its file) and names tests that exist, so a file moved or renamed turns up here and
not as a "broken" mutant the next time a maintainer runs them (`python tools/mutants/run.py`)."""
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MUTANTS = ROOT / "tools" / "mutants"
sys.path.insert(0, str(MUTANTS))
from _mutant import load  # noqa: E402

CATALOGUE = load()


def test_there_are_mutants():
    assert len(CATALOGUE) >= 6, list(CATALOGUE)


@pytest.mark.parametrize("name", list(CATALOGUE))
def test_the_mutant_applies_to_today_s_code(name):
    m = CATALOGUE[name]
    assert m.why and m.about, f"{name}: say what the bug is"
    path = ROOT / m.file
    assert path.is_file(), f"{name}: {m.file} does not exist"
    assert path.read_text(encoding="utf-8").count(m.old) == 1, f"{name}: its text is not found once in {m.file}"
    assert m.old != m.new, name
    assert m.tests, f"{name} names no tests"
    for node in m.tests:
        file, _, test = node.partition("::")
        assert (ROOT / file).is_file(), f"{name}: no {file}"
        if test:
            assert f"def {test.split('[')[0]}(" in (ROOT / file).read_text(encoding="utf-8"), f"{name}: no {node}"
