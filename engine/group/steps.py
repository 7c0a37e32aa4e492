"""Steps while travelling: a placed dancer's planted feet stay put and step after the body.

Placing a dance on a travelling spot carries the whole body along the path, planted feet too,
so they slide (the foot-skating ratio during travel was 0.8-0.9 against the source takes' 0.36).
:func:`step_during_travel` walks the feet instead, over each travel's frames: a foot the dance
has planted (:func:`engine.motion.contacts.planted_feet` of the dance in its own frame) is held
where it stood; once the carried foot is ``STRIDE_M`` away from it — or the dance lifts it, or
the travel is about to end — it steps, over ``STEP_S``, to where the carried foot will be when
the step ends, horizontally by smootherstep (slow where it is low) and lifted by a half sine of
``LIFT_M``.
A foot the dance has in the air is left as it is. The legs reach by the engine's two-bone IK
(:func:`engine.motion.contacts.two_bone_ik`), the foot keeping its world rotation; each step
ends on the carried foot, so the last frame of a travel is the placed dance's own.
"""
from __future__ import annotations

import numpy as np

from engine.dance.compose import frame_ceil
from engine.motion import contacts
from engine.motion.skeleton import CANONICAL, J, Motion, forward_kinematics

STRIDE_M = 0.25  # a held foot steps once the body has carried it this far
STEP_S = 0.22  # one step's duration
LIFT_M = 0.10  # a step's height at its middle
LAND_M = 0.02  # a held foot this close to the carried one needs no last step


def travel_windows(travels, dancer: int, fps: float, n_frames: int) -> list[tuple[int, int]]:
    """Frames ``[a, b)`` of each travel of ``dancer`` that moves it (a spot that changes or a bend)."""
    out = []
    for tr in travels:
        moves = (tr.start.x, tr.start.z) != (tr.end.x, tr.end.z) or tr.bend_m != 0.0
        if tr.dancer == dancer and moves:
            a, b = (int(v) for v in np.clip(frame_ceil(np.array([tr.t0, tr.t1]), fps), 0, n_frames))
            if b > a:
                out.append((a, b))
    return out


def _foot_targets(carried, planted, windows, n_step):
    """Ankle targets ``(F, 3)`` and the frames they change, for one foot (see the module doc)."""
    target = carried.copy()
    touched = np.zeros(len(carried), dtype=bool)
    for a, b in windows:
        held, step = None, None  # held (x, z); step: (first frame, from (x, z))
        last = len(carried) - 1
        for f in range(a, len(carried)):
            c = carried[f]
            if step is not None:
                s = (f - step[0]) / n_step
                land = carried[min(step[0] + n_step, last)][[0, 2]]  # where the carried foot will be
                if s >= 1.0:
                    held, step = c[[0, 2]].copy(), None
                    if f >= b:
                        break
                    continue
                u = s * s * s * (s * (6 * s - 15) + 10)
                xz = step[1] + u * (land - step[1])
                target[f] = [xz[0], c[1] + LIFT_M * np.sin(np.pi * s), xz[1]]
                touched[f] = True
                continue
            if f >= b:
                break
            far = np.inf if held is None else float(np.hypot(*(c[[0, 2]] - held)))
            if not planted[f]:
                if held is not None and far > LAND_M:
                    step = (f, held.copy())
                    target[f] = [held[0], c[1], held[1]]
                    touched[f] = True
                else:
                    held = None
                continue
            if held is None:
                held = c[[0, 2]].copy()
                continue
            if far > STRIDE_M or (f >= b - n_step and far > LAND_M):
                step = (f, held.copy())
            target[f] = [held[0], c[1], held[1]]
            touched[f] = True
    return target, touched


def step_during_travel(placed: Motion, own: Motion, windows) -> Motion:
    """``placed`` with its planted feet stepping through the travel ``windows`` (frames ``[a, b)``);
    ``own`` is the same dance before placing (its planted feet are read there)."""
    if not windows:
        return placed
    fps = placed.fps
    pos, wrot = forward_kinematics(CANONICAL, placed.root_pos, placed.local_rot)
    planted = contacts.planted_feet(own.world_positions(), fps)
    rot = placed.local_rot.copy()
    n_step = max(2, int(round(STEP_S * fps)))
    for k, side in enumerate(contacts.SIDES):
        ankle = J[f"{side}Foot"]
        target, touched = _foot_targets(pos[:, ankle], planted[:, k], windows, n_step)
        idx = np.nonzero(touched)[0]
        if len(idx):
            sub = rot[idx]
            contacts.two_bone_ik(sub, wrot[idx], pos[idx], side, target[idx], wrot[idx, ankle])
            rot[idx, :] = sub
    return Motion(skeleton=placed.skeleton, root_pos=placed.root_pos, local_rot=rot, fps=fps)


def keep_apart(stepped: list, placed: list, windows: list, contacts_allowed=()) -> list:
    """``stepped`` motions, with a dancer's travel put back to its unstepped ``placed`` frames
    wherever its stepping legs would overlap another dancer the unstepped ones did not."""
    from engine.group import bodies as bd

    out = list(stepped)
    allowed = {bd.pair_key(int(i), int(j)) for i, j in contacts_allowed}
    before = {p: set(bd.overlap_frames(*(bd.body(placed[d]) for d in p)).tolist())
              for p in _pairs(len(placed), allowed)}
    for _ in range(len(windows) * 2 + 1):
        bodies = [bd.body(m) for m in out]
        changed = False
        for i, j in _pairs(len(out), allowed):
            new = set(bd.overlap_frames(bodies[i], bodies[j]).tolist()) - before[(i, j)]
            for d in (i, j):
                for a, b in windows[d]:
                    if out[d] is not placed[d] and any(a <= f < b for f in new):
                        out[d] = _restore(out[d], placed[d], a, b)
                        changed = True
        if not changed:
            break
    return out


def _pairs(n, allowed):
    return [(i, j) for i in range(n) for j in range(i + 1, n) if (i, j) not in allowed]


def _restore(m: Motion, original: Motion, a: int, b: int) -> Motion:
    rot = m.local_rot.copy()
    rot[a:b] = original.local_rot[a:b]
    n_step = max(2, int(round(STEP_S * m.fps)))
    rot[b:b + n_step] = original.local_rot[b:b + n_step]  # a last step may land after the window
    return Motion(skeleton=m.skeleton, root_pos=m.root_pos, local_rot=rot, fps=m.fps)
