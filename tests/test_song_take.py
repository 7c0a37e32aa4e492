"""A take that comes with its song (``library import TAKE --song SONG [--offset S]``,
engine.library.song_take): the offset found from the motion, the cut on the song's bars,
recorded so that a rebuild cuts the same, and a bad song refused in one line."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from engine.cli import main
from engine.demo.synth import write_wav
from engine.formats.bvh import write_bvh
from engine.library.store import Library
from engine.motion import quat
from engine.motion.skeleton import CANONICAL, CANONICAL_HIP_HEIGHT, Motion
from engine.music.song import Song

from test_motion_beats import _swing_and_bend

FPS = 60.0
SR = 22050


def click_song(path: Path, seconds: float = 40.0, seed: int = 0) -> Path:
    """A drum track whose tempo drifts (104-128 BPM, so no two stretches of it are alike),
    a low kick on every downbeat and a click on the other beats."""
    rng = np.random.default_rng(seed)
    t, beats = 0.5, []
    while t < seconds - 0.5:
        beats.append(t)
        t += 60.0 / (116.0 + 12.0 * np.sin(2 * np.pi * t / 17.0))
    out = np.zeros(int(seconds * SR))
    n = int(0.12 * SR)
    tt = np.arange(n) / SR
    kick = np.sin(2 * np.pi * 60.0 * tt * (1.0 + 2.0 * np.exp(-tt * 40))) * np.exp(-tt * 25)
    click = rng.normal(0, 1, n) * np.exp(-tt * 90)
    for i, b in enumerate(beats):
        a = int(b * SR)
        m = min(n, len(out) - a)
        out[a:a + m] += (0.9 * kick if i % 4 == 0 else 0.35 * click)[:m]
    out += rng.normal(0, 0.002, len(out))
    return write_wav(path, (out / np.abs(out).max() * 0.8)[:, None], SR)


def take_on_beats(beats, offset: float, start: float, seconds: float, fps: float = FPS) -> Motion:
    """A canonical dance whose speed minima fall on the song's ``beats`` (s): its frame 0
    is song time ``offset``; it covers song times ``start … start + seconds`` (frames before
    ``start - offset`` stand still). Arms swing between beats, knees bend every other beat."""
    F = int(round((start - offset + seconds) * fps))
    song_t = np.arange(F) / fps + offset
    phase = np.interp(song_t, beats, np.arange(len(beats)))  # beat count at each frame
    moving = (song_t >= start) & (song_t <= start + seconds)
    p0 = np.interp(start, beats, np.arange(len(beats)))
    phase = np.where(moving, phase, p0 if start > song_t[0] else phase)
    swing = 0.6 * np.cos(np.pi * phase)
    knee = 0.2 * (1.0 - np.cos(np.pi * phase / 2.0))
    rot = _swing_and_bend(F, swing, knee)
    rot = quat.normalize(rot + np.random.default_rng(3).normal(0.0, 0.0005, rot.shape))
    root = np.zeros((F, 3))
    root[:, 1] = CANONICAL_HIP_HEIGHT - 0.05 * knee
    return Motion(skeleton=CANONICAL, root_pos=root, local_rot=rot, fps=fps)


def _manifest(db) -> list[dict]:
    return json.loads(Path(str(db) + ".sources.json").read_text())["sources"]


def _starts(db) -> list[int]:
    with Library.open(db) as lib:
        return sorted(s.start_frame for s in lib.segments if not s.mirrored)


def _check_cut_on_the_songs_bars(tmp_path, song_path, offset, start, seconds, capsys, unique=True):
    song = Song.load(song_path)
    take = tmp_path / "dance.bvh"
    write_bvh(take, take_on_beats(song.beats, offset, start, seconds), scale=100.0)
    db = tmp_path / "lib.sqlite"
    assert main(["library", "import", str(take), "--song", str(song_path), "--db", str(db)]) == 0
    err = capsys.readouterr().err
    (entry,) = _manifest(db)
    assert entry["song"] == str(Path(song_path).resolve()) and entry["song_sha256"] == song.sha256
    assert entry["offset"] == pytest.approx(offset, abs=0.02), entry  # within 20 ms (about one frame)
    assert entry["offset_given"] is False and (entry["offset_rival"] is None or not unique), err
    # The segments start on the song's downbeats, mapped into the take's frames.
    starts = _starts(db)
    downbeats = [round((d - offset) * FPS) for d in song.bar_beats[:, 0]]
    assert len(starts) >= 3
    assert all(min(abs(s - d) for d in downbeats) <= 1 for s in starts), (starts, downbeats)
    # The listing says where in the song the take was cut.
    assert "cut on its song" in err and f"at {entry['offset']:.3f} s (found)" in err, err
    return db, song


def test_a_take_with_its_generated_song_is_cut_on_the_songs_bars(tmp_path, capsys):
    song = click_song(tmp_path / "song.wav")
    db, s = _check_cut_on_the_songs_bars(tmp_path, song, offset=3.217, start=6.0, seconds=20.0, capsys=capsys)
    # A rebuild cuts the same: the song and offset recorded are used again.
    before = _starts(db)
    assert main(["library", "rebuild", str(db)]) == 0
    assert _starts(db) == before
    (entry,) = _manifest(db)
    assert entry["offset"] == pytest.approx(3.217, abs=0.02)


def test_an_offset_given_is_used_as_given(tmp_path, capsys):
    song_path = click_song(tmp_path / "song.wav", seed=1)
    song = Song.load(song_path)
    take = tmp_path / "dance.bvh"
    write_bvh(take, take_on_beats(song.beats, 2.0, 4.0, 16.0), scale=100.0)
    db = tmp_path / "lib.sqlite"
    assert main(["library", "import", str(take), "--song", str(song_path), "--offset", "2.5", "--db", str(db)]) == 0
    (entry,) = _manifest(db)
    assert entry["offset"] == 2.5 and entry["offset_given"] is True
    downbeats = [round((d - 2.5) * FPS) for d in song.bar_beats[:, 0]]
    assert set(_starts(db)) <= set(downbeats)
    assert "at 2.500 s (given)" in capsys.readouterr().err


@pytest.mark.realdata
@pytest.mark.parametrize("name, unique", [("space-flight.mp3", True), ("tech-rave.mp3", False)])
def test_a_take_danced_to_a_shared_song_finds_its_offset(tmp_path, music_dir, capsys, name, unique):
    # tech-rave repeats itself 11.6 s later, beat for beat, within a 24 s take's reach: the
    # right offset still wins, and the listing says the other fits almost as well.
    _check_cut_on_the_songs_bars(tmp_path, music_dir / name, offset=7.41, start=12.0, seconds=24.0,
                                 capsys=capsys, unique=unique)


def test_a_bad_song_is_one_line_naming_it_and_nothing_is_written(tmp_path, capsys):
    from test_library import _write_take

    take = _write_take(tmp_path / "a.bvh", 120.0)
    bad = tmp_path / "song.wav"
    bad.write_text("not a song\n")
    db = tmp_path / "lib.sqlite"
    assert main(["library", "import", str(take), "--song", str(bad), "--db", str(db)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(bad) in err[0], err
    assert not db.exists() and not Path(str(db) + ".sources.json").exists()
    # Into an existing library: nothing changes either.
    assert main(["library", "import", str(take), "--db", str(db)]) == 0
    before = Path(str(db) + ".sources.json").read_text()
    assert main(["library", "import", str(take), "--song", str(bad), "--db", str(db)]) == 1
    assert Path(str(db) + ".sources.json").read_text() == before


def test_offset_without_song_is_refused(tmp_path, capsys):
    from test_library import _write_take

    take = _write_take(tmp_path / "a.bvh", 120.0)
    assert main(["library", "import", str(take), "--offset", "1", "--db", str(tmp_path / "l.sqlite")]) == 2
    assert "--offset needs --song" in capsys.readouterr().err
