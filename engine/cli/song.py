"""``furitsuke song analyze SONG [--bpm N] [--first-downbeat SECONDS] [--grid GRID.json] [--json]``."""
from __future__ import annotations

import json
import sys


def register(subparsers) -> None:
    song = subparsers.add_parser("song", help="analyse a song: beats, bars, intensity")
    sub = song.add_subparsers(dest="song_command")
    p = sub.add_parser("analyze", help="print the song's tempo, beats and bars")
    p.add_argument("song", help="audio file (wav, flac, ogg, mp3)")
    p.add_argument("--bpm", type=float, default=None, help="override the tempo (beats per minute)")
    p.add_argument("--first-downbeat", type=float, default=None, metavar="SECONDS",
                   help="override the time of the first downbeat (seconds)")
    p.add_argument("--grid", default=None, metavar="GRID.json",
                   help="beat-by-beat corrections (engine.music.beat_grid; the editor's grid edits)")
    p.add_argument("--json", action="store_true", help="print one JSON object (the default prints a summary)")
    p.add_argument("--no-cache", action="store_true", help="do not read or write the analysis cache")
    p.set_defaults(func=_analyze)
    song.set_defaults(func=lambda args: (song.print_help(sys.stderr), 2)[1])


def with_grid_file(song, grid_path):
    """``song`` with the grid file's corrections applied (unchanged when ``grid_path`` is None).

    The file's own ``bpm``/``first_downbeat`` give way to ``--bpm``/``--first-downbeat``
    when those are given on the command line."""
    if grid_path is None:
        return song
    from engine.music.beat_grid import apply_grid, load_grid

    grid = load_grid(grid_path)
    for k in ("bpm", "first_downbeat"):
        if song.settings.get(k) is not None:
            grid[k] = song.settings[k]
    return apply_grid(song, grid)


def _analyze(args) -> int:
    from engine.music.song import Song

    song = Song.load(args.song, bpm=args.bpm, first_downbeat=args.first_downbeat,
                     cache_dir=False if args.no_cache else None)
    song = with_grid_file(song, args.grid)
    if args.json:
        json.dump(song.to_json(), sys.stdout)
        sys.stdout.write("\n")
        return 0
    print(f"{song.path}")
    print(f"  duration   {song.duration:.2f} s")
    print(f"  tempo      {song.tempo:.1f} BPM (confidence {song.confidence:.2f})")
    print(f"  beats      {len(song.beats)}")
    print(f"  bars       {len(song.bars)} (first downbeat {song.bar_beats[0, 0]:.3f} s, "
          f"last bar ends {song.bar_beats[-1, -1]:.3f} s)")
    return 0
