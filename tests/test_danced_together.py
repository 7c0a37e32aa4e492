"""Takes danced together, found from the files and the motion (engine.library.danced_together,
and the routine block of engine.library.tempo_groups.estimate_tempi). Issue 23, item 3."""
from __future__ import annotations

import os

import numpy as np
import pytest

from engine.library.cutting import cut_segments
from engine.library.danced_together import find_danced_together, pair_score, same_take_names
from engine.library.motion_curves import analyse_curves
from engine.library.motion_tempo import estimate_tempo
from engine.library.tempo_groups import estimate_tempi
from engine.motion.skeleton import Motion
from test_motion_beats import _canonical, routine_dancer


def _trimmed(m: Motion, start: int, end: int) -> Motion:
    """``m`` with ``start`` frames cut off its beginning and ``end`` off its end (a trimmed capture)."""
    return Motion(m.skeleton, m.root_pos[start:m.n_frames - end], m.local_rot[start:m.n_frames - end], m.fps)


def _curves(m: Motion):
    return analyse_curves(m.world_positions(), float(m.fps))


# Two dancers of one capture at 165 BPM, the second with another style and capture jitter,
# 20 ms behind; the second file trimmed by 8 frames at its start and 3 at its end (0.76 % of
# its length: more than the 0.5 % the takes of a routine had to agree within before).
def lead(seconds=16.0):
    return routine_dancer(165.0, arms=1.0, knees=0.6, seed=5, seconds=seconds)


def partner(seconds=16.0):
    return _trimmed(routine_dancer(165.0, arms=0.8, knees=0.8, offset=-0.02, noise=0.002, seed=6, seconds=seconds), 8, 3)


def test_pair_trimmed_by_a_few_frames_shares_one_beat_sequence():
    a, b = lead(), partner()
    assert a.n_frames - b.n_frames == 11
    ta, tb = estimate_tempi([a, b], sources=["x/lead.bvh", "y/partner.bvh"])
    assert ta.shared_with == tb.shared_with == 2
    assert ta.bpm == tb.bpm
    assert ta.danced_with == ("y/partner.bvh",) and tb.danced_with == ("x/lead.bvh",)
    # One beat sequence on the capture's clock: the partner's beats, moved back by the 8
    # trimmed frames, are the lead's, each on its own dancer's minimum (20 ms apart).
    sa = np.array([s for s, _, _ in cut_segments(ta)]) / a.fps
    sb = (np.array([s for s, _, _ in cut_segments(tb)]) + 8) / b.fps
    n = min(len(sa), len(sb))
    assert n >= 4 and abs(len(sa) - len(sb)) <= 1
    np.testing.assert_allclose(sb[:n], sa[:n], atol=0.05)


def test_calm_dancer_of_a_trio_is_found_and_does_not_drag_the_tempo():
    """Three dancers of one capture, the third much calmer (small knee bends, more jitter than
    movement in its arms), in three folders: alone it is found at twice the others' tempo
    (the trio of the issue: 117.7/150.0/117.7). Found from the motion, it joins the others'
    beat sequence at the lively dancers' tempo. Before, takes had to agree in tempo (within
    8 %) to be pooled, so the calm one kept its own."""
    trio = [routine_dancer(165.0, arms=1.0, knees=0.6, seed=5, seconds=20.0),
            routine_dancer(165.0, arms=0.8, knees=0.8, offset=-0.02, noise=0.002, seed=6, seconds=20.0),
            routine_dancer(165.0, arms=0.1, knees=0.4, offset=0.02, noise=0.004, seed=7, seconds=20.0)]
    alone = [estimate_tempo(m).bpm for m in trio]
    print("alone", [round(b, 1) for b in alone])
    assert alone[2] / alone[0] > 1.5  # the case is a real one: alone the calm dancer disagrees
    tempi = estimate_tempi(trio, sources=["a/1.bvh", "b/2.bvh", "c/3.bvh"])
    print("together", [round(t.bpm, 1) for t in tempi])
    assert all(t.shared_with == 3 for t in tempi)
    assert len({t.bpm for t in tempi}) == 1
    assert tempi[0].bpm == pytest.approx(alone[0], rel=0.01)  # the lively dancers' tempo, not the calm one's
    assert set(tempi[2].danced_with) == {"a/1.bvh", "b/2.bvh"}
    assert all(len(cut_segments(t)) >= 5 for t in tempi)


def _unrelated(bpm, seconds, offset, seed):
    return routine_dancer(bpm, arms=0.9, knees=0.7, offset=offset, noise=0.002, seed=seed, seconds=seconds)


def test_pair_is_found_in_a_batch_with_unrelated_takes_of_the_same_length():
    """The trimmed pair imported with three unrelated takes whose lengths lie within 0.1 s of
    theirs (one at the pair's very tempo, 0.14 s = 0.4 beat off: beyond what a trim and the lag
    window explain): only the pair is grouped."""
    others = [_unrelated(150.0, 16.05, 0.11, 21), _unrelated(178.0, 15.95, 0.0, 22),
              _unrelated(165.0, 16.0, 0.14, 23)]
    takes = [others[0], lead(), others[1], partner(), others[2]]
    assert find_danced_together([_curves(m) for m in takes]) == [[1, 3]]
    tempi = estimate_tempi(takes)
    assert [t.shared_with for t in tempi] == [1, 2, 1, 2, 1]
    assert tempi[1].bpm == tempi[3].bpm


def test_unrelated_takes_of_equal_length_and_close_tempo_are_not_paired():
    """Two takes danced apart, equally long, 2 % apart in tempo (they drift a beat apart over
    the take): not danced together, each keeps its own tempo. Before, equal lengths and tempi
    within 8 % were enough to pool them into one tempo."""
    a, b = _unrelated(150.0, 20.0, 0.0, 11), _unrelated(153.0, 20.0, 0.0, 12)
    assert a.n_frames == b.n_frames
    score, _ = pair_score(_curves(a), _curves(b))
    assert score < 0.2, score
    ta, tb = estimate_tempi([a, b])
    assert ta.shared_with == tb.shared_with == 1 and ta.danced_with == tb.danced_with == ()
    assert ta.bpm == pytest.approx(150.0, rel=0.01) and tb.bpm == pytest.approx(153.0, rel=0.01)


def test_cmu_take_names():
    assert same_take_names("d/60_04_scaled.bvh", "61_04_scaled.bvh")
    assert same_take_names("60_4.bvh", "61_04.bvh")
    assert not same_take_names("60_04_scaled.bvh", "61_05_scaled.bvh")
    assert not same_take_names("60_04.bvh", "60_04-copy.bvh")  # one subject: not two dancers
    assert not same_take_names("lead.bvh", "follow.bvh")


def test_forced_and_never_as_before():
    """``routine=True`` groups every take (a folder imported as one routine), ``False`` none."""
    a, b = _unrelated(150.0, 12.0, 0.0, 11), _unrelated(176.0, 14.0, 0.0, 12)
    assert [t.shared_with for t in estimate_tempi([a, b], routine=True)] == [2, 2]
    assert [t.shared_with for t in estimate_tempi([lead(), partner()], routine=False)] == [1, 1]


@pytest.mark.realdata
def test_the_seven_salsa_pairs_are_found_whatever_they_are_imported_with(motions_dir):
    """Every shared take imported together: each salsa take is found danced
    with its partner (60_k with 61_k) and no other take; the two exports of 05_20 are one capture."""
    from engine.library.importing import find_bvh_files

    files, _ = find_bvh_files([motions_dir])
    tempi = estimate_tempi([_canonical(p) for p in files], sources=[str(p) for p in files])
    found = {p.name: sorted(os.path.basename(s) for s in t.danced_with) for p, t in zip(files, tempi)}
    print(found)
    for k in range(1, 8):
        assert found[f"60_0{k}_scaled.bvh"] == [f"61_0{k}_scaled.bvh"]
        assert found[f"61_0{k}_scaled.bvh"] == [f"60_0{k}_scaled.bvh"]
        a, b = (tempi[files.index(motions_dir / "cmu_salsa_daz_scaled" / f"6{s}_0{k}_scaled.bvh")] for s in (0, 1))
        assert a.bpm == b.bpm
    assert found["05_20-mb.bvh"] == ["05_20-daz.bvh"]
    assert found["94_01.bvh"] == [] and found["dataset-1_dance-short_normal_001.bvh"] == []


def _partner_later(db, a, b):
    """Import ``a``, then ``b`` into the same library: ``a``'s cut before, then both cuts after."""
    from engine.library.store import Library

    with Library.open(db) as lib:
        lib.import_paths([a])
        before = _cuts(lib, a)
        lib.import_paths([b])
        return before, _cuts(lib, a), _cuts(lib, b)


def _cuts(lib, path):
    take = next(t for t in lib.takes if t.path == str(path))
    segs = sorted((s for s in lib.segments if s.take_id == take.id and not s.mirrored), key=lambda s: s.index)
    return take, [(s.id, s.start_frame, s.end_frame) for s in segs]


def test_new_take_joins_its_partner_already_in_the_library(tmp_path):
    """The lead imported first (its own folder), its trimmed partner later (another folder):
    the partner is found danced with the library take and counts its beats (its tempo, its
    bars on the capture's clock); the library take is not re-cut (same segments, same ids).
    Imported with ``--separate`` the partner keeps its own cut."""
    from engine.formats.bvh import write_bvh
    from engine.library.store import Library

    a, b = tmp_path / "lead" / "lead.bvh", tmp_path / "partner" / "partner.bvh"
    for path, m in ((a, lead()), (b, partner())):
        path.parent.mkdir()
        write_bvh(path, m)
    before, (ta, cuts_a), (tb, cuts_b) = _partner_later(tmp_path / "lib.sqlite", a, b)
    assert (ta, cuts_a) == before  # the library take is as it was
    assert tb.bpm == ta.bpm
    sa = np.array([s for _, s, _ in cuts_a]) / ta.fps
    sb = (np.array([s for _, s, _ in cuts_b]) + 8) / tb.fps  # the partner's file starts 8 frames later
    n = min(len(sa), len(sb))
    assert n >= 4
    np.testing.assert_allclose(sb[:n], sa[:n], atol=0.05)
    with Library.open(tmp_path / "lib2.sqlite") as lib:
        lib.import_paths([a])
        lib.import_paths([b], routine=False)
        alone = estimate_tempo(partner())
        assert _cuts(lib, b)[0].bpm == pytest.approx(alone.bpm, rel=1e-6)


@pytest.mark.realdata
def test_salsa_takes_of_other_pairs_cut_to_the_same_length_are_not_paired(motions_dir):
    """Every lead ``60_k`` against every follower ``61_j`` (j ≠ k), the longer one cut to the
    other's length (so the files agree, and only the motion can tell; the names give no
    support): none is danced together; every true pair is (its follower 3 frames shorter)."""
    from engine.library.danced_together import danced_together

    folder = motions_dir / "cmu_salsa_daz_scaled"
    takes = {(s, k): _canonical(folder / f"6{s}_0{k}_scaled.bvh") for s in (0, 1) for k in range(1, 8)}
    curves = {key: _curves(m) for key, m in takes.items()}
    paired = []
    for k in range(1, 8):
        for j in range(1, 8):
            a, b = takes[(0, k)], takes[(1, j)]
            extra = 3 if j == k else 0  # the true pair: the follower 3 frames shorter
            if b.n_frames >= a.n_frames:  # only the longer one is cut: a file cannot grow
                ca, cb = curves[(0, k)], _curves(_trimmed(b, 0, b.n_frames - a.n_frames + extra))
            else:
                ca, cb = _curves(_trimmed(a, 0, a.n_frames - b.n_frames)), curves[(1, j)]
            if danced_together(ca, cb, f"60_0{k}", "x"):
                paired.append((k, j))
    assert sorted(paired) == [(k, k) for k in range(1, 8)], paired


@pytest.mark.realdata
def test_salsa_follower_imported_later_joins_its_lead_in_the_library(motions_dir, tmp_path):
    """60_03 imported first, 61_03 later: the follower is found danced with the library's lead,
    takes its tempo and bars (segments start together), and the lead keeps its cut."""
    folder = motions_dir / "cmu_salsa_daz_scaled"
    a, b = folder / "60_03_scaled.bvh", folder / "61_03_scaled.bvh"
    before, (ta, cuts_a), (tb, cuts_b) = _partner_later(tmp_path / "lib.sqlite", a, b)
    assert (ta, cuts_a) == before
    assert tb.bpm == ta.bpm
    sa, sb = (np.array([s for _, s, _ in c]) / ta.fps for c in (cuts_a, cuts_b))
    print(ta.bpm, np.round(sa, 2), np.round(sb, 2))
    n = min(len(sa), len(sb))
    assert n >= 4 and abs(len(sa) - len(sb)) <= 1
    np.testing.assert_allclose(sb[:n], sa[:n], atol=0.05)
