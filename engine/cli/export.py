"""``furitsuke export``: a dance (BVH or a saved project) as VMD, VRMA or GLB.

``furitsuke export DANCE.bvh|PROJECT.furitsuke --format vmd|vrma|glb|bvh --out FILE
[--model MODEL.pmx] [--arm-angle DEG] [--leg-ik off|baked] [--no-mesh]``

``--format`` defaults to the one ``--out``'s extension names. A project is
exported from the dance saved in it, rebuilt by ``engine.project.load_dance`` (the
editor's own reader and rebuild: migration, validation, the beat grid with its
edits); a project with no generated dance is refused.
"""
from __future__ import annotations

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
