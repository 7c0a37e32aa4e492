"""The engine's messages: a stable code and params beside the English sentence,
and a Japanese sentence in the editor for every code (no Qt needed here).

The English stays what the command line prints; the editor's table
(``app/engine_text.py``) must cover every code the engine can raise, with no
placeholder its English template lacks, and a real bad file must come out as
a Japanese sentence with no English problem left in it.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from app import engine_text
from engine.formats.bvh import read_bvh
from engine.errors import InputError
from engine.messages import Message, format_text, placeholders

REPO = Path(__file__).resolve().parents[1]
# Where the engine (the project reader included) states problems for users;
# engine/cli/ speaks only to the command line and stays English.
SOURCES = sorted(p for p in (REPO / "engine").rglob("*.py")
                 if p.name != "messages.py" and p.parent.name not in ("cli", "experiments"))
ERRORS = {"InputError", "LibraryUnusable", "CannotWrite"}
JAPANESE = re.compile(r"[\u3040-\u30ff\u4e00-\u9fff]")


def _messages():
    """Every ``msg(code, template, ...)`` in the sources: {code: {templates}}."""
    found: dict[str, set[str]] = {}
    for path in SOURCES:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) in ("msg", "Message"):
                code, template = node.args[0], node.args[1]
                assert isinstance(code, ast.Constant) and isinstance(template, ast.Constant), (
                    f"{path.name}:{node.lineno}: a message's code and template must be literal strings")
                found.setdefault(code.value, set()).add(template.value)
    return found


MESSAGES = _messages()


def test_the_sources_state_messages():
    assert len(MESSAGES) > 150


@pytest.mark.parametrize("code", sorted(MESSAGES))
def test_every_code_has_one_english_template_and_a_japanese_sentence(code):
    (template,) = MESSAGES[code]  # one code, one sentence: a code is what the editor looks up
    ja = engine_text.JA.get(code)
    assert ja is not None, f"{code} has no Japanese sentence in app/engine_text.py"
    assert placeholders(ja) <= placeholders(template), f"{code}: Japanese uses {placeholders(ja) - placeholders(template)}"
    assert JAPANESE.search(ja) or not JAPANESE.search(format_text(template)), code


def test_the_table_has_no_code_the_sources_lost():
    assert set(engine_text.JA) - set(MESSAGES) == set()


def test_no_problem_is_stated_as_plain_text():
    """An error built from a string literal, an f-string or a sum of strings
    would reach a Japanese user in English."""
    bad = []
    for path in SOURCES:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Call) and getattr(node.func, "id", None) in ERRORS and len(node.args) >= 2
                    and isinstance(node.args[1], (ast.Constant, ast.JoinedStr, ast.BinOp))):
                bad.append(f"{path.name}:{node.lineno}")
    assert bad == []


def test_a_message_is_its_english_sentence_and_keeps_code_and_params():
    m = Message("bvh.truncated", "header says {frames} frames but the data has only {found} (file truncated?)",
                frames=120, found=7)
    assert m == "header says 120 frames but the data has only 7 (file truncated?)"
    assert (m.code, m.params) == ("bvh.truncated", {"frames": 120, "found": 7})
    err = InputError("/tmp/踊り.bvh", m)
    assert str(err) == "/tmp/踊り.bvh: header says 120 frames but the data has only 7 (file truncated?)"
    assert (err.code, err.params) == ("bvh.truncated", {"frames": 120, "found": 7})
    assert InputError(None, "said plainly").code == "other"


def test_arguments_are_filled_once():
    """A file name holding a placeholder is printed as it is, never filled again."""
    name = "{found} %1 {{x}}.bvh"
    m = Message("rebuild.source_changed", "{path}: changed since it was imported into the library "
                "(its new content is used)", path=name)
    assert m.startswith(name + ": changed")
    assert engine_text.text(m, "ja").startswith(name + ": ライブラリに")
    assert format_text("{a:.1f} s, {{literal}}, {missing}", a=2.25) == "2.2 s, {literal}, {missing}"


def test_a_message_without_its_params_is_refused():
    with pytest.raises(KeyError):
        Message("bvh.truncated", "header says {frames} frames", found=3)


def test_nested_messages_are_translated_too(tmp_path):
    wav = tmp_path / "壊れた曲.wav"
    wav.write_bytes(b"RIFF\x24\x00\x00\x00WAVEfmt \x10\x00\x00\x00" + b"\x01\x00\x00\x00" + b"\x00" * 12)
    from engine.music.audio import probe

    with pytest.raises(InputError) as info:
        probe(wav)
    err = info.value
    assert err.code == "audio.bad_wav"
    assert isinstance(err.params["why"], Message)
    ja = engine_text.error_text(err, "ja")
    assert ja.startswith(f"{wav}: デコードできません: WAV ファイルのようですが、")
    assert "header" not in ja and "channels" not in ja
    assert engine_text.error_text(err, "en") == str(err)


BAD_BVH = sorted((REPO / "tests" / "data" / "bad" / "bvh").glob("*.bvh"))


@pytest.mark.parametrize("path", BAD_BVH, ids=[p.name for p in BAD_BVH])
def test_every_refused_bad_bvh_reads_in_japanese(path):
    from engine.formats.takes import load_canonical_with_info

    try:
        load_canonical_with_info(path)
    except InputError as err:
        assert err.code != "other", f"{path.name}: {err}"
        ja = engine_text.error_text(err, "ja")
        problem = ja[len(str(path)) + 2:]
        assert JAPANESE.search(problem), ja
        assert "{" not in problem.replace("'{'", "") and not re.search(r"\b(is|the|not|a)\b", problem), ja
    else:  # repaired with a warning, or read as it is
        pass


def test_a_repaired_bvh_warns_with_a_code(tmp_path):
    """Warnings (what reading repaired) carry a code too."""
    path = tmp_path / "余分なフレーム.bvh"
    path.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xrotation Yrotation Zrotation\n"
                    " End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.033333\n"
                    "0 0 0\n1 1 1\n", encoding="utf-8")
    data = read_bvh(path)
    (warning,) = data.warnings
    assert warning.code == "bvh.more_frames"
    assert engine_text.text(warning, "ja") == f"{path}: ヘッダーには 1 フレームとありますが、ファイルには 2 フレームあります。2 フレームすべてを読み込みました"
