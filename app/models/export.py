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
