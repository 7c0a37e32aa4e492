"""A group in the viewport under real OpenGL (issue 26): every dancer is drawn, each in its own
colour, where its motion stands, on the main figure's clock (grabFramebuffer() pixels).

Run as:  xvfb-run -a -s "-screen 0 1600x1000x24" python -m pytest tests/test_app_gl_group.py
"""
from __future__ import annotations

import os
from dataclasses import replace

import numpy as np
import pytest

pytestmark = pytest.mark.gl

if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
    pytest.skip('needs a display with OpenGL: run under xvfb-run -a -s "-screen 0 1600x1000x24" python -m pytest',
                allow_module_level=True)

from app.views.companions import tint_of  # noqa: E402
from app.views.skeleton_view import SkeletonView  # noqa: E402
from engine.motion.skeleton import J, rest_motion  # noqa: E402
from test_app_gl_view import arm_raise_motion, grab  # noqa: E402

COLOURS = ["#e69f00", "#56b4e9", "#009e73"]


def _shifted(m, dx):
    root = m.root_pos.copy()
    root[:, 0] += dx
    return replace(m, root_pos=root)


@pytest.fixture
def view(qtbot):
    v = SkeletonView(mode="viewport")
    v.resize(640, 420)
    qtbot.addWidget(v)
    v.show()
    qtbot.waitExposed(v)
    return v


def _hue_share(img, box, colour, tol=0.12):
    """Share of the pixels in ``box`` (x0, y0, x1, y1) whose chromaticity is the tint's."""
    x0, y0, x1, y1 = (int(round(v)) for v in box)
    patch = img[max(y0, 0):y1, max(x0, 0):x1].reshape(-1, 3).astype(float)
    lit = patch[patch.sum(axis=1) > 120]
    if not len(lit):
        return 0.0
    want = np.array(tint_of(colour))
    want = want / want.sum()
    got = lit / lit.sum(axis=1, keepdims=True)
    return float(np.mean(np.abs(got - want).sum(axis=1) < tol))


def test_each_dancer_is_drawn_in_its_colour_where_it_stands(view):
    lead = rest_motion(30)
    others = [_shifted(lead, -1.3), _shifted(lead, 1.3)]
    view.set_motion(lead)
    view.set_follow(False)
    view.set_companions(others, COLOURS[1:], tint=COLOURS[0])
    view.camera.distance *= 1.8  # the camera frames the lead: step back to see all three
    view.update()
    img = grab(view)
    for m, colour in zip([lead] + others, COLOURS):
        chest = view.project(np.array([m.world_positions()[0, J["Chest"]]]))[0]
        box = (chest[0] - 12, chest[1] - 12, chest[0] + 12, chest[1] + 12)
        assert _hue_share(img, box, colour) > 0.3, (colour, chest)


def test_the_companions_follow_the_main_clock(view):
    lead = rest_motion(90)
    arm = _shifted(arm_raise_motion(3.0), 1.0)
    view.set_motion(lead)
    view.set_follow(False)
    view.set_companions([arm], [COLOURS[1]], tint=COLOURS[0])
    view.camera.distance *= 1.8  # the raised hand in view too
    view.set_time(0.0)
    early = grab(view)
    view.set_time(2.9)
    late = grab(view)
    hand_early = view.project(np.array([arm.world_positions()[0, J["LeftHand"]]]))[0]
    hand_late = view.project(np.array([arm.world_positions()[87, J["LeftHand"]]]))[0]
    for img, at, other in ((early, hand_early, late), (late, hand_late, early)):
        x, y = int(round(at[0])), int(round(at[1]))
        assert np.abs(img[y - 3:y + 4, x - 3:x + 4] - other[y - 3:y + 4, x - 3:x + 4]).sum(axis=-1).max() > 40


def test_one_dancer_is_drawn_as_before(view):
    m = rest_motion(1)
    view.set_motion(m)
    before = grab(view)
    view.set_companions([], [], tint=COLOURS[0])
    assert np.array_equal(grab(view), before)
