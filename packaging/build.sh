#!/usr/bin/env bash
# Build the one-folder program: dist/furitsuke/furitsuke.
# Run from anywhere; needs the project installed (pip install -e '.[package]').
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
PYTHON="${PYTHON:-python3}"
"$PYTHON" -m PyInstaller --version >/dev/null 2>&1 || {
    echo "build.sh: PyInstaller is missing: pip install -e '.[package]'" >&2; exit 1; }
"$PYTHON" -m PyInstaller --noconfirm --clean --log-level WARN \
    --distpath "$ROOT/dist" --workpath "$ROOT/build/pyinstaller" "$ROOT/packaging/furitsuke.spec"
echo "built $ROOT/dist/furitsuke ($(du -sh "$ROOT/dist/furitsuke" | cut -f1))"
