"""The ``realdata`` marker is checked, not trusted: a test that reads the real data folder
without it fails (tests/conftest.py's audit hook), so ``-m "not realdata"`` really reads none."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parent

PROBES = '''
import subprocess, sys
import pytest
from conftest import DATA_DIR

def test_opens_a_song_unmarked():
    (DATA_DIR / "music" / "a.ogg").read_bytes()

def test_lists_the_motions_unmarked():
    list((DATA_DIR / "motions").glob("*.bvh"))

def test_hands_a_child_a_real_file_unmarked():
    subprocess.run([sys.executable, "-c", "pass", str(DATA_DIR / "music" / "a.ogg")], check=True)

def test_a_fixture_lists_the_motions_unmarked(motions_dir):
    pass

@pytest.fixture
def motion_names(motions_dir):
    return [p.name for p in motions_dir.iterdir()]

def test_reads_through_a_fixture_unmarked(motion_names):
    assert motion_names

@pytest.mark.realdata
def test_opens_a_song_marked():
    (DATA_DIR / "music" / "a.ogg").read_bytes()

@pytest.mark.realdata
def test_reads_through_a_fixture_marked(motion_names):
    assert motion_names

def test_reads_nothing_real(tmp_path):
    (tmp_path / "x").write_text("x")
    assert (tmp_path / "x").read_text() == "x"
'''


def test_a_test_reading_real_data_without_the_marker_fails(tmp_path):
    data = tmp_path / "data"
    (data / "music").mkdir(parents=True)
    (data / "motions").mkdir()
    (data / "music" / "a.ogg").write_bytes(b"OggS")
    (data / "motions" / "a.bvh").write_text("HIERARCHY\n")
    probe = tmp_path / "probe" / "test_probe.py"
    probe.parent.mkdir()
    probe.write_text(PROBES, encoding="utf-8")
    env = dict(os.environ, FURITSUKE_DATA=str(data), PYTHONPATH=os.pathsep.join([str(TESTS), str(TESTS.parent)]))
    out = subprocess.run([sys.executable, "-m", "pytest", "-p", "conftest", "-p", "no:cacheprovider", "-n", "0",
                          "-q", "-rA", str(probe)], cwd=str(tmp_path), env=env, capture_output=True, text=True,
                         timeout=300)
    lines = out.stdout.splitlines()

    def outcome(name):
        return next((line.split()[0] for line in lines if line.split()[1:2] and line.split()[1].endswith(f"::{name}")
                     and line.split()[0] in ("PASSED", "FAILED", "ERROR")), None)

    for name in ("test_opens_a_song_unmarked", "test_lists_the_motions_unmarked",
                 "test_hands_a_child_a_real_file_unmarked", "test_reads_through_a_fixture_unmarked"):
        assert outcome(name) in ("FAILED", "ERROR"), f"{name}: {outcome(name)}\n{out.stdout[-3000:]}{out.stderr[-2000:]}"
    for name in ("test_opens_a_song_marked", "test_reads_through_a_fixture_marked", "test_reads_nothing_real",
                 "test_a_fixture_lists_the_motions_unmarked"):  # a fixture that only names the folder reads nothing
        assert outcome(name) == "PASSED", f"{name}: {outcome(name)}\n{out.stdout[-3000:]}{out.stderr[-2000:]}"
    assert "reads real data without @pytest.mark.realdata" in out.stdout
