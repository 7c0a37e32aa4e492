"""Where the dancers stand, for the stage view and the group edits (issue 26).

Two answers, one per question:

- ``spots_at_time(model, t)``: the dancers' places at song time ``t`` (s). When the model holds a
  staged group (``model.staged``: the placed motions, once Generate has run through
  ``engine.group``), the root of each placed motion at that frame, facing its heading; otherwise
  the formation keyframes' tracks on the song's beats (``engine.group.stage.travels`` and
  ``spot_tracks``), so the stage follows the play head before anything is generated.
- ``spots_at_bar(model, bar)``: the keyframe spots in force at ``bar``'s downbeat (what a drag
  or a preset on that bar starts from). With no keyframe at all, the dancers stand in a line,
  as ``engine.group.project`` places a group with no formations.

- ``past_edge(spots)``: how far each of those places lies past the stage's edges (the solver lets
  them go only where nothing on the stage keeps two dancers apart), for the view to mark.

- ``shown_spots_at_bar(model, bar)``: what the stage shows for a selected bar: inside a group
  move (``group_move_dancers``) with a staged group, the staged places at the bar's downbeat
  (the members stand where their capture puts them, which no keyframe says); else
  ``spots_at_bar``.

Spots are ``[x, z, facing_deg]`` in the stage's metres (``engine.project_group``).
"""
from __future__ import annotations

import numpy as np

from engine import project_group
from engine.group import stage as st
from engine.group.project import formations_from_json
from engine.motion import quat


def stage_size() -> tuple[float, float]:
    """The stage floor's width and depth, metres (``engine.group.stage.Stage``: what the solver keeps to)."""
    floor = st.Stage()
    return float(floor.width), float(floor.depth)


def past_edge(spots) -> list[float]:
    """Per spot ``[x, z, facing_deg]``, how far its place lies past the stage's edges, m (0.0 on the
    stage): ``engine.group.stage.Stage.beyond``, what ``evaluate``'s ``off_stage_m`` reads per frame."""
    if not len(spots):
        return []
    xz = np.array([[s[0], s[1]] for s in spots], dtype=np.float64)
    return [float(v) for v in st.Stage().beyond(xz)]


def preset_spots(name: str, n: int) -> list[list[float]]:
    """The spots of preset ``name`` (``engine.group.stage.PRESETS``) for ``n`` dancers."""
    return [[s.x, s.z, s.facing_deg] for s in st.preset(name, n)]


def spots_at_bar(model, bar: int) -> list[list[float]]:
    """The keyframe spots in force at ``bar`` (see the module doc)."""
    spots = project_group.spots_in_force(model.group, int(bar))
    return spots if spots is not None else preset_spots("line", model.n_dancers)


def group_move_dancers(model, bar) -> list[int]:
    """The dancers in a group move (a ``routine`` span) on ``bar``; [] for none (or no bar)."""
    if bar is None:
        return []
    return sorted(d for s in model.group.get("modes", []) if s["mode"] == "routine" and s["first"] <= bar <= s["last"]
                  for d in s["dancers"] if d < model.n_dancers)


def shown_spots_at_bar(model, bar: int) -> list[list[float]]:
    """The spots the stage shows for ``bar`` selected (see the module doc)."""
    staged = getattr(model, "staged", None)
    if group_move_dancers(model, bar) and staged is not None and len(staged.dancers) == model.n_dancers:
        spots = _staged_spots(staged, float(model.bar_time(int(bar))[0]))
        if spots is not None:
            return spots
    return spots_at_bar(model, bar)


def _staged_spots(staged, t: float) -> list[list[float]] | None:
    motions = [d.motion for d in staged.dancers]
    if not motions or any(m.n_frames == 0 for m in motions):
        return None
    out = []
    for m in motions:
        f = int(np.clip(round(t * float(m.fps)), 0, m.n_frames - 1))
        x, _, z = (float(v) for v in m.root_pos[f])
        out.append([x, z, float(np.degrees(quat.yaw_about_y(m.local_rot[f, 0])))])
    return out


def spots_at_time(model, t: float) -> list[list[float]]:
    """The dancers' places at song time ``t`` (see the module doc); with no song, bar 0's."""
    staged = getattr(model, "staged", None)
    if staged is not None and len(staged.dancers) == model.n_dancers:
        spots = _staged_spots(staged, t)
        if spots is not None:
            return spots
    song = model.song
    if song is None or not model.n_bars:
        return spots_at_bar(model, 0)
    forms = formations_from_json(model.group, model.n_dancers)
    fps = 100.0  # any frame grid: the tracks are sampled at one time
    tracks = st.spot_tracks(forms, st.travels(forms, song.bar_beats), 1, fps, frames=[t * fps])
    return [[float(tr.xz[0, 0]), float(tr.xz[0, 1]), float(np.degrees(tr.yaw[0]))] for tr in tracks]
