"""A take's cut is its own (issue 23, item 1): its tempo and segment boundaries are the same,
frame for frame, whether it is imported alone, in any batch, in any order, or into a library
that already holds other takes.

The one exception is takes danced together (a routine: the salsa pairs ``60_k``/``61_k``, the
generated ``pair/``): such a pair is one unit here, and its cut is compared with the pair
imported alone; the per-take checks import with ``routine=False``. Batches and orders are drawn
from seeded generators; the seed is in every assertion message.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from engine.formats.bvh import write_bvh
from engine.formats.takes import load_canonical
from engine.library.store import Library

from test_motion_beats import captured_take, decimate, periodic_motion, routine_dancer, stepping_dancer

SEEDS = (0, 1, 2)


def _cuts(lib: Library, root: Path) -> dict:
    """``{file relative to root: (bpm, ((start, end), ...))}`` of the library's takes (originals only)."""
    segs: dict = {}
    for s in lib.segments:
        if not s.mirrored:
            segs.setdefault(s.take_id, []).append((s.index, s.start_frame, s.end_frame))
    return {Path(t.path).relative_to(root).as_posix(): (round(t.bpm, 9), tuple((a, b) for _, a, b in sorted(segs[t.id])))
            for t in lib.takes}


def _import(db: Path, units, root: Path, *, routine=None) -> dict:
    """Import ``units`` (lists of files) in one call into a new library at ``db``; their cuts."""
    with Library.open(db) as lib:
        rep = lib.import_paths([p for u in units for p in u], mirror=False, routine=routine)
        assert not rep.refused, rep.refused
        return _cuts(lib, root)


def _alone(tmp: Path, units, root: Path, *, routine=None) -> dict:
    out = {}
    for k, u in enumerate(units):
        out.update(_import(tmp / f"alone-{k}.sqlite", [u], root, routine=routine))
    return out


def _batches(rng, units, most=4):
    order = [units[i] for i in rng.permutation(len(units))]
    out, k = [], 0
    while k < len(order):
        n = int(rng.integers(2, most + 1))
        out.append(order[k:k + n])
        k += n
    return out


def _differ(got: dict, want: dict) -> dict:
    return {k: (want[k], v) for k, v in got.items() if v != want[k]}


def _check_independence(tmp: Path, units, root: Path, *, routine=None, seeds=SEEDS, prefill_seeds=SEEDS):
    """Every unit alone, in seeded random batches and into libraries pre-filled in seeded
    random orders (one import per batch, all into one library): the same cuts."""
    alone = _alone(tmp, units, root, routine=routine)
    assert len(alone) == sum(len(u) for u in units)
    for seed in seeds:
        rng = np.random.default_rng(seed)
        for b, batch in enumerate(_batches(rng, units)):
            got = _import(tmp / f"batch-{seed}-{b}.sqlite", batch, root, routine=routine)
            bad = _differ(got, alone)
            assert not bad, f"seed {seed}, batch {[Path(p).name for u in batch for p in u]}: {bad}"
    for seed in prefill_seeds:
        rng = np.random.default_rng(100 + seed)
        with Library.open(tmp / f"prefilled-{seed}.sqlite") as lib:
            for batch in _batches(rng, units, most=3):
                lib.import_paths([p for u in batch for p in u], mirror=False, routine=routine)
            got = _cuts(lib, root)
        bad = _differ(got, alone)
        assert len(got) == len(alone) and not bad, f"pre-filled in order seed {100 + seed}: {bad}"
    return alone


# ------------------------------------------------------------------ generated takes (always run)
@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """Generated takes in three folders, and one routine pair (equally long, danced together)."""
    root = tmp_path_factory.mktemp("generated")
    takes = {
        "salsa/step168.bvh": stepping_dancer(168.0, seconds=13.0, seed=1),
        "salsa/step176.bvh": stepping_dancer(176.0, seconds=11.5, seed=2),
        "salsa/captured.bvh": captured_take(seed=3, seconds=12.3),
        "house/p118.bvh": periodic_motion(118.0, seconds=10.0, seed=4),
        "house/p82.bvh": periodic_motion(82.0, seconds=14.1, seed=5),
        "calm/p126-30fps.bvh": decimate(periodic_motion(126.0, seconds=12.7, seed=6), 4),
        "pair/lead.bvh": routine_dancer(150.0, arms=1.0, knees=0.5, seconds=12.0, seed=7),
        "pair/follow.bvh": routine_dancer(150.0, arms=0.4, knees=1.0, offset=0.02, seconds=12.0, seed=8),
    }
    for name, m in takes.items():
        (root / name).parent.mkdir(exist_ok=True)
        write_bvh(root / name, m, scale=100.0)
    singles = [[root / n] for n in takes if not n.startswith("pair/")]
    return root, singles, [root / "pair/lead.bvh", root / "pair/follow.bvh"]


def test_generated_takes_cut_alike_alone_in_batches_and_into_filled_libraries(generated, tmp_path):
    root, singles, pair = generated
    alone = _check_independence(tmp_path, singles + [pair], root)
    assert alone["salsa/step168.bvh"][0] == pytest.approx(168.0, rel=0.02)  # the level its feet count
    assert all(len(v[1]) >= 2 for v in alone.values())


def test_generated_takes_cut_alike_separately(generated, tmp_path):
    """``routine=False``: every take, the pair's two included, is a unit of its own."""
    root, singles, pair = generated
    _check_independence(tmp_path, singles + [[p] for p in pair], root, routine=False, seeds=SEEDS[:2],
                        prefill_seeds=SEEDS[:1])


def test_the_whole_folder_at_once_cuts_as_each_take_alone(generated, tmp_path):
    root, singles, pair = generated
    alone = _alone(tmp_path, singles + [pair], root)
    with Library.open(tmp_path / "all.sqlite") as lib:
        lib.import_paths([root], mirror=False)
        got = _cuts(lib, root)
    assert not _differ(got, alone)


# ------------------------------------------------------------------ the shared takes (real data)
@pytest.fixture(scope="module")
def shared_copies(motions_dir, tmp_path_factory):
    """Every shared take as a 30 fps canonical BVH (the cut is frame-rate independent; a
    quarter of the frames to read), in folders as the data has them."""
    root = tmp_path_factory.mktemp("shared30")
    files = sorted(motions_dir.rglob("*.bvh"))
    for p in files:
        m = load_canonical(p)
        out = root / p.parent.name / p.name
        out.parent.mkdir(exist_ok=True)
        write_bvh(out, decimate(m, max(1, int(round(m.fps / 30.0)))), scale=100.0)
    return root, sorted(root.rglob("*.bvh"))


@pytest.mark.realdata
def test_every_shared_take_cuts_alike_alone_in_batches_and_into_filled_libraries(shared_copies, tmp_path):
    """Each of the 18 shared takes separately (``routine=False``): alone, in seeded random
    batches that cover every take, and into libraries pre-filled in seeded random orders."""
    root, files = shared_copies
    assert len(files) == 18
    _check_independence(tmp_path, [[p] for p in files], root, routine=False, seeds=SEEDS[:2],
                        prefill_seeds=SEEDS[:2])


@pytest.mark.realdata
def test_shared_salsa_pairs_cut_as_a_pair_alone_and_with_everything(shared_copies, tmp_path):
    """Each salsa pair (``60_k`` + ``61_k``, found danced together) and the two exports of 05_20
    imported alone (a pair), against the whole data folder imported at once and in a seeded
    random order of units: the same cuts."""
    root, files = shared_copies
    salsa = [p for p in files if p.name[:3] in ("60_", "61_")]
    pairs = [[p for p in salsa if p.name[3:5] == f"{k:02d}"] for k in range(1, 8)]
    pairs.append([p for p in files if p.name.startswith("05_20-")])  # one capture on two skeletons
    assert all(len(u) == 2 for u in pairs)
    others = [[p] for p in files if not any(p in u for u in pairs)]
    alone = _alone(tmp_path, pairs + others, root)
    got = _import(tmp_path / "everything.sqlite", [[root]], root)
    assert not _differ(got, alone)
    seed = 7
    rng = np.random.default_rng(seed)
    with Library.open(tmp_path / "ordered.sqlite") as lib:
        for batch in _batches(rng, pairs + others, most=3):
            lib.import_paths([p for u in batch for p in u], mirror=False)
        got = _cuts(lib, root)
    bad = _differ(got, alone)
    assert not bad, f"seed {seed}: {bad}"
