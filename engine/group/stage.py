"""The stage: spots, formation presets and keyframes, each dancer's track, a motion placed on it.

Coordinates as in :mod:`engine.group`: metres, x to the audience's right, z towards the
audience, facing in degrees about +Y with 0 facing the audience.

- A :class:`Formation` keyframe gives every dancer a :class:`Spot` from a bar on. Between two
  keyframes each dancer *travels* from its old spot to its new one over the counts
  (beats) before the new keyframe's downbeat — ``travel_counts``, default the bar before it
  (:data:`DEFAULT_TRAVEL_COUNTS`) — eased by smootherstep (zero speed and acceleration at both
  ends). A :class:`Travel` is one dancer's move; the solver (:mod:`engine.group.solve`) may
  start it later, end it sooner (staggered) or bend it sideways (``bend_m``, a half sine).
- :func:`spot_tracks` gives each dancer's :class:`SpotTrack` per song frame, and
  :func:`place` puts a dance on it: the motion's own root travel is kept *relative to the
  spot*, turned by the spot's facing. The offset is measured from where the motion's root was
  when the dancer arrived at its last keyframe, and that anchor moves to the next arrival over
  the travel (with the travel's ease), so at every keyframe the dancer stands exactly on its
  spot and the placement never jumps. ``hold_on_spot`` pins the root on the spot instead
  (its height and every rotation kept).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from engine.dance.compose import frame_ceil
from engine.motion import quat
from engine.motion.skeleton import Motion
from engine.signal1d import smootherstep

DEFAULT_SPACING = 1.5  # m between neighbours in a preset
DEFAULT_TRAVEL_COUNTS = 4  # the bar before the keyframe
PRESETS = ("line", "v", "diagonal", "circle", "rows")


@dataclass(frozen=True)
class Spot:
    """A dancer's place: ``x``, ``z`` metres, ``facing_deg`` degrees (0 = the audience)."""

    x: float
    z: float
    facing_deg: float = 0.0


EDGE_MARGIN_M = 0.25  # the solver keeps a root this far inside the edges: half a standing body's
# width (shoulder joints 0.18 m from the root, with the shoulder capsule's 0.06 m radius), so the
# torso and lowered arms stay over the floor
EDGE_SLACK_M = 1e-3  # how much further out than before a path may go (rounding, not a step)


@dataclass(frozen=True)
class Stage:
    """The floor the dancers may use, metres, centred on the origin (the front edge at z = +depth/2)."""

    width: float = 12.0
    depth: float = 8.0

    def holds(self, spots) -> bool:
        return all(abs(s.x) <= self.width / 2 and abs(s.z) <= self.depth / 2 for s in spots)

    def beyond(self, xz, margin: float = 0.0) -> np.ndarray:
        """How far each point ``xz (..., 2)`` m lies outside the stage shrunk by ``margin`` m on
        every side: its distance to that rectangle, 0 inside, m ``(...)``."""
        xz = np.asarray(xz, dtype=np.float64)
        half = np.array([self.width / 2 - margin, self.depth / 2 - margin])
        out = np.maximum(np.abs(xz) - np.maximum(half, 0.0), 0.0)
        return np.sqrt((out * out).sum(axis=-1))

    def pushed_out(self, before, after, margin: float = EDGE_MARGIN_M) -> bool:
        """Whether the root path ``after (n, 2)`` m goes further past the stage's edges, less
        ``margin``, than ``before`` (the same frames) did, by more than :data:`EDGE_SLACK_M`: a
        creator's spot near an edge stays allowed as it is, a fix may not push a dancer further out."""
        now = float(self.beyond(after, margin).max(initial=0.0))
        return now > EDGE_SLACK_M + float(self.beyond(before, margin).max(initial=0.0))


@dataclass(frozen=True)
class Formation:
    """A keyframe: from ``bar`` on, dancer ``i`` stands on ``spots[i]``; the travel into it takes
    ``travel_counts`` beats before the bar's downbeat (None: :data:`DEFAULT_TRAVEL_COUNTS`);
    ``held``: dancers whose spots here the solver leaves as they are (a group move's members, who
    stand where their capture has them), nor starts them early into it, nor tethers them on it."""

    bar: int
    spots: tuple
    travel_counts: int | None = None
    held: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "spots", tuple(self.spots))
        object.__setattr__(self, "held", tuple(int(d) for d in self.held))

    def to_json(self) -> dict:
        """A project's ``formations`` entry: ``spots`` as ``[x, z, facing]``."""
        return {"bar": self.bar, "spots": [[float(p.x), float(p.z), float(p.facing_deg)] for p in self.spots],
                "travel_counts": self.travel_counts}


@dataclass(frozen=True)
class Travel:
    """Dancer ``dancer`` going from ``start`` to ``end`` spot between song seconds ``t0`` and ``t1``
    for keyframe ``keyframe`` (an index into the formations); ``window`` (s, s): the span the
    keyframe's counts give, which a staggered travel stays inside; ``bend_m``: the path's
    sideways bulge at its middle, metres to the left of the direction of travel."""

    dancer: int
    keyframe: int
    start: Spot
    end: Spot
    t0: float
    t1: float
    window: tuple
    bend_m: float = 0.0

    @property
    def changes_spot(self) -> bool:
        """Whether the dancer goes anywhere (its end spot is not its start): a path to bend."""
        return (self.start.x, self.start.z) != (self.end.x, self.end.z)


@dataclass
class SpotTrack:
    """One dancer's place per frame: ``xz (F, 2)`` m, ``yaw (F,)`` rad, and ``phase (F,)``: the
    keyframe last arrived at plus the eased progress towards the next (for the anchor)."""

    xz: np.ndarray
    yaw: np.ndarray
    phase: np.ndarray


def _centred(points) -> list[Spot]:
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    p = p - 0.5 * (p.min(axis=0) + p.max(axis=0))
    return [Spot(float(x), float(z), 0.0) for x, z in p]


def preset(name: str, n: int, spacing: float = DEFAULT_SPACING) -> list[Spot]:
    """The spots of a preset formation for ``n`` dancers, neighbours ``spacing`` m apart, centred
    on the stage, everyone facing the audience. ``line``: side by side, dancer 0 on the audience's
    left; ``v``: dancer 0 at the front point, the others alternating left and right behind;
    ``diagonal``: from back left to front right; ``circle``: round the centre, dancer 0 at the
    front; ``rows``: two rows, the back one offset by half a spacing so everyone is seen."""
    if n < 1:
        raise ValueError("a formation needs at least one dancer")
    k = np.arange(n, dtype=np.float64)
    if name == "line":
        pts = np.stack([k * spacing, np.zeros(n)], axis=1)
    elif name == "v":
        rank = np.ceil(k / 2)
        side = np.where(k % 2 == 1, -1.0, 1.0)
        pts = np.stack([side * rank * spacing * 0.6, -rank * spacing * 0.8], axis=1)
    elif name == "diagonal":
        step = spacing / np.sqrt(2.0)
        pts = np.stack([k * step, k * step], axis=1)
    elif name == "circle":
        radius = 0.0 if n == 1 else spacing / (2 * np.sin(np.pi / n))
        ang = 2 * np.pi * k / n
        pts = np.stack([-radius * np.sin(ang), radius * np.cos(ang)], axis=1)
    elif name == "rows":
        front = (n + 1) // 2
        row = (k >= front).astype(np.float64)
        col = np.where(row == 0, k, k - front + 0.5)
        pts = np.stack([col * spacing, -row * spacing], axis=1)
    else:
        raise ValueError(f"unknown formation {name!r} (one of {', '.join(PRESETS)})")
    return _centred(pts)


def widened(spots, factor: float, held=()) -> tuple:
    """The spots spread by ``factor`` about their centre (facings kept), the ``held`` ones kept."""
    p = np.array([[s.x, s.z] for s in spots])
    c = 0.5 * (p.min(axis=0) + p.max(axis=0))
    q = c + (p - c) * factor
    return tuple(s if d in held else Spot(float(x), float(z), s.facing_deg)
                 for d, ((x, z), s) in enumerate(zip(q, spots)))


def song_beats(bar_beats) -> np.ndarray:
    """Every beat of the bar grid ``(N, 5)`` in order (4 per bar, then the last bar's end), s."""
    bb = np.asarray(bar_beats, dtype=np.float64)
    return np.concatenate([bb[:, :4].ravel(), bb[-1:, 4]])


def travels(formations, bar_beats) -> list[Travel]:
    """Every dancer's travel between consecutive keyframes (sorted by bar), on the song's beats."""
    forms = sorted(formations, key=lambda f: f.bar)
    beats = song_beats(bar_beats)
    out = []
    for k in range(1, len(forms)):
        prev, cur = forms[k - 1], forms[k]
        counts = DEFAULT_TRAVEL_COUNTS if cur.travel_counts is None else int(cur.travel_counts)
        end_i = min(4 * cur.bar, len(beats) - 1)
        start_i = max(end_i - max(counts, 1), 4 * prev.bar)
        t0, t1 = float(beats[start_i]), float(beats[end_i])
        for d, (a, b) in enumerate(zip(prev.spots, cur.spots)):
            out.append(Travel(dancer=d, keyframe=k, start=a, end=b, t0=t0, t1=t1, window=(t0, t1)))
    return out


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def travel_progress(tr: Travel, t: np.ndarray) -> np.ndarray:
    """How far along ``tr`` its dancer is at song times ``t``: 0 before it, 1 after, eased between."""
    return smootherstep((t - tr.t0) / max(tr.t1 - tr.t0, 1e-9))


def travel_points(tr: Travel, u: np.ndarray) -> np.ndarray:
    """``(len(u), 2)`` m: the spot on the floor at progress ``u`` (:func:`travel_progress`) along
    ``tr``'s path from start to end, bent sideways by its ``bend_m`` as a half sine."""
    a = np.array([tr.start.x, tr.start.z])
    path = np.array([tr.end.x, tr.end.z]) - a
    length = float(np.hypot(*path))
    left = np.array([path[1], -path[0]]) / length if length > 1e-9 else np.zeros(2)
    return a + u[:, None] * path + (tr.bend_m * np.sin(np.pi * u))[:, None] * left


def spot_tracks(formations, the_travels, n_frames: int, fps: float, dancers=None, frames=None) -> list:
    """Each dancer's :class:`SpotTrack` over ``n_frames`` song frames at ``fps``: the first
    keyframe's spot until its travels, each :class:`Travel` eased, the last spot after.
    ``dancers``: only theirs (None in the others' places); ``frames``: only those frames."""
    forms = sorted(formations, key=lambda f: f.bar)
    t = (np.arange(n_frames) if frames is None else np.asarray(frames)) / fps
    n_frames = len(t)
    rising = bool(np.all(t[1:] >= t[:-1])) if frames is not None else True
    out = []
    for d in range(len(forms[0].spots)):
        if dancers is not None and d not in dancers:
            out.append(None)
            continue
        s0 = forms[0].spots[d]
        xz = np.tile([s0.x, s0.z], (n_frames, 1)).astype(np.float64)
        yaw = np.full(n_frames, np.radians(s0.facing_deg))
        phase = np.zeros(n_frames)
        mine = _travels_reaching(sorted((tr for tr in the_travels if tr.dancer == d), key=lambda tr: tr.keyframe), t)
        # Each travel sets every time from its start on; when they start in order, the next one
        # overwrites all from its own start, so each is evaluated only until then.
        ordered = all(a.t0 <= b.t0 for a, b in zip(mine, mine[1:]))
        for i, tr in enumerate(mine):
            on = _from_until(t, tr.t0, mine[i + 1].t0 if ordered and i + 1 < len(mine) else None, rising)
            u = travel_progress(tr, t[on])
            xz[on] = travel_points(tr, u)
            y0 = np.radians(tr.start.facing_deg)
            yaw[on] = y0 + u * _wrap(np.radians(tr.end.facing_deg) - y0)
            phase[on] = tr.keyframe - 1 + u
        out.append(SpotTrack(xz=xz, yaw=yaw, phase=phase))
    return out


def _from_until(t: np.ndarray, t0: float, t1: float | None, rising: bool):
    """The times ``t >= t0`` (and ``< t1`` unless None): a slice where ``t`` rises (found by bisection,
    the same times as the comparison's), else the comparison's mask."""
    if rising:
        return slice(int(np.searchsorted(t, t0, side="left")),
                     len(t) if t1 is None else max(int(np.searchsorted(t, t1, side="left")), 0))
    on = t >= t0
    if t1 is not None:
        on &= t < t1
    return on


def _travels_reaching(trs: list, t: np.ndarray) -> list:
    """The travels (in keyframe order) that set some of the times ``t``: each travel sets every
    time from its start on, so one that a later travel starts before all of ``t`` is overwritten
    everywhere, and one that starts after them sets none (the solver checks short periods)."""
    t0s = [tr.t0 for tr in trs]
    if len(t) == 0 or any(a > b for a, b in zip(t0s, t0s[1:])):
        return trs
    first, last = float(t.min()), float(t.max())
    lo = max((i for i, v in enumerate(t0s) if v <= first), default=0)
    return [tr for tr in trs[lo:] if tr.t0 <= last]


def arrival_frames(formations, the_travels, dancer: int, n_frames: int, fps: float) -> np.ndarray:
    """The frame at which ``dancer`` stands on each keyframe's spot ``(K,)``: keyframe 0's
    downbeat for the first, each travel's end for the others."""
    forms = sorted(formations, key=lambda f: f.bar)
    ends = {tr.keyframe: tr.t1 for tr in the_travels if tr.dancer == dancer}
    out = np.zeros(len(forms), dtype=np.int64)
    for k in range(len(forms)):
        out[k] = int(frame_ceil(ends[k], fps)) if k in ends else 0
    return np.clip(out, 0, max(n_frames - 1, 0))


def placement(track: SpotTrack, root_xz: np.ndarray, arrivals: np.ndarray, *, hold_on_spot=False, root_at=None,
              tether=None):
    """The rigid move of each frame that puts a motion on its track: ``(yaw (F,), shift (F, 2))``
    with ``placed = R_y(yaw) · p + shift`` for every point ``p`` of the motion (metres).
    ``root_xz`` is the root on the track's frames; ``root_at`` the whole song's, when the
    track holds only some frames (the anchors are read from it). ``tether (F,)`` in [0, 1]:
    how much of the motion's own travel is taken out there (1: held on the spot)."""
    if hold_on_spot:
        centre = root_xz
    else:
        anchors = (root_xz if root_at is None else root_at)[arrivals]  # (K, 2)
        k = np.clip(np.floor(track.phase).astype(np.int64), 0, len(anchors) - 1)
        nxt = np.minimum(k + 1, len(anchors) - 1)
        w = (track.phase - k)[:, None]
        centre = anchors[k] * (1 - w) + anchors[nxt] * w
        if tether is not None:
            centre = centre + np.asarray(tether)[:, None] * (root_xz - centre)
    c, s = np.cos(track.yaw), np.sin(track.yaw)
    turned = np.stack([c * centre[:, 0] + s * centre[:, 1], -s * centre[:, 0] + c * centre[:, 1]], axis=1)
    return track.yaw, track.xz - turned


def apply_placement(motion: Motion, yaw: np.ndarray, shift: np.ndarray) -> Motion:
    """``motion`` turned by ``yaw (F,)`` about +Y through the origin, then moved by ``shift (F, 2)``."""
    q = quat.from_yaw(yaw)
    root = quat.apply(q, motion.root_pos)
    root[:, 0] += shift[:, 0]
    root[:, 2] += shift[:, 1]
    rot = motion.local_rot.copy()
    rot[:, 0] = quat.mul(q, rot[:, 0])
    return replace(motion, root_pos=root, local_rot=rot)


def place(motion: Motion, track: SpotTrack, arrivals=None, *, hold_on_spot=False, tether=None) -> Motion:
    """``motion`` (canonical, the track's frames) danced on its ``track`` (see the module doc);
    ``arrivals``: :func:`arrival_frames` (default: every keyframe reached at frame 0);
    ``tether``: as in :func:`placement`."""
    if motion.n_frames != len(track.yaw):
        raise ValueError(f"the motion has {motion.n_frames} frames, its track {len(track.yaw)}")
    k = int(np.floor(track.phase.max())) + 2 if len(track.phase) else 1
    arrivals = np.zeros(k, dtype=np.int64) if arrivals is None else np.asarray(arrivals, dtype=np.int64)
    yaw, shift = placement(track, motion.root_pos[:, [0, 2]], arrivals, hold_on_spot=hold_on_spot, tether=tether)
    return apply_placement(motion, yaw, shift)
