"""What the editor says about its results, in a creator's words instead of the engine's numbers."""
from __future__ import annotations

import functools
import re
from pathlib import PurePath

import numpy as np

from . import i18n

MIRRORED = "⇋"  # the mark of a mirrored copy in a move's label

# Join cost C = 1 / S with S = S_pose + S_move in [0, 2] (engine/dance/connect.py):
# S >= 1 (C <= 1) the two poses and movements agree well; S < 0.5 (C > 2) they clearly do not.
SMOOTH_COST = 1.0
ABRUPT_COST = 2.0


def joins_word(join_costs) -> str:
    """"smooth", "mostly smooth", or "N abrupt" for a dance's joins."""
    c = np.asarray(join_costs, dtype=np.float64)
    c = c[np.isfinite(c)]
    if len(c) == 0:
        return i18n.tr("smooth")
    abrupt = int(np.sum(c > ABRUPT_COST))
    if abrupt:
        return i18n.tr("{count} abrupt", count=abrupt)
    return i18n.tr("smooth") if np.mean(c <= SMOOTH_COST) >= 0.9 else i18n.tr("mostly smooth")


def generated_message(dance) -> str:
    """"Generated 34 bars (joins: smooth)"."""
    return i18n.tr("Generated %n bars (joins: {joins})", None, len(dance.assignments),
                   joins=joins_word(getattr(dance, "join_costs", ())))


def move_label(library, seg_id: int) -> str:
    """A move as the editor names it: its take's file name and its index in the take
    ("salsa #3", "salsa #3 mirrored"); the bare id when the library lacks it."""
    try:
        s = library.segment(int(seg_id))
    except Exception:
        return str(seg_id)
    # the candidate cards' words: "61_07 #3", "61_07 #3 ⇋"
    return f"{take_name(library, s.source_path)} #{s.index}" + (f" {MIRRORED}" if s.mirrored else "")


def take_short_names(paths) -> dict[str, str]:
    """Each take's short name: its file name without extension, less the words
    every take of its folder shares at the start or the end, numbers excepted
    (``60_01_scaled`` and ``61_01_scaled`` are ``60_01`` and ``61_01``), so what
    tells takes apart is what stays in view."""
    by_folder: dict[str, list[str]] = {}
    for p in paths:
        by_folder.setdefault(str(PurePath(str(p)).parent), []).append(str(p))
    out = {}
    for folder, members in by_folder.items():
        words = [re.split(r"([_\- ])", PurePath(m).stem) for m in members]
        lead = trail = 0
        if len(members) > 1:
            shortest = min(len(w) for w in words)
            # shared words, and never a number (a take's number is what names it: 60_01, 61_01)
            while lead < shortest - 1 and len({tuple(w[:lead + 2]) for w in words}) == 1 \
                    and not any(ch.isdigit() for ch in words[0][lead]):
                lead += 2  # a word and its separator
            while trail < shortest - lead - 1 and len({tuple(w[len(w) - trail - 2:]) for w in words}) == 1 \
                    and not any(ch.isdigit() for ch in words[0][len(words[0]) - trail - 1]):
                trail += 2
        for m, w in zip(members, words):
            core = "".join(w[lead: len(w) - trail if trail else None]).strip("_- ")
            out[m] = core or PurePath(m).stem
    return out


@functools.lru_cache(maxsize=4)
def _short_names(paths: tuple) -> dict[str, str]:
    """``take_short_names`` once per library contents: every refresh of the panel asks
    (about 15 ms for 1,600 takes, and it grows with the library)."""
    return take_short_names(paths)


def take_name(library, path) -> str:
    """A take as the editor names it everywhere (cards, header, Library panel, messages, undo):
    its short name among the library's takes (``take_short_names``), else its file name."""
    short = _short_names(tuple(str(t.path) for t in getattr(library, "takes", None) or []))
    return short.get(str(path), PurePath(str(path)).stem)


def preset_label(name: str) -> str:
    """A formation preset (``engine.group.stage.PRESETS``) as the menus name it."""
    return {"line": i18n.tr("Line"), "v": i18n.tr("V"), "diagonal": i18n.tr("Diagonal"),
            "circle": i18n.tr("Circle"), "rows": i18n.tr("Two rows")}[name]


def mode_name(mode: str, canon_counts: int = 1) -> str:
    """A group mode (``engine.project_group.GROUP_MODES``) as the menus and the undo history name it."""
    if mode == "canon":
        return i18n.tr("Canon by %n counts", None, int(canon_counts))
    return {"own": i18n.tr("Each their own"), "unison": i18n.tr("Unison"), "mirror": i18n.tr("Mirror"),
            "routine": i18n.tr("Group move")}[mode]


def mode_abbreviation(mode: str, canon_counts: int = 1) -> str:
    """The few letters the timeline's mode band shows."""
    if mode == "canon":
        return i18n.tr("Canon ×{counts}", counts=int(canon_counts))
    return mode_name(mode, canon_counts)


def danced_how(model, dancer: int, bar: int):
    """Why ``dancer`` dances what it does on ``bar`` when a mode decides it (``model.danced``):
    "unison with Ana", "Ana's, mirrored", "Ana's, 2 counts late", "group move"; None for its own move."""
    move, src, _src_bar, mode = model.danced()[dancer][bar]
    if mode in ("own", "unison", "mirror", "canon") and src == dancer:
        return None  # its own move (a span's leader: the others follow it)
    if mode == "routine":
        return i18n.tr("group move")
    span = next((s for s in model.group.get("modes", []) if s["first"] <= bar <= s["last"] and dancer in s["dancers"]),
                None)
    name = model.dancer(span["leader"] if span is not None else src).name
    if mode == "mirror" and span is not None and dancer in span["mirrored"]:
        return i18n.tr("{name}'s, mirrored", name=name)
    if mode == "canon" and span is not None:
        rank = [d for d in span["dancers"] if d != span["leader"]].index(dancer) + 1
        return i18n.tr("{name}'s, %n counts late", None, rank * int(span["canon_counts"]), name=name)
    return i18n.tr("unison with {name}", name=name)
