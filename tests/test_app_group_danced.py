"""The timeline shows what each dancer dances (issue 26, editor leftovers; pytest-qt, on the
built-in demo): right after a mode is set, a follower's bars hold its leader's moves (mirrored
twins, or the moves it dances late in a canon), the candidate panel says so, and the group
staged on a worker dances the same moves, before any new Generate.
"""
from __future__ import annotations

import numpy as np

from test_app_support import home  # noqa: F401

from test_app_dancers import demo_window  # noqa: E402,F401  (the demo in a shown window)
from test_app_group_play import _generated_trio  # noqa: E402  (three dancers, generated)


def _moves(rows):
    return [[st.segment for st in row] for row in rows]


def test_a_mode_set_shows_the_leaders_moves_on_the_followers_rows_at_once(demo_window):
    win = demo_window
    m = _generated_trio(win)
    own = _moves(m.dancers()[k].bars for k in range(3))
    assert own[1][2:6] != own[0][2:6]  # each their own before
    m.set_current_dancer(0)
    m.set_selection(2, 5)
    assert win.document.group.set_mode("unison")
    shown = _moves(win.timeline.bars_item.rows)
    assert shown[1][2:6] == own[0][2:6] and shown[2][2:6] == own[0][2:6]  # the leader's, at once
    assert shown[1][6:] == own[1][6:] and shown[1][:2] == own[1][:2]  # outside the span: its own
    m.set_current_dancer(1)
    m.set_selection(3, 3)
    assert win.wait_idle(300) and win.errors == []
    assert "unison with " + m.dancer(0).name in win.panel.title.text()
    staged = [[int(s) for s in x.dance.assignments] for x in m.staged.dancers]
    assert staged == shown  # the viewport's group dances what the timeline shows

    m.set_current_dancer(0)
    m.set_selection(2, 5)
    assert win.document.group.set_mode("mirror")  # dancer 2 (one place from the leader) mirrored
    shown = _moves(win.timeline.bars_item.rows)
    twins = [m.library.segment(s).mirror_of for s in own[0][2:6]]
    assert shown[1][2:6] == twins and shown[2][2:6] == own[0][2:6]
    m.set_current_dancer(1)
    m.set_selection(2, 2)
    assert win.wait_idle(300) and win.errors == []
    assert m.dancer(0).name + "'s, mirrored" in win.panel.title.text()
    assert [[int(s) for s in x.dance.assignments] for x in m.staged.dancers] == shown

    m.set_current_dancer(0)
    m.set_selection(2, 5)
    assert win.document.group.set_mode("canon", 4)  # a bar late each: dancer 2 one, dancer 3 two
    shown = _moves(win.timeline.bars_item.rows)
    assert shown[1][2:6] == own[0][1:5] and shown[2][2:6] == own[0][0:4]
    assert shown[1][6:] == own[1][6:]
    m.set_current_dancer(2)
    m.set_selection(4, 4)
    assert win.wait_idle(300) and win.errors == []
    assert m.dancer(0).name + "'s, 8 counts late" in win.panel.title.text()


def _overlapping(tl) -> list[str]:
    """The bar numbers shown whose box meets the current dancer's name (scene geometry)."""
    name = tl.names[tl.model.current_dancer].sceneBoundingRect()
    return [t.toPlainText() for t in tl.labels if t.isVisible() and t.sceneBoundingRect().intersects(name)]


def test_the_first_bar_number_stands_clear_of_the_dancers_name(demo_window, qtbot, tmp_path):
    import os

    win = demo_window
    m, tl = win.model, win.timeline
    win.document.dancers.add()
    win.document.dancers.add()
    m.dancer(0)  # three rows, names at the left edge
    tl.zoom(8.0)  # bars wide enough for a number beside a name
    tl.plot.getViewBox().setXRange(float(m.bar_time(0)[0]) - 0.2, float(m.bar_time(6)[0]), padding=0)
    for k in (2, 0, 1):
        m.set_current_dancer(k)
        qtbot.wait(20)
        assert _overlapping(tl) == [], k
        assert tl.labels[0].isVisible()  # bar 1's number moved right of the name, in its bar
        first = tl.labels[0].sceneBoundingRect()
        assert first.left() >= tl.names[k].sceneBoundingRect().right()
        assert tl.labels[0].pos().x() < m.bar_time(0)[1]
    shot = os.environ.get("FURITSUKE_SHOT")
    if shot:
        tl.grab().save(shot)
    # scrolled on, the number stands on its bar's downbeat again
    tl.plot.getViewBox().setXRange(float(m.bar_time(3)[0]) - 5.0, float(m.bar_time(9)[0]), padding=0)
    qtbot.wait(20)
    assert _overlapping(tl) == []
    assert tl.labels[8].pos().x() == m.bar_time(8)[0]


def _in_unison(win):
    """A generated trio with bars 3-6 in unison (dancer 1 leads); dancer 2 current on bar 4.
    Returns the model and each dancer's own moves."""
    m = _generated_trio(win)
    own = _moves(m.dancers()[k].bars for k in range(3))
    m.set_current_dancer(0)
    m.set_selection(2, 5)
    assert win.document.group.set_mode("unison")
    m.set_current_dancer(1)
    m.set_selection(3, 3)
    assert win.wait_idle(300) and win.errors == []
    assert own[1][3] != own[0][3]  # the follower's own move is not the one it dances
    return m, own


def test_more_like_this_bars_move_starts_from_the_move_the_dancer_dances(demo_window, monkeypatch):
    """A follower in unison: "More like this bar's move" (timeline) and "More like the move playing
    now" (viewport) start from the leader's move it dances there, not from its own bar's move."""
    win = demo_window
    m, own = _in_unison(win)
    asked = []
    monkeypatch.setattr(win.document, "more_like", lambda seg, bar=None: asked.append((seg, bar)))
    win._update_actions()
    assert win.act_more_like.isEnabled()
    win.act_more_like.trigger()
    monkeypatch.setattr(win.playback, "position", lambda: float(sum(m.bar_time(4))) / 2)
    win.more_like_playing()
    assert asked == [(own[0][3], 3), (own[0][4], 4)]
    win.document.clear()  # the follower's own bar now holds no move; it still dances the leader's
    assert m.bar(3).segment is None and m.danced_move(3) == own[0][3]
    assert win.act_more_like.isEnabled()
    win.act_more_like.trigger()
    assert asked[-1] == (own[0][3], 3)


def test_more_like_this_bars_move_searches_from_the_leaders_move(demo_window):
    win = demo_window
    m, own = _in_unison(win)
    win.act_more_like.trigger()
    assert win.wait_idle(300) and win.errors == []
    assert win.undo_stack.undoText() == f"More like segment {own[0][3]} in bar 4"
    assert m.searches.pages is m.dancer(1).pages and m.session_entry(3).k == 1  # the follower's search


def test_the_move_map_marks_the_moves_the_current_dancer_dances(demo_window, qtbot):
    """The map's "moves already set in the dance" are those the current dancer dances: in unison,
    the leader's moves on the span, its own elsewhere; drawn as soon as the mode is set."""
    win = demo_window
    win.move_map_dock.show()
    panel = win.move_map_dock.widget()
    qtbot.waitUntil(lambda: panel.maps.map is not None, timeout=180_000)
    m, own = _in_unison(win)
    danced = own[1][:2] + own[0][2:6] + own[1][6:]
    want = set(panel.maps.rows_of(sorted({s for s in danced if s is not None})).tolist())
    assert set(own[0][2:6]) - set(own[1])  # a leader's move the follower has on no bar of its own
    assert set(panel.maps.marked(3)["dance"].tolist()) == want
    drawn = np.stack([panel.overlays["dance"].data["x"], panel.overlays["dance"].data["y"]], axis=1)
    xy = panel.maps.map.xy[sorted(want)]
    assert np.allclose(np.sort(drawn, axis=0), np.sort(xy, axis=0))
    m.set_current_dancer(0)  # the leader: its own moves
    qtbot.wait(10)
    lead = set(panel.maps.rows_of(sorted({s for s in own[0] if s is not None})).tolist())
    assert set(panel.maps.marked(3)["dance"].tolist()) == lead
    assert len(panel.overlays["dance"].data) == len(lead)
