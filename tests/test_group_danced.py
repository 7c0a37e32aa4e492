"""What each dancer dances once the modes apply (issue 26, editor leftovers; no Qt):
``engine.project_group.danced_moves``, the rule the editor's timeline and candidate panel show
and the staging dances: followers on their leader's moves, mirrored twins, a canon's late bars,
a group move's members read on through their takes."""
from __future__ import annotations

from engine import project_group as pg

N_BARS = 8


def _moves(n):
    return [[100 * d + b for b in range(N_BARS)] for d in range(n)]


def _twin(s):
    return s + 10_000


def _chain(s, k):
    return s + 1_000 * k if k < 3 else None


def _danced(g, n=3, late_bar=None):
    return [[x[0] for x in row]
            for row in pg.danced_moves(pg.check_group(g, n, N_BARS), _moves(n), _twin, _chain, late_bar)]


def test_unison_and_mirror_dance_the_leaders_move_on_the_bar():
    g = pg.group_with_mode(pg.check_group({}, 3, N_BARS), 2, 4, [0, 1, 2], "mirror", leader=1, mirrored=[2])
    got = _danced(g)
    assert got[0][2:5] == [102, 103, 104]  # not mirrored: the leader's (dancer 1's) move
    assert got[2][2:5] == [_twin(s) for s in (102, 103, 104)]
    assert got[1] == _moves(3)[1] and got[0][:2] == [0, 1] and got[0][5:] == [5, 6, 7]
    full = pg.danced_moves(g, _moves(3), _twin, _chain)
    assert full[2][3] == (_twin(103), 1, 3, "mirror")  # the bar it comes from: the leader's
    assert full[1][3] == (103, 1, 3, "mirror") and full[0][6] == (6, 0, 6, "own")


def test_a_canon_dances_the_leaders_bar_that_fills_most_of_its_own():
    base = pg.check_group({}, 3, N_BARS)
    four = _danced(pg.group_with_mode(base, 2, 5, [0, 1, 2], "canon", canon_counts=4))
    assert four[1][2:6] == [1, 2, 3, 4] and four[2][2:6] == [0, 1, 2, 3]  # a bar late, two bars late
    assert four[1][6:] == [106, 107]  # its own again after the span
    two = _danced(pg.group_with_mode(base, 0, 5, [0, 1, 2], "canon", canon_counts=2))
    assert two[1][:3] == [0, 1, 2]  # half a bar late: the later half's bar
    assert two[2][:3] == [0, 0, 1]  # a bar late; before the song, the leader's first bar
    one = _danced(pg.group_with_mode(base, 0, 5, [0, 1, 2], "canon", canon_counts=1))
    assert one[2][:3] == [0, 1, 2] and one[1][:3] == [0, 1, 2]


def test_a_group_move_reads_its_members_on_and_a_canon_leader_is_followed_as_planned():
    g = pg.check_group({"modes": [{"first": 1, "last": 3, "dancers": [1, 2], "mode": "routine",
                                   "members": [7, 8]},
                                  {"first": 4, "last": 6, "dancers": [0, 1], "mode": "canon", "leader": 1,
                                   "canon_counts": 4}]}, 3, N_BARS)
    got = _danced(g)
    assert got[1][1:4] == [7, 1007, 2007] and got[2][1:4] == [8, 1008, 2008]
    assert got[0][4:7] == [2007, 104, 105]  # one bar late: bar 3 of its leader, a member's move


def test_a_span_of_dancers_the_moves_lack_says_nothing():
    g = pg.check_group({"modes": [{"first": 0, "last": 3, "dancers": [0, 2], "mode": "unison"}]}, 3, N_BARS)
    assert [[x[0] for x in row] for row in pg.danced_moves(g, _moves(2), _twin, _chain)] == _moves(2)


# The staging's side (engine.group.modes): each dancer's plan locked by the spans, rendered one
# marked bar after the other, the canons delayed on the motions; the move each dancer's staged bar
# shows most is the one the timeline says it dances.
FPS = 30.0
STEADY = [2.0] * N_BARS  # each bar's length, s: 120 BPM


class _Library:
    """Segments by id: a twin 10 000 on (and back), a take's next move 1 000 on, for two moves."""

    def segment(self, s):
        from types import SimpleNamespace

        own = s % 10_000
        return SimpleNamespace(mirror_of=s + 10_000 if s < 10_000 else s - 10_000,
                               next_id=s + 1_000 if own < 2_000 else None, source_path=f"take{s}.bvh")


def _marked(ids, starts):
    """A two-joint motion whose second joint turns by the bar's move id (in 1/10 000 rad) from
    the bar's first frame (``starts``, then the song's last) to the next's."""
    import numpy as np

    from engine.motion import quat
    from engine.motion.skeleton import Motion, Skeleton

    yaw = np.repeat(np.asarray(ids, dtype=np.float64) * 1e-4, np.diff(starts))
    rot = np.zeros((len(yaw), 2, 4))
    rot[:, 0, 3] = 1.0
    rot[:, 1] = quat.from_yaw(yaw)
    skel = Skeleton(names=("root", "chest"), parents=np.array([-1, 0]), offsets=np.zeros((2, 3)))
    return Motion(skeleton=skel, root_pos=np.zeros((len(yaw), 3)), local_rot=rot, fps=FPS)


def _most(ids: list) -> int:
    """The id on most of ``ids``; of two on as many, the later (a canon's half bars: the later half)."""
    return int(max(set(ids), key=lambda i: (ids.count(i), len(ids) - ids[::-1].index(i))))


def _staged(g, n=3, bar_s=STEADY):
    """Per dancer, per bar (``bar_s`` long, s): the move id the staged motion shows on most of
    the bar's frames (:func:`_most`), but those near its ends (a span's joins are blended)."""
    from types import SimpleNamespace

    import numpy as np

    from engine.dance import compose
    from engine.group import modes as md
    from engine.group.project import spans_from_json
    from engine.motion import quat

    spans, lib, own = spans_from_json(g, n, N_BARS), _Library(), _moves(n)
    plans = [None] * n
    for d in md.planning_order(n, spans):
        row = list(own[d])
        for b, seg in md.locked_by_spans(lib, d, spans, plans).items():
            row[b] = seg
        plans[d] = SimpleNamespace(assignments=np.array(row))
    song = SimpleNamespace(bar_beats=_grid(bar_s))
    starts = compose.frame_ceil(np.append(song.bar_beats[:, 0], song.bar_beats[-1, 4]), FPS).astype(int)
    dances = [SimpleNamespace(motion=_marked(p.assignments, starts)) for p in plans]
    seam = 2 * compose.join_frames(FPS)  # a bar's ends left out: the blended joins
    out = []
    for m in md.mode_motions(dances, spans, song, FPS):
        ids = np.rint(quat.yaw_about_y(m.local_rot[:, 1]) * 1e4).astype(int)
        out.append([_most(list(ids[starts[b] + seam:starts[b + 1] - seam])) for b in range(N_BARS)])
    return out


def test_the_staged_group_dances_what_the_timeline_shows_in_every_mode():
    base = pg.check_group({}, 3, N_BARS)
    cases = [pg.group_with_mode(base, 2, 5, [0, 1, 2], "unison", leader=1),
             pg.group_with_mode(base, 2, 5, [0, 1, 2], "mirror", leader=0, mirrored=[1])]
    for k in (1, 2, 4):
        cases.append(pg.group_with_mode(base, 2, 5, [0, 1, 2], "canon", canon_counts=k))
        cases.append(pg.group_with_mode(base, 0, 6, [0, 1, 2], "canon", leader=1, canon_counts=k))
        # a canon led by a dancer who, the bar before, dances another's move (unison led by 2)
        led = pg.group_with_mode(base, 0, 1, [0, 1, 2], "unison", leader=2)
        cases.append(pg.group_with_mode(led, 2, 6, [0, 1], "canon", canon_counts=k))
    trio = {"first": 1, "last": 3, "dancers": [0, 2], "mode": "routine", "leader": 0, "mirrored": [],
            "canon_counts": 1, "members": [500, 600]}
    cases.append(pg.group_with_group_move(base, trio))
    for g in cases:
        g = pg.check_group(g, 3, N_BARS)
        assert _staged(g) == _danced(g), g["modes"]


def _grid(bar_s):
    """The bar grid ``(N, 5)`` of bars ``bar_s`` long (s) from 0 s, 4 even counts each."""
    import numpy as np

    t0 = np.concatenate([[0.0], np.cumsum(bar_s)])
    return np.array([[t0[b] + bar_s[b] / 4 * i for i in range(5)] for b in range(len(bar_s))])


def test_a_canon_over_a_change_of_tempo_dances_what_the_timeline_shows_on_the_songs_beats():
    """The staged delay is the span's first counts long, in frames: after the tempo drops from 120
    to 80 BPM and slower, a dancer two bars late is less late in counts; the timeline reads the
    late bar so (``late_bar``: ``engine.group.modes.canon_late_bar``), on the counts it would not."""
    from engine.group.modes import canon_late_bar

    base = pg.check_group({}, 3, N_BARS)
    for k in (1, 2, 4):
        g = pg.check_group(pg.group_with_mode(base, 2, 7, [0, 1, 2], "canon", canon_counts=k), 3, N_BARS)
        steady = _grid(STEADY)
        assert _danced(g, late_bar=lambda f, c, b: canon_late_bar(steady, f, c, b, FPS)) == _danced(g)
        for slow in (2.6, 3.0, 4.0):
            bar_s = [2.0] * 4 + [slow] * 4
            grid = _grid(bar_s)
            late = _danced(g, late_bar=lambda f, c, b: canon_late_bar(grid, f, c, b, FPS))
            assert _staged(g, bar_s=bar_s) == late, (k, slow)
    assert late != _danced(g)  # by 4 counts at 60 BPM: the counts say the third dancer is later
