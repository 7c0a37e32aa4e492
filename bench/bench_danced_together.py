"""Pair detection on the shared salsa takes: prints figures, asserts nothing.

    python bench/bench_danced_together.py [MOTIONS_DIR] [--step N]

For every pair of salsa takes of the two subjects (``60_k`` lead, ``61_j`` follower) the
motion score of :func:`engine.library.danced_together.pair_score` (their files' lengths
ignored: every take against every other, on their overlap, at a lag within ``PAIR_LAG_S``
as if they were equally long), the seven true pairs
(j = k) against the best cross pair (j ≠ k), on the tune half (takes 01-03) and the
hold-out half (04-07), and whether ``find_danced_together`` finds exactly the seven
pairs. ``--step N``: every N-th frame (120 fps -> 60, 30 fps), a re-export's figures;
``--lag S``: the lag searched (± seconds, default ``PAIR_LAG_S``); ``--jitter SEED``: capture
noise added first (1° on every joint, 5 mm on the root).
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402

from engine.formats.takes import load_canonical  # noqa: E402
from engine.library.danced_together import PAIR_LAG_S, PAIR_MIN_SCORE, find_danced_together, pair_score  # noqa: E402
from engine.library.motion_curves import analyse_curves  # noqa: E402
from engine.motion import quat  # noqa: E402
from engine.motion.skeleton import Motion  # noqa: E402


def _jittered(m: Motion, rng) -> Motion:
    """``m`` with every joint turned about a random axis by N(0, 1°) and the root moved by N(0, 5 mm)."""
    axis = rng.normal(size=m.local_rot.shape[:2] + (3,))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    half = 0.5 * rng.normal(0.0, np.deg2rad(1.0), m.local_rot.shape[:2])
    turn = np.concatenate([np.sin(half)[..., None] * axis, np.cos(half)[..., None]], axis=-1)
    return Motion(m.skeleton, m.root_pos + rng.normal(0.0, 0.005, m.root_pos.shape),
                  quat.normalize(quat.mul(m.local_rot, turn)), m.fps)


def main() -> None:
    data = Path(os.environ.get("FURITSUKE_DATA", REPO.parent / "shared" / "data"))
    ap = argparse.ArgumentParser()
    ap.add_argument("motions", nargs="?", default=str(data / "motions"))
    ap.add_argument("--step", type=int, default=1)
    ap.add_argument("--lag", type=float, default=PAIR_LAG_S, help="the lag searched, ± seconds")
    ap.add_argument("--jitter", type=int, default=None, metavar="SEED",
                    help="capture noise first: 1° on every joint, 5 mm on the root (seeded)")
    args = ap.parse_args()
    files = sorted((Path(args.motions) / "cmu_salsa_daz_scaled").glob("*.bvh"))
    an = {}
    for i, p in enumerate(files):
        m = load_canonical(p)
        if args.jitter is not None:
            m = _jittered(m, np.random.default_rng(1000 * args.jitter + i))
        an[p.stem[:5]] = analyse_curves(m.world_positions()[::args.step], float(m.fps) / args.step)
    halves = {"tune 01-03": range(1, 4), "hold-out 04-07": range(4, 8)}
    for name, ks in halves.items():
        true = {k: pair_score(an[f"60_0{k}"], an[f"61_0{k}"], args.lag) for k in ks}
        cross = [(pair_score(an[f"60_0{k}"], an[f"61_0{j}"], args.lag)[0], f"60_0{k}/61_0{j}") for k in ks for j in ks if j != k]
        best = max(cross)
        print(f"{name}: danced together", {f"0{k}": (round(s, 3), round(lag, 3)) for k, (s, lag) in true.items()},
              f"min {min(s for s, _ in true.values()):.3f}; best cross pair {best[0]:.3f} ({best[1]})")
    every = [(pair_score(an[f"60_0{k}"], an[f"61_0{j}"], args.lag)[0], f"60_0{k}/61_0{j}")
             for k in range(1, 8) for j in range(1, 8) if j != k]
    print(f"all 42 cross pairs: best {max(every)[0]:.3f} ({max(every)[1]}); threshold {PAIR_MIN_SCORE}")
    keys = sorted(an)
    groups = find_danced_together([an[k] for k in keys], [f.name for f in files])
    print("found:", [[keys[i] for i in g] for g in groups])


if __name__ == "__main__":
    main()
