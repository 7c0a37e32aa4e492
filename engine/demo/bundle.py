"""The built-in demo: a synthesised song and a library of procedural moves.

``ensure_demo()`` makes them once in the user's data folder (see
:mod:`engine.paths`) and is instant afterwards:

- ``demo/demo_song.wav``: the song of :mod:`engine.demo.synth` (44.1 kHz, 16-bit);
- ``demo/moves/*.bvh``: the takes of :mod:`engine.demo.moves`, written as
  ordinary BVH files;
- ``demo/demo.sqlite``: those files imported through ``Library.import_paths``
  exactly as a user's own BVH folder would be (mirrored copies included).

A stamp file (``demo/demo.json``) written last records the demo version; a
missing file or another version means the demo is rebuilt from scratch.

``load_song()`` opens the demo song with its true beats (the synthesiser's
grid) instead of tracking them, so a first start does not wait for the beat
tracker (and its compilation); ``first_dance()`` is the dance the demo opens
with, generated from the demo's own library.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from engine.demo import moves as demo_moves
from engine.demo import synth
from engine.paths import user_data_dir
from engine.progress import NULL, Progress
from engine.atomic import replacing
from engine.hashing import file_sha256
from engine.messages import message_from_json, message_to_json, msg

# Bump whenever the song, the moves or the way they are imported change.
DEMO_VERSION = "1"

SONG_NAME = "demo_song.wav"
LIBRARY_NAME = "demo.sqlite"
MOVES_DIR = "moves"
STAMP_NAME = "demo.json"

# The demo song's true grid, for callers that want to skip beat tracking.
SONG_BPM = synth.BPM
SONG_FIRST_DOWNBEAT = synth.FIRST_DOWNBEAT
MOVES_BPM = demo_moves.BPM

_LOCK_STALE_SECONDS = 120.0


@dataclass(frozen=True)
class DemoPaths:
    song_path: Path
    library_path: Path
    moves_dir: Path


def demo_folder(data_dir=None) -> Path:
    base = Path(data_dir) if data_dir is not None else user_data_dir()
    return base / "demo"


def _paths(folder: Path) -> DemoPaths:
    return DemoPaths(folder / SONG_NAME, folder / LIBRARY_NAME, folder / MOVES_DIR)


def _expected_moves() -> list[str]:
    return [f"{m.name}.bvh" for m in demo_moves.MOVES]


def is_current(folder: Path) -> bool:
    """True when ``folder`` holds a complete demo of this version."""
    paths = _paths(folder)
    try:
        stamp = json.loads((folder / STAMP_NAME).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    if stamp.get("format") != "furitsuke-demo" or stamp.get("version") != DEMO_VERSION:
        return False
    if not (paths.song_path.is_file() and paths.library_path.is_file()):
        return False
    if not all((paths.moves_dir / name).is_file() for name in _expected_moves()):
        return False
    # A damaged demo (a disk error, a user's experiment) is rebuilt, not reported forever.
    if stamp.get("song_sha256") != _sha256(paths.song_path):
        return False
    return _library_holds(paths.library_path, stamp.get("segments"))


def _sha256(path: Path) -> str | None:
    try:
        return file_sha256(path)
    except OSError:
        return None


def _library_holds(path: Path, n_segments) -> bool:
    from engine.errors import FuritsukeError
    from engine.library.store import Library

    try:
        with Library.open(path) as lib:
            return len(lib) == n_segments
    except (FuritsukeError, OSError):
        return False


def ensure_demo(data_dir=None, progress: Optional[Progress] = None, song_cache_dir=None,
                aside: bool = False) -> DemoPaths:
    """The demo song and library, built on first use (a few seconds), then instant.

    ``data_dir`` defaults to the user's data folder. Two processes starting at
    once do not both build: the second waits for the first. ``song_cache_dir``:
    while the moves are built and imported, the song is analysed into that
    song cache by a second process (the other core), so ``load_song`` then
    finds it there. ``aside``: the build itself runs in another process (its
    progress reported here): the editor's own process, building its window
    meanwhile, does not share its interpreter with the build; where no Python
    can be started, or that build fails, it is built here.
    """
    progress = progress or NULL
    folder = demo_folder(data_dir)
    if is_current(folder):
        return _paths(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if aside and _build_aside(folder, progress, song_cache_dir) and is_current(folder):
        return _paths(folder)
    lock = folder / ".building"
    while True:
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                age = time.time() - lock.stat().st_mtime
            except FileNotFoundError:
                continue
            if age > _LOCK_STALE_SECONDS:  # a build that died; take over
                lock.unlink(missing_ok=True)
                continue
            time.sleep(0.2)
            progress.check()
            if is_current(folder):
                return _paths(folder)
            continue
        os.write(fd, str(os.getpid()).encode())
        os.close(fd)
        break
    try:
        if not is_current(folder):
            _build(folder, progress, song_cache_dir)
    finally:
        lock.unlink(missing_ok=True)
    return _paths(folder)


def song_beats() -> tuple[np.ndarray, float]:
    """The demo song's beat times (seconds) and tempo, as synthesised."""
    beats = SONG_FIRST_DOWNBEAT + np.arange(synth.N_BARS * 4 + 1) * (60.0 / SONG_BPM)
    return beats, float(SONG_BPM)


def load_song(paths: DemoPaths, cache_dir=None, progress: Optional[Progress] = None):
    """The demo's ``Song``, analysed on its known beats (cached like any song)."""
    from engine.music.song import Song

    return Song.load(paths.song_path, cache_dir=cache_dir, progress=progress, known_beats=song_beats())


def first_dance(library, song, *, music_weight: float, fps: float, progress: Optional[Progress] = None,
                cache_dir=None):
    """The dance the demo opens with: every bar generated (nothing locked).

    With ``cache_dir`` it is kept there and reused while the library (its
    revision), the song and its beats, the settings and the engine's source
    are the same: a start after the first does not generate it again."""
    from engine.dance.compose import generate

    path = None if cache_dir is None else _first_dance_path(cache_dir, library, song, music_weight, fps)
    if path is not None and path.is_file():
        try:
            return _read_dance(path)
        except Exception:  # cut short, or written by another version: generate it again
            pass
    dance = generate(library, song, {}, music_weight=music_weight, fps=fps, progress=progress)
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with replacing(path, suffix=".npz") as tmp:
                _write_dance(tmp, dance)
        except (OSError, ValueError):  # a cache that cannot be written costs the next start a few seconds
            pass
    return dance


_DANCE_ARRAYS = ("assignments", "locked", "bar_start_frames", "join_costs")
_DANCE_NUMBERS = ("fps", "total_cost", "music_weight")


def _write_dance(path: Path, dance) -> None:
    """A canonical dance as arrays and numbers (an .npz, no pickled objects)."""
    import dataclasses

    from engine.motion.skeleton import CANONICAL

    names = {f.name for f in dataclasses.fields(dance)}
    if dance.motion.skeleton is not CANONICAL or names != {"motion", *_DANCE_ARRAYS, *_DANCE_NUMBERS}:
        raise ValueError("not a dance this cache knows how to keep")
    meta = {k: float(getattr(dance, k)) for k in _DANCE_NUMBERS} | {"motion_fps": float(dance.motion.fps)}
    np.savez(path, root_pos=dance.motion.root_pos, local_rot=dance.motion.local_rot,
             meta=np.array(json.dumps(meta)), **{k: np.asarray(getattr(dance, k)) for k in _DANCE_ARRAYS})


def _read_dance(path: Path):
    from engine.dance.compose import Dance
    from engine.motion.skeleton import CANONICAL, Motion

    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        motion = Motion(CANONICAL, z["root_pos"], z["local_rot"], meta["motion_fps"])
        return Dance(motion=motion, **{k: z[k] for k in _DANCE_ARRAYS}, **{k: meta[k] for k in _DANCE_NUMBERS})


def _engine_source_digest() -> str:
    """Hash of the engine's Python sources ("" when frozen without them)."""
    h = hashlib.sha256()
    try:
        for f in sorted(Path(__file__).resolve().parent.rglob("*.py")):
            h.update(f.read_bytes())
    except OSError:
        return ""
    return h.hexdigest()


def _first_dance_path(cache_dir, library, song, music_weight, fps) -> Path:
    key = {
        "library": library.revision, "library_path": str(library.path), "song": song.sha256,
        "beats": hashlib.sha256(np.asarray(song.beats, dtype=np.float64).tobytes()
                                + np.asarray(song.bar_beats, dtype=np.int64).tobytes()).hexdigest(),
        "music_weight": float(music_weight), "fps": float(fps), "engine": _engine_source_digest(),
    }
    name = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:40]
    return Path(cache_dir) / "demo_dance" / f"{name}.npz"


def _clear(folder: Path) -> None:
    paths = _paths(folder)
    (folder / STAMP_NAME).unlink(missing_ok=True)
    for suffix in ("", "-wal", "-shm", "-journal", ".sources.json"):  # .sources.json: the library's manifest
        Path(str(paths.library_path) + suffix).unlink(missing_ok=True)
    paths.song_path.unlink(missing_ok=True)
    if paths.moves_dir.exists():
        shutil.rmtree(paths.moves_dir)


def _build(folder: Path, progress: Progress, song_cache_dir=None) -> None:
    paths = _paths(folder)
    _clear(folder)
    # The song is rendered (and analysed into the song cache) by another process
    # while the moves are made here: the two take about as long. Where no process
    # can be started (a frozen build) or it fails, the song is made here.
    song = _make_song_aside(paths.song_path, song_cache_dir)
    if song is None:
        _make_song_here(paths, progress)
    try:
        n_segments = _build_moves(paths, progress)
        if song is not None:
            while song.poll() is None:
                progress.check()
                time.sleep(0.05)
            if song.returncode != 0 or not paths.song_path.is_file():
                _make_song_here(paths, progress)  # only the analysis in the cache is lost: Load analyses it
    finally:
        if song is not None and song.poll() is None:
            song.kill()
            song.wait()
    _write_stamp(folder, paths, n_segments)
    progress.update(1.0, msg("progress.demo_ready", "demo ready"))


def _make_song_here(paths: DemoPaths, progress: Progress) -> None:
    progress.update(0.0, msg("progress.demo_song", "making the demo song"))
    synth.write_demo_song(paths.song_path)


def _python_child(code: str, *args, stdout=None):
    """``python -c code args`` with this engine importable, or None where there is no
    Python to start (a frozen build)."""
    import subprocess
    import sys

    if getattr(sys, "frozen", False):
        return None
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(Path(__file__).resolve().parents[2])] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    try:
        return subprocess.Popen([sys.executable, "-c", code, *map(str, args)], env=env, stdin=subprocess.DEVNULL,
                                stdout=stdout if stdout is not None else subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
    except OSError:
        return None


def _build_aside(folder: Path, progress: Progress, song_cache_dir) -> bool:
    """Build the demo in ``folder`` in a child process, its progress reported on
    ``progress`` (a cancel stops it); True when it finished without error."""
    import subprocess

    code = "import sys; from engine.demo import bundle; bundle._build_main(sys.argv[1], sys.argv[2])"
    child = _python_child(code, folder.parent, "" if song_cache_dir is None else song_cache_dir,
                          stdout=subprocess.PIPE)
    if child is None:
        return False
    try:
        for line in child.stdout:  # one JSON line per update: [fraction, message]
            try:
                fraction, message = json.loads(line)
            except ValueError:
                continue
            progress.update(float(fraction), message_from_json(message))
        return child.wait() == 0
    finally:
        if child.poll() is None:  # cancelled: stop it, and free the demo it was building
            child.kill()
            child.wait()
            lock = folder / ".building"
            try:
                if lock.read_text().strip() == str(child.pid):
                    lock.unlink()
            except OSError:
                pass
        child.stdout.close()


def _build_main(data_dir: str, song_cache_dir: str) -> None:
    """The child of :func:`_build_aside`: builds, writing each progress update as a line."""
    import sys

    def report(fraction, message):
        sys.stdout.write(json.dumps([fraction, message_to_json(message)], default=str) + "\n")
        sys.stdout.flush()

    ensure_demo(data_dir, progress=Progress(report), song_cache_dir=song_cache_dir or None)


def _make_song_aside(song_path: Path, cache_dir):
    """Start rendering the demo song to ``song_path`` in another process, and then
    (with a ``cache_dir``) analysing it into that song cache; None where there is
    no Python to start (a frozen build)."""
    code = "import sys; from engine.demo import bundle; bundle._song_main(sys.argv[1], sys.argv[2])"
    return _python_child(code, song_path, "" if cache_dir is None else cache_dir)


def _song_main(song_path: str, cache_dir: str) -> None:
    synth.write_demo_song(song_path)
    if cache_dir:
        load_song(_paths(Path(song_path).parent), cache_dir=cache_dir)


def _build_moves(paths: DemoPaths, progress: Progress) -> int:
    """Make the demo's moves as BVH files and import them; the library's segment count."""
    from engine.formats.bvh import write_bvh
    from engine.library.store import Library

    progress.update(0.15, msg("progress.demo_moves", "making the demo moves"))
    paths.moves_dir.mkdir(parents=True, exist_ok=True)
    n = len(demo_moves.MOVES)
    for i, move in enumerate(demo_moves.MOVES):
        motion = demo_moves.build_motion(move)
        # Centimetres, like most BVH files in the wild.
        write_bvh(paths.moves_dir / f"{move.name}.bvh", motion, scale=100.0)
        progress.update(0.15 + 0.25 * (i + 1) / n, msg("progress.demo_move", "made move {name}", name=move.name))

    with Library.open(paths.library_path) as lib:
        report = lib.import_paths(
            [paths.moves_dir], bpm=MOVES_BPM, first_beat=demo_moves.FIRST_BEAT, mirror=True, progress=progress.sub(0.4, 0.98)
        )
        n_segments = len(lib)
    if report.refused:
        path, reason = report.refused[0]
        raise RuntimeError(f"demo move {path} was refused by the library: {reason}")
    return n_segments


def _write_stamp(folder: Path, paths: DemoPaths, n_segments: int) -> None:
    """The mark of a complete demo (``is_current``), written last."""
    stamp = {
        "format": "furitsuke-demo",
        "version": DEMO_VERSION,
        "song": {"bpm": SONG_BPM, "first_downbeat": SONG_FIRST_DOWNBEAT, "bars": synth.N_BARS},
        "moves": [m.name for m in demo_moves.MOVES],
        "song_sha256": _sha256(paths.song_path),
        "segments": n_segments,
    }
    with replacing(folder / STAMP_NAME) as tmp:
        tmp.write_text(json.dumps(stamp, indent=2), encoding="utf-8")
