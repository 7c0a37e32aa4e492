"""Does a Not like this mark on the upper body help the upper-body creator? (record 044)

    python bench/bench_part_not_like.py --db LIB.sqlite [--seeds 0 1 3 4 5] [--sessions 100] [--marks both|bad|good]
        [--not-like-utility]

``experiment taste``'s upper-body arm marks only Good (the nearest candidate by
the upper-body eye, on the upper body), so it never reaches a Not like this
mark on a part. Here the same creator (the same targets and bars as
``experiment taste --seed S``) marks on every page, on the upper body:
``both`` Good the nearest and Not like this the farthest by the eye; ``bad``
only Not like this the farthest (every page then a variety page); ``good``
only Good (the taste arm). Prints success@0..5 per seed and pooled by the
targets' takes (even / odd id).

``--not-like-utility``: the ✕ on the part read by the Good mark's part utility
(:func:`engine.search.part_choice.part_utility`) instead of ``β Sim_P``, with
"none of these" a move at ``NONE_DISTANCE`` (the median pair's ``d_P`` on every
shared take), in this process only (:class:`UtilityNotLike`): tried for record
044, not kept.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from engine.experiments import taste  # noqa: E402
from engine.library.features import WHOLE_BODY  # noqa: E402
from engine.library.store import Library  # noqa: E402
from engine.search import guided, part_choice  # noqa: E402
from engine.search.mark_columns import by_part  # noqa: E402
from engine.search.session import DEFAULT_FOCUS, SearchSession  # noqa: E402
from engine.search.similarity import part_lengths  # noqa: E402

NONE_DISTANCE = 0.047  # d_P of the median pair of every shared take (quartiles 0.031 / 0.047 / 0.067)


class UtilityNotLike(SearchSession):
    """A session whose ✕ marks on a part ("moves") read the part utility (see the module).
    Good marks and whole-body ✕ as the code; the ✕ must be on the page (its whole-body column)."""

    def _choices(self, cols, page, good, bad, good_set, bad_set, part_of):
        on_part = [r for r in bad if r in part_of]
        v = super()._choices(cols, page, good, [r for r in bad if r not in part_of], good_set, bad_set, part_of)
        beta = self.focus.beta
        for part, b in by_part(on_part, part_of):
            kept = [r for r in page if r not in bad_set]
            options = list(dict.fromkeys(kept + b))
            lengths = part_lengths(self._feats, part)
            u = part_choice.part_utility(cols(options, part), cols(options, WHOLE_BODY), lengths,
                                         lengths[options], beta)
            none = (np.float32(beta * part_choice.DISPLACEMENT_WEIGHT) * (lengths ** 2 - np.float32(NONE_DISTANCE)))
            none = none.astype(np.float32)[:, None]  # "none of these", less the utility's row constant
            v += guided.choice_evidence(np.hstack([u, none]), np.hstack([u[:, :len(kept)], none]), 1.0)
        return v


def first_hits(lib, eye, seed: int, sessions: int, marks: str, session=SearchSession) -> np.ndarray:
    """``(sessions,)``: the first page (0–5) that shows an acceptable move, inf when none does."""
    ids = np.asarray(lib.ids, dtype=np.int64)
    rng = np.random.default_rng(seed)
    targets, loudness = rng.integers(len(ids), size=sessions), rng.random(sessions)
    hits = np.full(sessions, np.inf)
    for n, (t, bar) in enumerate(zip(targets.tolist(), loudness.tolist())):
        ok = set(eye.acceptable[t].tolist())
        s = session(lib, bar, rho=0.5, page_size=6, measure="moves", focus=DEFAULT_FOCUS)
        page = s.first_page()
        for k in range(6):
            rows = s.rows_of(page).tolist()
            if ok & set(rows):
                hits[n] = k
                break
            d = eye.dist[t, rows]
            g, b = int(ids[rows[int(np.argmin(d))]]), int(ids[rows[int(np.argmax(d))]])
            good, bad = ([g] if marks != "bad" else []), ([b] if marks != "good" else [])
            if k < 5:
                page = s.search(good=good, bad=bad, parts={i: "upper" for i in good + bad})
    return hits, targets


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--db", required=True, help="library of every shared take")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 3, 4, 5])
    ap.add_argument("--sessions", type=int, default=100)
    ap.add_argument("--marks", choices=("both", "bad", "good"), default="both")
    ap.add_argument("--not-like-utility", action="store_true", help="✕ on the part read by the part utility")
    args = ap.parse_args()
    with Library.open(args.db) as lib:
        eye = taste.Eye(lib, joints=taste.UPPER_EYE_JOINTS)
        take = np.asarray(lib.features.take)
        pooled = {0: [], 1: []}
        for seed in args.seeds:
            hits, targets = first_hits(lib, eye, seed, args.sessions, args.marks,
                                       UtilityNotLike if args.not_like_utility else SearchSession)
            print(f"seed {seed}: " + " ".join(f"{np.mean(hits <= k):.3f}" for k in range(6)))
            for h in (0, 1):
                pooled[h].append(hits[take[targets] % 2 == h])
        for h, name in ((0, "even takes"), (1, "odd takes")):
            x = np.concatenate(pooled[h])
            print(f"{name} ({len(x)}): " + " ".join(f"{np.mean(x <= k):.3f}" for k in range(6)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
