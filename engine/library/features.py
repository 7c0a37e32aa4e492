"""Per-segment features of canonical motions (SPEC §3).

Everything here works on motions already retargeted onto
``engine.motion.skeleton.CANONICAL`` (Y-up, metres, height 1.70 m), so every take
compares with every other.

- **Links** are the bones between the key joints of SPEC §2 (``LINKS``); their
  unit directions, in the dancer's own *body frame* (root translation and the
  hips' heading about +Y removed), are the pose description used for the
  eigen signature (``Sim``) and for the connectivity of SPEC §5.2.
- **Motion intensity** (paper eq. 2): ``W(f) = Σ_i α_i |ẋ_i(f)|``, speeds in
  body heights per second, mean over the segment's frames.
- **Eigen data**: ``engine.library.signatures.eigen_signature`` of the segment's
  per-frame pose vectors (concatenated body-frame link directions).
- **Join data**: link directions at the first and last frame and their
  velocities (per second) for ``S_pose``/``S_move``.

``SegmentFeatures`` is the batched form the library hands to search and
compose: one row per segment, aligned with ``Library.ids``.
"""
from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np

from engine.motion import quat
from engine.library.signatures import DEFAULT_K, TRAJ_DIM, eigen_signature, mirror_trajectory, trajectory_signature
from engine.motion.skeleton import CANONICAL, CANONICAL_HEIGHT, J, Motion

# Links between key joints (from, to), canonical names. The shoulder girdle and
# pelvis links (Chest->Arm, Hips->UpLeg) carry the torso's roll and twist.
LINKS: list[tuple[str, str]] = [
    ("Hips", "Spine"),
    ("Spine", "Chest"),
    ("Chest", "Neck"),
    ("Neck", "Head"),
    ("Chest", "LeftArm"),
    ("LeftArm", "LeftForeArm"),
    ("LeftForeArm", "LeftHand"),
    ("Chest", "RightArm"),
    ("RightArm", "RightForeArm"),
    ("RightForeArm", "RightHand"),
    ("Hips", "LeftUpLeg"),
    ("LeftUpLeg", "LeftLeg"),
    ("LeftLeg", "LeftFoot"),
    ("Hips", "RightUpLeg"),
    ("RightUpLeg", "RightLeg"),
    ("RightLeg", "RightFoot"),
]
_LINK_FROM = np.array([J[a] for a, _ in LINKS])
_LINK_TO = np.array([J[b] for _, b in LINKS])

# β: limbs, which carry most of a dance's shape, weigh twice the short torso
# and girdle links; upper and lower limb segments alike. Normalised to sum 1.
_LIMB_LINK_ENDS = {"LeftForeArm", "LeftHand", "RightForeArm", "RightHand", "LeftLeg", "LeftFoot", "RightLeg", "RightFoot"}
_RAW_BETA = np.array([2.0 if b in _LIMB_LINK_ENDS else 1.0 for _, b in LINKS])
LINK_WEIGHTS = _RAW_BETA / _RAW_BETA.sum()

# α per canonical joint (SPEC §3): 1 wrists and ankles; 0.5 elbows, knees,
# head; 0.25 the other key joints; 0 for joints that are not key joints.
JOINT_WEIGHTS = np.zeros(CANONICAL.n_joints)
for _name in ("LeftHand", "RightHand", "LeftFoot", "RightFoot"):
    JOINT_WEIGHTS[J[_name]] = 1.0
for _name in ("LeftForeArm", "RightForeArm", "LeftLeg", "RightLeg", "Head"):
    JOINT_WEIGHTS[J[_name]] = 0.5
for _name in ("Hips", "Spine", "Chest", "Neck", "LeftArm", "RightArm", "LeftUpLeg", "RightUpLeg"):
    JOINT_WEIGHTS[J[_name]] = 0.25

N_LINKS = len(LINKS)
POSE_DIM = 3 * N_LINKS

# The body parts a Good or Not like this mark can be on (issue 25): the whole
# body, the arms and upper body (spine, neck, head, shoulder girdle and arms:
# everything above the hips), or the legs and hips (the pelvis links that carry
# the hips' roll and twist, and the legs). The two parts split the links.
WHOLE_BODY = "whole"
BODY_PARTS = (WHOLE_BODY, "upper", "lower")
_LEG_LINK_ENDS = {"LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot"}
PART_LINKS: dict[str, np.ndarray] = {
    WHOLE_BODY: np.arange(len(LINKS)),
    "upper": np.array([i for i, (_, b) in enumerate(LINKS) if b not in _LEG_LINK_ENDS]),
    "lower": np.array([i for i, (_, b) in enumerate(LINKS) if b in _LEG_LINK_ENDS]),
}


def _part_positions(part: str) -> np.ndarray:
    """``(3·J_P, POSE_DIM)``: from one pose block of a "moves" signature (link
    directions × ``sqrt(β_l)``) to the positions relative to the hips of the
    joints ``part``'s links end at, on the canonical figure (each joint the sum
    of its chain's link directions × bone lengths; every chain from the hips
    stays inside its part). Scaled so its largest singular value is 1."""
    rest = CANONICAL.rest_positions()
    ends = {b: (i, a) for i, (a, b) in enumerate(LINKS)}
    rows = []
    for link in PART_LINKS[part]:
        row, joint = np.zeros(N_LINKS), LINKS[link][1]
        while joint in ends:
            i, joint = ends[joint]
            row[i] = np.linalg.norm(rest[J[LINKS[i][1]]] - rest[J[LINKS[i][0]]]) / np.sqrt(LINK_WEIGHTS[i])
        rows.append(row)
    m = np.kron(np.array(rows), np.eye(3))
    return m / np.linalg.norm(m, 2)


# A mark on a part compares what a viewer sees of that part: where its joints
# are (head, shoulders, elbows, hands; knees, feet) relative to the hips, not
# its links' directions one by one, so the chest's lean moves every joint above
# it (``engine.search.similarity``; docs/decisions/020-part-marks-compare-positions.md).
PART_POSITIONS: dict[str, np.ndarray] = {p: _part_positions(p) for p in BODY_PARTS if p != WHOLE_BODY}

# Names of the per-segment arrays, in the order they are stored, and the
# per-segment shape of each (K = DEFAULT_K eigen directions, L links).
FEATURE_SHAPES: dict[str, tuple[int, ...]] = {
    "eig_vecs": (DEFAULT_K, POSE_DIM),
    "eig_vals": (DEFAULT_K,),
    "traj": (TRAJ_DIM,),
    "first_dir": (N_LINKS, 3),
    "last_dir": (N_LINKS, 3),
    "first_vel": (N_LINKS, 3),
    "last_vel": (N_LINKS, 3),
    "intensity": (),
}


def _check_canonical(motion: Motion) -> None:
    if motion.skeleton is not CANONICAL and motion.skeleton.names != CANONICAL.names:
        raise ValueError("features are defined on the canonical skeleton only (retarget first)")


def heading(motion: Motion) -> np.ndarray:
    """Yaw of the hips about +Y per frame, radians ``(F,)`` (0 = facing +Z)."""
    return quat.yaw_about_y(motion.local_rot[:, 0])


def body_frame_link_dirs(motion: Motion, positions: np.ndarray | None = None) -> np.ndarray:
    """Unit link directions ``(F, L, 3)`` in the body frame.

    Directions do not depend on the root translation; the hips' heading is
    removed by turning every frame by ``-yaw``. ``positions`` (F, J, 3) may be
    passed when already computed. Zero-length links give zero vectors.
    """
    _check_canonical(motion)
    pos = motion.world_positions() if positions is None else positions
    vec = pos[:, _LINK_TO] - pos[:, _LINK_FROM]  # (F, L, 3)
    unyaw = quat.from_yaw(-heading(motion))  # (F, 4)
    vec = quat.apply(unyaw[:, None, :], vec)
    n = np.linalg.norm(vec, axis=-1, keepdims=True)
    return vec / np.where(n > 1e-12, n, 1.0)


def joint_speeds(motion: Motion, positions: np.ndarray | None = None) -> np.ndarray:
    """Speed of every canonical joint, body heights per second ``(F, J)``.

    Central differences inside, one-sided at the ends (``np.gradient``).
    """
    pos = motion.world_positions() if positions is None else positions
    if pos.shape[0] < 2:
        return np.zeros(pos.shape[:2])
    vel = np.gradient(pos, axis=0) * motion.fps / CANONICAL_HEIGHT
    return np.linalg.norm(vel, axis=-1)


def intensity_curve(motion: Motion, positions: np.ndarray | None = None) -> np.ndarray:
    """Paper eq. 2 per frame: ``W(f) = Σ_i α_i |ẋ_i(f)|`` in body heights/s, ``(F,)``."""
    return joint_speeds(motion, positions) @ JOINT_WEIGHTS


def _small_matrix_blas():
    """Run many tiny (48×48) decompositions on one BLAS thread.

    Multi-threaded OpenBLAS spends far longer waking its threads than working
    on such matrices (measured 8.7 ms vs 0.65 ms per ``eigh`` on a busy
    2-core machine), so import would be an order of magnitude slower.
    ``threadpoolctl`` is used when installed; without it nothing changes.
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - optional speed-up
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


# The left-right mirror as an operation on link arrays: mirrored link l is
# original link MIRROR_LINK[l] with x negated (see engine.motion.skeleton.mirror).
def _swap_side(name: str) -> str:
    return name.replace("Left", "\0").replace("Right", "Left").replace("\0", "Right")


MIRROR_LINK = np.array([LINKS.index((_swap_side(a), _swap_side(b))) for a, b in LINKS])
_FLIP_X = np.array([-1.0, 1.0, 1.0])


def mirror_features(f: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Features of the mirrored segments, from the originals' (``take_features`` output).

    Mirroring maps each frame's pose vector by one fixed orthogonal matrix
    ``P`` (swap left/right links, negate x), so the covariance becomes
    ``Pᵀ C P``: same eigenvalues, eigenvectors mapped by ``P``. Intensity is
    unchanged (speeds are, and α is symmetric). Equal to computing
    ``take_features(mirror(motion), spans)`` (tests check it) without a
    second forward kinematics and eigen decomposition.
    """
    out = {}
    for name in ("first_dir", "last_dir", "first_vel", "last_vel"):
        out[name] = (f[name][:, MIRROR_LINK] * _FLIP_X).astype(np.float32)
    n, K, _ = f["eig_vecs"].shape
    vecs = f["eig_vecs"].reshape(n, K, N_LINKS, 3)[:, :, MIRROR_LINK] * _FLIP_X
    vecs = vecs.reshape(n, K, POSE_DIM)
    # Same sign rule as signatures.eigen_signature: largest-magnitude component positive.
    pivot = np.argmax(np.abs(vecs), axis=2)
    sign = np.sign(np.take_along_axis(vecs, pivot[..., None], axis=2))
    out["eig_vecs"] = (vecs * np.where(sign == 0, 1.0, sign)).astype(np.float32)
    out["eig_vals"] = f["eig_vals"].copy()
    out["traj"] = mirror_trajectory(f["traj"], MIRROR_LINK)
    out["intensity"] = f["intensity"].copy()
    return out


def take_features(motion: Motion, spans, positions: np.ndarray | None = None, beats=None) -> dict[str, np.ndarray]:
    """Features of several segments of one take.

    ``spans``: sequence of ``(start_frame, end_frame)`` with ``end`` exclusive.
    ``beats``: per span its 5 beat positions in take frames (``[0] == start``,
    ``[4] == end``; ``engine.library.cutting.cut_segments`` gives them), which the
    "moves" signature samples through; None = beats evenly spaced.
    Returns a dict with the arrays of ``FEATURE_SHAPES``, each with a leading
    ``(n,)`` axis; float32 except ``intensity`` (float64, body heights/s).
    Speeds use the whole take (central differences across segment borders);
    link-direction velocities use the segment's own frames (one-sided at its
    first and last frame), since a join sees only the segment. ``positions``
    (F, J, 3) may be passed when already computed.
    """
    _check_canonical(motion)
    spans = [(int(a), int(b)) for a, b in spans]
    n = len(spans)
    out = {name: np.zeros((n,) + shape, dtype=np.float32) for name, shape in FEATURE_SHAPES.items()}
    out["intensity"] = np.zeros(n, dtype=np.float64)
    if n == 0:
        return out
    pos = motion.world_positions() if positions is None else positions
    dirs = body_frame_link_dirs(motion, pos)
    w = intensity_curve(motion, pos)
    fps = motion.fps
    for a, b in spans:
        if not (0 <= a < b <= motion.n_frames) or b - a < 2:
            raise ValueError(f"segment span {a}:{b} does not fit a take of {motion.n_frames} frames")
    with _small_matrix_blas():
        for i, (a, b) in enumerate(spans):
            out["eig_vecs"][i], out["eig_vals"][i] = eigen_signature(dirs[a:b].reshape(b - a, POSE_DIM), k=DEFAULT_K)
    for i, (a, b) in enumerate(spans):
        bf = np.linspace(a, b, 5) if beats is None else np.asarray(beats[i], dtype=np.float64)
        out["traj"][i] = trajectory_signature(dirs[a:b], bf - a, LINK_WEIGHTS)
    for i, (a, b) in enumerate(spans):
        seg = dirs[a:b]
        out["first_dir"][i] = seg[0]
        out["last_dir"][i] = seg[-1]
        out["first_vel"][i] = (seg[1] - seg[0]) * fps
        out["last_vel"][i] = (seg[-1] - seg[-2]) * fps
        out["intensity"][i] = w[a:b].mean()
    return out


def segment_features(motion: Motion, start: int, stop: int, beats=None) -> dict[str, np.ndarray]:
    """Features of one segment ``[start, stop)`` of a canonical motion (no leading axis)."""
    batch = take_features(motion, [(start, stop)], beats=None if beats is None else [beats])
    return {name: arr[0] for name, arr in batch.items()}


def rank_normalise(values: np.ndarray) -> np.ndarray:
    """Rank normalisation to [0, 1] over the distinct values (dense ranks).

    This is how motion intensity is normalised over the library (SPEC §3
    allows rank or robust min–max): it is insensitive to a few very fast
    takes. Equal values share a rank (a segment and its mirrored twin have
    the same intensity), so the lowest maps to 0 and the highest to 1 even
    with ties. When all values are equal they map to 0.5.
    """
    values = np.asarray(values, dtype=np.float64)
    if len(values) == 0:
        return np.zeros(0)
    uniq, inverse = np.unique(values, return_inverse=True)
    if len(uniq) == 1:
        return np.full(len(values), 0.5)
    return inverse.reshape(-1) / (len(uniq) - 1.0)


@dataclass
class SegmentFeatures:
    """Features of every library segment, rows aligned with ``Library.ids``.

    ``intensity (N,)`` body heights/s; ``intensity_norm (N,)`` rank-normalised
    over the library; ``eig_vecs (N, K, D) float32``; ``eig_vals (N, K)
    float32`` (sum 1); ``traj (N, TRAJ_DIM) float32`` (the "moves" signature,
    ``engine.search.similarity``); ``first_dir, last_dir, first_vel, last_vel (N, L, 3)
    float32`` (body frame, velocities per second); ``take (N,)`` take id,
    ``index (N,)`` position in its take, ``mirrored (N,) bool``, ``mirror_row
    (N,)`` row of the mirrored twin or -1, ``next_row (N,)`` row of the
    natural successor (next segment of the same take, same mirroring) or -1.
    """

    intensity: np.ndarray
    intensity_norm: np.ndarray
    eig_vecs: np.ndarray
    eig_vals: np.ndarray
    traj: np.ndarray
    first_dir: np.ndarray
    last_dir: np.ndarray
    first_vel: np.ndarray
    last_vel: np.ndarray
    take: np.ndarray
    index: np.ndarray
    mirrored: np.ndarray
    mirror_row: np.ndarray
    next_row: np.ndarray

    def __len__(self) -> int:
        return len(self.intensity)

    @classmethod
    def empty(cls) -> "SegmentFeatures":
        z = {name: np.zeros((0,) + shape, dtype=np.float32) for name, shape in FEATURE_SHAPES.items()}
        z["intensity"] = np.zeros(0)
        return cls(
            intensity_norm=np.zeros(0),
            take=np.zeros(0, dtype=np.int64),
            index=np.zeros(0, dtype=np.int64),
            mirrored=np.zeros(0, dtype=bool),
            mirror_row=np.zeros(0, dtype=np.int64),
            next_row=np.zeros(0, dtype=np.int64),
            **z,
        )
