"""Write a canonical dance as a VMD motion for MikuMikuDance ("Vocaloid Motion Data 0002").

What is written, and why (the pitfalls users of music-to-dance tools report):

- **Bones**: keys on センター, 上半身, 上半身2, 下半身, 首, 頭 and on both sides
  肩, 腕, ひじ, 手首, 足, ひざ, 足首, つま先, names in Shift-JIS.
- **Frames**: MMD's 30 fps, integer frames; the dance is resampled to 30 fps
  first (a 60 or 120 fps take is not played at 30), and frame 0 is the song's
  start (a Dance's frame 0 is), so the motion lines up with the song.
  Every frame is keyed with linear interpolation (20, 20, 107, 107).
- **Axes**: MMD is left-handed (:mod:`engine.formats.mmd`), converted exactly.
- **Rest pose**: MMD's rest is an A-stance with world-aligned bone frames.
  Rotations are relative to the rig's rest (:func:`engine.formats.mmd.canonical_to_rig`):
  the standard rig with ``arm_angle`` (default 37°), or the bone positions of
  the user's PMX/PMD model, so the arms are not too high or too low.
- **Root**: the hips' travel goes on センター as an offset from its rest,
  scaled by the rig's leg length over ours.
- **Legs**: ``leg_ik="baked"`` (default) keys the legs FK and also keys
  左足ＩＫ, 右足ＩＫ, 左つま先ＩＫ and 右つま先ＩＫ where the FK ankles and toes
  are, with IK left on (an IK record at frame 0 says so): every player's solver
  then reaches feet that are already there, so the file plays the same
  whether the player reads the IK record or not. ``"off"`` keys FK only and
  writes an IK record switching those four off: MMD, MikuMikuMoving, babylon-mmd
  and Blender's mmd_tools read that record and play it as keyed, but three.js's
  MMDLoader never reads it and pulls the feet to the unkeyed 足ＩＫ (issue 24;
  docs/three-mmd-quirks.md), so it is an option, not the default.
- **Stage** (a group's dancer, ``stage=``): the dancer's place on the stage, per frame,
  goes on 全ての親 (position on the floor, turn about the vertical), and the motion
  is written relative to it, so loading N models with their N files puts each where
  it stands; without 全ての親 in the rig (a model without it), it stays in センター.
- **Other sections**: morph, camera, light and shadow counts are written (0),
  then the IK records.
"""
from __future__ import annotations

import struct
from dataclasses import replace

import numpy as np

from engine.formats import mmd
from engine.motion import quat
from engine.atomic import replacing
from engine.progress import Progress
from engine.formats.vmd import BONE_RECORD, FPS, LINEAR_CURVE, SIGNATURE
from engine.formats.resample import frame_weights, lerp_frames, resample
from engine.messages import msg

KEYED = [mmd.CENTER, mmd.UPPER, mmd.UPPER2, mmd.LOWER, mmd.NECK, mmd.HEAD] + [
    f"{s}{b}" for s, _ in mmd.SIDES for b in ("肩", "腕", "ひじ", "手首", "足", "ひざ", "足首", "つま先")]
IK_BONES = [mmd.leg_ik_name("左"), mmd.leg_ik_name("右"), mmd.toe_ik_name("左"), mmd.toe_ik_name("右")]
DEFAULT_MODEL_NAME = "Furitsuke"  # the header's model name when no model is given
LEG_IK_MODES = ("off", "baked")
DEFAULT_LEG_IK = "baked"
"""FK legs plus 足ＩＫ/つま先ＩＫ keyed where the feet are: plays alike in MMD and in three.js, which
ignores the IK record that ``off`` relies on."""


def linear_interpolation() -> np.ndarray:
    """The 64 interpolation bytes of a linear key, in MMD's layout (four shifted rows)."""
    x1, y1, x2, y2 = LINEAR_CURVE
    row = [x1] * 4 + [y1] * 4 + [x2] * 4 + [y2] * 4  # X, Y, Z, R for each control value
    out = []
    for shift in range(4):
        out += row[shift:] + [0] * shift
    return np.array(out, dtype=np.uint8)


def _name(text: str, size: int) -> bytes:
    """Shift-JIS (cp932) bytes of a bone or model name, cut to the field's size at a character
    boundary (half a double-byte character would make the field unreadable)."""
    out = b""
    for ch in text:
        b = ch.encode("cp932", errors="replace")
        if len(out) + len(b) > size:
            break
        out += b
    return out


def rig_for(model=None, arm_angle: float = mmd.DEFAULT_ARM_ANGLE) -> mmd.Rig:
    return mmd.rig_from_model(model) if model is not None else mmd.standard_rig(arm_angle)


def vmd_keys(motion, rig: mmd.Rig, *, leg_ik: str = DEFAULT_LEG_IK):
    """``(names, frames (N,), pos (N, 3) MMD units, rot (N, 4) MMD xyzw)`` for every key, bone-major."""
    pose = mmd.canonical_to_rig(motion, rig)
    F = pose.n_frames
    names, pos, rot = [], [], []
    for name in KEYED:
        j = rig.index(name)
        if j is None:
            continue
        names.append(name)
        pos.append(mmd.to_mmd_position(pose.trans[:, j]))
        rot.append(mmd.to_mmd_rotation(pose.rot[:, j]))
    if leg_ik == "baked":
        world, _ = mmd.rig_fk(pose)
        for s, _ in mmd.SIDES:
            ik, tik = rig.index(mmd.leg_ik_name(s)), rig.index(mmd.toe_ik_name(s))
            ankle, toe = rig.index(f"{s}足首"), rig.index(f"{s}つま先")
            if ik is None or ankle is None:
                continue
            # 足ＩＫ's parent is at rest (全ての親 is not keyed): its offset is world minus rest.
            ik_parent_world = _parent_world(world, rig, ik)
            names.append(mmd.leg_ik_name(s))
            pos.append(mmd.to_mmd_position(world[:, ankle] - ik_parent_world - rig.offsets()[ik]))
            rot.append(np.tile(quat.IDENTITY, (F, 1)))
            if tik is not None and toe is not None:
                names.append(mmd.toe_ik_name(s))
                pos.append(mmd.to_mmd_position(world[:, toe] - world[:, ankle] - rig.offsets()[tik]))
                rot.append(np.tile(quat.IDENTITY, (F, 1)))
    frames = np.tile(np.arange(F), len(names))
    return names, frames, np.concatenate(pos), np.concatenate(rot)


def _parent_world(world, rig, j):
    p = rig.parents[j]
    return np.zeros((world.shape[0], 3)) if p < 0 else world[:, p]


def stage_at_30(stage, motion):
    """``(xz (F30, 2) m, yaw (F30,) rad)``: a stage track given at ``motion``'s frames, retimed to VMD's 30 fps."""
    xz, yaw = (np.asarray(a, dtype=np.float64) for a in stage)
    if len(xz) != motion.n_frames or len(yaw) != motion.n_frames:
        raise ValueError(f"the stage track has {len(xz)} frames for a motion of {motion.n_frames}")
    if abs(motion.fps - FPS) < 1e-9:
        return xz, yaw
    i0, i1, w = frame_weights(motion.n_frames, motion.fps, FPS)
    return lerp_frames(xz, i0, i1, w), lerp_frames(np.unwrap(yaw), i0, i1, w)


def off_stage(motion, xz, yaw):
    """``motion`` in its stage place's own frame: turned back by ``yaw`` and moved back by ``xz``."""
    q = quat.from_yaw(-yaw)
    root = quat.apply(q, motion.root_pos - np.stack([xz[:, 0], np.zeros(len(xz)), xz[:, 1]], axis=1))
    rot = motion.local_rot.copy()
    rot[:, 0] = quat.mul(q, rot[:, 0])
    return replace(motion, root_pos=root, local_rot=rot)


def write_vmd(path, motion, *, model=None, arm_angle: float = mmd.DEFAULT_ARM_ANGLE, leg_ik: str = DEFAULT_LEG_IK,
              model_name: str | None = None, stage=None, progress: Progress | None = None) -> None:
    """Write canonical ``motion`` (any fps; resampled to 30) as a VMD at ``path``.

    ``model``: a PMX/PMD whose bones give the rest pose and leg length, and whose
    name goes into the header (MMD expects the name of the model the motion is for);
    ``model_name``: that name, overriding the model's (default: the model's, "Furitsuke" without one);
    ``arm_angle``: the standard rig's A-stance (degrees) when no model is given;
    ``leg_ik``: "off" or "baked"; ``stage``: ``(xz (F, 2) m, yaw (F,) rad)`` at the motion's frames,
    the dancer's place on a group's stage, keyed on 全ての親 (the motion written relative to it).
    Raises ``CannotWrite`` when ``path`` cannot be written.
    """
    if leg_ik not in LEG_IK_MODES:
        raise ValueError(f"leg_ik must be one of {LEG_IK_MODES}, got {leg_ik!r}")
    if progress:
        progress.update(0.0, msg("progress.vmd_retime", "VMD: retiming to 30 fps"))
    m30 = resample(motion, FPS)
    rig = rig_for(model, arm_angle)
    if progress:
        progress.update(0.3, msg("progress.vmd_mapping", "VMD: mapping onto the MMD skeleton"))
    on_root = stage is not None and rig.index(mmd.ROOT) is not None
    if on_root:
        xz, yaw = stage_at_30(stage, motion)
        m30 = off_stage(m30, xz, yaw)
    names, frames, pos, rot = vmd_keys(m30, rig, leg_ik=leg_ik)
    F = m30.n_frames
    if on_root:  # 全ての親 carries the place: on the floor, turned about the vertical
        names = names + [mmd.ROOT]
        frames = np.tile(np.arange(F), len(names))
        pos = np.concatenate([pos, mmd.to_mmd_position(np.stack([xz[:, 0], np.zeros(F), xz[:, 1]], axis=1))])
        rot = np.concatenate([rot, mmd.to_mmd_rotation(quat.from_yaw(yaw))])
    rec = np.zeros(len(frames), dtype=BONE_RECORD)
    rec["name"] = np.repeat([_name(n, 15) for n in names], F)
    rec["frame"] = frames
    rec["pos"] = pos
    rec["rot"] = rot
    rec["interp"] = linear_interpolation()
    ik_state = 1 if leg_ik == "baked" else 0
    ik = struct.pack("<IIBI", 1, 0, 1, len(IK_BONES)) + b"".join(
        _name(n, 20).ljust(20, b"\0") + bytes([ik_state]) for n in IK_BONES)
    if progress:
        progress.update(0.8, msg("progress.writing", "{format}: writing", format="VMD"))
    if model_name is None:
        model_name = rig.model_name or DEFAULT_MODEL_NAME
    header = SIGNATURE.ljust(30, b"\0") + _name(model_name, 20).ljust(20, b"\0")
    with replacing(path, suffix=".vmd") as tmp:
        with open(tmp, "wb") as f:
            f.write(header)
            f.write(struct.pack("<I", len(rec)))
            f.write(rec.tobytes())
            f.write(struct.pack("<IIII", 0, 0, 0, 0))  # morph, camera, light, self-shadow
            f.write(ik)
    if progress:
        progress.update(1.0, msg("progress.written", "{format} written", format="VMD"))

