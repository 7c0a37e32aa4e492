"""What the editor says of a staged group's solver records, in the editor's language.

The solver (``engine.group.solve``) keeps plain records: an ``Action`` (``kind``, ``bar``,
``pair``, ``params``) for every fix it kept and an ``Unsolved`` (``bar``, ``pair``, ``reason``
code, ``frames``) for every overlap it left. Their English ``.text`` is for the command line;
here each is said again from its codes and numbers, with the dancers' names.
"""
from __future__ import annotations

from . import i18n

KINDS = ("stagger", "curve", "widen", "tether")  # in the order the solver tries them


def _kind_count(kind: str, count: int) -> str:
    if kind == "stagger":
        return i18n.tr("{count} staggered", count=count)
    if kind == "curve":
        return i18n.tr("{count} curved", count=count)
    if kind == "widen":
        return i18n.tr("{count} widened", count=count)
    return i18n.tr("{count} tethered", count=count)


def reason_text(reason: str) -> str:
    """Why an overlap was left (``engine.group.solve.REASONS``' codes)."""
    if reason == "same_spot":
        return i18n.tr("the two dancers are given one spot")
    if reason == "stage_too_small":
        return i18n.tr("they overlap even at the widest spacing the stage allows")
    if reason == "no_fix":
        return i18n.tr("no staggered start, curved path or wider spacing keeps them apart")
    return reason


def unsolved_text(u, names) -> str:
    """One overlap left: who, how long, why (the timeline's tooltip on its red bar)."""
    a, b = (names[i] for i in u.pair)
    return i18n.tr("Bar {bar}: {a} and {b} overlap in {frames} frames: {reason}", bar=u.bar + 1, a=a, b=b,
                   frames=u.frames, reason=reason_text(u.reason))


def solved_summary(solved) -> str:
    """The status line's words for what the solver did: "Dancers kept apart: 2 staggered, 1
    curved", then the overlaps left, if any; "" when it had nothing to do."""
    parts = []
    counts = {k: sum(a.kind == k for a in solved.actions) for k in KINDS}
    done = [_kind_count(k, n) for k, n in counts.items() if n]
    if done:
        parts.append(i18n.tr("Dancers kept apart: {actions}", actions=i18n.tr(", ").join(done)))
    off = sum(bool(a.params.get("off_stage")) for a in solved.actions)
    if off:
        parts.append(i18n.tr("%n past the stage's edge (nothing on it kept them apart)", None, off))
    if solved.unsolved:
        parts.append(i18n.tr("%n overlaps left, red on the timeline", None, len(solved.unsolved)))
    return i18n.tr("; ").join(parts)
