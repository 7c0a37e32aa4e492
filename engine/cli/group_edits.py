"""The editor's group edits as command-line options, shared by ``generate`` (a new group) and
``group`` (a saved project's): modes on bars and dancers, formation keyframes, travel counts,
contacts, hold on spot, the stage channel and the dancers' names.

Every option may repeat, and the edits are made **in the order given** on the command line,
each with the function the editor's command uses (:mod:`engine.project_group`:
``group_with_mode`` cuts the spans already on those bars, ``group_with_formation`` sets or
replaces a keyframe, ...), so a command line and the same clicks in the editor make one group.

- ``--mode MODE[:K][@FIRST-LAST][/DANCERS]``: ``own``, ``unison``, ``mirror`` (every other dancer
  from the leader mirrored) or ``canon:K`` (K = 1, 2, 4) on bars FIRST to LAST (one bar: ``@B``;
  none: the whole song), for DANCERS (comma separated, each a name or a number from 1 in the
  editor's row order; none: every dancer), led by the first named (the others follow in row order).
  In a mirror, a ``*`` after a dancer mirrors that one (the editor's Mirror These Dancers), the
  others dancing the leader's moves as they are; no ``*``: every other dancer from the leader.
- ``--formation PRESET[@BAR]`` (no bar: bar 0), ``--remove-formation BAR``,
  ``--travel-counts N@BAR`` (the counts travelled into the keyframe on BAR; ``bar``: the bar
  before it), ``--contact A,B`` / ``--no-contact A,B``, ``--hold-on-spot`` / ``--no-hold-on-spot``,
  ``--stage-channel all_parents|center``; ``--names A,B,C`` names the dancers first, so the other
  options may use the new names.

**Bars count from 0** here as in every ``furitsuke`` option and JSON (``--set``, ``--group-move``,
``song analyze``): the editor's bar 1 is bar 0. Dancers count from 1, as the editor's rows do.
A bad value is a ``ValueError`` naming the option and the problem, in one line.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass

from engine import project_group as pg
from engine.group.stage import DEFAULT_SPACING, PRESETS, Formation, preset
from engine.shape import ShapeError

EDIT_MODES = ("own", "unison", "mirror", "canon")  # a group move (routine) is --group-move's
BARS_NOTE = "bars count from 0 (the editor's bar 1 is bar 0)"


class _InOrder(argparse.Action):
    """Keeps every group edit in ``args.group_edits`` as ``(option, value)``, in the order given."""

    def __init__(self, option_strings, dest, nargs=None, const=None, **kw):
        super().__init__(option_strings, "group_edits", nargs=nargs, const=const, default=[], **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        value = self.const if self.nargs == 0 else values
        setattr(namespace, self.dest, list(getattr(namespace, self.dest) or []) + [(option_string, value)])


def add_edit_options(p, *, new_group: bool) -> None:
    """The edit options on the parser ``p`` (``new_group``: ``generate``'s wording, where the group
    starts as a line on bar 0 and every dancer dances its own moves)."""
    def edit(flag, help_, metavar=None, flag_only=False):
        if flag_only:
            p.add_argument(flag, action=_InOrder, nargs=0, const=not flag.startswith("--no-"), help=help_)
        else:
            p.add_argument(flag, action=_InOrder, metavar=metavar, help=help_)

    edit("--mode", "how the dancers dance: own moves, the leader's (unison), mirrored, or a canon K = 1, 2 or 4 "
                   "counts apart, on bars FIRST to LAST (none: the whole song) for DANCERS (names or numbers from "
                   "1, comma separated; none: all), led by the first one (a mirror mirrors those marked NAME*, "
                   "none marked: every other one); " + BARS_NOTE
                   + "; repeatable, applied in order (a later mode cuts an earlier one's bars)",
         "own|unison|mirror|canon:K[@FIRST-LAST][/DANCERS]")
    edit("--formation", "a formation keyframe: the preset from bar BAR on (none: bar 0"
                        + (", replacing the default line" if new_group else "") + "); repeatable",
         "|".join(PRESETS) + "[@BAR]")
    edit("--remove-formation", "remove the formation keyframe on bar BAR", "BAR")
    edit("--travel-counts", "the dancers travel into the keyframe on bar BAR over N counts (bar: over the bar "
                            "before it, the default)", "N@BAR")
    edit("--contact", "dancers A and B may touch (a partner hold); names or numbers from 1", "A,B")
    edit("--no-contact", "dancers A and B may no longer touch", "A,B")
    edit("--hold-on-spot", "hold each dancer on its spot (its moves' own travel left out)", flag_only=True)
    edit("--no-hold-on-spot", "let the dancers travel with their moves again", flag_only=True)
    edit("--stage-channel", "the VMD bone that carries each dancer's place on the stage: 全ての親 (all_parents, "
                            "the default) or センター (center)", "all_parents|center")
    p.add_argument("--names", default=None, metavar="A,B,C",
                   help="the dancers' names, in order" + (" (their number too, unless --dancers says it)"
                                                          if new_group else " (one per dancer)"))


@dataclass(frozen=True)
class Edit:
    """One parsed edit: its ``option`` and ``text`` as given, and what it says (``value``)."""

    option: str
    text: str
    value: object

    def problem(self, what: str) -> ValueError:
        return ValueError(f"{self.option} {self.text}: {what}" if self.text else f"{self.option}: {what}")


def _bar(text: str) -> int:
    if not text.strip().isdigit():
        raise ValueError(f"{text!r} is not a bar number (from 0)")
    return int(text)


def _bars(text: str) -> tuple[int, int]:
    first, dash, last = text.partition("-")
    a, b = _bar(first), _bar(last) if dash else _bar(first)
    if b < a:
        raise ValueError(f"bar {b} is before bar {a}")
    return a, b


def _tokens(text: str, count: int | None = None) -> list[str]:
    out = [t.strip() for t in text.split(",")]
    if not all(out) or (count is not None and len(out) != count):
        raise ValueError(f"needs {count} dancers, comma separated" if count else "names an empty dancer")
    return out


def _mode(text: str):
    head, slash, who = text.partition("/")
    spec, at, bars = head.partition("@")
    name, colon, k = spec.strip().partition(":")
    if name not in EDIT_MODES or (colon and (name != "canon" or not k.isdigit() or int(k) not in pg.CANON_COUNTS)):
        raise ValueError(f"the mode must be one of own, unison, mirror, canon:K (K = "
                         f"{', '.join(str(c) for c in pg.CANON_COUNTS)})")
    return name, int(k) if k else 1, _bars(bars) if at else None, _tokens(who) if slash else None


def _travel(text: str):
    counts, at, bar = text.partition("@")
    counts = counts.strip()
    if not at:
        raise ValueError("is not N@BAR")
    if counts == "bar":
        return None, _bar(bar)
    if not counts.isdigit() or not 1 <= int(counts) <= pg.MAX_TRAVEL_COUNTS:
        raise ValueError(f"N must be 1 to {pg.MAX_TRAVEL_COUNTS} counts, or bar (the bar before the keyframe)")
    return int(counts), _bar(bar)


def _formation(text: str):
    name, at, bar = text.partition("@")
    if name.strip() not in PRESETS:
        raise ValueError(f"the preset must be one of {', '.join(PRESETS)}")
    return name.strip(), _bar(bar) if at else 0


def _channel(text: str):
    if text not in pg.STAGE_CHANNELS:
        raise ValueError(f"must be one of {', '.join(pg.STAGE_CHANNELS)}")
    return text


_PARSERS = {"--mode": _mode, "--formation": _formation, "--remove-formation": _bar, "--travel-counts": _travel,
            "--contact": lambda t: _tokens(t, 2), "--no-contact": lambda t: _tokens(t, 2),
            "--stage-channel": _channel}


def parse_edits(pairs) -> list[Edit]:
    """``args.group_edits`` (``[(option, text)]``) → ``[Edit]``; ``ValueError`` naming the first bad one."""
    out = []
    for option, text in pairs:
        if isinstance(text, bool):  # a flag
            out.append(Edit(option, "", text))
            continue
        try:
            out.append(Edit(option, text, _PARSERS[option](text)))
        except ValueError as err:
            raise ValueError(f"{option} {text}: {err}") from None
    return out


def parse_names(text: str | None) -> list[str] | None:
    """``--names A,B,C`` → ``["A", "B", "C"]`` (None: not given); ``ValueError`` when two are alike."""
    if text is None:
        return None
    try:
        names = _tokens(text)
    except ValueError as err:
        raise ValueError(f"--names {text}: {err}") from None
    if len(set(names)) != len(names):
        raise ValueError(f"--names {text}: two dancers have one name (names must differ)")
    return names


def dancer_of(token: str, names, edit: Edit) -> int:
    """The dancer ``token`` names (its name, or its number from 1), as an index from 0."""
    if token in names:
        return names.index(token)
    if token.isdigit() and 1 <= int(token) <= len(names):
        return int(token) - 1
    raise edit.problem(f"no dancer {token} (the dancers: {', '.join(names)}, or 1 to {len(names)})")


def _in_song(edit: Edit, bars, n_bars: int) -> None:
    if max(bars) >= n_bars:
        raise edit.problem(f"the song has bars 0-{n_bars - 1} (counted from 0: the editor's bar 1 is bar 0)")


def _with_mode(g, edit, names, n_bars, chain):
    mode, counts, bars, who = edit.value
    first, last = bars if bars is not None else (0, n_bars - 1)
    _in_song(edit, (first, last), n_bars)
    who = [str(k + 1) for k in range(len(names))] if who is None else who
    starred = [t.endswith("*") and t not in names for t in who]
    dancers = [dancer_of(t[:-1] if star else t, names, edit) for t, star in zip(who, starred)]
    if len(set(dancers)) != len(dancers):
        raise edit.problem("names a dancer twice")
    if mode != "own" and len(dancers) < 2:
        raise edit.problem("a mode is for two dancers or more" + (" (give --dancers)" if len(names) < 2 else ""))
    mirrored = [d for d, star in zip(dancers, starred) if star] or None  # none starred: every other one
    if mirrored and (mode != "mirror" or dancers[0] in mirrored):
        raise edit.problem("a * marks a dancer mirrored in a mirror, the leader (the first) dancing its own moves")
    return pg.group_with_mode(g, first, last, dancers, mode, leader=dancers[0], mirrored=mirrored,
                              canon_counts=counts, chain=chain)


def _with_formation(g, edit, names, n_bars, spacing):
    name, bar = edit.value
    _in_song(edit, (bar,), n_bars)
    return pg.group_with_formation(g, bar, Formation(bar, preset(name, len(names), spacing)).to_json()["spots"])


def _with_keyframe_edit(g, edit, n_bars):
    counts, bar = edit.value if edit.option == "--travel-counts" else (None, edit.value)
    _in_song(edit, (bar,), n_bars)
    kf = pg.formation_at(g, bar)
    if kf is None:
        have = ", ".join(str(f["bar"]) for f in g.get("formations", [])) or "none"
        raise edit.problem(f"there is no formation keyframe on bar {bar} (keyframes on bars: {have}; set one "
                           f"with --formation PRESET@{bar} before it)")
    if edit.option == "--remove-formation":
        return pg.group_without_formation(g, bar)
    return pg.group_with_formation(g, bar, kf["spots"], travel_counts=counts)


def _with_contact(g, edit, names):
    a, b = (dancer_of(t, names, edit) for t in edit.value)
    if a == b:
        raise edit.problem("a contact is between two dancers")
    return pg.group_with_contact(g, a, b, allowed=edit.option == "--contact")


def apply_edits(g: dict, edits, names, n_bars: int, spacing: float = DEFAULT_SPACING, chain=None) -> dict:
    """The checked group settings ``g`` (``engine.project_group.check_group``'s) with ``edits``
    made in order, for the dancers ``names`` on a song of ``n_bars`` bars (presets ``spacing``
    metres apart), checked again; ``ValueError`` naming the first edit that does not fit.
    ``chain``: as :func:`engine.project_group.group_with_mode`'s (a group move a mode cuts keeps
    its later parts, their members read on in their takes, as in the editor)."""
    for edit in edits:
        if edit.option == "--mode":
            g = _with_mode(g, edit, names, n_bars, chain)
        elif edit.option == "--formation":
            g = _with_formation(g, edit, names, n_bars, spacing)
        elif edit.option in ("--travel-counts", "--remove-formation"):
            g = _with_keyframe_edit(g, edit, n_bars)
        elif edit.option in ("--contact", "--no-contact"):
            g = _with_contact(g, edit, names)
        elif edit.option in ("--hold-on-spot", "--no-hold-on-spot"):
            g = dict(g, hold_on_spot=bool(edit.value))
        elif edit.option == "--stage-channel":
            g = dict(g, stage_channel=edit.value)
        else:
            raise AssertionError(edit.option)
    try:
        return pg.check_group(g, len(names), n_bars)
    except ShapeError as err:
        raise ValueError(str(err)) from None
