"""How far three.js r160 plays our VMD export from our own pose: ankle and wrist error, cm.

python bench/bench_three_playback.py   (needs node and `npm ci` in tests/)

For each leg mode ("off", "baked"), each reading of the IK record (three.js's "solver", which never
reads it; MMD's "record") and each target (a bones-only PMX with real leg IK, 30° arms and 1.15×
legs, exported with --model; the standard rig, exported without), the median, p95 and max over
every frame of three generated dances and, when $FURITSUKE_DATA has them, two real takes
(CMU 05_20 at 120 fps, Bandai Namco at 30 fps): the harness of tests/test_export_vmd_players.py.
"""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from mmd_models import bones_only_pmx  # noqa: E402
from test_export_vmd_players import dances, playback_errors  # noqa: E402

REAL = ["cmu_cgspeed/05_20-daz.bvh", "bandai_namco/dataset-1_dance-short_normal_001.bvh"]


def motions() -> dict:
    out = dances()
    data = Path(os.environ.get("FURITSUKE_DATA", ROOT.parent / "shared" / "data")) / "motions"
    from engine.formats.takes import load_canonical

    for take in REAL:
        if (data / take).is_file():
            out[take] = load_canonical(data / take)
    return out


def main() -> None:
    ms = motions()
    print("dances:", ", ".join(f"{k} ({m.n_frames} frames at {m.fps:g} fps)" for k, m in ms.items()))
    print(f"{'leg_ik':7} {'reading':8} {'target':13} {'bones':7} {'median':>7} {'p95':>7} {'max':>7}  cm")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        targets = {"model": (bones_only_pmx(tmp / "model.pmx", arm_angle=30.0, leg_scale=1.15), False),
                   "standard rig": (bones_only_pmx(tmp / "standard.pmx"), True)}
        for leg_ik in ("off", "baked"):
            for reading in ("solver", "record"):
                for tname, (model, standard) in targets.items():
                    errs = [playback_errors(m, model, tmp / "x.vmd", leg_ik=leg_ik, standard=standard, ik=reading)
                            for m in ms.values()]
                    for part in ("足首", "手首"):
                        e = np.concatenate([err[f"{s}{part}"] for err in errs for s in ("左", "右")]) * 100
                        label = "ankles" if part == "足首" else "wrists"
                        print(f"{leg_ik:7} {reading:8} {tname:13} {label:7} {np.median(e):7.3f} "
                              f"{np.percentile(e, 95):7.3f} {e.max():7.3f}")


if __name__ == "__main__":
    main()
