"""After an import the creator sees what was guessed for every take (engine.library.take_listing):
its tempo, level, uncertainty and the takes danced together with it, listed by ``library import``
and, later, by ``library info`` (stored with the take)."""
from __future__ import annotations

import json

import pytest

from engine.cli import main
from engine.formats.bvh import write_bvh
from engine.library.store import Library

from test_library import _write_take


def wandering_take(path, seed=7):
    """A take without periodicity: its tempo is uncertain."""
    from test_motion_beats import wandering_motion

    write_bvh(path, wandering_motion(seed), scale=100.0)
    return path


def _take_lines(text):
    return [line.strip() for line in text.splitlines() if line.strip().startswith("take ")]


def test_import_lists_every_take_and_info_prints_the_same(tmp_path, capsys):
    a = _write_take(tmp_path / "a.bvh", 120.0, seed=4)
    w = wandering_take(tmp_path / "wander.bvh")
    db = str(tmp_path / "lib.sqlite")
    assert main(["library", "import", str(a), "--db", db]) == 0
    assert main(["library", "import", str(w), str(a), "--db", db]) == 0  # a is already there: listed too
    listed = _take_lines(capsys.readouterr().err)
    assert len(listed) == 3, listed  # a alone, then wander and a
    by_name = {line.split(": ")[1].rsplit("/", 1)[-1]: line for line in listed[1:]}
    assert "BPM" in by_name["a.bvh"] and "uncertain" not in by_name["a.bvh"]
    assert "uncertain (no clear periodicity in the movement)" in by_name["wander.bvh"], by_name
    assert main(["library", "info", "--db", db]) == 0
    info = _take_lines(capsys.readouterr().out)
    assert [line.rsplit(", confidence", 1)[0] for line in info] == sorted(listed[1:], key=lambda s: s.split(":")[0])
    assert main(["library", "info", "--db", db, "--json"]) == 0
    files = json.loads(capsys.readouterr().out)["files"]
    wander = next(f for f in files if f["path"].endswith("wander.bvh"))
    assert wander["guessed"]["uncertain"] and wander["guessed"]["reason"]["code"] == "tempo.no_periodicity"


def test_the_level_and_takes_danced_together_are_listed_and_kept(tmp_path, capsys, monkeypatch):
    from engine.library import importing

    real = importing.estimate_tempi

    def with_evidence(motions, **kw):  # what the level and routine estimates give (MotionTempo's contract)
        out = real(motions, **kw)
        for t in out:
            t.steps_per_beat, t.danced_with = 0.75, (str(tmp_path / "partner.bvh"),)
        return out

    monkeypatch.setattr(importing, "estimate_tempi", with_evidence)
    a = _write_take(tmp_path / "a.bvh", 120.0, seed=4)
    db = str(tmp_path / "lib.sqlite")
    assert main(["library", "import", str(a), "--db", db]) == 0
    (line,) = _take_lines(capsys.readouterr().err)
    assert "≈0.75 steps per beat" in line and "danced with partner.bvh" in line, line
    monkeypatch.setattr(importing, "estimate_tempi", real)
    assert main(["library", "info", "--db", db]) == 0  # later, from what was stored with the take
    (later,) = _take_lines(capsys.readouterr().out)
    assert "≈0.75 steps per beat" in later and "danced with partner.bvh" in later, later


def test_a_routine_lists_the_takes_each_was_danced_with(tmp_path, capsys):
    from test_motion_beats import TRIO, routine_dancer

    folder = tmp_path / "trio"
    folder.mkdir()
    for i, d in enumerate(TRIO):
        write_bvh(folder / f"dancer{i}.bvh", routine_dancer(165.0, **d), scale=100.0)
    db = str(tmp_path / "lib.sqlite")
    assert main(["library", "import", str(folder), "--routine", "--db", db]) == 0
    listed = _take_lines(capsys.readouterr().err)
    assert len(listed) == 3, listed
    for i, line in enumerate(listed):  # each names the other two dancers (MotionTempo.danced_with)
        others = ", ".join(f"dancer{j}.bvh" for j in range(3) if j != i)
        assert f"dancer{i}.bvh: " in line and f"danced with {others}" in line, line
    assert main(["library", "info", "--db", db]) == 0
    assert [line.rsplit(", confidence", 1)[0] for line in _take_lines(capsys.readouterr().out)] == listed


def test_a_take_fixed_by_hand_is_listed_as_given(tmp_path):
    a = _write_take(tmp_path / "a.bvh", 120.0, seed=4)
    with Library.open(tmp_path / "lib.sqlite") as lib:
        lib.import_paths([a])
        take = lib.takes[0]
        lib.recut_take(take.id, 60.0, 0.5)
        (entry,) = lib.listing()
        assert entry["user_given"] and entry["bpm"] == pytest.approx(60.0) and not entry["uncertain"]
        lib.restore_cut(lib.take_cut(take.id))
