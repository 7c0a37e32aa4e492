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
# Seed numba's cache (see packaging/furitsuke_main.py): run the built program
# once on the demo song so librosa's beat tracker ships compiled.
SEED_TMP="$(mktemp -d)"
trap 'rm -rf "$SEED_TMP"' EXIT
"$PYTHON" -c "import sys; from engine.demo import synth; synth.write_demo_song(sys.argv[1])" "$SEED_TMP/song.wav"
rm -rf "$ROOT/dist/furitsuke/_internal/numba_cache"
FURITSUKE_HOME="$SEED_TMP/home" FURITSUKE_NUMBA_CACHE="$ROOT/dist/furitsuke/_internal/numba_cache" \
    "$ROOT/dist/furitsuke/furitsuke" song analyze "$SEED_TMP/song.wav" --no-cache >/dev/null
echo "built $ROOT/dist/furitsuke ($(du -sh "$ROOT/dist/furitsuke" | cut -f1))"
