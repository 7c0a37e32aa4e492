"""SkeletonView under real OpenGL (Xvfb + Mesa): assertions on grabFramebuffer() pixels.

Run as:  xvfb-run -a -s "-screen 0 1600x1000x24" python -m pytest tests/test_app_gl_view.py
"""
from __future__ import annotations

import os

import numpy as np
import pytest

pytestmark = pytest.mark.gl

if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
    pytest.skip(
        'needs a display with OpenGL: run under xvfb-run -a -s "-screen 0 1600x1000x24" python -m pytest',
        allow_module_level=True,
    )

from PySide6.QtCore import QEvent, QPoint, QPointF, Qt  # noqa: E402
from PySide6.QtGui import QImage, QMouseEvent  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app.views import skeleton_view as sv  # noqa: E402
from app.views.skeleton_view import SkeletonView  # noqa: E402
from engine.motion.skeleton import CANONICAL, J, rest_motion  # noqa: E402

FPS = 30.0


def arm_raise_motion(seconds=3.0):
    """Rest pose with the left arm swinging from down (-70 deg) to up (+70 deg) about +Z."""
    n = int(seconds * FPS)
    m = rest_motion(n, FPS)
    angle = np.radians(np.linspace(-70.0, 70.0, n))
    half = angle / 2
    z = np.zeros(n)
    m.local_rot[:, J["LeftArm"]] = np.stack([z, z, np.sin(half), np.cos(half)], axis=1)
    return m


def pixels(img: QImage) -> np.ndarray:
    img = img.convertToFormat(QImage.Format_RGBA8888)
    h, w = img.height(), img.width()
    buf = np.frombuffer(img.constBits(), dtype=np.uint8, count=img.sizeInBytes())
    return buf.reshape(h, img.bytesPerLine())[:, : w * 4].reshape(h, w, 4)[:, :, :3].astype(int).copy()


def differs_near(a: np.ndarray, b: np.ndarray, xy, radius=2, threshold=40) -> bool:
    """Whether images a and b differ clearly somewhere within ``radius`` px of ``xy``."""
    x, y = int(round(xy[0])), int(round(xy[1]))
    pa = a[y - radius: y + radius + 1, x - radius: x + radius + 1]
    pb = b[y - radius: y + radius + 1, x - radius: x + radius + 1]
    return bool(np.any(np.abs(pa - pb).sum(axis=-1) > threshold))


@pytest.fixture
def make_view(qtbot):
    def make(mode="viewport", size=(480, 360)):
        v = SkeletonView(mode=mode)
        v.resize(*size)
        qtbot.addWidget(v)
        v.show()
        qtbot.waitExposed(v)
        return v

    return make


def grab(view) -> np.ndarray:
    img = view.grabFramebuffer()
    assert view.gl_error() is None, f"OpenGL failed under this display: {view.gl_error()}"
    return pixels(img)


def test_figure_is_drawn_where_its_joints_project(make_view):
    v = make_view()
    v.set_motion(rest_motion(1))
    with_figure = grab(v)
    pts = v.pose_points()
    geometry = v._geometry
    head_centre = v._pose[geometry.head_centre].astype(float)
    targets = {
        "hips": pts[J["Hips"]],
        "chest": pts[J["Chest"]],
        "head": head_centre,
        "left knee": pts[J["LeftLeg"]],
        "right elbow": pts[J["RightForeArm"]],
    }
    projected = v.project(np.array(list(targets.values())))
    v.set_motion(None)  # same camera, no figure
    empty = grab(v)
    h, w = empty.shape[:2]
    for (name, _), xy in zip(targets.items(), projected):
        assert 4 <= xy[0] < w - 4 and 4 <= xy[1] < h - 4, f"{name} projects outside the view: {xy}"
        assert differs_near(with_figure, empty, xy), f"no figure pixels at the {name} ({xy})"
    # The figure faces the camera: its left hand (+X) is on the right of the image.
    lh, rh = v.project(pts[[J["LeftHand"], J["RightHand"]]])
    assert lh[0] > rh[0] + 50
    # Far from the figure (top corners: the sky) nothing changed.
    assert np.array_equal(with_figure[:20, :20], empty[:20, :20])
    # The figure takes a sensible part of the view, not a speck.
    changed = np.abs(with_figure - empty).sum(axis=-1) > 40
    assert 0.02 < changed.mean() < 0.5


def test_picture_changes_between_two_frames(make_view):
    v = make_view()
    m = arm_raise_motion()
    v.set_motion(m)
    v.set_time(0.0)
    assert v.current_frame() == 0
    down = grab(v)
    hand_down = v.project(v.pose_points()[[J["LeftHand"]]])[0]
    v.set_time(m.duration)  # clamped to the last frame in the viewport
    assert v.current_frame() == m.n_frames - 1
    up = grab(v)
    hand_up = v.project(v.pose_points()[[J["LeftHand"]]])[0]
    assert hand_up[1] < hand_down[1] - 40  # the hand went up in the picture
    v.set_motion(None)
    empty = grab(v)
    assert differs_near(up, empty, hand_up) and not differs_near(down, empty, hand_up, threshold=60)
    assert differs_near(down, empty, hand_down) and not differs_near(up, empty, hand_down, threshold=60)


def test_time_between_frames_interpolates_and_clamps(make_view):
    v = make_view()
    m = arm_raise_motion()
    v.set_motion(m)
    grab(v)
    software = "llvmpipe" in v.renderer_string().lower()
    assert v.interpolating() is not software  # automatic: whole frames on software GL
    v.set_interpolate(False)
    v.set_time(10.5 / FPS)
    np.testing.assert_array_equal(v.pose_points(), m.world_positions()[10].astype(np.float32))
    v.set_interpolate(True)
    assert v.current_frame() == 10
    mid = v.pose_points()
    v.set_time(10 / FPS)
    a = v.pose_points()
    v.set_time(11 / FPS)
    b = v.pose_points()
    np.testing.assert_allclose(mid, (a + b) / 2, atol=1e-5)
    v.set_time(-2.0)
    assert v.current_frame() == 0
    v.set_time(1e6)
    assert v.current_frame() == m.n_frames - 1


def test_preview_loop_maps_time_into_the_loop(make_view):
    p = make_view("preview", (220, 200))
    m = arm_raise_motion(3.0)
    p.set_motion(m)
    p.set_loop(1.0, 2.0)
    p.set_time(3.5)  # 1.0 + (3.5 - 1.0) mod 1.0 = 1.5 s
    assert p.current_frame() == 45
    looped = grab(p)
    p.set_time(1.5)
    assert p.current_frame() == 45
    assert np.array_equal(grab(p), looped)
    p.set_time(0.25)  # before the loop: wraps to 1.25 s
    assert p.current_frame() == int(1.25 * FPS + 1e-6)
    p.set_time(1.9)
    assert np.abs(grab(p) - looped).sum(axis=-1).max() > 40  # another frame, another picture
    # Without a loop a preview wraps over the whole motion.
    p.set_loop(None)
    p.set_time(m.duration + 0.5)
    assert p.current_frame() == 15


def test_preview_frames_the_whole_segment(make_view):
    p = make_view("preview", (220, 200))
    m = arm_raise_motion(3.0)
    m.root_pos[:, 0] = np.linspace(-1.5, 1.5, m.n_frames)  # the dancer travels 3 m
    p.set_motion(m)
    pos = m.world_positions()
    for t in (0.0, m.duration - 1 / FPS):
        p.set_time(t)
        xy = p.project(pos[p.current_frame()])
        assert np.all((xy >= 0) & (xy <= [220, 200])), "part of the figure is outside the preview"


def _drag(widget, start, end, button=Qt.LeftButton, modifiers=Qt.NoModifier, steps=8):
    def send(kind, pos, btn, buttons):
        ev = QMouseEvent(kind, QPointF(pos), QPointF(widget.mapToGlobal(pos)), btn, buttons, modifiers)
        QApplication.sendEvent(widget, ev)

    send(QEvent.MouseButtonPress, start, button, button)
    for i in range(1, steps + 1):
        p = start + (end - start) * (i / steps)
        send(QEvent.MouseMove, QPoint(int(p.x()), int(p.y())), Qt.NoButton, button)
    send(QEvent.MouseButtonRelease, end, button, Qt.NoButton)


def test_orbit_pan_zoom_change_the_picture_and_frame_resets(make_view, qtbot):
    v = make_view()
    v.set_motion(rest_motion(1))
    clicks = []
    v.clicked.connect(lambda: clicks.append(1))
    before = grab(v)
    yaw0, dist0 = v.camera.yaw, v.camera.distance
    _drag(v, QPoint(200, 180), QPoint(320, 200))
    assert v.camera.yaw != yaw0
    orbited = grab(v)
    assert (np.abs(orbited - before).sum(axis=-1) > 40).mean() > 0.01
    assert clicks == []  # a drag is not a click
    target0 = v.camera_target()
    _drag(v, QPoint(200, 180), QPoint(260, 180), button=Qt.MiddleButton)
    assert np.linalg.norm(v.camera_target() - target0) > 0.05
    v.zoom(0.5)
    assert v.camera.distance == pytest.approx(dist0 * 0.5)
    zoomed = grab(v)
    assert not np.array_equal(zoomed, orbited)
    v.frame_figure()  # what double-click and F do
    assert (v.camera.yaw, v.camera.distance) == pytest.approx((yaw0, dist0))
    assert np.array_equal(grab(v), before)
    qtbot.mouseClick(v, Qt.LeftButton, pos=QPoint(100, 100))
    assert clicks == [1]


def test_viewport_camera_follows_the_hips(make_view):
    v = make_view()
    m = rest_motion(60)
    m.root_pos[:, 0] = np.linspace(0.0, 3.0, 60)
    v.set_motion(m)
    v.set_time(0.0)
    start = v.project(v.pose_points()[[J["Hips"]]])[0]
    v.set_time(59 / FPS)
    end = v.project(v.pose_points()[[J["Hips"]]])[0]
    assert np.allclose(start, end, atol=1.0)  # the dancer stays centred
    v.set_follow(False)  # the picture does not jump when following stops
    assert np.allclose(v.project(v.pose_points()[[J["Hips"]]])[0], end, atol=1.0)
    v.set_time(0.0)  # the camera stays; the dancer goes back 3 m to the left
    moved = v.project(v.pose_points()[[J["Hips"]]])[0]
    assert moved[0] < end[0] - 60
    v.set_follow(True)
    assert np.allclose(v.project(v.pose_points()[[J["Hips"]]])[0], moved, atol=1.0)
    v.set_time(59 / FPS)  # following again: the hips keep their place in the picture
    assert np.allclose(v.project(v.pose_points()[[J["Hips"]]])[0], moved, atol=1.0)


def test_empty_floor_when_there_is_no_motion(make_view):
    v = make_view()
    v.set_motion(None)
    empty = grab(v)
    h = empty.shape[0]
    sky, floor = empty[: h // 5], empty[h // 2:]
    assert np.ptp(sky.reshape(-1, 3), axis=0).max() <= 2  # a plain background above the horizon
    # grid lines: the floor has many pixels clearly brighter than its base colour
    base = np.median(floor.reshape(-1, 3), axis=0)
    lines = (floor.sum(axis=-1) - base.sum()) > 30
    assert lines.mean() > 0.01
    v.set_motion(rest_motion(1))
    hips = v.project(v.pose_points()[[J["Hips"]]])[0]
    assert differs_near(grab(v), empty, hips)
    assert v.current_frame() == 0


def test_highlight_and_label_overlay(make_view):
    p = make_view("preview", (220, 200))
    p.set_motion(rest_motion(1))
    plain = grab(p)
    p.set_highlight(True)
    lit = grab(p)
    border = lit[1, 110]
    assert border[2] > 200 and border[2] > border[0] + 80  # the blue accent border
    assert not np.array_equal(lit[30, 30], plain[30, 30])  # tinted background
    p.set_highlight(False)
    p.set_label("candidate 3")
    labelled = grab(p)
    corner = np.abs(labelled[5:25, 5:80] - plain[5:25, 5:80]).sum(axis=-1)
    assert (corner > 60).sum() > 20  # text drawn in the top-left corner
    assert np.array_equal(labelled[150:, 150:], plain[150:, 150:])


def test_preview_click_emits_clicked(make_view, qtbot):
    p = make_view("preview", (220, 200))
    with qtbot.waitSignal(p.clicked, timeout=1000):
        qtbot.mouseClick(p, Qt.LeftButton, pos=QPoint(50, 50))
    yaw = p.camera.yaw
    _drag(p, QPoint(50, 50), QPoint(150, 60))
    assert p.camera.yaw == yaw  # previews do not orbit


def test_gl_failure_paints_a_message_instead_of_crashing(make_view, monkeypatch):
    def broken(**kwargs):
        raise RuntimeError("test driver has no OpenGL 2.1")

    monkeypatch.setattr(sv, "GLRenderer", broken)
    v = make_view()
    v.set_motion(rest_motion(1))
    img = pixels(v.grabFramebuffer())
    assert v.gl_error() == "test driver has no OpenGL 2.1"
    assert "OpenGL unavailable" in v.renderer_string() or "test driver" in v.renderer_string()
    # the message background, with text pixels in the message colour
    assert np.array_equal(img[2, 2], [40, 40, 46])
    text = (img[:, :, 0] > 150) & (img[:, :, 1] > 130) & (img[:, :, 2] < 140)
    assert text.sum() > 30


def test_same_skeleton_geometry_is_reused_and_sizes_are_stable(make_view):
    v = make_view()
    v.set_motion(rest_motion(2))
    g = v._geometry
    v.set_motion(arm_raise_motion(1.0))
    assert v._geometry is g
    verts = g.build(v._pose)
    assert verts.shape == (g.n_vertices, 9) and verts.dtype == np.float32
    assert g.indices.max() < g.n_vertices
    assert g.skeleton is CANONICAL
    # Rebuilt vertices for an unchanged pose are identical (no state between frames).
    np.testing.assert_array_equal(g.build(v._pose), verts)
    # Normals are unit length.
    np.testing.assert_allclose(np.linalg.norm(verts[:, 3:6], axis=1), 1.0, atol=1e-4)


def test_view_survives_reparenting_into_another_window(make_view, qtbot):
    """Docking/undocking a panel gives the widget a new GL context; it must rebuild and keep drawing."""
    from PySide6.QtWidgets import QVBoxLayout, QWidget

    v = make_view("preview", (220, 200))
    v.set_motion(rest_motion(1))
    v.set_label("moved")
    v.set_highlight(True)
    before = grab(v)
    inits = v.gl_initialisations
    host = QWidget()
    qtbot.addWidget(host)
    QVBoxLayout(host).addWidget(v)
    host.resize(240, 220)
    host.show()
    qtbot.waitExposed(host)
    v.resize(220, 200)
    after = grab(v)
    assert v.gl_error() is None
    assert v.gl_initialisations == inits + 1  # a new context, rebuilt
    assert np.array_equal(after, before)  # label, border and figure all back
    hips = v.project(v.pose_points()[[J["Hips"]]])[0]
    v.set_motion(None)
    empty = grab(v)
    assert differs_near(after, empty, hips)


@pytest.mark.realdata
def test_real_take_is_framed_and_drawn(make_view, motions_dir):
    from engine.formats.takes import load_canonical

    path = sorted(motions_dir.rglob("*.bvh"))[0]
    take = load_canonical(path)
    clip = take.slice(0, min(take.n_frames, int(4 * take.fps)))
    p = make_view("preview", (220, 200))
    p.set_motion(clip)
    pos = clip.world_positions()
    for f in range(0, clip.n_frames, max(1, clip.n_frames // 6)):
        p.set_time(f / clip.fps)
        xy = p.project(pos[p.current_frame()])
        assert np.all((xy >= -1) & (xy <= [221, 201])), f"{path.name} frame {f}: figure leaves the preview"
    v = make_view()
    v.set_motion(take)
    v.set_time(take.duration / 2)
    drawn = grab(v)
    hips = v.project(v.pose_points()[[J["Hips"]]])[0]
    v.set_motion(None)
    assert differs_near(drawn, grab(v), hips), f"{path.name}: no figure at the hips"


def test_viewport_frames_the_whole_dance_until_the_user_moves_the_camera(make_view, qtbot):
    v = make_view(size=(480, 360))
    m = arm_raise_motion(3.0)
    m.root_pos[:, 0] = np.linspace(-2.0, 2.0, m.n_frames)
    m.root_pos[:, 2] = np.linspace(0.0, -1.5, m.n_frames)
    v.set_motion(m)
    pos = m.world_positions()

    def all_inside(w, h):
        for f in range(0, m.n_frames, 9):
            v.set_time(f / FPS)
            xy = v.project(pos[f])
            if not np.all((xy >= 0) & (xy <= [w, h])):
                return False
        return True

    assert all_inside(480, 360)
    v.resize(300, 420)  # a tall narrow dock: reframed for the new shape
    qtbot.waitUntil(lambda: v.height() == 420)
    grab(v)
    assert all_inside(300, 420)
    v.zoom(0.5)  # the user takes the camera: no more reframing
    distance = v.camera.distance
    v.resize(480, 360)
    qtbot.waitUntil(lambda: v.height() == 360)
    grab(v)
    v.set_motion(arm_raise_motion(1.0))
    assert v.camera.distance == distance
    v.frame_figure()
    assert v.camera.distance != distance


def test_gl21_path_draws_the_same_scene(make_view, monkeypatch, qtbot):
    """Old drivers: a 2.1 compatibility context gets the GLSL 1.20 shaders and no VAO."""
    from PySide6.QtGui import QSurfaceFormat

    from app.views import gl_renderer as gl_utils

    modern = make_view("preview", (220, 200))
    modern.set_motion(arm_raise_motion(1.0))
    modern.set_time(0.5)
    expected = grab(modern)

    monkeypatch.setattr(gl_utils, "_parse_version", lambda text: (2, 1))
    old = SkeletonView(mode="preview")
    fmt = gl_utils.surface_format()
    fmt.setVersion(2, 1)
    fmt.setProfile(QSurfaceFormat.CompatibilityProfile)
    old.setFormat(fmt)
    old.resize(220, 200)
    qtbot.addWidget(old)
    old.show()
    qtbot.waitExposed(old)
    old.set_motion(arm_raise_motion(1.0))
    old.set_time(0.5)
    img = grab(old)
    assert old._renderer.glsl == 120 and old._renderer.vao is None
    # Same maths, another shader dialect: the pictures agree up to rounding.
    assert np.abs(img - expected).max() <= 3


def test_empty_preview_keeps_the_camera_of_its_last_motion(make_view):
    p = make_view("preview", (220, 200))
    m = rest_motion(1)
    m.root_pos[:, 0] += 2.0  # framed away from the origin
    p.set_motion(m)
    hips = p.project(p.pose_points()[[J["Hips"]]])[0]
    drawn = grab(p)
    view = p.view_matrix()
    p.set_motion(None)
    np.testing.assert_array_equal(p.view_matrix(), view)
    assert differs_near(drawn, grab(p), hips)


def test_a_motion_with_broken_frames_does_not_break_the_camera(make_view):
    v = make_view()
    m = arm_raise_motion(1.0)
    m.local_rot[5, J["LeftArm"]] = np.nan
    m.root_pos[6] = np.inf
    v.set_motion(m)
    assert np.all(np.isfinite(v.view_matrix()))
    v.set_time(20 / FPS)
    drawn = grab(v)
    hips = v.project(v.pose_points()[[J["Hips"]]])[0]
    v.set_motion(None)
    assert differs_near(drawn, grab(v), hips)
