"""Steps through a group's travels (issue 26, record 023): feet that land stay, a held foot pivots
on its ball, and a foot low on the dance's own floor steps."""
import numpy as np

from engine.dance import evaluate as ev
from engine.group import stage as st
from engine.group.steps import step_during_travel, travel_windows
from engine.motion import quat
from engine.motion.skeleton import CANONICAL

from test_group import FPS, grid, standing

TOES = [CANONICAL.index("LeftToeBase"), CANONICAL.index("RightToeBase")]


def _travel(own, metres, counts):
    """``own`` placed on a travel of ``metres`` along x over ``counts``, and stepped: ``(placed,
    stepped, (first, stop) frames)``."""
    bb = grid(6)
    n = own.n_frames
    forms = [st.Formation(0, (st.Spot(-metres / 2, 0.0),)),
             st.Formation(3, (st.Spot(metres / 2, 0.0),), travel_counts=counts)]
    trs = st.travels(forms, bb)
    track = st.spot_tracks(forms, trs, n, FPS)[0]
    placed = st.place(own, track, st.arrival_frames(forms, trs, 0, n, FPS))
    windows = travel_windows(trs, 0, FPS, n)
    return placed, step_during_travel(placed, own, windows), windows[0]


def _frames():
    bb = grid(6)
    return int(round((bb[-1, 4] + 1) * FPS))


def _skating(m, window):
    a, b = window
    return ev.foot_skating_ratio(m.world_positions(), FPS, span=(a / FPS, b / FPS))


def test_a_foot_that_lands_stays_where_it_landed():
    """A step lands half a stride ahead of the carried foot; it used to be held, from the next
    frame, on the carried foot instead: 12 cm back in one frame, after every step (a 6 m run in
    8 counts skated in 0.12 of its contact frames)."""
    own = standing(_frames())
    own.root_pos[:, 1] -= 0.01  # the feet on the floor
    for metres, counts in ((3.0, 4), (6.0, 8)):
        placed, stepped, window = _travel(own, metres, counts)
        assert _skating(placed, window) > 0.5
        assert _skating(stepped, window) < 0.02
        a, b = window
        toe = stepped.world_positions()[a:b][:, TOES]
        jump = np.linalg.norm(np.diff(toe[..., [0, 2]], axis=0), axis=-1)
        low = (toe[1:, :, 1] < ev.CONTACT_HEIGHT) & (toe[:-1, :, 1] < ev.CONTACT_HEIGHT)  # on the floor
        assert jump[low].max() < ev.SKATE_SPEED / FPS  # it was 0.125 m in one frame


def test_a_held_foot_pivots_on_its_ball():
    """A dance swaying ±30° on its spot while it travels: the held ankle stayed put and the toe
    swung round it, skating; the toe is held now and the heel turns about it."""
    own = standing(_frames())
    own.root_pos[:, 1] -= 0.01
    yaw = np.radians(30.0) * np.sin(2 * np.pi * np.arange(own.n_frames) / FPS)
    own.local_rot[:, 0] = quat.mul(quat.from_yaw(yaw), own.local_rot[:, 0])
    placed, stepped, window = _travel(own, 3.0, 8)
    assert _skating(placed, window) > 0.5
    assert _skating(stepped, window) < 0.02


def test_a_foot_low_on_the_dances_own_floor_steps():
    """A take standing 6 cm above the rest height (its toes at 8 cm, its heels at 13): its feet
    were read as in the air and slid with the body; the floor is the dance's own now."""
    own = standing(_frames())
    own.root_pos[:, 1] += 0.06
    placed, stepped, window = _travel(own, 3.0, 8)
    assert _skating(placed, window) > 0.5
    assert _skating(stepped, window) < 0.02


def _low_body_behind():
    """A dancer travelling 3 m along +x past a low body (its head at knee height) standing just
    behind its start: ``(own, placed, windows, stepped)`` of the two."""
    bb = grid(6)
    n = _frames()
    own = [standing(n), standing(n)]
    own[0].root_pos[:, 1] -= 0.01
    own[1].root_pos[:, 1] -= 0.8
    forms = [st.Formation(0, (st.Spot(-1.5, 0.0), st.Spot(-1.8, 0.0))),
             st.Formation(3, (st.Spot(1.5, 0.0), st.Spot(-1.8, 0.0)), travel_counts=8)]
    trs = st.travels(forms, bb)
    tracks = st.spot_tracks(forms, trs, n, FPS)
    placed = [st.place(own[d], tracks[d], st.arrival_frames(forms, trs, d, n, FPS)) for d in range(2)]
    windows = [travel_windows(trs, d, FPS, n) for d in range(2)]
    return own, placed, windows, [step_during_travel(placed[d], own[d], windows[d]) for d in range(2)]


def test_steps_that_meet_another_body_give_the_slide_back_only_around_where_they_meet():
    """A low body (1 m across, its head at knee height) just behind a dancer's start: the held
    rear foot meets it for a few frames after the body leaves, the sliding one would not. The
    whole travel's steps were given back for those frames (skating 0.64); now only a step's time
    around them is, blended in and out, and the rest of the travel still steps."""
    from engine.group import bodies as bd
    from engine.group.steps import keep_apart

    own, placed, windows, stepped = _low_body_behind()
    unstepped = set(bd.overlap_frames(bd.body(placed[0]), bd.body(placed[1])).tolist())
    assert set(bd.overlap_frames(bd.body(stepped[0]), bd.body(stepped[1])).tolist()) - unstepped
    out = keep_apart(stepped, placed, windows, own=own)
    assert set(bd.overlap_frames(bd.body(out[0]), bd.body(out[1])).tolist()) <= unstepped
    (a, b), = windows[0]
    assert _skating(placed[0], (a, b)) > 0.5 and _skating(out[0], (a, b)) < 0.2
    half = (a + b) // 2  # the travel's second half steps (with shorter strides, tried first)
    assert not np.allclose(out[0].local_rot[half:b], placed[0].local_rot[half:b])
    assert _skating(out[0], (half, b)) < 0.05


def test_only_the_leg_that_meets_another_body_is_given_back_and_swings_clear():
    """As above, the held rear foot meets the low body behind the start: around those frames
    both feet were given back to the slide (record 029: fast travels skated in 0.5-0.7 of their
    contact frames where one shin met a passer's). Now only the leg that meets is given back
    there; the other keeps stepping. And the leg given back went along the floor at the body's
    speed, skating (record 043: most of what skated in travel once the touchdowns stopped); it
    now leaves the floor a step before, goes where the slide has it in the air, and sets down."""
    from engine.group import bodies as bd
    from engine.group.steps import keep_apart

    own, placed, windows, stepped = _low_body_behind()
    out = keep_apart(stepped, placed, windows, own=own)
    unstepped = set(bd.overlap_frames(bd.body(placed[0]), bd.body(placed[1])).tolist())
    assert set(bd.overlap_frames(bd.body(out[0]), bd.body(out[1])).tolist()) <= unstepped
    (a, b), = windows[0]
    toe = out[0].world_positions()[:, TOES]
    front = int(np.argmax(toe[a, :, 0]))  # the foot ahead along +x: its leg never meets the low body
    speed = np.linalg.norm(np.gradient(toe[..., [0, 2]], axis=0), axis=-1) * FPS
    low = toe[..., 1] < ev.CONTACT_HEIGHT + 0.02
    back = np.nonzero(np.linalg.norm(out[0].local_rot[a:b] - stepped[0].local_rot[a:b], axis=-1).max(axis=-1)
                      > 1e-6)[0] + a
    assert len(back) > 3  # given back somewhere (at first by the other step plans, then to the slide)
    rear = speed[a:b, 1 - front] > ev.SKATE_SPEED
    assert rear.sum() > 3  # the rear foot moves with the body somewhere: given back to the slide
    assert not (low[a:b, 1 - front] & rear).any()  # in the air: it slid on the floor
    assert (low[back, front] & (speed[back, front] > ev.SKATE_SPEED)).mean() < 0.1  # the front one steps on


def test_a_held_foot_steps_before_the_leg_cannot_reach_it():
    """A held foot stepped only once the carried foot was a stride from it, however far that
    left it from the hip: at 3.5 m/s its toe on the floor was dragged at up to 0.32 m/s (the leg
    straight, the IK short of the target), at 5.6 m/s it skated in 0.037 of the contact frames.
    It now steps before the leg would straighten past REACH_SHARE, and lands within reach."""
    own = standing(_frames())
    own.root_pos[:, 1] -= 0.01
    for metres, counts, worst in ((7.5, 8, 0.0), (6.0, 4, 0.0)):  # peaks of 3.5 and 5.6 m/s
        placed, stepped, (a, b) = _travel(own, metres, counts)
        assert _skating(stepped, (a, b)) <= worst
        toe = stepped.world_positions()[a:b][:, TOES]
        speed = np.linalg.norm(np.gradient(toe[..., [0, 2]], axis=0), axis=-1) * FPS
        assert speed[toe[..., 1] < ev.CONTACT_HEIGHT].max() < 0.1


def test_a_foot_the_dance_lifts_lands_where_the_dance_sets_it_down():
    """A dance lifting its left knee for 12 frames in every 30 (the toe 16 cm up) while it
    travels: the held foot stepped onto the carried one in a step's time, then flew along with
    the body and came down at its speed, skating as it touched (0.029 of the contact frames
    over 3 m in 8 counts, 0.016 over 6 m). The step now lasts until the dance sets it down."""
    own = standing(_frames())
    own.root_pos[:, 1] -= 0.01
    lift = (np.arange(own.n_frames) % 30) < 12
    for joint, deg in (("LeftUpLeg", -50.0), ("LeftLeg", 80.0)):  # the thigh forward, the shin back
        a = np.radians(deg) / 2
        j = CANONICAL.index(joint)
        own.local_rot[lift, j] = quat.mul(own.local_rot[lift, j], np.array([np.sin(a), 0.0, 0.0, np.cos(a)]))
    for metres in (3.0, 6.0):
        placed, stepped, window = _travel(own, metres, 8)
        assert _skating(placed, window) > 0.5
        assert _skating(stepped, window) < 0.005


def test_where_only_the_dipped_hips_meet_a_body_the_hips_are_given_back_not_the_feet():
    """A dancer walks 3 m past a low body, its left arm held out 45° with the hand passing 1 cm
    above the body's head. The steps' hips, 3 cm lower, put the hand into the head; nothing of the
    legs meets, so the whole body was given back to the slide a step's time either side (skating
    0.275 over the travel). What the steps change is the legs and the hips' height: now the hips
    stay up where they meet (the frames alone first), and the feet keep stepping."""
    from engine.group import bodies as bd
    from engine.group.steps import keep_apart

    n = _frames()
    own = [standing(n), standing(n)]
    own[0].root_pos[:, 1] -= 0.01
    a = -np.pi / 4  # the left arm out from the side by 45°: the hand at x 0.555 m, 0.995 m up
    own[0].local_rot[:, CANONICAL.index("LeftArm")] = [0.0, 0.0, np.sin(a / 2), np.cos(a / 2)]
    own[1].root_pos[:, 1] -= 0.76  # its head top 0.85 m up, under that hand, clear of the legs
    forms = [st.Formation(0, (st.Spot(0.0, -1.5), st.Spot(0.555, 0.0))),
             st.Formation(3, (st.Spot(0.0, 1.5), st.Spot(0.555, 0.0)), travel_counts=8)]
    trs = st.travels(forms, grid(6))
    tracks = st.spot_tracks(forms, trs, n, FPS)
    placed = [st.place(own[d], tracks[d], st.arrival_frames(forms, trs, d, n, FPS)) for d in range(2)]
    windows = [travel_windows(trs, d, FPS, n) for d in range(2)]
    stepped = [step_during_travel(placed[d], own[d], windows[d]) for d in range(2)]
    bodies = [bd.body(m) for m in stepped]
    meet = sorted(set(bd.overlap_frames(*bodies).tolist()))
    assert meet and not len(bd.overlap_frames(bd.body(placed[0]), bd.body(placed[1])))
    assert [bd.CAPSULES[c][0] for c in bd.meeting_capsules(*bodies, meet)] == ["left_forearm"]
    out = keep_apart(stepped, placed, windows, own=own)
    assert not len(bd.overlap_frames(bd.body(out[0]), bd.body(out[1])))
    (a, b), = windows[0]
    assert _skating(placed[0], (a, b)) > 0.5
    assert _skating(out[0], (a, b)) < 0.06


def test_the_source_takes_skating_is_read_at_the_dances_frame_rate():
    """The travel figure is held to half the source takes' skating. A take captured at 120 fps
    with 5 mm of marker jitter 'skated' in a fifth of its standing frames at its own rate (the
    speeds by central differences grow with the rate) and in none at the 30 fps its moves are
    danced at (cgspeed's 05_20-daz: 0.266 at 120 fps, 0.095 at 30): the reference is the take at
    the group's rate now. The measure reads every motion at 60 fps (record 046), so the take at
    its own rate is the jitter of every other frame: 0.075, 0.47 read on its 120 frames a second."""
    from types import SimpleNamespace

    from engine.group.evaluate import source_skating

    take = standing(480, fps=120.0)
    take.root_pos[:, 1] -= 0.01
    take.root_pos[:, [0, 2]] += np.random.default_rng(0).normal(0.0, 0.005, (480, 2))
    at_120 = ev.foot_skating_ratio(take.world_positions(), 120.0)
    library = SimpleNamespace(segment=lambda s: SimpleNamespace(take_id=1), take_motion=lambda t: take)
    group = SimpleNamespace(dancers=[SimpleNamespace(dance=SimpleNamespace(assignments=np.array([7, 8])))], fps=30.0)
    assert at_120 > 0.05
    assert source_skating(library, group) < 0.02
    group.fps = 120.0
    assert source_skating(library, group) == at_120


def _bodies_equal(a, b) -> bool:
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in ("a", "b", "radius", "centre", "reach",
                                                                      "reach_xz"))


def test_keep_apart_measures_only_what_the_steps_changed_and_answers_as_measured_whole():
    """Record 040's exact cuts: the stepped bodies are the unstepped ones computed again only where
    the steps changed the dance, the placed ones from the joints the steps read, and each pair's
    overlaps measured again only there (at the start and after each mend): the bodies and overlaps
    it ends with are those of its motions measured whole, and the motions those without the cuts."""
    from engine.group import bodies as bd
    from engine.group.steps import _Apart, feet_whole, keep_apart

    own, placed, windows, stepped = _low_body_behind()
    wholes = {d: feet_whole(placed[d], own[d]) for d in range(2) if windows[d]}
    apart = _Apart(list(stepped), placed, windows, (), own, None, wholes)
    out = apart.run()
    assert any(m.fixes for m in apart.mends.values())  # it mended: put() measured again
    for d in range(2):
        assert _bodies_equal(apart.bodies[d], bd.body(out[d]))
    assert apart.now[(0, 1)] == set(bd.overlap_frames(bd.body(out[0]), bd.body(out[1])).tolist())
    plain = keep_apart(stepped, placed, windows, own=own)
    for m, p in zip(out, plain):
        assert np.array_equal(m.local_rot, p.local_rot) and np.array_equal(m.root_pos, p.root_pos)


def test_a_body_and_its_overlaps_measured_where_the_pose_changed_are_the_whole_ones():
    """``body_where`` (computed again in the changed frames only) is ``body`` of the changed motion,
    bit for bit, and ``overlaps_again`` the overlap frames measured whole; a rotation made NaN
    counts as changed; ``body_of_pose`` is ``body``."""
    from engine.group import bodies as bd
    from engine.motion.skeleton import forward_kinematics

    own, placed, _, stepped = _low_body_behind()
    m = stepped[0]
    changed = bd.changed_frames(placed[0], m)
    assert 0 < changed.sum() < m.n_frames
    old = bd.body(placed[0])
    assert _bodies_equal(bd.body_where(old, m, changed), bd.body(m))
    assert _bodies_equal(bd.body_of_pose(*forward_kinematics(m.skeleton, m.root_pos, m.local_rot)), bd.body(m))
    other = bd.body(placed[1])
    before = bd.overlap_frames(old, other)
    again = bd.overlaps_again(bd.body(m), other, before, np.nonzero(changed)[0])
    assert np.array_equal(again, bd.overlap_frames(bd.body(m), other))
    assert np.array_equal(bd.overlaps_again(old, other, before, np.zeros(0, dtype=np.int64)), before)
    nan = m.local_rot.copy()
    nan[3, 2, 0] = np.nan
    assert bd.changed_frames(m, type(m)(skeleton=m.skeleton, root_pos=m.root_pos, local_rot=nan, fps=m.fps))[3]


def test_feet_read_from_the_whole_read_once_is_the_read_of_each_travel():
    """``feet_read`` given ``feet_whole`` (read once for a dancer's travels) is the read done alone, and
    leaves the whole's planted feet as they were."""
    from engine.group.steps import feet_read, feet_whole

    own, placed, windows, _ = _low_body_behind()
    whole = feet_whole(placed[0], own[0])
    kept = whole[2].copy()
    for w in (windows[0], windows[0][:1], [(windows[0][0][0], windows[0][0][0] + 5)]):
        ref, planted = feet_read(placed[0], own[0], w, whole=whole)
        ref0, planted0 = feet_read(placed[0], own[0], w)
        assert np.array_equal(ref, ref0) and np.array_equal(planted, planted0)
    assert np.array_equal(whole[2], kept)


def _lifting(lift):
    """A standing dance with its left knee raised (the toe 16 cm up) in the frames ``lift``."""
    own = standing(_frames())
    own.root_pos[:, 1] -= 0.01
    for joint, deg in (("LeftUpLeg", -50.0), ("LeftLeg", 80.0)):  # the thigh forward, the shin back
        a = np.radians(deg) / 2
        j = CANONICAL.index(joint)
        own.local_rot[lift, j] = quat.mul(own.local_rot[lift, j], np.array([np.sin(a), 0.0, 0.0, np.cos(a)]))
    return own


def test_a_foot_up_as_the_travel_begins_or_lifted_under_the_body_lands_still():
    """A foot the steps did not hold when the dance lifted it (up as the travel began, or lifted
    while the body was over it) was left to the dance: carried in the air at the body's speed, it
    touched down at 1.2-1.8 m/s (the frame it lands in skates, the toe 5 cm over the floor).
    It now steps from where it left the floor to where the dance sets it down, like a held one."""
    n = _frames()
    once = np.zeros(n, dtype=bool)
    once[70:120] = True  # up from before the travel (frames 75-195) to its middle
    often = (np.arange(n) % 15) < 6  # up 6 frames in 15: lifted, now and then, under the body
    for lift in (once, often):
        for metres in (3.0, 6.0):
            placed, stepped, (a, b) = _travel(_lifting(lift), metres, 8)
            assert _skating(placed, (a, b)) > 0.5
            toe = stepped.world_positions()[a:b, TOES[0]]
            speed = np.linalg.norm(np.gradient(toe[:, [0, 2]], axis=0), axis=-1) * FPS
            assert speed[toe[:, 1] < ev.CONTACT_HEIGHT].max() < 0.1
            assert _skating(stepped, (a, b)) == 0.0
