#!/usr/bin/env bash
# Wrap dist/furitsuke (from packaging/build.sh) into dist/furitsuke_<version>_<arch>.deb.
#
# The package installs the program to /opt/furitsuke, a /usr/bin/furitsuke
# symlink, a .desktop entry and hicolor icons. Install: sudo dpkg -i <deb>;
# remove: sudo dpkg -r furitsuke.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DIST="$ROOT/dist"
APP="$DIST/furitsuke"
[ -x "$APP/furitsuke" ] || { echo "build_deb.sh: $APP/furitsuke missing; run packaging/build.sh first" >&2; exit 1; }
command -v dpkg-deb >/dev/null || { echo "build_deb.sh: dpkg-deb not found" >&2; exit 1; }

VERSION="$(sed -n 's/^__version__ *= *"\(.*\)"/\1/p' "$ROOT/engine/__init__.py" | head -1)"
ARCH="$(dpkg --print-architecture)"
STAGE="$(mktemp -d)"
trap 'rm -rf "$STAGE"' EXIT

mkdir -p "$STAGE/opt" "$STAGE/usr/bin" "$STAGE/usr/share/applications" "$STAGE/DEBIAN"
cp -a "$APP" "$STAGE/opt/furitsuke"
ln -s /opt/furitsuke/furitsuke "$STAGE/usr/bin/furitsuke"
install -m 0644 "$ROOT/packaging/furitsuke.desktop" "$STAGE/usr/share/applications/furitsuke.desktop"
for dir in "$ROOT"/app/resources/icons/*x*; do
    size="$(basename "$dir")"
    install -D -m 0644 "$dir/furitsuke.png" "$STAGE/usr/share/icons/hicolor/$size/apps/furitsuke.png"
done
install -D -m 0644 "$ROOT/app/resources/icons/furitsuke.svg" "$STAGE/usr/share/icons/hicolor/scalable/apps/furitsuke.svg"
find "$STAGE/opt" -type d -exec chmod 0755 {} +

SIZE_KB="$(du -sk "$STAGE" | cut -f1)"
cat > "$STAGE/DEBIAN/control" <<CONTROL
Package: furitsuke
Version: $VERSION
Section: graphics
Priority: optional
Architecture: $ARCH
Installed-Size: $SIZE_KB
Depends: libc6, libgl1, libegl1, libfontconfig1, libxkbcommon-x11-0, libxcb-cursor0, libxcb-icccm4, libxcb-keysyms1, libxcb-shape0, libxcb-xinerama0, libdbus-1-3
Recommends: libportaudio2
Maintainer: Furitsuke developers <furitsuke@example.org>
Homepage: https://example.org/furitsuke
Description: choreograph a 3D character's dance to any song from motion capture
 Furitsuke is a desktop editor: pick moves for the bars you care about by
 relevance-feedback search, and the program fills the other bars with
 motion-capture moves that join naturally and follow the music.
CONTROL
cat > "$STAGE/DEBIAN/postinst" <<'SCRIPT'
#!/bin/sh
set -e
if command -v update-desktop-database >/dev/null 2>&1; then update-desktop-database -q /usr/share/applications || true; fi
if command -v gtk-update-icon-cache >/dev/null 2>&1; then gtk-update-icon-cache -q -t /usr/share/icons/hicolor || true; fi
exit 0
SCRIPT
cp "$STAGE/DEBIAN/postinst" "$STAGE/DEBIAN/postrm"
chmod 0755 "$STAGE/DEBIAN/postinst" "$STAGE/DEBIAN/postrm"

OUT="$DIST/furitsuke_${VERSION}_${ARCH}.deb"
# gzip: several times faster to build than xz, and every dpkg can read it.
dpkg-deb --root-owner-group -Zgzip -z6 --build "$STAGE" "$OUT" >/dev/null
echo "built $OUT ($(du -h "$OUT" | cut -f1))"
