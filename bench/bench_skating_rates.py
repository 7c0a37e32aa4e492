"""Why one dancer skates more at some frame rates (record 046): prints figures, asserts nothing.

    PYTHONPATH=. python bench/bench_skating_rates.py --db LIB --songs vibe tech fishin hungarian --fps 24 30

Per rate, summed over the songs: the skating foot-frames read on the dance's own frames (central
differences over them, the measure before record 046), sorted by what ``contacts.lock_feet`` did in
that frame (ramp in, ramp out, held at full weight and of those the last held frame, no lock), and the
same dance rendered at 120 fps, resampled to the rate and read by ``evaluate.foot_skating_ratio``
over its takes' (the same motion at each rate: a rate-independent measure reads it alike).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_foot_lock import source_skating  # noqa: E402
from engine.dance import compose, evaluate as ev  # noqa: E402
from engine.library.store import Library  # noqa: E402
from engine.motion import contacts  # noqa: E402
from engine.music.song import Song  # noqa: E402


def locked(lib, song, plan, fps):
    """The dance at ``fps`` and, per foot, the lock's ``(weights, owner, (held starts, held stops))``."""
    seen, original = [], contacts.lock_weights

    def spy(flags, fps, lo=0, hi=None, release=None, hold=None, take=None):
        out = original(flags, fps, lo, hi, release, hold, take)
        seen.append((out[0], out[1], hold))
        return out
    contacts.lock_weights = spy
    try:
        return compose.render(lib, song, plan, fps=fps), seen
    finally:
        contacts.lock_weights = original


def sort_frames(dance, seen, span, fps, tally):
    names = dance.motion.skeleton.names
    toes = [ev._joint(names, "LeftToeBase"), ev._joint(names, "RightToeBase")]
    sl = ev._frame_slice(dance.motion.n_frames, fps, span)
    p = dance.motion.world_positions()[sl][:, toes]
    contact = p[..., 1] - np.percentile(p[..., 1], 1) < ev.CONTACT_HEIGHT
    skating = contact & (np.linalg.norm(np.gradient(p[..., [0, 2]], axis=0), axis=-1) * fps > ev.SKATE_SPEED)
    tally["contact"] = tally.get("contact", 0) + int(contact.sum())
    for k, (w, owner, (ha, hb)) in enumerate(seen[:2]):
        for f in np.nonzero(skating[:, k])[0] + sl.start:
            o = owner[f]
            cause = "none" if o < 0 else "in" if w[f] < 1 - 1e-9 and f < ha[o] else \
                "out" if w[f] < 1 - 1e-9 else "held_last" if f >= hb[o] - 1 else "held"
            tally[cause] = tally.get(cause, 0) + 1


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--db", required=True)
    ap.add_argument("--songs", nargs="+", help="substrings of song file names")
    ap.add_argument("--fps", type=float, nargs="+", default=[24.0, 30.0])
    args = ap.parse_args(argv)
    music = Path(os.environ.get("FURITSUKE_DATA", "../shared/data")) / "music"
    songs = sorted(p for p in music.iterdir() if p.suffix in (".ogg", ".mp3")
                   and any(k.lower() in p.name.lower() for k in args.songs))
    tallies = {fps: {} for fps in args.fps}
    same = {fps: [] for fps in args.fps}
    with Library.open(args.db) as lib:
        for sp in songs:
            song = Song.load(sp)
            plan = compose.plan(lib, song, {})
            bb = np.asarray(song.bar_beats)
            span = (bb[0, 0], bb[-1, -1])
            fine = compose.render(lib, song, plan, fps=120).motion.world_positions()
            for fps in args.fps:
                dance, seen = locked(lib, song, plan, fps)
                sort_frames(dance, seen, span, fps, tallies[fps])
                src = source_skating(lib, {lib.segment(int(s)).take_id for s in dance.assignments}, fps)
                same[fps].append(ev.foot_skating_ratio(ev.resample_positions(fine, 120, fps), fps, span=span) / src)
    for fps in args.fps:
        t = tallies[fps]
        skating = sum(v for k, v in t.items() if k != "contact")
        print(json.dumps({"fps": fps, "skating": skating, **t,
                          "same_motion_ratio_mean": round(float(np.mean(same[fps])), 3),
                          "same_motion_ratio_worst": round(float(np.max(same[fps])), 3)}), flush=True)


if __name__ == "__main__":
    main()
