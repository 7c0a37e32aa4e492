"""The stage's edges: the group solver keeps every dancer's root on the stage.

A dancer's root on the floor is its spot's dot (:func:`engine.group.stage.spot_tracks`, bent
and retimed by the solver) plus its dance's own root travel about it, turned by the spot's
facing (:func:`engine.group.stage.placement`). Three things could take it past the stage's
edges, and each is checked against :class:`engine.group.stage.Stage` less
:data:`engine.group.stage.EDGE_MARGIN_M` (half a standing body's width):

- **a fix** (a stagger, a bend, a wider spacing, a tether): :func:`leaves_stage` refuses one
  that takes a dancer further out than it was; the solver then tries its next trial (the bend to
  the other side, one dancer alone, a larger bulge); a pair only such a trial would clear is met
  again with the edges let go, and the fix kept is marked ``off_stage`` (record 033);
- **a lane** (:mod:`engine.group.lanes`): given :func:`own_travel`, the same rule on the dots;
- **the dance's own travel** (a salsa take walks metres from where it starts): before any pair
  is met, :func:`onto_stage` tethers a dancer whose root goes further out than its dot in a
  period, with the least share of its own travel taken out that brings it back (at most all of
  it: the root then stands on its dot).

"Further out" is :meth:`engine.group.stage.Stage.pushed_out`: a creator's spot near an edge (or
past the margin's line) stays allowed as it is, nobody is pushed further.
"""
from __future__ import annotations

import numpy as np

from engine.group import lanes as ln
from engine.group import stage as st
from engine.group.solved import Action, bar_at


def leaves_stage(trial, base, dancers, frames) -> bool:
    """Whether layout ``trial`` takes one of ``dancers`` further past the stage's edges than
    ``base`` had it: over the frames it places that dancer otherwise, against ``base`` over
    those and the period's ``frames`` (the period's spots are there). Layouts as
    :class:`engine.group.layout.Layout` (``changed_frames``, ``root_path``, ``stage``)."""
    for d in dancers:
        changed = trial.changed_frames(d, base)
        if not changed.any():
            continue
        was = changed.copy()
        was[frames] = True
        if trial.stage.pushed_out(base.root_path(d)[was], trial.root_path(d)[changed]):
            return True
    return False


def own_travel(layout) -> ln.Edge:
    """The stage and each dancer's own root travel about its dot ``(D, F, 2)`` m, on ``layout``'s
    travels: the root is the dot plus it, and a bend moves only the dot (a stagger retimes it
    too, a little: the lanes read it at the creator's timing)."""
    tracks = st.spot_tracks(layout.formations, layout.travels, layout.n_frames, layout.fps)
    return ln.Edge(layout.stage, np.stack([layout.root_path(d) - tracks[d].xz for d in range(len(layout.local))]))


def _carried_off(layout, d: int, dot: np.ndarray, first: int) -> int | None:
    """The first frame from ``first`` on at which ``d``'s root is further out than its ``dot``."""
    margin, stage = st.EDGE_MARGIN_M, layout.stage
    out = stage.beyond(layout.root_path(d)[first:], margin) > stage.beyond(dot[first:], margin) + st.EDGE_SLACK_M
    hits = np.nonzero(out)[0]
    return first + int(hits[0]) if len(hits) else None


def onto_stage(layout, periods, tethered, shares, starts):
    """``layout`` with every dancer whose dance carries its root further out than its dot
    tethered in that period, and an :class:`Action` for each: ``(layout, actions)``.
    ``periods``: the solver's (``at(frame)`` → kind, keyframe, ``(first, stop)``); ``tethered
    (layout, dancers, span, share, periods)``: the solver's tether; ``shares``: those tried, least
    first; ``starts``: each bar's first frame. A group move's member (whom a tether leaves as it
    is) and a dancer held on its spot are left as they are."""
    actions = []
    if layout.hold_on_spot:
        return layout, actions
    tracks = st.spot_tracks(layout.formations, layout.travels, layout.n_frames, layout.fps)
    for d in range(len(layout.local)):
        dot, f = tracks[d].xz, 0
        while (f := _carried_off(layout, d, dot, f)) is not None:
            _, k, (a, b) = periods.at(f)
            root = layout.root_path(d)[a:b]
            for share in shares:
                trial = tethered(layout, (d,), (a, b), share, periods)
                if trial.key(d) == layout.key(d) or not layout.stage.pushed_out(dot[a:b], trial.root_path(d)[a:b]):
                    break
            if trial.key(d) != layout.key(d):
                bar = bar_at(starts, f)
                beyond = layout.stage.beyond(root, st.EDGE_MARGIN_M) > layout.stage.beyond(dot[a:b], st.EDGE_MARGIN_M)
                actions.append(Action(kind="tether", bar=bar, pair=(d,), keyframe=k, frames_before=int(beyond.sum()),
                                      params={"share": share, "margin_m": st.EDGE_MARGIN_M,
                                              "past_edge_m": round(float(layout.stage.beyond(root).max()), 2)}))
                layout = trial
            f = b
    return layout, actions
