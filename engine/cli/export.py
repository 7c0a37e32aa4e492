"""``furitsuke export``: a dance (BVH or a saved project) in any format of the format table.

``furitsuke export DANCE.bvh|PROJECT.furitsuke --format NAME --out FILE [the formats' options]``

The formats, their suffixes, their options (``--model``, ``--arm-angle``,
``--leg-ik`` for VMD, ``--no-mesh`` for GLB, ...) and the options' defaults all
come from :mod:`engine.formats.table`; BVH is written in centimetres
(``engine.formats.bvh.EXPORT_UNIT``), as ``generate`` and the editor write it.

``--format`` defaults to the one ``--out``'s extension names. A project is
exported from the dance saved in it (its assignments, rebuilt from its song and
library, as the editor does on open); a project with no generated dance is refused.
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from engine.formats import table


def _written() -> str:
    return ", ".join(f"{f.name.upper()} ({f.suffix})" for f in table.writable())


def add_export_options(p) -> None:
    """Every writable format's options as flags (shared by ``export`` and ``generate``).

    Each flag defaults to None (not given) so that a flag for another format is refused;
    the table's default is said in the help and used when the flag is not given."""
    for fmt in table.writable():
        for o in fmt.options:
            help_ = f"{o.help} (default {_said(o)})"
            if o.kind == "switch":
                help_ = f"{o.help} ({'on by default: this flag turns it off' if o.default else 'off by default'})"
                p.add_argument(o.flag, dest=o.name, action="store_const", const=not o.default, default=None,
                               help=help_)
            elif o.kind == "choice":
                p.add_argument(o.flag, dest=o.name, choices=[c.value for c in o.choices], default=None, help=help_)
            else:
                p.add_argument(o.flag, dest=o.name, type=float if o.kind == "number" else str, default=None,
                               metavar=o.metavar or o.name.upper(), help=help_)


def _said(o) -> str:
    """An option's default as ``--help`` says it."""
    if o.kind == "number":
        return f"{o.default:g}{o.unit}"
    return "none" if o.default is None else str(o.default)


def register(subparsers) -> None:
    p = subparsers.add_parser("export", help=f"export a dance as {_written()}; BVH in centimetres")
    p.add_argument("dance", metavar="DANCE.bvh|PROJECT.furitsuke", help="a BVH dance or a saved project")
    p.add_argument("--format", choices=[f.name for f in table.writable()], default=None,
                   help="output format (default: from --out's extension); BVH is written in centimetres")
    p.add_argument("--out", required=True, metavar="FILE", help="where to write")
    add_export_options(p)
    p.set_defaults(func=_export)


def _usage_error(message: str) -> int:
    print(f"furitsuke export: error: {message}", file=sys.stderr)
    return 2


def export_options(args, fmt: str) -> dict:
    """The options of format ``fmt`` given on the command line (the others take the table's defaults)."""
    return {o.name: getattr(args, o.name) for o in table.by_name(fmt).options if getattr(args, o.name) is not None}


def check_options(args, fmt: str) -> str | None:
    """A usage error for options that do not fit format ``fmt``, or None."""
    for other in table.writable():
        given = [o.flag for o in other.options if getattr(args, o.name, None) is not None]
        if other.name != fmt and given:
            listed = given[0] if len(given) == 1 else ", ".join(given[:-1]) + " and " + given[-1]
            return f"{listed} appl{'ies' if len(given) == 1 else 'y'} to --format {other.name} only"
    for o in table.by_name(fmt).options:
        value = getattr(args, o.name)
        if value is not None and o.problem(value):
            return o.problem(value)
    return None


def _export(args) -> int:
    fmt = args.format or getattr(table.for_path(args.out, table.writable()), "name", None)
    if fmt is None:
        return _usage_error(f"cannot tell the format from {args.out!r}: give --format "
                            f"({', '.join(f.name for f in table.writable())}) or an --out ending in "
                            f"{', '.join(table.writable_suffixes())}")
    problem = check_options(args, fmt)
    if problem:
        return _usage_error(problem)
    motion = load_dance(args.dance)
    table.export_motion(args.out, motion, fmt, **export_options(args, fmt))
    print(f"{args.out}: {fmt.upper()}, {motion.duration:.1f} s")
    return 0


def load_dance(path):
    """Canonical motion of a BVH dance, or of the dance saved in a ``.furitsuke`` project."""
    from engine.errors import InputError
    from engine.formats.takes import load_canonical

    if Path(path).suffix.lower() == ".furitsuke":
        return _project_dance(path)
    if not Path(path).exists():
        raise InputError(path, "no such file")
    return load_canonical(path)


def _project_dance(path):
    """The project's saved dance, rebuilt from its assignments (song and library resolved as the editor does)."""
    from engine.dance.compose import DEFAULT_MUSIC_WEIGHT, generate
    from engine.errors import InputError
    from engine.library.store import Library
    from engine.music.song import Song

    try:
        d = json.loads(Path(path).read_text(encoding="utf-8-sig"))
    except FileNotFoundError:
        raise InputError(path, "no such file") from None
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise InputError(path, f"not a readable project ({type(err).__name__})") from None
    if not isinstance(d, dict) or d.get("format") != "furitsuke-project":
        raise InputError(path, "not a Furitsuke project")
    dance = d.get("dance") or {}
    assignments = dance.get("assignments") if dance.get("generated") else None
    if not assignments:
        raise InputError(path, "the project has no generated dance to export (press Generate and save first)")
    song_path = _resolve(d.get("song"), path)
    lib_path = _resolve(d.get("library"), path)
    if not song_path or not lib_path:
        raise InputError(path, "the project names no song or no library")
    grid = d.get("grid") or {}
    settings = d.get("settings") or {}
    song = Song.load(song_path, bpm=grid.get("bpm"), first_downbeat=grid.get("first_downbeat"))
    if len(assignments) != len(song.bar_beats):
        raise InputError(path, f"the saved dance has {len(assignments)} bars but the song now has "
                               f"{len(song.bar_beats)}: open it in the editor and generate again")
    with Library.open(lib_path) as lib:
        fixed = {i: int(s) for i, s in enumerate(assignments)}
        mw = settings.get("music_weight", DEFAULT_MUSIC_WEIGHT)
        return generate(lib, song, fixed, music_weight=mw, fps=float(dance.get("fps", 30))).motion


def _resolve(ref, project_path):
    if not isinstance(ref, dict) or not isinstance(ref.get("path"), str):
        return None
    stored = ref["path"]
    candidates = [stored] if os.path.isabs(stored) else [os.path.join(os.path.dirname(os.path.abspath(project_path)),
                                                                        stored)]
    if isinstance(ref.get("abs_path"), str):
        candidates.append(ref["abs_path"])
    for c in candidates:
        if os.path.exists(c):
            return c
    return candidates[0]
