"""A routine in the demo's own style: several dancers dancing one sequence of the demo's moves.

For measuring the search on a library with one more style than it was given
(``furitsuke experiment style --generated-routine``): each dancer's take is the
same ``ROUTINE_MOVES`` in order, ``bars_per_move`` bars of each, from
:func:`engine.demo.moves.build_motion` with the dancer's own seed (its own small
variations in amplitude), joined end to end (the next move's root continues
from where the last one stopped, on the floor). The takes are on the demo's
clock: ``moves.BPM``, first downbeat ``moves.FIRST_BEAT``.
"""
from __future__ import annotations

import numpy as np

from engine.demo import moves as mv
from engine.motion.skeleton import Motion

# Moves of the demo that read as one style (arm-led pop moves), not salsa.
ROUTINE_MOVES = ("arm_wave", "clap", "disco_point", "raise_roof", "robot", "punch", "jumping_jack", "pose_hits")
FOLDER = "generated_routine"


def dancer_take(dancer: int, *, bars_per_move: int = 2, moves=ROUTINE_MOVES) -> Motion:
    """One dancer's take: the lead-in beat of the first move, then ``bars_per_move``
    bars of each move in turn, and the closing downbeat frame."""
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
    return Motion(skeleton, np.concatenate(roots), np.concatenate(rots), mv.FPS)


def add_routine(library, folder, *, dancers: int = 3, bars_per_move: int = 2) -> list[int]:
    """Write the routine's takes as BVH files in ``folder`` (``dancerK.bvh``, a
    folder named ``FOLDER`` is the usual choice: it names the category) and import
    them into ``library`` as the dancers of one routine (one tempo, found danced
    together); the new take ids."""
    from pathlib import Path

    from engine.formats.bvh import write_bvh

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for d in range(dancers):
        paths.append(folder / f"dancer{d + 1}.bvh")
        write_bvh(paths[-1], dancer_take(d, bars_per_move=bars_per_move), scale=100.0)
    before = {int(t.id) for t in library.takes}
    library.import_paths(paths, routine=True)
    return sorted(int(t.id) for t in library.takes if int(t.id) not in before)
