"""retarget() gives what it gave before ``_retarget`` was split into named steps: on every
real BVH of ``../shared/data``, its output sampled at nine evenly spaced frames, and its mean
over all frames, compared with ``tests/data/retarget_golden.json`` (run ``python
tests/test_retarget_golden.py`` to write it again after a deliberate change of the
retargeting).

The comparison is within ``ATOL`` (1 µm of root position, 1e-6 of a quaternion component,
about 1e-4°), not bit for bit: a digest of the float bits differed on 14 of the 18 files
between two machines running the same code (the code that wrote the first golden file gave
the new bits on the second machine), while any change to the retargeting itself moves these
figures by orders of magnitude more."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

GOLDEN = Path(__file__).resolve().parent / "data" / "retarget_golden.json"
SAMPLES = 9
ATOL = 1e-6


def fingerprint(path) -> dict:
    from engine.formats.bvh import read_bvh
    from engine.motion.retarget import retarget_with_info

    out, info = retarget_with_info(read_bvh(path))
    root = np.asarray(out.root_pos, dtype=np.float64)
    rot = np.asarray(out.local_rot, dtype=np.float64)
    frames = np.linspace(0, len(root) - 1, SAMPLES).round().astype(int)
    return {
        "frames": int(len(root)),
        "fps": float(out.fps),
        "root": root[frames].tolist(),
        "rot": rot[frames].tolist(),
        "root_mean": root.mean(axis=0).tolist(),
        "rot_mean": rot.mean(axis=0).tolist(),
        "info": [info.up_axis, repr(info.scale), repr(info.source_leg), repr(info.source_height),
                 repr(info.canonical_height), sorted(info.key_joints.items())],
    }


def differences(got: dict, want: dict) -> list[str]:
    """What differs between two fingerprints (empty: the same output)."""
    out = [k for k in ("frames", "fps", "info") if json.loads(json.dumps(got[k])) != want[k]]
    for k in ("root", "rot", "root_mean", "rot_mean"):
        a, b = np.asarray(got[k]), np.asarray(want[k])
        if a.shape != b.shape:
            out.append(f"{k}: shape {a.shape} != {b.shape}")
        elif not np.allclose(a, b, rtol=0.0, atol=ATOL):
            out.append(f"{k}: off by up to {np.abs(a - b).max():.3g}")
    return out


def _files(motions_dir) -> list[Path]:
    return sorted(motions_dir.rglob("*.bvh"))


@pytest.mark.realdata
def test_retarget_output_is_unchanged_on_the_real_data(motions_dir):
    golden = json.loads(GOLDEN.read_text())
    files = _files(motions_dir)
    assert {str(p.relative_to(motions_dir)) for p in files} == set(golden)
    changed = {}
    for p in files:
        name = str(p.relative_to(motions_dir))
        diff = differences(fingerprint(p), golden[name])
        if diff:
            changed[name] = diff
    assert not changed, f"retarget() output changed: {changed}"


def test_the_comparison_sees_a_small_change_and_forgives_float_noise():
    want = {"frames": 3, "fps": 30.0, "info": ["y"], "root": [[0.0, 1.0, 0.0]], "rot": [[[1.0, 0.0, 0.0, 0.0]]],
            "root_mean": [0.0, 1.0, 0.0], "rot_mean": [[1.0, 0.0, 0.0, 0.0]]}
    noisy = json.loads(json.dumps(want))
    noisy["root"][0][1] += 1e-12
    noisy["rot_mean"][0][0] -= 1e-13
    assert differences(noisy, want) == []
    moved = json.loads(json.dumps(want))
    moved["root"][0][0] += 1e-4  # a tenth of a millimetre
    assert differences(moved, want) == ["root: off by up to 0.0001"]
    fewer = dict(want, frames=2)
    assert differences(fewer, want) == ["frames"]


def main() -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from conftest import DATA_DIR

    motions = DATA_DIR / "motions"
    if not motions.is_dir():
        raise SystemExit(f"no real data at {motions}")
    doc = {}
    for p in _files(motions):  # stored to 1e-9, a thousandth of ATOL
        f = fingerprint(p)
        doc[str(p.relative_to(motions))] = {k: np.round(v, 9).tolist() if k in ("root", "rot", "root_mean", "rot_mean")
                                            else v for k, v in f.items()}
    GOLDEN.write_text(json.dumps(doc, sort_keys=True) + "\n")
    print(f"wrote {GOLDEN} ({len(doc)} files)")


if __name__ == "__main__":
    main()
