"""A group move among the group's other edits in the editor (issue 26; pytest-qt): a mode set over
part of it, it set over part of a mode, dancers removed and reordered around it, each a group the
file reader takes, no dancer in two spans on a bar, exact undo; the timeline's band and the stage
view show it in its own colour and words; Generate and the re-staging place its members as
captured relative to each other, no bodies overlapping outside the contact it allows.

On the demo song and the generated trio (``engine.demo.routine``), imported as one routine."""
from __future__ import annotations

import numpy as np
import pytest

from test_app_support import close_window, demo_song, home, shown_window  # noqa: F401

from PySide6.QtGui import QColor  # noqa: E402

from app import i18n  # noqa: E402
from app.commands import SetSegmentCommand  # noqa: E402
from engine import project_group  # noqa: E402
from test_app_group_moves import _lead_move, doc  # noqa: E402,F401  (the trio's library in a document)


def _check(m):
    assert project_group.check_group(m.group, m.n_dancers, m.n_bars) == m.group, "a group the file refuses"
    for b in range(m.n_bars):
        for d in range(m.n_dancers):
            n = sum(s["first"] <= b <= s["last"] and d in s["dancers"] for s in m.group["modes"])
            assert n <= 1, f"dancer {d + 1} is in {n} spans on bar {b + 1}"


def _moves(m):
    return sorted((s["first"], s["last"], tuple(s["dancers"]), tuple(s["members"]))
                  for s in m.group["modes"] if s["mode"] == "routine")


def _set_group_move(doc, first, last, dancer=0):
    m = doc.model
    doc.dancers.select(dancer)
    doc.push(SetSegmentCommand(m, first, _lead_move(doc).id, dancer))
    m.set_selection(first, last)
    assert doc.group_moves.set_from_routine(), doc.prompter.said


def test_modes_and_group_moves_over_each_other_and_dancers_around_them(doc):
    m, stack = doc.model, doc.undo_stack
    for _ in range(3):
        doc.dancers.add()
    m.set_selection(0, 9)
    doc.dancers.select(3)
    assert doc.group.set_mode("unison")
    s0 = m.snapshot()
    _set_group_move(doc, 2, 6)  # a group move over part of the unison: the unison gives way there
    _check(m)
    spans = sorted((s["first"], s["last"], s["mode"], tuple(s["dancers"])) for s in m.group["modes"])
    assert spans == [(0, 1, "unison", (3, 0, 1, 2)), (2, 6, "routine", (0, 1, 2)), (7, 9, "unison", (3, 0, 1, 2))]
    moved = m.snapshot()
    # a mirror over the middle of the group move: the part after it dances on from its takes' moves there
    m.set_selection(4, 4)
    doc.dancers.select(0)
    assert doc.group.set_mode("mirror")
    _check(m)
    assert _moves(m) == [(2, 3, (0, 1, 2), tuple(m.bar(2, d).segment for d in range(3))),
                         (5, 6, (0, 1, 2), tuple(m.bar(5, d).segment for d in range(3)))]
    cut = m.snapshot()
    # the dancers around it: each member goes, or moves, with its dancer
    doc.dancers.remove(1)
    _check(m)
    assert _moves(m) == [(2, 3, (0, 1), tuple(m.bar(2, d).segment for d in range(2))),
                         (5, 6, (0, 1), tuple(m.bar(5, d).segment for d in range(2)))]
    doc.dancers.move(0, 2)
    _check(m)
    assert [s["dancers"] for s in m.group["modes"] if s["mode"] == "routine"] == [[2, 0], [2, 0]]
    assert all(s["members"] == [m.bar(s["first"], d).segment for d in s["dancers"]]
               for s in m.group["modes"] if s["mode"] == "routine")
    stack.undo()
    stack.undo()
    assert m.snapshot() == cut
    stack.undo()
    assert m.snapshot() == moved
    stack.undo()  # the group move, and the lead move it started from
    stack.undo()
    assert m.snapshot() == s0


@pytest.fixture
def trio_window(qtbot, home, tmp_path):  # noqa: F811
    """A shown window on the demo song and the trio's library, three dancers, the stage shown,
    a group move on bars 3-6 from the first dancer's second move, generated."""
    from engine.demo.routine import TRIO_SPOTS, add_routine
    from engine.library.store import Library

    win = shown_window(qtbot, (1400, 900))
    lib = Library.open(tmp_path / "trio.sqlite")
    takes = add_routine(lib, tmp_path / "generated_routine", spots=TRIO_SPOTS)
    win.model.set_library(lib, str(tmp_path / "trio.sqlite"))
    win.model.set_song(demo_song())
    win.document.takes = takes
    win.act_add_dancer.trigger()
    win.act_add_dancer.trigger()
    win.stage_dock.toggleViewAction().trigger()
    qtbot.waitUntil(win.stage_view.isVisible)
    _set_group_move(win.document, 2, 5)
    win.model.set_selection(None)
    win.document.generate()
    assert win.wait_idle(300) and win.errors == [], win.errors
    yield win
    close_window(win)
    win.model.set_library(None)
    lib.close()


def _placed_as_captured(win):
    """The members' roots on the floor against the capture's, pair distance for pair distance over
    the group move's frames (m), and the overlap frames outside the contact allowed."""
    from engine.group import evaluate as gev
    from engine.group.project import spans_from_json
    from engine.group.routine import capture

    m, g = win.model, win.model.staged
    span, = [s for s in spans_from_json(m.group, m.n_dancers, m.n_bars) if s.mode == "routine"]
    a, b, pieces = capture(m.library, m.song, span, g.fps)
    got = np.stack([g.dancers[d].motion.root_pos[a:b][:, [0, 2]] for d in span.dancers])
    want = np.stack([p.root_pos[:, [0, 2]] for p in pieces])
    worst = 0.0
    for i in range(len(span.dancers)):
        for j in range(i + 1, len(span.dancers)):
            worst = max(worst, float(np.max(np.abs(np.linalg.norm(got[i] - got[j], axis=-1)
                                                   - np.linalg.norm(want[i] - want[j], axis=-1)))))
    r = gev.evaluate_group(g, m.song, library=m.library, one_dancer=False)
    return worst, r["intersection_frames"], r["group_moves"]


def test_generate_and_restaging_place_the_members_as_captured(trio_window, qtbot):
    win = trio_window
    m = win.model
    assert win.document.group_play.is_current()
    rows = {d: [m.dancer(d).dance.assignments[b] for b in range(2, 6)] for d in range(3)}
    assert all(rows[d] == [m.bar(b, d).segment for b in range(2, 6)] for d in range(3)), "the members' moves"
    worst, overlaps, moves = _placed_as_captured(win)
    assert worst < 0.05 and overlaps == 0, (worst, overlaps)
    assert moves[0]["formation_error_m"]["max"] < 0.05
    # a formation change stages the group again (nothing planned again): still as captured
    m.set_selection(8)
    win.document.group.preset("v")
    assert win.wait_idle(300) and win.document.group_play.is_current()
    worst, overlaps, _ = _placed_as_captured(win)
    assert worst < 0.05 and overlaps == 0, (worst, overlaps)


def test_the_timeline_and_the_stage_show_the_group_move(trio_window, qtbot):
    from app.views.stage_view import DOT_RADIUS_PX, GROUP_MOVE
    from app.views.timeline_modes import MODE_COLOURS

    win = trio_window
    m, view = win.model, win.stage_view
    layer = win.timeline.modes
    assert sorted(x for x in layer.bands() if x[3] == "routine") == [(d, 2, 5, "routine", 1, False) for d in range(3)]
    tag, = [t for t in layer.tags if t.toPlainText() == i18n.tr("Group move")]
    assert MODE_COLOURS["routine"] not in [MODE_COLOURS[k] for k in ("unison", "mirror", "canon")]
    # a bar of the group move selected: the members where the staged group has them, ringed
    m.set_selection(3)
    staged = m.staged
    f = int(round(m.bar_time(3)[0] * staged.fps))
    want = [[float(x.motion.root_pos[f, 0]), float(x.motion.root_pos[f, 2])] for x in staged.dancers]
    assert np.allclose([s[:2] for s in view.spots], want, atol=1e-6)
    assert view.group_move == [0, 1, 2] and view.caption == "Bar 4: group move"
    img = view.grab().toImage()
    c = view.to_pixel(*view.spots[1][:2])
    ring = QColor(img.pixel(int(c.x() + DOT_RADIUS_PX + 8), int(c.y())))
    assert abs(ring.green() - GROUP_MOVE.green()) < 40 and ring.green() > ring.red() + 40, ring.name()
    m.set_selection(8)  # after it: the keyframe spots again, no ring
    assert view.group_move == [] and view.caption == "Bar 9"
    # the play head in the group move: the staged places, and the caption says so
    m.set_selection(None)
    t = sum(m.bar_time(4)) / 2
    win.playback.positionChanged.emit(t)
    f = int(round(t * staged.fps))
    assert np.allclose([s[:2] for s in view.spots],
                       [[x.motion.root_pos[f, 0], x.motion.root_pos[f, 2]] for x in staged.dancers], atol=1e-6)
    assert view.caption == "Bar 5: group move"


def test_a_group_move_left_with_one_dancer_goes_and_the_editor_says_so(doc):
    m, stack = doc.model, doc.undo_stack
    doc.dancers.add()
    doc.dancers.add()
    _set_group_move(doc, 1, 3)
    bars = [[m.bar(b, d).segment for b in range(1, 4)] for d in range(3)]
    said = len(doc.prompter.said)
    doc.dancers.remove(2)
    assert _moves(m) == [(1, 3, (0, 1), tuple(bars[d][0] for d in range(2)))] and len(doc.prompter.said) == said
    doc.dancers.remove(1)
    _check(m)
    assert _moves(m) == [] and [m.bar(b, 0).segment for b in range(1, 4)] == bars[0], "the bars keep their moves"
    assert doc.prompter.said[-1].startswith("The group move on bars 2–4 went with Dancer 2"), doc.prompter.said
    stack.undo()
    assert _moves(m) == [(1, 3, (0, 1), tuple(bars[d][0] for d in range(2)))]


def test_a_members_dot_dragged_inside_a_group_move_says_where_to_drag_it(doc):
    m, stack = doc.model, doc.undo_stack
    doc.dancers.add()
    doc.dancers.add()
    doc.dancers.add()
    _set_group_move(doc, 2, 4)
    count = stack.count()
    for bar in (3, 5):  # inside, and the bar after it (where the members arrive back from the capture)
        assert not doc.group.move_spot(1, 1.5, -1.0, bar=bar)
        assert stack.count() == count and "first bar (3)" in doc.prompter.said[-1], doc.prompter.said
    assert doc.group.move_spot(3, 1.5, -1.0, bar=3), "a dancer outside the group move is placed as ever"
    assert doc.group.move_spot(1, 1.5, -1.0, bar=2) and doc.group.move_spot(1, 0.5, -1.0, bar=6)
    assert stack.count() == count + 3
