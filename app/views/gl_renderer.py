"""Drawing the skeleton views with OpenGL: the surface format and :class:`GLRenderer`.

:class:`GLRenderer` holds one context's programs and buffers and draws the
floor, the figure (one draw call from :mod:`app.views.figure_mesh`), the blob
shadow and the label. The shaders are ``app/resources/shaders/<name>.glsl``,
one source each, compiled as GLSL 3.30 core or, on old drivers, 1.20: the
header ``_HEADERS`` defines ``ATTR``, ``VARYING``, ``FRAG_COLOUR`` and
``TEXTURE`` for the version. Camera maths are in :mod:`app.views.gl_camera`.
"""
from __future__ import annotations

import ctypes
import functools
from pathlib import Path

import numpy as np

from .figure_mesh import disc, floor_fill, floor_lines

SHADERS = Path(__file__).resolve().parents[1] / "resources" / "shaders"


from .gl_format import surface_format  # noqa: E402,F401  (Qt only: the start-up sets it before numpy and GL load)


@functools.lru_cache(maxsize=None)
def shader(name: str) -> str:
    """The source of ``resources/shaders/<name>.glsl`` (without its version header)."""
    return (SHADERS / f"{name}.glsl").read_text(encoding="utf-8")


_HEADERS = {
    330: ("#version 330 core\n#define ATTR in\n#define VARYING out\n",
          "#version 330 core\n#define VARYING in\nout vec4 frag_colour;\n#define FRAG_COLOUR frag_colour\n"
          "#define TEXTURE texture\n"),
    120: ("#version 120\n#define ATTR attribute\n#define VARYING varying\n",
          "#version 120\n#define VARYING varying\n#define FRAG_COLOUR gl_FragColor\n#define TEXTURE texture2D\n"),
}

ATTRIBUTES = {"a_pos": 0, "a_normal": 1, "a_colour": 2}
GRID_EXTENT = 12.0  # metres of grid drawn around the camera target
GRID_MAJOR = 2.0  # metres between major lines (the grid shifts by multiples of this)


class GLRenderer:
    """GL resources for one context: programs and buffers for the floor, figure and overlays.

    Create it inside ``initializeGL`` (the context must be current); it raises
    ``RuntimeError`` with a readable reason if the context cannot run it.
    """

    def __init__(self, grid_extent: float = GRID_EXTENT):
        from OpenGL import GL

        self.GL = GL
        version = GL.glGetString(GL.GL_VERSION)
        if not version:
            raise RuntimeError("no current OpenGL context")
        self.version_string = version.decode(errors="replace")
        self.renderer_string = (GL.glGetString(GL.GL_RENDERER) or b"?").decode(errors="replace")
        major, minor = _parse_version(self.version_string)
        if (major, minor) < (2, 1):
            raise RuntimeError(f"OpenGL 2.1 or newer is needed, this context is {self.version_string}")
        self.glsl = 330 if (major, minor) >= (3, 3) else 120
        self.vao = None
        if major >= 3:
            self.vao = GL.glGenVertexArrays(1)
            GL.glBindVertexArray(self.vao)
        self.progs = {
            "figure": self._program(shader("figure.vert"), shader("figure.frag")),
            "floor": self._program(shader("floor.vert"), shader("colour.frag")),
            "lines": self._program(shader("lines.vert"), shader("colour.frag")),
            "shadow": self._program(shader("shadow.vert"), shader("shadow.frag")),
            "overlay": self._program(shader("overlay.vert"), shader("overlay.frag")),
        }
        self._uniforms = {}
        (self.figure_vbo, self.figure_ibo, self.floor_vbo, self.lines_vbo,
         self.shadow_vbo, self.overlay_vbo) = GL.glGenBuffers(6)
        self._static = {}
        for name, vbo, data in (("floor", self.floor_vbo, floor_fill()),
                                ("lines", self.lines_vbo, floor_lines(grid_extent, 0.5, int(GRID_MAJOR / 0.5))),
                                ("shadow", self.shadow_vbo, disc())):
            GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vbo)
            GL.glBufferData(GL.GL_ARRAY_BUFFER, data.nbytes, data, GL.GL_STATIC_DRAW)
            self._static[name] = len(data)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)
        self.grid_extent = grid_extent
        self.label_texture = GL.glGenTextures(1)
        self.label_size = None  # (w, h) device pixels of the uploaded label, None when no label
        self.n_indices = 0
        self._index_key = None
        if self.vao is not None:
            GL.glBindVertexArray(0)

    # -- setup -------------------------------------------------------------
    def _program(self, vs_src: str, fs_src: str) -> int:
        GL = self.GL
        vs_head, fs_head = _HEADERS[self.glsl]
        prog = GL.glCreateProgram()
        shaders = []
        for kind, head, src in ((GL.GL_VERTEX_SHADER, vs_head, vs_src), (GL.GL_FRAGMENT_SHADER, fs_head, fs_src)):
            sh = GL.glCreateShader(kind)
            GL.glShaderSource(sh, head + src)
            GL.glCompileShader(sh)
            if not GL.glGetShaderiv(sh, GL.GL_COMPILE_STATUS):
                log = GL.glGetShaderInfoLog(sh)
                raise RuntimeError(f"shader compile failed (GLSL {self.glsl}): {_text(log)}")
            GL.glAttachShader(prog, sh)
            shaders.append(sh)
        for name, loc in ATTRIBUTES.items():
            GL.glBindAttribLocation(prog, loc, name)
        GL.glLinkProgram(prog)
        if not GL.glGetProgramiv(prog, GL.GL_LINK_STATUS):
            raise RuntimeError(f"shader link failed: {_text(GL.glGetProgramInfoLog(prog))}")
        for sh in shaders:
            GL.glDetachShader(prog, sh)
            GL.glDeleteShader(sh)
        return prog

    def _use(self, name: str) -> int:
        prog = self.progs[name]
        self.GL.glUseProgram(prog)
        return prog

    def _u(self, prog: int, name: str) -> int:
        key = (prog, name)
        loc = self._uniforms.get(key)
        if loc is None:
            loc = self._uniforms[key] = self.GL.glGetUniformLocation(prog, name)
        return loc

    def delete(self) -> None:
        """Free the GL objects (context must be current)."""
        GL = self.GL
        GL.glDeleteBuffers(6, [self.figure_vbo, self.figure_ibo, self.floor_vbo, self.lines_vbo,
                               self.shadow_vbo, self.overlay_vbo])
        GL.glDeleteTextures([self.label_texture])
        for prog in self.progs.values():
            GL.glDeleteProgram(prog)
        if self.vao is not None:
            GL.glDeleteVertexArrays(1, [self.vao])

    # -- drawing -------------------------------------------------------------
    def begin(self, background) -> None:
        GL = self.GL
        if self.vao is not None:
            GL.glBindVertexArray(self.vao)
        GL.glDisable(GL.GL_SCISSOR_TEST)
        GL.glDisable(GL.GL_STENCIL_TEST)
        GL.glColorMask(GL.GL_TRUE, GL.GL_TRUE, GL.GL_TRUE, GL.GL_TRUE)
        GL.glDepthMask(GL.GL_TRUE)
        GL.glClearColor(*background, 1.0)
        GL.glClearDepth(1.0)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        GL.glDisable(GL.GL_BLEND)
        GL.glDisable(GL.GL_CULL_FACE)
        GL.glDepthFunc(GL.GL_LESS)

    def end(self) -> None:
        """Leave the state clean for Qt (and QPainter) after our drawing."""
        GL = self.GL
        GL.glUseProgram(0)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)
        GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
        for loc in ATTRIBUTES.values():
            GL.glDisableVertexAttribArray(loc)
        if self.vao is not None:
            GL.glBindVertexArray(0)
        GL.glDisable(GL.GL_DEPTH_TEST)
        GL.glDisable(GL.GL_BLEND)
        GL.glDisable(GL.GL_SCISSOR_TEST)

    def _attrib4(self, vbo: int) -> None:
        GL = self.GL
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vbo)
        GL.glEnableVertexAttribArray(0)
        GL.glVertexAttribPointer(0, 4, GL.GL_FLOAT, GL.GL_FALSE, 16, ctypes.c_void_p(0))
        GL.glDisableVertexAttribArray(1)
        GL.glDisableVertexAttribArray(2)

    def draw_floor(self, mvp, centre_xz, extent, background, floor_colour, shadow) -> None:
        """Floor fill, grid and the blob shadow ``(x, z, radius)`` (radius 0: none)."""
        GL = self.GL
        m = mvp.astype(np.float32)
        cx, cz = float(centre_xz[0]), float(centre_xz[1])
        # The fill is drawn without depth: it is the back of the scene.
        GL.glDisable(GL.GL_DEPTH_TEST)
        prog = self._use("floor")
        GL.glUniformMatrix4fv(self._u(prog, "u_mvp"), 1, GL.GL_TRUE, m)
        GL.glUniform2f(self._u(prog, "u_centre"), cx, cz)
        GL.glUniform1f(self._u(prog, "u_extent"), extent)
        GL.glUniform3f(self._u(prog, "u_background"), *background)
        GL.glUniform3f(self._u(prog, "u_floor"), *floor_colour)
        self._attrib4(self.floor_vbo)
        GL.glDrawArrays(GL.GL_TRIANGLES, 0, self._static["floor"])

        prog = self._use("lines")
        GL.glUniformMatrix4fv(self._u(prog, "u_mvp"), 1, GL.GL_TRUE, m)
        GL.glUniform2f(self._u(prog, "u_offset"), round(cx / GRID_MAJOR) * GRID_MAJOR, round(cz / GRID_MAJOR) * GRID_MAJOR)
        GL.glUniform2f(self._u(prog, "u_centre"), cx, cz)
        GL.glUniform1f(self._u(prog, "u_extent"), min(extent, self.grid_extent))
        GL.glUniform3f(self._u(prog, "u_background"), *background)
        self._attrib4(self.lines_vbo)
        GL.glDrawArrays(GL.GL_LINES, 0, self._static["lines"])

        if shadow[2] > 0:
            prog = self._use("shadow")
            GL.glUniformMatrix4fv(self._u(prog, "u_mvp"), 1, GL.GL_TRUE, m)
            GL.glUniform3f(self._u(prog, "u_shadow"), *shadow)
            self._attrib4(self.shadow_vbo)
            GL.glEnable(GL.GL_BLEND)
            # Keep the framebuffer opaque: Qt composes the widget with its alpha.
            GL.glBlendFuncSeparate(GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA, GL.GL_ZERO, GL.GL_ONE)
            GL.glDrawArrays(GL.GL_TRIANGLE_FAN, 0, self._static["shadow"])
            GL.glDisable(GL.GL_BLEND)
        GL.glEnable(GL.GL_DEPTH_TEST)

    def draw_figure(self, mvp, view, vertices: np.ndarray, indices: np.ndarray, tint=(1.0, 1.0, 1.0)) -> None:
        """One draw call for the whole figure: ``vertices (V, 9)`` float32, ``indices`` uint32."""
        GL = self.GL
        GL.glEnable(GL.GL_DEPTH_TEST)
        prog = self._use("figure")
        GL.glUniformMatrix4fv(self._u(prog, "u_mvp"), 1, GL.GL_TRUE, mvp.astype(np.float32))
        GL.glUniformMatrix4fv(self._u(prog, "u_view"), 1, GL.GL_TRUE, view.astype(np.float32))
        up = view[:3, :3] @ np.array([0.0, 1.0, 0.0])
        GL.glUniform3f(self._u(prog, "u_up_view"), *up)
        GL.glUniform3f(self._u(prog, "u_tint"), *tint)
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, self.figure_ibo)
        if self._index_key is not indices:
            GL.glBufferData(GL.GL_ELEMENT_ARRAY_BUFFER, indices.nbytes, indices, GL.GL_STATIC_DRAW)
            self._index_key = indices
            self.n_indices = len(indices)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.figure_vbo)
        # Fresh storage every frame ("orphaning"): updating the storage the last
        # frame still reads would make the driver finish that frame first.
        GL.glBufferData(GL.GL_ARRAY_BUFFER, vertices.nbytes, vertices, GL.GL_STREAM_DRAW)
        for i in range(3):
            GL.glEnableVertexAttribArray(i)
            GL.glVertexAttribPointer(i, 3, GL.GL_FLOAT, GL.GL_FALSE, 36, ctypes.c_void_p(12 * i))
        GL.glDrawElements(GL.GL_TRIANGLES, self.n_indices, GL.GL_UNSIGNED_INT, ctypes.c_void_p(0))
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, 0)

    def draw_border(self, fb_width: int, fb_height: int, width: int, colour) -> None:
        """A ``width``-pixel frame around the framebuffer (scissored clears: no shading cost)."""
        GL = self.GL
        GL.glEnable(GL.GL_SCISSOR_TEST)
        GL.glClearColor(*colour, 1.0)
        for x, y, w, h in ((0, 0, fb_width, width), (0, fb_height - width, fb_width, width),
                           (0, 0, width, fb_height), (fb_width - width, 0, width, fb_height)):
            GL.glScissor(x, y, w, h)
            GL.glClear(GL.GL_COLOR_BUFFER_BIT)
        GL.glDisable(GL.GL_SCISSOR_TEST)

    def set_label_image(self, rgba: np.ndarray | None) -> None:
        """Upload the label picture ``(h, w, 4)`` uint8 premultiplied RGBA, top row first (None: no label)."""
        GL = self.GL
        if rgba is None:
            self.label_size = None
            return
        h, w = rgba.shape[:2]
        GL.glBindTexture(GL.GL_TEXTURE_2D, self.label_texture)
        GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 1)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MIN_FILTER, GL.GL_NEAREST)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAG_FILTER, GL.GL_NEAREST)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_WRAP_S, GL.GL_CLAMP_TO_EDGE)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_WRAP_T, GL.GL_CLAMP_TO_EDGE)
        GL.glTexImage2D(GL.GL_TEXTURE_2D, 0, GL.GL_RGBA, w, h, 0, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE,
                        np.ascontiguousarray(rgba[::-1]))
        # GL's default again: QPainter's glyph uploads assume it (left at 1, the names were sheared)
        GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 4)
        GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
        self.label_size = (w, h)

    def draw_label(self, fb_width: int, fb_height: int, x: int, y: int) -> None:
        """Draw the uploaded label with its top-left corner at framebuffer pixel (x, y) from the top."""
        if self.label_size is None:
            return
        GL = self.GL
        w, h = self.label_size
        x0, x1 = 2.0 * x / fb_width - 1.0, 2.0 * (x + w) / fb_width - 1.0
        y0, y1 = 1.0 - 2.0 * (y + h) / fb_height, 1.0 - 2.0 * y / fb_height
        quad = np.array([[x0, y0, 0, 0], [x1, y0, 1, 0], [x0, y1, 0, 1], [x1, y1, 1, 1]], dtype=np.float32)
        GL.glDisable(GL.GL_DEPTH_TEST)
        prog = self._use("overlay")
        GL.glActiveTexture(GL.GL_TEXTURE0)
        GL.glBindTexture(GL.GL_TEXTURE_2D, self.label_texture)
        GL.glUniform1i(self._u(prog, "u_texture"), 0)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.overlay_vbo)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, quad.nbytes, quad, GL.GL_STREAM_DRAW)
        self._attrib4(self.overlay_vbo)
        GL.glEnable(GL.GL_BLEND)
        GL.glBlendFuncSeparate(GL.GL_ONE, GL.GL_ONE_MINUS_SRC_ALPHA, GL.GL_ZERO, GL.GL_ONE)
        GL.glDrawArrays(GL.GL_TRIANGLE_STRIP, 0, 4)
        GL.glDisable(GL.GL_BLEND)
        GL.glBindTexture(GL.GL_TEXTURE_2D, 0)


def _parse_version(text: str) -> tuple[int, int]:
    import re

    m = re.search(r"(\d+)\.(\d+)", text)
    return (int(m.group(1)), int(m.group(2))) if m else (0, 0)


def _text(log) -> str:
    if isinstance(log, bytes):
        log = log.decode(errors="replace")
    return " ".join(str(log).split())[:400]
