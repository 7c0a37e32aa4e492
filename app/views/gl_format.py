"""The OpenGL surface format, in a module that imports only Qt: the start-up
sets it before the QApplication exists, long before numpy and PyOpenGL load."""
from __future__ import annotations


def surface_format():
    """The one ``QSurfaceFormat`` every skeleton view uses (3.3 core, depth 24, no stencil, no MSAA).

    Call ``QSurfaceFormat.setDefaultFormat(surface_format())`` before the
    ``QApplication`` is created so every GL widget in the window agrees; each
    ``SkeletonView`` also sets it on itself.
    """
    from PySide6.QtGui import QSurfaceFormat

    fmt = QSurfaceFormat()
    fmt.setRenderableType(QSurfaceFormat.OpenGL)
    fmt.setVersion(3, 3)
    fmt.setProfile(QSurfaceFormat.CoreProfile)
    fmt.setDepthBufferSize(24)
    fmt.setStencilBufferSize(0)  # overlays are drawn with GL, not QPainter: no stencil needed
    # Multisampling costs about 4x fragment work on llvmpipe; the grid is
    # anti-aliased in its shader instead.
    fmt.setSamples(0)
    fmt.setSwapInterval(0)
    return fmt
