"""Project files: the one reader and writer of ``*.furitsuke``, and the dance a project keeps.

The editor, its recovery file and every command read a project here, and
rebuild its dance here (``dance_from_project``), so they cannot drift apart.

A project file is a JSON object with ``format: "furitsuke-project"`` and an
integer ``schema_version``. Older versions are brought up to date by the
ordered chain in ``_MIGRATIONS`` (one function per step, ``n -> n + 1``); a
newer version than this program knows is refused with a message saying so.
``validate`` then checks the shape of every field the editor reads (types,
ranges, sizes) in this one place, so the model never sees a wrong type; a
damaged file is refused with an ``InputError`` and never written to.
Nothing here is pickled: a user's file is only ever parsed as JSON. Files are
written through ``engine.atomic.replacing`` (a temporary file beside the target,
flushed to disk, then renamed over it).

Schema 4 holds a group: ``dancers`` (1 to ``MAX_DANCERS``, in timeline order,
index 0 the default leader), each with its ``name``, ``colour`` and its own
``bars``, ``sessions`` and ``dance`` (what schema 3 kept at the top level), and
the ``group`` settings (modes over bars, formations, contacts; ``{}`` =
defaults). The song, library, grid and settings are shared. Readers that work
on one dancer take ``dancer_document(d, i)``, a schema-3-shaped view of it.

The dance is derived data: the file keeps the assignments it was made of
(``dance.assignments``, one move id per bar) and its frame rate; the motion is
rendered again from them on the song as the project's beat grid lays it out
(its overrides, then its beat-by-beat edits) with the project's music weight.
"""
from __future__ import annotations

import contextlib
import copy
import json
import os
from pathlib import Path

from engine.atomic import replacing
from engine.errors import InputError
from engine.group import DANCER_COLOURS, MAX_DANCERS  # noqa: F401  (the project's dancers, re-exported)
from engine.messages import msg
from engine.music.beat_grid import apply_grid, check_edits
from engine.project_group import check_group
from engine.search.mark_columns import check_parts, parts_to_json
from engine.shape import ShapeError as _Bad, is_int as _is_int, is_number as _is_number, kind as _kind, \
    number as _number, obj as _obj, short as _short

FORMAT = "furitsuke-project"
SCHEMA_VERSION = 4
SUFFIX = ".furitsuke"


def _v1_to_v2(d: dict) -> dict:
    """Version 1 kept per-bar state in parallel lists (``assignments``,
    ``locked``, ``origins``); version 2 keeps one object per bar."""
    assignments = d.pop("assignments", []) or []
    locked = d.pop("locked", []) or []
    origins = d.pop("origins", []) or []
    for name, value in (("assignments", assignments), ("locked", locked), ("origins", origins)):
        if not isinstance(value, list):
            raise ValueError(f"'{name}' must be a list, not {_kind(value)}")
    bars = []
    for i, seg in enumerate(assignments):
        bars.append(
            {
                "segment": seg,
                "locked": bool(locked[i]) if i < len(locked) else False,
                "origin": origins[i] if i < len(origins) else ("user" if seg is not None else None),
            }
        )
    d["bars"] = bars
    return d


def _v2_to_v3(d: dict) -> dict:
    """Version 3 adds "Not like this" marks (``bad`` in each bar's search entry)
    and the search settings ``similarity`` and ``focus``. A version-2 search
    session (search-state schema 1) goes on as the paper's Eros and focus,
    which made it (``SearchSession.from_json``); new searches use the settings,
    whose defaults are the product's."""
    sessions = d.get("sessions")
    if isinstance(sessions, dict):
        d["sessions"] = {k: (dict(v, bad=[]) if isinstance(v, dict) else v) for k, v in sessions.items()}
    return d


# A new dancer's colour: the first of DANCER_COLOURS no other dancer has; at most MAX_DANCERS
# (both engine.group's, the one place they are written).
MAX_NAME = 40


def default_dancer_name(i: int) -> str:
    """The name a dancer gets when nobody named it: "Dancer 1" for index 0."""
    return f"Dancer {i + 1}"


def _v3_to_v4(d: dict) -> dict:
    """Version 4 holds a group: the one body of version 3 (its top-level
    ``bars``, ``sessions`` and ``dance``) becomes the first dancer, with the
    default name and the first colour, and the group settings are the defaults."""
    dancer = {"name": default_dancer_name(0), "colour": DANCER_COLOURS[0]}
    for key in ("bars", "sessions", "dance"):
        if key in d:
            dancer[key] = d.pop(key)
    d["dancers"] = [dancer]
    d["group"] = {}
    return d


# schema_version n -> the function that turns an n document into an n + 1 one.
_MIGRATIONS = {1: _v1_to_v2, 2: _v2_to_v3, 3: _v3_to_v4}


def migrate(d: dict, path=None) -> dict:
    """Bring a parsed project document up to ``SCHEMA_VERSION`` (raises InputError)."""
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise InputError(path, msg("project.not_project", "not a Furitsuke project (missing format "
                                   "\"furitsuke-project\")"))
    version = d.get("schema_version")
    if not _is_int(version) or version < 1:
        raise InputError(path, msg("project.bad_version", "project has an invalid schema_version {version}",
                                   version=_short(version)))
    if version > SCHEMA_VERSION:
        raise InputError(
            path,
            msg("project.newer", "project was written by a newer Furitsuke (schema version {version}; this "
                "version reads up to {ours}). Please update Furitsuke.", version=_short(version), ours=SCHEMA_VERSION),
        )
    d = dict(d)
    while version < SCHEMA_VERSION:
        try:
            d = _MIGRATIONS[version](d)
        except (TypeError, ValueError, AttributeError) as err:
            raise InputError(path, msg("project.migration", "the project is damaged (version {version} data: "
                                       "{error})", version=version, error=err)) from None
        version += 1
        d["schema_version"] = version
    return d


# ---------------------------------------------------------------------- shape
# Everything the editor reads from a project document is checked here, once,
# so the model never sees a wrong type, a NaN or an absurd number.
MAX_PROJECT_BYTES = 256 * 1024 * 1024
MAX_BARS = 100_000  # a 30-minute song at 60 BPM has 450
MAX_ID = 2 ** 53  # the largest integer JSON readers agree on
MAX_PATH = 4096
SESSION_FORMAT = "furitsuke-search-session"


def _id(v, where: str) -> int:
    if not _is_int(v) or not 0 <= v <= MAX_ID:
        raise _Bad(f"{where} must be a move id (a whole number from 0), not {_short(v)}")
    return int(v)


def _ids(v, where: str, limit: int = MAX_BARS) -> list[int]:
    if not isinstance(v, list):
        raise _Bad(f"{where} must be a list of move ids, not {_kind(v)}")
    if len(v) > limit:
        raise _Bad(f"{where} has {len(v)} entries (at most {limit})")
    return [_id(x, f"{where} entry {i + 1}") for i, x in enumerate(v)]


def _text(v, where: str, optional: bool = False):
    if v is None and optional:
        return None
    if not isinstance(v, str) or (not v and not optional):
        raise _Bad(f"{where} must be a file path (text), not {_short(v)}")
    if "\x00" in v or len(v) > MAX_PATH:
        raise _Bad(f"{where} is not a usable file path")
    return v or None


def _file_ref(v, what: str):
    if v is None:
        return None
    v = _obj(v, f"the {what} entry")
    out = {"path": _text(v.get("path"), f"the {what} path"),
           "abs_path": _text(v.get("abs_path"), f"the {what} abs_path", optional=True)}
    if what == "song":
        sha = v.get("sha256")
        if sha is not None and not (isinstance(sha, str) and len(sha) <= 128):
            raise _Bad(f"the song's sha256 must be text, not {_short(sha)}")
        out["sha256"] = sha
    return out


def _grid(v) -> dict:
    v = {} if v is None else _obj(v, "the beat grid")
    bpm, fd = v.get("bpm"), v.get("first_downbeat")
    out = {"bpm": None if bpm is None else _number(bpm, "the grid's bpm", 20.0, 400.0),
           "first_downbeat": None if fd is None else _number(fd, "the grid's first_downbeat", 0.0, 86400.0)}
    if v.get("edits"):  # beat-by-beat edits (engine.music.beat_grid); absent in older projects
        try:
            out["edits"] = check_edits(v["edits"])
        except ValueError as err:
            raise _Bad(f"the beat grid's edits: {err}") from None
    return out


def _settings(v) -> dict:
    v = {} if v is None else _obj(v, "the settings")
    out = {}
    if v.get("rho") is not None:
        out["rho"] = _number(v["rho"], "the setting rho", 0.0, 1.0)
    if v.get("music_weight") is not None:
        out["music_weight"] = _number(v["music_weight"], "the setting music_weight", 0.0, 1000.0)
    if v.get("fps") is not None:
        fps = _number(v["fps"], "the setting fps", 1, 240)
        if fps != int(fps):
            raise _Bad(f"the setting fps must be a whole number, not {_short(v['fps'])}")
        out["fps"] = int(fps)
    from engine.search.session import FOCUSES
    from engine.search.similarity import MEASURES

    for key, allowed in (("similarity", MEASURES), ("focus", tuple(FOCUSES))):
        if v.get(key) is not None:
            if v[key] not in allowed:
                raise _Bad(f"the setting {key} must be one of {', '.join(allowed)}, not {_short(v[key])}")
            out[key] = v[key]
    return out


def _bars(v) -> list[dict]:
    if v is None:
        return []
    if not isinstance(v, list):
        raise _Bad(f"'bars' must be a list, not {_kind(v)}")
    if len(v) > MAX_BARS:
        raise _Bad(f"it has {len(v)} bars (at most {MAX_BARS})")
    out = []
    for i, b in enumerate(v):
        where = f"bar {i + 1}"
        b = _obj(b, where)
        seg = b.get("segment")
        seg = None if seg is None else _id(seg, f"{where}'s segment")
        locked = b.get("locked", False)
        if not isinstance(locked, bool):
            raise _Bad(f"{where}'s 'locked' must be true or false, not {_short(locked)}")
        origin = b.get("origin", "user" if seg is not None else None)
        if origin not in (None, "user", "generated"):
            raise _Bad(f"{where}'s origin must be \"user\", \"generated\" or null, not {_short(origin)}")
        if seg is None:  # repair: an empty bar has no lock and no origin
            locked, origin = False, None
        out.append({"segment": seg, "locked": locked, "origin": origin})
    return out


def _session(v, where: str) -> dict:
    v = _obj(v, where)
    if v.get("format") != SESSION_FORMAT:
        raise _Bad(f"{where} is not a search session")
    for key in ("shown", "good", "bad", "page", "exclude"):
        if key in v:
            _ids(v[key], f"{where}'s {key}")
    for key in ("pages", "history"):
        if key in v and (not isinstance(v[key], list) or len(v[key]) > MAX_BARS):
            raise _Bad(f"{where}'s {key} must be a list")
    for j, p in enumerate(v.get("pages", [])):
        _ids(p, f"{where}'s page {j + 1}")
    for j, h in enumerate(v.get("history", [])):
        h = _obj(h, f"{where}'s history entry {j + 1}")
        for key in ("good", "unmark", "bad", "unbad", "page"):
            _ids(h.get(key, []), f"{where}'s history entry {j + 1}")
    if v.get("filter") is not None:
        from engine.search.filters import SearchFilter

        try:
            SearchFilter.from_json(v["filter"])
        except ValueError as err:
            raise _Bad(f"{where}'s filter: {err}") from None
    return v


def _sessions(v) -> dict:
    v = {} if v is None else _obj(v, "'sessions'")
    out = {}
    for key, entry in v.items():
        if not (isinstance(key, str) and key.isascii() and key.isdigit() and len(key) <= 6 and int(key) < MAX_BARS):
            raise _Bad(f"the search of {_short(key)} is not for a bar number")
        where = f"the search of bar {int(key) + 1}"
        entry = _obj(entry, where)
        out[str(int(key))] = {"session": _session(entry.get("session"), where),
                              "page": _ids(entry.get("page"), f"{where}'s page", 1000),
                              "marks": _ids(entry.get("marks", []), f"{where}'s marks", 1000),
                              "bad": _ids(entry.get("bad", []), f"{where}'s Not like this marks", 1000)}
        if entry.get("parts"):  # the page's marks on one body part; none in older files
            out[str(int(key))]["parts"] = _mark_parts(entry["parts"], where)
    return out


def _mark_parts(v, where: str) -> list:
    if not isinstance(v, list) or len(v) > 1000:
        raise _Bad(f"{where}'s body parts must be a list")
    try:
        return parts_to_json(check_parts(v))
    except (TypeError, ValueError) as err:
        raise _Bad(f"{where}'s body parts: {err}") from None


def _dance(v) -> dict:
    v = {} if v is None else _obj(v, "'dance'")
    generated = v.get("generated", False)
    if not isinstance(generated, bool):
        raise _Bad(f"the dance's 'generated' must be true or false, not {_short(generated)}")
    out = {"generated": generated}
    if generated and "assignments" in v:
        out["assignments"] = _ids(v["assignments"], "the dance's assignments")
        out["fps"] = _number(v.get("fps", 30), "the dance's fps", 1, 240)
        tc = v.get("total_cost")
        if _is_number(tc):
            out["total_cost"] = float(tc)
    return out


def _name(v, i: int, taken: set) -> str:
    where = f"dancer {i + 1}'s name"
    if not isinstance(v, str) or not v.strip():
        raise _Bad(f"{where} must be text, not {_short(v)}")
    if len(v) > MAX_NAME or any(ord(c) < 32 for c in v):
        raise _Bad(f"{where} must be 1 to {MAX_NAME} printable characters, not {_short(v)}")
    if v in taken:
        raise _Bad(f"{where} {_short(v)} is another dancer's too (names must differ)")
    taken.add(v)
    return v


def is_colour(v) -> bool:
    """Whether ``v`` is a colour as a project keeps it: ``"#rrggbb"``."""
    return (isinstance(v, str) and len(v) == 7 and v[0] == "#"
            and all(c in "0123456789abcdefABCDEF" for c in v[1:]))


def _dancers(v) -> list[dict]:
    if not isinstance(v, list):
        raise _Bad(f"'dancers' must be a list, not {_kind(v)}")
    if not 1 <= len(v) <= MAX_DANCERS:
        raise _Bad(f"it has {len(v)} dancers (1 to {MAX_DANCERS})")
    out, taken = [], set()
    for i, e in enumerate(v):
        e = _obj(e, f"dancer {i + 1}")
        name = _name(e.get("name"), i, taken)
        colour = e.get("colour")
        if not is_colour(colour):
            raise _Bad(f"dancer {i + 1}'s colour must be \"#rrggbb\", not {_short(colour)}")
        try:
            out.append({"name": name, "colour": colour.lower(), "bars": _bars(e.get("bars")),
                        "sessions": _sessions(e.get("sessions")), "dance": _dance(e.get("dance"))})
        except _Bad as err:  # a one-dancer project says what it said before groups
            raise (_Bad(f"dancer {i + 1} ({name}): {err}") if len(v) > 1 else err) from None
    return out


def validate(d: dict, path=None) -> dict:
    """The migrated document ``d`` checked and normalised: every field the
    editor reads, with the right type and a sane value (unknown keys dropped).
    Raises InputError naming the file and the first problem."""
    try:
        demo = d.get("demo", False)
        if not isinstance(demo, bool):
            raise _Bad(f"'demo' must be true or false, not {_short(demo)}")
        if "dancers" not in d:
            raise _Bad("it has no dancers")
        dancers = _dancers(d["dancers"])
        return {
            "format": FORMAT,
            "schema_version": SCHEMA_VERSION,
            "song": _file_ref(d.get("song"), "song"),
            "library": _file_ref(d.get("library"), "library"),
            "grid": _grid(d.get("grid")),
            "settings": _settings(d.get("settings")),
            "dancers": dancers,
            "group": check_group(d.get("group"), len(dancers), max(len(x["bars"]) for x in dancers)),
            "demo": demo,
        }
    except _Bad as err:
        raise InputError(path, msg("project.damaged", "the project is damaged: {error}", error=err)) from None


def parse_document(d, path=None) -> dict:
    """A parsed JSON document -> a migrated, validated project (raises InputError)."""
    return validate(migrate(d, path), path)


SHARED_KEYS = ("format", "schema_version", "song", "library", "grid", "settings", "demo")
DANCER_KEYS = ("bars", "sessions", "dance")


def dancer_document(d: dict, i: int) -> dict:
    """Dancer ``i`` of the validated document ``d`` as one body's project (the
    shape schema 3 had): the shared keys plus that dancer's ``bars``,
    ``sessions`` and ``dance``, and its ``name`` and ``colour``. What
    ``saved_assignments``, ``dance_from_project`` and the editor's per-dancer
    readers take. Raises IndexError for a dancer the project does not have."""
    dancers = d["dancers"]
    if not 0 <= i < len(dancers):
        raise IndexError(f"the project has {len(dancers)} dancers, not a dancer {i + 1}")
    one = dancers[i]
    return {**{k: d[k] for k in SHARED_KEYS if k in d}, **{k: one[k] for k in DANCER_KEYS},
            "name": one["name"], "colour": one["colour"]}


def dancer_index(d: dict, dancer, path=None) -> int:
    """The index of ``dancer`` (an index from 0, or a name) in the validated document ``d``;
    ``InputError`` naming ``path`` when it has no such dancer."""
    names = [x["name"] for x in d["dancers"]]
    if _is_int(dancer) and 0 <= dancer < len(names):
        return int(dancer)
    if isinstance(dancer, str) and dancer in names:
        return names.index(dancer)
    raise InputError(path, msg("project.no_dancer", "the project has no dancer {dancer} (it has {names})",
                               dancer=_short(dancer), names=", ".join(names)))


def segment_ids(d: dict) -> list[tuple[str, int]]:
    """Every move id a validated document refers to, with where it is used (every dancer's)."""
    group = len(d["dancers"]) > 1
    out = []
    for i in range(len(d["dancers"])):
        one = dancer_document(d, i)
        where = [(msg("project.where_bar", "bar {bar}", bar=k + 1), b["segment"])
                 for k, b in enumerate(one["bars"]) if b["segment"] is not None]
        for key, e in sorted(one["sessions"].items(), key=lambda kv: int(kv[0])):
            text = msg("project.where_search", "the search of bar {bar}", bar=int(key) + 1)
            where += [(text, m) for m in session_ids(e)]
        where += [(msg("project.where_dance", "the dance"), m) for m in one["dance"].get("assignments", [])]
        if group:
            where = [(msg("project.where_dancer", "{dancer}: {where}", dancer=one["name"], where=w), m)
                     for w, m in where]
        out += where
    for m in (d.get("group") or {}).get("modes", []):
        where = msg("project.where_group_move", "the group move of bars {first}–{last}", first=m["first"] + 1,
                    last=m["last"] + 1)
        out += [(where, int(s)) for s in m.get("members", [])]
    return out


def session_ids(e: dict) -> list:
    """Every move id a bar's search entry refers to: its page and marks, and its
    session state with the whole history."""
    s = e.get("session") or {}
    lists = [e.get("page", []), e.get("marks", []), e.get("bad", [])]
    lists += [s.get(k, []) for k in ("shown", "good", "bad", "page", "exclude")]
    lists += list(s.get("pages", []))
    lists += [h.get(k, []) for h in s.get("history", []) for k in ("good", "unmark", "bad", "unbad", "page")]
    return [i for lst in lists for i in lst]


def without_unknown_moves(d: dict, library_ids) -> tuple[dict, int]:
    """A copy of the validated document ``d`` that uses only moves the library
    has, and how many bars it changed (over every dancer): a bar on an unknown
    move is emptied (unlocked), a search naming one is dropped (its bar starts
    from a first page again), and a dance using one is dropped (Generate makes a
    new one)."""
    known = {int(i) for i in library_ids}
    out = copy.deepcopy(d)
    n_changed = 0
    for one in out["dancers"]:
        changed = set()
        for i, b in enumerate(one["bars"]):
            if b["segment"] is not None and int(b["segment"]) not in known:
                one["bars"][i] = dict(b, segment=None, locked=False, origin=None)
                changed.add(i)
        for key in list(one["sessions"]):
            if not all(int(i) in known for i in session_ids(one["sessions"][key])):
                del one["sessions"][key]
                changed.add(int(key))
        if not all(int(i) in known for i in one["dance"].get("assignments", [])):
            one["dance"] = {}
        n_changed += len(changed)
    return out, n_changed


def check_segment_ids(d: dict, library_ids, path=None, library_path=None) -> None:
    """InputError when the document uses a move the library does not have (a
    library rebuilt or replaced since the project was saved)."""
    known = {int(i) for i in library_ids}
    missing = [(where, i) for where, i in segment_ids(d) if i not in known]
    if missing:
        where, i = missing[0]
        n = len({i for _, i in missing})
        raise InputError(path, msg("project.unknown_moves", "{where} uses move {move}, which the library{library} "
                                   "does not have ({count} unknown move{s}; was the library rebuilt or replaced?)",
                                   where=where, move=i, library=f" {library_path}" if library_path else "",
                                   count=n, s="s" if n > 1 else ""))


def read_project(path) -> dict:
    """Parse, migrate and validate a project file. Raises InputError naming the
    file; never writes to it."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if path.is_dir():
            raise InputError(path, msg("project.folder", "is a folder, not a project file"))
        if size > MAX_PROJECT_BYTES:
            raise InputError(path, msg("project.too_large", "is {size:.0f} MB, too large to be a Furitsuke project",
                                       size=size / 1e6))
        data = path.read_bytes()
    except FileNotFoundError:
        raise InputError(path, msg("file.not_found", "file not found")) from None
    except OSError as err:
        raise InputError(path, msg("project.cannot_read", "cannot read ({reason})",
                                   reason=err.strerror or err)) from None
    if not data.strip():
        raise InputError(path, msg("project.empty", "the file is empty (no project data in it); it may have been "
                                   "cut short"))
    if b"\x00" in data:
        raise InputError(path, msg("project.binary", "not a text file (it contains binary data)"))
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(path, msg("project.not_utf8", "not a text file (not UTF-8)")) from None
    try:
        d = json.loads(text)
    except json.JSONDecodeError as err:
        # the parser ran out of text (also inside a string): a file cut short
        ended = err.pos >= len(text.rstrip()) or err.msg.startswith("Unterminated string")
        if ended:
            raise InputError(path, msg("project.json_cut", "not valid JSON (line {line}: {error}) (the file may "
                                       "have been cut short)", line=err.lineno, error=err.msg)) from None
        raise InputError(path, msg("project.json", "not valid JSON (line {line}: {error})", line=err.lineno,
                                   error=err.msg)) from None
    except RecursionError:
        raise InputError(path, msg("project.too_deep", "not a Furitsuke project (nested too deeply)")) from None
    except (ValueError, MemoryError) as err:  # e.g. an integer with thousands of digits
        if "digits" in str(err):
            raise InputError(path, msg("project.huge_number", "not a usable JSON file (a number in it is thousands "
                                       "of digits long)")) from None
        raise InputError(path, msg("project.bad_json", "not a usable JSON file ({error})",
                                   error=type(err).__name__)) from None
    return parse_document(d, path)


def write_json_atomic(path, d: dict) -> None:
    """Write ``d`` as JSON (UTF-8, one space indents) through ``engine.atomic.replacing``:
    the old file stays whole until the new one is complete. Raises ``CannotWrite`` naming ``path``."""
    path = Path(path)
    with contextlib.suppress(OSError):  # a folder that cannot be made: ``replacing`` says why
        path.parent.mkdir(parents=True, exist_ok=True)
    data = (json.dumps(d, indent=1, sort_keys=False) + "\n").encode("utf-8")
    with replacing(path) as tmp:
        _write_all(tmp, data)


def _write_all(path: Path, data: bytes) -> None:
    """``data`` into the new file at ``path``, on the disk before it replaces the old one."""
    with open(path, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def relative_to_project(target, project_path) -> str:
    """``target`` relative to the project file's folder (absolute when that is impossible)."""
    target = os.path.abspath(target)
    if project_path is None:
        return target
    base = os.path.dirname(os.path.abspath(project_path))
    try:
        return os.path.relpath(target, base)
    except ValueError:  # another drive on Windows
        return target


def resolve_from_project(stored, project_path, fallback=None) -> str | None:
    """Find a file the project refers to: relative to the project first, then the
    absolute path recorded beside it."""
    if not stored:
        return fallback
    candidates = []
    if os.path.isabs(stored):
        candidates.append(stored)
    elif project_path is not None:
        candidates.append(os.path.join(os.path.dirname(os.path.abspath(project_path)), stored))
    if fallback:
        candidates.append(fallback)
    for c in candidates:
        if os.path.exists(c):
            return os.path.normpath(c)
    return os.path.normpath(candidates[0]) if candidates else None


def project_files(d: dict, project_path) -> tuple[str | None, str | None]:
    """``(song path, library path)`` of the validated document ``d``, each found as
    ``resolve_from_project`` finds it (None when the project names none)."""
    song, library = d["song"] or {}, d["library"] or {}
    return (resolve_from_project(song.get("path"), project_path, song.get("abs_path")),
            resolve_from_project(library.get("path"), project_path, library.get("abs_path")))


# ---------------------------------------------------------------------- the dance
def load_song(d: dict, song_path, *, cache_dir=None, progress=None):
    """The project's song analysed (``Song.load``, cached by content in ``cache_dir``), with
    ``InputError`` when the saved tempo or downbeat does not fit it; the grid itself is put on
    with ``song_on_grid``."""
    from engine.music.song import Song

    song = Song.load(song_path, cache_dir=cache_dir, progress=progress)
    grid = d["grid"]
    if grid.get("bpm") is not None or grid.get("first_downbeat") is not None:
        # only a check (InputError when it does not fit): the song is returned as analysed,
        # since the editor keeps it to lay out again when the grid is edited
        song.with_grid(bpm=grid.get("bpm"), first_downbeat=grid.get("first_downbeat"))
    return song


def song_on_grid(song, grid: dict):
    """``song`` laid out on a project's beat grid (``{"bpm", "first_downbeat", "edits"}``): its
    overrides, then its beat-by-beat edits (``engine.music.beat_grid.apply_grid``); ``song``
    itself when the grid changes nothing. Raises ``InputError`` when an edit does not fit."""
    if not grid or (grid.get("bpm") is None and grid.get("first_downbeat") is None and not grid.get("edits")):
        return song
    return apply_grid(song, grid)


def saved_assignments(d: dict) -> list[int] | None:
    """The move id of every bar of the dance saved for one dancer (``d``: its
    ``dancer_document``), or None when it keeps no generated dance."""
    dance = d["dance"]
    if not dance.get("generated") or not dance.get("assignments"):
        return None
    return [int(s) for s in dance["assignments"]]


def dance_from_project(d: dict, library, song, *, progress=None, path=None):
    """The dance saved for one dancer (``d``: its ``dancer_document``), rendered again: every bar on the move
    it was made of, on ``song`` (already on the project's grid: ``song_on_grid``), from
    ``library``, at the saved frame rate with the project's music weight. The editor's rebuild
    on open and every command that takes a project come here. Returns an
    ``engine.dance.compose.Dance``; ``InputError`` naming ``path`` when there is no dance or
    it no longer has the song's number of bars."""
    from engine.dance.compose import DEFAULT_MUSIC_WEIGHT, generate

    assignments = checked_assignments(d, len(song.bar_beats), path)
    weight = float(d["settings"].get("music_weight", DEFAULT_MUSIC_WEIGHT))
    fps = int(d["dance"]["fps"])  # the editor's Settings offer whole frame rates
    return generate(library, song, dict(enumerate(assignments)), music_weight=weight, fps=fps, progress=progress)


def checked_assignments(d: dict, n_bars: int, path=None, *, name: str | None = None) -> list[int]:
    """The move of every bar of one dancer's saved dance (``d``: its ``dancer_document``), for a song
    of ``n_bars`` bars; ``InputError`` naming ``path`` (and the dancer ``name``, in a group) when it
    has no generated dance or no longer the song's number of bars."""
    assignments = saved_assignments(d)
    if assignments is None:
        raise _no_dance(path) if name is None else InputError(path, msg(
            "project.group_no_dance", "dancer {name} has no generated dance (press Generate and save first)",
            name=name))
    if len(assignments) != n_bars:
        raise InputError(path, msg("project.dance_bars", "the saved dance has {saved} bars but the song now has "
                                   "{bars}: open it in the editor and generate again", saved=len(assignments),
                                   bars=n_bars))
    return assignments


def group_assignments(d: dict, n_bars: int, path=None) -> list[list[int]]:
    """Every dancer's saved moves (:func:`checked_assignments`), in timeline order."""
    named = len(d["dancers"]) > 1
    return [checked_assignments(dancer_document(d, i), n_bars, path, name=e["name"] if named else None)
            for i, e in enumerate(d["dancers"])]


def _no_dance(path) -> InputError:
    return InputError(path, msg("project.no_dance", "the project has no generated dance (press Generate and save "
                                "first)"))


def found_files(d: dict, path) -> tuple[str, str]:
    """``(song path, library path)`` of the validated document ``d`` read from ``path``, both
    there (``project_files``), or ``InputError`` naming the one that is not: checked before
    ``Library.open``, which would make an empty library where the project's was."""
    song_path, library_path = project_files(d, path)
    if not library_path or not os.path.isfile(library_path):
        raise InputError(path, msg("project.no_library", "the project's motion library {file} was not found",
                                   file=library_path or "-"))
    if not song_path or not os.path.isfile(song_path):
        raise InputError(path, msg("project.no_song", "the project's song {file} was not found",
                                   file=song_path or "-"))
    return song_path, library_path


def load_dance(path, *, dancer=0, cache_dir=None, progress=None, document=None):
    """The dance saved for ``dancer`` (an index, or a name; default the first) in the project
    file at ``path``, rebuilt as the editor rebuilds it when it opens the file (read,
    migrated, validated; song and library found beside the project or where they were; every
    move checked against the library; ``document``: the file as ``read_project`` read it
    already). Raises ``InputError``."""
    from engine.library.store import Library

    d = read_project(path) if document is None else document
    one = dancer_document(d, dancer_index(d, dancer, path))
    if saved_assignments(one) is None:
        raise _no_dance(path)
    song_path, library_path = found_files(d, path)
    song = song_on_grid(load_song(d, song_path, cache_dir=cache_dir), d["grid"])
    with Library.open(library_path) as library:
        check_segment_ids(d, library.ids, path, library_path)
        return dance_from_project(one, library, song, progress=progress, path=path)
