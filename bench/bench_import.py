"""Library import benchmark: prints figures, asserts nothing.

    python bench/bench_import.py [MOTIONS_DIR] [--segments 10000]

1. Imports every BVH under MOTIONS_DIR (default ``$FURITSUKE_DATA/motions`` or
   ``../shared/data/motions``) into a fresh temporary library and prints
   seconds of mocap imported per second of wall time, with the breakdown
   parse / retarget / tempo / features / db, and the time extrapolated to one
   hour of 120 fps mocap (target: under 60 s). Extrapolation is linear in the
   number of frames, which is how every stage scales.
2. Builds a synthetic library of at least ``--segments`` segments by adding
   the imported canonical takes again and again under new names through
   ``Library.add_take`` (tempo given, so only features and storage run), then
   times opening it in a fresh process-like state and loading every feature
   array (target: well under 1 s).
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from _grow import grow_library  # noqa: E402

from engine.formats.bvh import read_bvh  # noqa: E402
from engine.library.importing import find_bvh_files  # noqa: E402
from engine.library.store import Library  # noqa: E402

HOUR_FRAMES_120 = 3600 * 120


def _default_dir() -> Path:
    data = Path(os.environ.get("FURITSUKE_DATA", REPO.parent / "shared" / "data"))
    return data / "motions"


def bench_import(folder: Path, tmp: Path):
    files, _ = find_bvh_files([folder])
    if not files:
        raise SystemExit(f"no BVH files under {folder}")
    # Parse alone (the BVH reader), to split parse from retarget.
    t0 = time.perf_counter()
    parsed = [read_bvh(p) for p in files]
    t_parse = time.perf_counter() - t0
    frames = sum(b.motion.n_frames for b in parsed)
    seconds = sum(b.motion.n_frames / b.motion.fps for b in parsed)
    del parsed

    # The real import path, timed stage by stage.
    load_time = [0.0]

    import engine.library.importing as importing_mod

    original = importing_mod.load_take_with_info

    def timed_load(path):
        t = time.perf_counter()
        try:
            return original(path)
        finally:
            load_time[0] += time.perf_counter() - t

    importing_mod.load_take_with_info = timed_load
    try:
        lib = Library.open(tmp / "import.sqlite")
        t0 = time.perf_counter()
        report = lib.import_paths([folder])
        wall = time.perf_counter() - t0
    finally:
        importing_mod.load_take_with_info = original
    t_retarget = max(load_time[0] - t_parse, 0.0)
    other = wall - load_time[0] - sum(lib.timings.values())

    print(f"files: {len(files)} ({len(report.imported)} imported, {len(report.refused)} refused), "
          f"{frames} frames, {seconds:.1f} s of mocap, {len(lib)} segments")
    for path, reason in report.refused:
        print(f"  refused {path}: {reason}")
    print(f"import wall time: {wall:.2f} s  ->  {seconds / wall:.1f} s of mocap per second of wall time")
    print("breakdown (s): parse {:.2f} | retarget {:.2f} | tempo {:.2f} | features {:.2f} | db {:.2f} | other {:.2f}".format(
        t_parse, t_retarget, lib.timings["tempo"], lib.timings["features"], lib.timings["db"], max(other, 0.0)))
    hour = wall * HOUR_FRAMES_120 / frames
    print(f"extrapolated: one hour of 120 fps mocap ({HOUR_FRAMES_120} frames) -> {hour:.1f} s "
          f"(linear in frames; target < 60 s)")
    print("per-file tempo:")
    for t in lib.takes:
        print(f"  {Path(t.path).name:40s} {t.bpm:6.1f} BPM  confidence {t.tempo_confidence:.2f}  "
              f"uncertain {str(t.tempo_uncertain):5s}  segments {t.n_segments}")
    return lib


def bench_open(lib: Library, tmp: Path, target: int):
    path = tmp / "big.sqlite"
    n, k, build = grow_library(lib, path, target)
    size = path.stat().st_size
    print(f"synthetic library: {n} segments from {k} takes, {size / 1e6:.1f} MB, built in {build:.1f} s")
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        with Library.open(path) as again:
            f = again.features
            assert len(f) == n
            _ = again.segments
        times.append(time.perf_counter() - t0)
    print(f"open + load all features of {n} segments: best {min(times) * 1000:.0f} ms, "
          f"first {times[0] * 1000:.0f} ms (target well under 1 s)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", nargs="?", type=Path, default=_default_dir())
    ap.add_argument("--segments", type=int, default=10000)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        lib = bench_import(args.folder, tmp)
        bench_open(lib, tmp, args.segments)
        lib.close()


if __name__ == "__main__":
    main()
