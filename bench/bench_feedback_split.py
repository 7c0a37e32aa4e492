"""The tuned and held-out halves behind records 020 and 021 (issue 25): ``experiment taste``
split by the targets' takes, ``experiment style`` split by category.

    python bench/bench_feedback_split.py --db LIB.sqlite [--seeds 0 1 2] [--sessions 200] [--style-sessions 100]

- *taste*: the same draws as ``furitsuke experiment taste --seed S``, the
  sessions whose target is in a take of even id (the tuning half) apart from
  those in a take of odd id (held out); seeds 0–1 were tuned on, seed 2 is
  held out. Printed per seed and half: success@0..5 of the whole-body creator's
  marks, and of the upper-body creator's whole-body and upper-body marks.
- *style*: ``furitsuke experiment style``'s categories, the tuning half (the
  Bandai take, the cmu_cgspeed folder and the salsa routines 01, 03, 05, 07)
  apart from the rest; seen@5 and precision after seen of the Search arm.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from engine.experiments.style import default_categories, run_style  # noqa: E402
from engine.experiments.taste import UPPER_EYE_JOINTS, Eye, run_taste  # noqa: E402
from engine.library.store import Library  # noqa: E402

TUNING_CATEGORIES = ("dataset-1", "cmu_cgspeed/", "60_01", "60_03", "60_05", "60_07")


def _row(label, a) -> str:
    return f"{label:34s} " + " ".join(f"{v:5.3f}" for v in a["success_at"])


def taste_split(lib, seeds, sessions) -> None:
    take = np.asarray(lib.features.take)
    eye, upper = Eye(lib), Eye(lib, joints=UPPER_EYE_JOINTS)
    for seed in seeds:
        for name, half in (("tuning", take % 2 == 0), ("held out", take % 2 == 1)):
            r = run_taste(lib, sessions=sessions, seed=seed, eye=eye, upper_eye=upper, targets_from=half)
            n = r["settings"]["sessions"]
            print(f"seed {seed}, {name} half of the targets ({n} creators)")
            print(_row("  whole-body eye, marks", r["arms"]["marks"]))
            print(_row("  upper-body eye, whole-body marks", r["upper_body"]["marks"]))
            print(_row("  upper-body eye, upper-body marks", r["upper_body"]["upper_marks"]))


def style_split(lib, sessions) -> None:
    cats = default_categories(lib)
    r = run_style(lib, cats, sessions=sessions, arms=("search",))
    for c in r["categories"]:
        half = "tuning" if c["name"].startswith(TUNING_CATEGORIES) else "held out"
        a = c["arms"]["search"]
        print(f"{half:9s} {c['name'][:40]:40s} share {c['share']:.3f}  seen@5 {a['seen_at_5']:.2f}  "
              f"precision {a['precision_after_seen'] if a['precision_after_seen'] is not None else float('nan'):.2f}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--db", required=True, help="library of every shared take")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--sessions", type=int, default=200, help="taste creators per seed (both halves)")
    ap.add_argument("--style-sessions", type=int, default=100, help="style creators per category")
    ap.add_argument("--only", choices=("taste", "style"), default=None)
    args = ap.parse_args()
    with Library.open(args.db) as lib:
        if args.only != "style":
            taste_split(lib, args.seeds, args.sessions)
        if args.only != "taste":
            style_split(lib, args.style_sessions)
    return 0


if __name__ == "__main__":
    sys.exit(main())
