"""The engine's format table (``engine.formats.table``) as the editor reads it.

Views do not import the engine (tests/test_app_layers.py); File ▸ Export builds
its list and option widgets from :func:`export_formats`, and File ▸ Import,
Open and drops take what :func:`is_motion` says the library reads. A format
added to the table shows up in all of them with no edit here.

The table is imported on first use, not with this module: it brings the writers'
modules that name the options' defaults (MMD's rig among them, ~0.15 s), which the
editor's start need not wait for.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from engine.formats.table import Format, Option  # noqa: F401  (what the export dialog's widgets are built from)


def export_formats() -> tuple[Format, ...]:
    """Every format a dance can be written as, in File ▸ Export's order (the first is its default)."""
    from engine.formats import table

    return table.writable()


def format_named(name: str) -> Format:
    from engine.formats import table

    return table.by_name(name)


def import_suffixes() -> tuple[str, ...]:
    """What the library reads, lower case with the dot: ``(".vmd", ".bvh")``."""
    from engine.formats import table

    return table.motion_suffixes()


def import_kinds() -> str:
    """The formats the library reads as a user names them: ``"BVH, VMD"``."""
    from engine.formats import table

    return table.motion_kinds()


def import_patterns() -> str:
    """The suffixes as a file dialog's patterns: ``"*.vmd *.bvh"``."""
    return " ".join(f"*{s}" for s in import_suffixes())


def read_on_a_model(paths) -> bool:
    """Whether any file among ``paths`` (folders searched, recursively) is of a format whose
    reader takes the model it was made for (VMD's ``model`` read option)."""
    from engine.formats import table

    suffixes = {s for f in table.readable() if "model" in f.read_defaults() for s in f.suffixes}
    for p in map(Path, paths):
        if p.is_dir():
            if any(q.suffix.lower() in suffixes and q.is_file() for q in p.rglob("*")):
                return True
        elif p.suffix.lower() in suffixes:
            return True
    return False


def is_motion(path) -> bool:
    """A folder (of motion files), or a file of a format the library reads."""
    p = Path(path)
    return p.is_dir() or p.suffix.lower() in import_suffixes()
