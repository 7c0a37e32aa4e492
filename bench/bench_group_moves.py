"""Group moves from captured groups (issue 26 item 4): the salsa pairs and a generated trio, danced as captured.

For each salsa pair ``60_k``/``61_k`` (a library of the two takes, found danced together) and for
the demo's trio (``engine.demo.routine`` with ``TRIO_SPOTS``: a triangle that turns and sways as
a group), a group of ``--dancers`` (the members first, any others dancing their own moves) on a
120 BPM grid in a line 1.5 m apart, the routine from its first move on bars ``--first``..``--first
+ --bars - 1``. Prints per routine:

- the members' root positions relative to their centroid against the capture's, after one best
  turn over the range (``formation_error_m``, mean and max, cm) and their facings (max, degrees);
- the same relative error had each member been warped on its own beats, as ``compose.render`` does
  one dancer (``own clocks``): what one clock for all members saves;
- intersection frames outside allowed contact (target 0) and the members' touching frames inside
  it (a hold touches);
- with ``--plain``, the same error when each dancer's bars are only set to its member's moves (a
  dance of its own each, aligned bar by bar as one dancer's is): the drift a group move prevents;
- the join smoothness at the range's two edges (``join_accel_ratio``, ``join_jerk_ratio``: the peak
  against the range's own mid-bars, the worst member).

``--takes-fps F`` re-exports the salsa takes at ``F`` fps first (read on the canonical skeleton,
resampled, written as BVH), as a re-export at another rate and on another skeleton would come.
``--window range`` allows the members contact over the range's own frames only, instead of from the
travel into it to the travel out of it (the decision record compares the two).

    python bench/bench_group_moves.py [--data $FURITSUKE_DATA] [--pairs 1 2 3] [--trio] [--fps 30]
        [--dancers 2] [--window travels|range] [--takes-fps 24]
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench_group import grid_song  # noqa: E402
from engine.dance import compose  # noqa: E402
from engine.group import evaluate as gev  # noqa: E402
from engine.group import routine as rt  # noqa: E402
from engine.group import stage as st  # noqa: E402
from engine.group.group import generate_group  # noqa: E402
from engine.library.store import Library  # noqa: E402


def own_clock_error(lib, song, span, fps) -> float:
    """Max relative-position error (m) between the one-clock capture and each member read on its
    own segments' beats over the same song frames (the members' own warps, as one dancer's render)."""
    a, b, one = rt.capture(lib, song, span, fps)
    bb = np.asarray(song.bar_beats, dtype=np.float64)
    song_s = np.concatenate([bb[span.first:span.last + 1, :4].ravel(), [bb[span.last, 4]]])
    t = np.arange(a, b) / fps
    own = []
    for seg_id in span.members:
        segs = [lib.segment(i) for i in rt.member_chain(lib, seg_id, span.last - span.first + 1)]
        take_s = np.concatenate([np.asarray(s.beat_frames[:4], float) for s in segs] + [[segs[-1].beat_frames[4]]])
        take_s /= segs[0].fps
        m = lib.take_motion(segs[0].take_id)
        own.append(compose.sample_frames(m, compose.monotone_cubic(song_s, take_s, t) * m.fps, fps))
    rel = lambda ps: (lambda x: x - x.mean(axis=0))(np.stack([p.root_pos[:, [0, 2]] for p in ps]))  # noqa: E731
    return float(np.linalg.norm(rel(one) - rel(own), axis=-1).max())


def reexported(path: Path, fps: float, folder: Path) -> Path:
    """The take at ``path`` read on the canonical skeleton and written again at ``fps``."""
    from engine.formats.bvh import write_bvh
    from engine.formats.takes import load_canonical

    m = load_canonical(path)
    n = int(np.floor((m.n_frames - 1) / m.fps * fps)) + 1
    out = folder / path.name
    write_bvh(out, compose.sample_frames(m, np.arange(n) * m.fps / fps, fps), scale=100.0)
    return out


def run(lib, name, take_path, song, args):
    take = next(t for t in lib.takes if Path(t.path).stem == take_path)
    span = rt.group_move(lib, rt.first_moment(lib, take.id), args.first, args.first + args.bars - 1)
    n = max(args.dancers, len(span.dancers))
    forms = [st.Formation(0, st.preset("line", n, 1.5))]
    rt.CONTACT_WITH_TRAVELS = args.window == "travels"
    g = generate_group(lib, song, n, spans=[span], formations=forms, fps=args.fps)
    r = gev.evaluate_group(g, song, library=lib, one_dancer=False)
    move = r["group_moves"][0]
    # The dance's other joins (between bars outside the group move), on the same reference.
    from engine.dance import evaluate as ev

    joins, mids = ev.dance_joins(song.bar_beats, args.fps)
    a, b = move["frames"]
    elsewhere = [int(j) for j in joins if not a - 1 <= j <= b + 1]
    ref = [int(m) for m in mids if a <= m < b]
    other = max(ev.join_figures(g.motions[d].world_positions(), args.fps, elsewhere, ref)["join_accel_ratio"]
                for d in span.dancers)
    inside = sum(p.get("contact_frames", 0) for p in r["pairs"])
    err = move["formation_error_m"]
    if args.plain:
        from types import SimpleNamespace

        from engine.group.modes import member_bars

        locked = [member_bars(lib, span, d) if d in span.dancers else {} for d in range(n)]
        plain = generate_group(lib, song, n, formations=forms, locked=locked, fps=args.fps)
        drift = rt.figures(SimpleNamespace(spans=[span], motions=plain.motions, fps=plain.fps), song, lib)[0]
        print(f"{name}: bars set alone: formation error mean {100 * drift['formation_error_m']['mean']:.1f} cm, "
              f"max {100 * drift['formation_error_m']['max']:.1f} cm, facings max {drift['facing_error_deg']:.1f}°")
    print(f"{name}: formation error mean {100 * err['mean']:.2f} cm, max {100 * err['max']:.2f} cm "
          f"(own clocks: max {100 * own_clock_error(lib, song, span, args.fps):.1f} cm), facings max "
          f"{move['facing_error_deg']:.2f}°; intersection frames outside contact {r['intersection_frames']}, "
          f"touching inside {inside} of {move['frames'][1] - move['frames'][0]}; joins accel ratio "
          f"{move['join_accel_ratio']:.2f} (the dance's other joins {other:.2f}), jerk ratio "
          f"{move['join_jerk_ratio']:.2f}; solver "
          f"{len(r['solve']['actions'])} fix(es), {len(r['solve']['unsolved'])} left", flush=True)
    return move, r


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=os.environ.get("FURITSUKE_DATA", "../shared/data"))
    ap.add_argument("--pairs", type=int, nargs="*", default=[1, 2, 3])
    ap.add_argument("--trio", action="store_true")
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--dancers", type=int, default=2)
    ap.add_argument("--first", type=int, default=2, help="the group move's first bar (from 0)")
    ap.add_argument("--bars", type=int, default=4)
    ap.add_argument("--window", choices=("travels", "range"), default="travels")
    ap.add_argument("--plain", action="store_true", help="also the members' bars set alone, without the group move")
    ap.add_argument("--takes-fps", type=float, default=None, help="re-export the salsa takes at this rate first")
    args = ap.parse_args(argv)
    song = grid_song(0.5)
    folder = Path(args.data) / "motions" / "cmu_salsa_daz_scaled"
    with tempfile.TemporaryDirectory() as tmp:
        for k in args.pairs:
            with Library.open(Path(tmp) / f"pair{k}.sqlite") as lib:
                paths = [folder / f"{s}_{k:02d}_scaled.bvh" for s in (60, 61)]
                if args.takes_fps:
                    paths = [reexported(p, args.takes_fps, Path(tmp)) for p in paths]
                lib.import_paths(paths)
                run(lib, f"pair {k:02d}", f"60_{k:02d}_scaled", song, args)
        if args.trio:
            from engine.demo.routine import TRIO_SPOTS, add_routine

            with Library.open(Path(tmp) / "trio.sqlite") as lib:
                add_routine(lib, Path(tmp) / "generated_routine", spots=TRIO_SPOTS)
                args.dancers = max(args.dancers, 3)
                run(lib, "trio", "dancer1", song, args)


if __name__ == "__main__":
    main()
