"""Generating the dance (SPEC §5, paper §3.2): time fitting, the path, joins → :class:`Dance`.

Two steps, so the editor can re-render cheaply:

- :func:`plan` picks one segment per bar: locked bars are fixed, every other
  bar is filled by the cheapest path through the layered graph (one layer per
  bar), cost = Σ C over joins + λ·(1 − rel(bar, m)) per bar, no segment in two
  adjacent bars. ``rel = 1 − |I_music − I_motion|`` on normalised intensities;
  ``λ = music_weight``, 0 is the paper exactly. Exact dynamic programme
  (Viterbi over layers) on small libraries; on large ones the same programme
  over the stored best-K successors of each segment (``engine.dance.connect``), with
  the joins into and out of locked bars always exact.
- :func:`render` time-fits each bar's segment onto its 4 song beats, aligns
  the root (horizontal position and heading continue), brings a drifting
  dancer back toward the centre gently, and blends away the step at each join
  over 1/6 s either side (the paper's 5 + 5 frames at 30 fps) with a C2 offset,
  so the length never changes; then planted feet are locked (:mod:`engine.motion.contacts`).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

from engine.dance import DEFAULT_FPS, DEFAULT_MUSIC_WEIGHT, connect  # the defaults: engine/dance/__init__.py
from engine.motion import contacts
from engine.motion import quat
from engine.messages import msg
from engine.errors import InputError
from engine.library.motion_curves import kinematic_minima
from engine.motion.skeleton import Motion, mirror
from engine.signal1d import smootherstep

# Libraries up to this many segments get the exact dense programme (N×N joins);
# above it the successor table (measured loss below).
EXACT_LIMIT = 400
# Successors per segment the path may use on large libraries (the table keeps
# connect.DEFAULT_K = 64, sorted by cost): as many as an edge budget allows,
# at least 16 — 64 up to 5,000 segments, 32 at 10,000, 16 at 100,000, which
# meets the speed targets there (bench/bench_generate.py). Measured cost: vs
# the exact path at 2,000 segments ≤ 0.05 % even for 8; on the synthetic
# benchmark library 32 cost 0.6 % more than 64 at 10,000, and 16 cost 1.6 %
# more than 64 at 100,000.
DP_EDGE_BUDGET = 320_000
# What choosing a move another dancer of the group dances in the same bar costs (``avoid``):
# several times a poor join (C = 1/S is 1-3 for most joins), so it is chosen only when the
# library has nothing else that joins.
AVOID_COST = 10.0
DP_K_MIN = 16
# Frames blended on each side of a join (paper §3.2.2: 5 + 5 at 30 fps); the
# window is defined in time (1/6 s), e.g. 10 frames at 60 fps, 20 at 120.
JOIN_FRAMES = 5
JOIN_FPS = 30.0


def join_frames(fps: float) -> int:
    """Frames rewritten on each side of a join at output rate ``fps``."""
    return max(1, int(round(JOIN_FRAMES * fps / JOIN_FPS)))
# Stage-centre correction: beyond this radius (m) the dancer is drawn back,
# at most this fast (m/s), spread over the bar, so it is never a jump.
DRIFT_RADIUS = 1.5
DRIFT_SPEED = 0.25


def dp_successors(n_segments: int, k: int = connect.DEFAULT_K) -> int:
    """How many of each segment's best successors the path uses for a library of this size."""
    return int(min(k, max(DP_K_MIN, DP_EDGE_BUDGET // max(n_segments, 1))))


# ---------------------------------------------------------------------------
# Time fitting (SPEC §5.1)
# ---------------------------------------------------------------------------
def frame_ceil(t, fps) -> np.ndarray:
    """First output frame at or after time ``t`` on the grid ``f / fps``.

    A small tolerance keeps a beat that falls on a frame (up to float error) on it.
    """
    return np.ceil(np.asarray(t, dtype=np.float64) * fps - 1e-6).astype(np.int64)


# Landing on the beat: each inner beat of a segment may move to the motion's own
# nearest kinematic beat (speed minimum) when one lies within LAND_MAX_S of it and
# within LAND_MAX_SHARE of the beat's interval, so the warp puts that minimum on the
# music's beat. The warp stays monotone and the segment's character (its timing
# between beats) is kept: shifts are a fraction of a beat.
LAND_MAX_S = 0.1
LAND_MAX_SHARE = 0.3


def land_on_beats(beat_times, minima) -> np.ndarray:
    """``beat_times (5,)`` (source s) with beats 1-3 moved onto nearby kinematic ``minima`` (s)."""
    out = np.asarray(beat_times, dtype=np.float64).copy()
    minima = np.asarray(minima, dtype=np.float64)
    if len(minima) == 0:
        return out
    for k in (1, 2, 3):
        gap = min(out[k] - out[k - 1], beat_times[k + 1] - beat_times[k])
        reach = min(LAND_MAX_S, LAND_MAX_SHARE * gap)
        i = int(np.argmin(np.abs(minima - beat_times[k])))
        if abs(minima[i] - beat_times[k]) <= reach:
            lo_t = out[k - 1] + 0.25 * (beat_times[k] - beat_times[k - 1])
            hi_t = beat_times[k + 1] - 0.25 * (beat_times[k + 1] - beat_times[k])
            out[k] = min(max(float(minima[i]), lo_t), hi_t)  # np.clip's order, on floats
    return out


def warp_source_frames(beat_times, bar_beats, fps: float, src_fps: float, *, before=None, after=None) -> np.ndarray:
    """Fractional source frame of every output frame of a bar (the time warp of :func:`fit_segment`).

    Output frames ``f`` with ``f / fps`` in ``[bar_beats[0], bar_beats[4])``.
    The warp is monotone cubic (PCHIP) through the 5 beat knots, so the
    playback rate changes smoothly from beat to beat instead of stepping at
    each knot (a step is an acceleration spike, and jerk that grows with the
    frame rate). ``before``/``after``: ``(source_s, song_s)`` of the beat just
    before/after the bar when the neighbouring bar plays on from the same take,
    so the rate is continuous across that join too.
    """
    beat_times = np.asarray(beat_times, dtype=np.float64)
    bar_beats = np.asarray(bar_beats, dtype=np.float64)
    start, stop = frame_ceil(bar_beats[[0, 4]], fps)
    t = np.arange(start, stop) / fps
    xs, ys = list(bar_beats), list(beat_times)
    if before is not None and before[1] < xs[0] and before[0] < ys[0]:
        xs.insert(0, float(before[1]))
        ys.insert(0, float(before[0]))
    if after is not None and after[1] > xs[-1] and after[0] > ys[-1]:
        xs.append(float(after[1]))
        ys.append(float(after[0]))
    return monotone_cubic(np.array(xs), np.array(ys), t) * src_fps


def monotone_cubic(x: np.ndarray, y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The PCHIP interpolant through ``(x, y)`` (``x`` increasing, two points or more)
    at ``t``, extrapolating with the end pieces: Fritsch–Carlson slopes (a weighted
    harmonic mean of the neighbouring secants, 0 at a local extremum) and the
    shape-preserving three-point end slopes, as scipy's ``PchipInterpolator``
    computes them (``tests/test_compose.py`` holds the two together). Written out
    because importing ``scipy.interpolate`` costs an editor start 0.6 s, and the
    first candidate previews need this warp.
    """
    x, y, t = (np.asarray(a, dtype=np.float64) for a in (x, y, t))
    h = np.diff(x)
    m = np.diff(y) / h
    if len(x) == 2:
        d = np.array([m[0], m[0]])
    else:
        d = np.zeros_like(y)
        flat = (np.sign(m[1:]) != np.sign(m[:-1])) | (m[1:] == 0) | (m[:-1] == 0)
        w1, w2 = 2 * h[1:] + h[:-1], h[1:] + 2 * h[:-1]
        with np.errstate(divide="ignore", invalid="ignore"):
            harmonic = (w1 / m[:-1] + w2 / m[1:]) / (w1 + w2)
        d[1:-1][~flat] = 1.0 / harmonic[~flat]
        d[0] = _end_slope(h[0], h[1], m[0], m[1])
        d[-1] = _end_slope(h[-1], h[-2], m[-1], m[-2])
    # the cubic piece on each interval, in powers of (t - x_i)
    bend = (d[:-1] + d[1:] - 2 * m) / h
    c3, c2, c1, c0 = bend / h, (m - d[:-1]) / h - bend, d[:-1], y[:-1]
    i = np.clip(np.searchsorted(x, t, side="right") - 1, 0, len(x) - 2)
    s = t - x[i]
    return c0[i] + c1[i] * s + c2[i] * (s * s) + c3[i] * (s * s * s)


def _end_slope(h0: float, h1: float, m0: float, m1: float) -> float:
    """The end point's slope: the three-point estimate, 0 if it points against the end
    secant, at most three times that secant where the data turn."""
    d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if np.sign(d) != np.sign(m0):
        return 0.0
    if np.sign(m0) != np.sign(m1) and abs(d) > 3 * abs(m0):
        return 3 * m0
    return d


def fit_segment(motion: Motion, beat_times, bar_beats, fps: float, *, before=None, after=None, warp=None) -> Motion:
    """Warp a segment so its 4 beats and end land on a bar's 4 beats and end.

    ``beat_times (5,)`` seconds from the segment's first frame (its 4 beats
    and its end), ``bar_beats (5,)`` song seconds (the bar's 4 beats and the
    next downbeat). The time warp is :func:`warp_source_frames` (``before``,
    ``after`` as there); the output holds the frames ``f`` with ``f / fps`` in ``[bar_beats[0],
    bar_beats[4])``, rotations by slerp, positions linear. Any bar length works. ``warp``: that
    warp when the caller has it already.
    """
    beat_times = np.asarray(beat_times, dtype=np.float64)
    bar_beats = np.asarray(bar_beats, dtype=np.float64)
    if beat_times.shape != (5,) or bar_beats.shape != (5,):
        raise ValueError("beat_times and bar_beats must both be (5,)")
    if np.any(np.diff(bar_beats) <= 0) or np.any(np.diff(beat_times) <= 0):
        raise ValueError("beat times must increase")
    src = warp_source_frames(beat_times, bar_beats, fps, motion.fps, before=before, after=after) if warp is None \
        else np.asarray(warp, dtype=np.float64)
    return sample_frames(motion, src, fps)


def sample_frames(motion: Motion, src: np.ndarray, fps: float) -> Motion:
    """``motion`` read at the fractional source frames ``src (F,)``, one output frame at ``fps``
    each: rotations by slerp, positions linear, frames up to ``motion.n_frames`` (see below)."""
    t = src  # one output frame per entry
    F = motion.n_frames
    if F == 1:
        return Motion(skeleton=motion.skeleton, root_pos=np.repeat(motion.root_pos, len(t), 0),
                      local_rot=np.repeat(motion.local_rot, len(t), 0), fps=fps)
    # The last source interval [F-1, F) ends on the next segment's first frame,
    # which this segment does not hold: extrapolate through it from the last two
    # frames (w up to 2) rather than hold frame F-1, which would stall the
    # motion for a frame before every join.
    src = np.minimum(np.maximum(src, 0.0), float(F))  # np.clip, without its dispatch
    i0 = np.minimum(np.maximum(np.floor(src).astype(np.int64), 0), F - 2)
    i1 = i0 + 1
    w = src - i0
    root = motion.root_pos[i0] * (1.0 - w[:, None]) + motion.root_pos[i1] * w[:, None]
    rot = quat.slerp(motion.local_rot[i0], motion.local_rot[i1], w[:, None])
    return Motion(skeleton=motion.skeleton, root_pos=root, local_rot=rot, fps=fps)


# ---------------------------------------------------------------------------
# The path (SPEC §5.3)
# ---------------------------------------------------------------------------
@dataclass
class Plan:
    """One segment per bar. ``rows``/``assignments`` (N,), ``locked`` (N,) bool."""

    rows: np.ndarray
    assignments: np.ndarray
    locked: np.ndarray
    total_cost: float
    join_costs: np.ndarray  # (N-1,) C of each join
    music_weight: float
    exact: bool  # True when the dense programme was used (no successor limit)


def _check_locked(locked, n_bars, n_rows):
    for t, r in locked.items():
        if not (0 <= t < n_bars):
            raise ValueError(f"bar {t} is outside the song (bars 0..{n_bars - 1})")
        if not (0 <= r < n_rows):
            raise ValueError(f"row {r} is outside the library")


def _transition(feats, t, locked, weights):
    """Exact costs of the joins from bar t-1 to bar t when either bar is locked.

    Computed from the full row or column (never limited by the successor table).
    """
    if (t - 1) in locked and t in locked:
        return connect.pair_cost(feats, [locked[t - 1]], [locked[t]], weights=weights)[:, None]
    if (t - 1) in locked:
        return connect.costs_from(feats, locked[t - 1], weights=weights)[None, :]
    return connect.costs_into(feats, locked[t], weights=weights)[:, None]


def solve_path(feats, music_norm, locked_rows: dict[int, int], *, music_weight=DEFAULT_MUSIC_WEIGHT,
               successors=None, dense_cost=None, weights=None, seed=0, progress=None, avoid=None):
    """Cheapest rows for every bar: ``(rows (T,), total_cost)``.

    ``feats`` as in :mod:`engine.dance.connect` plus ``intensity_norm (N,)``;
    ``music_norm (T,)`` the bars' normalised music intensity; ``locked_rows``
    bar → row. Without ``successors`` the programme is exact over all N×N
    joins (``dense_cost`` may pass that matrix in); with ``successors`` (a
    :class:`engine.dance.connect.SuccessorGraph` or a ``(rows (N, K), costs (N, K))``
    table) unlocked-to-unlocked joins are limited to the table, while joins
    into and out of locked bars stay exact. ``seed`` breaks exact ties only (a
    perturbation below 1e-9). ``avoid``: bar → rows that cost ``AVOID_COST`` more there
    (another dancer's moves, so each dancer of a group gets its own); the returned cost is
    recomputed exactly, without it.
    """
    music_norm = np.asarray(music_norm, dtype=np.float64)
    T = len(music_norm)
    N = np.shape(feats.last_dir)[0]
    _check_locked(locked_rows, T, N)
    if T == 0:
        return np.zeros(0, dtype=np.int64), 0.0
    if len(locked_rows) == T:  # nothing to choose (a group's follower): the programme's one path
        rows = np.array([locked_rows[t] for t in range(T)], dtype=np.int64)
        if T > 1 and not np.all(np.isfinite(connect.pair_cost(feats, rows[:-1], rows[1:], weights=weights))):
            raise ValueError("no path satisfies the locked bars")
        return rows, path_cost(feats, music_norm, rows, locked_rows, music_weight=music_weight, weights=weights)
    motion_norm = np.asarray(feats.intensity_norm, dtype=np.float64)
    free_needed = any(t not in locked_rows for t in range(T))
    if free_needed and N < 2 and T > 1:
        raise ValueError("the library needs at least 2 segments to fill bars without repeating one")
    jitter = np.random.default_rng(seed).random(N) * 1e-10

    def unary(t):
        u = music_weight * np.abs(music_norm[t] - motion_norm) + jitter
        if avoid and t in avoid:
            u = u.copy()
            u[np.asarray(avoid[t], dtype=np.int64)] += AVOID_COST
        if t in locked_rows:
            v = np.full(N, np.inf)
            v[locked_rows[t]] = u[locked_rows[t]]
            return v
        return u

    dense = successors is None
    if dense and dense_cost is None:
        dense_cost = connect.join_cost(feats, weights=weights)
    # into[j, i] = C(i → j): a state's incoming joins in a row (a column's argmin is ~15× slower)
    into = np.ascontiguousarray(np.asarray(dense_cost).T) if dense else None
    graph = None
    if not dense:
        graph = successors if isinstance(successors, connect.SuccessorGraph) else connect.SuccessorGraph(*successors)

    cost = unary(0)
    history = []  # per layer: ("exact", argmin per state) or ("sparse", previous layer's costs)
    for t in range(1, T):
        if (t in locked_rows) or ((t - 1) in locked_rows):
            c = _transition(feats, t, locked_rows, weights)
            prev_set = [locked_rows[t - 1]] if (t - 1) in locked_rows else np.arange(N)
            cur_set = [locked_rows[t]] if t in locked_rows else np.arange(N)
            tot = cost[prev_set][:, None] + c
            arg = np.argmin(tot, axis=0)
            new = np.full(N, np.inf)
            new[cur_set] = tot[arg, np.arange(len(cur_set))]
            back = np.zeros(N, dtype=np.int64)
            back[cur_set] = np.asarray(prev_set)[arg]
            history.append(("exact", back))
        elif dense:
            tot = into + cost[None, :]
            back = np.argmin(tot, axis=1)
            new = tot[np.arange(N), back]
            history.append(("exact", back))
        else:
            new = graph.relax(cost)
            history.append(("sparse", cost))
        cost = new + unary(t)
        if progress is not None and t % 8 == 0:
            progress.update(t / T, msg("progress.choosing", "choosing moves"))
    if not np.isfinite(cost.min()):
        raise ValueError("no path satisfies the locked bars")
    rows = np.empty(T, dtype=np.int64)
    rows[-1] = int(np.argmin(cost))
    for t in range(T - 1, 0, -1):
        kind, data = history[t - 1]
        rows[t - 1] = data[rows[t]] if kind == "exact" else graph.best_source(data, rows[t])
    return rows, path_cost(feats, music_norm, rows, locked_rows, music_weight=music_weight, weights=weights)


def path_cost(feats, music_norm, rows, locked_rows=(), *, music_weight=DEFAULT_MUSIC_WEIGHT, weights=None) -> float:
    """Σ C over joins + λ·Σ |I_music − I_motion| of a given row sequence (exact costs)."""
    return float(np.sum(_join_costs(feats, rows, locked_rows, weights)) + np.sum(
        music_weight * np.abs(np.asarray(music_norm) - np.asarray(feats.intensity_norm)[rows])))


def _join_costs(feats, rows, locked_rows=(), weights=None) -> np.ndarray:
    """C of each join of a row sequence; a repeat is only allowed between two locked bars."""
    rows = np.asarray(rows, dtype=np.int64)
    if len(rows) < 2:
        return np.zeros(0)
    out = connect.pair_cost(feats, rows[:-1], rows[1:], weights=weights)
    for t in np.nonzero(rows[:-1] == rows[1:])[0]:
        if not (t in locked_rows and t + 1 in locked_rows):
            out[t] = np.inf
    return out


def plan(library, song, locked: dict[int, int] | None = None, *, music_weight=DEFAULT_MUSIC_WEIGHT, seed=0,
         k=connect.DEFAULT_K, dp_k=None, exact_limit=EXACT_LIMIT, progress=None, avoid=None,
         dense_cost=None) -> Plan:
    """Choose a segment for every bar of ``song``; ``locked`` maps bar → segment id; ``avoid``
    bar → segment ids to choose only when nothing else is near (see :func:`solve_path`);
    ``dense_cost``: the library's N×N join costs when the caller plans several dances."""
    locked = dict(locked or {})
    try:  # every row at once (a group's follower locks every bar); the first bad entry is said below
        rows = library.rows(locked.values())
    except (KeyError, ValueError, IndexError):
        rows = None
    n_bars, locked_rows = len(song.bar_beats), {}
    for e, (bar, seg_id) in enumerate(locked.items()):
        if not (0 <= int(bar) < n_bars):
            raise InputError(getattr(song, "path", None), msg("compose.bar_outside", "bar {bar} is outside the song "
                                                                   "(bars 0..{last})", bar=bar, last=n_bars - 1))
        try:
            locked_rows[int(bar)] = int(rows[e] if rows is not None else library.row(int(seg_id)))
        except (KeyError, ValueError, IndexError):
            raise InputError(getattr(library, "path", None), msg("compose.unknown_segment", "unknown segment id {id}",
                                                                         id=seg_id)) from None
    feats = library.features
    n = len(library)
    successors = None
    if n > exact_limit:
        dp_k = dp_successors(n, k) if dp_k is None else min(int(dp_k), k)
        successors = connect.successor_graph(library, k, dp_k=dp_k,
                                             progress=progress.sub(0.0, 0.8) if progress else None)
    try:
        avoid = avoid or {}  # every row at once
        flat = library.rows([i for v in avoid.values() for i in v])
        ends = np.cumsum([0] + [len(v) for v in avoid.values()])
        avoid_rows = {int(b): flat[ends[e]:ends[e + 1]] for e, b in enumerate(avoid)}
        rows, total = solve_path(feats, song.bar_intensity_norm, locked_rows, music_weight=music_weight,
                                 successors=successors, seed=seed, avoid=avoid_rows,
                                 dense_cost=dense_cost if successors is None else None,
                                 progress=progress.sub(0.8, 1.0) if progress else None)
    except ValueError as err:
        raise InputError(getattr(library, "path", None), msg("compose.no_path", "{reason}",
                                                             reason=str(err))) from None
    ids = np.asarray(library.ids)[rows]
    mask = np.zeros(n_bars, dtype=bool)
    mask[list(locked_rows)] = True
    return Plan(rows=rows, assignments=ids, locked=mask, total_cost=total,
                join_costs=_join_costs(feats, rows, locked_rows), music_weight=float(music_weight),
                exact=successors is None)


def kept_plan(library, song, assignments, locked=None, *, music_weight=DEFAULT_MUSIC_WEIGHT) -> Plan:
    """A dance's moves kept on a new grid of its song: bar ``b`` of ``song`` keeps
    ``assignments[b]`` (segment ids) wherever the dance had that bar; bars past
    them (the grid grew) are filled as :func:`plan` fills unlocked bars, the kept
    ones held. ``locked`` (bools per old bar) carries over; costs are exact on
    ``song``'s music. A tempo change then re-fits the dance rather than dropping it."""
    n_bars = len(song.bar_beats)
    kept = [int(s) for s in list(assignments)[:n_bars]]
    mask = np.zeros(n_bars, dtype=bool)
    old = np.asarray(locked if locked is not None else np.zeros(len(kept)), dtype=bool)[:n_bars]
    mask[:len(old)] = old
    if len(kept) < n_bars:
        rows = plan(library, song, dict(enumerate(kept)), music_weight=music_weight).rows
    else:
        try:
            rows = np.array([library.row(s) for s in kept], dtype=np.int64)
        except (KeyError, ValueError, IndexError):
            raise InputError(getattr(library, "path", None), msg("compose.unknown_segment", "unknown segment id {id}",
                                                                 id=kept)) from None
    feats = library.features
    held = {b: int(rows[b]) for b in range(len(kept))}
    total = path_cost(feats, song.bar_intensity_norm, rows, held, music_weight=music_weight)
    return Plan(rows=rows, assignments=np.asarray(library.ids)[rows], locked=mask, total_cost=total,
                join_costs=_join_costs(feats, rows, held), music_weight=float(music_weight), exact=True)


# ---------------------------------------------------------------------------
# Joins (SPEC §5.4)
# ---------------------------------------------------------------------------
def _yaw_rotate(root_pos, root_rot, angle, pivot_xz, target_xz):
    """Turn a root trajectory by ``angle`` about Y around ``pivot_xz`` and move the pivot to ``target_xz``."""
    q = quat.from_yaw(angle)
    rel = root_pos.copy()
    rel[:, 0] -= pivot_xz[0]
    rel[:, 2] -= pivot_xz[1]
    rel = quat.apply(q, rel)
    rel[:, 0] += target_xz[0]
    rel[:, 2] += target_xz[1]
    rel[:, 1] = root_pos[:, 1]
    return rel, quat.mul(q, root_rot)


def _wrap(a):
    return float((a + np.pi) % (2 * np.pi) - np.pi)


def _rot2(xz, angle):
    """Turn a horizontal (x, z) vector about +Y by ``angle`` (same sense as quat.from_yaw)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([c * xz[0] + s * xz[1], -s * xz[0] + c * xz[1]])


def align_roots(pieces: list[Motion], *, natural=None, drift_radius=DRIFT_RADIUS,
                drift_speed=DRIFT_SPEED) -> list[Motion]:
    """Chain segments so each one's horizontal root position and heading continue the previous one.

    The first piece starts at the stage centre facing +Z. A natural successor
    (``natural[b-1]``: the next segment of the same take) gets exactly the
    previous piece's placement, so the take runs on as it was danced. When a
    piece would start farther than ``drift_radius`` metres from the centre it
    is drawn back at most ``drift_speed`` m/s at its fastest, along a smootherstep over its
    frames (no speed step at its ends, so no acceleration spike at a join).
    """
    out = []
    prev = None
    placed = None  # (angle, pivot, target, carried pull (2,)) of the previous piece
    for b, m in enumerate(pieces):
        if m.n_frames == 0:
            out.append(m)
            continue
        yaw = quat.yaw_about_y(m.local_rot[:2, 0])
        h0 = float(yaw[0])
        p0 = m.root_pos[0, [0, 2]]
        carried = np.zeros(2)
        if prev is not None and natural is not None and natural[b - 1] and placed is not None:
            angle, pivot, target, carried = placed
        else:
            if prev is None:
                target_h, target_xz = 0.0, np.zeros(2)
            else:
                # One frame on from the previous end, moving and turning at the mean of
                # the two pieces' speeds there (in each piece's own heading frame), so
                # neither the path nor the heading kinks at the join.
                last_h = float(quat.yaw_about_y(prev.local_rot[-1, 0]))
                turn = 0.0
                step = np.zeros(2)
                if prev.n_frames > 1 and m.n_frames > 1:
                    prev_yaw = quat.yaw_about_y(prev.local_rot[-2:, 0])
                    turn = 0.5 * (_wrap(prev_yaw[1] - prev_yaw[0]) + _wrap(yaw[1] - yaw[0]))
                    step_prev = prev.root_pos[-1, [0, 2]] - prev.root_pos[-2, [0, 2]]
                    step_next = _rot2(m.root_pos[1, [0, 2]] - p0, last_h - h0)
                    step = 0.5 * (step_prev + step_next)
                target_h = last_h + turn
                target_xz = prev.root_pos[-1, [0, 2]] + step
            angle, pivot, target = target_h - h0, p0, target_xz
        root, rot0 = _yaw_rotate(m.root_pos, m.local_rot[:, 0], angle, pivot, target)
        root[:, 0] -= carried[0]
        root[:, 2] -= carried[1]
        start_xz = root[0, [0, 2]]
        dist = float(np.hypot(*start_xz))
        pull_vec = np.zeros(2)
        if dist > drift_radius:
            # smootherstep's peak speed is 15/8 of its mean: the cap holds for the peak
            pull = min(dist - drift_radius, drift_speed * m.n_frames / m.fps / 1.875)
            u = np.arange(1, m.n_frames + 1) / m.n_frames
            ramp = smootherstep(u)
            pull_vec = start_xz / dist * pull
            root[:, 0] -= pull_vec[0] * ramp
            root[:, 2] -= pull_vec[1] * ramp
        rot = m.local_rot.copy()
        rot[:, 0] = rot0
        aligned = Motion(skeleton=m.skeleton, root_pos=root, local_rot=rot, fps=m.fps)
        out.append(aligned)
        prev = aligned
        placed = (angle, pivot, target, carried + pull_vec)
    return out


def _quintic_decay(a0, a1, a2, tau):
    """q(τ) with q(0)=a0, q'(0)=a1, q''(0)=a2 and q, q', q'' zero at τ = 1 (zero beyond)."""
    tau = np.clip(tau, 0.0, 1.0).reshape((-1,) + (1,) * np.ndim(a0))
    c3 = -10 * a0 - 6 * a1 - 1.5 * a2
    c4 = 15 * a0 + 8 * a1 + 1.5 * a2
    c5 = -6 * a0 - 3 * a1 - 0.5 * a2
    return a0 + tau * (a1 + tau * (0.5 * a2 + tau * (c3 + tau * (c4 + tau * c5))))


def _side_fit(x, at):
    """Value, velocity and acceleration (per frame) at frame time ``at`` of a quadratic
    least-squares fit through the frames ``x (m, ...)`` at times 0..m-1."""
    m = x.shape[0]
    t = np.arange(m, dtype=np.float64) - at
    deg = min(2, m - 1)
    V = np.stack([t ** k for k in range(deg + 1)], axis=1)  # (m, deg+1)
    coef = np.linalg.lstsq(V, x.reshape(m, -1), rcond=None)[0]
    out = [coef[k].reshape(x.shape[1:]) * (1.0 if k < 2 else 2.0) for k in range(deg + 1)]
    while len(out) < 3:
        out.append(np.zeros(x.shape[1:]))
    return out


def smooth_join(root_pos, local_rot, j, lo, hi, n=JOIN_FRAMES) -> None:
    """Blend away the step at a join, in place: frames ``[j-n, j+n)`` get a smooth offset.

    ``j`` is the first frame after the join; ``[lo, hi)`` the frames that may
    be read (the dance's bar range). At the seam (half a frame before ``j``)
    each side's value, velocity and acceleration are read off a quadratic fit
    of its own frames nearest the join; each side is then moved by half the
    difference, decaying to nothing over ``n`` frames by a quintic that is flat
    to the second derivative at its far end. The joined curve is continuous in
    position, velocity and acceleration (C2), and the mocap's own detail is
    kept under the offset (the paper's 5 + 5 frame cubic rewrite was C1: its
    acceleration steps made jerk spikes that grew with the frame rate).
    Rotations: quaternion components made continuous over the window, offset,
    renormalised. A join inside motion that is already smooth is unchanged to
    the fit's accuracy (exactly for held poses and constant velocity).
    """
    a = max(j - n, lo)
    b = min(j + n, hi)
    if j - a < 2 or b - j < 2:
        return
    m = max(3, min(n, 6))  # frames each side for the fit
    fa = max(a, j - m)
    fb = min(b, j + m)
    seam_a = (j - 0.5) - fa  # seam in the fit's frame time, A side
    seam_b = -0.5  # B side: frame j is time 0
    ka = np.arange(j - 1, a - 1, -1)  # A frames, nearest the seam first
    kb = np.arange(j, b)
    tau_a = (j - 0.5 - ka) / n
    tau_b = (kb - (j - 0.5)) / n

    def blend(x):  # x (frames, ...) over [a, b), modified in place
        A = _side_fit(x[fa - a:j - a], seam_a)
        B = _side_fit(x[j - a:fb - a], seam_b)
        d0, d1, d2 = (A[k] - B[k] for k in range(3))
        T = float(n)
        x[kb - a] += _quintic_decay(0.5 * d0, 0.5 * d1 * T, 0.5 * d2 * T * T, tau_b)
        x[ka - a] += _quintic_decay(-0.5 * d0, 0.5 * d1 * T, -0.5 * d2 * T * T, tau_a)

    seg = root_pos[a:b].copy()
    blend(seg)
    root_pos[a:b] = seg
    q = quat.make_continuous(local_rot[a:b], axis=0)
    blend(q)
    local_rot[a:b] = quat.normalize(q)


# ---------------------------------------------------------------------------
# The dance
# ---------------------------------------------------------------------------
@dataclass
class Dance:
    """A generated dance: canonical ``motion`` of exactly ``round(song.duration * fps)`` frames."""

    motion: Motion
    fps: float
    assignments: np.ndarray  # (N bars,) segment ids
    locked: np.ndarray  # (N,) bool
    bar_start_frames: np.ndarray  # (N,) int
    total_cost: float
    join_costs: np.ndarray = field(default_factory=lambda: np.zeros(0))
    music_weight: float = DEFAULT_MUSIC_WEIGHT

    def to_json(self) -> dict:
        return {
            "bars": int(len(self.assignments)),
            "fps": float(self.fps),
            "frames": int(self.motion.n_frames),
            "total_cost": float(self.total_cost),
            "music_weight": float(self.music_weight),
            "assignments": [
                {"bar": i, "segment": int(s), "locked": bool(l)}
                for i, (s, l) in enumerate(zip(self.assignments, self.locked))
            ],
            "bar_start_frames": [int(f) for f in self.bar_start_frames],
        }

    def to_json_str(self) -> str:
        return json.dumps(self.to_json())


def _plant_feet(motion: Motion, piece_contacts, bar_beats, fps, natural=None) -> Motion:
    """Lock the pieces' foot contacts on the assembled dance (after warps and joins).

    Each bar's frames carry its source's contacts through the time warp; a
    contact running on from one bar into the next is one contact, so it stays
    where it was planted before the join (unless, at a jump between takes, the
    next piece's foot stands more than ``contacts.SPAN_MAX`` away).
    """
    starts = frame_ceil(bar_beats[:, 0], fps)
    stops = frame_ceil(bar_beats[:, 4], fps)
    total = motion.n_frames
    flags = np.zeros((total, 2), dtype=bool)
    for b, c in enumerate(piece_contacts):
        s, e = int(starts[b]), int(stops[b])
        cs, ce = max(s, 0), min(e, total)
        if ce > cs:
            flags[cs:ce] = c[cs - s:ce - s]
    lo, hi = max(int(starts[0]), 0), min(int(stops[-1]), total)
    natural = natural or [False] * (len(piece_contacts) - 1)
    joins = [int(starts[b]) for b in range(1, len(piece_contacts)) if not natural[b - 1]]
    out = contacts.lock_feet(motion, flags, lo, hi, joins=joins)
    if hi > lo:  # the held first and last poses stay the bar span's own
        out.root_pos[:lo], out.local_rot[:lo] = out.root_pos[lo], out.local_rot[lo]
        out.root_pos[hi:], out.local_rot[hi:] = out.root_pos[hi - 1], out.local_rot[hi - 1]
    return out


def render(library, song, the_plan: Plan, *, fps=30, smooth=True, feet=True, land=True, progress=None,
           shared=None) -> Dance:
    """Turn a plan into motion: fit, align, join; exactly ``round(song.duration * fps)`` frames.
    ``shared``: a dict kept by a caller that renders several dances from one library (a group),
    in which the per-take work (mirrored takes, kinematic beats, foot contacts, segments) is
    done once for all of them.

    A run of natural successors (consecutive segments of one take) is played
    from the take itself, so the source runs on seamlessly across the join.
    The segments' boundary beats sit on whole cut frames, so there the beat
    used is the midpoint of the two neighbouring inner beats (constant local
    tempo), not the cut frame: otherwise the warp's rate jumps at every such
    join (measured ~2× the jump at inner beats).
    """
    bar_beats = np.asarray(song.bar_beats, dtype=np.float64)
    ids = [int(i) for i in the_plan.assignments]
    feats = library.features
    nxt = np.asarray(getattr(feats, "next_row", np.full(len(library), -1)))
    rows = the_plan.rows
    natural = [bool(nxt[rows[b - 1]] == rows[b]) for b in range(1, len(ids))]
    shared = {} if shared is None else shared
    seg_of = shared.setdefault("segments", {})
    for i in ids:
        if i not in seg_of:
            seg_of[i] = library.segment(i)
    segs = [seg_of[i] for i in ids]
    takes: dict = shared.setdefault("takes", {})

    def take_motion(seg):
        key = (seg.take_id, bool(seg.mirrored))
        if key not in takes:
            m = library.take_motion(seg.take_id)
            takes[key] = mirror(m) if seg.mirrored else m
        return takes[key]

    minima: dict = shared.setdefault("minima", {})

    def take_minima(seg):  # kinematic beats of a take, in take seconds
        if seg.take_id not in minima:
            minima[seg.take_id] = kinematic_minima(library.take_motion(seg.take_id))
        return minima[seg.take_id]

    foot: dict = shared.setdefault("contacts", {})

    def take_contacts(seg):
        key = (seg.take_id, bool(seg.mirrored))
        if key not in foot:
            foot[key] = contacts.take_contacts(library, seg.take_id, bool(seg.mirrored))
        return foot[key]

    # Each segment's beats in take frames, landed on the motion's own minima first, so
    # that neighbours in a natural run agree on the beats they share as warp knots.
    take_beats = []
    for seg in segs:
        f = np.asarray(seg.beat_frames, dtype=np.float64).copy()
        if land:
            f = land_on_beats(f / seg.fps, take_minima(seg)) * seg.fps
        take_beats.append(f)

    pieces, piece_contacts = [], []
    for b, seg in enumerate(segs):
        nat_in = b > 0 and natural[b - 1]
        nat_out = b < len(segs) - 1 and natural[b]
        f = take_beats[b].copy()
        if nat_in or nat_out:
            if nat_in:
                f[0] = 0.5 * (take_beats[b - 1][3] + f[1])
            if nat_out:
                f[4] = 0.5 * (f[3] + take_beats[b + 1][1])
            source, beats, first = take_motion(seg), f / seg.fps, 0
            # The neighbours' beats as extra warp knots: the rate runs on smoothly across the join.
            before = (take_beats[b - 1][3] / seg.fps, bar_beats[b - 1][3]) if nat_in else None
            after = (take_beats[b + 1][1] / seg.fps, bar_beats[b + 1][1]) if nat_out else None
        else:
            (source, _), first = library.segment_motion(seg.id), int(seg.start_frame)
            beats = (f - first) / seg.fps  # seconds from the segment's first frame
            before = after = None
        src = warp_source_frames(beats, bar_beats[b], fps, source.fps, before=before, after=after)
        pieces.append(fit_segment(source, beats, bar_beats[b], fps, before=before, after=after, warp=src))
        if feet:
            c = take_contacts(seg)
            piece_contacts.append(c[np.minimum(np.maximum(np.round(src).astype(np.int64) + first, 0), len(c) - 1)])
        if progress is not None and b % 8 == 0:
            progress.update(b / max(len(ids), 1), msg("progress.rendering", "rendering"))
    motion, starts = assemble(pieces, bar_beats, song.duration, fps, natural=natural, smooth=smooth)
    if feet and pieces:
        motion = _plant_feet(motion, piece_contacts, bar_beats, fps, natural)
    return Dance(motion=motion, fps=float(fps), assignments=np.asarray(the_plan.assignments),
                 locked=np.asarray(the_plan.locked), bar_start_frames=starts, total_cost=the_plan.total_cost,
                 join_costs=the_plan.join_costs, music_weight=the_plan.music_weight)


def assemble(pieces: list[Motion], bar_beats, duration: float, fps: float, *, natural=None, smooth=True,
             align=True):
    """Lay fitted pieces on the song's frame grid: ``(Motion, bar_start_frames (N,))``.

    ``pieces[b]`` must be ``fit_segment(...)`` onto ``bar_beats[b]``. Roots are
    aligned, joins smoothed (except natural-successor joins, listed in
    ``natural``, which were danced that way), the first pose held before the
    first bar and the last after the last.
    """
    bar_beats = np.asarray(bar_beats, dtype=np.float64)
    total = int(round(duration * fps))
    starts = frame_ceil(bar_beats[:, 0], fps)
    stops = frame_ceil(bar_beats[:, 4], fps)
    if len(pieces) == 0:
        from engine.motion.skeleton import rest_motion

        return rest_motion(total, fps), starts
    if align:
        pieces = align_roots(pieces, natural=natural)
    skel = pieces[0].skeleton
    J = skel.n_joints
    root = np.zeros((total, 3))
    rot = np.tile(quat.IDENTITY, (total, J, 1))
    lo = max(int(starts[0]), 0)
    hi = min(int(stops[-1]), total)
    for b, m in enumerate(pieces):
        s, e = int(starts[b]), int(stops[b])
        if m.n_frames != e - s:
            raise ValueError(f"piece {b} has {m.n_frames} frames, its bar has {e - s}")
        cs, ce = max(s, 0), min(e, total)
        if ce > cs:
            root[cs:ce] = m.root_pos[cs - s:ce - s]
            rot[cs:ce] = m.local_rot[cs - s:ce - s]
    if smooth:
        natural = natural or [False] * (len(pieces) - 1)
        for b in range(1, len(pieces)):
            j = int(starts[b])
            if not natural[b - 1] and lo < j < hi:
                smooth_join(root, rot, j, lo, hi, n=join_frames(fps))
    if hi > lo:
        root[:lo] = root[lo]
        rot[:lo] = rot[lo]
        root[hi:] = root[hi - 1]
        rot[hi:] = rot[hi - 1]
    return Motion(skeleton=skel, root_pos=root, local_rot=rot, fps=fps), starts


def generate(library, song, locked: dict[int, int] | None = None, *, music_weight=DEFAULT_MUSIC_WEIGHT, fps=DEFAULT_FPS,
             seed=0, progress=None, k=connect.DEFAULT_K, dp_k=None, exact_limit=EXACT_LIMIT, avoid=None) -> Dance:
    """Fill every bar not in ``locked`` (bar → segment id), each move ``avoid`` names for a bar (bar →
    segment ids: other dancers' there, see ``plan``) costing more, and render the dance at ``fps``."""
    p = plan(library, song, locked, music_weight=music_weight, seed=seed, k=k, dp_k=dp_k, exact_limit=exact_limit,
             avoid=avoid, progress=progress.sub(0.0, 0.6) if progress else None)
    return render(library, song, p, fps=fps, progress=progress.sub(0.6, 1.0) if progress else None)
