"""A group's cost and figures (issue 26): generating for N dancers against one, and the group evaluation.

Times (CPU seconds, so a busy machine changes both sides alike) ``compose.generate`` for one
dancer (the least of ``--solo-runs``) and ``generate_group`` for N dancers (the least of
``--group-runs``), the two in turn for each mode, and prints the ratio (target ≤ 3 for 6
dancers on a 3-minute song); the wall seconds too, each the least of the same runs (on a
busy machine a wall figure says more about the load than the code). Then, for every formation preset and mode, the group figures of
``engine.group.evaluate.evaluate_group``: intersection frames (target 0), the smallest
clearance, the formation error at keyframes (target ≤ 5 cm), unison synchrony (≤ 1 frame),
skating during travel against half the source takes', that skating by the travel's speed
(:func:`skating_by_speed`: the spot's speed at each contact frame, in :data:`SPEED_BANDS`), and the furthest a
root went past the stage's edges (``off_stage_m``, target 0). The formation changes every
``--every`` bars between the preset and the preset with the dancers' order reversed (everyone
crosses: the hard case), travelling over the ``--counts`` before each change (default 8: the
outer dancers of a line of six cross 7.5 m).

    python bench/bench_group.py --db LIB.sqlite --songs SONG [SONG ...] [--dancers 3 6]
        [--presets line v diagonal circle rows] [--modes own unison mirror canon:2] [--fps 30] [--json OUT]
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from engine.dance import compose  # noqa: E402
from engine.dance import evaluate as ev  # noqa: E402
from engine.group import evaluate as gev  # noqa: E402
from engine.group import stage as st  # noqa: E402
from engine.group.group import generate_group  # noqa: E402
from engine.library.store import Library  # noqa: E402
from engine.music.song import Song  # noqa: E402


SPEED_BANDS = (0.0, 1.0, 2.0, 3.0, 4.0)  # m/s, a band's lower edge (the last open above)


def skating_by_speed(group, bands=SPEED_BANDS) -> np.ndarray:
    """``(len(bands), 2)`` foot-frames: skating and in contact during every dancer's travels (as
    ``engine.group.evaluate.travel_skating`` counts them: each travel's own floor), by the speed
    of the travelling spot at that frame (the dancer's path, not its dance's own steps)."""
    out = np.zeros((len(bands), 2), dtype=np.int64)
    for d, m in enumerate(group.motions):
        pos = m.world_positions()
        toes = [list(m.skeleton.names).index(f"{side}ToeBase") for side in ("Left", "Right")]
        for tr in group.travels:
            if tr.dancer != d or not tr.changes_spot:
                continue
            frames = slice(*(int(v) for v in np.clip(np.ceil(np.array([tr.t0, tr.t1]) * m.fps - 1e-6), 0, len(pos))))
            if frames.stop - frames.start < 3:
                continue
            p = ev.resample_positions(pos[frames][:, toes], m.fps, ev.SKATING_FPS)  # as the figure reads
            contact = p[..., 1] - np.percentile(p[..., 1], 1) < ev.CONTACT_HEIGHT
            skate = contact & (np.linalg.norm(np.gradient(p[..., [0, 2]], axis=0), axis=-1) * ev.SKATING_FPS
                               > ev.SKATE_SPEED)
            t = frames.start / m.fps + np.arange(len(p)) / ev.SKATING_FPS
            dots = st.travel_points(tr, st.travel_progress(tr, t))
            speed = np.linalg.norm(np.gradient(dots, axis=0), axis=-1) * ev.SKATING_FPS
            band = np.searchsorted(bands, speed, side="right") - 1
            np.add.at(out[:, 0], band, skate.sum(axis=1))
            np.add.at(out[:, 1], band, contact.sum(axis=1))
    return out


def band_text(counts, bands=SPEED_BANDS) -> str:
    names = [f"{lo:g}-{hi:g}" for lo, hi in zip(bands, bands[1:])] + [f">{bands[-1]:g}"]
    return "  ".join(f"{n} {s / c:.3f} ({c})" if c else f"{n} -" for n, (s, c) in zip(names, counts))


def changing_formations(name: str, n: int, n_bars: int, every: int, counts=None) -> list:
    spots = st.preset(name, n)
    return [st.Formation(b, spots if (b // every) % 2 == 0 else tuple(reversed(spots)), travel_counts=counts)
            for b in range(0, n_bars, every)]


def grid_song(minutes: float, bpm: float = 120.0, seed: int = 1):
    """A song's bar grid and intensities without audio: ``minutes`` at ``bpm`` (the shared songs
    are at most 133 s; the cost target is for three minutes)."""
    beat = 60.0 / bpm
    n_bars = int(minutes * 60 / (4 * beat))
    beats = 0.5 + beat * np.arange(4 * n_bars + 1)
    inten = np.random.default_rng(seed).random(n_bars)
    norm = np.argsort(np.argsort(inten)) / max(n_bars - 1, 1)
    return SimpleNamespace(path=f"grid-{minutes:g}min-{bpm:g}bpm", beats=beats,
                           bar_beats=np.stack([beats[4 * i:4 * i + 5] for i in range(n_bars)]),
                           duration=float(beats[-1] + 1.0), bar_intensity=inten, bar_intensity_norm=norm)


def cpu(fn):
    c0 = time.process_time()
    out = fn()
    return out, time.process_time() - c0


def cpu_wall(fn) -> tuple[float, float]:
    """``fn()``'s CPU seconds (this process) and wall seconds."""
    w0 = time.perf_counter()
    secs = cpu(fn)[1]
    return secs, time.perf_counter() - w0


def bench_cost(lib, song, n, every, modes, solo_runs=3, group_runs=1):
    """Each group's least CPU of ``group_runs`` against one dancer's least of ``solo_runs`` timed
    in turn with them (solo, group, solo, group, ...), so that a machine whose load drifts during
    the run weighs on both sides of the ratio alike."""
    solo = lambda: compose.generate(lib, song, {})  # noqa: E731
    solo()  # the library's features and arrays loaded once, as in the editor
    rows = []
    for changes in (False, True):
        forms = changing_formations("line", n, len(song.bar_beats), every if changes else 10 ** 6)
        how = f"the line reversed every {every} bars" if changes else "one line"
        for mode in modes:
            solos, groups = [], []
            for i in range(max(solo_runs, group_runs)):
                if i < solo_runs:
                    solos.append(cpu_wall(solo))
                if i < group_runs:
                    groups.append(cpu_wall(lambda: generate_group(lib, song, n, formations=forms, mode=mode)))
            (one, one_wall), (group, group_wall) = np.min(solos, axis=0), np.min(groups, axis=0)
            print(f"{Path(song.path).name}: {song.duration:.0f} s, {len(song.bar_beats)} bars; one dancer {one:.2f} s "
                  f"CPU, {n} dancers ({mode}, {how}) {group:.2f} s CPU: {group / one:.2f}×; wall {one_wall:.2f} s "
                  f"and {group_wall:.2f} s: {group_wall / one_wall:.2f}×", flush=True)
            rows.append({"song": Path(song.path).name, "dancers": n, "mode": mode, "formation_changes": changes,
                         "one_cpu_s": float(one), "group_cpu_s": float(group), "ratio": float(group / one),
                         "one_wall_s": float(one_wall), "group_wall_s": float(group_wall),
                         "wall_ratio": float(group_wall / one_wall)})
    return rows


def bench_figures(lib, song, n, preset, mode, every, counts, fps=30):
    forms = changing_formations(preset, n, len(song.bar_beats), every, counts)
    g, secs = cpu(lambda: generate_group(lib, song, n, formations=forms, mode=mode, fps=fps))
    r = gev.evaluate_group(g, song, library=lib, one_dancer=False)
    source = r["source_skating_ratio"]
    sync = [s["synchrony_frames"] for s in r["spans"] if s["synchrony_frames"] is not None]
    row = {"song": Path(song.path).name, "dancers": n, "preset": preset, "mode": mode, "fps": fps, "cpu_s": secs,
           "intersection_frames": r["intersection_frames"], "min_clearance_m": r["min_clearance_m"],
           "formation_error_m": r["formation_error_m"], "off_stage_m": r["off_stage_m"],
           "synchrony_frames": max(sync) if sync else None,
           "travel_skating_ratio": r["travel_skating_ratio"], "source_skating_ratio": source,
           "actions": len(r["solve"]["actions"]), "unsolved": len(r["solve"]["unsolved"]),
           "kinds": sorted({a["kind"] for a in r["solve"]["actions"]}),
           "skating_by_speed": skating_by_speed(g).tolist()}

    def f(v, spec):
        return "-" if v is None else format(v, spec)

    print(f"{row['song'][:24]:24s} n={n} {preset:8s} {mode:8s} overlap {row['intersection_frames']:4d}  "
          f"clear {f(row['min_clearance_m'], '.3f')} m  form {f(row['formation_error_m'], '.3f')} m  "
          f"off {row['off_stage_m']:.2f} m  "
          f"sync {f(row['synchrony_frames'], '.1f')} fr  travel skate {f(row['travel_skating_ratio'], '.3f')} "
          f"(source {f(source, '.3f')})  fixes {row['actions']} {','.join(row['kinds'])}  unsolved {row['unsolved']}  "
          f"{secs:.1f} s", flush=True)
    print(f"    skating by travel speed, m/s (contact frames): {band_text(row['skating_by_speed'])}", flush=True)
    for u in r["solve"]["unsolved"]:
        print("    unsolved:", u["text"], flush=True)
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--db", required=True)
    ap.add_argument("--songs", nargs="*", default=[])
    ap.add_argument("--dancers", nargs="+", type=int, default=[3, 6])
    ap.add_argument("--presets", nargs="+", default=list(st.PRESETS))
    ap.add_argument("--modes", nargs="+", default=["own", "unison", "mirror", "canon:2"])
    ap.add_argument("--every", type=int, default=8, help="bars between formation changes")
    ap.add_argument("--counts", type=int, default=8, help="counts each travel takes (the editor's default is 4)")
    ap.add_argument("--fps", type=int, default=30, help="the dances' frame rate (figures only)")
    ap.add_argument("--cache", default=None, help="song analysis cache folder")
    ap.add_argument("--no-cost", action="store_true", help="skip the timing")
    ap.add_argument("--minutes", type=float, default=3.0, help="the timed song's length (a 120 BPM grid)")
    ap.add_argument("--solo-runs", type=int, default=3, help="one dancer's time: the least of these runs")
    ap.add_argument("--group-runs", type=int, default=1, help="the group's time: the least of these runs")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    lib = Library.open(a.db)
    out = {"cost": [], "figures": []}
    if not a.no_cost:
        out["cost"] += bench_cost(lib, grid_song(a.minutes), max(a.dancers), a.every, a.modes, a.solo_runs,
                                  a.group_runs)
    for path in a.songs:
        song = Song.load(path, cache_dir=a.cache) if a.cache else Song.load(path)
        for n in a.dancers:
            for preset in a.presets:
                for mode in a.modes:
                    out["figures"].append(bench_figures(lib, song, n, preset, mode, a.every, a.counts, a.fps))
    rows = out["figures"]
    if rows:
        print(f"overall: overlap frames {sum(r['intersection_frames'] for r in rows)} in {len(rows)} runs; "
              f"formation error ≤ {max(r['formation_error_m'] for r in rows):.3f} m; "
              f"off the stage ≤ {max(r['off_stage_m'] for r in rows):.2f} m; "
              f"travel skating ≤ {np.nanmax([r['travel_skating_ratio'] or np.nan for r in rows]):.3f}", flush=True)
        for n in sorted({r["dancers"] for r in rows}):
            some = [r for r in rows if r["dancers"] == n]
            skating = sorted(r["travel_skating_ratio"] for r in some if r["travel_skating_ratio"] is not None)
            print(f"{n} dancers: runs at 0 overlap {sum(r['intersection_frames'] == 0 for r in some)}/{len(some)}; "
                  f"travel skating median {np.median(skating):.3f}, worst {skating[-1]:.3f}; by speed: "
                  f"{band_text(np.sum([r['skating_by_speed'] for r in some], axis=0))}", flush=True)
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1))
    lib.close()


if __name__ == "__main__":
    main()
