"""How well a body part's ``Sim`` agrees with the upper-body creator of ``experiment taste`` (record 030).

    python bench/bench_part_sim.py --db LIB.sqlite [--seeds 0 1] [--sessions 200] [--taste]

On a library of real takes, for the whole body's ``Sim``, the part's ``Sim``
(record 020: the best cosine of the part's joint positions, at σ / 2) and the
displacement record 030 tried (how far the part's joints are apart, in metres,
at the best shift: ``exp(−d / reach²)``, ``d`` the mean square over the joints
and the bar), each half of the rows (takes of even id, tuned on; odd id, held out):

- *nn10*: the share of each move's 10 nearest by the eye (``UPPER_EYE_JOINTS``)
  that are among its 10 nearest by the ``Sim``;
- *r1, r2, r3*: how often the ``Sim``'s nearest, second and third are among the
  eye's 3 nearest;
- *page 0*: in the sessions of ``experiment taste --seed S`` whose target is in
  that half, how often the ``Sim`` and the eye pick the same move of page 0 as
  nearest the target (the mark the creator makes).

``--taste``: also the upper-body arm's success@0..5 on each half, with the
displacement put in place of the part's ``Sim`` (the comparison record 030
made; the rest of the search is the same code).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from engine.experiments import taste  # noqa: E402
from engine.library.features import PART_LINKS  # noqa: E402
from engine.library.store import Library  # noqa: E402
from engine.search import similarity as simmod  # noqa: E402
from engine.search.session import SearchSession  # noqa: E402

REACH = 0.17  # metres: the displacement's Sim is 1/e at this RMS distance of the part's joints (record 030)


def part_positions(feats, part) -> np.ndarray:
    """Each row's part joint positions, pose block by pose block, in metres: ``(N, 9, 3·J)``."""
    m = _unscaled(part)
    traj = feats.traj.astype(np.float64)
    return traj.reshape(len(traj), -1, simmod.TRAJ_POSE_DIM) @ m.T


def _unscaled(part) -> np.ndarray:
    """``engine.library.features.PART_POSITIONS[part]`` before its scaling to a largest singular value of 1."""
    from engine.library.features import LINK_WEIGHTS, LINKS
    from engine.motion.skeleton import CANONICAL, J

    rest, ends, rows = CANONICAL.rest_positions(), {b: (i, a) for i, (a, b) in enumerate(LINKS)}, []
    for link in PART_LINKS[part]:
        row, joint = np.zeros(len(LINKS)), LINKS[link][1]
        while joint in ends:
            i, joint = ends[joint]
            row[i] = np.linalg.norm(rest[J[LINKS[i][1]]] - rest[J[LINKS[i][0]]]) / np.sqrt(LINK_WEIGHTS[i])
        rows.append(row)
    return np.kron(np.array(rows), np.eye(3))


def displacement_030(feats, rows_a, rows_b, compiled, part, reach: float = REACH) -> np.ndarray:
    """Record 030's part ``Sim``: ``exp(−min_s |p_a − shift_s p_b|² / J / reach²)`` (numpy)."""
    pos = part_positions(feats, part)
    n, dim = len(pos), pos.shape[2]
    sq = (pos ** 2).sum(axis=(1, 2))
    longest = float(np.sqrt(sq.max())) or 1.0  # every row scaled by one length, so no product passes 1
    padded = np.zeros((n, simmod.TRAJ_DIM), np.float32)  # each pose block padded to 48 numbers
    padded.reshape(n, 9, simmod.TRAJ_POSE_DIM)[:, :, :dim] = pos / longest
    a = np.arange(n) if rows_a is None else np.asarray(rows_a)
    b = np.asarray(rows_b)
    dot = (simmod._moves_numpy(padded[a], padded[b], sigma=1.0, log=True).astype(np.float64) + 1.0) * longest ** 2
    d = np.maximum(sq[a][:, None] + sq[b][None, :] - 2.0 * dot, 0.0) / (dim // 3)
    return np.exp(-d / reach ** 2).astype(np.float32)


def agreement(S, dist, rows, pages) -> str:
    S, D = S.astype(np.float64).copy(), dist.copy()
    np.fill_diagonal(S, -np.inf)
    np.fill_diagonal(D, np.inf)
    by_sim, by_eye = np.argsort(-S, axis=1, kind="stable"), np.argsort(D, axis=1, kind="stable")
    nn10 = np.mean([len(set(by_sim[i, :10]) & set(by_eye[i, :10])) / 10 for i in rows])
    r = [np.mean([by_sim[i, j] in set(by_eye[i, :3]) for i in rows]) for j in range(3)]
    page0 = np.mean([np.argmax(S[t, p]) == np.argmin(D[t, p]) for t, p in pages if t not in p])
    return f"nn10 {nn10:.3f}  r1 {r[0]:.2f} r2 {r[1]:.2f} r3 {r[2]:.2f}  page 0 {page0:.3f} ({len(pages)} sessions)"


def first_pages(lib, seeds, sessions) -> list[tuple[int, list[int]]]:
    out, N = [], len(lib.ids)
    for seed in seeds:
        rng = np.random.default_rng(seed)
        targets, loudness = rng.integers(N, size=sessions), rng.random(sessions)
        for t, bar in zip(targets, loudness):
            s = SearchSession(lib, float(bar))
            out.append((int(t), s.rows_of(s.first_page()).tolist()))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--db", required=True, help="library of every shared take")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--sessions", type=int, default=200)
    ap.add_argument("--taste", action="store_true", help="also success@k of upper-body marks, either part Sim")
    args = ap.parse_args()
    with Library.open(args.db) as lib:
        f, N = lib.features, len(lib.ids)
        take, every = np.asarray(f.take), np.arange(N)
        eye = taste.Eye(lib, joints=taste.UPPER_EYE_JOINTS)
        pages = first_pages(lib, args.seeds, args.sessions)
        sims = {"whole-body Sim": simmod.similarity_matrix(f, every, every, "moves"),
                "part Sim (record 020)": simmod.similarity_matrix(f, every, every, "moves", part="upper"),
                "displacement (030)": displacement_030(f, every, every, False, "upper")}
        for name, half in (("even takes (tuned)", 0), ("odd takes (held out)", 1)):
            rows = np.flatnonzero(take % 2 == half)
            print(name)
            for label, S in sims.items():
                print(f"  {label:24s} {agreement(S, eye.dist, rows, [p for p in pages if take[p[0]] % 2 == half])}")
        if args.taste:
            now = simmod._moves_part
            for label, fn in (("part Sim (record 020)", now), ("displacement (030)", displacement_030)):
                simmod._moves_part = fn
                for name, half in (("even takes", 0), ("odd takes", 1)):
                    for seed in args.seeds:
                        r = taste.run_taste(lib, sessions=args.sessions, seed=seed, upper_eye=eye,
                                            targets_from=take % 2 == half)
                        a = r["upper_body"]["upper_marks"]["success_at"]
                        print(f"{label:24s} seed {seed} {name} ({r['settings']['sessions']}): "
                              + " ".join(f"{v:.3f}" for v in a))
            simmod._moves_part = now
    return 0


if __name__ == "__main__":
    sys.exit(main())
