"""A routine in the demo's own style: several dancers dancing one sequence of the demo's moves.

For measuring the search on a library with one more style than it was given
(``furitsuke experiment style --generated-routine``): each dancer's take is the
same ``ROUTINE_MOVES`` in order, ``bars_per_move`` bars of each, from
:func:`engine.demo.moves.build_motion` with the dancer's own seed (its own small
variations in amplitude), joined end to end (the next move's root continues
from where the last one stopped, on the floor). The takes are on the demo's
clock: ``moves.BPM``, first downbeat ``moves.FIRST_BEAT``. ``spots`` places each dancer where
it stood in the capture (x, z metres, facing degrees), so a group move made of the takes has
relative positions to keep (:mod:`engine.group.routine`); without it every dancer starts at the
origin, as for the style measures.
"""
from __future__ import annotations

import numpy as np

from engine.demo import moves as mv
from engine.motion import quat
from engine.motion.skeleton import Motion

# Moves of the demo that read as one style (arm-led pop moves), not salsa.
ROUTINE_MOVES = ("arm_wave", "clap", "disco_point", "raise_roof", "robot", "punch", "jumping_jack", "pose_hits")
FOLDER = "generated_routine"
# A trio's places in its capture: a triangle, the two at the back turned a little inwards; the
# whole trio turns this much about the capture's centre over the take and sways sideways this far
# (a period of SWAY_S), so the dancers' places change as a group's do.
TRIO_SPOTS = ((0.0, 0.6, 0.0), (-1.0, -0.5, 20.0), (1.0, -0.5, -20.0))
TRIO_TURN_DEG = 45.0
TRIO_SWAY_M = 0.5
SWAY_S = 8.0


def dancer_take(dancer: int, *, bars_per_move: int = 2, moves=ROUTINE_MOVES, spot=None) -> Motion:
    """One dancer's take: the lead-in beat of the first move, then ``bars_per_move``
    bars of each move in turn, and the closing downbeat frame; ``spot`` ``(x, z, facing_deg)``:
    turned by the facing about its first root position, which is moved to ``(x, z)``."""
    by_name = {m.name: m for m in mv.MOVES}
    bar = 4 * mv.FRAMES_PER_BEAT
    roots, rots = [], []
    for n, name in enumerate(moves):
        m = mv.build_motion(by_name[name], seed=1000 * (dancer + 1) + n)
        start = 0 if n == 0 else mv.LEAD_FRAMES
        stop = mv.LEAD_FRAMES + bars_per_move * bar + (1 if n == len(moves) - 1 else 0)
        root = m.root_pos[start:stop].copy()
        if roots:  # continue on the floor from where the last move stopped
            root[:, [0, 2]] += roots[-1][-1, [0, 2]] - m.root_pos[start - 1, [0, 2]]
        roots.append(root)
        rots.append(m.local_rot[start:stop])
        skeleton = m.skeleton
    root, rot = np.concatenate(roots), np.concatenate(rots)
    if spot is not None:
        q = quat.from_yaw(np.radians(spot[2]))
        rel = root - root[0] * np.array([1.0, 0.0, 1.0])
        root = quat.apply(q, rel) + np.array([spot[0], 0.0, spot[1]])
        rot[:, 0] = quat.mul(q, rot[:, 0])
        # The group's own travel: every dancer turned about the centre and swayed alike.
        t = np.arange(len(root)) / mv.FPS
        g = quat.from_yaw(np.radians(TRIO_TURN_DEG) * t / t[-1])
        root = quat.apply(g, root)
        root[:, 0] += TRIO_SWAY_M * np.sin(2 * np.pi * t / SWAY_S)
        rot[:, 0] = quat.mul(g, rot[:, 0])
    return Motion(skeleton, root, rot, mv.FPS)


def add_routine(library, folder, *, dancers: int = 3, bars_per_move: int = 2, spots=None) -> list[int]:
    """Write the routine's takes as BVH files in ``folder`` (``dancerK.bvh``, a
    folder named ``FOLDER`` is the usual choice: it names the category) and import
    them into ``library`` as the dancers of one routine (one tempo, found danced
    together); the new take ids. ``spots[d]``: dancer ``d``'s place in the capture."""
    from pathlib import Path

    from engine.formats.bvh import write_bvh

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for d in range(dancers):
        paths.append(folder / f"dancer{d + 1}.bvh")
        take = dancer_take(d, bars_per_move=bars_per_move, spot=None if spots is None else spots[d])
        write_bvh(paths[-1], take, scale=100.0)
    before = {int(t.id) for t in library.takes}
    library.import_paths(paths, routine=True)
    return sorted(int(t.id) for t in library.takes if int(t.id) not in before)
