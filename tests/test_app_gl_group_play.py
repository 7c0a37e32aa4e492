"""A staged group in the editor's viewport under real OpenGL (issue 26, item 3): N dancers drawn
in N colours where the group places them on the stage, the camera framing all of them through
the dance, and each dancer's name over its figure (grabFramebuffer() pixels).

Run as:  xvfb-run -a -s "-screen 0 1600x1000x24" python -m pytest tests/test_app_gl_group_play.py
"""
from __future__ import annotations

import functools
import os
from types import SimpleNamespace

import numpy as np
import pytest

pytestmark = pytest.mark.gl

if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
    pytest.skip('needs a display with OpenGL: run under xvfb-run -a -s "-screen 0 1600x1000x24" python -m pytest',
                allow_module_level=True)

from app.views import group_figures  # noqa: E402
from app.views.companions import tint_of  # noqa: E402
from app.views.skeleton_view import SkeletonView  # noqa: E402
from engine.motion.skeleton import J  # noqa: E402
from test_app_gl_group import _hue_share, view  # noqa: E402,F401  (view: a shown viewport)
from test_app_gl_view import grab  # noqa: E402
from test_app_support import demo_paths, demo_song  # noqa: E402


@functools.lru_cache(maxsize=1)
def trio():
    """Three dancers on the demo song, in a line that turns into a V at bar 9 (a travel)."""
    from engine.group import stage as st
    from engine.group.group import generate_group
    from engine.library.store import Library

    with Library.open(demo_paths().library_path) as lib:
        return generate_group(lib, demo_song(), 3, formations=[st.Formation(0, st.preset("line", 3, 1.8)),
                                                               st.Formation(8, st.preset("v", 3, 1.8))])


def _model(group, current):
    return SimpleNamespace(staged=group, n_dancers=len(group.dancers), current_dancer=current)


def _chest(view, motion, t):
    f = min(int(round(t * motion.fps)), motion.n_frames - 1)
    return view.project(np.array([motion.world_positions()[f, J["Chest"]]]))[0]


def test_every_dancer_is_drawn_in_its_colour_where_the_group_places_it(view):
    g = trio()
    group_figures.show(view, _model(g, 1), g.dancers[1].dance, names=False)
    assert view.motion() is g.dancers[1].motion and len(view.companions) == 2
    img = grab(view)
    h, w = img.shape[:2]
    for t in (2.0, float(sum(demo_song().bar_beats[7, [0, 4]])) / 2):  # before and during the travel
        view.set_time(t)
        img = grab(view)
        for x in g.dancers:
            cx, cy = _chest(view, x.motion, t)
            assert 0 < cx < w and 0 < cy < h, (x.name, t)
            assert _hue_share(img, (cx - 10, cy - 10, cx + 10, cy + 10), x.colour) > 0.3, (x.name, x.colour, t)


def test_the_camera_keeps_the_whole_group_in_view_through_the_dance(view):
    g = trio()
    group_figures.show(view, _model(g, 0), g.dancers[0].dance, names=False)
    n = g.dancers[0].motion.n_frames
    for f in np.linspace(0, n - 1, 25).astype(int):
        view.set_time(f / g.fps)
        for x in g.dancers:
            hips = view.project(x.motion.world_positions()[f, [J["Hips"], J["Head"]]])
            assert np.all(hips[:, 0] > 0) and np.all(hips[:, 0] < view.width() * view.devicePixelRatioF()), (x.name, f)
            assert np.all(hips[:, 1] > 0) and np.all(hips[:, 1] < view.height() * view.devicePixelRatioF()), (x.name, f)


def test_each_dancer_carries_its_name_in_its_colour(view):
    g = trio()
    group_figures.show(view, _model(g, 0), g.dancers[0].dance, names=False)
    view.set_time(2.0)
    bare = grab(view)
    group_figures.show(view, _model(g, 0), g.dancers[0].dance, names=True)
    view.set_time(2.0)
    named = grab(view)
    assert view.names() == [(x.name, x.colour) for x in g.dancers]
    at = view.name_points() * view.devicePixelRatioF()
    heads = [view.project(x.motion.world_positions()[int(round(2.0 * g.fps)), [J["Head"]]])[0] for x in g.dancers]
    for (x, y), head, dancer in zip(at, heads, g.dancers):
        assert abs(x - head[0]) < 25 and 0 < head[1] - y < 80, (dancer.name, (x, y), head)  # over its own figure
        box = (x - 30, y - 16, x + 30, y)  # the label sits just above its point
        x0, y0, x1, y1 = (int(round(v)) for v in box)
        patch = named[y0:y1, x0:x1].astype(float)
        changed = np.abs(patch - bare[y0:y1, x0:x1]).sum(axis=-1) > 60
        assert changed.mean() > 0.2, dancer.name  # the dark box
        text = patch[changed & (patch.sum(axis=-1) > 250)]  # its letters
        want = np.array(tint_of(dancer.colour))
        share = np.mean(np.abs(text / text.sum(axis=1, keepdims=True) - want / want.sum()).sum(axis=1) < 0.12)
        assert len(text) > 20 and share > 0.5, (dancer.name, len(text), share)


def test_a_label_shown_before_leaves_the_names_as_drawn_on_a_fresh_view(qtbot):
    """The viewport's own label ("Preparing the demo…") is uploaded with GL's unpack alignment at 1;
    left so, QPainter's glyphs came out sheared ("Ranser 1"): the names must not depend on it."""
    g = trio()
    shots = []
    for label_first in (False, True):
        v = SkeletonView(mode="viewport")
        v.resize(800, 480)
        qtbot.addWidget(v)
        v.show()
        qtbot.waitExposed(v)
        if label_first:
            v.set_label("Preparing the demo…")
            grab(v)
            v.set_label("")
        group_figures.show(v, _model(g, 0), g.dancers[0].dance, names=True)
        v.set_time(2.0)
        shots.append((grab(v), v.name_points() * v.devicePixelRatioF()))
    (fresh, at), (after, _) = shots
    for x, y in at:
        x0, y0 = int(round(x)) - 40, int(round(y)) - 20
        diff = np.abs(fresh[y0:y0 + 20, x0:x0 + 80].astype(int) - after[y0:y0 + 20, x0:x0 + 80].astype(int))
        assert diff.max() < 30, (x, y, diff.max())
