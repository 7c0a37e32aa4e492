"""Read VMD (MikuMikuDance motion) files, and turn a VMD dance into a canonical take.

The format (little-endian throughout): a 30-byte signature ("Vocaloid
Motion Data 0002", or the older "Vocaloid Motion Data file" whose model name
is 10 bytes instead of 20), the model name (Shift-JIS, NUL padded), then
sections, each a ``uint32`` count and fixed-size records: bone keys (111
bytes: name 15, frame u32, position 3×f32, rotation xyzw 4×f32,
interpolation 64 bytes), morph keys (23), camera (61), light (28), self
shadow (9), and the IK/visibility records (frame u32, visible u8, count u32,
then count × (name 20, enabled u8)). Files may end after any complete
section (older tools stop after the bones or the morphs).

Frames are MMD's 30 per second. Between two keys of a bone each channel (X,
Y, Z position and the rotation) follows the cubic Bézier stored on the
*later* key, control points (x1, y1), (x2, y2) in 0..127 at bytes 0, 4, 8,
12 (X), 16.. (Y), 32.. (Z), 48.. (rotation); rotations are slerped by the
curve's value. Before a bone's first key it holds that key, after its last
key the last.

Import (:func:`load_vmd_canonical_with_info`): the keys are sampled onto a
:class:`engine.formats.mmd.Rig` (the standard MMD skeleton, or a PMX/PMD model's),
leg IK is solved where the file drives the legs by 足ＩＫ (keys on 足ＩＫ or on
its parent 足IK親, and IK not switched off; a file with neither is FK, as such
files are meant), and each canonical joint takes the world rotation of its MMD bone
(:func:`engine.formats.mmd.rig_to_canonical`, the exact inverse of the export), root
travel scaled by the leg lengths. This is the retarget for MMD's skeleton:
the general BVH retargeter (:mod:`engine.motion.retarget`), which rebuilds the torso
from joint positions, was measured 9 cm off on the chest of a round trip,
where this mapping is exact. Keys on bones the rig lacks are ignored, as MMD
ignores them on a model without those bones; those on body bones are named in one
warning line (:func:`dropped_keys_warning`; fingers, eyes, hair and other extras are not); the semi-standard 足IK親 and 肩P are on every
rig that can carry them (:mod:`engine.formats.mmd`).

Bad files raise ``InputError`` naming the file (the table is
``docs/robustness/vmd.md``); a repair (a name not in Shift-JIS, a zero
quaternion read as no rotation) is a line in ``VmdData.warnings``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from engine.formats import mmd
from engine.motion import quat
from engine.messages import msg
from engine.errors import InputError
from engine.motion.skeleton import J

J_HEAD = J["Head"]

SIGNATURE = b"Vocaloid Motion Data 0002"
SIGNATURE_OLD = b"Vocaloid Motion Data file"
SIGNATURE_FAMILY = b"Vocaloid Motion Data "
FPS = 30.0
MAX_FRAME = int(FPS * 3600 * 2)  # two hours, the longest song Furitsuke takes
MAX_FILE_BYTES = 1 << 30
LINEAR_CURVE = (20, 20, 107, 107)

BONE_RECORD = np.dtype([("name", "S15"), ("frame", "<u4"), ("pos", "<f4", (3,)), ("rot", "<f4", (4,)),
                        ("interp", "u1", (64,))])
_FIXED = {"morph": 23, "camera": 61, "light": 28, "shadow": 9}


@dataclass
class BoneTrack:
    """One bone's keys, sorted by frame (a repeated frame keeps its last key).

    ``frames (K,)`` int, ``pos (K, 3)`` and ``rot (K, 4)`` in MMD's left-handed
    axes and units (xyzw), ``curves (K, 4, 4)`` the Bézier (x1, y1, x2, y2) of
    channels X, Y, Z, rotation into each key, 0..127.
    """

    frames: np.ndarray
    pos: np.ndarray
    rot: np.ndarray
    curves: np.ndarray


@dataclass
class VmdData:
    path: str | None
    model_name: str
    tracks: dict[str, BoneTrack]
    ik_records: list[tuple[int, dict[str, bool]]] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    @property
    def n_frames(self) -> int:
        """Frames from 0 to the last key, inclusive."""
        return 1 + max(int(t.frames[-1]) for t in self.tracks.values())

    def ik_enabled(self, name: str, n_frames: int) -> np.ndarray:
        """``(F,) bool``: whether the IK bone ``name`` is on at each frame (on until a record says off)."""
        on = np.ones(n_frames, bool)
        for frame, states in sorted(self.ik_records, key=lambda r: r[0]):
            if name in states and frame < n_frames:
                on[frame:] = states[name]
        return on

    def pose(self, rig: mmd.Rig) -> mmd.RigPose:
        """The rig's local pose at 30 fps, our axes, with leg IK solved where the file uses it."""
        F = self.n_frames
        rot = np.tile(quat.IDENTITY, (F, rig.n_bones, 1))
        trans = np.zeros((F, rig.n_bones, 3))
        for name, track in self.tracks.items():
            j = rig.index(name)
            if j is None:
                continue
            p, r = sample_track(track, F)
            trans[:, j] = mmd.from_mmd_position(p)
            rot[:, j] = mmd.from_mmd_rotation(r)
        pose = mmd.RigPose(rig=rig, rot=rot, trans=trans, fps=FPS)
        leg_on, toe_on = {}, {}
        for side, _ in mmd.SIDES:
            leg = mmd.leg_ik_name(side)
            # A file moving the foot target by 足IK親 alone drives the legs by IK too.
            keyed = leg in self.tracks or (mmd.leg_ik_parent_name(side) in self.tracks
                                           and rig.has(mmd.leg_ik_parent_name(side)))
            if keyed and rig.has(leg):
                leg_on[side] = self.ik_enabled(leg, F)
                toe_on[side] = self.ik_enabled(mmd.toe_ik_name(side), F)
        if leg_on:
            pose = mmd.solve_leg_ik(pose, leg_on, toe_on)
        return pose

    def dropped_keys(self, rig: mmd.Rig) -> dict[str, int]:
        """Keys per bone the file keys but ``rig`` lacks (ignored, as MMD ignores them), most keys first."""
        out = {n: len(t.frames) for n, t in self.tracks.items() if not rig.has(n)}
        return dict(sorted(out.items(), key=lambda kv: (-kv[1], kv[0])))


# Stems of the names of the bones that move an MMD humanoid's body (standard and semi-standard:
# 上半身3, 腰キャンセル, 腕捩, 手捩, 足D...). Keys on other bones a rig lacks (fingers 指, eyes 目,
# hair 髪, skirts, physics, 操作中心) are what most dances carry for a model's extras: ignored, as
# MMD ignores them, without a warning.
BODY_STEMS = ("全ての親", "センター", "グルーブ", "腰", "上半身", "下半身", "首", "頭", "肩", "腕", "ひじ",
              "手首", "手捩", "足", "ひざ", "つま先")


def is_body_bone(name: str) -> bool:
    """Whether a bone name is one of the body's (``BODY_STEMS``; a finger 指 never is)."""
    return "指" not in name and any(stem in name for stem in BODY_STEMS)


def dropped_keys_warning(path, dropped: dict[str, int], shown: int = 12):
    """One line naming the body bones whose keys were ignored and how many keys (None when none
    were: keys on fingers, eyes, hair and other extras are ignored without a word)."""
    dropped = {n: k for n, k in dropped.items() if is_body_bone(n)}
    if not dropped:
        return None
    names = [f"{n} ({k})" for n, k in list(dropped.items())[:shown]]
    if len(dropped) > shown:
        names.append(msg("vmd.dropped_more", "{count} more", count=len(dropped) - shown))
    return msg("vmd.dropped_bones", "{path}: {keys} key(s) on {count} body bone(s) that the skeleton it is read on "
               "lacks were ignored (as MMD ignores keys for bones a model lacks): {bones}", path=path,
               keys=sum(dropped.values()), count=len(dropped), bones=", ".join(names))


# ---------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------
def _decode(raw: bytes) -> tuple[str, bool]:
    raw = raw.split(b"\0", 1)[0]
    try:
        return raw.decode("cp932"), True
    except UnicodeDecodeError:
        return raw.decode("cp932", errors="replace"), False


def read_vmd(path) -> VmdData:
    """Parse the VMD file at ``path``; ``InputError`` naming it for anything unusable."""
    p = Path(path)
    try:
        if p.is_dir():
            raise InputError(path, msg("vmd.folder", "is a folder, not a VMD file"))
        if p.stat().st_size > MAX_FILE_BYTES:
            raise InputError(path, msg("vmd.too_large", "too large for a VMD motion (over 1 GiB)"))
        data = p.read_bytes()
    except FileNotFoundError:
        raise InputError(path, msg("vmd.not_found", "no such file")) from None
    except InputError:
        raise
    except OSError as err:
        raise InputError(path, msg("vmd.cannot_read", "cannot be read: {reason}",
                                   reason=err.strerror or err)) from None
    return parse_vmd(data, path)


def parse_vmd(data: bytes, path=None) -> VmdData:
    """:func:`read_vmd` on bytes already read."""
    if not data:
        raise InputError(path, msg("vmd.empty", "the file is empty"))
    if data[:len(SIGNATURE)] == SIGNATURE:
        name_len = 20
    elif data[:len(SIGNATURE_OLD)] == SIGNATURE_OLD:
        name_len = 10
    elif data.startswith(SIGNATURE_FAMILY):
        # A VMD of another version: say so, rather than "not a VMD file". MMD, mmd_tools and
        # three.js's mmd-parser all read only 0002 (this reader also takes the older "file" header).
        raw = data[len(SIGNATURE_FAMILY):30].split(b"\0", 1)[0]
        version = "".join(chr(b) if 32 <= b < 127 else "?" for b in raw)  # kept on one line
        raise InputError(path, msg("vmd.version", "unknown VMD version '{version}' (this reader knows 0002 and the "
                                   "older 'file' header)", version=version))
    else:
        raise InputError(path, msg("vmd.signature", "not a VMD file (it does not start with 'Vocaloid Motion Data')"))
    pos = 30 + name_len
    if len(data) < pos + 4:
        raise InputError(path, msg("vmd.header_cut", "truncated VMD: it ends inside the header, before any bone keys"))
    warnings: list[str] = []
    model, ok = _decode(data[30:pos])
    n = int.from_bytes(data[pos:pos + 4], "little")
    pos += 4
    room = (len(data) - pos) // BONE_RECORD.itemsize
    if n > room:
        raise InputError(path, msg("vmd.bones_cut", "truncated VMD: the header counts {count} bone keys but the file "
                                   "holds only {room}", count=n, room=room))
    if n == 0:
        raise InputError(path, msg("vmd.no_bones", "has no bone keys (a facial, camera or light motion, not a dance)"))
    rec = np.frombuffer(data, dtype=BONE_RECORD, count=n, offset=pos)
    pos += n * BONE_RECORD.itemsize
    counts = {"bone": n}
    ik_records: list[tuple[int, dict[str, bool]]] = []
    for section in ("morph", "camera", "light", "shadow"):
        if pos == len(data):
            break
        if len(data) - pos < 4:
            raise InputError(path, msg("vmd.count_cut", "truncated VMD: it ends inside the {section} count",
                                       section=section))
        c = int.from_bytes(data[pos:pos + 4], "little")
        pos += 4
        size = c * _FIXED[section]
        if size > len(data) - pos:
            raise InputError(path, msg("vmd.section_cut", "truncated VMD: the {section} section counts {count} records "
                                       "but the file ends first", section=section, count=c))
        counts[section] = c
        pos += size
    if pos < len(data):
        ik_records, pos = _ik_section(data, pos, path)
    tracks = _tracks(rec, path, warnings)
    if not ok:
        warnings.append(msg("vmd.model_name", "{path}: the model name is not Shift-JIS; unreadable characters were "
                            "replaced", path=path))
    known = [n for n in tracks if n in mmd.KNOWN_BONES]
    if not known:
        sample = ", ".join(list(tracks)[:8])
        raise InputError(path, msg("vmd.no_standard_bones", "none of its bone keys are on the standard MMD bones "
                                   "(its bones: {bones})", bones=sample))
    return VmdData(path=None if path is None else str(path), model_name=model, tracks=tracks,
                   ik_records=ik_records, counts=counts, warnings=warnings)


def _ik_section(data: bytes, pos: int, path):
    end = len(data)
    if end - pos < 4:
        return [], end  # stray trailing bytes after the shadow section: nothing to read
    c = int.from_bytes(data[pos:pos + 4], "little")
    pos += 4
    out = []
    for _ in range(c):
        if end - pos < 9:
            raise InputError(path, msg("vmd.ik_cut", "truncated VMD: it ends inside the IK records"))
        frame = int.from_bytes(data[pos:pos + 4], "little")
        k = int.from_bytes(data[pos + 5:pos + 9], "little")
        pos += 9
        if k * 21 > end - pos:
            raise InputError(path, msg("vmd.ik_cut", "truncated VMD: it ends inside the IK records"))
        states = {}
        for i in range(k):
            name, _ = _decode(data[pos:pos + 20])
            states[_ik_width(name)] = bool(data[pos + 20])
            pos += 21
        out.append((frame, states))
    return out, pos


_ik_width = mmd.spelled_as_standard


def _tracks(rec: np.ndarray, path, warnings) -> dict[str, BoneTrack]:
    frames = rec["frame"].astype(np.int64)
    pos = rec["pos"].astype(np.float64)
    rot = rec["rot"].astype(np.float64)
    bad = ~(np.isfinite(pos).all(axis=1) & np.isfinite(rot).all(axis=1))
    names_raw = rec["name"]
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(path, msg("vmd.key_not_finite", "bone key {key} ({bone}, frame {frame}) has a value that "
                                   "is not a finite number", key=i, bone=_decode(names_raw[i])[0], frame=frames[i]))
    if np.abs(pos).max(initial=0) > 1e6:
        i = int(np.argmax(np.abs(pos).max(axis=1)))
        raise InputError(path, msg("vmd.key_far", "bone key {key} ({bone}, frame {frame}) moves {units:.3g} units, "
                                   "beyond any stage (limit 1e6)", key=i, bone=_decode(names_raw[i])[0],
                                   frame=frames[i], units=np.abs(pos[i]).max()))
    if frames.max() > MAX_FRAME:
        i = int(np.argmax(frames))
        raise InputError(path, msg("vmd.key_late", "bone key {key} ({bone}) is at frame {frame}, beyond two hours "
                                   "at 30 fps (frame {limit})", key=i, bone=_decode(names_raw[i])[0],
                                   frame=frames[i], limit=MAX_FRAME))
    norm = np.linalg.norm(rot, axis=1)
    zero = norm < 1e-8
    if zero.any():
        warnings.append(msg("vmd.zero_rotation", "{path}: {count} bone key(s) have a zero rotation; read as no "
                            "rotation", path=path, count=int(zero.sum())))
        rot[zero] = quat.IDENTITY
        norm[zero] = 1.0
    rot /= norm[:, None]
    interp = rec["interp"]
    curves = np.stack([interp[:, 16 * c:16 * c + 16:4] for c in range(4)], axis=1).astype(np.float64)
    out: dict[str, BoneTrack] = {}
    undecodable = 0
    uniq, inverse = np.unique(names_raw, return_inverse=True)
    for u, raw in enumerate(uniq):
        name, ok = _decode(raw)
        undecodable += not ok
        name = _ik_width(name)
        sel = np.nonzero(inverse == u)[0]
        order = sel[np.argsort(frames[sel], kind="stable")]
        f = frames[order]
        last = np.append(f[1:] != f[:-1], True)  # of keys on one frame, the last in the file wins
        keep = order[last]
        if name in out:  # two raw names decoding alike: merge
            t = out[name]
            keep_f = np.concatenate([t.frames, frames[keep]])
            idx = np.argsort(keep_f, kind="stable")
            out[name] = BoneTrack(keep_f[idx], np.concatenate([t.pos, pos[keep]])[idx],
                                  np.concatenate([t.rot, rot[keep]])[idx],
                                  np.concatenate([t.curves, curves[keep]])[idx])
            continue
        out[name] = BoneTrack(frames=frames[keep], pos=pos[keep], rot=rot[keep], curves=curves[keep])
    if undecodable:
        warnings.append(msg("vmd.bone_names", "{path}: {count} bone name(s) are not Shift-JIS; unreadable "
                            "characters were replaced", path=path, count=undecodable))
    return out


# ---------------------------------------------------------------------------
# Sampling
# ---------------------------------------------------------------------------
def bezier_factor(curve, t):
    """MMD's easing: y at ``x = t`` on the Bézier (0,0), (x1,y1)/127, (x2,y2)/127, (1,1).

    ``curve (..., 4)`` (x1, y1, x2, y2); ``t (...)`` in [0, 1]. Solved by
    bisection on x (monotonic because the control x are within [0, 1]).
    """
    c = np.asarray(curve, dtype=np.float64) / 127.0
    x1, y1, x2, y2 = c[..., 0], c[..., 1], c[..., 2], c[..., 3]
    t = np.asarray(t, dtype=np.float64)
    lo, hi = np.zeros_like(t), np.ones_like(t)

    def bez(a, b, s):
        u = 1.0 - s
        return 3 * u * u * s * a + 3 * u * s * s * b + s ** 3

    for _ in range(40):
        mid = 0.5 * (lo + hi)
        below = bez(x1, x2, mid) < t
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    return bez(y1, y2, 0.5 * (lo + hi))


def sample_track(track: BoneTrack, n_frames: int):
    """Position ``(F, 3)`` and rotation ``(F, 4)`` of a track at frames 0..F-1 (MMD axes)."""
    f = np.arange(n_frames)
    k = np.searchsorted(track.frames, f, side="right") - 1
    K = len(track.frames)
    before = k < 0
    k = np.clip(k, 0, K - 1)
    k1 = np.minimum(k + 1, K - 1)
    span = (track.frames[k1] - track.frames[k]).astype(np.float64)
    t = np.where(span > 0, (f - track.frames[k]) / np.where(span > 0, span, 1.0), 0.0)
    t = np.where(before, 0.0, np.clip(t, 0.0, 1.0))
    curves = track.curves[k1]  # the curve into the later key
    linear = np.all(curves == np.array(LINEAR_CURVE, float), axis=-1)
    w = np.repeat(t[:, None], 4, axis=1)
    curved = ~linear & (t[:, None] > 0) & (t[:, None] < 1)
    if curved.any():  # the Bézier solve only where a curve is not the straight line
        w[curved] = bezier_factor(curves[curved], np.broadcast_to(t[:, None], w.shape)[curved])
    p = track.pos[k] + (track.pos[k1] - track.pos[k]) * w[:, :3]
    r = quat.slerp(track.rot[k], track.rot[k1], w[:, 3])
    return p, r


# ---------------------------------------------------------------------------
# Import
# ---------------------------------------------------------------------------
def vmd_pose(path, model=None, *, arm_angle: float = mmd.DEFAULT_ARM_ANGLE):
    """``(RigPose, VmdData)``: the VMD file at ``path`` played on the standard rig or ``model``'s.

    ``data.warnings`` gains one line naming the keyed bones the rig lacks (their keys are ignored).
    """
    data = read_vmd(path)
    rig = mmd.rig_from_model(model) if model is not None else mmd.standard_rig(arm_angle)
    warning = dropped_keys_warning(path, data.dropped_keys(rig))
    if warning:
        data.warnings.append(warning)
    return data.pose(rig), data


def load_vmd_canonical_with_info(path, model=None, *, arm_angle: float = mmd.DEFAULT_ARM_ANGLE):
    """``(Motion, RetargetInfo)``: the VMD dance at ``path`` on the canonical humanoid, 30 fps.

    ``model``: a PMX/PMD whose bone positions replace the standard rig's.
    ``info.warnings``: what reading repaired. Raises only ``InputError``.
    """
    from engine.motion.retarget import RetargetInfo
    from engine.motion.skeleton import KEY_JOINTS

    try:
        pose, data = vmd_pose(path, model, arm_angle=arm_angle)
        pos, wrot = mmd.rig_fk(pose)
        motion = mmd.rig_to_canonical(pose.rig, pos, wrot, FPS)
    except InputError:
        raise
    except MemoryError:
        raise InputError(path, msg("vmd.too_large_memory", "too large to import in the memory available")) from None
    if not (np.isfinite(motion.root_pos).all() and np.isfinite(motion.local_rot).all()):
        raise InputError(path, msg("vmd.degenerate", "cannot be imported: its motion is degenerate (a value that is "
                                   "not a finite number)"))
    scale = mmd.CANONICAL_LEG / pose.rig.leg_length() * mmd.MMD_UNIT
    head = motion.world_positions()[:, J_HEAD, 1]
    info = RetargetInfo(up_axis="+Y", scale=scale, source_leg=pose.rig.leg_length() / mmd.MMD_UNIT,
                        source_height=float(np.percentile(head, 95)) / scale, canonical_height=float(np.percentile(head, 95)),
                        key_joints={r: mmd.CANONICAL_TO_BONE[c] for r, c in KEY_JOINTS.items()})
    info.warnings = list(data.warnings)
    return motion, info
def load_vmd_canonical(path, model=None):
    return load_vmd_canonical_with_info(path, model)[0]
