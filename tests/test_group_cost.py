"""The group's shortcuts (records 027, 034) against the uncut computations they stand for."""
from dataclasses import replace

import numpy as np

from engine.group import bodies as bd
from engine.group import layout as gl
from engine.group import solve as sv
from engine.group import stage as st
from test_compose import dance_take
from test_group import FPS, grid, standing


def _layout(motions, forms, bb):
    """The solver's state for ``motions`` on ``forms``, as :func:`engine.group.solve.solve` builds it."""
    n = motions[0].n_frames
    forms = sorted(forms, key=lambda f: f.bar)
    return gl.Layout(formations=forms, travels=st.travels(forms, bb), local=[bd.body(m) for m in motions],
                      roots=[m.root_pos[:, [0, 2]] for m in motions], n_frames=n, fps=FPS, hold_on_spot=False,
                      tethers=[np.zeros(n) for _ in motions])


def _uncut(layout, i, j):
    """The frames in which ``i`` and ``j`` overlap, their whole bodies placed and every capsule pair
    measured in every frame (no cull)."""
    bi = bd.moved(layout.local[i], *layout.placement(i))
    bj = bd.moved(layout.local[j], *layout.placement(j))
    return np.nonzero(bd.clearance(bi, bj) < 0.0)[0]


def _drifting_four():
    """Four dancers on a line: 1 walks into 0 and back, 2 stands next to them, 3 stands far off
    but steps for one frame to within a body of 2 (its envelope then reaches 2's)."""
    bb = grid(4)
    n = int(round((bb[-1, 4] + 1) * FPS))
    motions = [standing(n) for _ in range(4)]
    motions[1].root_pos[:, 0] -= 0.6 * np.sin(np.linspace(0.0, np.pi, n))
    motions[3].root_pos[n // 2, 0] -= 2.55
    spots = (st.Spot(-0.7, 0.0), st.Spot(0.0, 0.0), st.Spot(0.9, 0.0), st.Spot(3.9, 0.0))
    return _layout(motions, [st.Formation(0, spots)], bb)


def test_overlaps_from_the_placed_centres_and_envelopes_are_the_uncut_frames():
    """Every pair's overlap frames, read off each dancer's placed centres (once per placement) with
    pairs whose envelopes never meet culled, are those of the bodies placed and compared whole, and
    those of the per-pair centres (a plain rigid, no memo); the cull is exercised both ways."""
    layout = _drifting_four()
    frames = np.arange(layout.n_frames)
    for i in range(4):
        for j in range(i + 1, 4):
            got = layout.pair_overlaps(i, j)
            plain = dict(layout.rigid([i, j], frames))  # a plain dict: the centres computed per pair
            assert np.array_equal(got, _uncut(layout, i, j)), (i, j)
            assert np.array_equal(got, layout.overlaps_in(i, j, frames, plain)), (i, j)
    assert len(layout.pair_overlaps(0, 1)) > 0 and len(layout.pair_overlaps(2, 3)) > 0
    assert layout._apart_all_song(0, 3)  # culled: never near
    assert not layout._apart_all_song(2, 3)  # one frame's step brings 3 within reach of 2
    assert not layout._apart_all_song(0, 1)


def test_a_pair_near_only_in_some_frames_is_measured_there_through_the_envelope():
    """Frames cut out of the song (as a fix's period is): the memo's answer is the uncut one's
    at those frames, the far pair culled, the one-frame step of dancer 3 found."""
    layout = _drifting_four()
    n = layout.n_frames
    for frames in (np.arange(n // 2 - 5, n // 2 + 5), np.array([3, n // 2, n - 2])):
        rigid = layout.rigid(range(4), frames)
        for i, j in ((2, 3), (0, 3), (0, 1)):
            want = np.intersect1d(_uncut(layout, i, j), frames)
            assert np.array_equal(layout.overlaps_in(i, j, frames, rigid), want), (i, j, frames)
    assert n // 2 in layout.overlaps_in(2, 3, np.array([n // 2]), layout.rigid([2, 3], np.array([n // 2])))


def test_placed_centres_are_remembered_per_placement_not_per_dancer():
    """A trial that tethers two dancers shares the base layout's memo: its placed centres for them
    are computed again (their key changed) and equal a fresh computation, while the others' are
    the base's own arrays; a memo keyed on the dancer alone would hand the trial the base's."""
    layout = _drifting_four()
    base = [layout.placed_centres(d) for d in range(4)]
    periods = gl.periods_of(layout)
    trial = sv._tethered(layout, (1, 2), (0, layout.n_frames), 0.75, periods)
    for d in range(4):
        fresh = gl.placed_centres(trial.local[d].centre, *trial.placement(d))
        assert np.array_equal(trial.placed_centres(d), fresh)
        if d in (1, 2):
            assert trial.key(d) != layout.key(d)
        else:
            assert trial.key(d) == layout.key(d) and trial.placed_centres(d) is base[d]
    assert not np.array_equal(trial.placed_centres(1), base[1])  # its walk is mostly taken out
    assert np.array_equal(trial.pair_overlaps(0, 1), _uncut(trial, 0, 1))


def test_a_dancers_key_reads_its_tether_by_content():
    """The tether's bytes are kept per array, but a key is still its content: a copy of a tether
    gives an equal key, a changed one a different key."""
    layout = _drifting_four()
    k0 = layout.key(2)
    tethers = list(layout.tethers)
    tethers[2] = tethers[2].copy()
    same = sv.replace(layout, tethers=tethers)
    assert same.key(2) == k0 and same.key(2).value[3] is not k0.value[3]
    changed = list(tethers)
    changed[2] = tethers[2].copy()
    changed[2][10] = 0.5
    assert sv.replace(layout, tethers=changed).key(2) != k0


def test_a_trial_is_asked_first_where_the_pair_overlapped_and_a_yes_there_is_the_periods():
    """``solve._clears`` asks a trial first at the frames in which the pair overlapped in the base
    (remembered there): two dancers swapping spots walk through each other mid-travel, asked over
    frames cut from the song's middle (so a cut of the placements by song frame instead of by
    place in those frames finds them apart). A yes there is a yes over the frames, the base says
    yes there, and every trial (both paths bent to the same side of their way) is cleared or not
    as without that question."""
    bb = grid(4)
    n = int(round((bb[-1, 4] + 1) * FPS))
    left, right = st.Spot(-2.0, 0.0), st.Spot(2.0, 0.0)
    forms = [st.Formation(0, (left, right)), st.Formation(2, (right, left))]
    layout = _layout([standing(n), standing(n)], forms, bb)
    pair, allowed = (0, 1), bd.Allowed()
    assert layout.known_overlaps(*pair) is None
    overlapping = layout.pair_overlaps(*pair)
    assert np.array_equal(layout.known_overlaps(*pair), overlapping) and len(overlapping) > 0
    frames = np.arange(int(overlapping[0]) - 9, n - 3)
    trs = {tr.dancer: tr for tr in layout.travels if tr.keyframe == 1}
    trials = [layout] + [sv.replace(layout, travels=sv._swap_travels(layout, {
        (0, 1): sv.replace(trs[0], bend_m=bend), (1, 1): sv.replace(trs[1], bend_m=bend)}))
        for bend in (0.1, 0.3, 1.0, 2.0)]
    answers = []
    for trial in trials:
        rigid = trial.rigid(pair, frames)
        whole = len(trial.overlaps_in(*pair, frames, rigid)) > 0
        first = sv._meets_where_it_did(trial, layout, pair, frames, rigid, allowed)
        assert whole or not first
        answers.append((first, whole))
    assert answers[0] == (True, True) and (False, False) in answers
    rule, span = sv._Rule(allowed, False), (int(frames[0]), int(frames[-1]) + 1)
    asked = [sv._clears(t, layout, pair, pair, span, rule) for t in trials]
    unasked = gl.Layout.known_overlaps
    try:
        gl.Layout.known_overlaps = lambda self, i, j: None
        assert [sv._clears(t, layout, pair, pair, span, rule) for t in trials] == asked
    finally:
        gl.Layout.known_overlaps = unasked
    assert not asked[0] and any(asked)


def _near(layout, i, j):
    """Frames in which the two placed bodies' bounding cylinders meet (the uncut first stage)."""
    ci, cj = layout.placed_centres(i), layout.placed_centres(j)
    gap = np.hypot(*(ci - cj)[:, [0, 2]].T)
    return np.nonzero(gap < layout.local[i].reach_xz + layout.local[j].reach_xz)[0]


def test_the_envelope_cull_holds_at_its_edge_where_the_reach_is_widest():
    """Dancer 1 stands far from 0 but for one frame, in which it also lifts its arms (its reach on
    the floor is widest then), it steps to 1 cm inside the two bodies' floor reach: the cull must
    not fire (its bound is the largest reach, not a typical one); 2 cm outside it, it fires and no
    cylinder meets."""
    bb = grid(2)
    n = int(round((bb[-1, 4] + 1) * FPS))
    step = n // 2

    def layout(gap_m):
        a, b = standing(n), standing(n)
        b.local_rot[step] = 0.0
        b.local_rot[step, :, 3] = 1.0  # arms out (the T-pose): a wider reach in that frame only
        lay = _layout([a, b], [st.Formation(0, (st.Spot(0.0, 0.0), st.Spot(3.0, 0.0)))], bb)
        rim = lay.local[0].reach_xz[step] + lay.local[1].reach_xz[step]
        c0, c1 = lay.placed_centres(0)[step], lay.placed_centres(1)[step]
        assert abs(c1[2] - c0[2]) < 1e-9  # side by side on x: moving along x sets the floor gap
        b.root_pos[step, 0] -= (c1[0] - c0[0]) - (rim + gap_m)
        return _layout([a, b], [st.Formation(0, (st.Spot(0.0, 0.0), st.Spot(3.0, 0.0)))], bb)

    inside = layout(-0.01)
    assert inside.local[1].reach_xz[step] > inside.local[1].reach_xz[0] + 0.5
    assert list(_near(inside, 0, 1)) == [step] and not inside._apart_all_song(0, 1)
    outside = layout(0.02)
    assert len(_near(outside, 0, 1)) == 0 and outside._apart_all_song(0, 1)
    for lay in (inside, outside):
        assert np.array_equal(lay.pair_overlaps(0, 1), _uncut(lay, 0, 1))
    assert list(inside.pair_overlaps(0, 1)) == [step]  # the T-pose's hand on the other's shoulder


def _farthest_on_the_floor(body):
    """Per frame, the floor direction (unit, ``(F, 2)``) from the centre to the capsule end that
    reaches farthest from the centre's vertical line (its radius included), and that reach."""
    ends = np.concatenate([body.a, body.b], axis=1)[..., [0, 2]] - body.centre[:, None, [0, 2]]
    reach = np.linalg.norm(ends, axis=-1) + np.tile(body.radius, 2)
    k = np.argmax(reach, axis=1)
    v = ends[np.arange(len(k)), k]
    return v / np.linalg.norm(v, axis=1, keepdims=True), reach.max(axis=1)


def test_the_upright_cylinder_holds_every_capsule_and_touches_the_farthest():
    """``reach_xz`` is the farthest any capsule reaches from the vertical line through the centre,
    frame by frame, and a body placed on the stage keeps it (a turn about +Y and a floor move)."""
    m = dance_take(1, seconds=4.0)
    local = bd.body(m)
    assert np.allclose(_farthest_on_the_floor(local)[1], local.reach_xz, rtol=0, atol=1e-12)
    yaw = np.linspace(0.0, 5.0, m.n_frames)
    shift = np.stack([np.linspace(-2, 2, m.n_frames), np.linspace(1, -1, m.n_frames)], axis=1)
    placed = bd.moved(local, yaw, shift)  # its centre the local one moved (not the placed points' box)
    assert np.allclose(_farthest_on_the_floor(placed)[1], placed.reach_xz, rtol=0, atol=1e-9)
    assert np.all(local.reach_xz <= local.reach + 1e-12) and np.any(local.reach_xz < local.reach - 0.3)


def test_the_cylinder_cull_keeps_a_touch_at_its_rim_and_drops_only_what_is_apart():
    """A dance and itself turned half round, set frame by frame along the floor direction in which
    it reaches farthest so that the two farthest capsule ends overlap by 1 mm: every frame is an
    overlap (a cull without the capsules' radii, or on the sphere's centre but a narrower radius,
    drops them); 1 mm apart, none is, and the exact clearance agrees frame by frame both ways."""
    m = dance_take(2, seconds=4.0)
    local = bd.body(m)
    d, rho = _farthest_on_the_floor(local)
    n = m.n_frames
    turned = np.full(n, np.pi)  # x -> -x, z -> -z: its farthest end now points back along -d
    for depth, overlapping in ((0.001, True), (-0.001, False)):
        target = local.centre[:, [0, 2]] + d * (2 * rho - depth)[:, None]
        other = bd.moved(local, turned, target + local.centre[:, [0, 2]])  # R(pi) c + s = target
        exact = np.nonzero(bd.clearance(local, other) < 0.0)[0]
        got = bd.overlap_frames(local, other)
        assert np.array_equal(got, exact)
        assert len(got) == (n if overlapping else 0)
        meet = bd.cylinders_meet(local.centre, other.centre, local.reach_xz, other.reach_xz)
        assert meet.all() if overlapping else not meet.any()


def test_dancers_side_by_side_meet_by_their_spheres_but_not_by_their_cylinders():
    """Two standing dancers 0.9 m apart: their bounding spheres overlap in every frame, their
    cylinders in none, so no frame is sent to the capsules; the exact clearance is positive."""
    a, b = bd.body(standing(5)), bd.body(standing(5, x=0.9))
    assert np.all(np.linalg.norm(a.centre - b.centre, axis=1) < a.reach + b.reach)
    assert len(bd.near_frames(a, b)) == 0 and len(bd.overlap_frames(a, b)) == 0
    assert np.all(bd.clearance(a, b) > 0.0)


def _lock_weights_loop(flags, fps, lo=0, hi=None, release=None):
    """The lock weights as they were, contact by contact in Python: the reference for the arrays."""
    from engine.motion import contacts as ct

    F = len(flags)
    hi = F if hi is None else hi
    n = max(1, int(round(ct.BLEND_S * fps)))
    w, owner = np.zeros(F), np.full(F, -1)
    ivs = []
    for a, b in [(max(a, lo), min(b, hi)) for a, b in ct.intervals(flags) if min(b, hi) > max(a, lo)]:
        if ivs and a - ivs[-1][1] <= ct.MERGE_GAP:
            ivs[-1] = (ivs[-1][0], b)
        else:
            ivs.append((a, b))
    for k, (a, b) in enumerate(ivs):
        out = n if release is None else max(n, int(release[k]))
        prev = n if release is None or k == 0 else max(n, int(release[k - 1]))
        start = ivs[k - 1][1] + (a - ivs[k - 1][1]) * prev // (prev + n) \
            if k > 0 and a - ivs[k - 1][1] < prev + n + 1 else max(lo, a - n)
        end = b + (ivs[k + 1][0] - b) * out // (out + n) \
            if k + 1 < len(ivs) and ivs[k + 1][0] - b < out + n + 1 else min(hi - 1, b + out - 1)
        for f in range(start, end + 1):  # a later contact's frame wins where two meet
            up = ct.smootherstep((f - start) / n) if start < a else 1.0
            down = ct.smootherstep((end - f) / out) if end >= b else 1.0
            w[f], owner[f] = min(up, down), k
    return w, owner, ivs


def test_lock_weights_at_once_are_the_contact_by_contact_loop():
    """The contacts merged, cut and ramped as arrays give the loop's weights, owners and contacts,
    bit for bit: runs touching the ends, gaps of 1..MERGE_GAP+1 frames, ramps that meet, releases."""
    from engine.motion import contacts as ct

    rng = np.random.default_rng(7)
    for trial in range(60):
        F = int(rng.integers(1, 400))
        flags = rng.random(F) < rng.uniform(0.2, 0.9)
        flags[rng.random(F) < 0.1] ^= True
        lo = int(rng.integers(0, max(F // 4, 1)))
        hi = int(rng.integers(max(lo, 3 * F // 4), F + 1))
        fps = float(rng.choice([24.0, 30.0, 60.0, 120.0]))
        want = _lock_weights_loop(flags, fps, lo, hi)
        got = ct.lock_weights(flags, fps, lo, hi)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1]) and got[2] == want[2], trial
        release = rng.integers(0, 12, len(want[2]))
        want = _lock_weights_loop(flags, fps, lo, hi, release)
        got = ct.lock_weights(flags, fps, lo, hi, release)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1]) and got[2] == want[2], trial
    assert ct.lock_weights(np.zeros(10, dtype=bool), 30.0)[2] == []


def _normalize_main(q):
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    return q / np.where(n > 0, n, 1.0)


def _slerp_main(a, b, t):
    """``quat.slerp`` as it was, with ``np.linalg.norm`` and ``np.clip``."""
    a, b = _normalize_main(a), _normalize_main(b)
    t = np.asarray(t, dtype=np.float64)[..., None]
    d = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(d < 0, -b, b)
    d = np.abs(d)
    theta = np.arccos(np.clip(d, -1.0, 1.0))
    s = np.sin(theta)
    small = s < 1e-6
    s_safe = np.where(small, 1.0, s)
    wa = np.where(small, 1.0 - t, np.sin((1.0 - t) * theta) / s_safe)
    wb = np.where(small, t, np.sin(t * theta) / s_safe)
    return _normalize_main(wa * a + wb * b)


def test_normalize_and_slerp_without_the_dispatch_are_the_same_bits():
    """``quat.normalize`` sums as ``np.linalg.norm`` does and ``slerp`` bounds its cosine with
    ``minimum`` (it is never negative there): the same bits as the library calls, any shape."""
    from engine.motion import quat

    rng = np.random.default_rng(3)
    for shape in ((4,), (7, 4), (5, 21, 4), (2, 3, 5, 4)):
        q = rng.normal(size=shape) * rng.choice([1e-3, 1.0, 1e3])
        assert np.array_equal(quat.normalize(q), _normalize_main(q))
        a, b = rng.normal(size=shape), rng.normal(size=shape)
        if b.ndim > 1:
            b[0] = a[0]  # equal rotations: the small-angle branch
            b[-1] = -a[-1]  # opposite signs: the same rotation the short way
        t = rng.random(shape[:-1])
        assert np.array_equal(quat.slerp(a, b, t), _slerp_main(a, b, t))
    assert np.array_equal(quat.normalize(np.zeros(4)), np.zeros(4))


def test_the_ab_bench_loads_a_checkout_as_its_own_package(tmp_path, monkeypatch):
    """``bench/bench_group_ab.py`` times two checkouts in one process: each ``engine`` copied under
    its own name, every absolute import renamed, so neither reaches the other's modules."""
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    monkeypatch.syspath_prepend(str(root))
    monkeypatch.syspath_prepend(str(tmp_path))
    from bench.bench_group_ab import leaks, load_engine

    name = "engine_ab_check"
    try:
        compose, group, store = load_engine(root, name, tmp_path)
        assert Path(compose.__file__).is_relative_to(tmp_path)
        assert group.md.__name__ == f"{name}.group.modes" and group.solve.__module__ == f"{name}.group.solve"
        assert compose.connect.__name__ == f"{name}.dance.connect"
        assert store.Library.__module__ == f"{name}.library.store"
        assert leaks(name) == [] and leaks("engine")  # the plain engine's own modules are all its own
    finally:
        for m in [m for m in sys.modules if m == name or m.startswith(name + ".")]:
            del sys.modules[m]


def test_the_same_arrays_bench_names_every_array_that_differs(monkeypatch):
    """``bench/bench_group_same.py`` reports an array whose values, dtype or presence differ, and
    nothing when all are the same (its 'identical' count is what a record reports)."""
    from pathlib import Path

    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[1]))
    from bench.bench_group_same import differing

    a = {"x": np.arange(3.0), "y": np.asarray("record"), "z": np.zeros(2)}
    assert differing(a, dict(a)) == []
    b = dict(a, x=np.array([0.0, 1.0, 2.0 + 1e-15]), y=np.asarray("record "), z=np.zeros(2, dtype=np.float32))
    assert differing(a, b) == ["x", "y", "z"]
    assert differing(a, {k: v for k, v in a.items() if k != "z"}) == ["z"]


def test_spot_tracks_cut_by_bisection_are_the_comparisons_frame_by_frame():
    """Record 040: on rising times a travel's frames are found by bisection, a slice; on times in any
    other order by comparison, a mask. The tracks of every frame, of frames cut where travels start
    and end (a time equal to a start included), and of the same frames shuffled, agree exactly;
    so do travels whose starts are out of order (each then sets every time from its start on)."""
    bb = grid(12)
    n = int(round((bb[-1, 4] + 1) * FPS))
    spots = (st.Spot(-1.0, 0.0, 10.0), st.Spot(1.0, 0.5, -20.0))
    forms = [st.Formation(b, spots if (b // 3) % 2 == 0 else spots[::-1], travel_counts=4) for b in (0, 3, 6, 9)]
    trs = st.travels(forms, bb)
    trs = [replace(tr, bend_m=0.3 * (tr.keyframe % 2) - 0.1) for tr in trs]
    late = [replace(tr, t0=tr.t0 + 2.5, t1=tr.t1 + 2.5) if tr.keyframe == 1 else tr for tr in trs]  # starts out of order
    starts = np.array(sorted({int(round(tr.t0 * FPS)) for tr in trs} | {int(round(tr.t1 * FPS)) for tr in trs}))
    assert any(np.isclose(f / FPS, tr.t0) for f in starts for tr in trs)  # a frame on a start
    rng = np.random.default_rng(3)
    for travels in (trs, late):
        whole = st.spot_tracks(forms, travels, n, FPS)
        for frames in (np.arange(n), np.sort(np.r_[starts, starts - 1, starts + 1]).clip(0, n - 1), starts[2:9]):
            shuffled = rng.permutation(frames)
            cut = st.spot_tracks(forms, travels, n, FPS, frames=frames)
            mixed = st.spot_tracks(forms, travels, n, FPS, frames=shuffled)
            back = np.argsort(shuffled, kind="stable")
            for d in range(2):
                for name in ("xz", "yaw", "phase"):
                    assert np.array_equal(getattr(cut[d], name), getattr(whole[d], name)[frames])
                    assert np.array_equal(getattr(mixed[d], name)[back], getattr(cut[d], name))


def test_frames_not_given_up_asked_per_period_are_the_frame_by_frame_answer():
    """Record 040: ``_first_conflict`` asks which overlap frames lie in a period not given up once
    per period the frames cover; it answers as asking each frame (nothing, some and every period
    given up, for this pair and for another)."""
    n = 600
    travel = np.zeros(n, dtype=bool)
    key = np.zeros(n, dtype=np.int64)
    for k, (a, b) in enumerate([(100, 160), (300, 340), (500, 560)], start=1):
        travel[a:b], key[a:] = True, k
    periods = gl.Periods(travel=travel, keyframe=key, first=np.zeros(n, dtype=np.int64), stop=np.full(n, n))
    frames = np.sort(np.random.default_rng(5).choice(n, 200, replace=False))
    pair = (1, 3)
    every = {(pair, kd, k) for kd in ("travel", "hold") for k in range(4)}
    for given_up in (set(), {(pair, "travel", 1)}, {(pair, "hold", 2), (pair, "travel", 3), ((0, 1), "hold", 0)},
                     every, {((0, 1), kd, k) for _, kd, k in every}):
        loop = np.array([(pair, "travel" if travel[f] else "hold", int(key[f])) not in given_up for f in frames])
        assert np.array_equal(sv._not_given_up(pair, frames, periods, given_up), loop)
        assert np.array_equal(sv._not_given_up(pair, frames[:1], periods, given_up), loop[:1])
