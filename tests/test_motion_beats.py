"""Motion tempo from kinematics and 4-count cutting (engine.library.motion_tempo, motion_beats,
tempo_groups, cutting, motion_curves)."""
from __future__ import annotations

import numpy as np
import pytest

from engine.motion import quat
from engine.library.cutting import cut_segments
from engine.library.motion_tempo import estimate_tempo
from engine.library.tempo_groups import estimate_tempi
from engine.motion.skeleton import CANONICAL, CANONICAL_HIP_HEIGHT, J, Motion


def _rot(axis, angles):
    """Quaternions (F, 4) for rotations by ``angles`` (F,) about a unit ``axis``."""
    half = np.asarray(angles) * 0.5
    axis = np.asarray(axis, dtype=np.float64)
    return np.concatenate([np.sin(half)[:, None] * axis, np.cos(half)[:, None]], axis=1)


def _swing_and_bend(F, swing, knee) -> np.ndarray:
    """Local rotations ``(F, J, 4)``: the arms swing about the forward axis by
    ``swing`` and the knees bend by ``knee`` (rad, per frame), hips half back."""
    rot = np.tile(quat.IDENTITY, (F, CANONICAL.n_joints, 1))
    fwd = (0.0, 0.0, 1.0)
    rot[:, J["LeftArm"]] = _rot(fwd, swing - 1.0)
    rot[:, J["RightArm"]] = _rot(fwd, 1.0 - swing)
    rot[:, J["LeftForeArm"]] = _rot((0.0, 1.0, 0.0), 0.5 * swing)
    for name in ("LeftLeg", "RightLeg"):
        rot[:, J[name]] = _rot((1.0, 0.0, 0.0), knee)
    for name in ("LeftUpLeg", "RightUpLeg"):
        rot[:, J[name]] = _rot((1.0, 0.0, 0.0), -0.5 * knee)
    return rot


def periodic_motion(bpm, *, seconds=20.0, fps=120.0, seed=0, minima_per_beat=1.0, still_lead=0.0,
                    tpose_frame=False, turn_rate=0.3):
    """A canonical dance whose speed minima fall ``minima_per_beat`` times per beat.

    Arms swing about the forward axis and the knees bend, both reaching their
    extremes (zero speed) at the same instants; amplitudes drift slowly and a
    little noise is added, so the answer is known but not trivial. The dancer
    turns slowly (``turn_rate`` rad/s). ``still_lead`` seconds of standing come
    first; ``tpose_frame`` replaces frame 0 by the T-pose (a calibration frame).
    """
    rng = np.random.default_rng(seed)
    n_lead = int(round(still_lead * fps))
    F = int(round(seconds * fps)) + n_lead
    t = np.maximum(np.arange(F) / fps - n_lead / fps, 0.0)
    f = bpm / 60.0 * minima_per_beat  # speed minima per second
    amp = 1.0 + 0.2 * np.sin(0.37 * t + seed)
    swing = 0.6 * amp * np.cos(np.pi * f * t)
    swing[:n_lead] = 0.6 * amp[:n_lead]
    knee = 0.2 * amp * (1.0 - np.cos(np.pi * f * t))
    knee[:n_lead] = 0.0
    rot = _swing_and_bend(F, swing, knee)
    rot[:, 0] = quat.from_yaw(turn_rate * t)
    rot += rng.normal(0.0, 0.0005, rot.shape)
    rot = quat.normalize(rot)
    root = np.zeros((F, 3))
    root[:, 1] = CANONICAL_HIP_HEIGHT - 0.05 * knee
    root[:, 0] = 0.2 * np.sin(0.2 * t)
    if tpose_frame:
        rot[0] = quat.IDENTITY
        root[0] = (0.0, CANONICAL_HIP_HEIGHT, 0.0)
    return Motion(skeleton=CANONICAL, root_pos=root, local_rot=rot, fps=fps)


def decimate(motion, step):
    """The same take at ``fps / step`` (every ``step``-th frame)."""
    return Motion(motion.skeleton, motion.root_pos[::step], motion.local_rot[::step], motion.fps / step)


@pytest.mark.parametrize("bpm", [84.0, 100.0, 120.0, 137.0, 165.0])
def test_tempo_of_periodic_motion_within_two_percent(bpm):
    tempo = estimate_tempo(periodic_motion(bpm, seed=int(bpm)))
    assert abs(tempo.bpm - bpm) / bpm < 0.02, tempo.bpm
    assert not tempo.uncertain
    assert tempo.confidence >= 0.5
    # Beats a beat apart, landing on the speed minima (integer beat times).
    ibi = np.diff(tempo.beat_frames) / tempo.fps
    assert np.median(ibi) == pytest.approx(60.0 / bpm, rel=0.02)
    beat_times = tempo.beat_frames / tempo.fps
    err = np.abs(beat_times - np.round(beat_times * bpm / 60.0) * 60.0 / bpm)
    assert np.median(err) < 0.015  # seconds


@pytest.mark.parametrize("minima_per_beat", [0.5, 2.0])
def test_octave_prior_picks_the_dance_tempo(minima_per_beat):
    # Minima every other beat (60/min) or on half-beats (240/min) of a 120 BPM dance.
    tempo = estimate_tempo(periodic_motion(120.0, minima_per_beat=minima_per_beat, seconds=24.0))
    assert tempo.bpm == pytest.approx(120.0, rel=0.02)


def test_octave_tie_is_uncertain():
    # Minima at 180/min: a 180 BPM dance or a 90 BPM one with half-beat
    # accents fit alike; the take keeps a best estimate and says so.
    tempo = estimate_tempo(periodic_motion(180.0, seed=3), source="fast.bvh")
    assert tempo.uncertain
    assert min(abs(tempo.bpm - 180.0) / 180.0, abs(tempo.bpm - 90.0) / 90.0) < 0.02
    assert "fast.bvh" in tempo.warning and "fits almost as well" in tempo.warning
    assert tempo.confidence <= 0.5


def test_tempo_does_not_depend_on_frame_rate():
    m = periodic_motion(112.0, fps=120.0, seed=3)
    bpms = [estimate_tempo(decimate(m, s)).bpm for s in (1, 2, 4)]  # 120, 60, 30 fps
    assert max(bpms) / min(bpms) < 1.01, bpms
    # And the beats fall at the same times.
    b120 = estimate_tempo(m).beat_frames / 120.0
    b30 = estimate_tempo(decimate(m, 4)).beat_frames / 30.0
    n = min(len(b120), len(b30))
    assert np.median(np.abs(b120[:n] - b30[:n])) < 0.03


def test_calibration_frame_and_still_start_are_skipped():
    m = periodic_motion(120.0, tpose_frame=True, still_lead=2.0)
    tempo = estimate_tempo(m)
    assert tempo.active[0] >= 1
    assert tempo.bpm == pytest.approx(120.0, rel=0.02)
    assert tempo.beat_frames[0] >= 2.0 * 120 - 0.25 * 60  # no beat inside the still lead-in
    segs = cut_segments(tempo)
    assert segs[0][0] >= tempo.active[0]


def test_calibration_frame_detected_in_otherwise_moving_take():
    m = periodic_motion(120.0, tpose_frame=True)
    tempo = estimate_tempo(m)
    assert tempo.active[0] == 4  # frame 0 skipped; the analysis starts at the next 30 Hz sample (1/30 s)
    assert all(start >= 1 for start, _, _ in cut_segments(tempo))


def test_user_bpm_and_first_beat_override():
    m = periodic_motion(120.0)
    tempo = estimate_tempo(m, bpm=90.0, first_beat=0.25)
    assert tempo.bpm == 90.0 and tempo.user_given and not tempo.uncertain and tempo.confidence == 1.0
    expected = (0.25 + np.arange(len(tempo.beat_frames)) * 60.0 / 90.0) * m.fps
    np.testing.assert_allclose(tempo.beat_frames, expected)
    # With only the BPM given, beats follow the motion at that tempo.
    only_bpm = estimate_tempo(m, bpm=120.0)
    assert np.median(np.diff(only_bpm.beat_frames)) == pytest.approx(60.0, abs=1.0)


def test_user_first_beat_alone_keeps_the_estimated_tempo():
    m = periodic_motion(126.0, seconds=12.0)
    tempo = estimate_tempo(m, first_beat=1.0)
    assert tempo.bpm == pytest.approx(126.0, rel=0.02) and not tempo.user_given
    assert tempo.beat_frames[0] == pytest.approx(1.0 * m.fps)
    np.testing.assert_allclose(np.diff(tempo.beat_frames), 60.0 / tempo.bpm * m.fps)


def wandering_motion(seed: int = 7) -> Motion:
    """20 s of smoothed random joint angles: movement without periodicity."""
    from scipy.ndimage import gaussian_filter1d

    rng = np.random.default_rng(seed)
    F, fps = 2400, 120.0
    angles = gaussian_filter1d(rng.normal(0, 1, (F, 4)), sigma=fps * 0.25, axis=0) * 8
    angles += np.cumsum(rng.normal(0, 0.02, (F, 4)), axis=0)
    rot = np.tile(quat.IDENTITY, (F, CANONICAL.n_joints, 1))
    for k, name in enumerate(("LeftArm", "RightArm", "LeftLeg", "RightForeArm")):
        rot[:, J[name]] = _rot((0.0, 0.0, 1.0), angles[:, k])
    root = np.tile([0.0, CANONICAL_HIP_HEIGHT, 0.0], (F, 1))
    return Motion(CANONICAL, root, rot, fps)


def test_motion_without_periodicity_is_uncertain_with_a_warning():
    m = wandering_motion()
    tempo = estimate_tempo(m, source="wander.bvh")
    assert tempo.uncertain
    assert "wander.bvh" in tempo.warning and "--bpm" in tempo.warning and "--first-beat" in tempo.warning
    assert tempo.confidence < 0.5
    assert len(tempo.beat_frames) > 4  # still imported with its best estimate


def test_cut_segments_tile_the_take_in_four_beats():
    m = periodic_motion(128.0, seconds=15.0)
    tempo = estimate_tempo(m)
    segs = cut_segments(tempo)
    assert len(segs) == (len(tempo.beat_frames) - 1) // 4
    for (a, b, beats), nxt in zip(segs, segs[1:] + [None]):
        assert beats.shape == (5,)
        assert beats[0] == a and beats[-1] == b
        assert np.all(np.diff(beats) > 0)
        assert 0 <= a < b <= m.n_frames
        if nxt is not None:
            assert nxt[0] == b
        # four beats of 128 BPM
        assert (b - a) / m.fps == pytest.approx(4 * 60.0 / 128.0, rel=0.05)


# --------------------------------------------------------------- real data
def _canonical(path):
    from engine.formats.takes import load_canonical

    return load_canonical(path)


@pytest.mark.realdata
def test_real_takes_frame_rate_invariance(motions_dir):
    m = _canonical(motions_dir / "cmu_cgspeed" / "05_20-mb.bvh")
    bpms = [estimate_tempo(decimate(m, s)).bpm for s in (1, 2, 4)]
    print("05_20-mb at 120/60/30 fps:", [round(b, 1) for b in bpms])
    assert max(bpms) / min(bpms) < 1.03, bpms


# --------------------------------------------------- dancers of one routine
def routine_dancer(bpm=120.0, *, arms=1.0, knees=1.0, offset=0.0, noise=0.0005, seconds=24.0, fps=120.0, seed=0):
    """One dancer of a generated routine: arms swing on every beat, knees bend every
    other beat; ``arms``/``knees`` scale the two (dancers differ in style), ``offset``
    seconds shifts this dancer's timing, ``noise`` is capture jitter (rad)."""
    rng = np.random.default_rng(seed)
    F = int(round(seconds * fps))
    t = np.arange(F) / fps - offset
    f = bpm / 60.0
    swing = 0.6 * arms * np.cos(np.pi * f * t)
    knee = 0.35 * knees * (1.0 - np.cos(np.pi * f * t / 2.0))
    rot = _swing_and_bend(F, swing, knee)
    rot[:, 0] = quat.from_yaw(0.2 * t)
    rot = quat.normalize(rot + rng.normal(0.0, noise, rot.shape))
    root = np.zeros((F, 3))
    root[:, 1] = CANONICAL_HIP_HEIGHT - 0.05 * knee
    return Motion(skeleton=CANONICAL, root_pos=root, local_rot=rot, fps=fps)


# A routine at 165 BPM: alone, the arms-only dancer is found at 165 and the
# knees-only one at 82.5 (minima every other beat); danced together they must agree.
TRIO = [dict(arms=1.0, knees=0.0, offset=0.0, seed=1),
        dict(arms=0.0, knees=1.5, offset=0.04, noise=0.004, seed=2),
        dict(arms=0.4, knees=1.0, offset=-0.03, noise=0.002, seed=3)]


@pytest.mark.parametrize("routine", [None, True])
def test_trio_of_one_routine_agrees(routine):

    dancers = [routine_dancer(165.0, **d) for d in TRIO]
    alone = [estimate_tempo(m).bpm for m in dancers]
    together = estimate_tempi(dancers, routine=routine)
    bpms = [t.bpm for t in together]
    print("alone", [round(b, 1) for b in alone], "together", [round(b, 1) for b in bpms])
    assert max(alone) / min(alone) > 1.5  # the case is a real one: alone they disagree
    assert max(bpms) / min(bpms) < 1.03
    assert bpms[0] == pytest.approx(165.0, rel=0.03) or bpms[0] == pytest.approx(82.5, rel=0.03)
    # Each dancer's beats follow its own timing (the offsets), one beat grid per dancer.
    assert all(len(cut_segments(t)) >= 5 for t in together)


def test_group_keeps_unrelated_tempi_of_one_style():
    """Takes of one folder at 96–132 BPM are different tempi, not level errors: none moves."""

    bpms = [96.0 + 9 * i for i in range(5)]
    takes = [periodic_motion(b, seconds=10.0 + 4 * (i % 3), seed=10 + i) for i, b in enumerate(bpms)]
    got = [t.bpm for t in estimate_tempi(takes)]
    for b, g in zip(bpms, got):
        assert g == pytest.approx(b, rel=0.02)


def test_same_take_at_any_frame_rate_gives_the_same_segments():
    for bpm, seed in ((112.0, 3), (137.0, 5), (165.0, 8)):
        m = periodic_motion(bpm, fps=240.0, seed=seed, seconds=21.3)
        counts = [len(cut_segments(estimate_tempo(decimate(m, s)))) for s in (1, 2, 4, 8, 10)]  # 240..24 fps
        assert len(set(counts)) == 1, (bpm, counts)


def test_capture_jitter_is_harmless():
    m = periodic_motion(128.0, seed=4)
    rng = np.random.default_rng(0)
    noisy = Motion(m.skeleton, m.root_pos + rng.normal(0, 0.003, m.root_pos.shape),
                   quat.normalize(m.local_rot + rng.normal(0, 0.01, m.local_rot.shape)), m.fps)
    assert estimate_tempo(noisy).bpm == pytest.approx(estimate_tempo(m).bpm, rel=0.01)


@pytest.mark.realdata
def test_real_routines_agree_and_one_level_per_style(motions_dir):

    salsa = sorted((motions_dir / "cmu_salsa_daz_scaled").glob("*.bvh"))
    tempi = dict(zip([p.stem[:5] for p in salsa], estimate_tempi([_canonical(p) for p in salsa])))
    print({k: round(t.bpm, 1) for k, t in tempi.items()})
    for k in range(1, 8):
        a, b = tempi[f"60_0{k}"].bpm, tempi[f"61_0{k}"].bpm
        assert max(a, b) / min(a, b) < 1.03, (k, a, b)
    bpms = [t.bpm for t in tempi.values()]
    assert max(bpms) / min(bpms) < 1.3  # one metrical level (84 vs 165 before)
    cg = [_canonical(motions_dir / "cmu_cgspeed" / f) for f in ("05_20-mb.bvh", "05_20-daz.bvh")]
    a, b = (t.bpm for t in estimate_tempi(cg))
    assert max(a, b) / min(a, b) < 1.03


@pytest.mark.realdata
def test_real_take_segment_count_does_not_depend_on_frame_rate(motions_dir):
    for name in ("94_01.bvh", "05_20-mb.bvh"):
        m = _canonical(motions_dir / "cmu_cgspeed" / name)
        counts = [len(cut_segments(estimate_tempo(decimate(m, s)))) for s in (1, 2, 4)]
        assert len(set(counts)) == 1, (name, counts)


def accented_motion(bpm=120.0, *, accent_phase=0, fps=120.0, seconds=16.0, seed=4):
    """``periodic_motion`` with a sharp forearm flick (a jerk spike) on every 4th beat,
    beats ``accent_phase``, ``accent_phase + 4``, … counted from t = 0 (the swing's extremes)."""
    m = periodic_motion(bpm, seconds=seconds, fps=fps, seed=seed, turn_rate=0.0)
    t = np.arange(m.n_frames) / fps
    period = 60.0 / bpm
    flick = sum(np.exp(-0.5 * ((t - c) / 0.025) ** 2) for c in np.arange(accent_phase, 200, 4) * period
                if c < seconds)
    rot = m.local_rot.copy()
    rot[:, J["RightForeArm"]] = quat.normalize(quat.mul(rot[:, J["RightForeArm"]], _rot((0.0, 0.0, 1.0), 0.5 * flick)))
    return Motion(m.skeleton, m.root_pos, rot, fps)


@pytest.mark.parametrize("phase", [0, 1, 2, 3])
def test_bars_start_on_a_calm_beat_at_every_rate(phase):
    """A take whose every 4th beat jerks is cut between those beats, whichever of the
    four phases it jerks on, and the same way at 120, 60 and 30 fps (issue 15: joins
    land where the mocap itself is calm, so they are no rougher than mid-bar)."""
    m = accented_motion(accent_phase=phase)
    accents = np.arange(phase, 200, 4) * 0.5
    starts = []
    for step in (1, 2, 4):
        d = decimate(m, step)
        (tempo,) = estimate_tempi([d])
        cuts = cut_segments(tempo)
        assert len(cuts) >= 6
        s = np.array([a for a, _, _ in cuts]) / d.fps
        assert np.min(np.abs(s[:, None] - accents[None, :]), axis=1).min() > 0.2  # no cut on a flick
        starts.append(s)
        assert len(cuts) == len(starts[0])
    np.testing.assert_allclose(starts[1], starts[0], atol=1 / 30)
    np.testing.assert_allclose(starts[2], starts[0], atol=1 / 30)


# ------------------------------------------- the ends of a take at any frame rate
def captured_take(bpm=165.0, *, seconds=16.0, fps=120.0, lead=1.0, offset=0.0, seed=0):
    """A take as the salsa captures come: the T-pose blends into the first pose over
    1/30 s (four frames at 120 fps, one at 30), the dancer stands for ``lead`` seconds,
    dances (arms on every beat, knees every other), and slows to a fifth of the
    movement over the last 1.5 s. ``offset`` shifts this dancer's timing."""
    rng = np.random.default_rng(seed)
    F = int(round(seconds * fps))
    t = np.arange(F) / fps
    amp = np.clip((t - lead) / 0.3, 0.0, 1.0)
    amp *= np.where(t > seconds - 1.5, 0.22 + 0.78 * np.clip((seconds - t) / 0.4, 0.0, 1.0), 1.0)
    phase = np.pi * bpm / 60.0 * (t - offset)
    knee = 0.2 * amp * (1.0 - np.cos(phase / 2.0))
    rot = _swing_and_bend(F, 0.6 * amp * np.cos(phase) + 0.6, knee)
    rot[:, 0] = quat.from_yaw(0.2 * t)
    rot = quat.normalize(rot + rng.normal(0.0, 0.0005, rot.shape))
    root = np.zeros((F, 3))
    root[:, 1] = CANONICAL_HIP_HEIGHT - 0.05 * knee
    n = int(round(fps / 30.0))
    for i in range(n):  # the calibration blend
        w = i / n
        rot[i] = quat.normalize((1.0 - w) * quat.IDENTITY + w * rot[n])
        root[i] = (1.0 - w) * np.array([0.0, CANONICAL_HIP_HEIGHT + 0.1, 0.0]) + w * root[n]
    return Motion(skeleton=CANONICAL, root_pos=root, local_rot=rot, fps=fps)


@pytest.mark.parametrize("seed", [0, 3, 5, 6])
def test_captured_pair_is_cut_alike_at_120_60_and_30_fps(seed):
    """Two dancers of one routine, each a captured take with a calibration blend, a
    still lead-in and a slow ending, imported together at 120, 60 and 30 fps: the same
    cuts at every rate (within a 30 fps frame), none in the still lead-in. Before issue
    15's last fix the blend was counted in frames (two skipped at 120 fps, none at 30),
    what it left made the lead-in "moving", and beats tracked in that stillness moved
    the cuts by up to 58 ms between rates (the salsa takes' segment counts changed)."""
    pair = [captured_take(seed=seed), captured_take(seed=seed + 100, offset=0.02)]
    starts = []
    for step in (1, 2, 4):
        tempi = estimate_tempi([decimate(m, step) for m in pair])
        starts.append([np.array([a for a, _, _ in cut_segments(t)]) / t.fps for t in tempi])
    for k in range(2):
        counts = [len(s[k]) for s in starts]
        # 82.5 BPM (knees) alone and together: no feet step, and the other take no longer
        # votes for 165 (docs/decisions/014); 4-5 segments of 14.5 s.
        assert len(set(counts)) == 1 and counts[0] >= 4, counts
        assert starts[0][k][0] > 1.0  # after the lead-in
        for s in starts[1:]:
            np.testing.assert_allclose(s[k], starts[0][k], atol=1 / 30)


@pytest.mark.parametrize("seed", range(4))
def test_slow_ending_ends_the_active_part_where_the_dance_stops(seed):
    """A take that slows to about the stillness level for its last half second (61_04
    does): the active part ends where the dance does, whatever the jitter, not at the
    last jitter crossing of one threshold (that moved by half a second between 30 and
    120 fps and dropped two beats)."""
    from engine.library.motion_curves import STILL_LOW, _active_range

    fps = 120.0
    rng = np.random.default_rng(seed)
    dance = 1.0 + 0.8 * np.abs(np.sin(np.pi * 2.75 * np.arange(int(12 * fps)) / fps))  # median about 1.5
    level = STILL_LOW * np.median(dance)
    tail = level * (1.0 + 0.08 * rng.standard_normal(int(0.5 * fps)))
    speed = np.concatenate([dance, np.full(int(0.2 * fps), 0.5 * level), tail])
    start, stop = _active_range(speed, 0, fps)
    assert start == 0
    assert abs(stop / fps - 12.0) < 0.2, stop / fps


@pytest.mark.realdata
def test_every_shared_take_imported_together_cuts_alike_at_120_60_30_fps(motions_dir):
    """Every shared take decimated to 60 and 30 fps and imported together, as the
    library does (one ``estimate_tempi``): each take gets the same
    segment count at every rate (issue 15: 60_01 11/11/12, 60_06 and 61_04 10/10/9)."""
    from engine.library.importing import find_bvh_files

    files, _ = find_bvh_files([motions_dir])
    takes = [_canonical(p) for p in files]
    counts = {}
    for step in (1, 2, 4):
        # the 120 fps takes at 120, 60 and 30 fps; the 30 fps one (Bandai Namco) as it is
        tempi = estimate_tempi([decimate(m, max(1, round(m.fps / (120 / step)))) for m in takes],
                               sources=[p.stem for p in files])
        for p, t in zip(files, tempi):
            counts.setdefault(p.stem, []).append(len(cut_segments(t)))
    print(counts)
    assert sum(1 for p in files if p.stem[:3] in ("60_", "61_")) == 14
    differ = {k: v for k, v in counts.items() if len(set(v)) > 1}
    assert not differ, differ


# ------------------------------------- one take alone at 120, 60 and 30 fps
@pytest.mark.parametrize("take", ["dancer-2", "dancer-3", "captured-0", "captured-9"])
def test_the_same_take_alone_is_cut_alike_at_120_60_and_30_fps(take):
    """One take imported alone (``estimate_tempo``) at 120, 60 and 30 fps: the very same
    beats (seconds) and segments. A take is analysed as its 30 fps copy holds it (every
    4th / 2nd frame), so there is nothing left for a threshold to flip on. Seen at its own
    rate, each copy differed by what 30 fps cannot hold (beats 7-17 ms apart here), and
    near a decision that was enough: dancer-2 (capture jitter) gave 5, 5 and 10 segments
    (the octave flipped at 30 fps); 60_07 gave 6, 6 and 5."""
    kind, seed = take.split("-")
    seed = int(seed)
    if kind == "dancer":
        m = routine_dancer(160.0 + 2 * seed, knees=1.0, arms=0.5, noise=0.004, seed=seed, seconds=15 + 0.3 * seed)
    else:
        m = captured_take(seed=seed, seconds=14.0 + 0.37 * seed)
    tempi = [estimate_tempo(decimate(m, s)) for s in (1, 2, 4)]
    counts = [len(cut_segments(t)) for t in tempi]
    assert len(set(counts)) == 1 and counts[0] >= 4, counts
    beats = [t.beat_frames / t.fps for t in tempi]
    for b in beats[1:]:
        assert len(b) == len(beats[0])
        np.testing.assert_allclose(b, beats[0], atol=1e-6)
    starts = [np.array([a for a, _, _ in cut_segments(t)]) / t.fps for t in tempi]
    for s in starts[1:]:
        np.testing.assert_allclose(s, starts[0], atol=0.5 / 30)  # the same beat, rounded to each rate's frames


def test_beats_come_back_onto_the_minima_after_a_held_pose():
    """A dancer holds a pose for two beats and comes back in a third of a beat late
    (then dances on at the same tempo): the beats sit on the minima before and after
    the hold. Tracked beat by beat (each within ±15 % of its prediction), the beats
    coasted on at the old phase, a third of a beat off every minimum after it, as
    60_07 did from 11.5 s on."""
    from engine.library.motion_beats import track_beats

    period = 100.0 * 60.0 / 165.0  # envelope samples (100 Hz) at 165 BPM
    rng = np.random.default_rng(0)
    before = 10.0 + period * np.arange(20)
    after = before[-1] + period * (2.3 + np.arange(30))
    minima = np.concatenate([before, after])
    x = np.arange(int(after[-1] + 20))
    env = sum(h * np.exp(-0.5 * ((x - c) / 3.0) ** 2) for c, h in zip(minima, rng.uniform(0.4, 1.0, len(minima))))
    beats = track_beats(env, period)
    off = np.min(np.abs(beats[:, None] - minima[None, :]), axis=1)
    held = beats[off < 0.1 * period]
    assert len(held) >= len(minima) - 1, (len(held), len(minima))
    assert np.all((off < 0.1 * period) | ((beats > before[-1]) & (beats < after[0]))), np.round(off / period, 2)


@pytest.mark.realdata
def test_every_shared_take_alone_cuts_alike_at_120_60_30_fps(motions_dir):
    """Every shared take decimated to 60 and 30 fps and imported alone (a one-file
    import, ``estimate_tempo``): the same segment count at every rate (issue 15: 60_07
    gave 6, 6 and 5; the takes imported together are tested above)."""
    from engine.library.importing import find_bvh_files

    files, _ = find_bvh_files([motions_dir])
    counts = {}
    for p in files:
        m = _canonical(p)
        counts[p.stem] = [len(cut_segments(estimate_tempo(decimate(m, max(1, round(m.fps / (120 / step)))))))
                          for step in (1, 2, 4)]
    print(counts)
    assert len(counts) == 18
    differ = {k: v for k, v in counts.items() if len(set(v)) > 1}
    assert not differ, differ


def wander_then_dance(bpm=145.0, *, seconds=16.0, fps=120.0, seed=0, intro=5.0, export=0):
    """A take that wanders (smooth aperiodic arm and knee motion, weak irregular minima)
    for ``intro`` seconds, then dances at ``bpm``. ``export`` draws the capture jitter:
    two exports of one capture (05_20 on two skeletons) differ by about that much."""
    rng = np.random.default_rng(seed)
    F = int(round(seconds * fps))
    t = np.arange(F) / fps
    taps = np.exp(-0.5 * (np.arange(-60, 61) / 20.0) ** 2)

    def wander(scale):
        x = np.convolve(rng.normal(0.0, 1.0, F), taps / taps.sum(), "same")
        return scale * x / x.std()

    w = np.clip((t - intro) / 0.5, 0.0, 1.0)
    phase = np.pi * bpm / 60.0 * t
    swing = (1 - w) * wander(0.4) + w * 0.6 * np.cos(phase)
    knee = (1 - w) * np.abs(wander(0.15)) + w * 0.2 * (1.0 - np.cos(phase))
    rot = _swing_and_bend(F, swing, knee)
    rot[:, 0] = quat.from_yaw(0.2 * t)
    rot = quat.normalize(rot + np.random.default_rng(100 + export).normal(0.0, 0.002, rot.shape))
    root = np.zeros((F, 3))
    root[:, 1] = CANONICAL_HIP_HEIGHT - 0.05 * knee
    return Motion(skeleton=CANONICAL, root_pos=root, local_rot=rot, fps=fps)


def test_two_exports_of_one_capture_count_the_same_beats():
    """Two exports of one capture (the same dance, different capture jitter), imported
    together, are one routine and count the same beats, also through a stretch of weak,
    irregular minima: every segment starts within 60 ms (each beat sits on its own take's
    minimum, at most an impulse's width, 30 ms, either side). Each tracked alone, the two
    took different paths through that stretch and their bars began up to 0.2 s apart
    (05_20-mb and -daz: 19 frames)."""
    for seed in range(10):
        pair = [wander_then_dance(seed=seed, export=0), wander_then_dance(seed=seed, export=1)]
        a, b = ([s / t.fps for s, _, _ in cut_segments(t)] for t in estimate_tempi(pair))
        assert len(a) == len(b) >= 8, (seed, len(a), len(b))
        assert np.max(np.abs(np.subtract(a, b))) <= 0.06, (seed, np.round(np.subtract(a, b), 3))


@pytest.mark.parametrize("offset", [0.1, 0.2])
def test_dancers_of_one_routine_captured_apart_keep_their_own_beats(offset):
    """Two dancers of one routine whose minima are ``offset`` seconds apart (captured
    apart, or one a quarter beat behind), imported as one routine: they share the tempo,
    but each one's beats sit on its own minima. One sequence from their pooled envelopes
    put the later dancer's beats on the earlier one's minima, 0.1-0.2 s off its own."""
    pair = [routine_dancer(150.0, seed=1, seconds=20.0), routine_dancer(150.0, seed=2, offset=offset, seconds=20.0)]
    tempi = estimate_tempi(pair, routine=True)
    assert tempi[0].bpm == tempi[1].bpm
    for m, t in zip(pair, tempi):
        from engine.library.motion_curves import kinematic_minima

        b = t.beat_frames / t.fps
        off = np.min(np.abs(b[:, None] - kinematic_minima(m)[None, :]), axis=1)
        assert np.median(off) < 0.02, np.round(off, 3)


# --------------------------------------------- the level a dancer counts (the feet)
def stepping_dancer(bpm=180.0, *, seconds=16.0, fps=120.0, seed=0, arms=1.0):
    """A dancer who steps once per beat at ``bpm`` (each foot lifts for one beat and plants
    for the next, the feet in turn) while the arms swing with a pose every other beat: the
    periodicity of every joint repeats every two beats, so its strongest peak is at
    ``bpm / 2``, but a dancer counts one count per step, ``bpm``."""
    rng = np.random.default_rng(seed)
    F = int(round(seconds * fps))
    t = np.arange(F) / fps
    f = bpm / 60.0
    lift = np.sin(np.pi * f * t)
    rot = _swing_and_bend(F, 0.8 * arms * np.cos(np.pi * f * t / 2.0), np.zeros(F))
    for side, knee in (("Left", np.maximum(lift, 0.0)), ("Right", np.maximum(-lift, 0.0))):
        rot[:, J[f"{side}Leg"]] = _rot((1.0, 0.0, 0.0), 1.6 * knee)
        rot[:, J[f"{side}UpLeg"]] = _rot((1.0, 0.0, 0.0), -0.9 * knee)
    rot[:, 0] = quat.from_yaw(0.15 * t)
    rot = quat.normalize(rot + rng.normal(0.0, 0.0005, rot.shape))
    root = np.zeros((F, 3))
    root[:, 1] = CANONICAL_HIP_HEIGHT
    return Motion(skeleton=CANONICAL, root_pos=root, local_rot=rot, fps=fps)


@pytest.mark.parametrize("bpm", [168.0, 180.0])
def test_the_level_is_the_one_the_feet_count_alone_and_in_any_batch(bpm):
    """The periodicity's strongest peak is at half the counted tempo (every joint repeats
    every two steps); the feet step once per beat, so the take is cut at ``bpm``, alone and
    whatever it is imported with (other takes at the half level voted it down before)."""
    from engine.library.motion_tempo import BPM_GRID

    m = stepping_dancer(bpm, seed=1)
    t = estimate_tempi([m])[0]
    assert float(BPM_GRID[int(np.argmax(t.score))]) == pytest.approx(bpm / 2, rel=0.03)  # the case is real
    assert t.bpm == pytest.approx(bpm, rel=0.02), t.bpm
    assert t.steps_per_beat == pytest.approx(1.0, rel=0.15)
    others = [periodic_motion(bpm / 2, seconds=11.0 + i, seed=20 + i) for i in range(3)]
    for k in (0, 3, 1):
        got = estimate_tempi(others[:k] + [m] + others[k:])[k]
        assert got.bpm == t.bpm
        np.testing.assert_array_equal(got.beat_frames, t.beat_frames)


def test_without_steps_the_prior_keeps_its_level():
    """Arms only (the feet stay planted): the feet say nothing and the periodicity and the
    prior decide, as before (``steps_per_beat`` None)."""
    t = estimate_tempi([periodic_motion(128.0, seed=2)])[0]
    assert t.steps_per_beat is None
    assert t.bpm == pytest.approx(128.0, rel=0.02)
