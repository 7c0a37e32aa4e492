"""A take that comes with its song: the song's beats and bars cut the take (issue 23, item 5).

MMD dances and many mocap sets are distributed with the music they were danced to.
Then the beats need not be guessed from the body: the song's own beats and bars
(:class:`engine.music.song.Song`, read into a :class:`SongGrid`) are mapped into the
take's frames and the take is cut on the song's bars, one segment per bar.

What is left to find is the take's **offset** against the song: the song time (s) at
the take's first frame (``--offset`` gives it). :func:`find_offset` aligns the take's
kinematic beats (``motion_curves.kinematic_minima``, the moments a dancer "hits" a
pose) to the song's beats: every offset on a ``COARSE_STEP_S`` grid, refined to
``FINE_STEP_S``, scores the share of the take's minima that land on a song beat (each
counts ``exp(-d²/2σ²)``, ``d`` its distance to the nearest beat, σ ``BEAT_SIGMA_S``; a
minimum outside the song counts nothing). Offsets range from half the take before the
song to half the take after its end, so a take may start before its music or end after it.

A steady song repeats itself every beat, so the offset one beat away can fit as well:
the fit is **ambiguous** when the best offset at least half a beat from the winner
scores ``AMBIGUOUS_RATIO`` of it or more, and then says which offset that is (the
creator gives the right one with ``--offset``). docs/decisions/016-song-offset.md
gives the measured accuracy.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from engine.errors import InputError
from engine.library.motion_tempo import MotionTempo
from engine.messages import msg

BEAT_SIGMA_S = 0.03  # a minimum 30 ms off a beat counts 0.61, 60 ms off 0.14 (decision 016: 20, 30, 40 ms tried)
COARSE_STEP_S = 0.01
FINE_STEP_S = 0.001
AMBIGUOUS_RATIO = 0.9
MIN_FIT = 0.2  # fewer minima on beats than this: the take does not follow this song (warned)
# What a take cut on its song records with it (the sources manifest, so a rebuild cuts the same):
# the song's absolute path and content hash, the offset (s), whether it was given, its fit and rival.
SONG_KEYS = ("song", "song_sha256", "offset", "offset_given", "offset_fit", "offset_rival")


@dataclass(frozen=True)
class SongGrid:
    """The song's beat grid as the library needs it (seconds from the song's start).

    ``beats (B,)`` every beat; ``bar_beats (n_bars, 5)`` each bar's four beats and the
    next bar's downbeat; ``tempo`` BPM; ``path``, ``sha256`` of the file's bytes."""

    path: str
    sha256: str
    duration: float
    tempo: float
    beats: np.ndarray
    bar_beats: np.ndarray

    @classmethod
    def from_song(cls, song) -> "SongGrid":
        return cls(str(song.path), song.sha256, float(song.duration), float(song.tempo),
                   np.asarray(song.beats, dtype=np.float64), np.asarray(song.bar_beats, dtype=np.float64))

    @property
    def downbeats(self) -> np.ndarray:
        """``(n_bars + 1,)`` s: every bar's downbeat and the end of the last bar."""
        if not len(self.bar_beats):
            return np.zeros(0)
        return np.concatenate([self.bar_beats[:, 0], self.bar_beats[-1:, -1]])


@dataclass(frozen=True)
class SongOffset:
    """Where a take sits in its song: ``offset`` s = the song time at the take's frame 0.

    ``fit``: share of the take's kinematic minima on a song beat (0-1; 1 when given);
    ``ambiguous`` with ``rival`` the other offset that fits almost as well; ``given``
    when the creator gave it."""

    offset: float
    fit: float
    ambiguous: bool = False
    rival: Optional[float] = None
    given: bool = False


def same_song(recorded: dict, given: dict) -> bool:
    """Whether a take recorded with ``recorded`` (its ``SONG_KEYS``) was cut on the song and
    offset now ``given`` (an offset not given: any the motion gave)."""
    if recorded.get("song") != given.get("song"):
        return False
    return given.get("offset") is None or (recorded.get("offset") is not None
                                           and abs(float(recorded["offset"]) - float(given["offset"])) < 1e-6)


def load_song_grid(path) -> SongGrid:
    """Analyse the song at ``path`` (``engine.music.song.Song.load``, cached); ``InputError``
    naming the file when it cannot be read or has no beat to follow."""
    from engine.music.song import Song

    return SongGrid.from_song(Song.load(path))


def _fit(minima: np.ndarray, beats: np.ndarray, offsets: np.ndarray, half: float) -> np.ndarray:
    """Score ``(L,)`` of each offset: mean over the minima of their closeness to a beat."""
    out = np.empty(len(offsets))
    chunk = max(1, 2_000_000 // max(len(minima), 1))
    for a in range(0, len(offsets), chunk):
        s = minima[None, :] + offsets[a:a + chunk, None]  # (l, M) song times
        i = np.clip(np.searchsorted(beats, s), 1, len(beats) - 1)
        d = np.minimum(np.abs(s - beats[i - 1]), np.abs(s - beats[i]))
        inside = (s >= beats[0] - half) & (s <= beats[-1] + half)
        out[a:a + chunk] = (np.exp(-0.5 * (d / BEAT_SIGMA_S) ** 2) * inside).sum(axis=1) / len(minima)
    return out


def find_offset(minima, take_duration: float, grid: SongGrid) -> SongOffset:
    """The offset (s) of a take against its song from the take's kinematic minima
    (``(M,)`` s from its first frame) and the song's beats (module doc)."""
    minima = np.asarray(minima, dtype=np.float64)
    beats = np.asarray(grid.beats, dtype=np.float64)
    if len(minima) < 4 or len(beats) < 4:
        return SongOffset(0.0, 0.0, ambiguous=True)
    ibi = float(np.median(np.diff(beats)))
    lo, hi = -0.5 * take_duration, grid.duration - 0.5 * take_duration
    coarse = np.arange(lo, max(hi, lo) + COARSE_STEP_S, COARSE_STEP_S)
    score = _fit(minima, beats, coarse, 0.5 * ibi)
    best = int(np.argmax(score))
    far = np.abs(coarse - coarse[best]) >= 0.5 * ibi
    # Refine the winner and its rival on the fine grid.
    def refine(c):
        fine = np.arange(c - COARSE_STEP_S, c + COARSE_STEP_S + 1e-9, FINE_STEP_S)
        s = _fit(minima, beats, fine, 0.5 * ibi)
        return float(fine[int(np.argmax(s))]), float(s.max())

    offset, fit = refine(coarse[best])
    rival, rival_fit = None, 0.0
    if np.any(far):
        r = int(np.flatnonzero(far)[np.argmax(score[far])])
        rival, rival_fit = refine(coarse[r])
    ambiguous = fit <= 0 or rival_fit >= AMBIGUOUS_RATIO * fit
    return SongOffset(round(offset, 4), round(fit, 4), bool(ambiguous), None if rival is None else round(rival, 4))


def song_tempo(grid: SongGrid, where: SongOffset, fps: float, n_frames: int, active=None,
               source: Optional[str] = None) -> MotionTempo:
    """The take's beats from its song: the song's bars that lie wholly within the take,
    mapped into take frames (``frame = (song time - offset) · fps``), so that
    ``cutting.cut_segments`` cuts one segment per bar, on the song's downbeats.
    Raises ``InputError`` when not one bar of the song falls within the take."""
    bars = np.asarray(grid.bar_beats, dtype=np.float64)
    frames = (bars - where.offset) * fps
    inside = (frames[:, 0] >= -1e-6) & (frames[:, -1] <= n_frames - 1 + 1e-6)
    if not np.any(inside):
        raise InputError(source, msg("song_take.no_bar", "not one bar of the song {song} falls within this take "
                                     "(offset {offset:.3f} s); give the right one with --offset SECONDS",
                                     song=grid.path, offset=where.offset))
    # The longest run of consecutive bars inside (a take is one stretch of the song).
    idx = np.flatnonzero(inside)
    runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    run = max(runs, key=len)
    picked = frames[run]
    beat_frames = np.concatenate([picked[:, :4].reshape(-1), picked[-1:, -1]])
    warning = None
    if where.ambiguous and not where.given:
        reason = (msg("song_take.ambiguous", "its offset in the song fits at {offset:.3f} s and almost as well at "
                      "{rival:.3f} s", offset=where.offset, rival=where.rival) if where.rival is not None
                  else msg("song_take.no_fit", "no offset in the song fits its movement"))
        warning = msg("song_take.uncertain", "{path}: {reason}; using {offset:.3f} s. If that is wrong, give it "
                      "with --offset SECONDS.", path=source or "", reason=reason, offset=where.offset)
    elif where.fit < MIN_FIT and not where.given:
        warning = msg("song_take.poor_fit", "{path}: only {share:.0%} of its movement's beats land on the song's "
                      "beats at the best offset ({offset:.3f} s): is it the right song?", path=source or "",
                      share=where.fit, offset=where.offset)
    a = (0, n_frames) if active is None else (int(active[0]), int(active[1]))
    return MotionTempo(bpm=float(grid.tempo), confidence=float(where.fit), uncertain=warning is not None,
                       beat_frames=beat_frames, warning=warning, fps=float(fps), n_frames=int(n_frames), active=a,
                       candidates={"song": grid.path, "offset": where.offset})
