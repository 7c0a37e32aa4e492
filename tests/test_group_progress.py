"""A group's Generate reports its stages and stops when cancelled (issue 26: group jobs like every job)."""
import pytest

from engine.errors import Cancelled
from engine.group.group import PLANNED, RENDERED, generate_group
from engine.group.project import group_from_settings
from engine.progress import Progress

from test_group import WIDE, library, song  # noqa: F401  (four generated takes, an 8-bar song)


def _recorder(stop_when=None):
    seen = []

    def callback(fraction, message):
        seen.append((fraction, getattr(message, "code", message)))
        if stop_when is not None and stop_when(fraction, seen[-1][1]):
            progress.cancel()

    progress = Progress(callback)
    return progress, seen


def test_generate_group_moves_the_bar_through_every_stage(library, song):
    progress, seen = _recorder()
    generate_group(library, song, 3, mode="own", spacing=WIDE, progress=progress)
    fractions = [f for f, _ in seen]
    codes = [c for _, c in seen]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
    assert codes.count("progress.planning_dancer") == 3
    assert "progress.rendering" in codes
    first_render = codes.index("progress.rendering")
    assert all(f <= PLANNED for f in fractions[:first_render]) and fractions[first_render] >= PLANNED
    assert "progress.placing" in codes and "progress.stepping" in codes
    assert fractions[codes.index("progress.placing")] == pytest.approx(RENDERED)


def test_cancel_between_dancers_stops_the_planning(library, song):
    progress, seen = _recorder(lambda f, code: code == "progress.planning_dancer" and f > 0.0)  # the second
    with pytest.raises(Cancelled):
        generate_group(library, song, 3, mode="own", spacing=WIDE, progress=progress)
    codes = [c for _, c in seen]
    assert codes.count("progress.planning_dancer") == 2 and "progress.rendering" not in codes


def test_cancel_while_rendering_stops_before_the_stage(library, song):
    progress, seen = _recorder(lambda f, code: code == "progress.rendering")
    with pytest.raises(Cancelled):
        generate_group(library, song, 2, mode="own", spacing=WIDE, progress=progress)
    assert "progress.placing" not in [c for _, c in seen]


def test_a_restaging_takes_the_progress_too(library, song):
    made = generate_group(library, song, 2, mode="own", spacing=WIDE)
    assignments = [[int(s) for s in d.dance.assignments] for d in made.dancers]
    progress, seen = _recorder(lambda f, code: code == "progress.placing")
    with pytest.raises(Cancelled):
        group_from_settings({}, library, song, assignments, ["A", "B"], ["#ff0000", "#00ff00"], music_weight=0.5,
                            fps=30.0, progress=progress)
    assert "progress.stepping" not in [c for _, c in seen]


# ---------------------------------------------------------------------------- a cancel inside a stage
# A cancel is seen at the next check: these press Cancel in the middle of a stage's work and see
# that nothing more of it is done (before, the solver round, the lanes and the stepping ran on).

def test_a_cancel_inside_a_solver_round_stops_its_trials(monkeypatch):
    from engine.group import solve as sv
    from test_group import FPS, _swap_case, standing

    bb, n, forms = _swap_case()
    progress, trials = Progress(), []
    real_fix, real_frames = sv._fix, sv._check_frames

    def fix(*args, **kw):
        progress.cancel()  # pressed as the round starts its fixes
        return real_fix(*args, **kw)

    monkeypatch.setattr(sv, "_fix", fix)
    monkeypatch.setattr(sv, "_check_frames", lambda *a: trials.append(a) or real_frames(*a))
    with pytest.raises(Cancelled):
        sv.solve([standing(n), standing(n)], forms, bb, FPS, lanes=False, progress=progress)
    assert trials == []  # not one trial measured once cancelled


def test_a_cancel_while_lanes_are_planned_stops_before_the_next_keyframe(monkeypatch):
    from engine.group import lanes as ln
    from engine.group import stage as st
    from engine.group import solve as sv
    from engine.motion.skeleton import rest_motion
    from test_group import FPS, grid

    bb = grid(12)
    n = int(round((bb[-1, 4] + 1) * FPS))
    spots = st.preset("rows", 6, spacing=1.8)
    forms = [st.Formation(0, spots), st.Formation(4, tuple(reversed(spots)), travel_counts=8),
             st.Formation(8, spots, travel_counts=8)]
    progress, planned = Progress(), []
    real = ln._keyframe_lanes

    def keyframe_lanes(*args, **kw):
        planned.append(args)
        progress.cancel()
        return real(*args, **kw)

    monkeypatch.setattr(ln, "_keyframe_lanes", keyframe_lanes)
    with pytest.raises(Cancelled):
        sv.solve([rest_motion(n, FPS) for _ in range(6)], forms, bb, FPS, progress=progress)
    assert len(planned) == 1  # two formation changes: the second is not planned


def test_a_cancel_while_stepping_stops_before_the_next_dancer(library, song, monkeypatch):  # noqa: F811
    import engine.group.group as gg

    progress, stepped, kept = Progress(), [], []
    real_step, real_keep = gg.step_during_travel, gg.keep_apart

    def step(*args, **kw):
        stepped.append(args)
        progress.cancel()
        return real_step(*args, **kw)

    monkeypatch.setattr(gg, "step_during_travel", step)
    monkeypatch.setattr(gg, "keep_apart", lambda *a, **kw: kept.append(a) or real_keep(*a, **kw))
    with pytest.raises(Cancelled):
        generate_group(library, song, 3, mode="own", spacing=WIDE, progress=progress)
    assert len(stepped) == 1 and kept == []
