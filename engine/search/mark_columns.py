"""The ``Sim`` columns one Search press folds in, by library row and body part.

A Good or Not like this mark is on the whole body (the default) or on one body
part (``engine.library.features.BODY_PARTS``): the search then weighs ``Sim``
on that part's links only, for that mark (``similarity_rows(..., part=)``).
A press therefore folds columns of more than one kind: the page's whole-body
columns (what ``min_D`` and whole-body marks need; ``prepare_search`` may have
computed them), and for a part mark the part's columns of the mark and, on
guided pages, of the page's other moves (the press's comparison "this move's
arms are nearer to what I want than the page's other moves'" is made on the
part). :class:`MarkColumns` keeps them and hands out any set of them, in order.
"""
from __future__ import annotations

import numpy as np

from engine.library.features import BODY_PARTS, WHOLE_BODY


class MarkColumns:
    """Columns ``(N,)`` of ``Sim`` against library rows, each under ``(row, part)``."""

    def __init__(self, n: int):
        self.n = int(n)
        self._at: dict[tuple[int, str], tuple[np.ndarray, int]] = {}

    def put(self, rows, part: str, sims: np.ndarray) -> None:
        """``sims (N, len(rows))``: column ``j`` is ``Sim`` on ``part`` against ``rows[j]``."""
        for j, r in enumerate(np.asarray(rows, dtype=np.int64).tolist()):
            self._at[(int(r), part)] = (sims, j)

    def has(self, row: int, part: str) -> bool:
        return (int(row), part) in self._at

    def __call__(self, rows, part: str = WHOLE_BODY) -> np.ndarray:
        """The columns of ``rows`` on ``part``, side by side: ``(N, len(rows)) float32``."""
        return self.pairs([(r, part) for r in rows])

    def pairs(self, pairs) -> np.ndarray:
        """The columns of ``(row, part)`` pairs, side by side, column-major."""
        out = np.empty((self.n, len(pairs)), dtype=np.float32, order="F")
        for j, (r, part) in enumerate(pairs):
            sims, c = self._at[(int(r), part)]
            out[:, j] = sims[:, c]
        return out


def by_part(rows, part_of) -> list[tuple[str, list[int]]]:
    """``rows`` grouped by their part (``part_of[row]``, whole body when absent),
    the whole body first, then in ``BODY_PARTS`` order; each group keeps the rows' order."""
    groups: dict[str, list[int]] = {}
    for r in rows:
        groups.setdefault(part_of.get(int(r), WHOLE_BODY), []).append(int(r))
    return [(p, groups[p]) for p in BODY_PARTS if p in groups]


def cover_part(good, parts) -> str:
    """The part a guided page covers the plausible moves on: the one every Good
    mark (``good``, ids) is on when they share one (``parts``: ``{id: part}``,
    whole body when absent), else the whole body. A creator who marked only
    arms asks for arms: a page spread over the legs of the moves with those
    arms spends its picks on what they do not judge."""
    on = {parts.get(int(i), WHOLE_BODY) for i in good}
    return on.pop() if len(on) == 1 else WHOLE_BODY


def check_parts(parts) -> dict[int, str]:
    """``{segment id: part}`` from a mapping or ``[[id, part], ...]`` (JSON), the
    whole-body entries left out (no entry means the whole body). ``ValueError``
    for a part that is not one of ``BODY_PARTS`` or an id that is not an integer."""
    if parts is None:
        return {}
    items = parts.items() if isinstance(parts, dict) else parts
    out: dict[int, str] = {}
    for item in items:
        if not isinstance(item, (list, tuple)) or len(item) != 2:
            raise ValueError(f"a mark's body part must be [id, part], not {item!r}")
        i, part = item
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)):
            raise ValueError(f"a mark's segment id must be an integer, not {i!r}")
        if part not in BODY_PARTS:
            raise ValueError(f"unknown body part {part!r} (one of {', '.join(BODY_PARTS)})")
        if part != WHOLE_BODY:
            out[int(i)] = str(part)
    return out


def parts_to_json(parts: dict[int, str]) -> list[list]:
    """``[[id, part], ...]``, the JSON form :func:`check_parts` reads."""
    return [[int(i), str(p)] for i, p in parts.items()]
