"""The OpenGL skeleton view: the main viewport and the candidate previews.

One widget, two modes:

- ``"viewport"``: the whole dance, a floor grid, an orbit camera (left-drag
  orbits, middle-drag or shift+left-drag pans, the wheel zooms, double-click
  or F frames the figure) that follows the dancer's hips horizontally.
- ``"preview"``: the same renderer, small, framed once on the motion's (or the
  loop's) bounding box, looping; a click emits ``clicked()``.

World positions of every frame are computed once per ``set_motion`` (FK is the
engine's); a frame is drawn by building the figure's mesh for that pose with
numpy and drawing it in one call. If OpenGL cannot start, the widget paints
"OpenGL unavailable: <reason>" with QPainter instead.
"""
from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import QPointF, QRect, QRectF, QSize, Qt, Signal
from PySide6.QtGui import QColor, QFont, QFontMetrics, QImage, QPainter, QPen, QPolygonF, QRegion
from PySide6.QtOpenGLWidgets import QOpenGLWidget

from engine.motion.skeleton import CANONICAL, Motion, forward_kinematics, rest_motion

from .companions import Companions, name_anchors, paint_names, tint_of
from .figure_mesh import FigureGeometry
from .gl_camera import OrbitCamera, project
from .gl_renderer import GLRenderer, surface_format
from .. import i18n

BACKGROUND = (0.145, 0.155, 0.185)
BACKGROUND_HIGHLIGHT = (0.17, 0.205, 0.27)
FLOOR = (0.215, 0.225, 0.26)
HIGHLIGHT_BORDER = (0.35, 0.65, 1.0)
FLOOR_EXTENT = 14.0  # metres from the camera target to where the floor has faded out
PREVIEW_FLOOR_EXTENT = 7.0
VIEWPORT_RADIUS = 1.05
PREVIEW_FILL = 0.72  # a preview's standing figure fills this share of its height (room for a raised arm or a jump)
IN_PLACE_SMOOTH_S = 0.2  # seconds: in place, the hips' path smoothed this much is taken away
TRAVEL_ARROW_MIN = 0.15  # metres: a preview in place shows an arrow for a move that travels further
PREVIEW_LIMB_MARGIN = 0.11  # metres kept clear around the key points: the head's radius (0.105) and the limbs' thickness


class SkeletonView(QOpenGLWidget):
    """Draws a canonical ``Motion`` at a time; see the module docstring for the two modes."""

    clicked = Signal()

    def __init__(self, parent=None, mode: str = "viewport"):
        if mode not in ("viewport", "preview"):
            raise ValueError(f"mode must be 'viewport' or 'preview', not {mode!r}")
        super().__init__(parent)
        self.setFormat(surface_format())
        self.mode = mode
        self._motion: Motion | None = None
        self._geometry: FigureGeometry | None = None
        self._points: np.ndarray | None = None  # (F, P, 3) float32, as drawn
        self._raw_points: np.ndarray | None = None  # (F, P, 3) the motion's own (before set_in_place)
        self._in_place = False
        self._travel = np.zeros(2)  # (x, z) metres the loop travels, taken away in place (the arrow)
        self._time = 0.0
        self._loop: tuple[float, float] | None = None
        self._frame = 0
        self._frac = 0.0  # how far between ``_frame`` and the next the drawn pose is
        self._pose: np.ndarray | None = None  # (P, 3) drawn pose (interpolated)
        self.companions = Companions()  # a group's other dancers, drawn beside this motion
        self._tint = (1.0, 1.0, 1.0)  # the main figure's (a group's first dancer's colour)
        self._names: list[tuple[str, str]] = []  # (name, colour) of the main figure then each companion
        self._highlight = False
        self._label = ""
        self._label_dirty = False  # the label picture must be (re)uploaded to the context
        self._interpolate: bool | None = None  # None: automatic, see set_interpolate
        self._software_gl = False
        self._follow = mode == "viewport"
        self._pan = np.zeros(3)  # offset added to the followed target (viewport)
        self._follow_xz = np.zeros(2)  # the hips' last floor position, kept while no motion is shown
        self.camera = OrbitCamera(target=np.array([0.0, 0.9, 0.0]))
        self._user_camera = False  # the user moved the camera: stop reframing on new motions and resizes
        self._follow_offset = np.zeros(2)  # framed target relative to the followed hips (x, z)
        self._renderer: GLRenderer | None = None
        self._gl_error: str | None = None
        self._press = None  # (pos, button, modifiers) of the current mouse press
        self._last = QPointF()
        self._dragged = False
        self.frames_drawn = 0  # paintGL count; the benchmark reads it
        self.gl_initialisations = 0  # contexts this widget has set up (a new one after reparenting)
        if mode == "viewport":
            self.setFocusPolicy(Qt.ClickFocus)
            self.setMinimumSize(160, 120)
        else:
            self.setMinimumSize(80, 70)
            self.setCursor(Qt.PointingHandCursor)
        self._reset_camera_angles()

    # ------------------------------------------------------------------ API
    def sizeHint(self) -> QSize:
        return QSize(800, 600) if self.mode == "viewport" else QSize(220, 200)

    def motion(self) -> Motion | None:
        return self._motion

    def set_motion(self, motion: Motion | None, world=None) -> None:
        """Show ``motion`` (canonical skeleton), or an empty floor for ``None``.

        ``world``: its forward kinematics ``(positions (F, J, 3), rotations (F, J, 4))``
        when already computed (a worker's, see ``Previews.fitted_world``)."""
        self._motion = motion
        if motion is None or motion.n_frames == 0:
            self._motion = None
            self._raw_points = None
            self._pose = None
        else:
            if self._geometry is None or self._geometry.skeleton is not motion.skeleton:
                self._geometry = FigureGeometry(motion.skeleton, "high" if self.mode == "viewport" else "low")
            pos, rot = world if world is not None else forward_kinematics(motion.skeleton, motion.root_pos, motion.local_rot)
            # A broken frame (NaN from a bad file) must not poison the camera framing.
            self._raw_points = np.nan_to_num(self._geometry.points(pos, rot), nan=0.0, posinf=0.0, neginf=0.0)
        self._place()
        self._apply_time()
        # Previews always frame their motion; the viewport reframes on a new
        # dance until the user moves the camera. No motion keeps the camera, so
        # an empty view compares pixel for pixel with the figure's.
        if self._pose is not None and (self.mode == "preview" or not self._user_camera):
            self.frame_figure()
        self.update()

    def set_companions(self, motions, colours, tint: str | None = None) -> None:
        """A group: ``motions`` (canonical, on the main motion's frames) drawn beside it, each in its
        ``colours`` entry, and the main figure in ``tint`` (None: its own colours); ``[]`` for one dancer."""
        points = []
        for m in motions:
            if self._geometry is None or self._geometry.skeleton is not m.skeleton:
                self._geometry = FigureGeometry(m.skeleton, "high" if self.mode == "viewport" else "low")
            pos, rot = forward_kinematics(m.skeleton, m.root_pos, m.local_rot)
            points.append(self._geometry.points(pos, rot))
        self.companions.set(points, list(colours))
        self._tint = (1.0, 1.0, 1.0) if tint is None or not motions else tint_of(tint)
        if self.mode == "viewport" and self._pose is not None and not self._user_camera:
            self.frame_figure()  # the whole group in view (see _viewport_frame)
        self.update()

    def set_names(self, names) -> None:
        """A label over each figure: ``(name, colour)`` for the main one, then each companion; ``[]``: none."""
        self._names = [(str(n), str(c)) for n, c in names]
        self.update()

    def names(self) -> list[tuple[str, str]]:
        return list(self._names)

    def set_time(self, seconds: float) -> None:
        """Show the frame at ``seconds`` of the motion (clamped; previews and loops wrap)."""
        self._time = float(seconds)
        if self._apply_time():
            self.update()

    def time(self) -> float:
        return self._time

    def set_loop(self, start_s: float | None, end_s: float | None = None) -> None:
        """Loop the motion between ``start_s`` and ``end_s`` (seconds of the motion's own time).

        ``set_time(t)`` then shows motion time ``start + (t - start) mod (end - start)``.
        ``set_loop(None)`` removes the loop. Previews reframe on the loop's range.
        """
        if start_s is None or end_s is None or end_s - start_s <= 1e-6:
            loop = None
        else:
            loop = (float(start_s), float(end_s))
        if loop == self._loop and self.mode == "preview":
            return  # a preview's framing follows its motion and loop alone: nothing to redo
        self._loop = loop
        self._points_changed()

    def loop(self) -> tuple[float, float] | None:
        return self._loop

    def current_frame(self) -> int:
        """Index of the motion frame shown (0 with no motion)."""
        return self._frame

    def set_highlight(self, on: bool) -> None:
        """Mark the selected preview: tinted background and an accent border."""
        on = bool(on)
        if on != self._highlight:
            self._highlight = on
            self.update()

    def highlighted(self) -> bool:
        return self._highlight

    def set_label(self, text: str) -> None:
        text = text or ""
        if text != self._label:
            self._label = text
            self._label_dirty = True
            self.update()

    def label(self) -> str:
        return self._label

    def set_in_place(self, on: bool) -> None:
        """Preview: show a move that travels on the spot, its net travel over the loop
        taken away (a straight line from the loop's first hips to its last; sway and
        turns stay), with an arrow and the distance in the corner instead. Off (the
        default), the camera frames the whole travel."""
        on = bool(on)
        if on == self._in_place:
            return
        self._in_place = on
        self._points_changed()

    def _points_changed(self) -> None:
        """The drawn points again after the loop or in-place changed: placed, posed at the
        time shown, a preview reframed on them."""
        self._place()
        self._apply_time()
        if self.mode == "preview" and self._pose is not None:
            self.frame_figure()
        self.update()

    def in_place(self) -> bool:
        return self._in_place

    def travel(self) -> np.ndarray:
        """``(x, z)`` metres the loop travels and the preview does not show (in place), else zeros."""
        return self._travel.copy()

    def set_follow(self, on: bool) -> None:
        """Viewport: keep the camera target above the dancer's hips (horizontally)."""
        on = bool(on)
        if on == self._follow:
            return
        target = self.camera_target() - self._pan  # keep the picture still across the switch
        self._follow = on
        self.camera.target = target
        self._follow_offset = target[[0, 2]] - self._follow_xz
        self.update()

    def follow(self) -> bool:
        return self._follow

    def set_interpolate(self, on: bool | None) -> None:
        """Blend poses between frames (smoother than the motion's fps, a redraw per time change).

        None (the default) decides: on for the viewport on a hardware GPU, off
        for previews and for software renderers (llvmpipe), where every extra
        redraw costs CPU the audio and the interface need.
        """
        self._interpolate = on
        self._apply_time()
        self.update()

    def interpolating(self) -> bool:
        if self._interpolate is not None:
            return self._interpolate
        return self.mode == "viewport" and not self._software_gl

    def gl_error(self) -> str | None:
        """Why OpenGL could not start, or None when it runs."""
        return self._gl_error

    def renderer_string(self) -> str:
        r = self._renderer
        return f"{r.renderer_string} ({r.version_string}, GLSL {r.glsl})" if r else (self._gl_error or "not initialised")

    # ------------------------------------------------------------------ camera
    def _reset_camera_angles(self) -> None:
        # Three-quarter front view: the figure faces +Z, the camera sits on +Z.
        if self.mode == "viewport":
            self.camera.yaw, self.camera.pitch = 22.0, 12.0
        else:
            self.camera.yaw, self.camera.pitch = 28.0, 14.0

    def frame_figure(self) -> None:
        """Frame the figure: the whole motion/loop (preview), the whole dance seen by the
        following camera (viewport, follow on) or the current pose (follow off)."""
        self._reset_camera_angles()
        self._pan = np.zeros(3)
        aspect = self._aspect()
        if self.mode == "preview":
            centre, height = self._preview_frame()
            self.camera.target = centre
            half_v = math.radians(self.camera.fovy) / 2.0
            # the scale is the standing height's, fitted to the view's height whatever its shape
            self.camera.distance = height / (PREVIEW_FILL * 2.0 * math.tan(half_v))
            self._fit_loop_in_view()
            self._label_dirty = self._label_dirty or self._shows_travel()
        else:
            centre, radius = self._viewport_frame()
            self.camera.target = centre
            self._follow_offset = centre[[0, 2]] - self._follow_xz
            self.camera.distance = self.camera.fit_distance(radius, aspect, margin=1.0)
        self._user_camera = False
        self.update()

    def _preview_frame(self) -> tuple[np.ndarray, float]:
        """Target and scale height (metres) of a preview: centred on the loop's own
        bounding box, at a scale set by the skeleton's standing height, so that every
        preview shows its figure the same size; ``_fit_loop_in_view`` then shows a
        move that travels or reaches wide smaller, only as much as it needs."""
        pts = self._range_points()
        if pts is None:
            return np.array([0.0, 0.9, 0.0]), 1.7
        lo, hi = pts.min(axis=(0, 1)).astype(np.float64), pts.max(axis=(0, 1)).astype(np.float64)
        floor = min(float(lo[1]), 0.0)  # keep the floor contact in view
        height = self._standing_height()
        top = max(float(hi[1]), floor + height)
        centre = np.array([(lo[0] + hi[0]) / 2.0, (floor + top) / 2.0, (lo[2] + hi[2]) / 2.0])
        return centre, max(height, 0.5)

    def _fit_loop_in_view(self) -> None:
        """Preview: keep every frame of the loop inside the view, with room for the
        limbs' thickness, seen through the view's own matrices. A move that fits at
        the standing height's scale keeps it; one that travels (or reaches wide) is
        re-centred on its projected box and the camera backs off just enough. The old
        code backed off in coarse steps from a sphere fitted to the narrower side,
        which left a travelling move a pixel from the edge and a tall card's figure tiny."""
        pts = self._range_points()
        w, h = self.width(), self.height()
        if pts is None or w < 8 or h < 8:
            return
        sample = pts[:: max(1, len(pts) // 60)].reshape(-1, 3).astype(np.float64)
        tan_v = math.tan(math.radians(self.camera.fovy) / 2.0)
        centre = np.asarray(self.camera.target, dtype=np.float64)

        def fits(distance: float) -> tuple[bool, float]:
            """Place the camera at ``distance``, its projected box centred (when it
            overflows); whether the loop is inside, and by how much its box overflows."""
            self.camera.distance, self.camera.target = distance, centre
            px_per_m = h / (2.0 * distance * tan_v)
            m = 2.0 + PREVIEW_LIMB_MARGIN * px_per_m
            for centring in range(3):
                xy = project(sample, self.view_matrix(), self.projection_matrix(), w, h)
                (x0, y0), (x1, y1) = xy.min(axis=0), xy.max(axis=0)
                if x0 >= m and x1 <= w - m and y0 >= m and y1 <= h - m:
                    return True, 1.0
                if centring == 2:
                    break
                right, up = self.camera.pan_vectors()
                dx, dy = (x0 + x1) / 2.0 - w / 2.0, (y0 + y1) / 2.0 - h / 2.0
                self.camera.target = self.camera.target + (dx * right - dy * up) / px_per_m
            return False, max((x1 - x0) / max(w - 2.0 * m, 1.0), (y1 - y0) / max(h - 2.0 * m, 1.0), 1.01)

        near = self.camera.distance
        ok, need = fits(near)
        if ok:
            return
        far = near * need
        for _ in range(12):  # the farthest needed, then halve the gap: just far enough
            ok, need = fits(far)
            if ok:
                break
            near, far = far, far * need
        for _ in range(10):
            mid = (near + far) / 2.0
            if fits(mid)[0]:
                far = mid
            else:
                near = mid
        fits(far)

    def _standing_height(self) -> float:
        """Height of the figure standing in its rest pose (metres), cached per skeleton."""
        sk = self._motion.skeleton
        cached = getattr(self, "_height_for", None)
        if cached is not None and cached[0] is sk:
            return cached[1]
        if sk is CANONICAL:
            rest = rest_motion(1)
            pos, rot = forward_kinematics(sk, rest.root_pos, rest.local_rot)
            p = self._geometry.points(pos, rot)[0]
            h = float(p[:, 1].max() - p[:, 1].min())
        else:  # another skeleton: the motion's own typical height
            pts = self._points
            h = float(np.percentile(pts[..., 1].max(axis=1) - pts[..., 1].min(axis=1), 90))
        h = max(h, 0.3)
        self._height_for = (sk, h)
        return h

    def _viewport_frame(self) -> tuple[np.ndarray, float]:
        """Target and radius framing the figure: over the whole dance relative to the hips when following."""
        if self._pose is None:
            return np.array([self._follow_xz[0], 0.9, self._follow_xz[1]]), VIEWPORT_RADIUS
        if len(self.companions):  # a group: the camera stays on the whole group, following nobody
            return self.companions.framing(self._points, VIEWPORT_RADIUS)
        if self._follow:
            # The figure as the following camera sees it: hips fixed horizontally.
            # Percentiles over frames keep one wild frame from shrinking the dancer.
            rel = self._points.astype(np.float64).copy()
            rel[:, :, [0, 2]] -= rel[:, :1, [0, 2]]
            lo = np.percentile(rel.min(axis=1), 2, axis=0)
            hi = np.percentile(rel.max(axis=1), 98, axis=0)
            lo[1] = min(lo[1], 0.0)
            centre = (lo + hi) / 2.0
            radius = float(np.percentile(np.linalg.norm(rel - centre, axis=-1).max(axis=1), 98))
            centre[[0, 2]] += self._follow_xz
        else:
            pose = self._pose.astype(np.float64)
            lo, hi = pose.min(axis=0), pose.max(axis=0)
            lo[1] = min(lo[1], 0.0)
            centre = (lo + hi) / 2.0
            radius = float(np.max(np.linalg.norm(pose - centre, axis=-1)))
        return centre, max(radius, VIEWPORT_RADIUS)

    def reset_camera(self) -> None:
        self.frame_figure()

    def orbit(self, dyaw_deg: float, dpitch_deg: float) -> None:
        self.camera.orbit(dyaw_deg, dpitch_deg)
        self._user_camera = True
        self.update()

    def zoom(self, factor: float) -> None:
        """Multiply the camera distance by ``factor`` (< 1 moves closer)."""
        self.camera.zoom(factor)
        self._user_camera = True
        self.update()

    def pan(self, dx_px: float, dy_px: float) -> None:
        """Move the camera target by a drag of (dx, dy) pixels in the view plane."""
        right, up = self.camera.pan_vectors()
        h = max(self.height(), 1)
        scale = 2.0 * self.camera.distance * math.tan(math.radians(self.camera.fovy) / 2.0) / h
        self._pan = self._pan + (-dx_px * right + dy_px * up) * scale
        self._user_camera = True
        self.update()

    def camera_target(self) -> np.ndarray:
        t = np.asarray(self.camera.target, dtype=np.float64) + self._pan
        if self.mode == "viewport" and self._follow and not len(self.companions):
            t[0] = self._follow_xz[0] + self._follow_offset[0] + self._pan[0]
            t[2] = self._follow_xz[1] + self._follow_offset[1] + self._pan[2]
        return t

    def view_matrix(self) -> np.ndarray:
        return self.camera.view(self.camera_target())

    def projection_matrix(self) -> np.ndarray:
        return self.camera.projection(self._aspect())

    def project(self, points) -> np.ndarray:
        """World points ``(N, 3)`` metres to framebuffer pixels ``(N, 2)`` as ``grabFramebuffer()`` returns them."""
        dpr = self.devicePixelRatioF()
        return project(points, self.view_matrix(), self.projection_matrix(),
                       int(round(self.width() * dpr)), int(round(self.height() * dpr)))

    def pose_points(self) -> np.ndarray | None:
        """The drawn pose: joint positions ``(J, 3)`` metres (world), or None."""
        if self._pose is None:
            return None
        return self._pose[: self._motion.skeleton.n_joints].astype(np.float64)

    def figure_region(self, margin: float = 0.05) -> QRegion | None:
        """Where the figure is drawn now, in widget pixels: a square around points
        along every bone, padded by ``margin`` of the figure's height for the limbs'
        thickness (None with no figure). What an overlay must leave clear."""
        if self._pose is None or self.width() < 2 or self.height() < 2:
            return None
        sk = self._motion.skeleton
        joints = self._pose[: sk.n_joints].astype(np.float64)
        parents = np.asarray(sk.parents)
        child = np.nonzero(parents >= 0)[0]
        t = np.linspace(0.0, 1.0, 6)[:, None, None]
        along = joints[parents[child]][None] * (1.0 - t) + joints[child][None] * t
        pts = np.concatenate([self._pose.astype(np.float64), along.reshape(-1, 3)])
        xy = project(pts, self.view_matrix(), self.projection_matrix(), self.width(), self.height())
        pad = int(margin * (xy[:, 1].max() - xy[:, 1].min()) + 4)
        region = QRegion()
        for x, y in np.round(xy).astype(int):
            region = region.united(QRect(int(x) - pad, int(y) - pad, 2 * pad, 2 * pad))
        return region

    def _aspect(self) -> float:
        return max(self.width(), 1) / max(self.height(), 1)

    # ------------------------------------------------------------------ time
    def _motion_time(self, t: float) -> float:
        m = self._motion
        if self._loop is not None:
            a, b = self._loop
            t = a + math.fmod(t - a, b - a)
            if t < a:
                t += b - a
        elif self.mode == "preview" and m is not None and m.n_frames > 1:
            t = math.fmod(t, m.duration)
            if t < 0:
                t += m.duration
        return t

    def _apply_time(self) -> bool:
        """Update the shown frame/pose from the time; True if the picture changed."""
        if self._points is None:
            changed = self._frame != 0
            self._frame = 0
            return changed
        m = self._motion
        last = m.n_frames - 1
        x = min(max(self._motion_time(self._time) * m.fps, 0.0), float(last))
        i0 = min(int(math.floor(x + 1e-6)), last)
        frac = x - i0
        if not self.interpolating():
            # Whole frames only: the view then redraws only when the frame
            # changes (at most the motion's fps), which keeps software GL cheap.
            frac = 0.0
        if frac < 1e-4 or i0 >= last:
            pose = self._points[i0]
        else:
            pose = self._points[i0] * (1.0 - frac) + self._points[i0 + 1] * frac
        changed = self._pose is None or self._frame != i0 or frac > 1e-4 or not np.array_equal(pose, self._pose)
        self._frame, self._frac = i0, frac
        self._pose = pose
        self._follow_xz = np.array([pose[0, 0], pose[0, 2]], dtype=np.float64)
        return changed

    def _range_frames(self) -> tuple[int, int]:
        """First and last frame a preview can show (the loop's, or all)."""
        last = self._motion.n_frames - 1
        if self._loop is None:
            return 0, last
        fps = self._motion.fps
        a = min(max(int(math.floor(self._loop[0] * fps)), 0), last)
        b = min(max(int(math.ceil(self._loop[1] * fps)), a), last)
        return a, b

    def _range_points(self) -> np.ndarray | None:
        """Points of the frames a preview can show (the loop's, or all)."""
        if self._points is None:
            return None
        a, b = self._range_frames()
        return self._points[a: b + 1]

    def _place(self) -> None:
        """The drawn points from the motion's: as they are, or (a preview in place)
        without the hips' wandering over the floor, which is their path smoothed over
        about a beat (Gaussian, sigma ``IN_PLACE_SMOOTH_S``): the steps' sway stays, the
        travel goes, and the arrow shows the loop's net travel (first hips to last)."""
        travel = np.zeros(2)
        pts = self._raw_points
        if pts is not None and self._in_place and self.mode == "preview":
            a, b = self._range_frames()
            hips = pts[:, 0, [0, 2]].astype(np.float64)
            travel = hips[b] - hips[a]
            path = _smoothed(hips, IN_PLACE_SMOOTH_S * self._motion.fps)
            shift = (path - path[a]).astype(np.float32)
            pts = pts.copy()
            pts[:, :, 0] -= shift[:, None, 0]
            pts[:, :, 2] -= shift[:, None, 1]
        if not np.array_equal(travel, self._travel):
            self._label_dirty = True
        self._travel = travel
        self._points = pts

    # ------------------------------------------------------------------ GL
    def initializeGL(self) -> None:
        # A new context (first show, or after reparenting into a dock) needs new resources.
        self._renderer = None
        self.gl_initialisations += 1
        try:
            ctx = self.context()
            if ctx is None or not ctx.isValid():
                raise RuntimeError("no valid OpenGL context could be created")
            # Previews see a few metres of floor: a smaller grid costs llvmpipe fewer line setups.
            self._renderer = GLRenderer(grid_extent=12.0 if self.mode == "viewport" else 6.0)
            self._gl_error = None
            self._label_dirty = bool(self._label)
            name = self._renderer.renderer_string.lower()
            self._software_gl = any(k in name for k in ("llvmpipe", "softpipe", "swrast", "swiftshader", "software"))
            ctx.aboutToBeDestroyed.connect(self._release_gl)
        except Exception as exc:  # any driver failure: show it, do not crash the editor
            self._renderer = None
            self._gl_error = _one_line(exc)

    def _release_gl(self) -> None:
        if self._renderer is not None:
            self.makeCurrent()
            try:
                self._renderer.delete()
            except Exception:
                pass
            self._renderer = None
            self.doneCurrent()

    def resizeGL(self, w: int, h: int) -> None:
        # Keep the figure framed for the new shape until the user takes the camera.
        if self.mode == "preview" or not self._user_camera:
            self.frame_figure()

    def paintGL(self) -> None:
        self.frames_drawn += 1
        r = self._renderer
        if r is None:
            self._paint_message(i18n.tr("OpenGL unavailable: {reason}", reason=self._gl_error or i18n.tr("not initialised")))
            return
        try:
            self._draw_scene(r)
        except Exception as exc:
            self._renderer = None
            self._gl_error = _one_line(exc)
            self._paint_message(i18n.tr("OpenGL unavailable: {reason}", reason=self._gl_error))

    def _draw_scene(self, r: GLRenderer) -> None:
        background = BACKGROUND_HIGHLIGHT if self._highlight else BACKGROUND
        r.begin(background)
        view = self.view_matrix()
        mvp = self.projection_matrix() @ view
        target = self.camera_target()
        if self._pose is not None:
            hips = self._pose[0]
            shadow = (float(hips[0]), float(hips[2]), 0.55)
        else:
            shadow = (0.0, 0.0, 0.0)
        extent = max(FLOOR_EXTENT if self.mode == "viewport" else PREVIEW_FLOOR_EXTENT, self.camera.distance * 2.0)
        r.draw_floor(mvp, (float(target[0]), float(target[2])), extent, background, FLOOR, shadow)
        if self._pose is not None:
            vertices = self._geometry.build(self._pose)
            r.draw_figure(mvp, view, vertices, self._geometry.indices, tint=self._tint)
            for pose, tint in self.companions.poses(self._frame, self._frac):
                r.draw_figure(mvp, view, self._geometry.build(pose), self._geometry.indices, tint=tint)
        # Overlays in GL too: a QPainter pass per preview per frame costs more than the 3D scene.
        dpr = self.devicePixelRatioF()
        fb_w, fb_h = int(round(self.width() * dpr)), int(round(self.height() * dpr))
        if self._highlight:
            r.draw_border(fb_w, fb_h, max(2, int(round(3 * dpr))), HIGHLIGHT_BORDER)
        overlay = bool(self._label) or self._shows_travel()
        if self._label_dirty or (overlay and r.label_size is None):
            r.set_label_image(self._label_image(dpr) if overlay else None)
            self._label_dirty = False
        if overlay:
            r.draw_label(fb_w, fb_h, int(round(5 * dpr)), int(round(5 * dpr)))
        r.end()
        at = self.name_points()
        if at is not None:
            paint_names(self, self._names, at)

    def name_points(self) -> np.ndarray | None:
        """Where the names are drawn: ``(N, 2)`` widget pixels, each label's bottom centre; None: no names."""
        if not self._names or self._pose is None:
            return None
        poses = [self._pose] + [pose for pose, _ in self.companions.poses(self._frame, self._frac)]
        return self.project(name_anchors(poses[: len(self._names)])) / self.devicePixelRatioF()

    def _shows_travel(self) -> bool:
        """In place, a move that travels more than a step shows its arrow."""
        return self.mode == "preview" and self._in_place and float(np.hypot(*self._travel)) >= TRAVEL_ARROW_MIN

    def travel_arrow(self) -> tuple[float, float] | None:
        """The arrow's direction on screen ``(dx, dy)`` (unit, y down) and what it stands for:
        the loop's travel seen through this camera; None when no arrow is shown."""
        if not self._shows_travel():
            return None
        target = self.camera_target()
        a, b = self.project(np.array([target, target + [self._travel[0], 0.0, self._travel[1]]]))
        d = b - a
        n = float(np.hypot(*d))
        return (float(d[0] / n), float(d[1] / n)) if n > 1e-6 else (0.0, 0.0)

    def _label_image(self, dpr: float) -> np.ndarray:
        """The label, then (in place) the travel arrow and its distance, as premultiplied
        RGBA ``(h, w, 4)`` uint8 in device pixels: on a dark rounded box."""
        font = QFont(self.font())
        font.setPointSizeF(max(7.5, font.pointSizeF() * 0.9))
        fm = QFontMetrics(font)
        arrow = self.travel_arrow()
        text = self._label
        if arrow is not None:
            text = (text + "  " if text else "") + f"{float(np.hypot(*self._travel)):.1f} m"
        side = fm.height()  # the arrow's square, before the text
        lead = side + 4 if arrow is not None else 0
        w, h = fm.horizontalAdvance(text) + 10 + lead, fm.height() + 4
        img = QImage(int(math.ceil(w * dpr)), int(math.ceil(h * dpr)), QImage.Format_RGBA8888_Premultiplied)
        img.setDevicePixelRatio(dpr)
        img.fill(Qt.transparent)
        p = QPainter(img)
        p.setRenderHint(QPainter.Antialiasing)
        p.setRenderHint(QPainter.TextAntialiasing)
        p.setFont(font)
        p.setPen(Qt.NoPen)
        p.setBrush(QColor(0, 0, 0, 120))
        p.drawRoundedRect(QRectF(0, 0, w, h), 3, 3)
        colour = QColor(235, 238, 245)
        if arrow is not None:
            _draw_arrow(p, QPointF(5 + side / 2.0, h / 2.0), arrow, side * 0.42, colour)
        p.setPen(colour)
        p.drawText(QPointF(5 + lead, 2 + fm.ascent()), text)
        p.end()
        ptr = img.constBits()
        arr = np.frombuffer(ptr, dtype=np.uint8, count=img.sizeInBytes()).reshape(img.height(), img.bytesPerLine())
        return arr[:, : img.width() * 4].reshape(img.height(), img.width(), 4).copy()

    def _paint_message(self, text: str) -> None:
        p = QPainter(self)
        p.fillRect(self.rect(), QColor(40, 40, 46))
        p.setPen(QColor(230, 200, 120))
        p.drawText(self.rect().adjusted(8, 8, -8, -8), Qt.AlignCenter | Qt.TextWordWrap, text)
        p.end()

    # ------------------------------------------------------------------ input
    def mousePressEvent(self, event) -> None:
        self._press = (event.position(), event.button(), event.modifiers())
        self._last = event.position()
        self._dragged = False
        event.accept()

    def mouseMoveEvent(self, event) -> None:
        if self._press is None:
            return
        pos = event.position()
        if not self._dragged and (pos - self._press[0]).manhattanLength() < 4:
            return
        self._dragged = True
        if self.mode != "viewport":
            return
        d = pos - self._last
        self._last = pos
        buttons = event.buttons()
        shift = bool(event.modifiers() & Qt.ShiftModifier)
        if buttons & Qt.MiddleButton or (buttons & Qt.LeftButton and shift):
            self.pan(d.x(), d.y())
        elif buttons & Qt.LeftButton:
            self.orbit(-d.x() * 0.4, d.y() * 0.3)
        event.accept()

    def mouseReleaseEvent(self, event) -> None:
        press, self._press = self._press, None
        if press is not None and not self._dragged and event.button() == Qt.LeftButton:
            self.clicked.emit()
        event.accept()

    def mouseDoubleClickEvent(self, event) -> None:
        if self.mode == "viewport" and event.button() == Qt.LeftButton:
            self.frame_figure()
        event.accept()

    def wheelEvent(self, event) -> None:
        if self.mode != "viewport":
            event.ignore()
            return
        steps = event.angleDelta().y() / 120.0
        if steps:
            self.zoom(0.88 ** steps)
        event.accept()

    def keyPressEvent(self, event) -> None:
        if self.mode == "viewport" and event.key() == Qt.Key_F and not event.modifiers():
            self.frame_figure()
            event.accept()
            return
        super().keyPressEvent(event)


def _smoothed(x: np.ndarray, sigma: float) -> np.ndarray:
    """``x (F, D)`` smoothed along frames by a Gaussian of ``sigma`` frames (edges held)."""
    r = int(math.ceil(3.0 * sigma))
    if r < 1 or len(x) < 2:
        return x.copy()
    k = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    k /= k.sum()
    padded = np.concatenate([np.repeat(x[:1], r, axis=0), x, np.repeat(x[-1:], r, axis=0)])
    return np.stack([np.convolve(padded[:, d], k, mode="valid") for d in range(x.shape[1])], axis=1)


def _draw_arrow(p: QPainter, centre: QPointF, direction, half: float, colour: QColor) -> None:
    """An arrow of length ``2 * half`` pixels through ``centre``, pointing along ``direction`` (unit, y down)."""
    dx, dy = direction
    tip = QPointF(centre.x() + dx * half, centre.y() + dy * half)
    tail = QPointF(centre.x() - dx * half, centre.y() - dy * half)
    pen = QPen(colour, max(1.5, half * 0.28))
    pen.setCapStyle(Qt.RoundCap)
    p.setPen(pen)
    p.drawLine(tail, tip)
    p.setPen(Qt.NoPen)
    p.setBrush(colour)
    back = QPointF(tip.x() - dx * half * 0.9, tip.y() - dy * half * 0.9)
    side = QPointF(-dy * half * 0.55, dx * half * 0.55)
    p.drawPolygon(QPolygonF([tip, back + side, back - side]))


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text[:300]
