"""Song analysis speed and memory. Prints figures; asserts nothing.

    python bench/bench_song.py                 # real songs (cold, warm) + a 30-minute song
    python bench/bench_song.py --long-minutes 0   # skip the long song

Cold: analysis with the cache disabled (decode, features, beat tracking, grid).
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

_CHILD = r"""
import resource, sys, time, tracemalloc
sys.path.insert(0, {repo!r})
import librosa, numba, scipy.signal, soxr  # imports done before measuring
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
    Song.load(songs[0], cache_dir=False)  # warm up numba/librosa once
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
        print(f"LONG: peak RSS of the whole process {float(rss):.0f} MB (numpy/scipy/librosa/numba imports "
              f"alone peak at {float(base):.0f} MB); peak Python/numpy allocations during the analysis "
              f"(tracemalloc) {float(tpeak):.0f} MB; the raw 44.1 kHz stereo float32 samples would be "
              f"{float(dur) * sr * 2 * 4 / 2**20:.0f} MB")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--music", type=Path, default=DATA / "music")
    ap.add_argument("--repeats", type=int, default=2, help="cold runs per song (the best is shown)")
    ap.add_argument("--long-minutes", type=float, default=30.0)
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")
    if args.music.is_dir():
        bench_real(args.music, args.repeats)
    else:
        print(f"no real songs at {args.music} (set FURITSUKE_DATA)")
    if args.long_minutes > 0:
        bench_long(args.long_minutes)


if __name__ == "__main__":
    main()
