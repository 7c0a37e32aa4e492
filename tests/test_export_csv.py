"""CSV of joint positions (engine/formats/csv_positions.py): a header of joint_axis names, one row per
frame, metres; read back with Python's csv module and compared with the skeleton's forward kinematics."""
from __future__ import annotations

import csv

import numpy as np

from engine.demo.moves import MOVES, build_motion
from engine.formats import table
from engine.motion.skeleton import CANONICAL, forward_kinematics


def _read(path):
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def test_a_row_per_frame_of_every_joints_world_position_in_metres(tmp_path):
    motion = build_motion(MOVES[3])
    out = tmp_path / "dance.csv"
    table.export_motion(out, motion, "csv")
    head, values = _read(out)
    assert head == ["time"] + [f"{j}_{axis}" for j in CANONICAL.names for axis in "xyz"]
    assert values.shape == (motion.n_frames, 1 + 3 * len(CANONICAL.names))
    np.testing.assert_allclose(values[:, 0], np.arange(motion.n_frames) / motion.fps, atol=1e-6)
    fk = forward_kinematics(motion.skeleton, motion.root_pos, motion.local_rot)[0]
    np.testing.assert_allclose(values[:, 1:].reshape(motion.n_frames, -1, 3), fk, atol=1e-6)
    head_y, foot_y = (fk[:, CANONICAL.names.index(j), 1].mean() for j in ("Head", "LeftFoot"))
    assert 0.7 < head_y - foot_y < 2.0  # metres: a person's height, not a hundred of them


def test_the_command_line_exports_it_by_its_suffix(tmp_path, capsys):
    from engine.cli import main
    from engine.formats.takes import load_canonical

    bvh = tmp_path / "dance.bvh"
    table.export_motion(bvh, build_motion(MOVES[0]), "bvh")
    assert main(["export", str(bvh), "--out", str(tmp_path / "dance.csv")]) == 0, capsys.readouterr().err
    head, values = _read(tmp_path / "dance.csv")
    back = load_canonical(bvh)
    np.testing.assert_allclose(values[:, 1:].reshape(back.n_frames, -1, 3), back.world_positions(), atol=1e-6)
