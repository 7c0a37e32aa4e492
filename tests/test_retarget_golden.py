"""retarget() gives exactly what it gave before ``_retarget`` was split into named
steps: a digest of its output on every real BVH of ``../shared/data``, compared
with the digests in ``tests/data/retarget_golden.json`` (computed by this file's
``main`` on the code before the split; run ``python tests/test_retarget_golden.py``
to write them again after a deliberate change of the retargeting)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

GOLDEN = Path(__file__).resolve().parent / "data" / "retarget_golden.json"


def digest(path) -> dict:
    from engine.formats.bvh import read_bvh
    from engine.hashing import array_digest
    from engine.motion.retarget import retarget_with_info

    out, info = retarget_with_info(read_bvh(path))
    return {
        "motion": array_digest(np.asarray(out.root_pos, dtype=np.float64), np.asarray(out.local_rot, dtype=np.float64),
                               out.fps),
        "info": [info.up_axis, repr(info.scale), repr(info.source_leg), repr(info.source_height),
                 repr(info.canonical_height), sorted(info.key_joints.items())],
    }


def _files(motions_dir) -> list[Path]:
    return sorted(motions_dir.rglob("*.bvh"))


@pytest.mark.realdata
def test_retarget_output_is_unchanged_on_the_real_data(motions_dir):
    golden = json.loads(GOLDEN.read_text())
    files = _files(motions_dir)
    assert {str(p.relative_to(motions_dir)) for p in files} == set(golden)
    changed = []
    for p in files:
        got = json.loads(json.dumps(digest(p)))  # the same shape as read from the file (tuples as lists)
        if got != golden[str(p.relative_to(motions_dir))]:
            changed.append(str(p.relative_to(motions_dir)))
    assert not changed, f"retarget() output changed for {changed}"


def main() -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from conftest import DATA_DIR

    motions = DATA_DIR / "motions"
    if not motions.is_dir():
        raise SystemExit(f"no real data at {motions}")
    doc = {str(p.relative_to(motions)): digest(p) for p in _files(motions)}
    GOLDEN.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
    print(f"wrote {GOLDEN} ({len(doc)} files)")


if __name__ == "__main__":
    main()
