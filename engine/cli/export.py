"""``furitsuke export``: any motion the product reads, written in any format of the format table.

``furitsuke export INPUT -o FILE [--format NAME] [the formats' options]``, where INPUT is a
motion file the format table reads (BVH, VMD: by its suffix) or a saved project (``.furitsuke``);
``furitsuke export --db LIB.sqlite --take TAKE -o FILE [...]`` writes one take of a library, TAKE
being its id (``library info`` and ``library segments`` show it) or its source file's name.

The formats, their suffixes, their options (``--model``, ``--arm-angle``,
``--leg-ik`` for VMD, ``--no-mesh`` for GLB, ...) and the options' defaults all
come from :mod:`engine.formats.table`; BVH is written in centimetres
(``engine.formats.bvh.EXPORT_UNIT``), as ``generate`` and the editor write it.

``--format`` defaults to the one ``--out``'s extension names. A motion file is read as library
import reads it (:func:`engine.formats.takes.load_take_with_info`: a BVH retargeted onto the
canonical humanoid, a VMD played on the standard MMD rig) and keeps its frame rate; a writer
with a fixed rate (VMD's 30 fps) resamples, as it does for every dance. A file whose suffix the
table does not know is read as BVH only if it starts as one (mocap BVH is often saved as
``.txt``); otherwise it is refused with the suffixes that are read. A project is exported from
the dance saved in it, rebuilt by ``engine.project.load_dance`` (the editor's own reader and
rebuild: migration, validation, the beat grid with its edits); a project with no generated
dance is refused.
"""
from __future__ import annotations

import shlex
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


def _read() -> str:
    from engine.project import SUFFIX

    return ", ".join(f"{f.name.upper()} ({', '.join(f.suffixes)})" for f in table.readable()) + f", a project ({SUFFIX})"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "export", help=f"write any motion Furitsuke reads (a {_read()}, or a library take) as {_written()}",
        description=f"Write a motion as {_written()}. The input is a motion file read by its suffix: "
                    f"{_read()}; or, with --db and --take, one take of a library (its id or its source file's "
                    "name, as `furitsuke library info` lists them). A BVH or VMD is read as `library import` "
                    "reads it (a VMD on the standard MMD skeleton); a project gives the dance saved in it. "
                    "The motion keeps its frame rate where the format allows it (BVH, CSV); VMD, VRMA and GLB "
                    "are written at 30 fps. BVH is written in centimetres. The VMD options (--model, "
                    "--arm-angle, --leg-ik) are for the VMD written.",
        epilog="examples: furitsuke export dance.vmd -o dance.vrma;  furitsuke export dance.vmd -o dance.glb "
               "(Blender);  furitsuke export mocap.bvh -o mocap.vmd;  "
               "furitsuke export --db LIB.sqlite --take 3 -o take3.bvh")
    p.add_argument("dance", nargs="?", default=None, metavar="INPUT",
                   help=f"the motion to write: {_read()}")
    p.add_argument("--db", default=None, metavar="LIB.sqlite", help="a library: export one of its takes (with --take)")
    p.add_argument("--take", default=None, metavar="TAKE",
                   help="with --db: the take's id or its source file's name, as `furitsuke library info --db "
                        "LIB.sqlite` lists them")
    p.add_argument("--format", choices=[f.name for f in table.writable()], default=None,
                   help="output format (default: from --out's extension); BVH is written in centimetres")
    p.add_argument("-o", "--out", required=True, metavar="FILE", help="where to write")
    p.add_argument("--dancer", default=None, metavar="NAME|all",
                   help="a project's dancer, placed on the stage; 'all': a folder --out of one file per "
                        "dancer, named by dancer, or one GLB scene of them all (a group project needs it)")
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
    if args.dance is not None and (args.db is not None or args.take is not None):
        return _usage_error("give either INPUT or --db/--take, not both")
    if args.db is not None and args.take is None:
        return _usage_error(f"--db needs --take (see the takes with `furitsuke library info --db {args.db}`)")
    if args.take is not None and args.db is None:
        return _usage_error("--take needs --db LIB.sqlite, the library that holds the take")
    if args.dance is None and args.db is None:
        return _usage_error("give the motion to export: a file (INPUT), or --db LIB.sqlite --take TAKE")
    fmt = args.format or getattr(table.for_path(args.out, table.writable()), "name", None)
    if fmt is None:
        return _usage_error(f"cannot tell the format from {args.out!r}: give --format "
                            f"({', '.join(f.name for f in table.writable())}) or an --out ending in "
                            f"{', '.join(table.writable_suffixes())}")
    problem = check_options(args, fmt)
    if problem:
        return _usage_error(problem)
    document = _project(args.dance)  # read once, for what it holds and then to rebuild it
    if args.dancer is not None or (document is not None and len(document["dancers"]) > 1):
        return _export_dancers(args, fmt, document)
    if args.db is not None:
        motion, what = library_take(args.db, args.take)
    else:
        motion, what = load_dance(args.dance, document), args.dance
    table.export_motion(args.out, motion, fmt, **export_options(args, fmt))
    print(f"{args.out}: {fmt.upper()}, {motion.duration:.1f} s, from {what}")
    return 0


def _project(path):
    """The project document at ``path`` (read as the editor reads it), or None when ``path`` is
    not a project (a motion file, or no INPUT)."""
    from engine.project import SUFFIX, read_project

    return read_project(path) if path is not None and Path(path).suffix.lower() == SUFFIX else None


def _export_dancers(args, fmt: str, document=None) -> int:
    """``--dancer NAME``: that dancer placed on the stage, into ``--out``; ``--dancer all``: every
    dancer into the folder ``--out``, one file each, named by dancer (BVH, VMD, VRMA), or one GLB
    scene of them all."""
    from engine.cli.group import is_project_path, placed_motions
    from engine.group.export import write_dancers

    if args.dance is None or not is_project_path(args.dance):
        return _usage_error("--dancer is for a project (.furitsuke) INPUT")
    if args.dancer is None:
        return _usage_error(f"{args.dance} holds a group: give --dancer NAME, or --dancer all for a folder of "
                            "one file per dancer")
    options = export_options(args, fmt)
    every = args.dancer == "all"
    if every and fmt != "glb" and Path(args.out).exists() and not Path(args.out).is_dir():
        return _usage_error(f"--dancer all writes a folder of files: {args.out} is a file")
    dancers = placed_motions(args.dance, args.dancer, document)
    write_dancers(dancers, args.out, fmt, options, every=every)
    if not every:
        print(f"{args.out}: {fmt.upper()}, {dancers[0].motion.duration:.1f} s, dancer {dancers[0].name} of {args.dance}")
    elif fmt == "glb":
        print(f"{args.out}: a GLB scene of {len(dancers)} dancers of {args.dance}")
    else:
        print(f"{args.out}: {len(dancers)} {fmt.upper()} file(s), one per dancer of {args.dance}")
    return 0


def load_dance(path, document=None):
    """Canonical motion of any motion file the product reads (BVH, VMD: by the format table's
    suffixes, read as library import reads them) or of the dance saved in a ``.furitsuke`` project
    (rebuilt by ``engine.project.load_dance``, exactly as the editor rebuilds it when it opens the
    project). Raises ``InputError`` naming the file."""
    from engine.errors import InputError
    from engine.formats.takes import load_take_with_info
    from engine.project import SUFFIX, load_dance as project_dance

    if Path(path).suffix.lower() == SUFFIX:
        return project_dance(path, document=document).motion
    p = Path(path)
    if not p.exists():
        raise InputError(path, "no such file")
    if p.is_dir():
        raise InputError(path, "is a folder, not a motion file")
    if table.for_path(p, table.readable()) is None and not _starts_as_bvh(p):
        if p.suffix.lower() in (".sqlite", ".db"):
            quoted = shlex.quote(str(path))
            raise InputError(path, f"is a library, not a motion file: give --db {quoted} --take TAKE "
                                   f"(see the takes with `furitsuke library info --db {quoted}`)")
        said = f"its suffix {p.suffix!r}" if p.suffix else "it has no suffix and"
        raise InputError(path, f"cannot tell its format: {said} is none that export reads "
                               f"({', '.join(table.motion_suffixes() + (SUFFIX,))}), and it is not a BVH file")
    motion, _info = load_take_with_info(path)
    return motion


def _starts_as_bvh(path: Path) -> bool:
    """A BVH saved under another suffix (mocap BVH is often ``.txt``): its first word is HIERARCHY."""
    try:
        with open(path, "rb") as f:
            head = f.read(64)
    except OSError:
        return False
    return head.lstrip(b"\xef\xbb\xbf \t\r\n").upper().startswith(b"HIERARCHY")


def library_take(db, take):
    """``(Motion, description)`` of one take of the library ``db``, named by its id or its source file
    (the full path ``library info`` prints, or just the file's name when only one take has it).
    Raises ``InputError`` naming the library, with the takes it has, for a take it does not have."""
    from engine.errors import InputError
    from engine.library.store import Library

    if not Path(db).is_file():
        raise InputError(db, "no such library file" if not Path(db).exists() else "is not a library file")
    with Library.open(db) as lib:
        takes = lib.takes
        given = str(take).strip()
        found = [t for t in takes if given.isdigit() and t.id == int(given)]
        found = found or [t for t in takes if t.path == str(take)]
        found = found or [t for t in takes if Path(t.path).name == Path(str(take)).name]
        see = f"see them with `furitsuke library info --db {shlex.quote(str(db))}`"
        if not takes:
            raise InputError(db, "has no takes (import some with `furitsuke library import`)")
        if len(found) > 1:
            raise InputError(db, f"{len(found)} takes come from a file named {Path(str(take)).name!r} "
                                 f"(ids {', '.join(str(t.id) for t in found)}): give the id or the full path; {see}")
        if not found:
            listed = ", ".join(f"{t.id} ({Path(t.path).name})" for t in takes[:8])
            more = f" and {len(takes) - 8} more" if len(takes) > 8 else ""
            raise InputError(db, f"has no take {take!r}: its takes are {listed}{more}; {see}")
        t = found[0]
        return lib.take_motion(t.id), f"take {t.id} ({t.path})"
