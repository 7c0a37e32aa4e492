"""BVH read and write. Euler angles exist only here, each joint in its own order.

Reading accepts what real exporters write: any channel count and order per
joint (0 to 6, mixed orders in one file; channel names in any letter case),
End Sites, CRLF, CR-only or LF line ends, tabs, blank lines, joint names with
spaces and zero-length bones. A joint's position channels *replace* its OFFSET
(the convention of Blender's importer and of the Bandai Namco files, whose
position channels repeat the offsets of every joint but the travelling one).

Rotations are returned as xyzw quaternions (:mod:`engine.motion.quat`). A channel
order such as ``Zrotation Xrotation Yrotation`` means ``R = Rz @ Rx @ Ry``,
which is scipy's intrinsic ``from_euler("ZXY", [z, x, y])``.

What a bad file gets (the table with one test per row is
``docs/robustness/bvh.md``). :func:`read_bvh` raises only
:class:`~engine.errors.InputError` (file named, line number where there is
one); nothing else escapes, whatever the bytes.

- **Refused**: an empty or blank file, a folder, a device or pipe, a file
  over 1 GiB, binary garbage (no ``HIERARCHY``); a hierarchy cut short (no
  ``MOTION``), unbalanced braces, a joint without its ``{`` block, an unknown
  channel name, a channel listed twice, a ``CHANNELS`` count outside 0-6 or
  not matching the names listed, no channels at all; ``Frames:`` missing, not
  a whole number, or 0; ``Frame Time`` outside 0.0001-10 s (0, negative,
  NaN included); a value that is not a number, NaN or infinite, or beyond
  ±1e9 (an OFFSET or a motion value); a line with the wrong number of values;
  **fewer frames than** ``Frames:`` **says, or a last frame cut mid-line**
  (a truncated file: what is missing is unknown, so nothing is guessed);
  anything after the data that is not a frame; more than 50 million
  joint-frames (frames × joints) or 200,000 joints (the arrays and the
  hierarchy would not fit in memory).
  A header's frame count is never used to size anything: a file claiming
  10^9 frames costs what its bytes cost.
- **Repaired, with a warning** (``BvhData.warnings``, one line each naming the
  file; :func:`engine.formats.takes.load_canonical_with_info` passes them on in
  ``RetargetInfo.warnings``): more whole frames than ``Frames:`` says (all are
  kept, as Blender does); joint names that are neither UTF-8 nor Shift-JIS
  (read as Windows-1252, else Latin-1, so nothing is lost but the spelling
  may be wrong).
- **Read as is**: Shift-JIS names (MMD), UTF-16 files with a byte-order mark,
  duplicate joint names (joints are told apart by their place in the
  hierarchy; retargeting picks key joints by hierarchy too), hierarchies of
  any depth (nothing here recurses), a ``CHANNELS 0`` joint (it keeps its
  rest pose).
"""
from __future__ import annotations

import re
import stat
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from engine.motion import quat
from engine.messages import msg
from engine.errors import InputError
from engine.motion.skeleton import Motion, Skeleton, forward_kinematics
from engine.atomic import replacing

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
    - ``warnings``: what was repaired while reading, one line each naming the
      file (e.g. more frames than the header says); empty for a clean file.
    """

    motion: Motion
    channels: list[tuple[str, ...]]
    path: str | None
    local_pos: np.ndarray | None = None
    warnings: list[str] = field(default_factory=list)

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
_MAX_FILE_BYTES = 1 << 30  # the text, its decoded copy and the numbers must fit in memory together
_MAX_JOINT_FRAMES = 50_000_000  # frames x joints; ~1.6 GB per (F, J, 4) float64 array
_MAX_JOINTS = 200_000  # real skeletons have a few hundred; each joint costs ~300 bytes of Python objects
_MAX_ABS = 1e9  # no length or angle in a real take comes near this; 1e308 would overflow FK
_FRAME_TIME = (1e-4, 10.0)  # seconds: 10000 fps down to one frame per 10 s
_CHANNEL_NAMES = {c.lower(): c for c in (*_ROT, *_POS)}
_WS = re.compile(r"[ \t\r\v\f]+")  # the whitespace numpy's parser skips


def _clip(text: str, n: int = 40) -> str:
    """``text`` shortened for a message (a 'name' may be a megabyte of garbage)."""
    return text if len(text) <= n else text[: n - 1] + "…"


def _float(tok: str, path, lineno: int, what: str) -> float:
    try:
        v = float(tok)
    except ValueError:
        raise InputError(path, msg("bvh.field_not_number", "line {line}: {what}: {token} is not a number",
                                   line=lineno, what=what, token=repr(_clip(tok)))) from None
    if not np.isfinite(v):
        raise InputError(path, msg("bvh.field_not_finite", "line {line}: {what}: {token} is not a finite number",
                                   line=lineno, what=what, token=repr(_clip(tok))))
    return v


class _Header:
    """The state of reading a BVH hierarchy, one line at a time (``_parse_header``)."""

    def __init__(self, path):
        self.path = path
        self.names: list[str] = []
        self.parents: list[int] = []
        self.offsets: list[tuple[float, float, float]] = []
        self.channels: list[tuple[str, ...]] = []
        self.end_sites: dict[int, np.ndarray] = {}
        self.stack: list[int] = []  # open joint blocks; -2 marks an End Site block
        self.pending: int | None = None  # joint (or -2) declared, waiting for its "{"
        self.pending_line = 0
        self.seen_root = False
        self.end_owner = -1

    def result(self):
        return self.names, self.parents, self.offsets, self.channels, self.end_sites

    def no_block(self, lineno):
        if self.pending == -2:
            return InputError(self.path, msg("bvh.end_site_no_block", "line {line}: End Site has no '{{' block (found "
                                             "something else on line {other})", line=self.pending_line, other=lineno))
        return InputError(self.path, msg("bvh.joint_no_block", "line {line}: joint {name} has no '{{' block (found "
                                         "something else on line {other})", line=self.pending_line,
                                         name=repr(_clip(self.names[self.pending])), other=lineno))

    def open_block(self, lineno):
        if self.pending is None:
            raise InputError(self.path, msg("bvh.brace_without_joint", "line {line}: '{{' without a joint before it",
                                            line=lineno))
        self.stack.append(self.pending)
        self.pending = None

    def peel_braces(self, line: str, lineno: int) -> str:
        """Braces may share a line with other words (or be 100,000 on one line): apply
        the leading ones and return what follows them."""
        k = 0
        while k < len(line) and line[k] in "{}":
            if line[k] == "{":
                self.open_block(lineno)
            else:
                if self.pending is not None:
                    raise self.no_block(lineno)
                if not self.stack:
                    raise InputError(self.path, msg("bvh.brace_closes_nothing", "line {line}: '}}' closes nothing",
                                                    line=lineno))
                self.stack.pop()
            k += 1
            while k < len(line) and line[k].isspace():
                k += 1
        return line[k:] if k else line

    def joint(self, up: str, word: str, rest: str, lineno: int) -> None:
        """A ROOT or JOINT line: a new joint, waiting for its block."""
        path = self.path
        if up == "ROOT":
            if self.seen_root:
                raise InputError(path, msg("bvh.second_root", "line {line}: a second ROOT (only one skeleton per file "
                                           "is supported)", line=lineno))
            self.seen_root = True
        elif not self.stack:
            raise InputError(path, msg("bvh.joint_outside", "line {line}: JOINT outside the ROOT block", line=lineno))
        if not rest:
            raise InputError(path, msg("bvh.no_name", "line {line}: {word} without a name", line=lineno, word=word))
        if len(self.names) >= _MAX_JOINTS:
            raise InputError(path, msg("bvh.too_many_joints", "line {line}: more than {limit:,} joints (a real "
                                       "skeleton has a few hundred); is this a BVH file?",
                                       line=lineno, limit=_MAX_JOINTS))
        parent = -1
        if self.stack:
            if self.stack[-1] == -2:
                raise InputError(path, msg("bvh.joint_in_end_site", "line {line}: JOINT inside an End Site",
                                           line=lineno))
            parent = self.stack[-1]
        self.names.append(rest)
        self.parents.append(parent)
        self.offsets.append((0.0, 0.0, 0.0))
        self.channels.append(())
        self.pending, self.pending_line = len(self.names) - 1, lineno

    def end_site(self, lineno: int) -> None:
        if not self.stack or self.stack[-1] == -2:
            raise InputError(self.path, msg("bvh.end_site_outside", "line {line}: End Site outside a joint",
                                            line=lineno))
        self.pending, self.pending_line = -2, lineno
        self.end_owner = self.stack[-1]

    def _owner(self):
        """The joint (or -2, an End Site) a line belongs to: the one declared, else the open block."""
        return self.pending if self.pending is not None else (self.stack[-1] if self.stack else None)

    def offset(self, rest: str, lineno: int) -> None:
        path = self.path
        vals = rest.split()
        if len(vals) != 3:
            raise InputError(path, msg("bvh.offset_count", "line {line}: OFFSET needs 3 numbers, got {count}",
                                       line=lineno, count=len(vals)))
        off = tuple(_float(v, path, lineno, "OFFSET") for v in vals)
        if max(abs(v) for v in off) > _MAX_ABS:
            raise InputError(path, msg("bvh.offset_range", "line {line}: OFFSET {value:g} is out of range (beyond "
                                       "±{limit:g}; is this a BVH file?)", line=lineno,
                                       value=max(off, key=abs), limit=_MAX_ABS))
        owner = self._owner()
        if owner is None:
            raise InputError(path, msg("bvh.offset_outside", "line {line}: OFFSET outside a joint", line=lineno))
        if owner == -2:
            self.end_sites.setdefault(self.end_owner, np.array(off))
        else:
            self.offsets[owner] = off

    def channel_list(self, rest: str, lineno: int) -> None:
        path = self.path
        vals = rest.split()
        owner = self._owner()
        if owner is None or owner == -2:
            raise InputError(path, msg("bvh.channels_outside", "line {line}: CHANNELS outside a joint",
                                       line=lineno))
        if not vals:
            raise InputError(path, msg("bvh.channels_no_count", "line {line}: CHANNELS without a count",
                                       line=lineno))
        try:
            count = int(vals[0])
        except ValueError:
            raise InputError(path, msg("bvh.channels_count_not_int", "line {line}: CHANNELS count {token} is not a "
                                       "whole number", line=lineno, token=repr(_clip(vals[0])))) from None
        if not 0 <= count <= 6:
            raise InputError(path, msg("bvh.channels_count_range", "line {line}: CHANNELS count must be 0 to 6, got "
                                       "{count}", line=lineno, count=count))
        if len(vals) - 1 != count:
            raise InputError(path, msg("bvh.channels_mismatch", "line {line}: CHANNELS says {count} but lists {listed}",
                                       line=lineno, count=count, listed=len(vals) - 1))
        chans = []
        for c in vals[1:]:
            name = _CHANNEL_NAMES.get(c.lower())
            if name is None:
                raise InputError(path, msg("bvh.unknown_channel", "line {line}: unknown channel {token} (known: "
                                           "Xposition Yposition Zposition Xrotation Yrotation Zrotation)",
                                           line=lineno, token=repr(_clip(c))))
            chans.append(name)
        if len(set(chans)) != len(chans):
            raise InputError(path, msg("bvh.channel_twice", "line {line}: a channel is listed twice", line=lineno))
        self.channels[owner] = tuple(chans)

    def motion(self, lineno: int) -> None:
        """The MOTION line: the hierarchy must be closed and hold a joint."""
        if self.stack:
            raise InputError(self.path, msg("bvh.motion_unbalanced", "line {line}: MOTION before the hierarchy is "
                                            "closed (unbalanced braces)", line=lineno))
        if not self.names:
            raise InputError(self.path, msg("bvh.no_root_before_motion", "line {line}: no ROOT joint before MOTION",
                                            line=lineno))


def _parse_header(lines: list[str], path):
    """Returns (names, parents, offsets, channels, end_sites)."""
    h = _Header(path)
    for i, raw in enumerate(lines):
        lineno = i + 1
        line = raw.strip()
        if not line:
            continue
        line = h.peel_braces(line, lineno)
        if not line:
            continue
        opens = line.endswith("{")
        if opens:
            line = line[:-1].strip()
        parts = line.split(None, 1)
        word, rest = parts[0], (parts[1].strip() if len(parts) > 1 else "")
        up = word.upper()
        if up in ("ROOT", "JOINT", "END", "MOTION") and h.pending is not None:
            raise h.no_block(lineno)
        if up == "HIERARCHY":
            pass
        elif up in ("ROOT", "JOINT"):
            h.joint(up, word, rest, lineno)
        elif up == "END":
            h.end_site(lineno)
        elif up == "OFFSET":
            h.offset(rest, lineno)
        elif up == "CHANNELS":
            h.channel_list(rest, lineno)
        elif up == "MOTION":
            h.motion(lineno)
            return h.result()
        else:
            raise InputError(path, msg("bvh.unexpected", "line {line}: unexpected {token} in the hierarchy",
                                       line=lineno, token=repr(_clip(word))))
        if opens:
            h.open_block(lineno)
    if not h.names:
        raise InputError(path, msg("bvh.no_root", "not a BVH file (no HIERARCHY/ROOT found)"))
    raise InputError(path, msg("bvh.no_motion", "no MOTION section (file truncated?)"))


_STARTS_BVH = re.compile(r"\s*HIERARCHY\b", re.IGNORECASE)
_NUM_LINE = re.compile(r"\s*(frames|frame\s*time)\s*:\s*(\S+)", re.IGNORECASE)


def _parse_table(body: str, n_ch: int):
    """The frames of the motion block as ``(F, n_ch)`` float64, or None if any line is off.

    One C call parses the whole block. A ``nan`` appended to every line marks
    where lines end, so the same call also proves that each non-blank line
    holds exactly ``n_ch`` values and that no value is NaN or infinite (a real
    NaN would break the pattern): no Python loop over lines or values.
    """
    if not body.endswith("\n"):
        body += "\n"
    marked = body.replace("\n", " nan\n")
    n_lines = (len(marked) - len(body)) // 4
    try:
        data = np.fromstring(marked, dtype=np.float64, sep=" ")
    except ValueError:
        return None
    del marked
    ends = np.flatnonzero(~np.isfinite(data))
    if ends.size != n_lines:
        return None  # a value is NaN or infinite
    per_line = np.diff(ends, prepend=-1) - 1
    full = per_line == n_ch
    if not np.all(full | (per_line == 0)):
        return None
    F = int(np.count_nonzero(full))
    if full[:F].all():  # no blank line between frames: a view, no copy
        table = data[: F * (n_ch + 1)].reshape(F, n_ch + 1)[:, :n_ch]
    else:
        table = np.delete(data, ends).reshape(F, n_ch)
    if F and max(-table.min(), table.max()) > _MAX_ABS:
        return None
    return table


def _number(tok: str):
    """``tok`` as numpy's parser reads it, or None if it is not a number."""
    try:
        v = np.fromstring(tok, dtype=np.float64, sep=" ")
    except ValueError:
        return None
    return float(v[0]) if v.size == 1 else None


def _locate_bad_data(body: str, first_lineno: int, n_ch: int, n_frames: int) -> str:
    """Slow path, for the message only: what is wrong with the motion block, and on which line."""
    lines = body.split("\n")
    toks_of = (lambda s: [t for t in _WS.split(s) if t])
    last = max((k for k, s in enumerate(lines) if s.strip(" \t\r\v\f")), default=-1)
    frame = 0
    for k, line in enumerate(lines):
        if not line.strip(" \t\r\v\f"):
            continue
        lineno = first_lineno + k
        try:
            vals = np.fromstring(line, dtype=np.float64, sep=" ")
        except ValueError:
            vals = None
        toks = toks_of(line)
        if vals is None or vals.size != len(toks):
            i = next((i for i, t in enumerate(toks) if _number(t) is None), 0)
            if k == last and i == len(toks) - 1:
                return msg("bvh.data_not_number_end", "line {line}: {token} is not a number (the file ends in "
                           "the middle of it: truncated?)", line=lineno, token=repr(_clip(toks[i])))
            return msg("bvh.data_not_number", "line {line}: {token} is not a number", line=lineno,
                       token=repr(_clip(toks[i])))
        if not np.all(np.isfinite(vals)):
            bad = toks[int(np.argmax(~np.isfinite(vals)))]
            return msg("bvh.data_not_finite", "line {line}: {token} is not a finite number", line=lineno,
                       token=repr(_clip(bad)))
        if len(toks) != n_ch:
            if k == last and len(toks) < n_ch:
                return msg("bvh.frame_values_end", "line {line}: frame {frame} has {values} values, the hierarchy "
                           "declares {channels} channels (the last frame is cut short: file truncated?)",
                           line=lineno, frame=frame, values=len(toks), channels=n_ch)
            return msg("bvh.frame_values", "line {line}: frame {frame} has {values} values, the hierarchy "
                       "declares {channels} channels", line=lineno, frame=frame, values=len(toks), channels=n_ch)
        big = np.abs(vals) > _MAX_ABS
        if np.any(big):
            return msg("bvh.data_range", "line {line}: {token} is out of range (beyond ±{limit:g}; is this a "
                       "BVH file?)", line=lineno, token=repr(_clip(toks[int(np.argmax(big))])), limit=_MAX_ABS)
        frame += 1
    if frame < n_frames:
        return _truncated(n_frames, frame)
    return msg("bvh.data_unreadable", "the motion data cannot be read as numbers")


def _truncated(n_frames: int, found: int) -> str:
    if found == 0:
        return msg("bvh.no_data", "header says {frames} frames but the file has no motion data after it "
                   "(file truncated?)", frames=n_frames)
    return msg("bvh.truncated", "header says {frames} frames but the data has only {found} (file truncated?)",
               frames=n_frames, found=found)


def _decode(raw: bytes) -> tuple[str, str | None]:
    """Text and the encoding it was guessed to be when it is not a text encoding (or None). The motion block is ASCII; joint names may be
    UTF-8, Shift-JIS (MMD tools) or, from old Windows exporters, Windows-1252."""
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        try:
            return raw.decode("utf-16"), None
        except UnicodeDecodeError:
            pass
    try:
        return raw.decode("utf-8-sig"), None
    except UnicodeDecodeError:
        pass
    try:
        text = raw.decode("cp932")
        # Bytes Shift-JIS does not define come out as private-use or C1 characters.
        if not re.search("[\x80-\x9f\ue000-\uf8ff]", text):
            return text, None
    except UnicodeDecodeError:
        pass
    try:
        return raw.decode("cp1252"), "Windows-1252"
    except UnicodeDecodeError:
        return raw.decode("latin-1"), "Latin-1"


def read_bvh(path) -> BvhData:
    """Read a BVH file into a :class:`BvhData` (source units and axes).

    Raises :class:`InputError` (and nothing else) for a file that cannot be
    used; see the module docstring for what is refused and what is repaired.
    """
    path = str(path)
    try:
        return _read_bvh(path)
    except MemoryError:
        raise InputError(path, msg("bvh.too_large_memory", "too large to read into memory")) from None


def _read_bvh(path: str) -> BvhData:
    p = Path(path)
    try:
        st = p.stat()
        if stat.S_ISDIR(st.st_mode):
            raise InputError(path, msg("bvh.folder", "is a folder, not a BVH file"))
        if not stat.S_ISREG(st.st_mode):
            raise InputError(path, msg("file.not_regular", "is not a regular file (a device or a pipe?)"))
        if st.st_size > _MAX_FILE_BYTES:
            raise InputError(path, msg("bvh.too_large_file", "too large ({size:,.0f} MB; BVH files up to {limit} "
                                       "MB are read)", size=st.st_size / 2**20, limit=_MAX_FILE_BYTES // 2**20))
        raw = p.read_bytes()
    except OSError as e:
        raise InputError(path, msg("file.cannot_read", "cannot read: {reason}", reason=e.strerror or e)) from None
    if not raw:
        raise InputError(path, msg("bvh.empty", "the file is empty"))
    if raw.isspace():
        raise InputError(path, msg("bvh.blank", "the file holds only blank space, no BVH data"))
    text, guessed = _decode(raw)
    del raw
    warnings_: list[str] = []
    if guessed:
        warnings_.append(msg("bvh.names_encoding", "{path}: joint names are neither UTF-8 nor Shift-JIS text; read "
                             "as {encoding}, so they may be misspelt", path=path, encoding=guessed))
    if "\n" not in text and "\r" in text:
        text = text.replace("\r", "\n")  # old Mac line ends
    if not _STARTS_BVH.match(text):
        raise InputError(path, msg("bvh.no_hierarchy", "not a BVH file (it does not start with HIERARCHY)"))
    m = re.search(r"^[ \t]*MOTION\b", text, re.MULTILINE)
    if m is None:
        raise InputError(path, msg("bvh.no_motion", "no MOTION section (file truncated?)"))
    head_lines = text[: m.end()].split("\n")
    names, parents, offsets, channels, end_sites = _parse_header(head_lines, path)
    motion_lineno = len(head_lines)

    # "Frames:" and "Frame Time:" follow MOTION, then one line per frame.
    values = {}
    pos = m.end()
    lineno = motion_lineno - 1  # the first piece read is the rest of the MOTION line itself
    while len(values) < 2:
        nl = text.find("\n", pos)
        line = text[pos:] if nl < 0 else text[pos:nl]
        lineno += 1
        if nl < 0 and not line.strip():
            raise InputError(path, msg("bvh.no_frames_line", "line {line}: missing 'Frames:' / 'Frame Time:' after "
                                       "MOTION (file truncated?)", line=lineno))
        pos = len(text) if nl < 0 else nl + 1
        if not line.strip():
            continue
        mm = _NUM_LINE.match(line)
        if mm is None:
            raise InputError(path, msg("bvh.expected_frames", "line {line}: expected 'Frames:' or 'Frame Time:', got "
                                       "{token}", line=lineno, token=repr(_clip(line.strip()))))
        key = "frames" if mm.group(1).lower() == "frames" else "time"
        try:
            values[key] = (float(mm.group(2)), lineno)
        except ValueError:
            raise InputError(path, msg("bvh.field_not_number", "line {line}: {what}: {token} is not a number",
                                       line=lineno, what=mm.group(1), token=repr(_clip(mm.group(2))))) from None
    n_frames_f, fl = values["frames"]
    frame_time, tl = values["time"]
    if not (np.isfinite(n_frames_f) and n_frames_f == int(n_frames_f) and n_frames_f >= 0):
        raise InputError(path, msg("bvh.frames_not_int", "line {line}: Frames must be a whole number, got {value:g}",
                                   line=fl, value=n_frames_f))
    lo, hi = _FRAME_TIME
    if not lo <= frame_time <= hi:  # False for NaN too
        raise InputError(path, msg("bvh.frame_time_range", "line {line}: Frame Time must be between {low:g} and "
                                   "{high:g} seconds ({fps_low:g} to {fps_high:g} frames per second), got {value:g}",
                                   line=tl, low=lo, high=hi, fps_low=1 / hi, fps_high=1 / lo, value=frame_time))
    n_frames = int(n_frames_f)
    n_ch = sum(len(c) for c in channels)
    if n_ch == 0:
        raise InputError(path, msg("bvh.no_channels", "no joint has CHANNELS, so the file holds no motion"))
    body = text[pos:]
    del text
    if n_frames == 0 and (not body or body.isspace()):
        raise InputError(path, msg("bvh.zero_frames", "line {line}: Frames: 0 and no data, the file holds no motion",
                                   line=fl))
    data = None if not body or body.isspace() else _parse_table(body, n_ch)
    if data is None:
        raise InputError(path, _locate_bad_data(body, lineno + 1, n_ch, n_frames))
    F = len(data)
    if F == 0:
        raise InputError(path, _locate_bad_data(body, lineno + 1, n_ch, max(n_frames, 1)))
    if F < n_frames:
        raise InputError(path, _truncated(n_frames, F))
    if F > n_frames:
        warnings_.append(msg("bvh.more_frames", "{path}: header says {frames} frames but the file has {found}; "
                             "all {found} were read", path=path, frames=n_frames, found=F))
    J = len(names)
    del body
    if F * J > _MAX_JOINT_FRAMES:
        raise InputError(path, msg("bvh.too_large_frames", "too large: {frames:,} frames × {joints:,} joints (up "
                                   "to {limit:,} joint-frames are read; split the take)", frames=F, joints=J,
                                   limit=_MAX_JOINT_FRAMES))

    skeleton = Skeleton(names=tuple(names), parents=np.array(parents), offsets=np.array(offsets), end_sites=end_sites)
    fps = 1.0 / frame_time
    # "0.008333" is 120.005 fps: exporters round the frame time to a few digits.
    if abs(fps - round(fps)) < 1e-4 * fps:
        fps = float(round(fps))
    motion, local_pos = _channels_to_motion(skeleton, channels, data, fps)
    return BvhData(motion=motion, channels=channels, path=path, local_pos=local_pos, warnings=warnings_)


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

    # Depth first without recursion: a hierarchy may be 100,000 joints deep.
    stack: list[tuple[int, int, bool]] = [(0, 0, False)]  # (joint, depth, closing)
    while stack:
        j, depth, closing = stack.pop()
        ind = "\t" * min(depth, 32)  # indentation is cosmetic; unbounded, it is quadratic in depth
        if closing:
            if not children[j] and end_sites:
                end = sk.end_sites.get(j, np.zeros(3)) * scale
                out.append(f"{ind}\tEnd Site")
                out.append(f"{ind}\t{{")
                out.append(f"{ind}\t\tOFFSET {fmt3(end)}")
                out.append(f"{ind}\t}}")
            out.append(f"{ind}}}")
            continue
        out.append(f"{ind}{'ROOT' if j == 0 else 'JOINT'} {sk.names[j]}")
        out.append(f"{ind}{{")
        out.append(f"{ind}\tOFFSET {fmt3(offsets[j])}")
        if j == 0 or moving[j]:
            out.append(f"{ind}\tCHANNELS 6 Xposition Yposition Zposition {rot_ch}")
        else:
            out.append(f"{ind}\tCHANNELS 3 {rot_ch}")
        stack.append((j, depth, True))
        stack.extend((c, depth + 1, False) for c in reversed(children[j]))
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
        from scipy.spatial.transform import Rotation  # here: a start-up reads BVH, never writes one

        eul = Rotation.from_quat(q).as_euler(order, degrees=True).reshape(F, len(dfs), 3)
    # Each angle alone is 360°-periodic: unwrap so importers that interpolate see no jumps.
    eul = np.unwrap(eul, axis=0, period=360.0)
    # Columns in file order: each joint's positions (root and moving joints) then its 3 angles.
    has_pos = moving[dfs]
    has_pos[0] = True  # dfs[0] is the root
    width = 3 + 3 * has_pos
    start = np.cumsum(width) - width
    table = np.empty((F, int(width.sum())))
    table[:, ((start + 3 * has_pos)[:, None] + np.arange(3)).ravel()] = eul.reshape(F, -1)
    for k in np.flatnonzero(has_pos):
        j = dfs[k]
        table[:, start[k]:start[k] + 3] = (motion.root_pos if j == 0 else local_pos[:, j]) * scale
    _atomic_write_text(path, "\n".join(out) + "\n", table)


EXPORT_UNIT = "cm"
"""The one length unit of every BVH Furitsuke writes (editor, ``furitsuke export`` and ``generate``):
centimetres, as motion-capture BVH is (Bandai Namco, CMU, Mixamo, MotionBuilder), so tools that
assume mocap scale show a person-sized figure. Our own reader takes any unit (retargeting measures
the legs)."""
EXPORT_SCALE = 100.0
"""Metres to :data:`EXPORT_UNIT`."""


def write_dance_bvh(path, motion, *, progress=None) -> None:
    """The product's BVH of a canonical ``motion`` (metres): the same skeleton and frames, lengths in
    :data:`EXPORT_UNIT`. The one function every BVH export goes through."""
    if progress:
        progress.update(0.0, msg("progress.writing", "{format}: writing", format="BVH"))
    write_bvh(path, motion, scale=EXPORT_SCALE)


def _atomic_write_text(path, header: str, table: np.ndarray) -> None:
    with replacing(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(header)
        np.savetxt(fh, table, fmt="%.6f", delimiter=" ")
