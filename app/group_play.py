"""The staged group: every dancer's dance placed on the stage, bodies kept apart (issue 26).

``GroupPlay`` works for a ``DocumentController`` (its ``model``, ``jobs``, ``prompter``). It
keeps ``model.staged`` (``ProjectModel.set_staged``): the ``engine.group.group.GroupDance`` of
the dancers' dances, derived data like a dance's motion.

- After **Generate** of a group the job's own ``GroupDance`` is staged (``generated``).
- When the group settings change (modes, formations, contacts, hold on spot), a dance changes
  (an undo of Generate, a project opening with its dances rebuilt), a dancer is renamed or
  recoloured, the group is **staged again** on a worker (``restage``): nothing planned again,
  every bar on its dance's moves (``engine.group.project.group_from_settings``, as ``furitsuke
  evaluate`` and ``export`` rebuild a saved group), the bodies placed and solved afresh. One
  staging at a time; a result the document moved past meanwhile is dropped and staged again.
- What needs the staged group (File ▸ Export of a group) while a staging runs or is asked
  for waits for it (``when_staged``), as a desktop editor finishes what it is doing first.
- A group that no longer fits (another song, library or number of dancers, a dancer without a
  dance) is taken away as soon as the change is over (the views check the dancer count meanwhile).

Nothing here is an edit: the undo stack never sees the staged group.
"""
from __future__ import annotations

from PySide6.QtCore import QObject, QTimer

from . import i18n
from .group_words import solved_summary

RESTAGE_AFTER_MS = 50  # coalesce the signals one edit sends (a dancer removed: group, dances, names)


class GroupPlay(QObject):
    def __init__(self, doc):
        super().__init__(doc)
        self.doc = doc
        self._from = None  # what the staged group was made of (see _inputs)
        self._running = False
        self._again = False
        self._waiting = []  # when_staged's callbacks
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(RESTAGE_AFTER_MS)
        self._timer.timeout.connect(self._settle)
        m = doc.model
        for sig in (m.groupChanged, m.danceChanged, m.dancersChanged, m.songChanged, m.libraryChanged,
                    m.settingsChanged):
            sig.connect(self._changed)

    # ------------------------------------------------------------------ what the group is made of
    def _inputs(self):
        """What a staging reads, or None when there is nothing to stage: the song and library,
        the group settings, and each dancer's name, colour and dance (the objects themselves)."""
        m = self.doc.model
        if m.n_dancers < 2 or not m.ready:
            return None
        dancers = m.dancers()
        if any(d.dance is None or len(d.dance.assignments) != m.n_bars for d in dancers):
            return None
        return (m.song, m.library, m.revision("group", "settings:music_weight"),
                tuple((d.name, d.colour, d.dance) for d in dancers))

    @staticmethod
    def _same(a, b) -> bool:
        if a is None or b is None:
            return a is b
        return (a[0] is b[0] and a[1] is b[1] and a[2] == b[2] and len(a[3]) == len(b[3])
                and all(x[:2] == y[:2] and x[2] is y[2] for x, y in zip(a[3], b[3])))

    @staticmethod
    def _fits(staged_from, now) -> bool:
        """Whether the group staged from ``staged_from`` may stay on show until it is staged
        again for ``now``: the same song, library and dancers (names and dances may differ)."""
        return (staged_from is not None and now is not None and staged_from[0] is now[0]
                and staged_from[1] is now[1] and len(staged_from[3]) == len(now[3]))

    @property
    def pending(self) -> bool:
        """A staging is asked for and not started yet (``DocumentController.wait_idle`` waits for it)."""
        return self._timer.isActive()

    @property
    def staging(self) -> bool:
        """A staging is running or asked for: ``model.staged`` is about to be the document's."""
        return self._running or self._timer.isActive()

    def when_staged(self, fn) -> None:
        """``fn()`` once no staging runs nor is asked for (at once when none is): an export
        asked for while the dancers are being placed waits for them."""
        self._waiting.append(fn)
        self._idle()

    def _idle(self) -> None:
        if self.staging:
            return
        waiting, self._waiting = self._waiting, []
        for fn in waiting:
            fn()

    def is_current(self) -> bool:
        """Whether ``model.staged`` is the group of the document as it is now."""
        return self.doc.model.staged is not None and self._same(self._from, self._inputs())

    # ------------------------------------------------------------------ staging
    def _changed(self, *_):
        # never at once: these signals come in the middle of a document's changes (a project
        # arriving), when a view that redraws on stagedChanged would read it half-made
        self._timer.start()

    def _settle(self) -> None:
        now = self._inputs()
        if not self._fits(self._from, now):
            self._from = None
            self.doc.model.set_staged(None)
        self.restage()
        self._idle()  # nothing to stage again: what waited goes on

    def generated(self, group) -> str:
        """Generate's ``GroupDance``, its dances just set on the dancers, its overlaps' bars
        measured in the job (``generate_job``): staged as it is; what the solver did, in words
        for the status line ("" for nothing)."""
        self._timer.stop()
        self._from = self._inputs()
        m = self.doc.model
        m.set_staged(None if self._from is None else group)
        return solved_summary(group.solved)

    def restage(self) -> None:
        """Place and solve the dancers' dances again on a worker (see the module doc)."""
        if self._running:
            self._again = True
            return
        now = self._inputs()
        if now is None or self._same(self._from, now):
            return
        from engine.group.project import group_from_settings

        m = self.doc.model
        song, library, _, dancers = now
        g = m.group
        names, colours = [x[0] for x in dancers], [x[1] for x in dancers]
        assignments = [[int(s) for s in x[2].assignments] for x in dancers]
        weight, fps = float(m.settings["music_weight"]), float(dancers[0][2].fps)

        def job(progress):
            return group_from_settings(g, library, song, assignments, names, colours, music_weight=weight, fps=fps,
                                       progress=progress, overlaps=True)

        def done(group):
            self._from = now
            m.set_staged(group)
            self._say(group)

        def ended():
            self._running = False
            if self._again:
                self._again = False
                self._timer.start()
            self._idle()

        def stale():
            self._again = True  # the document moved on: stage what it is now

        self._running = True
        self.doc.jobs.start(i18n.tr("Placing the dancers on the stage"), job, done, on_end=ended, on_stale=stale,
                            valid_while=lambda: self._same(now, self._inputs()))

    def _say(self, group) -> None:
        text = solved_summary(group.solved)
        if text:
            self.doc.prompter.info(text)

    # ------------------------------------------------------------------ export
    def placed(self, dancer: str):
        """``[engine.group.export.PlacedDancer]`` of the staged group, the one named ``dancer``
        or every one (``"all"``), with the group's stage channel; None when it is not staged."""
        if not self.is_current():
            return None
        from engine.group.export import placed_dancers

        m = self.doc.model
        return placed_dancers(m.staged, m.group.get("stage_channel", "all_parents"), dancer)
