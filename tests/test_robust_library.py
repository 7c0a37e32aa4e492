"""Issue 8, the motion library: files it cannot use, rebuilding, and imports killed at random moments.

Each bad input is one row of docs/robustness/library.md. The SIGKILL test runs
``FURITSUKE_KILL_RUNS`` kills (default 6); its seed is ``FURITSUKE_KILL_SEED``
(default: a fixed one) and is printed, with every kill time, when it fails.
"""
from __future__ import annotations

import contextlib
import ctypes
import json
import os
import random
import shutil
import signal
import sqlite3
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import fuzz_seed

import engine.library.store as L
from engine.formats.bvh import write_bvh
from engine.errors import Cancelled, InputError, LibraryUnusable
from engine.library.store import SCHEMA_VERSION, Library
from engine.library.repair import known_sources, manifest_path, read_manifest
from engine.library.rebuild import rebuild
from engine.progress import Progress

from conftest import DATA_DIR
from test_motion_beats import periodic_motion

REPO = Path(__file__).resolve().parents[1]
TESTS = Path(__file__).resolve().parent


def _write_take(path, bpm, seconds=8.0, seed=0, fps=60.0):
    write_bvh(path, periodic_motion(bpm, seconds=seconds, seed=seed, fps=fps), scale=100.0)
    return Path(path)


def _listing(folder: Path) -> dict[str, bytes]:
    """Every file in ``folder`` with its bytes: to check nothing on disk changed."""
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def _one_line(err) -> str:
    text = str(err)
    assert "\n" not in text, text
    return text


def _integrity(path) -> str:
    db = sqlite3.connect(str(path))
    try:
        return db.execute("PRAGMA integrity_check").fetchone()[0]
    finally:
        db.close()


@pytest.fixture(scope="module")
def sources(tmp_path_factory):
    """Three small takes (one imported with a given tempo and first beat later)."""
    d = tmp_path_factory.mktemp("sources")
    return [str(_write_take(d / f"take{i}.bvh", 100.0 + 11 * i, seconds=8.0 + 2 * i, seed=i)) for i in range(3)]


@pytest.fixture(scope="module")
def healthy(tmp_path_factory, sources):
    """A library of ``sources`` (the last with --bpm 120 --first-beat 0.25) and a snapshot of it."""
    d = tmp_path_factory.mktemp("healthy")
    path = d / "motions.sqlite"
    with Library.open(path) as lib:
        assert lib.import_paths(sources[:2]).ok
        assert lib.import_paths(sources[2:], bpm=120.0, first_beat=0.25).ok
        snap = _snapshot(lib)
    return path, snap


def _copy_library(src: Path, dst_dir: Path, name="motions.sqlite") -> Path:
    dst = dst_dir / name
    shutil.copy2(src, dst)
    shutil.copy2(manifest_path(src), manifest_path(dst))
    return dst


def _set_schema_version(path: Path, version: int) -> None:
    """Make a library claim another schema version, as another Furitsuke would write it."""
    db = sqlite3.connect(path)
    db.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(version),))
    db.commit()
    db.close()


def _snapshot(lib: Library) -> dict:
    """What a clean import gives: takes, segments (ids included) and the feature matrix of each take."""
    takes = [(t.id, t.path, t.sha256, t.n_frames, round(t.bpm, 6), t.n_segments) for t in lib.takes]
    segs = [(s.id, s.take_id, s.index, s.mirrored, s.start_frame, s.end_frame) for s in lib.segments]
    f = lib.features
    feats = {t[0]: np.asarray(f.eig_vecs[f.take == t[0]]).tobytes() for t in takes}
    return {"takes": takes, "segments": segs, "features": feats}


# ------------------------------------------------------------ files it cannot use
def _bad_files(healthy_path: Path) -> dict:
    good = healthy_path.read_bytes()
    size = len(good)
    page = 4096
    mid = (size // 2) // page * page

    def damaged(at):
        b = bytearray(good)
        off = int(size * at) // page * page
        b[off:off + 2 * page] = np.random.default_rng(7).integers(0, 256, 2 * page, dtype=np.uint8).tobytes()
        return bytes(b)

    return {
        "garbage": np.random.default_rng(1).integers(0, 256, 50_000, dtype=np.uint8).tobytes(),
        "text-file": b"# my notes\nthis is not a library\n" * 40,
        "zeros": b"\0" * 8192,  # empty, but not 0 bytes
        "header-only": good[:60],
        "truncated-half": good[:mid],
        "truncated-last-page": good[: size - page],
        "damaged-pages-middle": damaged(0.5),
        "damaged-pages-late": damaged(0.85),
    }


BAD_FILES = ["garbage", "text-file", "zeros", "header-only", "truncated-half", "truncated-last-page",
             "damaged-pages-middle", "damaged-pages-late"]


@pytest.mark.parametrize("kind", BAD_FILES)
def test_unusable_file_is_refused_at_open(kind, healthy, tmp_path):
    src, _ = healthy
    path = tmp_path / "motions.sqlite"
    path.write_bytes(_bad_files(src)[kind])
    shutil.copy2(manifest_path(src), manifest_path(path))  # its manifest survived
    before = _listing(tmp_path)
    with pytest.raises(LibraryUnusable) as info:
        Library.open(path)
    err = info.value
    assert err.reason == "corrupt"
    text = _one_line(err)
    assert text.startswith(str(path) + ": ") and "rebuild" in text
    assert err.sources == known_sources(path) and len(err.sources) == 3
    assert _listing(tmp_path) == before  # nothing changed, nothing added (no -wal, no -shm)


def test_damage_found_without_manifest_lists_what_the_takes_table_still_gives(healthy, tmp_path):
    src, snap = healthy
    path = tmp_path / "motions.sqlite"
    path.write_bytes(_bad_files(src)["damaged-pages-late"])
    with pytest.raises(LibraryUnusable) as info:
        Library.open(path)
    assert info.value.reason == "corrupt"
    assert info.value.sources == [t[1] for t in snap["takes"]]
    assert not manifest_path(path).exists()


def test_another_programs_database_is_refused_and_never_moved(tmp_path):
    path = tmp_path / "photos.sqlite"
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE meta (id INTEGER, blob BLOB)")  # a table called meta, but not ours
    db.commit()
    db.close()
    before = _listing(tmp_path)
    with pytest.raises(LibraryUnusable, match="not a Furitsuke library") as info:
        Library.open(path)
    assert info.value.reason == "corrupt" and info.value.sources == []
    with pytest.raises(InputError, match="another program's SQLite database"):
        rebuild(path, [])
    assert _listing(tmp_path) == before  # not even switched to WAL


def test_newer_schema_is_refused_with_its_sources(healthy, tmp_path):
    path = _copy_library(healthy[0], tmp_path)
    _set_schema_version(path, 7)
    before = _listing(tmp_path)
    with pytest.raises(LibraryUnusable) as info:
        Library.open(path)
    err = info.value
    assert err.reason == "newer" and "newer Furitsuke" in _one_line(err) and "update Furitsuke" in str(err)
    assert len(err.sources) == 3
    assert _listing(tmp_path) == before


def test_empty_file_of_a_library_is_refused(healthy, tmp_path):
    path = tmp_path / "motions.sqlite"
    path.write_bytes(b"")
    shutil.copy2(manifest_path(healthy[0]), manifest_path(path))
    with pytest.raises(LibraryUnusable, match="empty") as info:
        Library.open(path)
    assert info.value.reason == "corrupt" and len(info.value.sources) == 3


def test_empty_file_without_a_past_becomes_a_new_library(tmp_path):
    path = tmp_path / "motions.sqlite"
    path.write_bytes(b"")
    with Library.open(path) as lib:
        assert len(lib) == 0 and lib.takes == []


def test_library_that_is_a_folder(tmp_path):
    path = tmp_path / "motions.sqlite"
    path.mkdir()
    with pytest.raises(InputError, match="is a folder") as info:
        Library.open(path)
    assert not isinstance(info.value, LibraryUnusable)  # nothing to rebuild: choose another name
    assert _one_line(info.value).startswith(str(path))
    with pytest.raises(InputError, match="is a folder"):
        rebuild(path)
    assert path.is_dir() and list(path.iterdir()) == []


def test_library_in_a_missing_folder(tmp_path):
    with pytest.raises(InputError, match="folder for the library does not exist"):
        Library.open(tmp_path / "nope" / "motions.sqlite")
    assert not (tmp_path / "nope").exists()


_HOLD_LOCK = """
import sqlite3, sys, time
db = sqlite3.connect(sys.argv[1], isolation_level=None)
if sys.argv[2] == "exclusive":  # nobody else may even read
    db.execute("PRAGMA locking_mode = EXCLUSIVE")
    db.execute("BEGIN EXCLUSIVE")
else:  # a writer in the middle of a transaction
    db.execute("BEGIN IMMEDIATE")
print("locked", flush=True)
sys.stdin.read()  # until the test closes our stdin
"""


@contextlib.contextmanager
def _locked_by_another_process(path, how="exclusive"):
    proc = subprocess.Popen([sys.executable, "-c", _HOLD_LOCK, str(path), how], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "locked"
        yield
    finally:
        proc.stdin.close()
        proc.wait(timeout=30)


def test_locked_by_another_program(healthy, tmp_path, monkeypatch):
    assert L.OPEN_TIMEOUT <= 3.0  # the editor must not freeze for long (it was 30 s)
    monkeypatch.setattr(L, "OPEN_TIMEOUT", 0.2)  # keep the test short
    path = _copy_library(healthy[0], tmp_path)
    before = _listing(tmp_path)
    with _locked_by_another_process(path):
        with pytest.raises(LibraryUnusable) as info:
            Library.open(path)
        err = info.value
        assert err.reason == "locked"
        assert "is in use by another program (another Furitsuke?)" in _one_line(err)
        assert str(path) in str(err) and len(err.sources) == 3
        with pytest.raises(LibraryUnusable) as again:  # a locked library is not rebuilt
            rebuild(path)
        assert again.value.reason == "locked"
    assert _listing(tmp_path) == before
    with Library.open(path) as lib:  # Retry, once the other program let go
        assert len(lib.takes) == 3


def test_write_waits_for_another_writer_then_says_locked(healthy, tmp_path, monkeypatch):
    path = _copy_library(healthy[0], tmp_path)
    lib = Library.open(path)
    try:
        with _locked_by_another_process(path, "writer"):
            monkeypatch.setattr(L, "WRITE_TIMEOUT", 0.2)
            with pytest.raises(LibraryUnusable) as info:
                lib.add_take(periodic_motion(90.0, seconds=8.0, fps=60.0), "x.bvh")
            assert info.value.reason == "locked"
        assert [t.path for t in lib.takes] == [t[1] for t in healthy[1]["takes"]]
    finally:
        lib.close()


# ---------------------------------------------------------------------- rebuild
def test_rebuild_damaged_library_keeps_ids_and_options(healthy, sources, tmp_path):
    src, snap = healthy
    path = tmp_path / "motions.sqlite"
    damaged = _bad_files(src)["damaged-pages-middle"]
    path.write_bytes(damaged)
    shutil.copy2(manifest_path(src), manifest_path(path))
    messages = []
    lib, report = rebuild(path, progress=Progress(lambda f, m: messages.append((f, m))))
    with lib:
        assert report.imported == sources and report.refused == [] and report.ok
        assert _snapshot(lib) == snap  # same takes, same segment ids, same features
        assert lib.takes[2].bpm == 120.0  # imported again with its --bpm and --first-beat
        s0 = min((s for s in lib.segments if s.take_id == lib.takes[2].id), key=lambda s: s.index)
        assert s0.start_frame == 15  # 0.25 s at 60 fps
    aside = Path(report.moved_aside)
    assert aside.parent == tmp_path and aside.name.startswith("motions.sqlite.broken-")
    assert aside.read_bytes() == damaged  # the user's file, kept as it was
    assert manifest_path(aside).read_bytes() == manifest_path(src).read_bytes()  # what it was made of
    assert _integrity(path) == "ok"
    assert [e["path"] for e in read_manifest(manifest_path(path))] == sources
    assert messages and messages[-1][0] == 1.0
    assert not list(tmp_path.glob(".motions.sqlite*"))  # no temporaries left


def test_rebuild_reports_missing_sources_as_refused(healthy, sources, tmp_path):
    src, _ = healthy
    moved = [str(_write_take(tmp_path / Path(s).name, 100.0 + 11 * i, seconds=8.0 + 2 * i, seed=i))
             for i, s in enumerate(sources)]
    path = tmp_path / "motions.sqlite"
    path.write_bytes(_bad_files(src)["garbage"])
    doc = json.loads(manifest_path(src).read_text())
    for e, m in zip(doc["sources"], moved):
        e["path"] = m
    manifest_path(path).write_text(json.dumps(doc))
    os.unlink(moved[1])
    lib, report = rebuild(path)
    with lib:
        assert report.imported == [moved[0], moved[2]]
        assert [p for p, _ in report.refused] == [moved[1]] and "no such file" in report.refused[0][1]
        assert [t.path for t in lib.takes] == [moved[0], moved[2]]


def test_rebuild_from_the_takes_table_when_the_manifest_is_lost(healthy, sources, tmp_path):
    path = _copy_library(healthy[0], tmp_path)
    os.unlink(manifest_path(path))
    _set_schema_version(path, 9)
    with pytest.raises(LibraryUnusable) as info:
        Library.open(path)
    assert info.value.reason == "newer" and info.value.sources == sources
    lib, report = rebuild(path)
    with lib:
        assert report.imported == sources and Path(report.moved_aside).name.startswith("motions.sqlite.newer-")
        assert [t.path for t in lib.takes] == sources
        assert lib.takes[2].bpm == 120.0  # a given tempo is in the takes table


def test_rebuild_with_sources_given(healthy, sources, tmp_path):
    path = tmp_path / "motions.sqlite"
    path.write_bytes(b"not a library" * 50)
    lib, report = rebuild(path, [Path(sources[0]).parent, tmp_path / "gone.bvh"])
    with lib:
        assert report.imported == sources
        assert report.refused == [(str(tmp_path / "gone.bvh"), "no such file or folder")]
    assert Path(report.moved_aside).read_bytes() == b"not a library" * 50


def test_rebuild_changed_source_warns(tmp_path):
    a = _write_take(tmp_path / "a.bvh", 110.0, seed=1)
    path = tmp_path / "motions.sqlite"
    with Library.open(path) as lib:
        lib.import_paths([a])
    _write_take(a, 95.0, seconds=10.0, seed=2)
    path.write_bytes(b"\0" * 4096)
    lib, report = rebuild(path)
    with lib:
        assert report.imported == [str(a)] and "changed since it was imported" in report.warnings[0]


def test_rebuild_cancelled_leaves_the_library_as_it_was(healthy, tmp_path):
    path = tmp_path / "motions.sqlite"
    path.write_bytes(_bad_files(healthy[0])["truncated-half"])
    shutil.copy2(manifest_path(healthy[0]), manifest_path(path))
    before = _listing(tmp_path)
    progress = Progress()
    progress.update = lambda f, m="": (progress.cancel() if f > 0.3 else None, Progress.update(progress, f, m))
    with pytest.raises(Cancelled):
        rebuild(path, progress=progress)
    assert _listing(tmp_path) == before  # no temporary library left, the damaged one untouched


def test_rebuild_of_a_healthy_library_keeps_the_old_one(healthy, tmp_path):
    path = _copy_library(healthy[0], tmp_path)
    original = path.read_bytes()
    lib, report = rebuild(path)
    with lib:
        assert _snapshot(lib) == healthy[1]
    assert Path(report.moved_aside).name.startswith("motions.sqlite.old-")
    assert Path(report.moved_aside).read_bytes() == original


def test_rebuild_with_a_damaged_manifest(healthy, sources, tmp_path):
    path = tmp_path / "motions.sqlite"
    path.write_bytes(_bad_files(healthy[0])["zeros"])
    doc = json.loads(manifest_path(healthy[0]).read_text())
    doc["sources"][0].update(bpm="fast", first_beat=[1], mirror="yes", take_id=-3, n_segments="many")
    doc["sources"][1] = {"path": 42}
    doc["sources"].append("not an entry")
    manifest_path(path).write_text(json.dumps(doc))
    assert known_sources(path) == [sources[0], sources[2]]  # what can be read of it
    lib, report = rebuild(path)
    with lib:
        assert report.imported == [sources[0], sources[2]] and report.ok
        by_path = {t.path: t for t in lib.takes}
        assert by_path[sources[2]].bpm == 120.0  # the intact entry kept its options and its ids
        assert by_path[sources[2]].id == healthy[1]["takes"][2][0]
        assert by_path[sources[0]].id > by_path[sources[2]].id  # a new id, not one another take had


def test_unreadable_manifest_falls_back_to_the_takes_table(healthy, sources, tmp_path):
    path = _copy_library(healthy[0], tmp_path)
    manifest_path(path).write_text('{"format": "furitsuke-library-sources", "sources": [')  # cut short
    _set_schema_version(path, SCHEMA_VERSION + 1)
    with pytest.raises(LibraryUnusable) as info:
        Library.open(path)
    assert info.value.reason == "newer" and info.value.sources == sources


_REBUILD_THEN_DIE = """
import os, signal, sys
sys.path.insert(0, {repo!r})
from engine.library.rebuild import rebuild
from engine.progress import Progress

def update(fraction, message):
    if fraction > 0.4:  # half-way through the imports
        os.kill(os.getpid(), signal.SIGKILL)

rebuild({db!r}, progress=Progress(update))
"""


def test_rebuild_killed_midway_leaves_the_damaged_library_in_place(healthy, sources, tmp_path):
    path = tmp_path / "motions.sqlite"
    damaged = _bad_files(healthy[0])["damaged-pages-middle"]
    path.write_bytes(damaged)
    shutil.copy2(manifest_path(healthy[0]), manifest_path(path))
    r = subprocess.run([sys.executable, "-c", _REBUILD_THEN_DIE.format(repo=str(REPO), db=str(path))])
    assert r.returncode == -signal.SIGKILL
    assert path.read_bytes() == damaged and len(known_sources(path)) == 3  # as it was: rebuild can run again
    assert list(tmp_path.glob(".motions.sqlite.rebuild-*"))  # the killed one's temporary library
    lib, report = rebuild(path)
    with lib:
        assert _snapshot(lib) == healthy[1]
    assert not list(tmp_path.glob(".motions.sqlite*"))  # its temporaries cleared


def test_rebuild_that_cannot_put_the_new_library_in_place_keeps_the_old_one(healthy, tmp_path, monkeypatch):
    path = tmp_path / "motions.sqlite"
    damaged = _bad_files(healthy[0])["garbage"]
    path.write_bytes(damaged)
    shutil.copy2(manifest_path(healthy[0]), manifest_path(path))
    before = _listing(tmp_path)
    real_replace = os.replace

    def failing_replace(src, dst, *a, **k):
        if Path(src).name.startswith(".motions.sqlite.rebuild-") and Path(dst) == path:
            raise PermissionError(13, "Permission denied")
        return real_replace(src, dst, *a, **k)

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(InputError, match="cannot rebuild the library here") as info:
        rebuild(path)
    monkeypatch.undo()
    assert _one_line(info.value).startswith(str(path))
    assert _listing(tmp_path) == before  # the old one still there as it was; no temporaries, no stray copy


def test_library_that_is_a_pipe(tmp_path):
    path = tmp_path / "motions.sqlite"
    os.mkfifo(path)
    with pytest.raises(InputError, match="not a regular file"):
        Library.open(path)  # and does not hang reading it


def test_importing_a_pipe_or_device_is_refused_without_reading_it(tmp_path):
    pipe = tmp_path / "pipe.bvh"
    os.mkfifo(pipe)
    with Library.open(tmp_path / "lib.sqlite") as lib:
        report = lib.import_paths([pipe, "/dev/zero"])  # reading either would never end
    assert [p for p, _ in report.refused] == [str(pipe), "/dev/zero"]
    assert all(reason == "not a regular file (a pipe or a device?)" for _, reason in report.refused)


# ----------------------------------------------------- crashes and the file system
_IMPORT_THEN_DIE = """
import os, signal, sys
sys.path.insert(0, {repo!r})
from engine.library.store import Library
lib = Library.open({db!r})
assert lib.import_paths({paths!r}).ok
os.kill(os.getpid(), signal.SIGKILL)  # no close: the -wal is not checkpointed
"""


def test_leftover_wal_from_a_crash_is_recovered(sources, tmp_path):
    db = tmp_path / "motions.sqlite"
    proc = subprocess.run([sys.executable, "-c", _IMPORT_THEN_DIE.format(repo=str(REPO), db=str(db), paths=sources)])
    assert proc.returncode == -signal.SIGKILL
    wal = Path(str(db) + "-wal")
    assert wal.exists() and wal.stat().st_size > 0
    with Library.open(db) as lib:
        assert [t.path for t in lib.takes] == sources
        assert len(lib.features) == sum(t.n_segments for t in lib.takes) > 0
    assert _integrity(db) == "ok"


def test_wal_without_its_database_is_not_applied_to_a_new_one(sources, tmp_path):
    db = tmp_path / "motions.sqlite"
    proc = subprocess.run([sys.executable, "-c", _IMPORT_THEN_DIE.format(repo=str(REPO), db=str(db), paths=sources)])
    assert proc.returncode == -signal.SIGKILL
    os.unlink(db)  # the user deleted the library, not its -wal
    old_manifest = manifest_path(db).read_bytes()
    with Library.open(db) as lib:
        assert lib.takes == [] and len(lib) == 0
    assert _integrity(db) == "ok"
    kept = list(tmp_path.glob("motions.sqlite.previous-*.sources.json"))
    assert len(kept) == 1 and kept[0].read_bytes() == old_manifest  # its list of sources is not overwritten


def test_library_deleted_while_open(healthy, tmp_path):
    path = _copy_library(healthy[0], tmp_path)
    lib = Library.open(path)
    try:
        n = len(lib)
        os.unlink(path)
        assert len(lib) == n and lib.take_motion(lib.takes[0].id).n_frames > 0  # reads go on
        with pytest.raises(InputError, match="moved, replaced or deleted while it was open") as info:
            lib.add_take(periodic_motion(90.0, seconds=8.0, fps=60.0), "x.bvh")
        assert _one_line(info.value).startswith(str(path))
        assert not path.exists()
    finally:
        lib.close()
    assert not Path(str(path) + "-wal").exists() and not Path(str(path) + "-shm").exists()


def test_library_replaced_while_open_is_not_written(healthy, tmp_path):
    path = _copy_library(healthy[0], tmp_path)
    lib = Library.open(path)
    try:
        take = lib.takes[0].id
        os.replace(_copy_library(healthy[0], tmp_path, "other.sqlite"), path)
        with pytest.raises(InputError, match="moved, replaced or deleted"):
            lib.remove_take(take)
    finally:
        lib.close()
    with Library.open(path) as again:
        assert len(again.takes) == 3


_FSIZE_LIMITED_IMPORT = """
import resource, sys
sys.path.insert(0, {repo!r})
from engine.errors import InputError
from engine.library.store import Library
lib = Library.open({db!r})
resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))  # Python ignores SIGXFSZ: writes fail with EFBIG
try:
    lib.import_paths({paths!r})
except InputError as err:
    print(err)
    sys.exit(1)
print("no error")
"""


def test_disk_full_during_import(healthy, tmp_path):
    path = _copy_library(healthy[0], tmp_path)
    big = _write_take(tmp_path / "long.bvh", 120.0, seconds=120.0, seed=9)
    limit = path.stat().st_size + 200_000  # the WAL grows past it while the long take is written
    r = subprocess.run([sys.executable, "-c", _FSIZE_LIMITED_IMPORT.format(
        repo=str(REPO), db=str(path), limit=limit, paths=[str(big)])], capture_output=True, text=True, timeout=300)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    line = r.stdout.strip()
    assert line.startswith(str(path) + ": cannot write to the library") and "disk" in line
    with Library.open(path) as lib:  # what was there is kept, the failed file is wholly absent
        assert _snapshot(lib) == healthy[1]
    assert _integrity(path) == "ok"


_DAC_CAPS = (1, 2)  # CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH: root ignores file modes with them


def _without_root_powers():
    """preexec_fn: drop the capabilities that let root write into a read-only folder."""
    libc = ctypes.CDLL(None, use_errno=True)
    for cap in _DAC_CAPS:
        if libc.prctl(24, cap, 0, 0, 0) != 0:  # PR_CAPBSET_DROP
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


_READ_ONLY_CHILD = """
import sys
sys.path.insert(0, {repo!r})
sys.path.insert(0, {tests!r})
from engine.errors import InputError
from engine.library.store import Library
from test_motion_beats import periodic_motion
for path in sys.argv[1:]:
    try:
        lib = Library.open(path)
    except InputError as err:
        print("open:", err)
        continue
    try:
        lib.add_take(periodic_motion(90.0, seconds=8.0, fps=60.0), "x.bvh")
        print("write: ok")
    except InputError as err:
        print("write:", err)
    print("takes:", len(lib.takes))
    lib.close()
"""


def _run_without_write_permission(*paths):
    kw = {}
    if os.geteuid() == 0:
        kw["preexec_fn"] = _without_root_powers
    return subprocess.run([sys.executable, "-c", _READ_ONLY_CHILD.format(repo=str(REPO), tests=str(TESTS)),
                           *map(str, paths)], capture_output=True, text=True, timeout=300, **kw)


@pytest.mark.skipif(sys.platform != "linux", reason="read-only folders are simulated with Linux file modes")
def test_read_only_folder(healthy, tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    path = _copy_library(healthy[0], folder)
    before = _listing(folder)
    folder.chmod(0o555)
    try:
        r = _run_without_write_permission(folder / "new.sqlite", path)
    finally:
        folder.chmod(0o755)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith(f"open: {folder / 'new.sqlite'}: cannot create the library file")
    assert lines[1].startswith(f"open: {path}: cannot open the library") and "read-only" in lines[1]
    assert _listing(folder) == before


@pytest.mark.skipif(sys.platform != "linux", reason="read-only files are simulated with Linux file modes")
def test_read_only_library_file(healthy, tmp_path):
    path = _copy_library(healthy[0], tmp_path)
    path.chmod(0o444)
    try:
        r = _run_without_write_permission(path)
    finally:
        path.chmod(0o644)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    out = r.stdout.splitlines()
    # It can still be searched; an import says why it cannot be saved.
    assert out[0].startswith(f"write: {path}: cannot write to the library") and "read-only" in out[0]
    assert out[1] == "takes: 3"
    with Library.open(path) as lib:
        assert _snapshot(lib) == healthy[1]


# ----------------------------------------------------------------- command line
def test_cli_unusable_library_says_how_to_rebuild(healthy, tmp_path, capsys):
    from engine.cli import main

    path = tmp_path / "motions.sqlite"
    path.write_bytes(_bad_files(healthy[0])["damaged-pages-middle"])
    shutil.copy2(manifest_path(healthy[0]), manifest_path(path))
    before = _listing(tmp_path)
    for argv in (["library", "info", "--db", str(path)], ["library", "segments", "--db", str(path), "--json"],
                 ["library", "import", healthy[1]["takes"][0][1], "--db", str(path)]):
        assert main(argv) == 1
        out, err = capsys.readouterr()
        lines = err.splitlines()
        assert out == "" and len(lines) == 2, err
        assert lines[0].startswith(f"furitsuke: {path}: the library file is damaged")
        assert lines[1] == f"run `furitsuke library rebuild {path}` to rebuild it from its 3 source files"
    assert _listing(tmp_path) == before


def test_cli_rebuild(healthy, sources, tmp_path, capsys):
    from engine.cli import main

    path = tmp_path / "motions.sqlite"
    path.write_bytes(_bad_files(healthy[0])["truncated-half"])
    assert main(["library", "rebuild", str(path)]) == 1  # nothing known: say what to give, touch nothing
    err = capsys.readouterr().err
    assert err.strip() == f"furitsuke: {path}: no source files are known for this library; give them with --from FOLDER"
    assert main(["library", "info", "--db", str(path)]) == 1
    assert capsys.readouterr().err.splitlines()[1] == (
        f"run `furitsuke library rebuild {path} --from FOLDER` to rebuild it from the folder of its BVH files")
    assert main(["library", "rebuild", str(path), "--from", str(Path(sources[0]).parent)]) == 0
    err = capsys.readouterr().err
    assert f"rebuilt {path}: 3 imported" in err and "kept as" in err
    assert main(["library", "info", "--db", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["takes"] == 3
    assert len(list(tmp_path.glob("motions.sqlite.broken-*"))) == 1


def test_cli_locked_library_no_rebuild_hint(healthy, tmp_path, monkeypatch, capsys):
    from engine.cli import main

    monkeypatch.setattr(L, "OPEN_TIMEOUT", 0.2)
    path = _copy_library(healthy[0], tmp_path)
    with _locked_by_another_process(path):
        assert main(["library", "info", "--db", str(path)]) == 1
        assert main(["library", "rebuild", str(path)]) == 1
    lines = capsys.readouterr().err.splitlines()
    assert lines == [f"furitsuke: {path}: is in use by another program (another Furitsuke?); close the library "
                     "there, or wait for it to finish, and try again"] * 2


def test_cli_library_gone_but_its_manifest_is_there(healthy, tmp_path, capsys):
    from engine.cli import main

    path = tmp_path / "motions.sqlite"
    shutil.copy2(manifest_path(healthy[0]), manifest_path(path))
    assert main(["library", "info", "--db", str(path)]) == 1
    assert capsys.readouterr().err.strip() == (
        f"furitsuke: {path}: no such library file; run `furitsuke library rebuild {path}` to make it again "
        "from its 3 source files")
    assert not path.exists()
    assert main(["library", "rebuild", str(path)]) == 0
    assert "3 imported" in capsys.readouterr().err
    (tmp_path / "folder.sqlite").mkdir()
    assert main(["library", "segments", "--db", str(tmp_path / "folder.sqlite")]) == 1
    assert "is a folder, not a library file" in capsys.readouterr().err


def test_cli_subprocess_garbage_library_no_traceback(tmp_path):
    path = tmp_path / "motions.sqlite"
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 20)
    r = subprocess.run([sys.executable, "-m", "engine", "library", "info", "--db", str(path)], cwd=str(REPO),
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert r.stderr.splitlines()[0] == (f"furitsuke: {path}: is not a Furitsuke library (not an SQLite database); "
                                        "choose the library file, or rebuild the library from its BVH files")


# ------------------------------------------------------- SIGKILL at random moments
_KILL_CHILD = """
import contextlib, sys, time
sys.path.insert(0, {repo!r})
import engine.library.manifest as L  # where the manifest is written (engine.atomic.replacing)
from engine.library.store import Library
from engine.progress import Progress

def mark(what):
    print(f"{{time.monotonic():.6f}} {{what}}", flush=True)

# Say when each transaction begins and commits, so the parent can kill inside a commit.
_tx = Library._transaction
@contextlib.contextmanager
def transaction(self, *a, **k):
    with _tx(self, *a, **k) as db:
        yield db
        mark("commit")
    mark("committed")
Library._transaction = transaction
_replacing = L.replacing
@contextlib.contextmanager
def replacing(*a, **k):
    mark("manifest")
    with _replacing(*a, **k) as tmp:
        yield tmp
L.replacing = replacing

mark("ready")
lib = Library.open({db!r})
lib.import_paths({paths!r}, progress=Progress(lambda f, m: mark(m)))  # "importing NAME"
lib.close()
mark("done")
"""


def _kill_sources(folder: Path) -> list[str]:
    paths = [str(_write_take(folder / f"k{i}.bvh", 96.0 + 9 * i, seconds=10.0 + 4 * (i % 3), seed=10 + i, fps=120.0))
             for i in range(5)]
    real = DATA_DIR / "motions" / "cmu_cgspeed" / "05_20-mb.bvh"  # a real exporter's file, when available
    if real.is_file():
        paths.insert(2, str(real))
    return paths


def _run_child(db: Path, paths, kill_at=None, kill_on_commit=None, rng=None):
    """Run the import in a child; kill it ``kill_at`` s after it is ready, or just inside its
    ``kill_on_commit``-th commit (``(k, delay_s)``). Returns (marks [(t, what)], t_ready, t_kill)."""
    proc = subprocess.Popen([sys.executable, "-c", _KILL_CHILD.format(repo=str(REPO), db=str(db), paths=paths)],
                            stdout=subprocess.PIPE, text=True, cwd=str(REPO))
    marks, ready, kill = [], threading.Event(), {}
    commits = [0]

    def read():
        for line in proc.stdout:
            t, what = line.split(" ", 1)
            marks.append((float(t), what.strip()))
            if what.strip() == "ready":
                ready.set()
            if kill_on_commit and what.strip() == "commit":
                commits[0] += 1
                if commits[0] == kill_on_commit[0]:
                    end = time.monotonic() + kill_on_commit[1]
                    while time.monotonic() < end:
                        pass
                    kill["t"] = time.monotonic()
                    proc.send_signal(signal.SIGKILL)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        assert ready.wait(120), "the import child never started"
        if kill_at is not None:
            time.sleep(kill_at)
            kill["t"] = time.monotonic()
            proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        reader.join(10)
    t_ready = marks[0][0] if marks else None
    return marks, t_ready, kill.get("t"), proc.returncode


def _finished(marks) -> bool:
    """Whether the import child said it had imported everything."""
    return any(w == "done" for _, w in marks)


def _table(db: Path) -> list[tuple]:
    conn = sqlite3.connect(f"{db.resolve().as_uri()}?mode=ro&immutable=1", uri=True)
    try:
        if not conn.execute("SELECT 1 FROM sqlite_master WHERE name = 'takes'").fetchone():
            return []  # killed between making the file and committing its layout
        return conn.execute("SELECT path, sha256 FROM takes ORDER BY id").fetchall()
    finally:
        conn.close()


@pytest.mark.realdata
def test_import_killed_at_random_moments(tmp_path):
    """Kill an import with SIGKILL at random moments; the library is always usable and whole."""
    runs = int(os.environ.get("FURITSUKE_KILL_RUNS", "6"))
    seed = fuzz_seed("FURITSUKE_KILL_SEED", 20261213)
    rng = random.Random(seed)
    paths = _kill_sources(tmp_path)

    # One full import: the clean state, and how long an import takes.
    clean_db = tmp_path / "clean.sqlite"
    marks, t_ready, _, rc = _run_child(clean_db, paths)
    assert rc == 0 and marks[-1][1] == "done", marks
    duration = marks[-1][0] - t_ready
    commit_windows = [b - a for (a, wa), (b, wb) in zip(marks, marks[1:]) if wa == "commit" and wb == "committed"]
    n_commits = len(commit_windows)
    with Library.open(clean_db) as lib:
        clean = _snapshot(lib)
    clean_manifest = json.loads(manifest_path(clean_db).read_text())["sources"]
    clean_counts = {t[1]: t[5] for t in clean["takes"]}
    assert len(clean["takes"]) == len(paths)

    log = []
    for run in range(runs):
        db = tmp_path / f"run{run}" / "motions.sqlite"
        db.parent.mkdir()
        if run % 3 == 2:  # just inside a commit (the COMMIT statement itself), at a random one
            k = rng.randrange(1, n_commits + 1)
            delay = rng.uniform(0.0, max(commit_windows[k - 1], 1e-4))
            marks, t_ready, t_kill, rc = _run_child(db, paths, kill_on_commit=(k, delay))
            how = f"in transaction {k}/{n_commits}, {delay * 1000:.2f} ms after its COMMIT began"
        else:  # uniformly between the start and the expected end
            at = rng.uniform(0.0, duration)
            marks, t_ready, t_kill, rc = _run_child(db, paths, kill_at=at)
            for _ in range(3):  # this child was quicker than the first: kill the next one earlier
                if not _finished(marks):
                    break
                shutil.rmtree(db.parent)
                db.parent.mkdir()
                at = rng.uniform(0.0, 0.8 * (marks[-1][0] - t_ready))
                marks, t_ready, t_kill, rc = _run_child(db, paths, kill_at=at)
            how = f"at {at:.3f} s of {duration:.3f} s"
        # the kill must land mid-import: a child that finished first would test nothing
        assert rc == -signal.SIGKILL and not _finished(marks), \
            f"run {run}: the import child was not killed mid-import (exit {rc}, last said {marks[-1][1] if marks else '-'})"
        before = [w for t, w in marks if t_kill is None or t <= t_kill]
        file = ([w for w in before if w.startswith("importing")] or ["before the first file"])[-1]
        log.append(f"run {run}: killed {how} ({file}, after '{before[-1] if before else '-'}'), exit {rc}")
        context = f"seed {seed}; import {duration:.3f} s, {n_commits} transactions; " + "; ".join(log)
        try:
            _check_killed_library(db, paths, clean, clean_counts, clean_manifest)
        except Exception as err:
            raise AssertionError(f"{type(err).__name__}: {err}\n{context}") from err
    print("\n".join([f"seed {seed}; import {duration:.3f} s, {n_commits} transactions"] + log))


def _check_killed_library(db: Path, paths, clean, clean_counts, clean_manifest):
    folder = db.parent
    if db.exists() and db.stat().st_size > 0:
        table = _table(db) if not Path(str(db) + "-wal").exists() else None
    else:
        table = None
    # The manifest is never ahead of the takes table, and at most the last commit behind it.
    manifest = read_manifest(manifest_path(db)) if manifest_path(db).exists() else []
    assert manifest is not None, "the manifest is unreadable"
    with Library.open(db) as lib:  # no LibraryUnusable
        takes = lib.takes
        in_table = [(t.path, t.sha256) for t in takes]
        if table is not None:
            assert table == in_table
        listed = [(e["path"], e["sha256"]) for e in manifest]
        assert set(listed) <= set(in_table), f"manifest ahead of the library: {listed} vs {in_table}"
        assert len(in_table) - len(listed) <= 1, f"manifest more than one commit behind: {listed} vs {in_table}"
        assert [p for p, _ in in_table] == paths[: len(in_table)]  # whole files, in order
        f = lib.features
        assert len(f) == len(lib) == sum(t.n_segments for t in takes)
        for t in takes:
            assert t.n_segments == clean_counts[t.path], t.path
            rows = f.take == t.id
            assert rows.sum() == t.n_segments and f.mirrored[rows].sum() * 2 == t.n_segments
            assert lib.take_motion(t.id).n_frames == t.n_frames
        # After open, the manifest has caught up (there is none before the first commit).
        caught = read_manifest(manifest_path(db)) if manifest_path(db).exists() else []
        assert caught is not None and [(e["path"], e["sha256"]) for e in caught] == in_table
    assert _integrity(db) == "ok"
    # Importing again gives exactly the clean library (ids, features and manifest included).
    with Library.open(db) as lib:
        report = lib.import_paths(paths)
        assert report.ok and len(report.unchanged) == len(in_table)
        assert _snapshot(lib) == clean
    assert json.loads(manifest_path(db).read_text())["sources"] == clean_manifest
    assert _integrity(db) == "ok"
    leftovers = [p.name for p in folder.iterdir() if p.name.startswith(".")]
    assert leftovers == [], f"temporaries left: {leftovers}"


def test_cli_import_refusing_every_file_leaves_no_new_library(healthy, sources, tmp_path, capsys):
    """A new library whose import refused every file is not left behind (nor its -wal/-shm/-journal),
    and a deleted library's manifest is where it was; an existing library, even an empty one, stays."""
    from engine.cli import main

    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "garbage.bvh").write_text("not a motion\n")
    (bad / "zip.vmd").write_bytes(b"PK\x03\x04" + bytes(200))
    (bad / "cut.bvh").write_text(Path(sources[0]).read_text()[:300])
    lib_dir = tmp_path / "libs"
    lib_dir.mkdir()
    path = lib_dir / "motions.sqlite"
    assert main(["library", "import", str(bad), "--db", str(path)]) == 1
    err = capsys.readouterr().err
    assert sorted(p.name for p in lib_dir.iterdir()) == []
    assert err.count("refused: ") == 3 and "0 imported" in err and "no library was made" in err, err

    # The manifest of a library that was deleted: a new one is made in its place and given up.
    shutil.copy2(manifest_path(healthy[0]), manifest_path(path))
    before = _listing(lib_dir)
    assert main(["library", "import", str(bad), "--db", str(path)]) == 1
    capsys.readouterr()
    assert _listing(lib_dir) == before and known_sources(path)

    # An existing library, though empty, is the user's: kept as it was.
    manifest_path(path).unlink()
    Library.open(path).close()
    before = _listing(lib_dir)
    assert main(["library", "import", str(bad), "--db", str(path)]) == 1
    assert "library has 0 segments" in capsys.readouterr().err
    assert _listing(lib_dir) == before


def test_a_new_library_another_connection_holds_is_not_discarded(tmp_path, monkeypatch):
    """Discarding an unused new library needs it to be alone: another Furitsuke that has it open
    may be about to store a take in it."""
    monkeypatch.setattr(L, "OPEN_TIMEOUT", 0.2)
    path = tmp_path / "motions.sqlite"
    first = Library.open(path)
    other = Library.open(path)
    assert first.created and not other.created
    assert first.close_discarding_if_unused() is False and path.exists()
    assert other.close_discarding_if_unused() is False and path.exists()  # it did not make the file
    again = Library.open(path)
    assert len(again) == 0 and not again.created
    again.close()


def test_an_empty_folder_is_refused_by_the_cli_as_the_editor_says_it(tmp_path, capsys):
    """`library import EMPTYDIR --db NEW` says what the editor says, exits non-zero and makes nothing
    (it used to print "0 imported" and exit 0); a folder of other files is the same."""
    from engine.cli import main

    for name, files in (("empty", []), ("others", ["notes.txt", "song.ogg"])):
        folder = tmp_path / name
        folder.mkdir()
        for f in files:
            (folder / f).write_text("x")
        db = tmp_path / f"{name}.sqlite"
        assert main(["library", "import", str(folder), "--db", str(db)]) == 1
        err = capsys.readouterr().err
        assert err.strip() == f"furitsuke: no motion files (BVH, VMD) in {folder}", err
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["empty", "others"][: 1 + (name == "others")])
