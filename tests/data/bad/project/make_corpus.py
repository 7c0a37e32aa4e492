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


def group_project(n: int = 2, **fields) -> dict:
    """A small, valid version-4 project of ``n`` dancers (two bars each) with ``fields`` replaced."""
    d = project(schema_version=4)
    bars, sessions, dance = d.pop("bars"), d.pop("sessions"), d.pop("dance")
    d["dancers"] = [{"name": f"D{i + 1}", "colour": "#e69f00", "bars": bars, "sessions": sessions, "dance": dance}
                    for i in range(n)]
    d["group"] = {}
    d.update(fields)
    return d


def dancers(*changes) -> list:
    """The two dancers of ``group_project`` with ``changes`` (one dict per dancer) made to them."""
    base = group_project()["dancers"]
    return [dict(x, **c) for x, c in zip(base, changes + ({},) * (len(base) - len(changes)))]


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
    # schema 4: the dancers and the group
    "v4_no_dancers.furitsuke": (js(project(schema_version=4)), "it has no dancers"),
    "dancers_text.furitsuke": (js(group_project(dancers="D1")), "'dancers' must be a list"),
    "dancers_none.furitsuke": (js(group_project(dancers=[])), "it has 0 dancers (1 to 6)"),
    "dancers_seven.furitsuke": (js(group_project(7)), "it has 7 dancers (1 to 6)"),
    "dancer_not_object.furitsuke": (js(group_project(dancers=["D1"])), "dancer 1 must be an object"),
    "dancer_name_empty.furitsuke": (js(group_project(dancers=dancers({"name": " "}))), "dancer 1's name must be text"),
    "dancer_name_long.furitsuke": (js(group_project(dancers=dancers({}, {"name": "x" * 41}))),
                                   "dancer 2's name must be 1 to 40 printable characters"),
    "dancer_names_twice.furitsuke": (js(group_project(dancers=dancers({}, {"name": "D1"}))),
                                     "dancer 2's name \"D1\" is another dancer's too"),
    "dancer_colour_word.furitsuke": (js(group_project(dancers=dancers({"colour": "red"}))),
                                     "dancer 1's colour must be \"#rrggbb\""),
    "dancer_bar_text.furitsuke": (js(group_project(dancers=dancers({}, {"bars": [{"segment": "abc"}]}))),
                                  "dancer 2 (D2): bar 1's segment must be a move id"),
    "group_list.furitsuke": (js(group_project(group=[])), "'group' must be an object"),
    "group_mode_outside.furitsuke": (js(group_project(group={"modes": [{"first": 0, "last": 2, "mode": "unison"}]})),
                                     "the group's mode 1's last bar must be a bar of the song (0 to 1)"),
    "group_mode_backwards.furitsuke": (js(group_project(group={"modes": [{"first": 1, "last": 0, "mode": "own"}]})),
                                       "ends (bar 1) before it starts (bar 2)"),
    "group_mode_unknown.furitsuke": (js(group_project(group={"modes": [{"first": 0, "last": 1, "mode": "solo"}]})),
                                     "must be one of own, unison, mirror, canon"),
    "group_mode_dancer.furitsuke": (js(group_project(group={"modes": [{"first": 0, "last": 1, "mode": "unison",
                                                                       "dancers": [0, 2]}]})),
                                    "dancers entry 2 must be a dancer's index (0 to 1)"),
    "group_canon_counts.furitsuke": (js(group_project(group={"modes": [{"first": 0, "last": 1, "mode": "canon",
                                                                        "canon_counts": 3}]})),
                                     "canon_counts must be 1, 2 or 4"),
    "group_mirror_outsider.furitsuke": (js(group_project(3, group={"modes": [{"first": 0, "last": 1, "mode": "mirror",
                                                                              "dancers": [0, 1], "mirrored": [2]}]})),
                                        "mirrors a dancer it does not have"),
    "group_formation_spots.furitsuke": (js(group_project(group={"formations": [{"bar": 0, "spots": [[0, 0, 0]]}]})),
                                        "must have one spot per dancer (2), not 1"),
    "group_formation_far.furitsuke": (js(group_project(group={"formations": [{"bar": 0, "spots": [[0, 0, 0],
                                                                                                 [500, 0, 0]]}]})),
                                      "spot 2 x must be a number from -100 to 100"),
    "group_formations_one_bar.furitsuke": (js(group_project(group={"formations": [{"bar": 1, "spots": [[0, 0, 0]] * 2}]
                                                                   * 2})), "two formations on one bar"),
    "group_contact_self.furitsuke": (js(group_project(group={"contacts": [[1, 1]]})), "names a dancer twice"),
    "group_stage_channel.furitsuke": (js(group_project(group={"stage_channel": "hips"})),
                                      "stage_channel must be one of all_parents, center"),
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
