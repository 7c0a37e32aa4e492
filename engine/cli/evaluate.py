"""``furitsuke evaluate DANCE.bvh --song SONG [--grid GRID.json] [--json]``: the SPEC §7 measures of a dance.

``furitsuke evaluate PROJECT.furitsuke [--json]``: a project's dance or group, on its own song
and library, with the group's figures per dancer and per pair (``intersection_frames``,
``min_clearance_m``, ``formation_error_m``, ``off_stage_m``, synchrony, skating during travel;
:func:`engine.cli.group.evaluate_project`).

Among them, under the names the closing notes use: ``beat_align_aist`` and its
half-beat ``beat_align_control``, ``foot_skating_ratio``,
``floor_penetration_frames``, ``join_jerk_ratio`` and ``intensity_correlation``.

The BVH may be Furitsuke's own export (canonical skeleton, metres or
centimetres, detected from the bone lengths) or any humanoid take, which is
retargeted first.
"""
from __future__ import annotations

import json
import sys


def register(subparsers) -> None:
    p = subparsers.add_parser("evaluate", help="measure a dance against its song (beat alignment, joins, feet)")
    p.add_argument("dance", metavar="DANCE.bvh|PROJECT.furitsuke")
    p.add_argument("--song", default=None, metavar="SONG",
                   help="audio file the dance was made for (a BVH needs it; a project names its own)")
    p.add_argument("--bpm", type=float, default=None, help="override the song's tempo")
    p.add_argument("--first-downbeat", type=float, default=None, metavar="SECONDS")
    p.add_argument("--grid", default=None, metavar="GRID.json", help="the beat-grid corrections the dance was made with")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_evaluate)


def load_dance_motion(path):
    """A canonical ``Motion`` in metres from a BVH file."""
    import numpy as np

    from engine.formats.bvh import read_bvh
    from engine.motion.skeleton import CANONICAL, Motion

    data = read_bvh(path)
    m = data.motion
    if tuple(m.skeleton.names) == tuple(CANONICAL.names) and data.local_pos is None:
        ratio = np.linalg.norm(m.skeleton.offsets, axis=1).sum() / np.linalg.norm(CANONICAL.offsets, axis=1).sum()
        scale = 0.01 if ratio > 10 else 1.0
        return Motion(skeleton=CANONICAL, root_pos=m.root_pos * scale, local_rot=m.local_rot, fps=m.fps)
    from engine.formats.takes import load_canonical

    return load_canonical(path)


def _evaluate(args) -> int:
    from engine.cli.group import evaluate_project, is_project_path
    from engine.dance.evaluate import evaluate
    from engine.music.song import Song

    if is_project_path(args.dance):
        return evaluate_project(args.dance, as_json=args.json)
    if args.song is None:
        print("furitsuke evaluate: error: a BVH dance needs --song SONG (the audio it was made for)",
              file=sys.stderr)
        return 2

    motion = load_dance_motion(args.dance)
    from engine.cli.song import with_grid_file

    song = with_grid_file(Song.load(args.song, bpm=args.bpm, first_downbeat=args.first_downbeat), args.grid)
    out = evaluate(motion, song)
    if args.json:
        json.dump(out, sys.stdout)
        sys.stdout.write("\n")
        return 0
    for k, v in out.items():
        if k != "settings":
            print(f"{k:26s} {v if v is None else round(v, 4)}")
    print("settings", json.dumps(out["settings"]))
    return 0
