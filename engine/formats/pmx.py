"""The name and bones of a PMX or PMD model: names, parents, rest positions and rotation grants (付与).

Only the model's name and the bone table are read (the name goes into the
exported VMD's header, as MMD expects the model a motion was made for); vertices, faces, textures and materials are
skipped by their sizes (PMX 2.0/2.1, PMD 1.0). Positions are MMD's own
(left-handed, units); :func:`engine.formats.mmd.rig_from_model` converts them.
Bad files raise ``InputError`` naming the file: a model we cannot read
must never become a half-read skeleton.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

from engine.messages import msg
from engine.errors import InputError

MAX_MODEL_BYTES = 1 << 30


@dataclass
class ModelBone:
    name: str  # as the file spells it (:func:`engine.formats.mmd.rig_from_model` normalises 足ＩＫ's "IK")
    position: tuple[float, float, float]
    parent: int  # -1: none
    grant: tuple[int, float] | None = None  # rotation grant (付与): source bone, ratio


@dataclass
class Model:
    name: str  # the model's Japanese name (its English one when that is empty)
    bones: list[ModelBone]


class _Reader:
    def __init__(self, data: bytes, path):
        self.data, self.pos, self.path = data, 0, path

    def take(self, n: int) -> bytes:
        if n < 0 or self.pos + n > len(self.data):
            raise InputError(self.path, msg("model.cut", "truncated model: it ends at byte {byte} inside the data",
                                             byte=len(self.data)))
        b = self.data[self.pos:self.pos + n]
        self.pos += n
        return b

    def skip(self, n: int) -> None:
        self.take(n)

    def unpack(self, fmt: str):
        return struct.unpack("<" + fmt, self.take(struct.calcsize("<" + fmt)))

    def count(self, what: str, item_size: int = 1) -> int:
        (n,) = self.unpack("i")
        if n < 0 or n * max(item_size, 1) > len(self.data) - self.pos:
            raise InputError(self.path, msg("model.count", "damaged model: it claims {count} {what}, more than the file "
                                             "can hold", count=n, what=what))
        return n


def read_model(path) -> Model:
    """Name and bones of the PMX or PMD file at ``path`` (by content, not extension)."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > MAX_MODEL_BYTES:
            raise InputError(path, msg("model.too_large", "too large for a model (over 1 GiB)"))
        data = p.read_bytes()
    except FileNotFoundError:
        raise InputError(path, msg("model.not_found", "no such file")) from None
    except IsADirectoryError:
        raise InputError(path, msg("model.folder", "is a folder, not a model file")) from None
    except OSError as err:
        raise InputError(path, msg("model.cannot_read", "cannot be read: {reason}", reason=err.strerror or err)) from None
    if not data:
        raise InputError(path, msg("model.empty", "the file is empty"))
    if data[:4] == b"PMX ":
        return _read_pmx(_Reader(data, path))
    if data[:3] == b"Pmd":
        return _read_pmd(_Reader(data, path))
    raise InputError(path, msg("model.signature", "not a PMX or PMD model (it starts with neither 'PMX ' nor 'Pmd')"))


def _read_pmx(r: _Reader) -> Model:
    r.skip(4)
    (version,) = r.unpack("f")
    if version not in (2.0, 2.1):
        raise InputError(r.path, msg("model.version", "PMX version {version:g} is not 2.0 or 2.1", version=version))
    (n_globals,) = r.unpack("B")
    g = r.unpack(f"{n_globals}B")
    if n_globals < 8:
        raise InputError(r.path, msg("model.globals", "damaged PMX header (fewer than 8 globals)"))
    encoding = "utf-16-le" if g[0] == 0 else "utf-8"
    extra_uv, vsize, tsize, msize, bsize = g[1], g[2], g[3], g[4], g[5]
    if any(s not in (1, 2, 4) for s in (vsize, tsize, msize, bsize)) or extra_uv > 4:
        raise InputError(r.path, msg("model.index_sizes", "damaged PMX header (index sizes must be 1, 2 or 4)"))
    signed = {1: "b", 2: "h", 4: "i"}

    def text() -> str:
        n = r.count("bytes of text")
        return r.take(n).decode(encoding, errors="replace")

    def index(size: int) -> int:
        return r.unpack(signed[size])[0]

    name_ja, name_en = text(), text()
    text(), text()  # comment (ja, en)
    for _ in range(r.count("vertices", 40)):
        r.skip(32 + 16 * extra_uv)
        (kind,) = r.unpack("B")
        if kind == 0:
            r.skip(bsize)
        elif kind == 1:
            r.skip(2 * bsize + 4)
        elif kind in (2, 4):
            r.skip(4 * bsize + 16)
        elif kind == 3:
            r.skip(2 * bsize + 4 + 36)
        else:
            raise InputError(r.path, msg("model.weight_type", "damaged PMX: unknown vertex weight type {kind}", kind=kind))
        r.skip(4)
    r.skip(r.count("face indices", vsize) * vsize)
    for _ in range(r.count("textures", 4)):
        text()
    for _ in range(r.count("materials", 8)):
        text(), text()
        r.skip(16 + 12 + 4 + 12 + 1 + 16 + 4 + 2 * tsize + 1)
        (toon_shared,) = r.unpack("B")
        r.skip(1 if toon_shared else tsize)
        text()
        r.skip(4)
    bones = []
    for _ in range(r.count("bones", 12)):
        name = text()
        text()
        x, y, z = r.unpack("3f")
        parent = index(bsize)
        r.skip(4)
        (flags,) = r.unpack("H")
        r.skip(bsize if flags & 0x0001 else 12)
        grant = None
        if flags & 0x0300:
            src = index(bsize)
            (ratio,) = r.unpack("f")
            if flags & 0x0100:
                grant = (src, float(ratio))
        if flags & 0x0400:
            r.skip(12)
        if flags & 0x0800:
            r.skip(24)
        if flags & 0x2000:
            r.skip(4)
        if flags & 0x0020:
            r.skip(bsize + 8)
            for _ in range(r.count("IK links", bsize + 1)):
                r.skip(bsize)
                (limited,) = r.unpack("B")
                if limited:
                    r.skip(24)
        bones.append(ModelBone(name=name, position=(x, y, z), parent=parent, grant=grant))
    if not bones:
        raise InputError(r.path, msg("model.no_bones", "the model has no bones"))
    return Model(name=_model_name(name_ja) or _model_name(name_en), bones=bones)


def _read_pmd(r: _Reader) -> Model:
    r.skip(3 + 4)  # signature, version
    model_name = _model_name(r.take(20).split(b"\0", 1)[0].decode("shift_jis", errors="replace"))
    r.skip(256)  # comment
    (nv,) = r.unpack("I")
    r.skip(38 * nv)
    (nf,) = r.unpack("I")
    r.skip(2 * nf)
    (nm,) = r.unpack("I")
    r.skip(70 * nm)
    (nb,) = r.unpack("H")
    bones = []
    for _ in range(nb):
        raw = r.take(20)
        name = raw.split(b"\0", 1)[0].decode("shift_jis", errors="replace")
        parent, tail, kind, ik = r.unpack("HHBH")
        x, y, z = r.unpack("3f")
        bones.append(ModelBone(name=name, position=(x, y, z), parent=-1 if parent == 0xFFFF else parent,
                               grant=_pmd_grant(kind, tail, ik)))
    if not bones:
        raise InputError(r.path, msg("model.no_bones", "the model has no bones"))
    return Model(name=model_name, bones=bones)


def _pmd_grant(kind: int, tail: int, ik: int) -> tuple[int, float] | None:
    """A PMD bone's rotation grant, as PMX writes it: kind 5 (回転影響下) turns with the bone in its
    IK field, fully; kind 9 (回転連動) with the bone in its tail field, by the IK field's value in
    percent (how PMD editors and mmd_tools' PMD-to-PMX conversion read them). Other kinds: none."""
    if kind == 5 and ik != 0xFFFF:
        return ik, 1.0
    if kind == 9 and tail != 0xFFFF:
        return tail, ik / 100.0
    return None


def _model_name(text: str) -> str:
    """A name as one line: editors leave NULs, line breaks and spaces around names."""
    return " ".join(text.replace("\0", " ").split())
