"""The format table (engine/formats/table.py): the one list of formats, suffixes, readers,
writers and options with their defaults that the command line and the editor read."""
from __future__ import annotations

import inspect

import numpy as np
import pytest

from engine.demo.moves import MOVES, build_motion
from engine.formats import table
from engine.formats.table import Choice, Option
from engine.messages import msg


def _parser_of(command: str):
    from engine.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return sub.choices[command]


def test_names_are_unique_and_suffixes_are_lower_case_with_the_dot():
    names = [f.name for f in table.FORMATS]
    assert len(set(names)) == len(names)
    suffixes = [s for f in table.FORMATS for s in f.suffixes]
    assert len(set(suffixes)) == len(suffixes)
    assert all(s.startswith(".") and s == s.lower() and len(s) > 1 for s in suffixes)
    assert all(f.read or f.write for f in table.FORMATS)


def test_the_library_reads_bvh_and_vmd_and_the_suffix_picks_the_reader():
    assert {".bvh", ".vmd"} <= set(table.motion_suffixes())
    assert table.for_path("a/Dance.VMD").name == "vmd" and table.for_path("x.bvh").name == "bvh"
    assert table.for_path("x.fbx") is None
    assert table.for_path("x.vrma", table.readable()) is None  # written, not read


def test_every_option_default_is_the_writers_own_default():
    """The table names the writer's keyword default, not a second copy of it: a writer whose default
    changed and a table that did not follow would disagree here."""
    for f in table.writable():
        params = inspect.signature(f.writer()).parameters
        assert "progress" in params, f.name
        for o in f.options:
            assert o.name in params, (f.name, o.name)
            assert params[o.name].default == o.default, (f.name, o.name)


def test_vmd_leg_ik_choices_are_the_writers_modes():
    from engine.formats.vmd_write import LEG_IK_MODES

    leg_ik = next(o for o in table.by_name("vmd").options if o.name == "leg_ik")
    assert tuple(c.value for c in leg_ik.choices) == LEG_IK_MODES


@pytest.mark.parametrize("command", ["export", "generate"])
def test_the_command_line_takes_every_writable_format_and_option_from_the_table(command):
    p = _parser_of(command)
    by_dest = {a.dest: a for a in p._actions}
    if command == "export":
        assert list(by_dest["format"].choices) == [f.name for f in table.writable()]
    for f in table.writable():
        for o in f.options:
            action = by_dest[o.name]
            assert o.flag in action.option_strings and action.default is None  # None: not given
            if o.kind == "choice":
                assert list(action.choices) == [c.value for c in o.choices]
            if o.kind == "number":
                assert f"default {o.default:g}" in action.help  # --help says the table's default
    assert "units" not in by_dest  # one BVH unit: generate no longer has --units


def test_export_motion_fills_the_defaults_and_refuses_what_the_format_does_not_have(tmp_path, monkeypatch):
    calls = []
    fake = table.Format("fake", msg("format.vmd", "VMD — MikuMikuDance"), (".fake",),
                        msg("format.vmd.hint", "In MMD: select your model, File ▸ Load motion data. Frame 0 is the "
                                               "song's start."),
                        write="builtins:print",
                        options=(Option("speed", "number", 2.0, msg("format.vmd.arm_angle", "Arm angle (A-stance)"),
                                        "how fast", bounds=(0.0, 5.0)),))
    monkeypatch.setattr(table, "_BY_NAME", {**table._BY_NAME, "fake": fake})
    monkeypatch.setattr(table.Format, "writer", lambda self: lambda path, motion, **kw: calls.append(kw))
    table.export_motion(tmp_path / "x.fake", None, "fake")
    table.export_motion(tmp_path / "x.fake", None, "fake", speed=3.0)
    assert calls == [{"progress": None, "speed": 2.0}, {"progress": None, "speed": 3.0}]
    with pytest.raises(ValueError, match="has no option mesh"):
        table.export_motion(tmp_path / "x.fake", None, "fake", mesh=False)
    with pytest.raises(ValueError, match="unknown format"):
        table.export_motion(tmp_path / "x.fake", None, "nope")


def test_a_row_the_command_line_or_the_dialog_could_not_show_is_refused():
    label = msg("format.vmd.leg_ik", "Legs")
    with pytest.raises(ValueError, match="bounds"):
        Option("x", "number", 1.0, label, "h")
    with pytest.raises(ValueError, match="bounds"):
        Option("x", "number", 9.0, label, "h", bounds=(0.0, 5.0))
    with pytest.raises(ValueError, match="choices"):
        Option("x", "choice", "c", label, "h", choices=(Choice("a", label),))
    with pytest.raises(ValueError, match="kind"):
        Option("x", "slider", 1.0, label, "h")
    with pytest.raises(ValueError, match="True or False"):
        Option("x", "switch", "yes", label, "h")
    assert Option("mesh", "switch", True, label, "h").flag == "--no-mesh"
    assert Option("leg_ik", "choice", "a", label, "h", choices=(Choice("a", label),)).flag == "--leg-ik"


def test_what_the_table_writes_its_reader_reads_back(tmp_path):
    """Every format the table both writes and reads: the same dance comes back on the canonical humanoid."""
    motion = build_motion(MOVES[0])
    both = [f for f in table.FORMATS if f.read and f.write]
    assert {f.name for f in both} >= {"bvh", "vmd"}
    for f in both:
        path = tmp_path / f"d{f.suffix}"
        table.export_motion(path, motion, f.name)
        back, _ = f.reader()(path)
        a, b = motion.world_positions(), back.world_positions()
        n = min(len(a), len(b))
        assert abs(len(a) - len(b)) <= 1 and n > 10
        # VMD is resampled to 30 fps and played on MMD's rig: centimetres of difference, not a unit's factor
        assert np.abs(a[:n] - b[:n]).max() < 0.05, f.name


def test_the_dance_bvh_is_in_the_one_unit(tmp_path):
    from engine.formats.bvh import EXPORT_SCALE, EXPORT_UNIT, read_bvh

    motion = build_motion(MOVES[0])
    table.export_motion(tmp_path / "d.bvh", motion, "bvh")
    raw = read_bvh(tmp_path / "d.bvh").motion
    assert EXPORT_UNIT == "cm" and EXPORT_SCALE == 100.0
    np.testing.assert_allclose(raw.skeleton.offsets, 100.0 * motion.skeleton.offsets, atol=1e-4)
    np.testing.assert_allclose(raw.root_pos, 100.0 * motion.root_pos, atol=1e-4)


def test_library_import_finds_every_readable_suffix_in_a_folder(tmp_path):
    from engine.library.importing import find_bvh_files

    for name in ("a.bvh", "b.VMD", "c.txt", "sub/d.vmd"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_bytes(b"")
    files, missing = find_bvh_files([tmp_path])
    assert sorted(p.name for p in files) == ["a.bvh", "b.VMD", "d.vmd"] and missing == []
