"""How far could any page rule keep one routine on the pages? (issue 25 item 6, docs/decisions/026)

    python bench/bench_style_ceiling.py --db LIB.sqlite [--k 6 18]

``experiment style`` asks for 0.80 of the pages after a routine's first move to
be of that routine. A page rule steered by a similarity cannot keep a routine
on the pages much better than its moves' nearest neighbours under that
similarity are of the routine. Per routine of the library (takes danced
together, at least ``MIN_SHARE`` of it), this prints:

- ``eta2``: per style feature a creator would accept (energy, travel, turning,
  the body's extent, the spread of its poses, the tempo), the share of its
  variance over the routines' moves that lies between the routines (1: the
  feature alone tells them apart; near the routines' count over the moves': no
  more than chance);
- the share of each routine move's ``k`` nearest moves that are of the same
  routine, under ``Sim`` (the "moves" measure), under the best linear
  combination of the non-tempo features fitted on the routines' own labels
  (Fisher's discriminant: an *oracle*, more than any number of marks could
  teach), ``Sim`` plus that, and ``Sim`` plus the tempo term of
  ``engine.search.tempo_feedback`` at weight ``γ`` (distance ``1 − Sim + γ (1 − a)``).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from engine.experiments.style import MIN_SHARE, default_categories  # noqa: E402
from engine.library.features import J, heading  # noqa: E402
from engine.library.store import Library  # noqa: E402
from engine.search.similarity import DEFAULT_MEASURE, similarity_matrix  # noqa: E402
from engine.search.tempo_feedback import TEMPO_WIDTH  # noqa: E402

FEATURES = ("energy", "travel", "path", "turning", "hand_reach", "hand_height", "foot_spread", "hip_height",
            "bounce", "pose_spread_1", "pose_spread_2", "pose_spread_3")


def style_features(lib) -> np.ndarray:
    """``(N, len(FEATURES))``: per segment the intensity (body heights/s), the hips'
    net and total horizontal travel (m/s), turning (rad/s), the hands' mean
    horizontal reach and height from the hips and the feet's spread (m), the hips'
    mean height and its standard deviation (m), and the first three eigenvalues
    of the pose covariance (``features.eig_vals``)."""
    out = np.zeros((len(lib.ids), len(FEATURES)))
    cache = {}
    for i, s in enumerate(lib.segments):
        if s.take_id not in cache:
            m = lib.take_motion(s.take_id)
            cache.clear()
            cache[s.take_id] = (m, m.world_positions(), np.unwrap(heading(m)))
        m, pos, yaw = cache[s.take_id]
        a, b = s.start_frame, s.end_frame
        dur = (b - a) / m.fps
        p = pos[a:b]
        hips = p[:, J["Hips"]]
        hands = p[:, [J["LeftHand"], J["RightHand"]]] - hips[:, None]
        feet = p[:, [J["LeftFoot"], J["RightFoot"]]]
        out[i] = [lib.features.intensity[i],
                  np.linalg.norm(hips[-1, [0, 2]] - hips[0, [0, 2]]) / dur,
                  np.linalg.norm(np.diff(hips[:, [0, 2]], axis=0), axis=1).sum() / dur,
                  np.abs(np.diff(yaw[a:b])).sum() / dur,
                  np.linalg.norm(hands[..., [0, 2]], axis=-1).mean(), hands[..., 1].mean(),
                  np.linalg.norm(feet[:, 0, [0, 2]] - feet[:, 1, [0, 2]], axis=-1).mean(),
                  hips[:, 1].mean(), hips[:, 1].std(), *lib.features.eig_vals[i, :3]]
    return out


def between_share(x, label) -> float:
    """Share of ``x``'s variance (over the labelled rows) between the labels' means."""
    mean = x.mean()
    total = ((x - mean) ** 2).sum()
    between = sum((label == k).sum() * (x[label == k].mean() - mean) ** 2 for k in np.unique(label))
    return float(between / total) if total > 0 else 0.0


def fisher_projection(x, label, dims: int = 6) -> np.ndarray:
    """Fisher's discriminant directions ``(F, dims)`` of standardised ``x`` for ``label``."""
    mean = x.mean(0)
    within, between = np.zeros((x.shape[1],) * 2), np.zeros((x.shape[1],) * 2)
    for k in np.unique(label):
        xk = x[label == k]
        d = xk - xk.mean(0)
        within += d.T @ d
        m = (xk.mean(0) - mean)[:, None]
        between += len(xk) * m @ m.T
    vals, vecs = np.linalg.eig(np.linalg.solve(within + 1e-6 * np.eye(len(within)), between))
    return vecs[:, np.argsort(-vals.real)[:dims]].real


def same_routine_share(dist, label, k: int) -> list[float]:
    """Per routine, the share of its moves' ``k`` nearest moves (under ``dist``) in it."""
    d = dist.copy()
    np.fill_diagonal(d, np.inf)
    near = np.argsort(d, axis=1)[:, :k]
    return [round(float((label[near[label == r]] == r).mean()), 3) for r in range(label.max() + 1)]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--db", required=True)
    p.add_argument("--k", type=int, nargs="+", default=[6, 18])
    args = p.parse_args()
    with Library.open(args.db) as lib:
        cats = [c for c in default_categories(lib, MIN_SHARE) if c.kind == "routine" and "+" in c.name]
        label = np.full(len(lib.ids), -1)
        for r, c in enumerate(cats):
            label[c.rows] = r
        bpm = {t.id: t.bpm for t in lib.takes}
        z = np.log([bpm[s.take_id] for s in lib.segments])
        x = style_features(lib)
        rows = np.arange(len(lib.ids))
        sim = similarity_matrix(lib.features, rows, rows, DEFAULT_MEASURE).astype(np.float64)
    on = label >= 0
    print("routines:", ", ".join(f"{r}={c.name}" for r, c in enumerate(cats)))
    print("chance (routine's share of the routines' moves):", np.round(np.bincount(label[on]) / on.sum(), 3).tolist())
    print("eta2 tempo", round(between_share(z[on], label[on]), 3),
          " ".join(f"{n} {between_share(x[on, j], label[on]):.3f}" for j, n in enumerate(FEATURES)))
    xs = (x - x.mean(0)) / np.where(x.std(0) > 0, x.std(0), 1.0)
    y = xs @ fisher_projection(xs[on], label[on])
    y = (y - y[on].mean(0)) / y[on].std(0)
    oracle = np.sqrt(((y[:, None] - y[None]) ** 2).sum(-1))
    tempo = 1.0 - np.exp(-0.5 * ((z[:, None] - z[None]) / TEMPO_WIDTH) ** 2)
    sub = np.ix_(on, on)  # neighbours among the routines' moves (the others are told apart by Sim already)
    lab = label[on]
    for k in args.k:
        print(f"k={k}")
        print("  Sim                   ", same_routine_share((1 - sim)[sub], lab, k))
        print("  oracle style features ", same_routine_share(oracle[sub], lab, k))
        print("  Sim + 0.2 oracle      ", same_routine_share((1 - sim + 0.2 * oracle)[sub], lab, k))
        for gamma in (0.5, 2.0):
            print(f"  Sim + {gamma} tempo       ", same_routine_share((1 - sim + gamma * tempo)[sub], lab, k))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
