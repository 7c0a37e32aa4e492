"""Issue 17, the first ten minutes in the editor: widget state of the candidate
labels (4), the timeline (5), the buttons (9), small windows (8), leftovers (10)
and the preview framing (11), checked with pytest-qt."""
from __future__ import annotations

import pytest

from test_app_support import HAS_DISPLAY, demo_paths, demo_song, home  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtCore import QPoint, Qt  # noqa: E402

from app.models.project import ProjectModel  # noqa: E402
from app.views.candidate_panel import MIRRORED, CandidatePanel, candidate_labels  # noqa: E402
from conftest import REAL_BVH  # noqa: E402


def _flat_view_factory(parent):
    """A plain widget in place of the GL preview: the label and button tests need no GL context."""
    from PySide6.QtWidgets import QWidget

    w = QWidget(parent)
    w.set_motion = lambda m, world=None: None
    w.set_loop = lambda a, b: None
    w.set_time = lambda t: None
    w.set_highlight = lambda on: None
    return w


@pytest.fixture(scope="module")
def real_library(tmp_path_factory, motions_dir):
    from engine.library.store import Library

    path = tmp_path_factory.mktemp("reallib") / "real.sqlite"
    lib = Library.open(path)
    lib.import_paths([motions_dir / p for p in REAL_BVH if (motions_dir / p).is_file()])
    yield lib
    lib.close()


@pytest.fixture
def demo_model(qtbot, home):
    from engine.library.store import Library

    m = ProjectModel()
    m.set_library(Library.open(demo_paths().library_path), demo_paths().library_path)
    m.set_song(demo_song())
    yield m
    m.library.close()


# ---------------------------------------------------------------------------- 4. candidate labels
@pytest.mark.realdata
def test_labels_on_the_real_library_are_short_unique_and_keep_number_and_mirror(real_library):
    ids = [int(i) for i in real_library.ids]
    segs = {i: real_library.segment(i) for i in ids}
    # pages as Search would show them: mixed takes, and a move beside its mirrored twin
    pages = [ids[k:k + 6] for k in range(0, len(ids), 6)]
    pages += [[i, segs[i].mirror_of] + ids[:4] for i in ids[:40] if segs[i].mirror_of is not None]
    for page in pages:
        page = list(dict.fromkeys(page))[:6]
        labels = candidate_labels(real_library, page)
        shown = [name + tag for name, tag, _ in labels]
        assert len(set(shown)) == len(shown), f"two candidates read the same: {shown}"
        for sid, (name, tag, tip) in zip(page, labels):
            s = segs[sid]
            assert tag.startswith(f" #{s.index}")
            assert tag.endswith(MIRRORED) == bool(s.mirrored)
            assert str(s.source_path) in tip and ("mirrored" in tip) == bool(s.mirrored)
            assert len(name) <= 40


def test_a_narrow_cell_elides_the_take_name_from_its_start_never_the_number(qtbot, demo_model):
    panel = CandidatePanel(demo_model, view_factory=_flat_view_factory)
    qtbot.addWidget(panel)
    panel.resize(360, 300)
    panel.show()
    cell = panel.cells[0]
    cell.set_name("dataset-1_dance-short_normal_001", f" #12 {MIRRORED}", "full")
    cell.label.resize(90, 20)
    text = cell.label.text()
    assert text.endswith(f" #12 {MIRRORED}"), text
    assert text.startswith("…") and "001" in text, text
    assert cell.label.toolTip() == "full"


# ---------------------------------------------------------------------------- 9. buttons
def test_good_is_unmistakable_and_does_not_change_width(qtbot, demo_model):
    panel = CandidatePanel(demo_model, view_factory=_flat_view_factory)
    qtbot.addWidget(panel)
    panel.resize(700, 500)  # cells wide enough for the word (a narrow one shows the star alone)
    panel.show()
    qtbot.waitExposed(panel)
    demo_model.set_selection(0)
    demo_model.searches.put_first_entry(0, *_first_entry(demo_model, 0))
    good = panel.cells[0].good
    w0 = good.width()
    assert good.text() == "☆ Good" and not good.isChecked()
    img_off = good.grab().toImage()
    panel.cells[0].set_good(True)
    assert good.text() == "★ Good" and good.isChecked()
    img_on = good.grab().toImage()
    assert good.width() == w0
    # the colour: the marked button's centre is the accent yellow, not a shade of grey
    c_on = img_on.pixelColor(img_on.width() // 5, img_on.height() // 2)
    c_off = img_off.pixelColor(img_off.width() // 5, img_off.height() // 2)
    assert c_on.red() > 200 and c_on.green() > 150 and c_on.blue() < 120, c_on.name()
    assert abs(c_on.blue() - c_off.blue()) > 60


def _first_entry(model, bar):
    key, job = model.searches.first_entry_job(bar)
    return key, job()


def test_set_is_enabled_only_for_a_candidate_on_the_shown_page(qtbot, demo_model):
    panel = CandidatePanel(demo_model, view_factory=_flat_view_factory)
    qtbot.addWidget(panel)
    demo_model.set_selection(0)
    demo_model.searches.put_first_entry(0, *_first_entry(demo_model, 0))
    page = demo_model.searches.cached_page(0)
    demo_model.set_selected_candidate(page[0])
    assert panel.can_set() and panel.set_button.isEnabled()
    others = [int(i) for i in demo_model.library.ids if int(i) not in page]
    demo_model.set_selected_candidate(others[0])  # e.g. the page it was on was undone
    panel.refresh()
    assert not panel.can_set() and not panel.set_button.isEnabled()


# ---------------------------------------------------------------------------- 10. header
def test_the_header_never_wraps_and_keeps_its_height(qtbot, demo_model):
    panel = CandidatePanel(demo_model, view_factory=_flat_view_factory)
    qtbot.addWidget(panel)
    panel.resize(300, 300)
    panel.show()
    h0 = panel.title.sizeHint().height()
    demo_model.set_selection(0)
    demo_model.searches.put_first_entry(0, *_first_entry(demo_model, 0))
    long = "Bar 1  ·  first page  ·  0 marked good  ·  now: dataset-1_dance-short_normal_001 #12 mirrored (generated)"
    panel.title.setText(long)
    qtbot.wait(10)
    assert panel.title.text() == long and panel.title.toolTip() == long
    assert panel.title.shown_text() != long and panel.title.shown_text().endswith("…")
    assert panel.title.height() <= h0 + 2


def test_the_panel_says_what_is_being_prepared(qtbot):
    m = ProjectModel()
    panel = CandidatePanel(m, view_factory=_flat_view_factory)
    qtbot.addWidget(panel)
    assert "Open a song" in panel.title.text()
    panel.set_waiting("Preparing the demo…")
    assert panel.title.text() == "Preparing the demo…"
    panel.set_waiting("")
    assert "Open a song" in panel.title.text()


# ---------------------------------------------------------------------------- 5. timeline
def _shown_timeline(qtbot, model, width):
    from app.views.timeline_view import TimelineView

    tl = TimelineView(model)
    qtbot.addWidget(tl)
    tl.resize(width, 220)
    tl.show()
    qtbot.waitExposed(tl)
    qtbot.wait(50)
    return tl


@pytest.fixture
def timeline(qtbot, demo_model):
    return _shown_timeline(qtbot, demo_model, 900)


def _click(qtbot, tl, point, modifier=Qt.NoModifier):
    target = tl.plot.viewport()
    qtbot.mouseClick(target, Qt.LeftButton, modifier, target.mapFrom(tl, point))
    qtbot.wait(10)


def test_a_new_song_is_shown_whole_with_no_autorange_button(timeline, demo_model):
    x0, x1 = timeline.visible_range()
    assert x0 <= 0.5 and x1 >= float(demo_model.song.duration) - 0.5
    assert not timeline.plot.getPlotItem().autoBtn.isVisible()
    assert timeline.fit_button.isVisible()
    assert not timeline.scrollbar.isEnabled()  # nothing to scroll when it is all in view


def test_the_scrollbar_moves_a_zoomed_view_and_fit_song_shows_it_all(timeline, demo_model):
    dur = float(demo_model.song.duration)
    timeline.plot.getViewBox().setXRange(0.0, 10.0, padding=0)
    sb = timeline.scrollbar
    assert sb.isEnabled() and sb.value() == 0 and sb.maximum() > 0
    sb.setValue(sb.maximum())
    x0, x1 = timeline.visible_range()
    assert x1 == pytest.approx(dur, abs=0.2) and x1 - x0 == pytest.approx(10.0, abs=0.2)
    timeline.fit_button.click()
    x0, x1 = timeline.visible_range()
    assert x0 <= 0.5 and x1 >= dur - 0.5


def test_clicking_the_waveform_or_the_ruler_scrubs_and_the_strip_selects(qtbot, timeline, demo_model):
    seeks = []
    timeline.seekRequested.connect(seeks.append)
    t_bar3 = sum(demo_model.bar_time(2)) / 2
    _click(qtbot, timeline, timeline.wave_point(t_bar3))
    assert len(seeks) == 1 and seeks[0] == pytest.approx(t_bar3, abs=0.3)
    assert demo_model.selection() is None  # scrubbing does not select
    _click(qtbot, timeline, timeline.ruler_point(20.0))
    assert len(seeks) == 2 and seeks[1] == pytest.approx(20.0, abs=0.3)
    _click(qtbot, timeline, timeline.strip_point(t_bar3))
    assert demo_model.selection() == (2, 2) and len(seeks) == 2  # selecting does not scrub


def test_the_view_follows_the_play_head(timeline, demo_model):
    timeline.plot.getViewBox().setXRange(0.0, 10.0, padding=0)
    timeline.set_play_position(25.0)
    x0, x1 = timeline.visible_range()
    assert x0 < 25.0 < x1
    assert timeline.scrollbar.value() == int(round(x0 * timeline.SCROLL_UNITS))


@pytest.fixture(scope="module")
def three_minute_song(tmp_path_factory):
    """A 3-minute song of 72 bars (96 BPM): the demo song's sound, repeated, on a known grid."""
    import numpy as np
    import soundfile as sf

    from engine.music.song import Song

    samples, rate = sf.read(str(demo_paths().song_path), dtype="float32")
    n = int(182.0 * rate)
    reps = int(np.ceil(n / len(samples)))
    path = tmp_path_factory.mktemp("song3min") / "three_minutes.wav"
    sf.write(str(path), np.concatenate([samples] * reps)[:n], rate)
    beats = 0.5 + np.arange(72 * 4 + 1) * (60.0 / 96.0)
    return Song.load(path, cache_dir=False, known_beats=(beats, 96.0))


def _number_box(tl, i):
    """Where bar ``i``'s number is (or would be) drawn: (left, right) in the plot's pixels."""
    from PySide6.QtGui import QFontMetricsF

    t = tl.labels[i]
    text = t.textItem.toPlainText()
    left = tl.plot.mapFromScene(t.textItem.mapToScene(0.0, 0.0)).x() + t.textItem.document().documentMargin()
    return left, left + QFontMetricsF(t.textItem.font()).horizontalAdvance(text)


def _shown_bar_numbers(tl):
    """The bar numbers drawn: bar index -> (left, right) of the number's glyphs, in the plot's pixels."""
    out = {}
    for i, t in enumerate(tl.labels):
        if t.isVisible():
            assert t.textItem.toPlainText() == str(i + 1)
            out[i] = _number_box(tl, i)
    return out


def test_a_three_minute_song_says_which_bar_is_which(qtbot, three_minute_song):
    """Issue 17 (4): 72 bars at 1000 px: no two numbers overlap, the starts of four-bar
    phrases (1, 5, 9, ...) are numbered, the selected bars always are, in the
    selection's colour; zoomed in, every bar is numbered."""
    from app.views.timeline_view import LABEL_SELECTED

    m = ProjectModel()
    m.set_song(three_minute_song)
    assert m.n_bars == 72
    tl = _shown_timeline(qtbot, m, 1000)
    tl.fit_song()

    def check(selected, phrase=4):
        shown = _shown_bar_numbers(tl)
        boxes = sorted(shown.items(), key=lambda kv: kv[1][0])
        for (a, ra), (b, rb) in zip(boxes, boxes[1:]):
            assert ra[1] + 2 <= rb[0], f"bar numbers {a + 1} and {b + 1} overlap: {ra}, {rb}"
        for s in selected[:1] if len(selected) == 2 and selected[1] == selected[0] + 1 else selected:
            assert s in shown, f"the selected bar {s + 1} has no number"
            assert tl.labels[s].textItem.defaultTextColor() == LABEL_SELECTED
        # a number that would run into a selected one gives way to it
        near = {i for s in selected for i in (s - 1, s + 1)}
        for s in (s for s in selected if s in shown):
            lo, hi = shown[s]
            near |= {i for i in range(72) if i != s and _number_box(tl, i)[0] < hi + 2 and _number_box(tl, i)[1] + 2 > lo}
        missing = [i + 1 for i in range(0, 72, phrase) if i not in shown and i not in near]
        assert not missing, f"phrase starts without a number: {missing}"
        return shown

    shown = check([])
    assert len(shown) >= 18
    for sel in ((0, 0), (37, 37), (41, 41), (70, 71), (12, 20)):
        m.set_selection(*sel)
        qtbot.wait(10)
        check(sorted(set(sel)))
    # The window made narrower, the song still shown whole: the numbers thin out again
    # (they stayed every 2nd and ran into each other until a scroll or zoom).
    m.set_selection(37, 37)
    tl.resize(420, 220)
    qtbot.waitUntil(lambda: tl.plot.width() < 430, timeout=2000)
    qtbot.wait(50)
    narrow = check([37], phrase=8)  # every 8th bar's number: 1, 9, 17, ...
    assert len(narrow) < len(shown)
    tl.resize(1000, 220)
    qtbot.waitUntil(lambda: tl.plot.width() > 900, timeout=2000)
    qtbot.wait(50)
    assert len(check([37])) > len(narrow)
    m.set_selection(5, 5)
    tl.plot.getViewBox().setXRange(30.0, 60.0, padding=0)
    qtbot.wait(10)
    shown = _shown_bar_numbers(tl)
    inside = [i for i in range(72) if 30.0 <= m.bar_time(i)[0] and m.bar_time(i)[1] <= 60.0]
    assert inside and all(i in shown for i in inside), "zoomed in, a bar has no number"
    assert tl.labels[3].textItem.defaultTextColor() != LABEL_SELECTED  # the colour goes with the selection


# ---------------------------------------------------------------------------- 6. import feedback
def test_an_import_that_refuses_files_lists_each_with_its_reason(qtbot, tmp_path):
    from engine.library.store import Library

    from app.views.import_result import ImportResultDialog, import_summary, needs_attention

    folder = tmp_path / "mocap"
    folder.mkdir()
    (folder / "broken.bvh").write_text("HIERARCHY\nROOT Hips\n{\n")  # cut short
    (folder / "empty.bvh").write_bytes(b"")
    with Library.open(tmp_path / "lib.sqlite") as lib:
        report = lib.import_paths([folder])
        n = len(lib)
    assert needs_attention(report)
    dlg = ImportResultDialog(report, [folder], n)
    qtbot.addWidget(dlg)
    dlg.show()
    rows = dict(dlg.refused_rows())
    assert set(rows) == {"broken.bvh", "empty.bvh"}
    assert all(reason.strip() for reason in rows.values())
    assert dlg.table.isVisible() and not dlg.isModal()
    assert "refused" in dlg.summary.text() and "2" in dlg.summary.text()
    assert "refused" in import_summary(report, [folder], n)


def test_a_folder_without_bvh_says_nothing_was_found_and_what_is_looked_for(qtbot, tmp_path):
    from engine.library.store import Library

    from app.views.import_result import ImportResultDialog, needs_attention

    folder = tmp_path / "photos"
    folder.mkdir()
    (folder / "cat.jpg").write_bytes(b"\xff\xd8")
    with Library.open(tmp_path / "lib.sqlite") as lib:
        report = lib.import_paths([folder])
    assert needs_attention(report)
    dlg = ImportResultDialog(report, [folder], 0)
    qtbot.addWidget(dlg)
    dlg.show()
    assert dlg.summary.text().startswith("No motion files (BVH, VMD) in") and str(folder) in dlg.summary.text()
    assert ".bvh" in dlg.advice.text() and not dlg.table.isVisible()


# ---------------------------------------------------------------------------- 7. words, Help
def test_settings_speak_of_music_and_variety_and_keep_rho(qtbot):
    from app.views.dialogs import SettingsDialog

    dlg = SettingsDialog({"rho": 0.8, "music_weight": 1.0, "fps": 30})
    qtbot.addWidget(dlg)
    from PySide6.QtWidgets import QLabel

    labels = [lab.text() for lab in dlg.findChildren(QLabel)]
    assert "Search: music ↔ variety" in labels and not any("ρ" in t for t in labels)
    assert dlg.values()["rho"] == pytest.approx(0.8)
    dlg.search_balance.setValue(dlg.search_balance.maximum())  # all the way to variety
    assert dlg.values()["rho"] == 0.0


def test_settings_take_their_defaults_and_the_recommended_mark_from_the_project_model(qtbot, monkeypatch):
    """The default focus and measure are named once (engine.search); Settings fills what a project lacks
    with them and marks them recommended: a changed default moves both."""
    from app.models import project
    from app.views import dialogs
    from engine.search.session import DEFAULT_FOCUS
    from engine.search.similarity import DEFAULT_MEASURE

    dlg = dialogs.SettingsDialog({"rho": 0.8})
    qtbot.addWidget(dlg)
    assert dlg.values() == {**project.DEFAULT_SETTINGS, "rho": 0.8}
    assert dlg.values()["focus"] == DEFAULT_FOCUS and dlg.values()["similarity"] == DEFAULT_MEASURE
    marked = [k for k, text in dialogs.focus_choices() if text.endswith("(recommended)")]
    assert marked == [DEFAULT_FOCUS]
    monkeypatch.setitem(project.DEFAULT_SETTINGS, "focus", "gentle")
    dlg = dialogs.SettingsDialog({})
    qtbot.addWidget(dlg)
    assert dlg.focus.currentData() == "gentle"
    assert [k for k, text in dialogs.focus_choices() if text.endswith("(recommended)")] == ["gentle"]


def test_generate_is_reported_in_words(demo_model):
    from engine.demo import bundle as demo

    from app.wording import generated_message, joins_word

    dance = demo.first_dance(demo_model.library, demo_model.song, music_weight=1.0, fps=30)
    msg = generated_message(dance)
    assert msg.startswith(f"Generated {demo_model.n_bars} bars (joins: ") and "cost" not in msg
    assert joins_word([0.5] * 30) == "smooth"
    assert joins_word([0.5] * 5 + [1.5] * 5) == "mostly smooth"
    assert joins_word([0.5, 3.0, 4.0]) == "2 abrupt"


def test_help_has_the_workflow_the_shortcuts_and_the_data_folder(qtbot, home):
    from PySide6.QtGui import QAction, QKeySequence

    from app.views.help_dialog import HelpDialog

    search = QAction("&Search")
    search.setShortcut(QKeySequence("Ctrl+F"))
    dlg = HelpDialog([search], tab="shortcuts")
    qtbot.addWidget(dlg)
    assert dlg.tabs.currentWidget() is dlg.pages["shortcuts"]
    assert "Search" in dlg.pages["shortcuts"].toPlainText() and "Ctrl+F" in dlg.pages["shortcuts"].toPlainText()
    steps = dlg.pages["workflow"].toPlainText()
    for word in ("Open a song", "Click a bar", "Search", "Generate", "File ▸ Export…"):
        assert word in steps
    assert str(home) in dlg.pages["data"].toPlainText()


@pytest.mark.parametrize("language, export", [("en", "File ▸ Export…"), ("ja", "ファイル ▸ 書き出し…")])
def test_help_names_every_export_format_in_both_languages(qtbot, home, language, export):
    from PySide6.QtWidgets import QApplication

    from app import i18n
    from app.views.help_dialog import HelpDialog
    try:
        i18n.install(QApplication.instance(), language)
        dlg = HelpDialog([], tab="workflow")
        qtbot.addWidget(dlg)
        steps = dlg.pages["workflow"].toPlainText()
    finally:
        i18n.install(QApplication.instance(), "en")
    assert export in steps and "Export BVH" not in steps
    for fmt in ("VMD", "VRMA", "GLB", "BVH"):
        assert fmt in steps, fmt


def test_take_short_names_drop_what_a_folder_shares_but_never_a_number():
    from app.views.candidate_panel import take_short_names

    names = take_short_names(["/m/salsa/60_01_scaled.bvh", "/m/salsa/61_01_scaled.bvh", "/m/cmu/05_20-mb.bvh",
                              "/m/cmu/05_20-daz.bvh", "/m/cmu/94_01.bvh", "/m/one/take_7.bvh"])
    assert names["/m/salsa/60_01_scaled.bvh"] == "60_01" and names["/m/salsa/61_01_scaled.bvh"] == "61_01"
    assert names["/m/cmu/05_20-mb.bvh"] == "05_20-mb" and names["/m/cmu/94_01.bvh"] == "94_01"
    assert names["/m/one/take_7.bvh"] == "take_7"  # alone in its folder: nothing is shared


def test_a_take_has_one_name_on_the_cards_the_header_and_the_library_panel():
    """A card said "61_07 #0" and the header "61_07_scaled #10" (issue 27 item 14): every place that names a
    move or a take now uses the cards' short name and tag."""
    from types import SimpleNamespace

    from app import wording
    from app.views.candidate_panel import candidate_labels

    paths = ["/m/salsa/60_07_scaled.bvh", "/m/salsa/61_07_scaled.bvh"]
    segs = {1: SimpleNamespace(source_path=paths[1], index=10, mirrored=False, start_frame=0, end_frame=99),
            2: SimpleNamespace(source_path=paths[1], index=3, mirrored=True, start_frame=0, end_frame=99)}
    lib = SimpleNamespace(takes=[SimpleNamespace(path=p) for p in paths], segment=lambda i: segs[i])
    for sid in segs:
        name, tag, _ = candidate_labels(lib, [sid])[0]
        assert wording.move_label(lib, sid) == name + tag
    assert wording.move_label(lib, 1) == "61_07 #10" and wording.move_label(lib, 2) == "61_07 #3 ⇋"
    assert wording.take_name(lib, paths[0]) == "60_07"


def test_a_narrow_cell_gives_the_reason_in_its_short_form(qtbot, demo_model):
    """At 800×550 a reason line has room for a few characters: it shows the short
    form (★ and the move, ♪ loudness, ✦ new) instead of the first word of the
    long one, narrower still the symbol alone (the move's name elided), and the
    tooltip keeps the long one."""
    from app.views.candidate_panel import reason_text

    panel = CandidatePanel(demo_model, view_factory=_flat_view_factory)
    qtbot.addWidget(panel)
    panel.show()
    label = panel.cells[0].reason
    labels_of = lambda seg: ("60_01", " #3")  # noqa: E731
    for reason, short, narrowest in ((("like", 7), "★ 60_01 #3", "★ 6…"), (("music", None), "♪ loudness", "♪"),
                                     (("new", None), "✦ new", "✦")):
        long, got_short, symbol = reason_text(reason, labels_of)
        assert got_short == short and long != short
        label.setText(long, got_short, symbol)
        label.resize(label.fontMetrics().horizontalAdvance(long) + 8, label.height())
        assert label.shown_text() == long
        label.resize(label.fontMetrics().horizontalAdvance(short) + 8, label.height())
        assert label.shown_text() == short and label.toolTip() == long
        # narrower still: the symbol alone, not "♪ lou…"; a move's name is elided, never dropped
        label.resize(label.fontMetrics().horizontalAdvance(short) - 12, label.height())
        shown = label.shown_text()
        assert (shown == symbol) if symbol else (shown.startswith("★ 6") and shown.endswith("…")), shown
    label.resize(40, label.height())
    assert label.shown_text()[:1] in ("★", "✦", "♪")
