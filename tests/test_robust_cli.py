"""The command line on bad input: one line naming the file and the problem,
a non-zero exit status, no traceback, and nothing already on disk changed.

Exit statuses (engine/cli/__init__.py): 1 an input refused, 2 bad arguments,
3 an internal error (the traceback goes to crash.log in the user's data folder).
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from engine import cli
from engine.demo.bundle import ensure_demo

REPO = Path(__file__).resolve().parents[1]
GARBAGE = b"\x00\x01garbage\xff\xfe" * 8


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    return ensure_demo(tmp_path_factory.mktemp("cli-demo"))


@pytest.fixture
def bad(tmp_path):
    """Garbage under every extension a command might be given."""
    for name in ("g.bvh", "g.vmd", "g.wav", "g.sqlite", "g.flac"):
        (tmp_path / name).write_bytes(GARBAGE)
    return tmp_path


def _run(capsys, argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _one_line_naming(err: str, name: str):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    # a library command may add one hint line saying how to rebuild the library
    if len(lines) == 2 and lines[1].startswith("run `furitsuke library rebuild"):
        lines = lines[:1]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert name in lines[0], lines[0]
    return lines[0]


# (id, argv with {bad}/{demo_*} placeholders, the file the message must name)
CASES = [
    ("library-info-garbage", ["library", "info", "--db", "{bad}/g.sqlite"], "g.sqlite"),
    ("library-info-missing", ["library", "info", "--db", "{bad}/nope.sqlite"], "nope.sqlite"),
    ("library-segments-folder", ["library", "segments", "--db", "{bad}"], "{bad}"),
    ("song-garbage", ["song", "analyze", "{bad}/g.wav"], "g.wav"),
    ("song-missing", ["song", "analyze", "{bad}/missing.flac"], "missing.flac"),
    ("song-bad-tempo", ["song", "analyze", "{demo_song}", "--bpm", "-5"], "demo_song.wav"),
    ("generate-garbage-library", ["generate", "--db", "{bad}/g.sqlite", "--song", "{demo_song}", "--out", "{bad}/o.bvh"], "g.sqlite"),
    ("generate-garbage-song", ["generate", "--db", "{demo_lib}", "--song", "{bad}/g.flac", "--out", "{bad}/o.bvh"], "g.flac"),
    ("generate-out-missing-folder", ["generate", "--db", "{demo_lib}", "--song", "{demo_song}", "--out", "{bad}/no/such/o.bvh"], "o.bvh"),
    ("generate-out-is-folder", ["generate", "--db", "{demo_lib}", "--song", "{demo_song}", "--out", "{bad}"], "{bad}"),
    ("evaluate-garbage-dance", ["evaluate", "{bad}/g.bvh", "--song", "{demo_song}"], "g.bvh"),
    ("export-garbage-vmd", ["export", "{bad}/g.vmd", "-o", "{bad}/o.vrma"], "g.vmd"),
    ("export-garbage-bvh", ["export", "{bad}/g.bvh", "-o", "{bad}/o.vmd"], "g.bvh"),
    ("export-missing-input", ["export", "{bad}/missing.vmd", "-o", "{bad}/o.bvh"], "missing.vmd"),
    ("export-unknown-take", ["export", "--db", "{demo_lib}", "--take", "nope.bvh", "-o", "{bad}/o.bvh"], "demo.sqlite"),
    ("export-garbage-library", ["export", "--db", "{bad}/g.sqlite", "--take", "1", "-o", "{bad}/o.bvh"], "g.sqlite"),
    ("export-missing-library", ["export", "--db", "{bad}/nope.sqlite", "--take", "1", "-o", "{bad}/o.bvh"], "nope.sqlite"),
    ("figure4-garbage-library", ["experiment", "figure4", "--db", "{bad}/g.sqlite", "--song", "{demo_song}"], "g.sqlite"),
    ("connectivity-garbage-song", ["experiment", "connectivity", "--db", "{demo_lib}", "--song", "{bad}/g.wav"], "g.wav"),
]


@pytest.mark.parametrize("argv,name", [pytest.param(*c[1:], id=c[0]) for c in CASES])
def test_bad_input_is_one_line_and_exit_1(capsys, bad, demo, argv, name):
    subst = {"{bad}": str(bad), "{demo_song}": str(demo.song_path), "{demo_lib}": str(demo.library_path)}

    def fill(s):
        for k, v in subst.items():
            s = s.replace(k, v)
        return s

    before = {p.name: p.read_bytes() for p in bad.iterdir() if p.is_file()}
    code, _, err = _run(capsys, [fill(a) for a in argv])
    assert code == 1, err
    line = _one_line_naming(err, fill(name))
    assert line.startswith("furitsuke: ")
    after = {p.name: p.read_bytes() for p in bad.iterdir() if p.is_file()}
    assert after == before  # nothing written, nothing half-written, nothing removed


def test_import_refuses_each_bad_file_on_its_own_line(capsys, bad):
    (bad / "also.bvh").write_text("HIERARCHY\nROOT Hips\n{\n", encoding="utf-8")
    code, out, err = _run(capsys, ["library", "import", bad / "g.bvh", bad / "also.bvh", "--db", bad / "lib.sqlite"])
    assert code == 1
    refused = [ln for ln in (out + err).splitlines() if ln.startswith("refused:")]
    assert len(refused) == 2 and "Traceback" not in out + err
    assert any("g.bvh" in ln for ln in refused) and any("also.bvh" in ln for ln in refused)


def test_bad_arguments_are_one_line_and_exit_2(capsys, demo, tmp_path):
    code, _, err = _run(capsys, ["generate", "--db", demo.library_path, "--song", demo.song_path,
                                 "--out", tmp_path / "o.bvh", "--set", "zz"])
    assert code == 2
    _one_line_naming(err, "--set")
    assert not (tmp_path / "o.bvh").exists()


def test_an_internal_error_is_one_line_exit_3_and_logged(capsys, monkeypatch, tmp_path, demo):
    from engine.music import song as song_mod

    home = tmp_path / "home"
    monkeypatch.setenv("FURITSUKE_HOME", str(home))

    def broken(*a, **k):
        raise ZeroDivisionError("a bug we did not foresee")

    monkeypatch.setattr(song_mod.Song, "load", broken)
    code, _, err = _run(capsys, ["song", "analyze", demo.song_path])
    assert code == 3, err
    line = _one_line_naming(err, "ZeroDivisionError")
    assert "internal error" in line and "crash.log" in line
    log = (home / "crash.log").read_text(encoding="utf-8")
    assert "Traceback" in log and "a bug we did not foresee" in log


def test_the_real_process_prints_no_traceback(bad):
    env = dict(os.environ, PYTHONPATH=str(REPO), FURITSUKE_HOME=str(bad / "home"))
    r = subprocess.run([sys.executable, "-m", "engine", "song", "analyze", str(bad / "g.wav")],
                       capture_output=True, text=True, env=env, cwd=str(bad), timeout=120)
    assert r.returncode == 1
    assert r.stdout == ""
    _one_line_naming(r.stderr, "g.wav")
