"""BVH parse speed: ours against a published Python BVH library, same files, same run.

    python bench/bench_parse.py [--repeat 3]

Reads every ``*.bvh`` under ``$FURITSUKE_DATA/motions`` (default
``../shared/data/motions`` next to the repository) and prints, per reader,
MB/s and seconds of mocap per second of wall time (best of ``--repeat``):

- ours: ``engine.formats.bvh.read_bvh`` (text -> Motion with quaternions);
- theirs: ``bvhio.readAsBvh`` (text -> per-joint Euler keyframes), the
  library's own parse step; ``pip install bvhio`` (benchmark only; falls back
  to the ``bvh`` package if bvhio is absent);
- ours, whole import front end: ``engine.formats.takes.load_canonical``
  (parse + FK + retarget), with the extrapolated time for one hour of
  120 fps mocap.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from engine.formats.bvh import read_bvh  # noqa: E402
from engine.formats.takes import load_canonical, load_canonical_with_info  # noqa: E402


def _best(fn, path, repeat):
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn(path)
        best = min(best, time.perf_counter() - t)
    return best


def _their_reader():
    try:
        import bvhio

        return "bvhio.readAsBvh " + getattr(bvhio, "__version__", ""), lambda p: bvhio.readAsBvh(str(p))
    except ImportError:
        pass
    try:
        from bvh import Bvh

        def read(p):
            mocap = Bvh(Path(p).read_text())
            return [mocap.frame_joint_channels(i, j, mocap.joint_channels(j))
                    for j in mocap.get_joints_names() for i in range(mocap.nframes)]

        return "bvh.Bvh (all channels of all frames)", read
    except ImportError:
        return None, None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    data = Path(os.environ.get("FURITSUKE_DATA", REPO.parent / "shared" / "data")) / "motions"
    files = sorted(data.rglob("*.bvh"))
    if not files:
        print(f"no BVH files under {data} (set FURITSUKE_DATA)")
        return 1
    their_name, theirs = _their_reader()
    print(f"{len(files)} files under {data}; best of {args.repeat}")
    print(f"{'file':42s} {'MB':>6s} {'mocap s':>8s} {'ours s':>8s} {'theirs s':>9s} {'canon s':>8s}")
    tot = {"mb": 0.0, "sec": 0.0, "ours": 0.0, "theirs": 0.0, "canon": 0.0}
    hi_frames, hi_canon = 0, 0.0  # the 120 fps files, for the one-hour extrapolation
    for f in files:
        mb = f.stat().st_size / 1e6
        m = read_bvh(f).motion
        sec = m.n_frames / m.fps
        t_ours = _best(read_bvh, f, args.repeat)
        t_theirs = _best(theirs, f, args.repeat) if theirs else float("nan")
        t_canon = _best(load_canonical, f, args.repeat)
        print(f"{str(f.relative_to(data)):42s} {mb:6.2f} {sec:8.1f} {t_ours:8.3f} {t_theirs:9.3f} {t_canon:8.3f}")
        for k, v in (("mb", mb), ("sec", sec), ("ours", t_ours), ("theirs", t_theirs), ("canon", t_canon)):
            tot[k] += v
        if round(m.fps) == 120:
            hi_frames += m.n_frames
            hi_canon += t_canon
    print()
    print(f"total: {tot['mb']:.2f} MB, {tot['sec']:.1f} s of mocap")
    print(f"ours   read_bvh       : {tot['mb'] / tot['ours']:7.1f} MB/s  {tot['sec'] / tot['ours']:8.0f} s-mocap/s")
    if theirs:
        print(f"theirs {their_name:16s}: {tot['mb'] / tot['theirs']:7.1f} MB/s  {tot['sec'] / tot['theirs']:8.0f} s-mocap/s"
              f"   (ours is {tot['theirs'] / tot['ours']:.1f}x faster)")
    else:
        print("theirs: no published BVH library installed (pip install bvhio)")
    rate = tot["sec"] / tot["canon"]
    print(f"ours   load_canonical : {tot['mb'] / tot['canon']:7.1f} MB/s  {rate:8.0f} s-mocap/s  "
          f"(parse + FK + retarget)")
    if hi_frames:
        fps_rate = hi_frames / hi_canon
        print(f"one hour of 120 fps mocap (432,000 frames), extrapolated from the 120 fps files "
              f"({fps_rate:,.0f} frames/s): {432000 / fps_rate:.1f} s for parse + FK + retarget")
    print()
    print("what retargeting detected (scale = metres per source unit, from leg length):")
    print(f"{'file':50s} {'up':>3s} {'scale':>9s} {'leg (src)':>10s} {'head (src)':>10s} {'canon. height m':>15s}")
    for f in files:
        _, info = load_canonical_with_info(f)
        print(f"{str(f.relative_to(data)):50s} {info.up_axis:>3s} {info.scale:9.5f} {info.source_leg:10.3f} "
              f"{info.source_height:10.3f} {info.canonical_height:15.3f}")
    if hasattr(os, "getloadavg"):
        print(f"load average during the run: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
