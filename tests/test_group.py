"""Groups (issue 26), headless: bodies as capsules, the stage, the solver, the modes, the figures."""
from types import SimpleNamespace

import numpy as np
import pytest

from engine.dance import compose
from engine.group import bodies as bd
from engine.group import evaluate as gev
from engine.group import lanes as ln
from engine.group import modes as md
from engine.group import stage as st
from engine.group.group import generate_group
from engine.group.solve import solve
from engine.motion import quat
from engine.motion.skeleton import CANONICAL, mirror, rest_motion

from test_compose import dance_take, fake_song

FPS = 30.0


def standing(n_frames, fps=FPS, x=0.0, z=0.0):
    """The canonical humanoid standing with its arms down at (x, z), facing +Z."""
    m = rest_motion(n_frames, fps)
    for side, sign in (("Left", -1.0), ("Right", 1.0)):
        a = sign * np.pi / 2  # the arm points along ±X at rest: turned about Z to point down
        m.local_rot[:, CANONICAL.index(f"{side}Arm")] = [0.0, 0.0, np.sin(a / 2), np.cos(a / 2)]
    m.root_pos[:, 0] += x
    m.root_pos[:, 2] += z
    return m


def grid(n_bars, bpm=120.0, offset=0.5):
    beats = offset + 60.0 / bpm * np.arange(4 * n_bars + 1)
    return np.stack([beats[4 * i:4 * i + 5] for i in range(n_bars)])


# ---------------------------------------------------------------------------------------------- bodies
def test_segment_distance_matches_dense_sampling():
    rng = np.random.default_rng(3)
    p1, q1, p2, q2 = (rng.normal(size=(200, 3)) for _ in range(4))
    q2[:20] = p2[:20] + 1e-9  # nearly a point
    q1[20:40] = p1[20:40] + (q2[20:40] - p2[20:40])  # parallel segments
    got = bd.segment_distance(p1, q1, p2, q2)
    u = np.linspace(0, 1, 401)
    a = p1[:, None] + (q1 - p1)[:, None] * u[None, :, None]
    b = p2[:, None] + (q2 - p2)[:, None] * u[None, :, None]
    brute = np.linalg.norm(a[:, :, None] - b[:, None], axis=-1).min(axis=(1, 2))
    assert np.all(got <= brute + 1e-9)
    assert np.allclose(got, brute, atol=5e-3)


def test_clearance_of_two_standing_bodies_is_their_gap():
    a, b = bd.body(standing(3)), bd.body(standing(3, x=1.0))
    # The widest capsule sideways is the shoulder girdle: LeftArm at x = 0.18, radius 0.06.
    assert bd.clearance(a, b) == pytest.approx(np.full(3, 1.0 - 2 * 0.24), abs=1e-9)
    assert bd.min_clearance(a, b) == pytest.approx(0.52, abs=1e-9)
    assert len(bd.overlap_frames(a, b)) == 0


def test_overlap_frames_are_the_frames_whose_exact_clearance_is_negative():
    """The culls before the exact test drop only capsule pairs that cannot touch: the frames are
    those of the uncut all-pairs clearance, for two dances passing at every distance, face to
    face and side by side, and one body standing inside the other (centres together)."""
    a, b = dance_take(1, seconds=6.0), dance_take(2, seconds=6.0)
    n = a.n_frames
    yaw = np.linspace(0.0, 3.0, n)
    shift = np.stack([np.linspace(-1.5, 1.5, n), 0.3 * np.sin(np.linspace(0, 9, n))], axis=1)
    here = bd.body(a)
    passing = (bd.moved(bd.body(b), yaw, shift), bd.moved(bd.body(b), -yaw, shift[:, ::-1]))
    for placed, some in zip(passing + (bd.body(a),), (True, True, False)):
        exact = np.nonzero(bd.clearance(here, placed) < 0.0)[0]
        assert (0 < len(exact) < n) if some else len(exact) == n
        assert np.array_equal(bd.overlap_frames(here, placed), exact)


def test_a_body_walking_through_another_overlaps_unless_contact_is_allowed():
    n = 60
    still = standing(n)
    walker = standing(n, x=-2.0)
    walker.root_pos[:, 0] += np.linspace(0.0, 4.0, n)  # straight through the other one
    frames = bd.intersection_frames([still, walker])
    # Overlap while the roots are closer than about two shoulder-girdle half-widths (0.48 m).
    close = np.abs(walker.root_pos[:, 0]) < 0.48
    assert frames[(0, 1)] == close.sum() > 0
    assert bd.intersection_frames([still, walker], contacts=[(1, 0)]) == {}


def test_moved_body_is_the_placed_motions_body():
    m = dance_take(1, seconds=2.0)
    yaw = np.linspace(0.0, 2.0, m.n_frames)
    shift = np.stack([np.linspace(0, 1, m.n_frames), np.linspace(2, -1, m.n_frames)], axis=1)
    a = bd.moved(bd.body(m), yaw, shift)
    b = bd.body(st.apply_placement(m, yaw, shift))
    assert np.allclose(a.a, b.a, atol=1e-9) and np.allclose(a.b, b.b, atol=1e-9)
    ends = np.concatenate([a.a, a.b], axis=1)  # the moved bounding sphere still holds every capsule
    assert np.all(np.linalg.norm(ends - a.centre[:, None], axis=-1) + np.tile(a.radius, 2) <= a.reach[:, None] + 1e-9)


# ---------------------------------------------------------------------------------------------- stage
@pytest.mark.parametrize("name", st.PRESETS)
@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
def test_every_preset_gives_n_spots_spaced_and_centred(name, n):
    spots = st.preset(name, n, spacing=1.5)
    assert len(spots) == n
    p = np.array([[s.x, s.z] for s in spots])
    assert np.allclose(0.5 * (p.min(axis=0) + p.max(axis=0)), 0.0)
    assert all(s.facing_deg == 0.0 for s in spots)
    if n > 1:
        d = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(n) * 99
        assert d.min() >= 1.5 - 1e-9


def test_preset_shapes():
    line = st.preset("line", 4)
    assert len({s.z for s in line}) == 1 and [s.x for s in line] == sorted(s.x for s in line)
    v = st.preset("v", 5)
    assert v[0].z == max(s.z for s in v) and v[0].x == pytest.approx(0.0)  # the point of the V in front
    assert v[1].x < 0 < v[2].x and v[1].z == pytest.approx(v[2].z)
    diag = st.preset("diagonal", 3)
    assert diag[0].x < diag[1].x < diag[2].x and diag[0].z < diag[1].z < diag[2].z
    circle = st.preset("circle", 6)
    r = [np.hypot(s.x, s.z) for s in circle]
    assert np.allclose(r, r[0]) and circle[0].z == pytest.approx(r[0])  # dancer 0 at the front
    rows = st.preset("rows", 5)
    assert sorted({round(s.z, 9) for s in rows}) == [-0.75, 0.75]
    assert sum(s.z > 0 for s in rows) == 3
    with pytest.raises(ValueError):
        st.preset("square", 4)


def test_spot_track_holds_then_travels_over_the_bar_before_the_keyframe():
    bb = grid(8)
    a = (st.Spot(-1.0, 0.0), st.Spot(1.0, 0.0))
    b = (st.Spot(-2.0, 1.0, 90.0), st.Spot(2.0, -1.0))
    forms = [st.Formation(0, a), st.Formation(4, b)]
    trs = st.travels(forms, bb)
    assert [(tr.t0, tr.t1) for tr in trs] == [(bb[3, 0], bb[4, 0])] * 2
    n = int(round((bb[-1, 4] + 1) * FPS))
    tracks = st.spot_tracks(forms, trs, n, FPS)
    f0, f1 = (compose.frame_ceil(np.array([bb[3, 0], bb[4, 0]]), FPS)).tolist()
    assert np.allclose(tracks[0].xz[:f0 + 1], [-1.0, 0.0])
    assert np.allclose(tracks[0].xz[f1:], [-2.0, 1.0]) and np.allclose(tracks[0].yaw[f1:], np.pi / 2)
    step = np.linalg.norm(np.diff(tracks[0].xz, axis=0), axis=1)
    assert step[f0 - 1] < 1e-9 and step[f1] < 1e-9  # eased: no speed at either end
    assert step[(f0 + f1) // 2] > step[f0 + 2]
    # Eight counts: the travel starts two bars before
    trs8 = st.travels([forms[0], st.Formation(4, b, travel_counts=8)], bb)
    assert trs8[0].t0 == bb[2, 0]


def test_place_keeps_the_motions_own_travel_relative_to_its_spot():
    bb = grid(8)
    n = int(round((bb[-1, 4] + 1) * FPS))
    m = standing(n)
    m.root_pos[:, 0] += 0.1 * np.arange(n) / FPS  # drifts 0.1 m/s to its left
    forms = [st.Formation(0, (st.Spot(1.0, 2.0, 90.0),)), st.Formation(4, (st.Spot(-1.0, 0.0, 90.0),))]
    trs = st.travels(forms, bb)
    track = st.spot_tracks(forms, trs, n, FPS)[0]
    arr = st.arrival_frames(forms, trs, 0, n, FPS)
    placed = st.place(m, track, arr)
    for k, f in enumerate(arr):  # on the spot at every arrival
        assert placed.root_pos[f, [0, 2]] == pytest.approx([forms[k].spots[0].x, forms[k].spots[0].z], abs=1e-9)
    # Before the travel: the drift, turned by the facing (90°: the motion's +X becomes the stage's -Z)
    f = arr[1] - 200
    assert placed.root_pos[f, 2] - 2.0 == pytest.approx(-(m.root_pos[f, 0] - m.root_pos[0, 0]), abs=1e-9)
    assert placed.root_pos[:, 1] == pytest.approx(m.root_pos[:, 1])
    held = st.place(m, track, arr, hold_on_spot=True)
    assert np.allclose(held.root_pos[:, [0, 2]], track.xz) and np.allclose(held.root_pos[:, 1], m.root_pos[:, 1])
    assert np.all(np.linalg.norm(np.diff(placed.root_pos, axis=0), axis=1) < 0.2)  # never a jump


# ---------------------------------------------------------------------------------------------- solve
def _swap_case(n_bars=6, key=3, spacing=1.5):
    bb = grid(n_bars)
    n = int(round((bb[-1, 4] + 1) * FPS))
    spots = st.preset("line", 2, spacing=spacing)
    forms = [st.Formation(0, spots), st.Formation(key, tuple(reversed(spots)))]
    return bb, n, forms


def _unsolved_frames(motions, forms, bb):
    trs = st.travels(forms, bb)
    n = motions[0].n_frames
    tracks = st.spot_tracks(forms, trs, n, FPS)
    placed = [st.place(m, tracks[d], st.arrival_frames(forms, trs, d, n, FPS)) for d, m in enumerate(motions)]
    return bd.intersection_frames(placed)


def test_two_dancers_swapping_places_are_curved_apart_and_the_report_says_so():
    bb, n, forms = _swap_case()
    motions = [standing(n), standing(n)]
    before = _unsolved_frames(motions, forms, bb)[(0, 1)]
    assert before > 0  # straight across: they meet in the middle
    out = solve(motions, forms, bb, FPS)
    assert bd.intersection_frames(out.motions) == {(0, 1): 0}
    assert out.unsolved == []
    assert [a.kind for a in out.actions] == ["curve"]  # a swap cannot be staggered apart
    act = out.actions[0]
    assert act.pair == (0, 1) and act.bar == 2 and act.frames_before > 0
    assert "curved" in act.text and act.to_json()["dancers"] == [0, 1]
    bends = [tr.bend_m for tr in out.travels]
    assert all(b != 0 for b in bends)
    # both still arrive on their new spots
    for d in (0, 1):
        f = out.arrivals[d][1]
        s = forms[1].spots[d]
        assert out.motions[d].root_pos[f, [0, 2]] == pytest.approx([s.x, s.z], abs=1e-9)


def test_a_dancer_standing_still_is_not_bent_nor_said_to_be():
    """Dancer 2 walks through dancer 1, who stays on its spot: the body solver (no lanes first)
    curves the walker's path only; a bend given to one who goes nowhere moves nothing, so it is
    neither tried nor written in the record."""
    bb = grid(6)
    n = int(round((bb[-1, 4] + 1) * FPS))
    forms = [st.Formation(0, (st.Spot(0.0, 0.0), st.Spot(-1.5, 0.0))),
             st.Formation(3, (st.Spot(0.0, 0.0), st.Spot(1.5, 0.0)), travel_counts=8)]
    out = solve([standing(n), standing(n)], forms, bb, FPS, lanes=False)
    assert bd.intersection_frames(out.motions) == {(0, 1): 0}
    assert [(a.kind, a.pair) for a in out.actions] == [("curve", (0, 1))]
    assert list(out.actions[0].params["bends_m"]) == [1]
    assert "curved by dancer 2 " in out.actions[0].text and "dancer 1 +" not in out.actions[0].text
    assert [tr.bend_m != 0.0 for tr in sorted(out.travels, key=lambda tr: tr.dancer)] == [False, True]
    assert np.abs(out.motions[0].root_pos[:, [0, 2]]).max() < 1e-9  # on its spot all song


def test_crossing_paths_are_staggered_first():
    bb = grid(6)
    n = int(round((bb[-1, 4] + 1) * FPS))
    a = (st.Spot(-1.0, -1.0), st.Spot(1.0, -1.0))
    b = (st.Spot(1.0, 1.0), st.Spot(-1.0, 1.0))  # an X: the paths cross at the centre
    forms = [st.Formation(0, a), st.Formation(3, b, travel_counts=8)]  # 2.8 m in 4 s: a stagger is a walk
    motions = [standing(n), standing(n)]
    assert _unsolved_frames(motions, forms, bb)[(0, 1)] > 0
    out = solve(motions, forms, bb, FPS)
    assert bd.intersection_frames(out.motions) == {(0, 1): 0}
    assert [a.kind for a in out.actions] == ["stagger"]
    first, second = out.actions[0].params["first"], out.actions[0].params["second"]
    trs = {tr.dancer: tr for tr in out.travels}
    assert trs[first].t0 < trs[second].t0 and trs[first].t1 < trs[second].t1


def test_a_stagger_that_would_make_a_dancer_sprint_is_not_tried():
    bb = grid(6)
    n = int(round((bb[-1, 4] + 1) * FPS))
    a = (st.Spot(-1.5, -1.5), st.Spot(1.5, -1.5))
    b = (st.Spot(1.5, 1.5), st.Spot(-1.5, 1.5))  # 4.2 m in 2 s: 4 m/s at its fastest, 6.6 staggered
    forms = [st.Formation(0, a), st.Formation(3, b)]
    trs = st.travels(forms, bb)
    assert max(ln.peak_speed(tr) for tr in trs) > ln.SPEED_CAP
    out = solve([standing(n), standing(n)], forms, bb, FPS)
    assert bd.intersection_frames(out.motions) == {(0, 1): 0}
    assert [x.kind for x in out.actions] == ["curve"] and "first" not in out.actions[0].params
    assert all(tr.t0 == tr.window[0] and tr.t1 == tr.window[1] for tr in out.travels)


def test_six_dancers_crossing_at_once_are_kept_apart():
    """Six dancers with their arms out (1.7 m across) in two rows, reversed and back over 8 counts
    each: met one pair at a time, the solver left 4 frames overlapping (2 conflicts unsolved); with
    lanes planned on the dots first every body stays clear and everyone arrives on its spot."""
    out = rows_reversed_and_back(6, 1.8)
    lanes = [a for a in out.actions if "lane_m" in a.params]
    assert lanes and all("would pass within" in a.text for a in lanes)
    assert all(a.params["lane_m"] >= ln.LANE_M for a in lanes)


def rows_reversed_and_back(n_dancers, spacing):
    """Arms-out dancers in two rows ``spacing`` m apart, reversed and back over 8 counts each, solved;
    checked clear, nothing unsolved, everyone on its spot at each arrival: the :class:`Solved`."""
    bb = grid(12)
    n = int(round((bb[-1, 4] + 1) * FPS))
    spots = st.preset("rows", n_dancers, spacing=spacing)
    forms = [st.Formation(0, spots), st.Formation(4, tuple(reversed(spots)), travel_counts=8),
             st.Formation(8, spots, travel_counts=8)]
    out = solve([rest_motion(n, FPS) for _ in range(n_dancers)], forms, bb, FPS)
    assert sum(bd.intersection_frames(out.motions).values()) == 0 and out.unsolved == []
    for d in range(n_dancers):
        for k, f in enumerate(out.arrivals[d]):
            s = out.formations[k].spots[d]
            assert out.motions[d].root_pos[f, [0, 2]] == pytest.approx([s.x, s.z], abs=1e-9)
    return out


def test_dots_measured_again_only_for_the_moved_dancers_are_the_whole_measure():
    """A lane candidate moves one or two dancers' dots: only their pairs are measured again, and
    the closest approaches are the whole measure's, bit for bit."""
    rng = np.random.default_rng(5)
    paths = rng.normal(size=(6, 40, 2))
    before = ln._closest(paths)
    trial = paths.copy()
    trial[[1, 4]] = rng.normal(size=(2, 40, 2))
    got = ln._closest(trial, before, [1, 4])
    assert np.array_equal(got, ln._closest(trial)) and not np.array_equal(got, before)


def test_lanes_leave_dots_that_stay_apart_alone_and_part_those_that_meet():
    bb = grid(6)
    spots = st.preset("line", 3, spacing=1.5)
    swap = (spots[2], spots[1], spots[0])  # the outer two swap through the middle one
    trs = st.travels([st.Formation(0, spots), st.Formation(3, swap, travel_counts=8)], bb)
    new, lanes = ln.plan_lanes(trs, FPS)
    assert new[1] == trs[1]  # the middle dancer stands: its straight path kept
    assert lanes and all(params for _, _, params, _ in lanes)
    t = np.arange(*compose.frame_ceil(np.array(trs[0].window), FPS)) / FPS
    paths = ln.dot_paths(new, t)
    gaps = np.linalg.norm(paths[:, None] - paths[None, :], axis=-1).min(axis=2)
    assert gaps[0, 2] >= ln.LANE_M and gaps[0, 1] >= ln.LANE_M - 1e-3 and gaps[1, 2] >= ln.LANE_M - 1e-3
    held = st.travels([st.Formation(0, spots), st.Formation(3, spots)], bb)
    assert ln.plan_lanes(held, FPS) == (held, [])


def test_dancers_too_close_on_their_spots_are_spread():
    bb = grid(4)
    n = int(round((bb[-1, 4] + 1) * FPS))
    forms = [st.Formation(0, st.preset("line", 3, spacing=0.4))]
    out = solve([standing(n) for _ in range(3)], forms, bb, FPS)
    assert all(v == 0 for v in bd.intersection_frames(out.motions).values())
    assert {a.kind for a in out.actions} == {"widen"}
    spots = out.formations[0].spots
    assert min(abs(spots[i].x - spots[i + 1].x) for i in range(2)) >= 0.48


def test_dancers_drifting_into_each_other_on_a_narrow_stage_are_tethered():
    bb = grid(4)
    n = int(round((bb[-1, 4] + 1) * FPS))
    a, b = standing(n), standing(n)
    drift = np.linspace(0.0, 0.8, n)  # their dances walk towards each other
    a.root_pos[:, 0] += drift
    b.root_pos[:, 0] -= drift
    forms = [st.Formation(0, (st.Spot(-0.8, 0.0), st.Spot(0.8, 0.0)))]
    out = solve([a, b], forms, bb, FPS, stage=st.Stage(width=1.8, depth=2.0))
    assert bd.intersection_frames(out.motions) == {(0, 1): 0} and out.unsolved == []
    assert [x.kind for x in out.actions] == ["tether"] and "held nearer" in out.actions[0].text
    share = out.actions[0].params["share"]
    assert out.motions[0].root_pos[-1, 0] == pytest.approx(-0.8 + (1 - share) * 0.8, abs=1e-9)


def test_dances_drifting_into_each_other_on_their_spots_are_tethered_before_the_formation_moves():
    """On a stage wide enough to spread them, the pair is still held nearer its spots first: pushing
    spots apart squeezed the next pair (main spread the formation here)."""
    bb = grid(4)
    n = int(round((bb[-1, 4] + 1) * FPS))
    a, b = standing(n), standing(n)
    drift = np.linspace(0.0, 0.8, n)
    a.root_pos[:, 0] += drift
    b.root_pos[:, 0] -= drift
    forms = [st.Formation(0, (st.Spot(-0.8, 0.0), st.Spot(0.8, 0.0)))]
    out = solve([a, b], forms, bb, FPS)
    assert bd.intersection_frames(out.motions) == {(0, 1): 0} and out.unsolved == []
    assert [x.kind for x in out.actions] == ["tether"]
    assert out.formations[0].spots == forms[0].spots


def test_what_cannot_be_solved_is_reported_with_bar_pair_and_reason():
    bb = grid(4)
    n = int(round((bb[-1, 4] + 1) * FPS))
    one_spot = [st.Formation(0, (st.Spot(0.5, 0.0), st.Spot(0.5, 0.0), st.Spot(3.0, 0.0)))]
    out = solve([standing(n) for _ in range(3)], one_spot, bb, FPS)
    assert [(u.bar, u.pair, u.reason) for u in out.unsolved] == [(0, (0, 1), "same_spot")]
    assert out.unsolved[0].frames == bd.intersection_frames(out.motions)[(0, 1)] > 0
    assert "one spot" in out.unsolved[0].text and out.report()["unsolved"][0]["reason"] == "same_spot"
    # a stage too narrow to spread them
    tight = [st.Formation(0, (st.Spot(-0.15, 0.0), st.Spot(0.15, 0.0)))]
    out = solve([standing(n), standing(n)], tight, bb, FPS, stage=st.Stage(width=0.5, depth=0.5))
    assert [(u.pair, u.reason) for u in out.unsolved] == [((0, 1), "stage_too_small")]
    # unless the creator allows them to touch (a partner hold)
    out = solve([standing(n), standing(n)], tight, bb, FPS, stage=st.Stage(width=0.5, depth=0.5),
                contacts=[(0, 1)])
    assert out.unsolved == [] and out.actions == []


# ---------------------------------------------------------------------------------------------- modes
@pytest.fixture(scope="module")
def library(tmp_path_factory):
    from engine.library.store import Library

    lib = Library.open(tmp_path_factory.mktemp("grouplib") / "lib.sqlite")
    for seed in range(4):
        lib.add_take(dance_take(seed, seconds=16.0), f"take{seed}.bvh", bpm=120.0, first_beat=0.0)
    yield lib
    lib.close()


@pytest.fixture(scope="module")
def song():
    return fake_song(n_bars=8, bpm=120.0)


WIDE = 4.0  # spacing that keeps the generated (T-posed) takes' arms apart: the modes, not the solver


def test_avoid_makes_the_path_choose_other_moves(library, song):
    first = compose.plan(library, song, {})
    other = compose.plan(library, song, {}, avoid={b: [int(s)] for b, s in enumerate(first.assignments)})
    assert np.all(first.assignments != other.assignments)


def test_own_mode_gives_every_dancer_its_own_moves(library, song):
    g = generate_group(library, song, 3, mode="own", spacing=WIDE)
    ids = np.array([d.dance.assignments for d in g.dancers])
    for i in range(3):
        for j in range(i + 1, 3):
            assert np.mean(ids[i] != ids[j]) >= 0.75


def test_unison_dances_the_leaders_moves(library, song):
    g = generate_group(library, song, 3, mode="unison", spacing=WIDE)
    lead = g.dancers[0].dance
    for d in g.dancers[1:]:
        assert list(d.dance.assignments) == list(lead.assignments)
    r = gev.evaluate_group(g, song, one_dancer=False)
    assert r["spans"][0]["synchrony_frames"] == pytest.approx(0.0, abs=1.0)
    assert r["formation_error_m"] < 0.05 and r["intersection_frames"] == 0


def test_mirror_dances_the_mirrored_twins(library, song):
    g = generate_group(library, song, 3, mode="mirror", spacing=WIDE)
    lead = g.dancers[0].dance
    twins = [library.segment(int(s)).mirror_of for s in lead.assignments]
    assert list(g.dancers[1].dance.assignments) == twins  # every second dancer mirrored
    assert list(g.dancers[2].dance.assignments) == list(lead.assignments)
    # the twins' render is the leader's dance mirrored: the same pose, left for right
    a, b = mirror(lead.motion), g.dancers[1].dance.motion
    mid = slice(*compose.frame_ceil(np.array([song.bar_beats[1, 0], song.bar_beats[6, 4]]), FPS))
    ang = 2 * np.arccos(np.clip(np.abs(np.sum(a.local_rot[mid, 1:] * b.local_rot[mid, 1:], axis=-1)), 0, 1))
    assert np.degrees(np.median(ang)) < 3.0
    # ... bit for bit: the group mirrors the leader's render (modes.mirrored_render) instead of
    # rendering the twins, and that is the twins' own render
    plans = md.plan_group(library, song, 3, [md.whole_song("mirror", 3, len(song.bar_beats))])
    twins_render = compose.render(library, song, plans[1])
    assert np.array_equal(twins_render.motion.local_rot, b.local_rot)
    assert np.array_equal(twins_render.motion.root_pos, b.root_pos)


@pytest.mark.parametrize("k", md.CANON_COUNTS)
def test_canon_delays_dancer_i_by_i_k_counts_and_joins_smoothly(library, song, k):
    g = generate_group(library, song, 3, mode=f"canon:{k}", spacing=WIDE)
    lead = g.dancers[0].dance.motion
    beat = 60.0 / 120.0
    start = int(compose.frame_ceil(song.bar_beats[0, 0], FPS))
    stop = int(compose.frame_ceil(song.bar_beats[-1, 4], FPS))
    pad = compose.join_frames(FPS) + 1
    for i in (1, 2):
        m = g.dancers[i].motion
        delay = int(round(i * k * beat * FPS))
        inside = np.arange(start + delay + pad, stop - pad)
        # the pose (every joint below the root) is the leader's, delay frames later
        assert np.allclose(np.abs(np.sum(m.local_rot[inside, 1:] * lead.local_rot[inside - delay, 1:], -1)), 1,
                           atol=1e-6)
        step = np.linalg.norm(np.diff(m.world_positions(), axis=0), axis=-1).max(axis=1) * FPS
        assert step.max() < 6.0  # no jump anywhere (m/s of the fastest joint)
    with pytest.raises(ValueError):
        md.ModeSpan(0, 3, (0, 1), "canon", canon_counts=3)


def test_a_span_locks_only_its_bars_and_dancers(library, song):
    spans = [md.ModeSpan(2, 5, (0, 2), "unison", leader=2), md.ModeSpan(0, 7, (0, 1), "own")]
    g = generate_group(library, song, 3, spans=spans, spacing=WIDE)
    ids = [list(d.dance.assignments) for d in g.dancers]
    assert ids[0][2:6] == ids[2][2:6]
    assert ids[0][:2] != ids[2][:2] or ids[0][6:] != ids[2][6:]
    assert md.planning_order(3, spans) == [2, 0, 1]


def test_generate_group_for_six_dancers_in_each_preset(library, song):
    for name in st.PRESETS:
        g = generate_group(library, song, 6, formation=name, mode="unison", spacing=WIDE)
        assert len(g.dancers) == 6 and len({d.colour for d in g.dancers}) == 6
        assert [d.name for d in g.dancers] == [f"Dancer {i}" for i in range(1, 7)]
        assert all(d.motion.n_frames == round(song.duration * FPS) for d in g.dancers)
        js = g.to_json()
        assert len(js["formations"][0]["spots"]) == 6 and js["solve"]["unsolved"] == []
    with pytest.raises(ValueError):
        generate_group(library, song, 7)


def test_group_figures_name_every_pair_and_dancer(library, song):
    spots = st.preset("line", 3, spacing=WIDE)
    forms = [st.Formation(0, spots), st.Formation(4, tuple(reversed(spots)))]
    g = generate_group(library, song, 3, formations=forms, mode="own")
    r = gev.evaluate_group(g, song, library=library)
    assert [p["dancers"] for p in r["pairs"]] == [[0, 1], [0, 2], [1, 2]]
    assert r["intersection_frames"] == 0 == sum(p["intersection_frames"] for p in r["pairs"])
    assert r["min_clearance_m"] > 0
    assert r["formation_error_m"] < 1e-6  # the solver's spots, at each arrival
    assert r["dancers"][1]["travel_skating_ratio"] is None  # the middle dancer stays on its spot
    assert r["dancers"][0]["travel_skating_ratio"] is not None
    assert "beat_align_aist" in r["dancers"][0]["figures"]
    assert 0 <= r["source_skating_ratio"] <= 1


def test_evaluate_counts_overlap_only_where_contact_is_not_allowed():
    n = 40
    a, b = standing(n), standing(n, x=0.3)
    span = SimpleNamespace(mode="own")
    fake = SimpleNamespace(motions=[a, b], contacts=((0, 1),), formations=[st.Formation(0, (st.Spot(0, 0),
                           st.Spot(0.3, 0)))], travels=[], fps=FPS, dancers=[], spans=[span])
    pairs = gev._pair_figures(fake)
    assert pairs[0]["contact_allowed"] and pairs[0]["intersection_frames"] == n
    # the shoulder girdles' axes overlap along x: distance 0, less both radii
    assert pairs[0]["min_clearance_m"] == pytest.approx(-0.12, abs=1e-9)


# ---------------------------------------------------------------------------------------------- steps
def test_planted_feet_step_through_a_travel_instead_of_sliding():
    from engine.dance import evaluate as ev
    from engine.group.steps import step_during_travel, travel_windows

    bb = grid(6)
    n = int(round((bb[-1, 4] + 1) * FPS))
    own = standing(n)
    own.root_pos[:, 1] -= 0.01  # the feet on the floor
    forms = [st.Formation(0, (st.Spot(-1.5, 0.0),)), st.Formation(3, (st.Spot(1.5, 0.0),))]
    trs = st.travels(forms, bb)
    track = st.spot_tracks(forms, trs, n, FPS)[0]
    placed = st.place(own, track, st.arrival_frames(forms, trs, 0, n, FPS))
    windows = travel_windows(trs, 0, FPS, n)
    (a, b), = windows
    stepped = step_during_travel(placed, own, windows)
    span = (a / FPS, b / FPS)
    slid = ev.foot_skating_ratio(placed.world_positions(), FPS, span=span)
    walked = ev.foot_skating_ratio(stepped.world_positions(), FPS, span=span)
    assert slid > 0.5 and walked < 0.2
    # the body travels as placed, its hips a little lower while it does
    assert np.allclose(stepped.root_pos[:, [0, 2]], placed.root_pos[:, [0, 2]])
    dip = placed.root_pos[:, 1] - stepped.root_pos[:, 1]
    assert dip.max() == pytest.approx(0.03) and dip[:a - 10].max() == 0 and np.all(dip >= 0)
    pos, ref = stepped.world_positions(), placed.world_positions()
    ankle = CANONICAL.index("LeftFoot")
    assert np.allclose(pos[:a - 10], ref[:a - 10]) and np.allclose(pos[b + 20:], ref[b + 20:], atol=1e-6)
    feet = [CANONICAL.index(n) for n in ("LeftFoot", "RightFoot")]
    # the feet stay (within the IK's soft reach) while the hips dip
    assert np.abs(pos[a - 10:a, feet] - ref[a - 10:a, feet]).max() < 0.01
    assert pos[a:b, ankle, 1].max() > ref[a:b, ankle, 1].max() + 0.05  # the feet lift to step
    assert not stepped.local_rot[a:b].tolist() == placed.local_rot[a:b].tolist()
    # what a stepping reads off the two dances, kept by a caller stepping again, steps the same
    from engine.group.steps import feet_read

    again = step_during_travel(placed, own, windows, stride=0.15, read=feet_read(placed, own, windows))
    alone = step_during_travel(placed, own, windows, stride=0.15)
    assert np.array_equal(again.local_rot, alone.local_rot) and np.array_equal(again.root_pos, alone.root_pos)


def test_a_body_computed_again_over_some_frames_is_the_whole_motions_body():
    """keep_apart measures a dancer again after a travel is stepped anew: only the frames the
    change touched are computed, and the body is the one of the whole changed motion, bit for bit."""
    m = dance_take(3, seconds=4.0)
    old = bd.body(m)
    changed = m.slice(0, m.n_frames)
    changed.local_rot[30:50] = quat.normalize(changed.local_rot[30:50] + 0.1)
    changed.root_pos[30:50, 0] += 0.2
    got, whole = bd.body_with(old, changed, 30, 50), bd.body(changed)
    for name in ("a", "b", "centre", "reach"):
        assert np.array_equal(getattr(got, name), getattr(whole, name))
    assert not np.array_equal(got.a, old.a) and np.array_equal(old.a, bd.body(m).a)
