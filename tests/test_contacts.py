"""Feet on the floor (engine.motion.contacts): contact detection, two-bone IK, locking, the floor."""
from __future__ import annotations

import numpy as np
import pytest

from engine.dance import compose
from engine.motion import contacts
from engine.dance import evaluate
from engine.motion import quat
from engine.motion.skeleton import CANONICAL, CANONICAL_HIP_HEIGHT, J, Motion, forward_kinematics, rest_motion

STEP_S = 0.5  # one step per foot every 2 * STEP_S


def _pose_feet(root_pos, root_rot, ankle_targets, fps):
    """A canonical motion whose ankles reach ``ankle_targets {"Left"/"Right": (F, 3)}`` (feet flat)."""
    F = len(root_pos)
    m = rest_motion(F, fps)
    m.root_pos[:] = root_pos
    m.local_rot[:, 0] = root_rot
    for name in ("LeftLeg", "RightLeg"):  # a little knee bend, so the IK has a bend plane
        m.local_rot[:, J[name]] = quat.normalize(np.array([0.15, 0.0, 0.0, 1.0]))
    pos, wrot = forward_kinematics(CANONICAL, m.root_pos, m.local_rot)
    for side, target in ankle_targets.items():
        flat = quat.from_yaw(quat.yaw_about_y(root_rot))  # foot flat, facing where the body faces
        contacts.two_bone_ik(m.local_rot, wrot, pos, side, target, flat)
        pos, wrot = forward_kinematics(CANONICAL, m.root_pos, m.local_rot)
    return m


def walk(seconds=6.0, fps=60.0, speed=0.6):
    """A straight walk along +Z: each foot planted for 0.6 of its cycle, swinging (lifted
    up to 8 cm, moving at twice the body speed) for the rest. Returns (motion, planted (F, 2))."""
    F = int(round(seconds * fps))
    t = np.arange(F) / fps
    cycle = 2 * STEP_S
    root = np.stack([np.zeros(F), np.full(F, CANONICAL_HIP_HEIGHT - 0.03), speed * t], axis=1)
    targets, planted = {}, np.zeros((F, 2), dtype=bool)
    for k, (side, x, phase) in enumerate((("Left", 0.09, 0.0), ("Right", -0.09, 0.5))):
        u = ((t / cycle) + phase) % 1.0  # 0..0.6 planted, 0.6..1 swing
        k_cycle = np.floor((t / cycle) + phase)
        stance = u < 0.6
        # Planted at the place the body passes at mid-stance; swing moves to the next one.
        z_plant = speed * cycle * (k_cycle + 0.3 - phase)
        swing = np.clip((u - 0.6) / 0.4, 0, 1)
        z = np.where(stance, z_plant, z_plant + speed * cycle * (0.5 - 0.5 * np.cos(np.pi * swing)))
        y = contacts.ANKLE_REST_Y + np.where(stance, 0.0, 0.08 * np.sin(np.pi * swing))
        targets[side] = np.stack([np.full(F, x), y, z], axis=1)
        planted[:, k] = stance
    m = _pose_feet(root, quat.identity(F), targets, fps)
    return m, planted


def test_two_bone_ik_reaches_reachable_targets():
    m, _ = walk(2.0)
    pos, wrot = forward_kinematics(CANONICAL, m.root_pos, m.local_rot)
    rng = np.random.default_rng(0)
    target = pos[:, J["LeftFoot"]] + rng.normal(0, 0.05, (m.n_frames, 3))
    target[:, 1] = np.maximum(target[:, 1], 0.1)
    rot = m.local_rot.copy()
    keep = wrot[:, J["LeftFoot"]]
    contacts.two_bone_ik(rot, wrot, pos, "Left", target, keep)
    p2, w2 = forward_kinematics(CANONICAL, m.root_pos, rot)
    err = np.linalg.norm(p2[:, J["LeftFoot"]] - target, axis=-1)
    leg = 0.42 + 0.41
    reach = np.linalg.norm(target - pos[:, J["LeftUpLeg"]], axis=-1)
    inside = reach < contacts.SOFT_REACH * leg
    assert inside.sum() > 0.5 * len(reach)
    assert np.max(err[inside]) < 1e-6  # exact within reach
    assert np.max(err[~inside] - np.maximum(reach[~inside] - leg, 0)) < 0.03  # eased near full extension
    assert np.min(np.abs(np.sum(w2[:, J["LeftFoot"]] * keep, axis=-1))) > 1 - 1e-9  # foot keeps its rotation
    np.testing.assert_allclose(p2[:, J["RightFoot"]], pos[:, J["RightFoot"]], atol=1e-12)  # other leg untouched


@pytest.mark.parametrize("fps", [30.0, 60.0, 120.0])
def test_contacts_of_a_generated_walk_match_its_steps(fps):
    m, planted = walk(fps=fps)
    found = contacts.foot_contacts(m)
    for k in range(2):
        inter = np.sum(found[:, k] & planted[:, k])
        union = np.sum(found[:, k] | planted[:, k])
        assert inter / union > 0.8, (k, inter / union)
        # Every planted step is found, once.
        assert len(contacts.intervals(found[:, k])) == len(contacts.intervals(planted[:, k]))


def _left_foot_held(fps, ankle_up, forward, pitch_deg, seconds=2.0):
    """Standing on the right foot, the left foot held still: its ankle ``ankle_up`` m above the
    ankle's rest height and ``forward`` m ahead of where it stands, pitched ``pitch_deg``
    (negative: toe up) with the foot facing +Z."""
    F = int(round(seconds * fps))
    m = rest_motion(F, fps)
    m.root_pos[:, 1] = CANONICAL_HIP_HEIGHT - 0.05
    for name in ("LeftLeg", "RightLeg"):  # a little knee bend, so the IK has a bend plane
        m.local_rot[:, J[name]] = quat.normalize(np.array([0.15, 0.0, 0.0, 1.0]))
    pos, wrot = forward_kinematics(CANONICAL, m.root_pos, m.local_rot)
    foot = contacts._axis_angle(np.array([1.0, 0.0, 0.0]), np.full(F, np.radians(pitch_deg)))
    left = pos[:, J["LeftFoot"]] * [1, 0, 1] + [0.0, contacts.ANKLE_REST_Y + ankle_up, forward]
    contacts.two_bone_ik(m.local_rot, wrot, pos, "Left", left, foot)
    pos, wrot = forward_kinematics(CANONICAL, m.root_pos, m.local_rot)
    right = pos[:, J["RightFoot"]] * [1, 0, 1] + [0.0, contacts.ANKLE_REST_Y, 0.0]
    contacts.two_bone_ik(m.local_rot, wrot, pos, "Right", right, quat.identity(F))
    return m


@pytest.mark.parametrize("fps", [30.0, 60.0, 120.0])
def test_a_foot_on_its_heel_is_planted_and_a_foot_held_still_in_the_air_is_not(fps):
    # The heel's own test, apart from the toe's: a heel on the floor with the toe raised 9.5 cm
    # (above CONTACT_ON_HEIGHT: the toe alone would say "lifted") is planted on every frame;
    # a foot held still 23 cm up (slow, but high) is planted on none. With the heel's height
    # test inverted the two answers swap (0 % and 100 % of frames), where the walks above,
    # whose toes touch down with their heels, still pass.
    heel = _left_foot_held(fps, 0.0, 0.0, -40.0)
    p = heel.world_positions()
    assert abs(p[0, J["LeftFoot"], 1] - contacts.ANKLE_REST_Y) < 1e-6  # the heel on the floor
    assert p[0, J["LeftToeBase"], 1] - contacts.TOE_REST_Y > contacts.CONTACT_OFF_HEIGHT  # the toe well up
    found = contacts.foot_contacts(heel)
    assert found[:, 0].all(), f"a foot on its heel planted on {found[:, 0].mean():.0%} of frames"
    assert found[:, 1].all()
    air = _left_foot_held(fps, 0.23, 0.3, 0.0)
    p = air.world_positions()
    assert np.ptp(p[:, J["LeftFoot"]], axis=0).max() < 1e-9  # still: only its height says "lifted"
    found = contacts.foot_contacts(air)
    assert not found[:, 0].any(), f"a foot held in the air planted on {found[:, 0].mean():.0%} of frames"
    assert found[:, 1].all()


def _sliding(m, planted, amount=0.04, fps=60.0):
    """The same walk with planted feet sliding back and forth (``amount`` m, 4 Hz): capture skating."""
    pos, _ = forward_kinematics(CANONICAL, m.root_pos, m.local_rot)
    t = np.arange(m.n_frames) / fps
    targets = {}
    for k, side in enumerate(contacts.SIDES):
        tg = pos[:, J[f"{side}Foot"]].copy()
        tg[:, 0] += np.where(planted[:, k], amount * np.sin(2 * np.pi * 4.0 * t + k), 0.0)
        targets[side] = tg
    return _pose_feet(m.root_pos, m.local_rot[:, 0], targets, fps)


def test_locking_holds_planted_feet_after_a_warp_and_a_join():
    fps = 60.0
    m, planted = walk(seconds=8.0, fps=fps)
    src = _sliding(m, planted)
    src_contacts = contacts.foot_contacts(src)
    # Two bars: the first half of the take slowed down, then a join into a later part, sped up.
    bar_beats = np.array([[0.5, 1.2, 1.9, 2.6, 3.3], [3.3, 3.8, 4.3, 4.8, 5.3]])
    parts = [(np.array([0.0, 0.5, 1.0, 1.5, 2.0]), 0), (np.array([0.0, 0.6, 1.2, 1.8, 2.4]), int(3.0 * fps))]
    pieces, flags = [], []
    for (beats, first), bb in zip(parts, bar_beats):
        piece_src = src.slice(first, first + int(2.6 * fps))
        pieces.append(compose.fit_segment(piece_src, beats, bb, fps))
        idx = np.round(compose.warp_source_frames(beats, bb, fps, fps)).astype(int) + first
        flags.append(src_contacts[np.clip(idx, 0, src.n_frames - 1)])
    motion, starts = compose.assemble(pieces, bar_beats, 6.0, fps)
    locked = compose._plant_feet(motion, flags, bar_beats, fps)
    lo, hi = int(starts[0]), int(np.ceil(bar_beats[-1, -1] * fps - 1e-6))
    span = (bar_beats[0, 0], bar_beats[-1, -1])
    before = evaluate.foot_skating_ratio(motion.world_positions(), fps, span=span)
    after = evaluate.foot_skating_ratio(locked.world_positions(), fps, span=span)
    source = evaluate.foot_skating_ratio(src.world_positions(), fps)
    print(f"skating: source {source:.3f}, warped+joined {before:.3f}, locked {after:.3f}")
    assert source > 0.1 and before > 0.1  # the case is a real one
    assert after <= 0.5 * source
    # Inside each contact (ramps aside) the planted foot does not move at all.
    pos = locked.world_positions()
    all_flags = np.zeros((motion.n_frames, 2), dtype=bool)
    for b, c in enumerate(flags):
        all_flags[starts[b]:starts[b] + len(c)] = c
    for k, side in enumerate(contacts.SIDES):
        w, _, ivs = contacts.lock_weights(all_flags[:, k], fps, lo, hi)
        for a, b in ivs:
            held = (w[a:b] == 1.0) & (pos[a:b, J[f"{side}Foot"], 1] < contacts.ANKLE_REST_Y + contacts.HEEL_UP_FROM)
            xz = pos[a:b, J[f"{side}Foot"]][:, [0, 2]][held]
            if len(xz) > 1:
                assert np.max(np.linalg.norm(xz - xz[0], axis=-1)) < 1e-3
    assert evaluate.floor_penetration_frames(pos, fps, span=span) == 0


def test_a_contact_spanning_a_join_stays_where_it_was():
    fps = 30.0
    m = rest_motion(120, fps)  # standing, both feet planted
    m.root_pos[:, 1] = CANONICAL_HIP_HEIGHT - 0.03
    pos, _ = forward_kinematics(CANONICAL, m.root_pos, m.local_rot)
    feet = {s: pos[:, J[f"{s}Foot"]] * [1, 0, 1] + [0, contacts.ANKLE_REST_Y, 0] for s in contacts.SIDES}
    a = _pose_feet(m.root_pos, m.local_rot[:, 0], feet, fps)
    b_feet = {s: f + [0.06, 0, 0.05] for s, f in feet.items()}  # the next piece stands 8 cm away
    b = _pose_feet(m.root_pos, m.local_rot[:, 0], b_feet, fps)
    bar_beats = np.array([[0.0, 0.5, 1.0, 1.5, 2.0], [2.0, 2.5, 3.0, 3.5, 4.0]])
    pieces = [compose.fit_segment(x, np.linspace(0, 2.0, 5), bb, fps) for x, bb in zip((a, b), bar_beats)]
    motion, starts = compose.assemble(pieces, bar_beats, 4.0, fps, align=False)
    flags = [np.ones((p.n_frames, 2), dtype=bool) for p in pieces]
    locked = compose._plant_feet(motion, flags, bar_beats, fps)
    p = locked.world_positions()[:, J["LeftFoot"]]
    j = int(starts[1])
    assert np.max(np.linalg.norm(p[:, [0, 2]] - p[0, [0, 2]], axis=-1)) < 1e-3  # never moved across the join
    unlocked = motion.world_positions()[:, J["LeftFoot"]]
    assert np.linalg.norm(unlocked[j + 5, [0, 2]] - unlocked[0, [0, 2]]) > 0.05  # without locking it would


def _standing_then_jumping(fps, jump):
    """Two bars standing on both feet, the second piece's feet ``jump`` (x, z) m away from the
    first's (another take, another place): ``(assembled motion, bar starts, bar beats, flags,
    first stance (2,), second stance (2,))`` of the left ankle."""
    m = rest_motion(120, fps)
    m.root_pos[:, 1] = CANONICAL_HIP_HEIGHT - 0.03
    pos, _ = forward_kinematics(CANONICAL, m.root_pos, m.local_rot)
    feet = {s: pos[:, J[f"{s}Foot"]] * [1, 0, 1] + [0, contacts.ANKLE_REST_Y, 0] for s in contacts.SIDES}
    a = _pose_feet(m.root_pos, m.local_rot[:, 0], feet, fps)
    shift = np.array([jump[0], 0.0, jump[1]])
    b = _pose_feet(m.root_pos + shift, m.local_rot[:, 0], {s: f + shift for s, f in feet.items()}, fps)
    bar_beats = np.array([[0.0, 0.5, 1.0, 1.5, 2.0], [2.0, 2.5, 3.0, 3.5, 4.0]])
    pieces = [compose.fit_segment(x, np.linspace(0, 2.0, 5), bb, fps) for x, bb in zip((a, b), bar_beats)]
    motion, starts = compose.assemble(pieces, bar_beats, 4.0, fps, align=False)
    flags = [np.ones((p.n_frames, 2), dtype=bool) for p in pieces]
    stance = feet["Left"][0, [0, 2]]
    return motion, starts, bar_beats, flags, stance, stance + shift[[0, 2]]


def test_a_contact_across_a_jump_between_takes_is_split_and_reaches_the_new_stance():
    """The next take's foot stands 25 cm away (more than SPAN_MAX): the contact is two, the first
    held where it was planted, the second where the next piece stands. The same boundary between
    natural successors (one take played on) is no join: the contact there is one."""
    fps = 30.0
    motion, starts, bar_beats, flags, first, second = _standing_then_jumping(fps, (0.15, 0.20))
    assert np.linalg.norm(second - first) > contacts.SPAN_MAX + 0.1
    j = int(starts[1])
    split = compose._plant_feet(motion, flags, bar_beats, fps, natural=[False])
    p = split.world_positions()[:, J["LeftFoot"], :][:, [0, 2]]
    assert np.max(np.linalg.norm(p[:j - 10] - first, axis=-1)) < 1e-3  # held before the join
    settled = p[j + 3 * compose.join_frames(fps):]
    assert len(settled) > 20
    # The second contact is planted where the smoothed join has brought the foot BLEND_S after
    # the join: 2.0 cm short of the new stance here (the join's decay is not over), against 25 cm
    # for a contact held across.
    assert np.max(np.linalg.norm(settled - second, axis=-1)) < 0.03, \
        f"the ankle stays {np.linalg.norm(settled[-1] - second):.3f} m from the new stance"
    one = compose._plant_feet(motion, flags, bar_beats, fps, natural=[True])
    q = one.world_positions()[:, J["LeftFoot"], :][:, [0, 2]]
    # A natural successor: one contact, held throughout (within the leg's soft reach, 4 mm here:
    # the body has moved 25 cm from the planted foot).
    assert np.max(np.linalg.norm(q - first, axis=-1)) < 0.01


def test_no_foot_below_the_floor():
    fps = 30.0
    m, _ = walk(seconds=3.0, fps=fps)
    sunk = Motion(m.skeleton, m.root_pos - [0.0, 0.05, 0.0], m.local_rot, fps)  # 5 cm through the floor
    assert evaluate.floor_penetration_frames(sunk.world_positions(), fps) > 0.5 * sunk.n_frames
    fixed = contacts.lock_feet(sunk, contacts.foot_contacts(sunk))
    pos = fixed.world_positions()
    assert evaluate.floor_penetration_frames(pos, fps) == 0
    np.testing.assert_allclose(fixed.root_pos, sunk.root_pos)  # the body is where it was: the legs bent


def test_take_contacts_are_cached_in_the_library(tmp_path):
    from engine.library.store import Library

    m, planted = walk(seconds=6.0, fps=60.0)
    with Library.open(tmp_path / "lib.sqlite") as lib:
        info = lib.add_take(m, "walk.bvh", bpm=120.0, first_beat=0.0)
        c = contacts.take_contacts(lib, info.id)
        assert lib.load_array("foot_contacts", f"{info.sha256}-{info.n_frames}-{contacts._settings_key()}") is not None
        np.testing.assert_array_equal(contacts.take_contacts(lib, info.id, mirrored=True), c[:, ::-1])
    assert np.mean(c == planted) > 0.85



def _toe_pivot(fps, heading=0.3):
    """On the left toe, heel up: the toe stays where it stands while the foot rolls over it
    from 35° to 110° toe-down, through pointing straight down at ~1.07 s, inside the ramp
    out of the lock of a contact ending at 1.05 s. The heel is up throughout (the toe is
    the planted point) and the toe does not move: the lock has nothing to hold, so the
    locked motion should be the motion. Returns (motion, contacts (F, 2), contact end frame)."""
    F = int(round(2.0 * fps))
    t = np.arange(F) / fps
    yaw = quat.from_yaw(np.full(F, heading))
    m = rest_motion(F, fps)
    m.root_pos[:, 1] = CANONICAL_HIP_HEIGHT - 0.03
    m.local_rot[:, 0] = yaw
    for name in ("LeftLeg", "RightLeg"):  # a little knee bend, so the IK has a bend plane
        m.local_rot[:, J[name]] = quat.normalize(np.array([0.15, 0.0, 0.0, 1.0]))
    pos, wrot = forward_kinematics(CANONICAL, m.root_pos, m.local_rot)
    pitch = np.radians(35.0 + 75.0 * contacts.smootherstep((t - 0.8) / 0.4))
    foot = quat.mul(yaw, contacts._axis_angle(np.array([1.0, 0.0, 0.0]), pitch))
    toe = pos[0, J["LeftFoot"]] * [1, 0, 1] + [0, contacts.ANKLE_REST_Y, 0] + quat.apply(yaw[0], contacts.TOE_OFFSET)
    contacts.two_bone_ik(m.local_rot, wrot, pos, "Left", toe - quat.apply(foot, contacts.TOE_OFFSET), foot)
    pos, wrot = forward_kinematics(CANONICAL, m.root_pos, m.local_rot)
    right = pos[:, J["RightFoot"]] * [1, 0, 1] + [0, contacts.ANKLE_REST_Y, 0]
    contacts.two_bone_ik(m.local_rot, wrot, pos, "Right", right, yaw)
    end = int(round(1.05 * fps))
    flags = np.zeros((F, 2), dtype=bool)
    flags[:end, 0] = True
    flags[:, 1] = True
    return m, flags, end


@pytest.mark.parametrize("fps", [30.0, 60.0, 120.0])
@pytest.mark.parametrize("landing", [False, True])
def test_a_lock_ramping_through_a_toe_down_foot_adds_no_jerk(fps, landing):
    # A contact ending (or, played backwards, starting) at a join while the foot turns
    # through toe-straight-down: the held heading must turn smoothly with the foot. The
    # heading of its forward axis flips by ~180° there; held that way, the lock turned
    # the foot round within a frame, a toe jerk spike at the join.
    m, flags, end = _toe_pivot(fps)
    if landing:
        m = Motion(m.skeleton, m.root_pos[::-1].copy(), m.local_rot[::-1].copy(), fps)
        flags, end = flags[::-1].copy(), m.n_frames - end
    src = m.world_positions()
    assert np.ptp(src[:, J["LeftToeBase"]], axis=0).max() < 1e-3  # the toe stands (IK soft reach: 0.3 mm)
    assert src[:, J["LeftFoot"], 1].min() > contacts.ANKLE_REST_Y + contacts.HEEL_UP_FROM + contacts.HEEL_UP_SPAN
    locked = contacts.lock_feet(m, flags, joins=(end,))
    pos = locked.world_positions()
    w = evaluate.join_window_frames(fps)

    def toe_peak(p):
        p = p[:, J["LeftToeBase"]]
        jerk = np.linalg.norm(p[3:] - 3 * p[2:-1] + 3 * p[1:-2] - p[:-3], axis=-1) * fps ** 3
        return jerk[end - w - 2:end + w - 1].max()

    free, held = toe_peak(src), toe_peak(pos)
    print(f"{fps:.0f} fps, landing {landing}: toe peak jerk at the join unlocked {free:.1f}, locked {held:.1f} m/s³")
    assert held <= 1.5 * free + 1.0
    np.testing.assert_allclose(pos[:, J["LeftToeBase"]], src[:, J["LeftToeBase"]], atol=1e-3)
    np.testing.assert_allclose(pos[:, J["LeftFoot"]], src[:, J["LeftFoot"]], atol=1e-3)


def _slide_then_step(fps, slide=0.3):
    """The left foot flat on the floor slides ``slide`` m forward over 0.6 s (0.5 m/s, slow
    enough to count as planted: capture drift) and then steps on, lifting; its contact
    ends as the slide does, at 1.2 s. Returns (motion, contacts (F, 2), contact end frame)."""
    F = int(round(2.0 * fps))
    t = np.arange(F) / fps
    m = rest_motion(F, fps)
    m.root_pos[:, 1] = CANONICAL_HIP_HEIGHT - 0.08  # knees bent: the leg stays within SOFT_REACH
    pos, _ = forward_kinematics(CANONICAL, m.root_pos, m.local_rot)
    feet = {s: pos[:, J[f"{s}Foot"]] * [1, 0, 1] + [0, contacts.ANKLE_REST_Y, 0] for s in contacts.SIDES}
    u = np.clip((t - 0.6) / 0.6, 0, 1)
    feet["Left"][:, 2] += slide * u + 0.5 * np.maximum(t - 1.2, 0)  # then on at the same speed
    feet["Left"][:, 1] += 0.1 * contacts.smootherstep((t - 1.2) / 0.3)
    m = _pose_feet(m.root_pos, m.local_rot[:, 0], feet, fps)
    end = int(round(1.2 * fps))
    flags = np.zeros((F, 2), dtype=bool)
    flags[:end, 0] = True
    flags[:, 1] = True
    return m, flags, end


@pytest.mark.parametrize("fps", [30.0, 60.0, 120.0])
def test_a_lock_lets_go_of_a_large_held_offset_no_jerkier_than_release_jerk(fps):
    # The lock held the foot 30 cm behind where the capture has slid it; letting go of that
    # over a fixed 0.1 s made a toe jerk of ~60·0.3/0.1³ = 18,000 m/s³ at the contact's end
    # (at a join: the tightness-25 cut's 1.24). The ramp out now lasts as long as the offset needs.
    m, flags, end = _slide_then_step(fps)
    locked = contacts.lock_feet(m, flags, joins=(end,))
    pos, src = locked.world_positions(), m.world_positions()
    held = pos[:end, J["LeftFoot"]][:, [0, 2]]
    assert np.max(np.linalg.norm(held - held[0], axis=-1)) < 1e-3  # the contact is held where it was planted
    assert np.linalg.norm(src[end - 1, J["LeftFoot"], [0, 2]] - held[0]) > 0.25  # and the capture slid away
    w = evaluate.join_window_frames(fps)

    def toe_peak(p):
        p = p[:, J["LeftToeBase"]]
        jerk = np.linalg.norm(p[3:] - 3 * p[2:-1] + 3 * p[1:-2] - p[:-3], axis=-1) * fps ** 3
        return jerk[end - w - 2:end + w - 1 + int(0.3 * fps)].max()

    free, locked_peak = toe_peak(src), toe_peak(pos)
    print(f"{fps:.0f} fps: toe peak jerk after the contact unlocked {free:.0f}, locked {locked_peak:.0f} m/s³")
    assert locked_peak <= free + 1.25 * contacts.RELEASE_JERK
    np.testing.assert_allclose(pos[end + int(0.4 * fps):], src[end + int(0.4 * fps):], atol=1e-6)  # let go


def glide_in_walk(raised=0.04, seconds=6.0, fps=30.0, speed=0.6):
    """:func:`walk`'s steps, each foot coming down early and gliding the swing's last quarter just
    above the floor (1 cm, slowing to its plant), on a body whose feet all stand ``raised`` metres
    higher than the canonical rest (Bandai Namco's ankles stand 4 cm up). Returns (motion, planted)."""
    F = int(round(seconds * fps))
    t = np.arange(F) / fps
    cycle = 2 * STEP_S
    root = np.stack([np.zeros(F), np.full(F, CANONICAL_HIP_HEIGHT - 0.03 + raised), speed * t], axis=1)
    targets, planted = {}, np.zeros((F, 2), dtype=bool)
    for k, (side, x, phase) in enumerate((("Left", 0.09, 0.0), ("Right", -0.09, 0.5))):
        u = ((t / cycle) + phase) % 1.0
        k_cycle = np.floor((t / cycle) + phase)
        stance = u < 0.6
        z_plant = speed * cycle * (k_cycle + 0.3 - phase)
        swing = np.clip((u - 0.6) / 0.4, 0, 1)
        z = np.where(stance, z_plant, z_plant + speed * cycle * (0.5 - 0.5 * np.cos(np.pi * swing)))
        lift = np.where(swing < 0.75, 0.08 * np.sin(np.pi * np.minimum(swing / 0.75, 1.0)), 0.04 * (1 - swing))
        y = contacts.ANKLE_REST_Y + raised + np.where(stance, 0.0, lift)
        targets[side] = np.stack([np.full(F, x), y, z], axis=1)
        planted[:, k] = stance
    return _pose_feet(root, quat.identity(F), targets, fps), planted


@pytest.mark.parametrize("fps", [24.0, 30.0, 50.0])
def test_a_foot_gliding_in_on_raised_feet_is_held_from_when_it_is_down(fps):
    """A foot that comes down before it stops, on feet standing 4 cm high: the lock holds it once it
    is on the floor (within LIFT_M of its own standing height), not only once it is slow, so its
    ramp in runs in the air. Before, the ramp ran over the glide and the foot slid there."""
    m, _ = glide_in_walk(fps=fps)
    pos = m.world_positions()
    names = m.skeleton.names
    before = evaluate.foot_skating_ratio(pos, fps, names)
    assert before > 0.15  # the glide skates by the measure
    found = contacts.foot_contacts(m, pos)
    locked = contacts.lock_feet(m, found).world_positions()
    grow = int(np.ceil(contacts.HOLD_GROW_S * fps - 1e-9))
    glided = 0
    for k, side in enumerate(contacts.SIDES):
        toe = J[f"{side}ToeBase"]
        for a, b in contacts.intervals(found[:, k])[1:-1]:
            down = [f for f in range(a - grow, a) if pos[f, toe, 1] < pos[a:b, toe, 1].min() + contacts.LIFT_M]
            glided += len(down)
            for f in down:  # on the floor before it stops: already where it is planted
                assert np.linalg.norm(locked[f, toe, [0, 2]] - locked[a, toe, [0, 2]]) < 0.005, (side, f, a)
    assert glided >= 8
    after = evaluate.foot_skating_ratio(locked, fps, names)
    assert after < 0.75 * before, (before, after)
    assert evaluate.floor_penetration_frames(locked, fps, names) == 0


def test_a_nearly_straight_leg_bent_by_the_ik_bends_where_its_knee_points():
    """A straight leg's few degrees of bend turn about freely from frame to frame (the bend plane of a
    near-straight knee is noise). Asked to reach 12 cm higher, the IK bends it where the knee points
    (its +Z), the same way in every frame; before, it bent in the noise's plane and the knee swung
    round the leg (a lock-made 68,000 m/s³ knee peak at a Bandai Namco join, 50 fps)."""
    F = 24
    m = rest_motion(F, 30.0)
    turn = np.linspace(0.0, np.pi, F)  # the 2° bend's axis turns half a circle about the shin
    axis = np.stack([np.cos(turn), np.zeros(F), np.sin(turn)], axis=1)
    m.local_rot[:, J["LeftLeg"]] = np.concatenate([axis * np.sin(np.radians(1.0)), np.full((F, 1), np.cos(np.radians(1.0)))], 1)
    pos, wrot = forward_kinematics(CANONICAL, m.root_pos, m.local_rot)
    target = pos[:, J["LeftFoot"]] + [0.0, 0.12, 0.0]
    rot = m.local_rot.copy()
    contacts.two_bone_ik(rot, wrot, pos, "Left", target)
    out, _ = forward_kinematics(CANONICAL, m.root_pos, rot)
    assert np.abs(out[:, J["LeftFoot"]] - target).max() < 0.005
    knee = out[:, J["LeftLeg"]]
    # The knee follows the ankle's 1.5 cm circle smoothly, not round the leg.
    assert np.linalg.norm(np.diff(knee, axis=0), axis=1).max() < 0.005
    knee_fwd = quat.apply(wrot[:, J["LeftLeg"]], np.array([0.0, 0.0, 1.0]))
    hip = out[:, J["LeftUpLeg"]]
    assert np.all(np.sum((knee - hip) * knee_fwd, axis=1) > 0.05)  # bent forward, where the knee points


def test_a_contact_that_starts_on_a_join_is_split_when_the_next_piece_stands_far():
    """The second piece's foot is planted from the join's own frame, where the smoothed join is only
    halfway to its stance 50 cm off: split at the join as a contact running across it is, so it is
    planted where the join has brought the foot BLEND_S later (4 cm short of the stance), not 24 cm
    short of it for the rest of the contact."""
    fps = 30.0
    motion, starts, bar_beats, flags, first, second = _standing_then_jumping(fps, (0.3, 0.4))
    j = int(starts[1])
    flags[0][:] = False  # the first piece's foot in the air: the contact starts on the join
    locked = compose._plant_feet(motion, flags, bar_beats, fps, natural=[False])
    p = locked.world_positions()[:, J["LeftFoot"], :][:, [0, 2]]
    settled = p[j + 3 * compose.join_frames(fps):]
    assert np.max(np.linalg.norm(settled - second, axis=-1)) < 0.05, \
        f"the ankle stays {np.linalg.norm(settled[-1] - second):.3f} m from the new stance"


def _held_spans_walked(pos, wrot, ankle, toe, a, b, lo, hi, fps):
    """Record 042's held spans as first written: each contact's two sides walked frame by frame."""
    ha, hb = a.copy(), b.copy()
    grow = int(np.ceil(contacts.HOLD_GROW_S * fps - 1e-9))
    for k in range(len(a)):
        s_heel, s_toe = pos[a[k]:b[k], ankle, 1].min(), pos[a[k]:b[k], toe, 1].min()
        after = np.arange(b[k], a[k + 1] if k + 1 < len(a) else hi)
        before = np.arange(a[k] - 1, (hb[k - 1] if k else lo) - 1, -1)
        for frames, sign in ((after, 1), (before, -1)):
            held = contacts._planted(pos, contacts._held_foot(wrot, ankle, a[k], frames), ankle, toe, a[k], frames)
            floor = (pos[frames, ankle, 1] < s_heel + contacts.LIFT_M) | (pos[frames, toe, 1] < s_toe + contacts.LIFT_M)
            near = np.linalg.norm(held - pos[frames, ankle][:, [0, 2]], axis=-1) < contacts.HOLD_REACH
            stop = np.nonzero(~(floor & near))[0]
            if len(stop) and not floor[stop[0]]:
                if sign > 0:
                    hb[k] = b[k] + min(int(stop[0]), grow)
                else:
                    ha[k] = a[k] - min(int(stop[0]), grow)
    return ha, hb


@pytest.mark.parametrize("fps", [24.0, 30.0, 50.0])
def test_held_spans_asked_of_every_contact_at_once_are_those_walked_one_by_one(fps):
    """The held spans, asked of all contacts at once over the frames where a walk ends (and a walk
    that goes on past them on its own), are those of each contact walked frame by frame: on a glide-in
    walk, a plain walk, and a walk whose feet stay down between contacts (the walks past the window)."""
    shuffled = walk(fps=fps)[0]
    shuffled.local_rot[:, 0] = quat.from_yaw(np.linspace(0.0, 2.0, shuffled.n_frames))  # turning: headings held
    cases = [glide_in_walk(fps=fps)[0], walk(fps=fps)[0], shuffled]
    grown = 0
    for m in cases:
        pos, wrot = forward_kinematics(m.skeleton, m.root_pos, m.local_rot)
        found = contacts.foot_contacts(m, pos)
        for k, side in enumerate(contacts.SIDES):
            ankle, toe = J[f"{side}Foot"], J[f"{side}ToeBase"]
            iv = contacts.intervals(found[:, k])
            a, b = np.array([s for s, _ in iv], dtype=np.int64), np.array([e for _, e in iv], dtype=np.int64)
            for flat in (False, True):  # and with the feet kept flat on the floor between contacts
                p = pos.copy()
                if flat:
                    p[:, [ankle, toe], 1] = np.minimum(p[:, [ankle, toe], 1], p[:, [ankle, toe], 1].min(axis=0) + 0.005)
                want = _held_spans_walked(p, wrot, ankle, toe, a, b, 0, m.n_frames, fps)
                got = contacts.held_spans(p, wrot, ankle, toe, a, b, 0, m.n_frames, fps)
                assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1]), (side, flat)
                grown += int((want[1] - b).sum() + (a - want[0]).sum())
    assert grown > 0  # some contacts did grow
