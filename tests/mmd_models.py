"""Bones-only MMD models for the tests, written byte by byte by the PMX 2.0 and PMD 1.0 layouts
(pypmxvmd's PMX writer cannot be used: its bone class is abstract in 2.7.2).

The PMX carries what real models carry and players act on: 足ＩＫ and つま先ＩＫ with their IK
definitions (target, iterations, angle limit, links, the knee's angle limit, as in common models),
腰キャンセル granted -1 of 腰, and (unless left out, for a model without them) 足IK親 above each
足ＩＫ and 肩P/肩C around each 肩 (肩C: a rotation grant of -1 of 肩P, so 肩P moves the shoulder
and not the arm below it): by default the PMX is our standard rig, bone for bone.
"""
from __future__ import annotations

import struct

import numpy as np

from engine.formats import mmd

# PMX bone flags.
TAIL_IS_BONE, ROTATABLE, TRANSLATABLE, VISIBLE, ENABLED, IK = 0x0001, 0x0002, 0x0004, 0x0008, 0x0010, 0x0020
ROTATION_GRANT = 0x0100

# IK definitions as common models have them (values of Tda式 and Sour式 models): iterations,
# the per-step angle limit (radians), and the knee's limit, MMD's left-handed Euler radians.
LEG_IK_LOOPS, LEG_IK_STEP = 40, 2.0
TOE_IK_LOOPS, TOE_IK_STEP = 3, 4.0
KNEE_MIN, KNEE_MAX = (np.radians(-180.0), 0.0, 0.0), (np.radians(-0.5), 0.0, 0.0)


def _text(t: str) -> bytes:
    raw = t.encode("utf-16-le")
    return struct.pack("<i", len(raw)) + raw


def _bones(arm_angle: float, leg_scale: float, ik_parents: bool, shoulder_p: bool, shoulder_c: bool = True):
    """``[(name, position (ours, metres), parent name, grant (source, ratio) or None)]``, parents first.

    The standard rig carries 足IK親 (under 全ての親, on the floor below the ankle) and 肩P/肩C (at the
    shoulder and the arm, 肩C granted -1 of 肩P); the ones not asked for are left out, their children
    re-parented to the bone above, as on a model that never had them."""
    rig = mmd.standard_rig(arm_angle)
    legs = {n for n in rig.names if any(k in n for k in ("足", "ひざ", "つま先", "腰キャンセル"))}
    drop = set()
    for s, _ in mmd.SIDES:
        drop |= set() if ik_parents else {mmd.leg_ik_parent_name(s)}
        drop |= set() if shoulder_p else {mmd.shoulder_p_name(s), mmd.shoulder_c_name(s)}
        drop |= set() if shoulder_c else {mmd.shoulder_c_name(s)}
    out = []
    for i, n in enumerate(rig.names):
        if n in drop:
            continue
        p = rig.rest[i].copy()
        if n in legs:
            p[1] *= leg_scale
        j = rig.parents[i]
        while j >= 0 and rig.names[j] in drop:
            j = rig.parents[j]
        parent = rig.names[j] if j >= 0 else None
        grant = (rig.names[rig.grants[i][0]], rig.grants[i][1]) if i in rig.grants else None
        out.append([n, p, parent, grant])
    return out


def _ik_block(index, target: str, loops: int, step: float, links) -> bytes:
    """A PMX IK definition: the bone that must reach the IK bone, then (link, limit or None) pairs."""
    out = struct.pack("<iifi", index[target], loops, step, len(links))
    for name, limit in links:
        out += struct.pack("<iB", index[name], limit is not None)
        if limit is not None:
            out += struct.pack("<6f", *limit[0], *limit[1])
    return out


def bones_only_pmx(path, *, arm_angle: float = mmd.DEFAULT_ARM_ANGLE, leg_scale: float = 1.0, name: str = "model",
                   name_en: str = "model", ik_parents: bool = True, shoulder_p: bool = True,
                   shoulder_c: bool = True):
    """A PMX 2.0 (UTF-16, 4-byte indices) with no vertices, faces, textures or materials: the standard
    bones, arms ``arm_angle``° down and legs scaled by ``leg_scale``, leg IK as real models define it;
    ``ik_parents`` 足IK親, ``shoulder_p`` 肩P and 肩C (without 肩C if not ``shoulder_c``): by default
    every bone of :func:`engine.formats.mmd.standard_rig`; False for a model without them. Returns ``path``."""
    bones = _bones(arm_angle, leg_scale, ik_parents, shoulder_p, shoulder_c)
    index = {b[0]: i for i, b in enumerate(bones)}
    out = b"PMX " + struct.pack("<fB8B", 2.0, 8, 0, 0, 4, 4, 4, 4, 4, 4)
    out += _text(name) + _text(name_en) + _text("") + _text("")
    out += struct.pack("<iiii", 0, 0, 0, 0)  # vertices, face indices, textures, materials
    out += struct.pack("<i", len(bones))
    for n, p, parent, grant in bones:
        flags = ROTATABLE | VISIBLE | ENABLED  # tail as an offset
        side = n[0]
        is_ik = n in (mmd.leg_ik_name(side), mmd.toe_ik_name(side))
        if is_ik or n in (mmd.CENTER, mmd.GROOVE, mmd.ROOT) or n.endswith("IK親"):
            flags |= TRANSLATABLE
        flags |= IK if is_ik else 0
        flags |= ROTATION_GRANT if grant else 0
        out += _text(n) + _text(n) + struct.pack("<3fiiH3f", *mmd.to_mmd_position(p),
                                                 -1 if parent is None else index[parent], 0, flags, 0, 0, 0)
        if grant:
            out += struct.pack("<if", index[grant[0]], grant[1])
        if n == mmd.leg_ik_name(side):
            out += _ik_block(index, f"{side}足首", LEG_IK_LOOPS, LEG_IK_STEP,
                             [(f"{side}ひざ", (KNEE_MIN, KNEE_MAX)), (f"{side}足", None)])
        elif n == mmd.toe_ik_name(side):
            out += _ik_block(index, f"{side}つま先", TOE_IK_LOOPS, TOE_IK_STEP, [(f"{side}足首", None)])
    out += struct.pack("<iiii", 0, 0, 0, 0)  # morphs, display frames, rigid bodies, joints
    path.write_bytes(out)
    return path


def bones_only_pmd(path, *, arm_angle: float, name: str = "model", grants=None):
    """A PMD 1.0 with no vertices, faces or materials and the standard bones (20-byte Shift-JIS
    names, u16 parents with 0xFFFF for none), laid out by the PMD format. ``grants`` (bone name ->
    (source name, ratio)): those bones turn with their source as PMD says it, ratio 1 as kind 5
    (回転影響下, the source in the IK field), any other as kind 9 (回転連動, the source in the tail
    field, the ratio in percent in the IK field)."""
    rig = mmd.standard_rig(arm_angle)
    index = {n: i for i, n in enumerate(rig.names)}
    out = b"Pmd" + struct.pack("<f", 1.0) + name.encode("cp932").ljust(20, b"\0") + bytes(256)
    out += struct.pack("<III", 0, 0, 0)  # vertices, face indices, materials
    out += struct.pack("<H", rig.n_bones)
    for i, n in enumerate(rig.names):
        parent = 0xFFFF if rig.parents[i] < 0 else int(rig.parents[i])
        kind, tail, ik = 0, 0, 0
        if n in (grants or {}):
            src, ratio = grants[n]
            kind, tail, ik = (5, 0, index[src]) if ratio == 1.0 else (9, index[src], round(100 * ratio))
        out += n.encode("cp932").ljust(20, b"\0") + struct.pack("<HHBH3f", parent, tail, kind, ik,
                                                                 *mmd.to_mmd_position(rig.rest[i]))
    path.write_bytes(out)
    return path


LINEAR = (20, 20, 107, 107)


def hand_vmd(path, keys, ik_records=(), *, model_name: str = "model"):
    """A VMD 0002 written here by its layout, for checks whose answer is worked out by hand: ``keys``
    ``[(bone, frame, position (3,) MMD units, rotation (4,) MMD xyzw)]`` with linear curves,
    ``ik_records`` ``[(frame, {ik bone: on})]``. Returns ``path``."""
    x1, y1, x2, y2 = LINEAR
    row = [x1] * 4 + [y1] * 4 + [x2] * 4 + [y2] * 4
    interp = bytes(sum((row[s:] + [0] * s for s in range(4)), []))
    out = b"Vocaloid Motion Data 0002".ljust(30, b"\0") + model_name.encode("cp932").ljust(20, b"\0")
    out += struct.pack("<I", len(keys))
    for bone, frame, pos, rot in keys:
        out += bone.encode("cp932").ljust(15, b"\0") + struct.pack("<I3f4f", frame, *pos, *rot) + interp
    out += struct.pack("<IIII", 0, 0, 0, 0)  # morphs, cameras, lights, self-shadows
    out += struct.pack("<I", len(ik_records))
    for frame, states in ik_records:
        out += struct.pack("<IBI", frame, 1, len(states))
        out += b"".join(n.encode("cp932").ljust(20, b"\0") + bytes([bool(on)]) for n, on in states.items())
    path.write_bytes(out)
    return path
