"""The group edits the views ask for (the stage view, Edit ▸ Group, the timeline's bar menu), as undo commands.

``GroupEdits`` works for a ``DocumentController`` (its ``model``, ``prompter`` and
``push``). Each edit works out the new group settings with ``engine.project_group``
and pushes one ``GroupCommand`` holding the group before and after (nothing when
nothing would change).

Which bar a formation edit is on: the selected bar (the first of a range), else the bar
at the play head (``clock``, the window's playback position; 0 s without one). Which
bars and dancers a mode is on: the selected bars, for every dancer, led by the current
one (the timeline row last clicked); mirror mirrors every other dancer from the leader, or
the ones chosen (``set_mirrored``).
"""
from __future__ import annotations

from typing import Callable, Optional

from engine import project_group

from . import i18n
from .commands import GroupCommand
from .models import stage
from .wording import mode_name, preset_label


def takes_chain(model):
    """``chain(move, k)`` for ``engine.project_group``'s edits: the move ``k`` bars on in its take
    in the model's library (a group move cut in parts reads its later parts' members with it)."""
    from engine.group.modes import successor

    library = model.library
    return None if library is None else (lambda seg, k: successor(library, seg, k))


def _bars_words(bars) -> str:
    return f"{bars[0] + 1}" if len(bars) == 1 else f"{bars[0] + 1}–{bars[-1] + 1}"


class GroupEdits:
    """Formation keyframes, presets, travel counts, hold on spot, modes and contacts."""

    def __init__(self, doc):
        self.doc = doc  # the DocumentController
        self.clock: Callable[[], float] = lambda: 0.0  # the play head (s): the window gives its playback's

    # ------------------------------------------------------------------ where
    def target_bar(self) -> Optional[int]:
        """The bar a formation edit is on: the selected one, else the one at the play head."""
        m = self.doc.model
        if m.song is None or not m.n_bars:
            return None
        if m.selected_bar is not None:
            return min(m.selected_bars())
        bar = m.bar_at_time(float(self.clock()))
        return 0 if bar is None else bar

    def keyframe(self, bar: Optional[int] = None) -> Optional[dict]:
        """The formation keyframe on ``bar`` (default the target bar), or None."""
        bar = self.target_bar() if bar is None else bar
        return None if bar is None else project_group.formation_at(self.doc.model.group, bar)

    def _push(self, after: dict, say: Callable[[], str]) -> bool:
        m = self.doc.model
        cmd = GroupCommand(m, m.group, after, say)
        if not cmd.changes_anything:
            return False
        self.doc.push(cmd)
        return True

    # ------------------------------------------------------------------ formations
    def move_spot(self, dancer: int, x: float, z: float, bar: Optional[int] = None) -> bool:
        """Dancer ``dancer`` to ``(x, z)`` m in the keyframe on ``bar`` (default the target bar;
        made from the spots in force there when it has none). Not a member of a group move on a bar
        after its first (up to the one after its last, where it arrives back): there the capture
        places it (``engine.group.routine``), and the editor says so instead."""
        m = self.doc.model
        bar = self.target_bar() if bar is None else int(bar)
        if bar is None or not 0 <= dancer < m.n_dancers:
            return False
        move = next((s for s in m.group.get("modes", []) if s["mode"] == "routine" and dancer in s["dancers"]
                     and s["first"] < bar <= s["last"] + 1), None)
        if move is not None:  # the capture places its members there: a keyframe would change nothing
            self.doc.prompter.info(i18n.tr("{name} is in a group move on bar {bar}: its dancers stand where their "
                                           "capture puts them. Drag them on its first bar ({first}) to move the "
                                           "whole group.", name=m.dancer(dancer).name, bar=bar + 1,
                                           first=move["first"] + 1))
            return False
        after = project_group.group_with_spot(m.group, bar, int(dancer), x, z, stage.spots_at_bar(m, bar))
        name = m.dancer(dancer).name
        return self._push(after, lambda: i18n.tr("Move {name} on the stage at bar {bar}", name=name, bar=bar + 1))

    def preset(self, name: str, bar: Optional[int] = None) -> bool:
        """The keyframe on ``bar`` (default the target bar) set to the preset ``name``."""
        m = self.doc.model
        bar = self.target_bar() if bar is None else int(bar)
        if bar is None:
            return False
        after = project_group.group_with_formation(m.group, bar, stage.preset_spots(name, m.n_dancers))
        return self._push(after, lambda: i18n.tr("Formation {name} at bar {bar}", name=preset_label(name), bar=bar + 1))

    def remove_keyframe(self, bar: Optional[int] = None) -> bool:
        m = self.doc.model
        bar = self.target_bar() if bar is None else int(bar)
        if bar is None or project_group.formation_at(m.group, bar) is None:
            return False
        after = project_group.group_without_formation(m.group, bar)
        return self._push(after, lambda: i18n.tr("Remove the formation at bar {bar}", bar=bar + 1))

    def set_travel_counts(self, counts: Optional[int], bar: Optional[int] = None) -> bool:
        """The counts the dancers travel over into the keyframe on ``bar`` (None: the bar before it)."""
        m = self.doc.model
        bar = self.target_bar() if bar is None else int(bar)
        kf = None if bar is None else project_group.formation_at(m.group, bar)
        if kf is None:
            return False
        after = project_group.group_with_formation(m.group, bar, kf["spots"], travel_counts=counts)
        if counts is None:
            return self._push(after, lambda: i18n.tr("Travel over the bar before bar {bar}", bar=bar + 1))
        return self._push(after, lambda: i18n.tr("Travel over %n counts into bar {bar}", None, int(counts), bar=bar + 1))

    def set_hold_on_spot(self, on: bool) -> bool:
        m = self.doc.model
        after = dict(m.group, hold_on_spot=bool(on))
        return self._push(after, (lambda: i18n.tr("Hold the dancers on their spots")) if on
                          else (lambda: i18n.tr("Let the dancers travel with their moves")))

    # ------------------------------------------------------------------ modes and contacts
    def set_mode(self, mode: str, canon_counts: int = 1) -> bool:
        """``mode`` on the selected bars for every dancer, led by the current one."""
        m = self.doc.model
        bars = m.selected_bars()
        if not bars or m.n_dancers < 2:
            if m.n_dancers < 2:
                self.doc.prompter.info(i18n.tr("Add a dancer first: a mode is for two dancers or more."))
            return False
        first, last = bars[0], bars[-1]
        after = project_group.group_with_mode(m.group, first, last, range(m.n_dancers), mode,
                                              leader=m.current_dancer, canon_counts=canon_counts,
                                              chain=takes_chain(m))
        span = _bars_words(bars)
        return self._push(after, lambda: i18n.tr("{mode} on bars {bars}", mode=mode_name(mode, canon_counts), bars=span))

    def mirrored(self) -> list[int]:
        """The dancers mirrored on the first selected bar in a mirror led by the current dancer."""
        m = self.doc.model
        bars = m.selected_bars()
        span = project_group.mode_at(m.group, bars[0], m.current_dancer) if bars else None
        ok = span is not None and span["mode"] == "mirror" and span["leader"] == m.current_dancer
        return list(span["mirrored"]) if ok else []

    def set_mirrored(self, dancer: int, on: bool) -> bool:
        """A mirror on the selected bars, led by the current dancer, with ``dancer`` mirrored or
        not (the others as the mirror there says: the chosen ones instead of every other)."""
        m = self.doc.model
        bars = m.selected_bars()
        if not bars or m.n_dancers < 2 or dancer == m.current_dancer or not 0 <= dancer < m.n_dancers:
            return False
        chosen = set(self.mirrored())
        chosen = chosen | {int(dancer)} if on else chosen - {int(dancer)}
        after = project_group.group_with_mode(m.group, bars[0], bars[-1], range(m.n_dancers), "mirror",
                                              leader=m.current_dancer, mirrored=sorted(chosen), chain=takes_chain(m))
        name, span = m.dancer(dancer).name, _bars_words(bars)
        if on:
            return self._push(after, lambda: i18n.tr("Mirror {name} on bars {bars}", name=name, bars=span))
        return self._push(after, lambda: i18n.tr("Do not mirror {name} on bars {bars}", name=name, bars=span))

    def set_contact(self, a: int, b: int, allowed: bool = True) -> bool:
        """Dancers ``a`` and ``b`` allowed to touch (a partner hold), or no longer."""
        m = self.doc.model
        if a == b or not (0 <= a < m.n_dancers and 0 <= b < m.n_dancers):
            return False
        after = project_group.group_with_contact(m.group, a, b, allowed)
        one, two = m.dancer(a).name, m.dancer(b).name
        if allowed:
            return self._push(after, lambda: i18n.tr("Allow contact between {a} and {b}", a=one, b=two))
        return self._push(after, lambda: i18n.tr("No contact between {a} and {b}", a=one, b=two))

    def contact_allowed(self, a: int, b: int) -> bool:
        return sorted((int(a), int(b))) in self.doc.model.group.get("contacts", [])
