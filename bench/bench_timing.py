"""Timing and contact figures on the shared data (issue 15): prints figures, asserts nothing.

    python bench/bench_timing.py [--tempo] [--dance] [--fps 30 60] [--songs NAME ...] [--json OUT.json]

``--tempo``: every take's motion tempo (BPM, confidence) alone, then as an import
decides it (``estimate_tempi``, the takes of a folder together), the lead/follow salsa
pairs (60_k vs 61_k) and the two exports of 05_20 (disagreement in %, as imported),
and every take's segment count decimated to 120, 60 and 30 fps, alone and imported
all together (the 30 fps Bandai Namco take stays at 30).

``--dance``: a library of every take under ``$FURITSUKE_DATA/motions`` (built once
per engine revision into ``$TMPDIR/furitsuke-bench-timing/``), a generated dance for
every shared song at each ``--fps`` with default settings, and per dance the
SPEC §7 figures of ``engine.dance.evaluate``: ``beat_align_aist`` and its half-beat
``beat_align_control``, ``foot_skating_ratio`` against the source takes' own
(``source_skating`` = the mean over the library's takes, same measure),
``floor_penetration_frames``, ``join_jerk_ratio`` and ``intensity_correlation``.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from engine.dance import evaluate as ev  # noqa: E402
from engine.library.importing import find_bvh_files  # noqa: E402
from engine.library.store import Library  # noqa: E402
from engine.library.cutting import cut_segments  # noqa: E402
from engine.library.motion_tempo import estimate_tempo  # noqa: E402
from engine.formats.takes import load_canonical  # noqa: E402
from engine.motion.skeleton import Motion  # noqa: E402


def data_dir() -> Path:
    return Path(os.environ.get("FURITSUKE_DATA", REPO.parent / "shared" / "data"))


def _engine_digest() -> str:
    h = hashlib.sha256()
    # Every module a take's cut and features come from (engine/motion_beats.py and the others
    # named here before moved into engine/library/ and engine/motion/: the digest hashed nothing).
    for p in sorted((REPO / "engine").glob("library/*.py")) + sorted((REPO / "engine").glob("motion/*.py")):
        h.update(p.read_bytes())
    return h.hexdigest()[:12]


def decimate(motion: Motion, step: int) -> Motion:
    return Motion(motion.skeleton, motion.root_pos[::step], motion.local_rot[::step], motion.fps / step)


def bench_tempo(files):
    takes = {}
    for p in files:
        m = load_canonical(p)
        t = estimate_tempo(m)
        print(f"tempo {p.stem:36s} {t.bpm:7.1f} BPM  confidence {t.confidence:.2f}"
              f"{'  uncertain' if t.uncertain else ''}  segments {len(cut_segments(t))}", flush=True)
        takes[p.stem] = (m, t)
    try:  # the import's decision: all takes of a folder together (one style; routines share a tempo)
        from engine.library.tempo_groups import estimate_tempi
    except ImportError:  # an engine from before issue 15
        estimate_tempi = None
    if estimate_tempi is not None:
        names = list(takes)
        group = estimate_tempi([takes[n][0] for n in names], sources=names)
        for n, t in zip(names, group):
            print(f"import {n:36s} {t.bpm:7.1f} BPM  confidence {t.confidence:.2f}"
                  f"{'  uncertain' if t.uncertain else ''}  shared by {t.shared_with}  segments {len(cut_segments(t))}")
            takes[n] = (takes[n][0], t)
    pairs = [(f"60_0{k}_scaled", f"61_0{k}_scaled") for k in range(1, 8)] + [("05_20-mb", "05_20-daz")]
    worst = 0.0
    for a, b in pairs:
        if a in takes and b in takes:
            ba, bb = takes[a][1].bpm, takes[b][1].bpm
            d = 100.0 * abs(ba - bb) / min(ba, bb)
            worst = max(worst, d)
            print(f"pair  {a:>16s} / {b:<16s} {ba:7.1f} / {bb:7.1f} BPM  disagree {d:6.1f}%", flush=True)
    print(f"pairs: worst disagreement {worst:.1f}%")
    salsa = [takes[k][1].bpm for k in takes if k.startswith(("60_", "61_"))]
    if salsa:
        print(f"salsa BPMs: min {min(salsa):.1f} max {max(salsa):.1f} (one metrical level: max/min < 1.5)")
    bench_rates(files, {n: takes[n][0] for n in takes}, estimate_tempi)


def at_rate(motion: Motion, fps: float) -> Motion:
    """``motion`` decimated to ``fps`` (every k-th frame); a take slower than that as it is."""
    return decimate(motion, max(1, int(round(motion.fps / fps))))


def bench_rates(files, motions, estimate_tempi, rates=(120.0, 60.0, 30.0)):
    """Segment count of every take at each rate, alone (``estimate_tempo``) and as an
    import of all of them together decides it (``estimate_tempi``)."""
    names = [p.stem for p in files]
    alone = {n: [len(cut_segments(estimate_tempo(at_rate(motions[n], r)))) for r in rates] for n in names}
    imported = {n: [] for n in names}
    if estimate_tempi is not None:
        for r in rates:
            for n, t in zip(names, estimate_tempi([at_rate(motions[n], r) for n in names], sources=names)):
                imported[n].append(len(cut_segments(t)))
    label = "/".join(f"{r:g}" for r in rates)
    differ = []
    for n in names:
        flag = "" if len(set(alone[n])) == 1 and len(set(imported[n])) <= 1 else "  DIFFERS"
        if flag:
            differ.append(n)
        print(f"resample {n:36s} segments at {label} fps: alone {alone[n]}  imported {imported[n]}{flag}")
    print(f"resample: {len(names) - len(differ)} of {len(names)} takes cut alike at {label} fps"
          f"{'; differ: ' + ', '.join(differ) if differ else ''}", flush=True)


def build_library(files, cache: Path) -> Path:
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"lib-{_engine_digest()}.sqlite"
    if not path.exists():
        t0 = time.perf_counter()
        tmp = path.with_suffix(".tmp.sqlite")
        for p in tmp.parent.glob(tmp.name + "*"):
            p.unlink()
        with Library.open(tmp) as lib:
            rep = lib.import_paths(files)
            print(f"library: {len(rep.imported)} takes, {len(lib)} segments, built in "
                  f"{time.perf_counter() - t0:.0f} s ({len(rep.refused)} refused)", flush=True)
        os.replace(tmp, path)
    return path


def source_skating(lib) -> float:
    """Mean foot-skating ratio of the library's takes (each at its own frame rate)."""
    vals = []
    for t in lib.takes:
        m = lib.take_motion(t.id)
        vals.append(ev.foot_skating_ratio(m.world_positions(), m.fps, m.skeleton.names))
    return float(np.mean(vals))


def bench_dance(lib_path, songs, fps_list, grid=None):
    from engine.dance import compose
    from engine.music.song import Song

    rows = []
    with Library.open(lib_path) as lib:
        src = source_skating(lib)
        print(f"source takes' foot_skating_ratio (mean of {len(lib.takes)}): {src:.3f}", flush=True)
        for sp in songs:
            song = Song.load(sp)
            for fps in fps_list:
                t0 = time.perf_counter()
                dance = compose.generate(lib, song, {}, fps=fps)
                t_gen = time.perf_counter() - t0
                r = ev.evaluate(dance.motion, song)
                row = {
                    "song": sp.stem.split(".")[0][:28], "fps": fps,
                    "bas": r["beat_align_aist"], "control": r["beat_align_control"],
                    "margin": r["beat_align_aist"] - r["beat_align_control"],
                    "skating": r["foot_skating_ratio"], "source_skating": src,
                    "penetration": r.get("floor_penetration_frames"),
                    "jerk": r["join_jerk_ratio"], "accel": r["join_accel_ratio"],
                    "intensity": r["intensity_correlation"], "seconds": t_gen,
                }
                rows.append(row)
                print(json.dumps(row), flush=True)
    print()
    print("| song | fps | BAS | control | margin | skating (source) | penetration | jerk ratio | intensity corr |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        pen = "n/a" if r["penetration"] is None else r["penetration"]
        print(f"| {r['song']} | {r['fps']} | {r['bas']:.3f} | {r['control']:.3f} | {r['margin']:+.3f} | "
              f"{r['skating']:.3f} ({r['source_skating']:.3f}) | {pen} | {r['jerk']:.2f} | {r['intensity']:.2f} |")
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--tempo", action="store_true")
    ap.add_argument("--dance", action="store_true")
    ap.add_argument("--fps", type=float, nargs="*", default=[30.0, 60.0])
    ap.add_argument("--songs", nargs="*", default=None, help="substrings of song file names")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    files, _ = find_bvh_files([data_dir() / "motions"])
    if args.tempo:
        bench_tempo(files)
    if args.dance:
        songs = sorted(p for p in (data_dir() / "music").iterdir() if p.suffix in (".ogg", ".mp3"))
        if args.songs:
            songs = [s for s in songs if any(k.lower() in s.name.lower() for k in args.songs)]
        lib_path = build_library(files, Path(tempfile.gettempdir()) / "furitsuke-bench-timing")
        rows = bench_dance(lib_path, songs, [f for f in args.fps])
        if args.json:
            Path(args.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
