"""The documents a newcomer reads first must name code that exists and commands that work.

- every repository path (``engine/...``, ``app/...``, ``tests/...``, ``bench/...``, ``packaging/...``,
  ``docs/...``), every dotted ``engine.x.y`` name, every ``tests/x.py::test_name`` and every relative
  link in README*.md and docs/**/*.md exists (so a module moved or renamed cannot leave the docs
  pointing at nothing);
- the command lines they show use only sub-commands and options the command line has;
- the decision records follow their template and say nothing only this machine could reproduce;
- the old work diaries (docs/plans/) are gone and nothing points at them.
"""
import argparse
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted(ROOT.glob("README*.md")) + sorted((ROOT / "docs").rglob("*.md"))
DECISIONS = ROOT / "docs" / "decisions"

# Modules the docs describe ahead of their code, while the branch that adds them is being merged;
# empty on main. Whoever merges one removes its entry (test_pending_names_are_still_missing says when).
PENDING: set[str] = set()

_TOP = r"(?:engine|app|tests|bench|packaging|docs|tools)"
_PATH = re.compile(r"(?<![\w/.~$-])" + _TOP + r"/[\w/.-]*")
_DOTTED = re.compile(r"(?<![\w./])engine(?:\.[A-Za-z_]\w*)+")
_NODE = re.compile(r"(?<![\w/.])(tests/[\w/]+\.py)((?:::\w+)+)")
_LINK = re.compile(r"\]\(([^)\s]+)\)")
_PATTERN_NEXT = set("{<*[")  # engine/*.py, furitsuke_{ja,en}.ts, shaders/<name>.glsl: patterns, not paths


def _names(text: str):
    paths = set()
    for m in _PATH.finditer(text):
        if text[m.end():m.end() + 1] in _PATTERN_NEXT:
            continue
        paths.add(m.group(0).rstrip("."))
    dotted = {m.group(0) for m in _DOTTED.finditer(text)}
    return paths, dotted


def _path_exists(name: str) -> bool:
    return (ROOT / name).exists()


def _pending_module(dotted: str) -> bool:
    parts = dotted.split(".")
    return any("/".join(parts[:cut]) + ".py" in PENDING for cut in range(2, len(parts) + 1))


def _dotted_exists(name: str) -> bool:
    parts = name.split(".")
    for cut in range(len(parts), 0, -1):
        module = ".".join(parts[:cut])
        try:
            obj = importlib.import_module(module)
        except ModuleNotFoundError as err:
            if err.name and not module.startswith(err.name):
                raise  # the module exists but needs something missing: not a stale name
            continue
        for attr in parts[cut:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def stale_names(text: str) -> list[str]:
    paths, dotted = _names(text)
    bad = [p for p in sorted(paths) if p not in PENDING and not _path_exists(p)]
    bad += [d for d in sorted(dotted) if not _pending_module(d) and not _dotted_exists(d)]
    return bad


def stale_test_ids(text: str) -> list[str]:
    """``tests/x.py::test_name`` (or ``::Class::test``) whose file or function is not there."""
    bad = []
    for m in _NODE.finditer(text):
        path, names = ROOT / m.group(1), m.group(2).split("::")[1:]
        source = path.read_text(encoding="utf-8") if path.exists() else ""
        if not all(re.search(rf"^\s*(?:async )?(?:def|class) {re.escape(n)}\b", source, re.M) for n in names):
            bad.append(m.group(0))
    return bad


def stale_links(doc: Path, text: str) -> list[str]:
    bad = []
    for target in _LINK.findall(text):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue
        if not (doc.parent / target.split("#")[0]).exists():
            bad.append(target)
    return bad


def test_the_checker_finds_a_stale_path_and_a_stale_name_and_passes_real_ones():
    text = ("`engine/library/store.py`, `app/document.py`, `bench/bench_search.py` and "
            "`engine.search.session.SearchSession` exist; `engine/search.py`, `app/views/nosuch.py`, "
            "`engine.library.store.NoSuchThing`, `engine.nosuch.module` and `engine/nosuch/` do not. "
            "`engine/*.py` and `app/resources/i18n/furitsuke_{ja,en}.ts` are patterns, ../engine/x.py is "
            "elsewhere; `engine/project.py` and `engine.project.dance_from_project` are pending.")
    assert stale_names(text) == ["app/views/nosuch.py", "engine/nosuch/", "engine/search.py",
                                 "engine.library.store.NoSuchThing", "engine.nosuch.module"]


def test_the_test_id_and_link_checkers_find_what_is_not_there():
    text = ("`tests/test_docs.py::test_the_test_id_and_link_checkers_find_what_is_not_there`, "
            "`tests/test_docs.py::test_nosuch`, `tests/test_nosuch.py::test_x`; "
            "[ok](../README.md), [web](https://example.org/x), [here](#question), [gone](plans/x.md)")
    assert stale_test_ids(text) == ["tests/test_docs.py::test_nosuch", "tests/test_nosuch.py::test_x"]
    assert stale_links(ROOT / "docs" / "ARCHITECTURE.md", text) == ["plans/x.md"]


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_path_name_test_and_link_in_the_docs_exists(doc):
    text = doc.read_text(encoding="utf-8")
    where = doc.relative_to(ROOT)
    assert not stale_names(text), f"{where} names code that is not there: {stale_names(text)}"
    assert not stale_test_ids(text), f"{where} names tests that are not there: {stale_test_ids(text)}"
    assert not stale_links(doc, text), f"{where} links to files that are not there: {stale_links(doc, text)}"


def _module_names(module) -> set[str]:
    """What a module defines: its names and the attributes of the classes defined in it."""
    names = set(dir(module))
    for value in vars(module).values():
        if isinstance(value, type) and value.__module__ == module.__name__:
            names |= set(dir(value))
    return names


_NOT_CODE = {"exp", "log", "len", "max", "min", "Sim"}  # formulas written in code spans


def unknown_calls(markdown: str) -> list[str]:
    """Functions an ARCHITECTURE-style section ("#### `engine/x/y.py` — ...") says its module has, but which
    neither it nor a class of it nor any other module the section names defines.

    Only names written as calls at the start of a code span are read (`name(...)`, `Class.method(...)`);
    `instance.method(...)` (an instance the text names, such as `lib.` or `song.`) is not."""
    bad = []
    for section in re.split(r"\n(?=#{2,4} )", markdown):
        head = section.splitlines()[0] if section.startswith("#") else ""
        own = re.findall(r"`(engine/[\w/]+\.py)`", head.split("—")[0])
        if len(own) != 1 or own[0] in PENDING:
            continue
        modules = [importlib.import_module(own[0][:-3].replace("/", "."))]
        for other in sorted(set(re.findall(r"engine/[\w/]+\.py", section)) - set(own) - PENDING):
            modules.append(importlib.import_module(other[:-3].replace("/", ".")))
        defined = set().union(*(_module_names(m) for m in modules))
        for call in re.findall(r"`([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*)\(", section):
            first, *rest = call.split(".")
            if first in _NOT_CODE or (rest and first not in defined):
                continue
            obj = next((getattr(m, first) for m in modules if hasattr(m, first)), None)
            if obj is None:
                if first not in defined:
                    bad.append(f"{own[0]}: {call}")
                continue
            for attr in rest:
                if not hasattr(obj, attr):
                    bad.append(f"{own[0]}: {call}")
                    break
                obj = getattr(obj, attr)
    return bad


def test_the_call_checker_reads_sections():
    text = ("### `engine/library/store.py` — the store\n- `Library.open(path)`, `close()`, `lib.anything()`,\n"
            "  `Library.nosuch()`, `gone(x)`; `engine/hashing.py`: `file_sha256(path)`; `exp(−x)`.\n"
            "### `engine/motion/retarget.py` — retargeting\n- `retarget(m)`, `load_canonical(path)`\n")
    assert unknown_calls(text) == ["engine/library/store.py: Library.nosuch", "engine/library/store.py: gone",
                                   "engine/motion/retarget.py: load_canonical"]


@pytest.mark.parametrize("doc", ["docs/ARCHITECTURE.md"])
def test_every_function_a_module_section_names_is_in_that_module(doc):
    assert not unknown_calls((ROOT / doc).read_text(encoding="utf-8")), doc


def test_pending_names_are_still_missing():
    arrived = sorted(n for n in PENDING if _path_exists(n))
    assert not arrived, f"{arrived} exist now: remove them from PENDING in tests/test_docs.py"


# --- the command lines the docs show -------------------------------------------------------------------

def _commands() -> dict[str, set[str]]:
    from engine.cli import build_parser

    def children(p):
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                return action.choices
        return {}

    out = {}
    for name, sub in children(build_parser()).items():
        kids = children(sub)
        for full, p in ([(f"{name} {c}", cp) for c, cp in kids.items()] if kids else [(name, sub)]):
            out[full] = {flag for a in p._actions for flag in a.option_strings}
    return out


_SPAN = re.compile(r"`([^`\n]+)`")
_FLAG = re.compile(r"(?<![\w-])--[a-z][a-z-]*")


def wrong_flags(text: str, commands: dict[str, set[str]]) -> list[str]:
    """Options a README names for a sub-command that lacks them.

    A code span that starts with a sub-command (``furitsuke`` optional) must use only its options; in a
    paragraph (or table row, or fenced block line) that names exactly one sub-command, every option in a
    code span is read as that sub-command's."""
    by_length = sorted(commands, key=len, reverse=True)

    def command_at_start(span):
        words = span.removeprefix("furitsuke ").strip()
        return next((c for c in by_length if words == c or words.startswith(c + " ")), None)

    bad = []
    blocks = re.split(r"\n\s*\n|\n(?=\|)", text)
    for block in blocks:
        spans = _SPAN.findall(block)
        if block.lstrip().startswith("```"):
            spans = [line for line in block.splitlines() if line.strip().startswith("furitsuke ")]
        named = {c for s in spans if (c := command_at_start(s))}
        for span in spans:
            owner = command_at_start(span) or (next(iter(named)) if len(named) == 1 else None)
            if owner is None:
                continue
            bad += [f"{owner} {flag}" for flag in _FLAG.findall(span) if flag not in commands[owner]]
    return sorted(set(bad))


def test_the_flag_checker_reads_spans_and_paragraphs():
    commands = {"library import": {"--db", "--bpm"}, "export": {"--out", "--model"}}
    text = ("Use `furitsuke library import X --db L --model M`.\n\n"
            "`library import` reads VMD (your model with `--model`).\n\n"
            "`export` and `library import` share `--model` here, so nothing is read.\n\n"
            "```sh\nfuritsuke export a.bvh --out b.vmd --model m.pmx --units cm\n```")
    assert wrong_flags(text, commands) == ["export --units", "library import --model"]


def _command_texts(text: str) -> list[str]:
    """The code spans of a document, and the lines of its fenced blocks."""
    fenced = re.findall(r"^```[^\n]*\n(.*?)^```", text, re.M | re.S)
    rest = re.sub(r"^```[^\n]*\n.*?^```", "", text, flags=re.M | re.S)
    lines = [re.sub(r"(^|\s)#.*", "", line) for block in fenced for line in block.splitlines()]  # no comments
    return _SPAN.findall(rest) + lines


def unknown_commands(text: str, commands) -> list[str]:
    """``furitsuke WORD`` where WORD (a bare word, not a file) starts no sub-command."""
    firsts = {c.split()[0] for c in commands}
    found = (m.group(1) for t in _command_texts(text)
             for m in re.finditer(r"(?<![\w/.-])furitsuke ([a-z]+)(?![\w./-])", t))
    return sorted({w for w in found if w not in firsts})


def wrong_bench_flags(text: str) -> list[str]:
    """``python bench/x.py --flag``: the script must exist and define each option it is shown with."""
    bad = []
    for t in _command_texts(text):
        for m in re.finditer(r"python (bench/[\w]+\.py)([^`\n]*)", t):
            script = ROOT / m.group(1)
            source = script.read_text(encoding="utf-8") if script.exists() else ""
            if not source:
                bad.append(m.group(1))
            bad += [f"{m.group(1)} {f}" for f in _FLAG.findall(m.group(2)) if f'"{f}"' not in source]
    return sorted(set(bad))


def test_the_command_checkers_find_unknown_commands_and_bench_options():
    text = ("`furitsuke library import X`, `furitsuke nosuch --x`, `furitsuke dance.furitsuke` opens a file.\n\n"
            "```sh\nfuritsuke render a b\npython bench/bench_search.py --sizes 10 --nosuch 3\n"
            "python bench/bench_gone.py   # puts furitsuke on the PATH\n```\n")
    assert unknown_commands(text, {"library import": set(), "export": set()}) == ["nosuch", "render"]
    assert wrong_bench_flags(text) == ["bench/bench_gone.py", "bench/bench_search.py --nosuch"]


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_docs_show_only_commands_and_options_that_exist(doc):
    text = doc.read_text(encoding="utf-8")
    commands = _commands()
    assert not wrong_flags(text, commands), doc.relative_to(ROOT)
    assert not unknown_commands(text, commands), doc.relative_to(ROOT)
    assert not wrong_bench_flags(text), doc.relative_to(ROOT)


# --- the decision records -------------------------------------------------------------------------

RECORDS = sorted(DECISIONS.glob("[0-9][0-9][0-9]-*.md"))
SECTIONS = ("## Question", "## Decision", "## Figures", "## Cost")
_MACHINE = re.compile(r"/tmp/|/work/|/home/|\bload (average|avg)|\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b")


def test_every_record_is_in_the_index_and_numbered_once():
    index = (DECISIONS / "README.md").read_text(encoding="utf-8")
    numbers = [p.name[:3] for p in RECORDS]
    assert len(numbers) == len(set(numbers)) and numbers[0] == "000"
    missing = [p.name for p in RECORDS if f"({p.name})" not in index]
    assert not missing, f"docs/decisions/README.md does not list {missing}"


def record_problems(name: str, text: str) -> list[str]:
    """What keeps a decision record from being one: its title, its four sections (in order, once each,
    and no others), a command to reproduce its figures, and nothing only this machine has."""
    problems = []
    if not text.startswith(f"# {name[:3]} — "):
        problems.append(f"title is not '# {name[:3]} — ...'")
    headings = re.findall(r"^## .*$", text, re.M)
    if tuple(headings) != SECTIONS:
        problems.append(f"sections {headings}, not {list(SECTIONS)}")
    figures = text.split("## Figures")[-1].split("## Cost")[0]
    if not re.search(r"`[^`]*(python|furitsuke|pytest)[^`]*`|^    \S", figures, re.M):
        problems.append("no command in Figures")
    problems += [f"names {m.group(0)!r}" for m in _MACHINE.finditer(text)]
    if len(text.splitlines()) > 120:
        problems.append("longer than 120 lines: a diary, not a record")
    return problems


def test_the_record_checker_finds_a_diary():
    good = ("# 007 — A title\n\n## Question\nq\n\n## Decision\nd\n\n## Figures\n3 ms.\n\n"
            "    python bench/bench_search.py\n\n## Cost\nc\n")
    assert record_problems("007-a-title.md", good) == []
    diary = ("# 7 — A title\n\n## Question\n## Decision\nmeasured at load average 3 on a19fc53 in /tmp/x\n"
             "## Figures\n3 ms.\n## Cost\n## Left\n")
    assert record_problems("007-a-title.md", diary) == [
        "title is not '# 007 — ...'",
        "sections ['## Question', '## Decision', '## Figures', '## Cost', '## Left'], not "
        "['## Question', '## Decision', '## Figures', '## Cost']",
        "no command in Figures", "names 'load average'", "names 'a19fc53'", "names '/tmp/'"]


@pytest.mark.parametrize("record", RECORDS, ids=lambda p: p.name)
def test_a_record_follows_the_template_and_is_reproducible_elsewhere(record):
    problems = record_problems(record.name, record.read_text(encoding="utf-8"))
    assert not problems, f"{record.name}: {problems}"


def test_no_document_points_at_the_old_work_diaries():
    assert not (ROOT / "docs" / "plans").exists()
    for doc in DOCS:
        assert "docs/plans" not in doc.read_text(encoding="utf-8"), doc


def test_the_architecture_states_the_project_schema_the_code_writes():
    source = next(p for p in (ROOT / "engine" / "project.py", ROOT / "app" / "project_io.py") if p.exists())
    code = int(re.search(r"^SCHEMA_VERSION = (\d+)", source.read_text(encoding="utf-8"), re.M).group(1))
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text(encoding="utf-8")
    stated = [int(n) for n in re.findall(r"`SCHEMA_VERSION = (\d+)`|`schema_version` \((\d+) today\)", text)
              for n in n if n]
    assert stated and set(stated) == {code}, f"ARCHITECTURE.md says project schema {stated}, the code {code}"


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_document_names_what_only_one_machine_has(doc):
    found = [m.group(0) for m in _MACHINE.finditer(doc.read_text(encoding="utf-8"))]
    assert not found, f"{doc.relative_to(ROOT)} names temporary paths, commits or load averages: {found}"
