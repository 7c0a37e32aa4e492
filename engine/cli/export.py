"""``furitsuke export``: a dance (BVH or a saved project) as VMD, VRMA or GLB.

``furitsuke export DANCE.bvh|PROJECT.furitsuke --format vmd|vrma|glb|bvh --out FILE
[--model MODEL.pmx] [--arm-angle DEG] [--leg-ik off|baked] [--no-mesh]``

``--format`` defaults to the one ``--out``'s extension names. A project is
exported from the dance saved in it (its assignments, rebuilt from its song and
library, as the editor does on open); a project with no generated dance is refused.
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from engine.formats.export import FORMATS, format_for


def add_export_options(p) -> None:
    """The VMD/GLB options shared by ``export`` and ``generate``."""
    p.add_argument("--model", default=None, metavar="MODEL.pmx",
                   help="VMD: read the rest pose and leg length from this PMX/PMD model")
    p.add_argument("--arm-angle", type=float, default=None, metavar="DEG",
                   help="VMD: the standard rig's arm angle below horizontal (default 37)")
    p.add_argument("--leg-ik", choices=("off", "baked"), default="off",
                   help="VMD: FK legs with IK switched off (default), or IK targets baked")
    p.add_argument("--no-mesh", action="store_true", help="GLB: skeleton and animation only, no figure mesh")


def register(subparsers) -> None:
    p = subparsers.add_parser("export", help="export a dance as VMD (MMD), VRMA (VRM) or GLB (Blender, Unity)")
    p.add_argument("dance", metavar="DANCE.bvh|PROJECT.furitsuke", help="a BVH dance or a saved project")
    p.add_argument("--format", choices=tuple(FORMATS), default=None,
                   help="output format (default: from --out's extension)")
    p.add_argument("--out", required=True, metavar="FILE", help="where to write")
    add_export_options(p)
    p.set_defaults(func=_export)


def _usage_error(message: str) -> int:
    print(f"furitsuke export: error: {message}", file=sys.stderr)
    return 2


def export_options(args) -> dict:
    return {"model": args.model, "arm_angle": args.arm_angle, "leg_ik": args.leg_ik, "mesh": not args.no_mesh}


def check_options(args, fmt) -> str | None:
    """A usage error for options that do not fit, or None."""
    if args.arm_angle is not None and not (-10.0 <= args.arm_angle <= 80.0):
        return f"--arm-angle {args.arm_angle:g} is outside -10..80 degrees"
    if fmt != "vmd" and (args.model or args.arm_angle is not None or args.leg_ik != "off"):
        return "--model, --arm-angle and --leg-ik apply to --format vmd only"
    return None


def _export(args) -> int:
    from engine.formats.export import export_motion

    fmt = args.format or format_for(args.out)
    if fmt is None:
        return _usage_error(f"cannot tell the format from {args.out!r}: give --format "
                            f"({', '.join(FORMATS)}) or an --out ending in {', '.join(FORMATS.values())}")
    problem = check_options(args, fmt)
    if problem:
        return _usage_error(problem)
    motion = load_dance(args.dance)
    export_motion(args.out, motion, fmt, **export_options(args))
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
