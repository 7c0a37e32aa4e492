"""``furitsuke experiment figure4``: the paper's §4.1 experiment (SPEC §4, figure 4).

    furitsuke experiment figure4 --db LIB.sqlite --song SONG [--sessions N]
        [--searches K] [--seed S] [--rho R] [--no-control] [--json] [--plot FIG.png]

Simulated creators search a random bar of the song for a hidden random target
segment, marking good on every page the candidate nearest the target
(``engine.search.session.simulate_figure4``). Prints, per number of searches ``k``, the
mean pairwise dissimilarity of the page (eq. 9) averaged over the sessions,
beside the same for a control creator who marks nothing;
``--json`` prints one JSON object instead of a table. ``--plot`` draws the
curve like the paper's figure 4 (needs the optional ``matplotlib``).
"""
from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path
from engine.atomic import replacing
from engine.search.session import FOCUSES
from engine.search.similarity import MEASURES


def add_search_options(p, *, default_measure: str, default_focus: str) -> None:
    """``--similarity`` and ``--focus``, shared by the search experiments."""
    p.add_argument("--similarity", choices=MEASURES, default=default_measure,
                   help=f"Sim used by the search (default {default_measure})")
    p.add_argument("--focus", choices=tuple(FOCUSES), default=default_focus,
                   help=f"how fast pages narrow to the marks (default {default_focus})")


def register(subparsers) -> None:
    p = subparsers.add_parser("figure4", help="relevance-feedback diversity vs number of searches (paper fig. 4)")
    p.add_argument("--db", required=True, metavar="LIB.sqlite", help="library file")
    p.add_argument("--song", required=True, metavar="SONG", help="song file (wav, flac, ogg, mp3)")
    p.add_argument("--sessions", type=int, default=100, metavar="N", help="simulated search sessions (default 100)")
    p.add_argument("--searches", type=int, default=10, metavar="K", help="Search presses per session (default 10)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--rho", type=float, default=0.5, metavar="R", help="weight of the music match, eq. 1 (default 0.5)")
    add_search_options(p, default_measure="eros", default_focus="paper")
    p.add_argument("--no-control", action="store_true",
                   help="skip the control run in which the simulated creator marks nothing")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FIG.png", default=None, help="also draw the curve to an image (matplotlib)")
    p.set_defaults(func=run)


def check_experiment_args(args):
    """``(exit status or 0, pyplot or None)`` for the options the search experiments share;
    a missing library or plot folder raises ``InputError`` naming it."""
    from engine.errors import InputError

    if args.sessions < 1 or args.searches < 0:
        print("furitsuke: --sessions must be at least 1 and --searches at least 0", file=sys.stderr)
        return 2, None
    if not 0.0 <= args.rho <= 1.0:
        print("furitsuke: --rho must be in [0, 1]", file=sys.stderr)
        return 2, None
    plt = None
    if args.plot:
        plt = _pyplot()
        if plt is None:
            print("furitsuke: --plot needs matplotlib, which is not installed "
                  "(pip install matplotlib, or the furitsuke[plot] extra)", file=sys.stderr)
            return 1, None
    if args.plot and not Path(args.plot).resolve().parent.is_dir():
        raise InputError(args.plot, "the folder for the plot does not exist")
    if not Path(args.db).is_file():
        raise InputError(args.db, "no such library file")
    return 0, plt


def run(args) -> int:
    from engine.errors import InputError
    from engine.library.store import Library
    from engine.experiments.figure4 import simulate_figure4
    from engine.music.song import Song

    status, plt = check_experiment_args(args)
    if status:
        return status
    song = Song.load(args.song)
    with Library.open(args.db) as lib:
        if len(lib) < 2:
            raise InputError(args.db, f"the library has {len(lib)} segment(s); figure 4 needs at least 2")
        if len(song.bar_intensity_norm) == 0:
            raise InputError(args.song, "no bars were found in the song")
        result = simulate_figure4(lib, song.bar_intensity_norm, sessions=args.sessions, searches=args.searches,
                                  seed=args.seed, rho=args.rho, control=not args.no_control,
                                  measure=args.similarity, focus=args.focus)
    result["settings"].update(db=str(args.db), song=str(args.song))
    if plt is not None:
        _draw(plt, result, args.plot)
        result["settings"]["plot"] = str(args.plot)
    if args.json:
        print(json.dumps(result))
    else:
        s = result["settings"]
        print(f"figure 4: {s['sessions']} sessions, {s['library_segments']} segments, {s['bars']} bars, "
              f"rho {s['rho']}, similarity {s['measure']}, focus {s['focus']}, seed {s['seed']}")
        print(" k  mean D (eq. 9)  mean Sim to target  mean D, nothing marked")
        for e in result["searches"]:
            d, t, c = e["mean_dissimilarity"], e["mean_target_similarity"], e.get("mean_dissimilarity_no_feedback")
            print(f"{e['k']:2d}  {_fmt(d):>14}  {_fmt(t):>18}  {_fmt(c):>22}")
        print(f"random pages: mean D {_fmt(result['random_page_dissimilarity'])}")
    return 0


def _fmt(x) -> str:
    return "-" if x is None else f"{x:.4f}"


def _pyplot():
    """matplotlib.pyplot with a file-only backend, or None when not installed.
    Imported by name so that packaging does not pull matplotlib into the app."""
    try:
        mpl = importlib.import_module("matplotlib")
    except ImportError:
        return None
    mpl.use("Agg")
    return importlib.import_module("matplotlib.pyplot")


def _draw(plt, result, path) -> None:
    ks = [e["k"] for e in result["searches"] if e["mean_dissimilarity"] is not None]
    ds = [e["mean_dissimilarity"] for e in result["searches"] if e["mean_dissimilarity"] is not None]
    s = result["settings"]
    fig, ax = plt.subplots(figsize=(5, 3.6), dpi=120)
    ax.plot(ks, ds, marker="o", color="black", label="relevance-feedback pages")
    control = [(e["k"], e.get("mean_dissimilarity_no_feedback")) for e in result["searches"]]
    control = [(k, v) for k, v in control if v is not None]
    if control:
        ax.plot(*zip(*control), marker="s", markersize=4, color="gray", linewidth=1,
                label="control: nothing marked")
    if result.get("random_page_dissimilarity") is not None:
        ax.axhline(result["random_page_dissimilarity"], color="gray", linestyle="--", linewidth=1,
                   label="random pages")
    ax.legend(fontsize=8)
    ax.set_xlabel("number of searches k")
    ax.set_ylabel("mean dissimilarity of a page (eq. 9)")
    ax.set_xticks(ks)
    ax.set_title(f"Figure 4: {s['sessions']} simulated sessions, {s['library_segments']} segments", fontsize=9)
    ax.grid(True, alpha=0.3)
    save_figure(plt, fig, path)


def save_figure(plt, fig, path) -> None:
    """Write ``fig`` to ``path`` whole or not at all, and free it."""
    fig.tight_layout()
    path = Path(path)
    try:
        with replacing(path, suffix=path.suffix or ".png") as tmp:
            fig.savefig(tmp)
    finally:
        plt.close(fig)
