"""Fixing one take's tempo (issue 15, item 2): ``Library.recut_take`` cuts it again on
a given grid, keeps the ids of segments whose frames did not change, and
``take_cut``/``restore_cut`` put the old cut back exactly (the editor's undo)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from engine.library.store import Library
from engine.library.motion_curves import beat_curve

from test_library import lib  # noqa: F401  (two generated takes: 100 BPM 10 s, 130 BPM 8 s)
from test_motion_beats import periodic_motion


def _cut(lib, take_id):
    return {(s.mirrored, s.start_frame, s.end_frame): s.id for s in lib.segments if s.take_id == take_id}


def test_recut_on_a_given_grid(lib):
    a, b = lib.takes
    others = {s.id: (s.start_frame, s.end_frame) for s in lib.segments if s.take_id == b.id}
    first = lib.segment(min(_cut(lib, a.id).values())).start_frame / a.fps
    lib.recut_take(a.id, 50.0, first)  # half the tempo: 8 of the old beats in a segment
    t = lib.take(a.id)
    assert t.bpm == 50.0 and not t.tempo_uncertain
    segs = [s for s in lib.segments if s.take_id == a.id and not s.mirrored]
    period = 60.0 / 50.0 * a.fps
    assert len(segs) == int((a.n_frames - 1 - first * a.fps) / period) // 4
    for s in segs:  # a regular grid from the first beat, 4 beats a segment
        np.testing.assert_allclose(s.beat_frames[1:4], first * a.fps + period * (4 * s.index + np.arange(1, 4)))
        assert s.end_frame - s.start_frame == pytest.approx(4 * period, abs=1)
    assert len(lib.features) == len(lib) and lib.features.mirrored.sum() == len(lib) // 2
    # The other take is untouched.
    assert {s.id: (s.start_frame, s.end_frame) for s in lib.segments if s.take_id == b.id} == others


def test_unchanged_segments_keep_their_ids(lib):
    a = lib.takes[0]
    first = 1.0
    lib.recut_take(a.id, 100.0, first)
    ids = _cut(lib, a.id)
    # The grid one bar later: the first segment goes, every other keeps its frames and id.
    lib.recut_take(a.id, 100.0, first + 4 * 0.6)
    later = _cut(lib, a.id)
    kept = set(ids) & set(later)
    assert len(kept) == len(later) == len(ids) - 2  # the first segment and its mirrored twin are gone
    assert all(later[k] == ids[k] for k in kept)
    # A grid off by a quarter beat changes every segment: all new ids, none reused.
    lib.recut_take(a.id, 100.0, first + 0.15)
    moved = _cut(lib, a.id)
    assert not set(moved.values()) & set(ids.values())
    assert len(set(moved.values())) == len(moved)
    assert not set(moved.values()) & {s.id for s in lib.segments if s.take_id != a.id}


def test_restore_cut_puts_back_ids_tempo_and_features(lib, tmp_path):
    a = lib.takes[0]
    before = lib.take_cut(a.id)
    feats = np.array(lib.features.eig_vecs)
    segs = [(s.id, s.start_frame, s.end_frame, tuple(s.beat_frames)) for s in lib.segments]
    after = lib.recut_take(a.id, 75.0, 0.5)
    assert lib.take(a.id).bpm == 75.0 and [x[0] for x in segs] != [s.id for s in lib.segments]
    lib.restore_cut(before)  # undo
    assert [(s.id, s.start_frame, s.end_frame, tuple(s.beat_frames)) for s in lib.segments] == segs
    np.testing.assert_array_equal(lib.features.eig_vecs, feats)
    assert lib.take(a.id).bpm == pytest.approx(100.0, rel=0.02)
    lib.restore_cut(after)  # redo: the same ids as the first time
    redone = [s.id for s in lib.segments if s.take_id == a.id]
    assert sorted(redone) == sorted(r[0] for r in after["segments"])
    # Saved: the library file has it when reopened, and a rebuild would cut it the same (manifest).
    with Library.open(lib.path) as again:
        assert again.take(a.id).bpm == 75.0
        assert sorted(s.id for s in again.segments if s.take_id == a.id) == sorted(redone)
    entry = [e for e in json.loads(lib.manifest_path.read_text())["sources"] if e["path"] == "a.bvh"][0]
    assert (entry["bpm"], entry["first_beat"]) == (75.0, 0.5)


def test_beat_curve_dips_on_the_beats():
    m = periodic_motion(120.0, seconds=8.0, fps=60.0, seed=3)
    t, speed = beat_curve(m)
    assert len(t) == len(speed) and t[-1] == pytest.approx(8.0 - 1 / 60.0, abs=0.02)
    from scipy.signal import argrelextrema

    dips = t[argrelextrema(speed, np.less, order=20)[0]]
    gaps = np.diff(dips[(dips > 1.0) & (dips < 7.0)])
    assert np.median(gaps) == pytest.approx(0.5, rel=0.05)  # 120 BPM
