"""A project's group settings (schema 4's ``group``): their shape, and how they follow the dancers.

``group`` holds what a group adds to its dancers' own bars:

- ``modes``: spans of bars ``first..last`` (bar indices, inclusive) where some
  ``dancers`` (indices into the project's ``dancers``) dance ``own`` moves, in
  ``unison`` with the ``leader``, ``mirror`` (the ``mirrored`` ones dance the
  leader's move mirrored), in ``canon`` (dancer *i* of the span ``i ×
  canon_counts`` counts later, 1, 2 or 4) or a ``routine``: a group move, takes
  captured together (``engine.group.routine``), ``members`` naming for each of
  the span's dancers (in order) the move it dances at bar ``first`` (a move id,
  as the bars' are; the next bars play on through its take);
- ``formations``: keyframes on a bar, one spot ``[x, z, facing]`` per dancer,
  in metres on the stage floor (x to the audience's right, z towards the
  audience, the front edge at z = +depth/2; facing in degrees, 0 = facing the
  audience), reached over ``travel_counts`` counts (null: the bar before it);
- ``contacts``: pairs of dancers allowed to touch (a partner hold);
- ``hold_on_spot`` (keep each root on its spot) and ``stage_channel`` (the VMD
  bone that carries the stage position: ``all_parents`` 全ての親, or ``center``).

``check_group`` is the shape check (``engine.project.validate`` calls it):
defaults filled in, every index checked against the dancer count, every span
inside the bars, one spot per dancer. When a dancer is added, removed or moved,
the indices follow: ``group_with_dancer``, ``group_without_dancer``,
``group_reordered`` (each returns a new dict; the editor keeps the old one for
its undo).

The edits (the editor's group commands and the command line build on them, each
returning a new dict): ``group_with_mode`` sets a mode on bars and dancers, cutting
the spans there before so that no dancer is ever in two spans on one bar, and
joining spans that follow each other unchanged (``merged_spans``); ``group_with_group_move``
sets a group move likewise. A group move cut in parts keeps valid ``members`` for each part
(the moves its dancers dance at the part's first bar: the caller's ``chain``, the take's next
moves, ``engine.group.modes.successor``); a part left with fewer than two dancers goes;
``group_with_formation`` / ``group_with_spot`` / ``group_without_formation`` set,
move a dancer in, or remove a keyframe; ``group_with_contact`` allows a pair to
touch; ``group_on_bars``
cuts the group to a shorter song (a new beat grid).
"""
from __future__ import annotations

import copy

from engine.shape import ShapeError, is_int, kind, number, obj, short

MAX_ENTRIES = 100_000  # modes, formations or contacts (a song has fewer bars)


GROUP_MODES = ("own", "unison", "mirror", "canon", "routine")
CANON_COUNTS = (1, 2, 4)
STAGE_CHANNELS = ("all_parents", "center")
MAX_STAGE_M = 100.0  # a spot further than this from the centre is no stage
MAX_TRAVEL_COUNTS = 64


def _index(v, where: str, n: int) -> int:
    if not is_int(v) or not 0 <= v < n:
        raise ShapeError(f"{where} must be a dancer's index (0 to {n - 1}), not {short(v)}")
    return int(v)


def _indices(v, where: str, n: int) -> list[int]:
    if not isinstance(v, list) or len(v) > n:
        raise ShapeError(f"{where} must be a list of at most {n} dancers' indices, not {kind(v)}")
    out = [_index(x, f"{where} entry {j + 1}", n) for j, x in enumerate(v)]
    if len(set(out)) != len(out):
        raise ShapeError(f"{where} names a dancer twice")
    return out


def _mode(v, j: int, n: int, n_bars: int) -> dict:
    where = f"the group's mode {j + 1}"
    v = obj(v, where)
    first, last = v.get("first"), v.get("last")
    for key, b in (("first", first), ("last", last)):
        if not is_int(b) or not 0 <= b < n_bars:
            raise ShapeError(f"{where}'s {key} bar must be a bar of the song (0 to {n_bars - 1}), not {short(b)}")
    if last < first:
        raise ShapeError(f"{where} ends (bar {last + 1}) before it starts (bar {first + 1})")
    mode = v.get("mode")
    if mode not in GROUP_MODES:
        raise ShapeError(f"{where} must be one of {', '.join(GROUP_MODES)}, not {short(mode)}")
    dancers = _indices(v.get("dancers", list(range(n))), f"{where}'s dancers", n)
    if not dancers:
        raise ShapeError(f"{where} has no dancers")
    leader = _index(v.get("leader", dancers[0]), f"{where}'s leader", n)
    mirrored = _indices(v.get("mirrored", []), f"{where}'s mirrored dancers", n)
    if not set(mirrored) <= set(dancers):
        raise ShapeError(f"{where} mirrors a dancer it does not have")
    counts = v.get("canon_counts", 1)
    if counts not in CANON_COUNTS or isinstance(counts, bool):
        raise ShapeError(f"{where}'s canon_counts must be 1, 2 or 4, not {short(counts)}")
    out = {"first": first, "last": last, "dancers": dancers, "mode": mode, "leader": leader,
           "mirrored": mirrored, "canon_counts": int(counts)}
    members = v.get("members")
    if mode == "routine":
        if not isinstance(members, list) or len(members) != len(dancers) or len(dancers) < 2 or \
                not all(is_int(s) and s >= 0 for s in members):
            raise ShapeError(f"{where} is a group move: its members must be one move id per dancer of it "
                             f"(at least two), not {short(members)}")
        if leader != dancers[0]:
            raise ShapeError(f"{where} is a group move: it is led by its first dancer")
        out["members"] = [int(s) for s in members]
    elif members is not None:
        raise ShapeError(f"{where} is not a group move, yet names members")
    return out


def _formation(v, j: int, n: int, n_bars: int) -> dict:
    where = f"the group's formation {j + 1}"
    v = obj(v, where)
    bar = v.get("bar")
    if not is_int(bar) or not 0 <= bar < max(n_bars, 1):
        raise ShapeError(f"{where}'s bar must be a bar of the song, not {short(bar)}")
    spots = v.get("spots")
    if not isinstance(spots, list) or len(spots) != n:
        raise ShapeError(f"{where} must have one spot per dancer ({n}), not "
                   f"{len(spots) if isinstance(spots, list) else kind(spots)}")
    out = []
    for k, spot in enumerate(spots):
        if not isinstance(spot, list) or len(spot) != 3:
            raise ShapeError(f"{where}'s spot {k + 1} must be [x, z, facing], not {kind(spot)}")
        x = number(spot[0], f"{where}'s spot {k + 1} x", -MAX_STAGE_M, MAX_STAGE_M)
        z = number(spot[1], f"{where}'s spot {k + 1} z", -MAX_STAGE_M, MAX_STAGE_M)
        out.append([x, z, number(spot[2], f"{where}'s spot {k + 1} facing", -360.0, 360.0)])
    travel = v.get("travel_counts")
    if travel is not None and (not is_int(travel) or not 1 <= travel <= MAX_TRAVEL_COUNTS):
        raise ShapeError(f"{where}'s travel_counts must be null or 1 to {MAX_TRAVEL_COUNTS}, not {short(travel)}")
    return {"bar": bar, "spots": out, "travel_counts": travel}


def check_group(v, n: int, n_bars: int) -> dict:
    """The group settings, defaults filled in, every index checked against ``n`` dancers."""
    v = {} if v is None else obj(v, "'group'")
    modes, formations = v.get("modes", []), v.get("formations", [])
    for key, lst in (("modes", modes), ("formations", formations), ("contacts", v.get("contacts", []))):
        if not isinstance(lst, list) or len(lst) > MAX_ENTRIES:
            raise ShapeError(f"the group's {key} must be a list, not {kind(lst)}")
    formations = sorted((_formation(f, j, n, n_bars) for j, f in enumerate(formations)), key=lambda f: f["bar"])
    if len({f["bar"] for f in formations}) != len(formations):
        raise ShapeError("the group has two formations on one bar")
    contacts = set()
    for j, pair in enumerate(v.get("contacts", [])):
        pair = _indices(pair, f"the group's contact {j + 1}", n)
        if len(pair) != 2:
            raise ShapeError(f"the group's contact {j + 1} must be a pair of dancers")
        contacts.add(tuple(sorted(pair)))
    hold = v.get("hold_on_spot", False)
    if not isinstance(hold, bool):
        raise ShapeError(f"the group's hold_on_spot must be true or false, not {short(hold)}")
    channel = v.get("stage_channel", STAGE_CHANNELS[0])
    if channel not in STAGE_CHANNELS:
        raise ShapeError(f"the group's stage_channel must be one of {', '.join(STAGE_CHANNELS)}, not {short(channel)}")
    return {"modes": [_mode(m, j, n, n_bars) for j, m in enumerate(modes)], "formations": formations,
            "contacts": [list(p) for p in sorted(contacts)], "hold_on_spot": hold, "stage_channel": channel}


def _mapped(g: dict, new_of) -> dict:
    """``g`` with every dancer index ``i`` replaced by ``new_of(i)`` (None: the dancer is gone)."""
    out = copy.deepcopy(g)
    modes = []
    for m in out.get("modes", []):
        if "members" in m:  # a group move: each dancer keeps its member (or goes with it)
            kept = [(new_of(i), s) for i, s in zip(m["dancers"], m["members"]) if new_of(i) is not None]
            if len(kept) < 2:
                continue  # one member left is no group move
            m = dict(m, dancers=[i for i, _ in kept], members=[s for _, s in kept], leader=kept[0][0])
            modes.append(dict(m, mirrored=[]))
            continue
        dancers = [new_of(i) for i in m["dancers"] if new_of(i) is not None]
        if not dancers:
            continue  # a span of nobody says nothing
        leader = new_of(m["leader"])
        modes.append(dict(m, dancers=dancers, leader=dancers[0] if leader is None else leader,
                          mirrored=[new_of(i) for i in m["mirrored"] if new_of(i) is not None]))
    out["modes"] = modes
    out["contacts"] = sorted(sorted(p) for p in ([new_of(a), new_of(b)] for a, b in out.get("contacts", []))
                             if None not in p)
    return out


def group_without_dancer(g: dict, i: int) -> dict:
    """The validated group ``g`` once dancer ``i`` is removed: its spots, contacts
    and place in the modes go (a mode left with nobody goes; one it led is led by
    its first dancer left), and the dancers after it move down one."""
    out = _mapped(g, lambda k: None if k == i else (k - 1 if k > i else k))
    for f in out.get("formations", []):
        del f["spots"][i]
    return out


def group_with_dancer(g: dict, i: int) -> dict:
    """The validated group ``g`` once a dancer is inserted at index ``i``: the dancers
    from ``i`` on move up one; the new one is in no mode and no contact, and in every
    formation it stands one metre to the right of the rightmost spot, facing the audience."""
    out = _mapped(g, lambda k: k + 1 if k >= i else k)
    for f in out.get("formations", []):
        spots = f["spots"]
        right = max(spots, key=lambda s: s[0]) if spots else [-1.0, 0.0, 0.0]
        spots.insert(i, [min(right[0] + 1.0, MAX_STAGE_M), right[1], 0.0])
    return out


def group_reordered(g: dict, order) -> dict:
    """The validated group ``g`` for the dancers in a new order: ``order[k]`` is the
    old index of the dancer now at ``k``."""
    order = [int(k) for k in order]
    new_of = {old: new for new, old in enumerate(order)}
    out = _mapped(g, new_of.get)
    for f in out.get("formations", []):
        f["spots"] = [f["spots"][old] for old in order]
    return out


# ---------------------------------------------------------------------------------- the group's edits
# Each takes a validated group (``check_group``'s) and returns a new dict; the editor's commands keep
# the old one for their undo, and the command line builds its group with the same functions.

_SPAN_KEYS = ("dancers", "mode", "leader", "mirrored", "canon_counts")


def _span(first: int, last: int, like: dict, chain=None) -> dict | None:
    """Bars ``first..last`` of the span ``like``. A group move's part keeps ``members`` valid:
    the moves its dancers dance at the part's first bar, ``chain(move, k)`` (the move ``k``
    bars on in its take, None past its end) from the span's own; None (the part goes) when
    ``chain`` cannot say (none given, or a take ends first)."""
    out = {"first": int(first), "last": int(last), **{k: copy.deepcopy(like[k]) for k in _SPAN_KEYS}}
    if "members" in like:
        k = int(first) - int(like["first"])
        members = list(like["members"]) if k == 0 else [None] if chain is None else \
            [chain(int(s), k) for s in like["members"]]
        if None in members:
            return None
        out["members"] = [int(s) for s in members]
    return out


def _less(span: dict, gone: set) -> dict | None:
    """``span`` without the dancers ``gone``, or None when fewer than two are left (one dancer
    alone dances its own moves: a span of one says nothing). A group move's members go with
    their dancers, and it is led by its first dancer left."""
    keep = [j for j, d in enumerate(span["dancers"]) if d not in gone]
    dancers = [span["dancers"][j] for j in keep]
    if len(dancers) < 2:
        return None
    leader = span["leader"] if span["leader"] in dancers else dancers[0]
    out = dict(span, dancers=dancers, leader=leader, mirrored=[d for d in span["mirrored"] if d in dancers])
    if "members" in span:
        out.update(members=[span["members"][j] for j in keep], leader=dancers[0])
    return out


def merged_spans(spans) -> list[dict]:
    """``spans`` in order of their first bar, two that follow each other bar for bar with the same
    dancers, mode, leader, mirrored dancers and canon counts joined into one (never two group
    moves: the second's members are a moment of its own)."""
    out: list[dict] = []
    for s in sorted(spans, key=lambda s: (s["first"], s["last"], s["dancers"])):
        same = next((o for o in out if o["last"] + 1 == s["first"] and "members" not in s
                     and all(o[k] == s[k] for k in _SPAN_KEYS)), None)
        if same is not None:
            same["last"] = s["last"]
        else:
            out.append(dict(s))
    return out


def _cut(spans, first: int, last: int, gone: set, chain=None) -> list[dict]:
    """``spans`` without the dancers ``gone`` on bars ``first..last``: each span there is cut into
    the part before, the part over the bars (without them; gone when fewer than two are left) and
    the part after (a group move's parts as :func:`_span` makes them)."""
    out = []
    for s in spans:
        if s["last"] < first or s["first"] > last or not gone & set(s["dancers"]):
            out.append(dict(s))
            continue
        parts = [_span(s["first"], first - 1, s, chain) if s["first"] < first else None]
        inside = _span(max(s["first"], first), min(s["last"], last), s, chain)
        parts.append(None if inside is None else _less(inside, gone))
        parts.append(_span(last + 1, s["last"], s, chain) if s["last"] > last else None)
        out.extend(p for p in parts if p is not None)
    return out


def mode_dancers(mode: str, dancers, leader: int, mirrored=None) -> dict:
    """A span's ``dancers``, ``leader`` and ``mirrored`` for ``mode``: the dancers in index order
    with the leader first (the canon's order: the leader, then one step later each); ``mirrored``
    None: every other dancer from the leader (the ones an odd number of places away)."""
    others = sorted(int(d) for d in set(dancers) if d != leader)
    order = [int(leader)] + others
    if mode != "mirror":
        mirrored = []
    elif mirrored is None:
        mirrored = [d for d in order if (d - leader) % 2 == 1]
    return {"dancers": order, "leader": int(leader), "mirrored": sorted(int(d) for d in mirrored if d in order)}


def group_with_mode(g: dict, first: int, last: int, dancers, mode: str, leader: int | None = None,
                    mirrored=None, canon_counts: int = 1, chain=None) -> dict:
    """``g`` with bars ``first..last`` of ``dancers`` in ``mode`` (``own``: each their own again).

    The spans there before lose those dancers on those bars: a span is cut into the part
    before, the part over the bars (without the dancers, dropped when fewer than two are left)
    and the part after, so no dancer is ever in two spans on one bar. Then spans that follow
    each other unchanged are joined (``merged_spans``). ``leader`` (default the first dancer)
    and ``mirrored`` as in :func:`mode_dancers`. A group move cut so is as :func:`_span` says:
    ``chain(move, k)`` gives the members of a part that starts ``k`` bars into it (without
    ``chain``, such a part goes)."""
    first, last = sorted((int(first), int(last)))
    dancers = sorted({int(d) for d in dancers})
    if mode not in GROUP_MODES or mode == "routine":
        raise ValueError(f"unknown mode {mode!r} (one of {', '.join(GROUP_MODES[:-1])}; a group move: "
                         "group_with_group_move)")
    leader = dancers[0] if leader is None or int(leader) not in dancers else int(leader)
    spans = _cut(g.get("modes", []), first, last, set(dancers), chain)
    if mode != "own" and len(dancers) >= 2:
        spans.append({"first": first, "last": last, **mode_dancers(mode, dancers, leader, mirrored),
                      "mode": mode, "canon_counts": int(canon_counts) if mode == "canon" else 1})
    return dict(copy.deepcopy(g), modes=merged_spans(spans))


def group_with_group_move(g: dict, span: dict, chain=None) -> dict:
    """``g`` with the group move ``span`` (a ``routine`` mode entry with its ``members``): the
    spans there before lose its dancers on its bars, as :func:`group_with_mode` cuts them (a
    group move there before too: its parts before and after are kept, ``chain`` as there)."""
    first, last = int(span["first"]), int(span["last"])
    spans = _cut(g.get("modes", []), first, last, {int(d) for d in span["dancers"]}, chain)
    return dict(copy.deepcopy(g), modes=merged_spans(spans + [copy.deepcopy(dict(span))]))


def mode_at(g: dict, bar: int, dancer: int) -> dict | None:
    """The span ``dancer`` is in on ``bar``, or None (its own moves)."""
    return next((s for s in g.get("modes", []) if s["first"] <= bar <= s["last"] and dancer in s["dancers"]), None)


def formation_at(g: dict, bar: int) -> dict | None:
    """The formation keyframe on ``bar``, or None."""
    return next((f for f in g.get("formations", []) if f["bar"] == bar), None)


def spots_in_force(g: dict, bar: int) -> list | None:
    """Where the dancers stand at ``bar``'s downbeat by the keyframes: the spots of the last
    keyframe on or before it (the first keyframe's before that), or None with no keyframe."""
    forms = sorted(g.get("formations", []), key=lambda f: f["bar"])
    if not forms:
        return None
    at = [f for f in forms if f["bar"] <= bar]
    return copy.deepcopy((at[-1] if at else forms[0])["spots"])


def group_with_formation(g: dict, bar: int, spots, travel_counts=...) -> dict:
    """``g`` with the keyframe on ``bar`` set to ``spots`` (``[x, z, facing]`` per dancer); its
    travel counts kept unless given (a new keyframe's: null, the bar before it)."""
    out = copy.deepcopy(g)
    old = formation_at(out, bar)
    counts = (old["travel_counts"] if old is not None else None) if travel_counts is ... else travel_counts
    forms = [f for f in out.get("formations", []) if f["bar"] != bar]
    forms.append({"bar": int(bar), "spots": [[float(x), float(z), float(f)] for x, z, f in spots],
                  "travel_counts": counts})
    out["formations"] = sorted(forms, key=lambda f: f["bar"])
    return out


def group_with_spot(g: dict, bar: int, dancer: int, x: float, z: float, base) -> dict:
    """``g`` with ``dancer`` standing at ``(x, z)`` in the keyframe on ``bar`` (its facing kept).
    With no keyframe there, one is made from ``base`` (the spots the dancers have at that bar)."""
    old = formation_at(g, bar)
    spots = copy.deepcopy(old["spots"] if old is not None else base)
    spots[dancer] = [float(x), float(z), float(spots[dancer][2])]
    return group_with_formation(g, bar, spots)


def group_without_formation(g: dict, bar: int) -> dict:
    """``g`` without the keyframe on ``bar``."""
    return dict(copy.deepcopy(g), formations=[copy.deepcopy(f) for f in g.get("formations", []) if f["bar"] != bar])


def group_with_contact(g: dict, a: int, b: int, allowed: bool = True) -> dict:
    """``g`` with dancers ``a`` and ``b`` allowed to touch (a partner hold), or no longer."""
    pair = sorted((int(a), int(b)))
    if pair[0] == pair[1]:
        raise ValueError("a contact is between two dancers")
    contacts = [p for p in g.get("contacts", []) if sorted(p) != pair] + ([pair] if allowed else [])
    return dict(copy.deepcopy(g), contacts=sorted(contacts))


def group_on_bars(g: dict, n_bars: int) -> dict:
    """``g`` for a song of ``n_bars`` bars (a new beat grid): spans cut at the last bar (those
    beyond it go), keyframes beyond it go."""
    out = copy.deepcopy(g)
    out["modes"] = [dict(s, last=min(s["last"], n_bars - 1)) for s in out.get("modes", []) if s["first"] < n_bars]
    out["formations"] = [f for f in out.get("formations", []) if f["bar"] < max(n_bars, 1)]
    return out


# ---------------------------------------------------------------------------------- what each dancer dances
COUNTS_PER_BAR = 4  # a bar's beats (the song's grid: ``bar_beats`` rows of 4 beats and the next downbeat)


def danced_moves(g: dict, moves, twin, chain, late_bar=None) -> list[list[tuple]]:
    """What each dancer dances on each bar once the modes ``g`` apply to the dancers' own
    ``moves`` (``moves[d][b]``: dancer ``d``'s move id on bar ``b``, or None): per dancer, per
    bar, ``(move, dancer, bar, mode)``, the move danced (None: none) and the dancer and bar whose
    own move it is (the bar the creator sets to change it), ``mode`` the span's (``own`` outside
    any). The rule is the staging's (``engine.group.modes``: ``locked_by_spans``, ``mode_motions``):

    - *unison*: the leader's move on the bar; *mirror*: its mirrored twin (``twin(move)``, None
      without one) for the mirrored dancers;
    - *canon*: dancer ``r`` of the span (the leader 0) dances the leader's dance ``r × k`` counts
      later: the leader's move (as planned: a follower's of the leader's own leader, unshifted)
      on the bar that fills most of the dancer's bar (the later of two halves), on the song's
      first bar before the song starts; the bars after the span are the dancer's own again.
      ``late_bar(first, counts, bar)`` gives that bar on the song's own beats and frames
      (``engine.group.modes.canon_late_bar``: the staged delay is the span's first counts, so
      after a change of tempo it can be another); None: on the counts, as at a steady tempo;
    - *group move*: the member's move at the span's first bar, then ``chain(move, k)`` (the
      move ``k`` bars on in its take, None past its end): the dancer's own bar says nothing."""
    n_dancers, n_bars = len(moves), len(moves[0]) if moves else 0
    spans = [[None] * n_bars for _ in range(n_dancers)]
    for s in g.get("modes", []):
        if max(s["dancers"] + [s["leader"]]) >= n_dancers:
            continue  # a group of other dancers (the dancers being changed): says nothing of these
        for d in s["dancers"]:
            for b in range(s["first"], min(s["last"], n_bars - 1) + 1):
                spans[d][b] = s

    def planned(d: int, b: int) -> tuple:
        s = spans[d][b]
        if s is None or s["mode"] == "own" or (s["mode"] != "routine" and d == s["leader"]):
            return moves[d][b], d, b, "own" if s is None or d != s["leader"] else s["mode"]
        if s["mode"] == "routine":
            start = s["members"][s["dancers"].index(d)]
            k = b - s["first"]
            return (start if k == 0 else chain(start, k)), d, b, "routine"
        move, src, bar, _ = planned(s["leader"], b)  # the leader leads here: its own move, or a member's
        if s["mode"] == "mirror" and d in s["mirrored"] and move is not None:
            move = twin(move)
        return move, src, bar, s["mode"]

    def danced(d: int, b: int) -> tuple:
        s = spans[d][b]
        if s is None or s["mode"] != "canon" or d == s["leader"]:
            return planned(d, b)
        rank = [x for x in s["dancers"] if x != s["leader"]].index(d) + 1
        shift = rank * int(s["canon_counts"])
        if late_bar is None:
            at = max((COUNTS_PER_BAR * b + COUNTS_PER_BAR // 2 - shift) // COUNTS_PER_BAR, 0)
        else:
            at = late_bar(s["first"], shift, b)
        move, src, bar, _ = planned(s["leader"], at)
        return move, src, bar, "canon"

    return [[danced(d, b) for b in range(n_bars)] for d in range(n_dancers)]
