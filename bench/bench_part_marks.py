"""What a mark on one body part costs a Search press (issue 25 item 4), in feature passes.

    python bench/bench_part_marks.py [--sizes 10000 100000] [--repeats 5]

On the synthetic libraries of ``bench/bench_search.py`` (measure "moves", Focus
quick), per size: one plain pass over the ``traj`` array (the memory floor),
then a prepared Search press (``prepare_search(parts=...)`` first, as the editor does
while the page is on screen, with the body parts of the page's marks) with one Good mark on the whole body, the same press with
the mark on the arms and upper body, and the same as Something different. Each
press is given in ms and in passes (press / plain pass). The part's row lengths
(``similarity.part_lengths``, a pass once per library) are computed before
timing, as the first part press of a library computes them once.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_search import synthetic_library  # noqa: E402
from engine.search import kernel as moves_kernel  # noqa: E402
from engine.search.session import SearchSession  # noqa: E402
from engine.search.similarity import part_lengths  # noqa: E402


def _ms(fn) -> float:
    t = time.perf_counter()
    fn()
    return (time.perf_counter() - t) * 1e3


def bench(n: int, repeats: int) -> dict:
    lib = synthetic_library(n)
    arr = lib.features.traj
    ones = np.ones(arr.shape[1], dtype=np.float32)
    lengths_ms = _ms(lambda: part_lengths(lib.features, "upper"))
    rows = {"plain": [], "whole": [], "upper": [], "upper, something different": []}
    rng = np.random.default_rng(1)
    for _ in range(repeats):
        bar = float(rng.random())
        base = SearchSession(lib, bar, focus="quick")
        page = base.first_page()
        for name in ("whole", "upper", "upper, something different"):
            s = base.copy()
            parts = {page[0]: "upper"} if name != "whole" else None
            s.prepare_search(parts=set((parts or {}).values()))  # as the editor does, with the page's toggles
            rows["plain"].append(_ms(lambda: arr @ ones))
            if name.endswith("different"):
                rows[name].append(_ms(lambda: s.something_different(good=[page[0]], parts=parts)))
            else:
                rows[name].append(_ms(lambda: s.search(good=[page[0]], parts=parts)))
    med = {k: float(np.median(v)) for k, v in rows.items()}
    return {"n": n, "lengths_ms": lengths_ms, **med}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[10000, 100000])
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args(argv)
    print(f"moves kernel: {'ready' if moves_kernel.available() else 'not available, numpy'}")
    print(f"{'segments':>9} {'pass ms':>8} {'lengths ms':>10} {'whole ms':>9} {'passes':>6} {'upper ms':>9} "
          f"{'passes':>6} {'upper+different ms':>18} {'passes':>6}")
    for n in args.sizes:
        r = bench(n, args.repeats)
        ps = r["plain"]
        print(f"{n:>9} {ps:8.1f} {r['lengths_ms']:10.1f} {r['whole']:9.1f} {r['whole'] / ps:6.2f} {r['upper']:9.1f} "
              f"{r['upper'] / ps:6.2f} {r['upper, something different']:18.1f} "
              f"{r['upper, something different'] / ps:6.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
