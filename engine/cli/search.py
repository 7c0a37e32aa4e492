"""``furitsuke search``: one bar's search from the command line, with marks, Something different and filters.

    furitsuke search --db LIB.sqlite --state BAR.json [--loudness L] [--good ID]... [--bad ID]...
        [--different] [--take PATTERN]... [--whole-routines] [--bpm-min X] [--bpm-max Y]
        [--mirrored | --unmirrored] [--clear-filter] [--similarity moves|eros] [--focus NAME] [--json]

The bar's search lives in ``--state`` (the session's JSON, ``engine.search.session_state``).
Without the file the first page is drawn (for a bar of loudness ``--loudness`` in
[0, 1]) and the file written; with it, one press: ``--good`` / ``--bad`` marks
are given and the next page drawn (``--different``: Something different). A filter
option (``--take`` patterns on the takes' paths or file names, widened by
``--whole-routines``; a tempo range; a mirror choice) sets the bar's filter for
this press and those after; ``--clear-filter`` takes it away. Prints the page:
one line a move (id, take, move number, ⇋ for a mirrored copy), or JSON; a page
with nothing left says why.
"""
from __future__ import annotations

import fnmatch
import json
import posixpath
from pathlib import Path

from engine.search.session import DEFAULT_FOCUS
from engine.search.similarity import DEFAULT_MEASURE
from engine.cli.figure4 import add_search_options


def register(subparsers) -> None:
    p = subparsers.add_parser("search", help="one bar's search: a page, marks, Something different, filters")
    p.add_argument("--db", required=True, metavar="LIB.sqlite", help="library file")
    p.add_argument("--state", required=True, metavar="BAR.json", help="the bar's search (created by the first call)")
    p.add_argument("--loudness", type=float, default=0.5, metavar="L",
                   help="the bar's loudness in [0, 1], for a new search (default 0.5)")
    p.add_argument("--good", type=int, action="append", default=[], metavar="ID", help="mark a move Good")
    p.add_argument("--bad", type=int, action="append", default=[], metavar="ID", help="mark a move Not like this")
    p.add_argument("--different", action="store_true", help="Something different: a page unlike all shown")
    p.add_argument("--take", action="append", default=[], metavar="PATTERN",
                   help="filter: only takes whose path or file name match (fnmatch; repeat for more)")
    p.add_argument("--whole-routines", action="store_true", help="filter: with the takes danced with them")
    p.add_argument("--bpm-min", type=float, default=None, metavar="X", help="filter: takes of at least X BPM")
    p.add_argument("--bpm-max", type=float, default=None, metavar="Y", help="filter: takes of at most Y BPM")
    mirror = p.add_mutually_exclusive_group()
    mirror.add_argument("--mirrored", dest="mirrored", action="store_const", const=True, default=None,
                        help="filter: only mirrored copies")
    mirror.add_argument("--unmirrored", dest="mirrored", action="store_const", const=False,
                        help="filter: only original moves")
    p.add_argument("--clear-filter", action="store_true", help="search the whole library again")
    add_search_options(p, default_measure=DEFAULT_MEASURE, default_focus=DEFAULT_FOCUS)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _filter(lib, args):
    """The filter the options ask for, None when they name none (the session's stays)."""
    from engine.search.filters import SearchFilter, routines

    if args.clear_filter:
        return SearchFilter()
    if not (args.take or args.bpm_min is not None or args.bpm_max is not None or args.mirrored is not None):
        return None
    takes = None
    if args.take:
        takes = {t.id for t in lib.takes for pat in args.take
                 if fnmatch.fnmatchcase(t.path.replace("\\", "/"), pat)
                 or fnmatch.fnmatchcase(posixpath.basename(t.path.replace("\\", "/")), pat)}
        if args.whole_routines:
            takes |= {t for g in routines(lib) if takes & set(g) for t in g}
    return SearchFilter(takes=takes, bpm_min=args.bpm_min, bpm_max=args.bpm_max, mirrored=args.mirrored)


def run(args) -> int:
    import sys

    from engine.errors import InputError
    from engine.library.store import Library
    from engine.search.session import SearchSession

    if not 0.0 <= args.loudness <= 1.0:
        print("furitsuke: --loudness must be in [0, 1]", file=sys.stderr)
        return 2
    if args.clear_filter and (args.take or args.bpm_min is not None or args.bpm_max is not None
                              or args.mirrored is not None):
        print("furitsuke: --clear-filter takes no other filter option", file=sys.stderr)
        return 2
    state = Path(args.state)
    with Library.open(args.db) as lib:
        try:
            f = _filter(lib, args)
        except ValueError as err:
            print(f"furitsuke: {err}", file=sys.stderr)
            return 2
        if state.is_file():
            try:
                d = json.loads(state.read_text(encoding="utf-8"))
            except (OSError, ValueError) as err:
                raise InputError(state, f"not a search state: {err}") from None
            s = SearchSession.from_json(d, lib)
            if f is not None:
                s.set_filter(f)
            try:
                page = (s.something_different(good=args.good, bad=args.bad) if args.different
                        else s.search(good=args.good, bad=args.bad))
            except KeyError as err:
                raise InputError(args.db, str(err.args[0])) from None
        else:
            if args.good or args.bad or args.different:
                print("furitsuke: a new search shows its first page first (marks come with the next call)",
                      file=sys.stderr)
                return 2
            s = SearchSession(lib, args.loudness, measure=args.similarity, focus=args.focus, filter=f)
            page = s.first_page()
        from engine.atomic import replacing

        with replacing(state) as tmp:
            Path(tmp).write_text(json.dumps(s.to_json()), encoding="utf-8")
        out = {"k": s.k, "page": [_move(lib, i) for i in page], "filter": s.filter.to_json(),
               "filter_matches": s.filter_matches, "good": list(s.good)}
    if not page:
        out["empty"] = ("no move matches the filter" if s.filter.restricts and s.filter_matches == 0 else
                        "every move the filter lets through has been shown" if s.filter.restricts else
                        "every move has been shown")
    if args.json:
        print(json.dumps(out))
        return 0
    head = "first page" if out["k"] == 0 else f"search {out['k']}"
    if out["filter"] is not None:
        head += f"  ·  filter {json.dumps(out['filter'])} ({out['filter_matches']} moves)"
    print(head)
    for m in out["page"]:
        print(f"{m['id']:>8}  {m['take']} #{m['index']}" + (" ⇋" if m["mirrored"] else ""))
    if not page:
        print(out["empty"])
    return 0


def _move(lib, seg_id: int) -> dict:
    s = lib.segment(int(seg_id))
    return {"id": int(seg_id), "take": posixpath.splitext(posixpath.basename(s.source_path.replace("\\", "/")))[0],
            "index": int(s.index), "mirrored": bool(s.mirrored)}
