"""Where the locked dance's kinematic beats come from (record 047): prints figures, asserts nothing.

    PYTHONPATH=. python bench/bench_beat_minima.py --db LIB --songs vibe tech fishin hungarian --fps 30

Per song and rate, one plan rendered three ways in one process: unlocked (``feet=False``), locked with
each foot held from its contact's start only (``contacts.HOLD_GROW_S`` = 0, record 012's hold on
today's lock) and locked as the engine locks it (held from touchdown, record 042). For each: the AIST++
kinematic beats (``evaluate.kinematic_beats_aist`` at 60 fps over the bar span), the share within 3
frames of a music beat, the margin over the half-beat control, how many fall where both feet stand
still (each foot's heel or toe slower than ``STILL_MPS`` over the floor), and how many are left once the feet's speeds
(ankles, toes) are smoothed by ``SMOOTH_FRAMES``: the minima made by the feet's own quick changes of
speed, not the body's.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.signal import argrelextrema

from engine.dance import compose, evaluate as ev
from engine.library.store import Library
from engine.motion import contacts
from engine.motion.skeleton import J
from engine.music.song import Song

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.bench_foot_lock import bench_args  # noqa: E402

STILL_MPS = 0.05  # m/s horizontally: a heel or toe slower than this stands still
SMOOTH_FRAMES = 3.0  # Gaussian sigma at 60 fps (50 ms) on the feet's speeds
FEET = [J[f"{s}{p}"] for s in ("Left", "Right") for p in ("Foot", "ToeBase")]


def minima_figures(pos, fps: float, song) -> dict:
    """The kinematic beats of joint positions ``(F, J, 3)`` at ``fps`` against the song's beats."""
    bb = np.asarray(song.bar_beats)
    span = (bb[0, 0], bb[-1, -1])
    p, t0 = ev._span_positions(pos, fps, span, ev.ANALYSIS_FPS)
    beats = np.asarray(song.beats)
    mb = ev._music_frames(beats, t0, len(p), ev.ANALYSIS_FPS)
    speed = ev._speed(p)
    kb = ev.kinematic_beats_aist(p)
    flat = np.linalg.norm(np.gradient(p[:, FEET][..., [0, 2]], axis=0), axis=-1) * ev.ANALYSIS_FPS
    still = np.minimum(flat[:, 0::2], flat[:, 1::2]) < STILL_MPS  # (F, 2): heel or toe, per foot
    smooth = speed.copy()
    smooth[:, FEET] = gaussian_filter1d(speed[:, FEET], SMOOTH_FRAMES, axis=0)
    d = np.abs(kb[:, None] - mb[None, :]).min(axis=1) if len(kb) and len(mb) else np.zeros(0)
    return {"beats": int(len(kb)), "within3": float(np.mean(d <= 3)) if len(d) else 0.0,
            "margin": ev.beat_align_aist(pos, fps, beats, span=span) - ev.beat_align_control(pos, fps, beats, span=span),
            "both_still": int(np.all(still[kb], axis=1).sum()),
            "feet_smoothed": int(len(argrelextrema(smooth.sum(axis=1), np.less, order=ev.AIST_ORDER)[0]))}


def renders(library, song, fps: float) -> dict:
    """The plan's dance unlocked, held from the contacts' starts, and held from touchdown."""
    p = compose.plan(library, song, {})
    out = {"unlocked": compose.render(library, song, p, fps=fps, feet=False)}
    grow = contacts.HOLD_GROW_S
    try:
        contacts.HOLD_GROW_S = 0.0
        out["from contact"] = compose.render(library, song, p, fps=fps)
    finally:
        contacts.HOLD_GROW_S = grow
    out["from touchdown"] = compose.render(library, song, p, fps=fps)
    return {k: minima_figures(d.motion.world_positions(), fps, song) for k, d in out.items()}


def main(argv=None):
    args, songs = bench_args(argv)
    total: dict = {}
    with Library.open(args.db) as lib:
        for sp in songs:
            song = Song.load(sp)
            for fps in args.fps:
                for way, fig in renders(lib, song, fps).items():
                    print(json.dumps({"song": sp.stem[:20], "fps": fps, "way": way,
                                      **{k: round(v, 3) for k, v in fig.items()}}), flush=True)
                    t = total.setdefault(way, {k: [] for k in fig})
                    for k, v in fig.items():
                        t[k].append(v)
    for way, t in total.items():
        n = sum(t["beats"])
        within = sum(b * w for b, w in zip(t["beats"], t["within3"])) / max(n, 1)
        print(f"{way}: {n} kinematic beats, {within:.3f} within 3 frames of a music beat, margin mean "
              f"{np.mean(t['margin']):+.3f}; {sum(t['both_still'])} with both feet still; "
              f"{sum(t['feet_smoothed'])} with the feet's speeds smoothed")


if __name__ == "__main__":
    main()
