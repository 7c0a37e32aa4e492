"""Bodies as capsules: the clearance between two dancers and the frames in which they overlap.

A body is :data:`CAPSULES`: a segment between two canonical joints swept by a sphere of a
radius in metres — pelvis, torso, shoulder girdle, head, upper and lower arms, thighs and
shins (hands and feet are left out: a hand brushing a partner is not a body passing through
one). The radii are adult girths for the canonical 1.70 m humanoid
(docs/decisions/017-group-stage-and-bodies.md says where each comes from).

The surface distance of two capsules is the distance of their segments minus both radii
(negative: they overlap). The segment distance is the closest-points construction of
Ericson, *Real-Time Collision Detection* §5.1.9, vectorised over frames and every capsule
pair. :func:`clearance` is the smallest over all pairs per frame; :func:`overlap_frames`
first drops the frames in which the two bodies' bounding spheres or upright bounding cylinders
are apart (most frames of a formation), then the capsule pairs that cannot reach each other, so
the exact test runs only where capsules are near. The cylinder stands on the sphere's centre,
its radius the farthest any capsule reaches from that vertical line: a turn about +Y and a move
on the floor keep it, so it is computed once per dance, and two dancers side by side on a
stage, 1.7 m tall and arms in, meet by their spheres in far more frames than by their
cylinders (a line of six 1.5 m apart in the solver: 15 times as many frames, record 034).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.motion import quat
from engine.motion.skeleton import CANONICAL, Motion, forward_kinematics

# (name, first joint, second joint, radius m). "HeadTop" is the Head joint's end site.
CAPSULES = (
    ("pelvis", "LeftUpLeg", "RightUpLeg", 0.09),
    ("torso", "Hips", "Neck", 0.12),
    ("shoulders", "LeftArm", "RightArm", 0.06),
    ("head", "Head", "HeadTop", 0.095),
    ("left_upper_arm", "LeftArm", "LeftForeArm", 0.045),
    ("left_forearm", "LeftForeArm", "LeftHand", 0.038),
    ("right_upper_arm", "RightArm", "RightForeArm", 0.045),
    ("right_forearm", "RightForeArm", "RightHand", 0.038),
    ("left_thigh", "LeftUpLeg", "LeftLeg", 0.075),
    ("left_shin", "LeftLeg", "LeftFoot", 0.05),
    ("right_thigh", "RightUpLeg", "RightLeg", 0.075),
    ("right_shin", "RightLeg", "RightFoot", 0.05),
)
RADII = np.array([c[3] for c in CAPSULES])
# The head capsule's axis runs from the Head joint up half the head's end site (with its
# radius, the capsule then reaches the top of the head).
_HEAD_TOP_SHARE = 0.5
CHUNK_FRAMES = 1024  # frames per batch of the exact test (memory: CHUNK x P x P x 3 floats)
# The cylinders' test keeps this much slack, so that rounding (their radii are measured in the
# dance's own frame, the centres placed) never drops a frame the capsules would overlap in.
CYLINDER_SLACK_M = 1e-6


@dataclass
class Body:
    """A body's capsules per frame: axis ends ``a``, ``b`` ``(F, P, 3)`` m and ``radius (P,)`` m,
    a bounding sphere per frame (``centre (F, 3)``, ``reach (F,)``) around all of them, and an
    upright bounding cylinder on the same centre (``reach_xz (F,)``: the farthest any capsule
    reaches from the vertical line through ``centre``, m)."""

    a: np.ndarray
    b: np.ndarray
    radius: np.ndarray
    centre: np.ndarray
    reach: np.ndarray
    reach_xz: np.ndarray

    @property
    def n_frames(self) -> int:
        return self.a.shape[0]


def _joint_index(name: str) -> int:
    return CANONICAL.index("Head" if name == "HeadTop" else name)


def _dot(v: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Dot product over the last axis (broadcast)."""
    return v[..., 0] * w[..., 0] + v[..., 1] * w[..., 1] + v[..., 2] * w[..., 2]


def _length(v: np.ndarray) -> np.ndarray:
    """Euclidean length over the last axis (faster than ``np.linalg.norm`` on small vectors)."""
    return np.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1] + v[..., 2] * v[..., 2])


def frames_of(b: Body, frames) -> Body:
    """The body at these frames only."""
    return Body(a=b.a[frames], b=b.b[frames], radius=b.radius, centre=b.centre[frames], reach=b.reach[frames],
                reach_xz=b.reach_xz[frames])


def body_from_points(a: np.ndarray, b: np.ndarray, radius=RADII) -> Body:
    """A :class:`Body` from capsule axis ends ``(F, P, 3)``; the bounding sphere and cylinder are
    computed (a capsule's farthest point from a point or a vertical line is at one of its ends,
    as both distances are convex along the axis)."""
    radius = np.asarray(radius, dtype=np.float64)
    centre = 0.5 * (np.minimum(a, b).min(axis=1) + np.maximum(a, b).max(axis=1))
    da, db = a - centre[:, None], b - centre[:, None]
    reach = (np.maximum(_length(da), _length(db)) + radius).max(axis=1)
    reach_xz = (np.maximum(_floor_length(da), _floor_length(db)) + radius).max(axis=1)
    return Body(a=a, b=b, radius=radius, centre=centre, reach=reach, reach_xz=reach_xz)


def _floor_length(v: np.ndarray) -> np.ndarray:
    """Length of the floor (x, z) part over the last axis."""
    return np.sqrt(v[..., 0] * v[..., 0] + v[..., 2] * v[..., 2])


def body(motion: Motion) -> Body:
    """The capsules of a canonical ``motion`` in its own world frame."""
    return body_of_pose(*forward_kinematics(motion.skeleton, motion.root_pos, motion.local_rot))


def body_of_pose(pos: np.ndarray, rot: np.ndarray) -> Body:
    """The capsules of a canonical motion from its joints' world positions ``(F, J, 3)`` and
    rotations ``(F, J, 4)`` (its forward kinematics, when the caller has them)."""
    head = CANONICAL.index("Head")
    top = pos[:, head] + quat.apply(rot[:, head], _HEAD_TOP_SHARE * CANONICAL.end_sites[head])
    ends = []
    for _, ja, jb, _ in CAPSULES:
        pa = top if ja == "HeadTop" else pos[:, _joint_index(ja)]
        pb = top if jb == "HeadTop" else pos[:, _joint_index(jb)]
        ends.append((pa, pb))
    a = np.stack([e[0] for e in ends], axis=1)
    b = np.stack([e[1] for e in ends], axis=1)
    return body_from_points(a, b)


def body_with(old: Body, motion: Motion, lo: int, hi: int) -> Body:
    """``old`` (the body of a motion) with frames ``[lo, hi)`` those of ``motion``'s body: a body
    is frame by frame, so only the frames a change touched are computed again."""
    lo, hi = max(int(lo), 0), min(int(hi), motion.n_frames)
    if hi <= lo:
        return old
    return _replaced(old, body(motion.slice(lo, hi)), slice(lo, hi))


def _replaced(old: Body, part: Body, where) -> Body:
    """A copy of ``old`` with its frames ``where`` (a slice or indices) those of ``part``."""
    out = Body(a=old.a.copy(), b=old.b.copy(), radius=old.radius, centre=old.centre.copy(), reach=old.reach.copy(),
               reach_xz=old.reach_xz.copy())
    for name in ("a", "b", "centre", "reach", "reach_xz"):
        getattr(out, name)[where] = getattr(part, name)
    return out


def changed_frames(before: Motion, motion: Motion) -> np.ndarray:
    """``(F,)`` bool: the frames in which ``motion`` poses otherwise than ``before`` (its root or
    any joint's rotation; NaN counts as changed)."""
    return np.any(motion.root_pos != before.root_pos, axis=1) | np.any(motion.local_rot != before.local_rot,
                                                                       axis=(1, 2))


def body_where(old: Body, motion: Motion, changed: np.ndarray) -> Body:
    """The body of ``motion`` from ``old``, the body of a motion posed as it is but in the
    ``changed`` frames (``(F,)`` bool): a body is frame by frame, so only those are computed."""
    idx = np.nonzero(changed)[0]
    if len(idx) == 0:
        return old
    part = body(Motion(skeleton=motion.skeleton, root_pos=motion.root_pos[idx], local_rot=motion.local_rot[idx],
                       fps=motion.fps))
    return _replaced(old, part, idx)


def overlaps_again(a: Body, b: Body, before: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """:func:`overlap_frames` of ``a`` and ``b``, from ``before`` (those of two bodies posed as
    they are but in ``frames``, indices): only ``frames`` are measured (bodies overlap frame by frame)."""
    frames = np.asarray(frames, dtype=np.int64)
    if len(frames) == 0:
        return np.asarray(before, dtype=np.int64)
    again = frames[overlap_frames(frames_of(a, frames), frames_of(b, frames))]
    keep = np.asarray(before, dtype=np.int64)
    return np.union1d(keep[~np.isin(keep, frames)], again)


def moved(local: Body, yaw: np.ndarray, shift_xz: np.ndarray) -> Body:
    """``local`` turned by ``yaw (F,)`` radians about +Y, then moved by ``shift_xz (F, 2)`` m:
    a body placed on the stage without another forward kinematics pass (its reaches kept: the
    move keeps every distance, and the vertical line through the centre stays vertical)."""
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]

    def turn(p):
        out = np.empty_like(p)
        out[..., 0] = c * p[..., 0] + s * p[..., 2] + shift_xz[:, None, 0]
        out[..., 1] = p[..., 1]
        out[..., 2] = -s * p[..., 0] + c * p[..., 2] + shift_xz[:, None, 1]
        return out

    centre = turn(local.centre[:, None])[:, 0]
    return Body(a=turn(local.a), b=turn(local.b), radius=local.radius, centre=centre, reach=local.reach,
                reach_xz=local.reach_xz)


def segment_distance(p1, q1, p2, q2) -> np.ndarray:
    """Distance between segments ``p1q1`` and ``p2q2`` (broadcast ``(..., 3)``), metres."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2

    def dot(u, v):
        return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]

    a, e, f, c, b = dot(d1, d1), dot(d2, d2), dot(d2, r), dot(d1, r), dot(d1, d2)
    a = np.maximum(a, 1e-12)
    e = np.maximum(e, 1e-12)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-12, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
    t = (b * s + f) / e
    s = np.where(t < 0.0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    gap = (r + d1 * s[..., None]) - d2 * t[..., None]
    return np.sqrt(dot(gap, gap))


def clearance(a: Body, b: Body, frames=None) -> np.ndarray:
    """Smallest surface distance between two bodies' capsules per frame ``(F,)`` m
    (negative: overlap by that much); ``frames`` (indices) restricts it to those frames."""
    idx = np.arange(a.n_frames) if frames is None else np.asarray(frames, dtype=np.int64)
    out = np.empty(len(idx))
    rr = a.radius[:, None] + b.radius[None, :]
    for k in range(0, len(idx), CHUNK_FRAMES):
        f = idx[k:k + CHUNK_FRAMES]
        d = segment_distance(a.a[f][:, :, None], a.b[f][:, :, None], b.a[f][:, None], b.b[f][:, None])
        out[k:k + len(f)] = (d - rr).min(axis=(1, 2))
    return out


def near_frames(a: Body, b: Body, margin: float = 0.0) -> np.ndarray:
    """Frames (indices) in which the bounding spheres come within ``margin`` m of each other, and
    so do the upright cylinders (within ``margin`` and :data:`CYLINDER_SLACK_M`)."""
    return np.nonzero(bounds_meet(a.centre, b.centre, a, b, margin=margin))[0]


def bounds_meet(ca: np.ndarray, cb: np.ndarray, a: Body, b: Body, frames=slice(None),
                margin: float = 0.0) -> np.ndarray:
    """``(F,)`` bool: whether the bounding spheres and the upright cylinders of ``a`` and ``b`` at
    ``frames`` (their reaches), centred on ``ca``, ``cb`` ``(F, 3)`` m (the bodies' own centres, or
    placed ones), come within ``margin`` m of each other: where they do not, no capsules can touch."""
    sphere = _length(ca - cb) - a.reach[frames] - b.reach[frames] < margin
    return sphere & cylinders_meet(ca, cb, a.reach_xz[frames], b.reach_xz[frames], margin)


def cylinders_meet(ca: np.ndarray, cb: np.ndarray, ra: np.ndarray, rb: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """``(F,)`` bool: whether upright cylinders on centres ``ca``, ``cb`` ``(F, 3)`` m with radii
    ``ra``, ``rb`` ``(F,)`` m come within ``margin`` m of each other on the floor (with
    :data:`CYLINDER_SLACK_M` to spare): where they do not, no capsule of one can touch the other."""
    return _floor_length(ca - cb) - ra - rb < margin + CYLINDER_SLACK_M


def overlap_frames(a: Body, b: Body) -> np.ndarray:
    """Frames (indices) in which any capsule of ``a`` overlaps one of ``b``. Three culls before
    the exact test, each only dropping capsule pairs that cannot touch: the bodies' bounding
    spheres per frame; along the line from ``a``'s centre to ``b``'s, a capsule of ``a`` that ends
    before one of ``b`` begins (two bodies side by side meet only where they reach towards each
    other); then each remaining capsule pair's bounding spheres."""
    near = near_frames(a, b)
    hits = np.zeros(len(near), dtype=bool)
    for k in range(0, len(near), CHUNK_FRAMES):
        f = near[k:k + CHUNK_FRAMES]
        a0, a1, b0, b1 = a.a[f], a.b[f], b.a[f], b.b[f]
        u = b.centre[f] - a.centre[f]
        size = _length(u)[:, None]
        u = np.divide(u, size, out=np.zeros_like(u), where=size > 0.0)[:, None]
        ahead = np.maximum(_dot(a0, u), _dot(a1, u)) + a.radius  # (n, P): how far each capsule reaches along u
        behind = np.minimum(_dot(b0, u), _dot(b1, u)) - b.radius
        keep = np.nonzero((ahead.max(axis=1) > behind.min(axis=1)))[0]
        fi, pi, qi = np.nonzero(ahead[keep][:, :, None] > behind[keep][:, None, :])
        fi = keep[fi]
        ca, cb = 0.5 * (a0[fi, pi] + a1[fi, pi]), 0.5 * (b0[fi, qi] + b1[fi, qi])
        ra = 0.5 * _length(a1[fi, pi] - a0[fi, pi]) + a.radius[pi]
        rb = 0.5 * _length(b1[fi, qi] - b0[fi, qi]) + b.radius[qi]
        close = _length(ca - cb) - ra - rb < 0.0
        fi, pi, qi = fi[close], pi[close], qi[close]
        if len(fi) == 0:
            continue
        d = segment_distance(a0[fi, pi], a1[fi, pi], b0[fi, qi], b1[fi, qi])
        touching = d - a.radius[pi] - b.radius[qi] < 0.0
        hits[k + np.unique(fi[touching])] = True
    return near[hits]


def meeting_capsules(a: Body, b: Body, frames) -> set[int]:
    """Indices into :data:`CAPSULES` of ``a``'s capsules that overlap one of ``b``'s in any of
    ``frames`` (a few: every capsule pair is measured there)."""
    f = np.asarray(frames, dtype=np.int64)
    if not len(f):
        return set()
    d = segment_distance(a.a[f][:, :, None], a.b[f][:, :, None], b.a[f][:, None], b.b[f][:, None])
    touching = d - a.radius[None, :, None] - b.radius[None, None, :] < 0.0
    return {int(p) for p in np.nonzero(touching.any(axis=(0, 2)))[0]}


def min_clearance(a: Body, b: Body) -> float:
    """The smallest clearance over all frames, m: exact where the bounding spheres say it could
    be smallest (a frame whose sphere gap exceeds the best clearance found cannot beat it)."""
    gap = _length(a.centre - b.centre) - a.reach - b.reach
    order = np.argsort(gap)
    best = np.inf
    for k in range(0, len(order), CHUNK_FRAMES):
        f = order[k:k + CHUNK_FRAMES]
        if gap[f[0]] > best:
            break
        best = min(best, float(clearance(a, b, f).min()))
    return best


def pair_key(i: int, j: int) -> tuple[int, int]:
    return (i, j) if i < j else (j, i)


class Allowed(frozenset):
    """Who may touch whom: the pairs ``(i, j)``, ``i < j``, allowed all song (``pair in allowed``),
    and ``windows``: pair → song frames ``[(first, stop), ...]`` where it may touch only there
    (the members of a group move, :mod:`engine.group.routine`)."""

    def __new__(cls, pairs=(), windows=None):
        out = super().__new__(cls, (pair_key(int(i), int(j)) for i, j in pairs))
        out.windows = {pair_key(int(i), int(j)): tuple((int(a), int(b)) for a, b in w)
                       for (i, j), w in (windows or {}).items()}
        return out

    def banned(self, pair, overlapping, frames=None) -> np.ndarray:
        """The ``overlapping`` frames (:func:`overlap_frames` of the pair's bodies, indices into
        ``frames`` when the bodies hold only those song frames) outside the pair's windows."""
        overlapping = np.asarray(overlapping, dtype=np.int64)
        w = self.windows.get(pair_key(*pair))
        if not w or not len(overlapping):
            return overlapping
        at = overlapping if frames is None else np.asarray(frames)[overlapping]
        inside = np.zeros(len(at), dtype=bool)
        for a, b in w:
            inside |= (at >= a) & (at < b)
        return overlapping[~inside]


def intersection_frames(motions, contacts=(), bodies=None) -> dict[tuple[int, int], int]:
    """Frames in which two dancers' capsules overlap, per pair ``(i, j)``, ``i < j``; pairs in
    ``contacts`` (allowed to touch: a partner hold) are left out. ``motions``: placed canonical
    motions of one length (or ``bodies``, their :func:`body`)."""
    bodies = [body(m) for m in motions] if bodies is None else list(bodies)
    allowed = Allowed(contacts)
    out = {}
    for i in range(len(bodies)):
        for j in range(i + 1, len(bodies)):
            if (i, j) not in allowed:
                out[(i, j)] = int(len(overlap_frames(bodies[i], bodies[j])))
    return out
