"""The motion library: takes cut into one-bar segments, with the features search compares.

Owns: ``store`` (``Library``, ``Segment``: the SQLite file), ``importing``
(reading motion files into it), ``recut`` (a take cut again on the creator's
grid), ``take_analysis`` (one take's analysis, before any SQL), ``repair``
(file-health checks and the manifest file), ``manifest`` (the sources manifest
the library keeps beside itself), ``rebuild`` (making a library
again from its files), a take's own tempo, beats and segment boundaries
(``motion_curves``: its kinematic curves; ``motion_tempo``: its tempo;
``motion_beats``: its beats; ``tempo_groups``: the tempi of one import decided
together; ``cutting``: where its bars start and its 4-count cuts),
``features`` (per-segment features, SPEC §3), ``signatures`` (the eigen and
"moves" signatures stored per segment), ``song_take`` (a take cut on the bars of the
song it comes with) and ``take_listing`` (what was guessed for each take, kept with it).

May import: the base modules, ``engine.motion``, ``engine.formats`` and ``engine.music`` (a take
that comes with its song is cut on the song's bars: ``song_take``).
"""
