"""The demo song, synthesised deterministically with numpy.

A 120 BPM groove in A minor (Am–F–C–G, one chord a bar): kick on beats 1 and
3, snare on 2 and 4, hi-hats, a bass line and a chord pad. One bar of pad
alone comes before the first downbeat, so a beat grid that starts at 0 would
be wrong. The sections (quiet intro, verse, build, loud chorus, quiet
breakdown, build, loud outro) make the per-bar loudness vary, which is what
intensity-aware search and generation respond to.

Nothing here is random at run time: the noise comes from a fixed seed, so two
builds give the same samples bit for bit.
"""
from __future__ import annotations

import wave
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from engine.atomic import replacing

SAMPLE_RATE = 44100
BPM = 120.0
BEAT = 60.0 / BPM  # seconds
BAR = 4 * BEAT
FIRST_DOWNBEAT = BAR  # one bar of pad before the groove starts
TAIL = 2.0  # seconds of ring-out after the last bar

# (name, bars, level at start, level at end, snare, sixteenth hats, bass)
SECTIONS = [
    ("intro", 4, 0.30, 0.30, True, False, False),
    ("verse", 6, 0.45, 0.45, True, False, True),
    ("build", 4, 0.50, 0.85, True, True, True),
    ("chorus", 8, 1.00, 1.00, True, True, True),
    ("breakdown", 4, 0.28, 0.28, True, False, False),
    ("build", 2, 0.50, 0.85, True, True, True),
    ("outro", 6, 1.00, 1.00, True, True, True),
]
N_BARS = sum(s[1] for s in SECTIONS)

# Chord roots and triads (Hz), one chord a bar: Am, F, C, G.
_A3 = 220.0


def _semi(n: float) -> float:
    return _A3 * 2.0 ** (n / 12.0)


_CHORDS = [
    [_semi(0), _semi(3), _semi(7)],  # A C E
    [_semi(-4), _semi(0), _semi(3)],  # F A C
    [_semi(3), _semi(7), _semi(10)],  # C E G
    [_semi(-2), _semi(2), _semi(5)],  # G B D
]
_BASS_ROOTS = [_semi(-24), _semi(-28), _semi(-21), _semi(-26)]  # A1 F1 C2 G1


@dataclass(frozen=True)
class BarPlan:
    index: int
    section: str
    start: float  # seconds
    level: float  # 0..1, the section's loudness for this bar


def bar_plan() -> list[BarPlan]:
    """Every bar of the demo song with its start time and loudness."""
    plan = []
    i = 0
    for name, n, lv0, lv1, *_ in SECTIONS:
        for k in range(n):
            lv = lv0 + (lv1 - lv0) * (k / max(n - 1, 1))
            plan.append(BarPlan(i, name, FIRST_DOWNBEAT + i * BAR, lv))
            i += 1
    return plan


def duration() -> float:
    return FIRST_DOWNBEAT + N_BARS * BAR + TAIL


# ---------------------------------------------------------------------------
# One-shot instruments (mono float64 arrays at SAMPLE_RATE)
# ---------------------------------------------------------------------------
def _t(seconds: float) -> np.ndarray:
    return np.arange(int(seconds * SAMPLE_RATE)) / SAMPLE_RATE


def _kick() -> np.ndarray:
    t = _t(0.35)
    freq = 50.0 + 110.0 * np.exp(-t / 0.03)
    phase = 2 * np.pi * np.cumsum(freq) / SAMPLE_RATE
    return np.sin(phase) * np.exp(-t / 0.12)


def _snare(rng) -> np.ndarray:
    t = _t(0.22)
    noise = rng.standard_normal(len(t))
    noise = noise - np.concatenate([[0.0], noise[:-1]]) * 0.6  # brighten
    tone = np.sin(2 * np.pi * 185.0 * t) * np.exp(-t / 0.04)
    return 0.55 * noise * np.exp(-t / 0.06) + 0.6 * tone


def _hat(rng, length=0.06) -> np.ndarray:
    t = _t(length)
    noise = rng.standard_normal(len(t))
    high = np.diff(np.diff(noise, prepend=0.0), prepend=0.0)  # crude high-pass
    return 0.25 * high * np.exp(-t / (length / 4))


def _crash(rng) -> np.ndarray:
    t = _t(1.2)
    noise = rng.standard_normal(len(t))
    high = np.diff(noise, prepend=0.0)
    return 0.22 * high * np.exp(-t / 0.35)


def _bass_note(freq: float, length: float) -> np.ndarray:
    t = _t(length)
    env = np.minimum(t / 0.005, 1.0) * np.exp(-t / 0.25)
    return (np.sin(2 * np.pi * freq * t) + 0.35 * np.sin(4 * np.pi * freq * t)) * env


def _pad_chord(freqs, length: float) -> np.ndarray:
    t = _t(length)
    out = np.zeros(len(t))
    for f in freqs:
        for detune in (0.997, 1.003):
            ph = 2 * np.pi * f * detune * t
            out += np.sin(ph) + 0.3 * np.sin(2 * ph) + 0.12 * np.sin(3 * ph)
    attack = np.minimum(t / 0.25, 1.0)
    release = np.clip((length - t) / 0.35, 0.0, 1.0)
    return out * attack * release / (2 * len(freqs))


def _add(buf: np.ndarray, at_seconds: float, clip: np.ndarray, gain: float) -> None:
    i = int(round(at_seconds * SAMPLE_RATE))
    n = min(len(clip), len(buf) - i)
    if n > 0:
        buf[i : i + n] += gain * clip[:n]


# ---------------------------------------------------------------------------
def render() -> np.ndarray:
    """The whole song, ``(n_samples, 2)`` float64 in [-1, 1], at ``SAMPLE_RATE``."""
    rng = np.random.default_rng(20240607)
    kick, snare, crash = _kick(), _snare(rng), _crash(rng)
    hats = [_hat(rng) for _ in range(4)]
    n = int(round(duration() * SAMPLE_RATE))
    drums = np.zeros(n)
    bass = np.zeros(n)
    pad = np.zeros(n)
    hat_l = np.zeros(n)  # hats panned a little left

    # Each chord and bass note sounds the same every time: render it once.
    pads = [_pad_chord(c, BAR + 0.3) for c in _CHORDS]
    notes = {}

    def bass_note(freq):
        if freq not in notes:
            notes[freq] = _bass_note(freq, BEAT * 0.5)
        return notes[freq]

    flags = {}
    for name, nb, _, _, sn, six, bs in SECTIONS:
        flags.setdefault(name, (sn, six, bs))

    # Lead-in: one bar of quiet pad on the last chord, leading into bar 0.
    _add(pad, 0.0, _pad_chord(_CHORDS[3], FIRST_DOWNBEAT + 0.3), 0.18)
    for bar in bar_plan():
        snare_on, sixteenths, bass_on = flags[bar.section]
        lv = bar.level
        chord = bar.index % 4
        t0 = bar.start
        for beat in range(4):
            tb = t0 + beat * BEAT
            if beat in (0, 2):
                # Beat 1 is the strongest hit of the bar (helps downbeat finding).
                _add(drums, tb, kick, lv * (1.0 if beat == 0 else 0.8))
            if beat in (1, 3) and snare_on:
                _add(drums, tb, snare, 0.7 * lv)
            steps = 4 if sixteenths else 2
            for s in range(steps):
                accent = 1.0 if s == 0 else 0.6
                _add(hat_l, tb + s * BEAT / steps, hats[(beat * steps + s) % 4], accent * (0.25 + 0.5 * lv))
            if bass_on:
                root = _BASS_ROOTS[chord]
                _add(bass, tb, bass_note(root), 0.55 * lv)
                _add(bass, tb + BEAT / 2, bass_note(root * 2), 0.35 * lv)
        if bar.level >= 0.99 and (bar.index % 4 == 0):
            _add(drums, t0, crash, 1.0)
        _add(pad, t0, pads[chord], 0.12 + 0.25 * lv)
    # Final chord rings into the tail.
    _add(pad, FIRST_DOWNBEAT + N_BARS * BAR, _pad_chord(_CHORDS[0], TAIL), 0.2)

    left = 0.9 * drums + 0.8 * bass + 0.55 * pad + 1.0 * hat_l
    right = 0.9 * drums + 0.8 * bass + 0.65 * pad + 0.6 * hat_l
    mix = np.stack([left, right], axis=1)
    mix = np.tanh(1.2 * mix) / np.tanh(1.2)  # gentle limiter, keeps peaks below 1
    peak = float(np.max(np.abs(mix)))
    return mix * (0.89 / peak if peak > 0 else 1.0)


def to_int16(samples: np.ndarray) -> np.ndarray:
    return np.round(np.clip(samples, -1.0, 1.0) * 32767.0).astype("<i2")


def write_wav(path, samples: np.ndarray, sample_rate: int = SAMPLE_RATE) -> Path:
    """Write ``(n, channels)`` float samples as 16-bit PCM WAV, atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = to_int16(samples)
    with replacing(path) as tmp, wave.open(str(tmp), "wb") as w:
        w.setnchannels(data.shape[1])
        w.setsampwidth(2)
        w.setframerate(sample_rate)
        w.writeframes(data.tobytes())
    return path


def write_demo_song(path) -> Path:
    """Render the demo song and write it to ``path`` (WAV, 44.1 kHz, 16-bit stereo)."""
    return write_wav(path, render())
