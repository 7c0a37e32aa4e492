"""Errors the engine raises for bad input. Each names the file and the problem."""
from __future__ import annotations


class FuritsukeError(Exception):
    """Base class: a problem a user can act on (never a programming error)."""


class InputError(FuritsukeError):
    """A user's file cannot be used. ``str(err)`` is a one-line message naming it."""

    def __init__(self, path, problem: str):
        self.path = str(path) if path is not None else None
        self.problem = problem
        super().__init__(f"{self.path}: {problem}" if self.path else problem)


class Cancelled(FuritsukeError):
    """A long job was cancelled by the user through its Progress object."""
