"""Any source humanoid -> Furitsuke's canonical humanoid (SPEC §2).

How (all vectorised over frames):

1. Key joints by name through :mod:`engine.motion.joint_names`, checked against the
   hierarchy (elbow below shoulder, wrist below elbow, ...).
2. Source world positions and rotations by forward kinematics (honouring
   per-joint position channels, :class:`engine.formats.bvh.BvhData`).
3. Up axis: the axis along which the head sits above the ankles in the median
   frame (so a T-pose calibration frame or a bow does not decide it). Units:
   the source is scaled so that its *leg length* (hip-knee-ankle, measured on
   world positions, so pose independent) matches the canonical 0.83 m. Leg
   length rather than standing height because the root travel is copied from
   the source: with matching legs the canonical feet land where the source
   feet did, so the canonical character does not skate or float, whatever the
   source's torso/head proportions.
4. Every canonical joint gets a world rotation from a *primary* direction (its
   bone: where the corresponding source bone points, from world positions of
   key joints) and a *secondary* direction that fixes the twist. Secondary
   directions that cannot be read off positions reliably (a straight elbow or
   knee has no bend plane; a head has no second key joint) are taken from the
   source joint's world rotation applied to a local axis *calibrated on the
   take itself* (``bone_frames._calibrated``), e.g. the elbow's bend direction
   averaged over the frames where the elbow is bent. Nothing is read from the
   source rest pose, so T-pose, A-pose or Bandai Namco's bones-along-X rest
   all give the same result.
   Two repairs on top: a twist faster than 1500°/s about a bone is a glitch of
   the export and is held (``bone_frames._hold_twist_jumps``); and each foot is pitched
   by one constant angle so it is flat where the source foot is flat (ankle
   joints sit at different heights above the sole in different skeletons).
   Glitches in the source *positions* (CMU 05_20's left foot at frames
   676-679, 94_01's left hand folding back at 2581-3035) are kept: the
   canonical bones point where the source bones point.
5. Local rotations from world ones; the root follows the source's hip joints;
   a constant vertical offset puts the lowest foot point of the take at the
   canonical rest height of that point (feet on the floor, y = 0).

Step 1 lives in :mod:`engine.motion.key_joints`, steps 2-3 (the source rig, its up
axis and units) in :mod:`engine.motion.rig`, step 4 and the local rotations in
:mod:`engine.motion.bone_frames`; this module runs them and puts the root on the floor.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from engine.errors import InputError
from engine.messages import msg
from engine.motion import quat
from engine.motion.bone_frames import BoneFrames, arm_frames, leg_frames, to_local, torso_frames
from engine.motion.key_joints import find_key_joints, torso_chain
from engine.motion.rig import CANONICAL_LEG, SourceRig, source_rig
from engine.motion.skeleton import (
    CANONICAL,
    CANONICAL_HIP_HEIGHT,
    KEY_JOINTS,
    J,
    Motion,
    forward_kinematics,
)

_REST = CANONICAL.rest_positions()


@dataclass
class RetargetInfo:
    """What retargeting found out about a source file."""

    up_axis: str  # "+Y", "+Z", ...
    scale: float  # metres per source unit
    source_leg: float  # hip-knee-ankle length, source units
    source_height: float  # head joint above the lower ankle in the upright frames, source units
    canonical_height: float  # top of the canonical head above the floor, upright frames, metres
    key_joints: dict[str, str] = field(default_factory=dict)
    # What reading the file repaired (``BvhData.warnings``), one line each naming the file.
    warnings: list[str] = field(default_factory=list)


def _upright_height(y_head, y_floor):
    """Head height above the take's floor in its upright frames (95th percentile)."""
    return float(np.percentile(y_head - y_floor, 95))


def retarget(motion, path=None) -> Motion:
    """Canonical motion (``CANONICAL``, Y-up, metres) of a source ``Motion`` or ``BvhData``."""
    return retarget_with_info(motion, path)[0]


def retarget_with_info(motion, path=None) -> tuple[Motion, RetargetInfo]:
    """:func:`retarget` plus what it found out (:class:`RetargetInfo`).

    Raises :class:`InputError` when key joints are missing or the result is
    not finite (a degenerate skeleton or motion: bones of zero length, legs
    folded onto a point); never returns NaN or infinite values.
    """
    local_pos, notes = None, []
    if not isinstance(motion, Motion):  # a reader's result (engine.formats.bvh.BvhData)
        path = motion.path if path is None else path
        local_pos = motion.local_pos
        notes = list(motion.warnings)
        motion = motion.motion
    with np.errstate(all="ignore"):  # degenerate input is judged on the result, below
        out, info = _retarget(motion, local_pos, path)
    arrays = (out.root_pos, out.local_rot, [info.scale, info.source_leg, info.source_height, info.canonical_height])
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise InputError(path, msg("retarget.degenerate", "cannot be retargeted: the skeleton or its motion is "
                                   "degenerate (bones of zero length, or joints that coincide), so its pose is "
                                   "undefined"))
    info.warnings = notes
    return out, info


def _as_canonical(motion: Motion, local_pos):
    """A take already on the canonical skeleton (any units; Furitsuke's own exports): taken as is.

    Returns ``(Motion, RetargetInfo)`` or None. Re-importing an exported dance
    then gives back exactly what was exported instead of a second retarget.
    """
    sk = motion.skeleton
    if tuple(sk.names) != CANONICAL.names or not np.array_equal(sk.parents, CANONICAL.parents):
        return None
    if local_pos is not None and np.ptp(local_pos[:, 1:], axis=0).max() > 1e-9 * np.abs(sk.offsets).max():
        return None
    ref = np.linalg.norm(CANONICAL.offsets, axis=1)
    ratio = float(np.linalg.norm(sk.offsets, axis=1) @ ref / (ref @ ref))
    if not ratio > 0 or np.abs(sk.offsets - ratio * CANONICAL.offsets).max() > 1e-4 * ratio:
        return None
    out = Motion(skeleton=CANONICAL, root_pos=motion.root_pos / ratio, local_rot=motion.local_rot.copy(), fps=motion.fps)
    pos, rot = forward_kinematics(CANONICAL, out.root_pos, out.local_rot)
    head_top = pos[:, J["Head"]] + quat.apply(rot[:, J["Head"]], CANONICAL.end_sites[J["Head"]])
    if np.median(head_top[:, 1] - pos[:, J["LeftFoot"], 1]) < 0.5:
        return None  # not Y-up after all: let the general path detect the axis
    info = RetargetInfo(up_axis="+Y", scale=1.0 / ratio, source_leg=CANONICAL_LEG * ratio,
                        source_height=float(np.percentile(pos[:, J["Head"], 1] - np.minimum(
                            pos[:, J["LeftFoot"], 1], pos[:, J["RightFoot"], 1]), 95)) * ratio,
                        canonical_height=float(np.percentile(head_top[:, 1], 95)),
                        key_joints={r: n for r, n in KEY_JOINTS.items()})
    return out, info


def _grounded_root(rig: SourceRig, qw, ql):
    """The root between the source thighs, lowered so the feet rest on the floor:
    ``(root (F, 3), shift metres, canonical positions, rotations)``."""
    F = rig.n_frames
    thigh_l, thigh_r = rig.key("left_hip"), rig.key("right_hip")
    mid_thigh_rest = 0.5 * (CANONICAL.offsets[J["LeftUpLeg"]] + CANONICAL.offsets[J["RightUpLeg"]])
    root = 0.5 * (thigh_l + thigh_r) - quat.apply(qw[:, 0], mid_thigh_rest)
    cpos, crot = forward_kinematics(CANONICAL, root, ql)
    lift = _foot_lift(cpos, crot)
    # The lowest foot point of the take rests at its canonical rest height. Judged on
    # the upright frames only (floor work, kneeling on tucked toes or a split would
    # otherwise lift the whole take), and on a low percentile rather than the
    # minimum (5th: CMU 94_01 dips a few centimetres below its usual floor in 4% of
    # its frames; the lower percentile left it floating 6 cm in all the others).
    upright = (cpos[:, J["Head"], 1] - cpos[:, J["Hips"], 1]) > 0.45
    sel = lift[upright] if upright.sum() >= max(10, F // 20) else lift
    shift = float(np.percentile(sel, 5.0) if len(sel) > 100 else sel.min())
    root[:, 1] -= shift
    return root, shift, cpos, crot


def _retarget(motion: Motion, local_pos, path) -> tuple[Motion, RetargetInfo]:
    """The steps: key joints, the source rig in the canonical frame, the torso,
    the limbs per side, world -> local rotations, the root on the floor."""
    sk = motion.skeleton
    keys = find_key_joints(sk, path)
    same = _as_canonical(motion, local_pos)
    if same is not None:
        return same
    rig = source_rig(motion, local_pos, path, keys, torso_chain(sk, keys))
    frames = BoneFrames()
    torso = torso_frames(rig, frames)
    for side in ("left", "right"):
        arm_frames(rig, frames, side, torso)
        leg_frames(rig, frames, side)
    qw, ql = to_local(frames)
    root, shift, cpos, crot = _grounded_root(rig, qw, ql)
    out = Motion(skeleton=CANONICAL, root_pos=root, local_rot=ql, fps=motion.fps)

    head_top = cpos[:, J["Head"]] + quat.apply(crot[:, J["Head"]], CANONICAL.end_sites[J["Head"]])
    floor_src = np.minimum.reduce([rig.key(f"{s}_ankle")[:, 1] for s in ("left", "right")]) / rig.scale
    info = RetargetInfo(
        up_axis=rig.up_axis,
        scale=float(rig.scale),
        source_leg=rig.source_leg,
        source_height=_upright_height(rig.key("head")[:, 1] / rig.scale, floor_src),
        canonical_height=float(np.percentile(head_top[:, 1] - shift, 95)),
        key_joints={r: sk.names[j] for r, j in keys.items()},
    )
    return out, info


def _foot_lift(cpos, crot):
    """Per frame, how far the lowest foot point is above its own rest height (F,) metres."""
    heights = []
    for side in ("Left", "Right"):
        for name in (f"{side}Foot", f"{side}ToeBase"):
            heights.append(cpos[:, J[name], 1] - _REST_Y[name])
        tj = J[f"{side}ToeBase"]
        tip = cpos[:, tj] + quat.apply(crot[:, tj], CANONICAL.end_sites[tj])
        heights.append(tip[:, 1] - _REST_Y[f"{side}ToeBase"])
    return np.min(np.stack(heights, axis=1), axis=1)


# Rest heights above the floor of the foot points (hips at CANONICAL_HIP_HEIGHT).
_REST_Y = {n: float(_REST[J[n], 1] + CANONICAL_HIP_HEIGHT) for n in CANONICAL.names}
