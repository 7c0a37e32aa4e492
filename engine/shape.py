"""The shape checks of a parsed JSON document (a project, its group settings): one wording.

A user's file is parsed as JSON and then checked field by field; each check
raises ``ShapeError`` with words a user can read ("the grid's bpm must be a
number from 20 to 400, not \"fast\""), which the reader turns into one
``InputError`` naming the file (``engine.project.validate``). Numbers are
finite JSON numbers only (true/false are not numbers; a NaN or an integer
with hundreds of digits is refused), and what is shown of a bad value is cut
to 40 characters.
"""
from __future__ import annotations

import json
import math


class ShapeError(Exception):
    """A shape problem, turned into one InputError by the reader."""


def is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def is_number(v) -> bool:
    """A finite JSON number (true/false are not numbers here)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    return abs(v) < 10 ** 300 if isinstance(v, int) else math.isfinite(v)


def kind(v) -> str:
    """What ``v`` is, in words ("a list", "text", "null")."""
    if v is None:
        return "null"
    return {bool: "true/false", int: "a number", float: "a number", str: "text", list: "a list",
            dict: "an object"}.get(type(v), type(v).__name__)


def short(v) -> str:
    """``v`` as it may be shown in a message: its JSON, or its kind, at most 40 characters."""
    text = json.dumps(v) if isinstance(v, (str, int, float, bool, type(None))) else kind(v)
    if isinstance(v, int) and not isinstance(v, bool) and abs(v) > 10 ** 15:
        text = f"a {len(str(abs(v)))}-digit number"
    return text if len(text) <= 40 else text[:37] + "..."


def number(v, where: str, lo: float, hi: float) -> float:
    if not is_number(v) or not lo <= float(v) <= hi:
        raise ShapeError(f"{where} must be a number from {lo:g} to {hi:g}, not {short(v)}")
    return float(v)


def obj(v, where: str) -> dict:
    if not isinstance(v, dict):
        raise ShapeError(f"{where} must be an object, not {kind(v)}")
    return v
