"""A take's tempo under capture jitter (issue 23, item 4): every shared take keeps its tempo
within 2 % under 1° of joint and 5 mm of root jitter, five seeds each
(``engine.motion.jitter.capture_jitter``; the per-take figures: ``bench/bench_levels.py --only jitter``)."""
from __future__ import annotations

import numpy as np
import pytest

from engine.formats.takes import load_canonical
from engine.library.tempo_groups import estimate_tempi
from engine.motion.jitter import capture_jitter

from test_motion_beats import periodic_motion, stepping_dancer

SEEDS = range(5)
LIMIT = 0.02


def _bpm(m) -> float:
    return estimate_tempi([m])[0].bpm


def test_capture_jitter_draws_the_asked_amounts():
    m = periodic_motion(120.0, seconds=4.0, seed=1)
    j = capture_jitter(m, 3)
    turn = np.abs(np.sum(m.local_rot * j.local_rot, axis=-1)).clip(0, 1)
    angle = np.degrees(2 * np.arccos(turn))
    assert np.sqrt(np.mean(angle ** 2)) == pytest.approx(1.0, rel=0.05)
    assert np.std(j.root_pos - m.root_pos) == pytest.approx(0.005, rel=0.05)
    np.testing.assert_array_equal(capture_jitter(m, 3).local_rot, j.local_rot)  # seeded


@pytest.mark.parametrize("make", [lambda: stepping_dancer(172.0, seed=3), lambda: periodic_motion(131.0, seed=5)])
def test_generated_takes_keep_their_tempo_under_jitter(make):
    m = make()
    ref = _bpm(m)
    got = [_bpm(capture_jitter(m, s)) for s in SEEDS]
    assert max(abs(b / ref - 1.0) for b in got) <= LIMIT, (ref, got)


@pytest.mark.realdata
def test_every_shared_take_keeps_its_tempo_under_jitter(motions_dir):
    """94_01 moved from 183 to 207 BPM (seed 2) before the deceleration curve was taken from
    a smoothed speed: its periodicity is weak and its peak flat (docs/decisions/014)."""
    files = sorted(motions_dir.rglob("*.bvh"))
    assert len(files) == 18
    bad = {}
    for p in files:
        m = load_canonical(p)
        ref = _bpm(m)
        got = [_bpm(capture_jitter(m, s)) for s in SEEDS]
        worst = max(abs(b / ref - 1.0) for b in got)
        print(f"{p.stem}: {ref:.1f} -> {[round(b, 1) for b in got]} ({100 * worst:.1f} %)")
        if worst > LIMIT:
            bad[p.stem] = (round(ref, 1), [round(b, 1) for b in got])
    assert not bad, bad
