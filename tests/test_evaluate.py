"""SPEC §7 measures on constructed motions whose right answers are known."""
import numpy as np
import pytest

from engine.dance import evaluate as ev
from engine.motion.skeleton import CANONICAL, rest_motion

PERIOD = 0.5  # s, 120 BPM


def pulsing(fps=30.0, seconds=12.0, phase=0.0, n_joints=4):
    """Joints moving along x with speed 1 − cos(2π(t − phase)/P): speed minima at phase + kP."""
    t = np.arange(int(seconds * fps)) / fps
    x = (t - phase) - PERIOD / (2 * np.pi) * np.sin(2 * np.pi * (t - phase) / PERIOD)
    pos = np.zeros((len(t), n_joints, 3))
    pos[:, :, 0] = x[:, None] * np.linspace(0.5, 1.5, n_joints)[None, :]
    pos[:, :, 1] = np.arange(n_joints)[None, :]
    return pos


BEATS = np.arange(0, 12.0001, PERIOD)


@pytest.mark.parametrize("fps", [30.0, 60.0])
def test_aist_scores_one_on_the_beat_and_low_off_it(fps):
    on = pulsing(fps)
    assert ev.beat_align_aist(on, fps, BEATS) > 0.95
    assert ev.beat_align_control(on, fps, BEATS) < 0.05
    off = pulsing(fps, phase=PERIOD / 2)
    assert ev.beat_align_aist(off, fps, BEATS) < 0.05
    assert ev.beat_align_control(off, fps, BEATS) > 0.95


def test_bailando_scores_one_on_the_beat_and_low_off_it():
    assert ev.beat_align_bailando(pulsing(), 30.0, BEATS) > 0.95
    assert ev.beat_align_bailando(pulsing(phase=PERIOD / 2), 30.0, BEATS) < 0.05


def test_span_restricts_the_beats_counted():
    on = pulsing()
    # Half the beats moved away only outside the span: the score inside stays 1.
    beats = np.concatenate([BEATS[BEATS < 6], BEATS[BEATS >= 6] + 0.2])
    assert ev.beat_align_aist(on, 30.0, beats, span=(0.0, 5.9)) > 0.95
    assert ev.beat_align_aist(on, 30.0, beats) < 0.8


def circle(fps=30.0, n=120, radius=0.5, omega=3.0):
    t = np.arange(n) / fps
    pos = np.zeros((n, 2, 3))
    pos[:, :, 0] = radius * np.cos(omega * t)[:, None]
    pos[:, :, 2] = radius * np.sin(omega * t)[:, None]
    return pos


def test_join_ratio_is_one_on_uniform_motion_and_large_on_a_jump():
    pos = circle()
    f = ev.join_figures(pos, 30.0, [30, 60, 90], [45, 75])
    assert f["join_accel_ratio"] == pytest.approx(1.0, rel=1e-6)
    assert f["join_jerk_ratio"] == pytest.approx(1.0, rel=1e-4)
    jumped = pos.copy()
    jumped[60:, :, 1] += 0.3  # a 30 cm pose jump at frame 60
    f = ev.join_figures(jumped, 30.0, [30, 60, 90], [45, 75])
    assert f["join_accel_ratio"] > 10
    kinked = pos.copy()
    kinked[60:, :, 1] += 2.0 * np.arange(60)[:, None] / 30.0  # starts moving up at 2 m/s at frame 60
    base = ev.join_figures(pos, 30.0, [30, 60, 90], [45, 75])["join_velocity_jump"]
    f = ev.join_figures(kinked, 30.0, [30, 60, 90], [45, 75])
    assert f["join_velocity_jump"] - base == pytest.approx(2.0 / 3, abs=0.1)


def _feet(n, fps, left_speed, right_speed, height=0.0):
    names = CANONICAL.names
    pos = np.zeros((n, len(names), 3))
    pos[:, :, 1] = 1.0  # everything else high above the floor
    t = np.arange(n) / fps
    for side, v in (("Left", left_speed), ("Right", right_speed)):
        for j in (f"{side}Foot", f"{side}ToeBase"):
            pos[:, names.index(j), 0] = v * t
            pos[:, names.index(j), 1] = height + (0.08 if j.endswith("Foot") else 0.0)
    return pos, names


def test_foot_skating_ratio():
    pos, names = _feet(60, 30.0, 1.0, 0.0)
    assert ev.foot_skating_ratio(pos, 30.0, names) == pytest.approx(0.5)
    pos, names = _feet(60, 30.0, 0.2, 0.0)  # slow shuffle is not skating
    assert ev.foot_skating_ratio(pos, 30.0, names) == 0.0


def _steps(fps, dur=9.6):
    """Toes held 0.6 s, then gliding 0.3 m in 0.2 s (1.5 m/s, 2 cm up), every 0.8 s, the two
    feet out of phase: the same motion written at ``fps``."""
    names = CANONICAL.names
    t = np.arange(int(round(dur * fps))) / fps
    pos = np.zeros((len(t), len(names), 3))
    pos[:, :, 1] = 1.0
    for k, (side, phase) in enumerate((("Left", 0.0), ("Right", 0.37))):
        u = np.clip(((t / 0.8 + phase) % 1.0 - 0.75) / 0.25, 0, 1)
        pos[:, names.index(f"{side}ToeBase")] = np.stack(
            [0.3 * (np.floor(t / 0.8 + phase) + u), 0.02 + 0.02 * np.sin(np.pi * u), np.full_like(t, 0.3 * k)], -1)
    return pos


def test_foot_skating_ratio_is_the_same_motion_s_at_any_rate():
    # Record 046: central differences over a motion's own frames span 83 ms at 24 fps and 17 ms at
    # 120, so the frames beside each glide's start and end read as skating by the rate (0.255-0.290
    # of this motion over 24-120 fps); read at one rate, a quarter of the time glides at every rate.
    ratios = [ev.foot_skating_ratio(_steps(fps), fps) for fps in (24, 25, 30, 50, 120)]
    assert max(ratios) - min(ratios) < 0.005
    assert np.mean(ratios) == pytest.approx(0.27, abs=0.01)


def test_pfc_zero_with_a_planted_foot_positive_when_both_slide():
    pos, names = _feet(90, 30.0, 1.0, 0.0)
    t = np.arange(90) / 30.0
    pos[:, 0, 0] = 0.5 * np.sin(3 * t)  # the root accelerates
    assert ev.pfc(pos, 30.0, names) == pytest.approx(0.0, abs=1e-9)
    pos2, _ = _feet(90, 30.0, 1.0, -1.0)
    pos2[:, 0, 0] = 0.5 * np.sin(3 * t)
    assert ev.pfc(pos2, 30.0, names) > 1.0


def test_intensity_correlation_follows_bar_speed():
    fps = 30.0
    bar_beats = np.stack([np.arange(5) * 0.5 + 2.0 * i for i in range(8)])
    music = np.array([0.1, 0.5, 0.2, 0.9, 0.3, 0.8, 0.4, 0.6])
    m = rest_motion(int(16 * fps), fps)
    speed = np.repeat(music, int(2 * fps))
    m.root_pos[:, 0] = np.cumsum(speed) / fps
    assert ev.intensity_correlation(m, bar_beats, music) > 0.95
    assert ev.intensity_correlation(m, bar_beats, -music) < -0.95
    still = rest_motion(int(16 * fps), fps)
    assert ev.intensity_correlation(still, bar_beats, music) is None


def test_evaluate_motion_reports_every_measure_and_settings():
    fps = 30.0
    bar_beats = np.stack([np.arange(5) * 0.5 + 2.0 * i for i in range(5)])
    m = rest_motion(int(10 * fps), fps)
    t = np.arange(m.n_frames) / fps
    m.root_pos[:, 0] = t - PERIOD / (2 * np.pi) * np.sin(2 * np.pi * t / PERIOD)
    out = ev.evaluate_motion(m, BEATS[BEATS <= 10], bar_beats, np.linspace(0.1, 1, 5))
    for key in ("beat_align_aist", "beat_align_bailando", "beat_align_control", "join_accel_ratio",
                "join_jerk_ratio", "foot_skating_ratio", "pfc", "intensity_correlation", "settings"):
        assert key in out
    assert out["settings"]["fps"] == 60.0 and out["settings"]["sigma_frames"] == 3.0
    assert out["beat_align_aist"] > 0.9 > 0.1 > out["beat_align_control"]
