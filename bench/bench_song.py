"""Song analysis speed and memory. Prints figures; asserts nothing.

    python bench/bench_song.py                 # fresh processes, real songs (cold, warm) + a 30-minute song
    python bench/bench_song.py --long-minutes 0   # skip the long song
    python bench/bench_song.py --fresh-only    # only the fresh-process CPU figures

Fresh process (what a user's first song costs, issue 27): CPU seconds (user + system,
``resource.getrusage`` of the child) of a new Python process that imports the engine and
opens one song, interpreter start-up included: cold = an empty song cache
(``FURITSUKE_CACHE`` a new temporary folder) and an empty numba cache
(``NUMBA_CACHE_DIR`` likewise, as a new user has); "cold again" = a new song cache but
the numba cache the cold run left; warm = the song cache the cold run filled.
Cold: analysis with the cache disabled (decode, features, beat tracking, grid), in-process.
Warm: ``Song.load`` from the cache (hash the file, read the .npz, rebuild the grid).
Memory: peak resident set (VmHWM) of a child process analysing a generated 30-minute
stereo 44.1 kHz song (written as FLAC, so the input itself is compressed), and
the peak of Python allocations (tracemalloc) during its analysis.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

DATA = Path(os.environ.get("FURITSUKE_DATA", REPO.parent / "shared" / "data"))

_FRESH = r"""
import sys
sys.path.insert(0, {repo!r})
from engine.music.song import Song
s = Song.load(sys.argv[1])
print(len(s.bars), round(s.tempo, 2), int(any(m.split(".")[0] in ("librosa", "numba", "scipy") for m in sys.modules)))
"""


def _child_cpu(args: list[str], env: dict) -> tuple[float, str]:
    """CPU seconds (user + system) of one child process, and its output."""
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run([sys.executable, *args], env=env, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode != 0:
        raise SystemExit(f"child failed: {out.stderr.strip()[-400:]}")
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), out.stdout.strip()


def bench_fresh(music: Path) -> None:
    songs = sorted(p for p in music.iterdir() if p.suffix.lower() in {".wav", ".flac", ".ogg", ".mp3"})
    floor, _ = _child_cpu(["-c", "import numpy"], dict(os.environ))
    print(f"FRESH: CPU s of a new process opening one song (Python + numpy alone: {floor:.2f} s); "
          f"'heavy': whether librosa, numba or scipy was imported")
    print(f"{'song':58s} {'dur s':>6s} {'cold':>6s} {'again':>6s} {'warm':>6s} {'heavy':>6s}")
    one_minute = []
    for p in songs:
        with tempfile.TemporaryDirectory() as numba_dir, tempfile.TemporaryDirectory() as cache, \
                tempfile.TemporaryDirectory() as cache2:
            env = dict(os.environ, NUMBA_CACHE_DIR=numba_dir, FURITSUKE_CACHE=cache)
            code = ["-c", _FRESH.format(repo=str(REPO)), str(p)]
            cold, out = _child_cpu(code, env)
            again, _ = _child_cpu(code, dict(env, FURITSUKE_CACHE=cache2))
            warm, _ = _child_cpu(code, env)
        import soundfile as sf

        dur = sf.info(str(p)).duration
        if 50 <= dur <= 70:
            one_minute.append(cold)
        print(f"{p.name[:58]:58s} {dur:6.1f} {cold:6.2f} {again:6.2f} {warm:6.2f} "
              f"{'yes' if out.split()[-1] == '1' else 'no':>6s}")
    if one_minute:
        print(f"FRESH: one-minute songs cold {max(one_minute):.2f} s of CPU at most (target <= 1.5)")


_CHILD = r"""
import resource, sys, time, tracemalloc
sys.path.insert(0, {repo!r})
import soundfile, soxr  # imports done before measuring
from engine.music.song import Song


def peak_rss_kb():
    # VmHWM belongs to this process image (ru_maxrss survives exec on Linux, so it
    # would report the parent's peak)
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


base = peak_rss_kb()
if {trace!r}:
    tracemalloc.start()
t = time.perf_counter()
s = Song.load({path!r}, cache_dir=False)
el = time.perf_counter() - t
cur, peak = tracemalloc.get_traced_memory() if {trace!r} else (0, 0)
rss = peak_rss_kb()
print(f"{{s.duration:.1f}} {{el:.2f}} {{peak / 2**20:.1f}} {{rss / 1024:.1f}} {{base / 1024:.1f}} {{len(s.bars)}} {{s.tempo:.1f}}")
"""


def bench_real(music: Path, repeats: int) -> None:
    from engine.music.song import Song

    songs = sorted(p for p in music.iterdir() if p.suffix.lower() in {".wav", ".flac", ".ogg", ".mp3"})
    Song.load(songs[0], cache_dir=False)  # imports and first allocations once
    total_audio = total_cold = total_warm = 0.0
    with tempfile.TemporaryDirectory() as cache:
        print(f"{'song':58s} {'dur s':>7s} {'BPM':>6s} {'bars':>5s} {'conf':>5s} {'cold s':>7s} {'s/min':>6s} {'warm ms':>8s}")
        for p in songs:
            cold = []
            for _ in range(repeats):
                t = time.perf_counter()
                s = Song.load(p, cache_dir=False)
                cold.append(time.perf_counter() - t)
            Song.load(p, cache_dir=cache)  # fill the cache
            warm = []
            for _ in range(max(3, repeats)):
                t = time.perf_counter()
                Song.load(p, cache_dir=cache)
                warm.append(time.perf_counter() - t)
            c, w = min(cold), min(warm)
            total_audio += s.duration
            total_cold += c
            total_warm += w
            print(f"{p.name[:58]:58s} {s.duration:7.1f} {s.tempo:6.1f} {len(s.bars):5d} {s.confidence:5.2f} "
                  f"{c:7.2f} {c / (s.duration / 60):6.2f} {w * 1000:8.1f}")
    print(f"ALL: {total_audio / 60:.1f} min of audio, cold {total_cold / (total_audio / 60):.2f} s per minute "
          f"(target < 3), warm {1000 * total_warm / len(songs):.1f} ms per song (target < 50)")


def bench_long(minutes: float) -> None:
    import numpy as np
    import soundfile as sf

    sr = 44100
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / f"long_{minutes:g}min.flac"
        # a 128 BPM kick/hat loop with a slow swell, written block by block
        beat = int(sr * 60 / 128)
        t = np.arange(beat) / sr
        kick = np.sin(2 * np.pi * np.cumsum(50 + 100 * np.exp(-t * 30)) / sr) * np.exp(-t * 18)
        rng = np.random.default_rng(0)
        total = int(minutes * 60 * sr)
        with sf.SoundFile(str(path), "w", sr, 2, format="FLAC") as f:
            written = 0
            while written < total:
                n = min(beat * 64, total - written)
                reps = -(-n // beat)
                block = np.tile(kick, reps)[:n] * 0.5
                block += 0.05 * rng.standard_normal(n) * np.tile(np.exp(-t * 60), reps)[:n]
                block *= 0.6 + 0.4 * np.sin(2 * np.pi * (written + np.arange(n)) / (sr * 90.0))
                f.write(np.stack([block, block * 0.9], axis=1).astype(np.float32))
                written += n
        size = path.stat().st_size / 2**20
        def child(trace):
            out = subprocess.run([sys.executable, "-c", _CHILD.format(repo=str(REPO), path=str(path), trace=trace)],
                                 capture_output=True, text=True, check=True)
            return out.stdout.split()

        dur, el, _, rss, base, bars, tempo = child(False)  # time and RSS without tracing overhead
        tpeak = child(True)[2]
        print(f"LONG: {float(dur) / 60:.1f} min stereo 44.1 kHz FLAC ({size:.0f} MB): cold {float(el):.1f} s "
              f"({float(el) / (float(dur) / 60):.2f} s per minute), {bars} bars at {tempo} BPM")
        print(f"LONG: peak RSS of the whole process {float(rss):.0f} MB (numpy/soxr/soundfile imports "
              f"alone peak at {float(base):.0f} MB); peak Python/numpy allocations during the analysis "
              f"(tracemalloc) {float(tpeak):.0f} MB; the raw 44.1 kHz stereo float32 samples would be "
              f"{float(dur) * sr * 2 * 4 / 2**20:.0f} MB")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--music", type=Path, default=DATA / "music")
    ap.add_argument("--repeats", type=int, default=2, help="cold runs per song (the best is shown)")
    ap.add_argument("--long-minutes", type=float, default=30.0)
    ap.add_argument("--fresh-only", action="store_true", help="only the fresh-process CPU figures")
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")
    if args.music.is_dir():
        bench_fresh(args.music)
        if args.fresh_only:
            return
        bench_real(args.music, args.repeats)
    else:
        print(f"no real songs at {args.music} (set FURITSUKE_DATA)")
    if args.long_minutes > 0:
        bench_long(args.long_minutes)


if __name__ == "__main__":
    main()
