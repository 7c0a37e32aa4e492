"""The group in the viewport (issue 26): the staged group's dancers on one stage, on one clock.

The current dancer is the main figure (the one the camera's framing and the candidate panel are
about), drawn in its colour; every other dancer is a companion in its own colour
(``SkeletonView.set_companions``), all of them placed on the stage as the staged group
(``model.staged``, ``app.group_play``) has them; with View ▸ Dancer Names, each carries its name.
Until the group is staged (or for one dancer) the viewport shows the current dancer's dance
alone, as it always has.
"""
from __future__ import annotations


def show(view, model, dance, *, names: bool) -> None:
    """Show ``dance`` (the current dancer's, or None) in ``view``: the whole staged group when
    ``model`` has one for its dancers, else that dance alone."""
    group = model.staged
    if group is not None and len(group.dancers) == model.n_dancers > 1:
        current = model.current_dancer
        order = [current] + [i for i in range(model.n_dancers) if i != current]
        figures = [group.dancers[i] for i in order]
        view.set_motion(figures[0].motion)
        view.set_companions([x.motion for x in figures[1:]], [x.colour for x in figures[1:]], tint=figures[0].colour)
        view.set_names([(x.name, x.colour) for x in figures] if names else [])
        return
    view.set_companions([], [])
    view.set_names([])
    view.set_motion(None if dance is None else dance.motion)
