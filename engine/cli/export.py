"""``furitsuke export``: a dance (BVH or a saved project) in any format of the format table.

``furitsuke export DANCE.bvh|PROJECT.furitsuke --format NAME --out FILE [the formats' options]``

The formats, their suffixes, their options (``--model``, ``--arm-angle``,
``--leg-ik`` for VMD, ``--no-mesh`` for GLB, ...) and the options' defaults all
come from :mod:`engine.formats.table`; BVH is written in centimetres
(``engine.formats.bvh.EXPORT_UNIT``), as ``generate`` and the editor write it.

``--format`` defaults to the one ``--out``'s extension names. A project is
exported from the dance saved in it, rebuilt by ``engine.project.load_dance`` (the
editor's own reader and rebuild: migration, validation, the beat grid with its
edits); a project with no generated dance is refused.
"""
from __future__ import annotations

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
    """Canonical motion of a BVH dance, or of the dance saved in a ``.furitsuke`` project (rebuilt by
    ``engine.project.load_dance``, exactly as the editor rebuilds it when it opens the project)."""
    from engine.errors import InputError
    from engine.formats.takes import load_canonical
    from engine.project import SUFFIX, load_dance as project_dance

    if Path(path).suffix.lower() == SUFFIX:
        return project_dance(path).motion
    if not Path(path).exists():
        raise InputError(path, "no such file")
    return load_canonical(path)
