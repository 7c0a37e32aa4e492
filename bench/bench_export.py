"""Export and VMD import times for a long dance: prints seconds and file sizes per format.

python bench/bench_export.py [MINUTES]   (default 5: a 5-minute dance at 30 fps)
The dance is a real take (Bandai Namco, from $FURITSUKE_DATA) repeated to length, or a
synthetic one when the data folder is absent.
"""
from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from engine.formats.table import export_motion  # noqa: E402
from engine.motion.skeleton import Motion  # noqa: E402
from engine.formats.vmd import load_vmd_canonical_with_info  # noqa: E402


def long_dance(minutes: float) -> Motion:
    data = Path(os.environ.get("FURITSUKE_DATA", Path(__file__).resolve().parents[2] / "shared" / "data"))
    take = data / "motions" / "bandai_namco" / "dataset-1_dance-short_normal_001.bvh"
    if take.is_file():
        from engine.formats.takes import load_canonical

        m = load_canonical(take)
    else:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        from test_export_vmd import wild_motion

        m = wild_motion(n=900)
    n = int(minutes * 60 * m.fps)
    reps = int(np.ceil(n / m.n_frames))
    return Motion(skeleton=m.skeleton, root_pos=np.tile(m.root_pos, (reps, 1))[:n],
                  local_rot=np.tile(m.local_rot, (reps, 1, 1))[:n], fps=m.fps)


def main() -> None:
    minutes = float(sys.argv[1]) if len(sys.argv) > 1 else 5.0
    m = long_dance(minutes)
    print(f"dance: {m.n_frames} frames at {m.fps:g} fps ({m.duration / 60:.1f} min)")
    with tempfile.TemporaryDirectory() as d:
        for fmt, opts in (("vmd", {"leg_ik": "off"}), ("vmd", {"leg_ik": "baked"}), ("vrma", {}), ("glb", {}),
                          ("bvh", {})):
            path = Path(d) / f"dance.{fmt}"
            t0 = time.perf_counter()
            export_motion(path, m, fmt, **opts)
            dt = time.perf_counter() - t0
            print(f"export {fmt:4s} {str(opts):22s} {dt:6.2f} s  {path.stat().st_size / 1e6:7.1f} MB")
            if fmt == "vmd":
                t0 = time.perf_counter()
                load_vmd_canonical_with_info(path)
                print(f"import vmd  {str(opts):22s} {time.perf_counter() - t0:6.2f} s")


if __name__ == "__main__":
    main()
