"""The built-in demo: deterministic song and moves, feet on the floor, beats on
speed minima, imported through the ordinary library code, analysable song."""
from __future__ import annotations

import threading
import wave
from itertools import combinations
from pathlib import Path

import numpy as np
import pytest

from engine.demo import bundle as demo
from engine.demo import moves as demo_moves
from engine.demo import synth
from engine.formats.bvh import write_bvh
from engine.library.store import Library
from engine.motion.skeleton import J


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    return demo.ensure_demo(tmp_path_factory.mktemp("furitsuke_home"))


def _read_wav(path):
    with wave.open(str(path), "rb") as w:
        assert w.getframerate() == synth.SAMPLE_RATE
        assert w.getsampwidth() == 2
        ch = w.getnchannels()
        data = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2").reshape(-1, ch)
    return data


def _bar_rms(samples, bar):
    a = int(bar.start * synth.SAMPLE_RATE)
    b = int((bar.start + synth.BAR) * synth.SAMPLE_RATE)
    x = samples[a:b].astype(np.float64) / 32768.0
    return float(np.sqrt(np.mean(x**2)))


def test_song_is_deterministic_and_well_formed(built):
    samples = _read_wav(built.song_path)
    again = synth.to_int16(synth.render())
    assert np.array_equal(samples, again)
    seconds = len(samples) / synth.SAMPLE_RATE
    assert 60.0 <= seconds <= 90.0
    assert samples.shape[1] == 2
    assert np.abs(samples).max() < 32767  # not clipped


def test_loud_sections_are_louder_than_quiet_ones(built):
    samples = _read_wav(built.song_path)
    plan = synth.bar_plan()
    loud = [_bar_rms(samples, b) for b in plan if b.section in ("chorus", "outro")]
    quiet = [_bar_rms(samples, b) for b in plan if b.section in ("intro", "breakdown")]
    assert min(loud) > 2.0 * max(quiet)
    # Before the first downbeat there is only the quiet pad.
    lead = samples[: int(synth.FIRST_DOWNBEAT * synth.SAMPLE_RATE * 0.9)].astype(np.float64) / 32768.0
    assert np.sqrt(np.mean(lead**2)) < min(quiet)


def test_bvh_files_are_deterministic(built, tmp_path):
    assert len(demo_moves.MOVES) >= 24
    assert len({m.name for m in demo_moves.MOVES}) == len(demo_moves.MOVES)
    for move in demo_moves.MOVES:
        out = tmp_path / f"{move.name}.bvh"
        write_bvh(out, demo_moves.build_motion(move), scale=100.0)
        assert out.read_bytes() == (built.moves_dir / out.name).read_bytes(), move.name


def test_feet_stay_on_the_floor(built):
    with Library.open(built.library_path) as lib:
        takes = {t.path: t for t in lib.takes}
        for move in demo_moves.MOVES:
            take = takes[str(built.moves_dir / f"{move.name}.bvh")]
            motion = lib.take_motion(take.id)
            low = demo_moves.lowest_foot_point(motion)
            assert low.min() > -0.005, move.name
            on_floor = np.mean(np.abs(low) < 0.005)
            if "up" in move.keys:  # jumps: off the floor only between beats, and not too high
                beats = demo_moves.LEAD_FRAMES + demo_moves.FRAMES_PER_BEAT * np.arange(17)
                assert np.abs(low[beats]).max() < 0.005, move.name
                assert low.max() < 0.3 and on_floor >= 0.3, (move.name, on_floor)
            else:
                assert on_floor >= 0.999, (move.name, on_floor)


def test_moves_hit_their_poses_on_the_beat():
    fpb = demo_moves.FRAMES_PER_BEAT
    for move in demo_moves.MOVES:
        m = demo_moves.build_motion(move)
        pos = m.world_positions() - m.root_pos[:, None, :] * np.array([1.0, 0.0, 1.0])
        speed = np.linalg.norm(np.diff(pos, axis=0), axis=-1).sum(axis=1)
        speed = np.concatenate([[speed[0]], speed])  # speed[f] ~ motion arriving at frame f
        beats = demo_moves.LEAD_FRAMES + fpb * np.arange(1, 16)
        hits = [speed[b - 1 : b + 2].min() <= 0.5 * speed[b - fpb // 2 : b + fpb // 2 + 1].max() for b in beats]
        assert np.mean(hits) >= 0.8, (move.name, np.mean(hits))


def test_moves_differ_from_each_other():
    first_bar = slice(demo_moves.LEAD_FRAMES, demo_moves.LEAD_FRAMES + 4 * demo_moves.FRAMES_PER_BEAT)
    poses = {}
    for move in demo_moves.MOVES:
        m = demo_moves.build_motion(move)
        pos = m.world_positions()[first_bar]
        poses[move.name] = pos - pos[:, J["Hips"] : J["Hips"] + 1] * np.array([1.0, 0.0, 1.0])
    for a, b in combinations(poses, 2):
        rms = float(np.sqrt(np.mean(np.sum((poses[a] - poses[b]) ** 2, axis=-1))))
        assert rms > 0.02, (a, b, rms)


def test_library_holds_every_bar_mirrored(built):
    with Library.open(built.library_path) as lib:
        assert len(lib.takes) == len(demo_moves.MOVES)
        assert all(t.n_segments == 2 * demo_moves.BARS_PER_TAKE for t in lib.takes)
        assert all(abs(t.bpm - demo_moves.BPM) < 1e-6 for t in lib.takes)
        segs = lib.segments
        assert len(segs) >= 2 * 48
        assert sum(s.mirrored for s in segs) == len(segs) // 2
        # Natural successors: every bar but a take's last has one.
        assert sum(s.next_id is not None for s in segs) == len(segs) - 2 * len(lib.takes)
        intensity = np.array([s.intensity for s in segs])
        assert intensity.max() > 3.0 * intensity.min()  # quiet to energetic


def test_song_analyses_on_the_synthesised_grid(built):
    from engine.music.song import Song

    song = Song.load(built.song_path, cache_dir=False)  # the tracker, not the demo's known beats
    assert abs(song.tempo - synth.BPM) <= 1.0
    plan = synth.bar_plan()
    starts = np.array([b.start for b in song.bars])
    true = np.array([b.start for b in plan])
    assert abs(len(starts) - len(true)) <= 1
    # Every tracked bar starts within 60 ms of a synthesised downbeat.
    err = np.abs(starts[:, None] - true[None, :]).min(axis=1)
    assert err.max() < 0.06, err.max()
    norm = np.asarray(song.bar_intensity_norm)
    by_start = {round(b.start): b.section for b in plan}
    loud = [n for s, n in zip(starts, norm) if by_start.get(round(s)) in ("chorus", "outro")]
    quiet = [n for s, n in zip(starts, norm) if by_start.get(round(s)) in ("intro", "breakdown")]
    assert np.mean(loud) > np.mean(quiet) + 0.4


def test_second_call_is_instant_and_changes_nothing(built):
    before = {p: p.stat().st_mtime_ns for p in (built.song_path, built.library_path)}
    again = demo.ensure_demo(built.song_path.parents[1])
    assert again == built
    assert {p: p.stat().st_mtime_ns for p in before} == before


def test_stale_or_incomplete_demo_is_not_current(built, tmp_path, monkeypatch):
    folder = built.song_path.parent
    assert demo.is_current(folder)
    monkeypatch.setattr(demo, "DEMO_VERSION", demo.DEMO_VERSION + "-next")
    assert not demo.is_current(folder)
    monkeypatch.undo()
    assert not demo.is_current(tmp_path)


def test_rebuild_on_new_version_and_concurrent_callers_build_once(tmp_path, monkeypatch):
    home = tmp_path / "home"
    folder = demo.demo_folder(home)
    folder.mkdir(parents=True)
    (folder / demo.STAMP_NAME).write_text('{"format": "furitsuke-demo", "version": "0"}')
    (folder / demo.SONG_NAME).write_bytes(b"old")
    results, errors = [], []

    def call():
        try:
            results.append(demo.ensure_demo(home))
        except Exception as err:  # noqa: BLE001 - reported below
            errors.append(err)

    threads = [threading.Thread(target=call) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert not errors, errors
    assert len(results) == 2 and results[0] == results[1]
    assert demo.is_current(folder)
    assert results[0].song_path.stat().st_size > 1000
    with Library.open(results[0].library_path) as lib:
        assert len(lib.takes) == len(demo_moves.MOVES)
    assert not (folder / ".building").exists()


@pytest.mark.parametrize("damage", ["library-garbage", "library-truncated", "song-changed"])
def test_a_damaged_demo_is_rebuilt_not_reported(tmp_path, damage):
    home = tmp_path / "home"
    paths = demo.ensure_demo(home)
    folder = paths.song_path.parent
    if damage == "library-garbage":
        for suffix in ("-wal", "-shm"):
            Path(str(paths.library_path) + suffix).unlink(missing_ok=True)
        paths.library_path.write_bytes(b"\x00garbage" * 512)
    elif damage == "library-truncated":
        for suffix in ("-wal", "-shm"):
            Path(str(paths.library_path) + suffix).unlink(missing_ok=True)
        data = paths.library_path.read_bytes()
        paths.library_path.write_bytes(data[: len(data) // 3])
    else:
        data = bytearray(paths.song_path.read_bytes())
        data[-1000:] = b"\x00" * 1000
        paths.song_path.write_bytes(bytes(data))
    assert not demo.is_current(folder)
    again = demo.ensure_demo(home)
    assert demo.is_current(folder)
    with Library.open(again.library_path) as lib:
        assert len(lib.takes) == len(demo_moves.MOVES)


def test_the_demo_opens_on_its_true_beats_which_the_tracker_agrees_with(built, tmp_path):
    """A first start skips beat tracking (and its compilation) for the demo song:
    its beats are the synthesiser's grid, which the tracker finds within 60 ms."""
    from engine.music.song import Song

    known = demo.load_song(built, cache_dir=tmp_path / "cache")
    beats, tempo = demo.song_beats()
    assert np.allclose(known.beats, beats) and known.tempo == tempo
    assert known.n_bars == synth.N_BARS
    tracked = Song.load(built.song_path, cache_dir=False)
    err = np.abs(tracked.beats[:, None] - known.beats[None, :]).min(axis=1)
    assert err.max() < 0.06, err.max()
    assert tracked.n_bars == known.n_bars
    # the analysis is cached like any song's: a second open reads it
    again = Song.load(built.song_path, cache_dir=tmp_path / "cache")
    assert np.array_equal(again.beats, known.beats)


def test_the_song_is_analysed_aside_while_the_moves_are_built(tmp_path):
    """ensure_demo(song_cache_dir=...) leaves the song's analysis in that cache
    (made by a second process), the same analysis load_song makes in-process."""
    cache = tmp_path / "cache"
    paths = demo.ensure_demo(tmp_path / "home", song_cache_dir=cache)
    entries = list((cache / "songs").glob("*.npz"))
    assert len(entries) == 1, "the song was not analysed aside"
    aside = demo.load_song(paths, cache_dir=cache)
    here = demo.load_song(paths, cache_dir=False)
    assert np.array_equal(aside.beats, here.beats)
    assert np.allclose(aside.bar_intensity, here.bar_intensity)


def test_the_first_dance_is_kept_and_reused_only_for_what_it_was_made_from(built, tmp_path, monkeypatch):
    """A start after the first reads the demo's dance instead of generating it:
    the same dance as generating it, and made again for other settings or a
    changed library."""
    from engine.dance import compose

    cache = tmp_path / "cache"
    song = demo.load_song(built, cache_dir=cache)
    with Library.open(built.library_path) as lib:
        fresh = demo.first_dance(lib, song, music_weight=1.0, fps=30)
        made = demo.first_dance(lib, song, music_weight=1.0, fps=30, cache_dir=cache)
        calls = []
        real = compose.generate
        monkeypatch.setattr(compose, "generate", lambda *a, **k: calls.append(k) or real(*a, **k))
        kept = demo.first_dance(lib, song, music_weight=1.0, fps=30, cache_dir=cache)
        assert calls == [], "the kept dance was generated again"
        for d in (made, kept):
            assert np.array_equal(d.assignments, fresh.assignments)
            assert np.allclose(d.motion.local_rot, fresh.motion.local_rot)
            assert np.allclose(d.motion.root_pos, fresh.motion.root_pos)
        other = demo.first_dance(lib, song, music_weight=0.3, fps=30, cache_dir=cache)
        assert len(calls) == 1 and other.music_weight == 0.3
        monkeypatch.setattr(Library, "revision", property(lambda self: "changed:1"))
        demo.first_dance(lib, song, music_weight=1.0, fps=30, cache_dir=cache)
        assert len(calls) == 2, "a changed library reused the old dance"
    assert len(list((cache / "demo_dance").glob("*.npz"))) == 3


def test_the_demo_can_be_built_by_another_process_reporting_its_progress(tmp_path, monkeypatch):
    """ensure_demo(aside=True): the build runs in a child process (the editor's
    interpreter is left to its window), its progress arrives here, and the demo
    it leaves is the one built here (same files)."""
    def not_here(*args, **kwargs):
        raise AssertionError("built in this process")

    monkeypatch.setattr(demo, "_build", not_here)
    seen, messages = [], []
    paths = demo.ensure_demo(tmp_path / "aside", aside=True,
                             progress=demo.Progress(lambda f, m: (seen.append((f, str(m))), messages.append(m))))
    assert demo.is_current(paths.library_path.parent)
    assert not (paths.library_path.parent / ".building").exists()
    fractions = [f for f, _ in seen]
    assert len(seen) >= 10 and fractions == sorted(fractions) and fractions[-1] == pytest.approx(1.0)
    assert any("made move" in m for _, m in seen)
    assert any(getattr(m, "code", "") == "progress.demo_move" for m in messages), "the messages lost their codes"
    monkeypatch.undo()
    here = demo.ensure_demo(tmp_path / "here")
    assert paths.song_path.read_bytes() == here.song_path.read_bytes()
    with Library.open(paths.library_path) as a, Library.open(here.library_path) as b:
        assert len(a) == len(b) and [Path(s.source_path).name for s in map(a.segment, a.ids)] == \
            [Path(s.source_path).name for s in map(b.segment, b.ids)]


def test_a_cancelled_build_aside_stops_the_child_and_frees_the_demo(tmp_path):
    from engine.errors import Cancelled

    progress = demo.Progress()
    calls = []

    def cancel_soon(f, m):
        calls.append(f)
        if len(calls) == 3:
            progress.cancel()

    progress._callback = cancel_soon
    with pytest.raises(Cancelled):
        demo.ensure_demo(tmp_path, progress=progress, aside=True)
    folder = demo.demo_folder(tmp_path)
    assert not (folder / ".building").exists() and not demo.is_current(folder)
    demo.ensure_demo(tmp_path)  # and it can be built afterwards
    assert demo.is_current(folder)
