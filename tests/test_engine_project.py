"""``engine.project`` without Qt: a project's dance rebuilt on its beat grid, and refused with the file named.

The editor-side check (the window's dance equals ``furitsuke export``'s bit for
bit) is tests/test_project_dance.py; these run headless on a click track.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from engine import project as project_file
from engine.errors import InputError

from test_compose import cli_env, click_song, library  # noqa: F401 (fixtures)


@pytest.fixture(scope="module")
def free_dance(library, click_song, cli_env):  # noqa: F811
    """The move of every bar of a dance generated on the click track as analysed (no grid)."""
    from engine.dance.compose import generate
    from engine.music.song import Song

    song = Song.load(click_song)
    return [int(s) for s in generate(library, song, {}, fps=30).assignments], song


def _project(tmp_path, library, click_song, assignments, changes=None):  # noqa: F811
    """A version-2 project of the click track and ``library`` saving ``assignments``, with ``changes``."""
    d = {"format": "furitsuke-project", "schema_version": 2,
         "song": {"path": str(click_song)}, "library": {"path": str(library.path)},
         "grid": {"bpm": None, "first_downbeat": None}, "settings": {"fps": 30, "music_weight": 0.5},
         "dance": {"generated": True, "assignments": assignments, "fps": 30}}
    d.update(changes or {})
    path = tmp_path / "p.furitsuke"
    path.write_text(json.dumps(d))
    return path


def test_the_dance_follows_the_project_s_beat_grid_edits(library, click_song, free_dance, tmp_path):  # noqa: F811
    assignments, song = free_dance
    bar2 = int(np.searchsorted(song.beats, song.bar_beats[1, 0] - 1e-9))  # bar 2's downbeat, as a beat index
    later = float(song.beats[bar2]) + 0.1
    plain = project_file.load_dance(_project(tmp_path, library, click_song, assignments))
    edited_path = _project(tmp_path, library, click_song, assignments,
                           {"grid": {"bpm": None, "first_downbeat": None,
                                     "edits": [{"op": "move", "beat": bar2, "time": later}]}})
    edited = project_file.load_dance(edited_path)
    assert plain.bar_start_frames[1] == round(float(song.bar_beats[1, 0]) * 30)
    assert edited.bar_start_frames[1] == round(later * 30)  # the edit is in the dance, not dropped
    assert list(edited.assignments) == assignments and edited.music_weight == 0.5
    assert not np.array_equal(plain.motion.root_pos, edited.motion.root_pos)
    # the same document, read and rebuilt step by step, gives the same frames
    d = project_file.read_project(edited_path)
    on_grid = project_file.song_on_grid(project_file.load_song(d, click_song), d["grid"])
    again = project_file.dance_from_project(project_file.dancer_document(d, 0), library, on_grid, path=edited_path)
    assert np.array_equal(again.motion.root_pos, edited.motion.root_pos)
    assert np.array_equal(again.motion.local_rot, edited.motion.local_rot)


def test_a_project_without_its_dance_or_its_files_is_refused_naming_it(library, click_song, free_dance,  # noqa: F811
                                                                        tmp_path):
    assignments, _ = free_dance
    cases = {
        "no generated dance": {"dance": {"generated": False}},
        f"the saved dance has {len(assignments) + 1} bars": {
            "dance": {"generated": True, "assignments": assignments + assignments[:1], "fps": 30}},
        "motion library": {"library": {"path": str(tmp_path / "gone.sqlite")}},
        "song": {"song": {"path": str(tmp_path / "gone.wav")}},
        "which the library": {"bars": [{"segment": 10 ** 6, "locked": True, "origin": "user"}]},
        "newer Furitsuke": {"schema_version": project_file.SCHEMA_VERSION + 1},
        "the grid's bpm": {"grid": {"bpm": "fast"}},
    }
    for words, changes in cases.items():
        path = _project(tmp_path, library, click_song, assignments, changes)
        before = path.read_bytes()
        with pytest.raises(InputError) as err:
            project_file.load_dance(path)
        assert str(err.value).startswith(f"{path}: ") and words in str(err.value), (words, str(err.value))
        assert path.read_bytes() == before
    assert not (tmp_path / "gone.sqlite").exists()  # refused before an empty library was made in its place


def test_the_files_are_found_relative_to_the_project_then_where_they_were(library, click_song,  # noqa: F811
                                                                          free_dance, tmp_path):
    import os

    assignments, _ = free_dance
    folder = tmp_path / "work"
    folder.mkdir()
    d = {"format": "furitsuke-project", "schema_version": project_file.SCHEMA_VERSION,
         "song": {"path": os.path.relpath(click_song, folder)},  # found beside the project
         "library": {"path": "moved/lib.sqlite", "abs_path": str(library.path)},  # found where it was
         "dancers": [{"name": "Dancer 1", "colour": "#e69f00",
                      "dance": {"generated": True, "assignments": assignments, "fps": 30}}]}
    project_file.write_json_atomic(folder / "p.furitsuke", d)
    assert [f.name for f in folder.iterdir()] == ["p.furitsuke"]  # no temporary file left beside it
    dance = project_file.load_dance(folder / "p.furitsuke")
    assert list(dance.assignments) == assignments and not (folder / "moved").exists()
