"""The engine's format table (``engine.formats.table``) as the editor reads it.

Views do not import the engine (tests/test_app_layers.py); File ▸ Export builds
its list and option widgets from :func:`export_formats`. A format added to the
table shows up there with no edit here.

The table is imported on first use, not with this module: it brings the writers'
modules that name the options' defaults (MMD's rig among them, ~0.15 s), which the
editor's start need not wait for.
"""
from __future__ import annotations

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
