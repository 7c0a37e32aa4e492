"""A group's VMDs reproduce the stage in an independent MMD player (issue 26 item 5): three.js r160
(MMDLoader + MMDAnimationHelper, tests/readers/mmd_play.mjs) plays each dancer's exported VMD on
the standard-rig PMX; every model's centre, hips and ankles are where the engine placed that
dancer, within 1 cm, at every frame. The dancers stand metres apart, so the stage position is
carried by the files, not assumed by the test."""
from __future__ import annotations

import numpy as np

from test_compose import _run, cli_env, click_song, library  # noqa: F401 (fixtures)

from engine.formats import mmd
from engine.formats.resample import resample

from export_readers import three_bone_positions
from mmd_models import bones_only_pmx

BONES = ["センター", "下半身", "左足首", "右足首"]
TOLERANCE = 0.01  # metres


def test_each_dancers_vmd_plays_in_three_js_where_the_engine_placed_it(library, click_song, cli_env,  # noqa: F811
                                                                         tmp_path, capsys):
    from engine.cli.group import placed_motions

    project = tmp_path / "trio.furitsuke"
    code, _, err = _run(["generate", "--db", str(library.path), "--song", str(click_song), "--dancers", "3",
                         "--formation", "line", "--spacing", "2.0", "--out", str(project), "--json"], capsys)
    assert code == 0, err
    folder = tmp_path / "vmd"
    code, _, err = _run(["export", str(project), "--dancer", "all", "--format", "vmd", "-o", str(folder)], capsys)
    assert code == 0, err
    model = bones_only_pmx(tmp_path / "standard.pmx")
    rig = mmd.standard_rig()
    centres = []
    for name, motion in placed_motions(project, "all"):
        m30 = resample(motion, 30)
        ours, _ = mmd.rig_fk(mmd.canonical_to_rig(m30, rig))
        theirs = three_bone_positions(model, folder / f"{name}.vmd", BONES, m30.n_frames)
        worst = {b: float(np.linalg.norm(theirs[b] - ours[:, rig.index(b)], axis=1).max()) for b in BONES}
        assert max(worst.values()) < TOLERANCE, (name, {b: round(w * 100, 2) for b, w in worst.items()})
        centres.append(theirs["センター"][0])
    xs = sorted(c[0] for c in centres)
    assert xs[1] - xs[0] > 1.0 and xs[2] - xs[1] > 1.0, centres  # three places on the stage, 2 m apart
