"""The capsule bodies against two bodies danced together: the seven CMU salsa pairs as captured.

A sanity figure for ``engine.group.bodies``: partners in a salsa hold touch (hands, arms, a turn
under the arm), so some overlap is expected; a body model that overlapped in most frames, or
never came near, would be wrong. Prints per pair the share of frames whose capsules overlap,
the smallest clearance and the median root distance (the scaled copies' roots, as captured).

    python bench/bench_group_salsa.py [--data $FURITSUKE_DATA]
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from engine.formats.takes import load_canonical  # noqa: E402
from engine.group import bodies as bd  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=os.environ.get("FURITSUKE_DATA", "../shared/data"))
    a = ap.parse_args(argv)
    folder = Path(a.data) / "motions" / "cmu_salsa_daz_scaled"
    for k in range(1, 8):
        lead, follow = (load_canonical(folder / f"{s}_{k:02d}_scaled.bvh") for s in (60, 61))
        n = min(lead.n_frames, follow.n_frames)
        a_, b_ = bd.body(lead.slice(0, n)), bd.body(follow.slice(0, n))
        over = bd.overlap_frames(a_, b_)
        dist = np.linalg.norm(lead.root_pos[:n, [0, 2]] - follow.root_pos[:n, [0, 2]], axis=1)
        print(f"pair {k:02d}: {n} frames, overlap in {len(over) / n:.3f} of them, smallest clearance "
              f"{bd.min_clearance(a_, b_):+.3f} m, root distance median {np.median(dist):.2f} m "
              f"(min {dist.min():.2f})", flush=True)


if __name__ == "__main__":
    main()
