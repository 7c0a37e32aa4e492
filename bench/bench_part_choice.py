"""How well choice models predict the upper-body creator's Good mark (record 037).

    python bench/bench_part_choice.py --db LIB.sqlite [--seeds 0 1 3 4 5] [--sessions 200] [--not-like]

The pages are those the upper-body arm of ``experiment taste --seed S`` sees
(upper-body marks, this code). For each page whose session's target is in a
take of even id (the tuning half) or odd id (held out), and for several
moves ``x`` (the target, 20 drawn from that half, the target's 10 nearest by
the eye), the choice is the page's move nearest ``x`` by the upper-body eye:
what the creator would mark with ``x`` in mind. Each model is a Luce choice
``P(g | x) ∝ exp(u(x, g))``; its weights are fitted by maximum likelihood
(Nelder–Mead) on each half, and printed with the mean negative log-likelihood
of the choices, at the fitted weights and at the code's, and how often the
model's likeliest move is the eye's:

- ``β Sim_P``: the part's ``Sim`` (the choice model before record 037, β 20);
- ``β_P Sim_P + β_W Sim``: the part's and the whole body's ``Sim``;
- ``−β_D d_P + β_W Sim``: the part's joints' squared distance at the best shift
  (:func:`engine.search.part_choice.part_displacement`) and the whole body's
  ``Sim``, the model of :mod:`engine.search.part_choice` (at the code's β 20:
  ``β_D`` = 680, ``β_W`` = 8).

``--not-like`` (record 044): the same pages read as a Not like this mark on
the part, the page's move *farthest* from ``x`` by the eye, what a creator
with ``x`` in mind would mark ✕ first. Each model is then a Luce choice of the
worst, ``P(b | x) ∝ exp(−u(x, b))``: its weights start at the code's negated
(a ✕ on a part reads ``β Sim_P``, β 20), so a fitted weight has the opposite
sign of the Good mark's.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from engine.experiments import taste  # noqa: E402
from engine.library.store import Library  # noqa: E402
from engine.search import part_choice  # noqa: E402
from engine.search import similarity as simmod  # noqa: E402
from engine.search.session import DEFAULT_FOCUS, FOCUSES  # noqa: E402


def session_pages(lib, eye, seeds, sessions) -> list[tuple[int, list[int]]]:
    """``(target, page rows)`` of every page the upper-body arm sees, pages 0–5."""
    ids, N, out = np.asarray(lib.ids, dtype=np.int64), len(lib.ids), []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        targets, loudness = rng.integers(N, size=sessions), rng.random(sessions)
        for t, bar in zip(targets.tolist(), loudness.tolist()):
            for rows in taste._pages("upper_marks", lib, ids, bar, t, eye, 5, 0.5, "moves", DEFAULT_FOCUS, 6, None):
                if len(rows) == 6:
                    out.append((t, rows))
    return out


def choice_sets(pages, dist, take, half, rng, worst: bool = False):
    """``x (C,)``, the pages ``(C, 6)`` and the eye's choice ``(C,)`` for targets in ``half``:
    the page's move nearest ``x`` by the eye, or with ``worst`` the farthest (a ✕)."""
    xs, ps = [], []
    rows_h = np.flatnonzero(take % 2 == half)
    for t, rows in pages:
        if take[t] % 2 == half:
            x = np.concatenate([[t], rng.choice(rows_h, 20), np.argsort(dist[t], kind="stable")[1:11]])
            xs.extend(x.tolist())
            ps.extend([rows] * len(x))
    x, p = np.array(xs), np.array(ps)
    d = dist[x[:, None], p]
    return x, p, (np.argmax(d, axis=1) if worst else np.argmin(d, axis=1))


def nll(weights, feats, choice) -> float:
    u = sum(w * f for w, f in zip(weights, feats))
    u = u - u.max(axis=1, keepdims=True)
    return float(-(u[np.arange(len(choice)), choice] - np.log(np.exp(u).sum(axis=1))).mean())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--db", required=True, help="library of every shared take")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 3, 4, 5])
    ap.add_argument("--sessions", type=int, default=200)
    ap.add_argument("--not-like", action="store_true", help="fit the eye's Not like this mark (the farthest) instead")
    args = ap.parse_args()
    beta = FOCUSES[DEFAULT_FOCUS].beta
    with Library.open(args.db) as lib:
        f, every = lib.features, np.arange(len(lib.ids))
        take = np.asarray(f.take)
        eye = taste.Eye(lib, joints=taste.UPPER_EYE_JOINTS)
        sp = simmod.similarity_matrix(f, every, every, "moves", part="upper").astype(np.float64)
        sw = simmod.similarity_matrix(f, every, every, "moves").astype(np.float64)
        lengths = simmod.part_lengths(f, "upper")
        dp = part_choice.part_displacement(sp, lengths, lengths).astype(np.float64)
        pages = session_pages(lib, eye, args.seeds, args.sessions)
        models = (("beta Sim_P", (sp,), [beta]),
                  ("b_P Sim_P + b_W Sim", (sp, sw), [beta, 0.0]),
                  ("-b_D d_P + b_W Sim", (dp, sw), [-beta * part_choice.DISPLACEMENT_WEIGHT,
                                                     beta * part_choice.WHOLE_BODY_WEIGHT]))
        sign = -1.0 if args.not_like else 1.0
        models = [(label, mats, [sign * w for w in code]) for label, mats, code in models]
        for name, half in (("even takes (tuned)", 0), ("odd takes (held out)", 1)):
            x, p, choice = choice_sets(pages, eye.dist, take, half, np.random.default_rng(0), args.not_like)
            print(f"{name}: {len(x)} {'Not like this marks' if args.not_like else 'choices'}")
            for label, mats, code in models:
                feats = [m[x[:, None], p] for m in mats]
                fit = minimize(nll, code, args=(feats, choice), method="Nelder-Mead")
                u = sum(w * v for w, v in zip(fit.x, feats))
                print(f"  {label:22s} fitted {np.round(fit.x, 1)}  nll {fit.fun:.3f} (at the code's "
                      f"{np.round(code, 1)}: {nll(code, feats, choice):.3f})  likeliest = eye's "
                      f"{np.mean(u.argmax(axis=1) == choice):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
