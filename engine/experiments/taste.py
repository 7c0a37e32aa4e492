"""``experiment taste``: does the search find the move a creator has in mind? (SPEC §4)

A simulated creator has one hidden *target* segment in mind. On every page
they mark Good the candidate that looks most like it *to their eye*, then
press Search. Three arms run on the same targets and the same bars:

- ``marks``: as above;
- ``no_marks``: Search pressed with nothing marked;
- ``random``: each page six unseen segments drawn at random.

The bar's loudness is drawn uniformly, independently of the target, because
the song does not dictate what the creator wants.

**The creator's eye is not the search's ``Sim``**, or the test would be
circular. It is a plain pose-trajectory distance on what a viewer sees: the
positions of the head, elbows, hands, knees and feet relative to the hips,
with the dancer's heading removed (metres, canonical figure), sampled at
``EYE_SAMPLES`` points through the segment's four beats, compared by mean
squared distance with time shifts of up to ``EYE_MAX_SHIFT`` samples (⅜
beat, over the overlap, not circular) and the best shift taken. The search's
"moves" measure instead uses low-passed link *directions* with circular
shifts, and Eros uses covariance eigenvectors. On top of the eye, pairs known
to be the same move count as the same: one take exported on two skeletons
(file names that differ only by a skeleton tag such as ``-mb``/``-daz``, same
segment and mirroring).

**The upper-body arms** (issue 25): a second creator on the same targets and
bars whose eye sees only the arms and upper body (``UPPER_EYE_JOINTS``: the
head, shoulders, elbows and hands, relative to the hips as above; the legs and
feet do not count) judges both what to mark and what counts as found. Two
arms: ``marks`` (whole-body Good marks, as above) and ``upper_marks`` (the same
candidate marked Good *on the upper body*: the search weighs ``Sim`` on the
arms and upper body only, ``SearchSession.search(parts=...)``); ``random``
beside them. The eye is still its own judgement: joint positions, not the
search's link-direction harmonics.

A session *succeeds by search k* when the target, one of its
``NEAREST`` nearest segments by the eye, or a known twin has been on any page
0..k (page 0 is the first page, before any Search). Reported per arm:
``success@k`` for every k and the median number of searches to success
(sessions that never succeed count as infinitely many).

The eye's distance matrix is O(N²) in time and memory; this is an
evaluation for libraries of hundreds to a few thousand segments, not part of
the product's search.
"""
from __future__ import annotations

import re

import numpy as np

from engine.library import features as feat
from engine.motion import quat
from engine.progress import NULL
from engine.search.session import DEFAULT_FOCUS, SearchSession
from engine.search.similarity import DEFAULT_MEASURE
from engine.motion.skeleton import J

EYE_JOINTS = ("Head", "LeftForeArm", "RightForeArm", "LeftHand", "RightHand", "LeftLeg", "RightLeg",
              "LeftFoot", "RightFoot")
# The upper-body creator's eye (issue 25): the head, the shoulders (they carry
# the torso's lean and twist), the elbows and the hands.
UPPER_EYE_JOINTS = ("Head", "LeftArm", "RightArm", "LeftForeArm", "RightForeArm", "LeftHand", "RightHand")
EYE_SAMPLES = 32
EYE_MAX_SHIFT = 3
NEAREST = 3
ARMS = ("marks", "more_like", "no_marks", "random")
UPPER_BODY_ARMS = ("marks", "upper_marks", "random")  # with the upper-body eye
_SKELETON_TAG = re.compile(r"[-_](mb|daz|cmu|mixamo)$", re.IGNORECASE)


def eye_trajectories(library, joint_names=EYE_JOINTS) -> np.ndarray:
    """What the creator sees of each segment: ``(N, EYE_SAMPLES, len(joint_names), 3)`` metres,
    joints relative to the hips, heading removed, sampled evenly in beats."""
    joints = np.array([J[n] for n in joint_names])
    out = np.zeros((len(library.ids), EYE_SAMPLES, len(joints), 3))
    u = np.arange(EYE_SAMPLES) * (4.0 / EYE_SAMPLES)
    for r, seg_id in enumerate(library.ids):
        motion, beats = library.segment_motion(int(seg_id))
        pos = motion.world_positions()
        unyaw = quat.from_yaw(-feat.heading(motion))
        rel = quat.apply(unyaw[:, None, :], pos[:, joints] - pos[:, :1])
        f = np.clip(np.interp(u, np.arange(5.0), beats) * motion.fps, 0, motion.n_frames - 1)
        i0 = np.floor(f).astype(int)
        i1 = np.minimum(i0 + 1, motion.n_frames - 1)
        w = (f - i0)[:, None, None]
        out[r] = rel[i0] * (1 - w) + rel[i1] * w
    return out


def eye_distance(traj) -> np.ndarray:
    """``(N, N)`` mean squared joint distance (m²) at the best time shift of at most
    ``EYE_MAX_SHIFT`` samples, over the frames the shifted pair shares. Symmetric, 0 on the diagonal."""
    N, T = traj.shape[:2]
    X = traj.reshape(N, T, -1)
    best = np.full((N, N), np.inf)
    for s in range(-EYE_MAX_SHIFT, EYE_MAX_SHIFT + 1):
        a = X[:, max(s, 0):T + min(s, 0)]
        b = X[:, max(-s, 0):T - max(s, 0)]
        n = a.shape[1] * a.shape[2]
        aa = (a ** 2).sum(axis=(1, 2))
        bb = (b ** 2).sum(axis=(1, 2))
        ab = np.einsum("itd,jtd->ij", a, b)
        d = np.maximum(aa[:, None] + bb[None, :] - 2 * ab, 0.0) / n
        np.minimum(best, d, out=best)
    best = np.minimum(best, best.T)
    np.fill_diagonal(best, 0.0)
    return best


def known_twins(library) -> list[set[int]]:
    """Per row, the rows known to be the same move: the same segment of the same take
    exported on another skeleton (file stems equal once a skeleton tag is removed)."""
    segs = library.segments
    key = {}
    for r, s in enumerate(segs):
        stem = re.sub(r"\.[^.]*$", "", s.source_path.replace("\\", "/").rsplit("/", 1)[-1])
        key.setdefault((_SKELETON_TAG.sub("", stem), s.index, s.mirrored), []).append(r)
    twins = [set() for _ in segs]
    for rows in key.values():
        for r in rows:
            twins[r] = set(rows) - {r}
    return twins


def acceptable_sets(dist, twins, nearest: int = NEAREST) -> list[np.ndarray]:
    """Per target row: itself, its ``nearest`` nearest by the eye, and its known twins."""
    out = []
    for r in range(len(dist)):
        order = np.argsort(dist[r], kind="stable")
        near = [int(i) for i in order if i != r][:nearest]
        out.append(np.array(sorted({r, *near, *twins[r]}), dtype=np.int64))
    return out


class Eye:
    """The simulated creator's judgement of a library (precomputed once, reused by every run)."""

    def __init__(self, library, nearest: int = NEAREST, joints=EYE_JOINTS):
        self.joints = tuple(joints)
        self.dist = eye_distance(eye_trajectories(library, self.joints))
        self.twins = known_twins(library)
        self.acceptable = acceptable_sets(self.dist, self.twins, nearest)
        self.nearest = nearest


def run_taste(library, *, sessions: int = 200, searches: int = 5, seed: int = 0, rho: float = 0.5,
              measure: str = DEFAULT_MEASURE, focus: str = DEFAULT_FOCUS, page_size: int = 6, eye: Eye | None = None,
              upper_body: bool = True, upper_eye: Eye | None = None, targets_from=None, progress=NULL) -> dict:
    """Run the arms (``ARMS``) on ``sessions`` random (target, bar loudness) pairs,
    and with ``upper_body`` the upper-body creator's arms (``UPPER_BODY_ARMS``,
    ``upper_eye`` by default an :class:`Eye` on ``UPPER_EYE_JOINTS``) on the same pairs.

    Returns ``{"arms": {arm: {"success_at": [s@0..s@K], "median_searches": m | None}},
    "upper_body": {arm: ...} (with ``upper_body``), "settings": {...}}``;
    ``median_searches`` is None when fewer than half the sessions ever succeed.
    ``targets_from`` (``(N,) bool``, optional): only the sessions whose target is
    one of these rows run (the same draws, so two disjoint masks split one run,
    e.g. to tune on half the takes and report the other half).
    """
    ids = np.asarray(library.ids, dtype=np.int64)
    N = len(ids)
    if N < page_size + 1:
        raise ValueError(f"the library needs more than {page_size} segments, it has {N}")
    eye = eye or Eye(library)
    if upper_body:
        upper_eye = upper_eye or Eye(library, joints=UPPER_EYE_JOINTS)
    rng = np.random.default_rng(seed)
    targets = rng.integers(N, size=sessions)
    loudness = rng.random(sessions)
    creators = [("arms", eye, ARMS)] + ([("upper_body", upper_eye, UPPER_BODY_ARMS)] if upper_body else [])
    first_hit = {(who, arm): np.full(sessions, np.inf) for who, _, arms in creators for arm in arms}
    runs = np.ones(sessions, bool) if targets_from is None else np.asarray(targets_from, bool)[targets]
    if not runs.any():
        raise ValueError("no session's target is among targets_from")
    for n in range(sessions):
        t, bar = int(targets[n]), float(loudness[n])
        if not runs[n]:
            continue
        for who, judge, arms in creators:
            ok = set(judge.acceptable[t].tolist())
            for arm in arms:
                pages = _pages(arm, library, ids, bar, t, judge, searches, rho, measure, focus, page_size,
                               np.random.default_rng([seed, n]))
                for k, rows in enumerate(pages):
                    if ok.intersection(rows):
                        first_hit[who, arm][n] = k
                        break
        progress.update((n + 1) / sessions, f"session {n + 1}/{sessions}")
    out = {"experiment": "taste"}
    for who, _, arms in creators:
        out[who] = {arm: _summary(first_hit[who, arm][runs], searches) for arm in arms}
    return {
        **out,
        "settings": {"sessions": int(runs.sum()), "searches": searches, "seed": seed, "rho": rho, "measure": measure,
                     "focus": focus, "page_size": page_size, "library_segments": int(N),
                     "eye": f"{len(EYE_JOINTS)} joints relative to the hips, {EYE_SAMPLES} samples per bar, "
                            f"shifts up to {EYE_MAX_SHIFT} samples",
                     "success": f"the target, its {eye.nearest} nearest by the eye, or a known twin on a page",
                     "loudness": "uniform, independent of the target",
                     **({"upper_body_eye": f"{', '.join(UPPER_EYE_JOINTS)} relative to the hips; marks: whole "
                                           "body (marks) or the arms and upper body (upper_marks)"}
                        if upper_body else {})},
    }


def _summary(hits, searches: int) -> dict:
    med = float(np.median(hits))
    return {"success_at": [round(float(np.mean(hits <= k)), 4) for k in range(searches + 1)],
            "median_searches": None if not np.isfinite(med) else med}


def _pages(arm, library, ids, bar, target, eye, searches, rho, measure, focus, page_size, rng):
    """The rows of pages 0..searches one arm sees, as a generator (it stops at success)."""
    if arm == "random":
        order = rng.permutation(len(ids))
        for k in range(searches + 1):
            yield order[k * page_size:(k + 1) * page_size].tolist()
        return
    s = SearchSession(library, bar, rho=rho, page_size=page_size, measure=measure, focus=focus)
    page = s.first_page()
    for k in range(searches + 1):
        rows = s.rows_of(page).tolist()
        yield rows
        if k == searches or not rows:
            return
        if arm in ("marks", "upper_marks"):
            best = int(ids[rows[int(np.argmin(eye.dist[target, rows]))]])
            page = s.search(good=[best], parts={best: "upper"} if arm == "upper_marks" else None)
        elif arm == "more_like":  # ≈ on the nearest candidate instead of a Good mark
            best = rows[int(np.argmin(eye.dist[target, rows]))]
            page = s.more_like(int(ids[best]))
        else:
            page = s.search()
