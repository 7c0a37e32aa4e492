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
