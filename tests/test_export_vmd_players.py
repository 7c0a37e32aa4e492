"""The default VMD export plays the same in an independent player as in Furitsuke (issue 24).

three.js r160 (MMDLoader + MMDAnimationHelper, tests/readers/mmd_play.mjs) plays our export of
generated dances on a bones-only PMX with real leg IK definitions; its ankles, knees and wrists
must agree with our own forward kinematics of the same dance within 1 cm at every frame. three.js
never reads the VMD's IK on/off record, so an export that relies on it ("off") has its feet pulled
to the unkeyed 足ＩＫ there; the default ("baked") keys 足ＩＫ where the feet are, so both readings
of the file (three.js's, and MMD's, which honours the record) play it alike.
"""
from __future__ import annotations

import numpy as np
import pytest

from engine.demo.moves import MOVES, build_motion
from engine.formats import mmd
from engine.formats.resample import resample
from engine.formats.vmd_write import DEFAULT_LEG_IK, write_vmd

from export_readers import three_bone_positions
from mmd_models import bones_only_pmx
from test_export_vmd import wild_motion

BONES = [f"{s}{b}" for s in ("左", "右") for b in ("足首", "ひざ", "手首")]
TOLERANCE = 0.01  # metres


def dances():
    return {"wild": wild_motion(), "move 5": build_motion(MOVES[5]), "move 11": build_motion(MOVES[11])}


def playback_errors(motion, model, vmd, *, leg_ik: str | None = None, standard: bool = False, ik: str = "solver"):
    """Per bone of ``BONES``, ``(F,)`` metres between three.js playing our export of ``motion`` on
    ``model`` and our own FK of it. ``standard``: export without ``model`` (the standard rig; ``model``
    is then its PMX); ``leg_ik`` None: the writer's default."""
    opts = {} if leg_ik is None else {"leg_ik": leg_ik}
    write_vmd(vmd, motion, **({} if standard else {"model": model}), **opts)
    rig = mmd.standard_rig() if standard else mmd.rig_from_model(model)
    m30 = resample(motion, 30)
    ours, _ = mmd.rig_fk(mmd.canonical_to_rig(m30, rig))
    theirs = three_bone_positions(model, vmd, BONES, m30.n_frames, ik=ik)
    return {b: np.linalg.norm(theirs[b] - ours[:, rig.index(b)], axis=1) for b in BONES}


@pytest.fixture(params=["model", "standard rig"])
def target(request, tmp_path):
    """(model file, export without --model): a model of its own, or the standard rig written as a PMX."""
    if request.param == "model":
        return bones_only_pmx(tmp_path / "model.pmx", arm_angle=30.0, leg_scale=1.15), False
    return bones_only_pmx(tmp_path / "standard.pmx"), True


def test_the_standard_rig_pmx_is_the_standard_rig(tmp_path):
    rig, want = mmd.rig_from_model(bones_only_pmx(tmp_path / "s.pmx")), mmd.standard_rig()
    assert rig.names == want.names and np.abs(rig.rest - want.rest).max() < 1e-6


def test_the_default_export_plays_in_three_js_as_in_furitsuke(tmp_path, target):
    model, standard = target
    for name, m in dances().items():
        err = playback_errors(m, model, tmp_path / "default.vmd", standard=standard)
        worst = {b: round(float(e.max()) * 100, 2) for b, e in err.items()}
        assert max(e.max() for e in err.values()) < TOLERANCE, (name, DEFAULT_LEG_IK, worst)


@pytest.mark.parametrize("leg_ik", ["baked", "off"])
def test_both_leg_modes_play_right_where_the_ik_record_is_read(tmp_path, target, leg_ik):
    """MMD, MikuMikuMoving, babylon-mmd and Blender's mmd_tools switch IK by the record: played so,
    both modes are right ("baked" with IK on reaching the FK feet, "off" as pure FK)."""
    model, standard = target
    for name, m in dances().items():
        err = playback_errors(m, model, tmp_path / f"{leg_ik}.vmd", leg_ik=leg_ik, standard=standard, ik="record")
        assert max(e.max() for e in err.values()) < TOLERANCE, (name, leg_ik)


def test_three_js_ignores_the_ik_record_so_ik_off_pulls_the_feet(tmp_path, target):
    """Why "off" cannot be the default: three.js solves the legs to the unkeyed 足ＩＫ anyway."""
    model, standard = target
    err = playback_errors(dances()["wild"], model, tmp_path / "off.vmd", leg_ik="off", standard=standard)
    assert np.median(err["左足首"]) > 0.05 and np.median(err["右足首"]) > 0.05
    assert err["左手首"].max() < TOLERANCE  # arms have no IK: only the legs go wrong


@pytest.mark.realdata
@pytest.mark.parametrize("take", ["cmu_cgspeed/05_20-daz.bvh", "bandai_namco/dataset-1_dance-short_normal_001.bvh"])
def test_the_default_export_of_real_takes_plays_in_three_js_as_in_furitsuke(tmp_path, motions_dir, take):
    from engine.formats.takes import load_canonical

    model = bones_only_pmx(tmp_path / "model.pmx", arm_angle=30.0, leg_scale=1.15)
    err = playback_errors(load_canonical(motions_dir / take), model, tmp_path / "take.vmd")
    assert max(e.max() for e in err.values()) < TOLERANCE


def _on_a_moving_stage(motion):
    """``(placed motion, (xz, yaw))``: ``motion`` carried round a 3 m circle and turned half round."""
    from dataclasses import replace

    from engine.motion import quat

    t = np.arange(motion.n_frames) / motion.fps
    yaw = np.pi * t / t[-1]
    xz = np.stack([3.0 + np.cos(yaw), -2.0 + np.sin(yaw)], axis=1)
    q = quat.from_yaw(yaw)
    root = quat.apply(q, motion.root_pos) + np.stack([xz[:, 0], np.zeros(len(t)), xz[:, 1]], axis=1)
    rot = motion.local_rot.copy()
    rot[:, 0] = quat.mul(q, rot[:, 0])
    return replace(motion, root_pos=root, local_rot=rot), (xz, yaw)


@pytest.mark.parametrize("fps", [30.0, 60.0])
def test_a_stage_place_on_all_parents_plays_in_three_js_where_it_stands(tmp_path, fps):
    """A group dancer's place goes on 全ての親 (the motion written relative to it): three.js puts
    全ての親 on the stage track and the centre, hips and ankles where the rig has them, within
    1 cm; our own reader reads the turn back."""
    from engine.formats.vmd import load_vmd_canonical_with_info, read_vmd

    motion = resample(wild_motion(), fps)
    placed, stage = _on_a_moving_stage(motion)
    vmd, model = tmp_path / "stage.vmd", bones_only_pmx(tmp_path / "standard.pmx")
    write_vmd(vmd, placed, stage=stage)
    assert mmd.ROOT in read_vmd(vmd).tracks  # the place is on 全ての親, not folded into センター
    from engine.formats.vmd_write import off_stage, stage_at_30
    from engine.motion import quat

    rig = mmd.standard_rig()
    m30 = resample(placed, 30)
    xz, yaw = stage_at_30(stage, placed)
    # ours: the motion off its place on the rig (センター's travel scaled to the rig's legs), then the place
    local, _ = mmd.rig_fk(mmd.canonical_to_rig(off_stage(m30, xz, yaw), rig))
    ours = quat.apply(quat.from_yaw(yaw)[:, None], local) + np.stack([xz[:, 0], 0 * xz[:, 0], xz[:, 1]], 1)[:, None]
    bones = [mmd.ROOT, "センター", "下半身", "左足首", "右足首"]
    theirs = three_bone_positions(model, vmd, bones, m30.n_frames)
    worst = {b: float(np.linalg.norm(theirs[b] - ours[:, rig.index(b)], axis=1).max()) for b in bones}
    assert max(worst.values()) < TOLERANCE, {b: round(w * 100, 2) for b, w in worst.items()}
    # the place itself is exact metres, whatever the legs: 全ての親 stands on the stage track
    spot = np.linalg.norm(theirs[mmd.ROOT][:, [0, 2]] - xz, axis=1)
    assert spot.max() < TOLERANCE, spot.max()
    # our reader (library import) folds 全ての親 into the hips: the turn comes back exactly (its
    # travel is scaled to our legs with the rest, as a dance's travel on 全ての親 is)
    back, _ = load_vmd_canonical_with_info(vmd)
    turn = np.abs(np.sum(back.local_rot[:, 0] * m30.local_rot[:, 0], axis=1))
    assert turn.min() > 1 - 1e-6, turn.min()
