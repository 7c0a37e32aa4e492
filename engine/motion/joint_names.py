"""The alias table: how exporters name the key joints of a humanoid.

Names are compared after :func:`normalize`: lower case, namespace prefixes
(``mixamorig:``, ``Character1:``) and 3ds Max Biped prefixes (``Bip01``)
dropped, separators (space, ``_``, ``-``, ``.``) removed. So ``UpperArm_L``,
``upperarm.l`` and ``Upper Arm L`` all read ``upperarml``.

Sided names are generated from a base name with every affix style seen in
the wild: ``LeftArm``/``lArm``/``Arm_L``/``ArmLeft`` (and Japanese ``左腕``).
Each role lists its bases in priority order: the first base present wins,
which settles the one real clash between naming styles — ``LeftShoulder`` is
the clavicle in MotionBuilder/Mixamo (where ``LeftArm`` exists) but the upper
arm in 3ds Max exports (where it does not). :mod:`engine.motion.retarget` also checks
the hierarchy (elbow below shoulder, wrist below elbow, ...).
"""
from __future__ import annotations

import re

_SEP = re.compile(r"[\s_\-.|]+")
_PREFIX = re.compile(r"^(bip0*1|bip)(?=[lr]|left|right|pelvis|spine|neck|head)")


def normalize(name: str) -> str:
    """Comparable form of a joint name: ``"mixamorig:LeftUpLeg"`` -> ``"leftupleg"``."""
    n = name.strip().lower()
    n = n.rsplit(":", 1)[-1]
    n = _SEP.sub("", n)
    n = _PREFIX.sub("", n)
    return n


# Midline roles: plain names in priority order.
MIDLINE = {
    "hips": ["hips", "hip", "pelvis", "lowerbody", "waist", "center", "下半身", "センター"],
    "spine": ["spine", "abdomen", "lowerback", "spine1", "torso", "upperbody", "上半身"],
    "chest": ["chest", "spine2", "upperchest", "chest2", "spine1", "upperbody2", "thorax", "上半身2"],
    "neck": ["lowerneck", "neck", "neck1", "neckbase", "首"],
    "head": ["head", "頭"],
}

# Sided roles: base names in priority order (see the module docstring).
SIDED = {
    "shoulder": ["upperarm", "arm", "shldr", "shoulder"],
    "elbow": ["forearm", "lowerarm", "elbow", "forearmroll"],
    "wrist": ["hand", "wrist"],
    "hip": ["upleg", "upperleg", "thigh", "hip", "leg"],
    "knee": ["lowerleg", "knee", "shin", "calf", "leg"],
    "ankle": ["ankle", "foot"],  # SMPL has both: left_ankle, and left_foot below it (the toes)
    "toe": ["toebase", "toe", "toes", "ball", "toe0"],
}

# MMD's Japanese bone names, by (role, side).
_MMD_JA = {
    ("shoulder", "left"): ["左腕"], ("shoulder", "right"): ["右腕"],
    ("elbow", "left"): ["左ひじ", "左肘"], ("elbow", "right"): ["右ひじ", "右肘"],
    ("wrist", "left"): ["左手首"], ("wrist", "right"): ["右手首"],
    ("hip", "left"): ["左足"], ("hip", "right"): ["右足"],
    ("knee", "left"): ["左ひざ", "左膝"], ("knee", "right"): ["右ひざ", "右膝"],
    ("ankle", "left"): ["左足首"], ("ankle", "right"): ["右足首"],
    ("toe", "left"): ["左つま先"], ("toe", "right"): ["右つま先"],
}

_AFFIX = {"left": ("left", "l"), "right": ("right", "r")}


def sided_aliases(role: str, side: str) -> list[str]:
    """Normalised aliases of a sided role (``"elbow"``, ``"left"``), priority order."""
    out: list[str] = []
    for base in SIDED[role]:
        for a in _AFFIX[side]:
            for form in (a + base, base + a):
                if form not in out:
                    out.append(form)
    out.extend(_MMD_JA.get((role, side), []))
    return out


def aliases(role: str) -> list[str]:
    """Normalised aliases of any role: ``"hips"``, ``"left_elbow"``, ``"right_toe"``, ..."""
    if role in MIDLINE:
        return list(MIDLINE[role])
    side, _, base = role.partition("_")
    return sided_aliases(base, side)
