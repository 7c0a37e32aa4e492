"""The take analysis ``add_take`` stores (engine.library.take_analysis.analyse_take), with no
database, and the digests of engine.hashing."""
from __future__ import annotations

import hashlib
import sqlite3

import numpy as np
import pytest

from engine.library import features as feat
from engine.errors import InputError
from engine.hashing import array_digest, file_sha256
from engine.library.store import Library
from engine.library.take_analysis import FEATURE_WIDTH, analyse_take
from engine.motion.skeleton import mirror

from test_motion_beats import periodic_motion


@pytest.fixture
def no_sqlite(monkeypatch):
    """The analysis must not open a database."""
    def refuse(*a, **k):
        raise AssertionError("analyse_take opened a database")
    monkeypatch.setattr(sqlite3, "connect", refuse)


def test_a_given_tempo_cuts_four_beats_per_segment(no_sqlite):
    fps, bpm = 60.0, 120.0
    motion = periodic_motion(bpm, seconds=10.0, fps=fps, seed=3)
    a = analyse_take(motion, bpm=bpm, first_beat=0.0, mirror=False, source="x.bvh")
    assert a.tempo.bpm == pytest.approx(bpm) and a.tempo.user_given
    # 4 beats at 120 BPM are 2 s = 120 frames; the cuts tile the take from frame 0.
    starts = [c[0] for c in a.cuts]
    assert starts[0] == 0 and np.all(np.diff(starts) == 120)
    for start, end, beats in a.cuts:
        assert end - start == 120
        np.testing.assert_allclose(beats, start + np.arange(5) * 30.0, atol=1e-6)
    assert a.features.shape == (len(a.cuts), FEATURE_WIDTH) and a.features.dtype == np.float32
    assert not a.mirrored and len(a.intensity) == len(a.cuts)


def test_mirrored_twins_follow_the_originals_and_are_the_mirror_images(no_sqlite):
    motion = periodic_motion(100.0, seconds=10.0, seed=1)
    a = analyse_take(motion, mirror=True)
    n = len(a.cuts)
    assert a.mirrored and a.features.shape == (2 * n, FEATURE_WIDTH)
    # Row n + i is segment i of the mirrored motion, analysed on its own (an independent route).
    spans = [(s, e) for s, e, _ in a.cuts]
    own = feat.take_features(mirror(motion), spans)
    np.testing.assert_allclose(a.intensity[n:], own["intensity"], rtol=1e-6)
    np.testing.assert_allclose(a.intensity[:n], a.intensity[n:], rtol=1e-9)


def test_too_short_a_take_is_refused_naming_it(no_sqlite):
    motion = periodic_motion(60.0, seconds=2.0, fps=60.0)
    with pytest.raises(InputError, match="too short for one 4-beat segment") as info:
        analyse_take(motion, bpm=60.0, first_beat=0.0, source="short.bvh")
    assert info.value.path == "short.bvh"


def test_add_take_stores_exactly_the_analysis(tmp_path):
    motion = periodic_motion(110.0, seconds=9.0, seed=5)
    a = analyse_take(motion, mirror=True, source="t.bvh")
    with Library.open(tmp_path / "lib.sqlite") as lib:
        info = lib.add_take(motion, "t.bvh")
        assert info.n_segments == len(a.features) and info.bpm == pytest.approx(a.tempo.bpm)
        segs = lib.segments
        assert [(s.start_frame, s.end_frame) for s in segs] == [(c[0], c[1]) for c in a.cuts] * 2
        np.testing.assert_array_equal(lib.features.intensity, a.intensity)
        # the stored float32 rows are the analysis' rows, column for column
        stored = np.concatenate([np.asarray(getattr(lib.features, name), dtype=np.float32).reshape(len(segs), -1)
                                 for name in feat.FEATURE_SHAPES], axis=1)
        np.testing.assert_array_equal(stored, a.features)


def test_file_sha256_is_the_digest_of_the_whole_file_across_chunks(tmp_path):
    data = np.random.default_rng(0).integers(0, 256, (3 << 20) + 17, dtype=np.uint8).tobytes()
    p = tmp_path / "big.bin"
    p.write_bytes(data)
    assert file_sha256(p) == hashlib.sha256(data).hexdigest()
    with pytest.raises(OSError):
        file_sha256(tmp_path / "missing.bin")


def test_array_digest_counts_bytes_dtype_order_and_numbers():
    a = np.arange(12, dtype=np.float64).reshape(3, 4)
    expect = hashlib.sha256(a.tobytes() + repr(30.0).encode()).hexdigest()
    assert array_digest(a, 30) == expect
    assert array_digest(a.T.copy().T, 30.0) == expect  # a Fortran-ordered copy counts in C order
    assert array_digest(a.astype(np.float32), 30) != expect
    assert array_digest(a, 30.000001) != expect
