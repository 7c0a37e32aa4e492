"""A group's VMDs reproduce the stage in an independent MMD player (issue 26 item 5): three.js r160
(MMDLoader + MMDAnimationHelper, tests/readers/mmd_play.mjs) plays each dancer's exported VMD on
the standard-rig PMX. With the stage on 全ての親 (the default), every model's 全ての親 stands on its
dancer's spot track and its centre, hips and ankles are where the engine puts them, within 1 cm;
with the stage in センター (the project's other setting), the placed motion alone carries it. The
dancers stand metres apart, so the place is carried by the files, not assumed by the test."""
from __future__ import annotations

import json

import numpy as np
import pytest

from test_compose import _run, cli_env, click_song, library  # noqa: F401 (fixtures)

from engine.formats import mmd
from engine.formats.resample import resample
from engine.formats.vmd_write import off_stage, stage_at_30
from engine.motion import quat

from export_readers import three_bone_positions
from mmd_models import bones_only_pmx

BONES = [mmd.ROOT, "センター", "下半身", "左足首", "右足首"]
TOLERANCE = 0.01  # metres


def _rig_world(motion, stage, rig):
    """Our world positions of ``rig``'s bones for ``motion`` at 30 fps, as the VMD was written."""
    m30 = resample(motion, 30)
    if stage is None:
        return mmd.rig_fk(mmd.canonical_to_rig(m30, rig))[0]
    xz, yaw = stage_at_30(stage, motion)
    local, _ = mmd.rig_fk(mmd.canonical_to_rig(off_stage(m30, xz, yaw), rig))
    floor = np.stack([xz[:, 0], np.zeros(len(xz)), xz[:, 1]], axis=1)
    return quat.apply(quat.from_yaw(yaw)[:, None], local) + floor[:, None]


@pytest.mark.parametrize("channel", ["all_parents", "center"])
def test_each_dancers_vmd_plays_in_three_js_where_the_engine_placed_it(library, click_song, cli_env,  # noqa: F811
                                                                         tmp_path, capsys, channel):
    from engine.cli.group import placed_motions

    project = tmp_path / "trio.furitsuke"
    code, _, err = _run(["generate", "--db", str(library.path), "--song", str(click_song), "--dancers", "3",
                         "--formation", "line", "--spacing", "2.0", "--out", str(project)], capsys)
    assert code == 0, err
    if channel == "center":
        d = json.loads(project.read_text())
        d["group"]["stage_channel"] = "center"
        project.write_text(json.dumps(d))
    folder = tmp_path / "vmd"
    code, _, err = _run(["export", str(project), "--dancer", "all", "--format", "vmd", "-o", str(folder)], capsys)
    assert code == 0, err
    model, rig = bones_only_pmx(tmp_path / "standard.pmx"), mmd.standard_rig()
    centres = []
    for x in placed_motions(project, "all"):
        assert (x.stage is None) == (channel == "center")
        ours = _rig_world(x.motion, x.stage, rig)
        theirs = three_bone_positions(model, folder / f"{x.name}.vmd", BONES, len(ours))
        worst = {b: float(np.linalg.norm(theirs[b] - ours[:, rig.index(b)], axis=1).max()) for b in BONES}
        assert max(worst.values()) < TOLERANCE, (x.name, {b: round(w * 100, 2) for b, w in worst.items()})
        if x.stage is not None:  # 全ての親 on the dancer's spot, in exact metres
            xz, _ = stage_at_30(x.stage, x.motion)
            assert np.linalg.norm(theirs[mmd.ROOT][:, [0, 2]] - xz, axis=1).max() < TOLERANCE
        centres.append(theirs["センター"][0])
    xs = sorted(c[0] for c in centres)
    assert xs[1] - xs[0] > 1.0 and xs[2] - xs[1] > 1.0, centres  # three places on the stage, 2 m apart
