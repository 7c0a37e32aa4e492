"""The one table of the files Furitsuke reads and writes as motion: names, suffixes, readers, writers, options.

Every place that lists formats reads :data:`FORMATS`: ``furitsuke export`` and
``generate`` (``--format`` choices, the suffix that picks one, the option flags
and their defaults), ``library import`` and the editor's import and drops
(:func:`motion_suffixes`), and File ▸ Export (labels, hints and one widget per
option). Adding a format is one module with its writer (and/or reader) and one
:class:`Format` row here.

Readers and writers are named ``"module:function"`` and imported on first use.
An option's default is named once, in the module it belongs to (the MMD rig's
arm angle in :mod:`engine.formats.mmd`, ...): the table imports those modules
(~0.15 s with numpy loaded), the readers and writers only when one is called.

- A reader ``read(path, **read_options) -> (Motion, RetargetInfo)`` gives the take
  on the canonical humanoid; it raises only ``InputError`` naming the file. Its
  options (``read_options``: VMD's ``model``, the rig the dance was made on) are
  what ``library import`` offers as flags and the editor asks for on import; a
  file of a format without an option is read without it (a BVH ignores ``--model``).
- A writer ``write(path, motion, *, progress=None, **options)`` takes the
  canonical ``motion`` (metres, any fps), writes atomically, and raises
  ``CannotWrite`` naming the target.

BVH has one unit: every BVH Furitsuke writes (File ▸ Export, ``furitsuke export``
and ``generate``, the smoke test) goes through
:func:`engine.formats.bvh.write_dance_bvh`, in centimetres
(:data:`engine.formats.bvh.EXPORT_UNIT`).
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path

from engine.formats.gltf import DEFAULT_MESH
from engine.formats.mmd import DEFAULT_ARM_ANGLE
from engine.formats.vmd_write import DEFAULT_LEG_IK
from engine.messages import Message, msg


@dataclass(frozen=True)
class Choice:
    value: str
    label: Message


OPTION_KINDS = ("number", "choice", "file", "switch")


@dataclass(frozen=True)
class Option:
    """One option of a writer: a keyword argument with its default.

    ``kind``: "number" (a float within ``bounds``, shown with ``unit``), "choice"
    (one of ``choices``), "file" (a path or None) or "switch" (a bool).
    ``label`` is what the dialog shows, ``help`` and ``metavar`` what ``--help`` prints.
    ``former_defaults``: values that were this option's default in an earlier version; a
    dialog that remembered one of them (without noting it was the default then) reads it
    as "left at the default" and offers today's default.
    """

    name: str
    kind: str
    default: object
    label: Message
    help: str
    choices: tuple[Choice, ...] = ()
    bounds: tuple[float, float] | None = None
    unit: str = ""
    placeholder: Message | None = None
    metavar: str = ""
    former_defaults: tuple = ()

    def __post_init__(self):
        # A row that the CLI or the dialog could not show is refused when the table is built.
        if self.kind not in OPTION_KINDS:
            raise ValueError(f"option {self.name}: kind {self.kind!r} is not one of {', '.join(OPTION_KINDS)}")
        if self.kind == "number" and (self.bounds is None or not self.bounds[0] <= self.default <= self.bounds[1]):
            raise ValueError(f"option {self.name}: a number needs bounds around its default")
        if self.kind == "choice" and self.default not in [c.value for c in self.choices]:
            raise ValueError(f"option {self.name}: the default {self.default!r} is not one of its choices")
        if self.kind == "switch" and not isinstance(self.default, bool):
            raise ValueError(f"option {self.name}: a switch's default is True or False")

    @property
    def flag(self) -> str:
        """The command line's flag: ``--arm-angle``; a switch that is on by default is ``--no-mesh``."""
        dashed = self.name.replace("_", "-")
        return f"--no-{dashed}" if self.kind == "switch" and self.default else f"--{dashed}"

    def problem(self, value) -> str | None:
        """Why ``value`` does not fit (English, for the command line), or None."""
        if self.kind == "number" and self.bounds and not (self.bounds[0] <= float(value) <= self.bounds[1]):
            return f"{self.flag} {float(value):g} is outside {self.bounds[0]:g}..{self.bounds[1]:g}{self.unit}"
        if self.kind == "choice" and value not in [c.value for c in self.choices]:
            return f"{self.flag} {value!r} is not one of {', '.join(c.value for c in self.choices)}"
        return None


@dataclass(frozen=True)
class Format:
    """A motion file format. ``suffixes[0]`` is the one written; ``read``/``write`` name functions.
    ``stage``: the writer takes a group dancer's place on the stage apart from its motion
    (``stage=(xz, yaw)``, VMD's 全ての親); other writers write the placed motion as it is."""

    name: str
    label: Message
    suffixes: tuple[str, ...]
    hint: Message
    read: str | None = None
    write: str | None = None
    options: tuple[Option, ...] = ()
    read_options: tuple[Option, ...] = ()
    stage: bool = False

    @property
    def suffix(self) -> str:
        return self.suffixes[0]

    def reader(self):
        return _resolve(self.read)

    def writer(self):
        return _resolve(self.write)

    def defaults(self) -> dict:
        return {o.name: o.default for o in self.options}

    def read_defaults(self) -> dict:
        return {o.name: o.default for o in self.read_options}


def _resolve(ref: str | None):
    if ref is None:
        return None
    module, _, name = ref.partition(":")
    return getattr(importlib.import_module(module), name)


FORMATS: tuple[Format, ...] = (
    Format("vmd", msg("format.vmd", "VMD — MikuMikuDance"), (".vmd",),
           msg("format.vmd.hint", "In MMD: select your model, File ▸ Load motion data. Frame 0 is the song's start."),
           read="engine.formats.vmd:load_vmd_canonical_with_info", write="engine.formats.vmd_write:write_vmd", stage=True,
           options=(
               Option("arm_angle", "number", DEFAULT_ARM_ANGLE,
                      msg("format.vmd.arm_angle", "Arm angle (A-stance)"),
                      "VMD: the standard rig's arm angle below horizontal, degrees", bounds=(-10.0, 80.0), unit="°", metavar="DEG"),
               Option("leg_ik", "choice", DEFAULT_LEG_IK, msg("format.vmd.leg_ik", "Legs"),
                      "VMD: baked keys 足ＩＫ/つま先ＩＫ where the FK feet are (plays alike in MMD, three.js, "
                      "babylon-mmd, mmd_tools); off switches leg IK off by the IK record, which three.js ignores",
                      choices=(Choice("off", msg("format.vmd.leg_ik.off",
                                                 "FK legs, IK switched off (not for three.js)")),
                               Choice("baked", msg("format.vmd.leg_ik.baked",
                                                   "Bake IK targets where the feet are (default; every player)"))),
                      former_defaults=("off",)),
               Option("model", "file", None, msg("format.vmd.model", "MMD model"),
                      "VMD: read the rest pose, leg length and model name from this PMX/PMD model",
                      metavar="MODEL.pmx", placeholder=msg("format.vmd.model.placeholder",
                                      "optional: your model's .pmx for its rest pose and leg length")),
           ),
           read_options=(
               Option("model", "file", None, msg("format.vmd.read_model", "Model (PMX/PMD) the motion was made for"),
                      "VMD: play every VMD on this PMX/PMD model's rig, not the standard MMD skeleton "
                      "(recorded with the take, so a rebuild reads it the same way; BVH files ignore it)",
                      metavar="MODEL.pmx"),
           )),
    Format("vrma", msg("format.vrma", "VRMA — VRM avatars (VRoid, three-vrm)"), (".vrma",),
           msg("format.vrma.hint", "For VRM avatars: load it as a VRM Animation (three-vrm, VRoid apps)."),
           write="engine.formats.vrma:write_vrma"),
    Format("glb", msg("format.glb", "GLB — Blender, Unity, Godot, three.js"), (".glb",),
           msg("format.glb.hint",
               "In Blender: File ▸ Import ▸ glTF 2.0 (scene at 30 fps): an armature with the dance. "
               "Debian 12's Blender 3.4 fails on the figure (numpy has no attribute 'bool'): "
               "there, set Shading to Smooth Shading in the import dialog."),
           write="engine.formats.gltf:write_glb",
           options=(Option("mesh", "switch", DEFAULT_MESH, msg("format.glb.mesh", "Include a simple figure mesh"),
                           "GLB: a capsule per bone so that plain viewers show a figure (Debian 12's Blender 3.4 "
                           "imports it only with Shading: Smooth Shading)"),)),
    Format("bvh", msg("format.bvh", "BVH — motion capture tools"), (".bvh",),
           msg("format.bvh.hint", "BVH in centimetres, for motion-capture tools. Debian 12's Blender 3.4 "
               "cannot import BVH (invalid mode: 'rU'): export GLB for it."),
           read="engine.formats.takes:load_canonical_with_info", write="engine.formats.bvh:write_dance_bvh"),
    Format("csv", msg("format.csv", "CSV — joint positions for analysis (pandas, R, spreadsheets)"), (".csv",),
           msg("format.csv.hint", "One row per frame: time in seconds, then every joint's x, y, z in metres (Y up)."),
           write="engine.formats.csv_positions:write_csv_positions"),
)
"""Every format, in the order File ▸ Export lists them (the first is its default)."""

_BY_NAME = {f.name: f for f in FORMATS}


def by_name(name: str) -> Format:
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ValueError(f"unknown format {name!r} (one of {', '.join(_BY_NAME)})") from None


def writable() -> tuple[Format, ...]:
    """The formats a dance can be exported as."""
    return tuple(f for f in FORMATS if f.write)


def readable() -> tuple[Format, ...]:
    """The formats a take can be imported from (library import, the editor's import and drops)."""
    return tuple(f for f in FORMATS if f.read)


def read_options() -> tuple[Option, ...]:
    """Every readable format's read options, each name once (``library import``'s flags)."""
    seen: dict[str, Option] = {}
    for f in readable():
        for o in f.read_options:
            seen.setdefault(o.name, o)
    return tuple(seen.values())


def writable_suffixes() -> tuple[str, ...]:
    """The suffix each writable format writes, in the table's order: ``(".vmd", ".vrma", ".glb", ...)``."""
    return tuple(f.suffix for f in writable())


def motion_suffixes() -> tuple[str, ...]:
    """The suffixes of every readable format (lower case, with the dot): ``(".vmd", ".bvh")``."""
    return tuple(s for f in readable() for s in f.suffixes)


def motion_kinds() -> str:
    """The readable formats as a user names them, for messages: ``"BVH, VMD"``."""
    return ", ".join(sorted(s.lstrip(".").upper() for s in motion_suffixes()))


def for_path(path, formats=None) -> Format | None:
    """The format (among ``formats``, default all) whose suffix ``path`` ends in, or None."""
    ext = Path(path).suffix.lower()
    return next((f for f in (formats or FORMATS) if ext in f.suffixes), None)


def export_motion(path, motion, fmt: str, *, progress=None, stage=None, **options) -> None:
    """Write canonical ``motion`` to ``path`` as format ``fmt``; ``options`` not given take the table's defaults.
    ``stage``: ``(xz (F, 2) m, yaw (F,))``, the place on a group's stage ``motion`` is already on,
    given to a writer that keeps it apart (``Format.stage``), else not needed.

    An option the format does not have raises ``ValueError``; a target that cannot be written,
    ``CannotWrite``; a bad model, ``InputError``.
    """
    f = by_name(fmt)
    if f.write is None:
        raise ValueError(f"{fmt} is read only")
    unknown = sorted(set(options) - set(f.defaults()))
    if unknown:
        raise ValueError(f"{fmt} has no option {', '.join(unknown)} (it has: {', '.join(f.defaults()) or 'none'})")
    extra = {"stage": stage} if stage is not None and f.stage else {}
    f.writer()(path, motion, progress=progress, **{**f.defaults(), **options}, **extra)
    if progress:
        progress.update(1.0, msg("progress.written", "{format} written", format=fmt.upper()))
