"""``furitsuke experiment connectivity --db LIB --song SONG [--json]`` (paper §4.2).

Builds two 4-bar dances on the song's first bars: one of 4 different segments
chained for the highest connectivity S (the cheapest Σ C) and one for the
lowest (the largest Σ C), and prints the join figures of both, ``{"high": {...}, "low":
{...}}``. Natural successors are excluded from both (they would make the
"high" dance plain unbroken mocap), so the comparison is about joins between
different moves. The experiment itself is ``engine.experiments.connectivity``.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from engine.experiments.connectivity import connectivity_experiment, extreme_paths  # noqa: F401 - tests import it here


def register(subparsers) -> None:
    p = subparsers.add_parser("connectivity", help="paper §4.2: high- vs low-connectivity 4-segment dances")
    p.add_argument("--db", required=True, metavar="LIB.sqlite")
    p.add_argument("--song", required=True, metavar="SONG")
    p.add_argument("--bars", type=int, default=4, help="segments per dance (default 4)")
    p.add_argument("--start-bar", type=int, default=0, help="first bar of the song to dance on")
    p.add_argument("--fps", type=float, default=30.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from engine.errors import InputError
    from engine.library.store import Library
    from engine.music.song import Song

    if not Path(args.db).is_file():
        raise InputError(args.db, "no such library file")
    song = Song.load(args.song)
    with Library.open(args.db) as lib:
        try:
            out = connectivity_experiment(lib, song, bars=args.bars, start_bar=args.start_bar, fps=args.fps,
                                          seed=args.seed)
        except ValueError as err:
            print(f"furitsuke experiment connectivity: error: {err}", file=sys.stderr)
            return 2
    if args.json:
        json.dump(out, sys.stdout)
        sys.stdout.write("\n")
    else:
        for name in ("high", "low"):
            e = out[name]
            print(f"{name:5s} segments {e['segments']}  mean C {np.mean(e['join_cost']):.3f}  "
                  f"accel ratio {e['join_accel_ratio']:.2f}  jerk ratio {e['join_jerk_ratio']:.2f}")
    return 0
