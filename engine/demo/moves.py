"""The demo's dance moves, built procedurally on the canonical humanoid.

Each move is a small table of key poses, one per beat (or per half beat),
eased with a cosine between keys so the body slows to a stop on every key:
the speed minima — the "kinematic beats" — fall on the music's beats, as in
real dance. A take repeats its pattern for ``BARS_PER_TAKE`` bars with small
per-bar variations (amplitude, and for some moves the mirror image every
other bar), so every bar has a natural successor.

Legs are placed by two-bone inverse kinematics from foot targets, so a
planted foot stays where it is; the root height is then corrected so the
lower foot rests on the floor (y = 0) except while jumping.

Parameters of a key pose (degrees and metres; all optional):

- ``x``, ``z``: extra root offset (the root follows the mean of the feet by default)
- ``down``: hips lowered; ``up``: airborne height (jumps)
- ``yaw``: heading; ``hip_roll``, ``hip_pitch``: pelvis tilt
- ``pitch`` (bend forward), ``side`` (bend to the left), ``twist`` (chest to the left)
- ``nod``, ``tilt``, ``head_turn``
- ``lsh``, ``rsh``: shoulder shrugs
- ``la_e``, ``la_a``, ``la_elb`` (and ``ra_*``): upper-arm elevation from
  hanging down (0) through horizontal (90) to overhead (180), its azimuth
  (0 sideways, 90 forward), and elbow flexion
- ``lf_x``, ``lf_y``, ``lf_z``, ``lf_pitch`` (and ``rf_*``): foot offset from
  its standing place (world frame, or the body frame for ``body_feet`` moves)
  and toe pointing
"""
from __future__ import annotations

import zlib
from dataclasses import dataclass, field

import numpy as np

from engine.motion import quat
from engine.motion.skeleton import CANONICAL, J, Motion

FPS = 30.0
BPM = 120.0
FRAMES_PER_BEAT = int(round(FPS * 60.0 / BPM))  # 15
BARS_PER_TAKE = 4
# A take starts one beat before its first downbeat, already moving: a take
# that starts on a still pose would have that pose read as "not dancing yet".
LEAD_FRAMES = FRAMES_PER_BEAT
FIRST_BEAT = LEAD_FRAMES / FPS  # seconds from the take's first frame to its first downbeat
N_FRAMES = LEAD_FRAMES + BARS_PER_TAKE * 4 * FRAMES_PER_BEAT + 1  # the last frame is the next downbeat

STANCE_X = 0.11  # ankle's sideways distance from the midline, metres
ANKLE_HEIGHT = 0.07  # ankle above the floor with the foot flat (canonical rest)
TOE_HEIGHT = 0.02
STAND_HIP = 0.91  # knees slightly soft
THIGH = 0.42
SHIN = 0.41

DEFAULTS = {
    "la_e": 12.0, "ra_e": 12.0, "la_a": 15.0, "ra_a": 15.0, "la_elb": 15.0, "ra_elb": 15.0,
}
PARAMS = (
    "x", "z", "down", "up", "yaw", "hip_roll", "hip_pitch", "pitch", "side", "twist",
    "nod", "tilt", "head_turn", "lsh", "rsh",
    "la_e", "la_a", "la_elb", "ra_e", "ra_a", "ra_elb",
    "lf_x", "lf_y", "lf_z", "lf_pitch", "rf_x", "rf_y", "rf_z", "rf_pitch",
)
# Parameters that change sign in the mirror image (after swapping left and right).
_NEGATE_IN_MIRROR = {"x", "yaw", "hip_roll", "side", "twist", "tilt", "head_turn", "lf_x", "rf_x"}


@dataclass(frozen=True)
class MoveDef:
    name: str
    keys: dict  # param -> key values of one pattern (beats * per_beat long)
    per_beat: int = 1
    body_feet: bool = False  # feet follow the heading (turns)
    alternate: bool = False  # every other bar is the mirror image
    cumulative: dict = field(default_factory=dict)  # param -> increase per pattern (turns)
    vary: float = 0.12  # per-bar amplitude variation


def _mirror_name(p: str) -> str:
    if p[:3] in ("la_", "lf_"):
        return "r" + p[1:]
    if p[:3] in ("ra_", "rf_"):
        return "l" + p[1:]
    return {"lsh": "rsh", "rsh": "lsh"}.get(p, p)


def _rep(pattern, n):
    return list(pattern) * n


MOVES: list[MoveDef] = [
    MoveDef("sway", {"x": [0.04, -0.04] * 2, "hip_roll": [-3, 3] * 2, "tilt": [3, -3] * 2,
                     "la_e": [10, 18] * 2, "ra_e": [18, 10] * 2}, vary=0.2),
    MoveDef("head_nod", {"nod": [14, -4] * 2, "down": [0.04, 0.0] * 2, "la_elb": [30, 20] * 2,
                         "ra_elb": [30, 20] * 2}),
    MoveDef("rock", {"z": [0.05, -0.05] * 2, "pitch": [6, -4] * 2, "la_a": [90] * 4, "ra_a": [90] * 4,
                     "la_e": [20, -10] * 2, "ra_e": [20, -10] * 2}),
    MoveDef("shrug", {"lsh": [22, 0] * 2, "rsh": [22, 0] * 2, "tilt": [4, 0, -4, 0], "la_a": [90] * 4,
                      "ra_a": [90] * 4, "la_elb": [90] * 4, "ra_elb": [90] * 4, "la_e": [10] * 4,
                      "ra_e": [10] * 4}),
    MoveDef("hip_sway", {"x": [0.07, -0.07] * 2, "hip_roll": [7, -7] * 2, "side": [-5, 5] * 2,
                         "la_elb": [95] * 4, "ra_elb": [95] * 4, "la_e": [25] * 4, "ra_e": [25] * 4}),
    MoveDef("step_touch", {"rf_x": [-0.25, -0.25, -0.25, -0.08], "lf_x": [0.0, -0.17, 0.0, 0.0],
                           "down": [0.03, 0.06] * 2, "la_e": [25, 45] * 2, "ra_e": [25, 45] * 2,
                           "la_a": [60] * 4, "ra_a": [60] * 4, "la_elb": [40, 70] * 2,
                           "ra_elb": [40, 70] * 2}, alternate=True),
    MoveDef("side_step", {"rf_x": [-0.3, -0.3, -0.3, 0.0], "lf_x": [0.0, -0.3, 0.0, 0.0],
                          "la_e": [65, 20, 65, 20], "ra_e": [65, 20, 65, 20],
                          "la_elb": [20, 70] * 2, "ra_elb": [20, 70] * 2, "down": [0.06, 0.02] * 2}),
    MoveDef("march", {"lf_y": [0.2, 0, 0, 0], "rf_y": [0, 0, 0.2, 0], "la_a": [90] * 4, "ra_a": [90] * 4,
                      "ra_e": [35, 0, -25, 0], "la_e": [-25, 0, 35, 0], "la_elb": [60] * 4,
                      "ra_elb": [60] * 4, "down": [0.0, 0.02] * 2}),
    MoveDef("arm_wave", {"side": [10, -10] * 2, "la_a": [0] * 4, "ra_a": [0] * 4,
                         "la_e": [160, 130] * 2, "ra_e": [130, 160] * 2, "la_elb": [20, 35] * 2,
                         "ra_elb": [35, 20] * 2, "x": [0.03, -0.03] * 2}),
    MoveDef("clap", {"la_e": [80, 70] * 4, "ra_e": [80, 70] * 4, "la_a": [108, 40] * 4,
                     "ra_a": [108, 40] * 4, "la_elb": [20, 50] * 4, "ra_elb": [20, 50] * 4,
                     "down": [0.04, 0.0] * 4, "nod": [6, 0] * 4}, per_beat=2),
    MoveDef("turn", {"yaw": [0, 45, 90, 135], "la_e": [70, 80] * 2, "ra_e": [70, 80] * 2,
                     "lf_y": [0.06, 0, 0, 0], "rf_y": [0, 0, 0.06, 0]},
            body_feet=True, cumulative={"yaw": 180.0}, alternate=False),
    MoveDef("spin", {"yaw": [0, 0, 180, 360], "la_e": [35, 25, 20, 35], "ra_e": [35, 25, 20, 35],
                     "la_elb": [90] * 4, "ra_elb": [90] * 4, "la_a": [90] * 4, "ra_a": [90] * 4,
                     "down": [0.08, 0.0, 0.02, 0.08]},
            body_feet=True, cumulative={"yaw": 360.0}),
    MoveDef("kick", {"rf_z": [0, 0.45, 0, 0], "rf_y": [0, 0.35, 0, 0], "rf_pitch": [0, 40, 0, 0],
                     "lf_z": [0, 0, 0, 0.45], "lf_y": [0, 0, 0, 0.35], "lf_pitch": [0, 0, 0, 40],
                     "x": [0, 0.04, 0, -0.04], "z": [0, -0.2, 0, -0.2], "la_e": [40, 80, 40, 40],
                     "ra_e": [40, 40, 40, 80], "la_a": [0] * 4, "ra_a": [0] * 4, "pitch": [0, -8, 0, -8]}),
    MoveDef("jump", {"down": [0.16, 0.0] * 4, "up": [0.0, 0.18] * 4, "la_e": [20, 150] * 4,
                     "ra_e": [20, 150] * 4, "la_a": [60, 20] * 4, "ra_a": [60, 20] * 4,
                     "pitch": [15, -5] * 4}, per_beat=2),
    MoveDef("body_roll", {"pitch": [18, 0, -10, 5], "hip_pitch": [-6, 5, 9, 0],
                          "down": [0.03, 0.08, 0.05, 0.0], "z": [0.0, 0.03, 0.05, 0.02],
                          "nod": [12, -5, -10, 0], "la_e": [20, 30, 15, 20], "ra_e": [20, 30, 15, 20]}),
    MoveDef("pose_hits", {"la_e": [170, 90, 30, 135], "la_a": [0, 0, 90, 45], "ra_e": [30, 90, 170, 45],
                          "ra_a": [90, 0, 0, 0], "la_elb": [0, 0, 90, 30], "ra_elb": [90, 0, 0, 30],
                          "head_turn": [20, -20, 0, 30], "down": [0.05, 0.0, 0.08, 0.0],
                          "side": [5, 0, -5, 0]}, alternate=True),
    MoveDef("punch", {"ra_e": [90, 25] * 2, "ra_a": [85, 80] * 2, "ra_elb": [0, 125] * 2,
                      "la_e": [25, 90] * 2, "la_a": [80, 85] * 2, "la_elb": [125, 0] * 2,
                      "twist": [-20, 20] * 2, "down": [0.06] * 4}),
    MoveDef("grapevine", {"lf_x": [0, -0.3, -0.3, -0.5, -0.2, -0.2, 0.0, 0.0],
                          "lf_z": [0, -0.15, -0.15, 0, 0, 0, 0, 0],
                          "rf_x": [-0.3, -0.3, -0.6, -0.6, -0.6, -0.3, -0.3, -0.1],
                          "rf_z": [0, 0, 0, 0, 0, -0.15, -0.15, 0],
                          "la_e": [40, 60] * 4, "ra_e": [40, 60] * 4, "la_elb": [60, 30] * 4,
                          "ra_elb": [60, 30] * 4}),
    MoveDef("squat_bounce", {"down": [0.15, 0.02] * 2, "la_a": [90] * 4, "ra_a": [90] * 4,
                             "la_e": [70, 30] * 2, "ra_e": [70, 30] * 2, "pitch": [12, 2] * 2}),
    MoveDef("disco_point", {"ra_e": [150, 20] * 2, "ra_a": [30, 100] * 2, "ra_elb": [0, 30] * 2,
                            "la_e": [30] * 4, "la_elb": [100] * 4, "x": [-0.05, 0.05] * 2,
                            "head_turn": [-20, 10] * 2, "hip_roll": [-5, 5] * 2}, alternate=True),
    MoveDef("arm_roll", {"la_e": [50, 70] * 4, "ra_e": [70, 50] * 4, "la_a": [90] * 8, "ra_a": [90] * 8,
                         "la_elb": [110, 70] * 4, "ra_elb": [70, 110] * 4, "down": [0.03, 0.0] * 4,
                         "x": [0.03, 0.03, -0.03, -0.03] * 2}, per_beat=2),
    MoveDef("knee_clap", {"lf_y": [0.28, 0, 0, 0], "rf_y": [0, 0, 0.28, 0], "la_e": [50, 25] * 2,
                          "ra_e": [50, 25] * 2, "la_a": [100, 40] * 2, "ra_a": [100, 40] * 2,
                          "pitch": [12, 0] * 2, "x": [-0.05, 0, 0.05, 0]}),
    MoveDef("lunge", {"rf_z": [0.4, 0, 0, 0], "lf_z": [0, 0, 0.4, 0], "down": [0.15, 0, 0.15, 0],
                      "la_a": [90] * 4, "ra_a": [90] * 4, "la_e": [20, 20, 90, 20], "ra_e": [90, 20, 20, 20],
                      "la_elb": [100, 30, 0, 30], "ra_elb": [0, 30, 100, 30]}),
    MoveDef("twist", {"twist": [30, -30] * 2, "yaw": [-12, 12] * 2, "la_elb": [90] * 4, "ra_elb": [90] * 4,
                      "la_e": [50] * 4, "ra_e": [50] * 4, "la_a": [40, 80] * 2, "ra_a": [80, 40] * 2,
                      "down": [0.05] * 4}),
    MoveDef("jumping_jack", {"lf_x": [0.2, 0.1, 0.0, 0.1] * 2, "rf_x": [-0.2, -0.1, 0.0, -0.1] * 2,
                             "up": [0, 0.1] * 4, "down": [0.06, 0] * 4, "la_e": [160, 90, 15, 90] * 2,
                             "ra_e": [160, 90, 15, 90] * 2, "la_a": [0] * 8, "ra_a": [0] * 8},
            per_beat=2),
    MoveDef("robot", {"la_e": [90, 90, 10, 10], "la_elb": [90, 0, 90, 0], "la_a": [0, 90, 90, 0],
                      "ra_e": [10, 10, 90, 90], "ra_elb": [90, 0, 90, 0], "ra_a": [90, 0, 0, 90],
                      "head_turn": [30, 0, -30, 0], "twist": [10, 0, -10, 0]}),
    MoveDef("charleston", {"rf_z": [0.25, 0.25, 0.25, -0.25], "rf_y": [0, 0, 0, 0.15],
                           "lf_z": [0, 0.45, 0, 0], "lf_y": [0, 0.22, 0, 0], "lf_pitch": [0, 30, 0, 0],
                           "la_a": [90] * 4, "ra_a": [90] * 4, "la_e": [40, -30, 40, -30],
                           "ra_e": [-30, 40, -30, 40], "la_elb": [30] * 4, "ra_elb": [30] * 4}),
    MoveDef("raise_roof", {"la_e": [170, 130] * 4, "ra_e": [170, 130] * 4, "la_a": [20] * 8,
                           "ra_a": [20] * 8, "la_elb": [10, 80] * 4, "ra_elb": [10, 80] * 4,
                           "down": [0.05, 0.0] * 4, "nod": [10, -5] * 4}, per_beat=2),
]


# ---------------------------------------------------------------------------
def _ease(values: np.ndarray, key_frames: np.ndarray, n_frames: int) -> np.ndarray:
    """Cosine easing through ``values`` at ``key_frames``: zero velocity at every key.

    Keys before frame 0 are allowed (the take then starts between two keys).
    """
    f = np.arange(n_frames, dtype=np.float64)
    k = np.clip(np.searchsorted(key_frames, f, side="right") - 1, 0, len(key_frames) - 2)
    u = (f - key_frames[k]) / (key_frames[k + 1] - key_frames[k])
    s = 0.5 - 0.5 * np.cos(np.pi * u)
    return values[k] + (values[k + 1] - values[k]) * s


def _key_tracks(move: MoveDef, rng: np.random.Generator) -> tuple[dict, np.ndarray]:
    """Per-parameter key values over the whole take, and the key frames."""
    pattern_len = len(next(iter(move.keys.values())))
    for p, v in move.keys.items():
        if p not in PARAMS:
            raise ValueError(f"move {move.name}: unknown parameter {p!r}")
        if len(v) != pattern_len:
            raise ValueError(f"move {move.name}: parameter {p!r} has {len(v)} keys, expected {pattern_len}")
    keys_per_bar = 4 * move.per_beat
    # Keys of one lead-in bar (bar -1, of which only the last beat is kept) and the take's bars.
    n_keys = (BARS_PER_TAKE + 1) * keys_per_bar + 1
    key_frames = np.arange(n_keys) * (FRAMES_PER_BEAT / move.per_beat) - (4 * FRAMES_PER_BEAT - LEAD_FRAMES)
    scales = 1.0 + move.vary * rng.uniform(-1.0, 1.0, size=BARS_PER_TAKE + 2)
    tracks = {p: np.full(n_keys, DEFAULTS.get(p, 0.0)) for p in PARAMS}
    for i in range(n_keys):
        bar = i // keys_per_bar  # 0 is the lead-in bar
        mirrored = move.alternate and bar % 2 == 0
        rep = i // pattern_len
        for p, v in move.keys.items():
            base = DEFAULTS.get(p, 0.0)
            value = base + (v[i % pattern_len] - base) * scales[bar]
            value += move.cumulative.get(p, 0.0) * rep
            target = _mirror_name(p) if mirrored else p
            if mirrored and p in _NEGATE_IN_MIRROR:
                value = -value
            tracks[target][i] = value
    return tracks, key_frames


def _rx(deg):
    return _axis_angle((1.0, 0.0, 0.0), deg)


def _ry(deg):
    return _axis_angle((0.0, 1.0, 0.0), deg)


def _rz(deg):
    return _axis_angle((0.0, 0.0, 1.0), deg)


def _axis_angle(axis, deg) -> np.ndarray:
    half = np.radians(np.asarray(deg, dtype=np.float64)) * 0.5
    s = np.sin(half)[..., None]
    return np.concatenate([s * np.asarray(axis, dtype=np.float64), np.cos(half)[..., None]], axis=-1)


def _frame_quat(y_axis: np.ndarray, forward: np.ndarray) -> np.ndarray:
    """Rotation whose +Y column is ``-y_axis`` direction of the bone... see callers.

    ``y_axis`` (F, 3): where the bone's local +Y should point; ``forward`` (F, 3):
    a direction its local +Z should lean towards (made perpendicular).
    """
    y = y_axis / np.linalg.norm(y_axis, axis=-1, keepdims=True)
    z = forward - np.sum(forward * y, axis=-1, keepdims=True) * y
    z /= np.linalg.norm(z, axis=-1, keepdims=True)
    x = np.cross(y, z)
    return quat.from_matrix(np.stack([x, y, z], axis=-1))


def _arm_dir(side: float, elev, azim) -> np.ndarray:
    e, a = np.radians(elev), np.radians(azim)
    d = np.stack([side * np.sin(e) * np.cos(a), -np.cos(e), np.sin(e) * np.sin(a)], axis=-1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def build_motion(move: MoveDef, seed: int | None = None) -> Motion:
    """The take of ``move``: ``N_FRAMES`` frames at ``FPS`` on the canonical skeleton."""
    if seed is None:
        seed = zlib.crc32(move.name.encode("utf-8"))
    rng = np.random.default_rng(seed)
    tracks, key_frames = _key_tracks(move, rng)
    F = N_FRAMES
    p = {k: _ease(v, key_frames, F) for k, v in tracks.items()}
    peak = float(np.max(tracks["up"]))
    if peak > 0:
        # Feet stay down through the first third of the rise (the push-off), so
        # a jump is partly on the floor, and lands on the beat.
        p["up"] = np.clip((p["up"] - 0.35 * peak) / 0.65, 0.0, None)

    # Foot targets (ankle positions), with a lift whenever a foot travels.
    feet = {}
    yaw_rad = np.radians(p["yaw"])
    cy, sy = np.cos(yaw_rad), np.sin(yaw_rad)
    for s, side in (("lf", 1.0), ("rf", -1.0)):
        ox = side * STANCE_X + p[f"{s}_x"]
        oz = p[f"{s}_z"]
        if move.body_feet:
            ox, oz = cy * ox + sy * oz, -sy * ox + cy * oz
        kx = np.interp(key_frames, np.arange(F), ox)
        kz = np.interp(key_frames, np.arange(F), oz)
        dist = np.hypot(np.diff(kx), np.diff(kz))
        lift_keys = np.minimum(0.1, 0.5 * dist)
        f = np.arange(F, dtype=np.float64)
        k = np.clip(np.searchsorted(key_frames, f, side="right") - 1, 0, len(key_frames) - 2)
        u = (f - key_frames[k]) / (key_frames[k + 1] - key_frames[k])
        lift = lift_keys[k] * np.sin(np.pi * u) ** 2  # zero velocity at the keys too
        feet[s] = np.stack([ox, ANKLE_HEIGHT + p[f"{s}_y"] + lift + p["up"], oz], axis=-1)

    root = np.zeros((F, 3))
    root[:, 0] = 0.5 * (feet["lf"][:, 0] + feet["rf"][:, 0]) + p["x"]
    root[:, 2] = 0.5 * (feet["lf"][:, 2] + feet["rf"][:, 2]) + p["z"]
    root[:, 1] = STAND_HIP - p["down"] + p["up"]

    rot = np.tile(quat.IDENTITY, (F, CANONICAL.n_joints, 1))
    rot[:, J["Hips"]] = quat.mul(quat.from_yaw(yaw_rad), quat.mul(_rz(p["hip_roll"]), _rx(p["hip_pitch"])))
    half_spine = quat.mul(_ry(p["twist"] / 2), quat.mul(_rx(p["pitch"] / 2), _rz(-p["side"] / 2)))
    rot[:, J["Spine"]] = half_spine
    rot[:, J["Chest"]] = half_spine
    rot[:, J["Head"]] = quat.mul(_ry(p["head_turn"]), quat.mul(_rx(p["nod"]), _rz(-p["tilt"])))
    rot[:, J["LeftShoulder"]] = _rz(p["lsh"])
    rot[:, J["RightShoulder"]] = _rz(-p["rsh"])
    for s, side, arm, fore in (("la", 1.0, "LeftArm", "LeftForeArm"), ("ra", -1.0, "RightArm", "RightForeArm")):
        d = _arm_dir(side, p[f"{s}_e"], p[f"{s}_a"])
        rot[:, J[arm]] = quat.between(np.broadcast_to([side, 0.0, 0.0], d.shape), d)
        rot[:, J[fore]] = _ry(-side * p[f"{s}_elb"])

    # Legs: two-bone IK towards the foot targets, knees towards the heading.
    hips_world = rot[:, J["Hips"]]
    forward = quat.apply(hips_world, np.broadcast_to([0.0, 0.0, 1.0], (F, 3)))
    for s, up_leg, leg, foot in (("lf", "LeftUpLeg", "LeftLeg", "LeftFoot"), ("rf", "RightUpLeg", "RightLeg", "RightFoot")):
        hip = root + quat.apply(hips_world, np.broadcast_to(CANONICAL.offsets[J[up_leg]], (F, 3)))
        d = feet[s] - hip
        length = np.linalg.norm(d, axis=-1, keepdims=True)
        dhat = d / length
        reach = np.clip(length, 0.25, THIGH + SHIN - 1e-4)
        cos_a = (THIGH**2 + reach**2 - SHIN**2) / (2 * THIGH * reach)
        sin_a = np.sqrt(np.clip(1.0 - cos_a**2, 0.0, 1.0))
        pole = forward - np.sum(forward * dhat, axis=-1, keepdims=True) * dhat
        pole /= np.linalg.norm(pole, axis=-1, keepdims=True)
        knee = hip + THIGH * (cos_a * dhat + sin_a * pole)
        ankle = hip + reach * dhat
        thigh_w = _frame_quat(hip - knee, forward)
        shin_w = _frame_quat(knee - ankle, forward)
        foot_w = quat.mul(quat.from_yaw(yaw_rad if move.body_feet else np.zeros(F)), _rx(p[f"{s}_pitch"]))
        rot[:, J[up_leg]] = quat.mul(quat.conj(hips_world), thigh_w)
        rot[:, J[leg]] = quat.mul(quat.conj(thigh_w), shin_w)
        rot[:, J[foot]] = quat.mul(quat.conj(shin_w), foot_w)

    rot = quat.make_continuous(quat.normalize(rot), axis=0)
    motion = Motion(skeleton=CANONICAL, root_pos=root, local_rot=rot, fps=FPS)
    # Floor: the lowest foot point rests at y = 0 (at y = "up" while airborne).
    low = lowest_foot_point(motion)
    motion.root_pos[:, 1] -= low - p["up"]
    return motion


def lowest_foot_point(motion: Motion) -> np.ndarray:
    """Height (F,) of the lowest point of either foot: ankle bottom or toe, metres."""
    pos = motion.world_positions()
    cands = [
        pos[:, J["LeftFoot"], 1] - ANKLE_HEIGHT,
        pos[:, J["RightFoot"], 1] - ANKLE_HEIGHT,
        pos[:, J["LeftToeBase"], 1] - TOE_HEIGHT,
        pos[:, J["RightToeBase"], 1] - TOE_HEIGHT,
    ]
    return np.min(np.stack(cands, axis=0), axis=0)


def build_all() -> dict[str, Motion]:
    """Every demo move's take, by name, in a fixed order."""
    return {m.name: build_motion(m) for m in MOVES}
