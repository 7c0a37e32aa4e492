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
