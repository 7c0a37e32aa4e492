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
