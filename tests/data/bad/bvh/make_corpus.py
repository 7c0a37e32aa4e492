"""The corpus of bad BVH files for ``tests/test_robust_bvh.py``, written by this script.

    python tests/data/bad/bvh/make_corpus.py            # (re)write the *.bvh files next to it
    python tests/data/bad/bvh/make_corpus.py --big DIR  # also the large cases, into DIR

Every file is made here from :func:`base`, a small valid humanoid take
written out by hand (canonical joint names, centimetres, 12 frames at 30 fps),
so the corpus is reproducible and nothing in it is copied from elsewhere. The
tests check that the committed files are byte for byte what this script
writes, and which answer each one gets (``EXPECT`` in the test file).

``CASES`` are small (a few kB) and committed; ``BIG`` (hierarchies 5,000 and
100,000 joints deep, megabyte lines, a small file that would need gigabytes)
are made by the tests in a temporary folder instead.
"""
from __future__ import annotations

import math
import random
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

# (name, parent, offset in cm). Leaves get an End Site.
SKELETON = [
    ("Hips", None, (0.0, 0.0, 0.0)),
    ("Spine", "Hips", (0.0, 10.0, 0.0)),
    ("Chest", "Spine", (0.0, 15.0, 0.0)),
    ("Neck", "Chest", (0.0, 22.0, 0.0)),
    ("Head", "Neck", (0.0, 10.0, 0.0)),
    ("LeftShoulder", "Chest", (3.0, 17.0, 0.0)),
    ("LeftArm", "LeftShoulder", (15.0, 0.0, 0.0)),
    ("LeftForeArm", "LeftArm", (28.0, 0.0, 0.0)),
    ("LeftHand", "LeftForeArm", (25.0, 0.0, 0.0)),
    ("RightShoulder", "Chest", (-3.0, 17.0, 0.0)),
    ("RightArm", "RightShoulder", (-15.0, 0.0, 0.0)),
    ("RightForeArm", "RightArm", (-28.0, 0.0, 0.0)),
    ("RightHand", "RightForeArm", (-25.0, 0.0, 0.0)),
    ("LeftUpLeg", "Hips", (9.0, -5.0, 0.0)),
    ("LeftLeg", "LeftUpLeg", (0.0, -42.0, 0.0)),
    ("LeftFoot", "LeftLeg", (0.0, -41.0, 0.0)),
    ("LeftToeBase", "LeftFoot", (0.0, -5.0, 13.0)),
    ("RightUpLeg", "Hips", (-9.0, -5.0, 0.0)),
    ("RightLeg", "RightUpLeg", (0.0, -42.0, 0.0)),
    ("RightFoot", "RightLeg", (0.0, -41.0, 0.0)),
    ("RightToeBase", "RightFoot", (0.0, -5.0, 13.0)),
]
END_SITES = {"Head": (0.0, 18.0, 0.0), "LeftHand": (18.0, 0.0, 0.0), "RightHand": (-18.0, 0.0, 0.0),
             "LeftToeBase": (0.0, 0.0, 6.0), "RightToeBase": (0.0, 0.0, 6.0)}
ROOT_CHANNELS = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
JOINT_CHANNELS = "CHANNELS 3 Zrotation Xrotation Yrotation"
N_FRAMES = 12
N_CH = 6 + 3 * (len(SKELETON) - 1)  # 66 values per frame


def hierarchy(names=None, offsets=None, channels=None, extra_children=None) -> list[str]:
    """The HIERARCHY lines of the base skeleton, optionally renamed / re-offset / re-channelled.

    ``extra_children``: joint name -> list of ready-made lines inserted inside its block.
    """
    names = names or {}
    offsets = offsets or {}
    channels = channels or {}
    extra_children = extra_children or {}
    kids = {n: [c for c, p, _ in SKELETON if p == n] for n, _, _ in SKELETON}
    out = ["HIERARCHY"]

    def emit(name, depth):
        ind = "  " * depth
        off = offsets.get(name, dict((n, o) for n, _, o in SKELETON)[name])
        kind = "ROOT" if depth == 0 else "JOINT"
        out.append(f"{ind}{kind} {names.get(name, name)}")
        out.append(f"{ind}{{")
        out.append(f"{ind}  OFFSET {' '.join(_num(v) for v in off)}")
        out.append(f"{ind}  {channels.get(name, ROOT_CHANNELS if depth == 0 else JOINT_CHANNELS)}")
        for c in kids[name]:
            emit(c, depth + 1)
        out.extend(f"{ind}  {line}" for line in extra_children.get(name, []))
        if name in END_SITES:
            out.extend([f"{ind}  End Site", f"{ind}  {{",
                        f"{ind}    OFFSET {' '.join(_num(v) for v in END_SITES[name])}", f"{ind}  }}"])
        out.append(f"{ind}}}")

    emit("Hips", 0)
    return out


def _num(v: float) -> str:
    return f"{v:.4f}" if abs(v) < 1e15 else f"{v:g}"  # nan, inf and 1e+308 as exporters write them


def frame_values(f: int) -> list[float]:
    """The 66 channel values of frame ``f``: a small sway, arm swing and knee bend."""
    t = f / 30.0
    s = math.sin(2 * math.pi * 2.0 * t)
    vals = [2.0 * math.sin(t), 95.0 - 2.0 * abs(s), 0.5 * t, 5.0 * s, 0.0, 10.0 * t]
    for name, _, _ in SKELETON[1:]:
        z = x = y = 0.0
        if name.endswith("Arm") and "Fore" not in name:
            z = (-1 if name.startswith("Left") else 1) * (60.0 - 20.0 * s)
        elif "ForeArm" in name:
            y = 20.0 * s
        elif name.endswith("Leg") and "Up" not in name:
            x = 10.0 + 10.0 * s
        elif "UpLeg" in name:
            x = -5.0 - 5.0 * s
        elif name in ("Spine", "Chest", "Neck"):
            x = 2.0 * s
        vals += [z, x, y]
    return vals


def motion_lines(n: int = N_FRAMES, first: int = 0) -> list[str]:
    return [" ".join(_num(v) for v in frame_values(f)) for f in range(first, first + n)]


def base(n_frames: int = N_FRAMES, frames_line: str | None = None, time_line: str = "Frame Time: 0.0333333",
         header: list[str] | None = None, rows: list[str] | None = None, newline: str = "\n") -> str:
    """The whole valid take as text (every part replaceable)."""
    lines = (header or hierarchy()) + ["MOTION", frames_line or f"Frames: {n_frames}", time_line]
    lines += motion_lines(n_frames) if rows is None else rows
    return newline.join(lines) + newline


def _bytes(text: str, encoding: str = "utf-8") -> bytes:
    return text.encode(encoding)


def _cut_at(text: str, frac: float) -> str:
    return text[: int(len(text) * frac)]


def _header_len() -> int:
    return len("\n".join(hierarchy())) + 1


def _rows_with(edit) -> str:
    rows = motion_lines()
    edit(rows)
    return base(rows=rows)


def _noise(n: int, seed: int) -> bytes:
    return random.Random(seed).randbytes(n)


CASES: dict[str, bytes] = {}


def _case(name: str, data):
    CASES[name] = data if isinstance(data, bytes) else _bytes(data)


# --- files that are not BVH at all -----------------------------------------
_case("empty.bvh", b"")
_case("whitespace_only.bvh", b"  \n\t\n   \r\n\n")
_case("binary_garbage.bvh", _noise(4096, 1))
_case("binary_garbage_with_motion.bvh", _noise(1500, 2) + b"\nMOTION\nFrames: 3\nFrame Time: 0.1\n" + _noise(500, 3))
_case("text_not_bvh.bvh", "This is not a motion file.\nIt has words,\nno HIERARCHY and no MOTION.\n")
# --- truncation -------------------------------------------------------------
_case("truncated_mid_header.bvh", _cut_at(base(), 0.4 * _header_len() / len(base())))
_case("truncated_mid_header_line.bvh", base()[: base().index("OFFSET 0.0000 -42.0000") + 12])
_case("truncated_after_motion.bvh", "\n".join(hierarchy()) + "\nMOTION\n")
_case("truncated_after_frames.bvh", "\n".join(hierarchy()) + "\nMOTION\nFrames: 12\n")
_case("truncated_after_frame_time.bvh", "\n".join(hierarchy()) + "\nMOTION\nFrames: 12\nFrame Time: 0.0333333\n")
_case("truncated_mid_motion.bvh", "\n".join(base().split("\n")[: len(hierarchy()) + 3 + 5]) + "\n")
_case("truncated_mid_last_line.bvh", base()[: base().rindex("\n", 0, len(base()) - 1) + 200])
_case("truncated_mid_number.bvh", base().rstrip("\n")[:-3].rstrip(".0123456789") + "-")
# --- the frame count and the data disagree ----------------------------------
_case("frames_more_than_data.bvh", base(frames_line="Frames: 20"))
_case("frames_fewer_than_data.bvh", base(frames_line="Frames: 8"))
_case("frames_zero_with_data.bvh", base(frames_line="Frames: 0"))
_case("frames_1e9.bvh", base(frames_line="Frames: 1000000000"))
_case("frames_1e12.bvh", base(frames_line="Frames: 1000000000000"))
_case("frames_1e400.bvh", base(frames_line="Frames: 1e400"))
_case("frames_negative.bvh", base(frames_line="Frames: -12"))
_case("frames_not_whole.bvh", base(frames_line="Frames: 12.5"))
_case("frames_nan.bvh", base(frames_line="Frames: nan"))
_case("frames_not_a_number.bvh", base(frames_line="Frames: twelve"))
_case("zero_frames.bvh", base(frames_line="Frames: 0", rows=[]))
_case("frame_time_missing.bvh", "\n".join(hierarchy()) + "\nMOTION\nFrames: 12\n" + "\n".join(motion_lines()) + "\n")
# --- wrong number of values on a line ---------------------------------------
_case("line_too_many_values.bvh", _rows_with(lambda r: r.__setitem__(4, r[4] + " 1.0000")))
_case("line_too_few_values.bvh", _rows_with(lambda r: r.__setitem__(4, r[4].rsplit(" ", 1)[0])))
_case("lines_compensating.bvh", _rows_with(lambda r: (r.__setitem__(3, r[3] + " 1.0000"),
                                                       r.__setitem__(6, r[6].rsplit(" ", 1)[0]))))
_case("two_frames_on_one_line.bvh", _rows_with(lambda r: r.__setitem__(slice(2, 4), [r[2] + " " + r[3]])))
_case("frame_split_over_two_lines.bvh", _rows_with(
    lambda r: r.__setitem__(slice(5, 6), [" ".join(r[5].split()[:30]), " ".join(r[5].split()[30:])])))
_case("trailing_garbage_after_data.bvh", base() + "thank you for using our exporter\n")
_case("random_bytes_after_header.bvh", _bytes("\n".join(hierarchy()) + "\nMOTION\nFrames: 12\nFrame Time: 0.0333333\n")
      + _noise(3000, 4))
_case("null_bytes_in_motion.bvh", _rows_with(lambda r: r.__setitem__(7, r[7].replace(" ", " \0", 1))))
_case("comma_decimals.bvh", _rows_with(lambda r: r.__setitem__(2, r[2].replace(".", ","))))
# --- non-finite and absurd numbers ------------------------------------------
_case("nan_in_motion.bvh", _rows_with(lambda r: r.__setitem__(3, r[3].replace("0.0000", "nan", 1))))
_case("inf_in_motion.bvh", _rows_with(lambda r: r.__setitem__(3, r[3].replace("0.0000", "inf", 1))))
_case("minus_inf_in_motion.bvh", _rows_with(lambda r: r.__setitem__(3, r[3].replace("0.0000", "-Infinity", 1))))
_case("msvc_ind_in_motion.bvh", _rows_with(lambda r: r.__setitem__(3, r[3].replace("0.0000", "-1.#IND", 1))))
_case("huge_rotation_1e308.bvh", _rows_with(lambda r: r.__setitem__(3, r[3].replace("0.0000", "1e308", 1))))
_case("huge_position_1e308.bvh", _rows_with(lambda r: r.__setitem__(3, "1e308" + r[3][r[3].index(" "):])))
_case("overflow_1e999_in_motion.bvh", _rows_with(lambda r: r.__setitem__(3, r[3].replace("0.0000", "1e999", 1))))
_case("offset_1e308.bvh", base(header=hierarchy(offsets={"LeftLeg": (0.0, -1e308, 0.0)})))
_case("offset_nan.bvh", base(header=hierarchy(offsets={"LeftLeg": (0.0, float("nan"), 0.0)})))
_case("offset_inf.bvh", base(header=hierarchy(offsets={"LeftLeg": (0.0, float("-inf"), 0.0)})))
_case("end_site_1e308.bvh", base().replace("OFFSET 0.0000 18.0000 0.0000", "OFFSET 0 1e308 0", 1))
_case("large_but_plausible_offsets.bvh", base(header=hierarchy(offsets={"Hips": (1e6, 0.0, -1e6)})))
# --- Frame Time -------------------------------------------------------------
for _name, _value in (("zero", "0"), ("negative", "-0.0333333"), ("nan", "nan"), ("inf", "inf"),
                      ("1e9", "1e9"), ("1e-9", "1e-9"), ("not_a_number", "fast")):
    _case(f"frame_time_{_name}.bvh", base(time_line=f"Frame Time: {_value}"))
# --- CHANNELS ---------------------------------------------------------------
_case("unknown_channel.bvh", base(header=hierarchy(channels={"LeftArm": "CHANNELS 3 Zrotation Wrotation Yrotation"})))
_case("channel_names_lowercase.bvh", base(header=hierarchy(channels={
    "LeftArm": "CHANNELS 3 zrotation XROTATION yRotation"})))
_case("channel_listed_twice.bvh", base(header=hierarchy(channels={"LeftArm": "CHANNELS 3 Zrotation Zrotation Yrotation"})))
_case("channels_count_mismatch.bvh", base(header=hierarchy(channels={"LeftArm": "CHANNELS 4 Zrotation Xrotation Yrotation"})))
_case("channels_count_huge.bvh", base(header=hierarchy(channels={
    "LeftArm": "CHANNELS 1000000000 Zrotation Xrotation Yrotation"})))
_case("channels_count_negative.bvh", base(header=hierarchy(channels={"LeftArm": "CHANNELS -3 Zrotation Xrotation Yrotation"})))
_case("channels_count_not_a_number.bvh", base(header=hierarchy(channels={"LeftArm": "CHANNELS three Zrotation Xrotation Yrotation"})))
_case("channels_count_zero.bvh", base(header=hierarchy(channels={"Spine": "CHANNELS 0"}),
                                      rows=[" ".join(r.split()[:6] + r.split()[9:]) for r in motion_lines()]))
_case("no_channels_at_all_1e9_frames.bvh", base(
    header=hierarchy(channels={n: "CHANNELS 0" for n, _, _ in SKELETON}), frames_line="Frames: 1000000000", rows=[]))
# --- hierarchy structure ------------------------------------------------------
_case("joint_without_block.bvh", base(header=hierarchy(extra_children={"LeftHand": ["JOINT LeftFinger"]})))
_case("brace_closes_nothing.bvh", base(header=hierarchy() + ["}"]))
_case("braces_unbalanced.bvh", base(header=hierarchy()[:-1]))
_case("second_root.bvh", base(header=hierarchy() + ["ROOT Other", "{", "  OFFSET 0 0 0", "}"]))
_case("joint_inside_end_site.bvh", base().replace("    OFFSET 0.0000 18.0000 0.0000\n",
                                                   "    OFFSET 0.0000 18.0000 0.0000\n    JOINT Hat\n", 1))
_case("unexpected_keyword.bvh", base(header=hierarchy(extra_children={"Head": ["COLOUR red"]})))
_case("duplicate_joint_names.bvh", base(header=hierarchy(extra_children={
    "LeftHand": ["JOINT LeftHand", "{", "  OFFSET 5.0000 0.0000 0.0000", "  CHANNELS 0",
                 "  End Site", "  {", "    OFFSET 3.0000 0.0000 0.0000", "  }", "}"],
    "RightHand": ["JOINT Finger", "{", "  OFFSET -5 0 0", "  CHANNELS 0", "}",
                  "JOINT Finger", "{", "  OFFSET -5 1 0", "  CHANNELS 0", "}"]})))
_case("all_joints_same_name.bvh", base(header=hierarchy(names={n: "Bone" for n, _, _ in SKELETON})))
_case("no_key_joints.bvh", base(header=hierarchy(names={n: f"bone{i:02d}" for i, (n, _, _) in enumerate(SKELETON)})))
_case("very_long_joint_name.bvh", base(header=hierarchy(extra_children={
    "Head": ["JOINT " + "Ponytail" * 4000, "{", "  OFFSET 0 5 -5", "  CHANNELS 0", "}"]})))
# --- text encodings and line ends -------------------------------------------
_JA = {"Hips": "下半身", "Spine": "上半身", "Chest": "上半身2", "Neck": "首", "Head": "頭",
       "LeftShoulder": "左肩", "LeftArm": "左腕", "LeftForeArm": "左ひじ", "LeftHand": "左手首",
       "RightShoulder": "右肩", "RightArm": "右腕", "RightForeArm": "右ひじ", "RightHand": "右手首",
       "LeftUpLeg": "左足", "LeftLeg": "左ひざ", "LeftFoot": "左足首", "LeftToeBase": "左つま先",
       "RightUpLeg": "右足", "RightLeg": "右ひざ", "RightFoot": "右足首", "RightToeBase": "右つま先"}
_case("names_shift_jis.bvh", _bytes(base(header=hierarchy(names=_JA)), "cp932"))
_case("names_utf8_bom.bvh", b"\xef\xbb\xbf" + _bytes(base(header=hierarchy(names=_JA))))
_case("names_utf16.bvh", _bytes(base(header=hierarchy(names=_JA)), "utf-16"))
_EXTRA = {"Head": ["JOINT Queue_de_cheval_\u00ff\u00e9", "{", "  OFFSET 0 5 -5", "  CHANNELS 0", "}"]}
_case("names_latin1.bvh", _bytes(base(header=hierarchy(extra_children=_EXTRA)), "latin-1"))
_case("names_invalid_bytes.bvh", base(header=hierarchy(extra_children={
    "Head": ["JOINT Hair_@@@", "{", "  OFFSET 0 5 -5", "  CHANNELS 0", "}"]})).encode().replace(b"@@@", b"\xff\x81\x8d\x90"))
_case("line_ends_crlf.bvh", base(newline="\r\n"))
_case("line_ends_cr_only.bvh", base(newline="\r"))


# --- big cases: made by the tests in a temporary folder -----------------------
def deep_chain(depth: int) -> bytes:
    """A bare chain ``depth`` joints deep (root channels only, 2 frames): parse, FK and write."""
    head = ["HIERARCHY", "ROOT r{", "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
            "OFFSET 0 0 0"]
    body = "JOINT j{\nOFFSET 0 1 0\n" * (depth - 1)
    tail = "}" * depth + "\nMOTION\nFrames: 2\nFrame Time: 0.0333333\n0 0 0 0 0 0\n1 2 3 10 20 30\n"
    return ("\n".join(head) + "\n" + body + tail).encode()


def deep_wrist_chain(depth: int) -> bytes:
    """The base humanoid with a chain ``depth`` joints deep and of zero length under its left
    hand (what retargeting walks to find the knuckles)."""
    chain = ["JOINT Bead{\nCHANNELS 0"] * depth + ["}" * depth]
    return _bytes(base(header=hierarchy(extra_children={"LeftHand": chain})))


def deep_spine(depth: int) -> bytes:
    """The base humanoid with ``depth`` extra spine joints between Spine and Chest."""
    lines = hierarchy()
    at = next(i for i, l in enumerate(lines) if l.strip() == "JOINT Chest")
    depth_of_braces, close = 0, at
    for close in range(at + 1, len(lines)):  # the line that closes Chest's block
        depth_of_braces += lines[close].count("{") - lines[close].count("}")
        if depth_of_braces == 0 and "}" in lines[close]:
            break
    vertebrae = ["JOINT Vertebra{", "OFFSET 0 0.001 0", "CHANNELS 0"] * depth
    lines = lines[:at] + vertebrae + lines[at:close + 1] + ["}" * depth] + lines[close + 1:]
    return _bytes(base(header=lines))


def amplification(n_joints: int = 10_000, n_frames: int = 10_000) -> bytes:
    """~140 kB that would take frames x joints = 10^8 rotations (gigabytes) to hold."""
    head = "HIERARCHY\nROOT r{\nCHANNELS 1 Zrotation\n" + "JOINT j{\n" * (n_joints - 1) + "}" * n_joints
    return (head + f"\nMOTION\nFrames: {n_frames}\nFrame Time: 0.0333333\n" + "0\n" * n_frames).encode()


def too_many_joints(n_joints: int = 200_001) -> bytes:
    """2.2 MB of joints side by side: a hierarchy no skeleton has, whose Python objects would take
    ~300 bytes per joint (a 1 GiB file of them, tens of gigabytes)."""
    head = "HIERARCHY\nROOT r{\nCHANNELS 1 Zrotation\n" + "JOINT j{\n}\n" * (n_joints - 1) + "}"
    return (head + "\nMOTION\nFrames: 1\nFrame Time: 0.0333333\n0\n").encode()


def long_name(n_bytes: int = 5_000_000) -> bytes:
    return _bytes(base(header=hierarchy(extra_children={
        "Head": ["JOINT " + "x" * n_bytes, "{", "  OFFSET 0 5 -5", "  CHANNELS 0", "}"]})))


def long_motion_line(n_values: int = 300_000) -> bytes:
    """A motion line 300,000 values (1.2 MB) long; the hierarchy declares 66."""
    return _bytes(base(rows=motion_lines(3) + [" ".join(["1.5"] * n_values)] + motion_lines(8)))


def long_garbage_line(n_bytes: int = 5_000_000) -> bytes:
    return _bytes(base(rows=motion_lines(3) + ["x" * n_bytes] + motion_lines(8)))


BIG = {
    "deep_chain_5000.bvh": lambda: deep_chain(5_000),
    "deep_wrist_chain_5000.bvh": lambda: deep_wrist_chain(5_000),
    "deep_wrist_chain_100000.bvh": lambda: deep_wrist_chain(100_000),
    "deep_spine_5000.bvh": lambda: deep_spine(5_000),
    "amplification.bvh": amplification,
    "too_many_joints.bvh": too_many_joints,
    "long_joint_name.bvh": long_name,
    "long_motion_line.bvh": long_motion_line,
    "long_garbage_line.bvh": long_garbage_line,
}


def write(folder: Path, cases: dict) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name, data in cases.items():
        p = folder / name
        p.write_bytes(data() if callable(data) else data)
        out.append(p)
    return out


def main(argv) -> int:
    for old in HERE.glob("*.bvh"):
        if old.name not in CASES:
            old.unlink()
    write(HERE, CASES)
    print(f"wrote {len(CASES)} files to {HERE}")
    if len(argv) == 2 and argv[0] == "--big":
        write(Path(argv[1]), BIG)
        print(f"wrote {len(BIG)} big files to {argv[1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
