"""One dancer's foot skating against its source takes' (record 042): prints figures, asserts nothing.

    PYTHONPATH=. python bench/bench_foot_lock.py --db LIB --songs vibe tech fishin hungarian --fps 24 25 30 50

``LIB`` one library (``python -m engine library import --db LIB FOLDER``). Per song and rate, the
generated dance's ``foot_skating_ratio`` (``engine.dance.evaluate``), the unlocked dance's (the same
plan, ``feet=False``), the mean of its takes' read at the dance's rate (as
``engine.group.evaluate.source_skating`` reads them), their ratio (issue 26's target: at most 0.5),
and the figures the lock must not spoil: join jerk ratio, beat-alignment margin over the half-beat
control, floor penetration frames. Run with ``PYTHONPATH`` at the checkout to measure.
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

from engine.dance import compose, evaluate as ev
from engine.library.store import Library
from engine.music.song import Song


def source_skating(library, take_ids, fps: float) -> float:
    """Mean foot-skating ratio of the takes, each resampled to ``fps`` first."""
    ratios = []
    for t in sorted(take_ids):
        m = library.take_motion(t)
        ratios.append(ev.foot_skating_ratio(ev.resample_positions(m.world_positions(), m.fps, fps), fps,
                                            m.skeleton.names))
    return float(np.mean(ratios))


def dance_row(library, song, fps: float) -> dict:
    p = compose.plan(library, song, {})
    dance = compose.render(library, song, p, fps=fps)
    loose = compose.render(library, song, p, fps=fps, feet=False)
    r = ev.evaluate(dance.motion, song)
    bb = np.asarray(song.bar_beats)
    span = (bb[0, 0], bb[-1, -1])
    src = source_skating(library, {library.segment(int(s)).take_id for s in dance.assignments}, fps)
    return {"fps": fps, "skating": r["foot_skating_ratio"],
            "unlocked": ev.foot_skating_ratio(loose.motion.world_positions(), fps, span=span),
            "source": src, "ratio": r["foot_skating_ratio"] / src, "jerk": r["join_jerk_ratio"],
            "margin": r["beat_align_aist"] - r["beat_align_control"], "penetration": r["floor_penetration_frames"]}


def bench_args(argv=None):
    """``--db LIB --songs KEY... --fps FPS...``: the parsed arguments and the shared songs whose file
    names hold one of the keys (``FURITSUKE_DATA``'s music folder)."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--db", required=True)
    ap.add_argument("--songs", nargs="+", help="substrings of song file names")
    ap.add_argument("--fps", type=float, nargs="+", default=[30.0])
    args = ap.parse_args(argv)
    music = Path(os.environ.get("FURITSUKE_DATA", "../shared/data")) / "music"
    songs = sorted(p for p in music.iterdir() if p.suffix in (".ogg", ".mp3")
                   and any(k.lower() in p.name.lower() for k in args.songs))
    return args, songs


def main(argv=None):
    args, songs = bench_args(argv)
    rows = []
    with Library.open(args.db) as lib:
        for sp in songs:
            song = Song.load(sp)
            for fps in args.fps:
                row = dict(song=sp.stem[:20], **dance_row(lib, song, fps))
                rows.append(row)
                print(json.dumps({k: round(v, 3) if isinstance(v, float) else v for k, v in row.items()}), flush=True)
    for fps in args.fps:
        rs = [r for r in rows if r["fps"] == fps]
        print(f"{fps:g} fps: ratio mean {np.mean([r['ratio'] for r in rs]):.2f} worst {max(r['ratio'] for r in rs):.2f}; "
              f"jerk mean {np.mean([r['jerk'] for r in rs]):.3f} worst {max(r['jerk'] for r in rs):.3f}; "
              f"margin mean {np.mean([r['margin'] for r in rs]):+.3f} worst {min(r['margin'] for r in rs):+.3f}; "
              f"penetration {max(r['penetration'] for r in rs)}")


if __name__ == "__main__":
    main()
