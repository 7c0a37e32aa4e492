"""A song's beat grid corrected beat by beat: the edits the editor makes and ``--grid GRID.json`` gives.

A grid is ``{"format": "furitsuke-beat-grid", "version": 1, "bpm": N|null,
"first_downbeat": S|null, "edits": [...]}``. ``bpm``/``first_downbeat`` are the
whole-song overrides of ``Song.with_grid``; the edits then apply in order to
the beats that gives (beat indices count from 0 in the grid as it is at that
edit; times are seconds):

- ``{"op": "move", "beat": i, "time": t}``: drag one beat (it stays between its neighbours);
- ``{"op": "insert", "time": t}`` / ``{"op": "delete", "beat": i}``;
- ``{"op": "tempo", "bar": n, "bpm": x}``: a tempo section from bar ``n``: even
  beats at ``x`` BPM from that bar's downbeat to the end of the song;
- ``{"op": "scale", "factor": 2 | 0.5, "bar": n}``: double (a beat between
  every two) or halve (every other beat) the tempo from bar ``n`` (default 0);
- ``{"op": "taps", "times": [t, ...]}``: tap tempo, 8 or more taps in time
  with the music: every beat from the first tap on follows the taps' tempo
  and phase (:func:`tap_tempo`), and the first tap is a downbeat;
- ``{"op": "downbeat", "beat": i}``: bars count from beat ``i``.

Bars follow the edits: the first downbeat is tracked as a time and re-found
after each edit (nearest beat), so an edit after bar 0 never renumbers the
bars before it. :func:`apply_grid` turns a ``Song`` and a grid into the
corrected ``Song``; :func:`load_grid` reads and checks a file.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from engine.errors import InputError
from engine.messages import msg

FORMAT = "furitsuke-beat-grid"
VERSION = 1
MIN_TAPS = 8
OPS = ("move", "insert", "delete", "tempo", "scale", "taps", "downbeat")
BEATS_PER_BAR = 4


def empty_grid() -> dict:
    return {"format": FORMAT, "version": VERSION, "bpm": None, "first_downbeat": None, "edits": []}


def tap_tempo(times) -> tuple[float, float]:
    """``(bpm, phase_s)`` of taps in time with a beat: least squares ``t_i = phase + k_i·period``.

    Each tap's beat number ``k_i`` is its time from the first tap over the
    median tap interval, rounded, so a missed or doubled tap does not bend the
    fit. ``phase`` is the fitted time of the first tap's beat.
    """
    t = np.sort(np.asarray(times, dtype=np.float64))
    if len(t) < 2:
        raise ValueError("tap tempo needs at least 2 taps")
    ibi = float(np.median(np.diff(t)))
    if ibi <= 0:
        raise ValueError("taps must be at different times")
    k = np.round((t - t[0]) / ibi)
    A = np.stack([np.ones_like(k), k], axis=1)
    (phase, period), *_ = np.linalg.lstsq(A, t, rcond=None)
    return 60.0 / float(period), float(phase)


def _even(start, period, end):
    n = int(np.floor((end - start) / period + 1e-9)) + 1
    return start + period * np.arange(max(n, 0))


def _bar_downbeat(beats, first, bar):
    i = first + BEATS_PER_BAR * int(bar)
    if not (0 <= i < len(beats)):
        raise ValueError(f"bar {bar} is outside the grid")
    return i


def apply_edits(beats, first: int, edits, duration: float) -> tuple[np.ndarray, int]:
    """The beat times and first-downbeat index after ``edits`` (see the module doc)."""
    b = np.sort(np.asarray(beats, dtype=np.float64))
    first = int(first)
    for e in edits:
        op = e.get("op")
        down_t = float(b[first]) if 0 <= first < len(b) else None
        if op == "move":
            i = int(e["beat"])
            if not (0 <= i < len(b)):
                raise ValueError(f"no beat {i} to move")
            lo = b[i - 1] if i > 0 else 0.0
            hi = b[i + 1] if i + 1 < len(b) else duration
            t = float(e["time"])
            if not (lo < t < hi):
                raise ValueError(f"beat {i} cannot move to {t:.3f} s: it must stay between its neighbours")
            b[i] = t
            if i == first:
                down_t = t
        elif op == "insert":
            t = float(e["time"])
            if not (0.0 <= t < duration) or np.any(np.abs(b - t) < 1e-3):
                raise ValueError(f"no beat can be inserted at {t:.3f} s")
            b = np.sort(np.append(b, t))
        elif op == "delete":
            i = int(e["beat"])
            if not (0 <= i < len(b)):
                raise ValueError(f"no beat {i} to delete")
            if i == first:
                down_t = float(b[i + 1]) if i + 1 < len(b) else None
            b = np.delete(b, i)
        elif op == "tempo":
            i = _bar_downbeat(b, first, e["bar"])
            bpm = float(e["bpm"])
            if not (20.0 <= bpm <= 400.0):
                raise ValueError(f"tempo {bpm} BPM is outside 20-400")
            b = np.concatenate([b[:i], _even(b[i], 60.0 / bpm, duration - 1e-6)])
        elif op == "scale":
            factor = float(e["factor"])
            i = _bar_downbeat(b, first, e.get("bar", 0))
            head, tail = b[:i], b[i:]
            if factor == 2.0:
                mids = 0.5 * (tail[1:] + tail[:-1])
                tail = np.sort(np.concatenate([tail, mids]))
            elif factor == 0.5:
                tail = tail[::2]
            else:
                raise ValueError("scale factor must be 2 (double) or 0.5 (halve)")
            b = np.concatenate([head, tail])
        elif op == "taps":
            taps = np.sort(np.asarray(e["times"], dtype=np.float64))
            if len(taps) < MIN_TAPS:
                raise ValueError(f"tap tempo needs at least {MIN_TAPS} taps, got {len(taps)}")
            bpm, phase = tap_tempo(taps)
            period = 60.0 / bpm
            keep = b[b < phase - 0.5 * period]  # before the first tap: as it was
            b = np.concatenate([keep, _even(phase, period, duration - 1e-6)])
            down_t = phase
        elif op == "downbeat":
            i = int(e["beat"])
            if not (0 <= i < len(b)):
                raise ValueError(f"no beat {i} to count bars from")
            down_t = float(b[i])
        else:
            raise ValueError(f"unknown grid edit {op!r} (known: {', '.join(OPS)})")
        first = int(np.argmin(np.abs(b - down_t))) if down_t is not None and len(b) else 0
    return b, first


def grid_key(grid: dict) -> tuple:
    """A hashable identity of a grid dict: its overrides and its edits (two grids
    with the same key give the same song through :func:`apply_grid`)."""
    edits = grid.get("edits") or []
    return (grid.get("bpm"), grid.get("first_downbeat"), json.dumps(edits, sort_keys=True) if edits else None)


def apply_grid(song, grid: dict | None):
    """``song`` with ``grid`` applied (its overrides, then its edits): a new ``Song``.

    Raises ``InputError`` naming the song when an edit does not fit its beats.
    """
    if not grid:
        return song
    base = song.with_grid(bpm=grid.get("bpm"), first_downbeat=grid.get("first_downbeat"))
    edits = grid.get("edits") or []
    if not edits:
        return base
    first = int(np.searchsorted(base.beats, base.bar_beats[0, 0] - 1e-9))
    try:
        beats, first = apply_edits(base.beats, first, edits, base.duration)
    except (ValueError, KeyError, TypeError) as err:
        raise InputError(getattr(song, "path", None), msg("grid.edit", "beat grid edit does not apply: {error}",
                                                         error=err)) from None
    settings = dict(base.settings, edits=len(edits))
    return base.with_beats(beats, first, settings)


def check_grid(d, path=None) -> dict:
    """A grid dict after a shape check; ``InputError`` naming ``path`` otherwise."""
    def bad(why):
        raise InputError(path, msg("grid.bad", "not a beat grid file: {why}", why=why))

    if not isinstance(d, dict) or d.get("format") != FORMAT:
        bad(f"it needs \"format\": \"{FORMAT}\"")
    if not isinstance(d.get("version"), int) or d["version"] > VERSION:
        bad(f"version {d.get('version')!r} (this Furitsuke reads up to {VERSION})")
    for k in ("bpm", "first_downbeat"):
        v = d.get(k)
        if v is not None and (not isinstance(v, (int, float)) or not np.isfinite(v)):
            bad(f"{k} must be a number or null")
    try:
        edits = check_edits(d.get("edits", []))
    except ValueError as err:
        bad(str(err))
    return {"format": FORMAT, "version": VERSION, "bpm": d.get("bpm"), "first_downbeat": d.get("first_downbeat"),
            "edits": edits}


MAX_EDITS = 100_000
MAX_TAPS = 10_000


def check_edits(edits) -> list[dict]:
    """A list of grid edits after a shape check (ops known, values finite numbers); ValueError otherwise.

    The one check of edits, for grid files and project files alike."""
    if not isinstance(edits, list) or len(edits) > MAX_EDITS:
        raise ValueError("edits must be a list")
    keys = {"move": {"beat", "time"}, "insert": {"time"}, "delete": {"beat"}, "tempo": {"bar", "bpm"},
            "scale": {"factor", "bar"}, "taps": {"times"}, "downbeat": {"beat"}}
    out = []
    for n, e in enumerate(edits):
        if not isinstance(e, dict) or e.get("op") not in OPS:
            raise ValueError(f"edit {n} has no known op ({', '.join(OPS)})")
        extra = set(e) - keys[e["op"]] - {"op"}
        if extra:
            raise ValueError(f"edit {n} ({e['op']}) has unknown fields {sorted(extra)}")
        for k, v in e.items():
            vals = v if k == "times" else [v]
            if k != "op" and (not isinstance(vals, list) or len(vals) > MAX_TAPS or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) and np.isfinite(x) for x in vals)):
                raise ValueError(f"edit {n}: {k} must be {'a list of numbers' if k == 'times' else 'a number'}")
        out.append({k: (list(v) if k == "times" else v) for k, v in e.items()})
    return out


def load_grid(path) -> dict:
    """Read and check a grid file."""
    try:
        d = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as err:
        raise InputError(path, msg("file.cannot_read", "cannot read: {reason}", reason=err.strerror or err)) from None
    except (ValueError, UnicodeDecodeError) as err:
        raise InputError(path, msg("grid.not_json", "not a beat grid file (not JSON: {error})", error=err)) from None
    return check_grid(d, path)
