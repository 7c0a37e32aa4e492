"""Time fitting, the constrained path and joins (SPEC §5), on generated inputs."""
import itertools
from types import SimpleNamespace

import numpy as np
import pytest

from engine.dance import compose
from engine.dance import connect
from engine.motion import quat
from engine.motion.skeleton import CANONICAL, Motion, rest_motion

from test_connect import random_feats, reference_s, weights


def reference_path_cost(feats, music, seq, lam, beta):
    """SPEC §5's path cost written out join by join, independent of engine.dance.compose
    and engine.dance.connect: C = 1 / max(S, ε) per join (S from test_connect's
    link-by-link formula), 1 / S_max = 0.5 for a natural successor, plus
    λ·|I_music − I_motion| per bar."""
    eps = 1e-3  # SPEC §5.2: C = 1 / max(S, ε), ε = 1e-3
    total = 0.0
    for t in range(1, len(seq)):
        a, b = seq[t - 1], seq[t]
        natural = feats.next_row[a] == b and b >= 0
        total += 0.5 if natural else 1.0 / max(reference_s(feats, a, b, beta), eps)
    return total + sum(lam * abs(float(music[t]) - float(feats.intensity_norm[r])) for t, r in enumerate(seq))


def brute_force(feats, music, locked, lam, beta):
    T, N = len(music), len(feats.intensity_norm)
    best = (np.inf, None)
    for seq in itertools.product(range(N), repeat=T):
        if any(seq[t] != r for t, r in locked.items()):
            continue
        if any(seq[t] == seq[t - 1] and not (t in locked and t - 1 in locked) for t in range(1, T)):
            continue
        c = reference_path_cost(feats, music, seq, lam, beta)
        if c < best[0]:
            best = (c, seq)
    return best


@pytest.mark.parametrize("locked", [{}, {1: 3}, {0: 2, 3: 2}, {2: 0, 3: 0}, {0: 1, 1: 3, 2: 3, 3: 0}])
@pytest.mark.parametrize("lam", [0.0, 1.0])
def test_path_equals_brute_force(locked, lam):
    feats = random_feats(5, seed=11)
    feats.next_row[:] = [1, 2, -1, 4, -1]
    music = np.array([0.1, 0.9, 0.4, 0.7])
    beta = weights()
    rows, cost = compose.solve_path(feats, music, locked, music_weight=lam, weights=beta)
    ref_cost, ref_seq = brute_force(feats, music, locked, lam, beta)
    assert cost == pytest.approx(ref_cost, abs=1e-8)
    # the optimiser's own pricing of the path it chose agrees with the reference too
    assert compose.path_cost(feats, music, rows, locked, music_weight=lam, weights=beta) == pytest.approx(
        reference_path_cost(feats, music, [int(r) for r in rows], lam, beta), abs=1e-8)
    for t, r in locked.items():
        assert rows[t] == r
    for t in range(1, 4):
        assert rows[t] != rows[t - 1] or (t in locked and t - 1 in locked)


def test_sparse_path_with_full_table_equals_exact():
    feats = random_feats(30, seed=12)
    feats.next_row[:] = np.r_[np.arange(1, 30), -1]
    feats.next_row[9::10] = -1
    beta = weights()
    music = np.random.default_rng(1).random(12)
    table = connect.build_successor_table(feats, k=29, weights=beta, candidates=29)
    for locked in ({}, {4: 7, 5: 20}):
        r_exact, c_exact = compose.solve_path(feats, music, locked, music_weight=0.5, weights=beta)
        r_sp, c_sp = compose.solve_path(feats, music, locked, music_weight=0.5, weights=beta, successors=table)
        assert c_sp == pytest.approx(c_exact, abs=1e-5)


def test_sparse_table_locked_bar_not_limited_by_k():
    feats = random_feats(30, seed=13)
    beta = weights()
    succ_rows, succ_cost = connect.build_successor_table(feats, k=2, weights=beta, candidates=29)
    c = connect.join_cost(feats, weights=beta)
    # A locked segment whose best predecessor does not list it among its 2 best successors.
    target = next(t for t in range(30) if t not in succ_rows[np.argmin(c[:, t])])
    rows, cost = compose.solve_path(feats, np.full(3, 0.5), {1: target}, music_weight=0.0,
                                    weights=beta, successors=(succ_rows, succ_cost))
    assert rows[1] == target
    assert cost == pytest.approx(c[:, target].min() + c[target].min())


def test_natural_successor_wins_when_nothing_else_is_close():
    feats = random_feats(6, seed=14)
    feats.next_row[:] = -1
    feats.next_row[0] = 3
    # Make every join from 0 poor except the natural one: reversed directions everywhere.
    for b in range(6):
        feats.first_dir[b] = -feats.last_dir[0]
    rows, _ = compose.solve_path(feats, np.full(2, 0.5), {0: 0}, music_weight=0.0, weights=weights())
    assert list(rows) == [0, 3]


def test_music_weight_prefers_matching_intensity():
    feats = random_feats(8, seed=15)
    feats.first_dir[:] = feats.first_dir[0]  # all joins alike, so music decides
    feats.last_dir[:] = feats.last_dir[0]
    feats.first_vel[:] = feats.first_vel[0]
    feats.last_vel[:] = feats.last_vel[0]
    feats.intensity_norm = np.linspace(0, 1, 8)
    music = np.array([0.0, 1.0, 0.0, 1.0])
    rows, _ = compose.solve_path(feats, music, {}, music_weight=5.0, weights=weights())
    assert list(rows) == [0, 7, 0, 7]


# ---------------------------------------------------------------------------
def turning_motion(n_frames=40, fps=30.0, speed=1.0):
    """Canonical motion whose left elbow angle grows linearly with time (rad/s = speed)."""
    m = rest_motion(n_frames, fps)
    ang = np.arange(n_frames) / fps * speed
    axis = np.zeros((n_frames, 3))
    axis[:, 2] = 1.0
    m.local_rot[:, CANONICAL.index("LeftForeArm")] = quat.normalize(
        np.concatenate([np.sin(ang / 2)[:, None] * axis, np.cos(ang / 2)[:, None]], axis=1))
    m.root_pos[:, 0] = np.arange(n_frames) / fps * 0.3
    return m


def elbow_angle(m):
    q = m.local_rot[:, CANONICAL.index("LeftForeArm")]
    return 2 * np.arctan2(q[:, 2], q[:, 3])


def test_fit_segment_lands_beats_on_song_beats():
    fps_src = 60.0
    m = turning_motion(120, fps_src)  # 2 s, angle = t
    beat_times = np.array([0.0, 0.4, 1.0, 1.5, 2.0])  # uneven source beats
    bar = np.array([10.0, 10.5, 11.1, 11.6, 12.3])  # uneven song beats
    out = compose.fit_segment(m, beat_times, bar, 30)
    f0 = int(np.ceil(10.0 * 30))
    assert out.n_frames == int(np.ceil(12.3 * 30 - 1e-6)) - f0
    ang = elbow_angle(out)
    for k in range(4):
        f = bar[k] * 30 - f0
        if abs(f - round(f)) < 1e-6:  # beat on a frame: the source beat's pose exactly
            assert ang[int(round(f))] == pytest.approx(beat_times[k], abs=1e-6)
    # In between, time runs on monotonically and smoothly (no rate step at a beat): the
    # midpoint of beats 1-2 shows a source time near the linear 0.7, and the playback
    # rate changes by little from frame to frame.
    t_mid = (bar[1] + bar[2]) / 2
    f = t_mid * 30 - f0
    i = int(np.floor(f))
    a = ang[i] + (ang[i + 1] - ang[i]) * (f - i)
    assert a == pytest.approx(0.7, abs=0.02)
    rate = np.diff(ang)
    assert np.all(rate > 0)
    assert np.max(np.abs(np.diff(rate))) < 0.25 * np.mean(rate)
    assert out.fps == 30


def test_monotone_cubic_is_scipys_pchip():
    """The written-out PCHIP (kept out of scipy.interpolate for the start-up) gives
    scipy's values: rising knots like a bar's beats, plateaus, turns, two knots,
    extrapolation past both ends and the knots themselves."""
    from scipy.interpolate import PchipInterpolator

    rng = np.random.default_rng(7)
    cases = [([0.0, 1.0], [0.0, 2.0]), ([0, 1, 2, 3], [0, 1, 1, 2]), ([0, 1, 2, 3, 4], [0, 2, 1, 3, 0]),
             ([0, 0.5, 2, 2.1, 4], [1, 1, 1, 1, 1]), ([0, 1, 3], [0, 5, 5.1])]
    for _ in range(300):
        n = int(rng.integers(2, 8))
        x = np.cumsum(rng.uniform(0.05, 1.0, n))
        y = np.cumsum(rng.uniform(0.01, 1.0, n)) if rng.random() < 0.5 else rng.normal(size=n)
        cases.append((x, y))
    for x, y in cases:
        x, y = np.asarray(x, float), np.asarray(y, float)
        t = np.concatenate([np.linspace(x[0] - 0.7, x[-1] + 0.7, 97), x])
        np.testing.assert_allclose(compose.monotone_cubic(x, y, t), PchipInterpolator(x, y, extrapolate=True)(t),
                                   rtol=1e-12, atol=1e-12)


def test_fit_segment_any_bar_length_and_60fps():
    m = turning_motion(60, 30.0)
    beats = np.linspace(0, 2.0, 5)
    for length in (0.9, 2.0, 3.7):
        bar = 5.0 + np.linspace(0, length, 5)
        out = compose.fit_segment(m, beats, bar, 60)
        assert out.n_frames == int(np.ceil(bar[4] * 60 - 1e-6)) - int(np.ceil(bar[0] * 60 - 1e-6))
        assert elbow_angle(out)[0] == pytest.approx(0.0, abs=1e-9)


def test_join_between_identical_held_poses_changes_nothing():
    m = rest_motion(30)
    m.local_rot[:, 3] = quat.normalize(np.array([0.2, 0.1, 0.0, 1.0]))
    m.root_pos[:, 1] = 0.9
    root, rot = m.root_pos.copy(), m.local_rot.copy()
    compose.smooth_join(root, rot, 15, 0, 30)
    np.testing.assert_allclose(root, m.root_pos, atol=1e-12)
    np.testing.assert_allclose(rot, m.local_rot, atol=1e-12)


def test_join_rewrite_spans_the_same_time_at_any_rate():
    assert compose.join_frames(30) == 5 and compose.join_frames(60) == 10 and compose.join_frames(24) == 4


def test_join_inside_uniform_motion_barely_changes_it_and_smooths_a_jump():
    m = turning_motion(40)
    root, rot = m.root_pos.copy(), m.local_rot.copy()
    compose.smooth_join(root, rot, 20, 0, 40)
    np.testing.assert_allclose(root, m.root_pos, atol=1e-12)  # linear root: Hermite is exact
    assert np.max(np.abs(elbow_angle(Motion(CANONICAL, root, rot, 30)) - elbow_angle(m))) < 1e-3
    # A pose jump at frame 20 becomes a smooth ramp inside [15, 25).
    jumped = m.local_rot.copy()
    jumped[20:, 7] = quat.normalize(np.array([0.0, 0.0, 0.6, 0.8]))
    r2 = jumped.copy()
    compose.smooth_join(root.copy(), r2, 20, 0, 40)
    a = elbow_angle(Motion(CANONICAL, root, r2, 30))
    assert np.max(np.abs(np.diff(a[14:26]))) < np.max(np.abs(np.diff(elbow_angle(Motion(CANONICAL, root, jumped, 30)))))
    np.testing.assert_allclose(r2[:15], jumped[:15])
    np.testing.assert_allclose(r2[25:], jumped[25:])


def _bar_grid(n_bars, bpm=120.0, offset=0.37):
    beat = 60.0 / bpm
    beats = offset + beat * np.arange(4 * n_bars + 1)
    return np.stack([beats[4 * i:4 * i + 5] for i in range(n_bars)])


def test_assemble_length_downbeats_holds_and_root_continuity():
    fps = 30
    bar_beats = _bar_grid(5)
    duration = bar_beats[-1, 4] + 1.3
    src = turning_motion(60, 30.0)
    pieces = [compose.fit_segment(src, np.linspace(0, 2.0, 5), bb, fps) for bb in bar_beats]
    motion, starts = compose.assemble(pieces, bar_beats, duration, fps)
    assert motion.n_frames == round(duration * fps)
    np.testing.assert_array_equal(starts, np.ceil(bar_beats[:, 0] * fps - 1e-6).astype(int))
    # The first pose held before bar 0, the last after the last bar.
    lo, hi = starts[0], int(np.ceil(bar_beats[-1, 4] * fps - 1e-6))
    assert np.all(motion.root_pos[:lo] == motion.root_pos[lo])
    assert np.all(motion.local_rot[hi:] == motion.local_rot[hi - 1])
    # Root keeps moving forward continuously: no horizontal step bigger than a few frames' travel.
    step = np.linalg.norm(np.diff(motion.root_pos[lo:hi, [0, 2]], axis=0), axis=1)
    assert step.max() < 4 * 0.3 / fps + 0.05


def test_root_alignment_continues_heading_and_position():
    a = turning_motion(30)
    b = turning_motion(30)
    b.local_rot[:, 0] = quat.from_yaw(1.2)  # b faces elsewhere, starts elsewhere
    b.root_pos[:, 0] += 3.0
    out = compose.align_roots([a, b])
    assert quat.yaw_about_y(out[1].local_rot[0, 0]) == pytest.approx(quat.yaw_about_y(out[0].local_rot[-1, 0]))
    gap = out[1].root_pos[0, [0, 2]] - out[0].root_pos[-1, [0, 2]]
    assert np.linalg.norm(gap) < 0.02


def test_drift_is_pulled_back_gradually():
    walk = rest_motion(60)
    walk.root_pos[:, 2] = np.arange(60) / 30 * 1.0  # walks 1 m/s forward
    out = compose.align_roots([walk] * 8)
    ends = [np.hypot(*m.root_pos[-1, [0, 2]]) for m in out]
    free = 8 * 2.0  # where it would be without the correction
    assert ends[-1] < free - 1.0
    steps = np.concatenate([np.diff(m.root_pos[:, 2]) for m in out])
    assert steps.min() > 1.0 / 30 - compose.DRIFT_SPEED / 30 - 1e-9  # never pulled faster than the cap


# ---------------------------------------------------------------------------
# Whole pipeline on a real Library built from generated canonical takes
# ---------------------------------------------------------------------------
def dance_take(seed, seconds=12.0, fps=30.0, bpm=120.0):
    """A procedural canonical take: arms and knees swinging once per beat, each take its own style."""
    rng = np.random.default_rng(seed)
    n = int(seconds * fps)
    t = np.arange(n) / fps
    m = rest_motion(n, fps)
    w = 2 * np.pi * bpm / 60.0
    for name, amp in (("LeftArm", 0.9), ("RightArm", 0.9), ("LeftForeArm", 0.6), ("RightForeArm", 0.6),
                      ("LeftUpLeg", 0.3), ("RightUpLeg", 0.3), ("Spine", 0.2)):
        axis = quat.normalize(rng.normal(size=3)[None, :].repeat(n, 0))[:, :3]
        axis /= np.linalg.norm(axis, axis=1, keepdims=True)
        ang = amp * rng.uniform(0.5, 1.0) * np.sin(w * t / rng.choice([1, 2]) + rng.uniform(0, 2 * np.pi))
        m.local_rot[:, CANONICAL.index(name)] = np.concatenate(
            [np.sin(ang / 2)[:, None] * axis, np.cos(ang / 2)[:, None]], axis=1)
    m.local_rot[:, 0] = quat.from_yaw(rng.uniform(-0.5, 0.5) + 0.2 * np.sin(w * t / 4))
    m.root_pos[:, 1] += 0.03 * np.sin(w * t)
    m.root_pos[:, 0] += rng.uniform(-0.3, 0.3) * t / seconds
    return m


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    from engine.library.store import Library

    lib = Library.open(tmp_path_factory.mktemp("lib") / "lib.sqlite")
    for seed in range(3):
        lib.add_take(dance_take(seed), f"take{seed}.bvh", bpm=120.0, first_beat=0.0)
    yield lib
    lib.close()


def fake_song(n_bars=7, bpm=118.0, offset=0.61, tail=1.1, drift=0.0):
    beat = 60.0 / bpm
    gaps = beat * (1 + drift * np.sin(np.arange(4 * n_bars) / 5.0))
    beats = offset + np.concatenate([[0], np.cumsum(gaps)])
    bar_beats = np.stack([beats[4 * i:4 * i + 5] for i in range(n_bars)])
    rng = np.random.default_rng(n_bars)
    inten = rng.random(n_bars)
    from scipy.stats import rankdata

    return SimpleNamespace(path="fake.wav", beats=beats, bar_beats=bar_beats, duration=float(beats[-1] + tail),
                           bar_intensity=inten, bar_intensity_norm=(rankdata(inten) - 1) / (n_bars - 1))


@pytest.mark.parametrize("fps", [30, 60])
def test_generate_length_downbeats_locks_and_no_repeats(library, fps):
    song = fake_song(drift=0.08)
    ids = [int(i) for i in library.ids]
    locked = {0: ids[3], 4: ids[-1]}
    dance = compose.generate(library, song, locked, fps=fps)
    assert dance.motion.n_frames == round(song.duration * fps)
    np.testing.assert_array_equal(dance.bar_start_frames, np.ceil(song.bar_beats[:, 0] * fps - 1e-6).astype(int))
    assert dance.assignments[0] == ids[3] and dance.assignments[4] == ids[-1]
    assert list(np.nonzero(dance.locked)[0]) == [0, 4]
    assert all(a != b for a, b in zip(dance.assignments[:-1], dance.assignments[1:]))
    assert np.all(np.isfinite(dance.motion.root_pos)) and np.all(np.isfinite(dance.motion.local_rot))
    np.testing.assert_allclose(np.linalg.norm(dance.motion.local_rot, axis=-1), 1.0, atol=1e-9)
    d = dance.to_json()
    assert d["frames"] == dance.motion.n_frames and d["bars"] == 7
    assert d["assignments"][4] == {"bar": 4, "segment": ids[-1], "locked": True}


def test_generate_matches_brute_force_plan_on_small_library(library):
    song = fake_song(n_bars=3)
    ids = np.asarray(library.ids)
    p = compose.plan(library, song, {1: int(ids[2])}, music_weight=0.7)
    feats = library.features
    # 3 bars, the middle one locked: brute force over every (first, last) pair.
    c = connect.join_cost(feats)
    u = 0.7 * np.abs(song.bar_intensity_norm[:, None] - feats.intensity_norm[None, :])
    ref = min(u[0][a] + c[a, 2] + u[1][2] + c[2, b] + u[2][b]
              for a in range(len(ids)) for b in range(len(ids)) if a != 2 and b != 2)
    assert p.total_cost == pytest.approx(ref, abs=1e-9)
    assert p.assignments[1] == ids[2]


def test_locked_segment_plays_its_own_motion_in_its_bar(library):
    song = fake_song()
    seg = int(library.ids[5])
    the_plan = compose.plan(library, song, {2: seg}, music_weight=0.0)
    dance = compose.render(library, song, the_plan, land=False)  # landing retimes inside the bar (tested below)
    m, beats = library.segment_motion(seg)
    fitted = compose.fit_segment(m, beats, song.bar_beats[2], 30)
    s = dance.bar_start_frames[2]
    mid = slice(s + 6, s + fitted.n_frames - 6)  # away from the rewritten join frames
    # Same joint rotations (root aside; the legs may be turned by foot locking, engine.motion.contacts).
    body = [j for j, n in enumerate(CANONICAL.names) if j > 0 and not any(k in n for k in ("UpLeg", "Leg", "Foot", "Toe"))]
    a = dance.motion.local_rot[mid][:, body]
    b = fitted.local_rot[6:fitted.n_frames - 6][:, body]
    assert np.max(np.abs(np.abs(np.sum(a * b, axis=-1)) - 1)) < 1e-6
    plain = compose.render(library, song, the_plan, feet=False, land=False)
    a = plain.motion.local_rot[mid, 1:]
    b = fitted.local_rot[6:fitted.n_frames - 6, 1:]
    assert np.max(np.abs(np.abs(np.sum(a * b, axis=-1)) - 1)) < 1e-6  # without locking: all of it


def test_a_dance_bvh_is_in_centimetres_and_reads_back_in_metres(library, tmp_path):
    """Every BVH the product writes goes through the format table's one BVH writer, in centimetres."""
    from engine.cli.evaluate import load_dance_motion
    from engine.formats.bvh import EXPORT_UNIT, read_bvh
    from engine.formats.table import export_motion

    dance = compose.generate(library, fake_song(n_bars=3), {}, fps=30)
    export_motion(tmp_path / "d.bvh", dance.motion, "bvh")
    raw = read_bvh(tmp_path / "d.bvh").motion
    assert EXPORT_UNIT == "cm"
    assert raw.n_frames == dance.motion.n_frames and raw.fps == pytest.approx(30.0)
    np.testing.assert_allclose(raw.root_pos, 100 * dance.motion.root_pos, atol=1e-4)
    np.testing.assert_allclose(raw.skeleton.offsets, 100 * dance.motion.skeleton.offsets, atol=1e-4)
    # The evaluate command reads it back as metres.
    back = load_dance_motion(tmp_path / "d.bvh")
    np.testing.assert_allclose(back.world_positions(), dance.motion.world_positions(), atol=1e-4)


def test_plan_rejects_unknown_segment_and_bar_outside_song(library):
    from engine.errors import InputError

    song = fake_song(n_bars=3)
    with pytest.raises(InputError, match="unknown segment"):
        compose.plan(library, song, {0: 10 ** 9})
    with pytest.raises(InputError, match="outside the song"):
        compose.plan(library, song, {3: int(library.ids[0])})


def test_plan_with_every_bar_locked_keeps_them_at_their_exact_cost(library):
    """A group's follower locks every bar: the plan is those bars, priced as the free plan prices
    the same path, and an unknown id among many is still named."""
    from engine.errors import InputError

    song = fake_song(n_bars=6)
    free = compose.plan(library, song, {})
    held = compose.plan(library, song, dict(enumerate(int(s) for s in free.assignments)))
    assert np.array_equal(held.rows, free.rows) and held.locked.all()
    assert held.total_cost == pytest.approx(free.total_cost, abs=1e-12)
    assert np.array_equal(held.join_costs, free.join_costs)
    assert library.rows(free.assignments) == [int(r) for r in free.rows]
    with pytest.raises(InputError, match="unknown segment id 1000000000"):
        compose.plan(library, song, {**dict(enumerate(int(s) for s in free.assignments)), 4: 10 ** 9})


def test_sparse_plan_on_library_close_to_exact(library):
    song = fake_song(n_bars=8)
    exact = compose.plan(library, song, {}, music_weight=1.0)
    sparse = compose.plan(library, song, {}, music_weight=1.0, k=8, dp_k=8, exact_limit=0)
    assert not sparse.exact and exact.exact
    assert sparse.total_cost >= exact.total_cost - 1e-9
    assert sparse.total_cost <= exact.total_cost * 1.05
    # The table is stored with the library and reused for its revision.
    key = f"{library.revision}:k8:v2"
    assert library.load_array("successor_rows", key) is not None


# ---------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def click_song(tmp_path_factory):
    """A 120 BPM click track, accented downbeats, 0.5 s lead-in, 14 s."""
    import soundfile as sf

    sr = 22050
    y = np.zeros(int(14 * sr), dtype=np.float32)
    click = np.sin(2 * np.pi * 1000 * np.arange(int(0.03 * sr)) / sr) * np.exp(-np.arange(int(0.03 * sr)) / (0.005 * sr))
    for i, t in enumerate(np.arange(0.5, 13.5, 0.5)):
        a = int(t * sr)
        y[a:a + len(click)] += (1.0 if i % 4 == 0 else 0.5) * click
    path = tmp_path_factory.mktemp("song") / "click.wav"
    sf.write(path, y, sr)
    return path


@pytest.fixture(scope="module")
def cli_env(tmp_path_factory):
    """One analysis cache for the module's command-line runs (the song is analysed once)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("FURITSUKE_HOME", str(tmp_path_factory.mktemp("home")))
        yield


def _run(argv, capsys):
    from engine.cli import main

    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_generate_json_and_evaluate(library, click_song, cli_env, tmp_path, capsys):
    import json

    seg = int(library.ids[4])
    out = tmp_path / "dance.bvh"
    code, stdout, err = _run(["generate", "--db", str(library.path), "--song", str(click_song), "--set",
                              f"1={seg}", "--out", str(out), "--json"], capsys)
    assert code == 0, err
    d = json.loads(stdout)
    assert set(d) == {"bars", "fps", "frames", "total_cost", "assignments"}
    assert d["assignments"][1] == {"bar": 1, "segment": seg, "locked": True}
    assert sum(a["locked"] for a in d["assignments"]) == 1
    assert out.is_file()
    code, stdout, err = _run(["evaluate", str(out), "--song", str(click_song), "--json"], capsys)
    assert code == 0, err
    e = json.loads(stdout)
    for key in ("beat_align_aist", "beat_align_bailando", "beat_align_control", "join_accel_ratio",
                "join_jerk_ratio", "foot_skating_ratio", "pfc", "intensity_correlation"):
        assert key in e
    assert e["settings"]["fps"] == 60.0 and e["settings"]["sigma_frames"] == 3.0
    assert e["settings"]["frames"] == d["frames"]


@pytest.mark.parametrize("args, message", [
    (["--set", "1=999999"], "no segment 999999"),
    (["--set", "500=SEG"], "outside the song"),
    (["--set", "1:3"], "not BAR=SEGMENT_ID"),
    (["--set", "x=3"], "not BAR=SEGMENT_ID"),
    (["--fps", "0"], "--fps"),
])
def test_cli_generate_bad_arguments_exit_2(library, click_song, cli_env, tmp_path, capsys, args, message):
    args = [a.replace("SEG", str(int(library.ids[0]))) for a in args]
    code, stdout, err = _run(["generate", "--db", str(library.path), "--song", str(click_song),
                              "--out", str(tmp_path / "d.bvh")] + args, capsys)
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "d.bvh").exists()


def test_cli_connectivity_experiment(library, click_song, cli_env, capsys):
    import json

    code, stdout, err = _run(["experiment", "connectivity", "--db", str(library.path), "--song", str(click_song),
                              "--json"], capsys)
    assert code == 0, err
    d = json.loads(stdout)
    assert len(d["high"]["segments"]) == 4 and len(d["low"]["segments"]) == 4
    assert np.mean(d["high"]["join_cost"]) < np.mean(d["low"]["join_cost"])
    assert d["high"]["unsmoothed"]["join_accel_ratio"] < d["low"]["unsmoothed"]["join_accel_ratio"]


def test_generate_reports_progress_and_can_be_cancelled(library):
    from engine.errors import Cancelled
    from engine.progress import Progress

    seen = []
    compose.generate(library, fake_song(n_bars=20), {}, progress=Progress(lambda f, m: seen.append(f)))
    assert seen and seen == sorted(seen) and seen[-1] > 0.5

    p = Progress()
    p.cancel()
    with pytest.raises(Cancelled):
        compose.generate(library, fake_song(n_bars=20), {}, progress=p)


# ---------------------------------------------------------------------------
# Real data (SPEC §7 figures on ../shared/data)
# ---------------------------------------------------------------------------
@pytest.mark.realdata
@pytest.mark.slow
def test_real_dance_beats_its_control_and_joins_smoothly(motions_dir, music_dir, tmp_path_factory):
    from engine.dance import evaluate as ev
    from engine.library.store import Library
    from engine.music.song import Song

    home = tmp_path_factory.mktemp("real")
    with Library.open(home / "lib.sqlite") as lib:
        report = lib.import_paths([motions_dir])
        assert len(report.imported) >= 4
        song = Song.load(music_dir / "Kevin_MacLeod_-_Vibe_Ace.hq.ogg", cache_dir=home)
        paper = ev.evaluate(compose.generate(lib, song, {}, music_weight=0.0).motion, song)
        ours = compose.generate(lib, song, {})
        assert ours.motion.n_frames == round(song.duration * 30)
        r = ev.evaluate(ours.motion, song)
    assert r["beat_align_aist"] - r["beat_align_control"] >= 0.1
    assert r["join_accel_ratio"] < 1.5
    assert r["intensity_correlation"] > paper["intensity_correlation"]


def test_extreme_paths_are_cheapest_and_dearest_distinct_chains():
    from engine.cli.connectivity import extreme_paths

    rng = np.random.default_rng(4)
    cost = rng.random((7, 7)) + 0.5
    np.fill_diagonal(cost, np.inf)
    best, worst = extreme_paths(cost, 4)
    chains = [p for p in itertools.permutations(range(7), 4)]
    total = lambda p: sum(cost[p[i], p[i + 1]] for i in range(3))
    assert total(best) == pytest.approx(min(map(total, chains)))
    assert total(worst) == pytest.approx(max(map(total, chains)))
    assert len(set(best)) == 4 and len(set(worst)) == 4


def test_natural_run_plays_on_seamlessly(tmp_path):
    """Consecutive segments of a take whose beats fall between frames: across
    their joins the dance moves like inside a bar (no tempo kink at the cut)."""
    from engine.dance import evaluate as ev
    from engine.library.store import Library

    with Library.open(tmp_path / "l.sqlite") as lib:
        lib.add_take(dance_take(5, seconds=20.0), "t.bvh", bpm=113.0, first_beat=0.0, mirror=False)
        segs = [s for s in lib.segments if s.next_id is not None][:5]
        assert all(a.next_id == b.id for a, b in zip(segs, segs[1:]))
        song = fake_song(n_bars=5, bpm=121.0, drift=0.05)
        rows = np.array([lib.row(s.id) for s in segs])
        p = compose.Plan(rows=rows, assignments=lib.ids[rows], locked=np.zeros(5, bool), total_cost=0.0,
                         join_costs=np.zeros(4), music_weight=0.0, exact=True)
        d = compose.render(lib, song, p)
        joins, refs = ev.dance_joins(song.bar_beats, 30)
        f = ev.join_figures(d.motion.world_positions(), 30, joins, refs)
    assert f["join_accel_ratio"] < 1.3


@pytest.mark.parametrize("fps", [30, 60, 120])
def test_join_jerk_at_any_frame_rate(library, fps):
    """Joins of a dance are no jerkier than the unbroken mocap between them, at any rate:
    every join a jump between takes, and a drifting tempo so every bar is warped differently."""
    from engine.dance.evaluate import dance_joins, join_figures

    song = fake_song(n_bars=12, bpm=112.0, drift=0.08)
    feats = library.features
    # Every bar from another take than the bar before: every join is a jump.
    by_take = [np.nonzero((feats.take == t) & ~feats.mirrored)[0] for t in np.unique(feats.take)]
    rows = np.array([by_take[b % len(by_take)][(b // len(by_take)) % len(by_take[0])] for b in range(12)])
    p = compose.Plan(rows=rows, assignments=np.asarray(library.ids)[rows], locked=np.zeros(12, bool),
                     total_cost=0.0, join_costs=np.zeros(11), music_weight=0.0, exact=True)
    assert all(feats.next_row[rows[i - 1]] != rows[i] for i in range(1, 12))
    dance = compose.render(library, song, p, fps=fps)
    joins, refs = dance_joins(song.bar_beats, fps)
    jf = join_figures(dance.motion.world_positions(), fps, joins, refs)
    raw = compose.render(library, song, p, fps=fps, smooth=False, feet=False)
    jr = join_figures(raw.motion.world_positions(), fps, joins, refs)
    print(fps, "jerk ratio", round(jf["join_jerk_ratio"], 3), "unsmoothed", round(jr["join_jerk_ratio"], 3))
    assert jr["join_jerk_ratio"] > 1.5  # the joins are real steps
    assert jf["join_jerk_ratio"] <= 1.2


def test_land_on_beats_moves_inner_beats_onto_near_minima_only():
    beats = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    minima = np.array([0.05, 0.56, 1.3, 1.47])  # beat 1: 60 ms late; beat 2: none near; beat 3: 30 ms early
    out = compose.land_on_beats(beats, minima)
    np.testing.assert_allclose(out, [0.0, 0.56, 1.0, 1.47, 2.0])
    np.testing.assert_allclose(compose.land_on_beats(beats, beats[1:4] + 0.25), beats)  # far minima: unchanged


def test_landing_puts_the_motions_own_beats_on_the_music(tmp_path):
    """Takes cut 70 ms off their movement's beat: landing brings the speed minima back onto the music."""
    from engine.dance.evaluate import beat_align_aist, beat_align_control
    from engine.library.store import Library
    from test_motion_beats import periodic_motion  # speed minima exactly on its beats

    lib = Library.open(tmp_path / "late.sqlite")
    for seed in range(3):
        lib.add_take(periodic_motion(120.0, seconds=16.0, fps=60.0, seed=seed), f"take{seed}.bvh", bpm=120.0,
                     first_beat=0.07)
    song = fake_song(n_bars=10, bpm=120.0, drift=0.0)
    p = compose.plan(lib, song, {})
    span = (song.bar_beats[0, 0], song.bar_beats[-1, -1])
    margins = []
    for land in (False, True):
        m = compose.render(lib, song, p, fps=60, land=land).motion
        pos = m.world_positions()
        margins.append(beat_align_aist(pos, 60, song.beats, span=span) - beat_align_control(pos, 60, song.beats, span=span))
    lib.close()
    print("margin without / with landing", margins)
    assert margins[1] > margins[0] + 0.1


def test_kept_plan_keeps_the_bars_that_remain_and_fills_the_new_ones():
    """A dance carried onto a new grid of its song (tap tempo, halve, Beat Grid…): the bars
    that remain keep their moves, new bars get what Generate gives with the kept ones
    locked, and the costs are the exact costs on the new song (issue 27 item 3)."""
    from test_app_support import demo_paths, demo_song

    from engine.dance.compose import kept_plan, path_cost, plan
    from engine.library.store import Library
    from engine.music.beat_grid import apply_grid

    song = demo_song()
    with Library.open(demo_paths().library_path) as lib:
        first = plan(lib, song, {0: int(lib.ids[3])}, music_weight=0.4)
        n0 = len(first.assignments)
        for factor in (0.9, 1.1):  # fewer bars, more bars
            taps = float(song.bar_beats[0, 0]) + 60.0 / (float(song.tempo) * factor) * np.arange(9)
            other = apply_grid(song, {"edits": [{"op": "taps", "times": [float(t) for t in taps]}]})
            n = len(other.bar_beats)
            assert n != n0
            kp = kept_plan(lib, other, first.assignments, first.locked, music_weight=0.4)
            kept = min(n, n0)
            assert len(kp.assignments) == n
            np.testing.assert_array_equal(kp.assignments[:kept], first.assignments[:kept])
            assert kp.locked[0] and not kp.locked[1:].any()
            held = {b: int(kp.rows[b]) for b in range(kept)}
            assert kp.total_cost == pytest.approx(path_cost(lib.features, other.bar_intensity_norm, kp.rows, held,
                                                            music_weight=0.4))
            if n > n0:
                again = plan(lib, other, dict(enumerate(int(s) for s in first.assignments)), music_weight=0.4)
                np.testing.assert_array_equal(kp.assignments, again.assignments)
