"""The group half of ``furitsuke generate`` and the ``furitsuke group`` command.

``generate --dancers N [--names A,B,C] [--spacing S] [edits] [--group-move ROUTINE:FIRST-LAST]
--out DANCE.furitsuke`` writes a new group, a project the editor opens and ``evaluate`` and
``export`` read: it starts as the editor's new group does (a line keyframe on bar 0, every dancer
its own moves), the edits (:mod:`engine.cli.group_edits`: ``--mode``, ``--formation``,
``--travel-counts``, ``--contact``, ``--hold-on-spot``, ``--stage-channel``, ...) are made in
order, the group moves (takes captured together danced by the first dancers on those bars,
:mod:`engine.group.routine`) are added, and every dancer is generated. ``--set`` locks the first
dancer's bars.

``group PROJECT.furitsuke [edits] [--out OTHER.furitsuke]`` edits a saved project's group the
same way and then does what the editor's Generate does: every dancer's locked bars kept, its
free bars filled again under the new modes and formations (:func:`edit_project`).

A project is written through the project reader's own writer (``engine.project.write_json_atomic``,
a temporary file renamed over the target), and read back through ``engine.project.parse_document``
before it is, so a file these commands write is one the editor accepts, and a refused edit writes
nothing.
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from engine.cli.group_edits import BARS_NOTE, add_edit_options, apply_edits, parse_edits, parse_names
from engine.group import MAX_DANCERS
from engine.group.stage import DEFAULT_SPACING


def add_group_options(p) -> None:
    p.add_argument("--dancers", type=int, default=None, metavar="N",
                   help=f"dancers in the group, 1 to {MAX_DANCERS} (default: as many as --names, else 1; more "
                        f"than 1: --out must be a .furitsuke project)")
    p.add_argument("--spacing", type=float, default=DEFAULT_SPACING, metavar="METRES",
                   help=f"metres between neighbours in the formations' presets (default {DEFAULT_SPACING:g})")
    add_edit_options(p, new_group=True)
    add_group_move_option(p)


def add_group_move_option(p) -> None:
    p.add_argument("--group-move", action="append", default=[], metavar="ROUTINE:FIRST-LAST",
                   help="a group move: the routine of the take whose file is named ROUTINE (its stem, e.g. "
                        "60_01_scaled) danced from its start on bars FIRST to LAST (from 0) by the first dancers, "
                        "one member each, at their captured places (after the other edits; a saved group move "
                        "on those bars and dancers gives way to it); repeatable")


def is_project_path(path) -> bool:
    from engine.project import SUFFIX

    return Path(path).suffix.lower() == SUFFIX


def group_size(args) -> int:
    """The group's size: ``--dancers``, else as many as ``--names``, else 1."""
    names = parse_names(args.names)
    return args.dancers if args.dancers is not None else (len(names) if names else 1)


def check_group_options(args) -> str | None:
    """The problem with the group options, as one line, or None (nothing read or written yet)."""
    try:
        names = parse_names(args.names)
        edits = parse_edits(args.group_edits)
        moves = parse_group_moves(args.group_move)
    except ValueError as err:
        return str(err)
    n = group_size(args)
    if not 1 <= n <= MAX_DANCERS:
        return f"--dancers {n}: a group has 1 to {MAX_DANCERS} dancers"
    if names is not None and len(names) != n:
        return f"--names {args.names}: {len(names)} name(s) for {n} dancers"
    if not 0.5 <= args.spacing <= 10.0:
        return f"--spacing {args.spacing:g} is outside 0.5-10 metres"
    if moves and n < 2:
        return "--group-move needs a group: give --dancers (at least the routine's members)"
    if n > 1 and not is_project_path(args.out):
        return (f"--out {args.out!r}: a group of {n} is written as a project (.furitsuke); "
                f"export its dancers with furitsuke export")
    if (edits or names) and not is_project_path(args.out):
        said = edits[0].option if edits else "--names"
        return f"{said}: a group's settings are written in a project: give --out DANCE.furitsuke"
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


def _error(prog: str, message: str, code: int = 2) -> int:
    print(f"furitsuke {prog}: error: {message}", file=sys.stderr)
    return code


def write_project(args, library, song, locked: dict, music_weight: float) -> int:
    """Generate a new group (one dancer too) and write it to ``args.out`` as a project: a line on
    bar 0 (the editor's new group), then the edits in order, then the group moves."""
    from engine.group.group import default_names
    from engine.project import FORMAT, SCHEMA_VERSION
    from engine.project_group import check_group

    n, n_bars = group_size(args), len(song.bar_beats)
    names = parse_names(args.names) or default_names(n)
    try:
        edits = parse_edits([("--formation", "line")] + list(args.group_edits))
        g = apply_edits(check_group(None, n, n_bars), edits, names, n_bars, args.spacing)
        moves = group_move_spans(parse_group_moves(args.group_move), library, n, n_bars)
    except ValueError as err:
        return _error("generate", str(err))
    g = with_group_moves(g, moves, library)
    first = {"bars": [{"segment": int(locked[b]), "locked": True, "origin": "user"} if b in locked else
                      {"segment": None, "locked": False, "origin": None} for b in range(n_bars)], "sessions": {}}
    d = {"format": FORMAT, "schema_version": SCHEMA_VERSION, "song": _ref(args.song, args.out, sha256=song.sha256),
         "library": _ref(args.db, args.out), "grid": _grid(args),
         "settings": {"music_weight": float(music_weight), "fps": int(round(args.fps))}, "demo": False}
    return _generate_and_write("generate", d, g, [first] + [None] * (n - 1), library, song, args,
                               names=names, colours=None, music_weight=music_weight, fps=args.fps)


def with_group_moves(g: dict, spans, library) -> dict:
    """``g`` with the group moves ``spans`` (:func:`group_move_spans`) set, one after the other, as
    the editor's Set Group Move sets one: the spans under it cut (a group move cut keeps its parts,
    their members read on in their takes from ``library``)."""
    from engine.group.modes import successor
    from engine.project_group import group_with_group_move

    for span in spans:
        g = group_with_group_move(g, span.to_json(), chain=lambda seg, k: successor(library, seg, k))
    return g


def generated_entry(dancer, entry: dict | None) -> dict:
    """The ``dancers`` entry of ``dancer`` (a ``GroupDancer``) once Generate made its dance, as the
    editor's Generate leaves it: the bars ``entry`` (the dancer's saved entry; None: a new one)
    locks kept as they are, every other bar on its new move ("generated"), the new dance."""
    from engine.group.project import dancer_entry

    new = dancer_entry(dancer)
    if entry is None:
        return new
    old = entry.get("bars") or []
    bars = [old[b] if b < len(old) and old[b]["locked"] else bar for b, bar in enumerate(new["bars"])]
    return dict(entry, name=new["name"], colour=new["colour"], bars=bars, dance=new["dance"])


def _generate_and_write(prog, d, g, entries, library, song, args, *, names, colours, music_weight, fps) -> int:
    """Every dancer generated on the group settings ``g`` (its locked bars in ``entries`` kept), the
    project ``d`` with them and ``g`` checked as the editor reads it, then written to ``args.out``."""
    from engine.group.group import generate_group
    from engine.group.project import group_options
    from engine.project import parse_document, write_json_atomic

    n, n_bars = len(names), len(song.bar_beats)
    locked = [{b: int(x["segment"]) for b, x in enumerate((e or {}).get("bars", [])[:n_bars]) if x["locked"]}
              for e in entries]
    try:
        group = generate_group(library, song, n, **group_options(g, n, n_bars), locked=locked, names=names,
                               colours=colours, music_weight=music_weight, fps=fps, seed=args.seed)
    except ValueError as err:  # e.g. a mirror on moves whose takes were imported without their twins
        return _error(prog, str(err), 1)
    d = dict(d, dancers=[generated_entry(x, e) for x, e in zip(group.dancers, entries)], group=g)
    parse_document(json.loads(json.dumps(d)), args.out)  # what the editor will read, checked before writing
    write_json_atomic(args.out, d)
    report = group.solved.report()
    if args.json:
        json.dump({"project": str(args.out), "bars": n_bars, "fps": float(group.fps),
                   "dancers": [{"name": x.name, "colour": x.colour, "total_cost": float(x.dance.total_cost),
                                "assignments": [int(s) for s in x.dance.assignments]} for x in group.dancers],
                   "group": g, "solve": report}, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(f"{args.out}: {n} dancer(s), {len(g['modes'])} mode span(s), {len(g['formations'])} formation "
              f"keyframe(s), {n_bars} bars at {group.fps:g} fps; the solver made {len(report['actions'])} "
              f"change(s), {len(report['unsolved'])} overlap(s) left")
    return 0


# ---------------------------------------------------------------------------------- furitsuke group
def register(subparsers) -> None:
    p = subparsers.add_parser("group", help="edit a project's group (modes, formations, contacts) and generate it",
                              description="Edit the group of a saved project as the editor's Edit > Group does, "
                                          "then generate it as the editor's Generate does: every dancer's locked "
                                          "bars kept, its free bars filled again. " + BARS_NOTE[0].upper()
                                          + BARS_NOTE[1:] + "; dancers are named, or numbered from 1.")
    p.add_argument("project", metavar="PROJECT.furitsuke")
    add_edit_options(p, new_group=False)
    add_group_move_option(p)
    p.add_argument("--spacing", type=float, default=DEFAULT_SPACING, metavar="METRES",
                   help=f"metres between neighbours in --formation's presets (default {DEFAULT_SPACING:g})")
    p.add_argument("--seed", type=int, default=0, help="breaks ties between equal-cost paths")
    p.add_argument("--out", default=None, metavar="OTHER.furitsuke",
                   help="where to write the edited project (default: over PROJECT, atomically)")
    p.add_argument("--json", action="store_true", help="print {project, bars, fps, dancers, group, solve}")
    p.set_defaults(func=edit_project)


def edit_project(args) -> int:
    """``furitsuke group PROJECT [edits] [--out OTHER]`` (see the module doc)."""
    from engine.dance.compose import DEFAULT_MUSIC_WEIGHT
    from engine.group.modes import successor
    from engine.library.store import Library
    from engine.project import check_segment_ids, found_files, load_song, read_project, song_on_grid
    from engine.project_group import group_on_bars

    args.out = args.out or args.project
    for key, path in (("PROJECT", args.project), ("--out", args.out)):
        if not is_project_path(path):
            return _error("group", f"{key} {path!r}: a project's name ends in .furitsuke")
    if not 0.5 <= args.spacing <= 10.0:
        return _error("group", f"--spacing {args.spacing:g} is outside 0.5-10 metres")
    try:
        edits = parse_edits(args.group_edits)
        renamed = parse_names(args.names)
        moves = parse_group_moves(args.group_move)
    except ValueError as err:
        return _error("group", str(err))
    d = read_project(args.project)
    song_path, library_path = found_files(d, args.project)
    song = song_on_grid(load_song(d, song_path), d["grid"])
    n, n_bars = len(d["dancers"]), len(song.bar_beats)
    names = renamed or [e["name"] for e in d["dancers"]]
    if len(names) != n:
        return _error("group", f"--names {args.names}: {len(names)} name(s) for the project's {n} dancers")
    fps = float((d["dancers"][0]["dance"] or {}).get("fps") or d["settings"].get("fps", 30))
    weight = float(d["settings"].get("music_weight", DEFAULT_MUSIC_WEIGHT))
    refs = {key: _ref(path, args.out, **{k: v for k, v in (d[key] or {}).items() if k not in ("path", "abs_path")})
            for key, path in (("song", song_path), ("library", library_path))}
    with Library.open(library_path) as library:
        check_segment_ids(d, library.ids, args.project, library_path)
        try:
            g = apply_edits(group_on_bars(d["group"], n_bars), edits, names, n_bars, args.spacing,
                            chain=lambda seg, k: successor(library, seg, k))
            g = with_group_moves(g, group_move_spans(moves, library, n, n_bars), library)
        except ValueError as err:
            return _error("group", str(err))
        return _generate_and_write("group", dict(d, **refs), g, d["dancers"], library, song, args, names=names,
                                   colours=[e["colour"] for e in d["dancers"]], music_weight=weight, fps=fps)


def open_group(path, document=None):
    """``(document, song, library, assignments)`` of the project at ``path``: its song on the
    project's grid, its library open (the caller closes it), every move checked against it, and
    every dancer's saved moves (``engine.project.group_assignments``); ``document``: the file
    already read (``read_project``), not read again."""
    from engine.library.store import Library
    from engine.project import check_segment_ids, found_files, group_assignments, load_song, read_project, \
        song_on_grid

    d = read_project(path) if document is None else document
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


def placed_motions(path, dancer: str, document=None) -> list:
    """``[PlacedDancer]``: the dancer named ``dancer`` (or every one, for ``all``) of the project at
    ``path`` (``document``: already read) as placed on the stage, the group rebuilt as ``evaluate``
    rebuilds it."""
    from engine.errors import InputError
    from engine.group.export import placed_dancers
    from engine.group.project import group_from_project

    d, song, library, assignments = open_group(path, document)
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
        print(f"{row['name']:16s} formation error {row['formation_error_m']:.3f} m, off the stage by "
              f"{row['off_stage_m']:.3f} m at most, travel skating {_num(row['travel_skating_ratio'])}")
    for pair in out["pairs"]:
        a, b = (out["dancers"][i]["name"] for i in pair["dancers"])
        print(f"{a} / {b}: {pair['intersection_frames']} overlapping frame(s), clearance "
              f"{_num(pair['min_clearance_m'])} m" + (" (contact allowed)" if pair["contact_allowed"] else "")
              + (f" ({pair['contact_frames']} touching in a group move)" if "contact_frames" in pair else ""))
    names = [row["name"] for row in out["dancers"]]
    for span in out["spans"]:
        mode = f"canon:{span['canon_counts']}" if span["mode"] == "canon" else span["mode"]
        print(f"{mode} on bars {span['first']}-{span['last']} led by {names[span['leader']]}: synchrony "
              f"{_num(span['synchrony_frames'])} frame(s) (the worst follower's)")
    for j, kf in enumerate(out["keyframes"]):
        counts = "the bar before" if kf["travel_counts"] is None else f"{kf['travel_counts']} counts"
        into = "from the start" if j == 0 else f"travelled into over {counts}"
        print(f"formation on bar {kf['bar']} ({into}): every dancer within "
              f"{100 * kf['formation_error_m']:.1f} cm of its spot")
    for move in out.get("group_moves", []):
        err = move["formation_error_m"]
        print(f"group move, bars {move['first']}-{move['last']}: places as captured within {100 * err['mean']:.1f} cm "
              f"(max {100 * err['max']:.1f} cm), facings {move['facing_error_deg']:.1f}°, join accel ratio "
              f"{_num(move['join_accel_ratio'])}")
    print(f"intersection_frames {out['intersection_frames']}, formation_error_m {out['formation_error_m']:.3f}")
    return 0


def _num(v) -> str:
    return "-" if v is None else f"{v:.3f}"
