"""A group's dance: every dancer's moves, placed on the stage, bodies kept apart.

:func:`generate_group` = plan each dancer (:func:`engine.group.modes.plan_group`: leaders
first, spans locked, own bars distinct), render (dancers on the same moves share one render),
apply the canons and the group moves (:func:`engine.group.routine.group_moves`), then place everyone on the formations and solve overlaps
(:func:`engine.group.solve.solve`), and let planted feet step through the travels
(:func:`engine.group.steps.step_during_travel`). The result is a :class:`GroupDance`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from engine.dance import DEFAULT_FPS, DEFAULT_MUSIC_WEIGHT
from engine.group import DANCER_COLOURS, MAX_DANCERS
from engine.group import modes as md
from engine.group import stage as st
from engine.group.routine import group_moves
from engine.group.solve import Solved, solve
from engine.group.steps import feet_read, feet_whole, keep_apart, step_during_travel, travel_windows
from engine.messages import msg
from engine.motion.skeleton import Motion
from engine.progress import NULL

# where generate_group's stages end on its progress: planning, rendering, placing and solving
PLANNED, RENDERED, SOLVED = 0.5, 0.8, 0.95


@dataclass
class GroupDancer:
    """One dancer: ``name``, ``colour`` (#rrggbb), its ``dance`` (:class:`engine.dance.compose.Dance`,
    in its own frame) and ``motion``: that dance with the modes applied, placed on the stage."""

    name: str
    colour: str
    dance: object
    motion: Motion


@dataclass
class GroupDance:
    """``dancers`` in timeline order, the ``spans`` (modes), the ``formations`` and ``travels``
    the solver settled on, the pairs allowed ``contacts`` (all song) and ``contact_windows`` (pair →
    song frames ``[(first, stop)]``: a group move's members), and the solver's ``solved`` record
    (``solved.report()``: what was done, what could not be); ``overlaps``: the bars each pair the
    solver left overlapping covers (:func:`engine.group.evaluate.overlap_bars`), when the maker
    measured them (``generate_group(..., overlaps=True)``), else None."""

    dancers: list
    spans: list
    formations: list
    travels: list
    contacts: tuple
    solved: Solved
    fps: float
    hold_on_spot: bool = False
    contact_windows: dict = field(default_factory=dict)
    overlaps: dict | None = None

    @property
    def motions(self) -> list:
        return [d.motion for d in self.dancers]

    def to_json(self) -> dict:
        return {
            "fps": float(self.fps),
            "dancers": [{"name": d.name, "colour": d.colour, "dance": d.dance.to_json()} for d in self.dancers],
            "modes": [s.to_json() for s in self.spans],
            "formations": [f.to_json() for f in self.formations],
            "contacts": [list(p) for p in self.contacts],
            "contact_windows": [{"dancers": list(p), "frames": [list(w) for w in ws]}
                                for p, ws in sorted(self.contact_windows.items())],
            "hold_on_spot": bool(self.hold_on_spot),
            "solve": self.solved.report(),
        }


def default_names(n: int) -> list[str]:
    return [f"Dancer {i + 1}" for i in range(n)]


def generate_group(library, song, n_dancers: int, *, formation="line", mode="own", spacing=st.DEFAULT_SPACING,
                   formations=None, spans=None, locked=None, contacts=(), hold_on_spot=False, names=None,
                   colours=None, music_weight=DEFAULT_MUSIC_WEIGHT, fps=DEFAULT_FPS, seed=0,
                   stage: st.Stage | None = None, steps=True, progress=None, overlaps=False) -> GroupDance:
    """A dance for ``n_dancers`` (1..6) on ``song`` from ``library``.

    ``formation``: a preset (:data:`engine.group.stage.PRESETS`) held all song, unless
    ``formations`` (a list of :class:`engine.group.stage.Formation`) is given; ``mode``: ``own``,
    ``unison``, ``mirror`` or ``canon:K`` over the whole song, unless ``spans`` (a list of
    :class:`engine.group.modes.ModeSpan`, a ``routine`` one a group move) is given; ``locked[d]``: dancer ``d``'s set bars (bar →
    segment id); ``contacts``: pairs allowed to touch; ``steps``: planted feet step through the
    travels (:mod:`engine.group.steps`) instead of sliding with the body; ``progress``
    (:class:`engine.progress.Progress`): planning each dancer, rendering, placing and solving,
    stepping, cancelled between those stages and dancers; ``overlaps``: measure the bars the
    overlaps left cover too (``GroupDance.overlaps``; ~60 ms a pair left overlapping, none else).
    """
    if not 1 <= n_dancers <= MAX_DANCERS:
        raise ValueError(f"a group has 1 to {MAX_DANCERS} dancers, not {n_dancers}")
    n_bars = len(song.bar_beats)
    spans = list(spans) if spans is not None else [md.whole_song(mode, n_dancers, n_bars)]
    if formations is None:
        formations = [st.Formation(0, st.preset(formation, n_dancers, spacing))]
    for f in formations:
        if len(f.spots) != n_dancers:
            raise ValueError(f"the formation at bar {f.bar} has {len(f.spots)} spots for {n_dancers} dancers")
    progress = progress or NULL
    plans = md.plan_group(library, song, n_dancers, spans, locked=locked, music_weight=music_weight, seed=seed,
                          progress=progress.sub(0.0, PLANNED))
    dances = md.render_group(library, song, plans, fps=fps, progress=progress.sub(PLANNED, RENDERED))
    motions = md.mode_motions(dances, spans, song, fps)
    motions, formations, touching = group_moves(library, song, motions, spans, formations, fps)
    progress.update(RENDERED, msg("progress.placing", "placing the dancers on the stage"))
    solved = solve(motions, formations, song.bar_beats, fps, contacts=contacts, hold_on_spot=hold_on_spot,
                   stage=stage, contact_windows=touching, progress=progress)
    placed = solved.motions
    if steps:
        progress.update(SOLVED, msg("progress.stepping", "stepping through the travels"))
        windows = [travel_windows(solved.travels, d, fps, m.n_frames) for d, m in enumerate(placed)]
        # each travelling dancer's joints read once, for its steps and for keeping the steps apart
        wholes = {d: feet_whole(m, motions[d]) for d, m in enumerate(placed) if windows[d]}
        stepped = [step_during_travel(m, motions[d], windows[d], progress=progress,
                                      read=feet_read(m, motions[d], windows[d], whole=wholes[d]) if d in wholes else None)
                   for d, m in enumerate(placed)]
        placed = keep_apart(stepped, placed, windows, contacts, own=motions, progress=progress, wholes=wholes)
    names = list(names) if names is not None else default_names(n_dancers)
    colours = list(colours) if colours is not None else [DANCER_COLOURS[i % len(DANCER_COLOURS)]
                                                         for i in range(n_dancers)]
    dancers = [GroupDancer(name=names[i], colour=colours[i], dance=dances[i], motion=placed[i])
               for i in range(n_dancers)]
    group = GroupDance(dancers=dancers, spans=spans, formations=solved.formations, travels=solved.travels,
                       contacts=tuple(tuple(p) for p in contacts), solved=solved, fps=float(fps),
                       hold_on_spot=hold_on_spot, contact_windows=touching)
    if overlaps:
        from engine.group import evaluate  # it reads a GroupDance's fields

        progress.check()
        group.overlaps = evaluate.overlap_bars(group, song.bar_beats)
    progress.update(1.0)
    return group
