"""Bad VMD (and PMX) files and bad export targets: one-line refusals naming the file.

Each case is a row of docs/robustness/vmd.md. The files are made here from a good VMD
(written by ``write_vmd``) by cutting or changing bytes, so the corpus needs no binaries.
"""
from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, strategies as st

from engine.demo.moves import MOVES, build_motion
from engine.errors import CannotWrite, InputError
from engine.formats.table import export_motion
from engine.formats.vmd_write import write_vmd
from engine.formats.vmd import BONE_RECORD, load_vmd_canonical_with_info, parse_vmd, read_vmd

REPO = Path(__file__).resolve().parents[1]
HEADER = 30 + 20


@pytest.fixture(scope="module")
def good(tmp_path_factory) -> bytes:
    path = tmp_path_factory.mktemp("vmd") / "good.vmd"
    write_vmd(path, build_motion(MOVES[1]))
    return path.read_bytes()


def _bones(good: bytes) -> tuple[int, np.ndarray]:
    n = int.from_bytes(good[HEADER:HEADER + 4], "little")
    return n, np.frombuffer(good, dtype=BONE_RECORD, count=n, offset=HEADER + 4).copy()


def _with_bones(good: bytes, rec: np.ndarray) -> bytes:
    n = len(rec)
    end = HEADER + 4 + int.from_bytes(good[HEADER:HEADER + 4], "little") * BONE_RECORD.itemsize
    return good[:HEADER] + struct.pack("<I", n) + rec.tobytes() + good[end:]


def _set(rec, field, value, index=0):
    rec[field][index] = value
    return rec


CASES = {
    "empty": (lambda g: b"", "the file is empty"),
    "not-vmd": (lambda g: b"PK\x03\x04" + bytes(200), "not a VMD file"),
    "unknown-version": (lambda g: b"Vocaloid Motion Data 0003".ljust(30, b"\0") + g[30:],
                        "unknown VMD version '0003' (this reader knows 0002"),
    "header-only": (lambda g: g[:40], "ends inside the header"),
    "truncated-bones": (lambda g: g[:HEADER + 4 + 111 * 10 + 50], "the header counts"),
    "count-too-large": (lambda g: g[:HEADER] + struct.pack("<I", 0xFFFFFFFF) + g[HEADER + 4:], "the header counts"),
    "no-bone-keys": (lambda g: g[:HEADER] + struct.pack("<IIIII", 0, 3, 0, 0, 0) + bytes(23 * 3),
                     "has no bone keys"),
    "nan-rotation": (lambda g: _with_bones(g, _set(_bones(g)[1], "rot", [np.nan, 0, 0, 1], 5)),
                     "not a finite number"),
    "huge-position": (lambda g: _with_bones(g, _set(_bones(g)[1], "pos", [3e30, 0, 0], 2)), "beyond any stage"),
    "frame-beyond-two-hours": (lambda g: _with_bones(g, _set(_bones(g)[1], "frame", 4_000_000_000, 7)),
                               "beyond two hours"),
    "only-unknown-bones": (lambda g: _with_bones(g, _set_all_names(_bones(g)[1], "右目".encode("cp932"))),
                           "none of its bone keys are on the standard MMD bones"),
    "truncated-morph-section": (lambda g: _cut_after_bones(g, 2), "ends inside the morph count"),
    "morph-count-too-large": (lambda g: _cut_after_bones(g, 0) + struct.pack("<I", 10 ** 6), "the morph section counts"),
    "truncated-ik-records": (lambda g: g[:-30], "ends inside the IK records"),
}


def _set_all_names(rec, name: bytes):
    rec["name"] = name
    return rec


def _cut_after_bones(g: bytes, extra: int) -> bytes:
    n = int.from_bytes(g[HEADER:HEADER + 4], "little")
    end = HEADER + 4 + n * BONE_RECORD.itemsize
    return g[:end + extra]


@pytest.mark.parametrize("case", list(CASES))
def test_bad_vmd_is_refused_in_one_line_naming_the_file(tmp_path, good, case):
    make, words = CASES[case]
    path = tmp_path / f"{case}.vmd"
    path.write_bytes(make(good))
    with pytest.raises(InputError) as err:
        load_vmd_canonical_with_info(path)
    text = str(err.value)
    assert "\n" not in text and text.startswith(str(path)), text
    assert words in text, text


def test_missing_file_and_folder_are_refused(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_vmd(tmp_path / "nope.vmd")
    (tmp_path / "dir.vmd").mkdir()
    with pytest.raises(InputError, match="is a folder"):
        read_vmd(tmp_path / "dir.vmd")


def test_repairs_are_warnings_not_refusals(tmp_path, good):
    """A zero quaternion reads as no rotation; a name not in Shift-JIS is decoded with
    replacement characters; files that end after the bone or morph section (older tools) read."""
    n, rec = _bones(good)
    rec["rot"][3] = 0.0
    path = tmp_path / "zero.vmd"
    path.write_bytes(_with_bones(good, rec))
    _, info = load_vmd_canonical_with_info(path)
    assert any("zero rotation" in w for w in info.warnings)
    odd = good[:30] + b"\x82\xff\x82" + good[33:]  # an invalid Shift-JIS pair in the model name
    path.write_bytes(odd)
    assert any("model name is not Shift-JIS" in w for w in read_vmd(path).warnings)
    for cut in (0, 4):  # after the bones; after an empty morph section
        path.write_bytes(_cut_after_bones(good, cut))
        assert read_vmd(path).counts["bone"] == n


def test_old_signature_with_a_ten_byte_model_name_reads(good, tmp_path):
    old = b"Vocaloid Motion Data file".ljust(30, b"\0") + b"old".ljust(10, b"\0") + good[HEADER:]
    data = parse_vmd(old, "old.vmd")
    assert data.model_name == "old" and data.counts["bone"] == _bones(good)[0]


@given(st.data())
def test_fuzzed_vmd_never_raises_anything_but_input_error(good, data):
    raw = bytearray(good[: data.draw(st.integers(0, len(good)), label="cut")])
    for _ in range(data.draw(st.integers(0, 6), label="flips")):
        if raw:
            raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.integers(0, 255))
    try:
        vmd = parse_vmd(bytes(raw), "fuzz.vmd")
    except InputError as err:
        assert "\n" not in str(err)
        return
    assert vmd.tracks


# ---------------------------------------------------------------------------
# Models (--model) and export targets
# ---------------------------------------------------------------------------
MODEL_CASES = {
    "model-garbage": (b"\x00garbage" * 40, "not a PMX or PMD model"),
    "model-truncated-pmx": (b"PMX " + struct.pack("<fB8B", 2.0, 8, 0, 0, 4, 4, 4, 4, 4, 4) + b"\x05\x00",
                            "truncated model"),
    "model-no-humanoid-bones": (None, "not a humanoid MMD model"),
}


@pytest.mark.parametrize("case", list(MODEL_CASES))
def test_bad_model_is_refused_in_one_line(tmp_path, case):
    from test_export_vmd import _bones_only_pmx

    raw, words = MODEL_CASES[case]
    path = tmp_path / f"{case}.pmx"
    if raw is None:
        _bones_only_pmx(path, arm_angle=37.0, leg_scale=1.0)
        data = path.read_bytes().replace("左ひざ".encode("utf-16-le"), "左膝x".encode("utf-16-le"))
        path.write_bytes(data)
    else:
        path.write_bytes(raw)
    with pytest.raises(InputError) as err:
        write_vmd(tmp_path / "out.vmd", build_motion(MOVES[0]), model=path)
    assert str(err.value).startswith(str(path)) and words in str(err.value), str(err.value)
    assert not (tmp_path / "out.vmd").exists()


@pytest.mark.parametrize("fmt", ["vmd", "vrma", "glb"])
def test_a_target_that_cannot_be_written_is_a_clear_refusal(tmp_path, fmt):
    m = build_motion(MOVES[0])
    with pytest.raises(CannotWrite, match="the folder does not exist"):
        export_motion(tmp_path / "no" / f"x.{fmt}", m, fmt)
    (tmp_path / f"d.{fmt}").mkdir()
    with pytest.raises(CannotWrite, match="it is a folder"):
        export_motion(tmp_path / f"d.{fmt}", m, fmt)


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "engine", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=300, env={**__import__("os").environ, "PYTHONPATH": str(REPO)})


CLI_CASES = {
    "export-missing-dance": (["export", "nope.bvh", "--out", "x.vmd"], 1, "nope.bvh: no such file"),
    "export-unknown-extension": (["export", "{bvh}", "--out", "x.fbx"], 2, "cannot tell the format"),
    "export-model-for-glb": (["export", "{bvh}", "--out", "x.glb", "--model", "m.pmx"], 2, "applies to --format vmd only"),
    "export-arm-angle-out-of-range": (["export", "{bvh}", "--out", "x.vmd", "--arm-angle", "95"], 2, "outside -10..80"),
    "export-out-missing-folder": (["export", "{bvh}", "--out", "no/x.vmd"], 1, "the folder does not exist"),
    "export-bad-vmd-as-input": (["export", "{vmd}", "--out", "x.glb"], 1, "not a VMD file"),  # read as a VMD now (export converts any motion), and refused as one
    "export-project-without-dance": (["export", "{project}", "--out", "x.vmd"], 1, "no generated dance"),
}


@pytest.mark.parametrize("case", list(CLI_CASES))
def test_export_cli_bad_input(tmp_path, case):
    from engine.formats.bvh import write_bvh

    write_bvh(tmp_path / "d.bvh", build_motion(MOVES[0]))
    (tmp_path / "v.vmd").write_bytes(b"garbage")
    (tmp_path / "p.furitsuke").write_text('{"format": "furitsuke-project", "schema_version": 2, "dance": {}}')
    args, code, words = CLI_CASES[case]
    args = [a.format(bvh="d.bvh", vmd="v.vmd", project="p.furitsuke") for a in args]
    r = _cli(*args, cwd=tmp_path)
    assert r.returncode == code, (r.stdout, r.stderr)
    assert words in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "Traceback" not in r.stderr


def test_library_import_refuses_a_bad_vmd_and_imports_the_good_ones(tmp_path, good):
    from engine.library.store import Library

    folder = tmp_path / "moves"
    folder.mkdir()
    (folder / "bad.vmd").write_bytes(good[:100])
    write_vmd(folder / "a.vmd", build_motion(MOVES[3]))
    write_vmd(folder / "B.VMD", build_motion(MOVES[4]))
    with Library.open(tmp_path / "lib.sqlite") as lib:
        report = lib.import_paths([folder])
        assert sorted(Path(p).name for p in report.imported) == ["B.VMD", "a.vmd"]
        (refused,) = report.refused
        assert refused[0].endswith("bad.vmd") and "truncated VMD" in refused[1]
        assert len(lib) > 0
