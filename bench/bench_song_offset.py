"""How well a take's offset in its song is found (``engine.library.song_take.find_offset``).

For every song given (default: every song in ``$FURITSUKE_DATA/music``) and each of a few
placements (offset, stretch of the song danced, its length), a take is generated whose
speed minima fall on the song's own tracked beats, each beat hit with a seeded timing
error (a dancer is not a metronome: ``--jitter`` ms standard deviation), at 30, 60 and
120 fps. Prints, per song, the worst offset error, how many placements were called
ambiguous and how many were wrong (off by more than 20 ms); ``--json`` writes them all.

    python bench/bench_song_offset.py [--jitter 15] [--sigma 20] [--json out.json] [SONG ...]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

# (offset s: the song time at the take's first frame, start of the dancing s, seconds danced)
PLACEMENTS = [(0.0, 0.5, 30.0), (-1.3, 0.5, 50.0), (3.1, 8.0, 40.0), (7.41, 12.0, 24.0), (15.2, 20.0, 16.0)]
RATES = (30.0, 60.0, 120.0)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("songs", nargs="*")
    ap.add_argument("--jitter", type=float, default=15.0, help="timing error of each beat hit, ms (std)")
    ap.add_argument("--sigma", type=float, default=None, help="try another BEAT_SIGMA_S, ms (default: the module's)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    from engine.library.motion_curves import kinematic_minima
    from engine.library.song_take import SongGrid, find_offset
    from engine.music.song import Song
    from test_song_take import take_on_beats
    from engine.library import song_take

    if args.sigma is not None:
        song_take.BEAT_SIGMA_S = args.sigma / 1000.0

    songs = args.songs or sorted(str(p) for p in (Path(os.environ.get("FURITSUKE_DATA", ROOT.parent / "shared" / "data"))
                                                  / "music").iterdir() if p.suffix.lower() in (".ogg", ".mp3", ".wav"))
    rows = []
    for path in songs:
        song = Song.load(path)
        grid = SongGrid.from_song(song)
        rng = np.random.default_rng(0)
        for offset, start, seconds in PLACEMENTS:
            seconds = min(seconds, song.duration - start - 1.0)
            if seconds < 8.0:
                continue
            hits = song.beats + rng.normal(0.0, args.jitter / 1000.0, len(song.beats))
            for fps in RATES:
                take = take_on_beats(np.sort(hits), offset, max(start, float(song.beats[0])), seconds, fps=fps)
                got = find_offset(kinematic_minima(take), take.duration, grid)
                rows.append({"song": Path(path).name, "offset": offset, "seconds": round(seconds, 1), "fps": fps,
                             "found": got.offset, "error_ms": round(abs(got.offset - offset) * 1000, 1),
                             "fit": got.fit, "ambiguous": got.ambiguous, "rival": got.rival})
        mine = [r for r in rows if r["song"] == Path(path).name]
        wrong = sum(r["error_ms"] > 20 for r in mine)
        print(f"{Path(path).name}: {len(mine)} takes, worst error {max(r['error_ms'] for r in mine):.1f} ms "
              f"(median {np.median([r['error_ms'] for r in mine]):.1f}), {sum(r['ambiguous'] for r in mine)} "
              f"ambiguous, {wrong} wrong (> 20 ms), of those ambiguous {sum(r['ambiguous'] and r['error_ms'] > 20 for r in mine)}")
    ok = [r for r in rows if r["error_ms"] <= 20]
    print(f"all: {len(ok)}/{len(rows)} within 20 ms; {sum(r['ambiguous'] for r in rows)} ambiguous; "
          f"every wrong one said ambiguous: {all(r['ambiguous'] for r in rows if r['error_ms'] > 20)}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
