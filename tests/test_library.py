"""The SQLite motion library (engine.library.store) and ``furitsuke library`` (engine.cli.library)."""
from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from engine.formats.bvh import write_bvh
from engine.errors import InputError
from engine.library.store import Library
from engine.motion.skeleton import mirror

from test_motion_beats import periodic_motion

REPO = Path(__file__).resolve().parents[1]
TESTS = Path(__file__).resolve().parent


def _write_take(path, bpm, seconds=8.0, seed=0, fps=60.0):
    write_bvh(path, periodic_motion(bpm, seconds=seconds, seed=seed, fps=fps), scale=100.0)
    return Path(path)


@pytest.fixture
def lib(tmp_path):
    with Library.open(tmp_path / "lib.sqlite") as lib:
        lib.add_take(periodic_motion(100.0, seconds=10.0, seed=1), "a.bvh")
        lib.add_take(periodic_motion(130.0, seconds=8.0, seed=2), "b.bvh")
        yield lib


def test_add_take_segments_and_relations(lib):
    takes = lib.takes
    assert [t.path for t in takes] == ["a.bvh", "b.bvh"]
    assert takes[0].bpm == pytest.approx(100.0, rel=0.02)
    f = lib.features
    N = len(lib)
    assert N == sum(t.n_segments for t in takes) and N == len(lib.ids) == len(f)
    assert f.eig_vecs.shape == (N, 6, 48) and f.eig_vecs.dtype == np.float32
    assert f.first_dir.shape == f.last_vel.shape == (N, 16, 3)
    assert np.all(np.isfinite(f.eig_vecs)) and np.all(np.isfinite(f.last_vel))
    assert f.mirrored.sum() == N // 2
    # Twins point at each other, share take and index, and have equal intensity.
    np.testing.assert_array_equal(f.mirror_row[f.mirror_row], np.arange(N))
    np.testing.assert_array_equal(f.take[f.mirror_row], f.take)
    np.testing.assert_array_equal(f.index[f.mirror_row], f.index)
    assert np.all(f.mirrored[f.mirror_row] != f.mirrored)
    np.testing.assert_allclose(f.intensity[f.mirror_row], f.intensity, rtol=1e-9)
    # Natural successors: next index of the same take with the same mirroring, tiling frames.
    segs = lib.segments
    for r, s in enumerate(segs):
        n = f.next_row[r]
        if n >= 0:
            t = segs[n]
            assert (t.take_id, t.index, t.mirrored) == (s.take_id, s.index + 1, s.mirrored)
            assert t.start_frame == s.end_frame and s.next_id == t.id
        else:
            assert s.next_id is None
            assert s.index == max(x.index for x in segs if x.take_id == s.take_id)
        assert lib.row(s.id) == r and lib.segment(s.id) is s
        assert s.beat_frames.shape == (5,) and s.beat_frames[0] == s.start_frame and s.beat_frames[-1] == s.end_frame
    assert 0.0 <= f.intensity_norm.min() and f.intensity_norm.max() == 1.0
    with pytest.raises(KeyError):
        lib.row(10**9)


def test_segment_motion(lib):
    seg = next(s for s in lib.segments if not s.mirrored and s.index == 1)
    m, beats = lib.segment_motion(seg.id)
    assert m.n_frames == seg.end_frame - seg.start_frame
    assert beats.shape == (5,) and beats[0] == 0.0 and beats[4] == pytest.approx(m.duration)
    assert np.all(np.diff(beats) > 0)
    take = lib.take_motion(seg.take_id)
    np.testing.assert_allclose(m.local_rot, take.local_rot[seg.start_frame:seg.end_frame])
    twin, _ = lib.segment_motion(seg.mirror_of)
    back = mirror(twin)
    np.testing.assert_allclose(back.local_rot, m.local_rot, atol=1e-12)
    np.testing.assert_allclose(back.root_pos, m.root_pos, atol=1e-12)


def test_reopen_keeps_ids_features_and_revision(tmp_path):
    path = tmp_path / "lib.sqlite"
    with Library.open(path) as lib:
        lib.add_take(periodic_motion(120.0, seconds=8.0), "x.bvh")
        ids, rev = lib.ids.copy(), lib.revision
        f = lib.features
        segs = [(s.id, s.take_id, s.index, s.start_frame, s.end_frame, s.mirrored) for s in lib.segments]
    with Library.open(path) as again:
        np.testing.assert_array_equal(again.ids, ids)
        assert again.revision == rev
        g = again.features
        for name in ("eig_vecs", "eig_vals", "first_dir", "last_dir", "first_vel", "last_vel", "intensity",
                     "intensity_norm", "next_row", "mirror_row", "take", "index", "mirrored"):
            np.testing.assert_array_equal(getattr(g, name), getattr(f, name), err_msg=name)
        assert [(s.id, s.take_id, s.index, s.start_frame, s.end_frame, s.mirrored) for s in again.segments] == segs
        again.add_take(periodic_motion(90.0, seconds=8.0), "y.bvh")
        assert again.revision != rev
        # Old ids survive adding a take.
        assert set(ids) <= set(again.ids.tolist())


def test_no_mirror_switch(tmp_path):
    with Library.open(tmp_path / "l.sqlite") as lib:
        info = lib.add_take(periodic_motion(120.0, seconds=8.0), "x.bvh", mirror=False)
        f = lib.features
        assert not f.mirrored.any() and np.all(f.mirror_row == -1)
        assert info.n_segments == len(lib)


def test_store_and_load_array(lib):
    a = np.arange(12, dtype=np.int32).reshape(3, 4)
    lib.store_array("successors", lib.revision, a)
    b = lib.load_array("successors", lib.revision)
    np.testing.assert_array_equal(a, b)
    assert b.dtype == np.int32
    assert lib.load_array("successors", "other") is None
    lib.store_array("successors", lib.revision, a * 2)  # replace
    np.testing.assert_array_equal(lib.load_array("successors", lib.revision), a * 2)


def test_failed_write_rolls_back(tmp_path, monkeypatch):
    with Library.open(tmp_path / "l.sqlite") as lib:
        lib.add_take(periodic_motion(120.0, seconds=8.0), "x.bvh")
        n, rev = len(lib), lib.revision

        def boom(self):
            raise RuntimeError("disk on fire")

        monkeypatch.setattr(Library, "_bump_revision", boom)  # fails after the rows went in
        with pytest.raises(RuntimeError):
            lib.add_take(periodic_motion(100.0, seconds=8.0), "y.bvh")
        monkeypatch.undo()
        assert len(lib) == n and lib.revision == rev and [t.path for t in lib.takes] == ["x.bvh"]
        db = sqlite3.connect(tmp_path / "l.sqlite")
        assert db.execute("SELECT COUNT(*) FROM takes").fetchone()[0] == 1
        db.close()


def test_newer_schema_and_foreign_files_are_refused(tmp_path):
    path = tmp_path / "l.sqlite"
    Library.open(path).close()
    db = sqlite3.connect(path)
    db.execute("UPDATE meta SET value = '99' WHERE key = 'schema_version'")
    db.commit()
    db.close()
    with pytest.raises(InputError, match="newer"):
        Library.open(path)
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"this is not a database at all" * 100)
    with pytest.raises(InputError, match="junk.sqlite"):
        Library.open(junk)
    other = tmp_path / "other.sqlite"
    db = sqlite3.connect(other)
    db.execute("CREATE TABLE t (x)")
    db.commit()
    db.close()
    with pytest.raises(InputError, match="not a Furitsuke library"):
        Library.open(other)


# ------------------------------------------------------------ import of files
def test_import_idempotent_changed_and_refused(tmp_path):
    src = tmp_path / "takes"
    (src / "sub").mkdir(parents=True)
    a = _write_take(src / "a.bvh", 110.0, seed=1)
    b = _write_take(src / "sub" / "B.BVH", 125.0, seed=2)
    bad = src / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    (src / "notes.txt").write_text("not a motion")
    with Library.open(tmp_path / "lib.sqlite") as lib:
        rep = lib.import_paths([src])
        assert sorted(Path(p).name for p in rep.imported) == ["B.BVH", "a.bvh"]
        assert [Path(p).name for p, _ in rep.refused] == ["broken.bvh"]
        assert rep.refused[0][1]  # a reason
        n, rev, ids = len(lib), lib.revision, lib.ids.copy()
        assert n > 0
        # Same files again: nothing happens.
        rep2 = lib.import_paths([src / "a.bvh", b])
        assert rep2.imported == [] and len(rep2.unchanged) == 2 and rep2.refused == []
        assert len(lib) == n and lib.revision == rev
        # A changed file replaces its take.
        old_take = next(t for t in lib.takes if t.path == str(a))
        _write_take(a, 90.0, seconds=12.0, seed=3)
        rep3 = lib.import_paths([a])
        assert rep3.imported == [str(a)]
        takes = lib.takes
        assert len(takes) == 2
        new_take = next(t for t in takes if t.path == str(a))
        assert new_take.sha256 != old_take.sha256 and new_take.id != old_take.id
        assert new_take.bpm == pytest.approx(90.0, rel=0.03)
        assert not (set(lib.features.take.tolist()) & {old_take.id})
        assert lib.revision != rev
        # The other take's segments kept their ids.
        other = next(t for t in takes if t.path == str(b)).id
        kept = [s.id for s in lib.segments if s.take_id == other]
        assert set(kept) <= set(ids.tolist())
        # The same bytes under another name are already present.
        copy = src / "copy_of_b.bvh"
        copy.write_bytes(b.read_bytes())
        rep_copy = lib.import_paths([copy])
        assert rep_copy.unchanged == [str(copy)] and rep_copy.imported == []
        # A take too short for one 4-beat segment is refused by name.
        short = _write_take(src / "short.bvh", 120.0, seconds=1.0)
        rep_short = lib.import_paths([short])
        assert rep_short.refused[0][0] == str(short) and "too short" in rep_short.refused[0][1]
        # A missing path is refused, not fatal.
        rep4 = lib.import_paths([tmp_path / "nope.bvh", a])
        assert rep4.refused[0][0].endswith("nope.bvh") and rep4.unchanged == [str(a)]


def test_file_without_key_joints_is_refused_by_name(tmp_path):
    text = textwrap.dedent("""\
        HIERARCHY
        ROOT Thing
        {
          OFFSET 0 0 0
          CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
          JOINT Other
          {
            OFFSET 0 10 0
            CHANNELS 3 Zrotation Xrotation Yrotation
            End Site
            {
              OFFSET 0 5 0
            }
          }
        }
        MOTION
        Frames: 2
        Frame Time: 0.033333
        0 0 0 0 0 0 0 0 0
        0 0 0 0 0 0 0 0 0
        """)
    odd = tmp_path / "robot.bvh"
    odd.write_text(text)
    good = _write_take(tmp_path / "good.bvh", 120.0)
    with Library.open(tmp_path / "lib.sqlite") as lib:
        rep = lib.import_paths([odd, good])
    assert rep.imported == [str(good)]
    assert len(rep.refused) == 1 and rep.refused[0][0] == str(odd)


_KILLED_IMPORT = """
import sys, time
sys.path.insert(0, {tests!r})
from engine.library.store import Library

# Hold each file's transaction open for a moment after its rows are written,
# and say so, so the parent can kill the process inside a transaction.
_bump = Library._bump_revision
def slow_bump(self):
    print("in-transaction", flush=True)
    time.sleep(0.5)
    _bump(self)
Library._bump_revision = slow_bump

lib = Library.open({db!r})
lib.import_paths({paths!r})
"""


def test_import_killed_midway_leaves_whole_files(tmp_path):
    paths = [str(_write_take(tmp_path / f"t{i}.bvh", 100.0 + 7 * i, seconds=6.0, seed=i)) for i in range(6)]
    db = str(tmp_path / "lib.sqlite")
    script = _KILLED_IMPORT.format(tests=str(TESTS), db=db, paths=paths)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, cwd=str(REPO), text=True)
    try:
        for _ in range(3):  # two files committed, the third one's rows written but not committed
            assert proc.stdout.readline().strip() == "in-transaction"
        time.sleep(0.1)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    with Library.open(db) as lib:
        takes = lib.takes
        assert [t.path for t in takes] == paths[:2]  # the killed file is wholly absent
        f = lib.features
        assert len(f) == len(lib) == sum(t.n_segments for t in takes)
        for t in takes:
            rows = f.take == t.id
            assert rows.sum() == t.n_segments > 0
            assert f.mirrored[rows].sum() * 2 == t.n_segments
            assert lib.take_motion(t.id).n_frames == t.n_frames
        # Importing everything now completes the library.
        rep = lib.import_paths(paths)
        assert len(rep.unchanged) == 2 and len(rep.imported) == len(paths) - 2
        assert [t.path for t in lib.takes] == paths


# --------------------------------------------------------------- command line
def test_cli_import_info_segments(tmp_path, capsys):
    from engine.cli import main

    a = _write_take(tmp_path / "a.bvh", 120.0, seed=4)
    db = str(tmp_path / "lib.sqlite")
    assert main(["library", "import", str(a), "--db", db]) == 0
    assert main(["library", "import", str(a), "--db", db]) == 0  # already present
    capsys.readouterr()
    assert main(["library", "info", "--db", db, "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["takes"] == 1 and info["segments"] > 0
    assert info["seconds"] == pytest.approx(8.0, abs=0.1)
    (f,) = info["files"]
    assert f["path"] == str(a) and f["bpm"] == pytest.approx(120.0, rel=0.02)
    assert 0.0 <= f["tempo_confidence"] <= 1.0 and f["segments"] == info["segments"]
    assert main(["library", "segments", "--db", db, "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == info["segments"]
    for key in ("id", "take", "index", "start_frame", "end_frame", "mirrored", "intensity"):
        assert key in rows[0]
    assert sum(r["mirrored"] for r in rows) == len(rows) // 2

    bad = tmp_path / "bad.bvh"
    bad.write_text("garbage")
    b = _write_take(tmp_path / "b.bvh", 95.0, seed=5)
    assert main(["library", "import", str(bad), str(b), "--db", db, "--no-mirror"]) == 1
    err = capsys.readouterr().err
    assert "bad.bvh" in err and "refused" in err
    with Library.open(db) as lib:
        tb = next(t for t in lib.takes if t.path == str(b))
        assert not lib.features.mirrored[lib.features.take == tb.id].any()

    c = _write_take(tmp_path / "c.bvh", 120.0, seed=6)
    assert main(["library", "import", str(c), "--db", db, "--bpm", "100", "--first-beat", "0.5"]) == 0
    with Library.open(db) as lib:
        tc = next(t for t in lib.takes if t.path == str(c))
        assert tc.bpm == 100.0 and not tc.tempo_uncertain
        s0 = min((s for s in lib.segments if s.take_id == tc.id), key=lambda s: s.index)
        assert s0.start_frame == 30  # 0.5 s at 60 fps
    assert main(["library", "info", "--db", str(tmp_path / "missing.sqlite")]) == 1
    assert main(["library"]) == 2
    assert main(["library", "import", str(a), "--db", db, "--bpm", "-3"]) == 2


def test_cli_subprocess(tmp_path):
    a = _write_take(tmp_path / "a.bvh", 120.0, seed=7)
    db = str(tmp_path / "lib.sqlite")
    run = lambda *args: subprocess.run([sys.executable, "-m", "engine", *args], cwd=str(REPO),
                                       capture_output=True, text=True, timeout=300)
    r = run("library", "import", str(a), "--db", db)
    assert r.returncode == 0, r.stderr
    r = run("library", "info", "--db", db, "--json")
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["takes"] == 1 and info["files"][0]["path"] == str(a)


# ------------------------------------------------------------------ real data
@pytest.fixture(scope="module")
def real_library(motions_dir, tmp_path_factory):
    db = tmp_path_factory.mktemp("real") / "lib.sqlite"
    lib = Library.open(db)
    rep = lib.import_paths([motions_dir])
    yield lib, rep
    lib.close()


@pytest.mark.realdata
@pytest.mark.slow
def test_every_real_file_imports_with_a_plausible_tempo(real_library, motions_dir):
    lib, rep = real_library
    files = sorted(p for p in motions_dir.rglob("*") if p.suffix.lower() == ".bvh")
    assert rep.refused == []
    assert len(rep.imported) == len(files)
    for t in lib.takes:
        print(f"{Path(t.path).name}: {t.bpm:.1f} BPM, confidence {t.tempo_confidence:.2f}, "
              f"uncertain {t.tempo_uncertain}, {t.n_segments} segments")
        assert 60.0 <= t.bpm <= 200.0
        assert t.n_segments >= 2


@pytest.mark.realdata
@pytest.mark.slow
def test_same_dance_same_tempo(real_library):
    lib, _ = real_library
    bpm = {Path(t.path).name: t.bpm for t in lib.takes}
    assert bpm["05_20-mb.bvh"] == pytest.approx(bpm["05_20-daz.bvh"], rel=0.03)
    assert bpm["60_01_scaled.bvh"] == pytest.approx(bpm["61_01_scaled.bvh"], rel=0.03)


def test_import_as_one_routine_shares_one_tempo(tmp_path):
    from engine.formats.bvh import write_bvh
    from engine.library.motion_tempo import estimate_tempo
    from test_motion_beats import TRIO, routine_dancer

    folder = tmp_path / "trio"
    folder.mkdir()
    dancers = [routine_dancer(165.0, **d) for d in TRIO]
    for i, m in enumerate(dancers):
        write_bvh(folder / f"dancer{i}.bvh", m, scale=100.0)
    alone = [estimate_tempo(m).bpm for m in dancers]
    assert max(alone) / min(alone) > 1.5  # each dancer alone: 165 or 82.5
    for routine in (True, None):  # one routine; automatic
        with Library.open(tmp_path / f"lib-{routine}.sqlite") as lib:
            lib.import_paths([folder], routine=routine)
            shared = [t.bpm for t in lib.takes]
        assert max(shared) / min(shared) < 1.03, (routine, shared)
    # Separate takes: each its own (its folder no longer votes for one level, docs/decisions/014).
    with Library.open(tmp_path / "lib-separate.sqlite") as lib:
        lib.import_paths([folder], routine=False)
        own = {Path(t.path).name: t.bpm for t in lib.takes}
    assert [own[f"dancer{i}.bvh"] for i in range(3)] == pytest.approx(alone, rel=1e-9)


def test_a_version_1_library_is_migrated_to_the_moves_signature(tmp_path):
    """A library written before the "moves" signature (schema 1: no traj columns)
    opens: its features are computed again from the stored motions, the segment
    ids stay, and every feature equals a fresh import's (to the float32 the
    motion is stored in)."""
    import sqlite3

    from engine.library import features as feat
    from engine.library import store as libmod
    from engine.library.take_analysis import FEATURE_COLUMNS
    motion = periodic_motion(110.0, seconds=12.0, seed=3)
    fresh_path, old_path = tmp_path / "fresh.sqlite", tmp_path / "old.sqlite"
    with libmod.Library.open(fresh_path) as lib:
        lib.add_take(motion, "take.bvh")
        ids, fresh = lib.ids.copy(), lib.features
    # Make the same file as version 1 wrote it: the traj columns cut out.
    import shutil
    shutil.copy(fresh_path, old_path)
    a, b, _ = FEATURE_COLUMNS["traj"]
    con = sqlite3.connect(old_path)
    for take_id, n, w, data in con.execute("SELECT take_id, n_segments, width, data FROM take_features").fetchall():
        m = np.frombuffer(data, np.float32).reshape(n, w)
        old = np.concatenate([m[:, :a], m[:, b:]], axis=1)
        con.execute("UPDATE take_features SET width = ?, data = ? WHERE take_id = ?", (old.shape[1], old.tobytes(), take_id))
    con.execute("UPDATE meta SET value = '1' WHERE key = 'schema_version'")
    con.commit()
    con.close()
    with libmod.Library.open(old_path) as lib:
        np.testing.assert_array_equal(lib.ids, ids)
        for name in feat.FEATURE_SHAPES:
            np.testing.assert_allclose(getattr(lib.features, name), getattr(fresh, name), atol=2e-4, err_msg=name)
    con = sqlite3.connect(old_path)
    assert con.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()[0] == str(libmod.SCHEMA_VERSION)
    con.close()
