"""View ▸ Stage: the stage view in a dock, kept on what the document holds (issue 26).

What it shows: while the song plays, or when no bar is selected, the dancers' places at the
play head (``app.models.stage.spots_at_time``: the staged group's placed roots, or the
formation keyframes' tracks); paused with a bar selected, the keyframe spots in force at that
bar (``spots_at_bar``), the ones a drag or a preset there edits, except in a group move once
staged: there the members' staged (captured) places at the bar's downbeat
(``shown_spots_at_bar``). A group move's dancers are ringed in its colour and the caption says so. The current dancer (the
timeline row last clicked) has a ring; the caption names the bar and says when a keyframe is
on it; contacts are lines between the dots. A dancer whose place is past the stage's edge
(``stage.past_edge``) is ringed red, and the caption names it.

What it does: a dot clicked makes its dancer the current one (as a click on its timeline
row does); a dragged dot, a preset and a contact go to the document's group edits
(``DocumentController.group``), one undoable command each.
"""
from __future__ import annotations

from PySide6.QtCore import QObject, Qt
from PySide6.QtWidgets import QDockWidget

from .. import i18n
from ..models import stage
from .stage_view import StageView


class StageFollower(QObject):
    """Keeps ``view`` on the window's model, selection and play head."""

    def __init__(self, win, view: StageView):
        super().__init__(view)
        self.win, self.view = win, view
        self.play_head = win.playback.position()  # s, as the playback last said
        m, edits = win.model, win.document.group
        view.set_stage(*stage.stage_size())
        view.spotMoved.connect(lambda i, x, z: edits.move_spot(i, x, z))
        view.presetChosen.connect(lambda name: edits.preset(name))
        view.contactToggled.connect(lambda a, b, on: edits.set_contact(a, b, on))
        view.dancerClicked.connect(win.document.dancers.select)  # that dancer is the one edited now
        for sig in (m.groupChanged, m.dancersChanged, m.selectionChanged, m.songChanged, m.batchEnded):
            sig.connect(self.refresh)
        m.currentDancerChanged.connect(lambda _i: self.refresh())
        staged = getattr(m, "stagedChanged", None)  # a generated group's placed motions (engine.group)
        if staged is not None:
            staged.connect(self.refresh)
        win.playback.positionChanged.connect(self._played)
        win.playback.stateChanged.connect(lambda _playing: self.refresh())
        win.texts.add(self.refresh)
        self.refresh()

    def _played(self, t: float) -> None:
        self.play_head = float(t)
        if self.view.isVisible() and self.view.dragging < 0:
            self.refresh()

    def shown_bar(self):
        """The bar whose keyframe spots are shown, or None while following the play head."""
        m = self.win.model
        if m.selected_bar is None or self.win.playback.is_playing() or m.song is None:
            return None
        return min(m.selected_bars())

    def refresh(self, *_) -> None:
        m, v = self.win.model, self.view
        v.set_dancers(m.dancer_names(), [d.colour for d in m.dancers()])
        bar = self.shown_bar()
        if bar is None:
            t = self.play_head
            spots = stage.spots_at_time(m, t)
            bar = m.bar_at_time(t)
        else:
            spots = stage.shown_spots_at_bar(m, bar)
        past = stage.past_edge(spots)
        v.set_spots(spots)
        v.set_past_edge(past)
        v.set_current(m.current_dancer)
        v.set_contacts(m.group.get("contacts", []))
        moving = stage.group_move_dancers(m, bar)
        v.set_group_move(moving)
        v.set_caption(self._caption(bar, moving, past))

    def _caption(self, bar, moving, past) -> str:
        """What is shown: the bar, a keyframe or group move on it, and who stands past the edge."""
        m = self.win.model
        keyframe = bar is not None and self.win.document.group.keyframe(bar) is not None
        if bar is None:
            text = ""
        elif keyframe and moving:
            text = i18n.tr("Bar {bar}: formation keyframe, group move", bar=bar + 1)
        elif moving:
            text = i18n.tr("Bar {bar}: group move", bar=bar + 1)
        elif keyframe:
            text = i18n.tr("Bar {bar}: formation keyframe", bar=bar + 1)
        else:
            text = i18n.tr("Bar {bar}", bar=bar + 1)
        names = m.dancer_names()
        off = [names[i] for i, metres in enumerate(past) if metres > 0.0 and i < len(names)]
        if off:
            edge = i18n.tr("{names} past the stage's edge", names=", ".join(off))
            text = f"{text} · {edge}" if text else edge
        return text


def stage_dock(win) -> QDockWidget:
    """The stage view docked on the right, hidden at first: View ▸ Stage shows it."""
    view = StageView()
    dock = win.add_dock(view, lambda: i18n.tr("Stage"), "stageDock", Qt.RightDockWidgetArea)
    win.stage_view = view
    win.stage_follower = StageFollower(win, view)
    dock.visibilityChanged.connect(lambda on: on and win.stage_follower.refresh())
    dock.hide()
    return dock
