"""``furitsuke library …``: import BVH takes into a library and inspect it.

- ``library import PATH... --db LIB.sqlite [--bpm N] [--first-beat SECONDS] [--no-mirror] [--routine|--separate]
  [--model MODEL.pmx] [--song SONG [--offset SECONDS]]`` (the readers' options, from
  :func:`engine.formats.table.read_options`; ``--song``: the takes are cut on that song's bars,
  ``engine.library.song_take``) lists every take with what was guessed for it, and
  exit 0 when every file given was imported or already present, 1 when any was refused; a library
  the import created is removed again when every file was refused.
- ``library info --db LIB.sqlite [--json]``: each take with its id (what ``export --take`` takes)
  and what was guessed for it, as the import listed it
- ``library segments --db LIB.sqlite [--json]``
- ``library rebuild LIB.sqlite [--from PATH ...]``: make a damaged library again
  from its source BVH files (or the files and folders given); the old file is
  moved aside, never deleted. Exit 0 when every source was imported, 1 otherwise.

A library that cannot be used (damaged, held by another program, newer) gets
one line naming the file and the problem, and a hint to rebuild it; exit 1.
"""
from __future__ import annotations

import functools
import json
import shlex
import sys
from pathlib import Path

from engine.library.take_listing import take_lines


def register(subparsers) -> None:
    lib = subparsers.add_parser("library", help="import motion capture into a library and inspect it")
    sub = lib.add_subparsers(dest="library_command", parser_class=type(lib))

    imp = sub.add_parser("import", help="import BVH or VMD files, or folders of them (recursive)")
    imp.add_argument("paths", nargs="+", metavar="PATH", help="BVH or VMD files, or folders")
    imp.add_argument("--db", required=True, metavar="LIB.sqlite", help="library file (created if absent, and not left behind if every file is refused)")
    imp.add_argument("--bpm", type=float, default=None, help="tempo of the given files, overriding the estimate")
    imp.add_argument("--first-beat", type=float, default=None, metavar="SECONDS",
                     help="time of the first downbeat in the given files, seconds")
    imp.add_argument("--no-mirror", action="store_true", help="do not add left-right mirrored segments")
    routine = imp.add_mutually_exclusive_group()
    routine.add_argument("--routine", dest="routine", action="store_const", const=True, default=None,
                         help="the files are dancers of one routine: give them one shared tempo")
    routine.add_argument("--separate", dest="routine", action="store_const", const=False,
                         help="never share a tempo between the files (default: shared when the takes are "
                              "equally long and their tempi close)")
    from engine.formats.table import read_options

    for o in read_options():  # VMD's --model: the rig the dances were made on
        imp.add_argument(o.flag, dest=o.name, default=None, metavar=o.metavar or o.name.upper(), help=o.help)
    imp.add_argument("--song", default=None, metavar="SONG",
                     help="the song the takes were danced to: cut them on its bars (its beats, not the motion's)")
    imp.add_argument("--offset", type=float, default=None, metavar="SECONDS",
                     help="with --song: the song time at the take's first frame (default: found from the motion)")
    imp.set_defaults(func=_guarded(_import, "db"))

    info = sub.add_parser("info", help="summary of a library")
    info.add_argument("--db", required=True, metavar="LIB.sqlite")
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.set_defaults(func=_guarded(_info, "db"))

    segs = sub.add_parser("segments", help="list the segments of a library")
    segs.add_argument("--db", required=True, metavar="LIB.sqlite")
    segs.add_argument("--json", action="store_true", help="print a JSON list")
    segs.set_defaults(func=_guarded(_segments, "db"))

    reb = sub.add_parser("rebuild", help="make a damaged library again from its source BVH files")
    reb.add_argument("lib", metavar="LIB.sqlite", help="the library file (moved aside, never deleted)")
    reb.add_argument("--from", dest="sources", nargs="+", action="extend", default=None, metavar="PATH",
                     help="BVH files or folders to rebuild from (default: the files it was built from)")
    reb.set_defaults(func=_guarded(_rebuild, "lib"))

    lib.set_defaults(func=lambda args: (lib.print_help(sys.stderr), 2)[1])


def _guarded(func, lib_arg):
    """Run a library command; an unusable library gives one line, a rebuild hint, exit 1."""

    @functools.wraps(func)
    def run(args) -> int:
        from engine.errors import LibraryUnusable

        try:
            return func(args)
        except LibraryUnusable as err:
            print(f"furitsuke: {err}", file=sys.stderr)
            hint = _rebuild_hint(err, getattr(args, lib_arg))
            if hint:
                print(hint, file=sys.stderr)
            return 1

    return run


def _rebuild_hint(err, lib) -> str:
    if err.reason == "locked" or getattr(err, "foreign", False):
        return ""
    cmd = f"furitsuke library rebuild {shlex.quote(str(lib))}"
    n = len(err.sources)
    if n:
        return f"run `{cmd}` to rebuild it from its {n} source file{'s' if n != 1 else ''}"
    return f"run `{cmd} --from FOLDER` to rebuild it from the folder of its BVH files"


def _rebuild(args) -> int:
    from engine.errors import InputError
    from engine.library.repair import known_sources
    from engine.library.rebuild import rebuild
    from engine.progress import Progress

    if args.sources is None and not known_sources(args.lib):
        raise InputError(args.lib, "no source files are known for this library; give them with --from FOLDER")
    bar = _Bar()
    try:
        lib, report = rebuild(args.lib, args.sources, progress=Progress(bar))
    finally:
        bar.finish()
    with lib:
        for w in report.warnings:
            print(f"warning: {w}", file=sys.stderr)
        for path, reason in report.refused:
            print(f"refused: {path}: {reason}", file=sys.stderr)
        kept = f"; the old file was kept as {report.moved_aside}" if report.moved_aside else ""
        print(
            f"rebuilt {args.lib}: {len(report.imported)} imported, {len(report.unchanged)} already present, "
            f"{len(report.refused)} refused; library has {len(lib)} segments{kept}",
            file=sys.stderr,
        )
    return 1 if report.refused else 0


def _open_existing(db):
    from engine.errors import InputError
    from engine.library.store import Library
    from engine.library.repair import known_sources

    if not Path(db).exists():
        n = len(known_sources(db))  # its manifest may have outlived it
        again = (f"; run `furitsuke library rebuild {shlex.quote(str(db))}` to make it again from its {n} source "
                 f"file{'s' if n != 1 else ''}") if n else ""
        raise InputError(db, "no such library file" + again)
    return Library.open(db)  # a folder, a damaged file…: its own message


class _Bar:
    """A one-line progress bar on stderr, only when stderr is a terminal."""

    def __init__(self, stream=None):
        self.stream = stream if stream is not None else sys.stderr  # now, not at import: pytest swaps it
        self.active = hasattr(stream, "isatty") and stream.isatty()

    def __call__(self, frac: float, msg: str) -> None:
        if not self.active:
            return
        width = 30
        done = int(round(frac * width))
        self.stream.write(f"\r[{'#' * done}{'.' * (width - done)}] {frac * 100:5.1f}% {msg[:40]:<40}")
        self.stream.flush()

    def finish(self) -> None:
        if self.active:
            self.stream.write("\r" + " " * 80 + "\r")
            self.stream.flush()


def _import(args) -> int:
    from engine.library.store import Library
    from engine.progress import Progress

    if args.bpm is not None and args.bpm <= 0:
        print("furitsuke: --bpm must be positive", file=sys.stderr)
        return 2
    if args.model is not None and not Path(args.model).is_file():
        print(f"furitsuke: --model {args.model}: no such file", file=sys.stderr)
        return 2
    if args.offset is not None and args.song is None:
        print("furitsuke: --offset needs --song (the song the offset is in)", file=sys.stderr)
        return 2
    empty = _without_motion_files(args.paths)
    if empty:
        print(f"furitsuke: {empty}", file=sys.stderr)
        return 1
    if args.song is not None:
        from engine.library.song_take import load_song_grid

        load_song_grid(args.song)  # a bad song: one line naming it, before the library is even opened
    bar = _Bar()
    lib = Library.open(args.db)
    try:
        try:
            report = lib.import_paths(
                args.paths, bpm=args.bpm, first_beat=args.first_beat, mirror=not args.no_mirror,
                routine=args.routine, model=args.model, song=args.song, offset=args.offset, progress=Progress(bar),
            )
        finally:
            bar.finish()
        n_segments = len(lib)
    finally:
        # A library this import made and filled with nothing is not left behind.
        discarded = lib.close_discarding_if_unused()
    for w in report.warnings:
        print(f"warning: {w}", file=sys.stderr)
    for path, reason in report.refused:
        print(f"refused: {path}: {reason}", file=sys.stderr)
    for line in take_lines(report.takes):
        print(line, file=sys.stderr)
    outcome = "no library was made" if discarded else f"library has {n_segments} segments"
    print(
        f"{len(report.imported)} imported, {len(report.unchanged)} already present, "
        f"{len(report.refused)} refused; {outcome}",
        file=sys.stderr,
    )
    return 1 if report.refused else 0


def _without_motion_files(paths) -> str:
    """What to say when ``paths`` (all of them existing) hold no file the library reads, else ""."""
    from engine.formats.table import motion_kinds
    from engine.library.importing import find_bvh_files

    files, missing = find_bvh_files(paths)
    if files or missing:
        return ""
    kinds = motion_kinds()
    where = str(paths[0]) if len(paths) == 1 else f"{len(paths)} places"
    return f"no motion files ({kinds}) in {where}"


def _info(args) -> int:
    with _open_existing(args.db) as lib:
        info = lib.info()
    if args.json:
        print(json.dumps(info))
    else:
        print(f"{info['path']}: {info['takes']} takes, {info['segments']} segments, {info['seconds']:.1f} s of motion")
        # What was guessed for each take, as the import listed it (engine.library.take_listing).
        for f, line in zip(info["files"], take_lines([f["guessed"] for f in info["files"]])):
            print(f"{line}, confidence {f['tempo_confidence']:.2f}")
    return 0


def _segments(args) -> int:
    with _open_existing(args.db) as lib:
        rows = [
            {
                "id": s.id,
                "take": s.take_id,
                "path": s.source_path,
                "index": s.index,
                "start_frame": s.start_frame,
                "end_frame": s.end_frame,
                "mirrored": s.mirrored,
                "intensity": round(s.intensity, 6),
                "intensity_norm": round(s.intensity_norm, 6),
            }
            for s in lib.segments
        ]
    if args.json:
        print(json.dumps(rows))
    else:
        for r in rows:
            m = " mirrored" if r["mirrored"] else ""
            print(f"{r['id']:6d} take {r['take']} #{r['index']} frames {r['start_frame']}-{r['end_frame']}{m} "
                  f"intensity {r['intensity']:.3f}  {r['path']}")
    return 0
