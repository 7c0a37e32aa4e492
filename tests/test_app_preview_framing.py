"""Issue 17 item 11: every candidate preview shows its figure at the same height,
centred on its own segment's bounding box over the loop (GL pixels, Xvfb + Mesa)."""
from __future__ import annotations

import os

import numpy as np
import pytest

pytestmark = pytest.mark.gl

if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
    pytest.skip('needs a display with OpenGL: run under xvfb-run -a -s "-screen 0 1600x1000x24" python -m pytest',
                allow_module_level=True)

from app.views.skeleton_view import SkeletonView  # noqa: E402
from engine.motion.skeleton import J, rest_motion  # noqa: E402
from test_app_gl_view import grab  # noqa: E402

SIZE = (220, 200)


@pytest.fixture
def preview(qtbot):
    v = SkeletonView(mode="preview")
    v.resize(*SIZE)
    qtbot.addWidget(v)
    v.show()
    qtbot.waitExposed(v)
    return v


def _figure_box(view, motion, t=0.0):
    """Rows and columns where the figure is drawn: the frame at ``t`` against the
    same camera with no figure (the floor alone)."""
    view.set_motion(motion)
    view.set_loop(0.0, motion.duration)
    view.set_time(t)
    with_fig = grab(view)
    view.set_motion(None)  # keeps the camera
    empty = grab(view)
    diff = np.abs(with_fig - empty).sum(axis=-1) > 90
    ys, xs = np.nonzero(diff)
    assert len(ys) > 50, "no figure drawn"
    return ys.min(), ys.max(), xs.min(), xs.max()


def _arm(m, joint, degrees, frames=slice(None)):
    a = np.radians(degrees) / 2
    m.local_rot[frames, J[joint]] = [0.0, 0.0, np.sin(a), np.cos(a)]


def _still(n=60, offset=(0.0, 0.0, 0.0)):
    """Standing, arms down (as a dancer stands; the T-pose is wider than tall)."""
    m = rest_motion(n, 30.0)
    m.root_pos = m.root_pos + np.asarray(offset)
    _arm(m, "LeftArm", -75.0)
    _arm(m, "RightArm", 75.0)
    return m


def _reaching(n=60, degrees=50.0):
    """Stands still, but half-way through raises an arm above the head (a taller box over the loop)."""
    m = _still(n)
    _arm(m, "LeftArm", degrees, slice(n // 2, None))
    return m


def _stepping(n=60, step=0.6):
    """Walks ``step`` metres sideways over the loop."""
    m = _still(n)
    m.root_pos[:, 0] += np.linspace(0.0, step, n)
    return m


def test_previews_show_their_figures_the_same_height_and_centred(preview):
    boxes = {
        "still": _figure_box(preview, _still()),
        "far away": _figure_box(preview, _still(offset=(4.0, 0.0, -3.0))),
        "reaching up later": _figure_box(preview, _reaching()),
        "stepping aside": _figure_box(preview, _stepping(), t=0.99),  # the middle of its loop
    }
    heights = {k: b[1] - b[0] for k, b in boxes.items()}
    ref = heights["still"]
    assert ref > 0.45 * SIZE[1], f"the figure fills too little of the preview: {heights}"
    for k, h in heights.items():
        assert abs(h - ref) <= 0.06 * ref, f"{k}: figure {h} px tall, the still one {ref} px ({heights})"
    for k, (y0, y1, x0, x1) in boxes.items():
        if k == "stepping aside":
            continue  # its box over the loop is centred, not each frame
        cx = (x0 + x1) / 2
        assert abs(cx - SIZE[0] / 2) <= 0.08 * SIZE[0], f"{k}: figure centred at x={cx}, not {SIZE[0] / 2}"
        assert y0 > 2 and y1 < SIZE[1] - 2, f"{k}: figure cut at the edge ({y0}..{y1})"


def test_a_reaching_move_stays_in_view(preview):
    m = _reaching(degrees=88.0)
    y0, y1, x0, x1 = _figure_box(preview, m, t=m.duration * 0.9)
    assert y0 > 1 and x0 > 1 and x1 < SIZE[0] - 1 and y1 < SIZE[1] - 1


@pytest.mark.realdata
def test_real_segments_are_framed_at_one_scale(preview, motions_dir, tmp_path):
    """The issue's two: 05_20-mb #2 was small and to the left, 61_01 #0 large. Now
    both are at one scale (pixels per metre at the target) and centred on their loop."""
    from engine.library.store import Library

    with Library.open(tmp_path / "lib.sqlite") as lib:
        lib.import_paths([motions_dir / "cmu_cgspeed" / "05_20-mb.bvh",
                          motions_dir / "cmu_salsa_daz_scaled" / "61_01_scaled.bvh"], mirror=False)
        chosen = {}
        for i in lib.ids:
            s = lib.segment(int(i))
            name = os.path.basename(s.source_path)
            if (name, s.index) in (("05_20-mb.bvh", 2), ("61_01_scaled.bvh", 0)):
                chosen[name] = lib.segment_motion(int(i))[0]
    assert len(chosen) == 2
    scales, centres = {}, {}
    for name, m in chosen.items():
        preview.set_motion(m)
        preview.set_loop(0.0, m.duration)
        target = preview.camera_target()
        a, b = preview.project(np.array([target, target + [0.0, 1.0, 0.0]]))
        scales[name] = abs(a[1] - b[1])
        pos = m.world_positions()
        xy = np.concatenate([preview.project(pos[f]) for f in range(0, m.n_frames, 3)])
        centres[name] = (xy[:, 0].min() + xy[:, 0].max()) / 2
        assert xy[:, 0].min() > -2 and xy[:, 0].max() < SIZE[0] + 2, f"{name} leaves the preview"
    s1, s2 = scales.values()
    assert abs(s1 - s2) <= 0.1 * max(s1, s2), scales
    for name, cx in centres.items():
        assert abs(cx - SIZE[0] / 2) <= 0.1 * SIZE[0], (name, cx)


# Issue 27 item 6: the candidate cards take many shapes (198×202 at 1400×900, 198×101
# at 1000×700, 107×284 after growing the window, 72×60 at the smallest).
CARD_SHAPES = ((220, 200), (198, 101), (107, 284), (80, 70), (300, 120))


def _joints_px(view, motion):
    """Every frame's joints ``(F, J, 2)`` through the view's own camera matrices."""
    pos = motion.world_positions()
    return np.stack([view.project(pos[f]) for f in range(motion.n_frames)])


def _shown(view, motion):
    view.set_loop(0.0, motion.duration)  # first, as the candidate panel does
    view.set_motion(motion)


@pytest.mark.parametrize("shape", CARD_SHAPES)
def test_a_move_travelling_two_metres_sideways_stays_in_view_at_every_frame(preview, qtbot, shape):
    """61_06 #4 (2.1 m of travel) was cut at the right edge: the joints must stay
    inside with room for the limbs' thickness (a head's radius) at every frame, and
    no drawn pixel of the figure may touch the border."""
    from app.views.figure_mesh import HEAD_RADIUS

    preview.resize(*shape)
    qtbot.waitUntil(lambda: (preview.width(), preview.height()) == (max(shape[0], 80), max(shape[1], 70)))
    w, h = preview.width(), preview.height()
    m = _stepping(60, 2.0)
    _shown(preview, m)
    xy = _joints_px(preview, m)
    target = preview.camera_target()
    a, b = preview.project(np.array([target, target + [0.0, HEAD_RADIUS, 0.0]]))
    room = abs(a[1] - b[1])
    assert xy[..., 0].min() >= room and xy[..., 0].max() <= w - room, (shape, xy[..., 0].min(), xy[..., 0].max(), room)
    assert xy[..., 1].min() >= room and xy[..., 1].max() <= h - room, (shape, xy[..., 1].min(), xy[..., 1].max(), room)
    for t in (0.0, m.duration * 0.5, m.duration - 1e-3):
        y0, y1, x0, x1 = _figure_box(preview, m, t=t)
        assert x0 > 1 and x1 < w - 2 and y0 > 1 and y1 < h - 2, (shape, t, (x0, x1, y0, y1))


@pytest.mark.parametrize("shape", CARD_SHAPES)
def test_a_small_move_is_not_tiny_in_any_card_shape(preview, qtbot, shape):
    """A move that hardly travels fills nearly half of its card's height (45 %) at every
    frame, in a tall narrow card too (it was a quarter: the scale was fitted to the
    narrower side)."""
    preview.resize(*shape)
    qtbot.waitUntil(lambda: (preview.width(), preview.height()) == (max(shape[0], 80), max(shape[1], 70)))
    m = _stepping(60, 0.15)
    _shown(preview, m)
    share = np.ptp(_joints_px(preview, m)[..., 1], axis=1).min() / preview.height()
    assert share >= 0.45, (shape, round(float(share), 2))


def test_in_place_shows_a_travelling_move_large_on_the_spot_with_its_arrow(preview, qtbot):
    """The setting's other way (issue 27 item 6): a move that travels 2 m sideways in a
    tall card dances on the spot as large as a still one, and an arrow tells where it
    goes (on screen, pointing right for a move to +x seen from the front-right)."""
    preview.resize(107, 284)
    qtbot.waitUntil(lambda: (preview.width(), preview.height()) == (107, 284))
    m = _stepping(60, 2.0)
    preview.set_in_place(True)
    _shown(preview, m)
    shares, xs = [], []
    for f in range(m.n_frames):
        preview.set_time(f / m.fps)
        xy = preview.project(preview.pose_points())
        shares.append(np.ptp(xy[:, 1]) / preview.height())
        xs.append(xy[:, 0])
    xs = np.concatenate(xs)
    assert min(shares) >= 0.45, min(shares)
    assert xs.min() > 0 and xs.max() < preview.width()
    np.testing.assert_allclose(preview.travel(), [2.0, 0.0], atol=1e-6)
    dx, dy = preview.travel_arrow()
    assert dx > 0.9 and abs(dy) < 0.4
    # the arrow is drawn: the label corner differs from the same view framed on the travel
    corner = grab(preview)[:20, :60].astype(float)
    preview.set_in_place(False)
    assert preview.travel_arrow() is None and not preview.travel().any()
    assert np.abs(corner - grab(preview)[:20, :60]).sum(axis=-1).max() > 150


def test_view_menu_puts_every_preview_in_place_and_the_next_start_remembers(qtbot, monkeypatch, tmp_path):
    from test_app_support import close_window, make_home

    from app.views.main_window import MainWindow

    monkeypatch.setenv("FURITSUKE_HOME", str(make_home(tmp_path)))
    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    assert win.act_in_place in win.view_menu.actions() and win.act_in_place.isCheckable()
    assert not win.act_in_place.isChecked() and not any(c.view.in_place() for c in win.panel.cells)
    win.act_in_place.trigger()
    assert win.act_in_place.isChecked() and all(c.view.in_place() for c in win.panel.cells)
    close_window(win)
    again = MainWindow(interactive=False)
    qtbot.addWidget(again)
    assert again.act_in_place.isChecked() and all(c.view.in_place() for c in again.panel.cells)
    again.act_in_place.trigger()
    assert not any(c.view.in_place() for c in again.panel.cells)
    close_window(again)


@pytest.mark.realdata
@pytest.mark.parametrize("shape", ((198, 202), (107, 284)))
def test_the_issue_s_travelling_salsa_moves_stay_in_view(preview, qtbot, motions_dir, tmp_path, shape):
    """61_06 #4 (2.1 m of travel) was cut at the right edge and 61_05 #5 (1.4 m) small:
    fitted onto a 130 BPM bar, as a card shows them, every frame's joints stay a head's
    radius inside the card; in place, each is shown larger (nearly half a square card)."""
    from app.views.figure_mesh import HEAD_RADIUS
    from engine.dance.compose import fit_segment
    from engine.library.store import Library

    salsa = motions_dir / "cmu_salsa_daz_scaled"
    want = {("61_06_scaled.bvh", 4), ("61_05_scaled.bvh", 5)}
    bar = np.arange(5) * 60.0 / 130.0
    with Library.open(tmp_path / "lib.sqlite") as lib:
        lib.import_paths([salsa / "61_06_scaled.bvh", salsa / "61_05_scaled.bvh"], mirror=False)
        moves = {}
        for i in lib.ids:
            s = lib.segment(int(i))
            if (os.path.basename(s.source_path), s.index) in want:
                motion, beats = lib.segment_motion(int(i))
                moves[s.index] = fit_segment(motion, beats, bar, 30.0)
    assert sorted(moves) == [4, 5]
    preview.resize(*shape)
    qtbot.waitUntil(lambda: (preview.width(), preview.height()) == shape)
    w, h = shape
    for index, m in moves.items():
        preview.set_loop(0.0, bar[-1])
        preview.set_motion(m)
        xy = _joints_px(preview, m)
        target = preview.camera_target()
        a, b = preview.project(np.array([target, target + [0.0, HEAD_RADIUS, 0.0]]))
        room = abs(a[1] - b[1])
        assert room <= xy[..., 0].min() and xy[..., 0].max() <= w - room, (index, xy[..., 0].min(), xy[..., 0].max(), room)
        assert room <= xy[..., 1].min() and xy[..., 1].max() <= h - room, (index, xy[..., 1].min(), xy[..., 1].max(), room)
        framed = np.ptp(xy[..., 1], axis=1).min() / h
        preview.set_in_place(True)
        shares = []
        for f in range(m.n_frames):
            preview.set_time(f / m.fps)
            shares.append(np.ptp(preview.project(preview.pose_points())[:, 1]) / h)
        preview.set_in_place(False)
        # a tall card: framing 2 m of travel in 107 px leaves the figure a seventh of it
        tall = h > 1.5 * w
        assert min(shares) >= (0.3 if tall else 0.45), (index, min(shares), framed)
        assert not tall or min(shares) >= 1.6 * framed, (index, min(shares), framed)
