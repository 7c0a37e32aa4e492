"""Writing the dance out (File ▸ Export, and the smoke test's BVH): every format through the engine's
format table (``engine.formats.table``), so the editor writes the same bytes as ``furitsuke export``."""
from __future__ import annotations


def write_dance(motion, path: str, fmt: str, options: dict | None = None, progress=None) -> str:
    """Write ``motion`` to ``path`` as ``fmt`` with ``options`` (the others take the table's defaults;
    BVH in centimetres, ``engine.formats.bvh.EXPORT_UNIT``); returns ``path``. A target that cannot
    be written raises ``CannotWrite`` naming it."""
    from engine.formats.table import export_motion

    export_motion(path, motion, fmt, progress=progress, **(options or {}))
    return path


def export_job(motion, path: str, fmt: str, options: dict):
    """``job(progress)`` for ``app.workers``: :func:`write_dance` off the GUI thread; returns ``path``."""
    return lambda progress: write_dance(motion, path, fmt, options, progress)


def group_export_job(dancers, path: str, fmt: str, options: dict, *, every: bool):
    """``job(progress)``: a group's placed ``dancers`` (``engine.group.export.PlacedDancer``)
    written as ``furitsuke export --dancer`` writes them (``engine.group.export.write_dancers``):
    the one dancer to ``path``, or ``every`` one, one GLB scene at ``path`` or one file per dancer
    in the folder ``group_folder(path)``; returns what was written (a file or that folder)."""
    from engine.group.export import write_dancers

    out = group_folder(path) if every and fmt != "glb" else path

    def job(progress):
        write_dancers(dancers, out, fmt, options, every=every, progress=progress)
        return out

    return job


def group_folder(path: str) -> str:
    """The folder a group's files go in when every dancer is written, one file each: the path
    chosen without its suffix (``…/dance.vmd`` -> ``…/dance``)."""
    from pathlib import Path

    p = Path(path)
    return str(p.with_suffix("")) if p.suffix else str(p)
