"""The candidates' previews: each move fitted onto a bar's beats, and its forward kinematics.

``Previews`` belongs to a ``ProjectModel`` and is derived from its library,
song, beat grid and frame rate: the model clears it whenever one of them
changes. A page's six previews are fitted on a worker (``fit_page_job``) and
kept with ``put_fitted``; what was not fitted ahead is fitted on demand on the
GUI thread (``fitted_candidate``, ``fitted_world``), with the same numbers.
"""
from __future__ import annotations

import numpy as np

from engine.music.beat_grid import grid_key


def _fit(library, seg_id: int, bar_beats: np.ndarray, fps: float):
    """A segment's canonical motion fitted onto a bar's beats ``(B,)`` seconds; time 0
    is the bar's downbeat (worker or GUI thread)."""
    from engine.dance.compose import fit_segment

    motion, beat_times = library.segment_motion(int(seg_id))
    return fit_segment(motion, beat_times, bar_beats - bar_beats[0], fps)


def _world(motion):
    """Forward kinematics of a motion: ``(positions, rotations)``, as a preview needs them."""
    from engine.motion.skeleton import forward_kinematics

    return forward_kinematics(motion.skeleton, motion.root_pos, motion.local_rot)


def _worlds(motions: list) -> list:
    """``_world`` of each motion, those on one skeleton (a page's six, all canonical)
    in one call over their frames laid end to end: FK is a loop over joints of
    per-frame products, so one call for six motions of ~60 frames costs about
    what one costs. Frames are independent: the numbers are the same."""
    out: list = [None] * len(motions)
    groups: dict = {}
    for i, m in enumerate(motions):
        groups.setdefault(id(m.skeleton), []).append(i)
    for idx in groups.values():
        if len(idx) == 1:
            out[idx[0]] = _world(motions[idx[0]])
            continue
        ms = [motions[i] for i in idx]
        joined = type(ms[0])(ms[0].skeleton, np.concatenate([m.root_pos for m in ms]),
                             np.concatenate([m.local_rot for m in ms]), ms[0].fps)
        pos, rot = _world(joined)
        ends = np.cumsum([m.n_frames for m in ms])[:-1]
        for i, p, r in zip(idx, np.split(pos, ends), np.split(rot, ends)):
            out[i] = (p, r)
    return out


class Previews:
    """Fitted candidate motions and their forward kinematics, cached per
    ``(segment, bar, grid, fps)``; at most ``limit`` of them (then forgotten at once)."""

    def __init__(self, model, limit: int):
        self._model = model  # reads its library, song, grid and settings (public state)
        self._limit = int(limit)
        self._fitted: dict = {}

    def clear(self) -> None:
        self._fitted.clear()

    def fitted_candidate(self, seg_id: int, bar: int):
        """The candidate's canonical motion stretched onto the bar's beats; time 0
        is the bar's downbeat."""
        return self._entry(seg_id, bar)[0]

    def fitted_world(self, seg_id: int, bar: int):
        """``(positions (F, J, 3) metres, rotations (F, J, 4) xyzw)``: the forward
        kinematics of ``fitted_candidate(seg_id, bar)``, what a preview draws."""
        entry = self._entry(seg_id, bar)
        if entry[1] is None:
            entry[1] = _world(entry[0])
        return entry[1]

    def _key(self, seg_id: int, bar: int) -> tuple:
        m = self._model
        return (int(seg_id), int(bar), grid_key(m.grid), int(m.settings["fps"]))

    def _entry(self, seg_id: int, bar: int) -> list:
        key = self._key(seg_id, bar)
        e = self._fitted.get(key)
        if e is None:
            m = self._model
            bb = np.asarray(m.song.bar_beats[bar], dtype=np.float64)
            e = [_fit(m.library, int(seg_id), bb, float(m.settings["fps"])), None]
            self._keep({key: e})
        return e

    def _keep(self, entries: dict) -> None:
        if len(self._fitted) + len(entries) > self._limit:
            self._fitted.clear()
        self._fitted.update(entries)

    def fit_page_job(self, bar: int):
        """``(owner, fit)``: ``fit(seg_ids)`` fits those candidates onto ``bar`` and
        computes their forward kinematics from copies only, on a worker (the
        library is thread-safe), so a new page's six previews need no engine
        work on the GUI thread; hand its result to ``put_fitted(owner, result)``.
        The same numbers ``fitted_candidate`` and ``fitted_world`` compute."""
        m = self._model
        library, song = m.library, m.song
        bb = np.asarray(song.bar_beats[bar], dtype=np.float64).copy()
        fps = float(m.settings["fps"])
        owner = (library, song, grid_key(m.grid), int(m.settings["fps"]))

        def fit(seg_ids) -> dict:
            fitted = {}
            for sid in dict.fromkeys(int(s) for s in seg_ids):
                try:
                    fitted[sid] = _fit(library, sid, bb, fps)
                except Exception:  # the page still comes; the panel fits this one and says why not
                    continue
            worlds = _worlds(list(fitted.values()))
            return {(sid, int(bar), owner[2], owner[3]): [motion, world]
                    for (sid, motion), world in zip(fitted.items(), worlds)}

        return owner, fit

    def put_fitted(self, owner, fitted: dict) -> None:
        """Keep the candidates ``fit_page_job``'s job fitted, unless the library,
        song, grid or frame rate changed since."""
        m = self._model
        library, song, key, fps = owner
        if (library is not m.library or song is not m.song or key != grid_key(m.grid)
                or fps != int(m.settings["fps"])):
            return
        self._keep({k: v for k, v in fitted.items() if k not in self._fitted})
