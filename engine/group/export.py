"""A group's files: each dancer placed on the stage, written one file per dancer or as one scene.

``furitsuke export PROJECT --dancer NAME|all`` (``engine.cli.export``) and the editor's File ▸
Export of a group both write through :func:`write_dancers`, so the two write the same files:
BVH, VRMA... one per dancer, named by dancer (:func:`file_name`); VMD with each dancer's place on
the stage in 全ての親 (the group's ``stage_channel`` ``all_parents``) or in センター with the
motion (``center``); GLB one scene of every armature (``engine.formats.gltf.write_glb_scene``).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from engine.errors import CannotWrite
from engine.formats import table
from engine.messages import msg


def placed_dancers(group, stage_channel: str = "all_parents", dancer: str = "all") -> list:
    """``[PlacedDancer]`` of ``group`` (a ``GroupDance``): the dancer named ``dancer``, or every
    one for ``all``; ``stage_channel`` ``all_parents`` keeps each one's place on the stage apart
    for the writers that can (VMD's 全ての親), ``center`` leaves it in the motion alone."""
    from engine.group.stage import spot_tracks

    on_root = stage_channel == "all_parents"
    n = group.dancers[0].motion.n_frames
    tracks = spot_tracks(group.formations, group.travels, n, group.fps)
    return [PlacedDancer(x.name, x.colour, x.motion, (tracks[i].xz, tracks[i].yaw) if on_root else None)
            for i, x in enumerate(group.dancers) if dancer in ("all", x.name)]


def write_dancers(dancers: list, out, fmt: str, options: dict, *, every: bool, progress=None) -> list:
    """Write placed ``dancers`` (``[PlacedDancer]``) as ``fmt`` with the writer's ``options``;
    the paths written. ``every`` False: the one dancer to the file ``out``; True: one GLB scene
    of them all at ``out``, or (BVH, VMD, VRMA...) the folder ``out`` of one file per dancer,
    named by dancer (``file_name``). Every file is written atomically by its writer; a folder
    in the way of a file, or a file in the way of the folder, raises ``CannotWrite``."""
    out = Path(out)
    if not every:
        (one,) = dancers
        table.export_motion(out, one.motion, fmt, stage=one.stage, progress=progress, **options)
        return [out]
    if fmt == "glb":  # one scene: every dancer's armature and figure, placed on the stage
        from engine.formats.gltf import write_glb_scene

        write_glb_scene(out, [x.motion for x in dancers], [x.name for x in dancers], [x.colour for x in dancers],
                        **options)
        return [out]
    if out.exists() and not out.is_dir():
        raise CannotWrite(out, msg("write.not_a_folder", "cannot write one file per dancer in it: it is a file, "
                                                         "not a folder"))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise CannotWrite(out, msg("write.other", "cannot write: {reason}", reason=err.strerror or err)) from None
    suffix = table.by_name(fmt).suffix
    paths = []
    for k, x in enumerate(dancers):
        path = out / (file_name(x.name) + suffix)
        table.export_motion(path, x.motion, fmt, stage=x.stage,
                            progress=progress.sub(k / len(dancers), (k + 1) / len(dancers)) if progress else None,
                            **options)
        paths.append(path)
    return paths


@dataclass
class PlacedDancer:
    """A dancer of a group project, ready to write: ``motion`` placed on the stage, and ``stage``,
    its place per frame ``(xz, yaw)`` for a writer that keeps it apart (None: the project keeps the
    stage in センター, in the motion alone)."""

    name: str
    colour: str
    motion: object
    stage: tuple | None


def file_name(name: str) -> str:
    """A dancer's name as a file name: the characters no file system takes replaced by ``_``."""
    safe = "".join("_" if c in '<>:"/\\|?*' or ord(c) < 32 else c for c in name).strip(" .")
    return safe or "dancer"
