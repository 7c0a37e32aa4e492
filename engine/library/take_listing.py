"""What was guessed for each take, kept with it: tempo, level, uncertainty, takes danced together, song.

After an import the creator sees, for every take, what the library decided without
being told (issue 23, item 6): its tempo; its metrical level (``MotionTempo.steps_per_beat``,
the feet's steps per beat at the chosen level, when the tempo estimate gives it); whether
it was uncertain and why; the takes found danced together with it
(``MotionTempo.danced_with``, else how many takes shared its tempo, ``shared_with``); and,
for a take cut on its song (``song_take``), the song and the take's offset in it.

These *notes* are stored with the take (table ``take_notes``: one JSON object per
take, removed with it), so ``library info`` prints them later as the import did.
The table is added to an older library on its first import (``CREATE TABLE IF NOT
EXISTS`` in that transaction); a library without it lists its takes without notes.
``take_lines`` renders the listing the command line prints; the editor builds its
own table from the same dicts (``ImportReport.takes``, ``Library.info()["files"]``).
"""
from __future__ import annotations

import json
import os
import sqlite3
from typing import Optional

from engine.messages import Message, message_from_json, message_to_json

NOTES_TABLE = """CREATE TABLE IF NOT EXISTS take_notes (
    take_id INTEGER PRIMARY KEY REFERENCES takes (id) ON DELETE CASCADE,
    data TEXT NOT NULL
);"""


def tempo_notes(tempo, read_with: Optional[dict] = None) -> dict:
    """The notes of a take from its ``MotionTempo`` and the options it was read with."""
    warning = tempo.warning
    reason = warning.params.get("reason") if isinstance(warning, Message) else None
    notes = {
        "user_given": bool(tempo.user_given),
        "steps_per_beat": _number(getattr(tempo, "steps_per_beat", None)),
        "danced_with": [str(s) for s in (getattr(tempo, "danced_with", None) or ())],
        "shared_with": int(getattr(tempo, "shared_with", 1) or 1),
        "reason": message_to_json(reason if reason is not None else warning),
    }
    rw = read_with or {}
    if rw.get("song"):
        notes.update(song=rw["song"], offset=_number(rw.get("offset")), offset_given=bool(rw.get("offset_given")),
                     offset_rival=_number(rw.get("offset_rival")))
    return notes


def _number(v) -> Optional[float]:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def write_notes(db: sqlite3.Connection, take_id: int, notes: Optional[dict]) -> None:
    """Store (or, ``None``, drop) a take's notes, inside the caller's transaction."""
    db.execute(NOTES_TABLE)
    db.execute("DELETE FROM take_notes WHERE take_id = ?", (int(take_id),))
    if notes is not None:
        db.execute("INSERT INTO take_notes (take_id, data) VALUES (?, ?)", (int(take_id), json.dumps(notes)))


def read_notes(db: sqlite3.Connection) -> dict[int, dict]:
    """Every take's notes, ``{take id: dict}`` (``{}`` for a library without the table)."""
    if db.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'take_notes'").fetchone() is None:
        return {}
    out = {}
    for take_id, data in db.execute("SELECT take_id, data FROM take_notes"):
        try:
            d = json.loads(data)
        except (TypeError, ValueError):
            continue  # a damaged note is no note: the take itself is fine
        if isinstance(d, dict):
            out[int(take_id)] = d
    return out


def take_entry(info, notes: Optional[dict]) -> dict:
    """One take of the listing (``ImportReport.takes``, ``library info``): the take's
    id, path, BPM, uncertainty and segments, with its notes when it has them."""
    n = notes or {}
    return {
        "id": info.id, "path": info.path, "bpm": round(info.bpm, 2), "uncertain": bool(info.tempo_uncertain),
        "segments": info.n_segments, "user_given": bool(n.get("user_given", False)),
        "steps_per_beat": n.get("steps_per_beat"), "danced_with": list(n.get("danced_with") or []),
        "shared_with": int(n.get("shared_with") or 1), "reason": n.get("reason"),
        "song": n.get("song"), "offset": n.get("offset"), "offset_given": bool(n.get("offset_given", False)),
        "offset_rival": n.get("offset_rival"),
    }


def level_text(e: dict) -> str:
    """``≈0.75 steps per beat`` (the take's level), or '' when the estimate does not say."""
    s = e.get("steps_per_beat")
    return "" if s is None else f"≈{s:.2f} steps per beat"


def danced_with_text(e: dict) -> str:
    """``danced with 61_k.bvh, 62_k.bvh`` or ``tempo shared with 2 other takes``, or ''."""
    if e.get("danced_with"):
        return "danced with " + ", ".join(os.path.basename(p) for p in e["danced_with"])
    others = int(e.get("shared_with") or 1) - 1
    if others > 0:
        return f"tempo shared with {others} other take{'s' if others != 1 else ''}"
    return ""


def song_text(e: dict) -> str:
    """``on its song X.ogg at 1.234 s (found)``, or ''."""
    if not e.get("song"):
        return ""
    how = "given" if e.get("offset_given") else "found"
    text = f"cut on its song {os.path.basename(e['song'])} at {e['offset']:.3f} s ({how})" if e.get(
        "offset") is not None else f"cut on its song {os.path.basename(e['song'])}"
    if e.get("offset_rival") is not None:
        text += f"; {e['offset_rival']:.3f} s fits almost as well"
    return text


def take_lines(entries: list[dict]) -> list[str]:
    """The listing as the command line prints it: one line per take."""
    lines = []
    for e in entries:
        parts = [f"{e['bpm']:.1f} BPM" + (" (given)" if e.get("user_given") else "")]
        for extra in (level_text(e), danced_with_text(e), song_text(e)):
            if extra:
                parts.append(extra)
        if e.get("uncertain"):
            reason = message_from_json(e.get("reason"))
            parts.append(f"uncertain ({reason})" if reason else "uncertain")
        parts.append(f"{e['segments']} segments")
        lines.append(f"  take {e['id']}: {e['path']}: " + ", ".join(parts))
    return lines
