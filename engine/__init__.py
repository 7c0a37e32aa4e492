"""Furitsuke's engine: pure numpy/scipy (numba for the search kernel), no Qt; for scripts, the CLI and tests.

The public API is small and named for the domain; import from here:
``Song``, ``Library``, ``Segment``, ``SearchSession``, ``Dance`` (see docs/ARCHITECTURE.md).
Names resolve lazily so ``import engine`` stays fast.
"""
from __future__ import annotations

import importlib

# The one place the version is written (pyproject.toml reads it from here).
__version__ = "0.1.0"

_EXPORTS = {
    "Skeleton": "engine.motion.skeleton",
    "Motion": "engine.motion.skeleton",
    "CANONICAL": "engine.motion.skeleton",
    "Song": "engine.music.song",
    "Library": "engine.library.store",
    "Segment": "engine.library.store",
    "SearchSession": "engine.search.session",
    "Dance": "engine.dance.compose",
    "Progress": "engine.progress",
    "InputError": "engine.errors",
    "Cancelled": "engine.errors",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'engine' has no attribute {name!r}")
