"""The beat grid beat by beat (engine.music.beat_grid) and ``--grid GRID.json`` on the command line."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from engine.music import beat_grid as bg
from engine.errors import InputError
from engine.music.song import Song

from test_song import beat_times, render, write

REPO = Path(__file__).resolve().parents[1]
BEATS = 1.0 + 0.5 * np.arange(40)  # 120 BPM from 1 s; bars from beat 0
DUR = 22.0


def test_move_insert_delete_one_beat():
    b, first = bg.apply_edits(BEATS, 0, [{"op": "move", "beat": 5, "time": 3.6}], DUR)
    assert b[5] == 3.6 and np.array_equal(np.delete(b, 5), np.delete(BEATS, 5)) and first == 0
    b, _ = bg.apply_edits(BEATS, 0, [{"op": "insert", "time": 3.25}], DUR)
    assert len(b) == 41 and 3.25 in b
    b, _ = bg.apply_edits(BEATS, 0, [{"op": "delete", "beat": 7}], DUR)
    assert len(b) == 39 and BEATS[7] not in b
    with pytest.raises(ValueError):  # a beat stays between its neighbours
        bg.apply_edits(BEATS, 0, [{"op": "move", "beat": 5, "time": 4.2}], DUR)


def test_bars_before_an_edit_keep_their_numbers():
    # Bars count from beat 4 (2.0 s); deleting beat 1 (before it) must not renumber the bars.
    b, first = bg.apply_edits(BEATS, 4, [{"op": "delete", "beat": 1}], DUR)
    assert b[first] == 3.0
    b, first = bg.apply_edits(BEATS, 4, [{"op": "delete", "beat": 4}], DUR)
    assert b[first] == BEATS[5]  # the downbeat deleted: the next beat is bar 0's


def test_tempo_section_from_bar_n_and_halve_double():
    b, first = bg.apply_edits(BEATS, 0, [{"op": "tempo", "bar": 3, "bpm": 100.0}], DUR)
    np.testing.assert_allclose(b[:12], BEATS[:12])
    np.testing.assert_allclose(np.diff(b[12:]), 0.6)
    assert b[12] == BEATS[12] and b[-1] < DUR
    d, _ = bg.apply_edits(BEATS, 0, [{"op": "scale", "factor": 2, "bar": 2}], DUR)
    np.testing.assert_allclose(d[:8], BEATS[:8])
    np.testing.assert_allclose(np.diff(d[8:]), 0.25)
    h, _ = bg.apply_edits(BEATS, 0, [{"op": "scale", "factor": 0.5}], DUR)
    np.testing.assert_allclose(h, BEATS[::2])
    back, _ = bg.apply_edits(h, 0, [{"op": "scale", "factor": 2}], DUR)
    np.testing.assert_allclose(back, BEATS[:-1])  # double after halve: the beats again


def test_grid_key_names_what_the_grid_changes():
    """Equal keys for grids that give the same song (an edit's fields in any order, no
    edits and empty edits), different keys as soon as an override or an edit differs."""
    move = {"op": "move", "beat": 5, "time": 3.6}
    g = {"bpm": 120.0, "first_downbeat": 1.0, "edits": [move]}
    assert bg.grid_key(g) == bg.grid_key({"edits": [dict(reversed(move.items()))], "first_downbeat": 1.0, "bpm": 120.0})
    assert bg.grid_key({}) == bg.grid_key({"bpm": None, "edits": []}) == (None, None, None)
    assert bg.grid_key(g) != bg.grid_key(dict(g, bpm=121.0))
    assert bg.grid_key(g) != bg.grid_key(dict(g, edits=[dict(move, time=3.7)]))
    assert bg.grid_key(g) != bg.grid_key(dict(g, edits=[move, move]))
    hash(bg.grid_key(g))  # a cache key


def test_tap_tempo_on_a_click_track(tmp_path):
    """8 taps, a human's timing (±15 ms), on a 123 BPM click track whose grid was given wrong."""
    clicks = beat_times(123, 123, 24.0, 0.8)
    song = Song.load(write(tmp_path / "clicks.wav", render(clicks, 24.0, "clicks")), cache_dir=False)
    wrong = song.with_grid(bpm=100.0)
    assert abs(wrong.tempo - 123) > 10
    rng = np.random.default_rng(3)
    taps = clicks[10:18] + rng.uniform(-0.015, 0.015, 8)
    fixed = bg.apply_grid(song, {"bpm": 100.0, "first_downbeat": None, "edits": [{"op": "taps", "times": list(taps)}]})
    assert fixed.tempo == pytest.approx(123.0, rel=0.01)
    after = fixed.beats[fixed.beats >= taps[0] - 0.1]
    near = np.abs(after[:, None] - clicks[None, :]).min(axis=1)
    assert np.max(near[:30]) < 0.020  # phase within 20 ms, 30 beats on
    assert fixed.bar_beats[0, 0] == pytest.approx(clicks[10], abs=0.02)  # the first tap is a downbeat
    with pytest.raises(InputError):
        bg.apply_grid(song, {"edits": [{"op": "taps", "times": list(taps[:5])}]})


def test_tap_tempo_ignores_a_missed_tap():
    t = 0.3 + 0.5 * np.array([0, 1, 2, 3, 5, 6, 7, 8, 9])  # beat 4 not tapped
    bpm, phase = bg.tap_tempo(t)
    assert bpm == pytest.approx(120.0, rel=1e-6) and phase == pytest.approx(0.3)


def test_grid_file_check(tmp_path):
    good = bg.empty_grid() | {"edits": [{"op": "move", "beat": 3, "time": 2.5}]}
    p = tmp_path / "g.json"
    p.write_text(json.dumps(good))
    assert bg.load_grid(p)["edits"] == good["edits"]
    for bad in ({"format": "x"}, good | {"version": 99}, good | {"edits": [{"op": "warp"}]},
                good | {"edits": [{"op": "move", "beat": "3", "time": 2.5}]}):
        p.write_text(json.dumps(bad))
        with pytest.raises(InputError) as err:
            bg.load_grid(p)
        assert "g.json" in str(err.value)


def test_cli_song_analyze_accepts_a_grid_and_agrees_with_the_engine(tmp_path):
    clicks = beat_times(120, 120, 20.0, 0.5)
    wav = write(tmp_path / "c.wav", render(clicks, 20.0, "clicks"))

    def analyze(*extra):
        out = subprocess.run([sys.executable, "-m", "engine", "song", "analyze", str(wav), "--json", "--no-cache",
                              *extra], capture_output=True, text=True, cwd=REPO, check=True)
        return json.loads(out.stdout)

    plain = analyze()
    grid = bg.empty_grid() | {"edits": [{"op": "move", "beat": 6, "time": plain["beats"][6] + 0.1},
                                        {"op": "tempo", "bar": 2, "bpm": 90.0}]}
    gp = tmp_path / "grid.json"
    gp.write_text(json.dumps(grid))
    edited = analyze("--grid", str(gp))
    assert edited["beats"][6] == pytest.approx(plain["beats"][6] + 0.1, abs=1e-3)
    later = np.diff(edited["bars"][3]["beats"])
    np.testing.assert_allclose(later, 60.0 / 90.0, atol=1e-3)
    # The editor's engine call gives the same grid as the command line.
    song = bg.apply_grid(Song.load(wav, cache_dir=False), bg.load_grid(gp))
    np.testing.assert_allclose(song.beats, edited["beats"], atol=1e-4)
