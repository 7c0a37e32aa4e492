"""Bad project files for tests/test_robust_project.py, made by this script.

``python tests/data/bad/project/make_corpus.py`` writes every case in
``CASES`` that is small enough to keep in the repository next to this file
(the test checks that the committed files equal what this script makes);
``BIG`` cases are only made in memory by the test.

Each case: file name -> (bytes, a fragment the refusal message must contain).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def project(**fields) -> dict:
    """A small, valid version-2 project (no song, no library) with ``fields`` replaced."""
    d = {"format": "furitsuke-project", "schema_version": 2, "song": None, "library": None,
         "grid": {"bpm": None, "first_downbeat": None}, "settings": {"rho": 0.5, "music_weight": 1.0, "fps": 30},
         "bars": [{"segment": 3, "locked": True, "origin": "user"}, {"segment": None, "locked": False, "origin": None}],
         "sessions": {}, "dance": {"generated": False}}
    d.update(fields)
    return d


def js(d) -> bytes:
    return (json.dumps(d, indent=1) + "\n").encode("utf-8")


GOOD = js(project())

CASES: dict[str, tuple[bytes, str]] = {
    "empty.furitsuke": (b"", "the file is empty"),
    "whitespace.furitsuke": (b"  \n\n \t\n", "the file is empty"),
    "truncated.furitsuke": (GOOD[: len(GOOD) // 2], "cut short"),
    "not_json.furitsuke": (b"{not json at all", "not valid JSON"),
    "binary.furitsuke": (bytes(range(256)) * 4, "binary data"),
    "latin1.furitsuke": ('{"format": "furitsuke-project", "name": "caf\u00e9"}'.encode("latin-1"), "not UTF-8"),
    "json_list.furitsuke": (b"[1, 2, 3]\n", "not a Furitsuke project"),
    "json_string.furitsuke": (b"\"furitsuke-project\"\n", "not a Furitsuke project"),
    "json_null.furitsuke": (b"null\n", "not a Furitsuke project"),
    "other_format.furitsuke": (js({"format": "something-else", "schema_version": 2}), "not a Furitsuke project"),
    "deep_nesting.furitsuke": (b"[" * 5000 + b"]" * 5000, "nested too deeply"),
    "schema_text.furitsuke": (js(project(schema_version="2")), "invalid schema_version"),
    "schema_bool.furitsuke": (js(project(schema_version=True)), "invalid schema_version"),
    "schema_zero.furitsuke": (js(project(schema_version=0)), "invalid schema_version"),
    "schema_newer.furitsuke": (js(project(schema_version=99)), "written by a newer Furitsuke"),
    "schema_huge.furitsuke": (js(project(schema_version=10 ** 30)), "written by a newer Furitsuke"),
    "v1_assignments_number.furitsuke": (js({"format": "furitsuke-project", "schema_version": 1, "assignments": 5}),
                                        "'assignments' must be a list"),
    "bars_text.furitsuke": (js(project(bars="abc")), "'bars' must be a list"),
    "bars_numbers.furitsuke": (js(project(bars=[1, 2])), "bar 1 must be an object"),
    "bar_segment_text.furitsuke": (js(project(bars=[{"segment": "abc"}])), "bar 1's segment must be a move id"),
    "bar_segment_float.furitsuke": (js(project(bars=[{"segment": 2.5}])), "bar 1's segment must be a move id"),
    "bar_segment_bool.furitsuke": (js(project(bars=[{"segment": True}])), "bar 1's segment must be a move id"),
    "bar_segment_negative.furitsuke": (js(project(bars=[{"segment": -4}])), "bar 1's segment must be a move id"),
    "bar_segment_huge.furitsuke": (js(project(bars=[{"segment": 10 ** 30}])), "31-digit number"),
    "bar_segment_5000_digits.furitsuke": (b'{"format": "furitsuke-project", "schema_version": 2, "bars": [{"segment": 1'
                                          + b"0" * 5000 + b"}]}", "thousands of digits long"),
    "bar_locked_text.furitsuke": (js(project(bars=[{"segment": 3, "locked": "yes"}])), "'locked' must be true or false"),
    "bar_origin_unknown.furitsuke": (js(project(bars=[{"segment": 3, "origin": "robot"}])), "origin must be"),
    "song_path_number.furitsuke": (js(project(song={"path": 5})), "the song path must be a file path"),
    "song_text.furitsuke": (js(project(song="song.ogg")), "the song entry must be an object"),
    "song_path_nul.furitsuke": (js(project(song={"path": "so\u0000ng.ogg"})), "not a usable file path"),
    "library_path_list.furitsuke": (js(project(library={"path": ["a.sqlite"]})), "the library path must be a file path"),
    "grid_bpm_text.furitsuke": (js(project(grid={"bpm": "fast"})), "the grid's bpm must be a number"),
    "grid_bpm_huge.furitsuke": (js(project(grid={"bpm": 1e300})), "the grid's bpm must be a number from 20 to 400"),
    "grid_bpm_infinite.furitsuke": (b'{"format": "furitsuke-project", "schema_version": 2, "grid": {"bpm": 1e999}}',
                                    "the grid's bpm must be a number"),
    "grid_bpm_nan.furitsuke": (b'{"format": "furitsuke-project", "schema_version": 2, "grid": {"bpm": NaN}}',
                               "the grid's bpm must be a number"),
    "grid_downbeat_negative.furitsuke": (js(project(grid={"first_downbeat": -1.0})), "first_downbeat must be a number"),
    "settings_rho_text.furitsuke": (js(project(settings={"rho": "high"})), "the setting rho must be a number"),
    "settings_fps_fraction.furitsuke": (js(project(settings={"fps": 29.97})), "fps must be a whole number"),
    "settings_list.furitsuke": (js(project(settings=[0.5])), "the settings must be an object"),
    "sessions_list.furitsuke": (js(project(sessions=[1])), "'sessions' must be an object"),
    "session_key_text.furitsuke": (js(project(sessions={"first": {}})), "is not for a bar number"),
    "session_not_session.furitsuke": (js(project(sessions={"0": {"session": {"x": 1}, "page": [1]}})),
                                      "is not a search session"),
    "session_page_text.furitsuke": (js(project(sessions={"0": {"session": {"format": "furitsuke-search-session"},
                                                               "page": ["a"]}})), "page entry 1 must be a move id"),
    "dance_generated_text.furitsuke": (js(project(dance={"generated": "yes"})), "'generated' must be true or false"),
    "dance_assignments_nulls.furitsuke": (js(project(dance={"generated": True, "assignments": [1, None]})),
                                          "the dance's assignments entry 2 must be a move id"),
    "demo_text.furitsuke": (js(project(demo="yes")), "'demo' must be true or false"),
}

# Made in memory only (too big to keep in the repository).
BIG: dict[str, tuple[bytes, str]] = {
    "too_many_bars.furitsuke": (b'{"format": "furitsuke-project", "schema_version": 2, "bars": ['
                                + b",".join([b"{}"] * 100_001) + b"]}", "100001 bars"),
}


def write(folder: Path = HERE) -> list[Path]:
    out = []
    for name, (data, _) in CASES.items():
        p = folder / name
        p.write_bytes(data)
        out.append(p)
    return out


if __name__ == "__main__":
    for p in write(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE):
        print(p)
