#!/usr/bin/env bash
# Furitsuke on a fresh Debian/Ubuntu machine (Python 3.10+), in one command:
#
#   ./setup.sh start [ARGS...]   install what is missing, then start the editor on the demo
#   ./setup.sh test  [ARGS...]   install what is missing, then run the whole test suite (what .ci/run runs)
#
# "What is missing": the system packages Qt, OpenGL and audio need (apt; sudo is
# asked for when not root), then a virtual environment in .venv with Furitsuke
# installed into it (editable). Run again at any time: what is there is kept.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
what="${1:-start}"
shift || true
case "$what" in start|test) ;; *) echo "usage: ./setup.sh start|test [ARGS...]" >&2; exit 2 ;; esac

# Qt's xcb platform plugin, Mesa's OpenGL, PortAudio and libsndfile; Xvfb/xauth to run the tests without a screen;
# PulseAudio for the test that records what the editor plays.
APT_PACKAGES=(
    libgl1 libgl1-mesa-dri libegl1 libopengl0 libglx-mesa0
    libxkbcommon-x11-0 libxcb-icccm4 libxcb-image0 libxcb-keysyms1 libxcb-randr0
    libxcb-render-util0 libxcb-shape0 libxcb-xinerama0 libxcb-xkb1 libxcb-cursor0
    libfontconfig1 libdbus-1-3 fonts-noto-cjk
    libportaudio2 libsndfile1
)
if [ "$what" = test ]; then
    APT_PACKAGES+=(xvfb xauth pulseaudio pulseaudio-utils)
    # ffmpeg: the song decoder's fallback for what libsndfile cannot read (AAC, a cut-off FLAC);
    # without it those tests skip and the fallback goes untested.
    APT_PACKAGES+=(ffmpeg)
    # Readers we did not write, for the export tests: Blender's glTF importer (about 35 s to
    # install, the test about 5 s). The test runs Blender with the venv's Python first on PATH:
    # Blender 3.4's importer uses np.bool, gone from Debian's numpy 1.24.
    APT_PACKAGES+=(blender python3-numpy)
fi

missing=()
if command -v dpkg >/dev/null 2>&1; then
    for pkg in "${APT_PACKAGES[@]}"; do
        dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
    done
fi
# node + npm run three.js's MMD parser and player (r160) and Khronos's glTF validator (tests/package.json).
if [ "$what" = test ] && ! command -v npm >/dev/null 2>&1; then missing+=("nodejs" "npm"); fi
# Debian's system Python needs python3-venv for "python3 -m venv" (a pyenv or python.org build has it).
python3 -c "import ensurepip, venv" >/dev/null 2>&1 || missing+=("python3-venv")
if [ "${#missing[@]}" -gt 0 ]; then
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then
        if ! command -v sudo >/dev/null 2>&1; then
            echo "setup: these system packages are missing; install them as root, then run this again:" >&2
            echo "  apt-get install -y ${missing[*]}" >&2
            exit 1
        fi
        SUDO="sudo"
        echo "setup: installing system packages (sudo will ask for your password): ${missing[*]}"
    else
        echo "setup: installing system packages: ${missing[*]}"
    fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if [ ! -x .venv/bin/python ]; then
    echo "setup: making the virtual environment .venv"
    python3 -m venv .venv
fi
. .venv/bin/activate
export PIP_DISABLE_PIP_VERSION_CHECK=1

# The Python packages are installed again only when pyproject.toml (or the extras asked for) changed
# since the last install, or the install is gone: a stamp in .venv holds what was installed.
extras="$([ "$what" = test ] && echo '[test]' || echo '')"
stamp=".venv/furitsuke-install${extras:+-test}.stamp"
want="$(sha256sum < pyproject.toml | cut -d' ' -f1) $extras $(python -c 'import sys; print(sys.version.split()[0])')"
have="$(cat "$stamp" 2>/dev/null || true)"
if [ "$have" != "$want" ] || ! python -c "import importlib.metadata as m; m.version('furitsuke')" >/dev/null 2>&1; then
    if [ -z "$have" ]; then
        echo "setup: installing Furitsuke and its Python packages into .venv (the first time takes a few minutes)"
    else
        echo "setup: pyproject.toml changed since the last install: installing again"
    fi
    # pip's own lines (what it collects, builds and installs), without the ones for what is already there
    set +e
    pip install -e ".$extras" 2>&1 | grep --line-buffered -v -e '^Requirement already satisfied' -e '^  Using cached'
    rc=${PIPESTATUS[0]}
    set -e
    [ "$rc" -eq 0 ] || { echo "setup: pip install failed (exit $rc, see above)" >&2; exit 1; }
    echo "$want" > "$stamp"
fi
if [ "$what" = test ]; then
    # The npm readers, pinned by tests/package-lock.json, installed again when the lock file changed.
    lock="$(sha256sum tests/package-lock.json | cut -d' ' -f1)"
    if [ "$(cat tests/node_modules/.furitsuke-lock 2>/dev/null || true)" != "$lock" ]; then
        echo "setup: installing the npm readers the export tests use (tests/package.json)"
        (cd tests && npm ci --no-audit --no-fund --loglevel=error)
        echo "$lock" > tests/node_modules/.furitsuke-lock
    fi
    exec xvfb-run -a -s "-screen 0 1600x1000x24" python -m pytest -n 2 "$@"
fi
exec furitsuke --demo "$@"
