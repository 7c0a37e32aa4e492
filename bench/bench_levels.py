"""Each shared take's tempo, level and cut: alone, in a random batch, after its whole folder,
re-exported at other frame rates and skeletons, and under capture jitter (issue 23, items 1, 2, 4).

    PYTHONPATH=. FURITSUKE_DATA=../shared/data python bench/bench_levels.py [--seed N] [--jitter-seeds 5]
        [--only levels|cut|jitter]

- **levels**: each take alone (``estimate_tempi`` of that one take, the import's path): BPM, the
  feet's steps per beat (``MotionTempo.steps_per_beat``), segments; the salsa takes grouped
  as the level rule was tuned (tune: 60/61_01-03 and 05_20) and held out (60/61_04-07), then
  Bandai and 94_01; every salsa take re-exported at 60/30/50/25/24 fps (``resample``) and
  written as a BVH of the canonical skeleton and read back (another skeleton).
- **cut**: alone, in a random batch of the shared takes (seeded, the seed printed) and with the
  whole folder: BPM and segment count, and whether the segment boundaries are frame-exact alike
  (``routine=False``: each take separately; the salsa pairs are one routine otherwise).
- **jitter**: each take's BPM under ``--jitter-seeds`` draws of 1° joint and 5 mm root jitter
  (``engine.motion.jitter.capture_jitter``), and the largest relative change.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from engine.formats.bvh import write_bvh  # noqa: E402
from engine.formats.resample import resample  # noqa: E402
from engine.formats.takes import load_canonical  # noqa: E402
from engine.library.cutting import cut_segments  # noqa: E402
from engine.library.importing import find_bvh_files  # noqa: E402
from engine.library.tempo_groups import estimate_tempi  # noqa: E402
from engine.motion.jitter import JOINT_JITTER_DEG, ROOT_JITTER_M, capture_jitter  # noqa: E402
from engine.motion.skeleton import Motion  # noqa: E402

TUNE = ("60_01", "61_01", "60_02", "61_02", "60_03", "61_03")  # and the two 05_20 exports
HOLD_OUT = ("60_04", "61_04", "60_05", "61_05", "60_06", "61_06", "60_07", "61_07")
def data_files():
    root = Path(os.environ.get("FURITSUKE_DATA", REPO.parent / "shared" / "data")) / "motions"
    files, _ = find_bvh_files([root])
    return files


def short(p: Path) -> str:
    return p.stem.replace("_scaled", "").replace("dataset-1_dance-short_normal_001", "bandai")


def alone(m: Motion, source=None):
    return estimate_tempi([m], sources=[source])[0]


def starts(t) -> tuple:
    return tuple(a for a, _, _ in cut_segments(t))


def bench_levels(files, motions):
    print("== levels: each take alone (its own body decides)")
    got = {}
    for p in files:
        t = alone(motions[p], p.stem)
        got[short(p)] = t
        spb = "  -  " if t.steps_per_beat is None else f"{t.steps_per_beat:5.2f}"
        print(f"level {short(p):10s} {t.bpm:7.1f} BPM  steps/beat {spb}  segments {len(cut_segments(t)):3d}"
              f"{'  uncertain' if t.uncertain else ''}")
    for name, keys in (("tune", TUNE), ("05_20", ("05_20",)), ("hold-out", HOLD_OUT), ("bandai", ("bandai",)),
                       ("94_01", ("94_01",))):
        b = [t.bpm for k, t in got.items() if k.startswith(keys)]
        print(f"set {name:9s} {len(b):2d} takes  {min(b):6.1f}-{max(b):6.1f} BPM")
    salsa = [t.bpm for k, t in got.items() if k[:3] in ("60_", "61_")]
    print(f"salsa: {len(salsa)} takes {min(salsa):.1f}-{max(salsa):.1f} BPM (one level: max/min < 1.3)")
    print("== levels: the salsa takes re-exported (frame rates, the canonical skeleton written and read back)")
    worst = 1.0
    with tempfile.TemporaryDirectory() as tmp:
        for p in files:
            if short(p)[:3] not in ("60_", "61_", "05_"):
                continue
            m = motions[p]
            path = Path(tmp) / f"{p.stem}.bvh"
            write_bvh(path, m, scale=100.0)
            copies = {f"{r:g}fps": resample(m, r) for r in (60.0, 50.0, 30.0, 25.0, 24.0)}
            copies["canonical"] = load_canonical(path)
            b = {k: alone(c).bpm for k, c in copies.items()}
            ref = got[short(p)].bpm
            worst = max(worst, max(max(v / ref, ref / v) for v in b.values()))
            print(f"export {short(p):10s} 120fps {ref:6.1f}  " + "  ".join(f"{k} {v:6.1f}" for k, v in b.items()))
    print(f"exports: worst ratio to the 120 fps take {worst:.3f}")


def bench_cut(files, motions, seed):
    print(f"== cut: alone, in a random batch (seed {seed}), after the whole folder (routine=False)")
    rng = np.random.default_rng(seed)
    names = list(files)
    order = [names[i] for i in rng.permutation(len(names))]
    batches, k = [], 0
    while k < len(order):
        n = int(rng.integers(2, 6))
        batches.append(order[k:k + n])
        k += n
    solo = {p: alone(motions[p]) for p in names}
    batch = {}
    for b in batches:
        for p, t in zip(b, estimate_tempi([motions[p] for p in b], routine=False)):
            batch[p] = t
    folders = {}
    for p in names:
        folders.setdefault(p.parent, []).append(p)
    whole, imported = {}, {}
    for group in folders.values():
        for p, t in zip(group, estimate_tempi([motions[p] for p in group], routine=False)):
            whole[p] = t
        for p, t in zip(group, estimate_tempi([motions[p] for p in group])):
            imported[p] = t  # as an import decides it: takes found danced together share one tempo
    same = 0
    for p in names:
        ok = starts(solo[p]) == starts(batch[p]) == starts(whole[p])
        same += ok
        print(f"cut {short(p):10s} alone {solo[p].bpm:6.1f} BPM {len(cut_segments(solo[p])):3d} seg  "
              f"batch {batch[p].bpm:6.1f} {len(cut_segments(batch[p])):3d}  "
              f"folder {whole[p].bpm:6.1f} {len(cut_segments(whole[p])):3d}  {'same' if ok else 'DIFFERS'}  "
              f"(folder, routines found: {imported[p].bpm:6.1f} {len(cut_segments(imported[p])):3d} "
              f"shared by {imported[p].shared_with})")
    print(f"cut: {same} of {len(names)} takes cut frame-exact alike alone, in a batch and with their folder")


def bench_jitter(files, motions, seeds):
    print(f"== jitter: {JOINT_JITTER_DEG:g} deg joints, {1000 * ROOT_JITTER_M:g} mm root, {seeds} seeds")
    worst_all = 0.0
    for p in files:
        ref = alone(motions[p]).bpm
        b = [alone(capture_jitter(motions[p], s)).bpm for s in range(seeds)]
        worst = max(abs(x / ref - 1.0) for x in b)
        worst_all = max(worst_all, worst)
        print(f"jitter {short(p):10s} {ref:6.1f} BPM -> " + " ".join(f"{x:6.1f}" for x in b)
              + f"  worst {100 * worst:5.1f}%{'  FAILS' if worst > 0.02 else ''}", flush=True)
    print(f"jitter: worst {100 * worst_all:.1f}% (limit 2%)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=23)
    ap.add_argument("--jitter-seeds", type=int, default=5)
    ap.add_argument("--only", choices=("levels", "cut", "jitter"))
    args = ap.parse_args(argv)
    files = data_files()
    motions = {p: load_canonical(p) for p in files}
    if args.only in (None, "levels"):
        bench_levels(files, motions)
    if args.only in (None, "cut"):
        bench_cut(files, motions, args.seed)
    if args.only in (None, "jitter"):
        bench_jitter(files, motions, args.jitter_seeds)


if __name__ == "__main__":
    main()
