"""A group's figures, as the field measures groups, beside each dancer's own (SPEC §7).

Per pair: ``intersection_frames`` (capsule overlap, :mod:`engine.group.bodies`; counted for
every pair, and required 0 where contact is not allowed) and ``min_clearance_m``. Per dancer:
``formation_error_m`` (the largest distance, over the keyframes, between the dancer's root on
the floor and its spot when it should stand there), ``off_stage_m`` (the furthest its root on the
floor went past the stage's edges, :meth:`engine.group.stage.Stage.beyond`; 0.0 on the stage),
``travel_skating_ratio`` (the foot-skating
ratio of :func:`engine.dance.evaluate.foot_skating_ratio` over each travel's frames, weighted by
their frames), and the one-dancer figures (:func:`engine.dance.evaluate.evaluate`). Per unison,
mirror or canon span: ``synchrony_frames``, for each follower the median distance from each of the
leader's kinematic beats (AIST++ speed minima of the pose, the root taken out so travel does not
move them) to the follower's nearest, in the dance's frames; the span's figure is the worst
follower's (a canon's likewise, each follower against the leader's beats as late as it is).
Per keyframe (``keyframes``): its bar, travel counts and every dancer's distance from its spot
on arriving. ``source_skating_ratio``: the same skating ratio over the takes the dancers' moves
come from, at the dances' frame rate, the reference the travel figure is held to (at most half of it). A group move's
members may touch inside its frames (``contact_windows``): there their overlap is
``contact_frames``, and ``intersection_frames`` and ``min_clearance_m`` are the frames outside;
``group_moves`` (with ``library``): :func:`engine.group.routine.figures`. ``overlap_bars``: the
bars in which the pairs the solver left overlapping touch, for the editor's red bars.
"""
from __future__ import annotations

import numpy as np

from engine.dance import evaluate as ev
from engine.group import bodies as bd
from engine.group import modes as md
from engine.group import routine
from engine.group.stage import Stage, arrival_frames


def _pair_figures(group) -> list[dict]:
    bodies = [bd.body(m) for m in group.motions]
    allowed = bd.Allowed(group.contacts, getattr(group, "contact_windows", None))
    out = []
    for i in range(len(bodies)):
        for j in range(i + 1, len(bodies)):
            every = bd.overlap_frames(bodies[i], bodies[j])
            banned = allowed.banned((i, j), every)
            row = {"dancers": [i, j], "contact_allowed": (i, j) in allowed,
                   "intersection_frames": int(len(banned)), "min_clearance_m": bd.min_clearance(bodies[i], bodies[j])}
            windows = allowed.windows.get((i, j))
            if windows:  # a group move's members: touching inside its frames, kept apart outside
                outside = allowed.banned((i, j), np.arange(bodies[i].n_frames))
                row.update(contact_windows=[list(w) for w in windows], contact_frames=int(len(every) - len(banned)),
                           min_clearance_m=bd.min_clearance(bd.frames_of(bodies[i], outside),
                                                            bd.frames_of(bodies[j], outside)) if len(outside) else None)
            out.append(row)
    return out


def overlap_bars(group, bar_beats) -> dict[tuple[int, int], list[int]]:
    """``{(i, j): [bar, ...]}``: for each pair the solver left overlapping (``group.solved.unsolved``),
    the bars (indices into ``bar_beats``, ``(B, 5)`` s) in which their placed bodies overlap in
    at least one frame outside their allowed contact (the dances' frames are the song's, frame 0 at 0 s)."""
    allowed = bd.Allowed(group.contacts, getattr(group, "contact_windows", None))
    pairs = sorted({bd.pair_key(int(u.pair[0]), int(u.pair[1])) for u in group.solved.unsolved})
    bodies = {d: bd.body(group.dancers[d].motion) for d in sorted({d for p in pairs for d in p})}
    starts = np.asarray(bar_beats, dtype=np.float64)[:, 0]
    out = {}
    for i, j in pairs:
        frames = allowed.banned((i, j), bd.overlap_frames(bodies[i], bodies[j]))
        bars = np.searchsorted(starts, frames / group.fps, side="right") - 1
        out[(i, j)] = sorted({int(b) for b in bars if 0 <= b < len(starts)})
    return out


def keyframe_errors(group) -> np.ndarray:
    """``(K, D)``: per keyframe (in bar order) and dancer, the root-to-spot distance on the floor
    at the dancer's arrival on it, m."""
    forms = sorted(group.formations, key=lambda f: f.bar)
    out = np.zeros((len(forms), len(group.motions)))
    for d, m in enumerate(group.motions):
        arr = arrival_frames(forms, group.travels, d, m.n_frames, group.fps)
        out[:, d] = [np.hypot(m.root_pos[a, 0] - f.spots[d].x, m.root_pos[a, 2] - f.spots[d].z)
                     for a, f in zip(arr, forms)]
    return out


def formation_errors(group, errors=None) -> list[float]:
    """Per dancer, the largest root-to-spot distance on the floor at its keyframe arrivals, m
    (``errors``: :func:`keyframe_errors` of ``group`` when the caller has them)."""
    errors = keyframe_errors(group) if errors is None else errors
    return [float(e) for e in errors.max(axis=0)]


def _keyframe_figures(group, errors) -> list[dict]:
    """Per keyframe the solver placed (the creator's, widened where it had to, and a group move's):
    its bar, travel counts and each dancer's error at arrival (``errors``: :func:`keyframe_errors`)."""
    return [{"bar": int(f.bar), "travel_counts": f.travel_counts, "formation_error_m": float(e.max()),
             "per_dancer": [float(x) for x in e]}
            for f, e in zip(sorted(group.formations, key=lambda f: f.bar), errors)]


def beyond_stage(group, stage: Stage | None = None) -> list[float]:
    """Per dancer, the furthest its root on the floor went past ``stage``'s edges (default: the
    12 × 8 m stage the solver keeps it on), m; 0.0 for a dancer who stayed on it."""
    stage = stage or Stage()
    return [float(stage.beyond(m.root_pos[:, [0, 2]]).max(initial=0.0)) for m in group.motions]


def travel_skating(group, dancer: int) -> float | None:
    """Foot-skating ratio over the frames in which ``dancer`` travels (None: it never moves)."""
    m = group.motions[dancer]
    pos = m.world_positions()
    ratios, weights = [], []
    for tr in group.travels:
        if tr.dancer != dancer or not tr.changes_spot:
            continue
        ratios.append(ev.foot_skating_ratio(pos, m.fps, m.skeleton.names, span=(tr.t0, tr.t1)))
        weights.append(tr.t1 - tr.t0)
    return float(np.average(ratios, weights=weights)) if ratios else None


def _pose_beats(motion, first: int, stop: int) -> np.ndarray:
    """Kinematic beats of the pose (root taken out) in frames ``[first, stop)``, in the motion's frames."""
    pos = motion.world_positions()[first:stop]
    pos = pos - pos[:, :1]
    p60 = ev.resample_positions(pos, motion.fps, ev.ANALYSIS_FPS)
    return ev.kinematic_beats_aist(p60) * motion.fps / ev.ANALYSIS_FPS + first


def synchrony_frames(leader, follower, first: int, stop: int, delay: int = 0) -> float | None:
    """Median distance (frames) from each leader kinematic beat to the follower's nearest; a
    canon's follower ``delay`` frames late is measured against the leader's beats that late."""
    a = _pose_beats(leader, first, max(stop - delay, first)) + delay
    b = _pose_beats(follower, min(first + delay, stop), stop)
    if len(a) == 0 or len(b) == 0:
        return None
    return float(np.median(np.abs(a[:, None] - b[None, :]).min(axis=1)))


def _span_figures(group, song) -> list[dict]:
    out = []
    bb = np.asarray(song.bar_beats)
    for s in group.spans:
        if s.mode not in ("unison", "mirror", "canon"):
            continue
        first = int(np.ceil(bb[s.first, 0] * group.fps - 1e-6))
        stop = int(np.ceil(bb[s.last, 4] * group.fps - 1e-6))
        lead = group.motions[s.leader]
        delays = {d: md.canon_delay_frames(song, s, rank, group.fps) if s.mode == "canon" else 0
                  for rank, d in enumerate(s.followers(), start=1)}
        per = {d: synchrony_frames(lead, group.motions[d], first, stop, delays[d]) for d in s.followers()}
        known = [v for v in per.values() if v is not None]
        out.append({"mode": s.mode, "first": s.first, "last": s.last, "leader": s.leader,
                    "dancers": list(s.dancers), "canon_counts": s.canon_counts,
                    "synchrony_frames": max(known) if known else None,
                    "per_dancer": {str(d): v for d, v in per.items()}})
    return out


def source_skating(library, group) -> float | None:
    """Mean foot-skating ratio of the takes the group's moves come from, each seen at the group's
    frame rate (as its dances are rendered): a take's speeds by central differences grow with its
    own rate's jitter (a 120 fps cgspeed take skates in 0.266 of its contact frames, 0.095 at 30)."""
    takes = {library.segment(int(s)).take_id for d in group.dancers for s in d.dance.assignments}
    ratios = []
    for t in sorted(takes):
        m = library.take_motion(t)
        pos = ev.resample_positions(m.world_positions(), m.fps, group.fps)
        ratios.append(ev.foot_skating_ratio(pos, group.fps, m.skeleton.names))
    return float(np.mean(ratios)) if ratios else None


def evaluate_group(group, song, *, library=None, one_dancer=True, stage: Stage | None = None) -> dict:
    """All the group's figures (see the module doc); ``library`` adds ``source_skating_ratio``;
    ``one_dancer=False`` leaves out each dancer's SPEC §7 figures (the slow part); ``stage``: the
    one ``off_stage_m`` is measured against (default :class:`engine.group.stage.Stage`)."""
    pairs = _pair_figures(group)
    at_keyframes = keyframe_errors(group)
    errors = formation_errors(group, at_keyframes)
    outside = beyond_stage(group, stage)
    dancers = []
    for d, dancer in enumerate(group.dancers):
        row = {"name": dancer.name, "formation_error_m": errors[d], "off_stage_m": outside[d],
               "travel_skating_ratio": travel_skating(group, d)}
        if one_dancer:
            row["figures"] = {k: v for k, v in ev.evaluate(dancer.motion, song).items() if k != "settings"}
        dancers.append(row)
    banned = [p for p in pairs if not p["contact_allowed"]]
    kept = [p["min_clearance_m"] for p in banned if p["min_clearance_m"] is not None]
    skating = [r["travel_skating_ratio"] for r in dancers if r["travel_skating_ratio"] is not None]
    out = {
        "dancers": dancers,
        "pairs": pairs,
        "spans": _span_figures(group, song),
        "keyframes": _keyframe_figures(group, at_keyframes),
        "intersection_frames": int(sum(p["intersection_frames"] for p in banned)),
        "min_clearance_m": min(kept, default=None),
        "formation_error_m": max(errors),
        "off_stage_m": max(outside, default=0.0),
        "travel_skating_ratio": max(skating) if skating else None,
        "solve": group.solved.report(),
    }
    if library is not None:
        out["source_skating_ratio"] = source_skating(library, group)
        out["group_moves"] = routine.figures(group, song, library)
    return out
