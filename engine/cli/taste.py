"""``furitsuke experiment taste``: do the marks find the move a creator has in mind? (SPEC §4)

    furitsuke experiment taste --db LIB.sqlite [--sessions N] [--searches K] [--seed S]
        [--rho R] [--similarity moves|eros] [--focus NAME] [--no-upper-body] [--json] [--plot FIG.png]

Simulated creators, each with a hidden target move, mark Good on every page
the candidate nearest it *by their own eye* (a pose-trajectory distance, not
the search's ``Sim``; ``engine.experiments.taste``). Prints ``success@k`` (the
target or one of its nearest few has been on a page by search k) and the
median number of searches to success, for four arms on the same targets
and bars: marks, ≈ (More like this) on that candidate instead of a mark,
Search with no marks, and random unseen pages. Then, unless
``--no-upper-body``, a creator whose eye judges only the arms and upper body,
on the same targets: whole-body marks, marks on the upper body, random pages.
"""
from __future__ import annotations

import json

from engine.search.session import DEFAULT_FOCUS
from engine.search.similarity import DEFAULT_MEASURE
from engine.cli.figure4 import add_search_options, check_experiment_args, save_figure


def register(subparsers) -> None:
    p = subparsers.add_parser("taste", help="do the marks find the wanted move? (simulated creators)")
    p.add_argument("--db", required=True, metavar="LIB.sqlite", help="library file")
    p.add_argument("--sessions", type=int, default=200, metavar="N", help="simulated creators (default 200)")
    p.add_argument("--searches", type=int, default=5, metavar="K", help="Search presses per creator (default 5)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--rho", type=float, default=0.5, metavar="R", help="music weight, eq. 1 (default 0.5)")
    add_search_options(p, default_measure=DEFAULT_MEASURE, default_focus=DEFAULT_FOCUS)
    p.add_argument("--no-upper-body", dest="upper_body", action="store_false",
                   help="leave out the upper-body creator (eye on the arms and upper body; marks on the upper body)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FIG.png", default=None, help="also draw success@k per arm (matplotlib)")
    p.set_defaults(func=run)


def run(args) -> int:
    from engine.errors import InputError
    from engine.experiments.taste import run_taste
    from engine.library.store import Library

    status, plt = check_experiment_args(args)
    if status:
        return status
    with Library.open(args.db) as lib:
        if len(lib) < 7:
            raise InputError(args.db, f"the library has {len(lib)} segment(s); the experiment needs at least 7")
        result = run_taste(lib, sessions=args.sessions, searches=args.searches, seed=args.seed, rho=args.rho,
                           measure=args.similarity, focus=args.focus, upper_body=args.upper_body)
    result["settings"]["db"] = str(args.db)
    if plt is not None:
        _draw(plt, result, args.plot)
    if args.json:
        print(json.dumps(result))
        return 0
    s = result["settings"]
    print(f"taste: {s['sessions']} creators, {s['library_segments']} segments, similarity {s['measure']}, "
          f"focus {s['focus']}, rho {s['rho']}, seed {s['seed']}")
    print(f"success: {s['success']}; loudness {s['loudness']}")
    K = s["searches"]
    for who, title in (("arms", None), ("upper_body", "upper-body eye: " + s.get("upper_body_eye", ""))):
        if who not in result:
            continue
        if title:
            print(title)
        print("arm         " + " ".join(f"  @{k}" for k in range(K + 1)) + "  median searches")
        for arm, a in result[who].items():
            med = "-" if a["median_searches"] is None else f"{a['median_searches']:g}"
            print(f"{arm:11s} " + " ".join(f"{v:4.2f}" for v in a["success_at"]) + f"  {med}")
    return 0


def _draw(plt, result, path) -> None:
    fig, ax = plt.subplots(figsize=(5, 3.6), dpi=120)
    for who, a_ in (("", "arms"), ("upper eye: ", "upper_body")):
        for arm, a in result.get(a_, {}).items():
            ax.plot(range(len(a["success_at"])), a["success_at"], marker="o" if not who else "s",
                    linestyle="-" if not who else "--", label=who + arm.replace("_", " "))
    s = result["settings"]
    ax.set_xlabel("number of searches k")
    ax.set_ylabel("success@k")
    ax.set_ylim(0, 1)
    ax.set_title(f"taste: {s['sessions']} creators, {s['library_segments']} segments, {s['measure']}/{s['focus']}",
                 fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    save_figure(plt, fig, path)
