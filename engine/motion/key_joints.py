"""A source skeleton's key joints: which of its joints is the hips, the left elbow, ... (SPEC §2).

Found by name through :mod:`engine.motion.joint_names`, checked against the
hierarchy (elbow below shoulder, wrist below elbow, ...); step 1 of
:mod:`engine.motion.retarget`.
"""
from __future__ import annotations

from engine.errors import InputError
from engine.messages import msg
from engine.motion.joint_names import aliases, normalize
from engine.motion.skeleton import KEY_JOINTS, Skeleton

# Roles every file must have; spine/chest are found along the hips->neck chain
# when not named, toes are optional.
REQUIRED = [
    "hips", "neck", "head",
    "left_shoulder", "left_elbow", "left_wrist", "right_shoulder", "right_elbow", "right_wrist",
    "left_hip", "left_knee", "left_ankle", "right_hip", "right_knee", "right_ankle",
]
_ROLE_ORDER = list(KEY_JOINTS) + ["left_toe", "right_toe"]


def _descendants(skeleton: Skeleton, j: int) -> set[int]:
    out = set()
    for k in range(j + 1, skeleton.n_joints):
        if skeleton.parents[k] in out or skeleton.parents[k] == j:
            out.add(k)
    return out


def _ancestors(skeleton: Skeleton, j: int) -> list[int]:
    """``j``'s ancestors, nearest first."""
    out = []
    p = int(skeleton.parents[j])
    while p >= 0:
        out.append(p)
        p = int(skeleton.parents[p])
    return out


def clip_name(name: str, n: int = 40) -> str:
    """``name`` fit for a one-line message: control characters escaped, at most ``n`` characters."""
    name = name if len(name) <= n else name[: n - 1] + "…"
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in name)


def find_key_joints(skeleton: Skeleton, path=None) -> dict[str, int]:
    """Source joint index for each role of ``KEY_JOINTS`` (plus ``left_toe``/``right_toe`` if present).

    Raises :class:`InputError` naming ``path`` and every missing joint.
    """
    norm = [normalize(n) for n in skeleton.names]
    by_name: dict[str, list[int]] = {}
    for i, n in enumerate(norm):
        by_name.setdefault(n, []).append(i)

    def candidates(role):
        out = []
        for a in aliases(role):
            for i in by_name.get(normalize(a), []):
                if i not in out:
                    out.append(i)
        return out

    found: dict[str, int] = {}
    missing: list[str] = []
    for side in ("left", "right"):
        # Limbs outward from the middle joint, so the hierarchy can settle name clashes.
        for upper, mid, lower, end in (("shoulder", "elbow", "wrist", None), ("hip", "knee", "ankle", "toe")):
            mids = candidates(f"{side}_{mid}")
            chosen = None
            for m in mids:
                anc = set(_ancestors(skeleton, m))
                ups = [u for u in candidates(f"{side}_{upper}") if u in anc]
                if ups:
                    chosen = (ups[0], m)
                    break
            if chosen is None:
                if not mids:
                    missing.append(f"{side} {mid}")
                if not candidates(f"{side}_{upper}") or mids:
                    missing.append(f"{side} {'upper arm' if upper == 'shoulder' else 'thigh'}")
                continue
            found[f"{side}_{upper}"], found[f"{side}_{mid}"] = chosen
            desc = _descendants(skeleton, chosen[1])
            lows = [c for c in candidates(f"{side}_{lower}") if c in desc]
            if not lows:
                missing.append(f"{side} {lower}")
                continue
            found[f"{side}_{lower}"] = lows[0]
            if end:
                below = _descendants(skeleton, lows[0])
                toes = [c for c in candidates(f"{side}_{end}") + candidates(f"{side}_{lower}") if c in below]
                if toes:
                    found[f"{side}_{end}"] = toes[0]

    head = candidates("head")
    if not head:
        missing.append("head")
    else:
        found["head"] = head[0]
        anc = _ancestors(skeleton, head[0])
        necks = [n for n in candidates("neck") if n in anc]
        if necks:
            found["neck"] = necks[0]
        elif anc:
            found["neck"] = anc[0]  # the head's parent is the best stand-in for the neck base
        else:
            missing.append("neck")

    hips = [h for h in candidates("hips")
            if all(h in _ancestors(skeleton, found[r]) for r in ("left_hip", "right_hip", "neck") if r in found)]
    if hips:
        found["hips"] = hips[0]
    elif "left_hip" in found and "right_hip" in found:
        a = set(_ancestors(skeleton, found["left_hip"]))
        common = [p for p in _ancestors(skeleton, found["right_hip"]) if p in a]
        if common:
            found["hips"] = common[0]  # nearest common ancestor of the thighs
        else:
            missing.append("hips")
    else:
        missing.append("hips")

    if missing:
        raise InputError(path, msg("retarget.key_joints", "key joints not found: {missing} (joint names in the "
                                   "file: {names})", missing=", ".join(missing),
                                   names=", ".join(clip_name(n) for n in skeleton.names[:40])
                                   + (", ..." if skeleton.n_joints > 40 else "")))

    chain = torso_chain(skeleton, found)
    for role in ("spine", "chest"):
        named = [c for c in candidates(role) if c in chain[1:-1]]
        if named:
            found[role] = named[0]
    if "spine" not in found or "chest" not in found:
        inner = chain[1:-1] or [chain[0]]
        found.setdefault("spine", inner[0])
        found.setdefault("chest", inner[-1] if len(inner) > 1 or chain[1:-1] else chain[-1])
    return {r: found[r] for r in _ROLE_ORDER if r in found}


def torso_chain(skeleton: Skeleton, keys) -> list[int]:
    """Joints from hips up to the neck base, hips first."""
    chain = [keys["neck"]]
    for a in _ancestors(skeleton, keys["neck"]):
        chain.append(a)
        if a == keys["hips"]:
            break
    return chain[::-1]
