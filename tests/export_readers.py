"""Readers we did not write, for the export tests: three.js's MMD parser, three.js r160 as an MMD
player, and Khronos's glTF validator (npm, pinned in tests/package.json, installed by ``.ci/run``
with ``npm ci``), and Blender.

Each helper skips the test, saying why, when its reader is not installed here.
"""
from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

TESTS = Path(__file__).resolve().parent
READERS = TESTS / "readers"


def _node_package(name: str) -> None:
    if shutil.which("node") is None:
        pytest.skip("node is not installed (apt-get install nodejs npm; then npm ci in tests/)")
    if not (TESTS / "node_modules" / name).is_dir():
        pytest.skip(f"npm package {name} is not installed (run `npm ci` in tests/, as .ci/run does)")


def mmd_parser(path) -> dict:
    """three.js's MMD parser on a VMD: ``{"metadata", "motions": [[name, frame, pos, rot, interp], ...]}``,
    values converted by the parser to right-handed axes."""
    _node_package("mmd-parser")
    out = subprocess.run(["node", str(READERS / "vmd_parse.js"), str(path)], cwd=TESTS, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def three_bone_positions(pmx, vmd, bones, frames, *, ik: str = "solver") -> dict[str, np.ndarray]:
    """World positions of ``bones`` as three.js r160 plays ``vmd`` on ``pmx`` (MMDLoader,
    MMDAnimationHelper: keys, then CCDIKSolver, then grants), at 30 fps frames ``frames`` (a count
    from frame 0, or ascending frame numbers): ``{bone: (F, 3)}`` metres in our axes.

    ``ik``: "solver" (three.js as it is: every IK chain solved, the VMD's IK record unread),
    "record" (chains switched as the VMD's IK record says: MMD's reading), "off" (no IK).
    three.js's loader already mirrors MMD's z into right-handed axes, which are ours
    (:mod:`engine.formats.mmd`), so only the unit is converted.
    """
    from engine.formats import mmd

    _node_package("three")
    frames = list(range(frames)) if isinstance(frames, int) else [int(k) for k in frames]
    cmd = ["node", str(READERS / "mmd_play.mjs"), str(pmx), str(vmd), "--bones", ",".join(bones),
           "--frames", ",".join(map(str, frames)), "--ik", ik]
    out = subprocess.run(cmd, cwd=TESTS, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    played = json.loads(out.stdout)
    assert played["frames"] == frames
    return {b: np.asarray(p, dtype=np.float64).reshape(len(frames), 3) * mmd.MMD_UNIT
            for b, p in played["bones"].items()}


def gltf_validator(*paths) -> dict:
    """Khronos glTF-Validator reports, by path: ``{"errors", "warnings", "infos", "messages"}``."""
    _node_package("gltf-validator")
    out = subprocess.run(["node", str(READERS / "gltf_validate.js"), *map(str, paths)], cwd=TESTS,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def blender() -> str:
    exe = shutil.which("blender")
    if exe is None:
        pytest.skip("Blender is not installed (apt-get install blender python3-numpy; .ci/run does)")
    return exe
