"""The group half of ``furitsuke generate``: ``--dancers N --formation F --mode M [--spacing S]``,
``--group-move ROUTINE:FIRST-LAST`` (takes captured together danced by the first dancers on those
bars, :mod:`engine.group.routine`), and ``--out DANCE.furitsuke``, a project the editor opens and
``evaluate`` and ``export`` read.

A project is written through the project reader's own writer (``engine.project.write_json_atomic``,
a temporary file renamed over the target), and read back through ``engine.project.parse_document``
before it is, so a file this command writes is one the editor accepts. ``--set`` locks the first
dancer's bars (the leader of the whole-song mode).
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from engine.group import MAX_DANCERS
from engine.group.modes import CANON_COUNTS, MODES
from engine.group.stage import DEFAULT_SPACING, PRESETS


def add_group_options(p) -> None:
    p.add_argument("--dancers", type=int, default=1, metavar="N",
                   help=f"dancers in the group, 1 to {MAX_DANCERS} (more than 1: --out must be a .furitsuke project)")
    p.add_argument("--formation", default="line", choices=tuple(PRESETS),
                   help="where the dancers stand, all song (default line)")
    p.add_argument("--spacing", type=float, default=DEFAULT_SPACING, metavar="METRES",
                   help=f"metres between neighbours in the formation (default {DEFAULT_SPACING:g})")
    p.add_argument("--mode", default="own", metavar="own|unison|mirror|canon:K",
                   help="how the dancers dance over the whole song: each their own moves, the leader's "
                        "(unison), every second one mirrored, or a canon K = 1, 2 or 4 counts apart")
    p.add_argument("--group-move", action="append", default=[], metavar="ROUTINE:FIRST-LAST",
                   help="a group move: the routine of the take whose file is named ROUTINE (its stem, e.g. "
                        "60_01_scaled) danced from its start on bars FIRST to LAST (from 0) by the first dancers, "
                        "one member each, at their captured places; repeatable")


def is_project_path(path) -> bool:
    from engine.project import SUFFIX

    return Path(path).suffix.lower() == SUFFIX


def check_group_options(args) -> str | None:
    """The problem with the group options, as one line, or None."""
    if not 1 <= args.dancers <= MAX_DANCERS:
        return f"--dancers {args.dancers}: a group has 1 to {MAX_DANCERS} dancers"
    name, _, k = args.mode.partition(":")
    if name not in MODES or (k and (name != "canon" or not k.isdigit() or int(k) not in CANON_COUNTS)):
        return (f"--mode {args.mode!r} is not one of own, unison, mirror, canon:K (K = "
                f"{', '.join(str(c) for c in CANON_COUNTS)})")
    if not 0.5 <= args.spacing <= 10.0:
        return f"--spacing {args.spacing:g} is outside 0.5-10 metres"
    try:
        moves = parse_group_moves(args.group_move)
    except ValueError as err:
        return str(err)
    if moves and args.dancers < 2:
        return "--group-move needs a group: give --dancers (at least the routine's members)"
    if args.dancers > 1 and not is_project_path(args.out):
        return (f"--out {args.out!r}: a group of {args.dancers} is written as a project (.furitsuke); "
                f"export its dancers with furitsuke export")
    return None


def parse_group_moves(items) -> list[tuple[str, int, int]]:
    """``["60_01_scaled:2-5", ...]`` → ``[("60_01_scaled", 2, 5)]``; ValueError naming the item otherwise."""
    out = []
    for item in items:
        stem, sep, bars = item.rpartition(":")
        first, dash, last = bars.partition("-")
        if not (sep and stem and dash and first.strip().isdigit() and last.strip().isdigit()) \
                or int(first) > int(last):
            raise ValueError(f"--group-move {item!r} is not ROUTINE:FIRST-LAST (a take's file stem, then two bars "
                             f"from 0, the first not after the last)")
        out.append((stem, int(first), int(last)))
    ranges = sorted((a, b) for _, a, b in out)
    for (a0, b0), (a1, b1) in zip(ranges, ranges[1:]):
        if a1 <= b0:
            raise ValueError(f"--group-move: bars {a0}-{b0} and {a1}-{b1} overlap")
    return out


def group_move_spans(moves, library, n_dancers: int, n_bars: int) -> list:
    """The group moves ``moves`` (:func:`parse_group_moves`) as routine spans on ``library``:
    each from its take's first move that every partner has too (``routine.first_moment``), on the
    first dancers; ValueError saying what does not fit."""
    from engine.group.routine import first_moment, group_move

    stems = {Path(t.path).stem: t for t in library.takes}
    out = []
    for stem, first, last in moves:
        take = stems.get(stem)
        if take is None:
            raise ValueError(f"--group-move {stem}: no take of the library has that file name")
        if last >= n_bars:
            raise ValueError(f"--group-move {stem}:{first}-{last}: the song has bars 0-{n_bars - 1}")
        try:
            span = group_move(library, first_moment(library, take.id), first, last)
        except ValueError as err:
            raise ValueError(f"--group-move {stem}:{first}-{last}: {err}") from None
        if len(span.dancers) > n_dancers:
            raise ValueError(f"--group-move {stem}: its routine has {len(span.dancers)} members, "
                             f"the group {n_dancers} dancers")
        out.append(span)
    return out


def _grid(args) -> dict:
    """The project's beat grid from ``--bpm``, ``--first-downbeat`` and ``--grid``."""
    grid = {}
    if args.grid is not None:
        from engine.music.beat_grid import load_grid

        grid = dict(load_grid(args.grid))
    for key, value in (("bpm", args.bpm), ("first_downbeat", args.first_downbeat)):
        if value is not None:
            grid[key] = value
    return {k: grid.get(k) for k in ("bpm", "first_downbeat")} | ({"edits": grid["edits"]} if grid.get("edits")
                                                                   else {})


def _ref(path, out, **more) -> dict:
    from engine.project import relative_to_project

    return {"path": relative_to_project(path, out), "abs_path": os.path.abspath(path), **more}


def write_project(args, library, song, locked: dict, music_weight: float) -> int:
    """Generate the group (one dancer too) and write it to ``args.out`` as a project."""
    from engine.group.group import generate_group
    from engine.group.modes import whole_song
    from engine.group.project import group_entries
    from engine.group.stage import Formation, preset
    from engine.project import FORMAT, SCHEMA_VERSION, parse_document, write_json_atomic

    n_bars = len(song.bar_beats)
    try:
        moves = group_move_spans(parse_group_moves(args.group_move), library, args.dancers, n_bars)
    except ValueError as err:
        print(f"furitsuke generate: error: {err}", file=sys.stderr)
        return 2
    formations = [Formation(0, preset(args.formation, args.dancers, args.spacing))]
    group = generate_group(library, song, args.dancers, formations=formations,
                           spans=[whole_song(args.mode, args.dancers, n_bars)] + moves,
                           locked=[dict(locked)] + [{} for _ in range(args.dancers - 1)], music_weight=music_weight, fps=args.fps,
                           seed=args.seed)
    settings = {"music_weight": float(music_weight), "fps": int(round(args.fps))}
    d = {"format": FORMAT, "schema_version": SCHEMA_VERSION, "song": _ref(args.song, args.out, sha256=song.sha256),
         "library": _ref(args.db, args.out), "grid": _grid(args), "settings": settings,
         **group_entries(group, formations), "demo": False}
    parse_document(json.loads(json.dumps(d)), args.out)  # what the editor will read, checked before writing
    write_json_atomic(args.out, d)
    report = group.solved.report()
    if args.json:
        json.dump({"project": str(args.out), "bars": len(song.bar_beats), "fps": float(group.fps),
                   "dancers": [{"name": x.name, "colour": x.colour, "total_cost": float(x.dance.total_cost),
                                "assignments": [int(s) for s in x.dance.assignments]} for x in group.dancers],
                   "solve": report}, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(f"{args.out}: {args.dancers} dancer(s) in a {args.formation}, {args.mode}, "
              f"{len(song.bar_beats)} bars at {group.fps:g} fps; the solver made {len(report['actions'])} "
              f"change(s), {len(report['unsolved'])} overlap(s) left")
    return 0


def open_group(path):
    """``(document, song, library, assignments)`` of the project at ``path``: its song on the
    project's grid, its library open (the caller closes it), every move checked against it, and
    every dancer's saved moves (``engine.project.group_assignments``)."""
    from engine.library.store import Library
    from engine.project import check_segment_ids, found_files, group_assignments, load_song, read_project, \
        song_on_grid

    d = read_project(path)
    song_path, library_path = found_files(d, path)
    song = song_on_grid(load_song(d, song_path), d["grid"])
    assignments = group_assignments(d, len(song.bar_beats), path)
    library = Library.open(library_path)
    try:
        check_segment_ids(d, library.ids, path, library_path)
    except BaseException:
        library.close()
        raise
    return d, song, library, assignments


def placed_motions(path, dancer: str) -> list:
    """``[PlacedDancer]``: the dancer named ``dancer`` (or every one, for ``all``) of the project at
    ``path`` as placed on the stage, the group rebuilt as ``evaluate`` rebuilds it."""
    from engine.errors import InputError
    from engine.group.export import placed_dancers
    from engine.group.project import group_from_project

    d, song, library, assignments = open_group(path)
    with library:
        names = [e["name"] for e in d["dancers"]]
        if dancer != "all" and dancer not in names:
            raise InputError(path, f"has no dancer {dancer!r}: its dancers are {', '.join(names)}")
        group = group_from_project(d, library, song, assignments)
    return placed_dancers(group, (d.get("group") or {}).get("stage_channel", "all_parents"), dancer)


def evaluate_project(path, *, as_json: bool) -> int:
    """``furitsuke evaluate PROJECT.furitsuke``: the group's figures (one dancer's too), on the
    project's song and library as the editor finds them (``engine.group.evaluate.evaluate_group``)."""
    from engine.group.evaluate import evaluate_group
    from engine.group.project import group_from_project

    d, song, library, assignments = open_group(path)
    with library:
        group = group_from_project(d, library, song, assignments)
        out = evaluate_group(group, song, library=library)
    if as_json:
        json.dump(out, sys.stdout)
        sys.stdout.write("\n")
        return 0
    for row in out["dancers"]:
        print(f"{row['name']:16s} formation error {row['formation_error_m']:.3f} m, travel skating "
              f"{_num(row['travel_skating_ratio'])}")
    for pair in out["pairs"]:
        a, b = (out["dancers"][i]["name"] for i in pair["dancers"])
        print(f"{a} / {b}: {pair['intersection_frames']} overlapping frame(s), clearance "
              f"{_num(pair['min_clearance_m'])} m" + (" (contact allowed)" if pair["contact_allowed"] else "")
              + (f" ({pair['contact_frames']} touching in a group move)" if "contact_frames" in pair else ""))
    for move in out.get("group_moves", []):
        err = move["formation_error_m"]
        print(f"group move, bars {move['first']}-{move['last']}: places as captured within {100 * err['mean']:.1f} cm "
              f"(max {100 * err['max']:.1f} cm), facings {move['facing_error_deg']:.1f}°, join accel ratio "
              f"{_num(move['join_accel_ratio'])}")
    print(f"intersection_frames {out['intersection_frames']}, formation_error_m {out['formation_error_m']:.3f}")
    return 0


def _num(v) -> str:
    return "-" if v is None else f"{v:.3f}"
