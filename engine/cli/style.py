"""``furitsuke experiment style``: does a creator who wants a kind of movement get to see it? (issue 25)

    furitsuke experiment style --db LIB.sqlite [--category PATTERN]... [--min-share F]
        [--generated-routine] [--sessions N] [--seed S] [--rho R] [--similarity moves|eros]
        [--focus NAME] [--json]

Simulated creators each want a *category* of takes (``engine.experiments.style``):
by default every routine and every folder of at least ``--min-share`` of the
library; with ``--category`` the takes whose path or file name matches each
pattern instead. They mark Good that category's candidates (at most 3 a page)
and press Search, or Search with nothing marked / Something different on a
page without one. Prints, per category and arm, *seen@5* (one on pages 0-5)
and *precision after seen* (its share of the 3 pages after the first showing
it), beside random pages. ``--generated-routine`` runs on a temporary copy of
the library with a 3-dancer routine of the demo's moves added
(``engine.demo.routine``), a style the library did not have.
"""
from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

from engine.search.session import DEFAULT_FOCUS
from engine.search.similarity import DEFAULT_MEASURE
from engine.cli.figure4 import add_search_options


def register(subparsers) -> None:
    p = subparsers.add_parser("style", help="does a creator who wants a kind of movement see it? (simulated)")
    p.add_argument("--db", required=True, metavar="LIB.sqlite", help="library file (read only)")
    p.add_argument("--category", action="append", default=[], metavar="PATTERN",
                   help="takes whose path or file name match (fnmatch; repeat for more categories)")
    p.add_argument("--min-share", type=float, default=0.05, metavar="F",
                   help="default categories: at least this share of the library (default 0.05)")
    p.add_argument("--generated-routine", action="store_true",
                   help="add a 3-dancer routine of the demo's moves (on a temporary copy of the library)")
    p.add_argument("--sessions", type=int, default=100, metavar="N", help="simulated creators a category (default 100)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--rho", type=float, default=0.5, metavar="R", help="music weight, eq. 1 (default 0.5)")
    add_search_options(p, default_measure=DEFAULT_MEASURE, default_focus=DEFAULT_FOCUS)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    import sys

    from engine.errors import InputError
    from engine.library.store import Library

    if args.sessions < 1 or not 0.0 <= args.rho <= 1.0 or not 0.0 <= args.min_share <= 1.0:
        print("furitsuke: --sessions must be at least 1, --rho and --min-share in [0, 1]", file=sys.stderr)
        return 2
    db = Path(args.db)
    if not db.is_file():
        raise InputError(db, "no such library file")
    with tempfile.TemporaryDirectory() as tmp:
        if args.generated_routine:
            copy = Path(tmp) / db.name
            shutil.copyfile(db, copy)
            db = copy
        with Library.open(db) as lib:
            if args.generated_routine:
                from engine.demo.routine import FOLDER, add_routine

                add_routine(lib, Path(tmp) / FOLDER)
            if len(lib) < 7:
                raise InputError(args.db, f"the library has {len(lib)} segment(s); the experiment needs at least 7")
            result = _run(lib, args)
    result["settings"]["db"] = str(args.db)
    result["settings"]["generated_routine"] = bool(args.generated_routine)
    if args.json:
        print(json.dumps(result))
    else:
        print_table(result)
    return 0


def _run(lib, args) -> dict:
    from engine.experiments.style import default_categories, pattern_category, run_style

    if args.category:
        cats = [pattern_category(lib, p) for p in args.category]
    else:
        cats = default_categories(lib, args.min_share)
    return run_style(lib, cats, sessions=args.sessions, seed=args.seed, focus=args.focus, measure=args.similarity,
                     rho=args.rho)


def print_table(result) -> None:
    s = result["settings"]
    print(f"style: {s['sessions']} creators a category, {s['library_segments']} segments, similarity "
          f"{s['measure']}, focus {s['focus']}, rho {s['rho']}, seed {s['seed']}")
    print(f"seen@5: {s['seen']}; precision: {s['precision']}")
    arms = list(result["summary"])
    print(f"{'category':44s} {'share':>5s} {'nbrs':>5s}  " + "  ".join(f"{a + ' seen/prec':>20s}" for a in arms))
    for c in result["categories"]:
        cells = []
        for a in arms:
            v = c["arms"][a]
            prec = "-" if v["precision_after_seen"] is None else f"{v['precision_after_seen']:.2f}"
            if v.get("precision_cap") is not None and v["precision_cap"] < 1.0:
                prec += f" ≤{v['precision_cap']:.2f}"
            cells.append(f"{v['seen_at_5']:.2f} / {prec}".rjust(20))
        nbrs = "-" if c.get("neighbours_in_category") is None else f"{c['neighbours_in_category']:.2f}"
        print(f"{(c['name'] + ' (' + c['kind'] + ')')[:44]:44s} {c['share']:5.2f} {nbrs:>5s}  " + "  ".join(cells))
    cells = []
    for a in arms:
        m = result["summary"][a]
        prec = "-" if m["precision_after_seen_min"] is None else f"{m['precision_after_seen_min']:.2f}"
        seen = "-" if m["seen_at_5_min"] is None else f"{m['seen_at_5_min']:.2f}"
        cells.append(f"{seen} / {prec}".rjust(20))
    print(f"{'lowest':44s} {'':11s}  " + "  ".join(cells))
    print("nbrs: the share of each move's 10 nearest under Sim that are of its category; ≤cap: the most precision "
          "could be once the category's moves left unshown are too few for the pages after the first hit")
