"""BVH read and write. Euler angles exist only here, each joint in its own order.

Reading accepts what real exporters write: any channel count and order per
joint (3 or 6, mixed orders in one file), End Sites, CRLF/tabs/blank lines,
joint names with spaces and zero-length bones. A joint's position channels
*replace* its OFFSET (the convention of Blender's importer and of the Bandai
Namco files, whose position channels repeat the offsets of every joint but the
travelling one).

Rotations are returned as xyzw quaternions (:mod:`engine.quat`). A channel
order such as ``Zrotation Xrotation Yrotation`` means ``R = Rz @ Rx @ Ry``,
which is scipy's intrinsic ``from_euler("ZXY", [z, x, y])``.
"""
from __future__ import annotations

import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from . import quat
from .errors import InputError
from .skeleton import Motion, Skeleton, forward_kinematics
from .atomic import replacing

_ROT = {"Xrotation": "X", "Yrotation": "Y", "Zrotation": "Z"}
_POS = {"Xposition": 0, "Yposition": 1, "Zposition": 2}


@dataclass
class BvhData:
    """A parsed BVH file.

    - ``motion``: source skeleton, units and axes; ``root_pos (F, 3)`` is the
      root's position channels, ``local_rot (F, J, 4)`` xyzw.
    - ``channels``: per joint, the channel names in file order.
    - ``local_pos``: ``(F, J, 3)`` per-joint translation in the parent's frame
      (the offset, replaced by the position channels where a joint has them),
      or None when no joint but the root has position channels. Forward
      kinematics must use it when present (:meth:`fk`).
    """

    motion: Motion
    channels: list[tuple[str, ...]]
    path: str | None
    local_pos: np.ndarray | None = None

    def fk(self, joints=None):
        """World positions ``(F, J, 3)`` and rotations ``(F, J, 4)``, honouring ``local_pos``.

        ``joints``: optional iterable of joint indices that are needed; only
        they and their ancestors are computed (others are left as NaN).
        """
        return forward_kinematics(self.motion.skeleton, self.motion.root_pos, self.motion.local_rot,
                                  self.local_pos, joints=joints)

    def world_positions(self) -> np.ndarray:
        return self.fk()[0]

    def end_site_positions(self, pos=None, rot=None) -> dict[int, np.ndarray]:
        """World position ``(F, 3)`` of each joint's End Site, keyed by joint index."""
        if pos is None or rot is None:
            pos, rot = self.fk()
        return {j: pos[:, j] + quat.apply(rot[:, j], off) for j, off in self.motion.skeleton.end_sites.items()}


def _cmul(a, b):
    """Hamilton product on component tuples ``(x, y, z, w)``; a component may be None (zero)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b

    def lin(*terms):
        out = None
        for sign, u, v in terms:
            if u is None or v is None:
                continue
            t = u * v
            out = (t if sign > 0 else -t) if out is None else (out + t if sign > 0 else out - t)
        return out

    return (
        lin((1, aw, bx), (1, ax, bw), (1, ay, bz), (-1, az, by)),
        lin((1, aw, by), (-1, ax, bz), (1, ay, bw), (1, az, bx)),
        lin((1, aw, bz), (1, ax, by), (-1, ay, bx), (1, az, bw)),
        lin((1, aw, bw), (-1, ax, bx), (-1, ay, by), (-1, az, bz)),
    )


# ---------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------
def _float(tok: str, path, lineno: int, what: str) -> float:
    try:
        return float(tok)
    except ValueError:
        raise InputError(path, f"line {lineno}: {what}: {tok!r} is not a number") from None


def _parse_header(lines: list[str], path):
    """Returns (names, parents, offsets, channels, end_sites, motion_line_index)."""
    names: list[str] = []
    parents: list[int] = []
    offsets: list[tuple[float, float, float]] = []
    channels: list[tuple[str, ...]] = []
    end_sites: dict[int, np.ndarray] = {}
    stack: list[int] = []  # open joint blocks; -2 marks an End Site block
    pending: int | None = None  # joint (or -2) declared, waiting for its "{"
    seen_root = False
    i = 0
    n = len(lines)
    while i < n:
        lineno = i + 1
        line = lines[i].strip()
        i += 1
        if not line:
            continue
        # Braces may share a line with other words; peel them off.
        while line.startswith("{") or line.startswith("}"):
            if line[0] == "{":
                if pending is None:
                    raise InputError(path, f"line {lineno}: '{{' without a joint before it")
                stack.append(pending)
                pending = None
            else:
                if not stack:
                    raise InputError(path, f"line {lineno}: '}}' closes nothing")
                stack.pop()
            line = line[1:].strip()
        if not line:
            continue
        opens = line.endswith("{")
        if opens:
            line = line[:-1].strip()
        parts = line.split(None, 1)
        word, rest = parts[0], (parts[1].strip() if len(parts) > 1 else "")
        up = word.upper()
        if up == "HIERARCHY":
            pass
        elif up in ("ROOT", "JOINT"):
            if up == "ROOT":
                if seen_root:
                    raise InputError(path, f"line {lineno}: a second ROOT (only one skeleton per file is supported)")
                seen_root = True
            elif not stack:
                raise InputError(path, f"line {lineno}: JOINT outside the ROOT block")
            if not rest:
                raise InputError(path, f"line {lineno}: {word} without a name")
            parent = -1
            if stack:
                if stack[-1] == -2:
                    raise InputError(path, f"line {lineno}: JOINT inside an End Site")
                parent = stack[-1]
            names.append(rest)
            parents.append(parent)
            offsets.append((0.0, 0.0, 0.0))
            channels.append(())
            pending = len(names) - 1
        elif up == "END":
            if not stack or stack[-1] == -2:
                raise InputError(path, f"line {lineno}: End Site outside a joint")
            pending = -2
            end_owner = stack[-1]
        elif up == "OFFSET":
            vals = rest.split()
            if len(vals) != 3:
                raise InputError(path, f"line {lineno}: OFFSET needs 3 numbers, got {len(vals)}")
            off = tuple(_float(v, path, lineno, "OFFSET") for v in vals)
            owner = pending if pending is not None else (stack[-1] if stack else None)
            if owner is None:
                raise InputError(path, f"line {lineno}: OFFSET outside a joint")
            if owner == -2:
                end_sites.setdefault(end_owner, np.array(off))
            else:
                offsets[owner] = off
        elif up == "CHANNELS":
            vals = rest.split()
            owner = pending if pending is not None else (stack[-1] if stack else None)
            if owner is None or owner == -2:
                raise InputError(path, f"line {lineno}: CHANNELS outside a joint")
            if not vals:
                raise InputError(path, f"line {lineno}: CHANNELS without a count")
            try:
                count = int(vals[0])
            except ValueError:
                raise InputError(path, f"line {lineno}: CHANNELS count {vals[0]!r} is not a whole number") from None
            chans = tuple(vals[1:])
            if len(chans) != count:
                raise InputError(path, f"line {lineno}: CHANNELS says {count} but lists {len(chans)}")
            for c in chans:
                if c not in _ROT and c not in _POS:
                    raise InputError(path, f"line {lineno}: unknown channel {c!r}")
            if len(set(chans)) != len(chans):
                raise InputError(path, f"line {lineno}: a channel is listed twice")
            channels[owner] = chans
        elif up == "MOTION":
            if stack or pending is not None:
                raise InputError(path, f"line {lineno}: MOTION before the hierarchy is closed (unbalanced braces)")
            if not names:
                raise InputError(path, f"line {lineno}: no ROOT joint before MOTION")
            return names, parents, offsets, channels, end_sites, i
        else:
            raise InputError(path, f"line {lineno}: unexpected {word!r} in the hierarchy")
        if opens:
            if pending is None:
                raise InputError(path, f"line {lineno}: '{{' without a joint before it")
            stack.append(pending)
            pending = None
    if not names:
        raise InputError(path, "not a BVH file (no HIERARCHY/ROOT found)")
    raise InputError(path, "no MOTION section (file truncated?)")


_NUM_LINE = re.compile(r"\s*(frames|frame\s*time)\s*:\s*(\S+)", re.IGNORECASE)


def _locate_bad_data(path, body_lines: list[str], first_lineno: int, n_ch: int, n_frames: int) -> str:
    """Slow path for an error message: find the first data line that is wrong."""
    frame = 0
    for k, line in enumerate(body_lines):
        toks = line.split()
        if not toks:
            continue
        lineno = first_lineno + k
        for t in toks:
            try:
                float(t)
            except ValueError:
                return f"line {lineno}: {t!r} is not a number"
        if len(toks) != n_ch:
            return f"line {lineno}: frame {frame} has {len(toks)} values, the hierarchy declares {n_ch} channels"
        frame += 1
    if frame < n_frames:
        return f"header says {n_frames} frames but the data has only {frame} (file truncated?)"
    return f"header says {n_frames} frames but the data has {frame}"


def _decode(raw: bytes) -> str:
    """The motion block is ASCII; joint names may be UTF-8 or, from MMD tools, Shift-JIS."""
    for enc in ("utf-8-sig", "cp932"):
        try:
            return raw.decode(enc)
        except UnicodeDecodeError:
            pass
    return raw.decode("latin-1")


def read_bvh(path) -> BvhData:
    """Read a BVH file into a :class:`BvhData` (source units and axes)."""
    path = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as e:
        raise InputError(path, f"cannot read: {e.strerror or e}") from None
    text = _decode(raw)
    m = re.search(r"^[ \t]*MOTION\b", text, re.MULTILINE)
    if m is None:
        if "HIERARCHY" not in text[:4096].upper():
            raise InputError(path, "not a BVH file (no HIERARCHY section)")
        raise InputError(path, "no MOTION section (file truncated?)")
    head_text = text[: m.end()]
    head_lines = head_text.splitlines()
    names, parents, offsets, channels, end_sites, _ = _parse_header(head_lines, path)
    motion_lineno = len(head_lines)

    # "Frames:" and "Frame Time:" follow MOTION, then one line per frame.
    rest = text[m.end():]
    values = {}
    pos = 0
    lineno = motion_lineno - 1  # the first piece read is the rest of the MOTION line itself
    while len(values) < 2:
        nl = rest.find("\n", pos)
        line = rest[pos:] if nl < 0 else rest[pos:nl]
        lineno += 1
        if nl < 0 and not line.strip():
            raise InputError(path, f"line {lineno}: missing 'Frames:' / 'Frame Time:' after MOTION")
        pos = len(rest) if nl < 0 else nl + 1
        if not line.strip():
            continue
        mm = _NUM_LINE.match(line)
        if mm is None:
            raise InputError(path, f"line {lineno}: expected 'Frames:' or 'Frame Time:', got {line.strip()[:40]!r}")
        key = "frames" if mm.group(1).lower() == "frames" else "time"
        values[key] = (_float(mm.group(2), path, lineno, mm.group(1)), lineno)
    n_frames_f, fl = values["frames"]
    frame_time, tl = values["time"]
    if n_frames_f != int(n_frames_f) or n_frames_f < 1:
        raise InputError(path, f"line {fl}: Frames must be a whole number ≥ 1, got {n_frames_f:g}")
    if not (frame_time > 0 and np.isfinite(frame_time)):
        raise InputError(path, f"line {tl}: Frame Time must be positive, got {frame_time:g}")
    n_frames = int(n_frames_f)
    n_ch = sum(len(c) for c in channels)
    body = rest[pos:]
    try:
        data = np.fromstring(body, dtype=np.float64, sep=" ")  # one C call for the whole block
        ok = data.size == n_frames * n_ch
        if not ok and n_ch and data.size > n_frames * n_ch and data.size % n_ch == 0:
            # More whole frames than "Frames:" says: keep them all, as Blender does.
            n_frames, ok = data.size // n_ch, True
    except ValueError:
        ok = False
    if not ok:
        raise InputError(path, _locate_bad_data(path, body.splitlines(), lineno + 1, n_ch, n_frames))
    if not np.all(np.isfinite(data)):
        bad = int(np.argmax(~np.isfinite(data)))
        raise InputError(path, f"line {lineno + 1 + bad // max(n_ch, 1)}: a value is not finite")
    data = data.reshape(n_frames, n_ch)

    skeleton = Skeleton(names=tuple(names), parents=np.array(parents), offsets=np.array(offsets), end_sites=end_sites)
    fps = 1.0 / frame_time
    # "0.008333" is 120.005 fps: exporters round the frame time to a few digits.
    if abs(fps - round(fps)) < 1e-4 * fps:
        fps = float(round(fps))
    motion, local_pos = _channels_to_motion(skeleton, channels, data, fps)
    return BvhData(motion=motion, channels=channels, path=path, local_pos=local_pos)


def euler_to_quat(order: str, degrees: np.ndarray) -> np.ndarray:
    """Intrinsic Euler angles ``(..., n)`` in degrees, axes ``order`` (e.g. "ZXY") -> xyzw ``(..., 4)``.

    Same result as ``Rotation.from_euler(order, ..., degrees=True)`` (tested),
    written out because it is the parser's hot loop and scipy's general
    routine is several times slower on a hundred thousand rotations.
    """
    half = np.radians(np.asarray(degrees, dtype=np.float64)) * 0.5
    out = _euler_components(order, [half[..., k] for k in range(len(order))])
    zero = np.zeros(half.shape[:-1])
    return np.stack([zero if c is None else c for c in out], axis=-1)


def _euler_components(order, halves):
    """Quaternion components (x, y, z, w) (None = 0) from half-angles in radians, one array per axis."""
    out = None
    for axis, h in zip(order, halves):
        e = [None, None, None, np.cos(h)]
        e["XYZ".index(axis)] = np.sin(h)
        out = tuple(e) if out is None else _cmul(out, tuple(e))  # intrinsic: later axes apply in the rotated frame
    return out


def _channels_to_motion(skeleton: Skeleton, channels, data: np.ndarray, fps: float):
    F = data.shape[0]
    J = skeleton.n_joints
    # Built joint- and component-major (J, 4, F) so the trigonometry and products run
    # over contiguous rows; handed out as the usual (F, J, 4).
    rot_t = np.zeros((J, 4, F))
    rot_t[:, 3] = 1.0
    root_pos = np.tile(skeleton.offsets[0], (F, 1))
    local_pos = None
    # Group joints by rotation order so each order is one vectorised scipy call.
    by_order: dict[str, list[tuple[int, list[int]]]] = {}
    col = 0
    for j, chans in enumerate(channels):
        rot_cols, order = [], ""
        for k, c in enumerate(chans):
            if c in _ROT:
                rot_cols.append(col + k)
                order += _ROT[c]
            else:
                axis = _POS[c]
                if j == 0:
                    root_pos[:, axis] = data[:, col + k]
                else:
                    if local_pos is None:
                        local_pos = np.broadcast_to(skeleton.offsets, (F, J, 3)).copy()
                    local_pos[:, j, axis] = data[:, col + k]
        if order:
            by_order.setdefault(order, []).append((j, rot_cols))
        col += len(chans)
    data_t = None
    for order, items in by_order.items():
        if data_t is None:
            data_t = np.radians(data.T) * 0.5  # (C, F) half-angles, contiguous per channel
        idx = [j for j, _ in items]
        cols = np.array([c for _, c in items])  # (k, n)
        comps = _euler_components(order, [data_t[cols[:, a]] for a in range(len(order))])
        for c, comp in enumerate(comps):
            rot_t[idx, c] = 0.0 if comp is None else comp
    local_rot = np.ascontiguousarray(rot_t.transpose(2, 0, 1))
    if local_pos is not None:
        local_pos[:, 0] = root_pos
    return Motion(skeleton=skeleton, root_pos=root_pos, local_rot=local_rot, fps=fps), local_pos


# ---------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------
_AXIS_CH = {"X": "Xrotation", "Y": "Yrotation", "Z": "Zrotation"}


def write_bvh(path, motion, *, scale: float = 1.0, rotation_order: str = "ZXY", end_sites: bool = True) -> None:
    """Write ``motion`` (a :class:`Motion` or a :class:`BvhData`) as a standard BVH file.

    Root: 6 channels (``Xposition Yposition Zposition`` + rotations), other
    joints 3 rotation channels in ``rotation_order`` (intrinsic, e.g. "ZXY").
    A :class:`BvhData` whose non-root joints carry moving translations (e.g.
    Bandai Namco's ``Hips``) keeps 6 channels on exactly those joints, so the
    world positions survive. ``scale`` multiplies every length (100 writes
    centimetres from metres). Leaf joints get an End Site (the skeleton's own,
    else zero length) when ``end_sites``. The file is written atomically.
    """
    local_pos = None
    if isinstance(motion, BvhData):
        local_pos = motion.local_pos
        motion = motion.motion
    order = rotation_order.upper()
    if sorted(order) != ["X", "Y", "Z"]:
        raise ValueError(f"rotation_order must be a permutation of XYZ, got {rotation_order!r}")
    sk = motion.skeleton
    F, J = motion.n_frames, sk.n_joints
    offsets = sk.offsets * scale
    moving = np.zeros(J, dtype=bool)
    if local_pos is not None:
        spread = np.ptp(local_pos, axis=0).max(axis=-1) if F > 1 else np.zeros(J)
        off_diff = np.abs(local_pos[0] - sk.offsets).max(axis=-1)
        moving = (spread > 1e-9 * max(1.0, np.abs(sk.offsets).max())) | (off_diff > 1e-9 * max(1.0, np.abs(sk.offsets).max()))
        moving[0] = False
        offsets = offsets.copy()
    rot_ch = " ".join(_AXIS_CH[a] for a in order)
    children = [[] for _ in range(J)]
    for j in range(1, J):
        children[sk.parents[j]].append(j)

    out: list[str] = ["HIERARCHY"]

    def fmt3(v):
        return " ".join(f"{x:.6f}" for x in v)

    def emit(j, depth):
        ind = "\t" * depth
        out.append(f"{ind}{'ROOT' if j == 0 else 'JOINT'} {sk.names[j]}")
        out.append(f"{ind}{{")
        out.append(f"{ind}\tOFFSET {fmt3(offsets[j])}")
        if j == 0 or moving[j]:
            out.append(f"{ind}\tCHANNELS 6 Xposition Yposition Zposition {rot_ch}")
        else:
            out.append(f"{ind}\tCHANNELS 3 {rot_ch}")
        for c in children[j]:
            emit(c, depth + 1)
        if not children[j] and end_sites:
            end = sk.end_sites.get(j, np.zeros(3)) * scale
            out.append(f"{ind}\tEnd Site")
            out.append(f"{ind}\t{{")
            out.append(f"{ind}\t\tOFFSET {fmt3(end)}")
            out.append(f"{ind}\t}}")
        out.append(f"{ind}}}")

    import sys
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old, 4 * J + 100))
    try:
        emit(0, 0)
    finally:
        sys.setrecursionlimit(old)
    out.append("MOTION")
    out.append(f"Frames: {F}")
    out.append(f"Frame Time: {1.0 / motion.fps:.8f}")

    # Euler angles for all joints at once, in the DFS order of the hierarchy.
    dfs: list[int] = []
    st = [0]
    while st:
        j = st.pop()
        dfs.append(j)
        st.extend(reversed(children[j]))
    q = quat.normalize(motion.local_rot[:, dfs].reshape(-1, 4))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gimbal lock: the angles are still a valid decomposition
        eul = Rotation.from_quat(q).as_euler(order, degrees=True).reshape(F, len(dfs), 3)
    # Each angle alone is 360°-periodic: unwrap so importers that interpolate see no jumps.
    eul = np.unwrap(eul, axis=0, period=360.0)
    cols = []
    for k, j in enumerate(dfs):
        if j == 0:
            cols.append(motion.root_pos * scale)
        elif moving[j]:
            cols.append(local_pos[:, j] * scale)
        cols.append(eul[:, k])
    table = np.concatenate(cols, axis=1)
    _atomic_write_text(path, "\n".join(out) + "\n", table)


def _atomic_write_text(path, header: str, table: np.ndarray) -> None:
    with replacing(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(header)
        np.savetxt(fh, table, fmt="%.6f", delimiter=" ")
