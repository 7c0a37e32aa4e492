"""``furitsuke generate``: fill a song's bars from a library and write the dance.

``furitsuke generate --db LIB --song SONG [--set BAR=SEGMENT_ID ...] [--music-weight λ]
[--fps N] [--seed S] [--grid GRID.json] --out DANCE.bvh|.vmd|.vrma|.glb|... [--json] [format options]``

``--out DANCE.furitsuke`` writes a project the editor opens and ``evaluate`` and ``export``
read; with ``--dancers N`` (2 to 6; ``--names A,B,C``) it holds a group, set up with the
editor's group edits made in the order given (:mod:`engine.cli.group_edits`): ``--mode
MODE[:K][@FIRST-LAST][/DANCERS]``, ``--formation PRESET[@BAR]`` (line, v, diagonal, circle,
rows; ``--spacing`` metres), ``--travel-counts N@BAR``, ``--contact A,B``, ``--hold-on-spot``,
``--stage-channel``, and ``--group-move`` (:mod:`engine.cli.group`). A group is only written as
a project; ``furitsuke group`` edits a saved one.

The format is chosen by ``--out``'s suffix among the format table's
(:mod:`engine.formats.table`; ``furitsuke export`` takes the same options); a
folder is refused as a folder, another suffix as a bad argument. BVH is written
in centimetres, as every BVH Furitsuke writes (``engine.formats.bvh.EXPORT_UNIT``).

Bars count from 0. Bad arguments (malformed ``--set``, an unknown segment id, a
bar outside the song, a bad frame rate) print one line on stderr and exit 2.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from engine.cli.export import add_export_options, check_options, export_options
from engine.cli.group import add_group_options, check_group_options, is_project_path, write_project
from engine.formats import table


def register(subparsers) -> None:
    p = subparsers.add_parser("generate", help="generate a dance for a song from a library")
    p.add_argument("--db", required=True, metavar="LIB.sqlite", help="library file")
    p.add_argument("--song", required=True, metavar="SONG", help="audio file")
    p.add_argument("--set", action="append", default=[], metavar="BAR=SEGMENT_ID",
                   help="lock bar BAR (from 0) to segment SEGMENT_ID; repeatable")
    p.add_argument("--music-weight", type=float, default=None, metavar="λ",
                   help="weight of the music-intensity match per bar (0 = the paper's method)")
    p.add_argument("--fps", type=float, default=30.0, help="output frame rate (default 30; 60 offered)")
    p.add_argument("--seed", type=int, default=0, help="breaks ties between equal-cost paths")
    p.add_argument("--bpm", type=float, default=None, help="override the song's tempo")
    p.add_argument("--first-downbeat", type=float, default=None, metavar="SECONDS",
                   help="override the song's first downbeat")
    p.add_argument("--grid", default=None, metavar="GRID.json",
                   help="beat-by-beat corrections of the song's grid (as in song analyze --grid)")
    p.add_argument("--out", required=True, metavar="DANCE.bvh",
                   help="where to write the dance, in the format its suffix names: "
                        + ", ".join(f"{f.suffix} ({f.name.upper()})" for f in table.writable())
                        + "; BVH in centimetres")
    add_export_options(p)
    add_group_options(p)
    p.add_argument("--json", action="store_true",
                   help="print {bars, fps, frames, total_cost, assignments: [{bar, segment, locked}]}")
    p.set_defaults(func=_generate)


def _usage_error(message: str) -> int:
    print(f"furitsuke generate: error: {message}", file=sys.stderr)
    return 2


def parse_sets(items) -> dict[int, int]:
    """``["3=17", ...]`` → ``{3: 17}``; ValueError with the offending item otherwise."""
    out = {}
    for item in items:
        bar, sep, seg = item.partition("=")
        try:
            if not sep:
                raise ValueError
            b, s = int(bar.strip()), int(seg.strip())
        except ValueError:
            raise ValueError(f"--set {item!r} is not BAR=SEGMENT_ID (two integers)") from None
        if b in out and out[b] != s:
            raise ValueError(f"bar {b} is set twice (--set {b}={out[b]} and --set {item})")
        out[b] = s
    return out


def _generate(args) -> int:
    from engine.dance.compose import DEFAULT_MUSIC_WEIGHT, generate
    from engine.errors import InputError
    from engine.library.store import Library
    from engine.music.song import Song
    from engine.cli.song import with_grid_file

    try:
        locked = parse_sets(args.set)
    except ValueError as err:
        return _usage_error(str(err))
    if Path(args.out).is_dir():
        raise InputError(args.out, "is a folder; give a file name for the dance ("
                         + ", ".join(table.writable_suffixes()) + ")")
    problem = check_group_options(args)
    if problem:
        return _usage_error(problem)
    project = is_project_path(args.out)
    found = None if project else table.for_path(args.out, table.writable())
    if found is None and not project:
        return _usage_error(f"--out {args.out!r}: the extension must be one of "
                            f"{', '.join(table.writable_suffixes())} or .furitsuke (a project)")
    fmt = None if project else found.name
    problem = None if project else check_options(args, fmt)
    if problem:
        return _usage_error(problem)
    if not (1.0 <= args.fps <= 240.0):
        return _usage_error(f"--fps {args.fps:g} is outside 1-240")
    if args.music_weight is not None and not (args.music_weight >= 0.0):
        return _usage_error(f"--music-weight {args.music_weight:g} must be >= 0")
    if not Path(args.db).is_file():
        raise InputError(args.db, "no such library file")
    song = with_grid_file(Song.load(args.song, bpm=args.bpm, first_downbeat=args.first_downbeat), args.grid)
    n_bars = len(song.bar_beats)
    with Library.open(args.db) as lib:
        known = set(int(i) for i in lib.ids)
        for bar, seg in sorted(locked.items()):
            if not (0 <= bar < n_bars):
                return _usage_error(f"--set {bar}={seg}: bar {bar} is outside the song (bars 0-{n_bars - 1})")
            if seg not in known:
                return _usage_error(f"--set {bar}={seg}: no segment {seg} in {args.db}")
        if len(lib) == 0:
            raise InputError(args.db, "the library has no segments")
        weight = DEFAULT_MUSIC_WEIGHT if args.music_weight is None else args.music_weight
        if project:
            return write_project(args, lib, song, locked, weight)
        dance = generate(lib, song, locked, music_weight=weight, fps=args.fps, seed=args.seed)
    table.export_motion(args.out, dance.motion, fmt, **export_options(args, fmt))
    if args.json:
        d = dance.to_json()
        json.dump({k: d[k] for k in ("bars", "fps", "frames", "total_cost", "assignments")}, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(f"{args.out}: {dance.motion.n_frames} frames at {dance.fps:g} fps, {len(dance.assignments)} bars, "
              f"cost {dance.total_cost:.3f}")
    return 0

