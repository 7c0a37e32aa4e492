"""Shared test settings.

Real data is read from one place: ``$FURITSUKE_DATA`` (default ``../shared/data``
next to the repository). Tests that need it use the ``data_dir`` fixture and
skip, saying why, when the folder is absent.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

# Property and fuzz tests: no per-example deadline (CI machines vary), a fixed
# example budget so the suite's time is predictable; FURITSUKE_FUZZ=long for
# a deeper local run.
settings.register_profile("ci", deadline=None, max_examples=60, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
# long: random examples every run (hypothesis prints how to replay a failure);
# the seeded fuzzers below draw a new seed too (see fuzz_seed).
FUZZ_LONG = os.environ.get("FURITSUKE_FUZZ") == "long"
settings.register_profile("long", deadline=None, max_examples=2000, derandomize=False, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("long" if FUZZ_LONG else "ci")


def fuzz_seed(env: str, default: int) -> int:
    """The seed of a seeded fuzz test: ``$<env>`` when set (to replay a run),
    else a fresh random one under ``FURITSUKE_FUZZ=long``, else ``default``
    (the same every CI run). Printed, so a failure can be replayed."""
    import random

    value = os.environ.get(env)
    seed = int(value) if value else (random.SystemRandom().randrange(1 << 30) if FUZZ_LONG else default)
    print(f"\n{env}={seed} replays this run")
    return seed

REPO = Path(__file__).resolve().parents[1]
# Every real BVH take in the data folder, relative to its motions/ folder.
REAL_BVH = [
    "bandai_namco/dataset-1_dance-short_normal_001.bvh",
    "cmu_cgspeed/05_20-mb.bvh",
    "cmu_cgspeed/05_20-daz.bvh",
    "cmu_cgspeed/94_01.bvh",
    "cmu_salsa_daz_scaled/60_01_scaled.bvh",
    "cmu_salsa_daz_scaled/61_01_scaled.bvh",
]
DATA_DIR = Path(os.environ.get("FURITSUKE_DATA", REPO.parent / "shared" / "data")).resolve()


# ---------------------------------------------------------------- real data only under the marker
# A test that opens, lists or hands a child process anything in DATA_DIR must carry
# ``@pytest.mark.realdata`` (so ``-m "not realdata"`` is a run on a fresh clone that really reads
# none of it); one that does without it fails, naming the first path it read. Python's audit hook
# sees every open(), os.listdir/os.scandir (Path.glob, iterdir) and subprocess start in the test's
# process, its fixtures' set-up included.
_DATA_PREFIX = str(DATA_DIR) + os.sep
_unmarked = {"test": None, "read": []}
_AUDITED = frozenset({"open", "os.listdir", "os.scandir", "subprocess.Popen"})


def _reads_real_data(event: str, args: tuple) -> str | None:
    if event == "subprocess.Popen":  # (executable, args, cwd, env): a child handed a path in DATA_DIR
        words = args[1] if isinstance(args[1], (list, tuple)) else [args[1]]
        return next((str(w) for w in words if isinstance(w, (str, os.PathLike)) and _DATA_PREFIX in str(w)
                     or str(w) == str(DATA_DIR)), None)
    path = args[0] if args else None
    if isinstance(path, (str, os.PathLike)):
        path = os.path.abspath(os.fspath(path))
        if path == str(DATA_DIR) or path.startswith(_DATA_PREFIX):
            return path
    return None


def _audit_real_data(event: str, args: tuple) -> None:
    if _unmarked["test"] is None or event not in _AUDITED:
        return
    try:
        path = _reads_real_data(event, args)
    except Exception:  # an audit hook must never break the call it watches
        return
    if path is not None:
        _unmarked["read"].append(f"{event} {path}")


sys.addaudithook(_audit_real_data)


def _watch_real_data(item):
    """Around one test phase: record what an unmarked test reads in DATA_DIR; fail it if anything."""
    if item.get_closest_marker("realdata") is not None:
        yield
        return
    _unmarked["test"], _unmarked["read"] = item.nodeid, []
    try:
        yield
    finally:
        _unmarked["test"] = None
    if _unmarked["read"]:
        pytest.fail(f"reads real data without @pytest.mark.realdata ({len(_unmarked['read'])} reads, "
                    f"the first: {_unmarked['read'][0]})", pytrace=False)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item):
    return (yield from _watch_real_data(item))


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item):
    return (yield from _watch_real_data(item))


def real_data_available() -> bool:
    return (DATA_DIR / "motions").is_dir() and (DATA_DIR / "music").is_dir()


@pytest.fixture(scope="session")
def data_dir() -> Path:
    if not real_data_available():
        pytest.skip(f"real data folder not found at {DATA_DIR} (set FURITSUKE_DATA to ../shared/data)")
    return DATA_DIR


@pytest.fixture(scope="session")
def motions_dir(data_dir) -> Path:
    return data_dir / "motions"


@pytest.fixture(scope="session")
def music_dir(data_dir) -> Path:
    return data_dir / "music"


@pytest.fixture(autouse=True, scope="session")
def _isolated_user_folders(tmp_path_factory):
    """Keep the suite out of the user's real cache and data folders (song cache, demo, settings)."""
    saved = {k: os.environ.get(k) for k in ("FURITSUKE_CACHE", "FURITSUKE_HOME")}
    base = tmp_path_factory.mktemp("user")
    os.environ.pop("FURITSUKE_CACHE", None)  # the cache then follows FURITSUKE_HOME, as tests that set it expect
    os.environ.setdefault("FURITSUKE_HOME", str(base / "home"))
    yield
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def pytest_configure(config):
    """Compile librosa's numba code once, in the controller, before xdist starts workers.

    librosa is the tests' reference for the beat tracker and the onset envelope (the
    engine uses neither librosa nor numba). numba compiles librosa's kernels on first
    use and caches them beside librosa (site-packages); in a fresh environment two
    workers compiling at once leave a cache that later segfaults every process that
    loads it.
    """
    if hasattr(config, "workerinput") or not getattr(config.option, "numprocesses", None):
        return
    import numpy as np

    try:
        import librosa
    except ImportError:  # the reference tests skip
        return
    sr = 22050
    t = np.arange(int(12 * sr)) / sr
    clicks = np.zeros_like(t)
    for beat in np.arange(0.5, 11.5, 0.5):
        i = int(beat * sr)
        n = min(2000, len(t) - i)
        clicks[i : i + n] += np.sin(2 * np.pi * 80 * t[:n]) * np.exp(-t[:n] / 0.05)
    env = librosa.onset.onset_strength(y=clicks.astype(np.float32), sr=sr)
    for bpm in (120.0, np.full(len(env), 120.0)):  # the constant and the per-frame tempo kernels
        librosa.beat.beat_track(onset_envelope=env, sr=sr, bpm=bpm)
