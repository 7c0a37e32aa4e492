"""The export job: a dance written in the chosen format off the GUI thread (File ▸ Export)."""
from __future__ import annotations


def export_job(motion, path: str, fmt: str, options: dict):
    """``job(progress)`` for ``app.workers``: writes ``motion`` to ``path`` as ``fmt``; returns ``path``.

    BVH is written in centimetres (what the editor's BVH export always wrote); the other formats
    take ``options`` (``engine.formats.export.export_motion``). A target that cannot be written raises
    ``CannotWrite`` naming it, which the window shows as one line.
    """
    from engine.formats.bvh import write_bvh
    from engine.formats.export import export_motion

    def job(progress):
        if fmt == "bvh":
            progress.update(0.0, "BVH: writing")
            write_bvh(path, motion, scale=100.0)
        else:
            export_motion(path, motion, fmt, progress=progress, **options)
        return path

    return job
