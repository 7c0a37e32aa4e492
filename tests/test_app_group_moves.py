"""Edit ▸ Set Group Move from Routine (issue 26 item 4; pytest-qt, no window): the takes danced
together with the current dancer's move, on the selected bars, one member per dancer from the
current one on, saved in the group settings, as one undo step that undoes exactly.

On the demo song and a generated trio (``engine.demo.routine``), imported as one routine."""
from __future__ import annotations

import pytest

from test_app_support import demo_song, home  # noqa: F401  (sets QT_QPA_PLATFORM)

from app.commands import SetSegmentCommand  # noqa: E402
from app.document import DocumentController  # noqa: E402
from app.prompter import Prompter  # noqa: E402


class Said(Prompter):
    def __init__(self):
        super().__init__()
        self.said = []

    def info(self, message: str) -> None:
        self.said.append(message)


@pytest.fixture
def doc(qapp, home, tmp_path):  # noqa: F811
    from engine.demo.routine import TRIO_SPOTS, add_routine
    from engine.library.store import Library

    d = DocumentController(Said())
    lib = Library.open(tmp_path / "trio.sqlite")
    takes = add_routine(lib, tmp_path / "generated_routine", spots=TRIO_SPOTS)
    d.model.set_library(lib, str(tmp_path / "trio.sqlite"))
    d.model.set_song(demo_song())
    d.takes = takes
    yield d
    d.jobs.cancel_all()
    d.wait_idle(60)
    d.close()
    lib.close()


def _lead_move(doc, index=1):
    return next(s for s in doc.model.library.segments
                if s.take_id == doc.takes[0] and not s.mirrored and s.index == index)


def test_set_group_move_gives_each_dancer_a_member_in_one_undo_step(doc):
    m, stack = doc.model, doc.undo_stack
    doc.dancers.add()
    doc.dancers.add()
    doc.dancers.select(0)
    seg = _lead_move(doc)
    doc.push(SetSegmentCommand(m, 2, seg.id))
    m.set_selection(2, 4)
    before, count = m.snapshot(), stack.count()
    assert doc.group_moves.can_set()
    assert doc.group_moves.set_from_routine()
    assert stack.count() == count + 1 and stack.text(count) == "Set a group move of 3 dancers on bars 3–5"
    mode, = [x for x in m.group["modes"] if x["mode"] == "routine"]
    assert (mode["first"], mode["last"], mode["dancers"], mode["leader"]) == (2, 4, [0, 1, 2], 0)
    lib = m.library
    for d, take in enumerate(doc.takes):
        got = [lib.segment(m.bar(b, d).segment) for b in (2, 3, 4)]
        assert [s.take_id for s in got] == [take] * 3, "each dancer its own member's take"
        assert [s.index for s in got] == [got[0].index, got[0].index + 1, got[0].index + 2]
        assert all(m.bar(b, d).locked for b in (2, 3, 4))
    assert [m.bar(2, d).segment for d in range(3)] == mode["members"]
    after = m.snapshot()
    stack.undo()
    assert m.snapshot() == before
    stack.redo()
    assert m.snapshot() == after


def test_a_group_move_needs_enough_dancers_and_a_routine(doc):
    m, stack = doc.model, doc.undo_stack
    doc.dancers.add()
    doc.dancers.select(0)
    doc.push(SetSegmentCommand(m, 1, _lead_move(doc).id))
    m.set_selection(1, 2)
    count = stack.count()
    assert not doc.group_moves.set_from_routine()  # three members, two dancers
    assert stack.count() == count and "3" in doc.prompter.said[-1]
    m.set_selection(3, 3)  # a bar with no move
    assert not doc.group_moves.can_set() and not doc.group_moves.set_from_routine()
    assert stack.count() == count


def test_why_a_group_move_cannot_start_is_said_in_the_editors_language(doc):
    from PySide6.QtWidgets import QApplication

    from app import i18n

    m = doc.model
    doc.dancers.add()
    doc.dancers.add()
    doc.dancers.select(0)
    doc.push(SetSegmentCommand(m, 1, _lead_move(doc).id))
    m.set_selection(1, m.n_bars - 1)  # longer than the take
    try:
        i18n.install(QApplication.instance(), "ja")
        assert not doc.group_moves.set_from_routine()
        said = doc.prompter.said[-1]
        assert "小節早く終わります" in said and "group move" not in said, said
        i18n.install(QApplication.instance(), "en")
        assert not doc.group_moves.set_from_routine()
        assert doc.prompter.said[-1].endswith("bar(s) before the group move does"), doc.prompter.said[-1]
    finally:
        i18n.install(QApplication.instance(), "en")
