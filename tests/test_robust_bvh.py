"""Bad BVH files (issue 8, items 2 and 7): each gets a clear refusal or a documented repair.

The corpus is ``tests/data/bad/bvh/`` (written by its ``make_corpus.py``);
``EXPECT`` below says what each file gets, and ``docs/robustness/bvh.md`` is
the same table in words. The whole import path is checked, not only the
reader: ``read_bvh``, ``load_canonical`` and ``Library.import_paths`` give the
same message, and nothing but ``InputError`` escapes. Hypothesis mutates a
valid take (bytes, lines, tokens, names, numbers) and checks the same.
"""
from __future__ import annotations

import importlib.util
import os
import shutil
import signal
import sys
import tracemalloc
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from engine.formats.bvh import BvhData, read_bvh, write_bvh
from engine.errors import InputError
from engine.library.store import Library
from engine.formats.takes import load_canonical, load_canonical_with_info
from engine.motion.skeleton import CANONICAL

from test_motion_beats import periodic_motion

CORPUS = Path(__file__).resolve().parent / "data" / "bad" / "bvh"
_spec = importlib.util.spec_from_file_location("make_corpus", CORPUS / "make_corpus.py")
mc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(mc)

REFUSED, READ, REPAIRED = "refused", "read", "repaired"
_TRUNC = "file truncated?"
_FT = "Frame Time must be between 0.0001 and 10 seconds"
# file -> (what read_bvh does, words its message / warning must hold). Line numbers are
# the base take's: its hierarchy is 126 lines, MOTION 126, Frames 127, Frame Time 128,
# frame 0 on line 130... (1-based: MOTION is line 127).
EXPECT = {
    # not BVH at all
    "empty.bvh": (REFUSED, ["the file is empty"]),
    "whitespace_only.bvh": (REFUSED, ["only blank space"]),
    "binary_garbage.bvh": (REFUSED, ["not a BVH file"]),
    "binary_garbage_with_motion.bvh": (REFUSED, ["not a BVH file"]),
    "text_not_bvh.bvh": (REFUSED, ["not a BVH file"]),
    # truncation
    "truncated_mid_header.bvh": (REFUSED, ["no MOTION section", _TRUNC]),
    "truncated_mid_header_line.bvh": (REFUSED, ["no MOTION section", _TRUNC]),
    "truncated_after_motion.bvh": (REFUSED, ["line 128", "missing 'Frames:'", _TRUNC]),
    "truncated_after_frames.bvh": (REFUSED, ["line 129", "missing", _TRUNC]),
    "truncated_after_frame_time.bvh": (REFUSED, ["header says 12 frames", "no motion data", _TRUNC]),
    "truncated_mid_motion.bvh": (REFUSED, ["header says 12 frames but the data has only 5", _TRUNC]),
    "truncated_mid_last_line.bvh": (REFUSED, ["line 141", "frame 11 has 28 values", "cut short", _TRUNC]),
    "truncated_mid_number.bvh": (REFUSED, ["line 141", "'-' is not a number", "truncated?"]),
    # frame count against the data
    "frames_more_than_data.bvh": (REFUSED, ["header says 20 frames but the data has only 12", _TRUNC]),
    "frames_fewer_than_data.bvh": (REPAIRED, ["header says 8 frames but the file has 12; all 12 were read"]),
    "frames_zero_with_data.bvh": (REPAIRED, ["header says 0 frames but the file has 12; all 12 were read"]),
    "frames_1e9.bvh": (REFUSED, ["header says 1000000000 frames but the data has only 12", _TRUNC]),
    "frames_1e12.bvh": (REFUSED, ["header says 1000000000000 frames but the data has only 12", _TRUNC]),
    "frames_1e400.bvh": (REFUSED, ["line 128", "Frames must be a whole number"]),
    "frames_negative.bvh": (REFUSED, ["line 128", "Frames must be a whole number, got -12"]),
    "frames_not_whole.bvh": (REFUSED, ["line 128", "Frames must be a whole number, got 12.5"]),
    "frames_nan.bvh": (REFUSED, ["line 128", "Frames must be a whole number, got nan"]),
    "frames_not_a_number.bvh": (REFUSED, ["line 128", "'twelve' is not a number"]),
    "zero_frames.bvh": (REFUSED, ["line 128", "Frames: 0 and no data", "no motion"]),
    "frame_time_missing.bvh": (REFUSED, ["line 129", "expected 'Frames:' or 'Frame Time:'"]),
    # values per line
    "line_too_many_values.bvh": (REFUSED, ["line 134", "frame 4 has 67 values", "declares 66 channels"]),
    "line_too_few_values.bvh": (REFUSED, ["line 134", "frame 4 has 65 values", "declares 66 channels"]),
    "lines_compensating.bvh": (REFUSED, ["line 133", "frame 3 has 67 values"]),
    "two_frames_on_one_line.bvh": (REFUSED, ["line 132", "frame 2 has 132 values"]),
    "frame_split_over_two_lines.bvh": (REFUSED, ["line 135", "frame 5 has 30 values"]),
    "trailing_garbage_after_data.bvh": (REFUSED, ["line 142", "'thank' is not a number"]),
    "random_bytes_after_header.bvh": (REFUSED, ["line 130", "is not a number"]),
    "null_bytes_in_motion.bvh": (REFUSED, ["line 137", "is not a number"]),
    "comma_decimals.bvh": (REFUSED, ["line 132", "'0,1332' is not a number"]),
    # non-finite and absurd numbers
    "nan_in_motion.bvh": (REFUSED, ["line 133", "'nan' is not a finite number"]),
    "inf_in_motion.bvh": (REFUSED, ["line 133", "'inf' is not a finite number"]),
    "minus_inf_in_motion.bvh": (REFUSED, ["line 133", "'-Infinity' is not a finite number"]),
    "msvc_ind_in_motion.bvh": (REFUSED, ["line 133", "'-1.#IND' is not a number"]),
    "overflow_1e999_in_motion.bvh": (REFUSED, ["line 133", "'1e999' is not a finite number"]),
    "huge_rotation_1e308.bvh": (REFUSED, ["line 133", "'1e308' is out of range"]),
    "huge_position_1e308.bvh": (REFUSED, ["line 133", "'1e308' is out of range"]),
    "offset_1e308.bvh": (REFUSED, ["line 84", "OFFSET -1e+308 is out of range"]),
    "offset_nan.bvh": (REFUSED, ["line 84", "OFFSET: 'nan' is not a finite number"]),
    "offset_inf.bvh": (REFUSED, ["line 84", "OFFSET: '-inf' is not a finite number"]),
    "end_site_1e308.bvh": (REFUSED, ["line 24", "OFFSET 1e+308 is out of range"]),
    "large_but_plausible_offsets.bvh": (READ, []),
    # Frame Time
    "frame_time_zero.bvh": (REFUSED, ["line 129", _FT, "got 0"]),
    "frame_time_negative.bvh": (REFUSED, ["line 129", _FT, "got -0.0333333"]),
    "frame_time_nan.bvh": (REFUSED, ["line 129", _FT, "got nan"]),
    "frame_time_inf.bvh": (REFUSED, ["line 129", _FT, "got inf"]),
    "frame_time_1e9.bvh": (REFUSED, ["line 129", _FT, "got 1e+09"]),
    "frame_time_1e-9.bvh": (REFUSED, ["line 129", _FT, "got 1e-09"]),
    "frame_time_not_a_number.bvh": (REFUSED, ["line 129", "'fast' is not a number"]),
    # CHANNELS
    "unknown_channel.bvh": (REFUSED, ["line 35", "unknown channel 'Wrotation'", "known: Xposition"]),
    "channel_names_lowercase.bvh": (READ, []),
    "channel_listed_twice.bvh": (REFUSED, ["line 35", "a channel is listed twice"]),
    "channels_count_mismatch.bvh": (REFUSED, ["line 35", "CHANNELS says 4 but lists 3"]),
    "channels_count_huge.bvh": (REFUSED, ["line 35", "CHANNELS count must be 0 to 6, got 1000000000"]),
    "channels_count_negative.bvh": (REFUSED, ["line 35", "CHANNELS count must be 0 to 6, got -3"]),
    "channels_count_not_a_number.bvh": (REFUSED, ["line 35", "'three' is not a whole number"]),
    "channels_count_zero.bvh": (READ, []),
    "no_channels_at_all_1e9_frames.bvh": (REFUSED, ["no joint has CHANNELS"]),
    # hierarchy structure
    "joint_without_block.bvh": (REFUSED, ["line 44", "'LeftFinger' has no '{' block"]),
    "brace_closes_nothing.bvh": (REFUSED, ["line 127", "'}' closes nothing"]),
    "braces_unbalanced.bvh": (REFUSED, ["line 126", "unbalanced braces"]),
    "second_root.bvh": (REFUSED, ["line 127", "a second ROOT"]),
    "joint_inside_end_site.bvh": (REFUSED, ["line 25", "JOINT inside an End Site"]),
    "unexpected_keyword.bvh": (REFUSED, ["line 22", "unexpected 'COLOUR'"]),
    "duplicate_joint_names.bvh": (READ, []),
    "all_joints_same_name.bvh": (READ, []),
    "no_key_joints.bvh": (READ, []),
    "very_long_joint_name.bvh": (READ, []),
    # encodings and line ends
    "names_shift_jis.bvh": (READ, []),
    "names_utf8_bom.bvh": (READ, []),
    "names_utf16.bvh": (READ, []),
    "names_latin1.bvh": (REPAIRED, ["neither UTF-8 nor Shift-JIS", "read as Windows-1252"]),
    "names_invalid_bytes.bvh": (REPAIRED, ["neither UTF-8 nor Shift-JIS", "read as Latin-1"]),
    "line_ends_crlf.bvh": (READ, []),
    "line_ends_cr_only.bvh": (READ, []),
}
# Files read_bvh reads but retargeting cannot use (and why).
CANON_REFUSED = {
    "all_joints_same_name.bvh": "key joints not found",
    "no_key_joints.bvh": "key joints not found",
}
_JA = list(mc._JA.values())


def _extra_checks(name: str, data: BvhData) -> None:
    """What a file that is read must give, beyond being valid."""
    names = data.motion.skeleton.names
    if name in ("names_shift_jis.bvh", "names_utf8_bom.bvh", "names_utf16.bvh"):
        assert list(names) == _JA
    elif name == "names_latin1.bvh":
        assert "Queue_de_cheval_\u00ff\u00e9" in names
    elif name == "names_invalid_bytes.bvh":
        assert "Hair_\u00ff\u0081\u008d\u0090" in names  # every byte kept, one character each
    elif name == "channel_names_lowercase.bvh":
        assert data.channels[names.index("LeftArm")] == ("Zrotation", "Xrotation", "Yrotation")
        clean = read_bvh(CORPUS / "line_ends_crlf.bvh")
        np.testing.assert_array_equal(data.motion.local_rot, clean.motion.local_rot)
    elif name == "channels_count_zero.bvh":
        assert data.channels[names.index("Spine")] == ()
        np.testing.assert_array_equal(data.motion.local_rot[:, names.index("Spine")], [[0, 0, 0, 1]] * 12)
    elif name in ("line_ends_crlf.bvh", "line_ends_cr_only.bvh"):
        assert data.motion.n_frames == 12 and data.motion.fps == pytest.approx(30.0, rel=1e-5)
        expect = np.array([mc.frame_values(f)[:3] for f in range(12)])
        np.testing.assert_allclose(data.motion.root_pos, expect, atol=1e-4)
    elif name == "duplicate_joint_names.bvh":
        assert names.count("LeftHand") == 2 and names.count("Finger") == 2
    elif name == "all_joints_same_name.bvh":
        assert set(names) == {"Bone"} and len(names) == 21
    elif name == "very_long_joint_name.bvh":
        assert "Ponytail" * 4000 in names
    elif name.startswith("frames_") and name.endswith("_with_data.bvh") or name == "frames_fewer_than_data.bvh":
        assert data.motion.n_frames == 12


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------
@contextmanager
def no_hang(seconds: float = 60.0):
    """Fail (instead of hanging the suite) if the block has used ``seconds`` of this
    process's CPU time without answering, or ten times that (at least ten minutes)
    of wall-clock time (a hang that sleeps).

    A guard against hangs, far above any expected time; not a timing assertion.
    CPU time, because a busy machine (a suite taking 14 minutes instead of 8)
    slows the wall clock of a block that is not hanging at all.
    """
    wall = max(600.0, 10.0 * seconds)

    def boom(signum, _frame):
        what = f"{seconds:g} s of CPU time" if signum == signal.SIGPROF else f"{wall:g} s"
        raise TimeoutError(f"no answer after {what}: a hang")

    old = {sig: signal.signal(sig, boom) for sig in (signal.SIGPROF, signal.SIGALRM)}
    signal.setitimer(signal.ITIMER_PROF, seconds)
    signal.setitimer(signal.ITIMER_REAL, wall)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.setitimer(signal.ITIMER_REAL, 0)
        for sig, handler in old.items():
            signal.signal(sig, handler)


def assert_clear(err: InputError, path) -> None:
    """A message for a user: one line, names the file, says something."""
    msg = str(err)
    assert err.path == str(path)
    assert msg.startswith(f"{path}: ") and len(err.problem) > 8
    assert "\n" not in msg and "\r" not in msg
    assert len(msg) < len(str(path)) + 2500  # the longest lists 40 joint names of at most 40 characters
    assert "Traceback" not in msg and "Error:" not in err.problem.split("(")[0]


def assert_valid_read(data: BvhData) -> None:
    m = data.motion
    F, J = m.n_frames, m.skeleton.n_joints
    assert F >= 1 and J >= 1 and np.isfinite(m.fps) and m.fps > 0
    assert m.root_pos.shape == (F, 3) and m.local_rot.shape == (F, J, 4)
    assert len(data.channels) == J
    for a in (m.root_pos, m.local_rot, m.skeleton.offsets):
        assert np.all(np.isfinite(a))
    np.testing.assert_allclose(np.linalg.norm(m.local_rot, axis=-1), 1.0, atol=1e-9)
    if data.local_pos is not None:
        assert data.local_pos.shape == (F, J, 3) and np.all(np.isfinite(data.local_pos))
    assert np.all(np.isfinite(data.world_positions()))
    assert all(w.startswith(f"{data.path}: ") and "\n" not in w for w in data.warnings)


def assert_valid_canonical(motion) -> None:
    F = motion.n_frames
    assert motion.skeleton is CANONICAL and F >= 1 and np.isfinite(motion.fps)
    assert motion.root_pos.shape == (F, 3) and motion.local_rot.shape == (F, CANONICAL.n_joints, 4)
    assert np.all(np.isfinite(motion.root_pos)) and np.all(np.isfinite(motion.local_rot))
    np.testing.assert_allclose(np.linalg.norm(motion.local_rot, axis=-1), 1.0, atol=1e-6)


def answer(path):
    """read_bvh's answer: ("ok", BvhData) or ("refused", InputError); anything else raises."""
    try:
        return "ok", read_bvh(path)
    except InputError as err:
        assert_clear(err, path)
        return "refused", err


def peak_mb(fn) -> float:
    tracemalloc.start()
    try:
        fn()
    finally:
        peak = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
    return peak


# ---------------------------------------------------------------------------
# the corpus
# ---------------------------------------------------------------------------
def test_corpus_is_what_the_generator_writes():
    on_disk = {p.name: p.read_bytes() for p in CORPUS.glob("*.bvh")}
    assert sorted(on_disk) == sorted(mc.CASES), "run python tests/data/bad/bvh/make_corpus.py"
    for name, data in mc.CASES.items():
        assert on_disk[name] == data, f"{name} differs from what make_corpus.py writes"
        assert len(data) < 50_000, f"{name} is {len(data)} bytes; big cases belong in make_corpus.BIG"


def test_every_corpus_file_has_an_expected_answer():
    assert sorted(EXPECT) == sorted(mc.CASES)
    assert set(CANON_REFUSED) <= {n for n, (kind, _) in EXPECT.items() if kind != REFUSED}


@pytest.mark.parametrize("name", sorted(EXPECT))
def test_corpus_file(name):
    """read_bvh: the refusal names the file, the line and the problem; a repair says what it did."""
    kind, words = EXPECT[name]
    path = CORPUS / name
    with no_hang():
        got, value = answer(path)
    if kind == REFUSED:
        assert got == "refused", f"{name} was read"
        for w in words:
            assert w in value.problem, f"{w!r} not in {value.problem!r}"
        return
    assert got == "ok", f"{name} was refused: {value}"
    assert_valid_read(value)
    if kind == READ:
        assert value.warnings == []
    else:
        assert len(value.warnings) == 1
        for w in words:
            assert w in value.warnings[0]
    _extra_checks(name, value)


@pytest.mark.parametrize("name", sorted(EXPECT))
def test_load_canonical_gives_the_same_answer(name):
    """The import front end refuses with read_bvh's message, or retargets to finite canonical
    arrays and passes the reader's warnings on."""
    kind, _ = EXPECT[name]
    path = CORPUS / name
    with no_hang():
        got, value = answer(path)
        motion, err = canonical_agrees(path, got, value)
        if err is not None:
            if got != "refused":
                assert name in CANON_REFUSED and CANON_REFUSED[name] in err.problem
            with pytest.raises(InputError) as again:
                load_canonical(path)
            assert str(again.value) == str(err)
            return
    assert name not in CANON_REFUSED, f"{name} was retargeted"
    assert np.array_equal(load_canonical(path).local_rot, motion.local_rot)


def canonical_agrees(path: Path, got: str, value):
    """``(motion, None)`` or ``(None, err)`` from load_canonical_with_info, checked against
    read_bvh's answer ``(got, value)``: a refusal is clear and in the reader's words when the
    reader refused too (never the last-resort net); a motion only when the reader read the
    file, finite and canonical, with the reader's warnings passed on."""
    try:
        motion, info = load_canonical_with_info(path)
    except InputError as err:
        assert_clear(err, path)
        assert err.__cause__ is None, f"the last-resort net caught {err.__cause__!r}"
        if got == "refused":
            assert str(err) == str(value)
        return None, err
    assert got == "ok"
    assert_valid_canonical(motion)
    assert info.warnings == value.warnings
    return motion, None


def _long_take(path, frames_line=None) -> Path:
    write_bvh(path, periodic_motion(110.0, seconds=8.0, fps=30.0), scale=100.0)
    if frames_line:
        text = path.read_text()
        path.write_text(text.replace("Frames: 240", frames_line, 1))
    return path


def test_import_paths_refuses_each_bad_file_with_the_same_message_and_imports_the_rest(tmp_path):
    folder = tmp_path / "takes"
    folder.mkdir()
    for name in EXPECT:
        shutil.copy(CORPUS / name, folder / name)
    (folder / "not_a_file.bvh").mkdir()  # a folder named like a take is not a take
    good = _long_take(folder / "zz_good_take.bvh")
    before = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
    with no_hang(120), Library.open(tmp_path / "lib.sqlite") as lib:
        report = lib.import_paths([folder])
        assert report.imported == [os.path.abspath(good)]
        assert [t.path for t in lib.takes] == [os.path.abspath(good)]
    refused = dict(report.refused)
    assert sorted(refused) == sorted(os.path.abspath(folder / n) for n in EXPECT)
    for name in EXPECT:
        path = folder / name
        reason = refused[os.path.abspath(path)]
        try:
            load_canonical(path)
        except InputError as err:
            assert reason == err.problem  # the same words the reader gave
        else:  # read and retargeted, but 12 frames are too few for one 4-beat segment
            assert "too short for one 4-beat segment" in reason
        assert "Error" not in reason.split("(")[0]
    assert {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()} == before  # nothing touched


def test_import_report_carries_the_readers_repairs(tmp_path):
    take = _long_take(tmp_path / "more_frames.bvh", frames_line="Frames: 200")
    with Library.open(tmp_path / "lib.sqlite") as lib:
        report = lib.import_paths([take])
    assert report.imported == [os.path.abspath(take)]
    assert any("header says 200 frames but the file has 240" in w for w in report.warnings)


def test_repaired_long_take_imports_and_load_canonical_reports_the_repair(tmp_path):
    take = _long_take(tmp_path / "more_frames.bvh", frames_line="Frames: 200")
    motion, info = load_canonical_with_info(take)
    assert motion.n_frames == 240
    assert info.warnings == [f"{take}: header says 200 frames but the file has 240; all 240 were read"]
    with Library.open(tmp_path / "lib.sqlite") as lib:
        report = lib.import_paths([take])
        assert report.imported == [os.path.abspath(take)] and lib.takes[0].n_frames == 240


# ---------------------------------------------------------------------------
# things that are not files, and sizes
# ---------------------------------------------------------------------------
def _special(kind, tmp_path) -> Path:
    if kind == "folder":
        p = tmp_path / "folder.bvh"
        p.mkdir()
    elif kind == "fifo":
        p = tmp_path / "pipe.bvh"
        os.mkfifo(p)  # opening it for reading would block forever
    elif kind == "device":
        p = Path("/dev/zero")  # reading it would never end
    elif kind == "sparse_2gb":
        p = tmp_path / "huge.bvh"
        with open(p, "wb") as f:
            f.write(b"HIERARCHY\n")
            f.truncate(2 << 30)  # sparse: no disk used, but 2 GiB to read
    elif kind == "missing":
        p = tmp_path / "gone.bvh"
    elif kind == "dangling_link":
        p = tmp_path / "link.bvh"
        p.symlink_to(tmp_path / "nowhere.bvh")
    return p


@pytest.mark.parametrize("kind,words", [
    pytest.param("folder", "is a folder, not a BVH file", id="folder"),
    pytest.param("fifo", "not a regular file", id="fifo"),
    pytest.param("device", "not a regular file", id="device"),
    pytest.param("sparse_2gb", "too large (2,048 MB", id="sparse_2gb"),
    pytest.param("missing", "cannot read: No such file", id="missing"),
    pytest.param("dangling_link", "cannot read: No such file", id="dangling_link"),
])
def test_not_a_readable_bvh_file(tmp_path, kind, words):
    if kind == "fifo" and not hasattr(os, "mkfifo") or kind == "device" and not Path("/dev/zero").exists():
        pytest.skip("no FIFOs or /dev/zero on this system")
    path = _special(kind, tmp_path)
    with no_hang(30):
        peak = peak_mb(lambda: pytest.raises(InputError, read_bvh, path))
        with pytest.raises(InputError) as e:
            read_bvh(path)
        with pytest.raises(InputError) as e2:
            load_canonical(path)
    assert_clear(e.value, path)
    assert words in e.value.problem and str(e2.value) == str(e.value)
    assert peak < 20  # MB: nothing was read


@pytest.mark.parametrize("name", ["frames_1e9.bvh", "frames_1e12.bvh", "no_channels_at_all_1e9_frames.bvh"])
def test_absurd_frame_count_allocates_nothing(name):
    """A header claiming 10^9 (or 10^12) frames costs what the file's bytes cost."""
    path = CORPUS / name
    with no_hang(30):
        peak = peak_mb(lambda: pytest.raises(InputError, read_bvh, path))
        peak_canon = peak_mb(lambda: pytest.raises(InputError, load_canonical, path))
    assert peak < 20 and peak_canon < 20  # MB; 10^9 rows of 66 float64 would be 528 GB


@pytest.fixture(scope="module")
def big_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("big")


def _big(big_dir, name) -> Path:
    p = big_dir / name
    if not p.exists():
        p.write_bytes(mc.BIG[name]())
    return p


@pytest.mark.parametrize("name,kind,words,max_mb", [
    pytest.param("amplification.bvh", REFUSED, "too large: 10,000 frames × 10,000 joints", 30, id="amplification"),
    pytest.param("too_many_joints.bvh", REFUSED, "line 400002: more than 200,000 joints", 80, id="too_many_joints"),
    pytest.param("long_motion_line.bvh", REFUSED, "line 133: frame 3 has 300000 values", 60, id="long_motion_line"),
    pytest.param("long_garbage_line.bvh", REFUSED, "line 133: 'xxxxxxxx", 60, id="long_garbage_line"),
    pytest.param("long_joint_name.bvh", READ, "", 60, id="long_joint_name"),
])
def test_big_inputs_answer_within_bounded_memory(big_dir, name, kind, words, max_mb):
    """Megabyte lines and a 140 kB file whose arrays would take gigabytes: memory stays
    within a small multiple of the file's size, and the answer is the right one."""
    path = _big(big_dir, name)
    result = {}

    def run():
        result["answer"] = answer(path)

    with no_hang(60):
        peak = peak_mb(run)
    got, value = result["answer"]
    assert got == kind.replace(READ, "ok")
    if kind == REFUSED:
        assert words in value.problem
        assert len(str(value)) < len(str(path)) + 200  # a megabyte token is not echoed back
    else:
        assert_valid_read(value)
        assert any(len(n) == 5_000_000 for n in value.motion.skeleton.names)
        with pytest.raises(InputError) as e:  # the name is kept but never floods a message
            load_canonical(_renamed(big_dir, path))
        assert len(str(e.value)) < 2000
    assert peak < max_mb


def _renamed(big_dir, path) -> Path:
    """The long-name file with its key joints renamed, so retargeting must list the names."""
    out = big_dir / "long_name_no_keys.bvh"
    out.write_bytes(path.read_bytes().replace(b"JOINT Left", b"JOINT Port").replace(b"JOINT Right", b"JOINT Star"))
    return out


@pytest.mark.parametrize("name", ["deep_chain_5000.bvh", "deep_wrist_chain_5000.bvh", "deep_spine_5000.bvh",
                                  "deep_wrist_chain_100000.bvh"])
def test_deep_hierarchy_parses_moves_writes_and_retargets_without_recursion(big_dir, tmp_path, name):
    """5,000 and 100,000 levels: no RecursionError in parse, FK, retarget or write.

    (100,000 levels only as the humanoid with a 100,000-joint chain under its
    hand, which goes through all four; FK there is a loop over joints, slow but
    flat, so the bare 100,000 chain would only add time.)
    """
    path = _big(big_dir, name)
    depth = int(name.rsplit("_", 1)[1].split(".")[0])
    limit = sys.getrecursionlimit()
    with no_hang(180):
        data = read_bvh(path)
        J = data.motion.skeleton.n_joints
        assert J >= depth
        pos = data.world_positions()
        assert np.all(np.isfinite(pos))
        out = tmp_path / "out.bvh"
        write_bvh(out, data)
        assert out.stat().st_size < 40 * path.stat().st_size  # indentation does not grow with depth
        if depth <= 5000:
            back = read_bvh(out)
            assert back.motion.skeleton.n_joints == J
            np.testing.assert_array_equal(back.motion.skeleton.parents, data.motion.skeleton.parents)
        else:  # the same structure, checked on the text (reading 6 MB back adds seconds, not coverage)
            lines = out.read_text().split("\n")
            assert sum(line.lstrip().startswith("JOINT ") for line in lines) == J - 1
            assert max(len(line) - len(line.lstrip("\t")) for line in lines) <= 34
        if name.startswith("deep_chain"):
            # every joint one unit above its parent, the chain rotated at the root
            assert np.allclose(np.linalg.norm(pos[:, -1] - pos[:, 0], axis=-1), depth - 1)
            with pytest.raises(InputError, match="key joints not found"):
                load_canonical(path)
        else:
            motion = load_canonical(path)
            assert_valid_canonical(motion)
            if name.startswith("deep_wrist"):  # beads of zero length change nothing
                one = tmp_path / "one_bead.bvh"
                one.write_bytes(mc.deep_wrist_chain(1))
                np.testing.assert_allclose(motion.local_rot, load_canonical(one).local_rot, atol=1e-9)
    assert sys.getrecursionlimit() == limit


# ---------------------------------------------------------------------------
# fuzzing: mutations of a small valid take
# ---------------------------------------------------------------------------
# A non-canonical naming, so retargeting runs its general path (not the "already canonical" shortcut).
_FUZZ_BASE = mc.base(n_frames=4, header=mc.hierarchy(names={n: "mixamorig:" + n for n, _, _ in mc.SKELETON}))
_FUZZ_BYTES = _FUZZ_BASE.encode()
_FUZZ_LINES = _FUZZ_BASE.split("\n")
_HEADER_LINES = len(mc.hierarchy())
_NASTY = ["{", "}", "{ }", "JOINT", "JOINT x", "JOINT x {", "ROOT r", "End Site", "End Site {", "OFFSET",
          "OFFSET 1 2", "OFFSET 1e308 0 0", "OFFSET nan 0 0", "CHANNELS", "CHANNELS 3 Xrotation", "CHANNELS 9",
          "CHANNELS 1 Xposition", "CHANNELS 0", "MOTION", "HIERARCHY", "Frames: 1e9", "Frames: 0", "Frames: -1",
          "Frame Time: 0", "Frame Time: -1", "Frame Time: nan", "nan", "inf", "-inf", "-", "1e308", "-1e308",
          "1e-320", "0x10", "1_0", "1.#IND", "\x00", "\x1c", "\x85", "\u2028", "\r", "\t", "\ufeff", "😀", "左腕",
          "Ā", "9" * 400, "1 " * 200]
_fuzz_settings = settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def fuzz_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


def _check_everything(folder: Path, blob: bytes) -> None:
    """read_bvh and load_canonical return valid results or InputError; writing what was
    read reads back the same skeleton. Nothing else escapes, nothing hangs."""
    path = folder / "fuzzed.bvh"
    path.write_bytes(blob)
    with no_hang(30):
        got, value = answer(path)
        if got == "refused":  # the slow path always finds what the fast one refused
            assert "cannot be read as numbers" not in value.problem
        if got == "ok":
            assert_valid_read(value)
            out = folder / "rewritten.bvh"
            write_bvh(out, value)
            back = read_bvh(out)
            assert back.motion.skeleton.n_joints == value.motion.skeleton.n_joints
            assert back.motion.n_frames == value.motion.n_frames
        canonical_agrees(path, got, value)


def test_fuzz_base_take_is_valid(fuzz_dir):
    got, data = answer(_write(fuzz_dir, _FUZZ_BYTES))
    assert got == "ok" and data.warnings == []
    assert_valid_canonical(load_canonical(fuzz_dir / "base.bvh"))


def _write(folder, blob) -> Path:
    p = folder / "base.bvh"
    p.write_bytes(blob)
    return p


_byte_edit = st.one_of(
    st.tuples(st.just("flip"), st.integers(0, len(_FUZZ_BYTES) - 1), st.integers(0, 255)),
    st.tuples(st.just("cut"), st.integers(0, len(_FUZZ_BYTES)), st.just(0)),
    st.tuples(st.just("drop"), st.integers(0, len(_FUZZ_BYTES) - 1), st.integers(1, 64)),
    st.tuples(st.just("insert"), st.integers(0, len(_FUZZ_BYTES)), st.binary(min_size=1, max_size=16)),
)


@_fuzz_settings
@given(edits=st.lists(_byte_edit, min_size=1, max_size=4))
def test_fuzz_bytes(fuzz_dir, edits):
    """Byte flips, truncation at any point, deleted and inserted bytes."""
    blob = bytearray(_FUZZ_BYTES)
    for kind, at, arg in edits:
        at = min(at, len(blob))
        if kind == "flip" and at < len(blob):
            blob[at] = arg
        elif kind == "cut":
            del blob[at:]
        elif kind == "drop":
            del blob[at:at + arg]
        elif kind == "insert":
            blob[at:at] = arg
    _check_everything(fuzz_dir, bytes(blob))


_line_edit = st.tuples(st.sampled_from(["delete", "duplicate", "swap", "insert"]),
                       st.integers(0, len(_FUZZ_LINES) - 1), st.integers(0, len(_FUZZ_LINES) - 1),
                       st.one_of(st.sampled_from(_NASTY), st.text(max_size=30)))


@_fuzz_settings
@given(edits=st.lists(_line_edit, min_size=1, max_size=4), newline=st.sampled_from(["\n", "\r\n", "\r"]))
def test_fuzz_lines_and_tokens(fuzz_dir, edits, newline):
    """Lines deleted, duplicated, swapped; nasty tokens and random text inserted as lines or into them."""
    lines = list(_FUZZ_LINES)
    for kind, i, j, token in edits:
        i, j = i % max(len(lines), 1), j % max(len(lines), 1)
        if not lines:
            break
        if kind == "delete":
            del lines[i]
        elif kind == "duplicate":
            lines.insert(i, lines[i])
        elif kind == "swap":
            lines[i], lines[j] = lines[j], lines[i]
        elif j % 2:
            lines.insert(i, token)
        else:
            words = lines[i].split(" ")
            words.insert(j % (len(words) + 1), token)
            lines[i] = " ".join(words)
    _check_everything(fuzz_dir, newline.join(lines).encode("utf-8", "surrogatepass"))


@_fuzz_settings
@given(renames=st.dictionaries(st.sampled_from([n for n, _, _ in mc.SKELETON]),
                               st.text(min_size=1, max_size=20), min_size=1, max_size=6),
       encoding=st.sampled_from(["utf-8", "cp932", "latin-1", "utf-16"]))
def test_fuzz_joint_names(fuzz_dir, renames, encoding):
    """Random unicode in joint names, written in several encodings (unencodable characters replaced)."""
    text = mc.base(n_frames=4, header=mc.hierarchy(names=renames))
    _check_everything(fuzz_dir, text.encode(encoding, "replace") if encoding != "utf-16"
                      else text.encode("utf-16", "surrogatepass"))


_number = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                    st.floats(-1e12, 1e12).map(lambda v: f"{v:.3f}"),
                    st.integers(-10**20, 10**20).map(str),
                    st.sampled_from(["nan", "-nan", "inf", "1e999", "1e-999", "+1", "-0", ".5", "5.", "1e", "--1",
                                     "0x1p3", "1,5", "", " ", "1 2"]))


@_fuzz_settings
@given(changes=st.lists(st.tuples(st.integers(0, 3), st.integers(0, mc.N_CH - 1), _number), min_size=1, max_size=8),
       frames=st.sampled_from(["4", "3", "5", "0", "1e9", "4.0"]),
       frame_time=st.sampled_from(["0.0333333", "0.008333", "1", "0", "1e-5", "nan"]))
def test_fuzz_motion_numbers(fuzz_dir, changes, frames, frame_time):
    """Random numbers (and near-numbers) in the motion block and its two header lines.
    Where the file is read, every value is exactly the one written."""
    rows = [r.split(" ") for r in mc.motion_lines(4)]
    for f, c, tok in changes:
        rows[f][c] = tok
    text = mc.base(n_frames=4, header=mc.hierarchy(names={n: "mixamorig:" + n for n, _, _ in mc.SKELETON}),
                   frames_line=f"Frames: {frames}", time_line=f"Frame Time: {frame_time}",
                   rows=[" ".join(r) for r in rows])
    _check_everything(fuzz_dir, text.encode())
    got, value = answer(fuzz_dir / "fuzzed.bvh")
    if got == "ok":
        root = np.array([[float(t) for t in " ".join(r).split()[:3]] for r in rows])
        np.testing.assert_array_equal(value.motion.root_pos, root)


@_fuzz_settings
@given(blank=st.lists(st.sampled_from(["", " ", "\t", "  \t "]), min_size=0, max_size=3),
       where=st.lists(st.integers(0, 4), max_size=3),
       sep=st.sampled_from([" ", "\t", "  ", " \t "]), trailing=st.sampled_from(["", " ", "\t", "\r"]),
       newline=st.sampled_from(["\n", "\r\n"]), final=st.booleans())
def test_fuzz_layout_reads_the_same_values(fuzz_dir, blank, where, sep, trailing, newline, final):
    """Blank lines, tabs, trailing blanks and CRLF anywhere in the motion block: the fast
    path and the slow path read exactly the values of the clean file."""
    rows = [sep.join(r.split(" ")) + trailing for r in mc.motion_lines(4)]
    for b, w in zip(blank, where):
        rows.insert(w, b)
    text = newline.join(mc.hierarchy() + ["MOTION", "Frames: 4", "Frame Time: 0.0333333"] + rows)
    if final:
        text += newline
    path = fuzz_dir / "layout.bvh"
    path.write_text(text, newline="")
    data = read_bvh(path)
    clean = read_bvh(_write(fuzz_dir, mc.base(n_frames=4).encode()))
    np.testing.assert_array_equal(data.motion.root_pos, clean.motion.root_pos)
    np.testing.assert_array_equal(data.motion.local_rot, clean.motion.local_rot)
    assert data.warnings == []
