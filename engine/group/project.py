"""A group in a project file (schema 4): what a :class:`engine.group.group.GroupDance` keeps, and
the group rebuilt from a project.

The project keeps what the creator decided: each dancer's name, colour and moves (its bars, one
move id each, and its generated dance's assignments), the mode spans, the formation keyframes *as
asked* and the pairs allowed contact. Everything the solver settled on (widened spots, staggered
or curved travels, the steps) is derived data: :func:`group_from_project` plans nothing again
(every bar is locked to its saved move) and places and solves the bodies afresh, so the editor,
``evaluate`` and ``export`` all see the same group, as a one-dancer project's dance is rendered
again from its assignments (``engine.project.dance_from_project``).
"""
from __future__ import annotations

from engine.group import stage as st
from engine.group.modes import ModeSpan


def spans_to_json(spans) -> list[dict]:
    return [s.to_json() for s in spans]


def formations_to_json(formations) -> list[dict]:
    return [f.to_json() for f in formations]


def group_settings(group, formations) -> dict:
    """The ``group`` entry of a project for ``group`` (a ``GroupDance``) made on ``formations``
    (the keyframes as the creator asked for them, before the solver widened any)."""
    return {"modes": spans_to_json(group.spans), "formations": formations_to_json(formations),
            "contacts": [list(p) for p in group.contacts], "hold_on_spot": bool(group.hold_on_spot),
            "stage_channel": "all_parents"}


def dancer_entry(dancer) -> dict:
    """One ``dancers`` entry: name, colour, every bar on its move (generated), the dance's assignments."""
    dance = dancer.dance
    ids = [int(s) for s in dance.assignments]
    return {"name": dancer.name, "colour": dancer.colour,
            "bars": [{"segment": s, "locked": False, "origin": "generated"} for s in ids],
            "sessions": {},
            "dance": {"generated": True, "assignments": ids, "fps": float(dance.fps),
                      "total_cost": float(dance.total_cost)}}


def group_entries(group, formations) -> dict:
    """The entries of a project document (schema 4) that hold ``group``: ``dancers`` and ``group``
    (the caller adds the song, library, grid and settings: ``engine.cli.group``)."""
    return {"dancers": [dancer_entry(d) for d in group.dancers], "group": group_settings(group, formations)}


def spans_from_json(g: dict, n_dancers: int, n_bars: int) -> list[ModeSpan]:
    """The mode spans of the checked group settings ``g`` (``engine.project_group.check_group``);
    none saved: every dancer its own moves all song."""
    spans = [ModeSpan(first=int(s["first"]), last=int(s["last"]), dancers=tuple(s["dancers"]), mode=s["mode"],
                      leader=int(s.get("leader", 0)), mirrored=tuple(s.get("mirrored", ())),
                      canon_counts=int(s.get("canon_counts") or 1), members=tuple(s.get("members") or ()))
             for s in g.get("modes") or []]
    return spans or [ModeSpan(first=0, last=n_bars - 1, dancers=tuple(range(n_dancers)), mode="own")]


def formations_from_json(g: dict, n_dancers: int) -> list[st.Formation]:
    """The formation keyframes of the checked group settings ``g``; none saved: a line all song."""
    forms = [st.Formation(int(f["bar"]), tuple(st.Spot(*map(float, p)) for p in f["spots"]), f.get("travel_counts"))
             for f in g.get("formations") or []]
    return forms or [st.Formation(0, st.preset("line", n_dancers))]


def group_options(g: dict, n_dancers: int, n_bars: int) -> dict:
    """The keywords of :func:`engine.group.group.generate_group` the group settings ``g`` give:
    ``spans``, ``formations``, ``contacts`` and ``hold_on_spot`` (the editor's Generate, and
    :func:`group_from_settings`)."""
    return {"spans": spans_from_json(g, n_dancers, n_bars), "formations": formations_from_json(g, n_dancers),
            "contacts": tuple(tuple(p) for p in g.get("contacts") or ()),
            "hold_on_spot": bool(g.get("hold_on_spot", False))}


def group_from_settings(g: dict, library, song, assignments, names, colours, *, music_weight: float, fps: float,
                        steps=True, progress=None, overlaps=False):
    """The group of the group settings ``g`` whose dancers (``names``, ``colours``) dance
    ``assignments`` (one list of move ids per dancer, one per bar of ``song``): nothing planned
    again (every bar locked to its move), the bodies placed and kept apart afresh. The editor
    stages its dances with it (``progress`` and ``overlaps``: :func:`engine.group.group.generate_group`'s);
    :func:`group_from_project` rebuilds a saved one."""
    from engine.group.group import generate_group

    locked = [{b: int(s) for b, s in enumerate(ids)} for ids in assignments]
    return generate_group(library, song, len(locked), **group_options(g, len(locked), len(song.bar_beats)),
                          locked=locked, names=list(names), colours=list(colours), music_weight=music_weight,
                          fps=fps, steps=steps, progress=progress, overlaps=overlaps)


def group_from_project(d: dict, library, song, assignments, *, steps=True):
    """The group of the validated schema-4 document ``d``, rebuilt on ``song`` (already on the
    project's grid) from ``library``: every dancer's bars locked to its saved moves
    (``assignments``, one list per dancer: ``engine.project.group_assignments``), the modes,
    formations and contacts as saved, bodies placed and kept apart again."""
    from engine.dance.compose import DEFAULT_MUSIC_WEIGHT

    dancers = d["dancers"]
    fps = float((dancers[0].get("dance") or {}).get("fps", 30))
    weight = float(d.get("settings", {}).get("music_weight", DEFAULT_MUSIC_WEIGHT))
    return group_from_settings(d.get("group") or {}, library, song, assignments, [e["name"] for e in dancers],
                               [e["colour"] for e in dancers], music_weight=weight, fps=fps, steps=steps)
