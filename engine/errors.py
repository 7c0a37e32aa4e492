"""Errors the engine raises for bad input. Each names the file and the problem.

The problem is an English sentence; when it is an ``engine.messages.Message``
(as every problem the engine itself states is) it also has a stable ``code`` and
``params`` a front end can translate (``InputError.code`` / ``.params``).
"""
from __future__ import annotations


class FuritsukeError(Exception):
    """Base class: a problem a user can act on (never a programming error)."""


class InputError(FuritsukeError):
    """A user's file cannot be used. ``str(err)`` is a one-line message naming it."""

    def __init__(self, path, problem: str):
        self.path = str(path) if path is not None else None
        self.problem = problem
        super().__init__(f"{self.path}: {problem}" if self.path else problem)

    @property
    def code(self) -> str:
        """The problem's stable code (``"other"`` for a problem given as plain text)."""
        return getattr(self.problem, "code", "other")

    @property
    def params(self) -> dict:
        return dict(getattr(self.problem, "params", {}))


class Cancelled(FuritsukeError):
    """A long job was cancelled by the user through its Progress object."""


class LibraryUnusable(InputError):
    """A motion library file that cannot be opened as it is.

    ``reason`` says why, so a caller can choose what to offer:
    ``"corrupt"`` (damaged or not a library), ``"locked"`` (another process
    holds it; retrying later may work), or ``"newer"`` (written by a newer
    Furitsuke). ``sources`` lists the BVH files the library was built from, as
    far as they are known, so the caller can offer to rebuild it from them
    (``engine.library.rebuild.rebuild``).
    """

    REASONS = ("corrupt", "locked", "newer")

    def __init__(self, path, problem: str, reason: str, sources=()):
        if reason not in self.REASONS:
            raise ValueError(f"unknown reason {reason!r}")
        super().__init__(path, problem)
        self.reason = reason
        self.sources = [str(s) for s in sources]


class CannotWrite(InputError, OSError):
    """A file could not be written where the user asked (missing folder, no
    permission, disk full, a folder in the way). It is also an ``OSError``, so
    code that already tolerates failed writes (caches) keeps doing so."""
