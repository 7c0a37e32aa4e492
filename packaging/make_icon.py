"""Render app/resources/icons/furitsuke.svg to the PNG (and .ico) icons the installers use.

    QT_QPA_PLATFORM=offscreen python packaging/make_icon.py

Writes app/resources/icons/furitsuke.png (256 px), app/resources/icons/<n>x<n>/furitsuke.png
for the freedesktop hicolor theme, and app/resources/icons/furitsuke.ico (Windows).
"""
from __future__ import annotations

import sys
from pathlib import Path

from PySide6.QtCore import Qt
from PySide6.QtGui import QGuiApplication, QImage, QPainter
from PySide6.QtSvg import QSvgRenderer

ROOT = Path(__file__).resolve().parents[1]
SIZES = (16, 32, 48, 64, 128, 256)


def render(svg: Path, size: int) -> QImage:
    renderer = QSvgRenderer(str(svg))
    if not renderer.isValid():
        raise SystemExit(f"{svg}: not a valid SVG")
    img = QImage(size, size, QImage.Format_ARGB32)
    img.fill(Qt.transparent)
    p = QPainter(img)
    p.setRenderHint(QPainter.Antialiasing)
    renderer.render(p)
    p.end()
    return img


def main() -> int:
    app = QGuiApplication.instance() or QGuiApplication(sys.argv[:1])  # noqa: F841 - needed for painting
    svg = ROOT / "app" / "resources" / "icons" / "furitsuke.svg"
    for size in SIZES:
        out = ROOT / "app" / "resources" / "icons" / f"{size}x{size}" / "furitsuke.png"
        out.parent.mkdir(parents=True, exist_ok=True)
        render(svg, size).save(str(out))
    render(svg, 256).save(str(ROOT / "app" / "resources" / "icons" / "furitsuke.png"))
    if not render(svg, 256).save(str(ROOT / "app" / "resources" / "icons" / "furitsuke.ico")):
        print("no ICO writer in this Qt; skipped furitsuke.ico", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
