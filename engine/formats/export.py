"""Dances out of Furitsuke for the creators' own tools: VMD (MMD), VRMA (VRM avatars), GLB (Blender, Unity, three.js).

``export_motion(path, motion, fmt, **options)`` is the one entry point (the
CLI's ``furitsuke export`` and the editor's File ▸ Export call it);
``format_for(path)`` picks a format from the file name.
"""
from __future__ import annotations

from pathlib import Path
from engine.messages import msg

FORMATS = {"bvh": ".bvh", "vmd": ".vmd", "vrma": ".vrma", "glb": ".glb"}
"""Format name -> file extension."""


def format_for(path) -> str | None:
    """The format named by ``path``'s extension (``.gltf`` counts as glb's JSON sibling: not offered), or None."""
    ext = Path(path).suffix.lower()
    for name, e in FORMATS.items():
        if e == ext:
            return name
    return None


def export_motion(path, motion, fmt: str, *, model=None, arm_angle=None, leg_ik: str = "off",
                  mesh: bool = True, progress=None) -> None:
    """Write canonical ``motion`` to ``path`` as ``fmt`` ("bvh", "vmd", "vrma" or "glb").

    ``model``, ``arm_angle``, ``leg_ik``: VMD only (see :func:`engine.formats.vmd_write.write_vmd`);
    ``mesh``: GLB only (a capsule per bone so plain viewers show a figure).
    Raises ``CannotWrite`` when the file cannot be written, ``InputError`` for a bad model.
    """
    from engine.formats.mmd import DEFAULT_ARM_ANGLE

    if fmt == "bvh":
        from engine.formats.bvh import write_bvh

        if progress:
            progress.update(0.0, msg("progress.writing", "{format}: writing", format="BVH"))
        write_bvh(path, motion)
    elif fmt == "vmd":
        from engine.formats.vmd_write import write_vmd

        write_vmd(path, motion, model=model, arm_angle=DEFAULT_ARM_ANGLE if arm_angle is None else arm_angle,
                  leg_ik=leg_ik, progress=progress)
    elif fmt == "vrma":
        from engine.formats.vrma import write_vrma

        write_vrma(path, motion, progress=progress)
    elif fmt == "glb":
        from engine.formats.gltf import write_glb

        write_glb(path, motion, mesh=mesh, progress=progress)
    else:
        raise ValueError(f"unknown export format {fmt!r} (one of {', '.join(FORMATS)})")
    if progress:
        progress.update(1.0, msg("progress.written", "{format} written", format=fmt.upper()))
